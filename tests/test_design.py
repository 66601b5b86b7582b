"""ubet.design: the differentiable cycle means are the forward model's (simulate, and the
rigid-wing path's aerodynamic power), and their autograd gradients match finite differences."""

import pytest

torch = pytest.importorskip("torch")

from ubet import simulate  # noqa: E402
from ubet.design import CHANNELS, HoverDesign  # noqa: E402
from ubet.io import load_case  # noqa: E402
from ubet.paper import DEFAULT_DATA  # noqa: E402
from ubet.rigid import HoverMotion, simulate_rigid  # noqa: E402

CHI0 = DEFAULT_DATA / "chi_0.toml"
POINT = {"stroke_amplitude_deg": 110.0, "rotation_amplitude_deg": 90.0, "frequency": 35.0}


@pytest.fixture(scope="module")
def design():
    torch.set_num_threads(1)
    return HoverDesign(load_case(CHI0), n_time=48, n_span=10)


def test_cycle_means_are_simulate_and_rigid_power(design):
    out = design.cycle_means(**POINT)
    case = design.case_at(**POINT)
    ds = simulate(case, engine="numpy").sel(component="total")
    for ch in ("L", "D", "M_f", "Z"):
        assert out[ch].item() == pytest.approx(float(ds[ch].mean()), rel=1e-12)
    rigid = simulate_rigid(
        HoverMotion(case.kinematics),
        case.wing,
        POINT["frequency"],
        case.conditions.density,
        case.coefficients,
        n_time=48,
        n_span=10,
    )
    assert out["P"].item() == pytest.approx(
        float(rigid.P_aero.sel(component="total").mean()), rel=1e-10
    )
    assert out["P"].item() > 0  # the flapping wing gives power to the air


def test_base_point_is_the_base_case(design):
    out = design.cycle_means()
    base = design.case_at(**design.base)
    ds = simulate(base, engine="numpy").sel(component="total")
    assert out["L"].item() == pytest.approx(float(ds.L.mean()), rel=1e-12)


@pytest.mark.parametrize("induced", [True, False])
def test_gradients_match_finite_differences(design, induced):
    d = design if induced else design.replace(induced_velocity=False)
    x = {k: torch.tensor(v, dtype=torch.float64, requires_grad=True) for k, v in POINT.items()}
    out = d.cycle_means(**x)
    for ch in CHANNELS:
        grads = torch.autograd.grad(out[ch], list(x.values()), retain_graph=True)
        for (name, v), g in zip(POINT.items(), grads):
            h = 1e-3 * v
            hi = d.cycle_means(**{**POINT, name: v + h})[ch].item()
            lo = d.cycle_means(**{**POINT, name: v - h})[ch].item()
            fd = (hi - lo) / (2 * h)
            scale = abs(out[ch].item()) / v
            assert g.item() == pytest.approx(fd, rel=1e-5, abs=1e-7 * scale), (ch, name)
