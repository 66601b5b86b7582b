"""Case files (TOML) in, results (CSV with units, netCDF) out.

The case-file schema is documented in the README; every table rejects unknown keys with the
list of valid ones, and a missing required section or key is a :class:`CaseFileError`.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import xarray as xr

from ..coefficients import Coefficients
from ..errors import CaseFileError, OutputExistsError, UBETError, check_keys
from ..geometry import WingGeometry
from ..kinematics import FourierSeries, Kinematics, PeriodicTable
from ..simulate import Case, Conditions, Discretisation

__all__ = ["read_toml", "load_case", "case_from_dict", "write_timeseries_csv", "write_summary_csv",
           "write_netcdf", "check_writable"]

SECTIONS = {"case": False, "conditions": True, "wing": True, "kinematics": True,
            "coefficients": False, "model": False, "numerics": False}
CASE_KEYS = ("name", "description", "source")
CONDITIONS_KEYS = ("frequency", "density", "cg_position")
WING_KEYS = ("span", "r_over_R", "chord", "leading_edge", "trailing_edge",
             "feather_axis_offset")
KINEMATICS_KEYS = ("root_rotation_deg", "psi_deg", "rotation_deg")
SERIES_KEYS = ("a0", "a", "b", "t_over_T", "value")
ROTATION_KEYS = ("station", *SERIES_KEYS)
NUMERICS_KEYS = ("n_time", "n_span")
MODEL_KEYS = ("induced_velocity",)


def read_toml(path, error=CaseFileError, what="case file") -> dict:
    """A TOML file as a dict, or ``error`` saying that it is missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{what} {str(path)!r} does not exist")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise error(f"{path}: not valid TOML: {err}") from None


def load_case(path) -> Case:
    """Read a case file (TOML); see the README for the schema."""
    path = Path(path)
    data = read_toml(path)
    try:
        return case_from_dict(data, default_name=path.stem)
    except UBETError as err:
        raise type(err)(f"{path}: {err}") from None


def _require(table, key, where):
    if key not in table:
        raise CaseFileError(f"missing key {key!r} in [{where}]")
    return table[key]


def _series(table, where) -> FourierSeries | PeriodicTable:
    if not isinstance(table, dict):
        raise CaseFileError(f"[{where}] must be a table with a0, a, b (Fourier) or t_over_T, "
                            "value (periodic time table)")
    fourier = any(k in table for k in ("a0", "a", "b"))
    tabled = any(k in table for k in ("t_over_T", "value"))
    if fourier == tabled:
        raise CaseFileError(
            f"[{where}] must give either a Fourier series (a0, a, b) in degrees or a periodic "
            "time table (t_over_T, value) in degrees, not both and not neither"
        )
    if fourier:
        return FourierSeries.from_degrees(table.get("a0", 0.0), table.get("a", []),
                                          table.get("b", []))
    return PeriodicTable.from_degrees(_require(table, "t_over_T", where),
                                      _require(table, "value", where))


def case_from_dict(data: dict, default_name: str = "case") -> Case:
    """Build a :class:`~ubet.simulate.Case` from the parsed TOML mapping."""
    check_keys(data, SECTIONS, "the case file (sections)")
    for section, required in SECTIONS.items():
        if required and section not in data:
            raise CaseFileError(
                f"missing section [{section}]; a case file needs "
                f"{', '.join('[' + s + ']' for s, r in SECTIONS.items() if r)}"
            )
        if section in data and not isinstance(data[section], dict):
            raise CaseFileError(f"[{section}] must be a table")
    meta = data.get("case", {})
    check_keys(meta, CASE_KEYS, "[case]")

    cond = data["conditions"]
    check_keys(cond, CONDITIONS_KEYS, "[conditions]")
    cg = cond.get("cg_position", [0.0, 0.0])
    if not isinstance(cg, list) or len(cg) != 2:
        raise CaseFileError("[conditions] cg_position must be [y, z] in metres (y backward, z up "
                            f"from the wing pivot); got {cg!r}")
    conditions = Conditions(frequency=_require(cond, "frequency", "conditions"),
                            density=cond.get("density", 1.225), cg_y=cg[0], cg_z=cg[1])

    wing_t = data["wing"]
    check_keys(wing_t, WING_KEYS, "[wing]")
    span = _require(wing_t, "span", "wing")
    r = _require(wing_t, "r_over_R", "wing")
    if "chord" in wing_t and ("leading_edge" in wing_t or "trailing_edge" in wing_t):
        raise CaseFileError("[wing] gives chord and outlines; give either chord (with "
                            "feather_axis_offset) or leading_edge and trailing_edge")
    if "chord" in wing_t:
        wing = WingGeometry(span, r, wing_t["chord"], wing_t.get("feather_axis_offset", 0.0))
    elif "leading_edge" in wing_t and "trailing_edge" in wing_t:
        if "feather_axis_offset" in wing_t:
            raise CaseFileError("[wing] feather_axis_offset is implied by the outlines (they are "
                                "measured from the feather axis); remove it")
        wing = WingGeometry.from_outlines(span, r, wing_t["leading_edge"],
                                          wing_t["trailing_edge"])
    else:
        raise CaseFileError("[wing] needs chord = [...] or leading_edge and trailing_edge")

    kin = data["kinematics"]
    check_keys(kin, KINEMATICS_KEYS, "[kinematics]")
    psi_t = _require(kin, "psi_deg", "kinematics")
    if isinstance(psi_t, dict):
        check_keys(psi_t, SERIES_KEYS, "[kinematics.psi_deg]")
    psi = _series(psi_t, "kinematics.psi_deg")
    rot = _require(kin, "rotation_deg", "kinematics")
    if not isinstance(rot, list) or not rot:
        raise CaseFileError("[kinematics] needs one or more [[kinematics.rotation_deg]] tables, "
                            "each with a station r/R and a series")
    stations, series = [], []
    for i, entry in enumerate(rot):
        where = f"kinematics.rotation_deg #{i + 1}"
        if not isinstance(entry, dict):
            raise CaseFileError(f"[{where}] must be a table")
        check_keys(entry, ROTATION_KEYS, f"[{where}]")
        stations.append(_require(entry, "station", where))
        series.append(_series({k: v for k, v in entry.items() if k != "station"}, where))
    root = kin.get("root_rotation_deg", 90.0)
    if root == "free":
        root = None
    elif isinstance(root, str):
        raise CaseFileError(f"[kinematics] root_rotation_deg must be a number or \"free\", got "
                            f"{root!r}")
    kinematics = Kinematics(psi, tuple(stations), tuple(series),
                            None if root is None else np.radians(root))

    coeffs = data.get("coefficients", {})
    check_keys(coeffs, Coefficients.names(), "[coefficients]")
    numerics = data.get("numerics", {})
    check_keys(numerics, NUMERICS_KEYS, "[numerics]")
    model = data.get("model", {})
    check_keys(model, MODEL_KEYS, "[model]")
    induced = model.get("induced_velocity", True)
    if not isinstance(induced, bool):
        raise CaseFileError(f"[model] induced_velocity must be true or false, got {induced!r}")
    return Case(kinematics, wing, conditions, Coefficients(**coeffs),
                Discretisation(**numerics), name=meta.get("name", default_name),
                induced_velocity=induced)


