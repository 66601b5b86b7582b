"""The physics exists once: the same functions on NumPy, PyTensor (the sampler's backend) and
torch agree to 1e-12, and their gradients are right."""

import numpy as np
import pytest
from conftest import make_case

from ubet import Coefficients
from ubet.frames import stroke_sign
from ubet.simulate import wing_loads

# c_rot and added_mass_pitch_factor default to None; spanwise_drag has no effect in hover
FREE = [n for n in Coefficients.names()
        if n not in ("c_rot", "added_mass_pitch_factor", "spanwise_drag")]


@pytest.fixture(scope="module")
def setup():
    case = make_case(n_time=300, n_span=30)
    el = case.wing.elements(30)
    t = np.arange(300) / (300 * 38.5)
    st = case.kinematics.evaluate(t, 38.5, el.r / case.wing.span)
    sg = stroke_sign(st.dpsi, st.ddpsi)
    psi_f = case.kinematics.flapping_amplitude(38.5)
    ref = wing_loads(st, el, sg, psi_f, 1.225, Coefficients())
    return st, el, sg, psi_f, ref


def _flat(loads):
    return [v for comp in loads.values() for v in comp]


def test_pytensor_matches_numpy(setup):
    pytensor = pytest.importorskip("pytensor")
    import pytensor.tensor as pt

    st, el, sg, psi_f, ref = setup
    sym = {n: pt.dscalar(n) for n in FREE}
    out = wing_loads(st, el, sg, psi_f, 1.225, Coefficients(**sym))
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
    out = wing_loads(st, el, sg, psi_f, 1.225, Coefficients(**sym))
    objective = sum(pt.sum(v**2) for v in _flat(out)[:3]) * 1e6
    grad = pytensor.function(list(sym.values()),
                             pytensor.grad(objective, list(sym.values()),
                                           disconnected_inputs="ignore"))
    base = Coefficients()
    g = grad(*[getattr(base, n) for n in FREE])

    def value(co):
        return sum(np.sum(v**2) for v in _flat(wing_loads(st, el, sg, psi_f, 1.225, co))[:3]) * 1e6

    for name in ("cl0", "cl_rate", "cd1", "cd_shift_deg", "added_mass_factor"):
        h = 1e-6 * max(1.0, abs(getattr(base, name)))
        fd = (value(base.replace(**{name: getattr(base, name) + h}))
              - value(base.replace(**{name: getattr(base, name) - h}))) / (2 * h)
        assert g[FREE.index(name)] == pytest.approx(fd, rel=1e-6, abs=1e-9), name


def test_torch_matches_numpy_and_has_gradients(setup):
    torch = pytest.importorskip("torch")
    from ubet.simulate import _on_torch

    st, el, sg, psi_f, ref = setup
    params = {n: torch.tensor(float(getattr(Coefficients(), n)), dtype=torch.float64,
                              requires_grad=True) for n in FREE}
    out = wing_loads(*_on_torch(st, el, sg), psi_f, 1.225, Coefficients(**params))
    for i, (a, b) in enumerate(zip(_flat(out), _flat(ref))):
        scale = max(np.max(np.abs(b)), 1e-300)
        err = np.max(np.abs(a.detach().numpy() - b))
        assert err <= 1e-12 * scale, (i, err, scale)
    # implicit-function gradient through the induced-velocity solve vs finite differences
    total = out["translational"][0].sum()
    total.backward()
    base = Coefficients()
    h = 1e-6
    fd = (np.sum(wing_loads(st, el, sg, psi_f, 1.225, base.replace(cd0=base.cd0 + h))
                 ["translational"][0])
          - np.sum(wing_loads(st, el, sg, psi_f, 1.225, base.replace(cd0=base.cd0 - h))
                   ["translational"][0])) / (2 * h)
    assert float(params["cd0"].grad) == pytest.approx(fd, rel=1e-6), (params["cd0"].grad, fd)


def test_simulate_engines_agree():
    pytest.importorskip("torch")
    from ubet import simulate

    case = make_case()
    a, b = simulate(case, engine="numpy"), simulate(case, engine="torch")
    for name in ("L", "D", "M_f", "Y", "M"):
        scale = float(np.abs(a[name]).max())
        assert float(np.abs(a[name] - b[name]).max()) <= 1e-12 * scale
