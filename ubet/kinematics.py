"""Wing kinematics of the paper's section 2.1: flapping angle psi(t), rotation angles theta_r(r, t).

Angles are radians inside; constructors named ``*_deg`` take degrees. Time enters through the
phase ``tau = t f`` so that a history given against t/T keeps its shape at any frequency.

Frame (Fig. 1 of the paper, left wing): body axes x to the left, y backward, z up along the
flapping axis. The feather axis xi makes the flapping angle psi with x (psi > 0 backward), eta is
normal to xi in the stroke plane (``e_eta = d e_xi / d psi``), zeta is parallel to z. A wing section
is a line from the leading edge at the rotation angle theta_r from the eta axis, its chord pointing
along ``-cos(theta_r) e_eta - sin(theta_r) e_zeta``. The wing moves along +eta (upstroke) when
``dpsi/dt > 0``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import KinematicsError, real, real_array

__all__ = [
    "FourierSeries",
    "PeriodicTable",
    "LoggedSeries",
    "Kinematics",
    "KinematicState",
    "check_angle_range",
]

#: plausibility bounds of a wing angle [deg]: its amplitude (half the peak-to-peak range over a
#: wingbeat) and its values; beyond them the input is a typo or radians given as degrees
MAX_AMPLITUDE_DEG = 180.0
MAX_ANGLE_DEG = 360.0


@dataclass(frozen=True)
class FourierSeries:
    """``x(tau) = a0 + sum_i a_i sin(2 pi i tau) + b_i cos(2 pi i tau)``, tau = t f [rad].

    Any order; ``a`` and ``b`` hold the coefficients of harmonics 1..n (equal length).
    """

    a0: float
    a: tuple[float, ...]
    b: tuple[float, ...]

    def __post_init__(self):
        object.__setattr__(self, "a0", real(self.a0, "Fourier a0", KinematicsError))
        a = real_array(self.a, "Fourier coefficients a (sin)", KinematicsError)
        b = real_array(self.b, "Fourier coefficients b (cos)", KinematicsError)
        if a.size != b.size:
            raise KinematicsError(
                f"Fourier series needs as many sine as cosine coefficients; got {a.size} a_i and "
                f"{b.size} b_i (pad the shorter list with zeros)"
            )
        object.__setattr__(self, "a", tuple(a.tolist()))
        object.__setattr__(self, "b", tuple(b.tolist()))

    @classmethod
    def from_degrees(cls, a0, a=(), b=()):
        """Coefficients in degrees (the paper's form) -> series in radians."""
        s = cls(a0, a, b)
        return cls(np.radians(s.a0), tuple(np.radians(s.a)), tuple(np.radians(s.b)))

    def evaluate(self, t, frequency):
        """Value [rad], first [rad/s] and second [rad/s^2] time derivatives at times t [s]."""
        t = np.asarray(t, dtype=float)
        value = np.full(t.shape, self.a0)
        d1 = np.zeros(t.shape)
        d2 = np.zeros(t.shape)
        for i, (ai, bi) in enumerate(zip(self.a, self.b), start=1):
            w = 2.0 * np.pi * i * frequency
            s, c = np.sin(w * t), np.cos(w * t)
            value += ai * s + bi * c
            d1 += w * (ai * c - bi * s)
            d2 -= w * w * (ai * s + bi * c)
        return value, d1, d2


@dataclass(frozen=True)
class PeriodicTable:
    """A periodic time table over one period: ``tau = t/T`` from 0 to 1 inclusive, values [rad].

    Interpolated by a periodic cubic spline (continuous second derivative), so derivatives up to
    second order exist. The first and last value must be equal (periodicity).
    """

    tau: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        tau = real_array(self.tau, "time table t/T", KinematicsError)
        v = real_array(self.values, "time table values", KinematicsError)
        if tau.size != v.size:
            raise KinematicsError(
                f"time table has {tau.size} times but {v.size} values; they must match"
            )
        if tau.size < 4:
            raise KinematicsError(f"time table needs at least 4 points, got {tau.size}")
        if np.any(np.diff(tau) <= 0):
            k = int(np.argmax(np.diff(tau) <= 0))
            raise KinematicsError(
                f"time table t/T must be strictly increasing; t/T[{k + 1}] = "
                f"{float(tau[k + 1]):g} follows {float(tau[k]):g}"
            )
        if abs(tau[0]) > 1e-9 or abs(tau[-1] - 1.0) > 1e-9:
            raise KinematicsError(
                "time table must cover exactly one period, t/T from 0 to 1; got "
                f"{float(tau[0]):g} to {float(tau[-1]):g}"
            )
        scale = max(1.0, float(np.max(np.abs(v))))
        if abs(v[-1] - v[0]) > 1e-9 * scale:
            raise KinematicsError(
                f"time table is not periodic: value at t/T=1 ({float(v[-1]):g} rad = "
                f"{float(np.degrees(v[-1])):g} deg) differs from the value at t/T=0 "
                f"({float(v[0]):g} rad = {float(np.degrees(v[0])):g} deg); repeat the first "
                "value at the end"
            )
        v = v.copy()
        v[-1] = v[0]
        object.__setattr__(self, "tau", tuple(tau.tolist()))
        object.__setattr__(self, "values", tuple(v.tolist()))

    @classmethod
    def from_degrees(cls, tau, values_deg):
        return cls(
            tau, tuple(np.radians(real_array(values_deg, "time table values", KinematicsError)))
        )

    def evaluate(self, t, frequency):
        """Value [rad], first [rad/s] and second [rad/s^2] time derivatives at times t [s]."""
        spline = CubicSpline(self.tau, self.values, bc_type="periodic")
        tau = np.mod(np.asarray(t, dtype=float) * frequency, 1.0)
        return spline(tau), spline(tau, 1) * frequency, spline(tau, 2) * frequency**2


@dataclass(frozen=True, eq=False)
class LoggedSeries:
    """An angle logged over time (e.g. a solver's ``kinematics.t``), not necessarily periodic:
    a cubic spline through the samples ``t`` [s] and ``values`` [rad] with its first two
    derivatives. ``evaluate(t, frequency)`` like :class:`FourierSeries`; ``frequency`` is not
    used (the times are absolute). Times more than two sample intervals outside the log are
    an error (closer ones are extrapolated by the end polynomials)."""

    t: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        t = real_array(self.t, "logged times", KinematicsError)
        v = real_array(self.values, "logged angles", KinematicsError)
        if t.ndim != 1 or t.shape != v.shape or t.size < 4:
            raise KinematicsError(
                f"a logged angle needs as many times as values, at least 4; "
                f"got {t.size} times and {v.size} values"
            )
        if np.any(np.diff(t) <= 0):
            raise KinematicsError("logged times must be strictly increasing")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "_spline", CubicSpline(t, v))

    def evaluate(self, t, frequency=None):
        t = np.asarray(t, dtype=float)
        tol = 2.0 * float(np.max(np.diff(self.t)))
        if t.size and (t.min() < self.t[0] - tol or t.max() > self.t[-1] + tol):
            raise KinematicsError(
                f"times {t.min():g} .. {t.max():g} reach outside the logged "
                f"angles ({self.t[0]:g} .. {self.t[-1]:g})"
            )
        s = self._spline
        return s(t), s(t, 1), s(t, 2)


