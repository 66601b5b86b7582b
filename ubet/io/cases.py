"""Case files (TOML) in, results (CSV with units, netCDF) out.

Two kinds of case file (schema in the README): a hover case (``[kinematics]``, the paper's
psi and theta_r -> :class:`~ubet.simulate.Case`) and a rigid-wing case (``[motion]``, FLUSI's
three wing angles with stroke plane, body attitude and free stream ->
:class:`~ubet.rigid.RigidCase`). Each table is a dataclass below (:class:`HoverFile`,
:class:`RigidFile` and their tables), read by :mod:`ubet.io.tables`: an unknown key names the
valid ones, a missing required section or key and a value of the wrong type are a one-line
:class:`CaseFileError`. Files a case file names (wing shape, kinematics) are read relative
to it.
"""

from __future__ import annotations

import dataclasses
import os
import secrets
import tempfile
import tomllib
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import xarray as xr

from ..coefficients import Coefficients
from ..errors import (
    CaseFileError,
    KinematicsError,
    NonFiniteError,
    OutputError,
    OutputExistsError,
    UBETError,
    positive,
)
from ..geometry import WingGeometry
from ..kinematics import FourierSeries, Kinematics, LoggedSeries, PeriodicTable
from ..rigid import RigidCase, WingAngleMotion
from ..simulate import Case, Conditions, Discretisation
from .reference import read_csv, read_outline_csv
from .tables import default_of, given, key, parse
from .wabbit import (
    PeriodicHermite,
    drop_end_spikes,
    read_kinematics_ini,
    read_t_file,
    read_wing_shape_ini,
)

__all__ = [
    "read_toml",
    "load_case",
    "case_from_dict",
    "rigid_case_from_dict",
    "write_timeseries_csv",
    "write_summary_csv",
    "write_netcdf",
    "check_writable",
    "check_output_dir",
    "check_finite",
    "atomic_path",
]


# ------------------------------------------------------------------ the tables of a case file
# (read by ubet.io.tables: these dataclasses are the only list of keys and their types; None is
# "not given", where the model's default or the other keys decide)
@dataclass(frozen=True)
class CaseMeta:
    """``[case]``: ``name`` (default: the file's name), ``description``, ``source``."""

    name: str | None = None
    description: str | None = None
    source: str | None = None


@dataclass(frozen=True)
class RigidConditions:
    """``[conditions]`` of a rigid-wing case file."""

    frequency: float = key(doc="f [Hz]")
    density: float = key(default_of(RigidCase, "density"), doc="rho [kg/m^3]")
    viscosity: float | None = key(
        None, doc="kinematic viscosity nu [m^2/s] (the skin friction needs it)"
    )


@dataclass(frozen=True)
class HoverConditions(RigidConditions):
    """``[conditions]`` of a hover case file: also the centre of gravity."""

    cg_position: tuple[float, float] = key(
        (default_of(Conditions, "cg_y"), default_of(Conditions, "cg_z")),
        doc="[y, z] in metres, y backward, z up from the wing pivot",
    )


@dataclass(frozen=True)
class WingTable:
    """``[wing]``: ``span`` with a chord table (``r_over_R`` with ``chord`` or ``leading_edge``
    and ``trailing_edge``), or a planform file (marked ``planform_file``)."""

    span: float | None = key(None, doc="R [m]")
    r_over_R: tuple[float, ...] | None = None
    chord: tuple[float, ...] | None = key(None, doc="[m]")
    leading_edge: tuple[float, ...] | None = key(None, doc="x [m] from the feather axis")
    trailing_edge: tuple[float, ...] | None = key(None, doc="x [m] from the feather axis")
    feather_axis_offset: float | tuple[float, ...] | None = key(None, doc="x_f [m]")
    shape_ini: str | None = key(None, planform_file=True, doc="a WABBIT wing-shape ini")
    outline_csv: str | None = key(None, planform_file=True, doc="an outline CSV")


