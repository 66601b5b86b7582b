"""Reference data (CFD, measurements) as one standard object, :class:`TimeHistory`, and readers.

A :class:`TimeHistory` is a time axis, named 1-D channels with units, the frame the vectors are
given in and a provenance record. It is validated once, when built: finite values only, strictly
increasing time, equal lengths, units from the whitelist :data:`UNITS`. Every operation that
drops or changes samples (:meth:`~TimeHistory.cycle`, :meth:`~TimeHistory.drop_transient`,
:meth:`~TimeHistory.resample`) returns a new object and appends a sentence to
``provenance["trimmed"]``; nothing is dropped silently.

Units
-----
Unit strings are checked against :data:`UNITS`, an explicit whitelist: SI units (``s``, ``N``,
``N m`` or ``Nm``, ``m``, ``m/s``, ``rad``, ``deg``, ``rad/s``, ``rad/s^2``, ``kg/m^3``, ``W``),
pure numbers (``1``; ``-`` for normalised quantities and coefficients, as in ``L+ [-]``), body
weights (``m_body g``) and the non-dimensional units of WABBIT/FLUSI runs, which take the fluid
density rho, the wing length R and the wingbeat frequency f as 1: ``R`` (length), ``R f``
(velocity), ``rho R^4 f^2`` (force), ``rho R^5 f^2`` (moment), ``rho R^5 f^3`` (power), ``rad f``
and ``rad f^2`` (angular velocity and acceleration). A few udunits spellings are accepted and
rewritten (``rad s-1`` -> ``rad/s``, see :data:`UNIT_ALIASES`). Time is in ``s`` or in ``1/f``
(wingbeat periods, t/T; then ``frequency`` is 1).

Readers
-------
``read_csv`` (one header row, units in brackets: ``t [s], L [N], M_f [N m]``), ``read_netcdf``,
``read_outline_csv`` (wing outline table -> :class:`~ubet.geometry.WingGeometry`),
``read_robofly_csv`` (refdata section 2) and ``read_flapping_plate`` (refdata section 3).
WABBIT/FLUSI run folders are read by :mod:`ubet.wabbit`.
"""

from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from ..errors import CFDDataError
from ..geometry import WingGeometry

__all__ = [
    "TimeHistory",
    "UNITS",
    "UNIT_ALIASES",
    "TIME_UNITS",
    "FRAMES",
    "read_csv",
    "read_netcdf",
    "read_outline_csv",
    "read_robofly_csv",
    "read_flapping_plate",
]

UNITS = {
    "s": "second",
    "1": "dimensionless number",
    "-": "dimensionless, normalised quantity or coefficient (L+ [-], C_L [-])",
    "N": "newton",
    "N m": "newton metre",
    "Nm": "newton metre (same as 'N m')",
    "m": "metre",
    "m/s": "metre per second",
    "rad": "radian",
    "deg": "degree",
    "rad/s": "radian per second",
    "rad/s^2": "radian per second squared",
    "kg/m^3": "kilogram per cubic metre",
    "W": "watt",
    "m_body g": "force in body weights",
    "R": "WABBIT length, wing lengths",
    "R f": "WABBIT velocity, wing lengths per wingbeat period",
    "rho R^4 f^2": "WABBIT force (rho fluid density, R wing length, f wingbeat frequency)",
    "rho R^5 f^2": "WABBIT moment",
    "rho R^5 f^3": "WABBIT power",
    "rad f": "WABBIT angular velocity, radian per wingbeat period",
    "rad f^2": "WABBIT angular acceleration, radian per wingbeat period squared",
}
UNIT_ALIASES = {"rad s-1": "rad/s", "rad s-2": "rad/s^2", "m s-1": "m/s", "kg m-3": "kg/m^3"}
TIME_UNITS = {"s": "seconds", "1/f": "wingbeat periods, t/T (non-dimensional; frequency = 1)"}
FRAMES = {
    "global": "inertial (laboratory, solver) frame",
    "body": "insect body frame",
    "wing": "wing frame",
    "stroke": "stroke-plane frame",
    "flow": "lift normal to, drag along the motion (2D sections)",
    "mixed": "channels in several frames; each name says which (_g global, _w wing, ...)",
    "unknown": "frame not documented by the source (see provenance)",
}
_TIME_NAMES = ("t", "time", "t/T")


