"""Issue 8, candidate (a): does a missing induced downwash explain why the bumblebee's
least-squares curves want C_D < 0? Least squares of the default term library (flexible curves)
with C_D(alpha) >= 0 imposed on 0..90 deg, on the metric definitions of
validation/accuracy.py, with the air velocity of each run plus a uniform induced velocity
``-w e``, ``e`` the direction of the CFD's mean force of both wings (the fitted wingbeat's
right-wing mean with its lateral part removed) and ``w`` Glauert's momentum value
``w = T / (2 rho A |V - w e|)``, T = 2 |mean force|, A = Phi R^2 the area both wings sweep.

    python validation/downwash_lstsq.py [--refdata ../shared/refdata] [--scale 1.0 0.5 0]

Prints, per scale of w (0 = the model as it is) and per fit (housefly wingbeat 1, bumblebee
wingbeat 2, both jointly), the NRMSE Fx / Fy / Fz on the fitted wingbeat, the other wingbeat
and the other insect, and the Fz cycle-mean error. A scratch study, not part of the model.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from accuracy import BUILD, CHANNELS, FIT, OTHER  # noqa: E402  (same folder)
from scipy.optimize import minimize

from calib.model import CalibrationCase, terms_for
from calib.priors import LIBRARY_TERMS, fourier_curves
from ubet.io.refcases import DEFAULT_REFDATA
from ubet.io.scores import metrics
from ubet.rigid import simulate_rigid

SKIP = ("cm_a", "cm_b", "rotational_rate")
CD_GRID = np.radians(np.linspace(0.0, 90.0, 91))


def glauert(ref, cycle):
    """(w, e): momentum-theory induced speed and the unit direction of the mean force."""
    F = np.array([np.mean(ref.reference[ch]) for ch in CHANNELS])
    F[1] = 0.0  # both wings: the lateral parts cancel
    e = F / np.linalg.norm(F)
    T = 2.0 * np.linalg.norm(F)
    motion, wing = ref.setup["motion"], ref.setup["wing"]
    A = motion.stroke_amplitude(1.0) * wing.span**2
    V = np.asarray(motion.free_stream, float)
    w = np.sqrt(T / (2 * A))
    for _ in range(200):
        w = T / (2 * A * np.linalg.norm(V - w * e))
    return w, e


def build(insect, cycle, refdata, extra):
    """The calibration case of one wingbeat with ``extra`` (global) added to the air velocity."""
    ref = BUILD[insect](refdata, cycle=cycle, grid="start" if cycle > 0 else "mid")
    s = ref.setup
    motion = dataclasses.replace(
        s["motion"], free_stream=tuple(np.asarray(s["motion"].free_stream, float) + extra)
    )

    def run(co):
        ds = simulate_rigid(
            motion, s["wing"], 1.0, 1.0, co, t=ref.t, n_span=s["n_span"], induced_velocity=False
        ).sel(component="total")
        F = ds.F_global.transpose("time", "axis").values
        return {"Fx": F[:, 0], "Fy": F[:, 1], "Fz": F[:, 2]}

    return ref, CalibrationCase.from_run(
        f"{insect}_wb{cycle}",
        run,
        ref.t,
        {c: ref.reference[c] for c in CHANNELS},
        {c: ref.units[c] for c in CHANNELS},
        "fourier",
        terms=tuple(LIBRARY_TERMS),
        period=1.0,
    )


def design(c, names):
    rms = {ch: np.sqrt(np.mean(c.observed[ch] ** 2)) for ch in CHANNELS}
    A = np.concatenate(
        [np.stack([c.responses[n][0][ch] for n in names], 1) / rms[ch] for ch in CHANNELS]
    )
    b = np.concatenate([c.observed[ch] / rms[ch] for ch in CHANNELS])
    return A, b


def fit(cases, names):
    """Least squares with C_D(alpha) >= 0 on CD_GRID (SLSQP from the unconstrained solution)."""
    A, b = (np.concatenate(x) for x in zip(*(design(c, names) for c in cases)))
    return fit_design(A, b, names)


def fit_design(A, b, names):
    """:func:`fit` on a design ``A x ~ b`` whose columns are ``names``."""
    unit = {n: 0.0 for n in names}
    G = np.stack(
        [
            fourier_curves(CD_GRID, {**unit, n: 1.0})[1]
            if n.startswith("cd_h")
            else np.zeros_like(CD_GRID)
            for n in names
        ],
        1,
    )
    H, g = A.T @ A, A.T @ b
    x0 = np.linalg.lstsq(A, b, rcond=None)[0]
    res = minimize(
        lambda x: 0.5 * x @ H @ x - g @ x,
        x0,
        jac=lambda x: H @ x - g,
        constraints=[{"type": "ineq", "fun": lambda x: G @ x, "jac": lambda x: G}],
        method="SLSQP",
        options={"maxiter": 1000, "ftol": 1e-12},
    )
    return res.x


def score(c, names, x):
    mu = {ch: sum(xi * c.responses[n][0][ch] for n, xi in zip(names, x)) for ch in CHANNELS}
    m = metrics(mu, c.observed)
    return (
        " / ".join(f"{m[ch]['nrmse']:.3f}" for ch in CHANNELS)
        + f" (Fz mean {100 * m['Fz']['mean_error_rel']:+.1f}%)"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument(
        "--scale",
        type=float,
        nargs="+",
        default=[0.0, 0.5, 1.0],
        help="multiples of the momentum-theory w, per insect",
    )
    parser.add_argument(
        "--only", choices=list(BUILD), default=None, help="give the downwash to this insect only"
    )
    args = parser.parse_args()
    names = [t.name for t in terms_for("fourier", tuple(LIBRARY_TERMS)) if t.name not in SKIP]
    for scale in args.scale:
        cases, label = {}, []
        for insect in BUILD:
            ref0 = BUILD[insect](args.refdata, cycle=FIT[insect], grid="start")
            w, e = glauert(ref0, FIT[insect])
            s = scale if args.only in (None, insect) else 0.0
            label.append(f"{insect} w = {s * w:.3f}")
            for cyc in (FIT[insect], OTHER[insect]):
                cases[(insect, cyc)] = build(insect, cyc, args.refdata, -s * w * e)[1]
        print(f"\n== downwash x{scale:g}: " + ", ".join(label))
        hf, bb = ("housefly", FIT["housefly"]), ("bumblebee", FIT["bumblebee"])
        hf0, bb1 = ("housefly", OTHER["housefly"]), ("bumblebee", OTHER["bumblebee"])
        for key, fitted, targets in (
            ("housefly", [hf], (hf, hf0, bb)),
            ("bumblebee", [bb], (bb, bb1, hf)),
            ("joint", [hf, bb], (hf, hf0, bb, bb1)),
        ):
            x = fit([cases[k] for k in fitted], names)
            print(
                f"  fit {key}: "
                + " | ".join(f"{k[0]} wb{k[1]} {score(cases[k], names, x)}" for k in targets)
            )


if __name__ == "__main__":
    main()
