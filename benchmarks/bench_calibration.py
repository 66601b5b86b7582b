"""Wall time of one calibration: 4 chains x 1000 tuning + 1000 draws (PyMC NUTS, 2 cores),
one case (WABBIT housefly), three channels (Fx, Fy, Fz) at 200 samples per wingbeat, the
default model (flexible curves, the term library, periodic discrepancy); including model
building and compilation.

    python benchmarks/bench_calibration.py [--repeat 3]

Prints the Markdown rows for BENCHMARKS.md (each run in a fresh process, so each includes
PyTensor's compilation; its on-disk C cache is warm after the first ever run).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

CHILD = r"""
import json, time
t0 = time.perf_counter()
from calib.model import CalibrationSpec, fit
from ubet.io.refcases import housefly
from calib.priors import LIBRARY_TERMS
from validation.accuracy import case as calib_case
case = calib_case("housefly", 1, __import__("ubet.io.refcases").io.refcases.DEFAULT_REFDATA,
                  "fourier", tuple(LIBRARY_TERMS))
t1 = time.perf_counter()
idata = fit(CalibrationSpec((case,), draws=1000, tune=1000, chains=4, cores=2),
            random_seed=%d, progressbar=False)
t2 = time.perf_counter()
d = json.loads(idata.attrs["diagnostics"])
steps = idata.sample_stats["n_steps"].values
print(json.dumps({"total_s": t2 - t0, "setup_s": t1 - t0, "fit_s": t2 - t1,
                  "divergences": d["divergences"], "rhat_max": d["rhat_max"],
                  "ess_bulk_min": d["ess_bulk_min"], "mean_leapfrog": float(steps.mean())}))
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    rows = []
    for i in range(args.repeat):
        proc = subprocess.run([sys.executable, "-c", CHILD % i], capture_output=True, text=True,
                              check=True)
        rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    print("| run | total [s] | of which fit [s] | divergences | R-hat max | ESS bulk min | "
          "leapfrog steps per draw |")
    print("|---|---|---|---|---|---|---|")
    for i, r in enumerate(rows):
        print(f"| {i} | {r['total_s']:.1f} | {r['fit_s']:.1f} | {r['divergences']} | "
              f"{r['rhat_max']:.3f} | {r['ess_bulk_min']:.0f} | {r['mean_leapfrog']:.1f} |")
    print(f"\nmedian total: {statistics.median(r['total_s'] for r in rows):.1f} s")


if __name__ == "__main__":
    main()