def check_writable(paths, overwrite: bool) -> None:
    """Raise :class:`OutputExistsError` if any path exists and ``overwrite`` is false."""
    existing = [str(p) for p in paths if Path(p).exists()]
    if existing and not overwrite:
        raise OutputExistsError(
            f"output exists and would be overwritten: {', '.join(existing)}; choose another "
            "output folder or pass overwrite (--overwrite on the command line)"
        )


_SHORT = {"total": "", "translational": "_trans", "rotational": "_rot", "added_mass": "_am"}
_UNITS = {"N": "N", "N m": "N m", "1": "-"}


def _columns(ds: xr.Dataset):
    f = ds.attrs["frequency_Hz"]
    cols = {
        "t [s]": ds.time.values,
        "t/T [-]": ds.t_over_T.values,
        "psi [deg]": np.degrees(ds.psi.values),
        "dpsi+ [-]": ds.dpsi.values / f,
        "theta_r_mean [deg]": np.degrees(ds.theta_r_mean.values),
        "aoa_mean [deg]": np.degrees(ds.aoa_mean.values),
        "stroke [-]": ds.stroke.values,
    }
    for name in ("F_zeta", "F_eta", "M_xi", "L", "D", "M_f", "X", "Y", "Z", "M", "L_plus",
                 "D_plus", "M_f_plus", "Y_plus", "Z_plus", "M_plus"):
        unit = _UNITS[ds[name].attrs["units"]]
        base = name.replace("_plus", "+")
        for comp in ds.component.values:
            cols[f"{base}{_SHORT[str(comp)]} [{unit}]"] = ds[name].sel(component=comp).values
    return cols


def write_timeseries_csv(ds: xr.Dataset, path, overwrite: bool = False) -> Path:
    """One row per time step, one header row with units (``L [N]``, ``L+ [-]``)."""
    path = Path(path)
    check_writable([path], overwrite)
    cols = _columns(ds)
    data = np.column_stack(list(cols.values()))
    header = ",".join(cols)
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def write_summary_csv(ds: xr.Dataset, path, overwrite: bool = False) -> Path:
    """Cycle means of every force and moment, total and per component."""
    path = Path(path)
    check_writable([path], overwrite)
    means = ds.mean("time")
    lines = ["quantity,unit," + ",".join(str(c) for c in ds.component.values)]
    for name in ("L", "D", "M_f", "X", "Y", "Z", "M", "L_plus", "D_plus", "M_f_plus", "Y_plus",
                 "Z_plus", "M_plus", "F_zeta", "F_eta", "M_xi"):
        unit = _UNITS[ds[name].attrs["units"]]
        vals = ",".join(f"{float(v):.8g}" for v in means[name].values)
        lines.append(f"{name.replace('_plus', '+')},{unit},{vals}")
    path.write_text("\n".join(lines) + "\n")
    return path


def write_netcdf(ds: xr.Dataset, path, overwrite: bool = False) -> Path:
    """The whole Dataset (units and case attributes included) as netCDF-4 via h5netcdf."""
    path = Path(path)
    check_writable([path], overwrite)
    ds.to_netcdf(path, engine="h5netcdf")
    return path
