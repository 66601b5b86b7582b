"""Compare the UVLM reference cases of this folder with ubet (see README.md here).

Runs in the project's own environment (needs ubet, not pterasoftware). For every ``NAME.toml``
with a ``NAME.csv`` beside it: checks that ubet's psi(t) and tip theta_r(t) reproduce the angles
the solver used (columns ``psi [deg]``, ``theta_r [deg]``), and prints the cycle means of L, D and
M_f of the UVLM beside ``ubet.simulate`` with default coefficients (induced velocity as the
case file says, i.e. on, and switched off), the sign agreement away from the reversals and the
correlation of the time histories.

    python data/reference_uvlm/compare_ubet.py [--plot DIR]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from ubet import simulate
from ubet.io import load_case
from ubet.io.reference import read_csv

HERE = Path(__file__).resolve().parent
CHANNELS = ("L", "D", "M_f")


def compare(toml: Path) -> dict:
    case = load_case(toml)
    ref = read_csv(toml.with_suffix(".csv"))
    f = case.conditions.frequency
    t = ref.time
    state = case.kinematics.evaluate(t, f, np.array([1.0]))
    angle_err = max(
        np.max(np.abs(np.degrees(state.psi) - ref["psi"])),
        np.max(np.abs(np.degrees(state.theta_r[0]) - ref["theta_r"])),
    )
    on = simulate(case, engine="numpy")
    off = simulate(dataclasses.replace(case, induced_velocity=False), engine="numpy")
    tt = on.time.values
    away = np.abs(np.sin(2 * np.pi * f * t)) > 0.5  # |t/T - reversal| > T/12
    row = {"name": case.name, "angle_err_deg": float(angle_err), "t": t, "t_over_T": t * f}
    for ch in CHANNELS:
        u_on = on[ch].sel(component="total").values
        u_off = off[ch].sel(component="total").values
        on_t = np.interp(t, tt, u_on, period=1 / f)
        row[ch] = (float(np.mean(ref[ch])), float(np.mean(u_on)), float(np.mean(u_off)))
        row[ch + "_sign"] = float(np.mean(np.sign(ref[ch][away]) == np.sign(on_t[away])))
        row[ch + "_corr"] = float(np.corrcoef(ref[ch], on_t)[0, 1])
        row[ch + "_series"] = (ref[ch], on_t, np.interp(t, tt, u_off, period=1 / f))
    return row


def plot(rows, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    for r in rows:
        fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        for ax, ch, unit in zip(axes, CHANNELS, ("N", "N", "N m")):
            uvlm, on, off = r[ch + "_series"]
            ax.plot(r["t_over_T"], uvlm, "k", label="UVLM (pterasoftware)")
            ax.plot(r["t_over_T"], on, "C0", label="ubet")
            ax.plot(r["t_over_T"], off, "C1--", label="ubet, no induced velocity")
            ax.set_ylabel(f"{ch} [{unit}]")
            ax.axvline(0.5, color="0.7", lw=0.8)
        axes[0].legend(fontsize=8)
        axes[0].set_title(r["name"])
        axes[-1].set_xlabel("t/T [-]")
        fig.tight_layout()
        fig.savefig(out / f"{r['name']}.png", dpi=110)
        plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="Compare the UVLM reference cases with ubet.")
    p.add_argument("--folder", type=Path, default=HERE, help="folder with NAME.toml + NAME.csv")
    p.add_argument("--plot", type=Path, metavar="DIR", help="also write NAME.png per case to DIR")
    args = p.parse_args(argv)
    tomls = sorted(q for q in args.folder.glob("*.toml") if q.with_suffix(".csv").is_file())
    if not tomls:
        print(f"error: no NAME.toml with NAME.csv in {args.folder}", file=sys.stderr)
        return 2
    rows = [compare(q) for q in tomls]
    print(
        "cycle means, one wing: UVLM | ubet (default, induced velocity on) | ubet (induced "
        "velocity off); sign agreement and correlation are UVLM vs ubet (on)"
    )
    print(
        f"{'case':20s} {'L [mN]':>22s} {'D [mN]':>22s} {'M_f [uN m]':>22s} "
        f"{'sign L/D/Mf':>14s} {'corr L/D/Mf':>16s} {'angle err':>9s}"
    )
    for r in rows:
        cells = []
        for ch, s in zip(CHANNELS, (1e3, 1e3, 1e6)):
            cells.append(" / ".join(f"{v * s:6.2f}" for v in r[ch]))
        sign = "/".join(f"{r[ch + '_sign']:.2f}" for ch in CHANNELS)
        corr = "/".join(f"{r[ch + '_corr']:.2f}" for ch in CHANNELS)
        print(
            f"{r['name']:20s} {cells[0]:>22s} {cells[1]:>22s} {cells[2]:>22s} {sign:>14s} "
            f"{corr:>16s} {r['angle_err_deg']:9.1e}"
        )
    if args.plot:
        plot(rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
