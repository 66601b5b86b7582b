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


def _surrogate(args):
    # like calibrate: the command line reaches into surrogates lazily, the physics never does
    try:
        from surrogates.train import train_from_config
    except ImportError as err:  # pragma: no cover - depends on the install
        raise UBETError(f"the surrogate needs torch (pip install torch==2.13.0): {err}")
    sur, summary = train_from_config(args.config, args.out, overwrite=args.overwrite,
                                     progress=not args.no_progress)
    print(f"trained {sur.n_members} networks on {summary['samples']} samples of "
          f"{', '.join(summary['cases'])}; validation scatter "
          + ", ".join(f"{k} {v:.3g}" for k, v in summary["sigma_aleatoric"].items()))
    print(f"wrote {args.out} and {args.out}.json")


def _predict(args):
    from .io import check_writable, load_case, write_netcdf, write_summary_csv, \
        write_timeseries_csv
    from .simulate import simulate

    case = load_case(args.case)
    out = Path(args.out)
    files = [out / "timeseries.csv", out / "summary.csv", out / "result.nc"]
    if not args.no_figures:
        files += [out / "forces.png", out / "body.png"]
    if args.surrogate:
        files.append(out / "corrected.csv")
    check_writable(files, args.overwrite)
    ds = simulate(case, engine=args.engine)
    out.mkdir(parents=True, exist_ok=True)
    if args.surrogate:
        import numpy as np

        from surrogates.model import ResidualSurrogate
        from surrogates.train import corrected

        cor = corrected(case, ResidualSurrogate.load(args.surrogate))
        cols = {"t/T [-]": ds.t_over_T.values}
        for ch, (base, value, sd) in cor.items():
            name = ch.replace("_plus", "+")
            cols.update({f"{name} ubet (induced velocity off) [-]": base,
                         f"{name} corrected [-]": value, f"{name} corrected sd [-]": sd})
        np.savetxt(out / "corrected.csv", np.column_stack(list(cols.values())), delimiter=",",
                   header=",".join(cols), comments="", fmt="%.8g")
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


def _calibrate(args):
    # the command line is the one place where ubet reaches into calib (lazily, on demand):
    # the physics package itself never imports it
    try:
        from calib.config import load_config
        from calib.report import predict_case_file, run_calibration
    except ImportError as err:  # pragma: no cover - depends on the install
        raise UBETError(f"calibration needs the calib extra (pip install -e '.[calib]'): {err}")
    if args.predict:
        if not args.posterior:
            raise UBETError("--predict CASE.toml needs --posterior DIR/posterior.nc")
        predict_case_file(args.posterior, args.predict, args.out, overwrite=args.overwrite,
                          random_seed=args.seed)
        print(f"wrote {args.out}/prediction.csv and prediction.png")
        return
    if not args.config:
        raise UBETError("give a configuration file (or --predict CASE.toml --posterior FILE)")
    spec = load_config(args.config)
    idata, summary = run_calibration(spec, args.out, random_seed=args.seed,
                                     progressbar=not args.no_progress, overwrite=args.overwrite)
    d = summary["diagnostics"]
    print(f"R-hat max {d['rhat_max']:.3f}, ESS bulk min {d['ess_bulk_min']:.0f}, tail min "
          f"{d['ess_tail_min']:.0f}, divergences {d['divergences']}, BFMI "
          f"{', '.join(f'{b:.2f}' for b in d['bfmi'])}")
    for w in summary["warnings"]:
        print(f"warning: {w}")
    for row in summary["parameters"]:
        if "post_mean" in row:
            print(f"  {row['parameter']:20s} prior mean {row['prior_mean']:8.4f}   posterior "
                  f"{row['post_mean']:8.4f} +- {row['post_sd']:.4f}")
    for case, chans in summary["before_after"].items():
        for ch, ba in chans.items():
            cov = summary["coverage"][case][ch]["inside_94"]
            print(f"  {case}:{ch}  NRMSE {ba['before']['nrmse']:.3f} -> {ba['after']['nrmse']:.3f}"
                  f", mean error {ba['before']['mean_error']:+.4g} -> "
                  f"{ba['after']['mean_error']:+.4g}, {100 * cov:.0f}% inside the 94% band")
    print(f"wrote posterior.nc, summary.json and figures to {args.out}/")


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
    p.add_argument("--surrogate", metavar="FILE", help="also write corrected.csv: L+ and D+ "
                   "corrected by a trained residual surrogate, with its standard deviation")
    common(p)
    p.set_defaults(func=_predict)

    p = sub.add_parser("surrogate", help="train the neural residual surrogate",
                       description="Train the residual surrogate (torch MLP ensemble) on the "
                       "cases of CONFIG.toml (schema in surrogates/train.py).")
    p.add_argument("action", choices=["train"], help="what to do")
    p.add_argument("config", help="training configuration (TOML)")
    p.add_argument("--out", required=True, help="surrogate file to write (.pt)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_surrogate)

    p = sub.add_parser("calibrate", help="Bayesian calibration of the coefficients (PyMC NUTS)",
                       description="Calibrate UBET's coefficients against reference time "
                       "histories (CONFIG.toml, schema in calib/config.py), or with --predict "
                       "give posterior bands on new kinematics.")
    p.add_argument("config", nargs="?", help="calibration configuration (TOML)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.add_argument("--predict", metavar="CASE.toml", help="predict this case from --posterior")
    p.add_argument("--posterior", metavar="FILE", help="posterior.nc of an earlier calibration")
    p.set_defaults(func=_calibrate)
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
