"""Kinematics (paper section 2.1): Fourier series and tables, spanwise spline, stroke sign."""

import numpy as np
import pytest
from conftest import symmetric_kinematics

from ubet import FourierSeries, Kinematics, KinematicsError, PeriodicTable
from ubet.frames import stroke_sign


def test_fourier_derivatives_match_finite_differences():
    s = FourierSeries.from_degrees(5.0, [10.0, -3.0, 1.5, 0.7], [40.0, 2.0, -1.0, 0.3])
    f, h = 38.5, 1e-7
    t = np.linspace(0, 1 / f, 37)
    v, d1, d2 = s.evaluate(t, f)
    vp, d1p, _ = s.evaluate(t + h, f)
    vm, d1m, _ = s.evaluate(t - h, f)
    np.testing.assert_allclose(d1, (vp - vm) / (2 * h), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(d2, (d1p - d1m) / (2 * h), rtol=1e-6, atol=1e-3)
    # the paper's form: a0 + a_i sin + b_i cos, degrees in, radians out
    np.testing.assert_allclose(
        s.evaluate(np.array([0.0]), f)[0], np.radians(5.0 + 40.0 + 2.0 - 1.0 + 0.3)
    )


def test_periodic_table_reproduces_a_smooth_history():
    tau = np.linspace(0, 1, 201)
    table = PeriodicTable.from_degrees(tau, 30 * np.cos(2 * np.pi * tau))
    f = 10.0
    t = np.linspace(0, 1 / f, 50, endpoint=False)
    v, d1, d2 = table.evaluate(t, f)
    w = 2 * np.pi * f
    np.testing.assert_allclose(v, np.radians(30) * np.cos(w * t), atol=1e-6)
    np.testing.assert_allclose(d1, -np.radians(30) * w * np.sin(w * t), rtol=1e-4, atol=1e-2)
    np.testing.assert_allclose(d2, -np.radians(30) * w**2 * np.cos(w * t), rtol=1e-3, atol=5.0)


def test_span_spline_passes_root_stations_and_linear_tip():
    kin = symmetric_kinematics()
    st = np.array(kin.stations)
    w_root, W = kin.span_weights(np.r_[0.0, st, 1.0])
    nodal = np.array([2.0, 3.0, 5.0])  # arbitrary station values
    theta = w_root * kin.root_rotation + W @ nodal
    assert theta[0] == pytest.approx(kin.root_rotation, abs=1e-14)
    np.testing.assert_allclose(theta[1:4], nodal, atol=1e-13)
    # tip linearly extrapolated from 0.5 R and 0.75 R
    assert theta[4] == pytest.approx(5.0 + (5.0 - 3.0) * (0.25 / 0.25), abs=1e-13)


def test_span_spline_is_the_not_a_knot_cubic_spline():
    from scipy.interpolate import CubicSpline

    kin = symmetric_kinematics()
    r = np.linspace(0, 1, 23)
    w_root, W = kin.span_weights(r)
    nodes = np.array([0, 0.25, 0.5, 0.75, 1.0])
    vals = np.array([np.pi / 2, 1.0, 1.2, 1.3, 1.4])
    direct = CubicSpline(nodes, vals, bc_type="not-a-knot")(r)
    np.testing.assert_allclose(w_root * np.pi / 2 + W @ vals[1:4], direct, atol=1e-13)


def test_one_station_at_tip_is_linear():
    kin = Kinematics(FourierSeries(0, [0], [0.5]), (1.0,), (FourierSeries(1.0, [], []),))
    w_root, W = kin.span_weights(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(
        w_root * kin.root_rotation + W[:, 0] * 1.0, [np.pi / 2, 0.5 * (np.pi / 2 + 1.0), 1.0]
    )


def test_stroke_sign_and_reversal_rule():
    kin = symmetric_kinematics()
    f = 10.0
    t = np.arange(8) / (8 * f)
    _, d1, d2 = kin.psi.evaluate(t, f)
    s = stroke_sign(d1, d2)
    # psi = A cos: downstroke (psi decreasing) in the first half, reversal at t = 0 counts as
    # the start of the downstroke, t = T/2 as the start of the upstroke
    np.testing.assert_array_equal(s, [-1, -1, -1, -1, 1, 1, 1, 1])


def test_flapping_amplitude_is_peak_to_peak():
    kin = symmetric_kinematics(amplitude_deg=50.0)
    assert np.degrees(kin.flapping_amplitude(38.5)) == pytest.approx(100.0, rel=1e-6)


@pytest.mark.parametrize(
    "stations, match",
    [
        ((0.0, 0.5, 0.75), r"\(0, 1\]"),
        ((0.25, 0.5, 1.2), r"\(0, 1\]"),
        ((0.5, 0.25, 0.75), "strictly increasing"),
        ((0.25, 0.25, 0.75), "strictly increasing"),
    ],
)
def test_bad_stations(stations, match):
    rot = tuple(FourierSeries(1.0, [], []) for _ in stations)
    with pytest.raises(KinematicsError, match=match):
        Kinematics(FourierSeries(0, [0], [0.5]), stations, rot)


def test_station_count_must_match_series():
    with pytest.raises(KinematicsError, match="one series per station"):
        Kinematics(FourierSeries(0, [0], [0.5]), (0.25, 0.5), (FourierSeries(1.0, [], []),))


def test_non_finite_fourier_coefficient():
    with pytest.raises(KinematicsError, match="finite"):
        FourierSeries.from_degrees(0.0, [np.nan], [1.0])
    with pytest.raises(KinematicsError, match="as many sine as cosine"):
        FourierSeries.from_degrees(0.0, [1.0, 2.0], [1.0])


def test_time_table_not_periodic():
    with pytest.raises(KinematicsError, match="not periodic"):
        PeriodicTable.from_degrees([0, 0.25, 0.5, 0.75, 1.0], [0, 10, 0, -10, 5])


def test_time_table_not_increasing():
    with pytest.raises(KinematicsError, match="strictly increasing"):
        PeriodicTable.from_degrees([0, 0.5, 0.25, 0.75, 1.0], [0, 10, 0, -10, 0])


def test_time_table_not_one_period():
    with pytest.raises(KinematicsError, match="exactly one period"):
        PeriodicTable.from_degrees([0, 0.25, 0.5, 0.75, 0.9], [0, 10, 0, -10, 0])


def test_free_root_one_station_is_untwisted_and_two_extrapolate():
    s = FourierSeries.from_degrees(70.0, [10.0], [0.0])
    kin = Kinematics(FourierSeries(0, [0], [0.5]), (0.7,), (s,), root_rotation=None)
    st = kin.evaluate(np.linspace(0, 0.1, 5), 10.0, np.array([0.0, 0.3, 1.0]))
    np.testing.assert_allclose(
        st.theta_r, np.broadcast_to(st.theta_r_stations[0], (3, 5)), atol=1e-14
    )
    kin2 = Kinematics(
        FourierSeries(0, [0], [0.5]),
        (0.4, 0.8),
        (FourierSeries(1.0, [], []), FourierSeries(2.0, [], [])),
        root_rotation=None,
    )
    w_root, W = kin2.span_weights(np.array([0.0, 0.4, 0.8, 1.0]))
    np.testing.assert_allclose(W @ [1.0, 2.0], [0.0, 1.0, 2.0, 2.5], atol=1e-13)
    assert np.all(w_root == 0)


def test_the_angle_range_check_of_a_fourier_series_is_exact():
    """check_angle_range skips sampling a Fourier series whose coefficient bound
    |x - a0| <= sum |(a_i, b_i)| keeps it within the limits; a series beyond the bound's reach
    is still sampled, so one whose harmonics cancel passes and a real overshoot is refused."""
    from ubet.errors import KinematicsError
    from ubet.kinematics import MAX_AMPLITUDE_DEG, FourierSeries, check_angle_range

    check_angle_range(FourierSeries.from_degrees(10.0, (60.0, 5.0), (0.0, 3.0)), "psi")
    # bound 100 + 100 = 200 deg > 180, but 100 sin(2 pi t) + 100 sin(6 pi t) peaks at 153.96
    # deg (its harmonics never add up): sampled, and accepted
    cancelling = FourierSeries.from_degrees(0.0, (100.0, 0.0, 100.0), (0.0, 0.0, 0.0))
    assert np.degrees(np.sum(np.hypot(cancelling.a, cancelling.b))) > MAX_AMPLITUDE_DEG
    check_angle_range(cancelling, "psi")
    with pytest.raises(KinematicsError, match="amplitude of"):
        check_angle_range(FourierSeries.from_degrees(0.0, (170.0, 0.0, -60.0), (0, 0, 0)), "psi")
