"""Calibration configuration files (TOML) -> :class:`calib.model.CalibrationSpec`.

```toml
[calibration]
family = "fourier"       # flexible curves; or "spline" (local), "dickinson", "sine"
likelihood = "periodic"  # zero-mean periodic discrepancy + white noise; or "ar1", "iid"
terms = ["rotational_drag", "added_mass_pitch", "added_mass_tangential",
         "added_mass_pitch_chordwise", "spanwise_drag", "spanwise_outflow",
         "skin_friction"]   # the default; skin_friction needs each case's viscosity
draws = 1000
tune = 1000
chains = 4
cores = 2
target_accept = 0.95
sampler = "auto"         # numpyro if installed and >= 400 draws, else PyMC; or "pymc", "numpyro"
hold_means = 0.02        # each channel's observed cycle mean observed once more, sd 2% of
                         # itself (channels with |mean| > 0.2 RMS); 0: off

[[case]]                 # one or more; coefficients are shared by all cases
name = "housefly"
reference = "housefly"   # a bundled reference case: bumblebee, housefly, robofly, plate_EXP
refdata = "../shared/refdata"   # optional, where the public reference data are
cycle = 1                # optional wingbeat (reference cases have a default)

[[case]]                 # or any WABBIT/FLUSI run folder (PARAMS.ini, kinematics ini, *.t logs)
name = "my_run"
run = "path/to/run"      # everything below is optional
cycle = 1                # wingbeat [k, k+1); default: the last whole one in the logs
side = "right"           # which wing's forces_<side>wing.t / moments_<side>wing.t (default
                         # right, or left where PARAMS.ini has only the left wing)
kinematics = "auto"      # "ini", "log" (the logged angles) or "auto" (the ini where it
                         # reproduces the log to 0.1 deg, else the log)
kinematics_file = "kinematics_compens.ini"   # instead of the one PARAMS.ini names
wing_file = "wing_outline.csv"               # wing-shape ini or outline CSV instead
grid = "start"           # t = k + i/n_time ("mid": k + (i + 1/2)/n_time)
channels = ["Fx", "Fy", "Fz"]   # Fx Fy Fz Mx My Mz (about the pivot) P L D M_xi
n_time = 200             # model time steps per wingbeat
cycle_means = { Fz = [1.24, 0.05] }   # optional: a cycle mean and its sd, instead of the held one

[[case]]                 # or your own data: a case file and a CSV time history
name = "my_wing"
case_file = "my_wing.toml"        # schema in the README (hover kinematics)
data = "my_wing_cfd.csv"          # header with units: t [s], L [N], D [N], ...
periodic = true                   # optional: the data are one wingbeat, wrap around (default:
                                  # when the samples end before the model's last time)
channels = ["L", "D", "M_f"]

[priors.rotational_drag] # optional overrides; see calib/priors.py for the defaults
dist = "truncated_normal"
mu = 3.0
sigma = 1.0
lower = 0.0
upper = 10.0

[priors.delay_rotational_drag]   # the delayed fraction of a delayed term (also
fixed = 0.0                      # delay_added_mass_tangential, delay_added_mass_pitch_chordwise):
                                 # fitted by default, prior sd 0.2 about 0.4 / 1.0 / 0.7; 0: none
```
Paths are relative to the configuration file. The keys, their types and defaults are the fields
of :class:`ConfigFile`, :class:`CalibrationTable` and :class:`CaseTable`, read by
:mod:`ubet.io.tables` (a wrong type is a one-line error naming the file, table, key, the type
expected and the value given).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from ubet.io import read_toml
from ubet.io.tables import default_of, given, key, parse
from ubet.rigid import RigidCase

from .likelihood import CYCLE_MEAN_REL_SD, KINDS, cycle_mean_observations
from .model import SAMPLERS, CalibrationCase, CalibrationError, CalibrationSpec
from .priors import FAMILIES, LIBRARY_TERMS, PriorError, priors_from_toml

__all__ = [
    "load_config",
    "case_from_table",
    "spec_for_run",
    "ConfigFile",
    "CalibrationTable",
    "CaseTable",
]


def _spec(name):
    return default_of(CalibrationSpec, name)


@dataclass(frozen=True)
class CalibrationTable:
    """``[calibration]``: the model (coefficient family, likelihood, library terms) and the
    sampler; the defaults are :class:`~calib.model.CalibrationSpec`'s."""

    family: str = key(_spec("family"), choices=tuple(FAMILIES))
    likelihood: str = key(_spec("likelihood"), choices=tuple(KINDS))
    terms: tuple[str, ...] = key(_spec("terms"), choices=tuple(LIBRARY_TERMS))
    draws: int = key(_spec("draws"), low=1, high=10**6)
    tune: int = key(_spec("tune"), low=0, high=10**6)
    chains: int = key(_spec("chains"), low=1, high=256)
    cores: int = key(_spec("cores"), low=1, high=1024)
    target_accept: float = _spec("target_accept")
    sampler: str = key(_spec("sampler"), choices=SAMPLERS)
    hold_means: float = key(
        CYCLE_MEAN_REL_SD,
        low=0.0,
        high=1.0,
        doc="relative sd of each channel's held cycle mean (0: none)",
    )

    def __post_init__(self):
        if not 0.0 < self.target_accept < 1.0:
            raise CalibrationError(
                f"target_accept must be a number between 0 and 1 "
                f"(exclusive; 0.8 .. 0.99 is usual), got "
                f"{self.target_accept:g}"
            )


