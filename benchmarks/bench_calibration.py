"""Wall time of one calibration: 4 chains x 1000 tuning + 1000 draws, one case (WABBIT
housefly), three channels (Fx, Fy, Fz) at 200 samples per wingbeat, the default model
(flexible curves, the term library, periodic discrepancy, the cycle means held; until session
10's held-means default the benchmark held none); including model building and compilation.

    python benchmarks/bench_calibration.py [--repeat 3]
        [--backend pymc|numpyro|pymc-numba|nutpie|nutpie-jax|logp] [--low-rank]
        [--cores 2] [--json FILE]

``pymc`` (the default here): ``fit`` with ``sampler="pymc"``, PyMC's NUTS on 2 cores with
PyTensor's C backend, timed through ``fit`` (so post-processing included). ``numpyro``: ``fit``
with ``sampler="numpyro"`` (numpyro's NUTS in XLA, what the default ``sampler="auto"`` runs for
this job where jax and numpyro are installed; ``--cores 1`` vectorises the 4 chains on one
thread), with its compile time apart: PyTensor's graph to JAX (``get_jaxified_logp`` and
``get_jaxified_graph``) plus jax's tracing, lowering and XLA compilation (``jax.monitoring``'s
compile events), and numpyro's own run (``sampling_time``: its XLA compile and the sampling);
a second table splits the fit into its phases (imports, model build, PyTensor to JAX, PyMC's
jittered initial points, numpyro's run, the deterministics' post-processing, ``_finish``).
``logp``: no sampling; the cost of one log density and gradient of the same model, PyTensor's
C function as PyMC's sampler calls it and JAX's inside a jitted loop as numpyro's runs it.
``pymc-numba``: the same sampler
with every PyTensor function compiled by numba (``PYTENSOR_FLAGS=mode=NUMBA``). ``nutpie``:
nutpie's NUTS (Rust) on the numba-compiled log density, 2 cores, seed i; ``nutpie-jax`` on
the JAX one (called from Rust through Python); ``--low-rank`` its low-rank modified mass
matrix instead of the diagonal; compile and sampling only, no post-processing. numba and
nutpie are not dependencies of the project: install them to try.

Prints the Markdown rows for BENCHMARKS.md (each run in a fresh process, so each includes
PyTensor's compilation; its on-disk C cache, and numba's cache, are warm after the first ever
run). ``numpyro`` uses JAX's persistent compilation cache (``calib.compat``:
``$UBET_JAX_CACHE_DIR``, default ``~/.cache/ubet/jax``), warm after the first run of a model;
``--cold-jax-cache`` gives each run a fresh, empty cache folder. Its ``compile_s`` counts the
PyTensor-to-JAX conversion once (until 2026-12-17, session 9, the log density's was counted
twice, about 3 s too much: ``get_jaxified_logp`` calls ``get_jaxified_graph``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

SETUP = r"""
import json, time
t0 = time.perf_counter()
import arviz as az
import calib.compat
t0_import = time.perf_counter() - t0
from calib.model import CalibrationSpec, build, fit
from calib.priors import LIBRARY_TERMS
import ubet.io.refcases as refcases
from validation.accuracy import case as calib_case
from calib.likelihood import CYCLE_MEAN_REL_SD  # the default: cycle means held
case = calib_case("housefly", 1, refcases.DEFAULT_REFDATA, "fourier", tuple(LIBRARY_TERMS),
                  hold_means=CYCLE_MEAN_REL_SD)
spec = CalibrationSpec((case,), draws=1000, tune=1000, chains=4, cores=CORES)
t1 = time.perf_counter()
"""

PYMC = (
    SETUP.replace("cores=CORES)", "cores=CORES, sampler='pymc')")  # not "auto": PyMC's own
    + r"""
idata = fit(spec, random_seed=%d, progressbar=False)
t2 = time.perf_counter()
d = json.loads(idata.attrs["diagnostics"])
steps = idata.sample_stats["n_steps"].values
print(json.dumps({"total_s": t2 - t0, "setup_s": t1 - t0, "fit_s": t2 - t1,
                  "divergences": d["divergences"], "rhat_max": d["rhat_max"],
                  "ess_bulk_min": d["ess_bulk_min"], "mean_leapfrog": float(steps.mean()),
                  "means": {k: float(idata.posterior[k].mean()) for k in spec.free},
                  "sds": {k: float(idata.posterior[k].std()) for k in spec.free},
                  "mcse": {k: float(v) for k, v in
                           az.mcse(idata, var_names=spec.free).items()}}))
"""
)

NUMPYRO = (
    SETUP.replace("cores=CORES)", "cores=CORES, sampler='numpyro')")
    + r"""