@dataclass(frozen=True)
class SeriesTable:
    """A periodic angle in degrees: a Fourier series (``a0``, ``a``, ``b``) or a periodic time
    table (``t_over_T``, ``value``)."""

    a0: float | None = None
    a: tuple[float, ...] | None = None
    b: tuple[float, ...] | None = None
    t_over_T: tuple[float, ...] | None = None
    value: tuple[float, ...] | None = None


@dataclass(frozen=True, kw_only=True)
class RotationTable(SeriesTable):
    """One ``[[kinematics.rotation_deg]]``: the rotation angle at span station r/R."""

    station: float = key(doc="r/R")


@dataclass(frozen=True)
class HoverKinematics:
    """``[kinematics]`` of a hover case file (the paper's psi and theta_r)."""

    psi_deg: SeriesTable = key(
        doc="a0, a, b (Fourier) or t_over_T, value (a periodic time table), in degrees"
    )
    rotation_deg: tuple[RotationTable, ...] = key(
        doc="one or more [[kinematics.rotation_deg]] tables, each with a station r/R and a series"
    )
    root_rotation_deg: float | Literal["free"] = 90.0

    def __post_init__(self):
        if not self.rotation_deg:
            raise CaseFileError(
                "[kinematics] needs one or more [[kinematics.rotation_deg]] "
                "tables, each with a station r/R and a series"
            )


@dataclass(frozen=True, kw_only=True)
class AngleTable(SeriesTable):
    """One wing angle of ``[motion]`` in degrees: a series or Hermite nodes."""

    hermite_value: tuple[float, ...] | None = key(None, hermite=True)
    hermite_slope: tuple[float, ...] | None = key(None, hermite=True)


@dataclass(frozen=True)
class MotionTable:
    """``[motion]`` of a rigid-wing case file: the wing angles one way (the tables marked
    ``angle`` or one of the files marked ``angle_file``), stroke plane, body attitude, pivot and
    free stream."""

    side: Literal["right", "left"] = default_of(WingAngleMotion, "side")
    stroke_plane_deg: float = 0.0
    body_roll_deg: float = 0.0
    body_pitch_deg: float = 0.0
    body_yaw_deg: float = 0.0
    pivot: tuple[float, float, float] = key(
        default_of(WingAngleMotion, "pivot"), doc="[x, y, z] in the body frame [m]"
    )
    free_stream: tuple[float, float, float] = key(
        default_of(WingAngleMotion, "free_stream"), doc="[x, y, z] in the global frame [m/s]"
    )
    phi_deg: AngleTable | None = key(None, angle=True)
    alpha_deg: AngleTable | None = key(None, angle=True)
    theta_deg: AngleTable | None = key(None, angle=True)
    kinematics_ini: str | None = key(None, angle_file=True)
    angles_csv: str | None = key(None, angle_file=True)
    kinematics_log: str | None = key(None, angle_file=True)


@dataclass(frozen=True)
class ModelTable:
    """``[model]``: the induced velocity on or off (not given: the path's default)."""

    induced_velocity: bool | None = None


@dataclass(frozen=True)
class RigidNumerics:
    """``[numerics]`` of a rigid-wing case file (checked by :class:`~ubet.rigid.RigidCase`)."""

    n_time: int = default_of(RigidCase, "n_time")
    n_span: int = default_of(RigidCase, "n_span")
    cycle: int = key(default_of(RigidCase, "cycle"), low=0, doc="the wingbeat simulated")


@dataclass(frozen=True, kw_only=True)
class CaseFileTables:
    """The tables both kinds of case file have."""

    conditions: RigidConditions
    wing: WingTable
    case: CaseMeta = key(default_factory=CaseMeta)
    coefficients: Coefficients = key(default_factory=Coefficients)
    model: ModelTable = key(default_factory=ModelTable)


@dataclass(frozen=True, kw_only=True)
class HoverFile(CaseFileTables):
    """A hover case file."""

    conditions: HoverConditions
    kinematics: HoverKinematics
    numerics: Discretisation = key(default_factory=Discretisation)


