"""The translational force on the velocity of a chord point (``x_velocity_translational``,
ubet.forces.chord_point_motion): against a direct evaluation from the point's velocity vector,
thin-airfoil theory at small angles, the feather axis as the special case, and on every backend."""

import numpy as np
import pytest
from conftest import make_case, rectangle

from ubet import Coefficients, forces
from ubet.errors import CoefficientError
from ubet.frames import stroke_sign
from ubet.sections import section_loads
from ubet.simulate import wing_loads

RHO = 1.225


def _translational(theta, v_t, q, stroke, c, x_f, co):
    sin_r, cos_r = np.sin(theta), stroke * np.cos(theta)  # geometric theta -> theta_r
    out = section_loads(theta, sin_r, cos_r, stroke, v_t, q, 0.0 * theta, None, c, x_f, RHO, co)
    return out["translational"]


def _direct(theta, v_t, q, stroke, c, x_f, x_point, co):
    """Lift and drag of the point's velocity vector, written in (eta, zeta, xi) with numpy's
    cross product: the chord d (leading to trailing edge) pitches at q about e_xi."""
    sin_r, cos_r = np.sin(theta), stroke * np.cos(theta)
    d = -np.array([cos_r, sin_r, 0.0])
    v = np.array([stroke * v_t, 0.0, 0.0]) + np.cross([0.0, 0.0, q], (x_point * c - x_f) * d)
    speed = np.linalg.norm(v)
    u = v / speed
    alpha = np.arccos(np.clip(-d @ u, -1.0, 1.0))  # from the motion to the leading edge
    lift_dir = -d - (-d @ u) * u
    lift_dir /= np.linalg.norm(lift_dir)
    cl, cd, _, _ = _curves(alpha, co)
    F = 0.5 * RHO * c * speed**2 * (cl * lift_dir - cd * u)
    cm = co.cm_a * np.sin(alpha) * np.cos(alpha) - co.cm_b * np.sin(alpha)
    return F[1], F[0], abs(cm) * 0.5 * RHO * (speed * c) ** 2


def _curves(alpha, co):
    from ubet.backend import NUMPY
    from ubet.coefficients import lift_drag

    return lift_drag(np.asarray(alpha, float), *co.lift_drag_params(), xp=NUMPY)


@pytest.mark.parametrize("stroke", [1.0, -1.0])
@pytest.mark.parametrize(
    "theta_deg, v_t, q, x_f, x_point",
    [
        (40.0, 2.0, 150.0, 0.004, 0.75),
        (40.0, 2.0, -900.0, 0.004, 0.75),  # the pitching turns the point's angle over
        (120.0, 1.5, 400.0, 0.0, 0.75),
        (70.0, 0.3, -300.0, 0.006, 1.0),
        (15.0, 3.0, 250.0, 0.0075, 0.25),  # the point ahead of the axis
    ],
)
def test_force_is_lift_and_drag_of_the_points_velocity(stroke, theta_deg, v_t, q, x_f, x_point):
    c = 0.015
    co = Coefficients(cl_h4=0.3, cd_h2=-0.2, x_velocity_translational=x_point)
    theta = np.radians(theta_deg)
    fz, fe, m = _translational(np.array([theta]), np.array([v_t]), q, stroke, c, x_f, co)
    rz, re, couple = _direct(theta, v_t, q, stroke, c, x_f, x_point, co)
    scale = np.hypot(rz, re)
    assert fz[0] == pytest.approx(rz, abs=1e-12 * scale)
    assert fe[0] == pytest.approx(re, abs=1e-12 * scale)
    # the moment: the couple of Eq. (15) at the point's angle and speed, plus the force at the
    # translational centre of pressure
    n = np.array([np.sin(theta), -stroke * np.cos(theta)])  # (eta, zeta)
    arm_part = (co.x_cp_translational * c - x_f) * (re * n[0] + rz * n[1])
    assert abs(m[0] - arm_part) == pytest.approx(couple, rel=1e-12)


def test_pure_pitching_is_the_drag_of_the_point():
    """No translation: the point moves normal to the chord at s q (s its distance behind the
    axis), angle of attack 90 deg: F = -rho/2 c C_D(90) |s q| s q n, plus C_L(90) normal to it."""
    c, x_f, q, theta = 0.015, 0.003, 400.0, np.radians(60.0)
    co = Coefficients(x_velocity_translational=0.75)  # Dickinson: C_L(90) = 0.10
    fz, fe, _ = _translational(np.array([theta]), np.array([0.0]), q, 1.0, c, x_f, co)
    s = 0.75 * c - x_f
    cl, cd, _, _ = _curves(0.5 * np.pi, co)
    n = np.array([np.sin(theta), -np.cos(theta)])  # (eta, zeta)
    lift = np.array([np.cos(theta), np.sin(theta)])  # toward the leading edge, -d
    ref = 0.5 * RHO * c * (s * q) ** 2 * (-cd * n + cl * lift)
    assert fe[0] == pytest.approx(ref[0], rel=1e-12)
    assert fz[0] == pytest.approx(ref[1], rel=1e-12)


