"""The typed TOML reader (ubet.io.tables) and the wrong-type errors of the readers that use it:
case files, calibration configurations and sweep files. A wrong type is one line naming the
file, the table, the key, the type expected and the value given (as TOML writes it), and exit 2
on the command line; nothing is converted silently (a float is not a whole number, a boolean is
not a number), only int -> float."""

import contextlib
import dataclasses
import io
import re
from dataclasses import dataclass
from typing import Literal

import pytest
from conftest import CALIBRATION_CONFIG, PAPER_DATA

from ubet import CaseFileError, UBETError
from ubet.io import load_case
from ubet.io.cases import MotionTable, RigidFile
from ubet.io.tables import check, describe, key, parse
from ubet.sweep import SweepError, SweepSpec, load_sweep
from ubetcli.main import main

HOVER = (PAPER_DATA / "chi_0.toml").read_text() + "\n[numerics]\nn_time = 32\nn_span = 10\n"
RIGID = """
[conditions]
frequency = 25
[wing]
span = 0.05
r_over_R = [0.0, 1.0]
chord = [0.015, 0.01]
[motion]
pivot = [0.0, -0.002, 0.001]
[motion.phi_deg]
a0 = 5.0
b = [50.0]
[motion.alpha_deg]
a = [40.0]
[numerics]
n_time = 64
n_span = 12
"""