@dataclass(frozen=True)
class CaseTable:
    """One ``[[case]]``: exactly one of ``reference`` (a bundled case), ``run`` (a solver run
    folder) or ``case_file`` with ``data``; paths are relative to the configuration file.
    The keys marked ``run`` apply to run folders and reference runs only."""

    name: str = key(doc="it names output files: bands_<name>.png")
    channels: tuple[str, ...] = key()
    reference: str | None = None
    refdata: str | None = None
    run: str | None = None
    case_file: str | None = None
    data: str | None = None
    cycle: int | None = key(None, low=0)
    n_time: int = key(200, low=8, high=100000)
    n_span: int | None = key(None, low=2)
    cycle_means: dict[str, tuple[float, float]] = key(default_factory=dict, doc="[mean, sd]")
    periodic: bool | None = None
    side: Literal["right", "left"] | None = key(None, run=True)
    kinematics: Literal["ini", "log", "auto"] | None = key(None, run=True)
    kinematics_file: str | None = key(None, run=True)
    wing_file: str | None = key(None, run=True)
    grid: Literal["start", "mid", "auto"] | None = key(None, run=True)
    start_duration: float | None = key(
        None, low=0.0, high=0.5, run=True, doc="wingbeats; 0: no impulse of the start from rest"
    )

    def __post_init__(self):
        if not self.name or set(self.name) & set("/\\"):
            raise CalibrationError(
                f"name must be a string without / or \\ (it names output files), got {self.name!r}"
            )
        if not self.channels:
            raise CalibrationError(
                f"case {self.name!r}: channels = [...] needs one or more channels"
            )
        for ch, (_, sd) in self.cycle_means.items():
            if not sd > 0:
                raise CalibrationError(
                    f"case {self.name!r}: cycle_means.{ch} must be [mean, sd > 0], got sd = {sd:g}"
                )
        sources = [k for k in ("reference", "run", "case_file") if getattr(self, k) is not None]
        if len(sources) != 1:
            raise CalibrationError(
                f"case {self.name!r}: give exactly one of reference = <bundled case>, run = "
                "<solver run folder> or case_file + data"
                + (f" (got {', '.join(sources)})" if sources else "")
            )
        extra = [k for k in self.run_keys() if getattr(self, k) is not None]
        if extra and self.case_file is not None:
            raise CalibrationError(
                f"case {self.name!r}: {', '.join(extra)} apply to run "
                "folders and reference runs, not to case_file + data"
            )

    @classmethod
    def run_keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in cls.__dataclass_fields__.values() if f.metadata.get("run"))


@dataclass(frozen=True)
class ConfigFile:
    """A calibration configuration file: ``[calibration]``, one or more ``[[case]]`` (parsed
    by :func:`case_from_table`, after every table of the file is checked) and ``[priors]``
    (checked by :func:`calib.priors.priors_from_toml`)."""

    case: tuple[dict, ...]
    calibration: CalibrationTable = key(default_factory=CalibrationTable)
    priors: dict = key(default_factory=dict)

    def __post_init__(self):
        if not self.case:
            raise CalibrationError("needs one or more [[case]] tables")
        for i, table in enumerate(self.case):  # cheap checks first: before any case is read
            name = table.get("name")
            parse(
                CaseTable,
                table,
                f"[[case]] #{i + 1}" + (f" {name!r}" if isinstance(name, str) else ""),
                CalibrationError,
            )


