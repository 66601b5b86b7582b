"""Your own CFD from the command line: a solver's run folder as a case (with the repairs a real
folder needs), calibration on it, predictions with labelled bands, and scores against CFD."""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ubet import Coefficients
from ubet.errors import CFDDataError
from ubet.io.refcases import bumblebee, housefly
from ubet.io.runs import run_case
from ubetcli.main import main

REFDATA = Path(__file__).resolve().parents[1].parent / "shared" / "refdata"
QSM = "adaptive-cfd__QSM-insects"
HOUSEFLY = REFDATA / QSM / "phi120.00_phim20.00_dTau0.05"
BUMBLEBEE = REFDATA / QSM / "example_CFD_data"
KINE = "kinematics_compens_phi120.00_phim20.00_dTau0.05.ini"


@pytest.fixture(scope="module")
def refdata():
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: these tests need ../shared/refdata")
    return REFDATA


def solver_layout(src, dest, pointer=True, empty_wing=True):
    """A copy of a bundled run laid out as the solver leaves it: ``kine.ini`` a one-line pointer
    to the real kinematics file and an empty wing-shape ini (the logs keep their restart,
    repeated rows and final spike row)."""
    shutil.copytree(src, dest)
    if pointer:
        (dest / "kine.ini").write_text(KINE + "\n")
    if empty_wing:
        (dest / "WING_musca_noAlula.ini").write_text("")
    return dest


def _cut_rows(path, t0, t1):
    """Remove the log rows with t0 <= t < t1 (a restart that resumed too late)."""
    lines = path.read_text().splitlines()
    keep = [
        ln for ln in lines if ln.lstrip().startswith("%") or not t0 <= float(ln.split()[0]) < t1
    ]
    path.write_text("\n".join(keep) + "\n")


def test_a_solver_layout_folder_is_the_bundled_case(refdata, tmp_path):
    folder = solver_layout(HOUSEFLY, tmp_path / "run")
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    ref = run_case(folder)
    bundled = housefly(refdata)
    assert ref.provenance["cycle"] == 1 and ref.provenance["grid"] == "start"
    np.testing.assert_array_equal(ref.t, bundled.t)
    co = Coefficients()
    m, mb = ref.model(co, induced_velocity=False), bundled.model(co, induced_velocity=False)
    for ch in ("Fx", "Fy", "Fz", "Mx", "P"):
        np.testing.assert_array_equal(ref.reference[ch], bundled.reference[ch])
        np.testing.assert_allclose(m[ch], mb[ch], rtol=0, atol=1e-12 * np.abs(mb[ch]).max())
    notes = " | ".join(ref.notes)
    for said in (
        "'kine.ini' is a pointer",
        "'WING_musca_noAlula.ini' is empty",
        "solver restart",
        "spike",
        "written again",
        "the model is driven by the logged angles",
    ):
        assert said in notes, said
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before  # nothing modified


def test_the_bumblebee_folder_chooses_its_ini(refdata):
    ref = run_case(BUMBLEBEE)
    assert ref.provenance["cycle"] == 2
    assert any(n.startswith("kinematics: the ini, which reproduces") for n in ref.notes)
    np.testing.assert_array_equal(ref.reference["Fz"], bumblebee(refdata).reference["Fz"])


def test_wingbeat_zero_falls_back_to_mid_points(refdata):
    ref = run_case(HOUSEFLY, cycle=0)  # the logs start after t = 0
    assert ref.provenance["grid"] == "mid" and abs(ref.t[0] - 0.5 / 200) < 1e-15


def test_a_log_shorter_than_two_wingbeats_gives_wingbeat_zero_on_mid_points(refdata, tmp_path):
    """The housefly's logs start after t = 0 (the solver's first step); cut at t = 1.6 the
    only whole wingbeat is 0, which the default takes on mid-points (it was refused)."""
    folder = solver_layout(HOUSEFLY, tmp_path / "run")
    for log in folder.glob("*.t"):
        _cut_rows(log, 1.6, 1e9)
    ref = run_case(folder)
    assert ref.provenance["cycle"] == 0 and ref.provenance["grid"] == "mid"
    np.testing.assert_array_equal(ref.t, run_case(HOUSEFLY, cycle=0).t)
    for log in folder.glob("*.t"):
        _cut_rows(log, 0.9, 1e9)
    with pytest.raises(CFDDataError, match="do not cover a whole wingbeat"):
        run_case(folder)


