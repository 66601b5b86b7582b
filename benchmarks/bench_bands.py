"""Bands on new kinematics: a posterior's draws to mean, coefficient, predictive and cycle-mean
bands of a case at N_TIME x N_SPAN (the path of ``ubet calibrate --predict``), median of
repeated runs, one thread.

    .venv/bin/python benchmarks/bench_bands.py --posterior POSTERIOR.nc [--case CASE.toml]
        [--n-time 1000] [--n-span 100] [--draws 1000] [--repeat 5] [--profile]

The case is written to a temporary folder with ``[numerics]`` N_TIME x N_SPAN: by default
:data:`RIGID`, a rigid wing in WABBIT's units (its channels Fx, Fy, Fz are those a run-folder
calibration fits, so they get predictive bands), or ``--case``, a hover or rigid-wing case
file without ``[numerics]``. The posterior is cut to DRAWS draws, the first DRAWS / chains of
each chain (an error if it has fewer, or DRAWS is not a multiple of its chains).

Timed per run: ``load_target`` (for a rigid wing this prepares the section kinematics, once
for all forward runs: :func:`ubet.rigid.prepare_rigid`); ``predict_target`` (the unit
responses, one forward run per linear term and centre of pressure, then the mean over the
draws, the noise draws and the quantiles); ``unit_responses`` alone; the bands alone
(``predict_target`` on the same target with its forward runs memoised); and apart from the
bands ``write_prediction`` (csv, json, png). ``--profile`` prints cProfile's top functions
of one ``predict_target`` + ``write_prediction`` and a table of its parts.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread per process, set before NumPy loads its BLAS

import argparse  # noqa: E402
import copy  # noqa: E402
import cProfile  # noqa: E402
import io  # noqa: E402
import platform  # noqa: E402
import pstats  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
#: the default case: a rigid flat wing, span 1, f 1, rho 1 (WABBIT's units) and the housefly
#: run's viscosity (for a posterior with the skin friction), stroke +-60 deg, feathering +-45 deg
#: changing sign at stroke reversal, hover
RIGID = """
[case]
name = "bench_rigid"
[conditions]
frequency = 1.0
density = 1.0
viscosity = 2.41e-3
[wing]
span = 1.0
r_over_R = [0.0, 1.0]
chord = [0.35, 0.2]
[motion]
pivot = [0.0, 0.0, 0.0]
[motion.phi_deg]
a0 = 0.0
a = [0.0]
b = [60.0]
[motion.alpha_deg]
a0 = 0.0
a = [45.0]
b = [0.0]
"""


def case_at(case, folder, n_time, n_span):
    """Case file ``case`` (None: :data:`RIGID`) copied to ``folder`` at ``n_time`` x ``n_span``
    (hover and rigid-wing case files both take these two keys in ``[numerics]``)."""
    text = RIGID if case is None else Path(case).read_text()
    if "[numerics]" in text:
        raise SystemExit(f"{case}: has its own [numerics]; give a case file without it")
    out = Path(folder) / (Path(case).name if case else "bench_rigid.toml")
    out.write_text(text + f"\n[numerics]\nn_time = {n_time}\nn_span = {n_span}\n")
    return out


def thinned(idata, n_draws):
    """``idata`` with the first ``n_draws`` / chains draws of each chain."""
    n_chain, n_draw = idata.posterior.sizes["chain"], idata.posterior.sizes["draw"]
    if n_chain * n_draw < n_draws:
        raise SystemExit(
            f"the posterior has {n_chain} x {n_draw} draws, fewer than --draws {n_draws}"
        )
    per_chain = -(-n_draws // n_chain)
    out = idata.isel(draw=slice(0, per_chain), groups="posterior")
    if n_chain * per_chain != n_draws:
        raise SystemExit(f"--draws {n_draws} is not a multiple of the posterior's {n_chain} chains")
    return out


#: (label, file name, function): the parts of one predict_target + write_prediction
PARTS = (
    ("unit responses (forward runs)", "model.py", "unit_responses"),
    ("  of which the section kinematics", "sections.py", "section_kinematics"),
    ("mean over the draws (mean_model)", "model.py", "mean_model"),
    ("noise draws (likelihood.simulate)", "likelihood.py", "simulate"),
    ("quantiles (np.quantile)", "_function_base_impl.py", "quantile"),
    ("predict_target, all", "predict.py", "predict_target"),
    ("write_prediction (csv, json, png)", "predict.py", "write_prediction"),
)


def profile_parts(stats):
    """Cumulative seconds of each of :data:`PARTS` in ``stats`` (pstats.Stats)."""
    out = {}
    for label, file, func in PARTS:
        out[label] = sum(
            v[3] for (f, _, name), v in stats.stats.items() if name == func and Path(f).name == file
        )
    return out


def memoised(target):
    """A copy of ``target`` whose forward runs are memoised (per Coefficients), so that
    :func:`predict_target` on it, once primed, times the bands alone."""
    cache = {}
    run = target.run

    def replay(co):
        if co not in cache:
            cache[co] = run(co)
        return cache[co]

    out = copy.copy(target)
    out.run = replay
    return out


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--posterior", required=True, help="posterior.nc of ubet calibrate")
    parser.add_argument(
        "--case",
        help="hover or rigid-wing case file without [numerics] "
        "(default: the rigid wing RIGID of this script)",
    )
    parser.add_argument("--n-time", type=int, default=1000)
    parser.add_argument("--n-span", type=int, default=100)
    parser.add_argument("--draws", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument(
        "--profile",
        action="store_true",
        help="cProfile one predict_target + write_prediction: the top functions "
        "and a table of the parts",
    )
    args = parser.parse_args()

    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        torch = None
    from calib.model import posterior_terms, unit_responses
    from calib.predict import load_posterior, load_target, predict_target, write_prediction

    idata = thinned(load_posterior(args.posterior), args.draws)
    family = idata.attrs["family"]
    rows = {
        "load_target": [],
        "unit_responses": [],
        "predict_target": [],
        "bands alone (predict_target, forward runs memoised)": [],
        "write_prediction": [],
    }
    with tempfile.TemporaryDirectory() as tmp:
        case = case_at(args.case, tmp, args.n_time, args.n_span)
        replay = memoised(load_target(case))
        predict_target(idata, replay)  # warm-up (imports, caches) and the memo's forward runs
        for i in range(args.repeat):
            t_load, target = timed(lambda: load_target(case))
            t_resp, _ = timed(lambda: unit_responses(target.run, family, posterior_terms(idata)))
            t_pred, pred = timed(lambda: predict_target(idata, target))
            t_bands, _ = timed(lambda: predict_target(idata, replay))
            t_write, _ = timed(
                lambda: write_prediction(pred, target, Path(tmp) / f"out{i}", args.posterior)
            )
            rows["load_target"].append(t_load)
            rows["unit_responses"].append(t_resp)
            rows["predict_target"].append(t_pred)
            rows["bands alone (predict_target, forward runs memoised)"].append(t_bands)
            rows["write_prediction"].append(t_write)
        resp = unit_responses(target.run, family, posterior_terms(idata))
        n_terms, n_runs = len(resp), sum(1 + (r1 is not None) for _, r1 in resp.values())
        if args.profile:
            prof = cProfile.Profile()
            prof.enable()
            pred = predict_target(idata, target)
            write_prediction(pred, target, Path(tmp) / "profiled", args.posterior)
            prof.disable()
            s = io.StringIO()
            stats = pstats.Stats(prof, stream=s)
            stats.sort_stats("cumulative").print_stats(25)
            print(s.getvalue())
            parts = profile_parts(stats)
    total = [a + b for a, b in zip(rows["load_target"], rows["predict_target"])]
    print(
        f"Bands on new kinematics: {case.name} at {args.n_time} x {args.n_span}, "
        f"{args.draws} draws ({family}, {idata.attrs['likelihood']}, {n_terms} linear terms, "
        f"{n_runs} forward runs), channels {', '.join(target.channels)} (predictive bands: "
        f"{', '.join(pred['predictive']) or 'none'}); median (min) of {args.repeat} runs, "
        "1 thread"
    )
    print(
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
        + (f", torch {torch.__version__}" if torch else "")
        + ", load average (1, 5, 15 min) "
        + ", ".join(f"{x:.1f}" for x in os.getloadavg())
    )
    print()
    print("| step | median [s] | min [s] |")
    print("|---|---|---|")
    for name, v in [*rows.items(), ("load_target + predict_target (the bands' path)", total)]:
        print(f"| {name} | {statistics.median(v):.3f} | {min(v):.3f} |")
    if args.profile:
        print()
        print(
            "Where the time goes: cProfile of one predict_target + write_prediction "
            "(profiling adds overhead)"
        )
        print()
        print("| part | cumulative [s] |")
        print("|---|---|")
        for label, sec in parts.items():
            print(f"| {label} | {sec:.3f} |")


if __name__ == "__main__":
    main()
