"""WABBIT/FLUSI readers: ini dialect, .t logs, kinematics and planform conventions, run folders.

The key check: the wing angles rebuilt from each run's kinematics .ini agree with the angles the
solver logged in kinematics.t (< 0.1 deg), and their time derivatives with its logged angular
velocity and acceleration.
"""

from pathlib import Path

import numpy as np
import pytest

from ubet.errors import CFDDataError
from ubet.io.reference import TimeHistory
from ubet.io.wabbit import (
    PeriodicHermite,
    WingAngles,
    angle_errors_deg,
    read_ini,
    read_kinematics_ini,
    read_params,
    read_run,
    read_t_file,
    read_wing_shape_ini,
)

REFDATA = Path(__file__).resolve().parents[1].parent / "shared" / "refdata"
QSM = "adaptive-cfd__QSM-insects"
BUMBLEBEE = f"{QSM}/example_CFD_data"
HOUSEFLY = f"{QSM}/phi120.00_phim20.00_dTau0.05"
TOL_DEG = 0.1


@pytest.fixture(scope="module")
def refdata():
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: these tests need ../shared/refdata")
    return REFDATA


@pytest.fixture(scope="module")
def bumblebee(refdata):
    return read_run(refdata / BUMBLEBEE)


@pytest.fixture(scope="module")
def housefly(refdata):
    return read_run(refdata / HOUSEFLY)


# ------------------------------------------------------------------ ini dialect
INI = """; a comment
[Insects]
% another comment, with alpha_down=70 inside
x_pivot_r=0.3 -0.23 0.23; (vector) position of right wing
eta0=-37.5; stroke plane angle in degrees
DoF=000000; flags stay strings
tree_x0=0.0, 0.0, 0.0;
WingShape=from_file::wing.ini;
empty=;
exp=1.5d-3
[Wing]
ai_wings=(/-0.01 -0.10 0.03/)
matrix=(/ 1 2 3
          4 5 6 /)
column=(/ 1
  2
  3 /);
"""


