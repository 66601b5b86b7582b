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
    from calib.compat import load
    from calib.model import posterior_mean_coefficients

    path = Path(posterior) if Path(posterior).is_absolute() else base / posterior
    if not path.is_file():
        raise SurrogateError(f"posterior file {path} does not exist")
    return posterior_mean_coefficients(load(path))


def residual_cases_from_config(path):
    path = Path(path)
    data = read_toml(path, SurrogateError, "configuration file")
    check_keys(data, TOP, f"{path} (sections)", SurrogateError)
    opts = data.get("surrogate", {})
    check_keys(opts, SURROGATE, "[surrogate]", SurrogateError)
    tables = data.get("case")
    if not isinstance(tables, list) or not tables:
        raise SurrogateError(f"{path}: needs one or more [[case]] tables")
    base = path.parent
    co = _coefficients(opts.get("posterior"), base)
    n_time = int(opts.get("n_time", 200))
    cases = [_case(t, co, n_time, base) for t in tables]
    return cases, opts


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
            kw["cycle"] = int(table["cycle"])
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
    """Train and save the surrogate; returns it and a summary dict."""
    cases, opts = residual_cases_from_config(path)
    X = np.concatenate([features(c) for c in cases])
    Y = np.concatenate([np.column_stack([c.residual[ch] for ch in CHANNELS]) for c in cases])
    groups = np.concatenate([np.full(c.t_over_T.size, k) for k, c in enumerate(cases)])
    sur = ResidualSurrogate(n_members=int(opts.get("n_members", 5)),
                            random_state=int(opts.get("seed", 0)), progress=progress)
    sur.fit(X, Y, groups)
    sur.feature_names_ = list(FEATURE_NAMES)
    sur.channels_ = list(CHANNELS)
    sur.save(out, overwrite=overwrite)
    summary = {"cases": [c.name for c in cases], "samples": int(X.shape[0]),
               "sigma_aleatoric": dict(zip(CHANNELS, sur.sigma_aleatoric_.tolist())),
               "epochs": [int(h.shape[0]) for h in sur.history_]}
    Path(str(out) + ".json").write_text(json.dumps(summary, indent=2))
    return sur, summary


def corrected(case, surrogate: ResidualSurrogate):
    """Surrogate-corrected L+ and D+ of a hover case: ``{channel: (ubet, corrected, sd)}``."""
    rc = from_hover(dataclasses.replace(case, induced_velocity=False))
    mean, sd = surrogate.predict_dist(features(rc))
    return {ch: (rc.ubet["total"][ch], rc.ubet["total"][ch] + mean[:, j], sd[:, j])
            for j, ch in enumerate(CHANNELS)}
