"""Accuracy of calibrated UBET on the WABBIT runs, on the metric definitions of the accuracy
comparison with the least-squares quasi-steady peer (adaptive-cfd/QSM-insects):

right wing, global-frame forces, wingbeat [k, k+1) on 200 samples t = k + i/200 (wingbeat 0 at
mid-points: the logs start after t = 0), CFD read raw with restarts resolved (the last written
value kept) and linearly interpolated; NRMSE = RMS(model - CFD) / RMS(CFD); mean error =
(mean model - mean CFD) / |mean CFD|; posterior mean of the coefficients.

    python validation/accuracy.py [--refdata ../shared/refdata] [--out validation/out]
        [--draws 1000] [--compare] [--moments] [--hold-means 0.02] [--insects bumblebee]
        [--family spline] [--delays fitted|fixed|off] [--delay-time 0.03]

(from a checkout other than the one installed in the environment, put it first on the path,
``PYTHONPATH=. python validation/accuracy.py``: the script's folder, not the checkout, is on
sys.path, so the installed copy of ubet and calib would be imported).

Prints Markdown tables (VALIDATION.md section 7) and writes accuracy.json to --out. With
--compare it also fits the i.i.d., AR(1) and periodic likelihoods and the paper's term set and
scores each on the wingbeat it was not fitted on (those fits hold no cycle means). The
default and --moments fits hold each channel's cycle mean, as a configuration file does by
default
(:func:`calib.likelihood.cycle_mean_observations`; --hold-means 0: none).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from calib import likelihood as lik
from calib.model import (
    CalibrationCase,
    CalibrationSpec,
    channel_scale,
    fit,
    mean_model,
    posterior_params,
    predict,
)
from calib.priors import FAMILIES, LIBRARY_TERMS
from ubet.coefficients import DELAY_FIELDS, Coefficients
from ubet.io.refcases import DEFAULT_REFDATA, bumblebee, housefly
from ubet.io.scores import band_scores, metrics

CHANNELS = ("Fx", "Fy", "Fz")
BUILD = {"housefly": housefly, "bumblebee": bumblebee}
FIT = {"housefly": 1, "bumblebee": 2}
OTHER = {"housefly": 0, "bumblebee": 1}
PEER = {"housefly": (0.098, 0.250, 0.115), "bumblebee": (0.135, 0.212, 0.137)}
BEFORE = {"housefly": (0.149, 0.372, 0.260), "bumblebee": (0.310, 0.359, 0.239)}


def case(
    insect,
    cycle,
    refdata,
    family,
    terms,
    channels=CHANNELS,
    hold_means=None,
    settings=None,
    run_options=None,
):
    """One wingbeat of a run as a calibration case; ``hold_means`` a relative sd: each channel's
    observed cycle mean is then an observation of its own
    (:func:`calib.likelihood.cycle_mean_observations`); ``settings`` coefficient fields fixed
    in every run of the model (e.g. ``{"x_velocity_translational": 0.75}``); ``run_options``
    more options of the run (:data:`ubet.io.runs.RUN_OPTIONS`, e.g. ``start_duration``)."""
    grid = "start" if cycle > 0 else "mid"
    ref = BUILD[insect](refdata, cycle=cycle, grid=grid, **(run_options or {}))
    observed = {c: ref.reference[c] for c in channels}
    means = None if hold_means is None else lik.cycle_mean_observations(observed, hold_means)

    def run(co):
        fixed = {**SETTINGS, **(settings or {})}
        out = ref.model(co.replace(**fixed) if fixed else co, induced_velocity=False)
        return {c: out[c] for c in channels}

    return CalibrationCase.from_run(
        f"{insect}_wb{cycle}",
        run,
        ref.t,
        observed,
        {c: ref.units[c] for c in channels},
        family,
        provenance={"reference": insect, "cycle": cycle},
        cycle_means=means,
        terms=terms,
        period=1.0,
    )


def score(idata, spec, fitted, target, seed=0):
    """Posterior-mean metrics and 94% predictive band coverage and width on ``target``, with
    the noise model of the fitted case."""
    post = {k: float(np.mean(v)) for k, v in posterior_params(idata, spec.priors).items()}
    mu = mean_model(target.responses, post, spec.family)
    m = metrics(mu, target.observed)
    noise = {
        ch: lik.noise_draws(idata, f"{fitted.name}:{ch}", channel_scale(fitted.observed[ch]))
        for ch in target.observed
    }
    ds = predict(idata, target.responses, spec.family, target.phase, noise=noise, random_seed=seed)
    out = {}
    for ch, y in target.observed.items():
        q = ds[f"y:{ch}"].values
        band = band_scores(q[0], q[-1], y)
        out[ch] = {key: m[ch][key] for key in ("nrmse", "mean_error_rel", "mean_over_rms")}
        out[ch].update(inside_94=band["inside"], width_94_over_rms=band["width_over_rms"])
    return out


#: coefficient fields fixed in every case's runs (``--delay-time``), beside a case's own
#: ``settings``
SETTINGS: dict = {}
#: ``--delays``: the delayed fractions of the reversal terms fitted (their default priors),
#: fixed at the forward model's defaults, or off (fixed at 0)
DELAY_CHOICES = ("fitted", "fixed", "off")


def delay_priors(choice):
    """The priors that ``--delays choice`` overrides (None: the defaults)."""
    if choice == "fitted":
        return None
    return {f: 0.0 if choice == "off" else getattr(Coefficients(), f) for f in DELAY_FIELDS}


def calibrate(
    insect, refdata, family, terms, likelihood, draws, seed, hold_means=None, priors=None
):
    fitted = case(insect, FIT[insect], refdata, family, terms, hold_means=hold_means)
    spec = CalibrationSpec(
        (fitted,),
        family=family,
        likelihood=likelihood,
        terms=terms,
        draws=draws,
        tune=draws,
        priors=priors,
    )
    t0 = time.perf_counter()
    idata = fit(spec, random_seed=seed, progressbar=False)
    return spec, idata, fitted, time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument("--out", default="validation/out")
    parser.add_argument("--draws", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--compare", action="store_true")
    parser.add_argument(
        "--hold-means",
        type=float,
        default=lik.CYCLE_MEAN_REL_SD,
        metavar="REL_SD",
        help="each fitted channel's observed cycle mean as an observation of its own "
        "with sd REL_SD x |mean| (channels with |mean| > 0.2 RMS; the default, "
        f"{lik.CYCLE_MEAN_REL_SD:g}, is the configuration files' default and the CFD's "
        "wingbeat-to-wingbeat scatter; 0: none); the default and --moments fits, not "
        "--compare",
    )
    parser.add_argument(
        "--insects",
        nargs="+",
        choices=list(BUILD),
        default=list(BUILD),
        help="runs to fit (cross-insect scores need both)",
    )
    parser.add_argument(
        "--family",
        choices=list(FAMILIES),
        default="fourier",
        help="coefficient-curve family of the default and --moments fits",
    )
    parser.add_argument(
        "--delays",
        choices=DELAY_CHOICES,
        default="fitted",
        help="the delayed fractions of the reversal terms in the default fits: fitted (the "
        "default priors), fixed at the forward model's defaults, or off",
    )
    parser.add_argument(
        "--delay-time",
        type=float,
        default=None,
        metavar="TAU",
        help="the delays' time constant in wingbeats in every run (default: the forward "
        "model's, 0.03)",
    )
    parser.add_argument(
        "--moments",
        action="store_true",
        help="also calibrate on forces and moments about the pivot, and score "
        "moments, aerodynamic power and the feather moment",
    )
    args = parser.parse_args()
    if args.delay_time is not None:
        SETTINGS["delay_time"] = args.delay_time
    if args.hold_means == 0:
        args.hold_means = None
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    terms = tuple(LIBRARY_TERMS)
    res = {
        "default": {},
        "compare": {},
        "moments": {},
        "hold_means": args.hold_means,
        "family": args.family,
        "draws": args.draws,
        "delays": args.delays,
        "delay_time": args.delay_time,
    }
    fits = {}
    for insect in args.insects:
        spec, idata, fitted, wall = calibrate(
            insect,
            args.refdata,
            args.family,
            terms,
            "periodic",
            args.draws,
            args.seed,
            args.hold_means,
            delay_priors(args.delays),
        )
        fits[insect] = (spec, idata, fitted)
        r = {
            "wall_s": wall,
            "diagnostics": json.loads(idata.attrs["diagnostics"]),
            "in_sample": score(idata, spec, fitted, fitted),
            "other_wingbeat": score(
                idata, spec, fitted, case(insect, OTHER[insect], args.refdata, args.family, terms)
            ),
            "posterior_mean": {
                k: float(np.mean(v)) for k, v in posterior_params(idata, spec.priors).items()
            },
        }
        res["default"][insect] = r
    for insect in args.insects:
        spec, idata, fitted = fits[insect]
        other = next(k for k in BUILD if k != insect)
        if other in fits:
            res["default"][insect]["cross_insect"] = score(idata, spec, fitted, fits[other][2])
    if args.moments:
        fit_ch = CHANNELS + ("Mx", "My", "Mz")
        all_ch = fit_ch + ("P", "M_xi")
        for insect in BUILD:
            fitted = case(
                insect, FIT[insect], args.refdata, args.family, terms, fit_ch, args.hold_means
            )
            spec = CalibrationSpec(
                (fitted,),
                family=args.family,
                likelihood="periodic",
                terms=terms,
                draws=min(args.draws, 500),
                tune=min(args.draws, 500),
            )
            idata = fit(spec, random_seed=args.seed, progressbar=False)
            r = {}
            for label, cyc in (("in_sample", FIT[insect]), ("other_wingbeat", OTHER[insect])):
                target = case(insect, cyc, args.refdata, args.family, terms, all_ch)
                post = {
                    k: float(np.mean(v)) for k, v in posterior_params(idata, spec.priors).items()
                }
                m = metrics(mean_model(target.responses, post, args.family), target.observed)
                r[label] = {ch: {"nrmse": m[ch]["nrmse"], "corr": m[ch]["corr"]} for ch in all_ch}
            r["diagnostics"] = json.loads(idata.attrs["diagnostics"])
            r["posterior_mean"] = {
                k: float(np.mean(v)) for k, v in posterior_params(idata, spec.priors).items()
            }
            res["moments"][insect] = r
    if args.compare:
        for insect in BUILD:
            held = {}
            for label, family, t, likelihood in (
                ("paper terms, dickinson, ar1 (before)", "dickinson", (), "ar1"),
                ("library, fourier, iid", "fourier", terms, "iid"),
                ("library, fourier, ar1", "fourier", terms, "ar1"),
                ("library, dickinson, periodic", "dickinson", terms, "periodic"),
                ("library, fourier, periodic", "fourier", terms, "periodic"),
            ):
                spec, idata, fitted, wall = calibrate(
                    insect, args.refdata, family, t, likelihood, min(args.draws, 500), args.seed
                )
                target = case(insect, OTHER[insect], args.refdata, family, t)
                held[label] = {
                    "in_sample": score(idata, spec, fitted, fitted),
                    "other_wingbeat": score(idata, spec, fitted, target),
                    "wall_s": wall,
                }
            res["compare"][insect] = held
    (out / "accuracy.json").write_text(json.dumps(res, indent=2))
    print_markdown(res)


def _row(d):
    return " / ".join(f"{d[c]['nrmse']:.3f}" for c in CHANNELS)


def print_markdown(res):
    print(
        "| run (fitted wingbeat), Fx / Fy / Fz | NRMSE | cycle-mean error | inside 94% band "
        "| band width / RMS |"
    )
    print("|---|---|---|---|---|")
    for insect, r in res["default"].items():
        p, b = PEER[insect], BEFORE[insect]
        print(
            f"| {insect}: QSM-insects peer, least squares | {p[0]:.3f} / {p[1]:.3f} / "
            f"{p[2]:.3f} | | | |"
        )
        print(
            f"| {insect}: ubet before (paper terms, AR(1)) | {b[0]:.3f} / {b[1]:.3f} / "
            f"{b[2]:.3f} | | | |"
        )
        for label, key in (
            ("ubet now, in-sample", "in_sample"),
            ("ubet now, other wingbeat", "other_wingbeat"),
            ("ubet now, its posterior on the other insect", "cross_insect"),
        ):
            if key not in r:
                continue
            d = r[key]
            print(
                f"| {insect}: {label} | {_row(d)} | "
                + " / ".join(f"{100 * d[c]['mean_error_rel']:+.1f}%" for c in CHANNELS)
                + " | "
                + " / ".join(f"{100 * d[c]['inside_94']:.0f}%" for c in CHANNELS)
                + " | "
                + " / ".join(f"{d[c]['width_94_over_rms']:.2f}" for c in CHANNELS)
                + " |"
            )
    print()
    n = res.get("draws", "?")  # tune = draws (calibrate)
    for insect, r in res["default"].items():
        d = r["diagnostics"]
        print(
            f"- {insect}: NUTS 4 x ({n} + {n}) in {r['wall_s']:.0f} s, R-hat max "
            f"{d['rhat_max']:.3f}, ESS bulk min {d['ess_bulk_min']:.0f}, divergences "
            f"{d['divergences']}"
        )
    if res["moments"]:
        chans = list(next(iter(res["moments"].values()))["in_sample"])
        print("\nCalibrated on forces and moments (P and M_xi not fitted):\n")
        print("| run | " + " | ".join(chans) + " |")
        print("|---|" + "---|" * len(chans))
        for insect, r in res["moments"].items():
            for label in ("in_sample", "other_wingbeat"):
                print(
                    f"| {insect} {label.replace('_', ' ')} | "
                    + " | ".join(f"{r[label][c]['nrmse']:.3f}" for c in chans)
                    + " |"
                )
    if res["compare"]:
        print(
            "\n| run | model | in-sample NRMSE | other-wingbeat NRMSE | other wingbeat inside "
            "94% | width / RMS |"
        )
        print("|---|---|---|---|---|---|")
        for insect, held in res["compare"].items():
            for label, h in held.items():
                o = h["other_wingbeat"]
                print(
                    f"| {insect} | {label} | {_row(h['in_sample'])} | {_row(o)} | "
                    + " / ".join(f"{100 * o[c]['inside_94']:.0f}%" for c in CHANNELS)
                    + " | "
                    + " / ".join(f"{o[c]['width_94_over_rms']:.2f}" for c in CHANNELS)
                    + " |"
                )


if __name__ == "__main__":
    main()
