"""Command line: ``ubet paper``, ``ubet predict``. Exits non-zero with a one-line message on
bad input."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import UBETError

__all__ = ["main"]


def _paper(args):
    from .paper import format_comparison, run_paper

    rows = run_paper(args.out, data_dir=args.data, overwrite=args.overwrite,
                     engine=args.engine, figures=not args.no_figures)
    print(format_comparison(rows))
    print(f"\nwrote comparison, netCDF and figures to {args.out}/")


def _predict(args):
    from .io import check_writable, load_case, write_netcdf, write_summary_csv, \
        write_timeseries_csv
    from .simulate import simulate

    case = load_case(args.case)
    out = Path(args.out)
    files = [out / "timeseries.csv", out / "summary.csv", out / "result.nc"]
    if not args.no_figures:
        files += [out / "forces.png", out / "body.png"]
    check_writable(files, args.overwrite)
    ds = simulate(case, engine=args.engine)
    out.mkdir(parents=True, exist_ok=True)
    write_timeseries_csv(ds, out / "timeseries.csv", overwrite=args.overwrite)
    write_summary_csv(ds, out / "summary.csv", overwrite=args.overwrite)
    write_netcdf(ds, out / "result.nc", overwrite=args.overwrite)
    if not args.no_figures:
        import matplotlib.pyplot as plt

        from .plots import figure_body, figure_forces

        for name, fig in (("forces.png", figure_forces(ds)),
                          ("body.png", figure_body({case.name: ds}))):
            fig.savefig(out / name, dpi=110)
            plt.close(fig)
    m = ds.mean("time").sel(component="total")
    print(f"{case.name}: mean L+ {float(m.L_plus):.3f}, D+ {float(m.D_plus):.3f}, "
          f"M_f+ {float(m.M_f_plus):.3f}, Y+ {float(m.Y_plus):.3f}, M+ {float(m.M_plus):.3f}")
    print(f"wrote {', '.join(str(f) for f in files)}")


def build_parser():
    from .paper import DEFAULT_DATA

    parser = argparse.ArgumentParser(
        prog="ubet", description="Unsteady Blade Element Theory for flapping wings.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(p):
        p.add_argument("--overwrite", action="store_true",
                       help="replace existing output files (default: refuse)")
        p.add_argument("--engine", choices=("auto", "numpy", "torch"), default="auto",
                       help="array engine for the forward model (auto: torch if installed)")
        p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")

    p = sub.add_parser("paper", help="reproduce the paper's three KUBeetle cases",
                       description="Run the three reconstructed KUBeetle cases, print our cycle "
                       "means beside the paper's Tables 2 and 3, write figures like Fig. 13/14.")
    p.add_argument("--out", default="paper_out", help="output folder (default: paper_out)")
    p.add_argument("--data", default=str(DEFAULT_DATA),
                   help="folder with the paper's case files and tables")
    common(p)
    p.set_defaults(func=_paper)

    p = sub.add_parser("predict", help="forces and moments of one case file",
                       description="Simulate one wingbeat of CASE.toml and write "
                       "timeseries.csv, summary.csv, result.nc and figures to --out.")
    p.add_argument("case", help="case file (TOML; schema in the README)")
    p.add_argument("--out", required=True, help="output folder")
    common(p)
    p.set_defaults(func=_predict)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except UBETError as err:
        print(f"ubet {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
