"""Writers (CSV with units, netCDF) and the command line."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from conftest import PAPER_DATA, make_case

from ubet import OutputExistsError, simulate
from ubet.io import write_netcdf, write_summary_csv, write_timeseries_csv
from ubetcli.main import main


@pytest.fixture(scope="module")
def ds():
    return simulate(make_case())


def test_timeseries_csv_has_units_and_round_trips(ds, tmp_path):
    path = write_timeseries_csv(ds, tmp_path / "ts.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t [s]", "t/T [-]", "psi [deg]"]
    for col in ("L [N]", "L_trans [N]", "L_rot [N]", "L_am [N]", "M_f [N m]", "L+ [-]", "M+ [-]"):
        assert col in header
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_allclose(
        data[:, header.index("L [N]")], ds.L.sel(component="total").values, rtol=1e-9
    )


def test_outputs_are_not_overwritten(ds, tmp_path):
    path = write_timeseries_csv(ds, tmp_path / "ts.csv")
    before = path.read_text()
    with pytest.raises(OutputExistsError, match="overwrite"):
        write_timeseries_csv(ds, path)
    assert path.read_text() == before
    write_timeseries_csv(ds, path, overwrite=True)


def test_netcdf_round_trip(ds, tmp_path):
    path = write_netcdf(ds, tmp_path / "r.nc")
    back = xr.load_dataset(path, engine="h5netcdf")
    xr.testing.assert_allclose(back.L, ds.L)
    assert back.L.attrs["units"] == "N"
    assert back.attrs["U_m_s"] == pytest.approx(ds.attrs["U_m_s"])


def test_summary_csv(ds, tmp_path):
    text = write_summary_csv(ds, tmp_path / "s.csv").read_text().splitlines()
    assert text[0] == "quantity,unit,total,translational,rotational,added_mass"
    row = next(line for line in text if line.startswith("L+,"))
    assert float(row.split(",")[2]) == pytest.approx(
        float(ds.L_plus.sel(component="total").mean()), rel=1e-6
    )


def test_cli_predict_writes_files_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["predict", str(PAPER_DATA / "chi_0.toml"), "--out", str(out)]) == 0
    for name in ("timeseries.csv", "summary.csv", "result.nc", "forces.png", "body.png"):
        assert (out / name).is_file()
    assert "mean L+" in capsys.readouterr().out
    assert main(["predict", str(PAPER_DATA / "chi_0.toml"), "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err


def test_cli_bad_case_file_is_one_clear_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[conditions]\nfrequency = 10\n")
    assert main(["predict", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "missing section [wing]" in err and "Traceback" not in err


@pytest.mark.parametrize(
    "args",
    [
        ["--help"],
        ["paper", "--help"],
        ["predict", "--help"],
        ["calibrate", "--help"],
        ["surrogate", "--help"],
    ],
)
def test_help_on_every_subcommand(args):
    proc = subprocess.run([sys.executable, "-m", "ubetcli", *args], capture_output=True, text=True)
    assert proc.returncode == 0 and "usage: ubet" in proc.stdout
