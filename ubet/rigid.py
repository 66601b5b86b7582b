"""General rigid-wing kinematics: three wing angles about a pivot, a stroke-plane angle, a body
attitude and a free stream, in the convention of the FLUSI/WABBIT solvers; blade-element
velocities, angles of attack and accelerations from the full rigid-body motion.

The motion gives the body -> wing rotation and its time derivatives; the section kinematics,
force terms, span integration and frames are those of the one motion path
(:func:`ubet.sections.motion_loads`). The paper's hover case is the special case with a
horizontal stroke plane, no deviation and no free stream (:class:`HoverMotion`), and
:func:`ubet.simulate.simulate` runs it on the same path. For many coefficient sets on one motion
(a calibration's unit responses), :func:`prepare_rigid` computes the part the coefficients do
not change once and :func:`rigid_loads` the loads from it.

Rotation matrices are FLUSI's *passive* ones (``x_wing = M x_body``):
``M_wing_r = Ry(-alpha) Rz(theta) Rx(-phi) Rx(pi) Ry(eta)``,
``M_wing_l = Ry(alpha) Rz(theta) Rx(phi) Ry(eta)``, ``M_body = Rx(psi) Ry(beta) Rz(gamma)``.
In the wing frame the span is +y_w from the pivot, the leading edge toward +x_w, and a section
twisted by delta about +y_w has its chord (leading to trailing edge) along
``(-cos delta, 0, sin delta)``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from .coefficients import Coefficients
from .errors import KinematicsError, UBETError, positive, real, real_array
from .frames import (
    hover_rotation,
    reference_force,
    reference_velocity,
    require_flapping,
    rot_x,
    rot_y,
    rot_z,
    rotation_factors,
    stack_rows,
    stroke_plane_loads,
    stroke_plane_matrix,
)
from .geometry import SpanElements, WingGeometry
from .kinematics import FourierSeries, Kinematics, PeriodicTable, check_angle_range
from .sections import (
    COMPONENTS,
    START_DURATION,
    Twist,
    hover_twist,
    motion_loads,
    section_kinematics,
    started_from_rest,
    time_lag,
)
from .simulate import Conditions, Discretisation, per_case_viscosity

__all__ = [
    "rot_x",
    "rot_y",
    "rot_z",
    "WingAngleMotion",
    "HoverMotion",
    "Twist",
    "section_kinematics",
    "RigidSections",
    "prepare_rigid",
    "RigidBatch",
    "prepare_rigid_batch",
    "rigid_channel",
    "rigid_loads",
    "simulate_rigid",
    "angular_velocity",
    "stroke_plane_loads",
    "project",
    "RigidCase",
    "simulate_case",
]


def _chain(factors):
    """Value, first and second time derivative of a product of matrices, each given as
    (R, dR/dt, d2R/dt2) over time (n_t, 3, 3)."""
    M, dM, ddM = factors[0]
    for R, dR, ddR in factors[1:]:
        M, dM, ddM = M @ R, dM @ R + M @ dR, ddM @ R + 2.0 * dM @ dR + M @ ddR
    return M, dM, ddM


def _angle_factor(axis, sign, value, d1, d2):
    R, dR, ddR = rotation_factors(axis, sign * value)
    return (
        R,
        sign * d1[:, None, None] * dR,
        sign * d2[:, None, None] * dR + (d1**2)[:, None, None] * ddR,
    )


_SERIES = (FourierSeries, PeriodicTable)


@dataclass(frozen=True)
class WingAngleMotion:
    """A rigid wing moved by FLUSI's three angles about its pivot on a tethered body.

    Parameters
    ----------
    phi, alpha, theta : series with ``evaluate(t, f) -> (value, d/dt, d2/dt2)`` [rad]
        Positional (stroke), feathering and deviation (elevation) angles.
    side : "right" or "left"
    stroke_plane : float
        eta, stroke-plane angle [rad] (FLUSI ``eta0``).
    body_attitude : (psi, beta, gamma)
        Constant body roll, pitch, yaw [rad] (FLUSI ``yawpitchroll_0`` lists yaw, pitch, roll).
    pivot : (3,)
        Pivot position in the body frame [m].
    free_stream : (3,)
        Velocity of the air in the global frame [m/s] (WABBIT ``u_mean_set``; zero in hover).
    """

    phi: object
    alpha: object
    theta: object
    side: str = "right"
    stroke_plane: float = 0.0
    body_attitude: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.0)
    free_stream: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if self.side not in ("right", "left"):
            raise KinematicsError(f"side must be 'right' or 'left', got {self.side!r}")
        for name in ("phi", "alpha", "theta"):
            if not hasattr(getattr(self, name), "evaluate"):
                raise KinematicsError(
                    f"{name} must be a series with evaluate(t, f), such as "
                    "FourierSeries or PeriodicTable"
                )
        for name in ("body_attitude", "pivot", "free_stream"):
            v = real_array(getattr(self, name), name, KinematicsError)
            if v.shape != (3,):
                raise KinematicsError(f"{name} must have 3 components, got {v.shape}")
            object.__setattr__(self, name, tuple(v.tolist()))
        object.__setattr__(
            self,
            "stroke_plane",
            float(real_array([self.stroke_plane], "stroke_plane", KinematicsError)[0]),
        )
        for name in ("phi", "alpha", "theta"):
            check_angle_range(getattr(self, name), f"wing angle {name}")

    def body_matrix(self):
        """M_body = Rx(psi) Ry(beta) Rz(gamma) (global -> body, passive)."""
        psi, beta, gamma = self.body_attitude
        return rot_x(psi) @ rot_y(beta) @ rot_z(gamma)

    def angles(self, t, frequency):
        return {
            name: getattr(self, name).evaluate(t, frequency) for name in ("phi", "alpha", "theta")
        }

    def rotation(self, t, frequency):
        """Body -> wing rotation M(t) and its first two time derivatives, (n_t, 3, 3) each."""
        t = np.asarray(t, dtype=float)
        ang = self.angles(t, frequency)
        n = t.size
        sign = -1.0 if self.side == "right" else 1.0
        stroke = stroke_plane_matrix(self.stroke_plane, self.side)
        const = (np.broadcast_to(stroke, (n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3)))
        return _chain(
            [
                _angle_factor("y", sign, *ang["alpha"]),
                _angle_factor("z", 1.0, *ang["theta"]),
                _angle_factor("x", sign, *ang["phi"]),
                const,
            ]
        )

    def free_stream_body(self):
        return self.body_matrix() @ np.asarray(self.free_stream)

    def stroke_normal(self):
        """Unit normal of the stroke plane in the body frame: x of FLUSI's stroke frame (the
        positional angle phi turns the span about it)."""
        return stroke_plane_matrix(self.stroke_plane, self.side)[0]

    def stroke_amplitude(self, frequency, n=4096):
        """Peak-to-peak positional angle Phi [rad] over one cycle."""
        phi = self.phi.evaluate(np.arange(n) / (n * frequency), frequency)[0]
        return float(phi.max() - phi.min())


@dataclass(frozen=True)
class HoverMotion:
    """The paper's kinematics (section 2.1) as a rigid-body motion of the root section.

    Wing axes in the body frame (:func:`ubet.frames.hover_rotation`): x_w = z (up, toward the
    leading edge of the root section whose theta_r = 90 deg), y_w = e_xi = (cos psi, sin psi, 0),
    z_w = e_eta. The spanwise rotation angle enters as the twist delta = theta_r(r, t) - 90 deg
    (:meth:`twist`, :func:`ubet.sections.hover_twist`).
    """

    kinematics: Kinematics
    free_stream: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def body_matrix(self):
        return np.eye(3)

    def free_stream_body(self):
        return np.asarray(self.free_stream, dtype=float)

    def rotation(self, t, frequency):
        psi, d1, d2 = self.kinematics.psi.evaluate(np.asarray(t, dtype=float), frequency)
        return tuple(stack_rows(R) for R in hover_rotation(psi, d1, d2))

    def stroke_amplitude(self, frequency):
        return self.kinematics.flapping_amplitude(frequency)

    def stroke_normal(self):
        return np.array([0.0, 0.0, 1.0])

    def twist(self, t, frequency, r_over_R):
        return hover_twist(self.kinematics.evaluate(t, frequency, r_over_R))


@dataclass(frozen=True, eq=False)
class RigidSections:
    """The part of :func:`simulate_rigid` that the coefficients do not change, for one motion,
    wing, frequency, time grid, span division and twist (:func:`prepare_rigid` builds it):
    computed once, it serves every coefficient set (:func:`rigid_loads`), e.g. the unit
    responses of a calibration, one forward run per linear term.

    ``t`` [s] (a read-only copy); ``elements`` the span elements; ``rotation`` the body -> wing
    rotation and its two time derivatives, (n_t, 3, 3) each; ``twist`` the resolved
    :class:`Twist` or None; ``twist_argument`` the ``twist`` it was prepared with;
    ``free_stream_body`` the air velocity in the body frame (3,); ``body_matrix`` global ->
    body; ``amplitude`` the stroke amplitude Phi [rad]; ``sk`` the section kinematics
    (:func:`ubet.sections.section_kinematics`), about 17 arrays (n_span, n_t), with the
    impulse of a start from rest at ``start`` [s] in its accelerations when that is given
    (:func:`ubet.sections.started_from_rest`, over ``start_duration`` wingbeats); the
    fluid's kinematic ``viscosity`` [m^2/s] for the skin friction (None: not given). The
    functions that use it only read it.
    """

    motion: object
    wing: WingGeometry
    frequency: float
    t: np.ndarray
    elements: SpanElements
    rotation: tuple
    twist: Twist | None
    twist_argument: object
    free_stream_body: np.ndarray
    body_matrix: np.ndarray
    amplitude: float
    sk: dict
    start: float | None = None
    start_duration: float = START_DURATION
    viscosity: float | None = None

    @property
    def span(self) -> float:
        """The wing length R [m]."""
        return self.wing.span

    @property
    def still_air(self) -> bool:
        """No free stream: the default of ``induced_velocity`` (Eq. (1)-(2) on)."""
        return bool(np.all(self.free_stream_body == 0))

    def lag(self, tau):
        """The lag of the delays (:func:`ubet.sections.time_lag`) on these times, with the
        start from rest."""
        return time_lag(self.t, self.frequency, tau, self.start)

    def check(
        self,
        motion,
        wing,
        frequency,
        t,
        n_time,
        n_span,
        twist,
        start=None,
        start_duration=None,
        viscosity=None,
    ):
        """Raise :class:`UBETError` unless these :func:`simulate_rigid` arguments are the ones
        the sections were prepared with (the same motion, wing and twist objects, equal
        frequency, times, span division and start)."""
        if t is None:
            t = np.arange(n_time) / (n_time * frequency)
        same = {
            "motion": motion is self.motion,
            "wing": wing is self.wing,
            "frequency": frequency == self.frequency,
            "times t": np.shape(t) == self.t.shape and bool(np.all(t == self.t)),
            "n_span": n_span == self.elements.r.size,
            "twist": twist is None or twist is self.twist_argument,
            "start": start == self.start
            and (start is None or start_duration in (None, self.start_duration)),
            "viscosity": viscosity in (None, self.viscosity),
        }
        differ = [k for k, v in same.items() if not v]
        if differ:
            raise UBETError(
                f"sections were prepared with another {', '.join(differ)}; prepare "
                "them (ubet.rigid.prepare_rigid) from the arguments of this "
                "simulation"
            )


def prepare_rigid(
    motion,
    wing: WingGeometry,
    frequency: float,
    t=None,
    n_time: int = 1000,
    n_span: int = 100,
    twist=None,
    start=None,
    start_duration: float = START_DURATION,
    viscosity=None,
) -> RigidSections:
    """The coefficient-free part of :func:`simulate_rigid` with these arguments (same meaning),
    to pass to it (``sections=``) or to :func:`rigid_loads` for many coefficient sets."""
    f, t, el, (M, dM, ddM), resolved, u_inf, amplitude = _rigid_motion(
        motion, wing, frequency, t, n_time, n_span, twist
    )
    sk = section_kinematics(M, dM, ddM, el.r, el.chord, el.x_f, u_inf, resolved)
    if start is not None:
        start = real(start, "start time [s]", UBETError)
        duration = positive(start_duration, "start_duration [wingbeats]", UBETError)
        _, _, _, rot0, twist0, _, _ = _rigid_motion(
            motion, wing, frequency, [start], n_time, n_span, twist
        )
        if twist0 is not None and np.shape(twist0.delta)[-1] != 1:
            raise UBETError(
                "a start from rest needs the twist as a function (t, f, r_over_R) -> Twist, "
                "to take it at the start; got one on the time grid only"
            )
        M0, dM0, ddM0 = rot0
        sk0 = section_kinematics(M0, dM0, ddM0, el.r, el.chord, el.x_f, u_inf, twist0)
        sk = started_from_rest(sk, sk0, el.chord, el.x_f, t - start, duration / f)
    if viscosity is not None:
        viscosity = positive(viscosity, "kinematic viscosity nu [m^2/s]", UBETError)
    return RigidSections(
        motion,
        wing,
        f,
        t,
        el,
        (M, dM, ddM),
        resolved,
        twist,
        u_inf,
        np.asarray(motion.body_matrix(), dtype=float),
        amplitude,
        sk,
        start,
        start_duration,
        viscosity,
    )


def _rigid_motion(motion, wing, frequency, t, n_time, n_span, twist):
    """Frequency, times (read-only), span elements, rotation, resolved twist, free stream in
    the body frame and stroke amplitude of :func:`prepare_rigid`'s arguments."""
    f = positive(frequency, "flapping frequency f [Hz]", UBETError)
    t = np.arange(n_time) / (n_time * f) if t is None else np.array(real_array(t, "times t [s]"))
    t.flags.writeable = False
    el = wing.elements(n_span)
    M, dM, ddM = motion.rotation(t, f)
    resolved = motion.twist if twist is None and hasattr(motion, "twist") else twist
    if callable(resolved):
        resolved = resolved(t, f, el.r / wing.span)
    u_inf = np.asarray(motion.free_stream_body(), dtype=float)
    amplitude = require_flapping(motion.stroke_amplitude(f))
    return f, t, el, (M, dM, ddM), resolved, u_inf, amplitude


