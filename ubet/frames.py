"""Frames and signs: every frame change of the model in one place.

FLUSI's passive rotation matrices and the stroke-plane frame; the hover kinematics of the paper
as a body -> wing rotation; vectors in a frame and moments about another point; span
integration of the section loads into body-frame forces, moments and power; the stroke
direction and the wing frame -> lift/drag/M_f of Eqs. (18)-(20) and the stroke-plane loads of
any rigid motion; the geometric angle of attack; and the reference velocity U = 2 Phi r2 f and
the normalisation 1/2 rho U^2 S of sections 2.3.3 and 3.2. The only module where stroke signs
flip.

Vectors inside the forward model are triples ``(x, y, z)`` of arrays written against the array
shim (:func:`ubet.backend.namespace`), so that the same code runs on NumPy, torch and
PyTensor; a rotation is the triple of its rows.
"""

from __future__ import annotations

import numpy as np

from .backend import namespace
from .errors import UBETError

__all__ = [
    "stroke_sign",
    "reversal_weight",
    "lift_drag_feather",
    "geometric_aoa",
    "reference_velocity",
    "require_flapping",
    "reference_force",
    "normalise",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_factors",
    "stroke_plane_matrix",
    "stroke_plane_loads",
    "hover_rotation",
    "rows",
    "stack_rows",
    "dot",
    "cross",
    "to_body",
    "moment_about",
    "span_loads",
]


# ----------------------------------------------------------------------------- triples


def dot(a, b):
    """a . b of two triples."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """a x b of two triples."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rows(M):
    """The rows of a rotation (..., n_t, 3, 3) as a triple of triples of (..., n_t) arrays (a
    triple of triples is returned as it is)."""
    if isinstance(M, tuple):
        return M
    return tuple(tuple(M[..., i, j] for j in range(3)) for i in range(3))


def stack_rows(R):
    """The inverse of :func:`rows` for NumPy: (n_t, 3, 3)."""
    n = max(np.size(v) for row in R for v in row)
    return np.stack(
        [np.stack([np.broadcast_to(np.asarray(v, float), (n,)) for v in row], -1) for row in R], 1
    )


def to_body(R, v):
    """The triple ``v`` given in the frame whose axes are the rows of ``R`` (e.g. the wing
    frame, rows of the body -> wing rotation) in the frame of those rows (the body frame)."""
    return tuple(v[0] * R[0][j] + v[1] * R[1][j] + v[2] * R[2][j] for j in range(3))


def moment_about(moment, force, point):
    """The moment about ``point`` of a load that has ``moment`` about the origin."""
    p_x_f = cross(point, force)
    return tuple(m - c for m, c in zip(moment, p_x_f))


# ----------------------------------------------------------------------------- rotations


