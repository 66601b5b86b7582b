"""Fuzz suite (hypothesis): hostile case files, calibration configs, CSV and .t files and
surrogate files. For every generated input: either success with all-finite results, or a
:class:`~ubet.UBETError` with a one-line message (on the command line: exit 2 and one line);
the input file is unchanged; pre-existing outputs are unchanged unless the run succeeded.

Case files are mutations of the bundled ``ubet/data/paper_kubeetle/chi_0.toml`` (values replaced by
extreme or odd types, keys dropped or renamed, text cut or spliced with bytes). The example
counts keep the suite well under two minutes; ``UBET_FUZZ_SCALE=20`` multiplies them for a
long run (the explicit cases these runs found are in ``tests/test_hostile_input.py``).
"""

import contextlib
import copy
import hashlib
import io
import json
import math
import os
import tempfile
import tomllib
from pathlib import Path
from unittest import mock

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from conftest import PAPER_DATA  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ubet import UBETError, simulate  # noqa: E402
from ubet.io import check_finite, load_case  # noqa: E402
from ubetcli.main import main  # noqa: E402

SCALE = float(os.environ.get("UBET_FUZZ_SCALE", "1"))


def fuzz(n):
    """Settings of one property: ``n`` examples (times UBET_FUZZ_SCALE), no deadline, no
    example database (nothing is written to the checkout)."""
    return settings(
        max_examples=max(1, int(n * SCALE)),
        deadline=None,
        database=None,
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.filter_too_much,
            HealthCheck.data_too_large,
        ],
    )


