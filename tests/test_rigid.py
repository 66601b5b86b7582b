"""General rigid-wing kinematics (FLUSI convention): the hover special case, a hand-computed
pure-stroke motion, rotation-matrix derivatives."""

import dataclasses

import numpy as np
import pytest
from conftest import PAPER_DATA, make_case, rectangle, symmetric_kinematics

from ubet import Coefficients, FourierSeries, simulate
from ubet.errors import UBETError
from ubet.frames import to_body
from ubet.io import load_case
from ubet.rigid import (
    HoverMotion,
    WingAngleMotion,
    prepare_rigid,
    section_kinematics,
    simulate_rigid,
)


def _hover_pair(case):
    n_t, n_s = case.discretisation.n_time, case.discretisation.n_span
    a = simulate(case, engine="numpy")
    b = simulate_rigid(
        HoverMotion(case.kinematics),
        case.wing,
        case.conditions.frequency,
        case.conditions.density,
        case.coefficients,
        n_time=n_t,
        n_span=n_s,
    )
    return a, b


@pytest.mark.parametrize(
    "source", ["symmetric", "chi_p20", "rate_dependent_c_rot", "general_terms"]
)
def test_hover_special_case_equals_the_hover_path(source):
    case = (
        make_case(n_time=200, n_span=40)
        if source != "chi_p20"
        else dataclasses.replace(
            load_case(PAPER_DATA / f"{source}.toml"),
            discretisation=make_case(n_time=200, n_span=40).discretisation,
        )
    )
    if source == "rate_dependent_c_rot":
        case = dataclasses.replace(case, coefficients=case.coefficients.replace(c_rot_omega=1.5))
    if source == "general_terms":  # the library terms: split, tangential and pitching
        # chordwise added mass, drags
        case = dataclasses.replace(
            case,
            coefficients=case.coefficients.replace(
                added_mass_pitch_factor=0.4,
                added_mass_tangential=0.7,
                rotational_drag=2.1,
                spanwise_drag=0.8,
                added_mass_pitch_chordwise=0.6,
            ),
        )
    a, b = _hover_pair(case)
    psi = a.psi.values
    e_eta = np.stack([-np.sin(psi), np.cos(psi), 0 * psi], -1)
    got = {
        "F_zeta": b.F_body.sel(axis="z").values,
        "F_eta": np.einsum("cti,ti->ct", b.F_body.values, e_eta),
        "M_xi": b.M_xi.values,
    }
    for name, value in got.items():
        ref = a[name].values
        assert np.max(np.abs(value - ref)) <= 1e-12 * np.max(np.abs(ref)), name
    # pitching moment about the pivot from the body-frame vector = the hover path's M with the
    # CG at the pivot
    a0 = simulate(
        dataclasses.replace(
            case, conditions=dataclasses.replace(case.conditions, cg_y=0.0, cg_z=0.0)
        ),
        engine="numpy",
    )
    mx = b.M_body.sel(axis="x").values
    assert np.max(np.abs(mx - a0.M.values)) <= 1e-12 * np.max(np.abs(a0.M.values))