@dataclass(frozen=True, kw_only=True)
class RigidFile(CaseFileTables):
    """A rigid-wing case file."""

    motion: MotionTable
    numerics: RigidNumerics = key(default_factory=RigidNumerics)


def _marked(cls, mark) -> tuple[str, ...]:
    """The keys of ``cls`` whose field metadata carry ``mark``."""
    return tuple(f.name for f in dataclasses.fields(cls) if f.metadata.get(mark))


def read_toml(path, error=CaseFileError, what="case file") -> dict:
    """A TOML file as a dict, or ``error`` saying that it is missing or malformed."""
    path = Path(path)
    if path.is_dir():
        raise error(f"{what} {str(path)!r} is a folder, not a file; give the {what} (TOML) itself")
    if not path.is_file():
        raise error(f"{what} {str(path)!r} does not exist")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise error(
            f"{path}: not a text file (byte {err.start} is not UTF-8); give the {what} (TOML)"
        ) from None
    except tomllib.TOMLDecodeError as err:
        raise error(f"{path}: not valid TOML: {' '.join(str(err).split())}") from None
    except OSError as err:
        raise error(f"{what} {str(path)!r} cannot be read: {err.strerror or err}") from None


def load_case(path) -> Case | RigidCase:
    """Read a case file (TOML; schema in the README): a :class:`~ubet.simulate.Case` for a
    hover file (``[kinematics]``), a :class:`~ubet.rigid.RigidCase` for a rigid-wing file
    (``[motion]``). Files it names are read relative to it. Errors name the file."""
    path = Path(path)
    data = read_toml(path)
    try:
        if "motion" in data:
            return rigid_case_from_dict(
                data, base=path.parent, default_name=path.stem, provenance={"case file": str(path)}
            )
        return case_from_dict(data, default_name=path.stem, base=path.parent)
    except UBETError as err:
        raise type(err)(f"{path}: {err}") from None


@contextmanager
def _at(where):
    """Errors of the readers and constructors inside become a CaseFileError naming ``where``
    (the table and key); a CaseFileError passes unchanged (it names its key already)."""
    try:
        yield
    except CaseFileError:
        raise
    except UBETError as err:
        raise CaseFileError(f"{where}: {err}") from None


def _file(name: str, key: str, base, where) -> Path:
    """The file ``name`` given by ``key``, relative to ``base`` unless absolute; must exist."""
    if not name:
        raise CaseFileError(f"[{where}] {key} must be a file name, got an empty string")
    path = Path(name) if Path(name).is_absolute() else Path(base) / name
    if not path.is_file():
        raise CaseFileError(f"[{where}] {key}: file {str(path)!r} does not exist")
    return path


def _series(table: SeriesTable, where) -> FourierSeries | PeriodicTable:
    fourier = any(v is not None for v in (table.a0, table.a, table.b))
    tabled = any(v is not None for v in (table.t_over_T, table.value))
    if fourier == tabled:
        raise CaseFileError(
            f"[{where}] must give either a Fourier series (a0, a, b) in degrees or a periodic "
            "time table (t_over_T, value) in degrees, not both and not neither"
        )
    if fourier:
        return FourierSeries.from_degrees(table.a0 or 0.0, table.a or (), table.b or ())
    for k in ("t_over_T", "value"):
        if getattr(table, k) is None:
            raise CaseFileError(f"missing key {k!r} in [{where}]")
    return PeriodicTable.from_degrees(table.t_over_T, table.value)


