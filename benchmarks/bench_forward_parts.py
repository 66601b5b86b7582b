"""Where the jax engine's time goes: parts of the forward model timed alternately in one process.

    python benchmarks/bench_forward_parts.py [--repeat 15]

One wingbeat of the bundled case ``chi_0`` (1000 x 100): the jax engine's ``wing_loads`` with
and without induced velocity, its induced-velocity solve, the tabulated guess and one residual
of Eq. (1)-(2), against NumPy's, and ``sin`` of 10^5 float64 on jax, NumPy and torch (one
thread). Prints the load average and a Markdown table of medians.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from ubet import backend, forces
from ubet.io import load_case
from ubet.simulate import _hover_sections, _hover_state, loads_numpy

jax, jnp = backend.jax_modules()
from jax.experimental import checkify  # noqa: E402

try:
    import torch
except ImportError:
    torch = None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    case = load_case(
        Path(__file__).resolve().parents[1] / "ubet" / "data" / "paper_kubeetle" / "chi_0.toml"
    )
    t, el, state, stroke, psi_f = _hover_state(case)
    sk = _hover_sections(state, el)
    theta = sk["theta"]
    k = forces.induced_velocity_factor(el.chord[:, None], el.r[:, None], psi_f)
    params = case.coefficients.lift_drag_params()
    co = case.coefficients
    tj, kj = jnp.asarray(theta), jnp.asarray(k)

    fns = {
        "jax: wing_loads, induced velocity (loads_numpy)": lambda: loads_numpy(
            state, el, psi_f, 1.225, co, "jax"
        ),
        "jax: wing_loads, no induced velocity": lambda: loads_numpy(
            state, el, psi_f, 1.225, co, "jax", induced_velocity=False
        ),
        "jax: induced-velocity solve (guess + Newton)": (
            lambda f: lambda: backend.run_checked(f, tj, kj)
        )(jax.jit(checkify.checkify(lambda th, kk: forces._solve_induced(th, kk, params, 1e-10)))),
        "jax: tabulated guess": (lambda f: lambda: backend.run_checked(f, tj, kj))(
            jax.jit(
                checkify.checkify(
                    lambda th, kk: forces._tabulated_guess(th, kk, params, backend.namespace(th))
                )
            )
        ),
        "jax: one residual of Eq. (1)-(2) with derivative": (lambda f: lambda: f(tj * 0.0, tj, kj))(
            jax.jit(lambda x, th, kk: forces._induced_residual(x, th, kk, *params))
        ),
        "numpy: wing_loads, induced velocity": lambda: loads_numpy(
            state, el, psi_f, 1.225, co, "numpy"
        ),
        "numpy: induced-velocity solve": lambda: forces._solve_induced(theta, k, params, 1e-10),
        "jax: sin of 10^5 float64": (lambda f: lambda: f(tj))(jax.jit(jnp.sin)),
        "numpy: sin of 10^5 float64": lambda: np.sin(theta),
    }
    if torch is not None:
        torch.set_num_threads(1)
        theta_t = torch.from_numpy(theta)
        fns["torch (1 thread): sin of 10^5 float64"] = lambda: torch.sin(theta_t)
    for f in fns.values():
        jax.block_until_ready(f())
    times = {n: [] for n in fns}
    for _ in range(args.repeat):
        for n, f in fns.items():
            t0 = time.perf_counter()
            jax.block_until_ready(f())
            times[n].append(time.perf_counter() - t0)
    print(f"Load average (1 min) after: {open('/proc/loadavg').read().split()[0]}")
    print()
    print("| part (1000 x 100, case chi_0) | median [ms] |")
    print("|---|---|")
    for n, v in times.items():
        print(f"| {n} | {1e3 * statistics.median(v):.2f} |")


if __name__ == "__main__":
    main()
