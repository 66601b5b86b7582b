"""A FLUSI run folder reads like a WABBIT one.

FLUSI and WABBIT share the insect module (the [Insects] keys, the kinematics and wing-shape inis,
kinematics.t), but FLUSI logs each mask colour in ``forces_part<colour>.t`` (drag.f90
``cal_drag``: time, Force, Force_unst, Torque, Torque_unst, aerodynamic and inertial power;
colour 1 the body, 2 the left, 3 the right wing, module_insects.f90), with the wing torques about
``[Geometry] (x0, y0, z0)`` plus the pivot's offset from the body centre, and keeps the end time,
viscosity and mean flow in ``[Time] Tmax``, ``[ReynoldsNumber] nu`` and ``[MeanFlow]``. The
folder here is the bundled bumblebee WABBIT run rewritten as FLUSI would have written it.
"""

import shutil
from pathlib import Path

import numpy as np
import pytest

from ubet import Coefficients
from ubet.errors import CFDDataError
from ubet.io.runs import run_case
from ubet.io.wabbit import FLUSI_COLOURS, read_ini, read_run, read_t_file

REFDATA = Path(__file__).resolve().parents[1].parent / "shared" / "refdata"
BUMBLEBEE = REFDATA / "adaptive-cfd__QSM-insects" / "example_CFD_data"
CHANNELS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "P", "L", "D", "M_xi")
# flusi.f90 initialize_time_series_files: the headers FLUSI writes, '(A15,1x)' per column
PART_HEADER = (
    "%          time",
    "Forcex",
    "Forcey",
    "Forcez",
    "Forcex_unst",
    "Forcey_unst",
    "Forcez_unst",
    "Momentx",
    "Momenty",
    "Momentz",
    "Momentx_unst",
    "Momenty_unst",
    "Momentz_unst",
    "Aero_Power",
    "Inert power",
)
KINE_HEADER = (
    "%          time",
    "xc_body_g",
    "yc_body_g",
    "zc_body_g",
    "psi",
    "beta",
    "gamma",
    "eta_stroke",
    "alpha_l",
    "phi_l",
    "theta_l",
    "alpha_r",
    "phi_r",
    "theta_r",
    "rot_l_w_x",
    "rot_l_w_y",
    "rot_l_w_z",
    "rot_r_w_x",
    "rot_r_w_y",
    "rot_r_w_z",
    "rot_dt_l_w_x",
    "rot_dt_l_w_y",
    "rot_dt_l_w_z",
    "rot_dt_r_w_x",
    "rot_dt_r_w_y",
    "rot_dt_r_w_z",
)


@pytest.fixture(scope="module")
def bumblebee():
    if not BUMBLEBEE.is_dir():
        pytest.skip(f"reference data not found at {BUMBLEBEE}: these tests need ../shared/refdata")
    return BUMBLEBEE


def _rows(t, columns):
    """Rows as FLUSI writes them: '(N(es15.8,1x))'."""
    data = np.column_stack([t, *columns])
    return ["".join(f"{v:15.8E} " for v in row) for row in data]


def _table(path):
    return np.loadtxt(path, comments="%", ndmin=2)


