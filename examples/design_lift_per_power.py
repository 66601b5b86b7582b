"""Kinematics design by gradients: maximise the mean lift of the paper's KUBeetle hover case
over stroke and rotation amplitude while spending no more aerodynamic power than the base
case, with torch autograd through UBET (ubet.design).

    .venv/bin/python examples/design_lift_per_power.py [--out design.png]
        [--case ubet/data/paper_kubeetle/chi_0.toml] [--posterior DIR/posterior.nc]

SciPy's SLSQP with the autograd gradients of L and P, the constraint P <= P_budget (the
base case's mean power) and bounds on the amplitudes. The figure shows the mean lift and
lift per power over the design plane (the same function, evaluated on a grid), the power
budget's contour and the optimiser's path. With --posterior the coefficients are the
posterior mean of a calibration (the calibrated model has the induced velocity off).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from ubet.design import HoverDesign
from ubet.io import load_case

ROOT = Path(__file__).resolve().parents[1]
BOUNDS = {"stroke_amplitude_deg": (60.0, 160.0), "rotation_amplitude_deg": (40.0, 140.0)}


def optimise(design, budget, lift_scale):
    """SLSQP on the amplitudes with autograd gradients: maximise L subject to P <= budget."""
    from scipy.optimize import minimize

    names = list(BOUNDS)
    cache = {}

    def evaluate(x):
        key = tuple(np.round(x, 12))
        if key not in cache:
            v = [torch.tensor(xi, dtype=torch.float64, requires_grad=True) for xi in x]
            out = design.cycle_means(**dict(zip(names, v)))
            gL = torch.autograd.grad(out["L"], v, retain_graph=True)
            gP = torch.autograd.grad(out["P"], v)
            cache[key] = (
                out["L"].item(),
                np.array([g.item() for g in gL]),
                out["P"].item(),
                np.array([g.item() for g in gP]),
            )
        return cache[key]

    def objective(x):
        L, gL, _, _ = evaluate(x)
        return -L / lift_scale, -gL / lift_scale

    def power_margin(x):
        return 1.0 - evaluate(x)[2] / budget

    def power_margin_grad(x):
        return -evaluate(x)[3] / budget

    x0 = np.array([design.base[k] for k in names])
    path = [x0]
    res = minimize(
        objective,
        x0,
        jac=True,
        method="SLSQP",
        bounds=list(BOUNDS.values()),
        constraints=[{"type": "ineq", "fun": power_margin, "jac": power_margin_grad}],
        callback=lambda x: path.append(np.array(x)),
        options={"ftol": 1e-10},
    )
    rows = [list(x) + [evaluate(x)[0], evaluate(x)[2]] for x in path]
    return np.array(rows), res, len(cache)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "ubet" / "data" / "paper_kubeetle" / "chi_0.toml"))
    ap.add_argument("--posterior", help="posterior.nc: use its posterior-mean coefficients")
    ap.add_argument("--out", default="design_lift_per_power.png")
    ap.add_argument("--grid", type=int, default=15, help="grid points per axis of the figure")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)

    case = load_case(args.case)
    label = "UBET, paper coefficients"
    if args.posterior:
        import dataclasses

        from calib.compat import load
        from calib.model import posterior_mean_coefficients

        case = dataclasses.replace(
            case,
            coefficients=posterior_mean_coefficients(load(args.posterior)),
            induced_velocity=False,
        )
        label = f"UBET, posterior-mean coefficients of {Path(args.posterior).name}"
    design = HoverDesign(case, n_time=200, n_span=20)
    base = design.cycle_means()
    budget = float(base["P"])
    design_L0 = float(base["L"])
    t0 = time.perf_counter()
    path, res, n_eval = optimise(design, budget, design_L0)
    t_opt = time.perf_counter() - t0
    best = path[-1]
    print(
        f"base: stroke {design.base['stroke_amplitude_deg']:.1f} deg, rotation "
        f"{design.base['rotation_amplitude_deg']:.1f} deg: L = {design_L0 * 1e3:.3f} mN, "
        f"P = {budget * 1e3:.2f} mW, L/P = {design_L0 / budget:.4f} N/W"
    )
    print(
        f"optimum at P <= P_base: stroke {best[0]:.1f} deg, rotation {best[1]:.1f} deg: "
        f"L = {best[2] * 1e3:.3f} mN ({100 * (best[2] / design_L0 - 1):+.1f}%), "
        f"P = {best[3] * 1e3:.2f} mW, L/P = {best[2] / best[3]:.4f} N/W "
        f"(SLSQP: {res.nit} iterations, {n_eval} evaluations with gradients, {t_opt:.1f} s; "
        f"{res.message})"
    )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (s_lo, s_hi), (r_lo, r_hi) = BOUNDS.values()
    S, R = np.meshgrid(np.linspace(s_lo, s_hi, args.grid), np.linspace(r_lo, r_hi, args.grid))
    L, P = np.empty_like(S), np.empty_like(S)
    with torch.no_grad():
        for idx in np.ndindex(S.shape):
            out = design.cycle_means(stroke_amplitude_deg=S[idx], rotation_amplitude_deg=R[idx])
            L[idx], P[idx] = float(out["L"]), float(out["P"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    for ax, Z, title in (
        (axes[0], L * 1e3, "mean lift L [mN]"),
        (axes[1], L / P, "lift per power L/P [N/W]"),
    ):
        cs = ax.contourf(S, R, Z, levels=20, cmap="viridis")
        fig.colorbar(cs, ax=ax, label=title)
        ax.contour(S, R, P, levels=[budget], colors="w", linestyles="--")
        ax.plot(path[:, 0], path[:, 1], "r.-", ms=3, lw=1, label="SLSQP path")
        ax.plot(*path[0, :2], "wo", label="base case")
        ax.plot(*path[-1, :2], "r*", ms=12, label="optimum, P <= P_base")
        ax.set_xlabel("stroke amplitude Psi_F (peak to peak) [deg]")
        ax.set_ylabel("rotation amplitude at r/R = 0.75 (peak to peak) [deg]")
        ax.set_title(title)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        f"{case.name}: maximise mean lift at the base power (white dashed: "
        f"P = {budget * 1e3:.1f} mW); {label}",
        fontsize=9,
    )
    fig.savefig(args.out, dpi=110)
    plt.close(fig)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