def _wing(table: WingTable, base) -> tuple[WingGeometry, dict]:
    """The planform of ``[wing]``: a chord table or outlines, a WABBIT wing-shape ini
    (``shape_ini``) or an outline CSV (``outline_csv``); and the files read."""
    keys = given(table)
    files = [k for k in _marked(WingTable, "planform_file") if k in keys]
    if files:
        key = files[0]
        others = [k for k in keys if k not in ("span", key)]
        if others:
            raise CaseFileError(
                f"[wing] gives {key} and {', '.join(others)}; give the "
                "planform one way: a chord table (r_over_R with chord or "
                "leading_edge and trailing_edge), shape_ini or outline_csv"
            )
        path = _file(keys[key], key, base, "wing")
        span = table.span
        if span is not None:
            span = positive(span, "[wing] span R [m]", CaseFileError)
        with _at(f"[wing] {key} = {keys[key]!r}"):
            if key == "outline_csv":
                wing = read_outline_csv(path, 1.0 if span is None else span)
            else:
                shape = read_wing_shape_ini(path)
                wing = shape.to_geometry()
                if span is not None:  # scale the shape so that its tip lies at r = span
                    wing = shape.to_geometry(span_scale=span / wing.span)
        return wing, {f"[wing] {key}": str(path)}
    for k in ("span", "r_over_R"):
        if k not in keys:
            raise CaseFileError(f"missing key {k!r} in [wing]")
    outlines = "leading_edge" in keys or "trailing_edge" in keys
    if "chord" in keys and outlines:
        raise CaseFileError(
            "[wing] gives chord and outlines; give either chord (with "
            "feather_axis_offset) or leading_edge and trailing_edge"
        )
    if "chord" in keys:
        return WingGeometry(
            keys["span"],
            keys["r_over_R"],
            keys["chord"],
            keys.get("feather_axis_offset", default_of(WingGeometry, "feather_axis_offset")),
        ), {}
    if "leading_edge" in keys and "trailing_edge" in keys:
        if "feather_axis_offset" in keys:
            raise CaseFileError(
                "[wing] feather_axis_offset is implied by the outlines (they are "
                "measured from the feather axis); remove it"
            )
        return WingGeometry.from_outlines(
            table.span, table.r_over_R, table.leading_edge, table.trailing_edge
        ), {}
    raise CaseFileError(
        "[wing] needs chord = [...], leading_edge and trailing_edge, "
        'shape_ini = "FILE.ini" or outline_csv = "FILE.csv"'
    )


def case_from_dict(data: dict, default_name: str = "case", base=".") -> Case:
    """Build a :class:`~ubet.simulate.Case` from the parsed TOML mapping of a hover case file
    (schema: :class:`HoverFile`); files it names are read relative to ``base``."""
    file = parse(HoverFile, data, "", CaseFileError)
    cond = file.conditions
    conditions = Conditions(
        frequency=cond.frequency,
        density=cond.density,
        cg_y=cond.cg_position[0],
        cg_z=cond.cg_position[1],
        viscosity=cond.viscosity,
    )
    wing, _ = _wing(file.wing, base)
    kin = file.kinematics
    psi = _series(kin.psi_deg, "kinematics.psi_deg")
    series = tuple(
        _series(entry, f"kinematics.rotation_deg #{i + 1}")
        for i, entry in enumerate(kin.rotation_deg)
    )
    root = kin.root_rotation_deg
    kinematics = Kinematics(
        psi,
        tuple(e.station for e in kin.rotation_deg),
        series,
        None if root == "free" else np.radians(root),
    )
    induced = file.model.induced_velocity
    return Case(
        kinematics,
        wing,
        conditions,
        file.coefficients,
        file.numerics,
        name=default_name if file.case.name is None else file.case.name,
        induced_velocity=True if induced is None else induced,
    )


def _angle(table: AngleTable, where):
    """One wing angle [deg] of ``[motion]``: a Fourier series, a periodic time table or
    Hermite nodes -> a series in radians."""
    hermite = _marked(AngleTable, "hermite")
    forms = {
        "Fourier series (a0, a, b)": ("a0", "a", "b"),
        "periodic time table (t_over_T, value)": ("t_over_T", "value"),
        f"Hermite nodes ({', '.join(hermite)})": hermite,
    }
    keys = given(table)
    named = [form for form, ks in forms.items() if any(k in keys for k in ks)]
    if len(named) != 1:
        raise CaseFileError(
            f"[{where}] must give one of: {', '.join(forms)}, in degrees; got "
            f"{' and '.join(named) if named else 'none'}"
        )
    with _at(f"[{where}]"):
        if not named[0].startswith("Hermite"):
            return _series(table, where)
        for k in hermite:
            if k not in keys:
                raise CaseFileError(f"missing key {k!r} in [{where}]")
        values, slopes = (tuple(np.radians(keys[k])) for k in hermite)
        return PeriodicHermite(values, slopes)


