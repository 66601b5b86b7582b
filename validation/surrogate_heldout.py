"""Leave-one-run-out scores of the residual surrogate on the real data: the WABBIT housefly
and bumblebee runs of ../shared/refdata (every wingbeat the logs cover) and the measured
robofly wingbeat (Muijres et al. 2014: its vertical force, Fz+ and L+, the other channels
missing for it). Train on all runs but one (residuals of calibrated UBET under posterior
draws, with the leave-one-run-out conformal band and per-channel gate of
``surrogates.train.fit_across_runs``, whose held-out groups are whole simulations: the
wingbeats of one simulation are held out together), score the held-out one: reversal-window
RMS and whole-cycle NRMSE of calibrated UBET alone and surrogate-corrected, per channel it
measures, and the share of the reference inside the 94% band; then leave one simulation out
(both wingbeats), where the band must widen or the prediction fall back to calibrated UBET.

    python validation/surrogate_heldout.py --posterior sur_cal/posterior.nc [--refdata DIR]
        [--inner simulation|wingbeat]

The posterior: ``ubet calibrate --run ../shared/refdata/adaptive-cfd__QSM-insects/
phi120.00_phim20.00_dTau0.05 --out sur_cal --no-progress`` (housefly wingbeat 1, Fx Fy Fz,
the defaults; about 3 minutes). Prints the Markdown of VALIDATION.md section 6 and writes
``validation/out/surrogate_heldout.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from calib.predict import posterior_coefficients
from surrogates.features import (
    DEFAULT_RUN_CHANNELS,
    channel_label,
    from_hover_run,
    from_run,
    reversal_windows,
)
from surrogates.train import correct, fit_across_runs
from ubet.io.refcases import DEFAULT_REFDATA, bumblebee, housefly, robofly

#: (simulation, builder, wingbeat); the robofly is one measured (steady, periodic) wingbeat
RUNS = (
    ("housefly", housefly, 0),
    ("housefly", housefly, 1),
    ("bumblebee", bumblebee, 1),
    ("bumblebee", bumblebee, 2),
    ("robofly", robofly, None),
)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def posteriors(args):
    """{simulation: posterior path} from ``--posterior``: one path for every run, or
    ``simulation=path`` for each of them (each insect's residuals under its own calibration)."""
    sims = list(dict.fromkeys(r[0] for r in RUNS))
    if len(args) == 1 and "=" not in args[0]:
        return dict.fromkeys(sims, args[0])
    out = dict(a.split("=", 1) for a in args if "=" in a)
    if len(out) != len(args) or sorted(out) != sorted(sims):
        raise SystemExit(f"--posterior: one path, or {' '.join(f'{s}=PATH' for s in sims)}")
    return out


def build(refdata, posterior, draws, n_train, n_eval, seed, channels):
    """The runs' training cases (posterior mean and draws) and evaluation case; ``posterior``
    a path or {simulation: path}."""
    if not isinstance(posterior, dict):
        posterior = {r[0]: posterior for r in RUNS}
    read = {p: posterior_coefficients(p, draws, seed) for p in set(posterior.values())}
    items = []
    for insect, builder, cyc in RUNS:
        mean, draw_cos = read[posterior[insect]]
        if cyc is None:  # a measured hover wingbeat
            ref_t, ref_e = (builder(refdata, n_time=n) for n in (n_train, n_eval))
            name, make = insect, from_hover_run
        else:
            ref_t, ref_e = (builder(refdata, cycle=cyc, n_time=n) for n in (n_train, n_eval))
            name, make = f"{insect}_wb{cyc}", from_run
        items.append(
            {
                "name": name,
                "insect": insect,
                "train": [make(ref_t, co, name, channels) for co in [mean, *draw_cos]],
                "eval": make(ref_e, mean, name, channels),
            }
        )
    return items


def score(sur, item, channels):
    rc = item["eval"]
    out, info = correct(rc, sur)
    win = reversal_windows(rc)
    rows = []
    for ch in [c for c in channels if c in rc.channels]:  # the channels the run measures
        ref, o = rc.reference[ch], out[ch]
        r0, r1 = ref - o["ubet"], ref - o["corrected"]
        rows.append(
            {
                "case": item["name"],
                "channel": ch,
                "rev_ubet": rms(r0[win]),
                "rev_corr": rms(r1[win]),
                "nrmse_ubet": rms(r0) / rms(ref),
                "nrmse_corr": rms(r1) / rms(ref),
                "inside94": float(np.mean((ref >= o["lo"]) & (ref <= o["hi"]))),
                "band_width_over_rms": float(np.mean(o["hi"] - o["lo"]) / rms(ref)),
                "gate": info["gate"][ch],
            }
        )
    return rows, {
        "fallback_share": info["fallback_share"],
        "mean_weight": float(np.mean(info["weight"])),
        "distance_median": float(np.median(info["distance"])),
        "notes": info["notes"],
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument(
        "--posterior",
        nargs="+",
        default=["sur_cal/posterior.nc"],
        help="one posterior for every run, or housefly=PATH bumblebee=PATH robofly=PATH",
    )
    parser.add_argument("--draws", type=int, default=4)
    parser.add_argument("--n-train", type=int, default=100)
    parser.add_argument("--n-eval", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="validation/out")
    parser.add_argument(
        "--inner",
        choices=("simulation", "wingbeat"),
        default="simulation",
        help="what the band's calibration holds out within the training runs: a whole "
        "simulation (its wingbeats together, the default; a channel measured by one "
        "training simulation only: gated off, its wingbeats held out one at a time) or each "
        "wingbeat",
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    channels = DEFAULT_RUN_CHANNELS
    post = posteriors(args.posterior)
    items = build(args.refdata, post, args.draws, args.n_train, args.n_eval, args.seed, channels)
    splits = []
    for it in items:
        splits.append((f"leave one run out: {it['name']}", [i for i in items if i is not it], [it]))
    for insect in ("housefly", "bumblebee"):  # the robofly's is its leave-one-run-out
        splits.append(
            (
                f"leave one simulation out: {insect}",
                [i for i in items if i["insect"] != insect],
                [i for i in items if i["insect"] == insect],
            )
        )
    results = []
    for label, train, test in splits:
        inner = args.inner
        groups = [i["insect"] if inner == "simulation" else i["name"] for i in train]
        sur, summary = fit_across_runs(
            [i["train"] for i in train], channels, random_state=args.seed, groups=groups
        )
        for it in test:
            rows, info = score(sur, it, channels)
            results.append(
                {
                    "split": label,
                    "train": [i["name"] for i in train],
                    "test": it["name"],
                    "inner": inner,
                    "train_s": summary["train_s"],
                    "band": summary["band"],
                    "rows": rows,
                    **info,
                }
            )
            print(
                f"{label}: {it['name']} trained in {summary['train_s']:.0f} s, fallback "
                f"{info['fallback_share']:.0%}",
                flush=True,
            )
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "surrogate_heldout.json").write_text(
        json.dumps(
            {
                "posterior": post,
                "draws": args.draws,
                "n_train": args.n_train,
                "n_eval": args.n_eval,
                "seed": args.seed,
                "inner": args.inner,
                "results": results,
            },
            indent=2,
        )
    )
    print()
    print(
        "| held out (trained on) | channel | reversal RMS UBET | corrected | change | NRMSE "
        "UBET | corrected | change | inside 94% | width / RMS | gate |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        lab = f"{r['test']} ({', '.join(r['train'])})"
        for x in r["rows"]:
            print(
                f"| {lab} | {channel_label(x['channel'])} | {x['rev_ubet']:.3f} | "
                f"{x['rev_corr']:.3f} | {100 * (x['rev_corr'] / x['rev_ubet'] - 1):+.0f}% | "
                f"{x['nrmse_ubet']:.3f} | {x['nrmse_corr']:.3f} | "
                f"{100 * (x['nrmse_corr'] / x['nrmse_ubet'] - 1):+.0f}% | "
                f"{100 * x['inside94']:.0f}% | {x['band_width_over_rms']:.2f} | "
                f"{'on' if x['gate'] else 'off'} |"
            )
            lab = ""
    print()
    for r in results:
        print(
            f"- {r['split']}, {r['test']}: band held out by {r['inner']}; training "
            f"{r['train_s']:.0f} s; median distance "
            f"{r['distance_median']:.2f} (d_ok {r['band']['d_ok']:.2f}); samples beyond the "
            f"calibrated range {100 * r['fallback_share']:.0f}% (mean weight "
            f"{r['mean_weight']:.2f})" + "".join(f"; {n}" for n in r["notes"])
        )


if __name__ == "__main__":
    main()
