"""Issue 8, flexible curves: a local basis (the spline curves of
:func:`ubet.coefficients.spline_curves`) against the global Fourier family, by least squares of
the default term library with C_D >= 0 imposed, on the metric definitions of
validation/accuracy.py (no priors, no noise model; each channel scaled by its RMS).

    python validation/spline_lstsq.py [--refdata ../shared/refdata] [--intervals 4 6 9]

Rows: the Fourier family with C_D(alpha) >= 0 on 0..90 deg (validation/downwash_lstsq.py's
fit), and the spline family on n equal intervals of 0..90 deg with its C_D weights >= 0
(which makes C_D >= 0 at every angle), each plain or penalised: its calibration prior
(calib.priors: for the spline, sd SPLINE_SD per weight about Dickinson et al. projected on the
basis and a first-difference random walk of the deviation; for the C_D weights this is the
family's first prior, as the calibration's log-normal C_D weights are no least-squares
penalty: VALIDATION.md section 7) as a Gaussian penalty against a
residual sd ``--noise`` per sample in RMS units (i.i.d.). Columns: fitted wingbeat, other
wingbeat, the other insect. Prints two Markdown tables (NRMSE Fx / Fy / Fz; cycle-mean
errors and the fitted C_D(90 deg)) and the fitted C_D range; deterministic (no sampling), so
``python validation/doctables.py --check spline_lstsq`` (and ``spline_lstsq_means``)
regenerates and compares them with VALIDATION.md (tests/test_documents.py).
"""

from __future__ import annotations

import argparse
import functools

import numpy as np
from accuracy import CHANNELS, FIT, OTHER, case  # noqa: E402  (same folder)
from downwash_lstsq import SKIP, fit_design
from downwash_lstsq import fit as fourier_fit
from scipy.optimize import lsq_linear

from calib.model import ZERO, terms_for
from calib.priors import (
    FAMILIES,
    LIBRARY_TERMS,
    SPLINE_SD,
    default_priors,
    fourier_curves,
    spline_prior_means,
    spline_walk_sd,
)
from ubet.backend import NUMPY
from ubet.coefficients import Coefficients, spline_curves
from ubet.io.refcases import DEFAULT_REFDATA
from ubet.io.scores import metrics

GRID = np.radians(np.linspace(0.0, 90.0, 91))


def spline_columns(c, n):
    """Unit responses of the spline basis functions (forces: no centre of pressure enters)."""
    out = {}
    for j in range(1, n):
        w = [0.0] * (n - 1)
        w[j - 1] = 1.0
        out[f"cl_s{j}"] = c.run(
            Coefficients(**ZERO, cl_spline=tuple(w), cd_spline=(0.0,) * (n + 1))
        )
    for j in range(n + 1):
        w = [0.0] * (n + 1)
        w[j] = 1.0
        out[f"cd_s{j}"] = c.run(
            Coefficients(**ZERO, cl_spline=(0.0,) * (n - 1), cd_spline=tuple(w))
        )
    return out


def design(c, cols, names):
    rms = {ch: np.sqrt(np.mean(c.observed[ch] ** 2)) for ch in CHANNELS}
    A = np.concatenate([np.stack([cols[k][ch] for k in names], 1) / rms[ch] for ch in CHANNELS])
    b = np.concatenate([c.observed[ch] / rms[ch] for ch in CHANNELS])
    return A, b


def spline_fit(A, b, names, n, noise):
    """Least squares with the C_D weights >= 0; ``noise`` None, or the residual sd per sample
    against which the spline family's prior (calib.priors) enters as a Gaussian penalty."""
    lo = np.array([0.0 if k.startswith("cd_s") else -np.inf for k in names])
    if noise is None:
        return lsq_linear(A, b, bounds=(lo, np.inf), method="bvls").x
    prior_sd, walk_sd = SPLINE_SD, spline_walk_sd(n)
    centre = spline_prior_means(n)
    rows, rhs = [], []
    for prefix, m in (("cl_s", n - 1), ("cd_s", n + 1)):
        idx = [names.index(f"{prefix}{j}") for j in (range(1, n) if prefix == "cl_s" else range(m))]
        w0 = np.array([centre[names[i]] for i in idx])
        ridge = np.zeros((m, len(names)))
        ridge[np.arange(m), idx] = 1.0 / prior_sd
        rows.append(ridge)
        rhs.append(w0 / prior_sd)
        walk = np.zeros((m - 1, len(names)))
        walk[np.arange(m - 1), idx[1:]] = 1.0 / walk_sd
        walk[np.arange(m - 1), idx[:-1]] = -1.0 / walk_sd
        rows.append(walk)
        rhs.append(np.diff(w0) / walk_sd)
    Ap = np.concatenate([A / noise, *rows])
    bp = np.concatenate([b / noise, *rhs])
    return lsq_linear(Ap, bp, bounds=(lo, np.inf), method="bvls").x


def scores(c, cols, names, x):
    mu = {ch: sum(xi * cols[k][ch] for k, xi in zip(names, x)) for ch in CHANNELS}
    m = metrics(mu, c.observed)
    return (
        " / ".join(f"{m[ch]['nrmse']:.3f}" for ch in CHANNELS),
        " / ".join(f"{100 * m[ch]['mean_error_rel']:+.1f}%" for ch in CHANNELS),
    )


INTERVALS, NOISE = (4, 6, 9), 0.1
HEAD = (
    "| curves | housefly wb1 | housefly wb0 | bumblebee wb2 | bumblebee wb1 "
    "| housefly fit on bumblebee | bumblebee fit on housefly |"
)