def test_ini_values_vectors_strings_and_matrices(tmp_path):
    path = tmp_path / "a.ini"
    path.write_text(INI)
    ini = read_ini(path)
    ins = ini["Insects"]
    np.testing.assert_array_equal(ins["x_pivot_r"], [0.3, -0.23, 0.23])
    assert ins["eta0"] == -37.5 and ins["exp"] == 1.5e-3
    assert ins["DoF"] == "000000" and ins["WingShape"] == "from_file::wing.ini"
    np.testing.assert_array_equal(ins["tree_x0"], [0, 0, 0])
    assert ins["empty"] is None
    np.testing.assert_array_equal(ini["Wing"]["ai_wings"], [-0.01, -0.10, 0.03])
    np.testing.assert_array_equal(ini["Wing"]["matrix"], [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(ini["Wing"]["column"], [1, 2, 3])


@pytest.mark.parametrize(
    "text, match",
    [
        ("[kinematics]\nnfft_phi 1;\n", "line 2: 'nfft_phi 1;' is neither a comment"),
        ("[kinematics\nnfft_phi=1;\n", "line 1: malformed section header"),
        ("nfft_phi=1;\n[kinematics]\n", "line 1: key 'nfft_phi' comes before any \\[Section\\]"),
        ("[Wing]\nai=(/ 1 2\n 3\n", "line 2: '\\(/' opened for 'ai' is never closed"),
        ("[Wing]\nai=(/ 1 2\n 3 4 5 /)\n", "rows of the \\(/ ... /\\) matrix differ in length"),
        ("[Wing]\nai=(/ 1 x 3 /)\n", "must hold numbers only; found '1 x 3'"),
        ("[Wing]\nai=(/ 1 2 /) 3\n", "unexpected '3' after '/\\)'"),
        ("[Wing]\n=3\n", "line 2: '=3' has no key"),
        ("[Wing]\na=1\na=2\n", "line 3: key 'a' is given twice in \\[Wing\\]"),
        ("; only comments\n", "no \\[Section\\] found"),
    ],
)
def test_malformed_ini_lines_are_rejected(tmp_path, text, match):
    path = tmp_path / "bad.ini"
    path.write_text(text)
    with pytest.raises(CFDDataError, match=match):
        read_ini(path)


def test_duplicate_keys_can_follow_the_solver(tmp_path):
    path = tmp_path / "dup.ini"
    path.write_text("[Wing]\na=1\na=2\n")
    assert read_ini(path, duplicate_keys="first") == {"Wing": {"a": 1.0}}


def test_every_refdata_ini_parses(refdata):
    flusi = refdata / "pseudospectators__FLUSI"
    for path in [
        *(refdata / BUMBLEBEE).glob("*.ini"),
        *(refdata / HOUSEFLY).glob("*.ini"),
        flusi / "fruitfly_fry_kinematics.ini",
        flusi / "bumblebee_new_kinematics.ini",
        flusi / "kinematics_fourier_extracted.ini",
    ]:
        assert read_ini(path), path
    # the third-party extraction repeats 'comment=' lines: readable the way the solver reads
    with pytest.raises(CFDDataError, match="key 'comment' is given twice"):
        read_ini(flusi / "wing_shapes_fourier_extracted.ini")
    shapes = read_ini(flusi / "wing_shapes_fourier_extracted.ini", duplicate_keys="first")
    assert shapes["bumblebee"]["a0_wings"] == pytest.approx(0.594557593733011)
    fry = read_kinematics_ini(flusi / "fruitfly_fry_kinematics.ini")
    assert np.degrees(fry.phi.a0) == pytest.approx(25.4649391037 / 2)


# ------------------------------------------------------------------ .t logs
def write_t(path, rows, header=None):
    lines = ([header] if header else []) + [" ".join(f"{v:.8E}" for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def forces_rows(n=50, dt=0.02):
    t = np.arange(n) * dt
    return np.column_stack([t, np.sin(2 * np.pi * t), np.cos(2 * np.pi * t), t])


def test_forces_and_moments_layouts(tmp_path):
    th = read_t_file(write_t(tmp_path / "forces_rightwing.t", forces_rows()))
    assert isinstance(th, TimeHistory)
    assert list(th.channels) == ["Fx", "Fy", "Fz"]
    assert set(th.units.values()) == {"rho R^4 f^2"}
    assert th.frame == "global" and th.time_units == "1/f" and th.frequency == 1.0
    m = np.column_stack([forces_rows(), forces_rows()[:, 1:]])
    mw = read_t_file(write_t(tmp_path / "moments_rightwing.t", m))
    assert list(mw.channels) == ["Mx", "My", "Mz", "Mx_iw", "My_iw", "Mz_iw"]
    assert "inertial moment about its hinge" in mw.provenance["notes"][0]
    assert list(read_t_file(write_t(tmp_path / "moments.t", forces_rows())).channels) == [
        "Mx",
        "My",
        "Mz",
    ]


def test_header_names_units_and_fortran_exponents(tmp_path):
    path = tmp_path / "kinematics.t"
    path.write_text(
        "%  time   psi (rad)   eta_stroke   rot_rel_r_w_x\n 0.0 1.0 2.0 3.0\n 0.5 1.0-100 2.0 3.0\n"
    )
    th = read_t_file(path)
    assert th.units == {"psi": "rad", "eta": "rad", "rot_rel_r_w_x": "rad f"}
    assert th["psi"][1] == 1e-100
    assert th.frame == "mixed" and "eta_stroke" in th.provenance["notes"][0]


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda r: r.__setitem__((7, 2), np.nan), "channel 'Fy' holds nan at row 7"),
        (lambda r: r.__setitem__((3, 1), np.inf), "channel 'Fx' holds inf at row 3"),
        (lambda r: r.__setitem__((5, 0), 0.01), "time goes back at line 6 .*restarts='supersede'"),
        (lambda r: r.__setitem__((5, 0), r[4, 0]), "time repeats at line 6"),
        (lambda r: r.__setitem__((2, 0), np.nan), "line 3: the time is nan"),
    ],
)
def test_broken_t_files_are_rejected(tmp_path, mutate, match):
    rows = forces_rows()
    mutate(rows)
    with pytest.raises(CFDDataError, match=match):
        read_t_file(write_t(tmp_path / "forces_rightwing.t", rows))


def test_t_file_rows_of_different_length_and_unknown_layout(tmp_path):
    path = write_t(tmp_path / "forces.t", forces_rows())
    path.write_text(path.read_text() + " 1.0 2.0 3.0\n")
    with pytest.raises(CFDDataError, match="line 51 has 3 columns, the first data line has 4"):
        read_t_file(path)
    other = write_t(tmp_path / "drag.t", forces_rows())
    with pytest.raises(CFDDataError, match="no known layout.*pass names="):
        read_t_file(other)
    with pytest.raises(CFDDataError, match="unknown unit 'newtons'"):
        read_t_file(other, names=["a", "b", "c"], units="newtons")
    th = read_t_file(other, names=["a", "b", "c"], units={"a": "N", "b": "N", "c": "s"})
    with pytest.raises(CFDDataError, match="no channel 'Fz'; available channels: a, b, c"):
        th["Fz"]


def test_restarts_supersede_overwritten_rows_and_record_it(tmp_path):
    rows = forces_rows(n=30, dt=0.1)  # t = 0 .. 2.9
    restart = forces_rows(n=30, dt=0.1)[12:] + [0.0, 10, 10, 10]
    again = restart[-1:] + [0.0, 5, 0, 0]  # t = 2.9 written again, other value
    rows = np.vstack([rows[:25], restart, again])  # back to t = 1.2, repeat at the end
    path = write_t(tmp_path / "forces_rightwing.t", rows)
    th = read_t_file(path, restarts="supersede")
    np.testing.assert_allclose(th.time, np.arange(30) * 0.1, atol=1e-12)
    assert th["Fx"][12] == pytest.approx(10 + np.sin(2 * np.pi * 1.2))  # the restarted run
    trimmed = th.provenance["trimmed"]
    assert trimmed[0].startswith(
        "solver restart at data row 25 (0-based): time goes back from "
        "t = 2.4 to 1.2; dropped the 13 earlier rows"
    )
    assert trimmed[1].startswith("dropped data row 42 (0-based): t = 2.9 written again in row 43")
    assert th["Fx"][-1] == pytest.approx(again[0, 1])  # the last one wins


# ------------------------------------------------------------------ kinematics conventions
def kinematics_ini(tmp_path, body, kind="fourier", units="degree", convention="flusi"):
    path = tmp_path / "kine.ini"
    path.write_text(
        f"[kinematics]\ntype={kind};\nunits={units};\nconvention={convention};\n" + body
    )
    return path


FOURIER = (
    "nfft_phi=1;\na0_phi=48;\nai_phi=57.5;\nbi_phi=0;\nnfft_alpha=2;\na0_alpha=30;\n"
    "ai_alpha=0 1;\nbi_alpha=67.9 0;\nnfft_theta=0;\na0_theta=-12.5;\nai_theta=;\n"
    "bi_theta=;\n"
)


def test_fourier_kinematics_use_a0_over_2_and_degrees(tmp_path):
    ang = read_kinematics_ini(kinematics_ini(tmp_path, FOURIER))
    t = np.linspace(0, 2, 41)
    alpha, phi, theta = ang.evaluate(t)
    w = 2 * np.pi * t
    np.testing.assert_allclose(np.degrees(phi), 24 + 57.5 * np.cos(w), atol=1e-12)
    np.testing.assert_allclose(np.degrees(alpha), 15 + 67.9 * np.sin(w) + np.cos(2 * w), atol=1e-12)
    np.testing.assert_allclose(np.degrees(theta), -6.25, atol=1e-12)
    dalpha = ang.evaluate(t, 1)[0]
    np.testing.assert_allclose(
        np.degrees(dalpha), 2 * np.pi * (67.9 * np.cos(w) - 2 * np.sin(2 * w)), atol=1e-9
    )
    sisc = read_kinematics_ini(kinematics_ini(tmp_path, FOURIER, convention="sisc"))
    np.testing.assert_allclose(sisc.evaluate(t)[2], -theta)
    rad = read_kinematics_ini(kinematics_ini(tmp_path, FOURIER, units="radiant"))
    np.testing.assert_allclose(rad.evaluate(t)[1], np.radians(np.degrees(phi)) * 180 / np.pi)


def test_hermite_interpolant_passes_nodes_with_their_slopes():
    n = 20
    tau = np.arange(n) / n
    h = PeriodicHermite(tuple(np.sin(2 * np.pi * tau)), tuple(2 * np.pi * np.cos(2 * np.pi * tau)))
    v, d1, d2 = h.evaluate(tau + 3.0)  # periodic: t = 3 + tau
    np.testing.assert_allclose(v, np.sin(2 * np.pi * tau), atol=1e-12)
    np.testing.assert_allclose(d1, 2 * np.pi * np.cos(2 * np.pi * tau), atol=1e-9)
    t = np.linspace(0, 1, 1001)
    v, d1, d2 = h.evaluate(t)
    np.testing.assert_allclose(v, np.sin(2 * np.pi * t), atol=3e-5)  # O(h^4) interpolation
    eps = 1e-6
    fd1 = (h.evaluate(t + eps)[0] - h.evaluate(t - eps)[0]) / (2 * eps)
    np.testing.assert_allclose(d1, fd1, atol=1e-6)
    inner = np.abs(np.mod(t * n, 1.0) - 0.5) < 0.45  # 2nd derivative jumps at the nodes
    fd2 = (h.evaluate(t + eps)[1] - h.evaluate(t - eps)[1]) / (2 * eps)
    np.testing.assert_allclose(d2[inner], fd2[inner], atol=1e-4)
    np.testing.assert_allclose(h.evaluate(t, frequency=2.0)[1], 2 * h.evaluate(2 * t)[1])


@pytest.mark.parametrize(
    "body, kind, match",
    [
        (
            "nfft_phi=2;\nai_phi=1;\nbi_phi=1 2;\n",
            "fourier",
            "ai_phi has 1 values but nfft_phi = 2",
        ),
        ("nfft_alpha=1;\nai_alpha=1;\nbi_alpha=1;\n", "hermite", "need nfft_alpha >= 2 nodes"),
        ("nfft_phi=1.5;\n", "fourier", "nfft_phi must be a whole number"),
        ("nfft_phi=1;\nai_phi=x;\nbi_phi=1;\n", "fourier", "ai_phi must be numbers"),
        ("", "chebyshev", "type must be fourier or hermite"),
    ],
)
def test_broken_kinematics_ini_is_rejected(tmp_path, body, kind, match):
    with pytest.raises(CFDDataError, match=match):
        read_kinematics_ini(kinematics_ini(tmp_path, body, kind=kind))


def test_kinematics_ini_needs_its_section(tmp_path):
    path = tmp_path / "k.ini"
    path.write_text("[Wing]\ntype=fourier\n")
    with pytest.raises(CFDDataError, match="no \\[kinematics\\] section; sections are Wing"):
        read_kinematics_ini(path)


# ------------------------------------------------------------------ the two WABBIT runs
def test_run_setup_from_params(bumblebee, housefly):
    s = bumblebee.setup
    assert s.eta0_deg == -37.5 and s.yawpitchroll_0_deg == (180.0, -24.5, 0.0)
    assert s.x_pivot_r == (0.3, -0.23, 0.23) and s.x_pivot_l == (0.3, 0.23, 0.23)
    assert s.u_mean == (1.246, 0.0, 0.0) and s.nu == pytest.approx(5.9204e-4)
    assert s.kinematics_file_right == "bumblebee_new_kinematics.ini"
    assert s.eta0 == pytest.approx(np.radians(-37.5)) and s.time_max == 3.0
    h = housefly.setup
    assert (h.right_wing, h.left_wing, h.body_type) == (True, False, "nobody")
    assert h.motion_right == "from_file::kine.ini" and h.kinematics_file_right == "kine.ini"
    assert h.u_mean == (-0.248, 0.0, -0.6) and h.eta0_deg == -35.0
    assert h.restart_time == pytest.approx(1.896682)  # input_files=ux_000001896682.h5


def test_each_run_loads_into_time_histories(bumblebee, housefly):
    for run in (bumblebee, housefly):
        for th in (run.forces, run.moments, run.kinematics):
            assert isinstance(th, TimeHistory) and th.time_units == "1/f"
        assert run.forces.frame == "global" and run.moments.frame == "global"
        assert run.forces.kinematics is run.angles_right and run.forces.wing is run.wing
        files = run.provenance["files"]
        assert any(f.endswith("PARAMS.ini") for f in files)
        assert any(f.endswith("kinematics.t") for f in files)
    assert bumblebee.forces.time.size == 6598 and bumblebee.forces.n_cycles == 3
    assert list(bumblebee.moments.channels) == ["Mx", "My", "Mz", "Mx_iw", "My_iw", "Mz_iw"]
    assert any(f.endswith("bumblebee_wing_shape.ini") for f in bumblebee.provenance["files"])
    # housefly: the named kine.ini and WING_musca_noAlula.ini are missing; substitutes recorded
    notes = " ".join(housefly.provenance["notes"])
    assert "kine.ini" in notes and "kinematics_compens_phi120.00" in notes
    assert "outline_digitized.csv" in notes
    assert housefly.forces.n_cycles == 2
    assert housefly.forces.provenance["trimmed"][0].startswith("solver restart at data row 1890")


def test_bumblebee_mean_force_per_wingbeat(bumblebee):
    """Golden values of the refdata README (right wing, global frame)."""
    f = bumblebee.forces.drop_transient(0.0012)
    assert f.provenance["trimmed"] == ["dropped 3 samples t < 0.0012 [1/f] (start-up transient)"]
    for k, expect in ((1, (-0.284, 0.542, 0.833)), (2, (-0.287, 0.546, 0.846))):
        c = f.cycle(k)
        np.testing.assert_allclose([c[n].mean() for n in ("Fx", "Fy", "Fz")], expect, atol=6e-4)


def test_bumblebee_angles_match_the_solver_log(bumblebee):
    """Fourier kinematics: all six logged angles, whole run, < 0.1 deg (found: < 1e-5 deg)."""
    for side in ("right", "left"):
        err = angle_errors_deg(bumblebee, side)
        assert max(err.values()) < TOL_DEG, (side, err)
        assert max(err.values()) < 1e-4, (side, err)  # the log's own print precision


def test_housefly_angles_match_the_solver_log(housefly):
    """Hermite kinematics of the right wing, compared over [0, time_max).

    phi and theta agree over the whole run. alpha agrees from the last restart on
    (t >= 1.896682, the run that used this PARAMS.ini); before it the solver logged this
    file's feathering angle advanced by 0.02 T (two Hermite nodes): an earlier leg of the run
    used a different kine.ini. The samples at t = 2 (the final time, logged twice) have all
    right-wing angles 0 and a force spike: :func:`read_run` drops them.
    """
    t_end = housefly.setup.time_max
    whole = angle_errors_deg(housefly, "right", t_max=t_end)
    assert whole["phi"] < TOL_DEG and whole["theta"] < TOL_DEG, whole
    t_r = housefly.setup.restart_time
    last_leg = angle_errors_deg(housefly, "right", t_min=t_r, t_max=t_end)
    assert max(last_leg.values()) < TOL_DEG, last_leg
    # the documented discrepancy, so that it cannot go unnoticed
    assert whole["alpha"] > 10.0
    log = housefly.kinematics
    early = log.time < t_r
    shifted = housefly.angles_right.alpha.evaluate(log.time[early] + 0.02)[0]
    assert np.degrees(np.max(np.abs(shifted - log["alpha_r"][early]))) < TOL_DEG
    # the left wing is FlappingMotion=none: phi = 0, alpha = 45 deg, theta = 0
    assert max(angle_errors_deg(housefly, "left", t_max=t_end).values()) < TOL_DEG
    # the spike rows at t = 2 (angles 0, Fx about -56) are dropped from every log, and said
    for log in (housefly.kinematics, housefly.forces, housefly.moments):
        assert log.time[-1] < t_end and abs(log.time[-1] - t_end) < 1e-3
    assert housefly.forces["Fx"][-1] > 0.5
    spikes = [n for n in housefly.provenance["notes"] if "spike" in n]
    assert [n.split(":")[0] for n in spikes] == [
        "forces_rightwing.t",
        "moments_rightwing.t",
        "kinematics.t",
    ], spikes
    # so the default window (whole log) finds only the documented feathering-angle offset
    default = angle_errors_deg(housefly)
    assert default["phi"] < TOL_DEG and default["theta"] < TOL_DEG, default


@pytest.mark.parametrize("run_name", ["bumblebee", "housefly"])
def test_angle_rates_match_the_logged_angular_velocity(run_name, request):
    """|omega|^2 = alpha'^2 + phi'^2 + theta'^2 - 2 alpha' phi' sin(theta) for FLUSI's
    rotation sequence; the solver logs omega and d omega/dt in the wing frame."""
    run = request.getfixturevalue(run_name)
    log = run.kinematics
    keep = log.time < run.setup.time_max
    if run.setup.restart_time and run_name == "housefly":
        keep &= log.time >= run.setup.restart_time
    t = log.time[keep]
    a = run.angles_right
    _, _, th = a.evaluate(t)
    da, dp, dth = a.evaluate(t, 1)
    dda, ddp, ddth = a.evaluate(t, 2)
    w = np.stack([log[f"rot_rel_r_w_{c}"][keep] for c in "xyz"])
    wdot = np.stack([log[f"rot_dt_r_w_{c}"][keep] for c in "xyz"])
    w2 = da**2 + dp**2 + dth**2 - 2 * da * dp * np.sin(th)
    dw2 = 2 * (da * dda + dp * ddp + dth * ddth) - 2 * (
        dda * dp * np.sin(th) + da * ddp * np.sin(th) + da * dp * dth * np.cos(th)
    )
    np.testing.assert_allclose(np.sqrt(w2), np.linalg.norm(w, axis=0), atol=1e-4)
    np.testing.assert_allclose(dw2, 2 * np.sum(w * wdot, axis=0), atol=1e-6 * np.abs(dw2).max())


# ------------------------------------------------------------------ planforms
def test_bumblebee_wing_shape_area_and_span(refdata, bumblebee):
    shape = read_wing_shape_ini(refdata / BUMBLEBEE / "bumblebee_wing_shape.ini")
    assert shape.area == pytest.approx(0.303, abs=5e-4)  # refdata README: about 0.303 R^2
    x, y = shape.contour()
    assert y.max() == pytest.approx(1.0, abs=1e-3)  # tip at R = 1 from the pivot
    assert 0.0 < y.min() < 0.06  # root just outboard of the pivot
    wing = bumblebee.wing
    assert wing.span == pytest.approx(y.max())
    assert wing.area == pytest.approx(shape.area, abs=3e-4)  # includes the tiny root ramp
    r, c = np.asarray(wing.r_over_R), np.asarray(wing.chord)
    assert c[0] == 0.0 and c[-1] == 0.0 and np.all(c[1:-1] > 0)
    assert r[1] * wing.span == pytest.approx(y.min(), abs=1e-4)


def test_leading_edge_is_the_side_the_wing_moves_toward(bumblebee):
    """In the wing frame the span axis moves with v_x = -omega_z y; +x_w (the side ubet takes
    as leading edge) must lead on both half strokes."""
    log = bumblebee.kinematics
    w = np.stack([log[f"rot_rel_r_w_{c}"] for c in "xyz"])
    toward_plus_x = -w[2]
    speed = np.linalg.norm(w, axis=0)
    assert np.mean(toward_plus_x > 0) > 0.95
    assert (
        np.sum(np.clip(toward_plus_x, None, 0) * speed) / np.sum(np.abs(toward_plus_x) * speed)
        > -1e-3
    )
    # hence the feather axis lies behind the leading edge over most of the span
    x_f = np.asarray(bumblebee.wing.feather_axis_offset)
    r = np.asarray(bumblebee.wing.r_over_R)
    assert np.all(x_f[(r > 0.1) & (r < 0.9)] > 0)


def test_housefly_planform_from_the_outline_table(housefly):
    assert housefly.wing.area == pytest.approx(0.313, abs=0.002)
    assert housefly.wing.span == 1.0


def test_wing_shape_ini_errors(tmp_path):
    path = tmp_path / "w.ini"
    path.write_text(
        "[Wing]\ntype=fourier\na0_wings=0.6\nai_wings=(/0.1 0.2/)\n"
        "bi_wings=(/0.1/)\nx0w=0\ny0w=0.5\n"
    )
    with pytest.raises(CFDDataError, match="ai_wings has 2 values, bi_wings 1"):
        read_wing_shape_ini(path)
    path.write_text(
        "[Wing]\ntype=fourier\na0_wings=0.2\nai_wings=(/0.3/)\nbi_wings=(/0/)\nx0w=0\ny0w=0.5\n"
    )
    with pytest.raises(CFDDataError, match="R\\(theta\\) <= 0"):
        read_wing_shape_ini(path).to_geometry()


def _linear_ini(path, shape, n=721, extra=""):
    """A ``type=linear`` wing ini of ``n`` points (theta_i, R_i) of a polar shape on 0..2 pi."""
    th = np.linspace(0.0, 2 * np.pi, n)
    row = " ".join
    path.write_text(
        "[Wing]\ntype=linear;\n"
        f"theta_i=(/{row(f'{v:.15g}' for v in th)}/)\n"
        f"R_i=(/{row(f'{v:.15g}' for v in shape.radius(th))}/)\n"
        f"x0w={shape.x0!r}\ny0w={shape.y0!r}\n{extra}"
    )
    return path


def test_a_linear_wing_shape_is_the_polar_shape_through_its_points(refdata, tmp_path):
    """WABBIT's ``type=linear``: R(theta) joined linearly between (theta_i, R_i) about (x0w,
    y0w). Sampled from the bumblebee's Fourier shape, it gives that shape's planform (to the
    error of the chords of 720 segments), also as the planform of a run folder."""
    fourier = read_wing_shape_ini(refdata / BUMBLEBEE / "bumblebee_wing_shape.ini")
    linear = read_wing_shape_ini(_linear_ini(tmp_path / "wing.ini", fourier))
    assert linear.table is not None
    th = np.linspace(0, 2 * np.pi, 5000)
    np.testing.assert_allclose(linear.radius(th), fourier.radius(th), atol=2e-4)
    assert linear.area == pytest.approx(fourier.area, rel=2e-4)
    a, b = linear.to_geometry(), fourier.to_geometry()
    assert a.span == pytest.approx(b.span, abs=1e-5)
    assert a.area == pytest.approx(b.area, rel=1e-3)
    np.testing.assert_allclose(a.chord, b.chord, atol=2e-3)
    np.testing.assert_allclose(a.feather_axis_offset, b.feather_axis_offset, atol=2e-3)
    # a run folder whose PARAMS.ini names a linear wing shape reads it
    folder = tmp_path / "run"
    folder.mkdir()
    for f in (refdata / BUMBLEBEE).iterdir():
        (folder / f.name).symlink_to(f)
    (folder / "bumblebee_wing_shape.ini").unlink()
    _linear_ini(folder / "bumblebee_wing_shape.ini", fourier)
    run = read_run(folder)
    assert run.wing.area == pytest.approx(b.area, rel=1e-3)


def test_a_linear_wing_shape_continues_its_end_segments(tmp_path):
    """As WABBIT fills its radius table: beyond the first and last point the end segments go
    on (no wrap-around); theta_i must increase."""
    path = tmp_path / "w.ini"
    path.write_text("[Wing]\ntype=linear\ntheta_i=(/1 2 3 4 5/)\nR_i=(/0.2 0.3 0.3 0.3 0.4/)\n")
    shape = read_wing_shape_ini(path)
    np.testing.assert_allclose(shape.radius([0.5, 1.5, 5.5, 6.0]), [0.15, 0.25, 0.45, 0.5])
    assert (shape.x0, shape.y0) == (0.0, 0.0)  # WABBIT's defaults
    path.write_text("[Wing]\ntype=linear\ntheta_i=(/1 3 2/)\nR_i=(/0.2 0.3 0.3/)\n")
    with pytest.raises(CFDDataError, match="theta_i must increase strictly"):
        read_wing_shape_ini(path)
    path.write_text("[Wing]\ntype=linear\ntheta_i=(/1 2 3/)\nR_i=(/0.2 0.3/)\n")
    with pytest.raises(CFDDataError, match="rows of equal length"):
        read_wing_shape_ini(path)


def test_a_fourierY_blade_has_the_chord_of_its_odd_modes(tmp_path):
    """WABBIT's ``type=fourierY`` (a bristled wing's membrane): at y_w, phi = arccos(1 - 2
    y_w / L), the leading edge at S(phi), the trailing edge at S(2 pi - phi). With one sine
    mode b1 the chord is 4 b1 sqrt(s (1 - s)), s = y_w / L: an ellipse of area pi b1 L / 2;
    the cosine mode a1 shifts both edges by a1 cos(phi)."""
    path = tmp_path / "blade.ini"
    path.write_text(
        "[Wing]\ntype=fourierY\na0_wings=0.02\nai_wings=(/0.05 0/)\nbi_wings=(/0.1 0/)\n"
        "y0w=0.8\nbristles=yes\nbristles_coords=(/0 0.1 -0.3 0.2 0.004/)\n"
    )
    shape = read_wing_shape_ini(path)
    assert shape.kind == "fourierY" and shape.notes  # the bristles left out, and said so
    y = np.array([0.1, 0.4, 0.7])
    phi = np.arccos(1 - 2 * y / 0.8)
    lead, trail = shape.edges(y)
    np.testing.assert_allclose(lead, 0.01 + 0.05 * np.cos(phi) + 0.1 * np.sin(phi))
    np.testing.assert_allclose(trail, 0.01 + 0.05 * np.cos(phi) - 0.1 * np.sin(phi))
    np.testing.assert_allclose(lead - trail, 0.4 * np.sqrt(y / 0.8 * (1 - y / 0.8)))
    assert shape.area == pytest.approx(np.pi * 0.1 * 0.8 / 2, rel=1e-5)
    wing = shape.to_geometry(n_stations=401)
    assert wing.span == pytest.approx(0.8)
    assert wing.area == pytest.approx(np.pi * 0.1 * 0.8 / 2, rel=2e-3)
    r = np.asarray(wing.r_over_R)
    np.testing.assert_allclose(wing.feather_axis_offset, shape.edges(r * 0.8)[0])
    big = shape.to_geometry(span_scale=0.01)  # R in metres scales every length
    assert big.area == pytest.approx(shape.to_geometry().area * 1e-4, rel=1e-12)


def test_a_kleemeier_blade_is_a_rectangle_about_the_span_axis(tmp_path):
    path = tmp_path / "k.ini"
    path.write_text("[Wing]\ntype=kleemeier\nB_membrane=0.1\nL_membrane=0.7\n")
    wing = read_wing_shape_ini(path).to_geometry()
    assert wing.span == pytest.approx(0.7)
    assert wing.area == pytest.approx(0.07, rel=1e-12)
    np.testing.assert_allclose(wing.chord, 0.1)
    np.testing.assert_allclose(wing.feather_axis_offset, 0.05)  # the span axis mid-chord
    path.write_text("[Wing]\ntype=kleemeier\n")  # WABBIT's defaults: 8.6/130 by 100/130
    assert read_wing_shape_ini(path).area == pytest.approx(8.6 / 130 * 100 / 130, rel=1e-6)


@pytest.mark.parametrize(
    "body, match",
    [
        ("type=xy-points\n", "wing shape type 'xy-points' is not read \\(read are fourier, "),
        (
            "type=fourier\nai_wings=(/0.1/)\nbi_wings=(/0/)\na0_wings=0.6\ndamaged=yes\n",
            "damaged = yes: a damage mask cuts the planform.*outline CSV",
        ),
        (
            "type=fourierY\nai_wings=(/0.1/)\nbi_wings=(/0.1/)\ny0w=0.8\n"
            "bristles=.true.\nbristles_simplex=.true.\n",
            "bristles_simplex = yes: membrane is spanned between the bristles",
        ),
        ("type=fourierY\nai_wings=(/0.1/)\nbi_wings=(/0.1/)\n", "y0w is the blade length"),
        ("type=kleemeier\nB_membrane=-1\n", "B_membrane must be a number > 0"),
        ("type=fourierY\nai_wings=(/0/)\nbi_wings=(/-0.1/)\ny0w=0.8\n", "no membrane"),
    ],
)
def test_a_wing_shape_it_cannot_read_whole_is_refused(tmp_path, body, match):
    path = tmp_path / "w.ini"
    path.write_text("[Wing]\n" + body)
    with pytest.raises(CFDDataError, match=match):
        read_wing_shape_ini(path).to_geometry()


def test_a_run_of_the_left_wing_alone_is_read_as_the_left_wing(refdata, tmp_path):
    """PARAMS.ini with RightWing=no, LeftWing=yes: the left wing by default (said in the
    notes), as --side left gives it; --side right says where the logs are."""
    from ubet.io.runs import run_case

    folder = tmp_path / "left"
    folder.mkdir()
    for f in (refdata / BUMBLEBEE).iterdir():
        if f.name not in ("PARAMS.ini", "forces_rightwing.t", "moments_rightwing.t"):
            (folder / f.name).symlink_to(f)
    params = (refdata / BUMBLEBEE / "PARAMS.ini").read_text()
    assert "RightWing=yes;" in params
    (folder / "PARAMS.ini").write_text(params.replace("RightWing=yes;", "RightWing=no;"))
    run = read_run(folder)
    assert run.side == "left"
    assert "PARAMS.ini: RightWing=no, LeftWing=yes; the left wing" in run.provenance["notes"]
    both = read_run(refdata / BUMBLEBEE, side="left")
    np.testing.assert_array_equal(run.forces.channel("Fz"), both.forces.channel("Fz"))
    case = run_case(folder, cycle=2)
    given = run_case(refdata / BUMBLEBEE, cycle=2, side="left")
    assert case.provenance["side"] == "left"
    np.testing.assert_allclose(case.reference["Fy"], given.reference["Fy"])
    with pytest.raises(CFDDataError, match="no forces_rightwing.t.*give --side left"):
        read_run(folder, side="right")


def test_the_wing_shapes_of_each_wing_are_read_as_current_wabbit_names_them(refdata, tmp_path):
    """WABBIT's current insect module names a shape per wing (WingShapeR, WingShapeL; the
    older WingShape of both is refused there): each side reads its own, and WingShapeR /
    WingShapeL win over an older WingShape where both are given."""
    folder = tmp_path / "run"
    folder.mkdir()
    for f in (refdata / BUMBLEBEE).iterdir():
        if f.name != "PARAMS.ini":
            (folder / f.name).symlink_to(f)
    fourier = read_wing_shape_ini(refdata / BUMBLEBEE / "bumblebee_wing_shape.ini")
    _linear_ini(folder / "left.ini", fourier, n=37)  # a coarse copy: another area
    params = (refdata / BUMBLEBEE / "PARAMS.ini").read_text()
    old = "WingShape=from_file::bumblebee_wing_shape.ini;"
    assert old in params
    (folder / "PARAMS.ini").write_text(
        params.replace(
            old,
            "WingShapeR=from_file::bumblebee_wing_shape.ini;\nWingShapeL=from_file::left.ini;",
        )
    )
    right, left = read_run(folder), read_run(folder, side="left")
    reference = read_run(refdata / BUMBLEBEE)
    assert right.wing.area == pytest.approx(reference.wing.area, rel=1e-12)
    coarse = read_wing_shape_ini(folder / "left.ini").to_geometry().area
    assert left.wing.area == pytest.approx(coarse, rel=1e-12)
    assert abs(coarse - right.wing.area) > 1e-4
    assert any(f.endswith("left.ini") for f in left.provenance["files"])
    (folder / "PARAMS.ini").write_text(
        params.replace(old, old + "\nWingShapeR=from_file::left.ini;")
    )
    assert read_run(folder).wing.area == pytest.approx(coarse, rel=1e-12)
    assert read_run(folder, side="left").wing.area == pytest.approx(reference.wing.area)


def test_a_parameter_file_of_another_name_is_found_by_its_sections(refdata, tmp_path):
    """Runs name their main ini as they like (PARAMS_diptera.ini, ...): without a PARAMS.ini
    the one .ini with [Insects] and [Time] is the parameter file, said in the notes; two
    such files, or none, are an error naming them."""
    folder = tmp_path / "run"
    folder.mkdir()
    for f in (refdata / HOUSEFLY).iterdir():
        (folder / ("PARAMS_musca.ini" if f.name == "PARAMS.ini" else f.name)).symlink_to(f)
    run, reference = read_run(folder), read_run(refdata / HOUSEFLY)
    assert run.setup == reference.setup
    assert run.provenance["files"][0].endswith("PARAMS_musca.ini")
    assert any("parameter file PARAMS_musca.ini" in n for n in run.provenance["notes"])
    np.testing.assert_array_equal(run.forces.channel("Fz"), reference.forces.channel("Fz"))
    (folder / "PARAMS_copy.ini").symlink_to(refdata / HOUSEFLY / "PARAMS.ini")
    with pytest.raises(CFDDataError, match="2 .ini files have.*PARAMS_copy.ini, PARAMS_musca.ini"):
        read_run(folder)
    (folder / "PARAMS_copy.ini").unlink()
    (folder / "PARAMS_musca.ini").unlink()
    with pytest.raises(
        CFDDataError, match="no PARAMS.ini, nor another .ini with the \\[Insects\\]"
    ):
        read_run(folder)


def _as_current_wabbit(src, dest, insects=1):
    """The run folder ``src`` as WABBIT's per-insect version writes it (statistics_ACM.f90,
    insects.f90): per-wing logs with an insect-number column, one row per insect and time;
    kinematics.t with 43 values per insect under a header whose names are cut to 15
    characters; PARAMS.ini with [Insect1] and a shape per wing (WingShapeR, WingShapeL)."""
    dest.mkdir()
    for f in src.iterdir():
        if not f.name.endswith(".t") and f.name != "PARAMS.ini":
            (dest / f.name).symlink_to(f)
    for name in ("forces_rightwing.t", "moments_rightwing.t", "forces_leftwing.t"):
        lines = [ln for ln in (src / name).read_text().splitlines() if ln.strip()]
        out = []
        for ln in lines:
            for i in range(1, insects + 1):  # another insect's rows: its numbers doubled
                cells = ln.split()
                if i > 1:
                    cells = [cells[0]] + [f"{2 * float(c):.8E}" for c in cells[1:]]
                out.append(" ".join(cells) + f"  {float(i):.8E}")
        (dest / name).write_text("\n".join(out) + "\n")
    rows = [ln.split() for ln in (src / "kinematics.t").read_text().splitlines()[1:] if ln.strip()]
    names = [f"insect{i:02d}:{k}"[:15] for i in range(1, insects + 1) for k in range(43)]
    body = [" ".join(r + ["0.0"] * 18 + (r[1:] + ["0.0"] * 18) * (insects - 1)) for r in rows]
    head = "%" + " ".join(f"{n:>15s}" for n in ["time"] + names)
    (dest / "kinematics.t").write_text(head + "\n" + "\n".join(body) + "\n")
    params = (src / "PARAMS.ini").read_text()
    old = "WingShape=from_file::bumblebee_wing_shape.ini;"
    params = params.replace("[Insects]", "[Insect1]").replace(
        old, old.replace("WingShape", "WingShapeR") + "\n" + old.replace("WingShape", "WingShapeL")
    )
    (dest / "PARAMS.ini").write_text(params)
    return dest


@pytest.mark.parametrize("insects", [1, 2])
def test_a_run_of_current_wabbit_reads_as_the_same_run(refdata, tmp_path, insects):
    """The bumblebee run rewritten in the layout of WABBIT's per-insect version (an insect
    column in the per-wing logs, 43 kinematics values per insect, [Insect1], WingShapeR/L)
    gives the same reference and model as the run itself; of two insects, insect 1's."""
    from ubet.io.runs import run_case

    folder = _as_current_wabbit(refdata / BUMBLEBEE, tmp_path / "run", insects)
    run, reference = read_run(folder), read_run(refdata / BUMBLEBEE)
    for log in ("forces", "moments", "kinematics"):
        a, b = getattr(run, log), getattr(reference, log)
        np.testing.assert_array_equal(a.time, b.time)
        for ch in b.channels:
            np.testing.assert_array_equal(a.channel(ch), b.channel(ch), err_msg=f"{log} {ch}")
    notes = " ".join(run.provenance["notes"])
    assert "[Insect1] read" in notes and "insect number" in notes
    assert "per-insect layout" in notes
    assert run.setup.shape_of("left") == "from_file::bumblebee_wing_shape.ini"
    new, old = run_case(folder, cycle=2), run_case(refdata / BUMBLEBEE, cycle=2)
    for ch in ("Fx", "Fz", "Mx", "P"):
        np.testing.assert_array_equal(new.reference[ch], old.reference[ch])
    co = old.setup["motion"]  # the same motion rebuilt from the same files
    assert new.setup["motion"] == co


def test_units_deg_and_rad_of_current_wabbit_kinematics(tmp_path):
    body = "[kinematics]\ntype=fourier\nnfft_phi=1\na0_phi=0\nai_phi=(/30/)\nbi_phi=(/0/)\n"
    angles = {}
    for units in ("degree", "deg", "rad"):
        path = tmp_path / f"k_{units}.ini"
        value = "0.5235987755982988" if units == "rad" else "30"
        path.write_text(body.replace("(/30/)", f"(/{value}/)") + f"units={units}\n")
        angles[units] = read_kinematics_ini(path).evaluate(np.array([0.0, 0.3]))[1]
    np.testing.assert_allclose(angles["deg"], angles["degree"])
    np.testing.assert_allclose(angles["rad"], angles["degree"])


def test_defaults_wabbit_takes_where_params_omits_a_key_are_said(refdata, tmp_path):
    text = (refdata / HOUSEFLY / "PARAMS.ini").read_text()
    lines = [
        ln for ln in text.splitlines() if not ln.startswith(("u_mean_set", "x_pivot_r", "nu="))
    ]
    path = tmp_path / "PARAMS.ini"
    path.write_text("\n".join(lines) + "\n")
    s = read_params(path)
    assert "b_body=0.2;" in text  # the pivot's default is (0, -b_body, 0)
    assert s.x_pivot_r == (0.0, -0.2, 0.0)
    assert "no x_pivot_r; the solver's default [0.0, -0.2, 0.0]" in " ".join(s.notes)
    assert s.nu == 0.1 and "no [ACM-new] nu: WABBIT's default 0.1" in " ".join(s.notes)
    # WABBIT's default mean flow (1, 0, 0) acts through the sponge (on in this run) and the
    # meanflow initial condition; with neither it is still air
    assert s.u_mean == (1.0, 0.0, 0.0)
    assert "(1, 0, 0), imposed by its sponge and its initial condition" in " ".join(s.notes)
    lines = [
        "use_sponge=0;"
        if ln.startswith("use_sponge")
        else "inicond=zero;"
        if ln.startswith("inicond=")
        else ln
        for ln in lines
    ]
    path.write_text("\n".join(lines) + "\n")
    s = read_params(path)
    assert s.u_mean == (0.0, 0.0, 0.0) and "still air" in " ".join(s.notes)


def test_none_motion_holds_the_wing_at_45_deg():
    a, p, th = WingAngles.none().evaluate(np.linspace(0, 1, 5))
    np.testing.assert_allclose(np.degrees(a), 45.0)
    np.testing.assert_allclose([p, th], 0.0)
    np.testing.assert_allclose(WingAngles.none().evaluate([0.3], 1), 0.0)


def test_run_folder_errors(tmp_path, refdata):
    with pytest.raises(CFDDataError, match="no PARAMS.ini"):
        read_run(tmp_path)
    (tmp_path / "PARAMS.ini").write_text((refdata / HOUSEFLY / "PARAMS.ini").read_text())
    with pytest.raises(
        CFDDataError, match="names kinematics file 'kine.ini'.*give the kinematics file"
    ):
        read_run(tmp_path)
    with pytest.raises(CFDDataError, match="no \\[Insects\\] section"):
        (tmp_path / "P2.ini").write_text("[Time]\ntime_max=1\n")
        read_params(tmp_path / "P2.ini")
