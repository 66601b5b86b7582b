"""The start from rest (issue 8): a CFD run sets the wing moving at full speed at t = 0, and
the added-mass force then holds the impulse of the wing's velocities at that instant
(:func:`ubet.sections.started_from_rest`). Least squares of the default term library
(flexible curves, C_D >= 0 on 0..90 deg: ``downwash_lstsq.fit``) on each run's fitted
wingbeat, which the start does not reach, then:

- the impulse over [0, 0.02] T the model predicts with the fitted added-mass factors
  (the model with the start minus the model without, 800 samples in wingbeat 0), against the
  CFD's excess over the model without it (the logs, linearly interpolated, on the same grid);
- wingbeat 0 on the metric grid of validation/accuracy.py (200 mid-points): NRMSE Fx / Fy /
  Fz and cycle-mean errors without the start impulse and with it over ``start_duration``
  0.005, 0.01 (the default) and 0.02 wingbeats;
- fitted on wingbeat 0 instead (a run of one wingbeat), with and without the start impulse,
  scored there and on the later wingbeat.

    PYTHONPATH=. python validation/start_impulse.py [--refdata ../shared/refdata]

Deterministic (no sampling), about a minute.
"""

from __future__ import annotations

import argparse

import numpy as np
from accuracy import BUILD, CHANNELS, FIT, case  # noqa: E402  (same folder)
from downwash_lstsq import SKIP, fit

from calib.model import terms_for
from calib.priors import LIBRARY_TERMS
from ubet.io.refcases import DEFAULT_REFDATA
from ubet.io.scores import metrics
from ubet.sections import START_DURATION

DURATIONS = (0.0, 0.005, START_DURATION, 0.02)
WINDOW = 0.02  # wingbeats after the start over which the impulses are compared


def model_of(c, names, x):
    return {ch: sum(xi * c.responses[n][0][ch] for n, xi in zip(names, x)) for ch in CHANNELS}


def score(c, names, x):
    m = metrics(model_of(c, names, x), c.observed)
    return " / ".join(f"{m[ch]['nrmse']:.3f}" for ch in CHANNELS)


def wingbeat0(insect, refdata, start_duration=START_DURATION, **options):
    """Wingbeat 0 of a run as a calibration case, the start impulse over ``start_duration``."""
    run_options = {"start_duration": start_duration, **options}
    return case(insect, 0, refdata, "fourier", tuple(LIBRARY_TERMS), run_options=run_options)


def impulses(insect, refdata, names, x):
    """(predicted, CFD excess) impulse over [0, WINDOW] in Fx, Fy, Fz."""
    fine = {"n_time": 800}  # mid-points from 0.000625: the housefly logs begin at 0.00051
    with_start = wingbeat0(insect, refdata, **fine)
    without = wingbeat0(insect, refdata, 0, **fine)
    a, b = model_of(with_start, names, x), model_of(without, names, x)
    t = with_start.t
    k = t <= WINDOW
    pred = [np.trapezoid((a[ch] - b[ch])[k], t[k]) for ch in CHANNELS]
    cfd = [np.trapezoid((without.observed[ch] - b[ch])[k], t[k]) for ch in CHANNELS]
    return np.array(pred), np.array(cfd)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    args = parser.parse_args()
    names = [t.name for t in terms_for("fourier", tuple(LIBRARY_TERMS)) if t.name not in SKIP]
    rows, fits = [], []
    for insect in BUILD:
        fitted = case(insect, FIT[insect], args.refdata, "fourier", tuple(LIBRARY_TERMS))
        x = fit([fitted], names)
        w = dict(zip(names, x))
        pred, cfd = impulses(insect, args.refdata, names, x)
        print(
            f"{insect} (fitted on wingbeat {FIT[insect]}: added_mass {w['added_mass']:.3f}, "
            f"added_mass_pitch {w['added_mass_pitch']:.3f}, added_mass_tangential "
            f"{w['added_mass_tangential']:.3f}): impulse over [0, {WINDOW:g}] T, Fx / Fy / Fz: "
            f"model {' / '.join(f'{v:+.4f}' for v in pred)}, CFD excess "
            f"{' / '.join(f'{v:+.4f}' for v in cfd)}"
        )
        for d in DURATIONS:
            c0 = wingbeat0(insect, args.refdata, d)
            m = metrics(model_of(c0, names, x), c0.observed)
            rows.append(
                (
                    insect,
                    "none" if d == 0 else f"{d:g} T",
                    score(c0, names, x),
                    " / ".join(f"{100 * m[ch]['mean_error_rel']:+.1f}%" for ch in CHANNELS),
                )
            )
        # a run of one wingbeat: fitted on wingbeat 0, scored on the later one
        for d in (0.0, START_DURATION):
            c0 = wingbeat0(insect, args.refdata, d)
            x0 = fit([c0], names)
            fits.append(
                (
                    insect,
                    "none" if d == 0 else f"{d:g} T",
                    score(c0, names, x0),
                    f"wb{FIT[insect]} " + score(fitted, names, x0),
                )
            )
    print("\nFitted on wingbeat 0 (a run of one wingbeat), NRMSE Fx / Fy / Fz:\n")
    print("| run | start impulse over | wingbeat 0 (fitted) | the later wingbeat |")
    print("|---|---|---|---|")
    for r in fits:
        print("| " + " | ".join(r) + " |")
    print("\n| run, wingbeat 0 | start impulse over | NRMSE Fx / Fy / Fz | cycle-mean error |")
    print("|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
