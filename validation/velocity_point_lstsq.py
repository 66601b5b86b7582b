"""Issue 8: the translational force on the velocity of a chord point (the three-quarter chord of
thin-airfoil theory, pitching included) instead of the feather axis'. Least squares of the
default term library (flexible curves), on the metric definitions of validation/accuracy.py,
without and with C_D(alpha) >= 0 imposed on 0..90 deg (:func:`downwash_lstsq.fit_design`).

    python validation/velocity_point_lstsq.py [--refdata ../shared/refdata] [--scan]
        [--calibrate 500]

Variants: (a) the model as it is (feather axis); (b) the translational force at the 3/4-chord
velocity, without the rotational force of Eq. (10) (which the 3/4-chord velocity contains at
small angles: Theodorsen's quasi-steady lift); (c) (b) with the rotational force kept, its scale
fitted; with --scan, (b) and (c) at the chord points 0.25 / 0.5 / 1.0 too. Per variant and
constraint prints the NRMSE Fx / Fy / Fz and the cycle-mean errors on housefly wingbeat 1
(fitted) and 0, bumblebee wingbeat 2 (fitted) and 1, and each insect's fit on the other insect,
then the adoption rule of the issue (decided before the numbers: (b) or (c) must lower the sum
of the three NRMSE of both insects in-sample and on their other wingbeat, and must not raise
the mean of the two cross-insect sums). A scratch study: deterministic, about a minute per
chord point on this machine. ``--calibrate N`` instead calibrates the default model (periodic
likelihood, 4 chains x (N + N), seed 1: validation/accuracy.py's settings) on each insect's
fitted wingbeat with the translational force at the feather axis and at 0.75 c (c: every term
kept) and prints the posterior-mean scores (:func:`accuracy.score`): several minutes.
"""

from __future__ import annotations

import argparse

import numpy as np
from accuracy import BUILD, CHANNELS, FIT, OTHER, case, score  # noqa: E402  (same folder)
from downwash_lstsq import SKIP, design, fit_design  # noqa: E402  (same folder)

from calib.model import CalibrationSpec, fit, posterior_params, terms_for
from calib.priors import LIBRARY_TERMS
from ubet.io.refcases import DEFAULT_REFDATA
from ubet.io.scores import metrics

TERMS = tuple(LIBRARY_TERMS)
ALL_NAMES = [t.name for t in terms_for("fourier", TERMS) if t.name not in SKIP]


def build(insect, cycle, refdata, x_point):
    """One wingbeat as a calibration case (default library, flexible curves), the
    translational force on the velocity of the chord point ``x_point`` (None: feather axis)."""
    settings = None if x_point is None else {"x_velocity_translational": x_point}
    return case(insect, cycle, refdata, "fourier", TERMS, settings=settings)


def solve(c, names, constrained):
    A, b = design(c, names)
    if constrained:
        return fit_design(A, b, names)
    return np.linalg.lstsq(A, b, rcond=None)[0]


def scores(c, names, x):
    mu = {ch: sum(xi * c.responses[n][0][ch] for n, xi in zip(names, x)) for ch in CHANNELS}
    m = metrics(mu, c.observed)
    return [m[ch]["nrmse"] for ch in CHANNELS], [m[ch]["mean_error_rel"] for ch in CHANNELS]


def variant(cases, names, constrained):
    """{target: (nrmse triple, mean-error triple)} and the fitted weights per insect."""
    hf, bb = ("housefly", FIT["housefly"]), ("bumblebee", FIT["bumblebee"])
    hf0, bb1 = ("housefly", OTHER["housefly"]), ("bumblebee", OTHER["bumblebee"])
    out, weights = {}, {}
    for fitted, targets in ((hf, (hf, hf0, bb)), (bb, (bb, bb1, hf))):
        x = solve(cases[fitted], names, constrained)
        weights[fitted[0]] = dict(zip(names, x))
        for k, label in zip(targets, ("in", "other", "cross")):
            out[(fitted[0], label)] = scores(cases[k], names, x)
    return out, weights


COLUMNS = (
    ("housefly", "in", "housefly wb1"),
    ("housefly", "other", "housefly wb0"),
    ("bumblebee", "in", "bumblebee wb2"),
    ("bumblebee", "other", "bumblebee wb1"),
    ("housefly", "cross", "housefly fit on bumblebee"),
    ("bumblebee", "cross", "bumblebee fit on housefly"),
)


def row(label, res, means=False):
    cells = []
    for insect, kind, _ in COLUMNS:
        nr, me = res[(insect, kind)]
        cells.append(
            " / ".join(f"{100 * v:+.1f}%" for v in me)
            if means
            else " / ".join(f"{v:.3f}" for v in nr)
        )
    return f"| {label} | " + " | ".join(cells) + " |"


