"""Hostile input, each case of issue 13 as an explicit regression test: one line and exit 2 on
the command line (or a clear UBETError below it), never a NaN written, nothing overwritten,
cheap checks before expensive work. The property-based sweep over the same inputs is
``tests/test_fuzz.py``."""

import contextlib
import io
import math
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import CALIBRATION_CONFIG, PAPER_DATA, make_case

from ubet import CaseFileError, UBETError
from ubet.errors import (
    ConditionsError,
    GeometryError,
    KinematicsError,
    NonFiniteError,
    OutputError,
    OutputExistsError,
)
from ubet.io import check_writable, load_case, write_netcdf, write_summary_csv, write_timeseries_csv
from ubetcli.main import main

BASE = (PAPER_DATA / "chi_0.toml").read_text() + "\n[numerics]\nn_time = 32\nn_span = 10\n"
FAST = ["--no-figures", "--engine", "numpy"]


def run(*argv):
    """``ubet argv`` in-process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


def one_line(err, command="predict"):
    """The stderr of a failed command: one ``ubet COMMAND: error: ...`` line, no traceback."""
    lines = [line for line in err.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"ubet {command}: error: "), err
    assert "Traceback" not in err
    return lines[0]


def case_file(tmp_path, old=None, new=None, extra="", name="case.toml"):
    text = BASE if old is None else BASE.replace(old, new)
    assert old is None or text != BASE, old
    path = tmp_path / name
    path.write_text(text + extra)
    return path


# ------------------------------------------------------------------ output paths (one line)
@pytest.mark.parametrize(
    "command", ["predict", "paper", "calibrate", "calibrate --predict", "surrogate", "validate"]
)
def test_out_under_a_regular_file_is_one_line(tmp_path, command):
    blocker = tmp_path / "a_file"
    blocker.write_text("keep me")
    out = blocker / "sub"
    case = case_file(tmp_path)
    argv = {
        "predict": ["predict", case, "--out", out, *FAST],
        "paper": ["paper", "--out", out, "--no-figures"],
        "calibrate": ["calibrate", tmp_path / "cfg.toml", "--out", out],
        "calibrate --predict": [
            "calibrate",
            "--predict",
            case,
            "--posterior",
            tmp_path / "p.nc",
            "--out",
            out,
        ],
        "surrogate": ["surrogate", "train", tmp_path / "s.toml", "--out", out / "s.npz"],
        "validate": ["validate", tmp_path / "pred", "--against", tmp_path / "x.csv", "--out", out],
    }[command]
    rc, _, err = run(*argv)
    assert rc == 2
    assert "a file, not a folder" in one_line(err, command.split()[0])
    assert blocker.read_text() == "keep me"


def test_out_equal_to_a_file_and_under_proc(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("keep me")
    case = case_file(tmp_path)
    rc, _, err = run("predict", case, "--out", blocker, *FAST)
    assert rc == 2 and "is a file, not a folder" in one_line(err)
    assert blocker.read_text() == "keep me"
    for special in ("/proc/ubet_out", "/sys/ubet_out"):
        if Path(special).parent.is_dir():
            rc, _, err = run("predict", case, "--out", special, *FAST)
            assert rc == 2 and "cannot write to output folder" in one_line(err)


@pytest.mark.skipif(
    os.name != "posix" or os.geteuid() == 0, reason="root writes to read-only folders"
)
def test_out_in_a_read_only_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        rc, _, err = run("predict", case_file(tmp_path), "--out", ro / "o", *FAST)
        assert rc == 2 and "cannot write" in one_line(err)
    finally:
        ro.chmod(0o755)


def test_check_writable_refuses_folders_and_files_in_the_way(tmp_path):
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(OutputError, match="is a folder where a file belongs"):
        check_writable([tmp_path / "dir.csv"], overwrite=True)
    (tmp_path / "f").write_text("")
    with pytest.raises(OutputError, match="a file, not a folder"):
        check_writable([tmp_path / "f" / "x" / "y.csv"], overwrite=True)
    with pytest.raises(OutputExistsError):
        check_writable([tmp_path / "f"], overwrite=False)
    check_writable([tmp_path / "new" / "deeper" / "y.csv"], overwrite=False)
    assert not (tmp_path / "new").exists()  # the probe leaves nothing behind
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.csv", "f"]


# ------------------------------------------------------------------ garbage input files
def test_binary_garbage_is_one_line_naming_the_file(tmp_path):
    from ubet.errors import CFDDataError
    from ubet.io.reference import read_csv
    from ubet.io.wabbit import read_t_file

    junk = bytes(range(256)) * 8
    for name in ("case.toml", "data.csv", "forces_rightwing.t"):
        (tmp_path / name).write_bytes(junk)
    rc, _, err = run("predict", tmp_path / "case.toml", "--out", tmp_path / "o", *FAST)
    assert rc == 2 and "case.toml: not a text file" in one_line(err)
    with pytest.raises(CFDDataError, match="data.csv: not a text file"):
        read_csv(tmp_path / "data.csv")
    with pytest.raises(CFDDataError, match="forces_rightwing.t"):
        read_t_file(tmp_path / "forces_rightwing.t")
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------ case files: bounds
@pytest.mark.parametrize(
    "old, new, error, match",
    [
        ("frequency = 38.5", "frequency = 1e300", ConditionsError, "outside the plausible range"),
        ("frequency = 38.5", "frequency = 1e-300", ConditionsError, "outside the plausible range"),
        ("density = 1.225", "density = 1e300", ConditionsError, "outside the plausible range"),
        ("span = 0.06000771114", "span = 1e200", GeometryError, "span R \\[m\\] = 1e\\+200"),
        ("b = [49.87268882", "b = [1e300", KinematicsError, "flapping angle psi has an amplitude"),
        ("b = [49.87268882", "b = [1e6", KinematicsError, "amplitude of 1e\\+06 deg"),
        ("b = [49.87268882", "b = [190", KinematicsError, "at most 180 deg"),
        ("a = [24.00532904", "a = [1e6", KinematicsError, "rotation angle theta_r at r/R = 0.25"),
        ("a0 = 89.12", "a0 = 1e6", KinematicsError, "beyond \\+-360 deg"),
        (
            "feather_axis_offset = 0.0",
            "feather_axis_offset = 0.12",
            GeometryError,
            "behind the trailing edge",
        ),
        (
            "feather_axis_offset = 0.0",
            "feather_axis_offset = -0.06",
            GeometryError,
            "ahead of the leading edge",
        ),
        (
            "root_rotation_deg = 90.0",
            "root_rotation_deg = true",
            CaseFileError,
            'root_rotation_deg must be a real number or "free", got true \\(a boolean\\)',
        ),
        ("n_time = 32", "n_time = 2", UBETError, "n_time must be a whole number >= 8"),
        ("n_time = 32", "n_time = 7", UBETError, ">= 8"),
        ("n_time = 32", "n_time = 32.0", UBETError, "whole number"),
        ("n_time = 32", "n_time = 100000000000", UBETError, "GiB of memory"),
        ('name = "chi_0"', "name = 5", CaseFileError, "\\[case\\] name must be a string"),
    ],
)
def test_implausible_case_values_are_clear_errors(tmp_path, old, new, error, match):
    path = case_file(tmp_path, old, new)
    with pytest.raises(error, match=match) as info:
        load_case(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
    rc, _, err = run("predict", path, "--out", tmp_path / "o", *FAST)
    assert rc == 2
    one_line(err)
    assert not (tmp_path / "o").exists()


def test_huge_coefficients_and_memory_estimate(tmp_path):
    path = case_file(tmp_path, extra="\n[coefficients]\ncl0 = 1e308\ncl1 = 1e308\n")
    with pytest.raises(UBETError, match="coefficient cl0 = 1e\\+308 is beyond"):
        load_case(path)
    path = case_file(tmp_path, "n_span = 10", "n_span = 10000000", name="mem.toml")
    with pytest.raises(
        UBETError, match="32 x 10000000 = 3.2e\\+08 element-steps would need about 179 GiB"
    ):
        load_case(path)


def test_plausible_edges_are_accepted(tmp_path):
    """Values at the edges of the bounds stay legal: a feather axis within one chord outside
    the section, amplitudes of 180 deg, 8 time steps, a robotic wing in oil at 0.1 Hz."""
    for old, new in [
        ("feather_axis_offset = 0.0", "feather_axis_offset = 0.014"),
        ("feather_axis_offset = 0.0", "feather_axis_offset = -0.02"),
        ("b = [49.87268882", "b = [170"),
        ("n_time = 32", "n_time = 8"),
        ("frequency = 38.5", "frequency = 0.1"),
    ]:
        rc, _, err = run(
            "predict", case_file(tmp_path, old, new), "--out", tmp_path / "o", *FAST, "--overwrite"
        )
        assert rc == 0, (old, new, err)


def test_a_non_finite_result_is_never_written(tmp_path):
    ds = __import__("ubet").simulate(make_case(n_time=16, n_span=8), engine="numpy")
    ds["M"] = ds["M"].copy()
    ds["M"][0, 3] = np.inf
    for writer, name in (
        (write_timeseries_csv, "t.csv"),
        (write_summary_csv, "s.csv"),
        (write_netcdf, "r.nc"),
    ):
        with pytest.raises(
            NonFiniteError,
            match=r"M \[N m\] is not finite in 1 of 16 rows "
            r"\(first inf\)|cycle mean of M \[N m\]|result M \[N m\]",
        ):
            writer(ds, tmp_path / name)
        assert not (tmp_path / name).exists()
    assert list(tmp_path.iterdir()) == []


def test_writes_are_atomic(tmp_path, monkeypatch):
    """A writer that fails half-way leaves the earlier file untouched and no temporary."""
    ds = __import__("ubet").simulate(make_case(n_time=16, n_span=8), engine="numpy")
    target = tmp_path / "timeseries.csv"
    target.write_text("earlier result\n")

    def broken(fname, *a, **k):
        Path(fname).write_text("half a fi")
        raise OSError(28, "No space left on device", str(fname))

    monkeypatch.setattr(np, "savetxt", broken)
    with pytest.raises(OSError):
        write_timeseries_csv(ds, target, overwrite=True)
    assert target.read_text() == "earlier result\n"
    assert [p.name for p in tmp_path.iterdir()] == ["timeseries.csv"]
    monkeypatch.undo()
    write_timeseries_csv(ds, target, overwrite=True)
    assert target.read_text().startswith("t [s],") and oct(target.stat().st_mode)[-3:] != "600"


# ------------------------------------------------------------------ the command line itself
def test_unexpected_exception_is_an_internal_error_line(tmp_path, monkeypatch):
    import ubetcli.main as cli

    def bug(args):
        raise KeyError("surprise")

    monkeypatch.setattr(cli, "_predict", bug)
    rc, _, err = run("predict", case_file(tmp_path), "--out", tmp_path / "o")
    assert rc == 2
    assert err.strip() == (
        "ubet predict: internal error: KeyError: 'surprise' (run with --debug for the traceback)"
    )
    with pytest.raises(KeyError, match="surprise"):
        run("--debug", "predict", case_file(tmp_path), "--out", tmp_path / "o")
    with pytest.raises(KeyError):
        run("predict", case_file(tmp_path), "--out", tmp_path / "o", "--debug")


def test_debug_re_raises_domain_errors_and_os_errors_are_lines(tmp_path, monkeypatch):
    import ubetcli.main as cli

    with pytest.raises(CaseFileError):
        run("--debug", "predict", tmp_path / "missing.toml", "--out", tmp_path / "o")

    def vanished(args):
        raise FileNotFoundError(2, "No such file or directory", "gone.csv")

    monkeypatch.setattr(cli, "_predict", vanished)
    rc, _, err = run("predict", "x.toml", "--out", tmp_path / "o")
    assert rc == 2 and one_line(err) == ("ubet predict: error: No such file or directory: gone.csv")


def test_warnings_are_one_line_each(tmp_path, monkeypatch):
    import warnings

    import ubetcli.main as cli

    def warn(args):
        warnings.warn("odd but legal\nsecond line", UserWarning, stacklevel=1)

    monkeypatch.setattr(cli, "_predict", warn)
    rc, _, err = run("predict", "x.toml", "--out", tmp_path / "o")
    assert rc == 0 and err == "warning: odd but legal second line\n"


# ------------------------------------------------------------------ calibration configs
CONFIG = CALIBRATION_CONFIG


@pytest.mark.parametrize(
    "old, new, match",
    [
        ("draws = 10", "draws = 0", "draws must be a whole number from 1"),
        ("draws = 10", "draws = -5", "draws must be a whole number"),
        (
            "draws = 10",
            'draws = "many"',
            'draws must be a whole number from 1 to 1000000, got "many" \\(a string\\)',
        ),
        (
            "draws = 10",
            "draws = 50.7",
            "draws must be a whole number.*got 50.7 \\(a real number\\)",
        ),
        ("draws = 10", "draws = true", "draws must be a whole number.*got true \\(a boolean\\)"),
        ("chains = 2", "chains = 0", "chains must be a whole number from 1"),
        ("cores = 1", "cores = 0", "cores must be a whole number from 1"),
        ("tune = 10", "tune = -1", "tune must be a whole number from 0"),
        ("cores = 1", "cores = 1\ntarget_accept = 2.0", "target_accept must be a number between 0"),
        ("cores = 1", "cores = 1\ntarget_accept = 0", "target_accept"),
        ("cores = 1", "cores = 1\ntarget_accept = true", "target_accept"),
        ('family = "fourier"', 'family = "splines"', "family must be one of"),
        ("cores = 1", 'cores = 1\nlikelihood = "t"', "likelihood must be one of"),
        ('name = "mine"', 'name = "a/b"', "without / or"),
    ],
)
def test_calibration_config_values_fail_before_any_case_is_read(tmp_path, old, new, match):
    pytest.importorskip("pymc")
    from calib.config import load_config
    from calib.model import CalibrationError

    cfg = tmp_path / "cfg.toml"
    cfg.write_text(CONFIG.replace(old, new))
    # the case file does not exist: an error about it would mean the values came too late
    with pytest.raises(CalibrationError, match=match) as info:
        load_config(cfg)
    assert str(cfg) in str(info.value) and "does_not_exist" not in str(info.value)
    rc, _, err = run("calibrate", cfg, "--out", tmp_path / "o")
    assert rc == 2 and match.split()[0].strip("\\") in one_line(err, "calibrate")
    assert not (tmp_path / "o").exists()


def test_summary_json_of_one_chain_is_strict(tmp_path):
    pytest.importorskip("pymc")
    import json

    from calib.report import _json_safe, _warnings

    diag = {
        "rhat_max": math.nan,
        "ess_bulk_min": 80.0,
        "ess_tail_min": math.inf,
        "divergences": 0,
        "bfmi": [math.nan],
    }
    w = _warnings(diag)
    assert any("R-hat is undefined" in x and "2 or more chains" in x for x in w)
    assert any("tail ESS is undefined" in x for x in w)
    safe = _json_safe({"diagnostics": diag, "rows": [np.float64(np.nan), 1.5]})
    text = json.dumps(safe, allow_nan=False)
    assert json.loads(text) == {
        "diagnostics": {
            "rhat_max": None,
            "ess_bulk_min": 80.0,
            "ess_tail_min": None,
            "divergences": 0,
            "bfmi": [None],
        },
        "rows": [None, 1.5],
    }
    assert _warnings(json.loads(text)["diagnostics"])  # null reads back


# ------------------------------------------------------------------ --posterior files
@pytest.mark.parametrize("kind", ["missing", "garbage", "folder", "forward result"])
def test_bad_posterior_is_one_line_before_any_simulation(tmp_path, kind):
    pytest.importorskip("pymc")
    case = case_file(tmp_path)
    post = tmp_path / "posterior.nc"
    if kind == "garbage":
        post.write_bytes(b"\x89HDF\r\n" + bytes(200))
    elif kind == "folder":
        post.mkdir()
    elif kind == "forward result":
        assert run("predict", case, "--out", tmp_path / "fwd", *FAST)[0] == 0
        post = tmp_path / "fwd" / "result.nc"
    before = post.read_bytes() if post.is_file() else None
    rc, out, err = run("calibrate", "--predict", case, "--posterior", post, "--out", tmp_path / "o")
    assert rc == 2
    line = one_line(err, "calibrate")
    assert {
        "missing": "does not exist",
        "garbage": "not a readable netCDF file",
        "folder": "is a folder",
        "forward result": "no 'family' attribute",
    }[kind] in line
    assert "predicting" not in out  # failed before the target
    assert not (tmp_path / "o").exists()
    assert (post.read_bytes() if post.is_file() else None) == before


# ------------------------------------------------------------------ surrogate files
def _tiny_surrogate():
    pytest.importorskip("torch")
    from surrogates.model import ResidualSurrogate

    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(60, 3)), rng.normal(size=(60, 2))
    return ResidualSurrogate(hidden=(4,), n_members=1, max_epochs=5, patience=5).fit(X, y), X


@pytest.mark.parametrize(
    "damage, match",
    [
        (lambda p: p.pop("arrays"), "no entry 'arrays'"),
        (lambda p: p.update(state=[]), "holds no networks"),
        (lambda p: p.update(n_features_in=7), "the scaler x_mean_ has 3 inputs, the networks 7"),
        (lambda p: p["state"][0].pop("0.weight"), "broken content"),
        (lambda p: p["params"].update(hidden=[5]), "broken content"),
        (lambda p: p["params"].update(bogus=1), "broken content"),
        (lambda p: p.update(params=[1, 2]), "params is not a table"),
        (lambda p: p["arrays"].update(x_std_=np.full((3,), float("nan"))), "x_std_ holds NaN"),
        (lambda p: p["state"][0].update({"0.weight": "text"}), "not a table of arrays"),
    ],
)
def test_surrogate_file_of_the_right_format_but_wrong_content(tmp_path, damage, match):
    from surrogates.features import SurrogateError
    from surrogates.model import ResidualSurrogate, read_payload, write_payload

    sur, X = _tiny_surrogate()
    path = sur.save(tmp_path / "s.npz")
    payload = read_payload(path)
    damage(payload)
    write_payload(payload, tmp_path / "bad.npz")
    with pytest.raises(SurrogateError, match=match) as info:
        ResidualSurrogate.load(tmp_path / "bad.npz")
    assert "\n" not in str(info.value) and "bad.npz" in str(info.value)


def test_bad_surrogate_fails_before_simulation_and_leaves_no_folder(tmp_path):
    pytest.importorskip("torch")
    (tmp_path / "s.npz").write_bytes(b"\x80\x02garbage")
    rc, out, err = run(
        "predict",
        case_file(tmp_path),
        "--out",
        tmp_path / "o",
        "--surrogate",
        tmp_path / "s.npz",
        *FAST,
    )
    assert rc == 2 and "not a readable surrogate file" in one_line(err)
    assert not (tmp_path / "o").exists() and out == ""


SURROGATE_CONFIG = """
[surrogate]
n_time = 50
n_members = 2
[[case]]
case_file = "nope.toml"
data = "nope.csv"
"""


@pytest.mark.parametrize(
    "old, new, match",
    [
        ("n_members = 2", 'n_members = "five"', "n_members must be a whole number"),
        ("n_members = 2", "n_members = 0", "n_members must be a whole number from 1"),
        ("n_members = 2", "n_members = 2.5", "got 2.5"),
        ("n_time = 50", "n_time = true", "n_time must be a whole number"),
        ("n_time = 50", "n_time = 50\nseed = -1", "seed must be a whole number"),
        ("n_time = 50", 'n_time = 50\nposterior = "nope.nc"', "posterior .*nope.nc does not exist"),
    ],
)
def test_surrogate_config_values_fail_before_any_case(tmp_path, old, new, match):
    pytest.importorskip("torch")
    cfg = tmp_path / "s.toml"
    cfg.write_text(SURROGATE_CONFIG.replace(old, new))
    rc, _, err = run("surrogate", "train", cfg, "--out", tmp_path / "s.npz")
    assert rc == 2 and "nope.toml" not in err
    assert __import__("re").search(match, one_line(err, "surrogate"))
    assert list(tmp_path.iterdir()) == [cfg]


@pytest.mark.parametrize("existing", ["s.npz", "s.npz.json"])
def test_surrogate_train_refuses_existing_outputs_before_training(tmp_path, existing):
    cfg = tmp_path / "s.toml"
    cfg.write_text(SURROGATE_CONFIG)  # its case would fail: refusing must come first
    (tmp_path / existing).write_text("keep me")
    rc, _, err = run("surrogate", "train", cfg, "--out", tmp_path / "s.npz")
    assert rc == 2 and "would be overwritten" in one_line(err, "surrogate")
    assert existing in err and (tmp_path / existing).read_text() == "keep me"
