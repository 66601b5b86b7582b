"""The physics exists once: the same functions on NumPy, PyTensor (the sampler's backend) and
torch agree to 1e-12, and their gradients are right."""

import numpy as np
import pytest
from conftest import make_case

from ubet import Coefficients
from ubet.frames import stroke_sign
from ubet.simulate import wing_loads

# c_rot, added_mass_pitch_factor and x_velocity_translational default to None (the last a
# setting, its backends: tests/test_chord_point.py); spanwise_drag has no effect in hover; the
# spline weights are tuples (empty by default; their backends: tests/test_spline.py)
#: a viscosity for the symbolic skin-friction coefficient (0 in the numbers compared)
NU = 1.5e-5

FREE = [
    n
    for n in Coefficients.names()
    if n
    not in (
        "c_rot",
        "added_mass_pitch_factor",
        "x_velocity_translational",
        "spanwise_drag",
        "cl_spline",
        "cd_spline",
        "delay_time",
    )
]


@pytest.fixture(scope="module")
def setup():
    case = make_case(n_time=300, n_span=30)
    el = case.wing.elements(30)
    t = np.arange(300) / (300 * 38.5)
    st = case.kinematics.evaluate(t, 38.5, el.r / case.wing.span)
    sg = stroke_sign(st.dpsi, st.ddpsi)
    psi_f = case.kinematics.flapping_amplitude(38.5)
    ref = wing_loads(st, el, psi_f, 1.225, Coefficients())
    return st, el, sg, psi_f, ref


def _flat(loads):
    """Every load of every component (the body-frame triples by component), F_zeta first."""
    return [
        a
        for comp in loads.values()
        for v in comp.values()
        for a in (v if isinstance(v, tuple) else (v,))
    ]


def test_pytensor_matches_numpy(setup):
    pytensor = pytest.importorskip("pytensor")
    import pytensor.tensor as pt

    st, el, sg, psi_f, ref = setup
    sym = {n: pt.dscalar(n) for n in FREE}
    out = wing_loads(st, el, psi_f, 1.225, Coefficients(**sym), viscosity=NU)
    fn = pytensor.function(list(sym.values()), _flat(out))
    got = fn(*[getattr(Coefficients(), n) for n in FREE])
    for a, b in zip(got, _flat(ref)):
        scale = max(np.max(np.abs(b)), 1e-300)
        assert np.max(np.abs(a - b)) <= 1e-12 * scale


def test_pytensor_gradient_matches_finite_differences(setup):
    pytensor = pytest.importorskip("pytensor")
    import pytensor.tensor as pt

    st, el, sg, psi_f, _ = setup
    sym = {n: pt.dscalar(n) for n in FREE}
    out = wing_loads(st, el, psi_f, 1.225, Coefficients(**sym), viscosity=NU)
    objective = sum(pt.sum(v**2) for v in _flat(out)[:3]) * 1e6
    grad = pytensor.function(
        list(sym.values()),
        pytensor.grad(objective, list(sym.values()), disconnected_inputs="ignore"),
    )
    base = Coefficients()
    g = grad(*[getattr(base, n) for n in FREE])

    def value(co):
        return sum(np.sum(v**2) for v in _flat(wing_loads(st, el, psi_f, 1.225, co))[:3]) * 1e6

    for name in ("cl0", "cl_rate", "cd1", "cd_shift_deg", "added_mass_factor"):
        h = 1e-6 * max(1.0, abs(getattr(base, name)))
        fd = (
            value(base.replace(**{name: getattr(base, name) + h}))
            - value(base.replace(**{name: getattr(base, name) - h}))
        ) / (2 * h)
        assert g[FREE.index(name)] == pytest.approx(fd, rel=1e-6, abs=1e-9), name


