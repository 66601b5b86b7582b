"""The ``ubet`` command line: ``paper``, ``predict``, ``surrogate``, ``calibrate``, ``validate``,
``sweep``. Exits non-zero with a one-line message on bad input. The top layer: it reaches into
calib and surrogates lazily (each only for the commands that need it), and what needs both is in
:mod:`ubetcli.compose`."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from ubet.errors import UBETError

__all__ = ["main"]


def _paper(args):
    from ubet.paper import format_comparison, run_paper

    rows = run_paper(
        args.out,
        data_dir=args.data,
        overwrite=args.overwrite,
        engine=args.engine,
        figures=not args.no_figures,
    )
    print(format_comparison(rows))
    print(f"\nwrote comparison, netCDF and figures to {args.out}/")


def _surrogate(args):
    try:
        from surrogates.train import train_from_config
    except ImportError as err:  # pragma: no cover - depends on the install
        raise UBETError(f"the surrogate needs torch (pip install torch==2.13.0): {err}") from None
    from .compose import posterior_reader

    sur, summary = train_from_config(
        args.config,
        args.out,
        overwrite=args.overwrite,
        progress=not args.no_progress,
        read_posterior=posterior_reader,
    )
    print(
        f"trained {sur.n_members} networks on {summary['samples']} samples of "
        f"{', '.join(summary['cases'])}; validation scatter "
        + ", ".join(f"{k} {v:.3g}" for k, v in summary["sigma_aleatoric"].items())
    )
    print(f"wrote {args.out} and {args.out}.json")


def _flag(key):
    """The command-line flag of an option key: ``wing_file`` -> ``--wing-file``."""
    return "--" + key.replace("_", "-")


def _run_options(args, keys=("wing_file", "kinematics_file", "side")):
    """The run-folder options given on the command line (keywords of ubet.io.runs.run_case)."""
    return {k: getattr(args, k) for k in keys if getattr(args, k, None) is not None}


def _run_as_case(folder, cycle, options):
    """A solver's run folder as a rigid-wing case of its logged wingbeat (non-dimensional)."""
    from ubet.errors import CFDDataError
    from ubet.io.runs import run_case
    from ubet.rigid import RigidCase

    try:
        ref = run_case(folder, cycle=cycle, grid="start", **options)
    except CFDDataError as err:
        raise UBETError(str(err)) from None
    for note in ref.notes:
        print(f"  note: {note}")
    s = ref.setup
    return RigidCase(
        s["motion"],
        s["wing"],
        s["frequency"],
        s["density"],
        n_time=ref.t.size,
        n_span=s["n_span"],
        cycle=ref.provenance["cycle"],
        name=ref.name,
        source=str(folder),
        provenance={"run": str(folder)},
    )