def _logged_angles(history, suffix, frequency, where, periodic):
    """phi, alpha, theta (+ ``suffix``) of a time history in deg or rad: a periodic table if
    ``periodic`` and the history covers exactly one wingbeat, else splined logs
    (:class:`~ubet.kinematics.LoggedSeries`). A missing theta is no deviation (0)."""
    f = frequency
    if (
        history.time_units == "s"
        and history.frequency is not None
        and abs(history.frequency - f) > 1e-9 * f
    ):
        raise CaseFileError(
            f"{where}: its t/T column says f = {history.frequency:g} Hz, "
            f"[conditions] frequency = {f:g} Hz"
        )
    tau = history.time if history.time_units == "1/f" else history.time * f
    one_cycle = periodic and abs(tau[0]) < 1e-9 and abs(tau[-1] - 1.0) < 1e-9
    series = {}
    for q in ("phi", "alpha", "theta"):
        name = q + suffix
        if name not in history.channels:
            if q == "theta" and not suffix:
                series[q] = FourierSeries(0.0, (), ())
                continue
            raise CaseFileError(
                f"{where}: no column {name!r} (columns: {', '.join(history.channels)})"
            )
        unit = history.units[name]
        if unit not in ("deg", "rad"):
            raise CaseFileError(
                f"{where}: column {name!r} is in [{unit}]; angles must be in [deg] or [rad]"
            )
        v = history.channels[name]
        v = np.radians(v) if unit == "deg" else np.asarray(v)
        with _at(f"{where}: column {name!r}"):
            series[q] = (
                PeriodicTable(tuple(tau), tuple(v)) if one_cycle else LoggedSeries(tau / f, v)
            )
    return series


def _motion(table: MotionTable, base, frequency) -> tuple[dict, dict, list]:
    """The keyword arguments of :class:`~ubet.rigid.WingAngleMotion` from ``[motion]``, the
    files read and notes."""
    keys = given(table)
    files = [k for k in _marked(MotionTable, "angle_file") if k in keys]
    tables = [k for k in _marked(MotionTable, "angle") if k in keys]
    if len(files) + bool(tables) != 1:
        raise CaseFileError(
            "[motion] needs the wing angles one way: kinematics_ini, angles_csv, kinematics_log "
            "or the tables [motion.phi_deg], [motion.alpha_deg] (and [motion.theta_deg]); got "
            + (", ".join(files + tables) or "none")
        )
    read: dict = {}
    notes: list = []
    if tables:
        for k in ("phi_deg", "alpha_deg"):
            if k not in keys:
                raise CaseFileError(f"missing key {k!r} in [motion]")
        angles = {k[:-4]: _angle(keys[k], f"motion.{k}") for k in tables}
        angles.setdefault("theta", FourierSeries(0.0, (), ()))
    else:
        key = files[0]
        path = _file(keys[key], key, base, "motion")
        where = f"[motion] {key} = {keys[key]!r}"
        read[f"[motion] {key}"] = str(path)
        with _at(where):
            if key == "kinematics_ini":
                ini = read_kinematics_ini(path)
                angles = {"phi": ini.phi, "alpha": ini.alpha, "theta": ini.theta}
            elif key == "angles_csv":
                angles = _logged_angles(read_csv(path), "", frequency, where, periodic=True)
            else:
                log = read_t_file(path, restarts="supersede")
                notes += log.provenance["trimmed"]
                log = drop_end_spikes(log, path, notes)  # WABBIT's row at time_max
                angles = _logged_angles(log, "_" + table.side[0], frequency, where, periodic=False)
    attitude = tuple(
        np.radians((table.body_roll_deg, table.body_pitch_deg, table.body_yaw_deg)).tolist()
    )
    return (
        dict(
            side=table.side,
            stroke_plane=float(np.radians(table.stroke_plane_deg)),
            body_attitude=attitude,
            pivot=table.pivot,
            free_stream=table.free_stream,
            **angles,
        ),
        read,
        notes,
    )