def test_torch_matches_numpy_and_has_gradients(setup):
    torch = pytest.importorskip("torch")
    from ubet.simulate import _on_torch

    st, el, sg, psi_f, ref = setup
    params = {
        n: torch.tensor(float(getattr(Coefficients(), n)), dtype=torch.float64, requires_grad=True)
        for n in FREE
    }
    out = wing_loads(*_on_torch(st, el), psi_f, 1.225, Coefficients(**params), viscosity=NU)
    for i, (a, b) in enumerate(zip(_flat(out), _flat(ref))):
        scale = max(np.max(np.abs(b)), 1e-300)
        err = np.max(np.abs(a.detach().numpy() - b))
        assert err <= 1e-12 * scale, (i, err, scale)
    # implicit-function gradient through the induced-velocity solve vs finite differences
    total = out["translational"]["F_zeta"].sum()
    total.backward()
    base = Coefficients()
    h = 1e-6
    fd = (
        np.sum(
            wing_loads(st, el, psi_f, 1.225, base.replace(cd0=base.cd0 + h))["translational"][
                "F_zeta"
            ]
        )
        - np.sum(
            wing_loads(st, el, psi_f, 1.225, base.replace(cd0=base.cd0 - h))["translational"][
                "F_zeta"
            ]
        )
    ) / (2 * h)
    assert float(params["cd0"].grad) == pytest.approx(fd, rel=1e-6), (params["cd0"].grad, fd)


def test_simulate_engines_agree():
    pytest.importorskip("torch")
    from ubet import simulate

    case = make_case()
    a, b = simulate(case, engine="numpy"), simulate(case, engine="torch")
    for name in ("L", "D", "M_f", "Y", "M"):
        scale = float(np.abs(a[name]).max())
        assert float(np.abs(a[name] - b[name]).max()) <= 1e-12 * scale


def _twisted_rigid_motion():
    """A right wing with all three angles moving, a tilted stroke plane, a body attitude, a
    free stream and a twist that varies over the span and in time."""
    from ubet import FourierSeries
    from ubet.rigid import WingAngleMotion
    from ubet.sections import Twist

    motion = WingAngleMotion(
        FourierSeries(0.1, [1.0], [0.2]),
        FourierSeries(0.4, [0.3], [0.1]),
        FourierSeries(0.05, [0.1], [0.0]),
        side="right",
        stroke_plane=0.3,
        body_attitude=(0.1, 0.2, 0.05),
        free_stream=(0.3, 1.0, -0.2),
    )
    t = np.linspace(0.0, 0.5, 40, endpoint=False)
    M, dM, ddM = motion.rotation(t, 2.0)
    r = np.linspace(0.05, 0.95, 7)
    w = 4.0 * np.pi
    twist = Twist(
        0.2 * r[:, None] * np.sin(w * t),
        0.2 * w * r[:, None] * np.cos(w * t),
        -0.2 * w**2 * r[:, None] * np.sin(w * t),
    )
    return (M, dM, ddM, r, 0.2 + 0.05 * r, 0.03 + 0.0 * r, motion.free_stream_body(), twist)


def _flat_kinematics(sk):
    """The section kinematics' scalars and vector components (not the rotation, the input), in
    a fixed order, without the components that are the number 0."""
    return [
        c
        for k in sorted(sk)
        if k != "rotation"
        for c in (sk[k] if isinstance(sk[k], tuple) else (sk[k],))
        if not isinstance(c, float)
    ]


def test_section_kinematics_on_every_backend():
    """The one motion path's section kinematics (a general twisted rigid motion in a free
    stream) give the same values on NumPy, torch and PyTensor."""
    from ubet.sections import Twist, section_kinematics

    M, dM, ddM, r, chord, x_f, u, tw = _twisted_rigid_motion()
    ref = _flat_kinematics(section_kinematics(M, dM, ddM, r, chord, x_f, u, tw))
    got = {}
    torch = pytest.importorskip("torch")

    def t(a):
        return torch.from_numpy(np.ascontiguousarray(a, dtype=float))

    sk = section_kinematics(
        t(M),
        t(dM),
        t(ddM),
        t(r),
        t(chord),
        t(x_f),
        u,
        Twist(t(tw.delta), t(tw.ddelta), t(tw.dddelta)),
    )
    got["torch"] = [np.broadcast_to(v.numpy(), a.shape) for v, a in zip(_flat_kinematics(sk), ref)]
    pytensor = pytest.importorskip("pytensor")
    import pytensor.tensor as pt

    sym = [
        pt.dtensor3("M"),
        pt.dtensor3("dM"),
        pt.dtensor3("ddM"),
        pt.dmatrix("delta"),
        pt.dmatrix("ddelta"),
        pt.dmatrix("dddelta"),
    ]
    sk = section_kinematics(*sym[:3], r, chord, x_f, u, Twist(*sym[3:]))
    outs = [pt.as_tensor_variable(v) for v in _flat_kinematics(sk)]
    fn = pytensor.function(sym, outs, on_unused_input="ignore", mode="FAST_COMPILE")
    got["pytensor"] = [
        np.broadcast_to(v, a.shape)
        for v, a in zip(fn(M, dM, ddM, tw.delta, tw.ddelta, tw.dddelta), ref)
    ]
    assert len(ref) == 23  # 12 scalars, v_wing, v_axis_wing, e_eta, e_zeta, e_xi: 3+3+2+2+1
    for backend, values in got.items():
        for i, (a, b) in enumerate(zip(values, ref)):
            scale = max(np.max(np.abs(b)), 1e-300)
            assert np.max(np.abs(a - b)) <= 1e-12 * scale, (backend, i)


