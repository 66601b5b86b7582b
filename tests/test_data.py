"""The bundled data: every case file loads, every time history reads with units and covers one
wingbeat, every bundled configuration parses."""

import numpy as np
import pytest
from conftest import REFDATA, ROOT

from ubet.io import load_case
from ubet.io.reference import read_csv

UVLM = sorted((ROOT / "data" / "reference_uvlm").glob("*.toml"))


@pytest.mark.parametrize("path", UVLM, ids=[p.stem for p in UVLM])
def test_uvlm_cases_load_with_one_wingbeat_of_loads(path):
    case = load_case(path)
    f = case.conditions.frequency
    hist = read_csv(path.with_suffix(".csv"), frequency=f)
    assert {"L", "D"} <= set(hist.channels)
    assert hist.units["L"] == "N" and hist.units["D"] == "N"
    span = (hist.time[-1] - hist.time[0]) * f
    assert 0.9 < span < 1.0 + 1e-9
    assert np.all(np.isfinite(hist.channel("L")))


def test_there_are_enough_uvlm_cases_for_a_held_out_split():
    assert len(UVLM) >= 6


@pytest.mark.parametrize(
    "name", ["calibration/housefly.toml", "calibration/robofly.toml", "surrogate/wabbit.toml"]
)
def test_bundled_configurations_parse(name):
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    pytest.importorskip("pymc")
    path = ROOT / "data" / name
    if name.startswith("calibration"):
        from calib.config import load_config

        spec = load_config(path)
        want = ["F_vertical"] if "robofly" in name else ["Fx", "Fy", "Fz"]
        assert list(spec.cases[0].observed) == want
        assert all(v.size == 200 for v in spec.cases[0].observed.values())
    else:
        from surrogates.train import residual_cases_from_config

        cases, opts = residual_cases_from_config(path)
        assert len(cases) == 2 and opts["n_members"] == 5
