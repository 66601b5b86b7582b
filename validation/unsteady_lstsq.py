"""Issue 8: does a lag of the quasi-steady terms (unsteady aerodynamics: circulation that grows
after a change of motion, as in Wagner's indicial response) lower the residual, and does the gain
hold on data the fit did not see? Plain least squares of the default term library (flexible
curves, no priors, each channel scaled by its RMS), on the metric definitions of
validation/accuracy.py, fitted on the housefly's wingbeat 1 and the bumblebee's wingbeat 2 and
scored there and on the other wingbeat (the housefly's wingbeat 0 is the start from rest: the
one held-out wingbeat whose flow differs from the fitted one).

Each unit response gets a causal first-order lag ``y' = (x - y) / tau`` started from zero at
t = 0 (the runs start from rest), evaluated on the wingbeats 0..fitted joined. Two designs:

* ``per-term``: every term a free weight on its lagged copy as well (twice the columns): the
  most a linear first-order response can give, physical or not;
* ``reversal``: a free lagged copy of the terms that peak at the stroke reversals only
  (rotational force and drag, the added-mass terms: six more columns);
* ``grouped``: the circulatory terms delayed by a fraction ``a`` (Wagner-like: ``(1 - a) x + a
  lag(x)``), ``a_t`` for the translational force (the curves' terms and the skin friction) and
  ``a_r`` for the rotational ones (rotational force and drag); the added mass (a potential-flow
  force, instantaneous) not delayed; the same number of columns as the library;
* ``fractions``: each reversal term delayed by its own fraction a in [0, 1] (a physical delay,
  the weight of the term shared by its prompt and delayed parts): fitted per insect by bounded
  least squares (the fractions printed), or fixed at :data:`SHARED`, the rounded fractions both
  insects' fits give at tau = 0.03 T (then no parameter more than the library).

    python validation/unsteady_lstsq.py [--refdata ../shared/refdata]

Prints the NRMSE Fx / Fy / Fz per design, and the fitted weights of the reversal terms and
of their lagged copies. Deterministic; about 10 s. A study (VALIDATION.md section 7,
"Unsteady lags"); the fixed fractions it found are the forward model's delays since session 14
(section 7, "The delays in the model"), whose lag is periodic over the fitted wingbeat where
this one runs from rest at t = 0.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
from accuracy import CHANNELS, FIT, OTHER, case  # noqa: E402  (same folder)
from term_library_lstsq import columns  # noqa: E402

from calib.priors import LIBRARY_TERMS
from ubet.coefficients import DELAY_FIELDS, Coefficients
from ubet.io.refcases import DEFAULT_REFDATA
from ubet.io.scores import metrics

TERMS = tuple(LIBRARY_TERMS)
N = 200  # samples per wingbeat


def lag(x, tau):
    """The causal first-order lag of samples ``x`` (spacing 1/N wingbeats) from rest: the exact
    discretisation of y' = (x - y) / tau for x held over each step."""
    decay = np.exp(-1.0 / (N * tau))
    y, state = np.empty_like(x), 0.0
    for i, v in enumerate(x):
        state = decay * state + (1.0 - decay) * v
        y[i] = state
    return y


def translational(name):
    return name.startswith(("cl_", "cd_")) or name == "skin_friction"


def rotational(name):
    return name in ("rotational", "rotational_drag")


def load(insect, refdata):
    """The calibration cases of wingbeats 0..fitted, the term names and their unit responses
    joined over those wingbeats ``{term: {channel: (n_wingbeats * N,)}}``."""
    cases = [case(insect, k, refdata, "fourier", TERMS) for k in range(FIT[insect] + 1)]
    names, _ = columns(cases[0], "fourier", TERMS)
    per = [columns(c, "fourier", TERMS)[1] for c in cases]
    joined = {n: {ch: np.concatenate([p[n][ch] for p in per]) for ch in CHANNELS} for n in names}
    return cases, names, joined


REVERSAL = (
    "rotational",
    "rotational_drag",
    "added_mass",
    "added_mass_pitch",
    "added_mass_tangential",
    "added_mass_pitch_chordwise",
)


#: delay fractions of the reversal terms that both insects' bounded fits give at tau = 0.03 T
#: (rounded; the other reversal terms 0): since session 14 the forward model's defaults
#: (:data:`ubet.coefficients.DELAY_FIELDS`), read from there
SHARED = {term: getattr(Coefficients(), field) for field, term in DELAY_FIELDS.items()}


def design(names, joined, kind, tau, a_t=0.0, a_r=0.0, fractions=None):
    """Columns ``{label: {channel: joined samples}}`` of one design (``kind`` "per-term",
    "reversal", "grouped" or "fractions", the last with ``fractions`` {term: a}, as in the
    module's docstring)."""
    out = {}
    for n in names:
        if kind == "fractions":
            a = fractions.get(n, 0.0)
            out[n] = {
                ch: (1 - a) * joined[n][ch] + a * lag(joined[n][ch], tau) if a else joined[n][ch]
                for ch in CHANNELS
            }
            continue
        if kind in ("per-term", "reversal"):
            out[n] = joined[n]
            if kind == "per-term" or n in REVERSAL:
                out[n + "~"] = {ch: lag(joined[n][ch], tau) for ch in CHANNELS}
            continue
        a = a_t if translational(n) else a_r if rotational(n) else 0.0
        out[n] = {
            ch: joined[n][ch] if a == 0.0 else (1 - a) * joined[n][ch] + a * lag(joined[n][ch], tau)
            for ch in CHANNELS
        }
    return out