def test_pure_stroke_velocity_field_by_hand():
    """Left wing, eta = 0, no deviation, constant feathering alpha: the span axis is
    (0, cos phi, sin phi), the feather-axis point moves with r phi' (0, -sin phi, cos phi), and
    the geometric AoA is 90 deg + sign(phi') alpha."""
    f, alpha = 2.0, np.radians(25.0)
    motion = WingAngleMotion(
        FourierSeries(0.1, [1.0], [0.2]),
        FourierSeries(alpha, [], []),
        FourierSeries(0.0, [], []),
        side="left",
    )
    t = np.linspace(0, 1 / f, 37, endpoint=False)
    M, dM, ddM = motion.rotation(t, f)
    phi, dphi, ddphi = motion.phi.evaluate(t, f)
    r = np.array([0.01, 0.03])
    sk = section_kinematics(M, dM, ddM, r, np.array([0.01, 0.01]), np.zeros(2), np.zeros(3))
    span = np.stack([0 * phi, np.cos(phi), np.sin(phi)], -1)
    body = {
        k: np.stack(np.broadcast_arrays(*to_body(sk["rotation"], sk[k])), -1)
        for k in ("e_eta", "e_xi")
    }
    np.testing.assert_allclose(np.stack(sk["rotation"][1], -1), span, atol=1e-15)
    np.testing.assert_allclose(sk["v_t"], np.abs(r[:, None] * dphi), rtol=1e-13)
    motion_dir = np.sign(dphi)[:, None] * np.stack([0 * phi, -np.sin(phi), np.cos(phi)], -1)
    np.testing.assert_allclose(body["e_eta"][1], motion_dir, atol=1e-14)
    np.testing.assert_allclose(np.abs(np.sum(body["e_xi"] * span, -1)), 1.0, atol=1e-15)
    np.testing.assert_allclose(
        sk["theta"], np.broadcast_to(np.pi / 2 + np.sign(dphi) * alpha, (2, t.size)), atol=1e-13
    )
    # no rotation about the span axis: no rotational force
    np.testing.assert_allclose(sk["pitch_rate"], 0.0, atol=1e-12)
    # mid-chord point p = r e_s + s d with d' = -sin(alpha) phi' e_s: its acceleration on the
    # normal e_s x d = sin(alpha) x + cos(alpha) e_t is r phi'' cos(alpha) - s phi'^2 sin cos
    s = 0.005
    a_n_ref = r[:, None] * ddphi * np.cos(alpha) - s * dphi**2 * np.sin(alpha) * np.cos(alpha)
    np.testing.assert_allclose(np.abs(sk["a_n"]), np.abs(a_n_ref), rtol=1e-10, atol=1e-12)