def _predict(args):
    from ubet.errors import NonFiniteError
    from ubet.io import (
        atomic_path,
        check_finite,
        check_writable,
        load_case,
        write_netcdf,
        write_summary_csv,
        write_timeseries_csv,
    )
    from ubet.rigid import RigidCase, simulate_case
    from ubet.simulate import simulate

    if bool(args.case) == bool(args.run):
        raise UBETError("give a case file or --run RUN_FOLDER (one of them)")
    if args.case and Path(args.case).is_dir():
        raise UBETError(
            f"{args.case} is a folder; give a case file (TOML), or --run "
            f"{args.case} if it is a WABBIT/FLUSI run folder"
        )
    given = _run_options(args)
    if given and not args.run:
        raise UBETError(
            f"{_flag(next(iter(given)))} applies to a --run folder; a case file "
            "has its own wing and kinematics"
        )
    case = _run_as_case(args.run, args.cycle, given) if args.run else load_case(args.case)
    rigid = isinstance(case, RigidCase)
    if rigid and args.surrogate and not args.run:
        raise UBETError(
            f"{args.case}: --surrogate corrects hover case files ([kinematics]) "
            "and run folders (--run); this is a rigid-wing case file ([motion])"
        )
    out = Path(args.out)
    files = [out / "timeseries.csv", out / "summary.csv", out / "result.nc"]
    if not args.no_figures:
        files += [out / "forces.png"] if rigid else [out / "forces.png", out / "body.png"]
    if args.surrogate:
        files += [out / "corrected.csv", out / "corrected.json"]
    check_writable(files, args.overwrite)
    if args.surrogate:  # open it before any simulation: a bad file fails in a second
        try:
            from surrogates.features import channel_label
            from surrogates.model import ResidualSurrogate
            from surrogates.train import corrected_hover, corrected_run, hover_sources
        except ImportError as err:  # pragma: no cover - depends on the install
            raise UBETError(f"--surrogate needs torch (pip install torch==2.13.0): {err}") from None
        surrogate = ResidualSurrogate.load(args.surrogate)
        if not rigid:
            hover_sources(surrogate)  # one of its channels applies to a hover case
    ds = simulate_case(case) if rigid else simulate(case, engine=args.engine)
    check_finite(ds)
    if args.surrogate:
        import json

        import numpy as np

        if rigid:  # a run folder: every channel the surrogate corrects, calibrated UBET
            from ubet.io.runs import run_case

            ref = run_case(args.run, cycle=case.cycle, grid="start", **given)
            fixed, info = corrected_run(ref, surrogate)
            base_label = "ubet calibrated (induced velocity off)"
        else:  # every channel of the hover result, corrected where the surrogate can
            fixed, info = corrected_hover(case, surrogate)
            base_label = "ubet (induced velocity off)"
        cols = {"t/T [-]": ds.t_over_T.values}
        for ch, v in fixed.items():
            name = channel_label(ch)
            if "corrected" not in v:  # no surrogate channel is this quantity
                cols[f"{name} {base_label} not corrected [-]"] = v["ubet"]
                continue
            cols.update(
                {
                    f"{name} {base_label} [-]": v["ubet"],
                    f"{name} corrected [-]": v["corrected"],
                    f"{name} corrected sd [-]": v["sd"],
                    f"{name} corrected q0.03 [-]": v["lo"],
                    f"{name} corrected q0.97 [-]": v["hi"],
                }
            )
        cols["surrogate weight [-]"] = info["weight"]  # 0: fallback to calibrated UBET
        cols["surrogate distance [-]"] = info["distance"]
        for note in info["notes"]:
            print(f"  surrogate: {note}")
        bad = [k for k, v in cols.items() if not np.all(np.isfinite(v))]
        if bad:
            raise NonFiniteError(
                f"the surrogate-corrected {bad[0]} is not finite; nothing was written"
            )
        sidecar = {
            "surrogate": str(Path(args.surrogate).resolve()),
            "status": {channel_label(ch): s for ch, s in info["status"].items()},
            "not_applied": {channel_label(c): w for c, w in info.get("unused", {}).items()},
            "conformal": bool(info["conformal"]),
            "fallback_share": info["fallback_share"],
            "notes": info["notes"],
        }
    out.mkdir(parents=True, exist_ok=True)
    if args.surrogate:
        with atomic_path(out / "corrected.csv") as tmp:
            np.savetxt(
                tmp,
                np.column_stack(list(cols.values())),
                delimiter=",",
                header=",".join(cols),
                comments="",
                fmt="%.8g",
            )
        with atomic_path(out / "corrected.json") as tmp:
            tmp.write_text(json.dumps(sidecar, indent=2, allow_nan=False))
    write_timeseries_csv(ds, out / "timeseries.csv", overwrite=args.overwrite)
    write_summary_csv(ds, out / "summary.csv", overwrite=args.overwrite)
    write_netcdf(ds, out / "result.nc", overwrite=args.overwrite)
    if not args.no_figures:
        import matplotlib.pyplot as plt

        from ubet.plots import figure_body, figure_forces, figure_rigid

        figures = (
            {"forces.png": figure_rigid(ds)}
            if rigid
            else {"forces.png": figure_forces(ds), "body.png": figure_body({case.name: ds})}
        )
        for name, fig in figures.items():
            with atomic_path(out / name) as tmp:
                fig.savefig(tmp, dpi=110, format="png")
            plt.close(fig)
    m = ds.mean("time").sel(component="total")
    if rigid:
        F, M = (", ".join(f"{float(v):.4g}" for v in m[n].values) for n in ("F_global", "M_global"))
        print(
            f"{case.name}: mean F_global ({F}) N, M_global about the pivot ({M}) N m, "
            f"P_aero {float(m.P_aero):.4g} W"
        )
    else:
        print(
            f"{case.name}: mean L+ {float(m.L_plus):.3f}, D+ {float(m.D_plus):.3f}, "
            f"M_f+ {float(m.M_f_plus):.3f}, Y+ {float(m.Y_plus):.3f}, M+ {float(m.M_plus):.3f}"
        )
    print(f"wrote {', '.join(str(f) for f in files)}")


