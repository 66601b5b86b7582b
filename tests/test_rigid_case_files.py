"""Rigid-wing case files ([motion]): the WABBIT bumblebee run and the paper's hover as special
cases, every form of the wing angles, bad input, and ``ubet predict`` on such a file."""

import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ubet import CaseFileError, simulate
from ubet.frames import lift_drag_feather, reversal_weight
from ubet.io import load_case, write_netcdf, write_summary_csv, write_timeseries_csv
from ubet.rigid import RigidCase, simulate_case, simulate_rigid
from ubetcli.main import main

REFDATA = Path(__file__).resolve().parents[1].parent / "shared" / "refdata"
BUMBLEBEE = REFDATA / "adaptive-cfd__QSM-insects" / "example_CFD_data"

# phi = 5 + 3 sin + 50 cos, alpha = 40 sin, theta = 4 sin(2 .) [deg], tau = t f
FOURIER = """
[motion.phi_deg]
a0 = 5.0
a = [3.0]
b = [50.0]

[motion.alpha_deg]
a = [40.0]
b = [0.0]

[motion.theta_deg]
a = [0.0, 4.0]
b = [0.0, 0.0]
"""
F = 25.0


def _angles_deg(tau):
    w = 2 * np.pi * tau
    return {
        "phi": 5 + 3 * np.sin(w) + 50 * np.cos(w),
        "alpha": 40 * np.sin(w),
        "theta": 4 * np.sin(2 * w),
    }


def _slopes_deg(tau):
    """d/d(t/T) of _angles_deg."""
    w = 2 * np.pi * tau
    return {
        "phi": 2 * np.pi * (3 * np.cos(w) - 50 * np.sin(w)),
        "alpha": 2 * np.pi * 40 * np.cos(w),
        "theta": 4 * np.pi * 4 * np.cos(2 * w),
    }


def rigid_toml(angles=FOURIER, wing=None, numerics="", motion=""):
    wing = wing or "span = 0.05\nr_over_R = [0.0, 1.0]\nchord = [0.015, 0.01]"
    return "\n".join(
        [
            '[case]\nname = "demo_rigid"\n',
            f"[conditions]\nfrequency = {F}\ndensity = 1.2\n",
            f"[wing]\n{wing}\n",
            '[motion]\nside = "right"\nstroke_plane_deg = -30.0\nbody_pitch_deg = 10.0\n'
            f"pivot = [0.0, -0.002, 0.001]\nfree_stream = [0.5, 0.0, 0.0]\n{motion}",
            angles,
            f"[numerics]\nn_time = 64\nn_span = 12\n{numerics}",
        ]
    )


