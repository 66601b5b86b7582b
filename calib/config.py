"""Calibration configuration files (TOML) -> :class:`calib.model.CalibrationSpec`.

```toml
[calibration]
family = "fourier"       # flexible curves; or "dickinson", "sine"
likelihood = "periodic"  # zero-mean periodic discrepancy + white noise; or "ar1", "iid"
terms = ["rotational_drag", "added_mass_pitch", "added_mass_tangential",
         "added_mass_pitch_chordwise", "spanwise_drag"]
draws = 1000
tune = 1000
chains = 4
cores = 2
target_accept = 0.95

[[case]]                 # one or more; coefficients are shared by all cases
name = "housefly"
reference = "housefly"   # a bundled reference case: bumblebee, housefly, robofly, plate_EXP
refdata = "../shared/refdata"   # optional, where the public reference data are
cycle = 1                # optional wingbeat (reference cases have a default)

[[case]]                 # or any WABBIT/FLUSI run folder (PARAMS.ini, kinematics ini, *.t logs)
name = "my_run"
run = "path/to/run"      # everything below is optional
cycle = 1                # wingbeat [k, k+1); default: the last whole one in the logs
side = "right"           # which wing's forces_<side>wing.t / moments_<side>wing.t
kinematics = "auto"      # "ini", "log" (the logged angles) or "auto" (the ini where it
                         # reproduces the log to 0.1 deg, else the log)
kinematics_file = "kinematics_compens.ini"   # instead of the one PARAMS.ini names
wing_file = "wing_outline.csv"               # wing-shape ini or outline CSV instead
grid = "start"           # t = k + i/n_time ("mid": k + (i + 1/2)/n_time)
channels = ["Fx", "Fy", "Fz"]   # Fx Fy Fz Mx My Mz (about the pivot) P L D M_xi
n_time = 200             # model time steps per wingbeat
channels = ["Fx", "Fy", "Fz"]
cycle_means = { Fz = [1.24, 0.05] }   # optional extra likelihood: mean and sd of a cycle mean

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
```
Paths are relative to the configuration file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ubet.errors import check_keys
from ubet.io import read_toml

from .likelihood import KINDS
from .model import CalibrationCase, CalibrationError, CalibrationSpec
from .priors import FAMILIES, LIBRARY_TERMS, priors_from_toml

__all__ = ["load_config", "case_from_table", "spec_for_run"]

TOP = ("calibration", "case", "priors")
CALIBRATION = ("family", "likelihood", "terms", "draws", "tune", "chains", "cores",
               "target_accept")
CASE = ("name", "reference", "refdata", "run", "cycle", "n_time", "n_span", "channels",
        "case_file", "data", "cycle_means", "side", "kinematics", "kinematics_file", "wing_file",
        "grid", "periodic")
RUN_KEYS = ("side", "kinematics", "kinematics_file", "wing_file", "grid")


def load_config(path) -> CalibrationSpec:
    path = Path(path)
    data = read_toml(path, CalibrationError, "configuration file")
    check_keys(data, TOP, f"{path} (sections)", CalibrationError)
    cal = data.get("calibration", {})
    if not isinstance(cal, dict):
        raise CalibrationError(f"{path}: [calibration] must be a table")
    check_keys(cal, CALIBRATION, "[calibration]", CalibrationError)
    sampler = _sampler_options(cal, path)     # cheap checks first: before any case is read
    family = cal.get("family", "fourier")
    if not isinstance(family, str) or family not in FAMILIES:
        raise CalibrationError(f"{path}: [calibration] family must be one of "
                               f"{', '.join(FAMILIES)}, got {family!r}")
    likelihood = cal.get("likelihood", "periodic")
    if not isinstance(likelihood, str) or likelihood not in KINDS:
        raise CalibrationError(f"{path}: [calibration] likelihood must be one of "
                               f"{', '.join(KINDS)}, got {likelihood!r}")
    terms = cal.get("terms", list(LIBRARY_TERMS))
    if not isinstance(terms, list) or not all(isinstance(t, str) for t in terms):
        raise CalibrationError(f"[calibration] terms must be a list of names from "
                               f"{', '.join(LIBRARY_TERMS)}, got {terms!r}")
    check_keys(dict.fromkeys(terms), list(LIBRARY_TERMS), "[calibration] terms",
               CalibrationError)
    terms = tuple(terms)
    tables = data.get("case")
    if not isinstance(tables, list) or not tables:
        raise CalibrationError(f"{path}: needs one or more [[case]] tables")
    if not all(isinstance(t, dict) for t in tables):
        raise CalibrationError(f"{path}: every [[case]] must be a table")
    for t in tables:    # names become file names (bands_<name>.png): checked before any work
        name = t.get("name")
        if name is not None and (not isinstance(name, str) or set(name) & set("/\\")):
            raise CalibrationError(f"{path}: [[case]] name must be a string without / or \\ "
                                   f"(it names output files), got {name!r}")
    if not isinstance(data.get("priors", {}), dict):
        raise CalibrationError(f"{path}: [priors] must be a table")
    priors = priors_from_toml(data.get("priors", {}), family, terms)
    cases = tuple(case_from_table(t, family, path.parent, terms) for t in tables)
    return CalibrationSpec(cases, family=family, likelihood=likelihood, terms=terms,
                           priors=priors, **sampler)


#: the sampler options of [calibration]: default, smallest and largest value
SAMPLER = {"draws": (1000, 1, 10**6), "tune": (1000, 0, 10**6), "chains": (4, 1, 256),
           "cores": (2, 1, 1024)}


def _sampler_options(cal: dict, path) -> dict:
    """draws, tune, chains, cores (whole numbers: no bools, no truncation of 50.7) and
    target_accept (in (0, 1)) of [calibration], or a CalibrationError naming the key."""
    out = {}
    for key, (default, low, high) in SAMPLER.items():
        v = cal.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
            raise CalibrationError(f"{path}: [calibration] {key} must be a whole number from "
                                   f"{low} to {high}, got {v!r}")
        out[key] = v
    v = cal.get("target_accept", 0.95)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 < v < 1.0:
        raise CalibrationError(f"{path}: [calibration] target_accept must be a number between "
                               f"0 and 1 (exclusive; 0.8 .. 0.99 is usual), got {v!r}")
    out["target_accept"] = float(v)
    return out


def case_from_table(table: dict, family: str, base: Path,
                    terms=tuple(LIBRARY_TERMS)) -> CalibrationCase:
    check_keys(table, CASE, "[[case]]", CalibrationError)
    name = table.get("name")
    if not name:
        raise CalibrationError("every [[case]] needs a name")
    channels = table.get("channels")
    if not isinstance(channels, list) or not channels:
        raise CalibrationError(f"case {name!r}: channels = [...] is required")
    means = {}
    for ch, v in table.get("cycle_means", {}).items():
        if not isinstance(v, list) or len(v) != 2 or not v[1] > 0:
            raise CalibrationError(f"case {name!r}: cycle_means.{ch} must be [mean, sd > 0]")
        means[ch] = (float(v[0]), float(v[1]))
    sources = [k for k in ("reference", "run", "case_file") if k in table]
    if len(sources) != 1:
        raise CalibrationError(f"case {name!r}: give exactly one of reference = <bundled case>, "
                               "run = <solver run folder> or case_file + data"
                               + (f" (got {', '.join(sources)})" if sources else ""))
    n_time = table.get("n_time", 200)
    if isinstance(n_time, bool) or not isinstance(n_time, int) or not 8 <= n_time <= 100000:
        raise CalibrationError(f"case {name!r}: n_time must be a whole number from 8 to 100000, "
                               f"got {n_time!r}")
    extra = [k for k in RUN_KEYS if k in table]
    if extra and "case_file" in table:
        raise CalibrationError(f"case {name!r}: {', '.join(extra)} apply to run folders and "
                               "reference runs, not to case_file + data")
    if "case_file" in table:
        return _user_case(name, table, channels, n_time, family, base, means, terms)
    from ubet.errors import CFDDataError
    from ubet.io.refcases import ALL, DEFAULT_REFDATA
    from ubet.io.runs import REFERENCE_RUNS, run_case

    options = {"n_time": n_time}
    for key in ("cycle", "n_span", *RUN_KEYS):
        if key in table:
            value = table[key]
            options[key] = base / value if key in ("kinematics_file", "wing_file") else value
    try:
        if "run" in table:
            folder = base / table["run"]
            ref = run_case(folder, name=name, **options)
            origin = {"run": str(folder)}
        else:
            key = table["reference"]
            if key not in ALL:
                raise CalibrationError(f"case {name!r}: unknown reference case {key!r}; valid: "
                                       f"{', '.join(ALL)} (or run = <your run folder>)")
            refdata = base / table["refdata"] if "refdata" in table else DEFAULT_REFDATA
            if not refdata.is_dir():
                raise CalibrationError(f"case {name!r}: reference data not found at {refdata}")
            if key not in REFERENCE_RUNS:
                bad = [k for k in options if k != "n_time" and k != "cycle"]
                if bad:
                    raise CalibrationError(f"case {name!r}: {', '.join(bad)} apply to run "
                                           f"folders, not to the reference case {key!r}")
            ref = ALL[key](refdata, **options)
            origin = {"reference": key}
    except CFDDataError as err:
        raise CalibrationError(f"case {name!r}: {err}") from None
    missing = [c for c in channels if c not in ref.reference]
    if missing:
        raise CalibrationError(f"case {name!r}: the reference data have no channel "
                               f"{', '.join(missing)}; available: {', '.join(ref.reference)}")
    run = _select(ref.model, channels)
    return CalibrationCase.from_run(
        name, run, ref.t, {c: ref.reference[c] for c in channels},
        {c: ref.units[c] for c in channels}, family,
        provenance={**origin, "notes": list(ref.notes), **ref.provenance},
        cycle_means=means, terms=terms)


def _select(model, channels):
    def run(co):
        out = model(co, induced_velocity=False)
        return {c: out[c] for c in channels}
    return run


def _user_case(name, table, channels, n_time, family, base, means, terms):
    import dataclasses

    from ubet.io import load_case
    from ubet.io.reference import read_csv
    from ubet.simulate import Discretisation

    from .data import hover_run, model_unit, rigid_run

    if "data" not in table:
        raise CalibrationError(f"case {name!r}: case_file needs data = <CSV time history>")
    case = load_case(base / table["case_file"])
    rigid = hasattr(case, "motion")      # a rigid-wing case file ([motion])
    if rigid:
        f, n_span = case.frequency, int(table.get("n_span", case.n_span))
    else:
        case = dataclasses.replace(case, discretisation=Discretisation(
            n_time, int(table.get("n_span", case.discretisation.n_span))))
        f = case.conditions.frequency
    hist = read_csv(base / table["data"], frequency=f)
    missing = [c for c in channels if c not in hist.channels]
    if missing:
        raise CalibrationError(f"case {name!r}: {table['data']} has no channel "
                               f"{', '.join(missing)}; it has {', '.join(hist.channels)}")
    for c in channels:    # the model's channels are SI (or normalised, '-')
        want = model_unit(c)
        if hist.units[c] != want:
            raise CalibrationError(f"case {name!r}: {table['data']} column {c} is in "
                                   f"[{hist.units[c]}], but the model's {c} is in [{want}]; "
                                   f"convert the column to {want}")
    cycle = int(table.get("cycle", hist.complete_cycles()[-1] if hist.complete_cycles() else 0))
    t = np.arange(n_time) / (n_time * f)
    one = hist.cycle(cycle)
    periodic = table.get("periodic")
    if periodic is not None and not isinstance(periodic, bool):
        raise CalibrationError(f"case {name!r}: periodic must be true or false, got "
                               f"{periodic!r}")
    if periodic is None:   # one wingbeat sampled without its end point: wrap around
        periodic = bool(one.time[-1] < t[-1] + cycle / f)
    one = (one.resample(t + cycle / f, method="cubic", periodic=periodic)
           if one.time.size > 3 else one)
    observed = {c: one.channel(c) for c in channels}
    run = (rigid_run(case.motion, case.wing, f, case.density, t + cycle / f, n_span,
                     tuple(channels)) if rigid else hover_run(case, tuple(channels)))
    return CalibrationCase.from_run(name, run, t, observed,
                                    {c: hist.units[c] for c in channels}, family,
                                    provenance={"case_file": str(base / table["case_file"]),
                                                "data": str(base / table["data"]),
                                                "cycle": cycle}, cycle_means=means,
                                    terms=terms, period=1.0 / f)


def spec_for_run(folder, channels=None, cycle=None) -> CalibrationSpec:
    """The default calibration of one run folder (``ubet calibrate --run``): the default
    family, likelihood, terms and priors, the channels given (default Fx, Fy, Fz)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise CalibrationError(f"{folder}: not a folder; --run takes a solver's run folder")
    table = {"name": folder.resolve().name, "run": str(folder.resolve()),
             "channels": list(channels or ("Fx", "Fy", "Fz"))}
    if cycle is not None:
        table["cycle"] = cycle
    case = case_from_table(table, "fourier", Path.cwd())
    return CalibrationSpec((case,))