def _unit(unit, name: str) -> str:
    """The whitelisted spelling of ``unit`` for channel ``name``, or :class:`CFDDataError`."""
    if not isinstance(unit, str):
        raise CFDDataError(f"channel {name!r}: unit must be a string, got {unit!r}")
    u = " ".join(unit.split())
    u = UNIT_ALIASES.get(u, u)
    if u not in UNITS:
        raise CFDDataError(
            f"channel {name!r} has unknown unit {unit!r}; allowed units are "
            f"{', '.join(repr(k) for k in UNITS)} (aliases: "
            f"{', '.join(f'{a!r} -> {b!r}' for a, b in UNIT_ALIASES.items())})"
        )
    return u


def _float_vector(values, what: str) -> np.ndarray:
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise CFDDataError(f"{what} must be numbers, got {values!r}") from None
    if arr.ndim != 1:
        raise CFDDataError(f"{what} must be 1-dimensional, got shape {arr.shape}")
    return arr


def _check_finite(arr: np.ndarray, what: str, time=None) -> None:
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        k = int(bad[0])
        at = f" (t = {float(time[k]):.10g})" if time is not None and np.isfinite(time[k]) else ""
        more = f"; {bad.size - 1} more non-finite rows" if bad.size > 1 else ""
        raise CFDDataError(
            f"{what} holds {float(arr[k])} at row {k} (0-based){at}{more}; only finite numbers "
            "are allowed "
            "(remove or repair those samples before building the TimeHistory)"
        )


def _check_time(t: np.ndarray) -> None:
    if t.size < 2:
        raise CFDDataError(f"a time history needs at least 2 samples, got {t.size}")
    _check_finite(t, "time")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.argmax(step <= 0))
        kind = "duplicate time" if step[k] == 0 else "time goes backwards"
        raise CFDDataError(
            f"{kind} at row {k + 1} (0-based): t[{k + 1}] = {float(t[k + 1]):.10g} after "
            f"t[{k}] = {float(t[k]):.10g}; time "
            "must be strictly increasing (a solver restart or digitised points out of order? "
            "the readers have options to resolve these explicitly)"
        )


