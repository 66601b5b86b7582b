"""The public reference cases of ``../shared/refdata`` set up for UBET: kinematics, wing,
reference channels on a model time grid, and the model of the same channels as a function of
the coefficients. Used by the validation script and by calibration.

Cases (refdata README sections): 1a bumblebee (WABBIT, forward flight), 1b housefly (WABBIT,
single wing), 2 robotic fly (measured, hover), 3 two-dimensional flapping plate (Re 75).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import forces
from ..coefficients import Coefficients
from ..frames import stroke_sign
from ..geometry import WingGeometry
from ..kinematics import FourierSeries, Kinematics
from ..sections import add
from ..simulate import (
    AIR_VISCOSITY,
    COMPONENTS,
    Case,
    Conditions,
    Discretisation,
    section_loads,
    simulate,
)
from .reference import read_flapping_plate, read_robofly_csv
from .runs import DEFAULT_REFDATA, ReferenceCase, reference_run

__all__ = [
    "DEFAULT_REFDATA",
    "ReferenceCase",
    "bumblebee",
    "housefly",
    "robofly",
    "flapping_plate",
    "ALL",
]

QSM = "adaptive-cfd__QSM-insects"


def bumblebee(refdata=DEFAULT_REFDATA, **options):
    """Refdata 1a: WABBIT bumblebee, tethered forward flight; the last full wingbeat (the
    ``bumblebee`` row of ``reference_runs.toml``; ``options`` as :func:`ubet.io.runs.run_case`)."""
    return reference_run("bumblebee", refdata, **options)


def housefly(refdata=DEFAULT_REFDATA, **options):
    """Refdata 1b: WABBIT housefly single wing, driven by the logged angles (the ``housefly``
    row of ``reference_runs.toml``)."""
    return reference_run("housefly", refdata, **options)


# Muijres et al. 2014 steady wingbeat, Ke et al.'s Fourier fits (refdata README F.1)
_ROBOFLY_STROKE = (3.9008, [4.2642, -2.9492, 0.3639, 0.2098], [65.0445, 3.5806, 0.1319, 0.7844])
_ROBOFLY_ROT = (
    4.2936,
    [59.6529, 1.6095, 9.8057, 5.8064, -2.8749, 0.6686, -0.6137, -1.0007],
    [1.8536, 5.1852, -8.4569, 3.9562, -3.0337, -2.8771, 0.8649, 0.0771],
)
_ROBOFLY_T0 = 0.0052824335  # s, time origin of the kinematics relative to the force data


def robofly(refdata=DEFAULT_REFDATA, n_time=400, n_span=60):
    """Refdata 2: measured robotic-fly forces (both wings, body weights) of Muijres et al. 2014
    against the hover model on Ke et al.'s kinematics fits and planform."""
    path = (
        Path(refdata)
        / ("xijunke__Conceptual-design-and-application-of-insect-bioinspired-FWMAV")
        / "aeroforce_for_steady_wingbeat_sheet1.csv"
    )
    data = read_robofly_csv(path)
    f = data.frequency
    # stroke phi -> the paper's psi; rotation psi_rot with AoA = 90 deg - psi_rot sign(phi'),
    # i.e. theta_r = 90 deg - psi_rot on both half strokes (the paper's Eq. for theta)
    a0, a, b = _ROBOFLY_STROKE
    shift = 2 * np.pi * f * _ROBOFLY_T0
    psi = _shifted(a0, a, b, shift)
    r0, ra, rb = _ROBOFLY_ROT
    rot = _shifted(90.0 + r0, ra, rb, shift)  # theta_r = 90 + [..] since psi_rot = -[..]
    kin = Kinematics(psi, (1.0,), (rot,), root_rotation=None)  # rigid, untwisted wing
    wing = _fruitfly_wing()
    case = Case(
        kin,
        wing,
        Conditions(f, viscosity=AIR_VISCOSITY),  # fly scale in air, as the data are given
        Coefficients(),
        Discretisation(n_time, n_span),
        name="robofly",
    )
    t = np.arange(n_time) / (n_time * f)
    ref = data.resample(t, method="cubic", periodic=True)
    weight = 1.8e-6 * 9.81

    def model(co, induced_velocity=None):
        iv = True if induced_velocity is None else induced_velocity
        ds = simulate(
            dataclasses.replace(case, coefficients=co, induced_velocity=iv), engine="numpy"
        ).sel(component="total")
        return {"F_vertical": 2.0 * ds.Z.values / weight}

    reference = {"F_vertical": -ref.channel("Fz")}
    notes = (
        "two wings (the data are probably both wings; lateral forces cancel)",
        "vertical force = -Fz of the file (the source code negates Fz; its mean is about "
        "-1 body weight); the horizontal channels are not compared: their frame and sign "
        "are undocumented",
        "kinematics: Ke et al.'s Fourier fits, time origin t0 = 5.2824 ms, no deviation, "
        "no twist, horizontal stroke plane; hover with the induced velocity of Eq. (1)",
        "wing: R = 3.004 mm from a root offset of 0.3289 mm, Ke et al.'s chord "
        "polynomial, feather axis at 0.3567 c",
    )
    return ReferenceCase(
        "robofly",
        t,
        t * f,
        reference,
        {"F_vertical": "m_body g"},
        model,
        notes,
        {"source": str(path), **dict(data.provenance)},
        # the hover case (literature coefficients, induced velocity on) and what the forces
        # are per: both wings, over the body weight m g [N]
        {"case": case, "wings": 2, "weight": weight, "viscosity": AIR_VISCOSITY},
    )