def check_angle_range(series, name: str, error=KinematicsError, n: int = 512) -> None:
    """Raise ``error`` if the angle ``series`` [rad] (anything with ``evaluate(t, f)``, or a
    :class:`LoggedSeries` over its samples) swings by more than +-:data:`MAX_AMPLITUDE_DEG`
    or reaches beyond +-:data:`MAX_ANGLE_DEG` over a wingbeat."""
    if isinstance(series, FourierSeries):
        # |x - a0| <= sum_i |(a_i, b_i)|: where that bound keeps the series within both limits
        # the sampled check below would pass, so it is not needed (a sweep checks many series)
        bound = float(np.degrees(np.sum(np.hypot(series.a, series.b))))
        centre = abs(float(np.degrees(series.a0)))
        if bound <= MAX_AMPLITUDE_DEG and centre + bound <= MAX_ANGLE_DEG:
            return
    if isinstance(series, LoggedSeries):
        v = np.asarray(series.values)
    else:
        with np.errstate(all="ignore"):
            v = np.asarray(series.evaluate(np.arange(n) / n, 1.0)[0], dtype=float)
    deg = np.degrees(v)
    if not np.all(np.isfinite(deg)):
        raise error(f"{name} overflows (its coefficients are too large for double precision)")
    amplitude = 0.5 * float(deg.max() - deg.min())
    if amplitude > MAX_AMPLITUDE_DEG:
        raise error(
            f"{name} has an amplitude of {amplitude:.4g} deg (half its range "
            f"{deg.min():.4g} .. {deg.max():.4g} deg); at most {MAX_AMPLITUDE_DEG:g} deg "
            "is plausible (angles in case files are in degrees)"
        )
    peak = float(np.max(np.abs(deg)))
    if peak > MAX_ANGLE_DEG:
        raise error(
            f"{name} reaches {peak:.4g} deg; angles beyond +-{MAX_ANGLE_DEG:g} deg are "
            "not plausible (angles in case files are in degrees)"
        )


