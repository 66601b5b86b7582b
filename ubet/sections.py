"""The one motion path of the model: a rigid (optionally twisted) wing's motion -> per-element
section kinematics -> section loads -> span integration (:func:`ubet.frames.span_loads`).

The force terms (:mod:`ubet.forces`) are evaluated in a per-element frame that makes every
section look like the paper's upstroke: ``e_eta'`` along the section's motion through the air,
``e_zeta'`` normal to it in the section plane on the side away from the trailing edge,
``e_xi' = e_eta' x e_zeta'`` (+- the span axis). The paper's hover kinematics is the special
case of a horizontal stroke plane, no deviation and no free stream
(:func:`ubet.frames.hover_rotation`, :class:`ubet.rigid.HoverMotion`).

Everything here is written against the array shim (:func:`ubet.backend.namespace`), with vectors
as triples of arrays (:mod:`ubet.frames`): the same code runs on NumPy, torch (autograd) and
PyTensor.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from . import forces
from .backend import namespace
from .coefficients import Coefficients, is_zero
from .frames import cross, dot, rows, span_loads

__all__ = ["COMPONENTS", "Twist", "section_kinematics", "section_loads", "motion_loads"]

COMPONENTS = ("translational", "rotational", "added_mass")


@dataclass(frozen=True)
class Twist:
    """Spanwise twist delta(r, t) about +y_w and its time derivatives, arrays (n_span, n_t)."""

    delta: Any
    ddelta: Any
    dddelta: Any


def section_kinematics(M, dM, ddM, r, chord, x_f, u_inf_body, twist: Twist | None = None):
    """Per-element quantities for :func:`section_loads` from the rigid motion.

    ``M, dM, ddM``: the body -> wing rotation and its time derivatives, (n_t, 3, 3) arrays or
    triples of rows (:func:`ubet.frames.rows`); ``r``, ``chord``, ``x_f`` (n_span,); ``u_inf_body``
    the air velocity in the body frame (3 components). In the wing frame the span is +y_w, the
    leading edge toward +x_w, and a section twisted by delta about +y_w has its chord (leading to
    trailing edge) along ``(-cos delta, 0, sin delta)``.

    Returns a dict of (n_span, n_t) scalars (theta, sin, cos, v_t, pitch_rate, a_n and its parts,
    a_t, v_span, speed, side = e_xi' . e_span) and body-frame triples (e_eta, e_zeta, e_xi, span,
    point and v_axis: the feather-axis point and its velocity).
    """
    (X, Y, Z), (dX, dY, dZ), (ddX, ddY, ddZ) = rows(M), rows(dM), rows(ddM)
    rr = r[:, None]
    xp = namespace(Y[0], dY[0], ddY[0], rr, chord,
                   *(() if twist is None else (twist.delta, twist.ddelta, twist.dddelta)))
    if twist is None:
        zero = 0.0 * (rr * dY[0])
        twist = Twist(zero, zero, zero)
    u = tuple(u_inf_body[i] for i in range(3))
    cd, sd = xp.cos(twist.delta), xp.sin(twist.delta)
    w1, w2 = twist.ddelta, twist.dddelta
    d = tuple(sd * z - cd * x for x, z in zip(X, Z))            # chord, leading -> trailing edge
    ddd = tuple(w2 * (sd * x + cd * z) + w1**2 * (cd * x - sd * z)
                + 2.0 * w1 * (sd * dx + cd * dz) - cd * ddx + sd * ddz
                for x, z, dx, dz, ddx, ddz in zip(X, Z, dX, dZ, ddX, ddZ))
    v_axis = tuple(rr * dy for dy in dY)                       # feather-axis point, body frame
    v = tuple(a - b for a, b in zip(v_axis, u))                # ... relative to the air
    v_span = dot(v, Y)
    w_perp = tuple(a - v_span * y for a, y in zip(v, Y))
    sq = dot(w_perp, w_perp)
    # direction of motion; where the section is at rest, the motion that is starting
    a_axis = tuple(rr * a for a in ddY)
    a_span = dot(a_axis, Y)
    a_perp = tuple(a - a_span * y for a, y in zip(a_axis, Y))
    at_rest = sq <= 1e-24 * xp.max(sq)
    accelerating = dot(a_perp, a_perp) > 0
    m = tuple(xp.where(at_rest, xp.where(accelerating, a, z), w)
              for a, z, w in zip(a_perp, Z, w_perp))
    m_norm = xp.sqrt(dot(m, m))
    m = tuple(a / m_norm for a in m)
    v_t = xp.where(at_rest, 0.0, xp.sqrt(xp.where(at_rest, 1.0, sq)))  # finite gradient at rest
    e0 = cross(Y, m)
    side = xp.where(dot(d, e0) > 0, -1.0, 1.0)
    e_l = tuple(side * e for e in e0)
    e_xi = tuple(side * y for y in Y)
    sin_t = xp.clip(-dot(d, e_l), 0.0, 1.0)
    cos_t = -dot(d, m)
    # wing angular velocity: [omega_w]x = M dM^T, so omega . y_w = X . dZ = -Z . dX
    omega_span = 0.5 * (dot(X, dZ) - dot(Z, dX))
    pitch = side * (omega_span + w1)
    n_vec = cross(e_xi, d)
    a_n_axis = dot(a_axis, n_vec)
    a_n_pitch = (0.5 * chord - x_f)[:, None] * dot(ddd, n_vec)
    return {
        "theta": xp.arctan2(sin_t, cos_t), "sin": sin_t, "cos": cos_t, "v_t": v_t,
        "pitch_rate": pitch, "a_n": a_n_axis + a_n_pitch,   # mid-chord normal acceleration
        "a_n_axis": a_n_axis, "a_n_pitch": a_n_pitch, "a_t": dot(a_axis, d),
        "v_span": v_span, "speed": xp.sqrt(dot(v, v)), "side": side,
        "e_eta": m, "e_zeta": e_l, "e_xi": e_xi, "span": Y,
        "point": tuple(rr * y for y in Y), "v_axis": v_axis,
    }


def section_loads(theta, sin_r, cos_r, stroke, v_t, dtheta_r, a_n, k, chord, x_f, rho,
                  co: Coefficients, speed_ratio=None, mean_chord=None, a_n_pitch=None,
                  a_t=None):
    """The force and moment terms of one set of sections, in the hover frame of the paper.

    ``theta`` geometric AoA [rad]; ``sin_r``, ``cos_r`` of the rotation angle theta_r; ``stroke``
    +1 when moving along +eta; ``v_t`` section speed [m/s]; ``dtheta_r`` pitch rate about +xi
    [rad/s]; ``a_n`` mid-chord acceleration normal to the section [m/s^2], or with
    ``a_n_pitch`` given the feather axis' normal acceleration (the split of
    :func:`ubet.forces.added_mass_force`); ``a_t`` the chordwise acceleration of the feather
    axis (``dtheta_r`` also drives the chordwise added mass of pitching); ``k`` the factor of
    Eq. (1), or None to switch the induced velocity off. :func:`motion_loads` calls it in the
    per-element frame of :func:`section_kinematics` (``stroke`` = 1), so each term exists once.
    Returns ``{component: (F_zeta, F_eta, M_xi)}`` per unit span and the induced angle.
    """
    phi = 0.0 * theta if k is None else forces.induced_angle(theta, k, co)
    fz_t, fe_t = forces.translational_force(phi, theta, v_t, stroke, chord, rho, co)
    m_t = forces.translational_moment(fz_t, fe_t, sin_r, cos_r, stroke, v_t, chord, x_f, rho,
                                      co)
    fz_r, fe_r, fn_r = forces.rotational_force(v_t, dtheta_r, sin_r, cos_r, chord, x_f, rho, co,
                                               speed_ratio, mean_chord)
    m_r = (co.x_cp_rotational * chord - x_f) * fn_r
    if not is_zero(co.rotational_drag):
        fz_d, fe_d, m_d = forces.rotational_drag(dtheta_r, sin_r, cos_r, chord, x_f, rho, co)
        fz_r, fe_r, m_r = fz_r + fz_d, fe_r + fe_d, m_r + m_d
    fz_a, fe_a, fn_a = forces.added_mass_force(a_n, sin_r, cos_r, chord, rho, co, a_n_pitch,
                                               a_t)
    m_a = (co.x_cp_added_mass * chord - x_f) * fn_a
    if not is_zero(co.added_mass_pitch_chordwise):  # along the chord: no M_xi
        fz_c, fe_c = forces.added_mass_pitch_chordwise(dtheta_r, sin_r, cos_r, chord, x_f, rho,
                                                       co)
        fz_a, fe_a = fz_a + fz_c, fe_a + fe_c
    return {"translational": (fz_t, fe_t, m_t), "rotational": (fz_r, fe_r, m_r),
            "added_mass": (fz_a, fe_a, m_a), "phi": phi}


def motion_loads(M, dM, ddM, el, span_length, u_inf_body, twist, amplitude, rho,
                 co: Coefficients, induced_velocity: bool):
    """The whole model for one rigid motion: :func:`section_kinematics` -> :func:`section_loads`
    -> :func:`ubet.frames.span_loads`, on any backend.

    ``el``: the span elements (:class:`ubet.geometry.SpanElements`); ``span_length`` R [m];
    ``amplitude`` the stroke amplitude Phi [rad] of the induced-velocity factor of Eq. (1) (used
    when ``induced_velocity``). Returns ``(loads, sk)``: ``{component: {"F", "M", "M_xi",
    "P"}}`` and the section kinematics.
    """
    sk = section_kinematics(M, dM, ddM, el.r, el.chord, el.x_f, u_inf_body, twist)
    xp = namespace(sk["v_t"], rho, *co.lift_drag_params())
    c, x_f, r = el.chord[:, None], el.x_f[:, None], el.r[:, None]
    k = forces.induced_velocity_factor(c, r, amplitude) if induced_velocity else None
    ratio = mean_chord = None
    if not is_zero(co.c_rot_omega):
        # U_t of Eq. (11): speed of the tip (r = R) through the air, normal to the span
        Y, dY = rows(M)[1], rows(dM)[1]
        w = tuple(span_length * dy - u_inf_body[i] for i, dy in enumerate(dY))
        w_span = dot(w, Y)
        w_perp = tuple(a - w_span * y for a, y in zip(w, Y))
        tip_sq = dot(w_perp, w_perp)
        moving = tip_sq > 1e-24 * xp.max(tip_sq)
        ratio = xp.where(moving, sk["v_t"] / xp.sqrt(xp.where(moving, tip_sq, 1.0)),
                         r / span_length + 0.0 * sk["v_t"])
        mean_chord = xp.sum(el.chord) / el.chord.shape[0]
    terms = section_loads(sk["theta"], sk["sin"], sk["cos"], 1.0, sk["v_t"], sk["pitch_rate"],
                          sk["a_n_axis"], k, c, x_f, rho, co, speed_ratio=ratio,
                          mean_chord=mean_chord, a_n_pitch=sk["a_n_pitch"], a_t=sk["a_t"])
    spanwise = None
    if not is_zero(co.spanwise_drag):
        spanwise = forces.spanwise_drag(sk["v_span"], sk["speed"], c, rho, co)
    return span_loads(terms, sk, el.dr, COMPONENTS, spanwise), sk
