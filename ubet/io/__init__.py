"""Files in and out, apart from the physics: case files and result writers (:mod:`.cases`),
reference time histories and their CSV/netCDF readers (:mod:`.reference`), WABBIT/FLUSI run
folders (:mod:`.wabbit`), run folders as model cases (:mod:`.runs`) and the bundled reference
cases (:mod:`.refcases`)."""

from .cases import (
    atomic_path,
    case_from_dict,
    check_finite,
    check_output_dir,
    check_writable,
    load_case,
    read_toml,
    write_netcdf,
    write_summary_csv,
    write_timeseries_csv,
)

__all__ = [
    "read_toml",
    "load_case",
    "case_from_dict",
    "write_timeseries_csv",
    "write_summary_csv",
    "write_netcdf",
    "check_writable",
    "check_output_dir",
    "check_finite",
    "atomic_path",
]
