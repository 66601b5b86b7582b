"""Baseline: UBET with literature coefficients against the four public reference cases.

    python validation/reference_baseline.py [--refdata ../shared/refdata] [--out validation/out]

Writes one figure per case (reference and model time histories per channel) and the Markdown
table of VALIDATION.md section 3 (``reference_baseline.md`` in --out, also printed): normalised
RMS error RMS(model - ref) / RMS(ref), the cycle means and their difference, and the
correlation, per channel. ``python validation/doctables.py --check reference_baseline``
compares the table with the document (tests/test_documents.py does too).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ubet import Coefficients  # noqa: E402
from ubet.io.refcases import ALL, DEFAULT_REFDATA  # noqa: E402
from ubet.io.scores import metrics  # noqa: E402


def figure(case, model):
    chans = list(case.reference)
    fig, axes = plt.subplots(
        len(chans),
        1,
        figsize=(6.5, 1.9 * len(chans) + 0.6),
        sharex=True,
        squeeze=False,
        constrained_layout=True,
    )
    for ax, ch in zip(axes[:, 0], chans):
        ax.plot(case.t_over_T, case.reference[ch], color="C1", lw=1.5, label="reference")
        ax.plot(case.t_over_T, model[ch], color="k", lw=1.2, label="UBET, literature coeffs")
        ax.axhline(0, color="0.7", lw=0.5)
        ax.set_ylabel(f"{ch} [{case.units[ch]}]", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel("t/T (within the wingbeat)")
    fig.suptitle(f"{case.name}: UBET baseline vs reference", fontsize=10)
    return fig


HEADER = (
    "| case | channel | NRMSE | mean ref | mean UBET | mean error | corr |\n"
    "|---|---|---|---|---|---|---|"
)


def rows(name, case, model):
    """The table's rows of one case."""
    return [
        f"| {name} | {ch} | {m['nrmse']:.2f} | {m['mean_ref']:.3f} | "
        f"{m['mean_model']:.3f} | {m['mean_error']:+.3f} | {m['corr']:.2f} |"
        for ch, m in metrics(model, case.reference).items()
    ]


def table(refdata=DEFAULT_REFDATA):
    """The Markdown table of VALIDATION.md section 3, without figures."""
    lines = [HEADER]
    for name, build in ALL.items():
        case = build(refdata)
        lines += rows(name, case, case.model(Coefficients()))
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    parser.add_argument("--out", default="validation/out")
    parser.add_argument("--overwrite", action="store_true")
    args = parser.parse_args()
    out = Path(args.out)
    paths = [out / f"baseline_{name}.png" for name in ALL] + [out / "reference_baseline.md"]
    for path in paths:
        if path.exists() and not args.overwrite:
            raise SystemExit(f"{path} exists; pass --overwrite")
    out.mkdir(parents=True, exist_ok=True)
    lines, notes = [HEADER], []
    for name, build in ALL.items():
        case = build(args.refdata)
        model = case.model(Coefficients())
        fig = figure(case, model)
        fig.savefig(out / f"baseline_{name}.png", dpi=110)
        plt.close(fig)
        lines += rows(name, case, model)
        notes.append(f"- {name}: " + "; ".join(case.notes))
    (out / "reference_baseline.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines) + "\n\n" + "\n".join(notes))


if __name__ == "__main__":
    main()
