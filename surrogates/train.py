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
                                       # and those of M_f, Y, M their data have
n_time = 100                           # samples per wingbeat
n_members = 4                          # ensemble size
seed = 0

[[case]]                               # a solver's run folder ...
run = "../shared/refdata/adaptive-cfd__QSM-insects/phi120.00_phim20.00_dTau0.05"
cycle = 0                              # optional: the wingbeat (default: the last whole one)
posterior = "../../hf_cal/posterior.nc"  # optional: this case's residuals under its own
                                       # insect's calibration instead of [surrogate]'s (what
                                       # calibrated UBET still misses there, not one insect's
                                       # coefficients on another's wing); needs [surrogate]
                                       # posterior, whose predictions the surrogate corrects

[[case]]                               # ... a bundled reference run ...
reference = "bumblebee"                # bumblebee, housefly or robofly (ubet.io.refcases;
cycle = 2                              # the robofly: one measured wingbeat, no cycle, its
refdata = "../shared/refdata"          # vertical force only: Fz and L); refdata optional
group = "bumblebee"                    # optional: cases of one group (the wingbeats of one
                                       # simulation) are held out together in the band's
                                       # calibration; default: each case its own

[[case]]                               # ... or a hover case file with a CSV time history
case_file = "wing.toml"
data = "wing_cfd.csv"                  # header with units: t [s], L [N], D [N]; and, where
                                       # the data have them, M_f [N m], Y [N], M [N m]
                                       # (learnt too: corrected in a hover prediction)