def _calib_modules():
    # calib on demand: `ubet paper`, `predict` and `sweep` without a posterior run without it
    try:
        from calib import config, predict, report
    except ImportError as err:  # pragma: no cover - depends on the install
        raise UBETError(
            f"calibration needs the calib extra (pip install -e '.[calib]'): {err}"
        ) from None
    return config, predict, report


def _predict_posterior(posterior, target_path, out, args):
    """Bands of a saved posterior on a case file or run folder -> the prediction folder."""
    _, predict, _ = _calib_modules()
    from ubet.io import check_writable

    p = Path(posterior)
    check_writable(
        [Path(out) / n for n in ("prediction.csv", "prediction.json", "prediction.png")],
        args.overwrite,
    )
    given = _run_options(args)
    if given and not Path(target_path).is_dir():
        raise UBETError(
            f"{_flag(next(iter(given)))} applies to a run folder; {target_path} is not one"
        )
    idata = predict.load_posterior(p)  # cheap: before reading or simulating the target
    surrogate = None
    if getattr(args, "surrogate", None):
        try:
            from surrogates.model import ResidualSurrogate
        except ImportError as err:  # pragma: no cover - depends on the install
            raise UBETError(f"--surrogate needs torch (pip install torch==2.13.0): {err}") from None
        surrogate = ResidualSurrogate.load(args.surrogate)
    target = predict.load_target(target_path, channels=args.channels, cycle=args.cycle, **given)
    print(
        f"predicting {target.name} ({', '.join(target.channels)}) from {posterior} ...", flush=True
    )
    pred = predict.predict_target(idata, target, random_seed=args.seed)
    if surrogate is not None:
        from .compose import surrogate_bands

        pred["surrogate"] = surrogate_bands(target, pred["mean"], surrogate, pred["notes"])
    predict.write_prediction(pred, target, out, p, overwrite=args.overwrite)
    for note in pred["notes"]:
        print(f"  note: {note}")
    for ch, cm in pred["cycle_means"].items():
        band = cm.get("predictive", cm["coefficient"])
        kind = "predictive" if "predictive" in cm else "coefficient"
        print(
            f"  {ch}: cycle mean {cm['mean']:.4g} (94% {kind} "
            f"{band[0]:.4g} .. {band[-1]:.4g}) [{target.units[ch]}]"
        )
    return pred, target