from calib.compat import require_sampler
require_sampler("numpyro")  # the XLA thread flag, then jax
import jax.monitoring
import pymc.sampling.jax as pj
compile_s = {"jaxify": 0.0, "jax": 0.0}
depth = [0]
def timed(f):  # get_jaxified_logp calls get_jaxified_graph: the outer call counted only
    def run(*a, **k):
        t = time.perf_counter()
        depth[0] += 1
        try:
            out = f(*a, **k)
        finally:
            depth[0] -= 1
        if not depth[0]:
            compile_s["jaxify"] += time.perf_counter() - t
        return out
    return run
pj.get_jaxified_logp = timed(pj.get_jaxified_logp)
pj.get_jaxified_graph = timed(pj.get_jaxified_graph)
import calib.model as cm
phase_s = {}
def phase(name, f):  # wall time of one step of the fit
    def run(*a, **k):
        t = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            phase_s[name] = phase_s.get(name, 0.0) + time.perf_counter() - t
    return run
pj._get_batched_jittered_initial_points = phase("init", pj._get_batched_jittered_initial_points)
pj._postprocess_samples = phase("postprocess", pj._postprocess_samples)
cm.build = phase("build", cm.build)
cm._finish = phase("finish", cm._finish)
def on_event(event, seconds, **kw):
    if event.startswith("/jax/core/compile/"):
        compile_s["jax"] += seconds
jax.monitoring.register_event_duration_secs_listener(on_event)
idata = fit(spec, random_seed=%d, progressbar=False)
t2 = time.perf_counter()
d = json.loads(idata.attrs["diagnostics"])
print(json.dumps({"total_s": t2 - t0, "setup_s": t1 - t0, "fit_s": t2 - t1,
                  "compile_s": compile_s["jaxify"] + compile_s["jax"],
                  "jaxify_s": compile_s["jaxify"], "jax_compile_s": compile_s["jax"],
                  "numpyro_run_s": idata.posterior.attrs["sampling_time"],
                  "import_s": t0_import, "phases_s": phase_s,
                  "divergences": d["divergences"], "rhat_max": d["rhat_max"],
                  "ess_bulk_min": d["ess_bulk_min"],
                  "mean_leapfrog": float(idata.sample_stats["n_steps"].mean()),
                  "means": {k: float(idata.posterior[k].mean()) for k in spec.free},
                  "sds": {k: float(idata.posterior[k].std()) for k in spec.free},
                  "mcse": {k: float(v) for k, v in
                           az.mcse(idata, var_names=spec.free).items()}}))
"""
)

LOGP = (
    SETUP
    + r"""
import numpy as np
from calib.compat import require_sampler
require_sampler("numpyro")
run = %d  # one process per run, as for the fits
import jax
import jax.numpy as jnp
from pymc.blocking import DictToArrayBijection
from pymc.sampling.jax import get_jaxified_logp
model = build(spec)
point = model.initial_point()
fn = model.logp_dlogp_function(ravel_inputs=True)
fn.trust_input = True
x = DictToArrayBijection.map(point).data
def per_call(f, n=2000):
    f()
    t = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t) / n
pytensor_s = per_call(lambda: fn([x], extra_vars={}))
logp = get_jaxified_logp(model, negative_logp=False)
xs = [jnp.asarray(point[v.name]) for v in model.value_vars]
grad = jax.value_and_grad(logp)
def loop(xs):  # as inside the sampler: no Python between the calls
    def step(i, c):
        return [a + 1e-12 * b for a, b in zip(c, grad(c)[1])]
    return jax.lax.fori_loop(0, 2000, step, xs)
loop = jax.jit(loop)
jax.block_until_ready(loop(xs))
jax_s = per_call(lambda: jax.block_until_ready(loop(xs)), 5) / 2000
print(json.dumps({"n_values": int(x.size), "n_variables": len(model.value_vars),
                  "pytensor_us": 1e6 * pytensor_s, "jax_us": 1e6 * jax_s}))
"""
)

NUTPIE = (
    SETUP
    + r"""
import arviz as az
import nutpie
model = build(spec)
t_build = time.perf_counter()
compiled = nutpie.compile_pymc_model(model, **NUTPIE_BACKEND)
t_compile = time.perf_counter()
idata = nutpie.sample(compiled, draws=1000, tune=1000, chains=4, cores=2, seed=%d,
                      progress_bar=False, target_accept=0.95,
                      low_rank_modified_mass_matrix=LOW_RANK)
t2 = time.perf_counter()
free = spec.free
print(json.dumps({"total_s": t2 - t0, "setup_s": t1 - t0, "fit_s": t2 - t1,
                  "import_s": t0_import, "compile_s": t_compile - t_build,
                  "sample_s": t2 - t_compile,
                  "divergences": int(idata.sample_stats["diverging"].sum()),
                  "rhat_max": float(az.rhat(idata, var_names=free).to_array().max()),
                  "ess_bulk_min": float(az.ess(idata, var_names=free).to_array().min()),
                  "mean_leapfrog": float(idata.sample_stats["n_steps"].mean())}))