@pytest.mark.parametrize("name", ["numpy", "torch"])
def test_lift_drag_derivatives_and_values_alone(name):
    """lift_drag's derivatives match central differences (with harmonics), and
    ``derivatives=False`` gives the same C_L, C_D bit for bit without computing them."""
    from ubet.backend import namespace
    from ubet.coefficients import lift_drag

    params = (
        Coefficients()
        .replace(cl_h4=0.2, cl_h6=-0.05, cd_h2=0.1, cd_h8=0.03, cl_shift_deg=3.0)
        .lift_drag_params()
    )
    alpha = np.linspace(-1.5, 1.5, 41)
    if name == "torch":
        torch = pytest.importorskip("torch")
        alpha = torch.from_numpy(alpha)
    xp = namespace(alpha)
    cl, cd, dcl, dcd = lift_drag(alpha, *params, xp=xp)
    cl0, cd0, none_l, none_d = lift_drag(alpha, *params, xp=xp, derivatives=False)
    assert none_l is None and none_d is None
    np.testing.assert_array_equal(np.asarray(cl0), np.asarray(cl))
    np.testing.assert_array_equal(np.asarray(cd0), np.asarray(cd))
    h = 1e-6
    hi = lift_drag(alpha + h, *params, xp=xp, derivatives=False)
    lo = lift_drag(alpha - h, *params, xp=xp, derivatives=False)
    for d, i in ((dcl, 0), (dcd, 1)):
        np.testing.assert_allclose(
            np.asarray(d), (np.asarray(hi[i]) - np.asarray(lo[i])) / (2 * h), rtol=1e-7, atol=1e-8
        )


@pytest.mark.parametrize("name", ["numpy", "torch"])
def test_translational_force_without_induced_velocity(name):
    """``phi`` None (no induced velocity) gives the values of phi = 0 exactly, on either
    backend, with harmonics in the curves."""
    from ubet import forces

    co = Coefficients().replace(cl_h4=0.2, cd_h2=0.1, cl_shift_deg=3.0)
    rng = np.random.default_rng(3)
    theta, v_t = rng.uniform(0.0, np.pi, (7, 50)), rng.uniform(0.0, 2.0, (7, 50))
    chord = rng.uniform(0.01, 0.02, (7, 1))
    if name == "torch":
        torch = pytest.importorskip("torch")
        theta, v_t, chord = (torch.from_numpy(a) for a in (theta, v_t, chord))
    zero = 0.0 * theta
    for stroke in (1.0, -1.0):
        got = forces.translational_force(None, theta, v_t, stroke, chord, 1.2, co)
        want = forces.translational_force(zero, theta, v_t, stroke, chord, 1.2, co)
        for g, w in zip(got, want):
            np.testing.assert_array_equal(np.asarray(g), np.asarray(w))


