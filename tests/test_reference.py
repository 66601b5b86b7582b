"""TimeHistory (validation, cycles, trimming record, xarray) and the generic / refdata readers."""

from pathlib import Path

import numpy as np
import pytest

from ubet.errors import CFDDataError
from ubet.io.reference import (
    TimeHistory,
    read_csv,
    read_flapping_plate,
    read_netcdf,
    read_outline_csv,
    read_robofly_csv,
)

REFDATA = Path(__file__).resolve().parents[1].parent / "shared" / "refdata"
ROBOFLY = (
    "xijunke__Conceptual-design-and-application-of-insect-bioinspired-FWMAV/"
    "aeroforce_for_steady_wingbeat_sheet1.csv"
)
PLATE = "barbagroup__petibm-examples"
OUTLINE = (
    "adaptive-cfd__QSM-insects/phi120.00_phim20.00_dTau0.05/"
    "WING_musca_noAlula_outline_digitized.csv"
)


@pytest.fixture(scope="module")
def refdata():
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: these tests need ../shared/refdata")
    return REFDATA


def sine_history(f=2.0, t_end=1.6, n=801, t0=0.0, **kw):
    """L = sin(2 pi f t) [N] sampled on [t0, t_end], frequency f [Hz]."""
    t = np.linspace(t0, t_end, n)
    return TimeHistory(
        t,
        {"L": np.sin(2 * np.pi * f * t), "M_f": np.cos(2 * np.pi * f * t)},
        {"L": "N", "M_f": "N m"},
        "wing",
        "s",
        f,
        **kw,
    )


# ------------------------------------------------------------------ construction and validation
def test_time_history_holds_read_only_validated_data():
    th = sine_history()
    assert th.units == {"L": "N", "M_f": "N m"}
    assert th.provenance["trimmed"] == []
    with pytest.raises(ValueError):
        th["L"][0] = 1.0
    assert "L [N]" in repr(th)
    np.testing.assert_allclose(th.t_over_T, th.time * 2.0)


@pytest.mark.parametrize("bad, row", [(np.nan, 7), (np.inf, 3), (-np.inf, 0)])
def test_non_finite_values_name_channel_and_row(bad, row):
    t = np.linspace(0, 1, 10)
    y = np.zeros(10)
    y[row] = bad
    with pytest.raises(CFDDataError, match=rf"channel 'Fz' holds {bad} at row {row}"):
        TimeHistory(t, {"Fz": y}, {"Fz": "N"})


@pytest.mark.parametrize(
    "t, kind, at",
    [
        ([0.0, 0.1, 0.3, 0.2, 0.4], "time goes backwards", "row 3"),
        ([0.0, 0.1, 0.1, 0.2, 0.4], "duplicate time", "row 2"),
    ],
)
def test_time_must_increase_strictly(t, kind, at):
    with pytest.raises(CFDDataError, match=f"{kind} at {at}"):
        TimeHistory(t, {"L": np.zeros(5)}, {"L": "N"})


def test_channels_of_different_length_are_rejected():
    with pytest.raises(CFDDataError, match="channel 'D' has 4 values but there are 5 times"):
        TimeHistory(np.arange(5.0), {"L": np.zeros(5), "D": np.zeros(4)}, {"L": "N", "D": "N"})


def test_unknown_unit_lists_the_allowed_ones():
    with pytest.raises(CFDDataError, match="unknown unit 'newton'.*'N m'.*'rho R\\^4 f\\^2'"):
        TimeHistory(np.arange(3.0), {"L": np.zeros(3)}, {"L": "newton"})


def test_unit_aliases_and_whitespace_are_normalised():
    th = TimeHistory(
        np.arange(3.0), {"w": np.zeros(3), "M": np.zeros(3)}, {"w": "rad s-1", "M": "N  m"}
    )
    assert th.units == {"w": "rad/s", "M": "N m"}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"units": {}}, "no unit given for channel"),
        ({"units": {"L": "N", "D": "N"}}, "units given for channel.*'D'.*not in the data"),
        ({"frame": "lab"}, "frame must be one of"),
        ({"time_units": "ms"}, "time_units must be one of"),
        ({"time_units": "1/f", "frequency": 2.0}, "frequency = 1"),
        ({"frequency": -1.0}, "frequency must be a finite number > 0"),
        ({"channels": {}}, "at least one channel"),
        ({"wing": "bumblebee"}, "wing must be a WingGeometry"),
    ],
)
def test_bad_metadata_is_rejected(kwargs, match):
    args = dict(time=np.arange(3.0), channels={"L": np.zeros(3)}, units={"L": "N"})
    args.update(kwargs)
    with pytest.raises(CFDDataError, match=match):
        TimeHistory(**args)