"""
)
#: nutpie's log-density backends: numba (PyTensor's numba mode) and jax (called from Rust)
NUTPIE_BACKENDS = {
    "nutpie": 'dict(backend="numba")',
    "nutpie-jax": 'dict(backend="jax", gradient_backend="jax")',
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument(
        "--backend",
        choices=("pymc", "numpyro", "pymc-numba", "nutpie", "nutpie-jax", "logp"),
        default="pymc",
        help="logp: no sampling, the cost of one log density and gradient (PyTensor's C "
        "function called from Python; JAX's inside a jitted loop, as in numpyro's sampler)",
    )
    parser.add_argument(
        "--cores",
        type=int,
        default=2,
        help="CalibrationSpec.cores (default 2): PyMC's worker processes; numpyro: 1 runs "
        "the chains vectorised on one thread, more side by side on XLA's threads",
    )
    parser.add_argument(
        "--cold-jax-cache",
        action="store_true",
        help="numpyro: each run with a fresh, empty JAX compilation cache folder",
    )
    parser.add_argument(
        "--low-rank",
        action="store_true",
        help="nutpie: its low-rank modified mass matrix (default: diagonal)",
    )
    parser.add_argument(
        "--json", metavar="FILE", help="also write each run's numbers (and posterior means) here"
    )
    args = parser.parse_args()
    env = dict(os.environ)
    if args.backend == "pymc-numba":
        flags = env.get("PYTENSOR_FLAGS", "optimizer_excluding=local_greedy_distributor")
        env["PYTENSOR_FLAGS"] = f"{flags},mode=NUMBA"
    child = {"nutpie": NUTPIE, "nutpie-jax": NUTPIE, "numpyro": NUMPYRO, "logp": LOGP}.get(
        args.backend, PYMC
    )
    if args.backend in NUTPIE_BACKENDS:
        child = child.replace("NUTPIE_BACKEND", NUTPIE_BACKENDS[args.backend])
        child = child.replace("LOW_RANK", str(args.low_rank))
    rows = []
    for i in range(args.repeat):
        if args.cold_jax_cache:
            env["UBET_JAX_CACHE_DIR"] = tempfile.mkdtemp(prefix="ubet-jax-cache-")
        proc = subprocess.run(
            [sys.executable, "-c", child.replace("CORES", str(args.cores)) % i],
            capture_output=True,
            text=True,
            env=env,
        )
        if proc.returncode:
            sys.exit(f"run {i} failed:\n{proc.stderr[-3000:]}")
        rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"backend": args.backend, "runs": rows}, f, indent=1)
    if args.backend == "logp":
        print("| run | values | variables | PyTensor C [us] | JAX, in a jitted loop [us] |")
        print("|---|---|---|---|---|")
        for i, r in enumerate(rows):
            print(
                f"| {i} | {r['n_values']} | {r['n_variables']} | {r['pytensor_us']:.0f} | "
                f"{r['jax_us']:.0f} |"
            )
        return
    print(f"backend {args.backend}, cores {args.cores}\n")
    print(
        "| run | total [s] | of which fit [s] | of which compile [s] | divergences | R-hat max | "
        "ESS bulk min | leapfrog steps per draw |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for i, r in enumerate(rows):
        compiled = f"{r['compile_s']:.1f}" if "compile_s" in r else "not measured"
        print(
            f"| {i} | {r['total_s']:.1f} | {r['fit_s']:.1f} | {compiled} | {r['divergences']} | "
            f"{r['rhat_max']:.3f} | {r['ess_bulk_min']:.0f} | {r['mean_leapfrog']:.1f} |"
        )
    print(f"\nmedian total: {statistics.median(r['total_s'] for r in rows):.1f} s")
    if args.backend in NUTPIE_BACKENDS:
        print("\n| run | imports [s] | compile [s] | sample [s] |")
        print("|---|---|---|---|")
        for i, r in enumerate(rows):
            print(f"| {i} | {r['import_s']:.1f} | {r['compile_s']:.1f} | {r['sample_s']:.1f} |")
    if args.backend == "numpyro":
        print(
            "\n| run | imports [s] | model build [s] | to JAX [s] | initial points [s] | "
            "numpyro run [s] | post-processing [s] | finish [s] |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for i, r in enumerate(rows):
            p = r["phases_s"]
            print(
                f"| {i} | {r['import_s']:.1f} | {p.get('build', 0):.1f} | {r['jaxify_s']:.1f} | "
                f"{p.get('init', 0):.1f} | {r['numpyro_run_s']:.1f} | "
                f"{p.get('postprocess', 0):.1f} | {p.get('finish', 0):.1f} |"
            )


if __name__ == "__main__":
    main()