@dataclass(frozen=True, eq=False)
class RigidBatch:
    """Many rigid-wing cases (:class:`RigidCase`) of one discretisation, stacked on a leading
    axis of cases as in :mod:`ubet.sections`, with their kinematics computed once
    (:func:`prepare_rigid_batch`): each case's rotation, span elements and stroke amplitude
    from the same function as :func:`prepare_rigid`, the section kinematics of all in one
    vectorised call. :func:`rigid_loads` takes it in place of :class:`RigidSections` (arrays
    then (component, n_cases, time[, axis])); each case's loads are those of its own
    :func:`simulate_case` (to rounding: tested to 1e-12)."""

    cases: tuple
    elements: SpanElements  # r, chord, x_f (n_cases, n_span); dr (n_cases, 1, 1)
    span: np.ndarray  # (n_cases, 1, 1)
    rotation: tuple  # M, dM, ddM (n_cases, 1, n_t, 3, 3)
    twist: None
    free_stream_body: np.ndarray  # (3,), the same for every case
    body_matrix: np.ndarray  # (n_cases, 3, 3)
    amplitude: np.ndarray  # (n_cases, 1, 1)
    sk: dict
    viscosity: np.ndarray | None = None  # (n_cases, 1, 1); None where a case gives none

    @property
    def still_air(self) -> bool:
        return bool(np.all(self.free_stream_body == 0))

    def lag(self, tau):
        """The lag of the delays (:func:`ubet.sections.time_lag`) on the cases' grid (each
        its wingbeat, of the same n_time: one lag for all)."""
        first = self.cases[0]
        return time_lag(first.times(), first.frequency, tau)

    def cycle_means(self, channels, coefficients=None, induced_velocity=None) -> dict:
        """``{channel: (n_cases,)}``: cycle means of the total loads (:func:`rigid_channel`).
        ``coefficients``, ``induced_velocity``: default the cases' (the same for all)."""
        first = self.cases[0]
        co = first.coefficients if coefficients is None else coefficients
        iv = first.induced_velocity if induced_velocity is None else induced_velocity
        rho = np.array([c.density for c in self.cases], dtype=float)[:, None, None]
        loads = _rigid_loads(self, rho, co, iv, total_only=True)
        return {ch: rigid_channel(loads, ch).mean(axis=-1) for ch in channels}


