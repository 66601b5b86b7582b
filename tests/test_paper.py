"""The paper's three cases (reconstructed kinematics and planform) against its UBET column.

The kinematics and the planform are reconstructions (ubet/data/paper_kubeetle/README.md), so the
issue's aim is agreement within 15% on L+, D+ and M_f+ and the sign of the mean M+ for the
nose-up and nose-down cases. Where a case misses, the test is an expected failure with the
measured number in its reason, so that the miss stays visible."""

import pytest
from conftest import PAPER_DATA

from ubet.paper import CASES, read_tables, run_paper


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    return {(r["case"], r["quantity"]): r for r in run_paper(out, PAPER_DATA, figures=False)}


KNOWN_MISSES = {("chi_m10", "M_f+"): "ours -1.37 vs the paper's -1.63 (+15.8%)"}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("quantity", ["L+", "D+", "M_f+"])
def test_within_15_percent_of_the_papers_ubet(rows, case, quantity, request):
    if (case, quantity) in KNOWN_MISSES:
        request.applymarker(pytest.mark.xfail(reason=KNOWN_MISSES[(case, quantity)], strict=True))
    row = rows[(case, quantity)]
    assert abs(row["diff_percent"]) <= 15.0, row


@pytest.mark.parametrize("case, sign", [("chi_m10", -1), ("chi_p20", 1)])
def test_sign_of_mean_pitching_moment_about_cg(rows, case, sign):
    assert sign * rows[(case, "M+")]["ours"] > 0
    assert sign * rows[(case, "M+")]["ubet"] > 0


def test_tables_file_is_complete():
    tables = read_tables(PAPER_DATA)
    assert len(tables) == 18
    assert {r["quantity"] for r in tables} == {"L+", "D+", "M_f+", "Z+", "Y+", "M+"}