def run(*argv):
    """``ubet argv`` in-process: (exit status, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, err.getvalue()


def replaced(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


# ------------------------------------------------------------------ the reader itself
@dataclass(frozen=True)
class Inner:
    x: float
    tags: tuple[str, ...] = ()


@dataclass(frozen=True)
class Outer:
    count: int = key(3, low=1, high=10)
    scale: float = 1.0
    flag: bool = False
    side: Literal["right", "left"] = "right"
    root: float | Literal["free"] = 90.0
    pair: tuple[float, float] = (0.0, 0.0)
    name: str = key("fourier", choices=("fourier", "dickinson", "sine"))
    inner: Inner | None = None
    rows: tuple[Inner, ...] = ()
    means: dict[str, tuple[float, float]] = key(default_factory=dict)

    def __post_init__(self):
        if self.scale < 0:
            raise UBETError("scale must be >= 0")


@pytest.mark.parametrize(
    "table, message",
    [
        ({"count": 1.5}, "[t] count must be a whole number from 1 to 10, got 1.5 (a real number)"),
        ({"count": "many"}, '[t] count must be a whole number from 1 to 10, got "many" (a string)'),
        ({"count": True}, "[t] count must be a whole number from 1 to 10, got true (a boolean)"),
        ({"count": 11}, "[t] count must be a whole number from 1 to 10, got 11 (an integer)"),
        ({"scale": True}, "[t] scale must be a real number, got true (a boolean)"),
        ({"scale": float("inf")}, "[t] scale must be a real number, got inf (not finite)"),
        ({"scale": float("nan")}, "[t] scale must be a real number, got nan (not finite)"),
        ({"scale": "2"}, '[t] scale must be a real number, got "2" (a string)'),
        ({"flag": 1}, "[t] flag must be true or false, got 1 (an integer)"),
        ({"side": "middle"}, '[t] side must be "right" or "left", got "middle" (a string)'),
        ({"root": "fixed"}, '[t] root must be a real number or "free", got "fixed" (a string)'),
        ({"pair": [1.0]}, "[t] pair must be a list of 2 real numbers, got [1.0] (a list)"),
        (
            {"pair": [1.0, "a"]},
            '[t] pair must be a list of 2 real numbers, got [1.0, "a"] (a list)',
        ),
        ({"pair": 1.0}, "[t] pair must be a list of 2 real numbers, got 1.0 (a real number)"),
        (
            {"name": "fourrier"},
            '[t] name must be one of fourier, dickinson, sine, got "fourrier"; '
            "did you mean 'fourier'?",
        ),
        ({"inner": 3}, "[t] inner must be a table, got 3 (an integer)"),
        ({"inner": {}}, "missing key 'x' in [t.inner]"),
        (
            {"inner": {"x": 1, "tags": [1]}},
            "[t.inner] tags must be a list of strings, got [1] (a list)",
        ),
        (
            {"rows": [{"x": 1}, {"x": False}]},
            "[t.rows #2] x must be a real number, got false (a boolean)",
        ),
        (
            {"means": {"Fz": [1.0]}},
            "[t] means.Fz must be a list of 2 real numbers, got [1.0] (a list)",
        ),
        (
            {"cuont": 2},
            "unknown key 'cuont' in [t]. Did you mean 'count'? Valid keys: count, scale, "
            "flag, side, root, pair, name, inner, rows, means",
        ),
        ({"scale": -1.0}, "[t]: scale must be >= 0"),
    ],
)
def test_wrong_values_are_one_line_naming_table_key_type_and_value(table, message):
    with pytest.raises(CaseFileError) as info:
        parse(Outer, table, "[t]")
    assert str(info.value) == message


def test_values_are_converted_only_where_nothing_is_lost():
    out = parse(
        Outer,
        {
            "count": 2,
            "scale": 2,
            "pair": [1, 2.5],
            "root": "free",
            "rows": [{"x": 1, "tags": ["a"]}],
            "means": {"Fz": [1, 2]},
        },
        "[t]",
    )
    assert type(out.count) is int and out.count == 2
    assert type(out.scale) is float and out.scale == 2.0  # int -> float
    assert out.pair == (1.0, 2.5) and all(type(v) is float for v in out.pair)
    assert out.root == "free" and out.rows == (Inner(1.0, ("a",)),)
    assert out.means == {"Fz": (1.0, 2.0)}
    assert parse(Outer, {}, "[t]") == Outer()  # the dataclass' defaults
    assert check(Outer, {"scale": 3}, "[t]") == {"scale": 3.0}  # only what was given


def test_the_top_of_a_file_names_sections():
    @dataclass(frozen=True)
    class File:
        main: Inner
        rows: tuple[Inner, ...]
        extra: Outer = key(default_factory=Outer)

    with pytest.raises(
        CaseFileError,
        match=r"^missing section \[main\]; the file needs \[main\], "
        r"\[\[rows\]\]$",
    ):
        parse(File, {"rows": []}, "")
    with pytest.raises(CaseFileError, match=r"^\[\[rows\]\] #1 x must be a real number"):
        parse(File, {"main": {"x": 1}, "rows": [{"x": "a"}]}, "")
    with pytest.raises(CaseFileError, match=r"^\[extra\] count must be"):
        parse(File, {"main": {"x": 1}, "rows": [], "extra": {"count": 0}}, "")


def test_descriptions():
    assert describe(int, {"low": 0}) == "a whole number >= 0"
    assert (
        describe(tuple[float, ...], {"low": 0.0, "high": 1.0})
        == "a list of real numbers from 0 to 1"
    )
    assert describe(tuple[float, float, float]) == "a list of 3 real numbers"
    assert describe(dict[str, tuple[float, float]]) == "a table of lists of 2 real numbers"


def test_the_valid_keys_are_the_dataclass_fields(tmp_path):
    """The key list lives in one place: the unknown-key message lists MotionTable's fields."""
    p = tmp_path / "rigid.toml"
    p.write_text(replaced(RIGID, "[motion]\n", "[motion]\npivto = [0, 0, 0]\n"))
    with pytest.raises(CaseFileError) as info:
        load_case(p)
    listed = str(info.value).split("Valid keys: ")[1].split(", ")
    assert listed == [f.name for f in dataclasses.fields(MotionTable)]
    assert "Did you mean 'pivot'" in str(info.value)
    sections = [f.name for f in dataclasses.fields(RigidFile)]
    assert {"conditions", "wing", "motion", "numerics", "coefficients"} <= set(sections)