def prepare_rigid_batch(cases) -> RigidBatch:
    """The kinematics of many rigid-wing cases at once (:class:`RigidBatch`), each on its
    wingbeat ``case.cycle``. They must share the discretisation, coefficients, induced-velocity
    switch and free stream, and have no twist."""
    cases = tuple(cases)
    if not cases:
        raise UBETError("a batch of rigid-wing cases needs at least one case")
    first = cases[0]
    parts: list[tuple] = []
    for c in cases:
        if (c.n_time, c.n_span, c.coefficients, c.induced_velocity) != (
            first.n_time,
            first.n_span,
            first.coefficients,
            first.induced_velocity,
        ):
            raise UBETError(
                f"case {c.name!r} differs from {first.name!r} in its discretisation, "
                "coefficients or induced_velocity; a batch needs them equal"
            )
        p = _rigid_motion(c.motion, c.wing, c.frequency, c.times(), c.n_time, c.n_span, None)
        if p[4] is not None or not np.array_equal(p[5], parts[0][5] if parts else p[5]):
            raise UBETError(
                f"case {c.name!r}: a batch of rigid-wing cases needs untwisted wings and one "
                "free stream"
            )
        parts.append(p)
    el = SpanElements(
        r=np.stack([p[2].r for p in parts]),
        dr=np.array([p[2].dr for p in parts])[:, None, None],
        chord=np.stack([p[2].chord for p in parts]),
        x_f=np.stack([p[2].x_f for p in parts]),
    )
    M, dM, ddM = (np.stack([p[3][i] for p in parts])[:, None] for i in range(3))
    u_inf = parts[0][5]
    sk = section_kinematics(M, dM, ddM, el.r, el.chord, el.x_f, u_inf, None)
    return RigidBatch(
        cases,
        el,
        np.array([c.wing.span for c in cases], dtype=float)[:, None, None],
        (M, dM, ddM),
        None,
        u_inf,
        np.stack([np.asarray(c.motion.body_matrix(), dtype=float) for c in cases]),
        np.array([p[6] for p in parts], dtype=float)[:, None, None],
        sk,
        per_case_viscosity([c.viscosity for c in cases]),
    )