def test_a_folder_without_moments_gives_the_forces(refdata, tmp_path):
    """A WABBIT folder with the force log but no moments log calibrates on its forces; the
    moment and power channels are absent (said in the notes), and asking for one is a clear
    error."""
    from calib.config import spec_for_run
    from calib.model import CalibrationError

    folder = solver_layout(HOUSEFLY, tmp_path / "run")
    for name in ("moments_rightwing.t", "aero_power.t"):
        (folder / name).unlink()
    ref, full = run_case(folder), run_case(HOUSEFLY)
    assert set(ref.reference) == {"Fx", "Fy", "Fz", "L", "D"}
    for ch in ref.reference:
        np.testing.assert_array_equal(ref.reference[ch], full.reference[ch])
    assert any("no moments_rightwing.t" in n for n in ref.notes)
    assert set(spec_for_run(folder).cases[0].observed) == {"Fx", "Fy", "Fz"}
    with pytest.raises(CalibrationError, match="no channel Mx; available: Fx, Fy, Fz, L, D"):
        spec_for_run(folder, channels=("Fx", "Mx"))


def test_wingbeat_zero_has_the_impulse_of_the_start_from_rest(refdata):
    """The run starts from rest at t = 0: wingbeat 0's model holds the added-mass impulse of
    the wing's velocities then over the first start_duration (0.01) wingbeats, said in the
    notes; start_duration = 0 leaves it out; from t = 0.01 on the loads are the same (without
    the delay of the tangential added mass, whose lag starts from rest too: see
    tests/test_delays.py)."""
    co = Coefficients(
        added_mass_tangential=0.2, added_mass_pitch_factor=0.8, delay_added_mass_tangential=0.0
    )
    ref, bare = run_case(HOUSEFLY, cycle=0), run_case(HOUSEFLY, cycle=0, start_duration=0)
    assert any("start from rest at t = 0" in n for n in ref.notes)
    assert not any("start from rest" in n for n in bare.notes)
    a, b = ref.model(co), bare.model(co)
    early = ref.t < 0.01
    for ch in ("Fx", "Fy", "Fz", "Mx", "P"):
        assert np.array_equal(a[ch][~early], b[ch][~early]), ch
        assert np.all(a[ch][early] != b[ch][early]), ch
    one = run_case(HOUSEFLY, cycle=1)
    assert not any("start from rest" in n for n in one.notes)
    np.testing.assert_array_equal(
        one.model(co)["Fz"], run_case(HOUSEFLY, cycle=1, start_duration=0).model(co)["Fz"]
    )
    with pytest.raises(CFDDataError, match=r"start_duration \[wingbeats\] = -0.01 is outside"):
        run_case(HOUSEFLY, cycle=0, start_duration=-0.01)


