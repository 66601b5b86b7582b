"""Cases for calibration: the forward model of a case as a function of the coefficients, on the
time grid of its reference data, with the induced velocity off (see :mod:`calib.model`)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ubet import simulate
from ubet.rigid import prepare_rigid, rigid_channel, rigid_loads
from ubet.simulate import prepare_hover

from .model import CalibrationCase, CalibrationError

__all__ = [
    "RIGID_CHANNELS",
    "HOVER_CHANNELS",
    "rigid_run",
    "hover_run",
    "synthetic_case",
    "model_unit",
]

#: channels of a rigid-wing case: global-frame force, moment about the pivot, feather moment,
#: aerodynamic power
RIGID_CHANNELS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "M_xi", "P")
#: channels of a hover (paper) case: Eqs. (18)-(20) and section 3.2, dimensional or normalised
HOVER_CHANNELS = (
    "L",
    "D",
    "M_f",
    "Y",
    "Z",
    "M",
    "L_plus",
    "D_plus",
    "M_f_plus",
    "Y_plus",
    "Z_plus",
    "M_plus",
)


def model_unit(channel: str) -> str:
    """The SI unit of a dimensional model channel (hover or rigid-wing), '-' if normalised."""
    if channel.endswith("_plus"):
        return "-"
    if channel == "P":
        return "W"
    return "N m" if channel[0] == "M" else "N"


def rigid_run(
    motion, wing, frequency, density, t, n_span=40, channels=RIGID_CHANNELS, viscosity=None
):
    """``run(Coefficients) -> {channel: (n_t,)}`` for a rigid wing at times ``t``: the
    channels of :func:`ubet.rigid.simulate_rigid`'s total loads (induced velocity off), its
    kinematics prepared once here (:func:`ubet.rigid.prepare_rigid`); ``viscosity`` [m^2/s]
    the fluid's, for the skin friction (None: not known)."""
    bad = [c for c in channels if c not in RIGID_CHANNELS]
    if bad:
        raise CalibrationError(
            f"unknown rigid-wing channel(s) {', '.join(bad)}; valid: {', '.join(RIGID_CHANNELS)}"
        )

    # the kinematics once for every coefficient set; the loads as arrays, no Dataset
    sections = prepare_rigid(motion, wing, frequency, t=t, n_span=n_span, viscosity=viscosity)

    def run(co):
        loads = rigid_loads(sections, density, co, induced_velocity=False)
        return {ch: rigid_channel(loads, ch) for ch in channels}

    return run


def hover_run(case, channels=("L", "D", "M_f")):
    """``run(Coefficients) -> {channel: (n_t,)}`` for a paper-style hover case (induced
    velocity off)."""
    bad = [c for c in channels if c not in HOVER_CHANNELS]
    if bad:
        raise CalibrationError(
            f"unknown hover channel(s) {', '.join(bad)}; valid: {', '.join(HOVER_CHANNELS)}"
        )
    base = dataclasses.replace(case, induced_velocity=False)
    # the kinematics once for every coefficient set (ubet.simulate.prepare_hover)
    sections = prepare_hover(base)

    def run(co):
        ds = simulate(dataclasses.replace(base, coefficients=co), sections=sections)
        return {ch: ds[ch].sel(component="total").values for ch in channels}

    return run


def synthetic_case(name, run, t, truth, family, sigma_frac, rho, rng, units=None, terms=()):
    """Data simulated from known coefficient values ``truth`` (a dict of the model's
    parameters) with AR(1) noise of sd ``sigma_frac`` times each channel's sd; ``terms`` the
    library terms of the model (default: the paper's terms only)."""
    from .model import mean_model, unit_responses

    responses = unit_responses(run, family, terms)
    mu = mean_model(responses, truth, family)
    from .likelihood import simulate

    observed = {
        ch: m
        + simulate(
            "ar1",
            {"sigma": [sigma_frac * float(np.std(m))], "rho": [rho]},
            np.arange(m.size) / m.size,
            rng,
        )[0]
        for ch, m in mu.items()
    }
    case = CalibrationCase(
        name,
        np.asarray(t, float),
        observed,
        dict(units or {}),
        responses,
        run,
        {
            "synthetic": True,
            "truth": truth,
            "sigma_frac": sigma_frac,
            "rho": rho,
            "terms": list(terms),
        },
    )
    return case