def rigid_channel(loads, channel):
    """The total of a rigid-wing channel over time from the arrays of :func:`rigid_loads`:
    ``Fx``, ``Fy``, ``Fz`` (global force), ``Mx``, ``My``, ``Mz`` (global moment about the
    pivot), ``M_xi`` (about the span axis) or ``P`` (aerodynamic power)."""
    if channel == "M_xi":
        return loads["M_xi"][0]
    if channel == "P":
        return loads["P_aero"][0]
    var = "F_global" if channel[0] == "F" else "M_global"
    return loads[var][0, ..., "xyz".index(channel[1].lower())]


def rigid_loads(
    sections: RigidSections,
    density: float = 1.225,
    coefficients: Coefficients | None = None,
    induced_velocity: bool | None = None,
) -> dict:
    """The loads of :func:`simulate_rigid` as arrays, without the Dataset: ``F_body``,
    ``M_body``, ``F_global``, ``M_global``, ``F_wing`` (component, time, axis) and ``M_xi``,
    ``P_aero`` (component, time), components ``("total", *COMPONENTS)``; the same values and
    units as the Dataset's variables of those names. ``induced_velocity`` None: on in still
    air (:attr:`RigidSections.still_air`)."""
    rho = positive(density, "density rho [kg/m^3]", UBETError)
    return _rigid_loads(sections, rho, coefficients, induced_velocity)


