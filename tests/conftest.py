"""Shared fixtures: small cases built in code, and the bundled paper cases."""

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from ubet import Case, Conditions, Discretisation, FourierSeries, Kinematics, WingGeometry
from ubet.paper import DEFAULT_DATA
from ubet.simulate import AIR_VISCOSITY

ROOT = Path(__file__).resolve().parents[1]
# the numpyro sampler's JAX compilation cache (calib.compat) in a temporary folder of this test
# process, not the user's ~/.cache (tests that check the folder's choice set their own)
os.environ.setdefault("UBET_JAX_CACHE_DIR", tempfile.mkdtemp(prefix="ubet-test-jax-"))
PAPER_DATA = DEFAULT_DATA  # the package data (ubet/data/paper_kubeetle)
REFDATA = ROOT.parent / "shared" / "refdata"


def rectangle(span=0.05, chord=0.015, x_f=0.0):
    return WingGeometry(span, (0.0, 1.0), (chord, chord), x_f)


def quarter_ellipse(span=0.06, c0=0.028, n=41):
    x = np.sin(0.5 * np.pi * np.linspace(0, 1, n))
    return WingGeometry(span, x, c0 * np.sqrt(np.clip(1 - x**2, 0, None)))


def symmetric_kinematics(amplitude_deg=50.0, pitch_deg=(24.0, 30.0, 36.0), harmonic3=4.0):
    """psi = A cos(2 pi t f) (downstroke first), theta_r = 90 + d sin + h sin(3.), so that the
    upstroke mirrors the downstroke exactly: theta_r(t + T/2) = 180 deg - theta_r(t)."""
    psi = FourierSeries.from_degrees(0.0, [0.0], [amplitude_deg])
    rot = tuple(
        FourierSeries.from_degrees(90.0, [d, 0.0, harmonic3], [0.0, 0.0, 0.0]) for d in pitch_deg
    )
    return Kinematics(psi, (0.25, 0.5, 0.75), rot)


#: the time grid of the synthetic calibration tests: one wingbeat at 38.5 Hz, 120 samples
HOVER_T = np.arange(120) / (120 * 38.5)


def symmetric_hover_run(channels=("Fx", "Fz", "M_xi"), t=HOVER_T):
    """The rigid-wing forward model (``calib.data.rigid_run``) of the synthetic calibration
    tests: :func:`symmetric_kinematics` in hover on a :func:`quarter_ellipse`, 38.5 Hz, air
    (its viscosity too, for the skin friction), 20 span elements."""
    from calib.data import rigid_run
    from ubet.rigid import HoverMotion

    return rigid_run(
        HoverMotion(symmetric_kinematics()),
        quarter_ellipse(),
        38.5,
        1.225,
        t,
        n_span=20,
        channels=channels,
        viscosity=AIR_VISCOSITY,
    )


def make_case(
    kinematics=None,
    wing=None,
    frequency=38.5,
    density=1.225,
    cg=(0.0, -0.0072),
    n_time=200,
    n_span=40,
    **coefficients,
):
    from ubet import Coefficients

    return Case(
        kinematics or symmetric_kinematics(),
        wing or quarter_ellipse(),
        Conditions(frequency, density, *cg),
        Coefficients(**coefficients),
        Discretisation(n_time, n_span),
        name="test",
    )


@pytest.fixture
def case():
    return make_case()


#: a calibration configuration whose [[case]] files do not exist: an error about them means that
#: a check of the [calibration] values came too late
CALIBRATION_CONFIG = """
[calibration]
family = "fourier"
draws = 10
tune = 10
chains = 2
cores = 1

[[case]]
name = "mine"
case_file = "does_not_exist.toml"
data = "does_not_exist.csv"
channels = ["L"]
"""


#: Dickinson-family parameter values of the synthetic calibration tests
DICKINSON_PARAMS = dict(
    lift_scale=1.2,
    lift_offset=0.1,
    drag_scale=0.9,
    drag_offset=-0.05,
    cm_a=1.3,
    cm_b=1.1,
    rot_scale=1.1,
    rot_omega=0.0,
    added_mass_factor=0.8,
    x_cp_translational=0.25,
    x_cp_rotational=0.45,
    x_cp_added_mass=0.55,
)


def scipy_prior(p):
    """The scipy.stats distribution of a :class:`calib.priors.Prior`."""
    from scipy import stats

    q = p.params
    if p.dist == "normal":
        return stats.norm(q["mu"], q["sigma"])
    if p.dist == "truncated_normal":
        a, b = (q["lower"] - q["mu"]) / q["sigma"], (q["upper"] - q["mu"]) / q["sigma"]
        return stats.truncnorm(a, b, loc=q["mu"], scale=q["sigma"])
    if p.dist == "lognormal":
        return stats.lognorm(q["sigma"], scale=np.exp(q["mu"]))
    if p.dist == "halfnormal":
        return stats.halfnorm(scale=q["sigma"])
    if p.dist == "beta":
        return stats.beta(q["alpha"], q["beta"])
    if p.dist == "uniform":
        return stats.uniform(q["lower"], q["upper"] - q["lower"])
    raise AssertionError(p.dist)