def flusi_folder(src, dest, origin=(16.0, 16.0, 16.0), header=True):
    """The WABBIT run ``src`` as a FLUSI run folder: PARAMS.ini in FLUSI's sections (the
    [Insects] section kept, as both solvers read it), kinematics.t with FLUSI's header and
    forces_part<1,2,3>.t with FLUSI's 15 columns. The wing torques are written about
    ``origin`` + the pivot's offset from the body centre (FLUSI's [Geometry] x0, y0, z0), i.e.
    M_A = M_pivot - (origin - xc_body) x F."""
    dest.mkdir()
    for p in src.glob("*.ini"):
        if p.name != "PARAMS.ini":
            shutil.copy(p, dest / p.name)
    text = (src / "PARAMS.ini").read_text()
    insects = text[text.index("[Insects]") : text.index("[FreeFlightSolver]")]
    wabbit = read_ini(src / "PARAMS.ini")
    u = wabbit["ACM-new"]["u_mean_set"]
    geometry = "".join(f"{k}={v:g};\n" for k, v in zip(("x0", "y0", "z0"), origin))
    (dest / "PARAMS.ini").write_text(
        "[Resolution]\nnx=256;\nny=256;\nnz=256;\n\n"
        f"[Time]\nTmax={wabbit['Time']['time_max']:g};\nCFL=0.1;\n\n"
        f"[ReynoldsNumber]\nnu={wabbit['ACM-new']['nu']:g};\n\n"
        "[Geometry]\nxl=32.0;\nyl=32.0;\nzl=32.0;\n" + geometry + "\n"
        "[Penalization]\niPenalization=1;\niMoving=1;\niMask=Insect;\neps=1.0e-3;\n"
        "unst_corrections=0;\n\n"
        "[MeanFlow]\niMeanFlow_x=fixed;\niMeanFlow_y=fixed;\niMeanFlow_z=fixed;\n"
        + "".join(f"u{c}={v:g};\n" for c, v in zip("xyz", u))
        + "\n"
        + insects
    )
    kin = _table(src / "kinematics.t")
    lines = _rows(kin[:, 0], kin[:, 1:].T)
    if header:
        lines = ["".join(f"{h:>15s} " for h in KINE_HEADER)] + lines
    (dest / "kinematics.t").write_text("\n".join(lines) + "\n")
    for part, colour in FLUSI_COLOURS.items():
        wabbit_name = "body" if part == "body" else f"{part}wing"
        F = _table(src / f"forces_{wabbit_name}.t")
        M = _table(src / f"moments_{wabbit_name}.t")[:, :4]
        assert np.array_equal(F[:, 0], M[:, 0])
        t, F, M = F[:, 0], F[:, 1:], M[:, 1:]
        if part != "body":
            xc = kin[np.searchsorted(kin[:, 0], t), 1:4]
            M = M - np.cross(np.asarray(origin) - xc, F)
        zeros = np.zeros_like(F)
        columns = [*F.T, *zeros.T, *M.T, *zeros.T, np.zeros(t.size), np.zeros(t.size)]
        lines = _rows(t, columns)
        if header:
            lines = ["".join(f"{h:>15s} " for h in PART_HEADER)] + lines
        (dest / f"forces_part{colour}.t").write_text("\n".join(lines) + "\n")
    return dest


@pytest.mark.parametrize("side", ["right", "left"])
def test_a_flusi_folder_is_the_wabbit_case(bumblebee, tmp_path, side):
    folder = flusi_folder(bumblebee, tmp_path / "flusi")
    ref, wabbit = run_case(folder, side=side), run_case(bumblebee, side=side)
    assert ref.provenance["solver"] == "FLUSI" and wabbit.provenance["solver"] == "WABBIT"
    assert ref.provenance["cycle"] == wabbit.provenance["cycle"] == 2
    np.testing.assert_array_equal(ref.t, wabbit.t)
    co = Coefficients()
    m, mw = ref.model(co, induced_velocity=False), wabbit.model(co, induced_velocity=False)
    for ch in CHANNELS:
        np.testing.assert_allclose(
            ref.reference[ch],
            wabbit.reference[ch],
            rtol=0,
            atol=1e-12 * np.abs(wabbit.reference[ch]).max(),
        )
        np.testing.assert_allclose(m[ch], mw[ch], rtol=0, atol=1e-12 * np.abs(mw[ch]).max())
    part = f"forces_part{FLUSI_COLOURS[side]}.t"
    notes = " | ".join(ref.notes)
    for said in (
        f"FLUSI {part} (the {side} wing, mask colour",
        "Force + Force_unst",
        "the _unst columns are all 0",
        f"so they are about the {side}-wing pivot",
        "FLUSI header names read as",
    ):
        assert said in notes, said
    assert ref.provenance["layout"].startswith(f"FLUSI {part}")