@functools.lru_cache(maxsize=4)
def results(refdata=DEFAULT_REFDATA, intervals=INTERVALS, noise=NOISE):
    """Rows ``(label, NRMSE cells, mean-error cells, ((C_D min, C_D(90 deg)) per fit))``, the
    cells in the order of HEAD."""
    cases = {
        (ins, cyc): case(ins, cyc, refdata, "fourier", tuple(LIBRARY_TERMS))
        for ins in FIT
        for cyc in (FIT[ins], OTHER[ins])
    }
    lib = [
        t.name
        for t in terms_for("fourier", tuple(LIBRARY_TERMS))
        if t.name not in SKIP and t.name not in FAMILIES["fourier"]
    ]
    curves = list(FAMILIES["fourier"])
    order = [
        ("housefly", 1, "housefly", 0, "bumblebee", 2),
        ("bumblebee", 2, "bumblebee", 1, "housefly", 1),
    ]
    rows = []

    def row(label, cols_of, fitter, cd_of):
        nrm, mean, cdr = [], [], []
        for ins, cyc, _, oc, other, ocyc in order:
            names = fitter["names"]
            A, b = design(cases[(ins, cyc)], cols_of[(ins, cyc)], names)
            x = fitter["fit"](cases[(ins, cyc)], A, b)
            cdr.append(cd_of(dict(zip(names, x))))
            for key in ((ins, cyc), (ins, oc), (other, ocyc)):
                s = scores(cases[key], cols_of[key], names, x)
                nrm.append(s[0])
                mean.append(s[1])
        # column order: hf wb1, hf wb0, bb wb2, bb wb1, hf on bb, bb on hf
        perm = [0, 1, 3, 4, 2, 5]
        rows.append((label, [nrm[i] for i in perm], [mean[i] for i in perm], cdr))

    fourier_cols = {k: {n: c.responses[n][0] for n in lib + curves} for k, c in cases.items()}
    names_f = lib + curves

    def fourier_cd(p):
        cd = fourier_curves(GRID, p)[1]
        return cd.min(), cd[-1]

    row(
        "fourier (k = 0, 2, 4, 6), C_D >= 0 on 0..90 deg",
        fourier_cols,
        {"names": names_f, "fit": lambda c, A, b: fourier_fit([c], names_f)},
        fourier_cd,
    )
    priors = default_priors("fourier")
    P = np.zeros((len(curves), len(names_f)))
    mu = np.zeros(len(curves))
    for i, k in enumerate(curves):
        P[i, names_f.index(k)] = 1.0 / priors[k].params["sigma"]
        mu[i] = priors[k].params["mu"] / priors[k].params["sigma"]
    row(
        "fourier, penalised (its calibration prior)",
        fourier_cols,
        {
            "names": names_f,
            "fit": lambda c, A, b: fit_design(
                np.concatenate([A / noise, P]), np.concatenate([b / noise, mu]), names_f
            ),
        },
        fourier_cd,
    )
    for n in intervals:
        sp = {k: {**fourier_cols[k], **spline_columns(c, n)} for k, c in cases.items()}
        names_s = lib + [f"cl_s{j}" for j in range(1, n)] + [f"cd_s{j}" for j in range(n + 1)]

        def spline_cd(p, n=n):
            cd = spline_curves(
                GRID,
                [p[f"cl_s{j}"] for j in range(1, n)],
                [p[f"cd_s{j}"] for j in range(n + 1)],
                xp=NUMPY,
            )[1]
            return cd.min(), cd[-1]

        for penalty, tag in ((None, "plain"), (noise, "penalised")):
            row(
                f"spline, n = {n} ({90 / n:g} deg), {tag}",
                sp,
                {
                    "names": names_s,
                    "fit": lambda c, A, b, n=n, p=penalty, ns=names_s: spline_fit(A, b, ns, n, p),
                },
                spline_cd,
            )
    return tuple(rows)


def table(refdata=DEFAULT_REFDATA, rows=None):
    """NRMSE Fx / Fy / Fz of every row (VALIDATION.md section 7, local curves); ``rows`` of
    :func:`results` (default: its defaults)."""
    lines = [HEAD, "|---|---|---|---|---|---|---|"]
    lines += [
        f"| {label} | " + " | ".join(nrm) + " |" for label, nrm, _, _ in rows or results(refdata)
    ]
    return "\n".join(lines)


def means_table(refdata=DEFAULT_REFDATA, rows=None):
    """Cycle-mean errors Fx / Fy / Fz of every row and the fitted C_D(90 deg)."""
    lines = [
        HEAD + " C_D(90 deg), housefly / bumblebee fit |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, _, mean, cdr in rows or results(refdata):
        cd90 = " / ".join(f"{round(b, 2) + 0.0:.2f}" for _, b in cdr)  # no "-0.00"
        lines.append(f"| {label} | " + " | ".join(mean) + f" | {cd90} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument("--intervals", type=int, nargs="+", default=list(INTERVALS))
    parser.add_argument(
        "--noise", type=float, default=NOISE, help="residual sd per sample, RMS units"
    )
    args = parser.parse_args()
    rows = results(args.refdata, tuple(args.intervals), args.noise)
    print("NRMSE Fx / Fy / Fz\n\n" + table(args.refdata, rows))
    print("\ncycle-mean error Fx / Fy / Fz\n\n" + means_table(args.refdata, rows))
    print("\nfitted C_D: min over 0..90 deg, value at 90 deg (housefly fit; bumblebee fit)")
    for label, _, _, cdr in rows:
        print(f"  {label}: " + "; ".join(f"{a:.2f}, {b:.2f}" for a, b in cdr))


if __name__ == "__main__":
    main()