@dataclass(frozen=True, eq=False, repr=False)
class TimeHistory:
    """Sampled reference data: a time axis and named channels with units.

    Parameters
    ----------
    time : sequence of float
        Sample times, strictly increasing, in ``time_units``.
    channels : mapping of str to sequence of float
        Channel name -> values, one per sample.
    units : mapping of str to str
        Channel name -> unit, one of :data:`UNITS` (aliases in :data:`UNIT_ALIASES`).
    frame : str
        Frame the vector channels are given in, one of :data:`FRAMES`.
    time_units : str
        ``"s"`` or ``"1/f"`` (wingbeat periods).
    frequency : float or None
        Wingbeat frequency f in 1/``time_units`` ([Hz] for seconds; exactly 1 for ``"1/f"``).
        Needed by the cycle operations; None if unknown.
    kinematics, wing : optional
        What produced the data: kinematics (any object or dict) and the planform
        (:class:`~ubet.geometry.WingGeometry`).
    provenance : mapping
        Source files, solver, commit, notes. ``provenance["trimmed"]`` lists, in order, every
        trimming or resampling done since reading.
    """

    time: np.ndarray
    channels: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    frame: str = "global"
    time_units: str = "s"
    frequency: float | None = None
    kinematics: Any = None
    wing: WingGeometry | None = None
    provenance: Mapping = field(default_factory=dict)

    def __post_init__(self):
        t = _float_vector(self.time, "time")
        _check_time(t)
        if self.time_units not in TIME_UNITS:
            raise CFDDataError(
                f"time_units must be one of {', '.join(map(repr, TIME_UNITS))}, "
                f"got {self.time_units!r}"
            )
        if not isinstance(self.channels, Mapping) or not self.channels:
            raise CFDDataError(
                "a time history needs at least one channel (a mapping name -> values)"
            )
        if not isinstance(self.units, Mapping):
            raise CFDDataError("units must be a mapping channel name -> unit string")
        missing = [n for n in self.channels if n not in self.units]
        if missing:
            raise CFDDataError(
                f"no unit given for channel(s) {', '.join(map(repr, missing))}; "
                "every channel needs a unit"
            )
        extra = [n for n in self.units if n not in self.channels]
        if extra:
            raise CFDDataError(
                f"units given for channel(s) {', '.join(map(repr, extra))} that "
                f"are not in the data; channels: {', '.join(self.channels)}"
            )
        channels, units = {}, {}
        for name, values in self.channels.items():
            if not isinstance(name, str) or not name.strip() or name == "time":
                raise CFDDataError(
                    f"channel names must be non-empty strings other than 'time' "
                    f"(the time axis), got {name!r}"
                )
            arr = _float_vector(values, f"channel {name!r}")
            if arr.size != t.size:
                raise CFDDataError(
                    f"channel {name!r} has {arr.size} values but there are {t.size} times; all "
                    "channels must have one value per sample"
                )
            _check_finite(arr, f"channel {name!r}", t)
            arr.setflags(write=False)
            channels[name] = arr
            units[name] = _unit(self.units[name], name)
        if self.frame not in FRAMES:
            raise CFDDataError(
                f"frame must be one of {', '.join(map(repr, FRAMES))}, got {self.frame!r}"
            )
        f = self.frequency
        if f is not None:
            if (
                isinstance(f, bool)
                or not isinstance(f, (int, float, np.floating, np.integer))
                or not np.isfinite(f)
                or f <= 0
            ):
                raise CFDDataError(f"frequency must be a finite number > 0 or None, got {f!r}")
            f = float(f)
        if self.time_units == "1/f" and f != 1.0:
            raise CFDDataError(f"time in wingbeat periods ('1/f') means frequency = 1; got {f!r}")
        if self.wing is not None and not isinstance(self.wing, WingGeometry):
            raise CFDDataError(
                f"wing must be a WingGeometry or None, got {type(self.wing).__name__}"
            )
        if not isinstance(self.provenance, Mapping):
            raise CFDDataError("provenance must be a mapping (source files, solver, notes)")
        prov = dict(self.provenance)
        prov["trimmed"] = list(prov.get("trimmed", []))
        t.setflags(write=False)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "channels", MappingProxyType(channels))
        object.__setattr__(self, "units", MappingProxyType(units))
        object.__setattr__(self, "frequency", f)
        object.__setattr__(self, "provenance", prov)

    # ------------------------------------------------------------------ access
    def __repr__(self):
        return (
            f"TimeHistory({self.time.size} samples, t = {self.time[0]:g} .. "
            f"{self.time[-1]:g} [{self.time_units}], frame {self.frame!r}, channels "
            f"{', '.join(f'{n} [{u}]' for n, u in self.units.items())})"
        )

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channel(name)

    def channel(self, name: str) -> np.ndarray:
        """The values of channel ``name``; :class:`CFDDataError` listing the channels if absent."""
        if name not in self.channels:
            raise CFDDataError(
                f"no channel {name!r}; available channels: {', '.join(self.channels)}"
            )
        return self.channels[name]

    def select(self, *names: str) -> TimeHistory:
        """A copy holding only the channels ``names`` (in that order); the others are listed
        in ``provenance["trimmed"]``."""
        for n in names:
            self.channel(n)
        rest = [n for n in self.channels if n not in names]
        note = f"dropped channels {', '.join(rest)}" if rest else None
        return self._replace(
            note,
            channels={n: self.channels[n] for n in names},
            units={n: self.units[n] for n in names},
        )

    @property
    def t_over_T(self) -> np.ndarray:
        """Time in wingbeat periods, t f [-]."""
        return self.time * self._frequency("t/T")

    def _replace(self, note: str | None = None, **changes) -> TimeHistory:
        prov = dict(self.provenance)
        prov["trimmed"] = list(self.provenance["trimmed"]) + ([note] if note else [])
        kw = dict(
            time=self.time,
            channels=self.channels,
            units=self.units,
            frame=self.frame,
            time_units=self.time_units,
            frequency=self.frequency,
            kinematics=self.kinematics,
            wing=self.wing,
            provenance=prov,
        )
        kw.update(changes)
        return TimeHistory(**kw)

    def _subset(self, keep: np.ndarray, note: str) -> TimeHistory:
        if np.count_nonzero(keep) < 2:
            raise CFDDataError(f"{note}: fewer than 2 samples would remain")
        return self._replace(
            note, time=self.time[keep], channels={n: v[keep] for n, v in self.channels.items()}
        )

    # ------------------------------------------------------------------ cycles
    def _frequency(self, what: str) -> float:
        if self.frequency is None:
            raise CFDDataError(
                f"{what} needs the wingbeat frequency, which this time history "
                "does not have; build it (or call the reader) with frequency="
            )
        return self.frequency

    def _tolerance(self) -> float:
        return 1.5 * float(np.median(np.diff(self.time)))

    def complete_cycles(self) -> list[int]:
        """Indices k of the wingbeats [k/f, (k+1)/f) covered by the data.

        A wingbeat counts as complete when the samples reach within 1.5 median time steps of
        both ends of its window.
        """
        f = self._frequency("finding full wingbeats")
        tol = self._tolerance()
        first = int(np.floor(self.time[0] * f))
        last = int(np.floor(self.time[-1] * f))
        return [
            k
            for k in range(first, last + 1)
            if self.time[0] <= k / f + tol and self.time[-1] >= (k + 1) / f - tol
        ]

    @property
    def n_cycles(self) -> int:
        """Number of complete wingbeats (see :meth:`complete_cycles`)."""
        return len(self.complete_cycles())

    def _no_cycle(self, asked: str) -> CFDDataError:
        f = self.frequency
        span = (self.time[-1] - self.time[0]) * f
        return CFDDataError(
            f"{asked}: the data cover t = {self.time[0]:g} .. {self.time[-1]:g} "
            f"[{self.time_units}], {span:.3g} wingbeats at f = {f:g}, and no full wingbeat "
            f"window [k/f, (k+1)/f) lies inside; complete wingbeats: "
            f"{self.complete_cycles() or 'none'}"
        )

    def cycle(self, k: int) -> TimeHistory:
        """Wingbeat ``k`` (0-based): the samples with k/f <= t < (k+1)/f, time unchanged."""
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise CFDDataError(f"wingbeat index must be an integer, got {k!r}")
        f = self._frequency("selecting a wingbeat")
        if k not in self.complete_cycles():
            raise self._no_cycle(f"wingbeat {k} was asked for")
        t0, t1 = k / f, (k + 1) / f
        keep = (self.time >= t0) & (self.time < t1)
        before = int(np.count_nonzero(self.time < t0))
        after = int(np.count_nonzero(self.time >= t1))
        return self._subset(
            keep,
            f"kept wingbeat {k}: {int(keep.sum())} samples with {t0:g} <= "
            f"t < {t1:g} [{self.time_units}]; dropped {before} samples "
            f"before and {after} after",
        )

    def last_full_cycle(self) -> TimeHistory:
        """The last complete wingbeat (see :meth:`cycle`)."""
        done = self.complete_cycles()
        if not done:
            raise self._no_cycle("the last full wingbeat was asked for")
        return self.cycle(done[-1])

    def drop_transient(self, t_end: float, reason: str = "start-up transient") -> TimeHistory:
        """Drop the samples with t < ``t_end`` (in ``time_units``) and record why."""
        if not isinstance(t_end, (int, float, np.floating, np.integer)) or not np.isfinite(t_end):
            raise CFDDataError(f"t_end must be a finite number, got {t_end!r}")
        keep = self.time >= t_end
        n = int(np.count_nonzero(~keep))
        return self._subset(
            keep, f"dropped {n} samples t < {t_end:g} [{self.time_units}] ({reason})"
        )

    def resample(self, t_new, method: str = "linear", periodic: bool = False) -> TimeHistory:
        """Values at the times ``t_new`` by linear or cubic interpolation.

        With ``periodic=False`` the new times must lie inside the data (no extrapolation). With
        ``periodic=True`` the data must be one wingbeat (as from :meth:`cycle`); the wingbeat is
        closed by repeating its first sample one period later and ``t_new`` may be anywhere (it
        is folded into the wingbeat), the cubic spline being periodic.
        """
        if method not in ("linear", "cubic"):
            raise CFDDataError(f"method must be 'linear' or 'cubic', got {method!r}")
        t_new = _float_vector(t_new, "new times")
        _check_time(t_new)
        t = self.time
        if periodic:
            T = 1.0 / self._frequency("periodic resampling")
            span, tol = t[-1] - t[0], self._tolerance()
            if span >= T or span < T - 2 * tol:
                raise CFDDataError(
                    f"periodic resampling needs exactly one wingbeat of data (span just under "
                    f"1/f = {T:g}); these data span {span:g} [{self.time_units}]: select one "
                    "first with .cycle(k) or .last_full_cycle()"
                )
            x = t[0] + np.mod(t_new - t[0], T)
            t_ext = np.append(t, t[0] + T)
        else:
            if t_new[0] < t[0] or t_new[-1] > t[-1]:
                raise CFDDataError(
                    f"new times {t_new[0]:g} .. {t_new[-1]:g} reach outside the data "
                    f"{t[0]:g} .. {t[-1]:g} [{self.time_units}]; extrapolation is not done "
                    "(use periodic=True on a single wingbeat to wrap around)"
                )
            x = t_new
        out = {}
        for name, v in self.channels.items():
            y = np.append(v, v[0]) if periodic else v
            tt = t_ext if periodic else t
            if method == "linear":
                out[name] = np.interp(x, tt, y)
            else:
                out[name] = CubicSpline(tt, y, bc_type="periodic" if periodic else "not-a-knot")(x)
        note = (
            f"resampled {t.size} -> {t_new.size} samples ({method}"
            f"{', periodic over one wingbeat' if periodic else ''})"
        )
        return self._replace(note, time=t_new, channels=out)

    # ------------------------------------------------------------------ output
    def to_xarray(self) -> xr.Dataset:
        """xarray Dataset with dim ``time``; units in each variable's attrs, provenance (JSON)
        and frame/frequency in the Dataset attrs (writable to netCDF as it is)."""
        data = {n: ("time", v.copy(), {"units": self.units[n]}) for n, v in self.channels.items()}
        attrs: dict[str, Any] = {
            "frame": self.frame,
            "time_units": self.time_units,
            "provenance": json.dumps(self.provenance, default=str),
        }
        if self.frequency is not None:
            attrs["frequency"] = self.frequency
        if self.kinematics is not None:
            attrs["kinematics"] = repr(self.kinematics)
        if self.wing is not None:
            attrs["wing"] = repr(self.wing)
        return xr.Dataset(
            data,
            coords={"time": ("time", self.time.copy(), {"units": self.time_units})},
            attrs=attrs,
        )


