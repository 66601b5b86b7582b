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

Many motions at once (a design sweep's chunk of points, :mod:`ubet.sweep`): every array then has
a leading axis of motions, the section arrays (n_motions, n_span, n_t), the rotation's rows
(n_motions, 1, n_t), the element quantities (n_motions, n_span) and the per-motion numbers
(span, amplitude, density, element width) (n_motions, 1, 1); each motion's loads are those of
its own call to rounding (the thresholds below are taken per motion; the induced-velocity
solve tabulates its starting values over the angles of all the motions, which moves its
converged roots by rounding only).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import forces
from .backend import NUMPY, namespace
from .coefficients import DELAY_FIELDS, NO_TERMS, Coefficients, is_zero, lift_drag_off
from .errors import CoefficientError, UBETError
from .frames import dot, rows, span_loads

__all__ = [
    "COMPONENTS",
    "Twist",
    "hover_twist",
    "section_kinematics",
    "started_from_rest",
    "START_DURATION",
    "section_loads",
    "motion_loads",
    "motion_max",
    "Lag",
    "periodic_lag",
    "time_lag",
    "delayed_part",
]

COMPONENTS = ("translational", "rotational", "added_mass")
#: time [wingbeats] over which a start from rest delivers its added-mass impulse
#: (:func:`started_from_rest`): in an incompressible fluid a delta at the start; a solver spreads
#: it over a few of its steps (WABBIT's housefly run: half of the excess impulse within 0.003 T,
#: nine tenths within 0.006 T, i.e. a triangle 0.009-0.011 T long; VALIDATION.md section 7)
START_DURATION = 0.01


@dataclass(frozen=True)
class Twist:
    """Spanwise twist delta(r, t) about +y_w and its time derivatives, arrays (n_span, n_t)."""

    delta: Any
    ddelta: Any
    dddelta: Any


def hover_twist(state) -> Twist:
    """The rotation angle theta_r(r, t) of the paper's kinematics (a
    :class:`ubet.kinematics.KinematicState`) as the twist delta = theta_r - 90 deg about the span
    of the rotation of :func:`ubet.frames.hover_rotation` (whose root section has theta_r = 90
    deg)."""
    return Twist(state.theta_r - 0.5 * np.pi, state.dtheta_r, state.ddtheta_r)


def motion_max(x, xp):
    """The largest value of ``x`` per motion: of the whole array, or of each motion's values
    where ``x`` has the leading axis of motions (3 dimensions, see the module's docstring)."""
    if getattr(x, "ndim", 0) == 3:
        return xp.amax(x, axis=(-2, -1), keepdims=True)
    return xp.max(x)


def section_kinematics(M, dM, ddM, r, chord, x_f, u_inf_body, twist: Twist | None = None):
    """Per-element quantities for :func:`section_loads` from the rigid motion.

    ``M, dM, ddM``: the body -> wing rotation and its time derivatives, (n_t, 3, 3) arrays or
    triples of rows (:func:`ubet.frames.rows`); ``r``, ``chord``, ``x_f`` (n_span,); ``u_inf_body``
    the air velocity in the body frame (3 numbers). In the wing frame the span is +y_w, the
    leading edge toward +x_w, and a section twisted by delta about +y_w has its chord (leading to
    trailing edge) along ``d = (-cos delta, 0, sin delta)``; its point on the feather axis is
    ``r y_w``, which moves with ``r dy_w/dt`` (rows of ``dM``) relative to the body.

    Returns a dict of (n_span, n_t) scalars (theta, sin, cos, v_t, pitch_rate, a_n and its parts,
    a_t, v_span, side = e_xi' . y_w), the velocity of the feather-axis point through the air
    ``v_wing`` in wing axes, the per-element directions ``e_eta``, ``e_zeta``,
    ``e_xi`` as triples in the wing frame (:func:`ubet.frames.to_body` turns them into the body
    frame), the rows ``rotation`` of ``M``, ``r`` (n_span, 1) and ``v_axis_wing``, the velocity
    of the feather-axis point per unit r in wing axes.
    """
    R, dR, ddR = rows(M), rows(dM), rows(ddM)
    (X, Y, Z), (dX, dY, dZ), (ddX, ddY, ddZ) = R, dR, ddR
    rr = r[..., None]
    xp = namespace(
        Y[0],
        dY[0],
        ddY[0],
        rr,
        chord,
        *(() if twist is None else (twist.delta, twist.ddelta, twist.dddelta)),
    )
    u = [float(u_inf_body[i]) for i in range(3)]
    still_air = not any(u)
    # the feather-axis point's velocity through the air and acceleration, in wing axes
    v_axis = tuple(dot(dY, axis) for axis in R)
    vx, vy, vz = (rr * v if still_air else rr * v - dot(u, axis) for v, axis in zip(v_axis, R))
    ax, az = rr * dot(ddY, X), rr * dot(ddY, Z)
    # direction of motion normal to the span; where the section is at rest, the motion that is
    # starting (and z_w where nothing moves)
    sq = vx * vx + vz * vz
    at_rest = sq <= 1e-24 * motion_max(sq, xp)
    accelerating = ax * ax + az * az > 0
    mx = xp.where(at_rest, xp.where(accelerating, ax, 0.0), vx)
    mz = xp.where(at_rest, xp.where(accelerating, az, 1.0), vz)
    norm = xp.sqrt(mx * mx + mz * mz)
    mx, mz = mx / norm, mz / norm
    v_t = xp.where(at_rest, 0.0, xp.sqrt(xp.where(at_rest, 1.0, sq)))  # finite gradient at rest
    if twist is None:
        cd, sd, w1, w2 = 1.0, 0.0, 0.0, 0.0
    else:
        cd, sd = xp.cos(twist.delta), xp.sin(twist.delta)
        w1, w2 = twist.ddelta, twist.dddelta
    # chord d = (-cd, 0, sd); e0 = y_w x e_eta' = (mz, 0, -mx); e_zeta' = side e0 points away
    # from the trailing edge
    d_e0 = -cd * mz - sd * mx
    side = xp.where(d_e0 > 0, -1.0, 1.0)
    sin_t = xp.clip(-side * d_e0, 0.0, 1.0)
    cos_t = cd * mx - sd * mz  # -d . e_eta'
    # wing angular velocity: [omega_w]x = M dM^T, so omega . y_w = X . dZ = -Z . dX
    omega_span = 0.5 * (dot(X, dZ) - dot(Z, dX))
    pitch = side * (omega_span + w1)
    # section normal e_xi' x d = side (sd x_w + cd z_w). The chord d = sd Z - cd X (body frame)
    # has d'' = sd A + cd B with A = w2 X - w1^2 Z + 2 w1 dX + ddZ, B = w2 Z + w1^2 X + 2 w1 dZ
    # - ddX. On the normal, with the rows orthonormal (X.X = Z.Z = 1, X.Z = 0, and so
    # X.dX = Z.dZ = 0, X.dZ + Z.dX = 0): d'' . (sd X + cd Z) = w2 + sd^2 ddZ.X
    # + sd cd (ddZ.Z - ddX.X) - cd^2 ddX.Z
    dd_n = (
        w2
        + (sd * sd) * dot(ddZ, X)
        + (sd * cd) * (dot(ddZ, Z) - dot(ddX, X))
        - (cd * cd) * dot(ddX, Z)
    )
    a_n_axis = side * (sd * ax + cd * az)
    a_n_pitch = (0.5 * chord - x_f)[..., None] * side * dd_n
    return {
        "theta": xp.arctan2(sin_t, cos_t),
        "sin": sin_t,
        "cos": cos_t,
        "v_t": v_t,
        "pitch_rate": pitch,
        "a_n": a_n_axis + a_n_pitch,  # mid-chord normal acceleration
        "a_n_axis": a_n_axis,
        "a_n_pitch": a_n_pitch,
        "a_t": sd * az - cd * ax,
        "v_span": vy,
        "v_wing": (vx, vy, vz),
        "side": side,
        "e_eta": (mx, 0.0, mz),
        "e_zeta": (side * mz, 0.0, -side * mx),
        "e_xi": (0.0, side, 0.0),
        "rotation": R,
        "r": rr,
        "v_axis_wing": v_axis,
    }


def started_from_rest(sk, sk0, chord, x_f, since_start, duration):
    """The section kinematics ``sk`` (:func:`section_kinematics`) of a motion that started from
    rest: the wing set moving at full speed at one instant, in air that held no motion of it (a
    CFD run's start). Its velocities through the air jump there from zero to those of the
    section kinematics ``sk0`` at that instant (arrays (n_span, 1)), so the accelerations hold
    the jump times a delta function, and the added-mass force (:func:`ubet.forces.added_mass_force`,
    linear in these accelerations) the impulse of the start, ``-m' (v_n n + ...)``: the
    potential-flow impulse of a plate started impulsively, with the calibrated added-mass
    factors. The jumps: the feather axis'
    normal velocity ``v_t sin(theta)``, the mid-chord's relative to it
    ``(c/2 - x_f) theta_r'`` and the chordwise velocity ``-v_t cos(theta)`` (the derivatives of
    what ``a_n_axis``, ``a_n_pitch`` and ``a_t`` are derivatives of), each taken along the
    section's normal at the time of the load (the ``side`` of each instant), the delta spread
    by a triangle of unit area over ``duration`` [s] after the start (``since_start`` [s],
    (n_t,): zero outside ``[0, duration)``, so later wingbeats are unchanged bit for bit).
    Over that short time the section's normal is taken to keep its direction (its twist and
    pitch turn it by about ``duration`` times their rates). Returns a new dict."""
    xp = namespace(sk["a_n_axis"], sk0["v_t"], since_start)
    s = since_start
    inside = (s >= 0.0) & (s < duration)
    kernel = xp.where(inside, (2.0 / duration) * (1.0 - s / duration), 0.0)
    flip = sk["side"] * sk0["side"]  # the normal of each instant against the start's
    jump_axis = (sk0["v_t"] * sk0["sin"]) * flip
    jump_pitch = ((0.5 * chord - x_f)[..., None] * sk0["pitch_rate"]) * flip
    jump_t = -(sk0["v_t"] * sk0["cos"])
    out = dict(sk)
    out["a_n_axis"] = sk["a_n_axis"] + jump_axis * kernel
    out["a_n_pitch"] = sk["a_n_pitch"] + jump_pitch * kernel
    out["a_n"] = out["a_n_axis"] + out["a_n_pitch"]
    out["a_t"] = sk["a_t"] + jump_t * kernel
    return out


@dataclass(frozen=True, eq=False)
class Lag:
    """The causal first-order lag ``y' = (x - y) / tau`` on an evenly spaced time grid of whole
    periods (:func:`periodic_lag`, :func:`time_lag`): the steady periodic response of the
    samples' trigonometric interpolant, each Fourier harmonic m of the grid's span multiplied
    by ``gain[m]`` = 1 / (1 + 2 pi i m tau); after a start from rest, minus the free response
    ``free * y(start)`` that makes it zero then, with ``y(start) = at_start . y``. Called on an
    array (..., n) it lags the last axis (FFT on NumPy and torch, the matrix on PyTensor)."""

    gain: np.ndarray
    n: int
    free: np.ndarray | None = None
    at_start: np.ndarray | None = None

    def __call__(self, x, xp=None):
        xp = xp or namespace(x)
        if xp.name == "pytensor":
            return x @ self.matrix.T
        if xp.name == "torch":
            import torch

            gain = torch.tensor(self.gain)  # a copy: the cached gain is read-only
            y = torch.fft.irfft(torch.fft.rfft(x, dim=-1) * gain, self.n, dim=-1)
            if self.free is None:
                return y
            free, e = (torch.as_tensor(v, dtype=x.dtype) for v in (self.free, self.at_start))
            return y - free * (y @ e)[..., None]
        y = np.fft.irfft(np.fft.rfft(x, axis=-1) * self.gain, self.n, axis=-1)
        if self.free is None:
            return y
        return y - self.free * (y @ self.at_start)[..., None]

    @functools.cached_property
    def matrix(self) -> np.ndarray:
        """The lag as the matrix ``L`` (n, n), ``y = L x``."""
        return self(np.eye(self.n), NUMPY).T


@functools.lru_cache(maxsize=32)
def periodic_lag(n: int, tau: float) -> Lag:
    """The lag of time constant ``tau`` [periods] over a periodic signal of ``n`` evenly spaced
    samples per period (:class:`Lag`). It keeps the cycle mean (gain 1 at m = 0)."""
    m = np.arange(n // 2 + 1)
    gain = 1.0 / (1.0 + 2j * np.pi * m * tau)
    gain.flags.writeable = False
    return Lag(gain, n)


def time_lag(t, frequency, tau, start=None) -> Lag:
    """The lag of time constant ``tau`` [wingbeats] (:class:`Lag`) on the time grid ``t`` [s]
    of a motion of ``frequency`` [Hz], which must be evenly spaced over whole wingbeats (the
    grids of :class:`ubet.rigid.RigidCase`, a run's wingbeat window, the hover wingbeat).
    ``start`` [s]: the motion started from rest then (a CFD run's t = 0), and the lag holds
    nothing before it: after the start it is the periodic response minus the free response
    ``exp(-(t - start) / tau) y(start)`` that makes it zero at the start (exact for the
    periodic part of the loads; samples before the start keep the periodic lag). A grid the
    lag cannot be taken on is a :class:`UBETError`."""
    t = np.asarray(t, dtype=float)
    n = t.size
    step = np.diff(t)
    spanned = n * step[0] * frequency if n > 1 else 0.0
    k = round(spanned)
    uneven = n > 1 and np.ptp(step) > 1e-9 * abs(step[0])
    if n < 8 or k < 1 or abs(spanned - k) > 1e-6 or uneven:
        raise UBETError(
            "the delays of the reversal forces (coefficients delay_*) need a time grid of evenly "
            f"spaced samples over whole wingbeats; this one has {n} samples over "
            f"{spanned:.4g} wingbeats"
            + (", unevenly spaced" if uneven else "")
            + ": use such a grid, or set the delay fractions to 0"
        )
    lag = periodic_lag(n, float(tau) / k)
    if start is None:
        return lag
    since = (t - start) * frequency  # wingbeats
    free = np.where(since >= 0.0, np.exp(-np.maximum(since, 0.0) / tau), 0.0)
    if free.max() < 1e-16:
        return lag
    # the trigonometric interpolant at the start: y(start) = e . y
    phase = (start - t[0]) / (n * step[0]) - np.arange(n) / n
    m = np.arange(1, (n + 1) // 2)
    e = (1.0 + 2.0 * np.cos(2 * np.pi * np.outer(phase, m)).sum(axis=1)) / n
    if n % 2 == 0:
        e = e + np.cos(np.pi * n * phase) / n
    return Lag(lag.gain, n, free, e)


def delayed_part(loads, lag: Lag, rotation, xp):
    """What a delay adds to span-integrated ``loads`` (:func:`ubet.frames.span_loads`: "F",
    "M" body-frame triples, "M_xi", "P" over time) that hold each delayed term times its
    delayed fraction: ``lag(L) - L`` of each (:class:`Lag`). The force and moment are delayed
    in the body frame (a fixed frame, so a delayed force keeps the direction it had when it
    arose), the moment about the span axis and the power as they are; the wing-frame force
    "F_wing" is the delayed body-frame force in the wing axes of each instant (the rows
    ``rotation``)."""
    keys = [("F", 0), ("F", 1), ("F", 2), ("M", 0), ("M", 1), ("M", 2), ("M_xi", None)]
    keys.append(("P", None))
    parts = [loads[k] if i is None else loads[k][i] for k, i in keys]
    x = xp.stack([p + 0.0 * parts[0] for p in parts], axis=0)  # one FFT for all
    d = lag(x, xp) - x
    out = {"F": (d[0], d[1], d[2]), "M": (d[3], d[4], d[5]), "M_xi": d[6], "P": d[7]}

    def over_time(v):  # the rows of many motions are (n_motions, 1, n_t)
        return v[..., 0, :] if getattr(v, "ndim", 0) == 3 else v

    out["F_wing"] = tuple(dot(out["F"], tuple(over_time(v) for v in row)) for row in rotation)
    return out


def add(a, b):
    """``a + b`` where either may be None (a term whose coefficients are exactly 0.0, which
    :func:`section_loads` skips)."""
    return b if a is None else a if b is None else a + b


def filled(value, like):
    """``value``, or zeros shaped as ``like`` where it is None (a skipped term)."""
    return 0.0 * like if value is None else value


def section_loads(
    theta,
    sin_r,
    cos_r,
    stroke,
    v_t,
    dtheta_r,
    a_n,
    k,
    chord,
    x_f,
    rho,
    co: Coefficients,
    speed_ratio=None,
    mean_chord=None,
    a_n_pitch=None,
    a_t=None,
):
    """The force and moment terms of one set of sections, in the hover frame of the paper.

    ``theta`` geometric AoA [rad]; ``sin_r``, ``cos_r`` of the rotation angle theta_r; ``stroke``
    +1 when moving along +eta; ``v_t`` section speed [m/s]; ``dtheta_r`` pitch rate about +xi
    [rad/s]; ``a_n`` mid-chord acceleration normal to the section [m/s^2], or with
    ``a_n_pitch`` given the feather axis' normal acceleration (the split of
    :func:`ubet.forces.added_mass_force`); ``a_t`` the chordwise acceleration of the feather
    axis (``dtheta_r`` also drives the chordwise added mass of pitching); ``k`` the factor of
    Eq. (1), or None to switch the induced velocity off. :func:`motion_loads` calls it in the
    per-element frame of :func:`section_kinematics` (``stroke`` = 1), so each term exists once.
    With ``co.x_velocity_translational`` set, the translational force and couple take the
    velocity of that chord point (:func:`ubet.forces.chord_point_motion`) and ``phi`` is the
    induced angle at its angle of attack.
    Returns ``{component: (F_zeta, F_eta, M_xi)}`` per unit span and the induced angle; an
    entry is None where every coefficient of its terms is exactly 0.0 (skipped, as in the unit
    responses of a calibration: :func:`add`, :func:`filled`).
    """
    if co.x_velocity_translational is None:
        phi = 0.0 * theta if k is None else forces.induced_angle(theta, k, co)
        fz_t = fe_t = None
        if not lift_drag_off(co):
            fz_t, fe_t = forces.translational_force(
                None if k is None else phi, theta, v_t, stroke, chord, rho, co
            )
        m_t = forces.translational_moment(
            fz_t, fe_t, sin_r, cos_r, stroke, v_t, chord, x_f, rho, co
        )
    else:  # the translational force on the velocity of a chord point (e.g. the 3/4 chord)
        point = forces.chord_point_motion(
            theta, v_t, dtheta_r, stroke, chord, x_f, co.x_velocity_translational
        )
        phi = 0.0 * theta if k is None else forces.induced_angle(point["theta"], k, co)
        fz_t, fe_t, m_t = forces.translational_at_point(
            None if k is None else phi, point, sin_r, cos_r, stroke, chord, x_f, rho, co
        )
    fz_r = fe_r = m_r = None
    if not ((is_zero(co.c_rot) or is_zero(co.c_rot_scale)) and is_zero(co.c_rot_omega)):
        fz_r, fe_r, fn_r = forces.rotational_force(
            v_t, dtheta_r, sin_r, cos_r, chord, x_f, rho, co, speed_ratio, mean_chord
        )
        m_r = (co.x_cp_rotational * chord - x_f) * fn_r
    if not is_zero(co.rotational_drag):
        fz_d, fe_d, m_d = forces.rotational_drag(dtheta_r, sin_r, cos_r, chord, x_f, rho, co)
        fz_r, fe_r, m_r = add(fz_r, fz_d), add(fe_r, fe_d), add(m_r, m_d)
    fz_a = fe_a = m_a = None
    pitch = co.added_mass_pitch_factor
    if not (
        is_zero(co.added_mass_factor)
        and (pitch is None or (is_zero(pitch) and a_n_pitch is not None))
        and is_zero(co.added_mass_tangential)
    ):
        fz_a, fe_a, fn_a = forces.added_mass_force(
            a_n, sin_r, cos_r, chord, rho, co, a_n_pitch, a_t
        )
        m_a = (co.x_cp_added_mass * chord - x_f) * fn_a
    if not is_zero(co.added_mass_pitch_chordwise):  # along the chord: no M_xi
        fz_c, fe_c = forces.added_mass_pitch_chordwise(dtheta_r, sin_r, cos_r, chord, x_f, rho, co)
        fz_a, fe_a = add(fz_a, fz_c), add(fe_a, fe_c)
    return {
        "translational": (fz_t, fe_t, m_t),
        "rotational": (fz_r, fe_r, m_r),
        "added_mass": (fz_a, fe_a, m_a),
        "phi": phi,
    }


def motion_loads(
    M,
    dM,
    ddM,
    el,
    span_length,
    u_inf_body,
    twist,
    amplitude,
    rho,
    co: Coefficients,
    induced_velocity: bool,
    sk=None,
    total_only: bool = False,
    viscosity=None,
    lag=None,
):
    """The whole model for one rigid motion: :func:`section_kinematics` -> :func:`section_loads`
    -> :func:`ubet.frames.span_loads`, on any backend.

    ``el``: the span elements (:class:`ubet.geometry.SpanElements`); ``span_length`` R [m];
    ``amplitude`` the stroke amplitude Phi [rad] of the induced-velocity factor of Eq. (1) (used
    when ``induced_velocity``). ``sk``: the section kinematics of this motion, elements, free
    stream and twist (:func:`section_kinematics`) where already computed, e.g. once for many
    coefficient sets (:class:`ubet.rigid.RigidSections`); None computes them. Returns
    ``(loads, sk)``: ``{component: {"F", "M", "M_xi", "P"}}`` and the section kinematics.
    ``total_only``: the components' section loads summed before the span integration, one
    component ``"total"`` (the same sum to rounding, a third of the integration's work).
    ``viscosity``: the fluid's kinematic viscosity [m^2/s], which the skin friction needs
    (:func:`ubet.forces.skin_friction`; None: not known, and ``co.skin_friction`` must be 0).
    ``lag``: ``tau -> Lag``, the lag of :func:`time_lag` on this motion's time grid, for the
    delays of the reversal forces (:data:`ubet.coefficients.DELAY_FIELDS`:
    the delayed terms are computed once more, alone and times their fractions, and
    :func:`delayed_part` of them added to their components); None: the motion gives no grid,
    and those delays must be off.
    """
    if sk is None:
        sk = section_kinematics(M, dM, ddM, el.r, el.chord, el.x_f, u_inf_body, twist)
    xp = namespace(sk["v_t"], rho, *co.lift_drag_params())
    c, x_f, r = el.chord[..., None], el.x_f[..., None], el.r[..., None]
    k = forces.induced_velocity_factor(c, r, amplitude) if induced_velocity else None
    ratio = mean_chord = None
    if not is_zero(co.c_rot_omega):
        # U_t of Eq. (11): speed of the tip (r = R) through the air, normal to the span
        Y, dY = rows(M)[1], rows(dM)[1]
        w = tuple(span_length * dy - u_inf_body[i] for i, dy in enumerate(dY))
        w_span = dot(w, Y)
        w_perp = tuple(a - w_span * y for a, y in zip(w, Y))
        tip_sq = dot(w_perp, w_perp)
        moving = tip_sq > 1e-24 * motion_max(tip_sq, xp)
        ratio = xp.where(
            moving,
            sk["v_t"] / xp.sqrt(xp.where(moving, tip_sq, 1.0)),
            r / span_length + 0.0 * sk["v_t"],
        )
        n_span = el.chord.shape[-1]
        mean_chord = xp.sum(el.chord, axis=-1)[..., None, None] / n_span

    def sections_of(co, k):
        return section_loads(
            sk["theta"],
            sk["sin"],
            sk["cos"],
            1.0,
            sk["v_t"],
            sk["pitch_rate"],
            sk["a_n_axis"],
            k,
            c,
            x_f,
            rho,
            co,
            speed_ratio=ratio,
            mean_chord=mean_chord,
            a_n_pitch=sk["a_n_pitch"],
            a_t=sk["a_t"],
        )

    terms = sections_of(co, k)
    spanwise = None
    if not is_zero(co.skin_friction):
        if viscosity is None:
            raise CoefficientError(
                "skin_friction needs the fluid's kinematic viscosity nu [m^2/s]: a case "
                "file's [conditions] viscosity, Conditions(viscosity=...), "
                "simulate_rigid(viscosity=...) or a WABBIT run's nu; or set skin_friction = 0"
            )
        # the feather-axis point moves at v_t along e_eta, and the chord (leading to trailing
        # edge) is d = -(cos e_eta + sin e_zeta): its velocity along the chord is -cos v_t
        v_chord = -sk["cos"] * sk["v_t"]
        tension, along_span = forces.skin_friction(v_chord, sk["v_span"], c, rho, viscosity, co)
        f_zeta, f_eta = forces.along_chord(tension, sk["sin"], sk["cos"])
        fz, fe, mx = terms["translational"]
        terms = {**terms, "translational": (add(fz, f_zeta), add(fe, f_eta), mx)}
        spanwise = along_span
    if not is_zero(co.spanwise_drag):
        speed = xp.sqrt(dot(sk["v_wing"], sk["v_wing"]))
        drag = forces.spanwise_drag(sk["v_span"], speed, c, rho, co)
        spanwise = add(spanwise, drag)
    if not is_zero(co.spanwise_outflow):
        v_rot_sq = (r * r) * dot(sk["v_axis_wing"], sk["v_axis_wing"])
        outflow = forces.spanwise_outflow(v_rot_sq, c, rho, co)
        spanwise = add(spanwise, outflow)
    components: tuple[str, ...] = COMPONENTS
    if total_only:
        totals = [None, None, None]
        for comp in COMPONENTS:
            totals = [add(a, b) for a, b in zip(totals, terms[comp])]
        terms = {"total": tuple(totals)}
        components = ("total",)
    like = sk["theta"]
    terms = {comp: tuple(filled(v, like) for v in terms[comp]) for comp in components}
    out = span_loads(terms, sk, el.dr, components, spanwise)
    # the delayed terms alone, each times its delayed fraction (each is linear in its
    # coefficient, so one call gives all), then the lag of what they add per component
    delayed = {
        term: getattr(co, field) * getattr(co, term)
        for field, term in DELAY_FIELDS.items()
        if not is_zero(getattr(co, field)) and not is_zero(getattr(co, term))
    }
    if delayed and lag is None:
        raise CoefficientError(
            "the delays of the reversal forces (coefficients delay_*) need the motion's time "
            "grid, which this call does not give; set them to 0"
        )
    if delayed:
        alone = sections_of(co.replace(**{**NO_TERMS, **delayed}), None)
        # the components that hold them: those section_loads did not skip
        comps = tuple(c for c in COMPONENTS if any(v is not None for v in alone[c]))
        part = span_loads(
            {comp: tuple(filled(v, like) for v in alone[comp]) for comp in comps},
            sk,
            el.dr,
            comps,
        )
        time_lag_ = lag(float(co.delay_time))
        for comp in comps:
            extra = delayed_part(part[comp], time_lag_, sk["rotation"], xp)
            into = out[components[0] if total_only else comp]
            for key, v in extra.items():
                into[key] = (
                    tuple(p + q for p, q in zip(into[key], v))
                    if isinstance(v, tuple)
                    else into[key] + v
                )
    return out, sk