def load_config(path) -> CalibrationSpec:
    """A calibration configuration file (schema: :class:`ConfigFile`) as a
    :class:`~calib.model.CalibrationSpec`; every error is one line naming the file."""
    path = Path(path)
    data = read_toml(path, CalibrationError, "configuration file")
    try:
        cfg = parse(ConfigFile, data, "", CalibrationError)
        cal = cfg.calibration
        priors = priors_from_toml(cfg.priors, cal.family, cal.terms)
        asked = "terms" in data.get("calibration", {}) or "skin_friction" in cfg.priors
        cases, terms = _cases(cfg.case, cal.family, path.parent, cal.terms, asked, cal.hold_means)
        if terms != cal.terms:
            priors = priors_from_toml(cfg.priors, cal.family, terms)
        return CalibrationSpec(
            cases,
            family=cal.family,
            likelihood=cal.likelihood,
            terms=terms,
            priors=priors,
            draws=cal.draws,
            tune=cal.tune,
            chains=cal.chains,
            cores=cal.cores,
            target_accept=cal.target_accept,
            sampler=cal.sampler,
        )
    except (CalibrationError, PriorError) as err:  # the configuration's own errors
        if str(err).startswith(f"{path}:"):
            raise
        raise type(err)(f"{path}: {err}") from None


def _cases(tables, family, base, terms, asked, hold_means):
    """``(cases, terms)``: the ``[[case]]`` tables with ``terms``, or, where a case gives no
    viscosity and the skin friction was not ``asked`` for by name (the default library), with
    ``terms`` less the skin friction, each case's notes saying why; asked for, that is an
    error."""
    try:
        return tuple(
            case_from_table(t, family, base, terms, None, hold_means) for t in tables
        ), terms
    except NoViscosityError as err:
        if asked:
            raise CalibrationError(str(err)) from None
        terms = tuple(t for t in terms if t != "skin_friction")
        cases = tuple(case_from_table(t, family, base, terms, str(err), hold_means) for t in tables)
        return cases, terms


def _held_means(observed, explicit, hold_means, notes):
    """The case's cycle-mean observations: each channel's own observed cycle mean with sd
    ``hold_means`` times its magnitude (:func:`calib.likelihood.cycle_mean_observations`;
    none for 0), where the table gives none of its own (``explicit``); a line for the notes."""
    held = {}
    if hold_means > 0:
        held = {
            ch: v
            for ch, v in cycle_mean_observations(observed, hold_means).items()
            if ch not in explicit
        }
    if held:
        notes.append(
            f"cycle means of {', '.join(held)} held to {100 * hold_means:g}% of themselves "
            "(an extra observation each; hold_means = 0 leaves them to the discrepancy model)"
        )
    return {**held, **explicit}


class NoViscosityError(CalibrationError):
    """A case whose fluid viscosity is not known, calibrated with the skin friction."""


def _check_viscosity(name, viscosity, terms):
    if "skin_friction" in terms and viscosity is None:
        raise NoViscosityError(
            f"case {name!r} gives no fluid viscosity, which the skin friction needs (a run's "
            "PARAMS.ini nu, a case file's [conditions] viscosity): the library term "
            "skin_friction is left out"
        )