def test_spanwise_outflow_on_every_backend(setup):
    """The spanwise outflow (along the span: in the body-frame force) is the same on NumPy,
    torch (with its gradient) and PyTensor (symbolic coefficient) to 1e-12."""
    torch = pytest.importorskip("torch")
    pytensor = pytest.importorskip("pytensor")
    import pytensor.tensor as pt

    from ubet.simulate import _on_torch

    st, el, _, psi_f, _ = setup
    base = Coefficients(spanwise_outflow=0.3)
    ref = np.stack(wing_loads(st, el, psi_f, 1.225, base)["translational"]["F_body"])
    off = np.stack(wing_loads(st, el, psi_f, 1.225, Coefficients())["translational"]["F_body"])
    assert np.max(np.abs(ref - off)) > 1e-3 * np.max(np.abs(ref))
    c = torch.tensor(0.3, dtype=torch.float64, requires_grad=True)
    out = wing_loads(*_on_torch(st, el), psi_f, 1.225, base.replace(spanwise_outflow=c))
    got = torch.stack(out["translational"]["F_body"])
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(got.detach().numpy() - ref)) <= 1e-12 * scale
    got.sum().backward()  # linear in C_so: the gradient is the response at C_so = 1, i.e. /0.3
    assert float(c.grad) == pytest.approx(np.sum(ref - off) / 0.3, rel=1e-9)
    sym = pt.dscalar("c_so")
    sym_out = wing_loads(st, el, psi_f, 1.225, base.replace(spanwise_outflow=sym))
    fn = pytensor.function([sym], list(sym_out["translational"]["F_body"]))
    np.testing.assert_allclose(np.stack(fn(0.3)), ref, rtol=0, atol=1e-12 * scale)


def test_skin_friction_on_every_backend(setup):
    """The skin friction (along the chord and the span) is the same on NumPy, torch (with its
    gradient) and PyTensor (symbolic coefficient) to 1e-12."""
    torch = pytest.importorskip("torch")
    pytensor = pytest.importorskip("pytensor")
    import pytensor.tensor as pt

    from ubet.simulate import _on_torch

    st, el, _, psi_f, _ = setup
    nu, base = 1e-3, Coefficients(skin_friction=0.8)

    def loads(*state, co):
        return wing_loads(*state, psi_f, 1.225, co, viscosity=nu)["translational"]["F_body"]

    ref = np.stack(loads(st, el, co=base))
    off = np.stack(loads(st, el, co=Coefficients()))
    assert np.max(np.abs(ref - off)) > 1e-3 * np.max(np.abs(ref))
    c = torch.tensor(0.8, dtype=torch.float64, requires_grad=True)
    got = torch.stack(loads(*_on_torch(st, el), co=base.replace(skin_friction=c)))
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(got.detach().numpy() - ref)) <= 1e-12 * scale
    got.sum().backward()  # linear in C_f: the gradient is the response at C_f = 1
    assert float(c.grad) == pytest.approx(np.sum(ref - off) / 0.8, rel=1e-9)
    sym = pt.dscalar("c_f")
    fn = pytensor.function([sym], list(loads(st, el, co=base.replace(skin_friction=sym))))
    np.testing.assert_allclose(np.stack(fn(0.8)), ref, rtol=0, atol=1e-12 * scale)


def test_skipped_zero_terms_equal_the_computed_terms(setup):
    """A term whose coefficients are exactly 0.0 is skipped (the unit responses of a
    calibration: one term on, every other 0.0); the skip changes no load. Every unit-response
    coefficient set of the default library, on NumPy (skipped) against torch with the zeros as
    tensors (every term computed), to 1e-12 of the loads' scale (at least the default loads');
    induced velocity off, as fitted (with C_L = C_D = 0, Eq. (1) has no unique root)."""
    torch = pytest.importorskip("torch")

    from calib.model import ZERO, terms_for
    from calib.priors import LIBRARY_TERMS
    from ubet.simulate import _on_torch

    st, el, _, psi_f, default = setup
    tstate = _on_torch(st, el)
    floor = max(float(np.max(np.abs(a))) for a in _flat(default))  # spanwise drag: 0 in hover
    for term in terms_for("fourier", tuple(LIBRARY_TERMS)):
        for cp in (None, term.cp) if term.cp else (None,):
            values = {**ZERO, **term.coefficients, **({cp: 1.0} if cp else {})}
            co = Coefficients(**values)
            ref = _flat(wing_loads(st, el, psi_f, 1.225, co, False, viscosity=NU))
            as_tensors = {
                k: torch.tensor(v, dtype=torch.float64) if v == 0.0 else v
                for k, v in values.items()
            }
            got = _flat(
                wing_loads(*tstate, psi_f, 1.225, co.replace(**as_tensors), False, viscosity=NU)
            )
            scale = max(float(np.max(np.abs(a))) for a in ref)
            assert scale > 0, term.name
            scale = max(scale, floor)
            for a, b in zip(ref, got, strict=True):
                np.testing.assert_allclose(
                    b.detach().numpy(), a, rtol=0, atol=1e-12 * scale, err_msg=term.name
                )
