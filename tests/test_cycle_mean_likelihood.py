"""The cycle-mean observation of calib.likelihood: what it returns, its errors, and that it holds
the calibrated cycle mean on synthetic data whose shape the physics cannot match."""

import numpy as np
import pytest

pytest.importorskip("pymc")

from conftest import DICKINSON_PARAMS as PARAMS  # noqa: E402
from conftest import HOVER_T as T  # noqa: E402
from conftest import symmetric_hover_run  # noqa: E402

from calib import likelihood as lik  # noqa: E402
from calib.data import synthetic_case  # noqa: E402
from calib.model import (  # noqa: E402
    CalibrationCase,
    CalibrationError,
    CalibrationSpec,
    build,
    mean_model,
)
from calib.priors import Prior  # noqa: E402


def test_cycle_mean_observations_are_the_means_with_relative_sd():
    t = np.arange(200) / 200
    obs = {
        "a": 2.0 + np.sin(2 * np.pi * t),
        "b": -0.5 + 3 * np.cos(2 * np.pi * t),
        "c": 0.1 + np.sin(2 * np.pi * t),
    }  # |mean| 0.14 RMS: left out
    out = lik.cycle_mean_observations(obs, 0.05)
    assert set(out) == {"a", "b"}
    assert out["a"] == pytest.approx((2.0, 0.1), rel=1e-12)
    assert out["b"] == pytest.approx((-0.5, 0.025), rel=1e-12)
    assert set(lik.cycle_mean_observations(obs, 0.05, min_over_rms=0.0)) == {"a", "b", "c"}
    for bad in (0.0, -0.1, np.nan):
        with pytest.raises(CalibrationError, match="relative sd"):
            lik.cycle_mean_observations(obs, bad)


def _map_mean(case, means):
    from calib.compat import pm

    c = CalibrationCase(
        case.name,
        case.t,
        case.observed,
        case.units,
        case.responses,
        case.run,
        case.provenance,
        means,
    )
    spec = CalibrationSpec((c,), family="dickinson", likelihood="periodic", terms=())
    with build(spec):
        point = pm.find_MAP(progressbar=False, seed=0)
    params = {k: float(point[k]) for k in spec.priors if k in point}
    params.update({k: v for k, v in spec.priors.items() if not isinstance(v, Prior)})
    return float(np.mean(mean_model(case.responses, params, "dickinson")["Fz"]))


@pytest.mark.slow
def test_held_cycle_mean_is_recovered_where_the_shape_cannot_be():
    """Data: the physics plus a zero-mean low-harmonic shape it cannot follow (below the
    periodic discrepancy's K_MIN, so only the white noise sees it) and a mean offset. Fitted
    without the cycle-mean observation, the mean misses by more than 3%; with it (sd 1%), it
    is recovered to within 2% (two MAP fits: about 40 s of CPU, mostly compilation)."""
    run = symmetric_hover_run(("Fz",), T)
    rng = np.random.default_rng(3)
    case = synthetic_case("syn", run, T, PARAMS, "dickinson", 0.02, 0.0, rng)
    y = case.observed["Fz"]
    phase = np.arange(T.size) / T.size
    s = float(np.std(y))
    y = y + 0.4 * s * np.cos(2 * np.pi * 3 * phase + 0.5) + 0.15 * abs(float(np.mean(y)))
    case = CalibrationCase(
        case.name, case.t, {"Fz": y}, case.units, case.responses, case.run, case.provenance
    )
    target = float(np.mean(y))
    free = _map_mean(case, {})
    held = _map_mean(case, lik.cycle_mean_observations({"Fz": y}, 0.01))
    assert abs(free / target - 1) > 0.03
    assert abs(held / target - 1) < 0.02
