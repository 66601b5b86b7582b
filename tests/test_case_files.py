"""Case files (TOML): the schema, unknown keys, missing sections, bad values; conditions."""

import textwrap

import numpy as np
import pytest
from conftest import PAPER_DATA

from ubet import CaseFileError, Conditions, ConditionsError, GeometryError, KinematicsError
from ubet.io import load_case

GOOD = textwrap.dedent("""
    [case]
    name = "demo"

    [conditions]
    frequency = 30.0
    density = 1.2
    cg_position = [0.0, -0.005]

    [wing]
    span = 0.05
    r_over_R = [0.0, 0.5, 1.0]
    chord = [0.015, 0.015, 0.0]

    [kinematics]
    root_rotation_deg = 90.0

    [kinematics.psi_deg]
    a0 = 0.0
    a = [0.0]
    b = [50.0]

    [[kinematics.rotation_deg]]
    station = 0.5
    a0 = 90.0
    a = [30.0]
    b = [0.0]

    [coefficients]
    c_rot = 2.0

    [numerics]
    n_time = 100
    n_span = 20
""")


def write(tmp_path, text, name="case.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_good_case_loads(tmp_path):
    case = load_case(write(tmp_path, GOOD))
    assert case.name == "demo"
    assert case.conditions == Conditions(30.0, 1.2, 0.0, -0.005)
    assert case.coefficients.c_rot == 2.0
    assert case.discretisation.n_time == 100
    assert case.kinematics.stations == (0.5,)


def test_time_table_series(tmp_path):
    text = GOOD.replace(
        "a0 = 0.0\na = [0.0]\nb = [50.0]",
        "t_over_T = [0.0, 0.25, 0.5, 0.75, 1.0]\nvalue = [50, 0, -50, 0, 50]",
    )
    case = load_case(write(tmp_path, text))
    assert np.degrees(case.kinematics.flapping_amplitude(30.0)) == pytest.approx(100.0, rel=0.05)


def test_bundled_paper_cases_load():
    for name in ("chi_m10", "chi_0", "chi_p20"):
        case = load_case(PAPER_DATA / f"{name}.toml")
        assert case.conditions.frequency == 38.5
        assert case.wing.r2 == pytest.approx(0.030, rel=1e-6)


@pytest.mark.parametrize(
    "old, new, match",
    [
        ("[numerics]", "[numerix]", "unknown key 'numerix'.*Did you mean 'numerics'"),
        ("density = 1.2", "densty = 1.2", "unknown key 'densty' in \\[conditions\\].*density"),
        ("c_rot = 2.0", "c_rott = 2.0", "Did you mean 'c_rot'"),
        ("station = 0.5", "stationn = 0.5", "unknown key 'stationn'"),
    ],
)
def test_unknown_keys_name_the_valid_ones(tmp_path, old, new, match):
    with pytest.raises(CaseFileError, match=match):
        load_case(write(tmp_path, GOOD.replace(old, new)))


@pytest.mark.parametrize("section", ["conditions", "wing", "kinematics"])
def test_missing_section(tmp_path, section):
    import tomllib

    data = tomllib.loads(GOOD)
    lines = []
    # drop the section and its sub-tables from the text
    skip = False
    for line in GOOD.splitlines():
        if line.startswith("["):
            skip = line.strip("[]").split(".")[0] == section
        if not skip:
            lines.append(line)
    assert section in data
    with pytest.raises(CaseFileError, match=f"missing section \\[{section}\\]"):
        load_case(write(tmp_path, "\n".join(lines)))


def test_missing_key_and_bad_toml(tmp_path):
    with pytest.raises(CaseFileError, match="missing key 'frequency'"):
        load_case(write(tmp_path, GOOD.replace("frequency = 30.0", "")))
    with pytest.raises(CaseFileError, match="not valid TOML"):
        load_case(write(tmp_path, GOOD + "\n[oops\n"))
    with pytest.raises(CaseFileError, match="does not exist"):
        load_case(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    "old, new, error, match",
    [
        (
            "frequency = 30.0",
            "frequency = 0.0",
            ConditionsError,
            "frequency f \\[Hz\\] must be > 0",
        ),
        ("frequency = 30.0", "frequency = -5.0", ConditionsError, "must be > 0"),
        ("density = 1.2", "density = 0", ConditionsError, "density"),
        ("span = 0.05", "span = -0.05", GeometryError, "span R \\[m\\] must be > 0"),
        (
            "chord = [0.015, 0.015, 0.0]",
            "chord = [0.015, -0.015, 0.0]",
            GeometryError,
            "chord must be > 0",
        ),
        ("station = 0.5", "station = 1.5", KinematicsError, "\\(0, 1\\]"),
        ("cg_position = [0.0, -0.005]", "cg_position = [-0.005]", CaseFileError, "\\[y, z\\]"),
    ],
)
def test_bad_values_name_the_file_and_the_problem(tmp_path, old, new, error, match):
    path = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(error, match=match) as info:
        load_case(path)
    assert str(path) in str(info.value)


def test_frequency_must_be_a_number():
    with pytest.raises(ConditionsError, match="real number"):
        Conditions("fast")
    with pytest.raises(ConditionsError, match="finite"):
        Conditions(np.nan)