def test_torques_about_another_origin_are_moved_to_the_pivot(bumblebee, tmp_path):
    """FLUSI's [Geometry] x0 need not be the body centre (some versions default it to 0): the
    logged torques are then about (x0, y0, z0) + the pivot offset and are moved to the pivot.
    The files carry 9 digits, so agreement is to their rounding (the torque shifted by up to
    16 R x F)."""
    folder = flusi_folder(bumblebee, tmp_path / "flusi", origin=(0.0, 0.0, 0.0), header=False)
    ref, wabbit = run_case(folder), run_case(bumblebee)
    for ch in ("Fx", "Fz", "Mx", "My", "Mz", "P"):
        np.testing.assert_allclose(
            ref.reference[ch],
            wabbit.reference[ch],
            rtol=0,
            atol=1e-6 * np.abs(wabbit.reference[ch]).max(),
        )
    raw = read_t_file(folder / "forces_part3.t")
    assert np.abs(raw["My"]).max() > 10 * np.abs(wabbit.reference["My"]).max()  # far off
    assert any("moved to the right-wing pivot" in n and "offset up to 16 R" in n for n in ref.notes)
    assert not any("FLUSI header names" in n for n in ref.notes)  # headerless logs


def test_flusi_params_are_read(bumblebee, tmp_path):
    run = read_run(flusi_folder(bumblebee, tmp_path / "flusi"))
    s, w = run.setup, read_run(bumblebee).setup
    assert s.solver == "FLUSI" and s.moment_origin == (16.0, 16.0, 16.0)
    assert (s.time_max, s.nu, s.u_mean) == (w.time_max, w.nu, w.u_mean)
    assert (s.x_pivot_r, s.eta0_deg, s.yawpitchroll_0_deg) == (
        w.x_pivot_r,
        w.eta0_deg,
        w.yawpitchroll_0_deg,
    )
    assert run.kinematics.channels.keys() == read_run(bumblebee).kinematics.channels.keys()


def _drop_geometry_origin(d):
    text = (d / "PARAMS.ini").read_text()
    (d / "PARAMS.ini").write_text(text.replace("x0=16;\n", ""))


def _old_13_columns(d):
    t = _table(d / "forces_part3.t")
    (d / "forces_part3.t").write_text("\n".join(_rows(t[:, 0], t[:, 1:13].T)) + "\n")


@pytest.mark.parametrize(
    "change, kwargs, match",
    [
        (
            lambda d: (d / "forces_part3.t").unlink(),
            {},
            (
                r"no forces_part3\.t; a FLUSI run folder needs forces_part3\.t, the log of the right "
                r"wing \(mask colour 3; the folder has forces_part1\.t, forces_part2\.t\)"
            ),
        ),
        (
            lambda d: (d / "forces_part2.t").unlink(),
            {"side": "left"},
            r"no forces_part2\.t.*left wing \(mask colour 2",
        ),
        (lambda d: (d / "kinematics.t").unlink(), {}, r"no kinematics\.t"),
        (_drop_geometry_origin, {}, r"no \[Geometry\] x0, y0, z0.*add x0=\.\.\.; y0=\.\.\.; z0="),
        (_old_13_columns, {}, r"13 columns.*only the 15-column forces_part<N>\.t"),
    ],
)
def test_broken_flusi_folders_say_what_to_do(bumblebee, tmp_path, change, kwargs, match):
    folder = flusi_folder(bumblebee, tmp_path / "flusi")
    change(folder)
    with pytest.raises(CFDDataError, match=match) as err:
        run_case(folder, **kwargs)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "meanflow, u, said",
    [
        (
            "iMeanFlow_x=fixed;\nux=0.5;\niMeanFlow_y=fixed;\nuy=0;\niMeanFlow_z=fixed;\nuz=0;",
            (0.5, 0.0, 0.0),
            None,
        ),
        ("iMeanFlow=1;", (1.0, 1.0, 1.0), None),  # old files; FLUSI's default u = 1
        ("iMeanFlow_x=free;\nux=0.5;", (0.0, 0.0, 0.0), "iMeanFlow_x=free (not imposed)"),
    ],
)
def test_flusi_mean_flow(tmp_path, meanflow, u, said):
    from ubet.io.wabbit import read_params

    (tmp_path / "PARAMS.ini").write_text(
        f"[Time]\nTmax=2;\n\n[MeanFlow]\n{meanflow}\n\n[Insects]\nBodyMotion=tethered;\n"
    )
    s = read_params(tmp_path / "PARAMS.ini", solver="FLUSI")
    assert s.u_mean == u and s.time_max == 2.0 and s.moment_origin is None
    assert s.x_pivot_r == (0.0, -0.1, 0.0)  # FLUSI's default (0, -b_body, 0)
    assert (said is None) == (not s.notes) and (said is None or said in s.notes[0])
