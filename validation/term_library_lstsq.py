"""Which terms the WABBIT forces call for: plain least squares of the unit responses of each
term set (no priors, no noise model), on the metric definitions of validation/accuracy.py,
scored in-sample, on the other wingbeat of the same run and on the other insect's fitted
wingbeat (one insect's coefficients on the other wing, flow and Reynolds number).

    python validation/term_library_lstsq.py [--refdata ../shared/refdata]

Prints the Markdown table of VALIDATION.md section 7 (term library evidence); deterministic
(no sampling), so ``python validation/doctables.py --check term_library_lstsq`` regenerates
and compares it with the document (tests/test_documents.py, a slow test: about a minute).
"""

from __future__ import annotations

import argparse

import numpy as np
from accuracy import CHANNELS, FIT, OTHER, case  # noqa: E402  (same folder)

from calib.model import terms_for
from calib.priors import LIBRARY_TERMS
from ubet.io.refcases import DEFAULT_REFDATA
from ubet.io.scores import metrics

#: the sine-curve rows add the library's terms one at a time, in this order
ADDED = (
    ("+ added mass split (Whitney & Wood)", "added_mass_pitch"),
    ("+ rotational drag (Cai et al.)", "rotational_drag"),
    ("+ tangential added mass", "added_mass_tangential"),
    ("+ spanwise drag", "spanwise_drag"),
    ("+ chordwise added mass of pitching (Kirchhoff)", "added_mass_pitch_chordwise"),
    ("+ spanwise outflow", "spanwise_outflow"),
    ("+ skin friction (Blasius)", "skin_friction"),
)
SETS = {
    "paper's terms, sine curves": ("sine", ()),
    **{
        label: ("sine", tuple(term for _, term in ADDED[: i + 1]))
        for i, (label, _) in enumerate(ADDED)
    },
    "flexible curves, paper's terms": ("fourier", ()),
    "flexible curves + library without spanwise drag": (
        "fourier",
        ("added_mass_pitch", "rotational_drag", "added_mass_tangential", "skin_friction"),
    ),
    "flexible curves + library without chordwise added mass of pitching": (
        "fourier",
        (
            "added_mass_pitch",
            "rotational_drag",
            "added_mass_tangential",
            "spanwise_drag",
            "spanwise_outflow",
            "skin_friction",
        ),
    ),
    "flexible curves + library without spanwise outflow": (
        "fourier",
        (
            "added_mass_pitch",
            "rotational_drag",
            "added_mass_tangential",
            "spanwise_drag",
            "added_mass_pitch_chordwise",
            "skin_friction",
        ),
    ),
    "flexible curves + library without skin friction": (
        "fourier",
        tuple(t for t in LIBRARY_TERMS if t != "skin_friction"),
    ),
    "flexible curves + library (default)": ("fourier", tuple(LIBRARY_TERMS)),
}
SKIP = ("cm_a", "cm_b", "rotational_rate")  # no force (C_M) or fixed at 0 (rate-dependent)


def columns(c, family, terms):
    names = [t.name for t in terms_for(family, terms) if t.name not in SKIP]
    return names, {n: c.responses[n][0] for n in names}


def lstsq(c, cols, names):
    rms = {ch: np.sqrt(np.mean(c.observed[ch] ** 2)) for ch in CHANNELS}
    A = np.concatenate([np.stack([cols[n][ch] for n in names], 1) / rms[ch] for ch in CHANNELS])
    b = np.concatenate([c.observed[ch] / rms[ch] for ch in CHANNELS])
    return np.linalg.lstsq(A, b, rcond=None)[0]


def table(refdata=DEFAULT_REFDATA):
    """The Markdown table of VALIDATION.md section 7 (term library evidence)."""
    lines = [
        "| term set | housefly wb1 Fx / Fy / Fz | housefly wb0 | bumblebee wb2 | bumblebee wb1 "
        "| housefly's fit on bumblebee wb2 | bumblebee's fit on housefly wb1 |",
        "|---|---|---|---|---|---|---|",
    ]
    insects = ("housefly", "bumblebee")
    for label, (family, terms) in SETS.items():
        cells, cross = [], []
        fitted = {i: case(i, FIT[i], refdata, family, terms) for i in insects}
        for insect in insects:
            other = case(insect, OTHER[insect], refdata, family, terms)
            names, cols = columns(fitted[insect], family, terms)
            x = lstsq(fitted[insect], cols, names)
            target = fitted[insects[1 - insects.index(insect)]]
            for c, into in ((fitted[insect], cells), (other, cells), (target, cross)):
                _, cc = columns(c, family, terms)
                mu = {ch: sum(xi * cc[n][ch] for n, xi in zip(names, x)) for ch in CHANNELS}
                m = metrics(mu, c.observed)
                into.append(" / ".join(f"{m[ch]['nrmse']:.3f}" for ch in CHANNELS))
        lines.append(f"| {label} | " + " | ".join(cells + cross) + " |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refdata", default=str(DEFAULT_REFDATA))
    args = parser.parse_args()
    print(table(args.refdata))


if __name__ == "__main__":
    main()
