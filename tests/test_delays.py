"""The delays of the reversal forces (ubet.sections.time_lag, delayed_part; the coefficients
delay_*): the lag against closed forms, the delayed model against the undelayed one lagged
by hand, and the errors of a grid or value it cannot take."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import rectangle
from test_rigid import _forward_motion, _twist

from ubet import Coefficients
from ubet.coefficients import DELAY_FIELDS, NO_TERMS
from ubet.errors import CoefficientError, UBETError
from ubet.rigid import simulate_rigid
from ubet.sections import periodic_lag, time_lag

TERMS = dict(rotational_drag=2.1, added_mass_tangential=0.7, added_mass_pitch_chordwise=0.6)
NO_DELAY = {field: 0.0 for field in DELAY_FIELDS}


@pytest.mark.parametrize("n", [40, 41, 200])
def test_the_periodic_lag_of_a_harmonic_is_its_first_order_response(n):
    """Harmonic m comes out times 1 / (1 + 2 pi i m tau), the steady response of
    y' = (x - y) / tau; the cycle mean is kept."""
    tau, t = 0.03, np.arange(n) / n
    L = periodic_lag(n, tau)
    for m in (0, 1, 3, (n - 1) // 2):
        gain = 1.0 / (1.0 + 2j * np.pi * m * tau)
        x = np.exp(2j * np.pi * m * t)
        for part in (np.real, np.imag):
            np.testing.assert_allclose(L(part(x)), part(gain * x), atol=1e-13)
            np.testing.assert_allclose(L.matrix @ part(x), part(gain * x), atol=1e-13)
    np.testing.assert_allclose(L.matrix.sum(axis=0), 1.0, atol=1e-13)


def _from_rest(t, x_of, tau, start=0.0, n=100_000):
    """y' = (x - y) / tau from y(start) = 0, integrated exactly for x linear over fine steps."""
    s = start + np.arange(n + 1) / n * (t[-1] - start)
    x = x_of(s)
    decay = np.exp(-(s[1] - s[0]) / tau)
    y = np.zeros_like(s)
    for i in range(1, s.size):
        y[i] = decay * y[i - 1] + (1 - decay) * 0.5 * (x[i] + x[i - 1])
    return np.interp(t, s, y)


@pytest.mark.parametrize("grid", ["mid", "start"])
def test_the_lag_after_a_start_from_rest_is_zero_at_the_start(grid):
    """With a start from rest at t = 0 the lag of a periodic signal is the solution of the
    lag's equation from y = 0 then (integrated finely here), on wingbeat 0 and, where it has
    decayed, wingbeat 1; frequency 4 Hz, tau = 0.05 wingbeats."""
    f, tau, n = 4.0, 0.05, 160
    for k in (0, 1):
        t = (k + (np.arange(n) + (0.5 if grid == "mid" else 0.0)) / n) / f

        def x_of(s):
            return 1.0 + np.cos(2 * np.pi * f * s) + 0.4 * np.sin(6 * np.pi * f * s)

        lag = time_lag(t, f, tau, start=0.0)
        want = _from_rest(t, x_of, tau / f)
        np.testing.assert_allclose(lag(x_of(t)), want, atol=1e-7)
        np.testing.assert_allclose(lag.matrix @ x_of(t), want, atol=1e-7)


def _simulate(co, t, f=2.0):
    wing = rectangle(span=1.0, chord=0.3)
    return simulate_rigid(_forward_motion(), wing, f, coefficients=co, t=t, n_span=14, twist=_twist)


@pytest.mark.parametrize("n_beats, x_point", [(1, None), (2, None), (1, 0.75)])
def test_a_delayed_term_is_its_undelayed_loads_partly_lagged(n_beats, x_point):
    """On a forward-flight motion with twist and free stream: the model with the three delays
    equals the undelayed model plus a (lag(L_k) - L_k) of each delayed term k alone (the lag
    applied by hand to its outputs), in the global force and moment, the moment about the span
    and the power, total and per component; the wing-frame force is the same vector as the
    body-frame one; the cycle means are those of the undelayed model. Also with the
    translational force on the three-quarter chord's velocity (``x_point``)."""
    f, n = 2.0, 120
    t = np.arange(n * n_beats) / (n * f)
    fractions = dict(
        delay_rotational_drag=0.4,
        delay_added_mass_tangential=1.0,
        delay_added_mass_pitch_chordwise=0.7,
    )
    co = Coefficients(**TERMS, **fractions, delay_time=0.04, x_velocity_translational=x_point)
    on, off = _simulate(co, t), _simulate(co.replace(**NO_DELAY), t)
    L = time_lag(t, f, 0.04).matrix
    want = {v: off[v].values.copy() for v in ("F_global", "M_global", "M_xi", "P_aero")}
    for field, term in DELAY_FIELDS.items():
        alone = _simulate(co.replace(**{**NO_TERMS, **NO_DELAY, term: TERMS[term]}), t)
        comp = "rotational" if term == "rotational_drag" else "added_mass"
        for v in want:
            x = alone[v].sel(component=comp).values
            lagged = np.moveaxis(L @ np.moveaxis(x, 0, -2), -2, 0) if x.ndim == 2 else L @ x
            extra = fractions[field] * (lagged - x)
            for c in ("total", comp):
                i = list(on.component.values).index(c)
                want[v][i] += extra
    for v, w in want.items():
        scale = np.max(np.abs(w))
        assert np.max(np.abs(on[v].values - w)) <= 1e-12 * scale, v
        np.testing.assert_allclose(
            on[v].mean("time").values, off[v].mean("time").values, atol=1e-12 * scale
        )
    assert not np.allclose(on["F_global"].values, off["F_global"].values)
    np.testing.assert_allclose(
        np.linalg.norm(on["F_wing"].values, axis=-1),
        np.linalg.norm(on["F_body"].values, axis=-1),
        rtol=1e-12,
        atol=1e-12 * np.max(np.abs(on["F_body"].values)),
    )


def test_the_paper_model_has_no_delay():
    """The delays act only where their term is on: the default coefficients (the paper's
    model, the three terms 0) give bit for bit what they give with the delays 0."""
    t = np.arange(100) / 200.0
    a, b = _simulate(Coefficients(), t), _simulate(Coefficients(**NO_DELAY), t)
    for v in ("F_global", "M_global", "M_xi", "P_aero"):
        np.testing.assert_array_equal(a[v].values, b[v].values)


def test_a_grid_the_lag_cannot_take_is_a_clear_error():
    """A delayed term on a grid that is not evenly spaced over whole wingbeats: one error that
    says what the grid must be; with the delays off the same grid runs."""
    t = np.linspace(0.0, 0.5, 61)  # 61 samples over 1.017 wingbeats at 2 Hz
    with pytest.raises(UBETError, match="evenly spaced samples over whole wingbeats"):
        _simulate(Coefficients(**TERMS), t)
    assert np.all(np.isfinite(_simulate(Coefficients(**TERMS, **NO_DELAY), t)["F_global"]))
    uneven = np.sort(np.r_[np.arange(59) / 120.0, 0.4999])
    with pytest.raises(UBETError, match="unevenly spaced"):
        time_lag(uneven, 2.0, 0.03)


@pytest.mark.parametrize(
    "change, match",
    [
        ({"delay_time": 0.0}, "delay_time is the time constant"),
        ({"delay_time": 2.0}, "in wingbeats and must lie in"),
        ({"delay_rotational_drag": 1.5}, "delay_rotational_drag is the delayed fraction"),
        ({"delay_added_mass_tangential": -0.1}, r"must lie in \[0, 1\]"),
    ],
)
def test_delay_settings_out_of_range_are_refused(change, match):
    with pytest.raises(CoefficientError, match=match):
        Coefficients(**change)


def test_the_delays_on_torch_equal_numpy_and_have_gradients():
    """The hover path on torch (the design gradients' path) with the delays gives NumPy's loads,
    and a gradient with respect to a delay fraction."""
    torch = pytest.importorskip("torch")
    from conftest import make_case

    from ubet.simulate import _hover_state, _on_torch, wing_loads

    case = make_case()
    _, el, state, _, psi_f = _hover_state(case)
    co = Coefficients(**TERMS)
    ref = wing_loads(state, el, psi_f, 1.225, co)
    a = torch.tensor(0.4, dtype=torch.float64, requires_grad=True)
    got = wing_loads(*_on_torch(state, el), psi_f, 1.225, co.replace(delay_rotational_drag=a))
    for c in ref:
        for k in ("F_zeta", "F_eta", "M_xi", "P"):
            np.testing.assert_allclose(
                got[c][k].detach().numpy(),
                ref[c][k],
                rtol=1e-10,
                atol=1e-12 * np.abs(ref[c][k]).max(),
            )
    (got["rotational"]["F_zeta"] ** 2).sum().backward()
    assert a.grad is not None and torch.isfinite(a.grad) and a.grad != 0


def test_a_posterior_saved_before_the_delays_predicts_without_them():
    """A posterior whose saved priors hold a delayed term but not its fraction (fitted before
    the delays) is read with that fraction fixed at 0, the model it was fitted with: its
    coefficients have no delay, and its predictions are those of the undelayed model."""
    import json
    import types

    import xarray as xr

    from calib.model import posterior_mean_coefficients, posterior_params
    from calib.priors import default_priors

    priors = {
        k: (v if isinstance(v, float) else {"dist": v.dist, **v.params})
        for k, v in default_priors("fourier").items()
        if k not in DELAY_FIELDS
    }
    means = {k: v if isinstance(v, float) else v.get("mu", 0.5) for k, v in priors.items()}
    post = xr.Dataset({k: (("chain", "draw"), np.full((1, 2), v)) for k, v in means.items()})
    old = types.SimpleNamespace(
        posterior=post, attrs={"priors": json.dumps(priors), "family": "fourier"}
    )
    params = posterior_params(old)
    assert {params[f] for f in DELAY_FIELDS} == {0.0}
    co = posterior_mean_coefficients(old)
    assert all(getattr(co, f) == 0.0 for f in DELAY_FIELDS)
    assert co.rotational_drag == pytest.approx(means["rotational_drag"])
