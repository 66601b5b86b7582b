"""Speed of the forward model: one wingbeat of N_TIME x N_SPAN, median of repeated runs.

    python benchmarks/bench_forward.py [--n-time 1000] [--n-span 100] [--repeat 30]
        [--terms paper|delayed|undelayed]

Prints a Markdown table for BENCHMARKS.md: the model alone (``wing_loads``: kinematics already
evaluated, span-integrated wing-frame loads) and the whole ``simulate`` call (kinematics, frames,
normalisation and the labelled xarray result), per engine and torch thread count.
``--terms``: the case's own coefficients (the paper's, default), or the three terms that have
a delay switched on (:data:`TERMS`) with their default delays (``delayed``) or with none
(``undelayed``): the cost of the delays.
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
from ubet.coefficients import DELAY_FIELDS
from ubet.io import load_case
from ubet.simulate import _on_torch, wing_loads

CASE = Path(__file__).resolve().parents[1] / "ubet" / "data" / "paper_kubeetle" / "chi_0.toml"
#: the terms that have a delay, at typical calibrated values (``--terms delayed|undelayed``)
TERMS = dict(rotational_drag=3.46, added_mass_tangential=0.2, added_mass_pitch_chordwise=0.5)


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
    parser.add_argument("--terms", choices=("paper", "delayed", "undelayed"), default="paper")
    args = parser.parse_args()

    case = load_case(CASE)
    case = dataclasses.replace(case, discretisation=Discretisation(args.n_time, args.n_span))
    if args.terms != "paper":
        co = case.coefficients.replace(**TERMS)
        if args.terms == "undelayed":
            co = co.replace(**{field: 0.0 for field in DELAY_FIELDS})
        case = dataclasses.replace(case, coefficients=co)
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
                    *core,
                    *median_ms(lambda: simulate(case, engine="torch"), args.repeat),
                )
            )
    print(
        f"Forward model, {args.n_time} time steps x {args.n_span} span elements, case "
        f"{CASE.name}, terms {args.terms}; median (min) of {args.repeat} runs"
    )
    print(
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
        + (f", torch {torch.__version__}" if torch else "")
    )
    print()
    print(
        "| engine | torch threads | wing_loads median [ms] | (min) | simulate median [ms] | (min) |"
    )
    print("|---|---|---|---|---|---|")
    for eng, thr, a, amin, b, bmin in rows:
        print(f"| {eng} | {thr} | {a:.1f} | {amin:.1f} | {b:.1f} | {bmin:.1f} |")


if __name__ == "__main__":
    main()