def _rigid_loads(sections, rho, coefficients, induced_velocity, total_only=False):
    """:func:`rigid_loads` of :class:`RigidSections` or a :class:`RigidBatch` (``rho`` then
    (n_cases, 1, 1)), the density already checked; ``total_only``: the total alone
    (component axis of length 1, :func:`ubet.sections.motion_loads`)."""
    co = coefficients or Coefficients()
    if induced_velocity is None:
        induced_velocity = sections.still_air
    M, dM, ddM = sections.rotation
    loads, _ = motion_loads(
        M,
        dM,
        ddM,
        sections.elements,
        sections.span,
        sections.free_stream_body,
        sections.twist,
        sections.amplitude,
        rho,
        co,
        induced_velocity,
        sk=sections.sk,
        total_only=total_only,
        viscosity=sections.viscosity,
        lag=sections.lag,
    )

    def stacked(key, vector=True):
        """(component, time[, axis]) with the total first (alone with ``total_only``)."""
        comps = ("total",) if total_only else COMPONENTS
        per = [np.stack(loads[c][key], -1) if vector else loads[c][key] for c in comps]
        return np.array(per if total_only else [np.sum(per, 0), *per])

    F_b, M_b = stacked("F"), stacked("M")
    Mg = np.swapaxes(sections.body_matrix, -1, -2)  # body -> global (per case in a batch)
    return {
        "F_body": F_b,
        "M_body": M_b,
        "F_global": F_b @ np.swapaxes(Mg, -1, -2),
        "M_global": M_b @ np.swapaxes(Mg, -1, -2),
        "F_wing": stacked("F_wing"),
        "M_xi": stacked("M_xi", False),
        "P_aero": stacked("P", False),
    }


