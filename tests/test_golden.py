"""Golden values of a pinned case: the bundled chi = 0 KUBeetle case at 200 x 40, NumPy engine.

Recorded from this implementation after the closed-form, invariant and paper checks passed; a
change here means the model changed, which must be deliberate (update the numbers with a
reason in the commit)."""

import dataclasses

import numpy as np
import pytest
from conftest import PAPER_DATA

from ubet import Discretisation, simulate
from ubet.io import load_case

GOLDEN = {  # cycle means: total, translational, rotational, added_mass
    "L_plus": [2.05160484317, 1.66348822191, -1.37518449618e-06, 0.388117996445],
    "D_plus": [3.23031332638, 2.33746728086, 6.52917164778e-12, 0.892846045517],
    "M_f_plus": [-1.4481369004, -0.907204946794, -4.41465447532e-12, -0.540931953605],
    "Y_plus": [0.110130950347, 0.0923623156741, -6.26061048634e-05, 0.0178312407778],
    "M_plus": [-0.013362812285, 0.00570710934879, -0.0351127848753, 0.0160428632415],
}


@pytest.fixture(scope="module")
def pinned():
    case = load_case(PAPER_DATA / "chi_0.toml")
    return simulate(
        dataclasses.replace(case, discretisation=Discretisation(200, 40)), engine="numpy"
    )


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_cycle_means(pinned, name):
    np.testing.assert_allclose(
        pinned[name].mean("time").values, GOLDEN[name], rtol=1e-9, atol=1e-12
    )


def test_instantaneous_values(pinned):
    total = pinned.sel(component="total")
    assert float(total.L.values[50]) == pytest.approx(0.04565947995048307, rel=1e-9)
    assert float(total.M_f.values[120]) == pytest.approx(-0.000570467525239019, rel=1e-9)