# ------------------------------------------------------------------ case files
@pytest.mark.parametrize(
    "text, old, new, message",
    [
        (
            HOVER,
            "frequency = 38.5",
            'frequency = "fast"',
            '[conditions] frequency must be a real number (f [Hz]), got "fast" (a string)',
        ),
        (
            HOVER,
            "frequency = 38.5",
            "frequency = true",
            "[conditions] frequency must be a real number (f [Hz]), got true (a boolean)",
        ),
        (
            HOVER,
            "cg_position = [0.0, -0.0072]",
            'cg_position = [0.0, "low"]',
            "[conditions] cg_position must be a list of 2 real numbers ([y, z] in metres, y backward, "
            'z up from the wing pivot), got [0.0, "low"] (a list)',
        ),
        (
            HOVER,
            "n_time = 32",
            "n_time = 32.5",
            "[numerics] n_time must be a whole number, got 32.5 (a real number)",
        ),
        (
            HOVER,
            "station = 0.25",
            'station = "root"',
            '[kinematics.rotation_deg #1] station must be a real number (r/R), got "root" (a string)',
        ),
        (
            HOVER,
            "a0 = 89.12",
            "a0 = [89.12]",
            "[kinematics.rotation_deg #1] a0 must be a real number, got [89.12] (a list)",
        ),
        (
            HOVER,
            "b = [49.87268882, 0.1714048237, -0.05320027418]",
            "b = 49.9",
            "[kinematics.psi_deg] b must be a list of real numbers, got 49.9 (a real number)",
        ),
        (
            HOVER,
            'name = "chi_0"',
            'name = ["chi_0"]',
            '[case] name must be a string, got ["chi_0"] (a list)',
        ),
        (
            HOVER,
            "[numerics]",
            "[coefficients]\ncl0 = true\n[numerics]",
            "[coefficients] cl0 must be a real number, got true (a boolean)",
        ),
        (
            HOVER,
            "[numerics]",
            "[model]\ninduced_velocity = 1\n[numerics]",
            "[model] induced_velocity must be true or false, got 1 (an integer)",
        ),
        (
            HOVER,
            "[wing]\n",
            "[wing]\nshape_ini = 5\n",
            "[wing] shape_ini must be a string (a WABBIT wing-shape ini), got 5 (an integer)",
        ),
        (
            RIGID,
            "pivot = [0.0, -0.002, 0.001]",
            'pivot = [0.0, -0.002, "z"]',
            "[motion] pivot must be a list of 3 real numbers ([x, y, z] in the body frame [m]), got "
            '[0.0, -0.002, "z"] (a list)',
        ),
        (
            RIGID,
            "[motion]\n",
            "[motion]\nstroke_plane_deg = true\n",
            "[motion] stroke_plane_deg must be a real number, got true (a boolean)",
        ),
        (
            RIGID,
            "n_span = 12",
            "n_span = 12\ncycle = 1.0",
            "[numerics] cycle must be a whole number >= 0 (the wingbeat simulated), got 1.0 "
            "(a real number)",
        ),
        (
            RIGID,
            "a = [40.0]",
            "a = [40.0]\nhermite_value = 3",
            "[motion.alpha_deg] hermite_value must be a list of real numbers, got 3 (an integer)",
        ),
    ],
)
def test_case_file_wrong_types(tmp_path, text, old, new, message):
    p = tmp_path / "case.toml"
    p.write_text(replaced(text, old, new))
    with pytest.raises(CaseFileError) as info:
        load_case(p)
    assert str(info.value) == f"{p}: {message}"
    rc, err = run("predict", p, "--out", tmp_path / "o", "--no-figures", "--engine", "numpy")
    assert rc == 2 and err == f"ubet predict: error: {p}: {message}\n"
    assert not (tmp_path / "o").exists()


def test_case_file_int_for_float_is_read_as_the_number(tmp_path):
    p = tmp_path / "case.toml"
    p.write_text(replaced(HOVER, "frequency = 38.5", "frequency = 38"))
    case = load_case(p)
    assert type(case.conditions.frequency) is float and case.conditions.frequency == 38.0