def rigid_case_from_dict(
    data: dict, base=".", default_name: str = "case", provenance: dict | None = None
) -> RigidCase:
    """Build a :class:`~ubet.rigid.RigidCase` from the parsed TOML mapping of a rigid-wing
    case file (``[motion]``; schema: :class:`RigidFile`); files it names are read relative to
    ``base``."""
    if "kinematics" in data:
        raise CaseFileError(
            "the case file has [kinematics] (the paper's hover kinematics) and "
            "[motion] (rigid-wing kinematics); give one of them"
        )
    file = parse(RigidFile, data, "", CaseFileError)
    f = positive(file.conditions.frequency, "[conditions] frequency f [Hz]", CaseFileError)
    rho = positive(file.conditions.density, "[conditions] density rho [kg/m^3]", CaseFileError)
    with _at("[wing]"):
        wing, wing_files = _wing(file.wing, base)
    kwargs, motion_files, notes = _motion(file.motion, base, f)
    with _at("[motion]"):
        motion = WingAngleMotion(**kwargs)
    prov = {**(provenance or {}), **wing_files, **motion_files}
    if notes:
        prov["notes"] = notes
    meta, numerics = given(file.case), file.numerics
    with _at("[numerics]"):
        case = RigidCase(
            motion,
            wing,
            f,
            rho,
            file.coefficients,
            numerics.n_time,
            numerics.n_span,
            file.model.induced_velocity,
            numerics.cycle,
            viscosity=file.conditions.viscosity,
            name=meta.pop("name", default_name),
            provenance=prov,
            **meta,
        )
    for q in ("phi", "alpha", "theta"):
        series = getattr(motion, q)
        if isinstance(series, LoggedSeries):
            try:  # t = 0 too: simulate_rigid takes the stroke amplitude over wingbeat 0
                series.evaluate(np.r_[0.0, case.times()])
            except KinematicsError:
                raise CaseFileError(
                    f"[numerics] cycle = {case.cycle}: the logged angles ({q}) cover t/T = "
                    f"{series.t[0] * f:g} .. {series.t[-1] * f:g}; wingbeat {case.cycle} and "
                    "t = 0 (the stroke amplitude of U = 2 Phi r2 f is taken over wingbeat 0) "
                    "must lie inside"
                ) from None
    return case