def _shifted(a0, a, b, phase):
    """Degrees series a0 + sum a_i sin(i w t) + b_i cos(i w t) evaluated at t + t0."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    i = np.arange(1, a.size + 1)
    c, s = np.cos(i * phase), np.sin(i * phase)
    return FourierSeries.from_degrees(a0, a * c - b * s, b * c + a * s)


def _fruitfly_wing(n=41):
    x_root, length = 0.3289e-3, 3.004e-3
    span = x_root + length
    rh = np.linspace(0.0, 1.0, n)
    poly = [-40.83, 87.2, -59.43, 11.86, -3.754, 4.938, -5.782e-5]
    c = np.clip(np.polyval(poly, rh), 0.0, None) * 0.8854e-3
    c[-1] = 0.0
    r = (x_root + rh * length) / span
    r_over_R = np.r_[0.0, r]
    chord = np.r_[0.0, c]
    chord[1] = 0.0
    return WingGeometry(span, r_over_R, chord, 0.356737 * chord)


def flapping_plate(refdata=DEFAULT_REFDATA, source="EXP", n_time=400, cycle=3):
    """Refdata 3: the 2D hovering plate of Wang, Birch & Dickinson 2004 (Re 75), per unit span.

    x(t) = 1.4 c cos(2 pi f t), chord angle alpha(t) = pi/2 + pi/4 sin(2 pi f t), c = 1,
    f = 0.25; the section model is :func:`ubet.simulate.section_loads` with the 2D motion
    (V_T = |x'|, theta_r = alpha, a_n = x'' sin(theta_r) + (c/2) theta_r'', no induced flow),
    normalised like the data: C_L = L / (rho/2 U_max^2 c 1.2), C_D = D / (... 1.4)."""
    folder = Path(refdata) / "barbagroup__petibm-examples"
    cl = read_flapping_plate(folder / f"CL_{source}.dat", drop_unordered=True)
    cd = read_flapping_plate(folder / f"CD_{source}.dat", drop_unordered=True)
    f, c, amp = 0.25, 1.0, 1.4
    t = (cycle + np.arange(n_time) / n_time) / f
    w = 2 * np.pi * f
    x = amp * np.cos(w * t)
    dx, ddx = -amp * w * np.sin(w * t), -amp * w**2 * np.cos(w * t)
    th = np.pi / 2 + np.pi / 4 * np.sin(w * t)
    dth, ddth = np.pi / 4 * w * np.cos(w * t), -np.pi / 4 * w**2 * np.sin(w * t)
    u_max = w * amp
    nu = u_max * c / 75.0  # the experiment's Re = U_max c / nu = 75
    stroke = stroke_sign(dx, ddx)
    del x

    def model(co, induced_velocity=None):
        sin_r, cos_r = np.sin(th), np.cos(th)
        theta = forces.geometric_aoa(th, stroke)
        a_n = forces.added_mass_acceleration(1.0, c, 0.0, 0.0 * dx, ddx, sin_r, cos_r, ddth)
        out = section_loads(
            theta, sin_r, cos_r, stroke, np.abs(dx), dth, a_n, None, c, 0.0, 1.0, co
        )
        # skin friction on the plate's velocity along its chord d = -(cos e_eta + sin e_zeta),
        # the plate moving at x' along the fixed e_eta
        tension, _ = forces.skin_friction(-cos_r * dx, 0.0 * dx, c, 1.0, nu, co)
        f_zeta, f_eta = forces.along_chord(tension, sin_r, cos_r)
        fz = fe = None  # a term whose coefficients are exactly 0.0 is None (skipped)
        for k in COMPONENTS:
            fz, fe = add(fz, out[k][0]), add(fe, out[k][1])
        fz, fe = add(fz, f_zeta), add(fe, f_eta)
        q = 0.5 * u_max**2 * c
        return {"C_L": fz / (q * 1.2), "C_D": -stroke * fe / (q * 1.4)}

    tt = t * f
    reference = {
        "C_L": np.interp(tt, cl.time, cl.channel("C_L")),
        "C_D": np.interp(tt, cd.time, cd.channel("C_D")),
    }
    notes = (
        "two-dimensional: the per-unit-span section model, no induced velocity",
        f"digitised {source} data, wingbeat {cycle}, linearly interpolated",
        "x(t) and alpha(t) from the repository's scripts (refdata README section 3)",
        f"viscosity nu = U_max c / 75 = {nu:.4g} (Re 75), for the skin friction",
    )
    return ReferenceCase(
        f"plate_{source}",
        t,
        tt - cycle,
        reference,
        {"C_L": "1", "C_D": "1"},
        model,
        notes,
        {"CL": dict(cl.provenance), "CD": dict(cd.provenance)},
        {"viscosity": nu},
    )


#: the bundled reference cases by name: each a reader (refdata folder, options) -> a case
ALL: dict[str, Callable[..., ReferenceCase]] = {
    "bumblebee": bumblebee,
    "housefly": housefly,
    "robofly": robofly,
    "plate_EXP": flapping_plate,
}