# ---------------------------------------------------------------------- generic readers
_HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*\[(?P<unit>[^\[\]]*)\]\s*$")


def _parse_header(cells, path) -> tuple[list[str], list[str]]:
    names, units = [], []
    for j, cell in enumerate(cells):
        m = _HEADER.match(cell)
        if not m or not m.group("name"):
            raise CFDDataError(
                f"{path}: header column {j + 1} is {cell!r}; every column must be written "
                "'name [unit]', e.g. 't [s]', 'L [N]', 'M_f [N m]', 'L+ [-]'"
            )
        names.append(m.group("name"))
        units.append(m.group("unit").strip())
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise CFDDataError(f"{path}: repeated column name(s) {', '.join(map(repr, dup))}")
    return names, units


def _number(text: str, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise CFDDataError(f"{where}: {text.strip()!r} is not a number") from None


def _table(rows, n_cols: int, path, first_line: int) -> np.ndarray:
    """Rows of text cells -> (n_rows, n_cols) float array, with errors naming file and line."""
    out = []
    for i, row in enumerate(rows):
        line = first_line + i
        if len(row) != n_cols:
            raise CFDDataError(
                f"{path}: line {line} has {len(row)} values but the table has "
                f"{n_cols} columns; every row must have one value per column"
            )
        out.append([_number(c, f"{path}: line {line}, column {j + 1}") for j, c in enumerate(row)])
    if not out:
        raise CFDDataError(f"{path}: no data rows")
    return np.array(out, dtype=float)


def _with_path(path, build):
    try:
        return build()
    except CFDDataError as err:
        msg = str(err)
        raise CFDDataError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None


def _existing(path) -> Path:
    path = Path(path)
    if not path.is_file():
        raise CFDDataError(f"reference data file {str(path)!r} does not exist")
    return path


def _read_text(path) -> str:
    """The file as UTF-8 text, or a CFDDataError naming it (binary data, unreadable)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise CFDDataError(f"{path}: not a text file (byte {err.start} is not UTF-8)") from None
    except OSError as err:
        raise CFDDataError(f"{path}: cannot be read ({err.strerror or err})") from None
    if "\0" in text:
        raise CFDDataError(f"{path}: not a text file (it holds NUL bytes)")
    return text


def _csv_rows(path) -> list:
    """Non-empty rows of a CSV file, or a CFDDataError naming it."""
    try:
        return [
            r
            for r in csv.reader(io.StringIO(_read_text(path), newline=""))
            if any(c.strip() for c in r)
        ]
    except csv.Error as err:
        raise CFDDataError(f"{path}: not a readable CSV file ({err})") from None


def _time_axis(name: str, unit: str, path) -> str:
    if name not in _TIME_NAMES:
        raise CFDDataError(
            f"{path}: the first column must be the time, named one of "
            f"{', '.join(_TIME_NAMES)}; got {name!r}"
        )
    if unit == "s" and name in ("t", "time"):
        return "s"
    if (name == "t/T" and unit in ("-", "1")) or unit == "1/f":
        return "1/f"
    raise CFDDataError(f"{path}: time column '{name} [{unit}]' must be 't [s]' or 't/T [-]'")


def read_csv(
    path,
    frequency: float | None = None,
    frame: str = "unknown",
    channels=None,
    provenance: Mapping | None = None,
) -> TimeHistory:
    """A CSV with one header row of ``name [unit]`` columns, the first being the time.

    This is the format ubet writes (``t [s], t/T [-], L [N], ...``). The time column is
    ``t [s]`` or ``t/T [-]`` (then the time is in wingbeat periods and ``frequency`` is 1).
    ``frequency`` [Hz] is taken from the argument, else from a ``t/T [-]`` column next to
    ``t [s]``, else left unknown. ``channels`` keeps only the named columns. ``frame`` is
    ``"unknown"`` unless given (a CSV does not say it).
    """
    path = _existing(path)
    rows = _csv_rows(path)
    if not rows:
        raise CFDDataError(f"{path}: the file is empty")
    names, units = _parse_header(rows[0], path)
    data = _table(rows[1:], len(names), path, first_line=2)
    time_units = _time_axis(names[0], units[0], path)
    cols = dict(zip(names[1:], data[:, 1:].T))
    unit_of = dict(zip(names[1:], units[1:]))
    if frequency is None and time_units == "s" and "t/T" in cols:
        tt, t = cols["t/T"], data[:, 0]
        k = int(np.argmax(np.abs(t)))
        if t[k] != 0:
            frequency = float(tt[k] / t[k])
    if time_units == "1/f":
        frequency = 1.0
    if channels is not None:
        missing = [c for c in channels if c not in cols]
        if missing:
            raise CFDDataError(
                f"{path}: no column(s) {', '.join(map(repr, missing))}; "
                f"available: {', '.join(cols)}"
            )
        cols = {c: cols[c] for c in channels}
        unit_of = {c: unit_of[c] for c in channels}
    prov = {"source": str(path), "format": "csv with units in the header"}
    prov.update(provenance or {})
    return _with_path(
        path,
        lambda: TimeHistory(
            data[:, 0], cols, unit_of, frame, time_units, frequency, provenance=prov
        ),
    )


def read_netcdf(path) -> TimeHistory:
    """An xarray netCDF file with a ``time`` dimension and ``units`` attributes.

    Variables along ``time`` only become channels; a variable with one more dimension is split
    into one channel per label, ``name_label`` (e.g. ubet's ``L`` over ``component`` gives
    ``L_total``, ``L_translational``, ...). Variables without ``time`` are not read (listed in
    the provenance). Frame, frequency (``frequency`` or ``frequency_Hz``) and provenance come
    from the attributes that :meth:`TimeHistory.to_xarray` writes.
    """
    path = _existing(path)
    try:
        with xr.open_dataset(path, engine="h5netcdf", decode_times=False) as ds:
            ds = ds.load()
    except (OSError, ValueError) as err:
        raise CFDDataError(f"{path}: not a readable netCDF file ({err})") from None
    if "time" not in ds.dims:
        raise CFDDataError(
            f"{path}: no 'time' dimension; dimensions are {', '.join(map(str, ds.dims))}"
        )
    time_unit = ds["time"].attrs.get("units")
    if time_unit not in TIME_UNITS:
        raise CFDDataError(
            f"{path}: the time coordinate needs a 'units' attribute of "
            f"{' or '.join(map(repr, TIME_UNITS))}, got {time_unit!r}"
        )
    channels, units, skipped = {}, {}, []
    for name, var in ds.data_vars.items():
        if "time" not in var.dims:
            skipped.append(str(name))
            continue
        if "units" not in var.attrs:
            raise CFDDataError(f"{path}: variable {name!r} has no 'units' attribute")
        if var.ndim == 1:
            channels[str(name)] = var.values
            units[str(name)] = var.attrs["units"]
        elif var.ndim == 2:
            other = next(d for d in var.dims if d != "time")
            labels = ds[other].values if other in ds.coords else range(var.sizes[other])
            for j, label in enumerate(labels):
                key = f"{name}_{label}"
                channels[key] = var.isel({other: j}).values
                units[key] = var.attrs["units"]
        else:
            raise CFDDataError(
                f"{path}: variable {name!r} has dims {var.dims}; only time "
                "series (time) or (time, one label dimension) can be read"
            )
    attrs = ds.attrs
    prov = {}
    if "provenance" in attrs:
        try:
            prov = json.loads(attrs["provenance"])
        except (TypeError, ValueError):
            prov = {"notes": str(attrs["provenance"])}
    prov.setdefault("source", str(path))
    if skipped:
        prov["not_read"] = skipped
    freq = attrs.get("frequency", attrs.get("frequency_Hz"))
    return _with_path(
        path,
        lambda: TimeHistory(
            ds["time"].values,
            channels,
            units,
            attrs.get("frame", "unknown"),
            time_unit,
            None if freq is None else float(freq),
            provenance=prov,
        ),
    )


def read_outline_csv(path, span: float = 1.0) -> WingGeometry:
    """Wing outline table ``r, x_le, x_te[, chord]`` (units of R) -> WingGeometry.

    ``r`` is the spanwise coordinate from the pivot, from 0 to 1 (units of the wing length R);
    ``x_le`` and ``x_te`` locate the leading and trailing edge from the feather axis (x = 0).
    The side the file's x grows toward is read from the data (x_le - x_te has one sign on every
    row) and, if a ``#`` comment states it ("x > 0 toward the leading edge"), checked against
    that; ubet's x grows toward the trailing edge, so a file with x toward the leading edge is
    negated. A ``chord`` column must equal |x_le - x_te| (to 1e-3 R). ``span`` is R [m] (1 for
    non-dimensional runs); all lengths are scaled by it.
    """
    path = _existing(path)
    text = _read_text(path).splitlines()
    comments = " ".join(line.lstrip("#").strip() for line in text if line.lstrip().startswith("#"))
    body = [line for line in text if line.strip() and not line.lstrip().startswith("#")]
    if not body:
        raise CFDDataError(f"{path}: no header row and no data")
    header = [h.strip() for h in body[0].split(",")]
    needed = ("r", "x_le", "x_te")
    missing = [n for n in needed if n not in header]
    if missing:
        raise CFDDataError(
            f"{path}: outline table needs columns {', '.join(needed)} (chord "
            f"optional); missing {', '.join(missing)}; header is {header}"
        )
    data = _table([line.split(",") for line in body[1:]], len(header), path, first_line=2)
    col = {h: data[:, j] for j, h in enumerate(header)}
    r, x_le, x_te = col["r"], col["x_le"], col["x_te"]
    for name in header:
        _with_path(path, lambda: _check_finite(col[name], f"column {name!r}"))
    if abs(r[0]) > 1e-9 or abs(r[-1] - 1.0) > 1e-9 or np.any(np.diff(r) <= 0):
        raise CFDDataError(
            f"{path}: r must increase strictly from 0 to 1 (units of the wing "
            f"length R); got {r[0]:g} .. {r[-1]:g}"
        )
    width = x_le - x_te
    toward_le = bool(np.all(width > 0))
    if not (toward_le or np.all(width < 0)):
        k = int(np.argmax(np.sign(width) != np.sign(np.median(width))))
        raise CFDDataError(
            f"{path}: the leading edge changes side at r = {r[k]:g} (x_le = "
            f"{x_le[k]:g}, x_te = {x_te[k]:g}); the outline crosses itself"
        )
    said = re.search(
        r"x\s*>\s*0\s+(?:toward|towards)\s+the\s+(leading|trailing)\s+edge", comments, re.IGNORECASE
    )
    if said and (said.group(1).lower() == "leading") != toward_le:
        raise CFDDataError(
            f"{path}: the comment says x > 0 toward the {said.group(1)} edge, "
            "but the data put the other edge at larger x"
        )
    if "chord" in col:
        miss = np.abs(col["chord"] - np.abs(width))
        k = int(np.argmax(miss))
        if miss[k] > 1e-3:
            raise CFDDataError(
                f"{path}: chord {col['chord'][k]:g} at r = {r[k]:g} differs from "
                f"|x_le - x_te| = {abs(width[k]):g}"
            )
    sign = -1.0 if toward_le else 1.0
    return WingGeometry.from_outlines(span, r, sign * x_le * span, sign * x_te * span)


# ---------------------------------------------------------------------- refdata sections 2, 3
def read_robofly_csv(path, frequency: float = 188.7) -> TimeHistory:
    """Refdata section 2: robotic-fly forces of one steady wingbeat (Muijres et al. 2014).

    ``aeroforce_for_steady_wingbeat_sheet1.csv``: no header, columns t [s, fly scale], Fx, Fy,
    Fz in body weights (``m_body g``), one wingbeat at ``frequency`` = 188.7 Hz. The frame and
    signs are not documented by the source; the code that used it negates Fx and Fz before
    comparing with a quasi-steady model, and the mean Fz is about -1 body weight. Frame is
    therefore ``"unknown"``.
    """
    path = _existing(path)
    rows = _csv_rows(path)
    data = _table(rows, 4, path, first_line=1)
    prov = {
        "source": str(path),
        "origin": "xijunke/Conceptual-design-and-application-of-insect-bioinspired-FWMAV, "
        "aeroforce_for_steady_wingbeat.xlsx sheet 1 (lossless CSV export)",
        "data": "MEASURED, dynamically scaled robotic fly, Muijres, Elzinga, Melis & Dickinson "
        "2014, Science 344:172; Butterworth-filtered mean steady wingbeat",
        "notes": "forces / (m_body g), m_body = 1.8 mg; probably both wings; frame and signs "
        "undocumented (source code negates Fx and Fz); time at fly scale",
    }
    return _with_path(
        path,
        lambda: TimeHistory(
            data[:, 0],
            {"Fx": data[:, 1], "Fy": data[:, 2], "Fz": data[:, 3]},
            {"Fx": "m_body g", "Fy": "m_body g", "Fz": "m_body g"},
            "unknown",
            "s",
            frequency,
            kinematics={
                "reference": "refdata README section F.1 (Ke et al. Fourier fits)",
                "frequency_Hz": frequency,
            },
            provenance=prov,
        ),
    )


_PLATE_SOURCES = {
    "EXP": "DIGITIZED: robotic-wing experiment of Wang, Birch & Dickinson 2004 (JEB 207:449), "
    "digitised by Li, Dong & Liu 2015",
    "VVPM": "DIGITIZED: viscous vortex particle method of Eldredge 2007, digitised by Li et al.",
    "current": "SOLVER: Li, Dong & Liu 2015 immersed-boundary CFD",
}
_PLATE_NORMS = {
    "C_L": "C_L = F_L / (0.5 rho U_max^2 c * 1.2)",
    "C_D": "C_D = F_D / (0.5 rho U_max^2 c * 1.4); sign flipped each half stroke",
}


def read_flapping_plate(path, drop_unordered: bool = False) -> TimeHistory:
    """Refdata section 3: one ``CL_*.dat`` or ``CD_*.dat`` file of the 2D hovering plate.

    Two whitespace-separated columns, t/T and the coefficient, normalised by the maximum
    quasi-steady force (see the provenance). The channel is ``C_L`` or ``C_D`` from the file
    name, the source (EXP, VVPM, current) from its suffix. Digitised curves can hold points out
    of time order or at repeated times (the drag jumps at each stroke reversal);
    ``drop_unordered=True`` keeps the first of such points and drops each later one whose time
    does not exceed the last kept time, listing every dropped point in
    ``provenance["trimmed"]``; by default they are an error.
    """
    path = _existing(path)
    m = re.fullmatch(r"(CL|CD)_(\w+)\.dat", path.name)
    if not m:
        raise CFDDataError(f"{path}: expected a file named CL_<source>.dat or CD_<source>.dat")
    name = {"CL": "C_L", "CD": "C_D"}[m.group(1)]
    rows = [line.split() for line in _read_text(path).splitlines() if line.strip()]
    data = _table(rows, 2, path, first_line=1)
    t, c = data[:, 0], data[:, 1]
    notes = []
    if drop_unordered:
        keep = np.ones(t.size, bool)
        last = -np.inf
        for i in range(t.size):
            if t[i] <= last:
                keep[i] = False
                notes.append(
                    f"dropped digitised point {i} (t/T = {t[i]:g}, {name} = {c[i]:g}): "
                    f"not after the previous kept time t/T = {last:g}"
                )
            else:
                last = t[i]
        t, c = t[keep], c[keep]
    source = m.group(2)
    prov = {
        "source": str(path),
        "origin": "barbagroup/petibm-examples data/flapping2dRe75 @ c0c7d39b",
        "data": _PLATE_SOURCES.get(source, f"source {source!r} (not documented here)"),
        "normalisation": _PLATE_NORMS[name],
        "trimmed": notes,
    }
    kin = {
        "x": "x(t) = (A0/2) cos(2 pi f t), A0 = 2.8 c",
        "alpha": "alpha(t) = pi/2 + (pi/4) sin(2 pi f t)",
        "Re": 75,
        "section": "ellipse, t/c = 0.1",
        "reference": "Wang, Birch & Dickinson 2004",
    }
    return _with_path(
        path,
        lambda: TimeHistory(
            t, {name: c}, {name: "-"}, "flow", "1/f", 1.0, kinematics=kin, provenance=prov
        ),
    )