# ---------------------------------------------------------------------- helpers
def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(data: dict) -> str:
    """A small TOML writer for the shapes here: top-level scalars, tables of values, inline
    tables and arrays of inline tables."""
    head = [
        f"{json.dumps(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)
    ]
    body = []
    for k, v in data.items():
        if isinstance(v, dict):
            body.append(f"[{json.dumps(k)}]")
            body += [f"{json.dumps(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(head + body) + "\n"


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def assert_one_line(err: BaseException):
    msg = str(err)
    assert msg and "\n" not in msg and "Traceback" not in msg, repr(msg)


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


def leaf_paths(node, prefix=()):
    """Every path to a value (and to every table and list) inside ``node``."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        out.append(prefix + (k,))
        if isinstance(v, (dict, list)):
            out += leaf_paths(v, prefix + (k,))
    return out


def at(node, path):
    for k in path:
        node = node[k]
    return node


# extreme and odd values of every TOML type
EXTREMES = [
    0,
    -1,
    1,
    2,
    7,
    8,
    3,
    2**31,
    2**63 - 1,
    -(2**63),
    10**11,
    0.0,
    -0.0,
    1e-300,
    -1e-300,
    1e300,
    -1e300,
    1e308,
    -1e308,
    5e-324,
    1e200,
    1e6,
    -1e6,
    360.0,
    720.0,
    math.nan,
    math.inf,
    -math.inf,
    True,
    False,
    "",
    "free",
    "1.0",
    "ünïcødé\u0000",
    "../../etc/passwd",
    "a/b",
    [],
    [1e300],
    [[]],
    [math.nan],
    [True],
    ["x"],
    {},
    {"a0": 1},
    [{}],
]
VALUES = st.one_of(
    st.sampled_from(EXTREMES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10, 64),
    st.text(max_size=6),
    st.lists(st.one_of(st.floats(-1e3, 1e3), st.sampled_from([1e300, -1e300, 0.0])), max_size=6),
    st.dictionaries(
        st.sampled_from(["a0", "a", "b", "station", "x"]),
        st.sampled_from([0.0, 1.0, [1.0], "x"]),
        max_size=3,
    ),
).map(copy.deepcopy)  # a fresh copy: sampled lists are shared objects, and get appended to


@st.composite
def mutated(draw, base: dict):
    """``base`` with 1-4 mutations: a value replaced or scaled, a key dropped or renamed, an
    element appended to a list."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 4))):
        paths = leaf_paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = at(data, path[:-1]), path[-1]
        op = draw(st.sampled_from(["replace", "replace", "scale", "drop", "rename", "append"]))
        if op == "replace":
            parent[key] = draw(VALUES)
        elif op == "scale":
            v = parent[key]
            f = draw(st.sampled_from([-1.0, 0.0, 1e-3, 3.7, 1e3, 1e6, 1e300]))
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                parent[key] = v * f
            elif isinstance(v, list) and all(isinstance(x, (int, float)) for x in v):
                parent[key] = [x * f for x in v]
        elif op == "drop":
            del parent[key]
        elif op == "rename" and isinstance(parent, dict):
            new = draw(
                st.sampled_from(
                    [
                        str(key) + "x",
                        str(key).upper(),
                        str(key)[:-1] or "k",
                        "n_time",
                        "span",
                        "chord",
                        "frequency",
                        "a",
                        "psi_deg",
                    ]
                )
            )
            parent.setdefault(new, parent.pop(key))
        elif op == "append" and isinstance(parent[key], list):
            parent[key].append(draw(VALUES))
    return data


@st.composite
def damaged_text(draw, text: str):
    """``text`` cut short, with a span replaced by random bytes, or with a line dropped."""
    raw = text.encode()
    kind = draw(st.sampled_from(["cut", "splice", "line"]))
    if kind == "cut":
        return raw[: draw(st.integers(0, len(raw)))]
    if kind == "splice":
        i = draw(st.integers(0, len(raw)))
        j = draw(st.integers(i, min(len(raw), i + 40)))
        return raw[:i] + draw(st.binary(max_size=40)) + raw[j:]
    lines = text.splitlines(keepends=True)
    k = draw(st.integers(0, len(lines) - 1))
    return "".join(lines[:k] + lines[k + 1 :]).encode()


# ---------------------------------------------------------------------- case files
BASE_CASE = tomllib.loads((PAPER_DATA / "chi_0.toml").read_text())
BASE_CASE["numerics"] = {"n_time": 16, "n_span": 8}
BASE_TEXT = to_toml(BASE_CASE)
# a rigid-wing case file ([motion]: FLUSI's angles, stroke plane, body attitude, free stream)
BASE_RIGID = tomllib.loads("""
[case]
name = "rigid"
[conditions]
frequency = 25.0
density = 1.2
[wing]
span = 0.05
r_over_R = [0.0, 0.5, 1.0]
chord = [0.015, 0.014, 0.01]
feather_axis_offset = 0.003
[motion]
side = "right"
stroke_plane_deg = -30.0
body_pitch_deg = 10.0
pivot = [0.0, -0.002, 0.001]
free_stream = [0.5, 0.0, 0.0]
[motion.phi_deg]
a0 = 5.0
a = [3.0]
b = [50.0]
[motion.alpha_deg]
t_over_T = [0.0, 0.25, 0.5, 0.75, 1.0]
value = [0.0, 40.0, 0.0, -40.0, 0.0]
[motion.theta_deg]
hermite_value = [0.0, 4.0, 0.0, -4.0]
hermite_slope = [0.0, 0.0, 0.0, 0.0]
[numerics]
n_time = 16
n_span = 8
""")
CASE_INPUTS = st.one_of(
    mutated(BASE_CASE).map(lambda d: to_toml(d).encode()),
    mutated(BASE_RIGID).map(lambda d: to_toml(d).encode()),
    damaged_text(BASE_TEXT),
    damaged_text(to_toml(BASE_RIGID)),
)


def check_case(path):
    """load -> simulate -> finite; any failure must be a one-line UBETError."""
    from ubet.rigid import RigidCase, simulate_case

    try:
        case = load_case(path)
        ds = simulate_case(case) if isinstance(case, RigidCase) else simulate(case, engine="numpy")
        check_finite(ds)
    except UBETError as err:
        assert_one_line(err)
        return None
    for name, var in ds.data_vars.items():
        assert np.all(np.isfinite(var.values)), name
    return ds


@pytest.mark.parametrize("base", [BASE_CASE, BASE_RIGID], ids=["hover", "rigid"])
def test_the_base_cases_are_legal(base):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.toml"
        path.write_text(to_toml(base))
        assert check_case(path) is not None


@fuzz(600)
@given(CASE_INPUTS)
def test_case_files_load_and_simulate_or_fail_in_one_line(raw):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.toml"
        path.write_bytes(raw)
        before = digest(path)
        check_case(path)
        assert digest(path) == before


def _finite_csv(path):
    """Every number in a written timeseries.csv or summary.csv is finite."""
    rows = path.read_text().splitlines()
    if path.name == "timeseries.csv":
        assert rows[0].startswith("t [s],"), rows[0]
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        assert np.all(np.isfinite(data)), path
    else:  # summary.csv: quantity, unit, one value per component
        for row in rows[1:]:
            assert all(np.isfinite(float(x)) for x in row.split(",")[2:]), row


@fuzz(80)
@given(CASE_INPUTS, st.booleans())
def test_cli_predict_exit_0_with_finite_files_or_exit_2_one_line(raw, existing):
    """``ubet predict`` on hostile case files: exit 0 with finite files, or exit 2 with one
    line and no output folder left behind; with earlier outputs and --overwrite, a failed run
    leaves them byte for byte."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "case.toml"
        path.write_bytes(raw)
        before = digest(path)
        out = tmp / "out"
        names = ("timeseries.csv", "summary.csv", "result.nc")
        if existing:
            out.mkdir()
            for n in names:
                (out / n).write_text(f"earlier {n}\n")
        rc, stdout, err = run_cli(
            [
                "predict",
                path,
                "--out",
                out,
                "--no-figures",
                "--engine",
                "numpy",
                *(["--overwrite"] if existing else []),
            ]
        )
        assert digest(path) == before
        lines = [line for line in err.splitlines() if not line.startswith("warning: ")]
        if rc == 0:
            assert lines == [], err
            for n in names:
                assert (out / n).is_file()
            _finite_csv(out / "timeseries.csv")
            _finite_csv(out / "summary.csv")
        else:
            assert rc == 2, err
            assert len(lines) == 1 and lines[0].startswith("ubet predict: error: "), err
            if existing:
                assert sorted(p.name for p in out.iterdir()) == sorted(names)
                for n in names:
                    assert (out / n).read_text() == f"earlier {n}\n"
            else:
                assert not out.exists()


# ---------------------------------------------------------------------- calibration configs
BASE_CONFIG = {
    "calibration": {
        "family": "fourier",
        "likelihood": "periodic",
        "terms": ["rotational_drag"],
        "draws": 100,
        "tune": 100,
        "chains": 2,
        "cores": 1,
        "target_accept": 0.9,
    },
    "case": [{"name": "mine", "case_file": "c.toml", "data": "d.csv", "channels": ["L"]}],
}


def _stub_case(table, family, base, terms=(), note=None, hold_means=0.0):
    """case_from_table without reading anything: parse-only fuzzing of the [calibration]
    values (the [[case]] reader has its own tests)."""
    from types import SimpleNamespace

    return SimpleNamespace(name=table.get("name"), provenance={"terms": list(terms)})


@fuzz(400)
@given(
    st.one_of(
        mutated(BASE_CONFIG).map(lambda d: to_toml(d).encode()), damaged_text(to_toml(BASE_CONFIG))
    )
)
def test_calibration_configs_parse_or_fail_in_one_line(raw):
    pytest.importorskip("pymc")
    from calib.config import load_config

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cfg.toml"
        path.write_bytes(raw)
        before = digest(path)
        with mock.patch("calib.config.case_from_table", _stub_case):
            try:
                spec = load_config(path)
            except UBETError as err:
                assert_one_line(err)
            else:
                for k in ("draws", "chains", "cores"):
                    v = getattr(spec, k)
                    assert type(v) is int and v >= 1, (k, v)
                assert type(spec.tune) is int and spec.tune >= 0
                assert 0.0 < spec.target_accept < 1.0
                assert all("/" not in c.name for c in spec.cases)
        assert digest(path) == before


# ---------------------------------------------------------------------- CSV files
CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-1e3, 1e3).map(lambda x: f"{x:.6g}"),
    st.integers(-5, 5).map(str),
    st.sampled_from(
        [
            "",
            " ",
            "nan",
            "inf",
            "-inf",
            "1e400",
            "1,5",
            "1.2.3",
            "0x10",
            "1e",
            "--1",
            '"2"',
            "NaN",
            "1_000",
            "١",
        ]
    ),
)
HEADERS = st.sampled_from(
    [
        "t [s]",
        "t/T [-]",
        "time [s]",
        "L [N]",
        "D [N]",
        "M_f [N m]",
        "L+ [-]",
        "L [deg]",
        "L",
        "[N]",
        "t [ms]",
        "L [N",
        "x [m_body g]",
        "L [N]",
        " D [N] ",
    ]
)


@st.composite
def csv_files(draw):
    if draw(st.integers(0, 9)) == 0:
        return draw(st.binary(max_size=300))
    header = draw(st.lists(HEADERS, min_size=1, max_size=5))
    if draw(st.booleans()):
        header[0] = draw(st.sampled_from(["t [s]", "t/T [-]"]))
    n = len(header)
    t = draw(st.lists(st.floats(-1.0, 2.0), min_size=0, max_size=12))
    if draw(st.booleans()):
        t = sorted(set(t))
    rows = []
    for ti in t:
        cells = [repr(ti)] + [
            draw(CELLS) if draw(st.integers(0, 5)) == 0 else f"{draw(st.floats(-10, 10)):.6g}"
            for _ in range(n - 1)
        ]
        if draw(st.integers(0, 15)) == 0:
            cells = cells[:-1] if len(cells) > 1 else cells + ["1"]
        rows.append(",".join(cells))
    return ("\n".join([",".join(header), *rows]) + "\n").encode()


@fuzz(500)
@given(csv_files(), st.sampled_from([None, 1.0, 30.0]))
def test_csv_files_read_finite_or_fail_in_one_line(raw, frequency):
    from ubet.io.reference import read_csv

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "data.csv"
        path.write_bytes(raw)
        before = digest(path)
        try:
            hist = read_csv(path, frequency=frequency)
        except UBETError as err:
            assert_one_line(err)
        else:
            assert np.all(np.isfinite(hist.time)) and np.all(np.diff(hist.time) > 0)
            for name, v in hist.channels.items():
                assert np.all(np.isfinite(v)), name
        assert digest(path) == before


# ---------------------------------------------------------------------- .t files
T_NAMES = [
    "forces_rightwing.t",
    "moments_rightwing.t",
    "kinematics.t",
    "meanflow.t",
    "forces.t",
    "other.t",
]
T_CELLS = st.one_of(
    st.floats(-1e3, 1e3).map(lambda x: f"{x:.8e}"),
    st.floats(-1e3, 1e3).map(lambda x: f"{x:.8e}".replace("e", "d")),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["1.2345e", "NaN", "*******", "1.0D+00", "", "-", "1e-400", "1e400", "0.5.5"]),
)


@st.composite
def t_files(draw):
    name = draw(st.sampled_from(T_NAMES))
    if draw(st.integers(0, 9)) == 0:
        return name, draw(st.binary(max_size=300))
    n_cols = draw(st.sampled_from([2, 4, 5, 7, 8, 9]))
    lines = []
    if draw(st.booleans()):
        heads = ["time", "phi (rad)", "alpha (rad)", "theta (rad)", "Fx", "psi (deg)", "eta_stroke"]
        lines.append(
            "% " + " ".join(draw(st.lists(st.sampled_from(heads), min_size=1, max_size=n_cols + 1)))
        )
    t = sorted(draw(st.lists(st.floats(0.0, 3.0), min_size=0, max_size=10)))
    if draw(st.booleans()) and t:  # a restart: time goes back
        t = t + [t[0]]
    for ti in t:
        cells = [f"{ti:.8e}"] + [
            draw(T_CELLS) if draw(st.integers(0, 6)) == 0 else f"{draw(st.floats(-5, 5)):.8e}"
            for _ in range(n_cols - 1)
        ]
        if draw(st.integers(0, 12)) == 0:
            cells = cells[:-1]
        lines.append("  ".join(cells))
    text = "\n".join(lines) + "\n"
    if draw(st.integers(0, 5)) == 0:  # a log cut off mid-line, as by a crashed run
        text = text[: draw(st.integers(0, len(text)))]
    return name, text.encode()


@fuzz(500)
@given(t_files(), st.sampled_from(["error", "supersede"]))
def test_t_files_read_finite_or_fail_in_one_line(named, restarts):
    from ubet.io.wabbit import read_t_file

    name, raw = named
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_bytes(raw)
        before = digest(path)
        try:
            hist = read_t_file(path, restarts=restarts)
        except UBETError as err:
            assert_one_line(err)
        else:
            assert np.all(np.isfinite(hist.time))
            for ch, v in hist.channels.items():
                assert np.all(np.isfinite(v)), ch
        assert digest(path) == before


# ---------------------------------------------------------------------- surrogate files
@pytest.fixture(scope="module")
def surrogate_payload():
    pytest.importorskip("torch")
    from surrogates.model import ResidualSurrogate, read_payload

    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(60, 3)), rng.normal(size=(60, 2))
    sur = ResidualSurrogate(hidden=(4,), n_members=2, max_epochs=5, patience=5).fit(X, y)
    with tempfile.TemporaryDirectory() as tmp:
        payload = read_payload(sur.save(Path(tmp) / "s.npz"))
    return payload, X


def _array_values():
    return st.sampled_from(
        [
            np.zeros(3, np.float32),
            np.zeros(0),
            np.full(3, np.nan),
            np.ones((2, 2)),
            np.full(3, 1e308),
            np.zeros(2, np.int64),
            np.full(2, -1.0),
            np.array(5.0),
            None,
            0,
            -1,
            3,
            "x",
            [],
            {},
            True,
            1e300,
        ]
    )


def test_surrogate_files_load_and_predict_finite_or_fail_in_one_line(surrogate_payload):
    pytest.importorskip("torch")
    from surrogates.model import ResidualSurrogate, write_payload

    payload, X = surrogate_payload

    @fuzz(150)
    @given(st.data())
    def prop(data):
        p = copy.deepcopy(payload)
        for _ in range(data.draw(st.integers(1, 3))):
            paths = [q for q in leaf_paths(p) if q[0] != "format"]
            path = data.draw(st.sampled_from(paths))
            parent, key = at(p, path[:-1]), path[-1]
            if data.draw(st.booleans()) and isinstance(parent, dict):
                del parent[key]
            else:
                parent[key] = data.draw(_array_values())
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "s.npz"
            write_payload(p, path)
            before = digest(path)
            try:
                sur = ResidualSurrogate.load(path)
                mean, sd = sur.predict_dist(X)
            except UBETError as err:
                assert_one_line(err)
            else:
                assert np.all(np.isfinite(mean)) and np.all(np.isfinite(sd))
            assert digest(path) == before

    prop()
