"""Held-out evaluation of the residual surrogate: calibrate UBET on the training cases, learn
the residual reference - calibrated UBET there, and compare UBET alone with surrogate-corrected
UBET on cases never seen, in the stroke-reversal windows (0.1 T around each reversal) and over
the whole wingbeat; coverage of the combined band.

    python validation/surrogate_heldout.py [--refdata ../shared/refdata] [--uvlm data/reference_uvlm]

Prints the Markdown of VALIDATION.md section 6.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from calib.model import (CalibrationCase, CalibrationSpec, fit, posterior_mean_coefficients,
                         predict, unit_responses)
from surrogates.features import CHANNELS, features, from_hover, from_rigid, reversal_windows
from surrogates.model import ResidualSurrogate
from ubet.io.refcases import DEFAULT_REFDATA, bumblebee, housefly


def wabbit_items(refdata, n_time):
    items = []
    for build, cycles in ((bumblebee, (1, 2)), (housefly, (0, 1))):
        for cyc in cycles:
            ref = build(refdata, cycle=cyc, n_time=n_time)
            items.append({"name": f"{ref.name}_c{cyc}", "kind": "rigid", "ref": ref})
    return items


def uvlm_items(folder, n_time):
    import dataclasses

    from ubet.io import load_case
    from ubet.io.reference import read_csv
    from ubet.simulate import Discretisation

    items = []
    for toml in sorted(Path(folder).glob("*.toml")):
        csv = toml.with_suffix(".csv")
        if not csv.is_file():
            continue
        case = load_case(toml)
        case = dataclasses.replace(case, induced_velocity=False,
                                   discretisation=Discretisation(n_time, 40))
        f = case.conditions.frequency
        hist = read_csv(csv, frequency=f)
        t = np.arange(n_time) / (n_time * f)
        t0 = hist.time[0]
        k = int(np.floor(t0 * f + 1e-9))
        ref = hist.resample(t + k / f, method="cubic", periodic=True)
        items.append({"name": case.name, "kind": "hover", "case": case,
                      "obs": {"L": ref.channel("L"), "D": ref.channel("D")}})
    return items


def calib_case(item, family="fourier"):
    if item["kind"] == "rigid":
        ref = item["ref"]

        def run(co):
            out = ref.model(co, induced_velocity=False)
            return {"L": out["L"], "D": out["D"]}
        return CalibrationCase.from_run(item["name"], run, ref.t,
                                        {c: ref.reference[c] for c in ("L", "D")}, {}, family)
    from calib.data import hover_run

    n, f = item["case"].discretisation.n_time, item["case"].conditions.frequency
    return CalibrationCase.from_run(item["name"], hover_run(item["case"], ("L", "D")),
                                    np.arange(n) / (n * f), item["obs"], {}, family)


def residual_case(item, co):
    if item["kind"] == "rigid":
        ref, s = item["ref"], item["ref"].setup
        return from_rigid(s["motion"], s["wing"], s["frequency"], s["density"], co, ref.t,
                          item["name"], {"L": ref.reference["L"], "D": ref.reference["D"]})
    import dataclasses

    return from_hover(dataclasses.replace(item["case"], coefficients=co), item["obs"],
                      item["name"])


def rms(x):
    return float(np.sqrt(np.mean(x**2)))


def evaluate(train, test, seed=0, draws=500):
    spec = CalibrationSpec(tuple(calib_case(i) for i in train), draws=draws, tune=draws)
    idata = fit(spec, random_seed=seed, progressbar=False)
    co = posterior_mean_coefficients(idata)
    rtrain = [residual_case(i, co) for i in train]
    X = np.concatenate([features(r) for r in rtrain])
    Y = np.concatenate([np.column_stack([r.residual[c] for c in CHANNELS]) for r in rtrain])
    groups = np.concatenate([np.full(r.t_over_T.size, k) for k, r in enumerate(rtrain)])
    t0 = time.perf_counter()
    sur = ResidualSurrogate(random_state=seed).fit(X, Y, groups)
    train_s = time.perf_counter() - t0
    rows = []
    for item in test:
        rc = residual_case(item, co)
        mean, sd = sur.predict_dist(features(rc))
        win = reversal_windows(rc)
        # posterior spread of calibrated UBET on this case (mean band, no data needed)
        cc = calib_case(item)
        band = predict(idata, unit_responses(cc.run, "fourier"), "fourier", rc.t_over_T.size)
        for j, ch in enumerate(CHANNELS):
            r0 = rc.residual[ch]
            r1 = r0 - mean[:, j]
            src = "L" if ch == "L_plus" else "D"
            q = band[f"mu:{src}"].values
            scale = np.max(np.abs(rc.ubet["total"][ch])) / max(np.max(np.abs(q[2])), 1e-300)
            sd_ubet = (q[4] - q[0]) / 3.76 * scale
            sd_tot = np.sqrt(sd_ubet**2 + sd[:, j] ** 2)
            rows.append({
                "case": item["name"], "channel": ch,
                "rev_ubet": rms(r0[win]), "rev_corr": rms(r1[win]),
                "all_ubet": rms(r0), "all_corr": rms(r1),
                "inside94_combined": float(np.mean(np.abs(r1) <= 1.88 * sd_tot)),
                "inside94_ubet_only": float(np.mean(np.abs(r0) <= 1.88 * sd_ubet)),
            })
    return rows, train_s


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument("--uvlm", default="data/reference_uvlm")
    parser.add_argument("--n-time", type=int, default=200)
    parser.add_argument("--out", default="validation/out")
    parser.add_argument("--heldout", nargs="*", default=["uvlm_del", "uvlm_mid",
                                                          "uvlm_small_stroke"],
                        help="UVLM cases held out (never seen in training)")
    args = parser.parse_args()
    wab = wabbit_items(args.refdata, args.n_time)
    uv = uvlm_items(args.uvlm, args.n_time) if Path(args.uvlm).is_dir() else []
    splits = {"WABBIT, other wingbeats (same kinematics)": (
        [w for w in wab if w["name"] in ("bumblebee_c2", "housefly_c1")],
        [w for w in wab if w["name"] in ("bumblebee_c1", "housefly_c0")])}
    if len(uv) >= 4:
        test = [u for u in uv if u["name"] in args.heldout]
        splits["UVLM, held-out kinematics"] = ([u for u in uv if u not in test], test)
    results = {}
    for label, (train, test) in splits.items():
        rows, train_s = evaluate(train, test)
        results[label] = {"train": [i["name"] for i in train], "test": [i["name"] for i in test],
                          "train_s": train_s, "rows": rows}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "surrogate_heldout.json").write_text(json.dumps(results, indent=2))
    for label, r in results.items():
        print(f"### {label}\n\ntrain: {', '.join(r['train'])}; held out: {', '.join(r['test'])};"
              f" surrogate training {r['train_s']:.0f} s\n")
        print("| case | channel | RMS reversal UBET | corrected | change | RMS cycle UBET | "
              "corrected | change | inside 94% (UBET band / combined) |")
        print("|---|---|---|---|---|---|---|---|---|")
        for x in r["rows"]:
            print(f"| {x['case']} | {x['channel']} | {x['rev_ubet']:.3f} | {x['rev_corr']:.3f} | "
                  f"{100 * (x['rev_corr'] / x['rev_ubet'] - 1):+.0f}% | {x['all_ubet']:.3f} | "
                  f"{x['all_corr']:.3f} | {100 * (x['all_corr'] / x['all_ubet'] - 1):+.0f}% | "
                  f"{100 * x['inside94_ubet_only']:.0f}% / {100 * x['inside94_combined']:.0f}% |")
        print()


if __name__ == "__main__":
    main()