@dataclass(frozen=True)
class KinematicState:
    """Angles and rates on a time grid: psi (n_t,), theta_r (n_span, n_t), their derivatives."""

    t: np.ndarray
    psi: np.ndarray
    dpsi: np.ndarray
    ddpsi: np.ndarray
    theta_r: np.ndarray
    dtheta_r: np.ndarray
    ddtheta_r: np.ndarray
    theta_r_stations: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Kinematics:
    """Flapping angle and spanwise rotation angles of one wing (paper section 2.1).

    Parameters
    ----------
    psi : FourierSeries or PeriodicTable
        Flapping angle psi(t) [rad].
    stations : sequence of float
        Span stations r/R in (0, 1], strictly increasing, where theta_r is given.
    rotation : sequence of FourierSeries or PeriodicTable
        Rotation angle theta_r(t) [rad] at each station.
    root_rotation : float or None
        Rotation angle at the root r = 0 [rad] (the paper's mechanism: 90 deg, fixed). None for
        a wing whose root is not clamped: the root value is then extrapolated linearly from the
        two innermost stations (with one station the wing is untwisted, theta_r uniform).

    Across the span theta_r is a not-a-knot cubic spline through the root, the stations and, if
    the last station is inside the span, a tip value extrapolated linearly from the two outermost
    points, exactly as the paper describes.
    """

    psi: FourierSeries | PeriodicTable
    stations: tuple[float, ...]
    rotation: tuple[FourierSeries | PeriodicTable, ...]
    root_rotation: float | None = np.pi / 2

    def __post_init__(self):
        s = real_array(self.stations, "span stations r/R", KinematicsError)
        if s.size == 0:
            raise KinematicsError("at least one span station with a rotation angle is needed")
        if np.any(s <= 0) or np.any(s > 1):
            raise KinematicsError(
                f"span stations r/R must lie in (0, 1]; got {s.tolist()} (the root r/R = 0 is "
                "set by root_rotation)"
            )
        if np.any(np.diff(s) <= 0):
            raise KinematicsError(
                f"span stations r/R must be strictly increasing; got {s.tolist()}"
            )
        if len(self.rotation) != s.size:
            raise KinematicsError(
                f"{s.size} span stations but {len(self.rotation)} rotation-angle series; give one "
                "series per station"
            )
        for series in (self.psi, *self.rotation):
            if not isinstance(series, (FourierSeries, PeriodicTable)):
                raise KinematicsError(
                    f"angles must be FourierSeries or PeriodicTable, got {type(series).__name__}"
                )
        object.__setattr__(self, "stations", tuple(s.tolist()))
        object.__setattr__(self, "rotation", tuple(self.rotation))
        if self.root_rotation is not None:
            object.__setattr__(
                self,
                "root_rotation",
                real(self.root_rotation, "root rotation angle", KinematicsError),
            )
        check_angle_range(self.psi, "flapping angle psi")
        for s_i, series in zip(s, self.rotation):
            check_angle_range(series, f"rotation angle theta_r at r/R = {s_i:g}")
        if self.root_rotation is not None and abs(np.degrees(self.root_rotation)) > MAX_ANGLE_DEG:
            raise KinematicsError(
                f"root rotation angle {np.degrees(self.root_rotation):.4g} deg "
                f"is beyond +-{MAX_ANGLE_DEG:g} deg"
            )

    def flapping_amplitude(self, frequency: float = 1.0, n: int = 4096) -> float:
        """Psi_F = max(psi) - min(psi) over a cycle [rad] (peak to peak, as in U = 2 Psi_F r2 f)."""
        psi = self.psi.evaluate(np.arange(n) / (n * frequency), frequency)[0]
        return float(psi.max() - psi.min())

    def span_weights(self, r_over_R):
        """Linear map from station angles to theta_r at ``r_over_R``.

        Returns ``(w_root, W)`` with ``theta_r(r) = w_root * root_rotation + W @ theta_stations``
        (read-only arrays: remembered per stations, root and ``r_over_R``, which the many cases
        of a sweep share).
        """
        r = np.array(r_over_R, dtype=float)
        return _span_weights(self.stations, self.root_rotation is None, r.tobytes(), r.shape)

    def evaluate(self, t, frequency: float, r_over_R) -> KinematicState:
        """Angles and their first two time derivatives at times ``t`` [s] and span ``r_over_R``."""
        t = np.asarray(t, dtype=float)
        psi, dpsi, ddpsi = self.psi.evaluate(t, frequency)
        st = np.array([series.evaluate(t, frequency) for series in self.rotation])  # (n, 3, n_t)
        w_root, W = self.span_weights(r_over_R)
        root = 0.0 if self.root_rotation is None else self.root_rotation
        theta = w_root[:, None] * root + W @ st[:, 0]
        return KinematicState(
            t=t,
            psi=psi,
            dpsi=dpsi,
            ddpsi=ddpsi,
            theta_r=theta,
            dtheta_r=W @ st[:, 1],
            ddtheta_r=W @ st[:, 2],
            theta_r_stations=st[:, 0],
        )


