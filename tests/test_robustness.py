"""Robustness: stroke reversal (V_T -> 0), extreme angles, no NaN, no warnings."""

import warnings

import numpy as np
import pytest
from conftest import make_case

from ubet import CoefficientError, Coefficients, FourierSeries, Kinematics, forces, simulate


def _finite(ds):
    for name, var in ds.data_vars.items():
        assert np.all(np.isfinite(var.values)), name


def test_reversal_is_finite_and_silent():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = simulate(make_case(n_time=400))
    _finite(ds)
    # t = 0 and t = T/2 are exact reversals of psi = A cos: V_T = 0 there
    assert float(ds.dpsi[0]) == 0.0
    trans = ds.sel(component="translational", time=ds.time[0])
    assert float(trans.L) == 0.0 and float(trans.D) == 0.0


@pytest.mark.parametrize("theta_r_deg", [0.0, 1.0, 45.0, 90.0, 135.0, 179.0, 180.0])
def test_extreme_fixed_pitch(theta_r_deg):
    kin = Kinematics(
        FourierSeries.from_degrees(0.0, [0.0], [80.0]),
        (0.5,),
        (FourierSeries.from_degrees(theta_r_deg, [], []),),
        root_rotation=np.radians(theta_r_deg),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = simulate(make_case(kin, n_time=200, n_span=30))
    _finite(ds)


def test_large_pitch_amplitude_and_twist():
    kin = Kinematics(
        FourierSeries.from_degrees(0.0, [5.0], [85.0]),
        (0.3, 0.6, 0.9),
        tuple(
            FourierSeries.from_degrees(90.0, [a], [b])
            for a, b in ((80.0, 5.0), (85.0, -10.0), (89.0, 20.0))
        ),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = simulate(make_case(kin, n_time=300, n_span=50))
    _finite(ds)


def test_induced_angle_over_the_whole_angle_range():
    theta = np.radians(np.linspace(-30.0, 210.0, 241))[None, :]
    k = np.logspace(-4, 3, 15)[:, None]
    phi = forces.induced_angle(theta + 0 * k, k, Coefficients())
    assert np.all(np.isfinite(phi)) and np.all(np.abs(phi) < np.pi / 2)
    g, _ = forces._induced_residual(phi, theta, k, *Coefficients().lift_drag_params())
    assert np.max(np.abs(g)) < 1e-12


def test_negative_drag_is_a_clear_error():
    with pytest.raises(CoefficientError, match="C_D"):
        simulate(make_case(cd0=0.5, cd1=1.55))


@pytest.mark.parametrize("name", ["cl0", "cd1", "cm_a", "c_rot", "x_cp_rotational"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_coefficient(name, value):
    with pytest.raises(CoefficientError, match=f"coefficient {name} must be finite"):
        Coefficients(**{name: value})


def test_coefficient_ranges_and_names():
    with pytest.raises(CoefficientError, match=r"\[0, 1\]"):
        Coefficients(x_cp_added_mass=1.5)
    with pytest.raises(CoefficientError, match=">= 0"):
        Coefficients(added_mass_factor=-1.0)
    with pytest.raises(CoefficientError, match="Did you mean 'cl0'"):
        Coefficients().replace(cl_0=0.3)