def simulate_rigid(
    motion,
    wing: WingGeometry,
    frequency: float,
    density: float = 1.225,
    coefficients: Coefficients | None = None,
    t=None,
    n_time: int = 1000,
    n_span: int = 100,
    induced_velocity: bool | None = None,
    twist=None,
    name: str = "rigid",
    sections: RigidSections | None = None,
    start=None,
    start_duration: float = START_DURATION,
    viscosity=None,
) -> xr.Dataset:
    """Loads of a rigid (optionally twisted) wing under ``motion`` at times ``t`` [s]
    (default: ``n_time`` steps of one cycle).

    ``induced_velocity`` None: Eq. (1)-(2) on when there is no free stream (hover, where its
    momentum balance applies), off otherwise. ``twist``: a :class:`Twist` or a callable
    ``(t, f, r_over_R) -> Twist``; a :class:`HoverMotion` brings its own. ``sections``: the
    kinematics of these arguments prepared once (:func:`prepare_rigid`), e.g. for many
    coefficient sets; None prepares them here (the same results either way). ``start``: the
    time [s] at which the wing started from rest (a CFD run's t = 0), whose added-mass impulse
    then enters over ``start_duration`` wingbeats (:func:`ubet.sections.started_from_rest`);
    None (default): the motion has always been going. ``viscosity``: the fluid's kinematic
    viscosity nu [m^2/s], which the skin friction needs (``coefficients.skin_friction``;
    None: not given, and that term must be 0).

    Returns a Dataset on (component, axis, time): ``F_body``, ``M_body`` (about the pivot),
    ``F_global``, ``M_global``, ``F_wing``, ``M_xi`` (about the span axis), plus
    ``F_body_plus``/``F_global_plus`` = F / (rho/2 U^2 S), U = 2 Phi r2 f.
    """
    f = positive(frequency, "flapping frequency f [Hz]", UBETError)
    rho = positive(density, "density rho [kg/m^3]", UBETError)
    if sections is None:
        sections = prepare_rigid(
            motion, wing, f, t, n_time, n_span, twist, start, start_duration, viscosity
        )
    else:
        sections.check(
            motion,
            wing,
            f,
            None if t is None else real_array(t, "times t [s]"),
            n_time,
            n_span,
            twist,
            start,
            start_duration,
            viscosity,
        )
    if induced_velocity is None:
        induced_velocity = sections.still_air
    out = rigid_loads(sections, rho, coefficients, induced_velocity)
    t, el, sk, amplitude = sections.t, sections.elements, sections.sk, sections.amplitude
    M, dM, _ = sections.rotation
    F_b, F_g = out["F_body"], out["F_global"]
    U = reference_velocity(amplitude, wing.r2, f)
    q = reference_force(rho, U, wing.area)
    dims = ("component", "time", "axis")
    data = {
        "F_body": (dims, F_b, {"units": "N", "long_name": "force on the wing, body frame"}),
        "M_body": (
            dims,
            out["M_body"],
            {"units": "N m", "long_name": "moment about the pivot, body frame"},
        ),
        "F_global": (dims, F_g, {"units": "N", "long_name": "force, global frame"}),
        "M_global": (
            dims,
            out["M_global"],
            {"units": "N m", "long_name": "moment about the pivot, global"},
        ),
        "F_wing": (
            dims,
            out["F_wing"],
            {"units": "N", "long_name": "force, wing frame (x_w leading edge, y_w span)"},
        ),
        "M_xi": (
            ("component", "time"),
            out["M_xi"],
            {"units": "N m", "long_name": "moment about the span (feather) axis +y_w"},
        ),
        "P_aero": (
            ("component", "time"),
            out["P_aero"],
            {
                "units": "W",
                "long_name": "aerodynamic power, -sum of load . "
                "velocity (= -omega . M_pivot for an "
                "untwisted wing)",
            },
        ),
        "omega_body": (
            ("time", "axis"),
            angular_velocity(M, dM),
            {
                "units": "rad s-1",
                "long_name": "wing angular velocity relative to the body, body frame",
            },
        ),
        "F_body_plus": (dims, F_b / q, {"units": "1", "long_name": "2 F / (rho U^2 S)"}),
        "F_global_plus": (dims, F_g / q, {"units": "1", "long_name": "2 F / (rho U^2 S)"}),
        # copies: the Dataset must not share memory with the prepared sections
        "aoa_r2": (
            "time",
            _at_r2(sk["theta"], el.r, wing.r2).copy(),
            {"units": "rad", "long_name": "geometric AoA at r2"},
        ),
        "v_t_r2": ("time", _at_r2(sk["v_t"], el.r, wing.r2).copy(), {"units": "m s-1"}),
    }
    return xr.Dataset(
        data,
        coords={
            "time": ("time", t.copy(), {"units": "s"}),
            "t_over_T": ("time", t * f),
            "component": ["total", *COMPONENTS],
            "axis": ["x", "y", "z"],
        },
        attrs={
            "case": name,
            "frequency_Hz": f,
            "density_kg_m3": rho,
            **({} if sections.viscosity is None else {"viscosity_m2_s": sections.viscosity}),
            "U_m_s": U,
            "area_m2": wing.area,
            "mean_chord_m": wing.mean_chord,
            "r2_m": wing.r2,
            "stroke_amplitude_rad": amplitude,
            "induced_velocity": int(induced_velocity),
            "model": "UBET, general rigid-wing kinematics (FLUSI convention)",
        },
    )