def test_missing_channel_lists_the_available_ones():
    th = sine_history()
    with pytest.raises(CFDDataError, match="no channel 'D'; available channels: L, M_f"):
        th["D"]
    with pytest.raises(CFDDataError, match="no channel 'Fz'"):
        th.select("L", "Fz")
    only = th.select("M_f")
    assert list(only.channels) == ["M_f"]
    assert only.provenance["trimmed"] == ["dropped channels L"]
    with pytest.raises(CFDDataError, match="other than 'time'"):
        TimeHistory(np.arange(3.0), {"time": np.zeros(3)}, {"time": "s"})


# ------------------------------------------------------------------ cycles and trimming
def test_cycles_are_windows_of_one_period():
    th = sine_history(f=2.0, t_end=1.6)  # 3.2 wingbeats: 0, 1, 2 complete
    assert th.complete_cycles() == [0, 1, 2]
    assert th.n_cycles == 3
    c = th.cycle(1)
    assert c.time[0] == pytest.approx(0.5) and c.time[-1] < 1.0
    assert c.time.size == 250
    assert c.provenance["trimmed"] == [
        "kept wingbeat 1: 250 samples with 0.5 <= t < 1 [s]; dropped 250 samples before and "
        "301 after"
    ]
    assert th.provenance["trimmed"] == []  # the original is unchanged
    last = th.last_full_cycle()
    assert last.time[0] == pytest.approx(1.0)
    with pytest.raises(
        CFDDataError, match="wingbeat 3 was asked for.*complete wingbeats: \\[0, 1, 2\\]"
    ):
        th.cycle(3)


def test_less_than_one_cycle_is_an_error():
    th = sine_history(f=2.0, t_end=0.4, n=100)
    assert th.n_cycles == 0
    with pytest.raises(CFDDataError, match="0.8 wingbeats.*no full wingbeat"):
        th.last_full_cycle()
    with pytest.raises(CFDDataError, match="needs the wingbeat frequency"):
        TimeHistory(np.arange(5.0), {"L": np.zeros(5)}, {"L": "N"}).cycle(0)


def test_a_cycle_starting_late_is_not_complete():
    th = sine_history(f=1.0, t0=0.3, t_end=2.5, n=221)
    assert th.complete_cycles() == [1]


def test_drop_transient_records_what_it_dropped():
    th = sine_history(n=801)  # dt = 0.002
    d = th.drop_transient(0.005)
    assert d.time[0] == pytest.approx(0.006)
    assert d.provenance["trimmed"] == ["dropped 3 samples t < 0.005 [s] (start-up transient)"]
    d2 = d.drop_transient(0.01, reason="impulsive start")
    assert d2.provenance["trimmed"][-1] == "dropped 2 samples t < 0.01 [s] (impulsive start)"
    with pytest.raises(CFDDataError, match="fewer than 2 samples"):
        th.drop_transient(10.0)


def test_periodic_cubic_resampling_wraps_around_one_wingbeat():
    c = sine_history(f=2.0, n=801).cycle(1)
    t_new = np.linspace(0.0, 2.0, 97)  # four periods, far outside the wingbeat
    r = c.resample(t_new, method="cubic", periodic=True)
    np.testing.assert_allclose(r["L"], np.sin(4 * np.pi * t_new), atol=1e-7)
    np.testing.assert_allclose(r["M_f"], np.cos(4 * np.pi * t_new), atol=1e-7)
    assert r.provenance["trimmed"][-1] == (
        "resampled 250 -> 97 samples (cubic, periodic over one wingbeat)"
    )
    lin = c.resample(t_new, periodic=True)
    np.testing.assert_allclose(lin["L"], np.sin(4 * np.pi * t_new), atol=1e-3)


def test_resampling_does_not_extrapolate():
    th = sine_history()
    inside = th.resample(np.linspace(0.1, 1.5, 11), method="cubic")
    np.testing.assert_allclose(inside["L"], np.sin(4 * np.pi * inside.time), atol=1e-8)
    with pytest.raises(CFDDataError, match="reach outside the data"):
        th.resample(np.linspace(0.0, 2.0, 11))
    with pytest.raises(CFDDataError, match="exactly one wingbeat"):
        th.resample(np.linspace(0.0, 1.0, 11), periodic=True)
    with pytest.raises(CFDDataError, match="'linear' or 'cubic'"):
        th.resample(np.linspace(0.1, 1.0, 11), method="quadratic")