def adopted(base, cand):
    """The issue's rule: both insects better in-sample and on the other wingbeat (sum of the
    three NRMSE), and the mean cross-insect sum not worse."""
    total = {k: sum(v[0]) for k, v in base.items()}
    new = {k: sum(v[0]) for k, v in cand.items()}
    own = all(new[(i, k)] < total[(i, k)] for i in BUILD for k in ("in", "other"))
    cross = np.mean([new[(i, "cross")] for i in BUILD]) <= np.mean(
        [total[(i, "cross")] for i in BUILD]
    )
    return own and cross


def calibrated(refdata, draws, seed=1):
    """Markdown rows: the calibrated default model with the translational force at the feather
    axis and at the 3/4 chord, scored in-sample, on the other wingbeat and on the other insect
    (NRMSE, cycle-mean error, inside the 94% band, band width over RMS, Fx / Fy / Fz)."""
    lines = [
        "| run, translational velocity at | scored on | NRMSE | cycle-mean error "
        "| inside 94% band | band width / RMS |",
        "|---|---|---|---|---|---|",
    ]
    for x_point in (None, 0.75):
        fitted = {i: build(i, FIT[i], refdata, x_point) for i in BUILD}
        fits = {}
        for insect in BUILD:
            spec = CalibrationSpec(
                (fitted[insect],),
                family="fourier",
                likelihood="periodic",
                terms=TERMS,
                draws=draws,
                tune=draws,
            )
            fits[insect] = (spec, fit(spec, random_seed=seed, progressbar=False))
        for insect in BUILD:
            spec, idata = fits[insect]
            rot = float(np.mean(posterior_params(idata, spec.priors)["rot_scale"]))
            where = "feather axis" if x_point is None else f"{x_point:g} c"
            cross = next(i for i in BUILD if i != insect)
            for label, target in (
                (f"wb{FIT[insect]} (fitted)", fitted[insect]),
                (f"wb{OTHER[insect]}", build(insect, OTHER[insect], refdata, x_point)),
                (f"{cross} wb{FIT[cross]}", fitted[cross]),
            ):
                s = score(idata, spec, fitted[insect], target)
                cells = [
                    " / ".join(fmt.format(scale * s[ch][key]) for ch in CHANNELS)
                    for key, fmt, scale in (
                        ("nrmse", "{:.3f}", 1),
                        ("mean_error_rel", "{:+.1f}%", 100),
                        ("inside_94", "{:.0f}%", 100),
                        ("width_94_over_rms", "{:.2f}", 1),
                    )
                ]
                lines.append(
                    f"| {insect} (rot_scale {rot:.2f}), {where} | {label} | "
                    + " | ".join(cells)
                    + " |"
                )
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument("--scan", action="store_true", help="also chord points 0.25, 0.5, 1.0")
    parser.add_argument(
        "--calibrate", type=int, default=None, metavar="N", help="calibrate, N draws and N tuning"
    )
    args = parser.parse_args()
    if args.calibrate:
        print(calibrated(args.refdata, args.calibrate))
        return
    points = [None, 0.75] + ([0.25, 0.5, 1.0] if args.scan else [])
    no_rot = [n for n in ALL_NAMES if n != "rotational"]
    header = "| variant | " + " | ".join(c[2] for c in COLUMNS) + " |"
    rule = "|---" * (len(COLUMNS) + 1) + "|"
    for constrained in (False, True):
        results = {}
        for xp_ in points:
            cases = {
                (i, cyc): build(i, cyc, args.refdata, xp_)
                for i in BUILD
                for cyc in (FIT[i], OTHER[i])
            }
            if xp_ is None:
                results["(a) feather axis (as it is)"] = variant(cases, ALL_NAMES, constrained)
                continue
            results[f"(b) {xp_:g} c, no rotational force"] = variant(cases, no_rot, constrained)
            results[f"(c) {xp_:g} c, rotational force fitted"] = variant(
                cases, ALL_NAMES, constrained
            )
        title = "C_D >= 0 imposed" if constrained else "unconstrained"
        for means in (False, True):
            what = "cycle-mean errors" if means else "NRMSE"
            print(f"\n{title}, {what} Fx / Fy / Fz\n\n{header}\n{rule}")
            for label, (res, _) in results.items():
                print(row(label, res, means))
        base = results["(a) feather axis (as it is)"][0]
        print()
        for label, (res, w) in results.items():
            if label.startswith("(a)"):
                continue
            sums = {k: round(sum(v[0]), 3) for k, v in res.items()}
            rot = {i: round(float(w[i].get("rotational", 0.0)), 3) for i in BUILD}
            print(f"{title}: {label}: adopt {adopted(base, res)}; sums {sums}; rot_scale {rot}")
        print(
            f"{title}: (a) sums "
            + str({k: round(sum(v[0]), 3) for k, v in base.items()})
            + "; rot_scale "
            + str(
                {
                    i: round(float(results["(a) feather axis (as it is)"][1][i]["rotational"]), 3)
                    for i in BUILD
                }
            )
        )


if __name__ == "__main__":
    main()