def check_output_dir(folder) -> Path:
    """Raise :class:`OutputError` unless ``folder`` is, or can be made, a writable folder: it
    must not be (or lie under) a regular file, and a probe file (or, where the folder does not
    exist yet, a probe folder in its nearest existing parent) must be creatable there. Nothing
    is left behind. Returns the folder."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(
            f"output folder {str(folder)!r} is a file, not a folder; choose another output folder"
        )
    anchor = folder
    while not anchor.exists():
        if anchor.is_symlink():
            raise OutputError(f"output folder {str(folder)!r}: {str(anchor)!r} is a broken link")
        if anchor.parent == anchor:
            break
        anchor = anchor.parent
    if anchor.exists() and not anchor.is_dir():
        raise OutputError(
            f"output folder {str(folder)!r} lies under {str(anchor)!r}, which is "
            "a file, not a folder; choose another output folder"
        )
    try:  # only creating something tells (root may write where permissions say no; /proc)
        if anchor == folder:
            fd, probe = tempfile.mkstemp(dir=folder, prefix=".ubet-probe-")
            os.close(fd)
            os.unlink(probe)
        else:
            os.rmdir(tempfile.mkdtemp(dir=anchor, prefix=".ubet-probe-"))
    except OSError as err:
        raise OutputError(
            f"cannot write to output folder {str(folder)!r}: creating anything in "
            f"{str(anchor)!r} fails ({err.strerror or err}); choose another "
            "output folder"
        ) from None
    return folder


def check_writable(paths, overwrite: bool) -> None:
    """Raise :class:`OutputExistsError` if any path exists and ``overwrite`` is false, and
    :class:`OutputError` if a path is a folder or its folder cannot be written
    (:func:`check_output_dir`)."""
    paths = [Path(p) for p in paths]
    folders = [p for p in paths if p.is_dir()]
    if folders:
        raise OutputError(
            f"output {', '.join(map(str, folders))} is a folder where a file "
            "belongs; choose another output name"
        )
    for folder in dict.fromkeys(p.parent for p in paths):
        check_output_dir(folder)
    existing = [str(p) for p in paths if p.exists() or p.is_symlink()]
    if existing and not overwrite:
        raise OutputExistsError(
            f"output exists and would be overwritten: {', '.join(existing)}; choose another "
            "output folder or pass overwrite (--overwrite on the command line)"
        )


@contextmanager
def atomic_path(path):
    """Write a file atomically: yields a temporary name in the same folder, which replaces
    ``path`` (``os.replace``) only when the block succeeds; on failure it is removed, and any
    earlier ``path`` is untouched."""
    path = Path(path)
    # a fresh name, not a file made by mkstemp: the writer creates it with the usual
    # permissions (mkstemp's are owner-only)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def check_finite(ds: xr.Dataset) -> None:
    """Raise :class:`NonFiniteError` naming the first result variable (with its unit) that holds
    NaN or inf: the inputs overflow double precision; checked before anything is written."""
    for name, var in {**ds.coords, **ds.data_vars}.items():
        if not np.issubdtype(var.dtype, np.number):
            continue
        values = np.asarray(var.values)
        bad = ~np.isfinite(values)
        if np.any(bad):
            unit = var.attrs.get("units", "")
            raise NonFiniteError(
                f"the result {name}{f' [{unit}]' if unit else ''} is not finite in "
                f"{int(bad.sum())} of {values.size} values (first {float(values[bad][0])}): the "
                "inputs overflow double precision (check frequency, sizes, coefficients); "
                "nothing was written"
            )


def _check_columns(cols: dict) -> None:
    for label, values in cols.items():
        values = np.asarray(values, dtype=float)
        bad = ~np.isfinite(values)
        if np.any(bad):
            raise NonFiniteError(
                f"column {label} is not finite in {int(bad.sum())} of "
                f"{values.size} rows (first {float(values[bad][0])}): the inputs "
                "overflow double precision; nothing was written"
            )


_SHORT = {"total": "", "translational": "_trans", "rotational": "_rot", "added_mass": "_am"}
_UNITS = {
    "N": "N",
    "N m": "N m",
    "1": "-",
    "W": "W",
    "rad s-1": "rad/s",
    "m s-1": "m/s",
    "rad": "deg",
}
# hover results (ubet.simulate): the wing-frame loads and the paper's (Eqs. 18-20, section 3.2,
# and their normalised versions); the time series put the first first, the summary the second
_HOVER_WING = ("F_zeta", "F_eta", "M_xi")
_HOVER_PAPER: tuple[str, ...] = ("L", "D", "M_f", "X", "Y", "Z", "M")
_HOVER_PAPER += ("L_plus", "D_plus", "M_f_plus", "Y_plus", "Z_plus", "M_plus")
# rigid-wing results (ubet.rigid.simulate_case), in this order in the CSV files
_RIGID = (
    "phi",
    "alpha",
    "theta",
    "F_global",
    "M_global",
    "F_body",
    "M_body",
    "F_wing",
    "M_xi",
    "P_aero",
    "F_global_plus",
    "F_body_plus",
    "omega_body",
    "aoa_r2",
    "v_t_r2",
)


def _label(name, unit, comp=None, axis=None):
    """Column name with unit: ``L_trans [N]``, ``L+ [-]``, ``F_global_x+_am [-]``."""
    base, plus = (name[:-5], "+") if name.endswith("_plus") else (name, "")
    return (
        f"{base}{'_' + axis if axis else ''}{plus}{_SHORT[str(comp)] if comp else ''} "
        f"[{_UNITS[unit]}]"
    )


def _is_rigid(ds: xr.Dataset) -> bool:
    return "F_global" in ds.data_vars


def _rigid_columns(ds: xr.Dataset, names=_RIGID):
    """Label -> values of every component and axis of the rigid-wing variables ``names``
    (angles in degrees)."""
    cols = {}
    for name in names:
        var = ds[name]
        unit = var.attrs["units"]
        for comp in var.component.values if "component" in var.dims else [None]:
            for axis in var.axis.values if "axis" in var.dims else [None]:
                v = var.sel(
                    {k: x for k, x in (("component", comp), ("axis", axis)) if x is not None}
                ).values
                cols[_label(name, unit, comp, axis)] = np.degrees(v) if unit == "rad" else v
    return cols


def _columns(ds: xr.Dataset):
    cols = {"t [s]": ds.time.values, "t/T [-]": ds.t_over_T.values}
    if _is_rigid(ds):
        return {**cols, **_rigid_columns(ds, [n for n in _RIGID if n in ds])}
    f = ds.attrs["frequency_Hz"]
    cols.update(
        {
            "psi [deg]": np.degrees(ds.psi.values),
            "dpsi+ [-]": ds.dpsi.values / f,
            "theta_r_mean [deg]": np.degrees(ds.theta_r_mean.values),
            "aoa_mean [deg]": np.degrees(ds.aoa_mean.values),
            "stroke [-]": ds.stroke.values,
        }
    )
    for name in _HOVER_WING + _HOVER_PAPER:
        for comp in ds.component.values:
            cols[_label(name, ds[name].attrs["units"], comp)] = ds[name].sel(component=comp).values
    return cols


def write_timeseries_csv(ds: xr.Dataset, path, overwrite: bool = False) -> Path:
    """One row per time step, one header row with units (``L [N]``, ``L+ [-]``; for a
    rigid-wing result ``F_global_x [N]``, ``M_global_x [N m]`` about the pivot, ``P_aero [W]``,
    each also per component: ``F_global_x_trans [N]``)."""
    path = Path(path)
    check_writable([path], overwrite)
    cols = _columns(ds)
    _check_columns(cols)
    data = np.column_stack(list(cols.values()))
    header = ",".join(cols)
    with atomic_path(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def write_summary_csv(ds: xr.Dataset, path, overwrite: bool = False) -> Path:
    """Cycle means of every force and moment (and, for a rigid wing, power), total and per
    component: one row per quantity (and axis)."""
    path = Path(path)
    check_writable([path], overwrite)
    means = ds.mean("time")
    lines = ["quantity,unit," + ",".join(str(c) for c in ds.component.values)]
    if _is_rigid(ds):
        rows = [
            (name, axis)
            for name in _RIGID
            if "component" in ds[name].dims
            for axis in (ds.axis.values if "axis" in ds[name].dims else [None])
        ]
    else:
        rows = [(name, None) for name in _HOVER_PAPER + _HOVER_WING]
    for name, axis in rows:
        label, unit = _label(name, ds[name].attrs["units"], axis=axis)[:-1].split(" [")
        m = means[name] if axis is None else means[name].sel(axis=axis)
        _check_columns({f"cycle mean of {label} [{unit}]": m.values})
        vals = ",".join(f"{float(v):.8g}" for v in m.values)
        lines.append(f"{label},{unit},{vals}")
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    return path


def write_netcdf(ds: xr.Dataset, path, overwrite: bool = False) -> Path:
    """The whole Dataset (units and case attributes included) as netCDF-4 via h5netcdf."""
    path = Path(path)
    check_writable([path], overwrite)
    check_finite(ds)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return path