def rotation_factors(axis, a):
    """FLUSI's passive rotation matrix about ``axis`` and its first two derivatives in the
    angle, (..., 3, 3) each."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    if axis == "x":
        R = [[o, z, z], [z, c, s], [z, -s, c]]
        dR = [[z, z, z], [z, -s, c], [z, -c, -s]]
        ddR = [[z, z, z], [z, -c, -s], [z, s, -c]]
    elif axis == "y":
        R = [[c, z, -s], [z, o, z], [s, z, c]]
        dR = [[-s, z, -c], [z, z, z], [c, z, -s]]
        ddR = [[-c, z, s], [z, z, z], [-s, z, -c]]
    else:
        R = [[c, s, z], [-s, c, z], [z, z, o]]
        dR = [[-s, c, z], [-c, -s, z], [z, z, z]]
        ddR = [[-c, -s, z], [s, -c, z], [z, z, z]]
    return tuple(np.moveaxis(np.array(m), (0, 1), (-2, -1)) for m in (R, dR, ddR))


def rot_x(a):
    return rotation_factors("x", a)[0]


def rot_y(a):
    return rotation_factors("y", a)[0]


def rot_z(a):
    return rotation_factors("z", a)[0]


def stroke_plane_matrix(stroke_plane, side):
    """Body -> stroke-plane frame of FLUSI: ``Ry(eta)``, and ``Rx(pi) Ry(eta)`` for the right
    wing. Its x row is the stroke-plane normal."""
    S = rot_y(stroke_plane)
    return rot_x(np.pi) @ S if side == "right" else S


def hover_rotation(psi, dpsi, ddpsi):
    """The paper's kinematics (section 2.1) as a body -> wing rotation and its first two time
    derivatives, each the triple of its rows: x_w = z (up), y_w = e_xi = (cos psi, sin psi, 0),
    z_w = e_eta = (-sin psi, cos psi, 0). Any backend."""
    xp = namespace(psi, dpsi, ddpsi)
    c, s = xp.cos(psi), xp.sin(psi)
    z = 0.0 * psi
    o = z + 1.0
    e_xi, e_eta, e_back = (c, s, z), (-s, c, z), (-c, -s, z)
    X0 = (z, z, z)
    M = ((z, z, o), e_xi, e_eta)
    dM = (X0, tuple(dpsi * v for v in e_eta), tuple(dpsi * v for v in e_back))
    d2 = dpsi * dpsi
    ddM = (
        X0,
        tuple(ddpsi * a + d2 * b for a, b in zip(e_eta, e_back)),
        tuple(ddpsi * a - d2 * b for a, b in zip(e_back, e_eta)),
    )
    return M, dM, ddM


# ----------------------------------------------------------------------------- span integration


def span_loads(terms, sk, dr, components, spanwise=None):
    """Span integration (midpoint rule, element width ``dr``) of the section loads of
    :func:`ubet.sections.section_loads` in the per-element frame ``sk`` of
    :func:`ubet.sections.section_kinematics`, for the force terms named in ``components``.

    The sums are taken in the wing frame, where the feather-axis point is ``r y_w`` (its moment
    arm) and moves with ``r`` times ``sk["v_axis_wing"]``, then turned into the body frame.
    ``spanwise`` (n_span, n_t): a force per unit span along the span axis, added to the
    first of ``components`` (the translational one, or the total). Returns ``{component:
    {"F", "F_wing", "M", "M_xi", "P"}}``: the force [N] (body and wing frame) and the moment
    about the pivot [N m] (body frame), triples; the moment about the span axis [N m] and the
    power the wing gives the air [W] (minus the load times the section velocity relative to
    the body, the pitching couple times the section's rate about its span), each over time.

    The section arrays are (n_span, n_t), or (n_motions, n_span, n_t) for many motions at once
    (:func:`ubet.sections.motion_loads`), with ``dr`` then (n_motions, 1, 1); the span axis is
    the second to last either way, and the results are (n_t,) or (n_motions, n_t).
    """
    # the spanwise load may be the only one that holds a backend's value (e.g. its coefficient)
    extra = () if spanwise is None else (spanwise,)
    xp = namespace(*terms[components[0]], sk["v_t"], *extra)
    R, r, (e_x, _, e_z), (z_x, _, z_z) = sk["rotation"], sk["r"], sk["e_eta"], sk["e_zeta"]

    def integral(a):  # keeps the span axis (length 1), so that it broadcasts with R
        return xp.sum(a, axis=-2, keepdims=True) * dr

    def over_time(v):
        return v[..., 0, :]

    out = {}
    for comp in components:
        fz, fe, mx = terms[comp]
        f_x, f_z = fe * e_x + fz * z_x, fe * e_z + fz * z_z
        f_y = spanwise if comp == components[0] else None
        F = (integral(f_x), None if f_y is None else integral(f_y), integral(f_z))
        rf = (integral(r * f_x), None if f_y is None else integral(r * f_y), integral(r * f_z))
        if f_y is None:  # no load along the span
            F, rf = (F[0], 0.0 * F[0], F[2]), (rf[0], 0.0 * rf[0], rf[2])
        m_span = integral(sk["side"] * mx)
        M = (rf[2], m_span, -rf[0])  # r y_w x F plus the couple about y_w
        power = dot(rf, sk["v_axis_wing"]) + integral(mx * sk["pitch_rate"])
        out[comp] = {
            "F": tuple(over_time(v) for v in to_body(R, F)),
            "F_wing": tuple(over_time(v) for v in F),
            "M": tuple(over_time(v) for v in to_body(R, M)),
            "M_xi": over_time(m_span),
            "P": over_time(-power),
        }
    return out


# ----------------------------------------------------------------------------- stroke signs


def _at_reversal(dpsi):
    """Samples where the flapping rate is zero to rounding (relative to its largest value over
    the last axis, time: each row of a (n_motions, n_t) array on its own)."""
    scale = np.max(np.abs(dpsi), axis=-1, keepdims=True) if dpsi.size else 0.0
    return np.abs(dpsi) <= 1e-12 * scale


def stroke_sign(dpsi, ddpsi):
    """+1 on the upstroke (section moving along +eta, dpsi/dt > 0), -1 on the downstroke.

    At a reversal (dpsi/dt = 0 to rounding) the half stroke that is starting counts, i.e. the
    sign of psi''; this keeps a mirror-symmetric stroke exactly symmetric.
    """
    dpsi, ddpsi = np.asarray(dpsi, float), np.asarray(ddpsi, float)
    s = np.where(_at_reversal(dpsi), np.sign(ddpsi), np.sign(dpsi))
    return np.where(s == 0, 1.0, s)


def reversal_weight(dpsi, stroke):
    """The stroke sign for quantities defined per half stroke (D, M_f): +-1, and 0 at a sample
    exactly at a reversal, the mean of its two one-sided values. Counting such a sample wholly
    to one half stroke biases cycle means by O(1/n): +2.1% in the mean D of a symmetric stroke
    at 200 samples, +0.4% at 1000."""
    return np.where(_at_reversal(np.asarray(dpsi, float)), 0.0, stroke)


def geometric_aoa(theta_r, stroke):
    """Geometric angle of attack theta [rad] (section 2.2.1): theta_r on the upstroke
    (``stroke = +1``), pi - theta_r on the downstroke (``stroke = -1``)."""
    xp = namespace(theta_r, stroke)
    return xp.where(stroke > 0, theta_r, np.pi - theta_r)


def lift_drag_feather(f_zeta, f_eta, m_xi, stroke):
    """Eqs. (18)-(20): lift L = F_zeta, drag D = -stroke F_eta, pitching moment about the
    feather axis M_f = stroke M_xi (positive nose-up on either half stroke)."""
    return f_zeta, -stroke * f_eta, stroke * m_xi


def stroke_plane_loads(motion, t, frequency, F_body, M_pivot_body):
    """Lift, drag and feather moment in the sense of the paper's Eqs. (18)-(20) for any rigid
    motion, applied the same way to model and reference: ``L`` = F . n (stroke-plane normal),
    ``D`` = -F . e_m with e_m the direction in which the span axis moves in the stroke plane,
    ``M_xi`` = M . e_span about the span axis through the pivot. Arrays (n_t, 3) in, (n_t,)
    out."""
    M, dM, _ = motion.rotation(np.asarray(t, float), frequency)
    n = motion.stroke_normal()
    e_m = dM[:, 1, :] - np.outer(dM[:, 1, :] @ n, n)
    norm = np.linalg.norm(e_m, axis=1, keepdims=True)
    e_m = np.divide(e_m, norm, out=np.zeros_like(e_m), where=norm > 0)
    F_body, M_pivot_body = np.asarray(F_body), np.asarray(M_pivot_body)
    return {
        "L": F_body @ n,
        "D": -np.sum(F_body * e_m, 1),
        "M_xi": np.sum(M_pivot_body * M[:, 1, :], 1),
    }


# ----------------------------------------------------------------------------- normalisation


def reference_velocity(flapping_amplitude, r2, frequency):
    """U = 2 Psi_F r2 f [m/s], the mean velocity at r2 (section 2.3.3)."""
    return 2.0 * flapping_amplitude * r2 * frequency


def require_flapping(amplitude):
    """The stroke amplitude Phi [rad], or a one-line error where the wing does not flap."""
    if not amplitude > 0:
        raise UBETError(
            "the wing does not flap: flapping amplitude is zero, so the reference "
            "velocity U = 2 Phi r2 f, the induced-velocity factor and the "
            "coefficients are undefined"
        )
    return amplitude


def reference_force(rho, U, area):
    """q S = 1/2 rho U^2 S [N], the force scale of the coefficients."""
    return 0.5 * rho * U**2 * area


def normalise(value, rho, U, area, chord=None):
    """Force -> 2 F / (rho U^2 S); moment (``chord`` = c_bar given) -> 2 M / (rho U^2 S c_bar)."""
    q = reference_force(rho, U, area)
    return value / (q if chord is None else q * chord)