def write(tmp_path, text, name="rigid.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def totals(case):
    ds = simulate_case(case).sel(component="total")
    return np.concatenate([ds.F_global.values.ravel(), ds.M_global.values.ravel()])


# ------------------------------------------------------------------ (a) the WABBIT bumblebee
def test_bumblebee_case_file_reproduces_the_run(tmp_path):
    if not BUMBLEBEE.is_dir():
        pytest.skip(f"reference data not found at {BUMBLEBEE}: this test needs ../shared/refdata")
    from ubet.io.wabbit import read_run, wing_motion

    run = read_run(BUMBLEBEE)
    setup = run.setup
    yaw, pitch, roll = setup.yawpitchroll_0_deg
    path = write(
        tmp_path,
        textwrap.dedent(f"""
        [conditions]
        frequency = 1.0
        density = 1.0

        [wing]
        shape_ini = "{BUMBLEBEE / "bumblebee_wing_shape.ini"}"

        [motion]
        side = "right"
        kinematics_ini = "{BUMBLEBEE / "bumblebee_new_kinematics.ini"}"
        stroke_plane_deg = {setup.eta0_deg!r}
        body_roll_deg = {roll!r}
        body_pitch_deg = {pitch!r}
        body_yaw_deg = {yaw!r}
        pivot = {list(setup.x_pivot_r)!r}
        free_stream = {list(setup.u_mean)!r}

        [numerics]
        n_time = 120
        n_span = 30
    """),
    )
    case = load_case(path)
    assert isinstance(case, RigidCase) and case.name == "rigid"
    assert case.provenance["[motion] kinematics_ini"].endswith("bumblebee_new_kinematics.ini")
    got = simulate_case(case)
    ref = simulate_rigid(wing_motion(run, "right"), run.wing, 1.0, 1.0, n_time=120, n_span=30)
    for name in ("F_global", "M_global", "F_body", "M_xi", "P_aero"):
        scale = np.max(np.abs(ref[name].values))
        assert np.max(np.abs(got[name].values - ref[name].values)) <= 1e-12 * scale, name


# ------------------------------------------------------------------ (b) the paper's hover
HOVER = """
[conditions]
frequency = 30.0
density = 1.2

[wing]
span = 0.05
r_over_R = [0.0, 0.5, 1.0]
chord = [0.015, 0.013, 0.004]
feather_axis_offset = 0.003

[kinematics]
root_rotation_deg = "free"

[kinematics.psi_deg]
a0 = 5.0
a = [3.0, 1.2]
b = [50.0, 0.5]

[[kinematics.rotation_deg]]
station = 0.7
a0 = 88.0
a = [30.0, 0.0, 4.0]
b = [2.0, 1.0, 0.0]

[numerics]
n_time = 200
n_span = 40
"""


def test_hover_special_case_equals_the_hover_path(tmp_path):
    """The paper's frame (x left, y backward, z up) is FLUSI's global frame with the body
    yawed by -90 deg; its horizontal stroke plane is eta = -90 deg, its (left) wing has
    phi = psi, alpha = theta_r - 90 deg and no deviation."""
    rigid = (
        HOVER.replace(
            '[kinematics]\nroot_rotation_deg = "free"\n',
            '[motion]\nside = "left"\nstroke_plane_deg = -90.0\nbody_yaw_deg = -90.0\n',
        )
        .replace("[kinematics.psi_deg]", "[motion.phi_deg]")
        .replace(
            "[[kinematics.rotation_deg]]\nstation = 0.7\na0 = 88.0", "[motion.alpha_deg]\na0 = -2.0"
        )
    )
    hover = simulate(load_case(write(tmp_path, HOVER, "hover.toml")), engine="numpy")
    ds = simulate_case(load_case(write(tmp_path, rigid)))
    psi = hover.psi.values
    np.testing.assert_allclose(ds.phi.values, psi, rtol=0, atol=1e-15)
    e_eta = np.stack([-np.sin(psi), np.cos(psi), 0 * psi], -1)
    F_zeta = ds.F_global.sel(axis="z").values
    F_eta = np.einsum("cti,ti->ct", ds.F_global.values, e_eta)
    L, D, M_f = lift_drag_feather(
        F_zeta, F_eta, ds.M_xi.values, reversal_weight(hover.dpsi.values, hover.stroke.values)
    )
    got = {
        "L": L,
        "D": D,
        "M_f": M_f,
        "M_xi": ds.M_xi.values,
        "X": ds.F_global.sel(axis="x").values,
        "Y": ds.F_global.sel(axis="y").values,
        "M": ds.M_global.sel(axis="x").values,
    }  # M about the CG, here at the pivot
    for name, value in got.items():
        ref = hover[name].values
        assert np.max(np.abs(value - ref)) <= 1e-12 * np.max(np.abs(ref)), name
    assert ds.attrs["induced_velocity"] == hover.attrs["induced_velocity"] == 1
    assert ds.attrs["U_m_s"] == pytest.approx(hover.attrs["U_m_s"], rel=1e-12)


# ------------------------------------------------------------------ (c) every angle form
def _table(form):
    tau = np.linspace(0.0, 1.0, 241)
    ang = _angles_deg(tau)
    if form == "table":
        return "".join(
            f"\n[motion.{q}_deg]\nt_over_T = {tau.tolist()}\nvalue = {ang[q].tolist()}\n"
            for q in ang
        )
    nodes = np.arange(96) / 96
    ang, slopes = _angles_deg(nodes), _slopes_deg(nodes)
    return "".join(
        f"\n[motion.{q}_deg]\nhermite_value = {ang[q].tolist()}\n"
        f"hermite_slope = {slopes[q].tolist()}\n"
        for q in ang
    )


def _ini(tmp_path):
    # FLUSI: Q = a0/2 + sum ai cos + bi sin, in degrees
    (tmp_path / "kin.ini").write_text(
        textwrap.dedent("""
        [kinematics]
        type=fourier;
        units=degree;
        nfft_phi=1;
        a0_phi=10.0;
        ai_phi=50.0;
        bi_phi=3.0;
        nfft_alpha=1;
        a0_alpha=0.0;
        ai_alpha=0.0;
        bi_alpha=40.0;
        nfft_theta=2;
        a0_theta=0.0;
        ai_theta=0.0 0.0;
        bi_theta=0.0 4.0;
    """)
    )
    return 'kinematics_ini = "kin.ini"\n', ""


def _csv(tmp_path, seconds):
    """One wingbeat against t/T (periodic) or two against t [s] (a log: needs a cycle)."""
    tau = np.linspace(0.0, 1.0, 241) if not seconds else np.linspace(0.0, 2.0, 961)
    ang = _angles_deg(tau)
    head = (
        "t [s],phi [deg],alpha [deg],theta [deg]"
        if seconds
        else "t/T [-],phi [deg],alpha [deg],theta [deg]"
    )
    rows = np.column_stack([tau / F if seconds else tau, ang["phi"], ang["alpha"], ang["theta"]])
    np.savetxt(tmp_path / "angles.csv", rows, delimiter=",", header=head, comments="")
    return 'angles_csv = "angles.csv"\n', "cycle = 1\n" if seconds else ""


def _log(tmp_path):
    """A solver's kinematics.t: time in wingbeats, angles in rad, both wings."""
    tau = np.linspace(0.0, 3.0, 1441)
    ang = {q: np.radians(v) for q, v in _angles_deg(tau).items()}
    cols = [tau] + [ang[q] for q in ("alpha", "phi", "theta")] * 2
    head = "% time alpha_l (rad) phi_l (rad) theta_l (rad) alpha_r (rad) phi_r (rad) theta_r (rad)"
    np.savetxt(
        tmp_path / "kinematics.t", np.column_stack(cols), header=head, comments="", fmt="%.15e"
    )
    return 'kinematics_log = "kinematics.t"\n', "cycle = 2\n"


@pytest.mark.parametrize(
    "form, tol",
    [
        ("ini", 1e-12),
        ("table", 1e-4),
        ("hermite", 3e-4),
        ("csv", 1e-4),
        ("csv_seconds", 1e-4),
        ("log", 1e-4),
    ],
)
def test_every_angle_form_loads_and_gives_the_same_motion(tmp_path, form, tol):
    base = load_case(write(tmp_path, rigid_toml(), "fourier.toml"))
    ref = totals(base)
    if form in ("table", "hermite"):
        text = rigid_toml(_table(form))
    else:
        motion, numerics = (
            _ini(tmp_path)
            if form == "ini"
            else _log(tmp_path)
            if form == "log"
            else _csv(tmp_path, form == "csv_seconds")
        )
        text = rigid_toml("", motion=motion, numerics=numerics)
    case = load_case(write(tmp_path, text))
    assert isinstance(case, RigidCase)
    got = totals(case)
    assert np.all(np.isfinite(got))
    if case.cycle:  # a periodic motion: wingbeat k equals wingbeat 0
        assert simulate_case(case).t_over_T.values[0] == pytest.approx(case.cycle)
    assert np.max(np.abs(got - ref)) <= tol * np.max(np.abs(ref))


def test_planform_from_an_outline_csv_and_a_shape_ini_scaled_to_the_span(tmp_path):
    (tmp_path / "outline.csv").write_text(
        "r,x_le,x_te\n0.0,-0.1,0.2\n0.5,-0.1,0.2\n1.0,-0.02,0.04\n"
    )
    case = load_case(write(tmp_path, rigid_toml(wing='span = 0.05\noutline_csv = "outline.csv"')))
    assert case.wing.span == 0.05
    assert case.wing.chord[0] == pytest.approx(0.3 * 0.05)
    assert case.provenance["[wing] outline_csv"] == str(tmp_path / "outline.csv")
    # the same [wing] reader serves hover case files
    hover = HOVER.replace(
        "r_over_R = [0.0, 0.5, 1.0]\nchord = [0.015, 0.013, 0.004]\nfeather_axis_offset = 0.003",
        'outline_csv = "outline.csv"',
    )
    assert load_case(write(tmp_path, hover, "hover.toml")).wing == case.wing
    if BUMBLEBEE.is_dir():
        shape = BUMBLEBEE / "bumblebee_wing_shape.ini"
        one = load_case(write(tmp_path, rigid_toml(wing=f'shape_ini = "{shape}"')))
        big = load_case(write(tmp_path, rigid_toml(wing=f'shape_ini = "{shape}"\nspan = 0.012')))
        assert big.wing.span == pytest.approx(0.012, rel=1e-12)
        assert big.wing.area == pytest.approx(
            one.wing.area * (0.012 / one.wing.span) ** 2, rel=1e-9
        )


# ------------------------------------------------------------------ (d) bad input
def _bad_cases(tmp_path):
    log, _ = _log(tmp_path)
    (tmp_path / "wing.ini").write_text("[Wing]\ntype=fourier;\na0_wings=0.5;\n")
    return {
        "unknown key": (
            rigid_toml(motion="stroke_plane_dge = 3.0\n"),
            "unknown key 'stroke_plane_dge' in \\[motion\\]. Did you mean 'stroke_plane_deg'",
        ),
        "unknown angle key": (
            rigid_toml(FOURIER.replace("a0 = 5.0", "a00 = 5.0")),
            "unknown key 'a00' in \\[motion.phi_deg\\]. Did you mean 'a0'",
        ),
        "missing file": (
            rigid_toml("", motion='kinematics_ini = "nope.ini"\n'),
            "\\[motion\\] kinematics_ini: file .*nope.ini' does not exist",
        ),
        "wrong kind of ini": (
            rigid_toml("", motion='kinematics_ini = "wing.ini"\n'),
            "kinematics_ini = 'wing.ini'.*no \\[kinematics\\] section",
        ),
        "shape ini for the wing is a kinematics ini": (
            rigid_toml(wing='shape_ini = "kinematics.t"'),
            "\\[wing\\] shape_ini",
        ),
        "mixed forms": (
            rigid_toml(FOURIER, motion=log),
            "needs the wing angles one way.*kinematics_log, phi_deg",
        ),
        "mixed series": (
            rigid_toml(FOURIER.replace("a0 = 5.0", "a0 = 5.0\nt_over_T = [0, 1]")),
            "\\[motion.phi_deg\\] must give one of.*got Fourier series .* and periodic time table",
        ),
        "bad side": (
            rigid_toml(motion='side = "middle"\n').replace('side = "right"\n', ""),
            '\\[motion\\] side must be "right" or "left", got "middle" \\(a string\\)',
        ),
        "no cycle inside the log": (
            rigid_toml("", motion=log, numerics="cycle = 5\n"),
            "\\[numerics\\] cycle = 5: the logged angles \\(phi\\) cover t/T = 0 .. 3; wingbeat 5",
        ),
        "bad cycle": (rigid_toml(numerics="cycle = -1\n"), "\\[numerics\\].*cycle must be"),
        "bad pivot": (
            rigid_toml(motion="").replace("pivot = [0.0, -0.002, 0.001]", "pivot = [0.0, 1.0]"),
            "\\[motion\\] pivot must be a list of 3 real numbers \\(\\[x, y, z\\] "
            "in the body frame \\[m\\]\\), got \\[0.0, 1.0\\]",
        ),
        "bad stroke plane": (
            rigid_toml(motion="").replace("stroke_plane_deg = -30.0", 'stroke_plane_deg = "steep"'),
            "\\[motion\\] stroke_plane_deg must be a real number",
        ),
        "bad frequency": (
            rigid_toml().replace(f"frequency = {F}", "frequency = 0"),
            "\\[conditions\\] frequency f \\[Hz\\] must be > 0",
        ),
        "bad chord": (
            rigid_toml(wing="span = 0.05\nr_over_R = [0.0, 1.0]\nchord = [-1, 1]"),
            "\\[wing\\]: chord must be > 0",
        ),
        "cg in a rigid case": (
            rigid_toml().replace("density = 1.2", "density = 1.2\ncg_position = [0, 0]"),
            "unknown key 'cg_position' in \\[conditions\\]",
        ),
        "hover and rigid": (
            rigid_toml() + "\n[kinematics]\nroot_rotation_deg = 90.0\n",
            "\\[kinematics\\] .* and \\[motion\\]",
        ),
        "bad coefficient": (rigid_toml() + '\n[coefficients]\ncl0 = "x"\n', "\\[coefficients\\]"),
    }


@pytest.mark.parametrize(
    "which",
    [
        "unknown key",
        "unknown angle key",
        "missing file",
        "wrong kind of ini",
        "shape ini for the wing is a kinematics ini",
        "mixed forms",
        "mixed series",
        "bad side",
        "no cycle inside the log",
        "bad cycle",
        "bad pivot",
        "bad stroke plane",
        "bad frequency",
        "bad chord",
        "cg in a rigid case",
        "hover and rigid",
        "bad coefficient",
    ],
)
def test_bad_input_is_one_line_naming_the_file(tmp_path, which):
    text, match = _bad_cases(tmp_path)[which]
    path = write(tmp_path, text)
    with pytest.raises(CaseFileError, match=match) as info:
        load_case(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and "\n" not in msg


# ------------------------------------------------------------------ (e) writers and CLI
def test_writers_handle_the_rigid_result(tmp_path):
    ds = simulate_case(load_case(write(tmp_path, rigid_toml())))
    ts = write_timeseries_csv(ds, tmp_path / "ts.csv")
    header = ts.read_text().splitlines()[0].split(",")
    assert header[:5] == ["t [s]", "t/T [-]", "phi [deg]", "alpha [deg]", "theta [deg]"]
    for col in (
        "F_global_x [N]",
        "F_global_z_am [N]",
        "M_global_y [N m]",
        "F_body_x [N]",
        "M_xi [N m]",
        "P_aero [W]",
        "P_aero_rot [W]",
        "F_global_z+ [-]",
        "omega_body_z [rad/s]",
        "aoa_r2 [deg]",
        "v_t_r2 [m/s]",
    ):
        assert col in header, col
    data = np.loadtxt(ts, delimiter=",", skiprows=1)
    np.testing.assert_allclose(
        data[:, header.index("F_global_z [N]")],
        ds.F_global.sel(component="total", axis="z").values,
        rtol=1e-9,
    )
    summary = write_summary_csv(ds, tmp_path / "s.csv").read_text().splitlines()
    assert summary[0] == "quantity,unit,total,translational,rotational,added_mass"
    row = next(line for line in summary if line.startswith("M_global_z,"))
    assert row.split(",")[1] == "N m"
    assert float(row.split(",")[2]) == pytest.approx(
        float(ds.M_global.sel(component="total", axis="z").mean()), rel=1e-7
    )
    back = xr.load_dataset(write_netcdf(ds, tmp_path / "r.nc"), engine="h5netcdf")
    xr.testing.assert_allclose(back.F_global, ds.F_global)
    assert back.attrs["side"] == "right" and "case file" in back.attrs["provenance"]


def test_cli_predict_on_a_rigid_case_file(tmp_path, capsys):
    path = write(tmp_path, rigid_toml())
    out = tmp_path / "out"
    assert main(["predict", str(path), "--out", str(out)]) == 0
    for name in ("timeseries.csv", "summary.csv", "result.nc", "forces.png"):
        assert (out / name).is_file(), name
    assert "mean F_global" in capsys.readouterr().out
    # the surrogate is hover-only: refused before anything is computed or written
    out2 = tmp_path / "out2"
    assert main(["predict", str(path), "--out", str(out2), "--surrogate", "x.npz"]) == 2
    err = capsys.readouterr().err
    assert "--surrogate" in err and "rigid-wing" in err and len(err.strip().splitlines()) == 1
    assert not out2.exists()


def test_cli_predict_on_a_folder_says_it_is_a_folder(tmp_path, capsys):
    assert main(["predict", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "is a folder" in err and "case file" in err and len(err.strip().splitlines()) == 1