# ------------------------------------------------------------------ xarray and netCDF
def test_to_xarray_and_netcdf_round_trip(tmp_path):
    th = sine_history(provenance={"source": "synthetic", "solver": "none"}).cycle(0)
    ds = th.to_xarray()
    assert ds["L"].dims == ("time",)
    assert ds["L"].attrs["units"] == "N" and ds["time"].attrs["units"] == "s"
    assert ds.attrs["frame"] == "wing" and ds.attrs["frequency"] == 2.0
    path = tmp_path / "th.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    back = read_netcdf(path)
    np.testing.assert_array_equal(back.time, th.time)
    np.testing.assert_array_equal(back["M_f"], th["M_f"])
    assert back.units == th.units and back.frame == "wing" and back.frequency == 2.0
    assert back.provenance["solver"] == "none"
    assert back.provenance["trimmed"] == th.provenance["trimmed"]


def test_netcdf_two_dimensional_variables_are_split(tmp_path):
    import xarray as xr

    ds = xr.Dataset(
        {"L": (("component", "time"), np.ones((2, 4)), {"units": "N"})},
        coords={
            "time": ("time", np.arange(4.0), {"units": "s"}),
            "component": ["total", "rotational"],
        },
        attrs={"frequency_Hz": 30.0},
    )
    ds.to_netcdf(tmp_path / "sim.nc", engine="h5netcdf")
    th = read_netcdf(tmp_path / "sim.nc")
    assert list(th.channels) == ["L_total", "L_rotational"] and th.frequency == 30.0


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda xr: xr.Dataset({"L": ("step", np.ones(3), {"units": "N"})}), "no 'time' dimension"),
        (
            lambda xr: xr.Dataset(
                {"L": ("time", np.ones(3))},
                coords={"time": ("time", np.arange(3.0), {"units": "s"})},
            ),
            "'L' has no 'units'",
        ),
        (
            lambda xr: xr.Dataset(
                {"L": ("time", np.ones(3), {"units": "N"})},
                coords={"time": ("time", np.arange(3.0))},
            ),
            "needs a 'units'",
        ),
        (
            lambda xr: xr.Dataset(
                {"L": ("time", [0.0, np.nan, 1.0], {"units": "N"})},
                coords={"time": ("time", np.arange(3.0), {"units": "s"})},
            ),
            "channel 'L' holds nan at row 1",
        ),
    ],
)
def test_broken_netcdf_files_are_rejected(tmp_path, make, match):
    import xarray as xr

    make(xr).to_netcdf(tmp_path / "bad.nc", engine="h5netcdf")
    with pytest.raises(CFDDataError, match=match):
        read_netcdf(tmp_path / "bad.nc")


# ------------------------------------------------------------------ CSV
def write_csv(path, header, rows):
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


def good_rows(n=21, f=10.0):
    t = np.linspace(0, 0.2, n)
    return [f"{ti:.6g},{ti * f:.6g},{np.sin(2 * np.pi * f * ti):.8g},{ti:.6g}" for ti in t]


HEADER = "t [s],t/T [-],L [N],M_f [N m]"


def with_value(rows, k, text):
    cells = rows[k].split(",")
    cells[2] = text
    return rows[:k] + [",".join(cells)] + rows[k + 1 :]


def test_csv_with_units_in_the_header(tmp_path):
    th = read_csv(write_csv(tmp_path / "a.csv", HEADER, good_rows()))
    assert th.units == {"t/T": "-", "L": "N", "M_f": "N m"}
    assert th.frequency == pytest.approx(10.0)  # from the t/T column
    assert th.n_cycles == 2
    assert th.provenance["source"].endswith("a.csv")
    only = read_csv(tmp_path / "a.csv", channels=["L"])
    assert list(only.channels) == ["L"]
    tt = read_csv(write_csv(tmp_path / "b.csv", "t/T [-],C_L [-]", ["0,1", "0.5,2", "1,3"]))
    assert tt.time_units == "1/f" and tt.frequency == 1.0