# ------------------------------------------------------------------ calibration configs
CONFIG = CALIBRATION_CONFIG


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "draws = 10",
            'draws = "many"',
            '[calibration] draws must be a whole number from 1 to 1000000, got "many" (a string)',
        ),
        (
            "draws = 10",
            "draws = 1.5",
            "[calibration] draws must be a whole number from 1 to 1000000, got 1.5 (a real number)",
        ),
        (
            "tune = 10",
            "tune = 10.0",
            "[calibration] tune must be a whole number from 0 to 1000000, got 10.0 (a real number)",
        ),
        (
            "cores = 1",
            'cores = 1\ntarget_accept = "high"',
            '[calibration] target_accept must be a real number, got "high" (a string)',
        ),
        (
            "cores = 1",
            'cores = 1\nterms = "rotational_drag"',
            "[calibration] terms must be a list of names from rotational_drag, ",
        ),
        (
            "cores = 1",
            'cores = 1\nterms = ["rotational_drga"]',
            "[calibration] terms must be one of rotational_drag, ",
        ),
        (
            'channels = ["L"]',
            'channels = "L"',
            "[[case]] #1 'mine' channels must be a list of strings, got \"L\" (a string)",
        ),
        (
            'channels = ["L"]',
            'channels = ["L"]\nn_time = 2.5e2',
            "[[case]] #1 'mine' n_time must be a whole number from 8 to 100000, got 250.0 "
            "(a real number)",
        ),
        (
            'channels = ["L"]',
            'channels = ["L"]\nperiodic = "yes"',
            "[[case]] #1 'mine' periodic must be true or false, got \"yes\" (a string)",
        ),
        (
            'channels = ["L"]',
            'channels = ["L"]\ncycle_means = { L = [1.0, "a"] }',
            "[[case]] #1 'mine' cycle_means.L must be a list of 2 real numbers ([mean, sd]), got "
            '[1.0, "a"] (a list)',
        ),
        (
            'channels = ["L"]',
            'channels = ["L"]\ncycle_means = { L = [1.0, 0.0] }',
            "case 'mine': cycle_means.L must be [mean, sd > 0], got sd = 0",
        ),
        (
            'name = "mine"',
            "name = 7",
            "[[case]] #1 name must be a string (it names output files: "
            "bands_<name>.png), got 7 (an integer)",
        ),
    ],
)
def test_calibration_config_wrong_types(tmp_path, old, new, message):
    pytest.importorskip("pymc")
    from calib.config import load_config
    from calib.model import CalibrationError

    cfg = tmp_path / "cfg.toml"
    cfg.write_text(replaced(CONFIG, old, new))
    # the case file does not exist: an error about it would mean the types came too late
    with pytest.raises(CalibrationError) as info:
        load_config(cfg)
    assert str(info.value).startswith(f"{cfg}: {message}"), str(info.value)
    assert "\n" not in str(info.value)
    rc, err = run("calibrate", cfg, "--out", tmp_path / "o")
    assert rc == 2 and err.startswith(f"ubet calibrate: error: {cfg}: {message}"), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_calibration_config_prior_errors_name_the_file(tmp_path):
    pytest.importorskip("pymc")
    from calib.config import load_config
    from calib.priors import PriorError

    cfg = tmp_path / "cfg.toml"
    cfg.write_text(CONFIG + '\n[priors.rotational_drag]\nfixed = "high"\n')
    with pytest.raises(PriorError) as info:
        load_config(cfg)
    assert str(info.value) == (
        f"{cfg}: [priors.rotational_drag] fixed must be a finite number, got 'high'"
    )
    cfg.write_text("priors = 3\n" + CONFIG)
    with pytest.raises(UBETError) as info:
        load_config(cfg)
    assert str(info.value) == f"{cfg}: [priors] must be a table, got 3 (an integer)"


def test_calibration_config_keys_are_the_dataclass_fields(tmp_path):
    pytest.importorskip("pymc")
    from calib.config import CalibrationTable, CaseTable, load_config
    from calib.model import CalibrationError

    cfg = tmp_path / "cfg.toml"
    cfg.write_text(replaced(CONFIG, "draws = 10", "drawz = 10"))
    with pytest.raises(CalibrationError, match="Did you mean 'draws'") as info:
        load_config(cfg)
    assert str(info.value).split("Valid keys: ")[1].split(", ") == [
        f.name for f in dataclasses.fields(CalibrationTable)
    ]
    assert CaseTable.run_keys() == (
        "side",
        "kinematics",
        "kinematics_file",
        "wing_file",
        "grid",
        "start_duration",
    )