def test_rotation_derivatives_match_finite_differences():
    motion = WingAngleMotion(
        FourierSeries(0.3, [1.0, 0.1], [0.2, 0.05]),
        FourierSeries(0.2, [0.8], [0.1]),
        FourierSeries(-0.1, [0.1], [0.05]),
        side="right",
        stroke_plane=np.radians(-37.5),
        body_attitude=(0.0, np.radians(-24.5), np.pi),
    )
    t, h = np.linspace(0, 1, 11), 1e-6
    M, dM, ddM = motion.rotation(t, 1.0)
    Mp, dMp, _ = motion.rotation(t + h, 1.0)
    Mm, dMm, _ = motion.rotation(t - h, 1.0)
    np.testing.assert_allclose(dM, (Mp - Mm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(ddM, (dMp - dMm) / (2 * h), atol=1e-5)
    np.testing.assert_allclose(
        M @ np.swapaxes(M, 1, 2), np.broadcast_to(np.eye(3), M.shape), atol=1e-14
    )


def test_free_stream_switches_off_the_induced_velocity():
    wing = rectangle()
    motion = WingAngleMotion(
        FourierSeries(0.0, [1.0], [0.0]),
        FourierSeries(0.3, [], []),
        FourierSeries(0.0, [], []),
        side="left",
        free_stream=(0.5, 0.0, 0.0),
    )
    ds = simulate_rigid(motion, wing, 20.0, n_time=50, n_span=10)
    assert ds.attrs["induced_velocity"] == 0
    assert np.all(np.isfinite(ds.F_body.values))
    hover = dataclasses.replace(motion, free_stream=(0.0, 0.0, 0.0))
    assert simulate_rigid(hover, wing, 20.0, n_time=50, n_span=10).attrs["induced_velocity"] == 1


def test_bad_motion_input():
    from ubet import KinematicsError

    s = FourierSeries(0.0, [1.0], [0.0])
    with pytest.raises(KinematicsError, match="side"):
        WingAngleMotion(s, s, s, side="middle")
    with pytest.raises(KinematicsError, match="3 components"):
        WingAngleMotion(s, s, s, pivot=(0.0, 1.0))
    with pytest.raises(KinematicsError, match="evaluate"):
        WingAngleMotion(s, 0.3, s)


def test_aerodynamic_power_is_minus_omega_dot_moment_for_a_rigid_wing():
    """For an untwisted wing rotating about a fixed pivot, -sum of load . velocity equals
    -omega . M_pivot, with omega from the rotation matrices; per component and in total."""
    from ubet.rigid import angular_velocity

    motion = WingAngleMotion(
        FourierSeries(0.3, [1.0, 0.1], [0.2, 0.05]),
        FourierSeries(0.2, [0.8], [0.1]),
        FourierSeries(-0.1, [0.1], [0.05]),
        side="right",
        stroke_plane=np.radians(-37.5),
        body_attitude=(0.0, np.radians(-24.5), np.pi),
        free_stream=(0.5, 0.0, -0.2),
    )
    ds = simulate_rigid(motion, rectangle(), 1.0, 1.0, n_time=64, n_span=20)
    M, dM, _ = motion.rotation(ds.time.values, 1.0)
    omega = angular_velocity(M, dM)
    np.testing.assert_allclose(ds.omega_body.values, omega)
    for comp in ds.component.values:
        p = -np.sum(ds.M_body.sel(component=comp).values * omega, -1)
        scale = np.max(np.abs(p))
        assert np.max(np.abs(ds.P_aero.sel(component=comp).values - p)) <= 1e-12 * scale, comp
    # omega in the wing frame is what a solver logs (checked against WABBIT in test_refcases)
    W = M @ np.swapaxes(dM, 1, 2)
    np.testing.assert_allclose(
        np.einsum("tij,tj->ti", M, omega),
        np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1),
        atol=1e-12,
    )


def test_spanwise_drag_acts_along_the_span_on_the_spanwise_flow():
    """Forward flight with the free stream along the body's y axis: the added force of the
    spanwise-drag term is -rho/2 C_sf c |V| V_span along the span per element (no moment about
    the pivot, no power), and zero in hover."""
    from ubet import Coefficients

    motion = WingAngleMotion(
        FourierSeries(0.0, [1.0], [0.0]),
        FourierSeries(0.3, [], []),
        FourierSeries(0.0, [], []),
        side="right",
        free_stream=(0.0, 2.0, -0.5),
    )
    wing = rectangle(span=1.0, chord=0.3)
    co = Coefficients()
    a = simulate_rigid(motion, wing, 1.0, 1.0, co, n_time=32, n_span=10)
    b = simulate_rigid(motion, wing, 1.0, 1.0, co.replace(spanwise_drag=0.7), n_time=32, n_span=10)
    el = wing.elements(10)
    M, dM, ddM = motion.rotation(a.time.values, 1.0)
    sk = section_kinematics(M, dM, ddM, el.r, el.chord, el.x_f, motion.free_stream_body())
    speed = np.sqrt(sum(v**2 for v in sk["v_wing"]))
    f = -0.5 * 0.7 * el.chord[:, None] * speed * sk["v_span"]
    expect = np.sum((f * el.dr)[..., None] * np.stack(sk["rotation"][1], -1), 0)
    got = (b.F_body - a.F_body).sel(component="total").values
    np.testing.assert_allclose(got, expect, atol=1e-14 * np.abs(expect).max())
    assert np.abs(expect).max() > 0
    np.testing.assert_allclose(b.M_body.values, a.M_body.values, atol=1e-13)
    np.testing.assert_allclose(b.P_aero.values, a.P_aero.values, atol=1e-13)
    hover = HoverMotion(symmetric_kinematics())
    h0 = simulate_rigid(hover, wing, 1.0, 1.0, co, n_time=16, n_span=8)
    h1 = simulate_rigid(hover, wing, 1.0, 1.0, co.replace(spanwise_drag=0.7), n_time=16, n_span=8)
    np.testing.assert_allclose(h1.F_body.values, h0.F_body.values, atol=1e-15)


def test_spanwise_outflow_pulls_toward_the_tip_with_the_rotation_speed_squared():
    """The tipward force of the spanwise outflow: rho/2 C_so c (r phi')^2 per unit span along
    +span, for a stroke of pure rotation (the span axis turns at phi', so every feather-axis
    point moves at r |phi'|), the free stream left out; no moment about the pivot, no power;
    in hover it acts too (the revolving wing is what drives it)."""
    f, A, C, rho = 1.0, 1.0, 0.3, 1.2
    phi = FourierSeries(0.0, [A], [0.0])
    motion = WingAngleMotion(
        phi,
        FourierSeries(0.3, [], []),
        FourierSeries(0.0, [], []),
        side="right",
        free_stream=(0.4, 1.0, -0.5),
    )
    wing = rectangle(span=1.0, chord=0.3)
    co = Coefficients(spanwise_drag=0.2)
    kw = dict(n_time=32, n_span=10)
    a = simulate_rigid(motion, wing, f, rho, co, **kw)
    b = simulate_rigid(motion, wing, f, rho, co.replace(spanwise_outflow=C), **kw)
    el = wing.elements(10)
    dphi = phi.evaluate(a.time.values, f)[1]
    expect_y = 0.5 * rho * C * 0.3 * np.sum(el.r**2 * el.dr) * dphi**2
    got = (b.F_wing - a.F_wing).sel(component="total").transpose("time", "axis").values
    np.testing.assert_allclose(got[:, 1], expect_y, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got[:, [0, 2]], 0.0, atol=1e-15)
    assert expect_y.max() > 0
    np.testing.assert_allclose(b.M_body.values, a.M_body.values, atol=1e-13)
    np.testing.assert_allclose(b.P_aero.values, a.P_aero.values, atol=1e-13)
    hover = HoverMotion(symmetric_kinematics())
    h0 = simulate_rigid(hover, wing, 1.0, 1.0, co, n_time=16, n_span=8)
    h1 = simulate_rigid(hover, wing, 1.0, 1.0, co.replace(spanwise_outflow=C), n_time=16, n_span=8)
    assert np.max(np.abs(h1.F_body.values - h0.F_body.values)) > 0


def _forward_motion():
    return WingAngleMotion(
        FourierSeries(0.3, [1.0, 0.1], [0.2, 0.05]),
        FourierSeries(0.2, [0.8], [0.1]),
        FourierSeries(-0.1, [0.1], [0.05]),
        side="right",
        stroke_plane=np.radians(-37.5),
        body_attitude=(0.0, np.radians(-24.5), np.pi),
        free_stream=(0.5, 0.0, -0.2),
    )


def _twist(t, f, r_over_R):
    from ubet.rigid import Twist

    w = 2 * np.pi * f
    d = 0.2 * r_over_R[:, None] * np.sin(w * t)[None]
    return Twist(d, 0.2 * w * r_over_R[:, None] * np.cos(w * t)[None], -w * w * d)


_GENERAL = dict(
    added_mass_pitch_factor=0.4,
    added_mass_tangential=0.7,
    rotational_drag=2.1,
    spanwise_drag=0.8,
    added_mass_pitch_chordwise=0.6,
    c_rot_omega=1.5,
)


@pytest.mark.parametrize("kind", ["forward_twisted", "hover"])
def test_prepared_sections_give_the_same_simulation(kind):
    """simulate_rigid with the kinematics prepared once (prepare_rigid) equals it without, every
    variable, coordinate and attribute, for several coefficient sets on the same sections;
    rigid_loads gives the Dataset's arrays; nothing is shared or changed."""
    from ubet import Coefficients
    from ubet.rigid import prepare_rigid, rigid_loads

    if kind == "hover":
        motion, wing, f, kw = HoverMotion(symmetric_kinematics()), rectangle(), 38.5, {}
        t = np.arange(80) / (80 * f)
    else:
        motion, wing, f, kw = (
            _forward_motion(),
            rectangle(span=1.0, chord=0.3),
            2.0,
            {"twist": _twist},
        )
        t = np.arange(61) / (61 * f)
    t_given = t.copy()
    sections = prepare_rigid(motion, wing, f, t=t, n_span=14, **kw)
    sk_before = {
        k: np.array(v, copy=True) for k, v in sections.sk.items() if isinstance(v, np.ndarray)
    }
    assert sk_before
    for co in (
        Coefficients(),
        Coefficients().replace(**_GENERAL),
        Coefficients().replace(cl1=1.2, x_cp_rotational=0.4),
    ):
        for iv in (None, False, True):
            fresh = simulate_rigid(
                motion, wing, f, 1.1, co, t=t, n_span=14, induced_velocity=iv, **kw
            )
            prepared = simulate_rigid(
                motion,
                wing,
                f,
                1.1,
                co,
                t=t,
                n_span=14,
                induced_velocity=iv,
                sections=sections,
                **kw,
            )
            assert prepared.identical(fresh)
            loads = rigid_loads(sections, 1.1, co, iv)
            assert set(loads) == {
                "F_body",
                "M_body",
                "F_global",
                "M_global",
                "F_wing",
                "M_xi",
                "P_aero",
            }
            for name, value in loads.items():
                np.testing.assert_array_equal(value, fresh[name].values)
    prepared.aoa_r2.values[:] = 0.0  # the Dataset shares no memory with the sections
    for k, v in sk_before.items():
        np.testing.assert_array_equal(sections.sk[k], v)
    np.testing.assert_array_equal(sections.t, t_given)
    np.testing.assert_array_equal(t, t_given)  # the caller's times are not changed


def test_prepared_sections_refuse_other_arguments():
    from ubet import UBETError
    from ubet.rigid import prepare_rigid

    motion, wing = _forward_motion(), rectangle(span=1.0, chord=0.3)
    sections = prepare_rigid(motion, wing, 1.0, n_time=40, n_span=10)
    simulate_rigid(motion, wing, 1.0, n_time=40, n_span=10, sections=sections)
    simulate_rigid(motion, wing, 1.0, t=np.arange(40) / 40, n_span=10, sections=sections)
    bad = {
        "motion": dict(motion=dataclasses.replace(motion, side="left")),
        "wing": dict(wing=rectangle(span=1.0, chord=0.3)),
        "frequency": dict(frequency=2.0, t=np.arange(40) / 40),
        "times t": dict(n_time=41),
        "n_span": dict(n_span=11),
        "twist": dict(twist=_twist),
    }
    for what, change in bad.items():
        args = {
            "motion": motion,
            "wing": wing,
            "frequency": 1.0,
            "n_time": 40,
            "n_span": 10,
            **change,
        }
        with pytest.raises(UBETError, match=f"prepared with another {what};"):
            simulate_rigid(sections=sections, **args)
    with pytest.raises(UBETError, match="times t"):
        simulate_rigid(motion, wing, 1.0, t=np.arange(40) / 41, n_span=10, sections=sections)
    with pytest.raises(UBETError, match="density"):
        simulate_rigid(motion, wing, 1.0, -1.0, n_time=40, n_span=10, sections=sections)


@pytest.mark.parametrize("induced_velocity", [True, False])
def test_prepared_hover_sections_give_the_same_simulation(induced_velocity):
    """simulate of a hover case with its kinematics prepared once (prepare_hover) equals it
    without, for several coefficient sets, and the prepared arrays stay as they were."""
    from ubet import UBETError
    from ubet.coefficients import Coefficients
    from ubet.simulate import prepare_hover

    case = dataclasses.replace(
        load_case(PAPER_DATA / "chi_m10.toml"), induced_velocity=induced_velocity
    )
    sections = prepare_hover(case)

    def flat(sk):
        out = {}
        for k, v in sk.items():
            for i, a in enumerate(v if isinstance(v, tuple) else (v,)):
                for j, b in enumerate(a if isinstance(a, tuple) else (a,)):
                    out[k, i, j] = np.array(b, copy=True)
        return out

    before = flat(sections.sk)
    for co in (
        Coefficients(),
        Coefficients(rotational_drag=0.7, added_mass_tangential=0.3, spanwise_drag=0.2),
        Coefficients(added_mass_pitch_chordwise=0.4, c_rot_omega=0.5),
    ):
        c = dataclasses.replace(case, coefficients=co)
        assert simulate(c, engine="numpy").identical(simulate(c, sections=sections))
    after = flat(sections.sk)
    assert after.keys() == before.keys()
    for k, v in before.items():
        np.testing.assert_array_equal(after[k], v)
    with pytest.raises(UBETError, match="prepared sections are of another case"):
        simulate(load_case(PAPER_DATA / "chi_0.toml"), sections=sections)


def test_hover_run_uses_the_prepared_kinematics_and_matches_simulate():
    """calib.data.hover_run's channels equal simulate's totals (induced velocity off)."""
    from calib.data import hover_run
    from ubet.coefficients import Coefficients

    case = load_case(PAPER_DATA / "chi_0.toml")
    run = hover_run(case, ("L", "D", "M_f", "Z_plus"))
    co = Coefficients(rotational_drag=0.5)
    ds = simulate(
        dataclasses.replace(case, coefficients=co, induced_velocity=False), engine="numpy"
    )
    out = run(co)
    for ch in ("L", "D", "M_f", "Z_plus"):
        np.testing.assert_array_equal(out[ch], ds[ch].sel(component="total").values)


def _flapping_plate():
    """A left rectangle, broadside (feathering 0: AoA 90 deg), phi = A sin(2 pi f t): at t = 0
    it moves at phi'(0) = 2 pi f A along +z with no acceleration."""
    f, A = 2.0, 1.0
    motion = WingAngleMotion(
        FourierSeries(0.0, [A], [0.0]),
        FourierSeries(0.0, [], []),
        FourierSeries(0.0, [], []),
        side="left",
    )
    return motion, rectangle(), f, 2 * np.pi * f * A


def test_a_start_from_rest_gives_the_potential_flow_impulse_of_its_velocities():
    """Set moving from rest, the plate's added-mass force holds the impulse of its velocities
    at the start, -pi/4 rho c^2 phi'(0) int r dr along its motion (a flat plate started
    impulsively, potential flow), spread over start_duration; the other terms do not change."""
    motion, wing, f, rate = _flapping_plate()
    rho, tau = 1.2, 0.01 / f  # the default start_duration, 0.01 wingbeats
    t = np.linspace(0.0, tau, 401)
    kw = dict(density=rho, t=t, n_span=20, induced_velocity=False)
    a = simulate_rigid(motion, wing, f, start=0.0, **kw)
    b = simulate_rigid(motion, wing, f, **kw)
    d = (a.F_body - b.F_body).transpose("component", "time", "axis")
    for comp in ("translational", "rotational"):
        assert np.all(d.sel(component=comp).values == 0.0), comp
    J = np.trapezoid(d.sel(component="added_mass").values, t, axis=0)
    c, R = wing.chord[0], wing.span
    expected = -0.25 * np.pi * rho * c**2 * (0.5 * R**2) * rate
    np.testing.assert_allclose(J[2], expected, rtol=2e-3)
    assert abs(J[0]) <= 1e-12 * abs(expected)
    # the normal turns with the stroke over tau (2 pi f A tau = 0.06 rad): a few % sideways
    assert abs(J[1]) <= 0.05 * abs(expected)


def test_a_start_from_rest_leaves_the_loads_after_it_bit_for_bit():
    motion, wing, f, _ = _flapping_plate()
    t = np.arange(200) / (200 * f)
    co = Coefficients(added_mass_tangential=0.5, rotational_drag=1.0)
    kw = dict(coefficients=co, t=t, n_span=20)
    a = simulate_rigid(motion, wing, f, start=0.0, start_duration=0.02, **kw)
    b = simulate_rigid(motion, wing, f, **kw)
    late = t >= 0.02 / f
    for var in ("F_global", "M_global", "M_xi", "P_aero"):
        assert np.array_equal(a[var].values[:, late], b[var].values[:, late]), var
        assert not np.allclose(a[var].values[:, ~late], b[var].values[:, ~late]), var
    # the start's kinematics are the motion's own at that time: the same sections again
    sec = prepare_rigid(motion, wing, f, t=t, n_span=20, start=0.0, start_duration=0.02)
    again = simulate_rigid(motion, wing, f, sections=sec, start=0.0, start_duration=0.02, **kw)
    assert np.array_equal(again.F_global.values, a.F_global.values)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"start": float("nan")}, "start time"),
        ({"start": 0.0, "start_duration": 0.0}, "start_duration.*must be > 0"),
        ({"start": 0.0, "start_duration": -1.0}, "start_duration.*must be > 0"),
    ],
)
def test_a_bad_start_says_what_is_wrong(kwargs, match):
    motion, wing, f, _ = _flapping_plate()
    with pytest.raises(UBETError, match=match):
        simulate_rigid(motion, wing, f, n_time=20, n_span=5, **kwargs)


