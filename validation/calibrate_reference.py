"""Calibration on the WABBIT housefly and bumblebee runs: before/after errors, posterior vs
prior, band coverage; calibrate on one wingbeat and predict another; calibrate on one insect
and predict the other; PSIS-LOO comparison of coefficient families and likelihoods.

    python validation/calibrate_reference.py [--refdata ../shared/refdata] [--out validation/out]

Prints the Markdown of VALIDATION.md section 4 and writes figures and JSON to --out.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from accuracy import BUILD, CHANNELS, case  # noqa: E402  (same folder)

from calib.compat import az
from calib.model import CalibrationSpec, fit, predict
from calib.report import (
    band_figure,
    before_after,
    coverage,
    curves_figure,
    identified,
    prior_posterior,
)
from ubet.io.refcases import DEFAULT_REFDATA
from ubet.io.scores import metrics

FIT_CYCLE = {"housefly": 1, "bumblebee": 2}
OTHER_CYCLE = {"housefly": 0, "bumblebee": 1}


def calib_case(name, refdata, cycle, family):
    """The case of the accuracy comparison with the paper's terms only."""
    return case(name, cycle, refdata, family, ())


def predicted(idata, spec, fitted, new, seed=0):
    """Posterior-mean metrics and 94%-band coverage on a case that was not fitted, with the
    fitted case's noise (sigma in the fitted channel's units, rho) carried over."""
    from calib.likelihood import noise_draws
    from calib.model import channel_scale

    noise = {
        ch: noise_draws(idata, f"{fitted.name}:{ch}", channel_scale(fitted.observed[ch]))
        for ch in CHANNELS
    }
    ds = predict(idata, new.responses, spec.family, new.phase, noise=noise, random_seed=seed)
    out = {}
    post = {
        k: float(idata.posterior[k].mean()) if k in idata.posterior else v
        for k, v in spec.priors.items()
    }
    from calib.model import mean_model
    from calib.report import literature_params

    mu = mean_model(new.responses, {**literature_params(spec.family), **post}, spec.family)
    lit = mean_model(new.responses, literature_params(spec.family), spec.family)
    after, before = metrics(mu, new.observed), metrics(lit, new.observed)
    for ch in CHANNELS:
        q = ds[f"y:{ch}"].values
        obs = new.observed[ch]
        out[ch] = {
            "before": before[ch],
            "after": after[ch],
            "inside_94": float(np.mean((obs >= q[0]) & (obs <= q[4]))),
        }
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument("--out", default="validation/out")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    fits = {}
    for insect in BUILD:
        case = calib_case(insect, args.refdata, FIT_CYCLE[insect], "dickinson")
        spec = CalibrationSpec((case,), family="dickinson", likelihood="ar1", terms=())
        t0 = time.perf_counter()
        idata = fit(spec, random_seed=args.seed, progressbar=False)
        wall = time.perf_counter() - t0
        fits[insect] = (spec, idata, case)
        fig = band_figure(idata, case)
        fig.savefig(out / f"calib_{insect}_bands.png", dpi=110)
        curves_figure(idata, "dickinson").savefig(out / f"calib_{insect}_curves.png", dpi=110)
        results[insect] = {
            "wall_s": wall,
            "diagnostics": json.loads(idata.attrs["diagnostics"]),
            "before_after": before_after(spec, idata)[case.name],
            "coverage": {ch: coverage(idata, case, ch) for ch in CHANNELS},
            "parameters": prior_posterior(idata, spec),
            "identified": identified(spec),
        }
    for insect in BUILD:
        spec, idata, case = fits[insect]
        other = calib_case(insect, args.refdata, OTHER_CYCLE[insect], "dickinson")
        results[insect]["other_cycle"] = predicted(idata, spec, case, other)
        for target in BUILD:
            if target != insect:
                results[insect][f"predict_{target}"] = predicted(idata, spec, case, fits[target][2])
    # PSIS-LOO: families and likelihoods on the housefly
    loo = {}
    for family in ("dickinson", "sine"):
        for lik in ("ar1", "iid"):
            case = calib_case("housefly", args.refdata, 1, family)
            idata = fit(
                CalibrationSpec((case,), family=family, likelihood=lik, terms=()),
                random_seed=args.seed,
                progressbar=False,
            )
            loo[f"{family}/{lik}"] = idata
    cmp = az.compare(loo, ic="loo")
    results["loo"] = cmp[["rank", "elpd_loo", "p_loo", "elpd_diff", "dse", "warning"]].to_dict(
        "index"
    )
    (out / "calibration_results.json").write_text(json.dumps(results, indent=2, default=float))
    print_markdown(results)


def print_markdown(res):
    for insect in BUILD:
        r = res[insect]
        d = r["diagnostics"]
        print(
            f"### {insect} (fit on wingbeat {FIT_CYCLE[insect]}, {r['wall_s']:.0f} s, R-hat max "
            f"{d['rhat_max']:.3f}, ESS bulk min {d['ess_bulk_min']:.0f}, divergences "
            f"{d['divergences']})\n"
        )
        print(
            "| channel | NRMSE before | NRMSE after | mean error before | after | inside 94% "
            "band | other wingbeat NRMSE before -> after (inside 94%) |"
        )
        print("|---|---|---|---|---|---|---|")
        for ch in CHANNELS:
            ba, oc = r["before_after"][ch], r["other_cycle"][ch]
            print(
                f"| {ch} | {ba['before']['nrmse']:.3f} | {ba['after']['nrmse']:.3f} | "
                f"{ba['before']['mean_error']:+.3f} | {ba['after']['mean_error']:+.3f} | "
                f"{100 * r['coverage'][ch]['inside_94']:.0f}% | "
                f"{oc['before']['nrmse']:.3f} -> {oc['after']['nrmse']:.3f} "
                f"({100 * oc['inside_94']:.0f}%) |"
            )
        print()
        print("| parameter | prior mean | posterior mean | sd | 94% interval |")
        print("|---|---|---|---|---|")
        for p in r["parameters"]:
            if "post_mean" in p:
                mark = "" if p["parameter"] in r["identified"] else " (not in these channels)"
                print(
                    f"| {p['parameter']}{mark} | {p['prior_mean']:.3f} | {p['post_mean']:.3f} "
                    f"| {p['post_sd']:.3f} | {p['eti94_lo']:.3f} .. {p['eti94_hi']:.3f} |"
                )
        print()
    print("Cross-insect prediction (posterior of one, kinematics and CFD of the other):\n")
    print("| fitted on | predicted | channel | NRMSE literature | NRMSE calibrated | inside 94% |")
    print("|---|---|---|---|---|---|")
    for insect in BUILD:
        for target in BUILD:
            if target == insect:
                continue
            for ch in CHANNELS:
                p = res[insect][f"predict_{target}"][ch]
                print(
                    f"| {insect} | {target} | {ch} | {p['before']['nrmse']:.3f} | "
                    f"{p['after']['nrmse']:.3f} | {100 * p['inside_94']:.0f}% |"
                )
    print("\nPSIS-LOO (housefly, wingbeat 1):\n")
    print("| model | rank | elpd_loo | p_loo | elpd_diff | dse | warning |")
    print("|---|---|---|---|---|---|---|")
    for k, v in res["loo"].items():
        print(
            f"| {k} | {v['rank']} | {v['elpd_loo']:.1f} | {v['p_loo']:.1f} | "
            f"{v['elpd_diff']:.1f} | {v['dse']:.1f} | {v['warning']} |"
        )


if __name__ == "__main__":
    main()