@pytest.mark.parametrize(
    "header, rows, match",
    [
        (HEADER, lambda r: with_value(r, 5, "nan"), "channel 'L' holds nan at row 5 .*t = 0.05"),
        (HEADER, lambda r: with_value(r, 6, "-inf"), "channel 'L' holds -inf at row 6"),
        (HEADER, lambda r: r[:3] + [r[4], r[3]] + r[5:], "time goes backwards at row 4"),
        (HEADER, lambda r: r[:3] + [r[3], r[3]] + r[5:], "duplicate time at row 4"),
        (
            HEADER,
            lambda r: r[:6] + ["0.06,0.6,0.1"] + r[7:],
            "line 8 has 3 values but the table has 4 columns",
        ),
        (HEADER, lambda r: r[:2] + ["0.02,0.2,abc,0.02"] + r[3:], "line 4, column 3: 'abc' is not"),
        ("t [s],t/T [-],L [newton],M_f [N m]", lambda r: r, "unknown unit 'newton'"),
        ("t [s],t/T [-],L,M_f [N m]", lambda r: r, "header column 3 is 'L'"),
        ("time_s [s],L [N],M_f [N m],x [m]", lambda r: r, "first column must be the time"),
        ("t [s],L [N],L [N],x [m]", lambda r: r, "repeated column name"),
    ],
)
def test_broken_csv_files_are_rejected(tmp_path, header, rows, match):
    path = write_csv(tmp_path / "bad.csv", header, rows(good_rows()))
    with pytest.raises(CFDDataError, match=match):
        read_csv(path)


def test_csv_missing_channel_and_missing_file(tmp_path):
    path = write_csv(tmp_path / "a.csv", HEADER, good_rows())
    with pytest.raises(CFDDataError, match="no column\\(s\\) 'D'; available: t/T, L, M_f"):
        read_csv(path, channels=["L", "D"])
    with pytest.raises(CFDDataError, match="does not exist"):
        read_csv(tmp_path / "nope.csv")


# ------------------------------------------------------------------ wing outline table
OUTLINE_HEAD = (
    "# Units: wing length R = 1. Feather (rotation) axis is x=0;\n"
    "# x > 0 toward the leading edge.\nr,x_le,x_te,chord\n"
)


