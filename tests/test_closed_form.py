"""Closed-form references for each force term, and the paper's equations written out literally."""

import numpy as np
import pytest
from conftest import rectangle
from scipy import integrate, optimize

from ubet import Coefficients, forces
from ubet.kinematics import KinematicState
from ubet.simulate import wing_loads

RHO = 1.225
CO = Coefficients()
WING_FRAME = ("F_zeta", "F_eta", "M_xi")


def dickinson_deg(alpha_deg):
    """The published fit, alpha in degrees, written independently of the library."""
    cl = 0.225 + 1.58 * np.sin(np.radians(2.13 * alpha_deg - 7.20))
    cd = 1.92 - 1.55 * np.cos(np.radians(2.04 * alpha_deg - 9.82))
    return cl, cd


def eq1_lambda(theta, k):
    """Root lambda = V_i / V_T of Eq. (1) written literally, by Brent's method."""

    def f(lam):
        cl, cd = dickinson_deg(np.degrees(theta - np.arctan(lam)))
        return k * np.sqrt(lam**2 + 1) * (cl - cd * lam) - lam**2

    return optimize.brentq(f, 0.0, 50.0, xtol=1e-15, rtol=1e-15)


@pytest.mark.parametrize("stroke", [1.0, -1.0])
def test_translational_section_without_induced_flow(stroke):
    theta, v, c = np.radians(45.0), 3.0, 0.02
    fz, fe = forces.translational_force(0.0, theta, v, stroke, c, RHO, CO)
    cl, cd = dickinson_deg(45.0)
    assert fz == pytest.approx(0.5 * RHO * v**2 * c * cl, rel=1e-13)
    assert fe == pytest.approx(-stroke * 0.5 * RHO * v**2 * c * cd, rel=1e-13)


def test_induced_angle_solves_equation_1_in_its_original_form():
    theta = np.radians(np.linspace(20.0, 90.0, 15))[None, :]
    k = np.array([0.003, 0.05, 0.4, 3.0, 20.0])[:, None]
    phi = forces.induced_angle(theta + 0 * k, k, CO)
    lam = np.vectorize(eq1_lambda)(theta + 0 * k, k + 0 * theta)
    np.testing.assert_allclose(np.tan(phi), lam, rtol=1e-10, atol=1e-12)


def _state(n_span, n_t, dpsi, ddpsi, theta_r, dtheta_r=0.0, ddtheta_r=0.0):
    ones = np.ones((n_span, n_t))
    return KinematicState(
        t=np.zeros(n_t),
        psi=np.zeros(n_t),
        dpsi=np.full(n_t, dpsi),
        ddpsi=np.full(n_t, ddpsi),
        theta_r=theta_r * ones,
        dtheta_r=dtheta_r * ones,
        ddtheta_r=ddtheta_r * ones,
        theta_r_stations=np.zeros((1, n_t)),
    )


def test_steady_revolving_wing_against_quadrature():
    """Constant psi' and fixed pitch: the translational force integrated over the span with the
    induced flow of Eq. (1) solved independently at each radius."""
    wing, omega, theta, psi_f = rectangle(0.05, 0.015), 60.0, np.radians(50.0), 1.6
    el = wing.elements(400)
    st = _state(400, 1, omega, 0.0, theta)
    loads = wing_loads(st, el, psi_f, RHO, CO)
    fz = loads["translational"]["F_zeta"][0]

    def dfz(r):
        lam = eq1_lambda(theta, 0.015 / (4 * psi_f * r))
        phi = np.arctan(lam)
        cl, cd = dickinson_deg(np.degrees(theta - phi))
        return (
            0.5
            * RHO
            * 0.015
            * (r * omega) ** 2
            * (1 + lam**2)
            * (cl * np.cos(phi) - cd * np.sin(phi))
        )

    ref, _ = integrate.quad(dfz, 0.0, 0.05, epsabs=0, epsrel=1e-10, limit=200)
    assert fz == pytest.approx(ref, rel=2e-5)  # midpoint rule, 400 elements
    assert loads["rotational"]["F_zeta"][0] == 0.0
    # the only added-mass term left is the 3D one of Eq. (7), (c/2) psi'^2 cos sin
    a_n = 0.015 / 2 * omega**2 * np.cos(theta) * np.sin(theta)
    ref_am = np.pi / 4 * RHO * 0.015**2 * a_n * np.cos(theta) * 0.05
    assert loads["added_mass"]["F_zeta"][0] == pytest.approx(ref_am, rel=1e-12)