@pytest.mark.parametrize(
    "change, kwargs, match",
    [
        (
            lambda d: (d / "kine.ini").write_text("nothing_here.ini\n"),
            {},
            "pointer file.*nothing_here.ini.*does not exist",
        ),
        (lambda d: (d / "forces_rightwing.t").unlink(), {}, "no forces_rightwing.t"),
        (
            lambda d: (d / "forces_rightwing.t").unlink(),
            {},
            "it has forces_leftwing.t: for the left wing give --side left",
        ),
        (lambda d: (d / "PARAMS.ini").unlink(), {}, "no PARAMS.ini"),
        (lambda d: None, {"cycle": 5}, "wingbeat 5 is not covered by the logs"),
        (lambda d: None, {"side": "left"}, "no forces_leftwing.t"),
        (lambda d: None, {"wing_file": "KINE"}, "not a WABBIT wing-shape ini"),
        (lambda d: None, {"kinematics": "fourier"}, "kinematics must be"),
        (lambda d: _cut_rows(d / "forces_rightwing.t", 1.40, 1.45), {}, "gap of 0.05"),
        (
            lambda d: (d / "WING_musca_noAlula_outline_digitized.csv").unlink(),
            {},
            r"no planform could be read \(wing shape file 'WING_musca_noAlula.ini' is missing "
            r"or empty and there is no outline table; no planform\); give it with --wing-file",
        ),
    ],
)
def test_broken_folders_say_what_to_do(refdata, tmp_path, change, kwargs, match):
    folder = solver_layout(HOUSEFLY, tmp_path / "run")
    change(folder)
    if kwargs.get("wing_file") == "KINE":
        kwargs = {"wing_file": folder / KINE}
    if kwargs.get("side") == "left":
        (folder / "forces_leftwing.t").unlink()
    with pytest.raises(CFDDataError, match=match) as err:
        run_case(folder, **kwargs)
    assert "\n" not in str(err.value)


def test_config_run_equals_the_bundled_reference(refdata, tmp_path):
    from calib.config import load_config

    solver_layout(HOUSEFLY, tmp_path / "run")
    cfg = tmp_path / "cal.toml"
    cfg.write_text(
        '[[case]]\nname = "mine"\nrun = "run"\nchannels = ["Fx", "Fz"]\n\n'
        f'[[case]]\nname = "bundled"\nreference = "housefly"\nrefdata = "{refdata}"\n'
        'channels = ["Fx", "Fz"]\n'
    )
    spec = load_config(cfg)
    mine, bundled = spec.cases
    for ch in ("Fx", "Fz"):
        np.testing.assert_array_equal(mine.observed[ch], bundled.observed[ch])
        for term, (r0, _) in mine.responses.items():
            np.testing.assert_allclose(
                r0[ch],
                bundled.responses[term][0][ch],
                rtol=0,
                atol=1e-12 * max(np.abs(r0[ch]).max(), 1e-300),
            )
    assert mine.provenance["run"].endswith("run")


def test_the_default_calibration_holds_each_cycle_mean(refdata, tmp_path):
    """By default each channel whose |mean| > 0.2 RMS gets its observed cycle mean as an
    extra observation with sd 2% of itself (calib.likelihood.cycle_mean_observations), said
    in the case's notes; a case's own cycle_means win; hold_means = 0 holds none; the same
    for `ubet calibrate --run` (spec_for_run)."""
    from calib import likelihood as lik
    from calib.config import load_config, spec_for_run
    from calib.model import CalibrationError

    solver_layout(HOUSEFLY, tmp_path / "run")
    cfg = tmp_path / "cal.toml"
    body = '[[case]]\nname = "mine"\nrun = "run"\nchannels = ["Fx", "Fy", "Fz"]\n'
    cfg.write_text(body)
    (case,) = load_config(cfg).cases
    expected = lik.cycle_mean_observations(case.observed, 0.02)
    assert set(expected) == {"Fx", "Fy", "Fz"}  # every channel's mean is > 0.2 RMS here
    assert case.cycle_means == expected
    for ch, (mean, sd) in case.cycle_means.items():
        assert mean == pytest.approx(float(np.mean(case.observed[ch])), rel=1e-12)
        assert sd == pytest.approx(0.02 * abs(mean), rel=1e-12)
    assert any("held to 2%" in n for n in case.provenance["notes"])
    assert spec_for_run(tmp_path / "run").cases[0].cycle_means == expected
    cfg.write_text(body + "cycle_means = { Fz = [1.5, 0.1] }\n")
    (case,) = load_config(cfg).cases
    assert case.cycle_means["Fz"] == (1.5, 0.1) and case.cycle_means["Fx"] == expected["Fx"]
    cfg.write_text("[calibration]\nhold_means = 0\n\n" + body)
    (case,) = load_config(cfg).cases
    assert case.cycle_means == {}
    assert not any("held" in n for n in case.provenance["notes"])
    cfg.write_text("[calibration]\nhold_means = -0.1\n\n" + body)
    with pytest.raises(CalibrationError, match="hold_means"):
        load_config(cfg)


