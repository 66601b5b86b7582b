"""Training the surrogate from a configuration file, and surrogate-corrected prediction.

```toml
[surrogate]
posterior = "calib_out/posterior.nc"   # optional: calibrated coefficients (posterior mean);
                                       # without it, each case's own (literature) coefficients
n_time = 200                           # samples per wingbeat
n_members = 5                          # ensemble size
seed = 0

[[case]]                               # reference cases bundled with ubet ...
reference = "bumblebee"                # bumblebee or housefly (stroke-plane L and D)
cycle = 2
refdata = "../shared/refdata"          # optional

[[case]]                               # ... or a hover case file with a CSV time history
case_file = "wing.toml"
data = "wing_cfd.csv"                  # header with units: t [s], L [N], D [N]
```
Paths are relative to the configuration file.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from ubet.errors import check_keys
from ubet.io import read_toml

from .features import CHANNELS, FEATURE_NAMES, SurrogateError, features, from_hover, from_rigid
from .model import ResidualSurrogate

__all__ = ["residual_cases_from_config", "train_from_config", "corrected"]

TOP = ("surrogate", "case")
SURROGATE = ("posterior", "n_time", "n_members", "seed")
CASE = ("reference", "cycle", "refdata", "case_file", "data", "name")


def _coefficients(posterior, base):
    if posterior is None:
        return None
    from calib.model import posterior_mean_coefficients
    from calib.predict import load_posterior

    if not isinstance(posterior, str) or not posterior:
        raise SurrogateError(f"[surrogate] posterior must be a file name (a string), got "
                             f"{posterior!r}")
    path = Path(posterior) if Path(posterior).is_absolute() else base / posterior
    return posterior_mean_coefficients(load_posterior(path, SurrogateError))


def residual_cases_from_config(path):
    path = Path(path)
    data = read_toml(path, SurrogateError, "configuration file")
    check_keys(data, TOP, f"{path} (sections)", SurrogateError)
    opts = data.get("surrogate", {})
    if not isinstance(opts, dict):
        raise SurrogateError(f"{path}: [surrogate] must be a table")
    check_keys(opts, SURROGATE, "[surrogate]", SurrogateError)
    tables = data.get("case")
    if not isinstance(tables, list) or not tables:
        raise SurrogateError(f"{path}: needs one or more [[case]] tables")
    base = path.parent
    where = f"{path}: [surrogate]"
    opts = {"n_time": _whole(opts, "n_time", 200, 8, 100000, where),
            "n_members": _whole(opts, "n_members", 5, 1, 100, where),
            "seed": _whole(opts, "seed", 0, 0, 2**32 - 1, where),
            "posterior": opts.get("posterior")}
    for k, t in enumerate(tables):
        if not isinstance(t, dict):
            raise SurrogateError(f"[[case]] #{k + 1} must be a table")
    co = _coefficients(opts["posterior"], base)
    cases = [_case(t, co, opts["n_time"], base) for t in tables]
    return cases, opts


def _whole(table, key, default, low, high, where="[surrogate]"):
    """``table[key]`` (or ``default``) as a whole number in [low, high], else SurrogateError
    (no bools, no truncation of 2.5)."""
    v = table.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise SurrogateError(f"{where} {key} must be a whole number from {low} to {high}, got "
                             f"{v!r}")
    return v


def _case(table, co, n_time, base):
    check_keys(table, CASE, "[[case]]", SurrogateError)
    if ("reference" in table) == ("case_file" in table):
        raise SurrogateError("each [[case]] needs either reference = ... or case_file + data")
    if "reference" in table:
        from ubet import Coefficients
        from ubet.io.refcases import DEFAULT_REFDATA, bumblebee, housefly

        builders = {"bumblebee": bumblebee, "housefly": housefly}
        if table["reference"] not in builders:
            raise SurrogateError(f"unknown reference {table['reference']!r}; the surrogate "
                                 f"uses {', '.join(builders)} (stroke-plane L and D)")
        refdata = Path(table.get("refdata", DEFAULT_REFDATA))
        if "refdata" in table and not refdata.is_absolute():
            refdata = base / refdata
        kw = {"n_time": n_time}
        if "cycle" in table:
            kw["cycle"] = _whole(table, "cycle", 0, 0, 10**6, "[[case]]")
        ref = builders[table["reference"]](refdata, **kw)
        s = ref.setup
        name = table.get("name", f"{ref.name}_c{kw.get('cycle', 'default')}")
        return from_rigid(s["motion"], s["wing"], s["frequency"], s["density"],
                          co or Coefficients(), ref.t, name,
                          {"L": ref.reference["L"], "D": ref.reference["D"]})
    from ubet.io import load_case
    from ubet.io.reference import read_csv
    from ubet.simulate import Discretisation

    if "data" not in table:
        raise SurrogateError("a [[case]] with case_file needs data = <CSV with L [N], D [N]>")
    case = load_case(base / table["case_file"])
    case = dataclasses.replace(case, induced_velocity=False, discretisation=Discretisation(
        n_time, case.discretisation.n_span), coefficients=co or case.coefficients)
    f = case.conditions.frequency
    hist = read_csv(base / table["data"], frequency=f)
    for ch in ("L", "D"):
        if ch not in hist.channels:
            raise SurrogateError(f"{table['data']} has no channel {ch}; it has "
                                 f"{', '.join(hist.channels)}")
    t = np.arange(n_time) / (n_time * f)
    k = int(np.floor(hist.time[0] * f + 1e-9))
    ref = hist.resample(t + k / f, method="cubic", periodic=True)
    return from_hover(case, {"L": ref.channel("L"), "D": ref.channel("D")},
                      table.get("name", case.name))


def train_from_config(path, out, overwrite=False, progress=True):
    """Train and save the surrogate (``out`` and its summary ``out.json``); returns it and a
    summary dict. Both outputs are checked before any work: neither may exist without
    ``overwrite``, and their folder must be writable."""
    from ubet.io import atomic_path, check_writable

    out = Path(out)
    sidecar = Path(str(out) + ".json")
    check_writable([out, sidecar], overwrite)
    cases, opts = residual_cases_from_config(path)
    X = np.concatenate([features(c) for c in cases])
    Y = np.concatenate([np.column_stack([c.residual[ch] for ch in CHANNELS]) for c in cases])
    groups = np.concatenate([np.full(c.t_over_T.size, k) for k, c in enumerate(cases)])
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
        raise SurrogateError("the training features or residuals are not finite (the cases' "
                             "inputs overflow); nothing was trained")
    sur = ResidualSurrogate(n_members=opts["n_members"], random_state=opts["seed"],
                            progress=progress)
    sur.fit(X, Y, groups)
    sur.feature_names_ = list(FEATURE_NAMES)
    sur.channels_ = list(CHANNELS)
    summary = {"cases": [c.name for c in cases], "samples": int(X.shape[0]),
               "sigma_aleatoric": dict(zip(CHANNELS, sur.sigma_aleatoric_.tolist())),
               "epochs": [int(h.shape[0]) for h in sur.history_]}
    try:   # strict JSON, checked before anything is written
        text = json.dumps(summary, indent=2, allow_nan=False)
    except ValueError:
        raise SurrogateError(f"the training summary is not finite ({summary['sigma_aleatoric']}"
                             "); nothing was written") from None
    sur.save(out, overwrite=overwrite)
    with atomic_path(sidecar) as tmp:
        tmp.write_text(text)
    return sur, summary


def corrected(case, surrogate: ResidualSurrogate):
    """Surrogate-corrected L+ and D+ of a hover case: ``{channel: (ubet, corrected, sd)}``."""
    rc = from_hover(dataclasses.replace(case, induced_velocity=False))
    mean, sd = surrogate.predict_dist(features(rc))
    return {ch: (rc.ubet["total"][ch], rc.ubet["total"][ch] + mean[:, j], sd[:, j])
            for j, ch in enumerate(CHANNELS)}