def fit_and_score(cases, cols, insect, weights=None):
    """Least squares on the fitted wingbeat; NRMSE (fitted, other) each (3,). ``weights``: a
    dict that receives the fitted weight of each column."""
    k = FIT[insect]
    window = slice(k * N, (k + 1) * N)
    obs = cases[k].observed
    rms = {ch: np.sqrt(np.mean(obs[ch] ** 2)) for ch in CHANNELS}
    keys = list(cols)
    A = np.concatenate(
        [np.stack([cols[c][ch][window] for c in keys], 1) / rms[ch] for ch in CHANNELS]
    )
    b = np.concatenate([obs[ch] / rms[ch] for ch in CHANNELS])
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    if weights is not None:
        weights.update(zip(keys, x.tolist()))
    out = []
    for j in (k, OTHER[insect]):
        w = slice(j * N, (j + 1) * N)
        mu = {ch: sum(xi * cols[c][ch][w] for c, xi in zip(keys, x)) for ch in CHANNELS}
        m = metrics(mu, cases[j].observed)
        out.append(np.array([m[ch]["nrmse"] for ch in CHANNELS]))
    return out


def fit_fractions(cases, names, joined, insect, tau):
    """Bounded least squares of the library with each reversal term delayed by its own fraction
    in [0, 1] (starts 0, 0.2, 0.5, 0.8; the best kept): (NRMSE fitted, other), {term: a}."""
    from scipy.optimize import least_squares

    k = FIT[insect]
    window = slice(k * N, (k + 1) * N)
    obs = cases[k].observed
    rms = {ch: np.sqrt(np.mean(obs[ch] ** 2)) for ch in CHANNELS}
    rev = [n for n in names if n in REVERSAL]
    lagged = {n: {ch: lag(joined[n][ch], tau) for ch in CHANNELS} for n in rev}

    def model(x, w):
        a = dict(zip(rev, x[len(names) :]))
        return {
            ch: sum(
                xi * ((1 - a[n]) * joined[n][ch][w] + a[n] * lagged[n][ch][w])
                if n in a
                else xi * joined[n][ch][w]
                for n, xi in zip(names, x)
            )
            for ch in CHANNELS
        }

    def residual(x):
        mu = model(x, window)
        return np.concatenate([(mu[ch] - obs[ch]) / rms[ch] for ch in CHANNELS])

    A = np.concatenate(
        [np.stack([joined[n][ch][window] for n in names], 1) / rms[ch] for ch in CHANNELS]
    )
    b = np.concatenate([obs[ch] / rms[ch] for ch in CHANNELS])
    direct = np.linalg.lstsq(A, b, rcond=None)[0]
    lo = np.r_[np.full(len(names), -np.inf), np.zeros(len(rev))]
    hi = np.r_[np.full(len(names), np.inf), np.ones(len(rev))]
    best = min(
        (
            least_squares(residual, np.r_[direct, np.full(len(rev), a0)], bounds=(lo, hi))
            for a0 in (0.0, 0.2, 0.5, 0.8)
        ),
        key=lambda r: r.cost,
    )
    scores = []
    for j in (k, OTHER[insect]):
        m = metrics(model(best.x, slice(j * N, (j + 1) * N)), cases[j].observed)
        scores.append(np.array([m[ch]["nrmse"] for ch in CHANNELS]))
    return scores, dict(zip(rev, best.x[len(names) :].tolist()))


def fmt(v):
    return " / ".join(f"{x:.3f}" for x in v)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    args = parser.parse_args()
    data = {i: load(i, args.refdata) for i in FIT}
    print("| design | tau [T] | housefly wb1 | housefly wb0 | bumblebee wb2 | bumblebee wb1 |")
    print("|---|---|---|---|---|---|")

    weights = {}

    def row(label, kind, tau, **kw):
        cells = []
        for insect, (cases, names, joined) in data.items():
            cols = design(names, joined, kind, tau, **kw)
            w = weights.setdefault((kind, tau, insect), {})
            cells += [fmt(v) for v in fit_and_score(cases, cols, insect, w)]
        print(f"| {label} | {tau if tau else '-'} | " + " | ".join(cells) + " |")

    row("library as it is", "grouped", 0.0)
    for kind, label in (
        ("per-term", "a free lagged copy of every term"),
        ("reversal", "a free lagged copy of the reversal terms"),
    ):
        for tau in (0.01, 0.03, 0.05, 0.1):
            row(label, kind, tau)
    for tau, (a_t, a_r) in itertools.product(
        (0.02, 0.05), ((0.25, 0.0), (0.0, 0.25), (0.25, 0.25), (0.5, 0.5))
    ):
        row(f"Wagner-like: a_t = {a_t}, a_r = {a_r}", "grouped", tau, a_t=a_t, a_r=a_r)
    found = {}
    for tau in (0.01, 0.03, 0.05):
        cells = []
        for insect, (cases, names, joined) in data.items():
            scores, found[(tau, insect)] = fit_fractions(cases, names, joined, insect, tau)
            cells += [fmt(v) for v in scores]
        print(
            f"| delay fractions in [0, 1], fitted per insect | {tau} | " + " | ".join(cells) + " |"
        )
    for tau in (0.02, 0.03, 0.05):
        row(
            "delay fractions fixed, both insects alike (SHARED)", "fractions", tau, fractions=SHARED
        )
    print("\nweights of the reversal terms (direct, lagged), tau = 0.03 T:")
    for insect in data:
        w = weights[("reversal", 0.03, insect)]
        print(f"  {insect}: " + ", ".join(f"{n} {w[n]:+.2f} {w[n + '~']:+.2f}" for n in REVERSAL))
    print("\nfitted delay fractions of the reversal terms:")
    for (tau, insect), a in found.items():
        print(f"  tau {tau} {insect}: " + ", ".join(f"{n} {v:.2f}" for n, v in a.items()))


if __name__ == "__main__":
    main()
