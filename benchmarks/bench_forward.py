"""Speed of the forward model: one wingbeat of N_TIME x N_SPAN, median of repeated runs.

    python benchmarks/bench_forward.py [--n-time 1000] [--n-span 100] [--repeat 30]

Prints a Markdown table for BENCHMARKS.md: the model alone (``wing_loads``: kinematics already
evaluated, span-integrated wing-frame loads) and the whole ``simulate`` call (kinematics, frames,
normalisation and the labelled xarray result), per engine and torch thread count. The jax
engine's first call (tracing and XLA's compilation, done once per coefficient set and array
shape) is timed apart from the median of the calls after it; its ``wing_loads`` is
``loads_numpy(engine="jax")``, NumPy arrays in and out. The load average (``/proc/loadavg``, 1
minute) is printed with the table, before and after.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from ubet import Discretisation, simulate
from ubet.io import load_case
from ubet.simulate import _jax_wing_loads, _on_torch, loads_numpy, wing_loads

CASE = Path(__file__).resolve().parents[1] / "ubet" / "data" / "paper_kubeetle" / "chi_0.toml"


def load_average():
    try:
        return Path("/proc/loadavg").read_text().split()[0]
    except OSError:
        return "?"


def first_call_s(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def median_ms(fn, repeat):
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-time", type=int, default=1000)
    parser.add_argument("--n-span", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    load_before = load_average()

    case = load_case(CASE)
    case = dataclasses.replace(case, discretisation=Discretisation(args.n_time, args.n_span))
    f = case.conditions.frequency
    el = case.wing.elements(args.n_span)
    t = np.arange(args.n_time) / (args.n_time * f)
    st = case.kinematics.evaluate(t, f, el.r / case.wing.span)
    psi_f = case.kinematics.flapping_amplitude(f)
    rows = []
    rows.append(
        (
            "numpy",
            "-",
            "-",
            *median_ms(lambda: wing_loads(st, el, psi_f, 1.225, case.coefficients), args.repeat),
            *median_ms(lambda: simulate(case, engine="numpy"), args.repeat),
        )
    )
    try:
        import torch
    except ImportError:
        torch = None
    if torch is not None:
        tst, tel = _on_torch(st, el)
        for threads in (1, 2):
            torch.set_num_threads(threads)
            with torch.no_grad():
                core = median_ms(
                    lambda: wing_loads(tst, tel, psi_f, 1.225, case.coefficients), args.repeat
                )
            rows.append(
                (
                    "torch",
                    str(threads),
                    "-",
                    *core,
                    *median_ms(lambda: simulate(case, engine="torch"), args.repeat),
                )
            )
    try:
        import jax
    except ImportError:
        jax = None
    if jax is not None:

        def jax_loads():
            return loads_numpy(st, el, psi_f, 1.225, case.coefficients, engine="jax")

        _jax_wing_loads.cache_clear()
        compile_s = first_call_s(jax_loads)  # the first call: trace and compile
        rows.append(
            (
                "jax",
                "-",
                f"{compile_s:.1f}",
                *median_ms(jax_loads, args.repeat),
                *median_ms(lambda: simulate(case, engine="jax"), args.repeat),
            )
        )
    print(
        f"Forward model, {args.n_time} time steps x {args.n_span} span elements, case "
        f"{CASE.name}; median (min) of {args.repeat} runs"
    )
    print(
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
        + (f", torch {torch.__version__}" if torch else "")
        + (f", jax {jax.__version__}" if jax else "")
    )
    print(f"Load average (1 min): {load_before} before, {load_average()} after")
    print()
    print(
        "| engine | torch threads | first call [s] | wing_loads median [ms] | (min) "
        "| simulate median [ms] | (min) |"
    )
    print("|---|---|---|---|---|---|---|")
    for eng, thr, first, a, amin, b, bmin in rows:
        print(f"| {eng} | {thr} | {first} | {a:.1f} | {amin:.1f} | {b:.1f} | {bmin:.1f} |")


if __name__ == "__main__":
    main()