def test_added_mass_of_an_accelerating_vertical_plate():
    """theta_r = 90 deg, psi' = 0: dF_A = -pi/4 rho c^2 r psi'' along eta (Eq. 6-9)."""
    wing, acc = rectangle(0.05, 0.015), 2.0e4
    el = wing.elements(200)
    loads = wing_loads(_state(200, 1, 0.0, acc, np.pi / 2), el, 1.6, RHO, CO)
    fz, fe, m = (loads["added_mass"][k][0] for k in WING_FRAME)
    assert fe == pytest.approx(-np.pi / 4 * RHO * 0.015**2 * acc * 0.05**2 / 2, rel=1e-12)
    assert fz == pytest.approx(0.0, abs=1e-12 * abs(fe))
    # centre of pressure at mid-chord: M_xi = (c/2) F.n with F.n = -m a_n
    assert m == pytest.approx(0.5 * 0.015 * fe, rel=1e-12)


def test_rotational_force_of_a_revolving_pitching_plate():
    """theta_r = 90 deg, psi' = Omega, theta_r' = w: F_rot = rho V_T c_rot w c^2, c_rot = 3 pi / 4
    (Eq. 10, 12), normal to the chord (along -eta here)."""
    wing, omega, w = rectangle(0.05, 0.015), 60.0, 300.0
    el = wing.elements(200)
    loads = wing_loads(_state(200, 1, omega, 0.0, np.pi / 2, dtheta_r=w), el, 1.6, RHO, CO)
    fz, fe, m = (loads["rotational"][k][0] for k in WING_FRAME)
    ref = RHO * omega * 0.75 * np.pi * w * 0.015**2 * 0.05**2 / 2
    assert fe == pytest.approx(-ref, rel=1e-12)  # the midpoint rule is exact: linear in r
    assert fz == pytest.approx(0.0, abs=1e-12 * ref)
    coeffs = CO.replace(c_rot=1.0)
    loads = wing_loads(_state(200, 1, omega, 0.0, np.pi / 2, dtheta_r=w), el, 1.6, RHO, coeffs)
    assert loads["rotational"]["F_eta"][0] == pytest.approx(-ref / (0.75 * np.pi), rel=1e-12)


@pytest.mark.parametrize(
    "theta_r_deg, x_f, w", [(90.0, 0.0, 300.0), (60.0, 0.004, -300.0), (130.0, 0.0075, 250.0)]
)
def test_chordwise_added_mass_of_a_pitching_plate(theta_r_deg, x_f, w):
    """psi' = psi'' = 0, theta_r' = w, theta_r'' = 0 (pure pitching about the feather axis):
    Kirchhoff's -omega x P of P = m' (c/2 - x_f) w n is T = C pi/4 rho c^2 (c/2 - x_f) w^2 per
    unit span along the chord d = -(cos theta_r e_eta + sin theta_r e_zeta), leading to
    trailing edge, with no moment about the feather axis, and linear in C (zero for pitching
    about mid-chord)."""
    span, c = 0.05, 0.015
    el = rectangle(span, c, x_f).elements(50)
    st = _state(50, 1, 0.0, 0.0, np.radians(theta_r_deg), dtheta_r=w)
    base = wing_loads(st, el, 1.6, RHO, CO)["added_mass"]
    th = np.radians(theta_r_deg)
    for coef in (0.2, 1.0):
        loads = wing_loads(st, el, 1.6, RHO, CO.replace(added_mass_pitch_chordwise=coef))[
            "added_mass"
        ]
        fz, fe, m = (loads[k][0] - base[k][0] for k in WING_FRAME)
        T = coef * np.pi / 4 * RHO * c**2 * (c / 2 - x_f) * w**2 * span
        scale = abs(T) + 1e-300
        assert fz == pytest.approx(-T * np.sin(th), rel=1e-12, abs=1e-14 * scale)
        assert fe == pytest.approx(-T * np.cos(th), rel=1e-12, abs=1e-14 * scale)
        assert m == pytest.approx(0.0, abs=1e-14 * scale * c)
    assert (T > 0) == (x_f < c / 2)  # toward the trailing edge (nothing at mid-chord)


@pytest.mark.parametrize("theta_r_deg", [35.0, 60.0, 120.0, 150.0])
@pytest.mark.parametrize("stroke", [1.0, -1.0])
def test_translational_moment_is_equations_16_and_17(theta_r_deg, stroke):
    theta_r = np.radians(theta_r_deg)
    theta = theta_r if stroke > 0 else np.pi - theta_r
    c, r_dpsi, fz, fe = 0.02, 2.5, 0.7, -0.3
    got = forces.translational_moment(
        fz, fe, np.sin(theta_r), np.cos(theta_r), stroke, r_dpsi, c, 0.0, RHO, CO
    )
    cm = 1.451 * np.sin(theta) * np.cos(theta) - 1.256 * np.sin(theta)  # Eq. (15)
    q = 0.5 * RHO * r_dpsi**2 * c**2
    if stroke < 0:  # Eq. (16), downstroke
        ref = -cm * q + 0.1946 * c * (fz * np.cos(theta) + fe * np.sin(theta))
    else:  # Eq. (17), upstroke
        ref = cm * q - 0.1946 * c * (fz * np.cos(theta) - fe * np.sin(theta))
    assert got == pytest.approx(ref, rel=1e-13)