def test_outline_table_is_flipped_to_x_toward_the_trailing_edge(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text(OUTLINE_HEAD + "0,0.01,-0.01,0.02\n0.5,0.05,-0.15,0.2\n1,0.0,-0.02,0.02\n")
    w = read_outline_csv(path, span=0.01)
    np.testing.assert_allclose(w.chord, [0.0002, 0.002, 0.0002])
    np.testing.assert_allclose(w.feather_axis_offset, [0.0001, 0.0005, 0.0])
    assert w.span == 0.01


@pytest.mark.parametrize(
    "body, match",
    [
        (
            "0,-0.01,0.01,0.02\n0.5,-0.05,0.15,0.2\n1,0,0.02,0.02\n",
            "comment says x > 0 toward the leading edge",
        ),
        (
            "0,0.01,-0.01,0.02\n0.5,0.05,-0.15,0.3\n1,0.0,-0.02,0.02\n",
            "differs from \\|x_le - x_te\\|",
        ),
        ("0,0.01,-0.01,0.02\n0.5,-0.05,0.15,0.2\n1,0.0,-0.02,0.02\n", "changes side at r = 0.5"),
        ("0,0.01,-0.01,0.02\n0.5,nan,-0.15,0.2\n1,0.0,-0.02,0.02\n", "column 'x_le' holds nan"),
        ("0,0.01,-0.01,0.02\n0.5,0.05,-0.15,0.2\n0.9,0.0,-0.02,0.02\n", "from 0 to 1"),
        ("0,0.01,-0.01,0.02\n0.5,0.05,-0.15\n1,0.0,-0.02,0.02\n", "line 3 has 3 values"),
    ],
)
def test_broken_outline_tables_are_rejected(tmp_path, body, match):
    path = tmp_path / "w.csv"
    path.write_text(OUTLINE_HEAD + body)
    with pytest.raises(CFDDataError, match=match):
        read_outline_csv(path)


# ------------------------------------------------------------------ real reference data
def test_housefly_outline_area_and_leading_edge(refdata):
    w = read_outline_csv(refdata / OUTLINE)
    assert w.span == 1.0
    assert w.area == pytest.approx(0.313, abs=0.002)  # refdata README: about 0.313 R^2
    x_f = np.asarray(w.feather_axis_offset)
    r = np.asarray(w.r_over_R)
    # the straight, thick leading edge lies a few % of R ahead of the rotation axis
    mid = (r > 0.2) & (r < 0.8)
    assert np.all((x_f[mid] > 0) & (x_f[mid] < 0.1))
    assert np.all(np.asarray(w.chord)[mid] - x_f[mid] > 0.15)


def test_robofly_measurement_loads_one_wingbeat(refdata):
    th = read_robofly_csv(refdata / ROBOFLY)
    assert th.time.size == 1145 and th.frequency == 188.7
    assert th.units == {"Fx": "m_body g", "Fy": "m_body g", "Fz": "m_body g"}
    assert th.n_cycles == 1
    means = [th[c].mean() for c in ("Fx", "Fy", "Fz")]
    np.testing.assert_allclose(means, [0.037, -0.014, -1.021], atol=1e-3)  # README section 2
    assert th.frame == "unknown" and "MEASURED" in th.provenance["data"]
    one = th.last_full_cycle().resample(
        np.linspace(0, 1 / 188.7, 64, endpoint=False), method="cubic", periodic=True
    )
    assert one.time.size == 64


def test_flapping_plate_cfd_and_digitised_experiment(refdata):
    cl = read_flapping_plate(refdata / PLATE / "CL_current.dat")
    assert list(cl.channels) == ["C_L"] and cl.units["C_L"] == "-"
    assert cl.time_units == "1/f" and cl.n_cycles == 10
    assert "1.2" in cl.provenance["normalisation"]
    last = cl.last_full_cycle()
    assert last.time[0] >= 9.0 and last.time[-1] < 10.0
    cd = read_flapping_plate(refdata / PLATE / "CD_current.dat")
    assert cd.n_cycles == 10
    # the digitised drag curve has points out of order at the stroke reversals
    with pytest.raises(CFDDataError, match="time goes backwards at row 30"):
        read_flapping_plate(refdata / PLATE / "CD_EXP.dat")
    exp = read_flapping_plate(refdata / PLATE / "CD_EXP.dat", drop_unordered=True)
    assert exp.time.size == 198 - 3
    assert len(exp.provenance["trimmed"]) == 3
    assert exp.provenance["trimmed"][0].startswith("dropped digitised point 30 (t/T = 0.492687")
    assert "DIGITIZED" in exp.provenance["data"]
    for name in ("CL_EXP", "CL_VVPM", "CD_VVPM"):
        assert read_flapping_plate(refdata / PLATE / f"{name}.dat").n_cycles == 4


def test_flapping_plate_file_name_is_checked(tmp_path):
    path = tmp_path / "lift.dat"
    path.write_text("0 1\n0.5 2\n")
    with pytest.raises(CFDDataError, match="CL_<source>.dat"):
        read_flapping_plate(path)


def test_flapping_plate_skin_friction_opposes_the_chordwise_motion(refdata):
    """The 2-D plate's model carries the skin friction at the experiment's Re 75: the added
    load is -C_f 1.328 sqrt(nu c |V_c|) V_c along the chord, V_c = (v . d) d of the plate's
    velocity v = x' e_eta, normalised like the data; nothing changes at C_f = 0."""
    from ubet import Coefficients
    from ubet.io.refcases import flapping_plate

    ref = flapping_plate(refdata)
    assert ref.setup["viscosity"] == pytest.approx(2 * np.pi * 0.25 * 1.4 / 75)
    a = ref.model(Coefficients())
    b = ref.model(Coefficients(skin_friction=1.5))
    f, amp, c = 0.25, 1.4, 1.0
    w = 2 * np.pi * f
    t = ref.t
    dx = -amp * w * np.sin(w * t)
    th = np.pi / 2 + np.pi / 4 * np.sin(w * t)
    v_c = -np.cos(th) * dx  # velocity along d = -(cos, sin) in (eta, zeta)
    k = 1.5 * 1.328 * np.sqrt(ref.setup["viscosity"] * c * np.abs(v_c))
    f_eta, f_zeta = -k * v_c * -np.cos(th), -k * v_c * -np.sin(th)
    q = 0.5 * (w * amp) ** 2 * c
    stroke = np.sign(dx)
    np.testing.assert_allclose(b["C_L"] - a["C_L"], f_zeta / (q * 1.2), atol=1e-12)
    np.testing.assert_allclose(b["C_D"] - a["C_D"], -stroke * f_eta / (q * 1.4), atol=1e-12)
    assert np.mean(b["C_D"] - a["C_D"]) > 0  # friction is drag
