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

__all__ = ["stroke_sign", "reversal_weight", "lift_drag_feather", "geometric_aoa",
           "reference_velocity", "reference_force", "normalise", "rot_x", "rot_y", "rot_z",
           "rotation_factors", "stroke_plane_matrix", "stroke_plane_loads", "wing_to_body",
           "rows", "stack_rows", "dot", "cross", "in_frame", "moment_about", "span_loads"]


# ----------------------------------------------------------------------------- triples


def dot(a, b):
    """a . b of two triples."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """a x b of two triples."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rows(M):
    """The rows of a rotation (n_t, 3, 3) as a triple of triples of (n_t,) arrays (a triple of
    triples is returned as it is)."""
    if isinstance(M, tuple):
        return M
    return tuple(tuple(M[:, i, j] for j in range(3)) for i in range(3))


def stack_rows(R):
    """The inverse of :func:`rows` for NumPy: (n_t, 3, 3)."""
    n = max(np.size(v) for row in R for v in row)
    return np.stack([np.stack([np.broadcast_to(np.asarray(v, float), (n,)) for v in row], -1)
                     for row in R], 1)


def in_frame(R, v):
    """The triple ``v`` in the frame whose axes (in v's frame) are the rows of ``R``."""
    return tuple(dot(axis, v) for axis in R)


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


# ----------------------------------------------------------------------------- span integration


def span_loads(terms, sk, dr, components, spanwise=None):
    """Span integration (midpoint rule, element width ``dr``) of the section loads of
    :func:`ubet.sections.section_loads` in the per-element frame ``sk`` of
    :func:`ubet.sections.section_kinematics`, for the force terms named in ``components``.

    ``spanwise`` (n_span, n_t): a force per unit span along the span axis, added to the
    translational component. Returns ``{component: {"F", "M", "M_xi", "P"}}``: the force
    [N] and the moment about the pivot [N m] (triples, body frame), the moment about the span
    axis [N m] and the power the wing gives the air [W] (minus the load times the section
    velocity relative to the body, the pitching couple times the section's rate about its
    span), each over time.
    """
    xp = namespace(*terms[components[0]], sk["v_t"])
    out = {}
    for comp in components:
        fz, fe, mx = terms[comp]
        F = tuple(fe * a + fz * b for a, b in zip(sk["e_eta"], sk["e_zeta"]))
        if comp == "translational" and spanwise is not None:
            F = tuple(f + spanwise * s for f, s in zip(F, sk["span"]))
        Mv = tuple(m + mx * e for m, e in zip(cross(sk["point"], F), sk["e_xi"]))
        power = dot(F, sk["v_axis"]) + mx * sk["pitch_rate"]
        out[comp] = {
            "F": tuple(xp.sum(v, axis=0) * dr for v in F),
            "M": tuple(xp.sum(v, axis=0) * dr for v in Mv),
            "M_xi": xp.sum(sk["side"] * mx, axis=0) * dr,
            "P": -xp.sum(power, axis=0) * dr,
        }
    return out


# ----------------------------------------------------------------------------- stroke signs


def _at_reversal(dpsi):
    """Samples where the flapping rate is zero to rounding."""
    scale = np.max(np.abs(dpsi)) if dpsi.size else 0.0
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


def wing_to_body(f_zeta, f_eta, rf_zeta, m_xi, psi, cg_y, cg_z):
    """Body-frame forces and the pitching moment about the centre of gravity (section 3.2).

    Body axes x left, y backward, z up; the feather axis is at angle psi from x in the stroke
    plane. ``rf_zeta`` is the span moment ``int r dF_zeta`` [N m]. Returns X, Y, Z [N] and
    ``M = M_x`` about the CG at (y, z) = (cg_y, cg_z) [N m], positive nose-down (a lift behind
    the CG gives M > 0), the sign of the paper's Table 3.
    """
    xp = namespace(f_zeta, f_eta, m_xi)
    s, c = xp.sin(psi), xp.cos(psi)
    x_force = -f_eta * s
    y_force = f_eta * c
    m_cg = s * rf_zeta - cg_y * f_zeta + cg_z * y_force + c * m_xi
    return x_force, y_force, f_zeta, m_cg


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
    return {"L": F_body @ n, "D": -np.sum(F_body * e_m, 1),
            "M_xi": np.sum(M_pivot_body * M[:, 1, :], 1)}


# ----------------------------------------------------------------------------- normalisation


def reference_velocity(flapping_amplitude, r2, frequency):
    """U = 2 Psi_F r2 f [m/s], the mean velocity at r2 (section 2.3.3)."""
    return 2.0 * flapping_amplitude * r2 * frequency


def reference_force(rho, U, area):
    """q S = 1/2 rho U^2 S [N], the force scale of the coefficients."""
    return 0.5 * rho * U**2 * area


def normalise(value, rho, U, area, chord=None):
    """Force -> 2 F / (rho U^2 S); moment (``chord`` = c_bar given) -> 2 M / (rho U^2 S c_bar)."""
    q = reference_force(rho, U, area)
    return value / (q if chord is None else q * chord)