def case_from_table(
    table: dict,
    family: str,
    base: Path,
    terms=tuple(LIBRARY_TERMS),
    note=None,
    hold_means=CYCLE_MEAN_REL_SD,
) -> CalibrationCase:
    """One ``[[case]]`` table (schema: :class:`CaseTable`) as a
    :class:`~calib.model.CalibrationCase`; paths are relative to ``base``. Raises
    :class:`NoViscosityError` where ``terms`` hold the skin friction and the case gives no
    viscosity; ``note``: a line for the case's provenance notes (why a term was left out);
    ``hold_means``: the relative sd of each channel's held cycle mean (0: none)."""
    c = parse(CaseTable, table, "[[case]]", CalibrationError)
    name, channels = c.name, list(c.channels)
    means = dict(c.cycle_means)
    notes = [] if note is None else [note]
    if c.case_file is not None:
        return _user_case(c, family, base, means, terms, notes, hold_means)
    from ubet.errors import CFDDataError
    from ubet.io.refcases import ALL, DEFAULT_REFDATA
    from ubet.io.runs import REFERENCE_RUNS, run_case

    options = {
        "n_time": c.n_time,
        **{k: v for k, v in given(c).items() if k in ("cycle", "n_span", *CaseTable.run_keys())},
    }
    for k in ("kinematics_file", "wing_file"):
        if k in options:
            options[k] = base / options[k]
    try:
        if c.run is not None:
            folder = base / c.run
            ref = run_case(folder, name=name, **options)
            origin = {"run": str(folder)}
        else:
            ref_name = c.reference
            if ref_name not in ALL:
                raise CalibrationError(
                    f"case {name!r}: unknown reference case {ref_name!r}; "
                    f"valid: {', '.join(ALL)} (or run = <your run folder>)"
                )
            refdata = base / c.refdata if c.refdata is not None else DEFAULT_REFDATA
            if not refdata.is_dir():
                raise CalibrationError(f"case {name!r}: reference data not found at {refdata}")
            if ref_name not in REFERENCE_RUNS:
                bad = [k for k in options if k != "n_time" and k != "cycle"]
                if bad:
                    raise CalibrationError(
                        f"case {name!r}: {', '.join(bad)} apply to run "
                        f"folders, not to the reference case {ref_name!r}"
                    )
            ref = ALL[ref_name](refdata, **options)
            origin = {"reference": ref_name}
    except CFDDataError as err:
        raise CalibrationError(f"case {name!r}: {err}") from None
    _check_viscosity(name, ref.setup.get("viscosity"), terms)
    missing = [ch for ch in channels if ch not in ref.reference]
    if missing:
        raise CalibrationError(
            f"case {name!r}: the reference data have no channel "
            f"{', '.join(missing)}; available: {', '.join(ref.reference)}"
        )
    run = _select(ref.model, channels)
    observed = {ch: ref.reference[ch] for ch in channels}
    notes = list(ref.notes) + notes
    means = _held_means(observed, means, hold_means, notes)
    return CalibrationCase.from_run(
        name,
        run,
        ref.t,
        observed,
        {ch: ref.units[ch] for ch in channels},
        family,
        # the notes last: the run's own provenance has a shorter "notes" of the folder alone
        provenance={**origin, **ref.provenance, "notes": notes},
        cycle_means=means,
        terms=terms,
    )


def _select(model, channels):
    def run(co):
        out = model(co, induced_velocity=False)
        return {c: out[c] for c in channels}

    return run


def _user_case(c: CaseTable, family, base, means, terms, notes, hold_means):
    import dataclasses

    from ubet.io import load_case
    from ubet.io.reference import read_csv
    from ubet.simulate import Discretisation

    from .data import hover_run, model_unit, rigid_run

    name, channels, n_time = c.name, list(c.channels), c.n_time
    if c.data is None:
        raise CalibrationError(f"case {name!r}: case_file needs data = <CSV time history>")
    case = load_case(base / c.case_file)
    viscosity = case.viscosity if isinstance(case, RigidCase) else case.conditions.viscosity
    _check_viscosity(name, viscosity, terms)
    n_span = None
    if isinstance(case, RigidCase):  # a rigid-wing case file ([motion])
        f, n_span = case.frequency, case.n_span if c.n_span is None else c.n_span
    else:
        case = dataclasses.replace(
            case,
            discretisation=Discretisation(
                n_time, case.discretisation.n_span if c.n_span is None else c.n_span
            ),
        )
        f = case.conditions.frequency
    hist = read_csv(base / c.data, frequency=f)
    missing = [ch for ch in channels if ch not in hist.channels]
    if missing:
        raise CalibrationError(
            f"case {name!r}: {c.data} has no channel "
            f"{', '.join(missing)}; it has {', '.join(hist.channels)}"
        )
    for ch in channels:  # the model's channels are SI (or normalised, '-')
        want = model_unit(ch)
        if hist.units[ch] != want:
            raise CalibrationError(
                f"case {name!r}: {c.data} column {ch} is in "
                f"[{hist.units[ch]}], but the model's {ch} is in [{want}]; "
                f"convert the column to {want}"
            )
    cycles = hist.complete_cycles()
    cycle = c.cycle if c.cycle is not None else (cycles[-1] if cycles else 0)
    t = np.arange(n_time) / (n_time * f)
    one = hist.cycle(cycle)
    periodic = c.periodic
    if periodic is None:  # one wingbeat sampled without its end point: wrap around
        periodic = bool(one.time[-1] < t[-1] + cycle / f)
    one = (
        one.resample(t + cycle / f, method="cubic", periodic=periodic) if one.time.size > 3 else one
    )
    observed = {ch: one.channel(ch) for ch in channels}
    means = _held_means(observed, means, hold_means, notes)
    run = (
        rigid_run(
            case.motion,
            case.wing,
            f,
            case.density,
            t + cycle / f,
            n_span,
            tuple(channels),
            viscosity=viscosity,
        )
        if isinstance(case, RigidCase)
        else hover_run(case, tuple(channels))
    )
    return CalibrationCase.from_run(
        name,
        run,
        t,
        observed,
        {ch: hist.units[ch] for ch in channels},
        family,
        provenance={
            "case_file": str(base / c.case_file),
            "data": str(base / c.data),
            "cycle": cycle,
            "notes": notes,
        },
        cycle_means=means,
        terms=terms,
        period=1.0 / f,
    )