def _calibrate(args):
    from ubet.io import check_output_dir

    check_output_dir(args.out)  # before the configuration's cases are read
    config, _, report = _calib_modules()
    if args.predict:
        if not args.posterior:
            raise UBETError("--predict CASE_OR_RUN needs --posterior DIR/posterior.nc")
        _predict_posterior(args.posterior, args.predict, args.out, args)
        print(f"wrote prediction.csv, prediction.json and prediction.png to {args.out}/")
        return
    if bool(args.config) == bool(args.run):
        raise UBETError(
            "give a configuration file or --run RUN_FOLDER (one of them), or "
            "--predict CASE_OR_RUN --posterior FILE"
        )
    given = _run_options(args)
    if given and args.config:
        k = next(iter(given))
        raise UBETError(
            f"{_flag(k)} applies to --run folders; in a configuration give "
            f"{k} = ... in the run's [[case]]"
        )
    if args.sampler is not None:  # a bad name or a missing library fails before any case
        from calib.compat import require_sampler

        require_sampler(args.sampler)
    say = None if args.no_progress else (lambda text: print(f"{text} ...", flush=True))
    if say:
        say("reading the cases and building their unit responses")
    if args.run:
        spec = config.spec_for_run(args.run, channels=args.channels, cycle=args.cycle, **given)
    else:
        spec = config.load_config(args.config)
    if args.sampler is not None:
        spec = dataclasses.replace(spec, sampler=args.sampler)
    for case in spec.cases:
        for note in case.provenance.get("notes", []):
            print(f"  {case.name}: {note}")
    idata, summary = report.run_calibration(
        spec,
        args.out,
        random_seed=args.seed,
        progressbar=not args.no_progress,
        overwrite=args.overwrite,
        say=say,
    )
    d = summary["diagnostics"]

    def num(v, fmt):  # null (R-hat of one chain) prints as n/a
        return "n/a" if v is None else format(v, fmt)

    print(
        f"R-hat max {num(d['rhat_max'], '.3f')}, ESS bulk min {num(d['ess_bulk_min'], '.0f')}"
        f", tail min {num(d['ess_tail_min'], '.0f')}, divergences {d['divergences']}, BFMI "
        f"{', '.join(num(b, '.2f') for b in d['bfmi'])}, max tree depth "
        f"{d.get('treedepth_max')} ({100 * d.get('treedepth_saturated', 0.0):.0f}% of draws "
        "at the limit)"
    )
    for w in summary["warnings"]:
        print(f"warning: {w}")
    free = [r["parameter"] for r in summary["parameters"] if "post_mean" in r]
    blind = [n for n in free if n not in summary["identified_by_channels"]]
    if blind:
        print(f"note: the channels cannot inform {', '.join(blind)}: they keep their priors")
    for row in summary["parameters"]:
        if "post_mean" in row:
            print(
                f"  {row['parameter']:20s} prior mean {num(row['prior_mean'], '8.4f')}   "
                f"posterior {num(row['post_mean'], '8.4f')} +- {num(row['post_sd'], '.4f')}"
            )
    for case, chans in summary["before_after"].items():
        for ch, ba in chans.items():
            cov = summary["coverage"][case][ch]["inside_94"]
            print(
                f"  {case}:{ch}  NRMSE {num(ba['before']['nrmse'], '.3f')} -> "
                f"{num(ba['after']['nrmse'], '.3f')}, mean error "
                f"{num(ba['before']['mean_error'], '+.4g')} -> "
                f"{num(ba['after']['mean_error'], '+.4g')}, "
                f"{num(None if cov is None else 100 * cov, '.0f')}% inside the 94% band"
            )
    print(f"wrote posterior.nc, summary.json and figures to {args.out}/")


def _validate(args):
    from ubet.io import check_output_dir
    from ubet.io.validate import read_prediction, reference_at, score_prediction, write_scores

    source = Path(args.prediction)
    out = check_output_dir(args.out)
    if source.is_file():  # a posterior: predict the reference's kinematics first
        if not Path(args.against).is_dir():
            raise UBETError(
                "validating a posterior needs --against RUN_FOLDER (its kinematics "
                "are predicted); for a CSV, predict a case file first"
            )
        _predict_posterior(source, args.against, out, args)
        source = out
    elif not source.is_dir():
        raise UBETError(f"{source} does not exist (give a prediction folder or a posterior.nc)")
    pred = read_prediction(source)
    reference, units, notes = reference_at(
        args.against, pred, **_run_options(args, ("wing_file", "kinematics_file"))
    )
    scores = score_prediction(pred, reference)
    write_scores(scores, pred, reference, units, notes, out, overwrite=args.overwrite)
    for ch, s in scores.items():
        rel = s["mean_error_rel"]
        line = (
            f"  {ch}: NRMSE {s['nrmse']:.3f}, cycle mean {s['mean_model']:.4g} vs "
            f"{s['mean_ref']:.4g}"
            + (f" ({100 * rel:+.1f}%)" if rel is not None else "")
            + (f", corr {s['corr']:.3f}" if s["corr"] is not None else "")
            + f", lag {s['lag']:+.3f} T"
        )
        for kind in ("coefficient", "predictive", "surrogate"):
            if f"{kind}_inside_94" in s:
                line += (
                    f"; {kind} 94% band holds {100 * s[f'{kind}_inside_94']:.0f}% "
                    f"(width {s[f'{kind}_width_94_over_rms']:.2f} RMS)"
                )
        if "surrogate_nrmse" in s:
            line += f"; surrogate-corrected NRMSE {s['surrogate_nrmse']:.3f}"
        print(line)
    print(f"wrote scores.csv, scores.json and validation.png to {out}/")