@pytest.mark.parametrize("stroke", [1.0, -1.0])
def test_lift_drag_feather_are_equations_18_to_20(stroke):
    from ubet.frames import lift_drag_feather

    L, D, Mf = lift_drag_feather(1.0, 2.0, 3.0, stroke)
    assert L == 1.0
    assert (D, Mf) == ((2.0, -3.0) if stroke < 0 else (-2.0, 3.0))


def test_added_mass_acceleration_is_equation_7():
    r, c, dpsi, ddpsi, th, ddth = 0.03, 0.02, 40.0, 1.0e4, np.radians(70), 5.0e4
    got = forces.added_mass_acceleration(r, c, 0.0, dpsi, ddpsi, np.sin(th), np.cos(th), ddth)
    ref = r * ddpsi * np.sin(th) + c / 2 * dpsi**2 * np.cos(th) * np.sin(th) + c / 2 * ddth
    assert got == pytest.approx(ref, rel=1e-14)


def test_rotational_force_with_rate_dependent_coefficient():
    """c_rot = c_rot_omega * omega_hat (Eq. 11): F_rot = rho c^2 theta' (r/R) c_bar |theta'|
    c_rot_omega on a revolving, pitching rectangle; V_T omega_hat is finite at any speed."""
    wing, omega, w = rectangle(0.05, 0.015), 60.0, 300.0
    el = wing.elements(200)
    co = CO.replace(c_rot=0.0, c_rot_omega=2.0)
    for psi_rate in (omega, 0.0):  # at a reversal V_T = 0 but V_T omega_hat is not
        loads = wing_loads(_state(200, 1, psi_rate, 0.0, np.pi / 2, dtheta_r=w), el, 1.6, RHO, co)
        ref = RHO * 2.0 * 0.015**3 * w * abs(w) * 0.05 / 2
        assert loads["rotational"]["F_eta"][0] == pytest.approx(-ref, rel=1e-12)


def test_hover_section_kinematics_are_the_papers():
    """The paper's kinematics as a rigid motion (hover_rotation, theta_r as twist) give on the
    one motion path the section quantities of section 2.2: V_T = r |psi'|, the geometric AoA
    (theta_r on the upstroke, pi - theta_r on the downstroke), the pitch rate theta_r' about
    the per-element xi' (sign of the stroke) and Eq. (7)'s mid-chord normal acceleration, which
    in the per-element frame (normal n' = stroke n) is stroke a_n."""
    from ubet.frames import geometric_aoa, hover_rotation, stroke_sign
    from ubet.sections import Twist, section_kinematics

    t = np.linspace(0.0, 1.0, 64, endpoint=False)
    w = 2 * np.pi
    psi, dpsi, ddpsi = 0.2 + np.cos(w * t), -w * np.sin(w * t), -(w**2) * np.cos(w * t)
    r, c, x_f = np.array([0.01, 0.03, 0.05]), np.array([0.02, 0.018, 0.01]), np.zeros(3)
    th = np.pi / 2 + 0.6 * np.sin(w * t + 0.3) * (1 + r[:, None] / 0.05) / 2
    dth = 0.6 * w * np.cos(w * t + 0.3) * (1 + r[:, None] / 0.05) / 2
    ddth = -0.6 * w**2 * np.sin(w * t + 0.3) * (1 + r[:, None] / 0.05) / 2
    sk = section_kinematics(
        *hover_rotation(psi, dpsi, ddpsi), r, c, x_f, np.zeros(3), Twist(th - np.pi / 2, dth, ddth)
    )
    stroke = stroke_sign(dpsi, ddpsi)
    rr, cc = r[:, None], c[:, None]
    np.testing.assert_allclose(sk["v_t"], np.abs(rr * dpsi), rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(sk["theta"], geometric_aoa(th, stroke) + 0 * rr, atol=1e-13)
    np.testing.assert_allclose(sk["pitch_rate"], stroke * dth, rtol=1e-13, atol=1e-14)
    eq7 = rr * ddpsi * np.sin(th) + cc / 2 * (dpsi**2 * np.cos(th) * np.sin(th) + ddth)
    np.testing.assert_allclose(sk["a_n"], stroke * eq7, rtol=1e-12, atol=1e-12 * np.abs(eq7).max())