```
Paths are relative to the configuration file. Every [[case]] is one *run* of the
leave-one-run-out conformal calibration (:func:`fit_across_runs`), or with ``group`` one member
of a group held out together. The channels corrected: those of ``channels`` that every case
measures, and those two or more cases measure (a case that lacks one has it missing, not
zero); the others are dropped and the training summary says so.

The prediction's coefficients (``surrogate_coefficients``) are ``[surrogate] posterior``'s mean;
a case's own ``posterior`` is for its training residuals only.

The surrogate does not read posteriors itself (surrogates and calib do not import each other):
a configuration with ``posterior`` needs ``read_posterior(path, draws, seed) -> (mean,
[draw, ...])``, Coefficients of the posterior mean and of the draws, such as
``calib.predict.posterior_coefficients``; ``ubet surrogate train`` passes that one.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ubet.errors import UBETError
from ubet.io import read_toml
from ubet.io.tables import key, parse

from .features import (
    CHANNELS,
    DEFAULT_RUN_CHANNELS,
    FEATURE_NAMES,
    HOVER_DATA_CHANNELS,
    HOVER_OUTPUTS,
    RUN_CHANNELS,
    SurrogateError,
    channel_label,
    features,
    from_hover,
    from_hover_run,
    from_run,
    hover_channel_map,
)
from .model import LEVEL, ResidualSurrogate

__all__ = [
    "residual_cases_from_config",
    "training_runs_from_config",
    "fit_across_runs",
    "train_from_config",
    "corrected",
    "correct",
    "surrogate_inputs",
    "corrected_run",
    "corrected_hover",
    "hover_sources",
    "surrogate_coefficients",
    "HYPER",
    "SurrogateConfig",
    "SurrogateTable",
    "SurrogateCase",
    "load_surrogate_config",
]

VALID_CHANNELS = tuple(c[:-5] for c in RUN_CHANNELS)  # "Fx" for "Fx_plus"
REFERENCES = ("bumblebee", "housefly", "robofly")  # the bundled runs (ubet.io.refcases)


@dataclass(frozen=True)
class SurrogateTable:
    """``[surrogate]``: the training options (module docstring)."""

    posterior: str | None = key(None, doc="a posterior.nc of ubet calibrate")
    draws: int = key(4, low=0, high=1000, doc="posterior draws per case")
    channels: tuple[str, ...] = key(
        tuple(c[:-5] for c in DEFAULT_RUN_CHANNELS), choices=VALID_CHANNELS
    )
    n_time: int = key(100, low=8, high=100000, doc="samples per wingbeat")
    n_members: int = key(4, low=1, high=100, doc="ensemble size")
    seed: int = key(0, low=0, high=2**32 - 1)

    def __post_init__(self):
        # (UBETError: parse names the table, "[surrogate]: ...")
        if not self.channels:
            raise UBETError(
                f"channels must be a list of one or more of {', '.join(VALID_CHANNELS)}, got []"
            )
        if self.posterior == "":
            raise UBETError('posterior must be a file name, got ""')


@dataclass(frozen=True)
class SurrogateCase:
    """One ``[[case]]``: exactly one of ``reference`` (a bundled run, with ``refdata``
    optionally), ``run`` (a solver's run folder) or ``case_file`` with ``data``; ``cycle``
    applies to the first two. Paths are relative to the configuration file."""

    reference: str | None = key(None, choices=REFERENCES)
    run: str | None = None
    case_file: str | None = None
    data: str | None = key(None, doc="a CSV time history with L [N], D [N]")
    refdata: str | None = None
    cycle: int | None = key(None, low=0, high=10**6, doc="the wingbeat")
    name: str | None = None
    group: str | None = key(None, doc="cases of one group are held out together")
    posterior: str | None = key(None, doc="this case's calibration (default: [surrogate]'s)")

    def __post_init__(self):
        # (UBETError: parse names the case, "[[case]] #2: ...")
        kinds = [k for k in ("reference", "run", "case_file") if getattr(self, k) is not None]
        if len(kinds) != 1:
            raise UBETError(
                "needs exactly one of reference = ..., run = ... or "
                "case_file + data" + (f" (got {', '.join(kinds)})" if kinds else "")
            )
        kind = kinds[0]
        if self.posterior == "":
            raise UBETError('posterior must be a file name, got ""')
        if kind == "case_file" and self.data is None:
            raise UBETError("case_file needs data = <CSV with L [N], D [N]>")
        stray = [
            k
            for k, only in (("data", "case_file"), ("refdata", "reference"))
            if getattr(self, k) is not None and kind != only
        ]
        if (kind == "case_file" or self.reference == "robofly") and self.cycle is not None:
            stray.append("cycle")
        if stray:
            what = "reference = robofly (one measured wingbeat)" if kind == "reference" else ""
            raise UBETError(f"{stray[0]} does not apply to a case with {what or f'{kind} = ...'}")


@dataclass(frozen=True)
class SurrogateConfig:
    """A surrogate training configuration: ``[surrogate]`` and one or more ``[[case]]``."""

    case: tuple[SurrogateCase, ...]
    surrogate: SurrogateTable = key(default_factory=SurrogateTable)

    def __post_init__(self):
        if not self.case:
            raise SurrogateError("needs one or more [[case]] tables")


def load_surrogate_config(path) -> SurrogateConfig:
    """The configuration file ``path`` checked (schema: :class:`SurrogateConfig`); every error
    is one line of SurrogateError naming the file."""
    data = read_toml(path, SurrogateError, "configuration file")
    try:
        return parse(SurrogateConfig, data, "", SurrogateError)
    except SurrogateError as err:
        if str(err).startswith(f"{path}:"):
            raise
        raise SurrogateError(f"{path}: {err}") from None


#: the networks' settings for run-folder training (4 runs of 100 samples x 5 draws train in
#: under a minute with the leave-one-run-out band)
HYPER = dict(hidden=(48, 48), learning_rate=3e-3, weight_decay=1e-4, max_epochs=1500, patience=100)


def training_runs_from_config(path, read_posterior=None):
    """``(runs, opts)``: per [[case]] a list of :class:`ResidualCase` (the posterior mean, then
    the draws), and the options (with ``coefficients``, the posterior-mean Coefficients or
    None). ``read_posterior(path, draws, seed) -> (mean, [draw, ...])`` Coefficients reads the
    configuration's ``posterior`` (module docstring)."""
    path = Path(path)
    cfg = load_surrogate_config(path)
    sur, base = cfg.surrogate, path.parent
    opts = {
        "n_time": sur.n_time,
        "n_members": sur.n_members,
        "seed": sur.seed,
        "draws": sur.draws,
        "channels": tuple(f"{c}_plus" for c in sur.channels),
        "posterior": None,
    }
    with_own = [i + 1 for i, t in enumerate(cfg.case) if t.posterior is not None]
    if sur.posterior is None and with_own:  # the coefficients predictions are made with
        raise SurrogateError(
            f"{path}: [[case]] #{with_own[0]} has a posterior of its own: [surrogate] needs "
            "posterior = ... too, the calibration whose predictions the surrogate corrects"
        )
    read = {}  # each posterior file read once: path -> [mean, draw, ...]

    def coefficients(name, where):
        """(the file, [mean, draw, ...]) of a posterior named in the configuration."""
        post = Path(name) if Path(name).is_absolute() else base / name
        if post not in read:
            if read_posterior is None:
                raise SurrogateError(
                    f"{path}: {where} posterior: reading it needs the "
                    "calibration package; train with `ubet surrogate train`, or "
                    "pass read_posterior=calib.predict.posterior_coefficients"
                )
            mean, draws = read_posterior(post, sur.draws, sur.seed)
            read[post] = [mean, *draws]
        return post, read[post]

    cos = [None]
    if sur.posterior is not None:
        post, cos = coefficients(sur.posterior, "[surrogate]")
        opts["posterior"] = str(post)
    opts["coefficients"] = cos[0]
    runs, own = [], {}
    for i, t in enumerate(cfg.case):
        if t.posterior is None:
            runs.append(_case(t, cos, opts, base))
            continue
        post, mine = coefficients(t.posterior, f"[[case]] #{i + 1}")
        runs.append(_case(t, mine, opts, base))
        own[runs[-1][0].name] = str(post)
    opts["case_posteriors"] = own
    return runs, opts


def residual_cases_from_config(path, read_posterior=None):
    """One :class:`ResidualCase` per [[case]] (posterior mean, or the case's own coefficients)
    and the options (``read_posterior`` as :func:`training_runs_from_config`)."""
    runs, opts = training_runs_from_config(path, read_posterior)
    return [r[0] for r in runs], opts


def _case(table: SurrogateCase, cos, opts, base):
    from ubet import Coefficients
    from ubet.errors import CFDDataError

    n_time = opts["n_time"]
    if table.reference == "robofly":
        from ubet.io.refcases import DEFAULT_REFDATA, robofly

        refdata = Path(table.refdata or DEFAULT_REFDATA)
        if table.refdata is not None and not refdata.is_absolute():
            refdata = base / refdata
        try:
            ref = robofly(refdata, n_time=n_time)
        except (CFDDataError, OSError) as err:
            raise SurrogateError(f"robofly: {err}") from None
        name = table.name or "robofly"
        return [from_hover_run(ref, co or Coefficients(), name, opts["channels"]) for co in cos]
    if table.case_file is None:
        from ubet.io.refcases import DEFAULT_REFDATA, bumblebee, housefly
        from ubet.io.runs import run_case

        kw = {"n_time": n_time}
        if table.cycle is not None:
            kw["cycle"] = table.cycle
        try:
            if table.reference is not None:
                builder = {"bumblebee": bumblebee, "housefly": housefly}[table.reference]
                refdata = Path(table.refdata or DEFAULT_REFDATA)
                if table.refdata is not None and not refdata.is_absolute():
                    refdata = base / refdata
                ref = builder(refdata, **kw)
            else:
                folder = Path(str(table.run))
                ref = run_case(folder if folder.is_absolute() else base / folder, **kw)
        except CFDDataError as err:
            raise SurrogateError(str(err)) from None
        name = table.name or f"{ref.name}_wb{ref.provenance['cycle']}"
        return [from_run(ref, co or Coefficients(), name, opts["channels"]) for co in cos]
    from ubet.io import load_case
    from ubet.io.reference import read_csv
    from ubet.simulate import Case, Discretisation

    case = load_case(base / table.case_file)
    if not isinstance(case, Case):
        raise SurrogateError(
            f"{table.case_file}: a rigid-wing case file; case_file + data "
            "trains on hover case files ([kinematics]), a run folder on "
            "rigid wings"
        )
    f = case.conditions.frequency
    hist = read_csv(base / str(table.data), frequency=f)
    for ch in ("L", "D"):
        if ch not in hist.channels:
            raise SurrogateError(
                f"{table.data} has no channel {ch}; it has {', '.join(hist.channels)}"
            )
    t = np.arange(n_time) / (n_time * f)
    k = int(np.floor(hist.time[0] * f + 1e-9))
    ref = hist.resample(t + k / f, method="cubic", periodic=True)
    have = [ch for ch in ("L", "D", *HOVER_DATA_CHANNELS) if ch in hist.channels]
    out = []
    for co in cos:
        c = dataclasses.replace(
            case,
            induced_velocity=False,
            discretisation=Discretisation(n_time, case.discretisation.n_span),
            coefficients=co or case.coefficients,
        )
        out.append(from_hover(c, {ch: ref.channel(ch) for ch in have}, table.name or case.name))
    return out


def _residuals(case, channels):
    """(n, k) residuals of ``case`` in ``channels``; NaN in a channel the case does not measure
    (missing, not zero)."""
    n = case.t_over_T.size
    return np.column_stack(
        [case.residual[ch] if ch in case.channels else np.full(n, np.nan) for ch in channels]
    )


def _run_arrays(cases, channels):
    """Inputs, cycle-mean-free residuals (the targets) and raw residuals of one run's cases
    (draws), interleaved in time (sample i of every draw side by side, so that a contiguous
    validation block is a block of phase across all draws); NaN in a channel the run does not
    measure."""
    X = np.stack([features(c) for c in cases], 1)  # (n, draws, p)
    R = np.stack([_residuals(c, channels) for c in cases], 1)
    seen = np.isfinite(R).all(0, keepdims=True)  # a channel is measured at every sample or none
    mean = np.where(seen, np.nanmean(np.where(np.isfinite(R), R, 0.0), 0, keepdims=True), 0.0)
    Y = R - mean
    n, k = X.shape[:2]
    return X.reshape(n * k, -1), Y.reshape(n * k, -1), R.reshape(n * k, -1)


def _rms(R):
    """Per column RMS of the finite values (NaN: missing)."""
    ok = np.isfinite(R)
    return np.sqrt(np.sum(np.where(ok, R, 0.0) ** 2, 0) / np.maximum(ok.sum(0), 1))


def _conformal_quantile(scores, level=LEVEL):
    """Per column, the split-conformal ``level`` quantile of the held-out scores of several
    runs, each run weighing the same (its samples 1 / its number of samples), so that no run
    sets the band by its number of samples or wingbeats; NaN scores (a channel a run does not
    measure) are left out. ``scores``: a list of (n_run, k) arrays. The level is raised to
    ceil((n + 1) level) / n of the n finite samples (the sample-level finite-sample
    correction); with a handful of runs no run-level correction short of the maximum exists."""
    k = scores[0].shape[1]
    out = np.empty(k)
    for j in range(k):
        vals, wts = [], []
        for sc in scores:
            v = sc[:, j][np.isfinite(sc[:, j])]
            if v.size:
                vals.append(v)
                wts.append(np.full(v.size, 1.0 / v.size))
        v, w = np.concatenate(vals), np.concatenate(wts)
        order = np.argsort(v, kind="stable")
        v, w = v[order], np.cumsum(w[order]) / len(vals)
        lev = min(1.0, np.ceil((v.size + 1) * level) / v.size)
        out[j] = v[min(v.size - 1, int(np.searchsorted(w, lev - 1e-12)))]
    return out


def fit_across_runs(
    runs, channels, random_state=0, n_members=4, progress=False, groups=None, **hyper
):
    """Fit the surrogate on every run and calibrate its band by leave-one-run-out: for each
    run (each group of ``groups``: one label per run, default each run its own; runs of one
    label, e.g. the wingbeats of one simulation, are held out together), a surrogate fitted on
    the others predicts it. From those held-out predictions, each held-out group weighing the
    same (:func:`_conformal_quantile`): the conformal quantiles of |residual - correction| /
    (sd (1 + d)) (correction without its cycle mean) and of |residual| / RMS(training
    residual) (the fallback band of calibrated UBET); the per-channel gate (a channel's
    correction is kept only where it lowered the whole-cycle RMS of the residual on every
    held-out group that measures the channel, else switched off: calibrated UBET with the
    fallback band); and the largest held-out distance ``d_ok`` (``d_max = 2 d_ok``), the range
    the band is calibrated for. A channel a run does not measure (NaN residual) is missing
    there: out of the loss, the scores and the gate; a channel that one group only measures
    is gated off (no held-out group can show that its correction carries over) and its band
    calibrated by holding out that group's runs one at a time (an error if one run only
    measures it). One group: no band calibration (1.88 sd). Returns (surrogate, summary)."""
    hyper = {**HYPER, **hyper}
    groups = list(range(len(runs))) if groups is None else list(groups)
    if len(groups) != len(runs):
        raise SurrogateError(f"groups has {len(groups)} labels for {len(runs)} runs")
    arrays = [_run_arrays(cases, channels) for cases in runs]
    labels = list(dict.fromkeys(groups))
    # channels measured by one group only (e.g. Fx+ where the other simulation is the
    # robofly's vertical force): gated off (no held-out group shows that their correction
    # carries over), their band calibrated by holding out that group's runs one at a time
    single = []
    for j, ch in enumerate(channels):
        have = {g for g, a in zip(groups, arrays) if np.isfinite(a[2][:, j]).any()}
        if not have:
            raise SurrogateError(f"no run measures channel {ch}")
        if len(labels) >= 2 and len(have) < 2:
            single.append(j)
            if sum(np.isfinite(a[2][:, j]).any() for a in arrays) < 2:
                raise SurrogateError(
                    f"channel {ch} is measured by one run only: its band cannot be "
                    "calibrated on held-out runs; leave it out of channels"
                )
    t0 = time.perf_counter()

    def fit(idx):
        """A surrogate of the channels that runs ``idx`` measure (a held-out fold's training
        runs may lack one: its columns are not fitted) and their columns."""
        X = np.concatenate([arrays[i][0] for i in idx])
        Y = np.concatenate([arrays[i][1] for i in idx])
        cols = np.flatnonzero(np.isfinite(Y).any(0))
        g = np.concatenate([np.full(len(arrays[i][0]), i) for i in idx])
        sur = ResidualSurrogate(
            n_members=n_members, random_state=random_state, progress=progress, **hyper
        ).fit(X, Y[:, cols], g)
        sur.feature_names_ = list(FEATURE_NAMES)
        return sur, cols

    sur, _ = fit(range(len(runs)))  # every channel is measured by some run (checked)
    summary = {
        "runs": [r[0].name for r in runs],
        "groups": [str(g) for g in groups],
        "draws_per_run": len(runs[0]),
        "samples": int(sum(len(a[0]) for a in arrays)),
        "channels": list(channels),
    }
    if len(labels) >= 2:
        # folds: each group held out (scores of every channel measured by two or more
        # groups), then, for the single-group channels, each run of their group held out
        folds = [([i for i, g in enumerate(groups) if g == lab], None) for lab in labels]
        one = np.zeros(len(channels), bool)
        one[single] = True
        for k, a in enumerate(arrays):
            if single and np.isfinite(a[2][:, single]).any():
                folds.append(([k], one))
        s_sur, s_ubet, dist, ratio = [], [], [], []
        for held, only in folds:
            others = [i for i in range(len(runs)) if i not in held]
            sub, cols = fit(others)
            scale0 = _rms(np.concatenate([arrays[i][2] for i in others]))
            keep = ~one if only is None else only  # the channels this fold scores
            ss, su, e1, e0 = [], [], [], []
            for k in held:
                for case in runs[k]:
                    X = features(case)
                    R = np.where(keep, _residuals(case, channels), np.nan)
                    mean, sd = np.full(R.shape, np.nan), np.full(R.shape, np.nan)
                    mean[:, cols], sd[:, cols] = sub.predict_dist(X)  # NaN: not fitted
                    d = sub.ood_distance(X)
                    corr = mean - mean.mean(0)
                    ss.append(np.abs(R - corr) / (sd * (1 + d[:, None])))
                    su.append(np.abs(R) / scale0)
                    e1.append(R - corr)
                    e0.append(R)
                    dist.append(d)
            s_sur.append(np.concatenate(ss))
            s_ubet.append(np.concatenate(su))
            if only is not None:
                continue  # the gate is judged on held-out groups only
            e0c, e1c = np.concatenate(e0), np.concatenate(e1)
            # NaN where the group does not measure the channel
            seen = np.isfinite(e0c).any(0)
            r0 = np.where(seen, _rms(e0c), 1.0)
            ratio.append(np.where(seen, _rms(e1c) / np.maximum(r0, 1e-300), np.nan))
        ratio_a = np.array(ratio)  # (groups, channels)
        gate = np.array(
            [
                float(r[np.isfinite(r)].size >= 2 and np.all(r[np.isfinite(r)] < 1.0))
                for r in ratio_a.T
            ]
        )  # single-group channels: no held-out group measures them, off
        d_ok = float(np.max(np.concatenate(dist)))
        if not d_ok > 0:  # held-out runs identical to training ones: no range to speak of
            d_ok = 1e-6
        scale_all = _rms(np.concatenate([a[2] for a in arrays]))
        n_cal = int(sum(int(np.isfinite(x).all(1).sum()) for x in s_sur))
        sur.set_band(
            _conformal_quantile(s_sur),
            _conformal_quantile(s_ubet),
            scale_all,
            d_ok,
            2.0 * d_ok,
            sum(len(x) for x in s_sur),
            gate,
        )
        summary["band"] = {
            "q": dict(zip(channels, sur.band_["q"].tolist())),
            "q_fallback": dict(zip(channels, sur.band_["q_fallback"].tolist())),
            "gate": dict(zip(channels, [bool(g) for g in gate])),
            "held_out_rms_ratio": {
                str(lab): {
                    ch: (None if not np.isfinite(v) else float(v)) for ch, v in zip(channels, row)
                }
                for lab, row in zip(labels, ratio_a)
            },
            "d_ok": d_ok,
            "d_max": 2.0 * d_ok,
            "calibration": (
                f"leave-one-run-out split conformal over {len(labels)} held-out groups "
                f"(each weighing the same), {sum(len(x) for x in s_sur)} held-out samples "
                f"({n_cal} with every channel)"
                + (
                    f"; {', '.join(channels[j] for j in single)} measured by one group only: "
                    "gate off, band from its runs held out one at a time "
                    f"({len(folds) - len(labels)} folds)"
                    if single
                    else ""
                )
            ),
        }
    else:
        summary["band"] = "not calibrated (one run): 1.88 sd of ensemble spread and scatter"
    sur.feature_names_ = list(FEATURE_NAMES)
    sur.channels_ = list(channels)
    summary["train_s"] = time.perf_counter() - t0
    summary["sigma_aleatoric"] = dict(zip(channels, sur.sigma_aleatoric_.tolist()))
    summary["epochs"] = [int(h.shape[0]) for h in sur.history_]
    return sur, summary


def train_from_config(path, out, overwrite=False, progress=True, read_posterior=None):
    """Train and save the surrogate (``out`` and its summary ``out.json``); returns it and a
    summary dict. Both outputs are checked before any work: neither may exist without
    ``overwrite``, and their folder must be writable. ``read_posterior`` as
    :func:`training_runs_from_config`."""
    from ubet.io import atomic_path, check_writable

    out = Path(out)
    sidecar = Path(str(out) + ".json")
    check_writable([out, sidecar], overwrite)
    runs, opts = training_runs_from_config(path, read_posterior)
    cfg = load_surrogate_config(path)
    wanted = list(opts["channels"])
    if any(t.case_file is not None for t in cfg.case):  # hover case files: L+ D+ and the
        # force and moments their data have (whatever [surrogate] channels says)
        wanted += [c for c in (*CHANNELS, *HOVER_DATA_CHANNELS.values()) if c not in wanted]
    channels, dropped = _train_channels([r[0].channels for r in runs], wanted)
    if not channels:
        raise SurrogateError("the cases share no channel to correct")
    for r in runs:
        for c in r:  # (a channel a case does not measure is missing for it: not checked)
            X, R = features(c), _residuals(c, [ch for ch in channels if ch in c.channels])
            if not (np.all(np.isfinite(X)) and np.all(np.isfinite(R))):
                raise SurrogateError(
                    "the training features or residuals are not finite (the "
                    "cases' inputs overflow); nothing was trained"
                )
    groups = [
        t.group if t.group is not None else f"[[case]] #{i + 1}" for i, t in enumerate(cfg.case)
    ]
    sur, summary = fit_across_runs(
        runs,
        channels,
        random_state=opts["seed"],
        n_members=opts["n_members"],
        progress=progress,
        groups=groups,
    )
    summary["cases"] = summary.pop("runs")
    if dropped:
        summary["channels_dropped"] = {
            ch: "measured by one case only: its band cannot be calibrated" for ch in dropped
        }
    if opts["coefficients"] is not None:
        sur.coefficients_ = dataclasses.asdict(opts["coefficients"])
    sur.provenance_ = {
        "posterior": opts["posterior"] or "none (literature coefficients)",
        "case_posteriors": [f"{k}={v}" for k, v in opts["case_posteriors"].items()],
        "cases": summary["cases"],
        "draws": opts["draws"],
        "seed": opts["seed"],
        "config": str(Path(path).resolve()),
    }
    summary["posterior"] = opts["posterior"]
    summary["case_posteriors"] = opts["case_posteriors"]
    try:  # strict JSON, checked before anything is written
        text = json.dumps(summary, indent=2, allow_nan=False)
    except ValueError:
        raise SurrogateError(
            f"the training summary is not finite ({summary['sigma_aleatoric']}"
            "); nothing was written"
        ) from None
    sur.save(out, overwrite=overwrite)
    with atomic_path(sidecar) as tmp:
        tmp.write_text(text)
    return sur, summary


def _train_channels(measured, wanted):
    """``(channels, dropped)``: of ``wanted``, those every case measures and those two or more
    cases measure (``measured``: each case's channels); one case measures everything."""
    n = len(measured)
    count = {ch: sum(ch in m for m in measured) for ch in wanted}
    keep = [ch for ch in wanted if count[ch] == n or count[ch] >= 2]
    return keep, [ch for ch in wanted if ch not in keep and count[ch] > 0]


def surrogate_coefficients(surrogate, default):
    """The Coefficients the surrogate was trained on (its posterior mean), else ``default``."""
    co = getattr(surrogate, "coefficients_", None)
    if co is None:
        return default
    from ubet import Coefficients

    try:
        return Coefficients(**co)
    except Exception as err:  # noqa: BLE001 - a broken table in a file
        raise SurrogateError(f"the surrogate's coefficients are not valid ({err})") from None


def surrogate_inputs(rc, surrogate: ResidualSurrogate):
    """The inputs (:func:`surrogates.features.features`) of one wingbeat in the columns the
    surrogate was trained on, by the names its file lists (a file written before an input was
    added gets the inputs it knows); a surrogate trained on an input this release does not
    make fails in one line saying to retrain it."""
    X = features(rc)
    names = getattr(surrogate, "feature_names_", None)
    if names is None or list(names) == list(FEATURE_NAMES):
        return X
    unknown = [str(n) for n in names if n not in FEATURE_NAMES]
    if unknown:
        raise SurrogateError(
            f"the surrogate was trained on inputs this release does not make "
            f"({', '.join(unknown[:4])}{', ...' if len(unknown) > 4 else ''}): retrain it "
            "with `ubet surrogate train`"
        )
    return X[:, [FEATURE_NAMES.index(n) for n in names]]


def correct(rc, surrogate: ResidualSurrogate):
    """Surrogate-corrected channels of one wingbeat (:class:`ResidualCase`) and the notes:
    ``({channel: dict(ubet, corrected, sd, lo, hi)}, info)``. The correction has zero mean
    over the wingbeat (the cycle means stay the calibrated physics'); where the inputs lie
    beyond the calibrated range the correction tapers off and the band becomes calibrated
    UBET's own (``info["weight"]`` 0: fallback), and so it is for a channel whose gate is off
    (``info["gate"][channel]`` False: the correction did not help it on held-out runs);
    ``info["status"][channel]`` says in words which of these a channel is."""
    names = getattr(surrogate, "channels_", None) or list(CHANNELS)
    chans = [c for c in names if c in rc.ubet["total"]]
    if not chans:
        raise SurrogateError(
            f"the surrogate corrects {', '.join(names)}; this case has "
            f"{', '.join(rc.ubet['total'])}"
        )
    b = surrogate.predict_band(surrogate_inputs(rc, surrogate))
    out = {}
    for ch in chans:
        j = names.index(ch)
        c = b["correction"][:, j]
        base = rc.ubet["total"][ch]
        value = base + (c - c.mean())
        out[ch] = {
            "ubet": base,
            "corrected": value,
            "sd": b["sd"][:, j],
            "lo": value - b["half"][:, j],
            "hi": value + b["half"][:, j],
        }
    w = b["weight"]
    info = {
        "weight": w,
        "distance": b["distance"],
        "conformal": b["conformal"],
        "fallback_share": float(np.mean(w < 1.0)),
        "gate": {ch: bool(b["gate"][names.index(ch)]) for ch in chans},
        "notes": [],
    }
    info["status"] = {ch: _status(info["gate"][ch], w) for ch in chans}
    off = [ch for ch in chans if not info["gate"][ch]]
    if off:
        info["notes"].append(
            f"no correction of {', '.join(c.replace('_plus', '+') for c in off)}: it did not "
            "help there on the runs held out in training (calibrated UBET, its own band)"
        )
    if np.all(w == 0):
        info["notes"].append(
            "every input lies beyond the range the surrogate's band was "
            "calibrated for: the prediction is calibrated UBET alone, with its "
            "own conformal band (no correction)"
        )
    elif np.any(w < 1):
        info["notes"].append(
            f"{np.mean(w < 1):.0%} of the samples lie beyond the calibrated "
            "range: there the correction tapers off to calibrated UBET"
        )
    if not b["conformal"]:
        info["notes"].append(
            "the band is not conformally calibrated (trained on one run): "
            "1.88 sd of the ensemble spread and scatter"
        )
    return out, info


def _status(gate, weight):
    """A corrected channel's status in words (:func:`correct`): its gate and the weights."""
    fallback = "calibrated UBET with its fallback band"
    if not gate:
        return f"not corrected ({fallback}): the correction did not help on held-out runs"
    if np.all(weight == 0):
        return f"not corrected ({fallback}): every input lies beyond the calibrated range"
    if np.any(weight < 1):
        return (
            f"corrected, tapering to {fallback} on the {np.mean(weight < 1):.0%} of the "
            "samples beyond the calibrated range"
        )
    return "corrected"


def corrected(case, surrogate: ResidualSurrogate):
    """Surrogate-corrected channels of a hover case: ``{channel: (ubet, corrected, sd)}`` for
    each channel of :func:`corrected_hover` that a surrogate channel corrects (or falls back
    for, with its band)."""
    out, _ = corrected_hover(case, surrogate)
    return {ch: (v["ubet"], v["corrected"], v["sd"]) for ch, v in out.items() if "sd" in v}


def hover_sources(surrogate: ResidualSurrogate):
    """``(source, unused, used)`` of :func:`surrogates.features.hover_channel_map` for the
    surrogate's channels, ``used`` the surrogate channels some hover channel takes; a
    surrogate none of whose channels applies to a hover case fails in one line naming them
    and why (``ubet predict`` asks before simulating)."""
    names = list(getattr(surrogate, "channels_", None) or CHANNELS)
    source, unused = hover_channel_map(names)
    used = [c for c in dict.fromkeys(source.values()) if c is not None]
    if not used:
        why = "; ".join(f"{channel_label(c)}: {unused[c]}" for c in names)
        raise SurrogateError(
            f"none of the surrogate's channels applies to a hover case (L+, D+, Z+ from L+ or "
            f"Fz+): {why}"
        )
    return source, unused, used


def corrected_hover(case, surrogate: ResidualSurrogate):
    """Every channel of a hover case (:data:`surrogates.features.HOVER_OUTPUTS`: L+ D+ Z+ Y+
    M_f+ M+) with the surrogate's correction where one of its channels is the same quantity
    (:func:`surrogates.features.hover_channel_map`), on the surrogate's calibrated
    coefficients where it holds them (else the case's), induced velocity off: ``(out,
    info)``. A channel with a source: ``dict(ubet, corrected, sd, lo, hi, source)``, its
    source's zero-mean correction, sd and band (:func:`correct`: gate, taper and fallback
    band included) on its own UBET value; one without: ``dict(ubet)``, calibrated UBET alone.
    ``info``: as :func:`correct`'s, with ``status`` for every channel, ``unused`` (surrogate
    channel -> why no hover channel takes it) and notes saying both. A surrogate none of
    whose channels applies fails in one line naming them."""
    source, unused, used = hover_sources(surrogate)
    hover = dataclasses.replace(
        case,
        induced_velocity=False,
        coefficients=surrogate_coefficients(surrogate, case.coefficients),
    )
    rc = from_hover(hover)
    total = rc.ubet["total"]
    # L+ and D+ (the inputs' history) and the source channels under the surrogate's names
    # (Fz+: the hover case's vertical force); correct() corrects those of the surrogate's
    named = {c: total["Z_plus" if c == "Fz_plus" else c] for c in ("L_plus", "D_plus", *used)}
    fixed, info = correct(
        dataclasses.replace(rc, ubet={**rc.ubet, "total": named}, channels=tuple(used)),
        surrogate,
    )
    out, status = {}, {}
    for ch in HOVER_OUTPUTS:
        base, src = total[ch], source[ch]
        if src is None:
            out[ch] = {"ubet": base}
            status[ch] = "not corrected (calibrated UBET alone, no band): no surrogate channel"
            continue
        o = fixed[src]
        value = base + (o["corrected"] - o["ubet"])
        half = o["hi"] - o["corrected"]
        out[ch] = {
            "ubet": base,
            "corrected": value,
            "sd": o["sd"],
            "lo": value - half,
            "hi": value + half,
            "source": src,
        }
        by = "" if src == ch else f" (by the surrogate's {channel_label(src)})"
        status[ch] = info["status"][src] + by
    bare = [channel_label(c) for c in HOVER_OUTPUTS if source[c] is None]
    if bare:
        info["notes"].append(
            f"not corrected: {', '.join(bare)} (no channel of the surrogate is the same "
            "quantity): calibrated UBET alone, without a band"
        )
    for why in dict.fromkeys(unused.values()):
        chans = ", ".join(channel_label(c) for c, w in unused.items() if w == why)
        info["notes"].append(f"the surrogate's {chans} not applied to a hover case: {why}")
    info["status"], info["unused"] = status, unused
    return out, info


def corrected_run(ref, surrogate: ResidualSurrogate):
    """Surrogate-corrected channels of a run folder's wingbeat (``run_case``), on the
    surrogate's calibrated coefficients: ``(out, info)`` as :func:`correct`."""
    from ubet import Coefficients

    co = surrogate_coefficients(surrogate, Coefficients())
    chans = [c for c in (getattr(surrogate, "channels_", None) or ()) if c in RUN_CHANNELS]
    if not chans:
        raise SurrogateError(
            "this surrogate corrects hover channels (L+, D+) only; train it on "
            "run folders to correct a run"
        )
    return correct(from_run(ref, co, channels=chans, with_reference=False), surrogate)