@pytest.mark.parametrize(
    "body, match",
    [
        ('run = "run"\nchannels = ["Fq"]', "no channel Fq"),
        ('run = "run"\ncase_file = "x.toml"\nchannels = ["Fx"]', "exactly one of"),
        ('run = "nowhere"\nchannels = ["Fx"]', "not a folder"),
        ('run = "run"\ncycle = 9\nchannels = ["Fx"]', "wingbeat 9 is not covered"),
        ('reference = "robofly"\nside = "left"\nchannels = ["F_vertical"]', "apply to run folders"),
    ],
)
def test_bad_run_cases_in_a_config(refdata, tmp_path, body, match):
    from calib.config import load_config
    from calib.model import CalibrationError

    solver_layout(HOUSEFLY, tmp_path / "run")
    cfg = tmp_path / "cal.toml"
    cfg.write_text(f'[[case]]\nname = "mine"\n{body}\n')
    with pytest.raises(CalibrationError, match=match):
        load_config(cfg)


@pytest.mark.slow
def test_three_commands_calibrate_predict_validate(refdata, tmp_path, capsys):
    """From the command line alone: calibrate with run = ... on a solver-layout copy of the
    housefly folder and a FLUSI-style copy of the bumblebee run (its wingbeat 1), predict the
    WABBIT bumblebee folder's wingbeat 2 with both bands, score it; and validate the posterior
    directly against the housefly's other wingbeat."""
    from test_flusi import flusi_folder

    solver_layout(HOUSEFLY, tmp_path / "housefly")
    bee = shutil.copytree(BUMBLEBEE, tmp_path / "bumblebee")
    flusi_folder(BUMBLEBEE, tmp_path / "bumblebee_flusi")  # the same run as FLUSI writes it
    cfg = tmp_path / "cal.toml"
    # 2 x (100 + 100): "auto" takes numpyro where installed (PyMC's sampler spent 66 s in
    # the deep trees of this two-case model's short tuning)
    cfg.write_text(
        "[calibration]\ndraws = 100\ntune = 100\nchains = 2\ncores = 2\n\n"
        '[[case]]\nname = "housefly"\nrun = "housefly"\n'
        'channels = ["Fx", "Fy", "Fz"]\n\n'
        '[[case]]\nname = "bee_flusi"\nrun = "bumblebee_flusi"\ncycle = 1\n'
        'channels = ["Fx", "Fz"]\n'
    )
    cal, pred, val, val0 = (tmp_path / n for n in ("cal", "pred", "val", "val0"))
    assert main(["calibrate", str(cfg), "--out", str(cal), "--no-progress"]) == 0
    assert (
        main(
            [
                "calibrate",
                "--predict",
                str(bee),
                "--posterior",
                str(cal / "posterior.nc"),
                "--out",
                str(pred),
            ]
        )
        == 0
    )
    meta = json.loads((pred / "prediction.json").read_text())
    assert meta["target"]["kind"] == "run" and meta["target"]["cycle"] == 2
    assert set(meta["bands"]) == {"coefficient", "predictive"}
    assert main(["validate", str(pred), "--against", str(bee), "--out", str(val)]) == 0
    scores = json.loads((val / "scores.json").read_text())["scores"]
    for ch in ("Fx", "Fy", "Fz"):
        s = scores[ch]
        assert 0 < s["nrmse"] < 1.5 and np.isfinite(s["lag"])
        # the predictive band is the coefficient band widened by the discrepancy model
        assert s["predictive_width_94_over_rms"] > s["coefficient_width_94_over_rms"]
        assert s["predictive_inside_94"] >= s["coefficient_inside_94"]
    assert (val / "validation.png").stat().st_size > 0
    assert (
        main(
            [
                "validate",
                str(cal / "posterior.nc"),
                "--against",
                str(tmp_path / "housefly"),
                "--cycle",
                "0",
                "--out",
                str(val0),
            ]
        )
        == 0
    )
    assert (val0 / "prediction.csv").is_file() and (val0 / "scores.csv").is_file()
    # the third band kind: surrogate-corrected, from a surrogate trained on the two run folders
    (tmp_path / "s.toml").write_text(
        "[surrogate]\nn_time = 100\nn_members = 1\nseed = 1\n"
        '[[case]]\nreference = "bumblebee"\ncycle = 2\n'
        f'refdata = "{REFDATA}"\n[[case]]\nreference = "housefly"\ncycle = 1\n'
        f'refdata = "{REFDATA}"\n'
    )
    sur, spred, sval = tmp_path / "s.npz", tmp_path / "spred", tmp_path / "sval"
    assert (
        main(["surrogate", "train", str(tmp_path / "s.toml"), "--out", str(sur), "--no-progress"])
        == 0
    )
    assert (
        main(
            [
                "calibrate",
                "--predict",
                str(bee),
                "--cycle",
                "1",
                "--posterior",
                str(cal / "posterior.nc"),
                "--surrogate",
                str(sur),
                "--out",
                str(spred),
            ]
        )
        == 0
    )
    assert set(json.loads((spred / "prediction.json").read_text())["bands"]) == {
        "coefficient",
        "predictive",
        "surrogate",
    }
    assert main(["validate", str(spred), "--against", str(bee), "--out", str(sval)]) == 0
    s = json.loads((sval / "scores.json").read_text())["scores"]["Fz"]
    assert 0 <= s["surrogate_inside_94"] <= 1 and np.isfinite(s["surrogate_nrmse"])
    # nothing is overwritten without --overwrite
    capsys.readouterr()
    assert main(["validate", str(pred), "--against", str(bee), "--out", str(val)]) == 2
    assert "exist" in capsys.readouterr().err