def test_prepared_sections_refuse_another_start():
    motion, wing, f, _ = _flapping_plate()
    sec = prepare_rigid(motion, wing, f, n_time=20, n_span=5, start=0.0)
    with pytest.raises(UBETError, match="another start"):
        simulate_rigid(motion, wing, f, n_time=20, n_span=5, sections=sec)


def test_skin_friction_is_blasius_on_the_velocity_in_the_wing_plane():
    """The skin friction adds, per element, -C_f 1.328 rho sqrt(nu c |V_p|) V_p (Blasius'
    laminar plate, both sides), V_p the feather-axis point's velocity through the air in the
    section's plane (along the chord and the span): checked as vectors for a twisted wing in
    forward flight; no moment about the feather axis; nothing changes at C_f = 0."""
    from ubet.rigid import prepare_rigid

    motion = _forward_motion()
    wing = rectangle(span=1.0, chord=0.3)
    f, rho, nu, C = 1.0, 1.2, 2e-3, 0.8
    kw = dict(n_time=32, n_span=10, twist=_twist, viscosity=nu)
    co = Coefficients(spanwise_drag=0.2, spanwise_outflow=0.1)
    a = simulate_rigid(motion, wing, f, rho, co, **kw)
    b = simulate_rigid(motion, wing, f, rho, co.replace(skin_friction=C), **kw)
    t = a.time.values
    sk = prepare_rigid(motion, wing, f, t, 32, 10, _twist).sk
    el = wing.elements(10)
    v = np.stack(sk["v_wing"], -1)  # (n_span, n_t, 3), wing axes
    delta = _twist(t, f, el.r / wing.span).delta  # the chord d = (-cos delta, 0, sin delta)
    d = np.stack([-np.cos(delta), 0.0 * delta, np.sin(delta)], -1)
    y = np.array([0.0, 1.0, 0.0])
    v_p = np.sum(v * d, -1, keepdims=True) * d + v[..., 1:2] * y
    speed = np.linalg.norm(v_p, axis=-1, keepdims=True)
    k = C * 1.328 * rho * np.sqrt(nu * el.chord[:, None, None] * speed)
    expect = np.sum(-k * v_p * el.dr, 0)
    got = (b.F_wing - a.F_wing).sel(component="total").transpose("time", "axis").values
    np.testing.assert_allclose(got, expect, rtol=0, atol=1e-13 * np.abs(expect).max())
    assert np.abs(expect[:, 0]).max() > 0 and np.abs(expect[:, 1]).max() > 0
    np.testing.assert_allclose(b.M_xi.values, a.M_xi.values, rtol=0, atol=1e-15)
    # off: bit-identical, and the viscosity alone changes nothing
    c = simulate_rigid(motion, wing, f, rho, co, n_time=32, n_span=10, twist=_twist)
    np.testing.assert_array_equal(a.F_body.values, c.F_body.values)


def test_skin_friction_needs_the_viscosity():
    """Without the fluid's viscosity the skin friction is a clear error, not a zero; a
    viscosity that is not a positive number is refused."""
    from ubet.errors import CoefficientError

    motion, wing = _forward_motion(), rectangle(span=1.0, chord=0.3)
    co = Coefficients(skin_friction=1.0)
    with pytest.raises(CoefficientError, match="viscosity"):
        simulate_rigid(motion, wing, 1.0, 1.0, co, n_time=16, n_span=4)
    for bad in (0.0, -1e-5, float("nan")):
        with pytest.raises(UBETError, match="viscosity"):
            simulate_rigid(motion, wing, 1.0, 1.0, co, n_time=16, n_span=4, viscosity=bad)