# ------------------------------------------------------------------ sweep files
SWEEP = "[sweep]\ncase = '{case}'\n[parameters.frequency]\nvalues = [30.0, 40.0]\n"


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "[parameters",
            "draws = 1.5\n[parameters",
            "[sweep] draws must be a whole number >= 1, got 1.5 (a real number)",
        ),
        (
            "[parameters",
            'seed = "fixed"\n[parameters',
            '[sweep] seed must be a whole number >= 0, got "fixed" (a string)',
        ),
        (
            "[parameters",
            "chunk_size = true\n[parameters",
            "[sweep] chunk_size must be a whole number >= 1, got true (a boolean)",
        ),
        (
            "[parameters",
            "quantiles = [0.5, 1.5]\n[parameters",
            "[sweep] quantiles must be a list of real numbers from 0 to 1, got [0.5, 1.5] (a list)",
        ),
        (
            "[parameters",
            'channels = "L"\n[parameters',
            '[sweep] channels must be a list of strings, got "L" (a string)',
        ),
        (
            "[parameters",
            'engine = "gpu"\n[parameters',
            '[sweep] engine must be "auto", "numpy" or "torch", got "gpu" (a string)',
        ),
        (
            "values = [30.0, 40.0]",
            "values = [30.0, true]",
            "[parameters.frequency] values must be a list of real numbers, got [30.0, true] (a list)",
        ),
        (
            "values = [30.0, 40.0]",
            "range = [30.0, 40.0]\nn = 2.0",
            "[parameters.frequency] n must be a whole number >= 2 (points from low to high), got 2.0 "
            "(a real number)",
        ),
        (
            "values = [30.0, 40.0]",
            "range = 30.0",
            "[parameters.frequency] range must be a list of 2 real numbers ([low, high]), got 30.0 "
            "(a real number)",
        ),
    ],
)
def test_sweep_file_wrong_types(tmp_path, old, new, message):
    p = tmp_path / "sweep.toml"
    p.write_text(replaced(SWEEP.format(case=PAPER_DATA / "chi_0.toml"), old, new))
    with pytest.raises(SweepError) as info:
        load_sweep(p)
    assert str(info.value) == f"{p}: {message}"
    rc, err = run(
        "sweep", p, "--out", tmp_path / "o.zarr", "--scheduler", "synchronous", "--no-progress"
    )
    assert rc == 2 and err == f"ubet sweep: error: {p}: {message}\n"
    assert not (tmp_path / "o.zarr").exists()


def test_sweep_keys_are_the_spec_fields(tmp_path):
    p = tmp_path / "sweep.toml"
    p.write_text(
        replaced(
            SWEEP.format(case=PAPER_DATA / "chi_0.toml"), "[parameters", "chunks = 3\n[parameters"
        )
    )
    with pytest.raises(SweepError, match="Did you mean 'chunk_size'") as info:
        load_sweep(p)
    listed = str(info.value).split("Valid keys: ")[1].split(", ")
    assert listed == [
        f.name for f in dataclasses.fields(SweepSpec) if f.name not in ("parameters", "source")
    ]
    ok = tmp_path / "ok.toml"
    ok.write_text(
        replaced(
            SWEEP.format(case=PAPER_DATA / "chi_0.toml"),
            "[parameters",
            "n_time = 50\nquantiles = [0, 1]\n[parameters",
        )
    )
    spec = load_sweep(ok)
    assert spec.n_time == 50 and spec.quantiles == (0.0, 1.0)
    assert all(type(q) is float for q in spec.quantiles)
    assert re.fullmatch(r".*chi_0\.toml", spec.case)


