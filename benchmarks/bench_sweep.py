"""Sweep throughput: `ubet sweep` (run_sweep on a LocalCluster, one thread per worker) at
200 x 20 (n_time x n_span) on the paper's chi_0 hover case, 1 and 2 workers, without and with
posterior bands on the cycle means; peak memory (resident set of this process and of the
workers, sampled every 0.2 s).

    .venv/bin/python benchmarks/bench_sweep.py [--points 2048] [--band-points 512]
        [--chunk 128] [--repeat 3] [--posterior FILE] [--draws 1000] [--workers 1 2]

Without --posterior a synthetic posterior in the form `ubet calibrate` writes is made (the
fourier family with the paper's terms, 1000 draws). Each chunk of ``--chunk`` points is one
task and one vectorised forward call (``ubet.sweep.compute_chunk``). Throughput excludes the
cluster start (timed separately) and is points per second of wall time, the median of
``--repeat`` sweeps on one warm cluster (each sweep to a new store); 1e5 points take
1e5 / throughput s. Beside it, points per second of the workers' own CPU time (summed over
the workers), which other jobs on the machine change far less than the wall time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CHI0 = ROOT / "ubet" / "data" / "paper_kubeetle" / "chi_0.toml"


def synthetic_posterior(path, n_draws=1000, seed=0):
    import arviz as az

    from calib.priors import Prior, default_priors

    priors = default_priors("fourier", ())
    rng = np.random.default_rng(seed)
    post = {}
    for name, p in priors.items():
        if isinstance(p, Prior):
            q = p.params
            centre = {
                "normal": lambda: q["mu"],
                "lognormal": lambda: np.exp(q["mu"]),
                "truncated_normal": lambda: np.clip(q["mu"], q["lower"], q["upper"]),
                "halfnormal": lambda: 0.5 * q["sigma"],
                "beta": lambda: q["alpha"] / (q["alpha"] + q["beta"]),
                "uniform": lambda: 0.5 * (q["lower"] + q["upper"]),
            }[p.dist]()
            post[name] = centre * (1 + 0.05 * rng.standard_normal((4, n_draws // 4)))
    idata = az.from_dict(posterior=post)
    idata.attrs.update(
        {
            "family": "fourier",
            "likelihood": "iid",
            "terms": json.dumps([]),
            "induced_velocity": 0,
            "priors": json.dumps(
                {
                    k: (dataclasses.asdict(v) if isinstance(v, Prior) else v)
                    for k, v in priors.items()
                }
            ),
        }
    )
    idata.to_netcdf(str(path))
    return path


def sweep_file(folder, n_points, chunk, posterior=None, draws=None):
    text = f"""
[sweep]
case = "{CHI0}"
sampling = "sobol"
n_points = {n_points}
chunk_size = {chunk}
n_time = 200
n_span = 20
engine = "numpy"
{f'posterior = "{posterior}"' if posterior else ""}
{f"draws = {draws}" if posterior and draws else ""}
[parameters.stroke_amplitude_deg]
range = [80.0, 140.0]
[parameters.rotation_amplitude_deg]
range = [60.0, 120.0]
[parameters.frequency]
range = [30.0, 45.0]
"""
    p = Path(folder) / f"sweep_{n_points}_{bool(posterior)}.toml"
    p.write_text(text)
    return p


class PeakRSS:
    """Peak resident memory of this process and its children (the workers) [MiB]."""

    def __init__(self):
        import psutil

        self.proc, self.peak, self._stop = psutil.Process(), 0.0, threading.Event()

    def _sample(self):
        import psutil

        while not self._stop.is_set():
            total = self.proc.memory_info().rss
            for c in self.proc.children(recursive=True):
                try:
                    total += c.memory_info().rss
                except psutil.Error:
                    pass
            self.peak = max(self.peak, total / 2**20)
            time.sleep(0.2)

    def __enter__(self):
        self._t = threading.Thread(target=self._sample, daemon=True)
        self._t.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._t.join()


def _warm():
    import calib.data  # noqa: F401
    import calib.model  # noqa: F401
    import ubet.sweep  # noqa: F401


def run(spec_path, workers, tmp, repeat=1):
    from dask.distributed import Client

    from ubet.sweep import run_sweep
    from ubetcli.compose import sweep_bands

    try:  # the cluster run_sweep makes
        from ubet.sweep import local_cluster
    except ImportError:  # an older checkout (A/B runs): its LocalCluster settings
        import logging

        from dask.distributed import LocalCluster

        from ubet.sweep import _ThreadEnv

        def local_cluster(n):
            with _ThreadEnv():
                return LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )

    t0 = time.perf_counter()
    cluster = local_cluster(workers)
    t_start = time.perf_counter() - t0
    walls, cpus = [], []
    try:
        with Client(cluster) as client:  # warm the workers: imports outside the timing
            client.run(_warm)
            with PeakRSS() as mem:
                for i in range(repeat):
                    out = Path(tmp) / f"store_{workers}_{spec_path.stem}_{i}.zarr"
                    c0 = sum(client.run(time.process_time).values())
                    t0 = time.perf_counter()
                    run_sweep(
                        spec_path,
                        out,
                        scheduler=cluster.scheduler_address,
                        overwrite=True,
                        progress=False,
                        posterior_bands=sweep_bands,
                    )
                    walls.append(time.perf_counter() - t0)
                    cpus.append(sum(client.run(time.process_time).values()) - c0)
    finally:
        cluster.close()
    from ubet.sweep import open_sweep

    n = open_sweep(out).sizes["point"]
    wall = float(np.median(walls))
    return {
        "workers": workers,
        "points": n,
        "wall_s": wall,
        "points_per_s": n / wall,
        "points_per_s_each": [n / w for w in walls],
        # the workers' own CPU time: what a core free of other jobs would give
        "points_per_worker_cpu_s": n / float(np.median(cpus)),
        "cluster_start_s": t_start,
        "peak_rss_mib": mem.peak,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=2048, help="points without bands")
    ap.add_argument("--band-points", type=int, default=512, help="points with bands")
    ap.add_argument("--chunk", type=int, default=128, help="points per chunk (task)")
    ap.add_argument("--repeat", type=int, default=3, help="sweeps per setting (median)")
    ap.add_argument("--posterior", help="posterior.nc (default: a synthetic 1000-draw one)")
    ap.add_argument("--draws", type=int, default=1000)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args(argv)
    import numpy
    import scipy

    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {numpy.__version__}, scipy "
        f"{scipy.__version__}, load average {os.getloadavg()[0]:.2f}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        post = args.posterior or synthetic_posterior(Path(tmp) / "posterior.nc", args.draws)
        plain = sweep_file(tmp, args.points, args.chunk)
        bands = sweep_file(tmp, args.band_points, args.chunk, post, args.draws)
        rows = []
        for w in args.workers:
            for label, spec in (("no bands", plain), (f"{args.draws}-draw bands", bands)):
                r = run(spec, w, tmp, args.repeat)
                r["what"] = label
                rows.append(r)
                print(
                    f"{w} worker(s), {label:16s}: {r['points']:5d} points in "
                    f"{r['wall_s']:7.2f} s = {r['points_per_s']:8.2f} points/s "
                    f"(1e5 points: {1e5 / r['points_per_s'] / 60:8.1f} min; each run "
                    f"{', '.join(f'{v:.1f}' for v in r['points_per_s_each'])}; "
                    f"{r['points_per_worker_cpu_s']:.1f} points per worker CPU second); "
                    "cluster start "
                    f"{r['cluster_start_s']:.1f} s; peak RSS {r['peak_rss_mib']:.0f} MiB"
                )
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