@functools.lru_cache(maxsize=64)
def _span_weights(stations, free_root, r_bytes, r_shape):
    """:meth:`Kinematics.span_weights` of the stations, whether the root is free (no
    ``root_rotation``) and ``r_over_R`` (as bytes and shape, hashable)."""
    r_over_R = np.frombuffer(r_bytes, dtype=float).reshape(r_shape)
    s = np.asarray(stations)
    n = s.size
    # nodal values as a linear map E of [root, station_1..n]
    nodes = [0.0, *s]
    E = np.eye(n + 1)
    if free_root:  # root extrapolated from the innermost stations
        if n == 1:
            E[0] = E[1]
        else:
            p, q = s[0], s[1]
            E[0] = (q * E[1] - p * E[2]) / (q - p)
    if s[-1] < 1.0:
        if len(nodes) == 1 or (n == 1 and free_root):
            tip = E[-1]
        else:
            p, q = nodes[-2], nodes[-1]
            slope = (1.0 - q) / (q - p)
            tip = (1.0 + slope) * E[-1] - slope * E[-2]
        nodes.append(1.0)
        E = np.vstack([E, tip])
    nodes = np.asarray(nodes)
    if nodes.size == 2:  # two nodes: linear
        B = np.column_stack([np.interp(r_over_R, nodes, row) for row in np.eye(2)])
    else:
        B = CubicSpline(nodes, np.eye(nodes.size), bc_type="not-a-knot")(r_over_R)
    M = B @ E
    w_root, W = M[:, 0], M[:, 1:]
    w_root.flags.writeable = False
    W.flags.writeable = False
    return w_root, W