# ------------------------------------------------------------------ surrogate training configs
SURROGATE = (
    '[surrogate]\nn_time = 50\nn_members = 2\n[[case]]\ncase_file = "nope.toml"\n'
    'data = "nope.csv"\n'
)


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "n_members = 2",
            'n_members = "five"',
            '[surrogate] n_members must be a whole number from 1 to 100 (ensemble size), got "five" '
            "(a string)",
        ),
        (
            "n_members = 2",
            "n_members = 2.5",
            "[surrogate] n_members must be a whole number from 1 to 100 (ensemble size), got 2.5 "
            "(a real number)",
        ),
        (
            "n_time = 50",
            "n_time = true",
            "[surrogate] n_time must be a whole number from 8 to 100000 (samples per wingbeat), got "
            "true (a boolean)",
        ),
        (
            "n_time = 50",
            "n_time = 50\nseed = -1",
            "[surrogate] seed must be a whole number from 0 to 4294967295, got -1 (an integer)",
        ),
        (
            "n_time = 50",
            "n_time = 50\ndraws = 4.0",
            "[surrogate] draws must be a whole number from 0 to 1000 (posterior draws per case), got "
            "4.0 (a real number)",
        ),
        (
            "n_time = 50",
            'n_time = 50\nchannels = "Fx"',
            "[surrogate] channels must be a list of names from Fx, Fy, Fz, Mx, My, Mz, P, L, D, M_xi, "
            'got "Fx" (a string)',
        ),
        (
            "n_time = 50",
            'n_time = 50\nchannels = ["Fx", "Fq"]',
            '[surrogate] channels must be one of Fx, Fy, Fz, Mx, My, Mz, P, L, D, M_xi, got "Fq"',
        ),
        (
            "n_time = 50",
            "n_time = 50\nchannels = []",
            "[surrogate]: channels must be a list of one or more of Fx, Fy, Fz, Mx, My, Mz, P, L, D, "
            "M_xi, got []",
        ),
        (
            "n_time = 50",
            "n_time = 50\nposterior = 3",
            "[surrogate] posterior must be a string (a posterior.nc of ubet calibrate), got 3 "
            "(an integer)",
        ),
        (
            'data = "nope.csv"',
            'data = "nope.csv"\ncycle = "last"',
            '[[case]] #1 cycle must be a whole number from 0 to 1000000 (the wingbeat), got "last" '
            "(a string)",
        ),
        (
            'data = "nope.csv"',
            'data = "nope.csv"\nname = 3',
            "[[case]] #1 name must be a string, got 3 (an integer)",
        ),
        (
            'data = "nope.csv"',
            'data = "nope.csv"\n[[case]]\nreference = "hosefly"',
            '[[case]] #2 reference must be one of bumblebee, housefly, robofly, got "hosefly"; did you mean '
            "'housefly'?",
        ),
        (
            'data = "nope.csv"',
            'data = "nope.csv"\n[[case]]\nreference = "housefly"\nrun = "r"',
            "[[case]] #2: needs exactly one of reference = ..., run = ... or case_file + data (got "
            "reference, run)",
        ),
        ('data = "nope.csv"', "", "[[case]] #1: case_file needs data = <CSV with L [N], D [N]>"),
        (
            'data = "nope.csv"',
            'data = "nope.csv"\ncycle = 1',
            "[[case]] #1: cycle does not apply to a case with case_file = ...",
        ),
        (
            "[[case]]",
            "[[cases]]",
            "unknown key 'cases' in the file (sections). Did you mean 'case'?",
        ),
    ],
)
def test_surrogate_config_wrong_types(tmp_path, old, new, message):
    from surrogates.features import SurrogateError
    from surrogates.train import load_surrogate_config

    cfg = tmp_path / "s.toml"
    cfg.write_text(replaced(SURROGATE, old, new))
    # the case file does not exist: an error about it would mean the types came too late
    with pytest.raises(SurrogateError) as info:
        load_surrogate_config(cfg)
    assert str(info.value).startswith(f"{cfg}: {message}"), str(info.value)
    assert "\n" not in str(info.value)
    pytest.importorskip("torch")
    rc, err = run("surrogate", "train", cfg, "--out", tmp_path / "s.npz")
    assert rc == 2 and err.startswith(f"ubet surrogate: error: {cfg}: {message}"), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert sorted(tmp_path.iterdir()) == [cfg]


def test_surrogate_config_keys_are_the_dataclass_fields(tmp_path):
    from surrogates.features import SurrogateError
    from surrogates.train import SurrogateCase, SurrogateTable, load_surrogate_config

    cfg = tmp_path / "s.toml"
    for old, new, cls in (
        ("n_members", "members", SurrogateTable),
        ("case_file", "casefile", SurrogateCase),
    ):
        cfg.write_text(replaced(SURROGATE, old, new))
        with pytest.raises(SurrogateError, match=f"Did you mean '{old}'") as info:
            load_surrogate_config(cfg)
        assert str(info.value).split("Valid keys: ")[1].split(", ") == [
            f.name for f in dataclasses.fields(cls)
        ]
    cfg.write_text(SURROGATE)  # the defaults are the dataclass's
    c = load_surrogate_config(cfg)
    assert c.surrogate == SurrogateTable(n_time=50, n_members=2)
    assert c.case == (SurrogateCase(case_file="nope.toml", data="nope.csv"),)


def test_the_bundled_surrogate_configs_read():
    from conftest import ROOT

    from surrogates.train import load_surrogate_config

    files = sorted((ROOT / "data" / "surrogate").glob("*.toml"))
    assert files
    for f in files:
        assert load_surrogate_config(f).case


def test_a_surrogate_case_file_must_be_a_hover_case(tmp_path):
    from surrogates.features import SurrogateError
    from surrogates.train import training_runs_from_config

    rigid = replaced(
        replaced(RIGID, "b = [50.0]", "a = [0.0]\nb = [50.0]"),
        "a = [40.0]",
        "a = [40.0]\nb = [0.0]",
    )
    (tmp_path / "nope.toml").write_text(rigid)
    assert type(load_case(tmp_path / "nope.toml")).__name__ == "RigidCase"
    cfg = tmp_path / "s.toml"
    cfg.write_text(SURROGATE)
    with pytest.raises(SurrogateError, match=r"^nope.toml: a rigid-wing case file; case_file"):
        training_runs_from_config(cfg)