def _sweep(args):
    # dask and zarr are imported inside ubet.sweep only when used, calib (compose.sweep_bands)
    # only for a sweep with a posterior
    from ubet.sweep import open_sweep, run_sweep

    from .compose import sweep_bands

    scheduler = args.scheduler
    if args.workers is not None and args.workers < 1:
        raise UBETError(f"--workers must be >= 1, got {args.workers}")
    if scheduler is not None and args.workers is not None:
        raise UBETError(
            "--workers sets the size of a new local cluster; with --scheduler the "
            "cluster's own workers are used: give one of them"
        )
    out = run_sweep(
        args.sweep,
        args.out,
        scheduler=scheduler,
        workers=args.workers,
        overwrite=args.overwrite,
        progress=not args.no_progress,
        posterior_bands=sweep_bands,
    )
    ds = open_sweep(out)
    print(f"wrote {ds.sizes['point']} points ({', '.join(ds.attrs['channels'])}) to {out}")


def _add_sweep_parser(sub):
    p = sub.add_parser(
        "sweep",
        help="cycle means over ranges of kinematics and planform (dask, Zarr, resumable)",
        description="Sweep a base case (hover or rigid-wing) over ranges of "
        "kinematic and planform parameters (grid, Sobol or Latin hypercube; "
        "schema at the top of ubet/sweep.py, example "
        "data/sweeps/hover_amplitude.toml), with optional posterior bands on "
        "every cycle mean, on dask.distributed; writes a chunked Zarr store as "
        "it goes. Running it again on the same store resumes a stopped sweep.",
    )
    p.add_argument("sweep", help="sweep file (TOML)")
    p.add_argument("--out", required=True, help="Zarr store (a folder) to write or resume")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running dask "
        "scheduler (tcp://host:8786), or 'synchronous' for no dask at all "
        "(default: a new local cluster)",
    )
    p.add_argument(
        "--workers",
        type=int,
        help="worker processes of the new local cluster, "
        "one thread each (default: the number of cores)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="start again: replace an existing "
        "store (default: resume it if it holds the same sweep, else refuse)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_sweep)


def _run_option_flags(p, of, side=True):
    """--wing-file, --kinematics-file (and --side): a run folder's overrides."""
    p.add_argument(
        "--wing-file",
        metavar="FILE",
        help=f"the planform of {of}, in place of the one its PARAMS.ini names: a WABBIT "
        "wing-shape ini or an outline CSV with columns r, x_le, x_te in units of R",
    )
    p.add_argument(
        "--kinematics-file",
        metavar="FILE",
        help=f"the kinematics ini of {of}, in place of the one its PARAMS.ini names",
    )
    if side:
        p.add_argument(
            "--side",
            choices=("right", "left"),
            help=f"which wing of {of} (forces_<side>wing.t; default right, or left where its "
            "PARAMS.ini has only the left wing)",
        )


def build_parser():
    from ubet.paper import DEFAULT_DATA

    parser = argparse.ArgumentParser(
        prog="ubet", description="Unsteady Blade Element Theory for flapping wings."
    )
    parser.add_argument(
        "--debug", action="store_true", help="on failure, show the traceback instead of one line"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(p):
        p.add_argument(
            "--overwrite",
            action="store_true",
            help="replace existing output files (default: refuse)",
        )
        p.add_argument(
            "--engine",
            choices=("auto", "numpy", "torch"),
            default="auto",
            help="array engine for the forward model (auto: torch if installed)",
        )
        p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")

    p = sub.add_parser(
        "paper",
        help="reproduce the paper's three KUBeetle cases",
        description="Run the three reconstructed KUBeetle cases, print our cycle "
        "means beside the paper's Tables 2 and 3, write figures like Fig. 13/14.",
    )
    p.add_argument("--out", default="paper_out", help="output folder (default: paper_out)")
    p.add_argument(
        "--data", default=str(DEFAULT_DATA), help="folder with the paper's case files and tables"
    )
    common(p)
    p.set_defaults(func=_paper)

    p = sub.add_parser(
        "predict",
        help="forces and moments of one case file",
        description="Simulate one wingbeat of CASE.toml, a hover case "
        "([kinematics]) or a rigid-wing case ([motion]: FLUSI angles, stroke "
        "plane, body attitude, free stream), and write timeseries.csv, "
        "summary.csv, result.nc and figures to --out. Rigid-wing cases run on "
        "NumPy (--engine applies to hover cases).",
    )
    p.add_argument("case", nargs="?", help="case file (TOML; schema in the README), not a folder")
    p.add_argument(
        "--run",
        metavar="FOLDER",
        help="instead of a case file: the kinematics and "
        "wing of a WABBIT/FLUSI run folder (non-dimensional, rho = R = f = 1)",
    )
    p.add_argument("--cycle", type=int, help="wingbeat of --run (default: the last whole one)")
    _run_option_flags(p, "--run")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--surrogate",
        metavar="FILE",
        help="also write corrected.csv and corrected.json: every channel of a hover "
        "case file (L+ D+ Z+ Y+ M_f+ M+), corrected with standard deviation and 94%% band "
        "where a channel of the surrogate is the same quantity (L+ D+; Z+ = L+), the "
        "others said not corrected; of a --run folder, the channels the surrogate "
        "corrects (Fx+ .. P+); corrected.json: each channel's status",
    )
    common(p)
    p.set_defaults(func=_predict)

    p = sub.add_parser(
        "surrogate",
        help="train the neural residual surrogate",
        description="Train the residual surrogate (torch MLP ensemble) on the "
        "cases of CONFIG.toml (schema in surrogates/train.py).",
    )
    p.add_argument("action", choices=["train"], help="what to do")
    p.add_argument("config", help="training configuration (TOML)")
    p.add_argument(
        "--out",
        required=True,
        help="surrogate file to write (.npz: arrays and a JSON header, no pickle)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace an existing file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_surrogate)

    p = sub.add_parser(
        "calibrate",
        help="Bayesian calibration of the coefficients (PyMC NUTS)",
        description="Calibrate UBET's coefficients against reference time "
        "histories (CONFIG.toml, schema in calib/config.py, or --run RUN_FOLDER [...] "
        "for solver runs with the defaults), or with --predict give posterior "
        "bands on a case file or run folder.",
    )
    p.add_argument("config", nargs="?", help="calibration configuration (TOML)")
    p.add_argument(
        "--run",
        nargs="+",
        metavar="FOLDER",
        help="calibrate on this WABBIT/FLUSI run folder, or several together (one posterior, "
        "each run its own noise model; no configuration file: default priors, terms and "
        "likelihood)",
    )
    p.add_argument(
        "--channels",
        nargs="+",
        metavar="CH",
        help="channels for --run / --predict (default Fx Fy Fz for run folders)",
    )
    p.add_argument(
        "--cycle", type=int, help="wingbeat of a run folder (default: the last whole one)"
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--sampler",
        metavar="NAME",
        help="NUTS implementation: pymc (PyMC's own), numpyro (numpyro's, in JAX: "
        "pip install -e '.[fast]') or auto (numpyro where installed for >= 400 draws "
        "over all chains, else pymc); default: the configuration's, else auto",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.add_argument(
        "--predict",
        metavar="CASE_OR_RUN",
        help="predict this case file (hover or rigid-wing TOML) or run folder from --posterior",
    )
    p.add_argument("--posterior", metavar="FILE", help="posterior.nc of an earlier calibration")
    _run_option_flags(p, "every --run folder (or of the --predict run folder)")
    p.add_argument(
        "--surrogate",
        metavar="FILE",
        help="with --predict of a run folder: add "
        "the surrogate-corrected band (a surrogate trained on run folders)",
    )
    p.set_defaults(func=_calibrate)

    p = sub.add_parser(
        "validate",
        help="score a prediction or posterior against CFD",
        description="Score a prediction folder (from `ubet calibrate --predict`) "
        "or a posterior.nc (its prediction of the --against run is made first) "
        "against a run folder or a CSV time history: per channel NRMSE, "
        "cycle-mean error, correlation, lag, band coverage and width; writes "
        "scores.csv, scores.json and validation.png.",
    )
    p.add_argument("prediction", help="prediction folder or posterior.nc")
    p.add_argument(
        "--against",
        required=True,
        metavar="RUN_OR_CSV",
        help="reference: a WABBIT/FLUSI run folder or a CSV with units in the header",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--channels",
        nargs="+",
        metavar="CH",
        help="channels when predicting from a posterior (default Fx Fy Fz)",
    )
    p.add_argument("--cycle", type=int, help="wingbeat of the run to score (posterior input)")
    _run_option_flags(p, "the --against run folder", side=False)
    p.add_argument(
        "--surrogate",
        metavar="FILE",
        help="posterior input: also score the "
        "surrogate-corrected prediction (a surrogate trained on run folders)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed of the bands (default 0)")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.set_defaults(func=_validate)
    _add_sweep_parser(sub)
    for p in sub.choices.values():  # --debug after the command too (ubet predict ... --debug)
        p.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="on failure, show the traceback instead of one line",
        )
    return parser


def _one_line(text, limit=None) -> str:
    """``text`` on one line (runs of white space, newlines included, become one space)."""
    line = " ".join(str(text).split())
    return line if limit is None or len(line) <= limit else line[: limit - 3] + "..."


def _os_message(err: OSError) -> str:
    """An OSError as a line naming the file: ``cannot write out/x.csv: Permission denied``."""
    names = [str(n) for n in (err.filename, getattr(err, "filename2", None)) if n]
    what = err.strerror or type(err).__name__
    return f"{what}: {' -> '.join(names)}" if names else _one_line(err)


def _one_line_warnings(message, category, filename, lineno, file=None, line=None):
    """Warnings on the console as ``warning: ...`` lines (no source line, no file name)."""
    print(f"warning: {_one_line(message)}", file=sys.stderr if file is None else file)


def main(argv=None):
    """The command line; returns the exit status: 0, or 2 with one line on stderr for every
    failure (``--debug`` re-raises it with its traceback)."""
    import warnings

    args = build_parser().parse_args(argv)
    prefix = f"ubet {args.command}"
    with warnings.catch_warnings():
        if not args.debug:
            warnings.showwarning = _one_line_warnings
        try:
            args.func(args)
        except UBETError as err:
            if args.debug:
                raise
            print(f"{prefix}: error: {_one_line(err)}", file=sys.stderr)
            return 2
        except OSError as err:  # a file that vanished, a full disk, a device that says no
            if args.debug:
                raise
            print(f"{prefix}: error: {_os_message(err)}", file=sys.stderr)
            return 2
        except (KeyboardInterrupt, MemoryError, ArithmeticError) as err:
            if args.debug:
                raise
            why = {
                KeyboardInterrupt: "interrupted",
                MemoryError: "out of memory (lower n_time or n_span)",
            }.get(
                type(err),
                f"arithmetic overflow ({_one_line(err)}): an input is too large or too small",
            )
            print(f"{prefix}: error: {why}", file=sys.stderr)
            return 2
        except Exception as err:  # noqa: BLE001 - the one place that turns any bug into a line
            if args.debug:
                raise
            print(
                f"{prefix}: internal error: {type(err).__name__}: {_one_line(err, 300)} "
                "(run with --debug for the traceback)",
                file=sys.stderr,
            )
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
