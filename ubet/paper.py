"""The paper reproduction: the three KUBeetle cases against the paper's Tables 2 and 3."""

from __future__ import annotations

import csv
from importlib.resources import files
from pathlib import Path

from .errors import UBETError
from .io import check_writable, load_case, write_netcdf
from .simulate import simulate

__all__ = [
    "DEFAULT_DATA",
    "CASES",
    "read_tables",
    "run_paper",
    "format_comparison",
    "comparison_markdown",
]

# The package data (ubet/data/paper_kubeetle, in the wheel too). ``files`` of a regular package
# installed as files (pip always unpacks wheels) is a file-system path.
DEFAULT_DATA = Path(str(files("ubet") / "data" / "paper_kubeetle"))
CASES = {
    "chi_m10": "chi = -10 deg (nose-up)",
    "chi_0": "chi = 0 deg (normal)",
    "chi_p20": "chi = 20 deg (nose-down)",
}
_VARIABLE = {
    "L+": "L_plus",
    "D+": "D_plus",
    "M_f+": "M_f_plus",
    "Z+": "Z_plus",
    "Y+": "Y_plus",
    "M+": "M_plus",
}


def read_tables(data_dir=DEFAULT_DATA):
    """Rows of ``paper_tables.csv``: case, chi_deg, table, quantity, ubet, cfd."""
    path = Path(data_dir) / "paper_tables.csv"
    if not path.is_file():
        raise UBETError(
            f"paper tables not found at {path}; pass the folder of the bundled paper "
            f"data ({DEFAULT_DATA}) with --data"
        )
    with path.open() as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    for row in rows:
        row["ubet"], row["cfd"] = float(row["ubet"]), float(row["cfd"])
    return rows


def run_paper(out_dir, data_dir=DEFAULT_DATA, overwrite=False, engine="auto", figures=True):
    """Simulate the three cases, compare with the paper, write CSV, netCDF and PNG figures.

    Writes ``paper_comparison.csv`` and the same comparison as the Markdown table of
    VALIDATION.md section 1 (``paper_comparison.md``; checked against the document by
    tests/test_documents.py). Returns the comparison rows (the paper's rows plus ``ours`` and
    ``diff_percent`` against the paper's UBET column).
    """
    data_dir, out_dir = Path(data_dir), Path(out_dir)
    rows = read_tables(data_dir)
    outputs = [out_dir / "paper_comparison.csv", out_dir / "paper_comparison.md"]
    outputs += [out_dir / f"{c}.nc" for c in CASES]
    if figures:
        outputs += [out_dir / f"fig13_{c}.png" for c in CASES] + [out_dir / "fig14_body.png"]
    check_writable(outputs, overwrite)
    out_dir.mkdir(parents=True, exist_ok=True)
    results = {}
    for key in CASES:
        results[key] = simulate(load_case(data_dir / f"{key}.toml"), engine=engine)
        write_netcdf(results[key], out_dir / f"{key}.nc", overwrite=overwrite)
    for row in rows:
        ds = results[row["case"]]
        row["ours"] = float(ds[_VARIABLE[row["quantity"]]].sel(component="total").mean())
        row["diff_percent"] = 100.0 * (row["ours"] - row["ubet"]) / abs(row["ubet"])
    with (out_dir / "paper_comparison.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(
            fh,
            fieldnames=[
                "case",
                "chi_deg",
                "table",
                "quantity",
                "ours",
                "ubet",
                "diff_percent",
                "cfd",
            ],
        )
        writer.writeheader()
        for row in rows:
            writer.writerow(
                {k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in row.items()}
            )
    (out_dir / "paper_comparison.md").write_text(comparison_markdown(rows) + "\n")
    if figures:
        import matplotlib.pyplot as plt

        from .plots import figure_body, figure_forces

        for key, ds in results.items():
            fig = figure_forces(ds, title=f"UBET, {CASES[key]} (cf. the paper's Fig. 13)")
            fig.savefig(out_dir / f"fig13_{key}.png", dpi=110)
            plt.close(fig)
        fig = figure_body({CASES[k]: ds for k, ds in results.items()})
        fig.savefig(out_dir / "fig14_body.png", dpi=110)
        plt.close(fig)
    return rows


def _shown(rows):
    """The rows shown in the comparison tables, case by case in the order of ``CASES``: all
    but Table 3's Z+ (identical to L+)."""
    shown = [r for r in rows if not (r["table"] == "3" and r["quantity"] == "Z+")]
    return sorted(shown, key=lambda r: list(CASES).index(r["case"]))  # stable: table order kept


def _diff(row) -> str:
    """Ours against the paper's UBET: relative where the paper's value is at least 0.5 in
    magnitude, absolute below (Y+ and a near-zero M+, where a relative error says little)."""
    if abs(row["ubet"]) >= 0.5:
        return f"{row['diff_percent']:+.1f}%"
    return f"{row['ours'] - row['ubet']:+.2f}"


def format_comparison(rows) -> str:
    """A plain-text table of the comparison for the terminal."""
    lines = [
        f"{'case':8s} {'mean':5s} {'ours':>8s} {'paper UBET':>11s} {'diff':>8s} {'paper CFD':>10s}"
    ]
    for row in _shown(rows):
        lines.append(
            f"{row['case']:8s} {row['quantity']:5s} {row['ours']:8.3f} "
            f"{row['ubet']:11.2f} {_diff(row):>8s} {row['cfd']:10.2f}"
        )
    return "\n".join(lines)


def comparison_markdown(rows) -> str:
    """The comparison as the Markdown table of VALIDATION.md section 1 (case named on its
    first row)."""
    lines = ["| case | mean | ours | paper UBET | diff | paper CFD |", "|---|---|---|---|---|---|"]
    previous = None
    for row in _shown(rows):
        label = CASES[row["case"]] if row["case"] != previous else ""
        previous = row["case"]
        lines.append(
            f"| {label} | {row['quantity']} | {row['ours']:.3f} | {row['ubet']:.2f} | "
            f"{_diff(row)} | {row['cfd']:.2f} |"
        )
    return "\n".join(lines)