def test_validate_errors(refdata, tmp_path, capsys):
    assert (
        main(
            [
                "validate",
                str(tmp_path / "none"),
                "--against",
                str(HOUSEFLY),
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "p").mkdir()
    assert (
        main(
            [
                "validate",
                str(tmp_path / "p"),
                "--against",
                str(HOUSEFLY),
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    assert "no prediction.json" in capsys.readouterr().err


def test_predict_a_run_folder(refdata, tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["predict", "--run", str(BUMBLEBEE), "--out", str(out), "--no-figures"]) == 0
    text = (out / "timeseries.csv").read_text().splitlines()
    assert len(text) == 201 and text[0].startswith("t [s],t/T [-]")
    assert main(["predict", str(BUMBLEBEE), "--out", str(tmp_path / "q")]) == 2
    assert "--run" in capsys.readouterr().err


def test_a_folder_without_its_planform_takes_one_from_the_command_line(refdata, tmp_path, capsys):
    """A run folder whose wing-shape file is missing (the second housefly run of the same
    source has this wing: the digitised outline says so) is predicted, scored and calibrated
    with ``--wing-file``, the same as the folder that has the outline; without it the error
    says how, and where a case file or a configuration has its own wing the option is
    refused."""
    outline = HOUSEFLY / "WING_musca_noAlula_outline_digitized.csv"
    bare = solver_layout(HOUSEFLY, tmp_path / "bare", pointer=False, empty_wing=False)
    (bare / outline.name).unlink()
    out = tmp_path / "out"
    assert main(["predict", "--run", str(bare), "--out", str(out), "--no-figures"]) == 2
    assert "give it with --wing-file FILE" in capsys.readouterr().err
    args = ["--cycle", "1", "--no-figures", "--wing-file", str(outline)]
    assert main(["predict", "--run", str(bare), "--out", str(out), *args]) == 0
    ref = tmp_path / "ref"
    assert main(["predict", "--run", str(HOUSEFLY), "--out", str(ref), *args[:3]]) == 0
    assert (out / "timeseries.csv").read_text() == (ref / "timeseries.csv").read_text()
    spec = calib_config().spec_for_run([bare], wing_file=outline)
    same = calib_config().spec_for_run([HOUSEFLY])
    a, b = spec.cases[0], same.cases[0]
    np.testing.assert_array_equal(a.observed["Fz"], b.observed["Fz"])
    co = Coefficients()
    for ch, v in a.run(co).items():  # the model of the same wing
        np.testing.assert_array_equal(v, b.run(co)[ch])
    case = Path(__file__).resolve().parents[1] / "ubet" / "data" / "paper_kubeetle" / "chi_0.toml"
    assert main(["predict", str(case), "--out", str(tmp_path / "c"), *args[2:]]) == 2
    assert "a case file has its own" in capsys.readouterr().err
    assert main(["calibrate", str(case), "--out", str(tmp_path / "k"), *args[3:]]) == 2
    assert (
        "in a configuration give wing_file = ... in the run's [[case]]" in capsys.readouterr().err
    )


def test_the_run_options_of_the_command_line_are_the_case_keys(refdata, tmp_path):
    """--side and --kinematics-file reach every --run folder as the [[case]] keys of the same
    name: the bumblebee's left wing is its forces_leftwing.t, and naming the kinematics ini a
    folder would have found itself changes nothing; a file that is not there is refused."""
    config = calib_config()
    left = config.spec_for_run([BUMBLEBEE], side="left").cases[0]
    ref = run_case(BUMBLEBEE, side="left")
    np.testing.assert_array_equal(left.observed["Fz"], ref.reference["Fz"])
    right = config.spec_for_run([BUMBLEBEE]).cases[0]
    assert not np.allclose(left.observed["Fy"], right.observed["Fy"])
    ini = BUMBLEBEE / "bumblebee_new_kinematics.ini"
    named = config.spec_for_run([BUMBLEBEE], kinematics_file=ini).cases[0]
    co = Coefficients()
    for ch, v in named.run(co).items():
        np.testing.assert_array_equal(v, right.run(co)[ch])
    with pytest.raises(config.CalibrationError, match="--kinematics-file nothing.ini: no such"):
        config.spec_for_run([BUMBLEBEE], kinematics_file="nothing.ini")
    means = {}
    for side in ("left", "right"):  # the mirror image: the lateral force changes sign
        out = tmp_path / side
        args = ["predict", "--run", str(BUMBLEBEE), "--side", side, "--out", str(out)]
        assert main([*args, "--no-figures"]) == 0
        d = pd.read_csv(out / "timeseries.csv")
        means[side] = d[["F_global_x+ [-]", "F_global_y+ [-]", "F_global_z+ [-]"]].mean().values
    np.testing.assert_allclose(means["left"], means["right"] * [1, -1, 1], atol=1e-9)
    assert abs(means["left"][1]) > 1e-3


def calib_config():
    pytest.importorskip("pymc")
    from calib import config

    return config


def test_user_csv_in_other_units_is_refused(tmp_path):
    """A CSV of lift in degrees (or body weights) cannot calibrate a model in newtons."""
    from calib.config import load_config
    from calib.model import CalibrationError

    root = Path(__file__).resolve().parents[1]
    case = root / "ubet" / "data" / "paper_kubeetle" / "chi_0.toml"
    t = np.linspace(0.0, 2.0 / 38.5, 201)
    for unit in ("deg", "m_body g"):
        (tmp_path / "d.csv").write_text(
            f"t [s],L [{unit}]\n"
            + "\n".join(f"{x:.12g},{np.sin(2 * np.pi * 38.5 * x):.12g}" for x in t)
            + "\n"
        )
        (tmp_path / "c.toml").write_text(
            f'[[case]]\nname = "w"\ncase_file = "{case}"\ndata = "d.csv"\nchannels = ["L"]\n'
        )
        with pytest.raises(
            CalibrationError,
            match=r"column L is in \[.*\], but the model's L "
            r"is in \[N\]",
        ):
            load_config(tmp_path / "c.toml")


def test_one_wingbeat_of_own_data_wraps_around(tmp_path):
    """The project's own UVLM case and its one-wingbeat CSV (samples up to, not including, the
    period's end) calibrate without extra settings: the data are resampled periodically."""
    from calib.config import load_config
    from calib.model import CalibrationError

    root = Path(__file__).resolve().parents[1] / "data" / "reference_uvlm"
    text = (
        f'[[case]]\nname = "uv"\ncase_file = "{root / "uvlm_base.toml"}"\n'
        f'data = "{root / "uvlm_base.csv"}"\nchannels = ["L", "D"]\n'
    )
    (tmp_path / "c.toml").write_text(text)
    case = load_config(tmp_path / "c.toml").cases[0]
    from ubet.io.reference import read_csv

    raw = read_csv(root / "uvlm_base.csv")
    assert case.observed["L"][0] == pytest.approx(raw.channel("L")[0], rel=1e-9)
    assert np.all(np.isfinite(case.observed["D"]))
    (tmp_path / "c.toml").write_text(text + "periodic = false\n")
    with pytest.raises(Exception, match="reach outside the data"):
        load_config(tmp_path / "c.toml")
    (tmp_path / "c.toml").write_text(text + 'periodic = "yes"\n')
    with pytest.raises(CalibrationError, match="periodic must be true or false"):
        load_config(tmp_path / "c.toml")


def test_a_log_cut_off_mid_number_is_refused(refdata, tmp_path):
    """A run killed while writing leaves a last row cut mid-number, its column count intact."""
    from ubet.io.wabbit import read_t_file

    lines = (BUMBLEBEE / "forces_rightwing.t").read_text().splitlines()
    cells = lines[-1].split()
    cells[-1] = cells[-1][:6]
    (tmp_path / "forces_rightwing.t").write_text("\n".join(lines[:-1] + [" ".join(cells)]))
    with pytest.raises(CFDDataError, match="cut off"):
        read_t_file(tmp_path / "forces_rightwing.t")
    read_t_file(BUMBLEBEE / "forces_rightwing.t")  # the whole log reads


def test_the_run_folder_model_is_simulate_rigid(refdata):
    """The run folder's model(co), its kinematics prepared once, gives exactly the channels of
    simulate_rigid's total global force and moment, whatever the coefficients and
    induced-velocity choice and their order."""
    from ubet.rigid import simulate_rigid, stroke_plane_loads

    ref = housefly(refdata, n_span=12)
    s = ref.setup
    sets = [
        (Coefficients(), None),
        (Coefficients().replace(cl1=1.1, c_rot_omega=0.6), False),
        (Coefficients(), True),
        (Coefficients(), None),
    ]
    got = [ref.model(co, induced_velocity=iv) for co, iv in sets]
    for (co, iv), out in zip(sets, got):
        ds = simulate_rigid(
            s["motion"], s["wing"], 1.0, 1.0, co, t=ref.t, n_span=12, induced_velocity=iv
        ).sel(component="total")
        F, M = ds.F_global.values, ds.M_global.values
        for i, a in enumerate("xyz"):
            np.testing.assert_array_equal(out[f"F{a}"], F[:, i])
            np.testing.assert_array_equal(out[f"M{a}"], M[:, i])
        Mb = s["motion"].body_matrix()
        sp = stroke_plane_loads(s["motion"], ref.t, 1.0, F @ Mb.T, M @ Mb.T)
        for ch, v in sp.items():
            np.testing.assert_array_equal(out[ch], v, err_msg=ch)
    for ch in got[0]:
        np.testing.assert_array_equal(got[0][ch], got[3][ch])


def test_the_skin_friction_takes_the_viscosity_or_is_left_out(refdata, tmp_path):
    """A run folder brings PARAMS.ini's nu to the model (the skin friction); a calibration of a
    case that gives no viscosity leaves the skin friction out of the default library and says
    so, and refuses it where the configuration asks for it by name."""
    from calib.config import load_config
    from calib.model import CalibrationError

    ref = run_case(HOUSEFLY)
    assert ref.setup["viscosity"] == pytest.approx(2.41e-3)
    assert any("viscosity nu = 0.00241" in n for n in ref.notes)
    root = Path(__file__).resolve().parents[1] / "data" / "reference_uvlm"
    text = (
        f'[[case]]\nname = "uv"\ncase_file = "{root / "uvlm_base.toml"}"\n'
        f'data = "{root / "uvlm_base.csv"}"\nchannels = ["L", "D"]\n'
    )
    (tmp_path / "c.toml").write_text(text)
    spec = load_config(tmp_path / "c.toml")
    assert "skin_friction" not in spec.terms and "spanwise_outflow" in spec.terms
    assert "skin_friction" not in spec.cases[0].responses
    assert any("no fluid viscosity" in n for n in spec.cases[0].provenance["notes"])
    (tmp_path / "c.toml").write_text(
        '[calibration]\nterms = ["rotational_drag", "skin_friction"]\n' + text
    )
    with pytest.raises(CalibrationError, match="gives no fluid viscosity"):
        load_config(tmp_path / "c.toml")


def test_a_hover_case_file_with_its_viscosity_keeps_the_skin_friction(tmp_path):
    """A hover case file's [conditions] viscosity reaches the calibration: the default
    library keeps the skin friction (without it, the term is left out)."""
    from calib.config import load_config

    root = Path(__file__).resolve().parents[1] / "data" / "reference_uvlm"
    text = (root / "uvlm_base.toml").read_text()
    assert "[conditions]" in text and "viscosity" not in text
    (tmp_path / "case.toml").write_text(
        text.replace("[conditions]", "[conditions]\nviscosity = 1.5e-5")
    )
    (tmp_path / "c.toml").write_text(
        f'[[case]]\nname = "uv"\ncase_file = "case.toml"\n'
        f'data = "{root / "uvlm_base.csv"}"\nchannels = ["L", "D"]\n'
    )
    spec = load_config(tmp_path / "c.toml")
    assert "skin_friction" in spec.terms and "skin_friction" in spec.cases[0].responses


def test_a_wing_that_does_not_flap_is_named_in_the_error(refdata):
    """The housefly run flaps its right wing only (FlappingMotion_left=none): its left wing
    is refused with the folder, the side and PARAMS.ini's setting, not a bare model error."""
    with pytest.raises(
        CFDDataError, match="left wing: the wing does not flap.*FlappingMotion_left=none"
    ):
        run_case(HOUSEFLY, side="left")


def test_several_run_folders_calibrate_together(refdata, tmp_path):
    """`ubet calibrate --run A B`: one case per folder (each its own channels, wingbeat, held
    means and noise model), named by the folder, its parent's name added where two folders
    share a name; a folder given twice, or not a folder, is refused."""
    from calib.config import spec_for_run
    from calib.model import CalibrationError

    a = solver_layout(HOUSEFLY, tmp_path / "a" / "run")
    b = solver_layout(BUMBLEBEE, tmp_path / "b" / "run", pointer=False, empty_wing=False)
    spec = spec_for_run([a, b])
    assert [c.name for c in spec.cases] == ["a_run", "b_run"]
    for case, alone in zip(spec.cases, (spec_for_run(f).cases[0] for f in (a, b)), strict=True):
        assert case.cycle_means == alone.cycle_means
        for ch in ("Fx", "Fy", "Fz"):
            np.testing.assert_array_equal(case.observed[ch], alone.observed[ch])
    assert [c.provenance["cycle"] for c in spec.cases] == [1, 2]
    with pytest.raises(CalibrationError, match="given twice"):
        spec_for_run([a, tmp_path / "a" / ".." / "a" / "run"])
    with pytest.raises(CalibrationError, match="not a folder"):
        spec_for_run([a, tmp_path / "missing"])
    with pytest.raises(CalibrationError, match="--cycle must be a whole wingbeat number"):
        spec_for_run(a, cycle=-1)