def project(vectors_global, motion, t, frequency, frame):
    """Global-frame vectors (n_t, 3) in the ``body``, ``stroke`` or ``wing`` frame."""
    v = np.asarray(vectors_global, float)
    body = v @ motion.body_matrix().T
    if frame == "body":
        return body
    if frame == "wing":
        M, _, _ = motion.rotation(np.asarray(t, float), frequency)
        return np.einsum("tij,tj->ti", M, body)
    if frame == "stroke":
        if not hasattr(motion, "stroke_plane"):
            return body
        return body @ stroke_plane_matrix(motion.stroke_plane, motion.side).T
    raise UBETError(f"frame must be 'body', 'stroke' or 'wing', got {frame!r}")


def angular_velocity(M, dM):
    """Angular velocity (n_t, 3) in the body frame of a passive rotation ``x_wing = M x_body``:
    a wing-fixed vector has ``x_body' = M'^T M x_body``, so ``[omega]x = M'^T M``."""
    W = np.swapaxes(dM, 1, 2) @ M
    return np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)


def _at_r2(values, r, r2):
    i = int(np.argmin(np.abs(r - r2)))
    return values[i]


@dataclass(frozen=True)
class RigidCase:
    """Everything one rigid-wing simulation needs (a case file with a ``[motion]`` section).

    ``induced_velocity`` None keeps :func:`simulate_rigid`'s default (on without free stream);
    ``cycle`` k simulates the wingbeat t = (k + i/n_time)/f, i = 0..n_time-1 (it matters for
    angles logged over time, :class:`~ubet.kinematics.LoggedSeries`). ``viscosity``: the
    fluid's kinematic viscosity [m^2/s] (None: not given; the skin friction needs it).
    ``provenance`` names the files read.
    """

    motion: WingAngleMotion
    wing: WingGeometry
    frequency: float
    density: float = 1.225
    coefficients: Coefficients = field(default_factory=Coefficients)
    n_time: int = 1000
    n_span: int = 100
    induced_velocity: bool | None = None
    cycle: int = 0
    viscosity: float | None = None
    name: str = "rigid"
    description: str = ""
    source: str = ""
    provenance: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        cond = Conditions(self.frequency, self.density)
        Discretisation(self.n_time, self.n_span)
        object.__setattr__(self, "frequency", cond.frequency)
        object.__setattr__(self, "density", cond.density)
        if (
            isinstance(self.cycle, bool)
            or not isinstance(self.cycle, (int, np.integer))
            or self.cycle < 0
        ):
            raise UBETError(
                f"cycle must be an integer >= 0 (the wingbeat simulated), got {self.cycle!r}"
            )
        if self.viscosity is not None:
            nu = positive(self.viscosity, "kinematic viscosity nu [m^2/s]", UBETError)
            object.__setattr__(self, "viscosity", nu)
        if self.induced_velocity not in (None, True, False):
            raise UBETError(
                f"induced_velocity must be None, True or False, got {self.induced_velocity!r}"
            )

    def times(self) -> np.ndarray:
        """t = (cycle + i/n_time)/f [s], i = 0..n_time-1."""
        return (self.cycle + np.arange(self.n_time) / self.n_time) / self.frequency


def simulate_case(case: RigidCase) -> xr.Dataset:
    """:func:`simulate_rigid` on wingbeat ``case.cycle`` of ``case``, with the three wing
    angles ``phi``, ``alpha``, ``theta`` [rad] and the case's description, source and
    provenance (JSON) added."""
    t, f = case.times(), case.frequency
    ds = simulate_rigid(
        case.motion,
        case.wing,
        f,
        case.density,
        case.coefficients,
        t=t,
        n_span=case.n_span,
        induced_velocity=case.induced_velocity,
        name=case.name,
        viscosity=case.viscosity,
    )
    long = {
        "phi": "positional (stroke) angle",
        "alpha": "feathering angle",
        "theta": "deviation angle",
    }
    for key, (value, _, _) in case.motion.angles(t, f).items():
        ds[key] = ("time", value, {"units": "rad", "long_name": long[key] + " (FLUSI)"})
    ds.attrs.update(
        {
            "description": case.description,
            "source": case.source,
            "side": case.motion.side,
            "cycle": int(case.cycle),
            "n_time": case.n_time,
            "n_span": case.n_span,
            "provenance": json.dumps(case.provenance),
        }
    )
    return ds