#: the run-folder options of the command line (``--wing-file``, ``--kinematics-file``,
#: ``--side``): the [[case]] keys of the same name, given to every run folder
RUN_OPTIONS = ("wing_file", "kinematics_file", "side")


def spec_for_run(folders, channels=None, cycle=None, **options) -> CalibrationSpec:
    """The default calibration of one or more run folders (``ubet calibrate --run A [B ...]``):
    the default family, likelihood, terms, priors and held cycle means, the channels given
    (default Fx, Fy, Fz) and the wingbeat ``cycle`` (default: each run's last whole one) of
    every run. Several runs are calibrated together: one posterior of the coefficients, each
    run with its own noise model, named by its folder (``<parent>_<folder>`` where two
    folders share a name). ``options``: :data:`RUN_OPTIONS` for every run (``wing_file``
    the planform and ``kinematics_file`` the kinematics ini in place of those PARAMS.ini
    names, ``side`` the wing)."""
    folders = [Path(folders)] if isinstance(folders, (str, Path)) else [Path(f) for f in folders]
    if not folders:
        raise CalibrationError("--run needs at least one run folder")
    for folder in folders:
        if not folder.is_dir():
            raise CalibrationError(f"{folder}: not a folder; --run takes a solver's run folder")
    if cycle is not None and (isinstance(cycle, bool) or not isinstance(cycle, int) or cycle < 0):
        raise CalibrationError(f"--cycle must be a whole wingbeat number >= 0, got {cycle!r}")
    unknown = sorted(set(options) - set(RUN_OPTIONS))
    if unknown:
        raise CalibrationError(f"unknown run option {unknown[0]}; valid: {', '.join(RUN_OPTIONS)}")
    options = {k: v for k, v in options.items() if v is not None}
    for k in ("wing_file", "kinematics_file"):
        if k in options:
            if not Path(options[k]).is_file():
                raise CalibrationError(f"--{k.replace('_', '-')} {options[k]}: no such file")
            options[k] = str(Path(options[k]).resolve())
    resolved = [f.resolve() for f in folders]
    twice = sorted({str(f) for f in resolved if resolved.count(f) > 1})
    if twice:
        raise CalibrationError(f"run folder given twice: {', '.join(twice)}")
    names = [f.name for f in resolved]
    tables = []
    for f in resolved:
        name = f.name if names.count(f.name) == 1 else f"{f.parent.name}_{f.name}"
        table = {"name": name, "run": str(f), "channels": list(channels or ("Fx", "Fy", "Fz"))}
        if cycle is not None:
            table["cycle"] = cycle
        tables.append({**table, **options})
    cases, terms = _cases(
        tables, "fourier", Path.cwd(), tuple(LIBRARY_TERMS), False, CYCLE_MEAN_REL_SD
    )
    return CalibrationSpec(cases, terms=terms)
