"""Invariants of the model: zero motion, scaling with density and frequency, added-mass mean,
mirror symmetry of a symmetric stroke, frames."""

import numpy as np
import pytest
from conftest import make_case, symmetric_kinematics

from ubet import FourierSeries, Kinematics, simulate

FORCES = ("F_zeta", "F_eta", "L", "D", "Y", "Z", "M_xi", "M_f", "M")


def test_zero_motion_gives_zero_force():
    still = Kinematics(
        FourierSeries.from_degrees(10.0, [0.0], [0.0]),
        (0.5,),
        (FourierSeries.from_degrees(70.0, [0.0], [0.0]),),
    )
    case = make_case(still)
    with pytest.raises(Exception, match="flapping amplitude is zero"):
        simulate(case)  # the normalisation is undefined: a clear error, not NaN
    # the dimensional model itself gives exactly zero loads
    from ubet.simulate import wing_loads

    el = case.wing.elements(20)
    t = np.arange(50) / (50 * 38.5)
    st = still.evaluate(t, 38.5, el.r / case.wing.span)
    loads = wing_loads(st, el, 1.0, 1.225, case.coefficients)
    for comp in loads.values():
        for value in comp.values():
            for arr in value if isinstance(value, tuple) else (value,):
                assert np.all(arr == 0.0)


def test_forces_scale_with_density():
    a = simulate(make_case(density=1.225))
    b = simulate(make_case(density=2.5))
    for name in FORCES:
        np.testing.assert_allclose(
            b[name].values, a[name].values * (2.5 / 1.225), rtol=1e-10, atol=1e-14
        )
    # normalised coefficients do not change
    np.testing.assert_allclose(b.L_plus.values, a.L_plus.values, rtol=1e-10, atol=1e-12)


def test_forces_scale_with_frequency_squared():
    a = simulate(make_case(frequency=20.0))
    b = simulate(make_case(frequency=60.0))
    for name in FORCES:
        np.testing.assert_allclose(b[name].values, a[name].values * 9.0, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(b.M_plus.values, a.M_plus.values, rtol=1e-9, atol=1e-12)


def test_added_mass_force_of_a_vertical_plate_averages_to_zero():
    """With theta_r = 90 deg fixed (no pitching), Eq. (6)-(9) reduce to -pi/4 rho c^2 r psi'' e_eta,
    a time derivative, whose cycle mean vanishes for any periodic psi.

    (With pitching, the paper's Eq. (7) is not a total derivative: its 3D term
    (c/2) psi'^2 cos(theta_r) sin(theta_r) has a non-zero mean, so no such invariant holds.)"""
    psi = FourierSeries.from_degrees(3.0, [10.0, 5.0, -2.0], [45.0, -4.0, 1.0])
    kin = Kinematics(psi, (0.5,), (FourierSeries.from_degrees(90.0, [0.0], [0.0]),))
    ds = simulate(make_case(kin, n_time=400))
    am = ds.sel(component="added_mass")
    scale = float(np.abs(am.F_eta).max())
    assert scale > 0
    assert abs(float(am.F_eta.mean())) < 1e-12 * scale
    assert abs(float(am.F_zeta.mean())) < 1e-12 * scale
    assert abs(float(am.Y.mean())) < 2e-2 * scale  # Y = F_eta cos(psi): not a derivative


def test_mirror_symmetry_of_a_symmetric_stroke():
    ds = simulate(make_case(symmetric_kinematics(), n_time=200))
    n = ds.sizes["time"]
    half = n // 2
    for name in ("L", "D", "M_f"):
        v = ds[name].values
        np.testing.assert_allclose(
            np.roll(v, -half, axis=1), v, rtol=1e-9, atol=1e-9 * np.abs(v).max()
        )
    # body frame: the upstroke mirrors the downstroke in the stroke plane, so Y flips sign
    y = ds.Y.values
    np.testing.assert_allclose(np.roll(y, -half, axis=1), -y, atol=1e-9 * np.abs(y).max())
    assert abs(float(ds.Y_plus.sel(component="total").mean())) < 1e-9


def test_components_sum_to_total():
    ds = simulate(make_case())
    for name in FORCES + ("L_plus", "M_plus"):
        parts = (
            ds[name].sel(component=["translational", "rotational", "added_mass"]).sum("component")
        )
        np.testing.assert_allclose(ds[name].sel(component="total"), parts, rtol=1e-12, atol=1e-15)


def test_lift_equals_vertical_force_and_cg_moment_transfer():
    """Z = L (horizontal stroke plane); moving the CG down by dz adds dz * Y to M."""
    a = simulate(make_case(cg=(0.0, 0.0)))
    b = simulate(make_case(cg=(0.0, -0.01)))
    np.testing.assert_array_equal(a.Z.values, a.L.values)
    np.testing.assert_allclose(b.M.values - a.M.values, -0.01 * a.Y.values, atol=1e-15)
    c = simulate(make_case(cg=(0.002, 0.0)))
    np.testing.assert_allclose(c.M.values - a.M.values, -0.002 * a.Z.values, atol=1e-15)


def test_normalisation_uses_U_2_PsiF_r2_f():
    case = make_case()
    ds = simulate(case)
    U = 2 * case.kinematics.flapping_amplitude(38.5) * case.wing.r2 * 38.5
    assert ds.attrs["U_m_s"] == pytest.approx(U)
    q = 0.5 * 1.225 * U**2 * case.wing.area
    np.testing.assert_allclose(ds.L_plus.values, ds.L.values / q)
    np.testing.assert_allclose(ds.M_f_plus.values, ds.M_f.values / (q * case.wing.mean_chord))


def test_a_sample_at_reversal_does_not_bias_cycle_means():
    """On a symmetric stroke the samples t = 0 and T/2 fall exactly on reversals; each counts
    half to either half stroke, so the 200-sample cycle means of D and M_f agree with a fine
    mid-point grid (before: +2.1% in D)."""
    import dataclasses

    from conftest import make_case

    from ubet import simulate
    from ubet.simulate import Discretisation

    coarse = simulate(make_case(n_time=200, n_span=20), engine="numpy")
    assert float(abs(coarse.dpsi.values[0])) <= 1e-12 * float(abs(coarse.dpsi).max())
    fine = simulate(
        dataclasses.replace(
            make_case(n_time=200, n_span=20), discretisation=Discretisation(20001, 20)
        ),
        engine="numpy",
    )
    for name in ("D", "M_f"):
        a = float(coarse[name].sel(component="total").mean())
        b = float(fine[name].sel(component="total").mean())
        assert a == pytest.approx(b, rel=2e-3), name
