"""Training the surrogate from a configuration file, across runs, with a conformal band; and
surrogate-corrected prediction.

```toml
[surrogate]
posterior = "../../sur_cal/posterior.nc"  # optional: a calibration (ubet calibrate); residuals
                                       # of `draws` posterior draws per case (plus the posterior
                                       # mean), so that the surrogate's band carries the
                                       # calibration's uncertainty too; without it, each
                                       # case's own (literature) coefficients
draws = 4                              # posterior draws per case
channels = ["Fx", "Fy", "Fz", "L", "D", "P"]   # run-folder channels corrected (normalised:
                                       # module surrogates.features); hover case files: L, D
n_time = 100                           # samples per wingbeat
n_members = 4                          # ensemble size
seed = 0

[[case]]                               # a solver's run folder ...
run = "../shared/refdata/adaptive-cfd__QSM-insects/phi120.00_phim20.00_dTau0.05"
cycle = 0                              # optional: the wingbeat (default: the last whole one)

[[case]]                               # ... a bundled reference run ...
reference = "bumblebee"                # bumblebee or housefly (ubet.io.refcases)
cycle = 2
refdata = "../shared/refdata"          # optional

[[case]]                               # ... or a hover case file with a CSV time history
case_file = "wing.toml"
data = "wing_cfd.csv"                  # header with units: t [s], L [N], D [N]
```
Paths are relative to the configuration file. Every [[case]] is one *run* of the
leave-one-run-out conformal calibration (:func:`fit_across_runs`).
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from ubet.errors import check_keys
from ubet.io import read_toml

from .features import (
    CHANNELS,
    DEFAULT_RUN_CHANNELS,
    FEATURE_NAMES,
    RUN_CHANNELS,
    SurrogateError,
    features,
    from_hover,
    from_run,
)
from .model import LEVEL, ResidualSurrogate

__all__ = ["residual_cases_from_config", "training_runs_from_config", "fit_across_runs",
           "train_from_config", "corrected", "correct", "posterior_coefficients",
           "corrected_run", "HYPER"]

TOP = ("surrogate", "case")
SURROGATE = ("posterior", "n_time", "n_members", "seed", "draws", "channels")
CASE = ("reference", "cycle", "refdata", "case_file", "data", "name", "run")
#: the networks' settings for run-folder training (4 runs of 100 samples x 5 draws train in
#: under a minute with the leave-one-run-out band)
HYPER = dict(hidden=(48, 48), learning_rate=3e-3, weight_decay=1e-4, max_epochs=1500,
             patience=100)


def posterior_coefficients(posterior, draws=4, random_seed=0):
    """(mean, [draw, ...]) Coefficients of a posterior (path or InferenceData): the posterior
    mean and ``draws`` draws picked at random (seeded)."""
    from calib.model import posterior_params, to_coefficients
    from calib.predict import load_posterior

    idata = (load_posterior(posterior, SurrogateError) if isinstance(posterior, (str, Path))
             else posterior)
    family = idata.attrs["family"]
    params = posterior_params(idata)
    n = max(np.size(v) for v in params.values())
    rng = np.random.default_rng(random_seed)
    pick = rng.choice(n, size=min(draws, n), replace=False) if draws else []
    mean = to_coefficients({k: float(np.mean(v)) for k, v in params.items()}, family)
    out = [to_coefficients({k: float(v if np.ndim(v) == 0 else v[i]) for k, v in params.items()},
                           family) for i in pick]
    return mean, out


def training_runs_from_config(path):
    """``(runs, opts)``: per [[case]] a list of :class:`ResidualCase` (the posterior mean, then
    the draws), and the options (with ``coefficients``, the posterior-mean Coefficients or
    None)."""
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
    chans = opts.get("channels", [c[:-5] for c in DEFAULT_RUN_CHANNELS])
    valid = [c[:-5] for c in RUN_CHANNELS]
    if (not isinstance(chans, list) or not chans
            or not all(isinstance(c, str) and c in valid for c in chans)):
        raise SurrogateError(f"{where} channels must be a list of {', '.join(valid)}; got "
                             f"{chans!r}")
    opts = {"n_time": _whole(opts, "n_time", 100, 8, 100000, where),
            "n_members": _whole(opts, "n_members", 4, 1, 100, where),
            "seed": _whole(opts, "seed", 0, 0, 2**32 - 1, where),
            "draws": _whole(opts, "draws", 4, 0, 1000, where),
            "channels": tuple(f"{c}_plus" for c in chans),
            "posterior": opts.get("posterior")}
    for k, t in enumerate(tables):
        if not isinstance(t, dict):
            raise SurrogateError(f"[[case]] #{k + 1} must be a table")
    post = opts["posterior"]
    if post is not None:
        if not isinstance(post, str) or not post:
            raise SurrogateError(f"[surrogate] posterior must be a file name (a string), got "
                                 f"{post!r}")
        post = Path(post) if Path(post).is_absolute() else base / post
        mean, draws = posterior_coefficients(post, opts["draws"], opts["seed"])
        cos = [mean, *draws]
        opts["posterior"] = str(post)
    else:
        cos = [None]
    opts["coefficients"] = cos[0]
    runs = [_case(t, cos, opts, base) for t in tables]
    return runs, opts


def residual_cases_from_config(path):
    """One :class:`ResidualCase` per [[case]] (posterior mean, or the case's own coefficients)
    and the options."""
    runs, opts = training_runs_from_config(path)
    return [r[0] for r in runs], opts


def _whole(table, key, default, low, high, where="[surrogate]"):
    """``table[key]`` (or ``default``) as a whole number in [low, high], else SurrogateError
    (no bools, no truncation of 2.5)."""
    v = table.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise SurrogateError(f"{where} {key} must be a whole number from {low} to {high}, got "
                             f"{v!r}")
    return v


def _case(table, cos, opts, base):
    from ubet import Coefficients
    from ubet.errors import CFDDataError

    check_keys(table, CASE, "[[case]]", SurrogateError)
    kinds = [k for k in ("reference", "case_file", "run") if k in table]
    if len(kinds) != 1:
        raise SurrogateError("each [[case]] needs one of reference = ..., run = ... or "
                             "case_file + data")
    n_time = opts["n_time"]
    if kinds[0] in ("reference", "run"):
        from ubet.io.refcases import DEFAULT_REFDATA, bumblebee, housefly
        from ubet.io.runs import run_case

        kw = {"n_time": n_time}
        if "cycle" in table:
            kw["cycle"] = _whole(table, "cycle", 0, 0, 10**6, "[[case]]")
        try:
            if kinds[0] == "reference":
                builders = {"bumblebee": bumblebee, "housefly": housefly}
                if table["reference"] not in builders:
                    raise SurrogateError(f"unknown reference {table['reference']!r}; the "
                                         f"surrogate uses {', '.join(builders)}")
                refdata = Path(table.get("refdata", DEFAULT_REFDATA))
                if "refdata" in table and not refdata.is_absolute():
                    refdata = base / refdata
                ref = builders[table["reference"]](refdata, **kw)
            else:
                folder = Path(table["run"])
                ref = run_case(folder if folder.is_absolute() else base / folder, **kw)
        except CFDDataError as err:
            raise SurrogateError(str(err)) from None
        name = table.get("name", f"{ref.name}_wb{ref.provenance['cycle']}")
        return [from_run(ref, co or Coefficients(), name, opts["channels"]) for co in cos]
    from ubet.io import load_case
    from ubet.io.reference import read_csv
    from ubet.simulate import Discretisation

    if "data" not in table:
        raise SurrogateError("a [[case]] with case_file needs data = <CSV with L [N], D [N]>")
    case = load_case(base / table["case_file"])
    f = case.conditions.frequency
    hist = read_csv(base / table["data"], frequency=f)
    for ch in ("L", "D"):
        if ch not in hist.channels:
            raise SurrogateError(f"{table['data']} has no channel {ch}; it has "
                                 f"{', '.join(hist.channels)}")
    t = np.arange(n_time) / (n_time * f)
    k = int(np.floor(hist.time[0] * f + 1e-9))
    ref = hist.resample(t + k / f, method="cubic", periodic=True)
    out = []
    for co in cos:
        c = dataclasses.replace(case, induced_velocity=False, discretisation=Discretisation(
            n_time, case.discretisation.n_span), coefficients=co or case.coefficients)
        out.append(from_hover(c, {"L": ref.channel("L"), "D": ref.channel("D")},
                              table.get("name", case.name)))
    return out


def _run_arrays(cases, channels):
    """Inputs, cycle-mean-free residuals (the targets) and raw residuals of one run's cases
    (draws), interleaved in time (sample i of every draw side by side, so that a contiguous
    validation block is a block of phase across all draws)."""
    X = np.stack([features(c) for c in cases], 1)                          # (n, draws, p)
    R = np.stack([np.column_stack([c.residual[ch] for ch in channels]) for c in cases], 1)
    Y = R - R.mean(0, keepdims=True)
    n, k = X.shape[:2]
    return X.reshape(n * k, -1), Y.reshape(n * k, -1), R.reshape(n * k, -1)


def _conformal_quantile(scores, level=LEVEL):
    """The split-conformal quantile ceil((n + 1) level) / n of each column's scores."""
    s = np.sort(np.asarray(scores, float), axis=0)
    n = s.shape[0]
    k = min(n - 1, int(np.ceil((n + 1) * level)) - 1)
    return s[k]


def fit_across_runs(runs, channels, random_state=0, n_members=4, progress=False, **hyper):
    """Fit the surrogate on every run and calibrate its band by leave-one-run-out: for each
    run, a surrogate fitted on the others predicts it; the scores |residual - correction| /
    (sd (1 + d)) (correction without its cycle mean) and |residual| / RMS(training residual)
    of all held-out runs give the conformal quantiles, and the largest held-out distance
    ``d_ok`` (``d_max = 2 d_ok``) the range the band is calibrated for. One run: no band
    calibration (1.88 sd). Returns (surrogate, summary)."""
    hyper = {**HYPER, **hyper}
    arrays = [_run_arrays(cases, channels) for cases in runs]
    t0 = time.perf_counter()

    def fit(idx):
        X = np.concatenate([arrays[i][0] for i in idx])
        Y = np.concatenate([arrays[i][1] for i in idx])
        g = np.concatenate([np.full(len(arrays[i][0]), i) for i in idx])
        sur = ResidualSurrogate(n_members=n_members, random_state=random_state,
                                progress=progress, **hyper).fit(X, Y, g)
        sur.feature_names_ = list(FEATURE_NAMES)
        return sur

    sur = fit(range(len(runs)))
    summary = {"runs": [r[0].name for r in runs], "draws_per_run": len(runs[0]),
               "samples": int(sum(len(a[0]) for a in arrays)), "channels": list(channels)}
    if len(runs) >= 2:
        s_sur, s_ubet, dist = [], [], []
        for k in range(len(runs)):
            others = [i for i in range(len(runs)) if i != k]
            sub = fit(others)
            scale0 = np.sqrt(np.mean(np.concatenate([arrays[i][2] for i in others]) ** 2, 0))
            for case in runs[k]:
                X = features(case)
                R = np.column_stack([case.residual[ch] for ch in channels])
                mean, sd = sub.predict_dist(X)
                d = sub.ood_distance(X)
                corr = mean - mean.mean(0)
                s_sur.append(np.abs(R - corr) / (sd * (1 + d[:, None])))
                s_ubet.append(np.abs(R) / scale0)
                dist.append(d)
        s_sur, s_ubet, dist = (np.concatenate(v) for v in (s_sur, s_ubet, dist))
        d_ok = float(np.max(dist))
        scale_all = np.sqrt(np.mean(np.concatenate([a[2] for a in arrays]) ** 2, 0))
        sur.set_band(_conformal_quantile(s_sur), _conformal_quantile(s_ubet), scale_all,
                     d_ok, 2.0 * d_ok, len(s_sur))
        summary["band"] = {"q": dict(zip(channels, sur.band_["q"].tolist())),
                           "q_fallback": dict(zip(channels, sur.band_["q_fallback"].tolist())),
                           "d_ok": d_ok, "d_max": 2.0 * d_ok,
                           "calibration": "leave-one-run-out split conformal, "
                           f"{len(s_sur)} held-out samples"}
    else:
        summary["band"] = "not calibrated (one run): 1.88 sd of ensemble spread and scatter"
    sur.feature_names_ = list(FEATURE_NAMES)
    sur.channels_ = list(channels)
    summary["train_s"] = time.perf_counter() - t0
    summary["sigma_aleatoric"] = dict(zip(channels, sur.sigma_aleatoric_.tolist()))
    summary["epochs"] = [int(h.shape[0]) for h in sur.history_]
    return sur, summary


def train_from_config(path, out, overwrite=False, progress=True):
    """Train and save the surrogate (``out`` and its summary ``out.json``); returns it and a
    summary dict. Both outputs are checked before any work: neither may exist without
    ``overwrite``, and their folder must be writable."""
    from ubet.io import atomic_path, check_writable

    out = Path(out)
    sidecar = Path(str(out) + ".json")
    check_writable([out, sidecar], overwrite)
    runs, opts = training_runs_from_config(path)
    channels = [ch for ch in opts["channels"] if all(ch in r[0].channels for r in runs)]
    if any(r[0].channels == CHANNELS for r in runs):
        channels = [ch for ch in CHANNELS if all(ch in r[0].channels for r in runs)]
    if not channels:
        raise SurrogateError("the cases share no channel to correct")
    for r in runs:
        for c in r:
            X, R = features(c), np.column_stack([c.residual[ch] for ch in channels])
            if not (np.all(np.isfinite(X)) and np.all(np.isfinite(R))):
                raise SurrogateError("the training features or residuals are not finite (the "
                                     "cases' inputs overflow); nothing was trained")
    sur, summary = fit_across_runs(runs, channels, random_state=opts["seed"],
                                   n_members=opts["n_members"], progress=progress)
    summary["cases"] = summary.pop("runs")
    if opts["coefficients"] is not None:
        sur.coefficients_ = dataclasses.asdict(opts["coefficients"])
    sur.provenance_ = {"posterior": opts["posterior"] or "none (literature coefficients)",
                       "cases": summary["cases"], "draws": opts["draws"], "seed": opts["seed"],
                       "config": str(Path(path).resolve())}
    summary["posterior"] = opts["posterior"]
    try:   # strict JSON, checked before anything is written
        text = json.dumps(summary, indent=2, allow_nan=False)
    except ValueError:
        raise SurrogateError(f"the training summary is not finite ({summary['sigma_aleatoric']}"
                             "); nothing was written") from None
    sur.save(out, overwrite=overwrite)
    with atomic_path(sidecar) as tmp:
        tmp.write_text(text)
    return sur, summary


def _surrogate_coefficients(surrogate, default):
    co = getattr(surrogate, "coefficients_", None)
    if co is None:
        return default
    from ubet import Coefficients

    try:
        return Coefficients(**co)
    except Exception as err:  # noqa: BLE001 - a broken table in a file
        raise SurrogateError(f"the surrogate's coefficients are not valid ({err})") from None


def correct(rc, surrogate: ResidualSurrogate):
    """Surrogate-corrected channels of one wingbeat (:class:`ResidualCase`) and the notes:
    ``({channel: dict(ubet, corrected, sd, lo, hi)}, info)``. The correction has zero mean
    over the wingbeat (the cycle means stay the calibrated physics'); where the inputs lie
    beyond the calibrated range the correction tapers off and the band becomes calibrated
    UBET's own (``info["weight"]`` 0: fallback)."""
    names = surrogate.channels_ or list(CHANNELS)
    chans = [c for c in names if c in rc.ubet["total"]]
    if not chans:
        raise SurrogateError(f"the surrogate corrects {', '.join(names)}; this case has "
                             f"{', '.join(rc.ubet['total'])}")
    b = surrogate.predict_band(features(rc))
    out = {}
    for ch in chans:
        j = names.index(ch)
        c = b["correction"][:, j]
        base = rc.ubet["total"][ch]
        value = base + (c - c.mean())
        out[ch] = {"ubet": base, "corrected": value, "sd": b["sd"][:, j],
                   "lo": value - b["half"][:, j], "hi": value + b["half"][:, j]}
    w = b["weight"]
    info = {"weight": w, "distance": b["distance"], "conformal": b["conformal"],
            "fallback_share": float(np.mean(w < 1.0)), "notes": []}
    if np.all(w == 0):
        info["notes"].append("every input lies beyond the range the surrogate's band was "
                             "calibrated for: the prediction is calibrated UBET alone, with its "
                             "own conformal band (no correction)")
    elif np.any(w < 1):
        info["notes"].append(f"{np.mean(w < 1):.0%} of the samples lie beyond the calibrated "
                             "range: there the correction tapers off to calibrated UBET")
    if not b["conformal"]:
        info["notes"].append("the band is not conformally calibrated (trained on one run): "
                             "1.88 sd of the ensemble spread and scatter")
    return out, info


def corrected(case, surrogate: ResidualSurrogate):
    """Surrogate-corrected L+ and D+ of a hover case: ``{channel: (ubet, corrected, sd)}``
    (the surrogate's calibrated coefficients where it holds them, else the case's)."""
    case = dataclasses.replace(case, induced_velocity=False, coefficients=_surrogate_coefficients(
        surrogate, case.coefficients))
    out, _ = correct(from_hover(case), surrogate)
    return {ch: (v["ubet"], v["corrected"], v["sd"]) for ch, v in out.items()}


def corrected_run(ref, surrogate: ResidualSurrogate):
    """Surrogate-corrected channels of a run folder's wingbeat (``run_case``), on the
    surrogate's calibrated coefficients: ``(out, info)`` as :func:`correct`."""
    from ubet import Coefficients

    co = _surrogate_coefficients(surrogate, Coefficients())
    chans = [c for c in (surrogate.channels_ or ()) if c in RUN_CHANNELS]
    if not chans:
        raise SurrogateError("this surrogate corrects hover channels (L+, D+) only; train it on "
                             "run folders to correct a run")
    return correct(from_run(ref, co, channels=chans, with_reference=False), surrogate)