def test_small_angles_give_the_papers_rotational_force():
    """Thin-airfoil theory: with C_L = 2 pi alpha, the lift at the 3/4-chord velocity is the
    translational lift at the axis plus rho V c^2 pi (3/4 - x_f / c) theta_r', Eq. (10) with
    c_rot of Eq. (12) (Theodorsen's quasi-steady circulatory lift), to second order."""
    c, x_f, v_t = 0.015, 0.003, 2.0
    co = Coefficients(cl0=0.0, cl1=0.0, cl_h2=np.pi, cd0=0.0, cd1=0.0)  # C_L = pi sin(2 alpha)
    at = co.replace(x_velocity_translational=0.75)
    for eps in (1e-2, 1e-3):
        theta, q = eps, eps * v_t / c  # angle and pitch-induced angle both O(eps)
        axis = _translational(np.array([theta]), np.array([v_t]), q, 1.0, c, x_f, co)[0]
        point = _translational(np.array([theta]), np.array([v_t]), q, 1.0, c, x_f, at)[0]
        rot = forces.rotational_force(v_t, q, np.sin(theta), np.cos(theta), c, x_f, RHO, co)[0]
        assert point[0] - axis[0] == pytest.approx(rot, rel=5 * eps)


def test_the_feather_axis_is_the_papers_model():
    """The point on the feather axis (x_f a constant fraction of the chord) gives the loads of
    every component without the option, with the induced velocity of Eq. (1) on."""
    case = make_case(wing=rectangle(0.05, 0.015, 0.003), n_time=120, n_span=20)
    el = case.wing.elements(20)
    t = np.arange(120) / (120 * 38.5)
    st = case.kinematics.evaluate(t, 38.5, el.r / case.wing.span)
    psi_f = case.kinematics.flapping_amplitude(38.5)
    ref = wing_loads(st, el, psi_f, RHO, Coefficients())
    got = wing_loads(st, el, psi_f, RHO, Coefficients(x_velocity_translational=0.2))
    moved = wing_loads(st, el, psi_f, RHO, Coefficients(x_velocity_translational=0.75))
    for comp in ref:
        for key, a in ref[comp].items():
            b = got[comp][key]
            for x, y in zip(*((a, b) if isinstance(a, tuple) else ((a,), (b,)))):
                assert np.max(np.abs(x - y)) <= 1e-12 * max(np.max(np.abs(x)), 1e-300)
    assert not np.allclose(moved["translational"]["F_zeta"], ref["translational"]["F_zeta"])


def test_range_is_checked():
    with pytest.raises(CoefficientError, match=r"x_velocity_translational .*\[0, 1\]"):
        Coefficients(x_velocity_translational=1.5)


def test_backends_agree_at_the_three_quarter_chord():
    """NumPy, torch and PyTensor give the same loads to 1e-12 with the option on (the
    coefficients symbolic on PyTensor, with gradients on torch)."""
    torch = pytest.importorskip("torch")
    pytensor = pytest.importorskip("pytensor")
    import pytensor.tensor as pt

    from ubet.simulate import _on_torch

    case = make_case(n_time=200, n_span=20)
    el = case.wing.elements(20)
    t = np.arange(200) / (200 * 38.5)
    st = case.kinematics.evaluate(t, 38.5, el.r / case.wing.span)
    assert np.any(stroke_sign(st.dpsi, st.ddpsi) < 0)
    psi_f = case.kinematics.flapping_amplitude(38.5)
    base = Coefficients(cl_h2=0.2, cd_h2=-0.1, x_velocity_translational=0.75)
    names = ("cl0", "cl1", "cd0", "cd1", "cl_h2", "cd_h2", "cm_a", "cm_b", "x_cp_translational")
    ref = wing_loads(st, el, psi_f, RHO, base)["translational"]

    params = {
        n: torch.tensor(getattr(base, n), dtype=torch.float64, requires_grad=True) for n in names
    }
    out = wing_loads(*_on_torch(st, el), psi_f, RHO, base.replace(**params))["translational"]
    sym = {n: pt.dscalar(n) for n in names}
    sym_out = wing_loads(st, el, psi_f, RHO, base.replace(**sym))["translational"]
    fn = pytensor.function(list(sym.values()), [sym_out[k] for k in ("F_zeta", "F_eta", "M_xi")])
    got_pt = fn(*[getattr(base, n) for n in names])
    for key, b in zip(("F_zeta", "F_eta", "M_xi"), got_pt):
        scale = np.max(np.abs(ref[key]))
        assert np.max(np.abs(out[key].detach().numpy() - ref[key])) <= 1e-12 * scale
        assert np.max(np.abs(b - ref[key])) <= 1e-12 * scale
    out["F_zeta"].sum().backward()
    h = 1e-6
    fd = (
        np.sum(
            wing_loads(st, el, psi_f, RHO, base.replace(cl_h2=0.2 + h))["translational"]["F_zeta"]
        )
        - np.sum(
            wing_loads(st, el, psi_f, RHO, base.replace(cl_h2=0.2 - h))["translational"]["F_zeta"]
        )
    ) / (2 * h)
    assert float(params["cl_h2"].grad) == pytest.approx(fd, rel=1e-6)
