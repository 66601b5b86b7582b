"""WABBIT / FLUSI run folders: parameter files, wing kinematics and planforms, ``.t`` logs.

WABBIT (and FLUSI, whose insect module it shares) runs are non-dimensional: wing length R = 1,
wingbeat frequency f = 1, fluid density rho = 1, so time is in wingbeat periods (``1/f``),
forces in ``rho R^4 f^2`` and moments in ``rho R^5 f^2``.

Angle conventions (checked against the solver's own ``kinematics.t``, see the tests)
-------------------------------------------------------------------------------------
* A kinematics ``.ini`` gives three angles per wing: ``alpha`` (feathering), ``phi``
  (positional / stroke) and ``theta`` (deviation), on t in wingbeat periods.
* ``type=fourier``: Q(t) = a0/2 + sum_i ai cos(2 pi i t) + bi sin(2 pi i t) (note a0/2).
* ``type=hermite``: ``ai_*`` are values and ``bi_*`` time derivatives at n equidistant nodes
  t_j = j/n, j = 0..n-1 (1 excluded), joined by cubic Hermite polynomials, periodic in t.
* ``units=degree`` (default; ``deg``) or ``radiant`` (``radian``, ``rad``);
  ``convention=flusi`` (default) or ``sisc``, which negates theta. The angles are then those
  of the solver; no further sign change is applied, and both wings take the same angles from
  the same file (the bumblebee run logs
  ``alpha_l = alpha_r`` etc.; the mirror image is made in the solver's rotation matrices).
* The time derivatives fit the solver's logged wing-frame angular velocity omega as
  |omega|^2 = alpha'^2 + phi'^2 + theta'^2 - 2 alpha' phi' sin(theta) (tests).
* ``FlappingMotion_*=none`` holds the wing at phi = 0, alpha = 45 deg, theta = 0.
* ``FlappingMotion_*=from_file`` reads ``[Insects] infile``; ``from_file::NAME.ini`` reads
  NAME.ini.
* The stroke-plane angle ``eta0``, the body attitude ``yawpitchroll_0`` and the pivots enter
  only the frame transformations, not the three angles; they are kept in :class:`RunSetup`.

Wing planform (``WingShape=from_file::X.ini``, :func:`read_wing_shape_ini`; WABBIT
``wings_geometry.f90``): ``type=fourier``, the polar radius R(theta) = a0/2 + sum_i ai cos(i
theta) + bi sin(i theta) about (x0w, y0w) in the wing frame, with theta = atan2(y_w - y0w, x_w -
x0w) + pi in [0, 2 pi) (WABBIT ``Radius_Fourier``); ``type=linear``, the same radius joined
linearly between points (theta_i, R_i); ``type=fourierY`` and ``kleemeier``, the membrane of a
bristled wing by its edges along the span (:class:`BladeShape`; the bristles left out). y_w
runs along the span from the pivot (the wing-frame origin), x_w along the chord toward the
leading edge. WABBIT's built-in shapes (``WingShape=drosophila`` etc.) are not read: give
their planform as a file (``--wing-file``).

FLUSI run folders (read from FLUSI's source, pseudospectators/FLUSI)
--------------------------------------------------------------------
* Per part, not per wing: ``forces_part<colour>.t`` with colour 1 the body, 2 the left, 3 the
  right wing (4, 5 a second pair; ``src/insects/module_insects.f90``, type ``diptera``).
* 15 columns (``src/drag.f90`` ``cal_drag``): time, Force (3), Force_unst (3), Torque (3),
  Torque_unst (3), aerodynamic and inertial power; header ``% time Forcex ... Aero_Power
  Inert power`` (``src/flusi.f90`` ``initialize_time_series_files``). The _unst columns are 0
  unless ``[Penalization] unst_corrections=1`` (``src/params.f90``).
* A wing's torque is about ``[Geometry] (x0, y0, z0)`` + x_pivot_g, x_pivot_g = the pivot's
  offset from the body centre in the global frame (``Update_Insect``); it is about the pivot
  where (x0, y0, z0) is the body centre, and is moved there otherwise (:func:`read_run`).
* ``kinematics.t`` has WABBIT's 26 columns (``write_kinematics_file``) under other header names
  (``xc_body_g``, ``rot_l_w_x``, ...: read as WABBIT's).
* PARAMS.ini: the same ``[Insects]`` keys; ``[Time] Tmax``, ``[ReynoldsNumber] nu`` and
  ``[MeanFlow]`` in place of WABBIT's ``time_max`` and ``[ACM-new]``.
* An older FLUSI wrote 13 columns (``src/drag_insect.f90``, torques about (x0, y0, z0)); that
  layout is refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CFDDataError
from ..geometry import WingGeometry
from ..kinematics import FourierSeries
from .reference import TimeHistory, read_outline_csv

__all__ = [
    "read_ini",
    "read_t_file",
    "RunSetup",
    "read_params",
    "params_file",
    "PeriodicHermite",
    "WingAngles",
    "read_kinematics_ini",
    "WingShape",
    "BladeShape",
    "WING_SHAPE_TYPES",
    "read_wing_shape_ini",
    "WabbitRun",
    "read_run",
    "angle_errors_deg",
    "wing_motion",
    "drop_end_spikes",
    "FLUSI_COLOURS",
]

_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eEdD][+-]?\d+)?")
_FLAG = re.compile(r"0\d+")  # DoF=000000 and the like stay strings
_COMMENT = (";", "#", "%", "!")


# ---------------------------------------------------------------------------- INI files
def _numbers(tokens):
    """Floats for numeric tokens (Fortran ``1.0d-3`` allowed), None if any is not a number."""
    if not tokens or any(not _NUMBER.fullmatch(t) or _FLAG.fullmatch(t) for t in tokens):
        return None
    return [float(t.replace("d", "e").replace("D", "e")) for t in tokens]


def _value(text: str):
    text = text.strip()
    if not text:
        return None
    nums = _numbers(text.replace(",", " ").split())
    if nums is None:
        return text
    return nums[0] if len(nums) == 1 else np.array(nums)


def _matrix(body: str, where: str) -> np.ndarray:
    rows = [
        line.replace(",", " ").split()
        for line in body.splitlines()
        if line.strip() and not line.strip().startswith(_COMMENT)
    ]
    nums = [_numbers(r) for r in rows]
    if not rows or any(n is None for n in nums):
        bad = next((r for r, n in zip(rows, nums) if n is None), [])
        raise CFDDataError(f"{where}: (/ ... /) must hold numbers only; found {' '.join(bad)!r}")
    if len(nums) == 1 or all(len(n) == 1 for n in nums):
        return np.array([x for n in nums for x in n])
    if len({len(n) for n in nums}) != 1:
        raise CFDDataError(
            f"{where}: the rows of the (/ ... /) matrix differ in length "
            f"({sorted({len(n) for n in nums})})"
        )
    return np.array(nums)


def read_ini(path, duplicate_keys: str = "error") -> dict[str, dict]:
    """A FLUSI/WABBIT INI file -> ``{section: {key: value}}``.

    Dialect: ``[Section]`` headers; ``key=value;`` lines where the value ends at the first ``;``
    (the rest of the line is a comment) or at the end of the line; lines starting with ``;``,
    ``#``, ``%`` or ``!`` are comments. Values become floats (one number; Fortran ``d``
    exponents allowed), 1-D numpy arrays (several numbers separated by blanks or commas),
    ``None`` (empty) or strings (anything else, and flags with leading zeros such as
    ``DoF=000000``). ``key=(/ ... /)`` may span lines: one row gives a 1-D array, several rows
    of equal length a 2-D array. A key given twice in a section is an error, or with
    ``duplicate_keys="first"`` the first value is kept, as the solver does.
    """
    path = Path(path)
    if not path.is_file():
        raise CFDDataError(f"ini file {str(path)!r} does not exist")
    if duplicate_keys not in ("error", "first"):
        raise CFDDataError(f"duplicate_keys must be 'error' or 'first', got {duplicate_keys!r}")
    lines = path.read_text(errors="replace").splitlines()
    sections: dict[str, dict] = {}
    current = None
    i = 0
    while i < len(lines):
        s = lines[i].strip()
        where = f"{path}: line {i + 1}"
        i += 1
        if not s or s.startswith(_COMMENT):
            continue
        if s.startswith("["):
            m = re.fullmatch(r"\[([^\[\]]+)\]\s*(;.*)?", s)
            if not m:
                raise CFDDataError(f"{where}: malformed section header {s!r}; write [Name]")
            current = m.group(1).strip()
            sections.setdefault(current, {})
            continue
        if "=" not in s:
            raise CFDDataError(
                f"{where}: {s!r} is neither a comment (; # % !), a section [Name] nor key=value"
            )
        key, rest = (part.strip() for part in s.split("=", 1))
        if not key:
            raise CFDDataError(f"{where}: {s!r} has no key before '='")
        if current is None:
            raise CFDDataError(f"{where}: key {key!r} comes before any [Section] header")
        if rest.startswith("(/"):
            content, start = rest[2:], where
            while "/)" not in content:
                if i >= len(lines):
                    raise CFDDataError(f"{start}: '(/' opened for {key!r} is never closed by '/)'")
                content += "\n" + lines[i]
                i += 1
            body, tail = content.split("/)", 1)
            if tail.strip() and not tail.strip().startswith(";"):
                raise CFDDataError(f"{start}: unexpected {tail.strip()!r} after '/)' of {key!r}")
            value = _matrix(body, f"{start} ({key})")
        else:
            value = _value(rest.split(";", 1)[0])
        table = sections[current]
        if key in table:
            if duplicate_keys == "error":
                raise CFDDataError(
                    f"{where}: key {key!r} is given twice in [{current}] (pass "
                    "duplicate_keys='first' to keep the first, as the solver does)"
                )
            continue
        table[key] = value
    if not sections:
        raise CFDDataError(f"{path}: no [Section] found; this is not an ini file")
    return sections


def _ini_with(path, section: str, fallback: str | None = None) -> tuple[dict[str, dict], str]:
    """The solver ini at ``path`` (:func:`read_ini`) and the prefix ``"PATH: "`` of its
    messages; a CFDDataError unless it has ``[section]`` (or ``[fallback]``, then read as
    ``[section]``: the same dict)."""
    ini = read_ini(path)
    where = f"{path}: "
    if section not in ini and fallback in ini:
        ini[section] = ini[fallback]
    if section not in ini:
        raise CFDDataError(f"{where}no [{section}] section; sections are {', '.join(ini)}")
    return ini, where


def _get(ini, section, key, kind, default=..., where=""):
    """``ini[section][key]`` as ``kind`` ('float', 'int', 'vector', 'str', 'bool')."""
    sec = ini.get(section)
    if sec is None or key not in sec or sec[key] is None:
        if default is ...:
            have = f"[{section}] has {', '.join(sec)}" if sec else f"sections are {', '.join(ini)}"
            raise CFDDataError(f"{where}missing {section}::{key}; {have}")
        return default
    v = sec[key]
    name = f"{where}{section}::{key}"
    if kind == "str":
        return v if isinstance(v, str) else str(v)
    if kind == "bool":
        if isinstance(v, float):
            return v != 0
        if isinstance(v, str) and v.lower() in ("yes", "true", ".true.", "no", "false", ".false."):
            return v.lower() in ("yes", "true", ".true.")
        raise CFDDataError(f"{name} must be yes/no or 1/0, got {v!r}")
    if kind == "vector":
        arr = np.atleast_1d(np.asarray(v, dtype=float)) if not isinstance(v, str) else None
        if arr is None:
            raise CFDDataError(f"{name} must be numbers, got {v!r}")
        return arr
    if not isinstance(v, float):
        raise CFDDataError(f"{name} must be a single number, got {v!r}")
    if kind == "int":
        if v != int(v) or v < 0:
            raise CFDDataError(f"{name} must be a whole number >= 0, got {v!r}")
        return int(v)
    return v


# ---------------------------------------------------------------------------- .t files
_FLUSI_PART = (
    "Fx",
    "Fy",
    "Fz",
    "Fx_unst",
    "Fy_unst",
    "Fz_unst",
    "Mx",
    "My",
    "Mz",
    "Mx_unst",
    "My_unst",
    "Mz_unst",
    "P_aero",
    "P_inert",
)
_KINEMATICS_T = (
    "xc_body_g_x",
    "xc_body_g_y",
    "xc_body_g_z",
    "psi",
    "beta",
    "gamma",
    "eta",
    "alpha_l",
    "phi_l",
    "theta_l",
    "alpha_r",
    "phi_r",
    "theta_r",
    *(f"rot_{k}_{s}_w_{c}" for k in ("rel", "dt") for s in "lr" for c in "xyz"),
)
#: WABBIT's kinematics.t since its second wing pair and several insects: per insect these 43
#: values (the 25 above, then the second pair's), ``insects.f90`` ``Write_insect_data``
_KINEMATICS_T_PAIRS = (
    *_KINEMATICS_T,
    *(f"{a}_{s}2" for s in "lr" for a in ("alpha", "phi", "theta")),
    *(f"rot_{k}_{s}2_w_{c}" for k in ("rel", "dt") for s in "lr" for c in "xyz"),
)
_LAYOUTS = {
    # file stem prefix: (column names after t, unit (one, or per channel), frame); the first
    # matching prefix wins, so "forces_part" (FLUSI) comes before "forces" (WABBIT)
    "forces_part": (
        _FLUSI_PART,
        {
            n: ("rho R^5 f^3" if n[0] == "P" else "rho R^5 f^2" if n[0] == "M" else "rho R^4 f^2")
            for n in _FLUSI_PART
        },
        "global",
    ),
    "forces": (("Fx", "Fy", "Fz"), "rho R^4 f^2", "global"),
    "moments": (("Mx", "My", "Mz", "Mx_iw", "My_iw", "Mz_iw"), "rho R^5 f^2", "global"),
    "meanflow": (("ux", "uy", "uz"), "R f", "global"),
    "kinematics": (_KINEMATICS_T, None, "mixed"),  # headerless kinematics.t (older FLUSI)
}
#: the channels of a run that need its moments log (P = -omega . M)
MOMENT_CHANNELS = ("Mx", "My", "Mz", "P", "M_xi")
#: column counts (with the time) a file of each layout may have when it has no header
_LAYOUT_COLUMNS = {"forces_part": (13, 15), "moments": (4, 7), "kinematics": (26,)}
#: a per-wing log of a WABBIT that numbers its insects: one column more, the insect number
#: (``statistics_ACM.f90``: ``(/time, force_color(:,color), dble(i_insect)/)``)
_INSECT_COLUMN = {"forces": 5, "moments": 8}
_LAYOUT_NOTES = {
    "moments": "Mx, My, Mz: global frame, the moment QSM-insects compares with; Mx_iw, My_iw, "
    "Mz_iw: WABBIT's second moment triple ('iwmoment'), the wing's inertial moment about "
    "its hinge in the global frame (insects.f90 inert_power), not an aerodynamic load",
    "forces_part": "FLUSI forces_part<colour>.t (drag.f90 cal_drag): Force, Force_unst, Torque, "
    "Torque_unst (global frame), then aerodynamic and inertial power; for a wing "
    "colour the torque is about (x0, y0, z0) of [Geometry] plus the pivot's "
    "offset from the body centre",
}
#: FLUSI's header names (flusi.f90 initialize_time_series_files) -> the channel names used here
_FLUSI_HEADER = {
    **{f"Force{c}": f"F{c}" for c in "xyz"},
    **{f"Force{c}_unst": f"F{c}_unst" for c in "xyz"},
    **{f"Moment{c}": f"M{c}" for c in "xyz"},
    **{f"Moment{c}_unst": f"M{c}_unst" for c in "xyz"},
    "Aero_Power": "P_aero",
    "Inert_power": "P_inert",
    **{f"{c}c_body_g": f"xc_body_g_{c}" for c in "xyz"},
    **{f"rot_{s}_w_{c}": f"rot_rel_{s}_w_{c}" for s in "lr" for c in "xyz"},
}
_FORTRAN_EXP = re.compile(r"(?<=[0-9.])([+-]\d{3})$")


def _kinematics_unit(name: str) -> str | None:
    name = re.sub(r"^insect\d+:", "", name)  # another insect's column (per-insect layout)
    if name.startswith("xc_"):
        return "R"
    if name.startswith("rot_rel_"):
        return "rad f"
    if name.startswith("rot_dt_"):
        return "rad f^2"
    if re.fullmatch(r"(psi|beta|gamma|eta|eta_stroke|(alpha|phi|theta)_[lr]2?)", name):
        return "rad"
    return None


def _header(line: str):
    """``% time  psi (rad) ...`` -> names and the units in parentheses (or None). FLUSI's
    ``Inert power`` (one column, flusi.f90) is read as one name."""
    line = line.lstrip("%").replace("Inert power", "Inert_power")
    pairs = re.findall(r"([^\s()]+)(?:\s*\(([^)]*)\))?", line)
    return [p[0] for p in pairs], [p[1].strip() or None for p in pairs]


def _supersede(t, data, names):
    """Resolve WABBIT restarts: rows superseded by a restart and exact repeats of a time."""
    kept, notes = [0], []
    for i in range(1, t.size):
        last = kept[-1]
        if t[i] > t[last]:
            kept.append(i)
        elif t[i] == t[last]:
            diff = np.abs(data[i] - data[last])
            j = int(np.argmax(diff))
            kept[-1] = i  # the last value written for a time wins, as after a restart
            notes.append(
                f"dropped data row {last} (0-based): t = {t[i]:g} written again in row "
                f"{i}; kept the last row at that time (they differ by up to "
                f"{diff[j]:.3g} in {names[j]})"
            )
        else:
            old = [j for j in kept if t[j] >= t[i]]
            kept = [j for j in kept if t[j] < t[i]] + [i]
            notes.append(
                f"solver restart at data row {i} (0-based): time goes back from "
                f"t = {t[i - 1]:g} to {t[i]:g}; dropped the {len(old)} earlier rows with "
                f"t >= {t[i]:g} (rows {old[0]}..{old[-1]}), superseded by the restarted "
                "run"
            )
    return np.array(kept), notes


def _check_last_row(rows, path):
    """The solvers write fixed-width numbers (``e15.8``, ``e12.5``): a last row whose number is
    shorter than every earlier one of its column was cut off when the run was killed."""
    if len(rows) < 3:
        return
    n, last = rows[-1]
    for j, c in enumerate(last):
        widths = {len(r[1][j].lstrip("+-")) for r in rows[:-1]}
        if len(widths) == 1 and len(c.lstrip("+-")) < min(widths):
            raise CFDDataError(
                f"{path}: line {n}, column {j + 1}: {c!r} is shorter than every "
                f"number above it ({min(widths)} characters): the last row was "
                "cut off (a killed run?); delete that line"
            )


def _first_insect(data, path, notes):
    """Which rows are insect 1's (a boolean mask) in a per-wing log whose last column numbers
    the insects (WABBIT writes one row per insect and time step)."""
    ids = data[:, -1]
    if not np.all((ids == np.round(ids)) & (ids >= 1)):
        raise CFDDataError(
            f"{path}: {data.shape[1]} columns, and the last is not an insect number "
            "(whole numbers >= 1); not a WABBIT per-wing log"
        )
    found = sorted({int(i) for i in ids})
    keep = ids == found[0]
    notes.append(
        f"the last column is WABBIT's insect number ({', '.join(map(str, found))}); "
        + (
            f"insect {found[0]} alone"
            if len(found) == 1
            else f"the rows of insect {found[0]} are read"
        )
    )
    return keep


def _insects_layout(header, n_cols) -> bool:
    """A kinematics.t of WABBIT's per-insect layout (43 values per insect): a header naming
    ``insect01:...`` columns, or a headerless file of 1 + 43 k columns."""
    if header is not None:
        return re.search(r"\binsect\d+:", header) is not None
    return n_cols > 26 and (n_cols - 1) % 43 == 0


def _kinematics_of_insects(n_cols, path, notes):
    """The column names of a per-insect kinematics.t: insect 1's by their old names, the
    others' prefixed ``insectNN:``. Its header is not used: the solver writes each name in 15
    characters, which cuts them (``insect01:psi (r``)."""
    if (n_cols - 1) % 43:
        raise CFDDataError(
            f"{path}: {n_cols} columns; WABBIT's per-insect kinematics.t has the time and 43 "
            "values per insect"
        )
    n = (n_cols - 1) // 43
    notes.append(
        f"kinematics.t of WABBIT's per-insect layout ({n} insect{'s' * (n > 1)}, 43 columns "
        "each, the second wing pair's included), read by position"
        + ("; insect 1 is the one modelled" if n > 1 else "")
    )
    return list(_KINEMATICS_T_PAIRS) + [
        f"insect{i:02d}:{c}" for i in range(2, n + 1) for c in _KINEMATICS_T_PAIRS
    ]


def read_t_file(
    path,
    names=None,
    units=None,
    frame: str | None = None,
    restarts: str = "error",
    provenance: dict | None = None,
) -> TimeHistory:
    """A WABBIT/FLUSI ``.t`` log -> :class:`~ubet.reference.TimeHistory` (time in ``1/f``).

    Whitespace-separated numbers, one row per time step, the time first. Column names come from
    ``names`` (the columns after the time), else from a header line starting with ``%`` (as in
    ``kinematics.t``; ``psi (rad)`` gives channel ``psi``, ``eta_stroke`` is renamed ``eta``),
    else from the file name: ``forces*.t`` -> Fx, Fy, Fz; ``moments*.t`` -> Mx, My, Mz and, in
    the per-wing files, Mx_iw, My_iw, Mz_iw (the solver's second moment triple, ``iwmoment``:
    the wing's inertial moment about its hinge, global frame); ``meanflow.t`` -> ux, uy, uz.
    ``units`` (one string, or a mapping) overrides the non-dimensional units chosen from the
    layout.

    A time that goes back (a run resumed from an earlier backup) or repeats is an error unless
    ``restarts="supersede"``: then the rows a restart overwrites are dropped (the restarted
    run's rows are kept) and of repeated times the last row written is kept, each recorded in
    ``provenance["trimmed"]``.

    WABBIT's per-insect layout (several insects in one run) is read for insect 1, said in
    ``provenance["read_as"]``: per-wing logs with a last column numbering the insects (5
    columns for forces, 8 for moments; one row per insect and time) and a kinematics.t of 43
    values per insect (the 25 above, then the second wing pair's), read by position (its
    header cuts each name to 15 characters).
    """
    path = Path(path)
    if not path.is_file():
        raise CFDDataError(f".t file {str(path)!r} does not exist")
    if restarts not in ("error", "supersede"):
        raise CFDDataError(f"restarts must be 'error' or 'supersede', got {restarts!r}")
    header = None
    rows: list[tuple[int, list[str]]] = []
    for n, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("%"):
            if rows:
                raise CFDDataError(f"{path}: line {n}: header line after data rows")
            header = s
            continue
        rows.append((n, s.split()))
    if not rows:
        raise CFDDataError(f"{path}: no data rows")
    n_cols = len(rows[0][1])
    data = np.empty((len(rows), n_cols))
    for k, (n, cells) in enumerate(rows):
        if len(cells) != n_cols:
            raise CFDDataError(
                f"{path}: line {n} has {len(cells)} columns, the first data line "
                f"has {n_cols}; all rows must have the same columns"
            )
        for j, c in enumerate(cells):
            try:
                data[k, j] = float(_FORTRAN_EXP.sub(r"E\1", c))
            except ValueError:
                raise CFDDataError(
                    f"{path}: line {n}, column {j + 1}: {c!r} is not a number"
                ) from None
    _check_last_row(rows, path)
    stem = path.stem.lower()
    key = next((k for k in _LAYOUTS if stem.startswith(k)), None)
    layout = _LAYOUTS.get(key) if key else None
    notes: list[str] = []
    read_as: list[str] = []  # how a per-insect layout was read (in provenance["read_as"])
    if names is None and header is None and n_cols == _INSECT_COLUMN.get(key or "", 0):
        keep = _first_insect(data, path, read_as)
        data, n_cols = data[keep, :-1], n_cols - 1
        rows = [r for r, k in zip(rows, keep) if k]
    if names is None and key == "kinematics" and _insects_layout(header, n_cols):
        names, header = _kinematics_of_insects(n_cols, path, read_as), None
    head_units = [None] * n_cols
    if names is None and header is not None:
        hn, hu = _header(header)
        if len(hn) != n_cols:
            raise CFDDataError(
                f"{path}: the header names {len(hn)} columns but the data have {n_cols}"
            )
        if hn[0] not in ("time", "t"):
            raise CFDDataError(f"{path}: the first header column must be the time, got {hn[0]!r}")
        names = [("eta" if h == "eta_stroke" else _FLUSI_HEADER.get(h, h)) for h in hn[1:]]
        head_units = hu
        if "eta_stroke" in hn:
            notes.append("header column 'eta_stroke' read as channel 'eta' (stroke-plane angle)")
        renamed = [h for h in hn[1:] if h in _FLUSI_HEADER]
        if renamed:
            names_ = ", ".join(_FLUSI_HEADER[h] for h in renamed)
            notes.append(f"FLUSI header names read as {names_} ({', '.join(renamed)})")
    elif names is None and layout is not None:
        assert key is not None
        allowed = _LAYOUT_COLUMNS.get(key, tuple(range(2, len(layout[0]) + 2)))
        if n_cols not in allowed:
            raise CFDDataError(
                f"{path}: {n_cols} columns; a headerless {key}*.t file has "
                f"{' or '.join(map(str, allowed[-2:]))} (the time and "
                f"{', '.join(layout[0][: max(allowed) - 1])})"
            )
        names = list(layout[0][: n_cols - 1])
    elif names is None:
        raise CFDDataError(
            f"{path}: no '%' header and no known layout for this file name; "
            "pass names=[...] for the columns after the time"
        )
    names = list(names)
    if len(names) != n_cols - 1:
        raise CFDDataError(f"{path}: {len(names)} names given for {n_cols - 1} data columns")
    chan_units: dict[str, Any] = {}
    for j, name in enumerate(names):
        u: Any
        if isinstance(units, str):
            u = units
        elif isinstance(units, dict) and name in units:
            u = units[name]
        else:
            lu = layout[1] if layout else None
            u = (
                head_units[j + 1]
                or (lu.get(name) if isinstance(lu, dict) else lu)
                or _kinematics_unit(name)
            )
        if u is None:
            raise CFDDataError(f"{path}: no unit known for column {name!r}; pass units=")
        chan_units[name] = u
    t = data[:, 0]
    if not np.all(np.isfinite(t)):
        k = int(np.argmax(~np.isfinite(t)))
        raise CFDDataError(
            f"{path}: line {rows[k][0]}: the time is {float(t[k])}; times must be finite"
        )
    if restarts == "supersede":
        keep, fixes = _supersede(t, data[:, 1:], names)
        data, t = data[keep], data[keep, 0]
        notes_trim = fixes
    else:
        notes_trim = []
        step = np.diff(t)
        if np.any(step <= 0):
            k = int(np.argmax(step <= 0))
            kind = "repeats" if step[k] == 0 else "goes back"
            raise CFDDataError(
                f"{path}: time {kind} at line {rows[k + 1][0]} (t = {float(t[k + 1]):.10g} "
                f"after {float(t[k]):.10g}); if the run was resumed from a backup pass "
                "restarts='supersede' to keep the restarted rows"
            )
    prov: dict[str, Any] = {
        "source": str(path),
        "solver": "WABBIT/FLUSI",
        "units": "non-dimensional: rho = R = f = 1",
        "trimmed": notes_trim,
    }
    if read_as:
        prov["read_as"] = read_as
    note_key = next((k for k in _LAYOUT_NOTES if stem.startswith(k)), None)
    if note_key and n_cols == (15 if note_key == "forces_part" else 7):
        notes.append(_LAYOUT_NOTES[note_key])
    if notes:
        prov["notes"] = notes
    prov.update(provenance or {})
    fr = frame or (layout[2] if layout else "mixed")
    try:
        return TimeHistory(
            t, dict(zip(names, data[:, 1:].T)), chan_units, fr, "1/f", 1.0, provenance=prov
        )
    except CFDDataError as err:
        raise CFDDataError(f"{path}: {err}") from None


# ---------------------------------------------------------------------------- run setup
def _motion_file(motion: str, infile: str | None) -> str | None:
    if motion == "from_file":
        return infile
    if motion.startswith("from_file::"):
        return motion.split("::", 1)[1]
    return None


@dataclass(frozen=True)
class RunSetup:
    """The PARAMS.ini settings that fix the kinematics, frames and flow of a WABBIT (or FLUSI)
    run.

    Lengths in R, velocities in R f, time in 1/f (``frequency`` = 1: the kinematics files
    describe one wingbeat on t in [0, 1)). Angles as in the file, in degrees (``_deg``); the
    radian values are properties. ``moment_origin`` is FLUSI's ``[Geometry] x0, y0, z0``, the
    point its torques are taken about (None for WABBIT, or where PARAMS.ini does not give all
    three); ``notes`` says what was assumed in reading.
    """

    time_max: float
    nu: float | None
    u_mean: tuple[float, float, float]
    yawpitchroll_0_deg: tuple[float, float, float]
    eta0_deg: float
    x_pivot_r: tuple[float, float, float]
    x_pivot_l: tuple[float, float, float]
    body_type: str
    body_motion: str
    right_wing: bool
    left_wing: bool
    motion_right: str
    motion_left: str
    kinematics_file_right: str | None
    kinematics_file_left: str | None
    wing_shape: str  # the right wing's (WingShapeR, else WingShape)
    wing_thickness: float | None
    read_from_files: bool
    restart_time: float | None
    frequency: float = 1.0
    solver: str = "WABBIT"
    moment_origin: tuple[float, float, float] | None = None
    notes: tuple[str, ...] = ()
    wing_shape_left: str | None = None  # WingShapeL, else WingShape (None: as the right)

    @property
    def yawpitchroll_0(self) -> np.ndarray:
        """Body yaw, pitch, roll [rad] (tethered or initial attitude)."""
        return np.radians(self.yawpitchroll_0_deg)

    @property
    def eta0(self) -> float:
        """Stroke-plane angle [rad]."""
        return float(np.radians(self.eta0_deg))

    def shape_of(self, side: str = "right") -> str:
        """The ``WingShape`` setting of one wing: WABBIT's ``WingShapeR`` / ``WingShapeL``
        (its current insect module requires them), else the older ``WingShape`` of both."""
        if side == "left" and self.wing_shape_left is not None:
            return self.wing_shape_left
        return self.wing_shape

    def wing_shape_file(self, side: str = "right") -> str | None:
        """File named by ``WingShape[R|L]=from_file::NAME`` (None for built-in shapes)."""
        return _motion_file(self.shape_of(side), None)


def _vec3(ini, key, where, default=None):
    v = _get(ini, "Insects", key, "vector", np.zeros(3) if default is None else default, where)
    if v.size != 3:
        raise CFDDataError(f"{where}Insects::{key} must have 3 values, got {v.tolist()}")
    return tuple(float(x) for x in v)


def _flusi_flow(ini, where):
    """FLUSI's settings that WABBIT keeps elsewhere (params.f90 get_params_common and
    get_params_fsi): ``[Time] Tmax``, ``[ReynoldsNumber] nu``, the mean flow of ``[MeanFlow]``
    and the torque origin ``[Geometry] x0, y0, z0``; with notes on what was assumed."""
    notes = []
    u = []
    legacy = _get(ini, "MeanFlow", "iMeanFlow", "str", "unused", where)
    for c in "xyz":
        mode = _get(ini, "MeanFlow", f"iMeanFlow_{c}", "str", "free", where).lower()
        if legacy in ("1", "1.0"):  # old files: iMeanFlow=1 fixes all three
            mode = "fixed"
        if mode == "fixed":
            u.append(_get(ini, "MeanFlow", f"u{c}", "float", 1.0, where))  # FLUSI's default 1
        else:
            u.append(0.0)
            notes.append(
                f"PARAMS.ini: [MeanFlow] iMeanFlow_{c}={mode} (not imposed); the free "
                f"stream's {c} component is taken as 0 (see meanflow.t)"
            )
    if _get(ini, "MeanFlow", "umean_freq", "float", 0.0, where) != 0:
        notes.append(
            "PARAMS.ini: [MeanFlow] umean_freq is not 0 (an oscillating mean flow); "
            "the model's free stream is the constant amplitude"
        )
    origin = [_get(ini, "Geometry", k, "float", None, where) for k in ("x0", "y0", "z0")]
    origin = None if any(v is None for v in origin) else tuple(origin)
    inicond = _get(ini, "InitialCondition", "inicond", "str", "none", where)
    restarted = inicond.startswith("backup")
    if restarted:
        notes.append(
            f"PARAMS.ini: inicond={inicond} (resumed from a backup; its time is not in PARAMS.ini)"
        )
    return {
        "time_max": _get(ini, "Time", "Tmax", "float", 1e9, where),
        "nu": _get(ini, "ReynoldsNumber", "nu", "float", None, where),
        "u_mean": tuple(float(x) for x in u),
        "read_from_files": restarted,
        "restart_time": None,
        "moment_origin": origin,
        "notes": tuple(notes),
    }


def read_params(path, solver: str = "WABBIT") -> RunSetup:
    """A WABBIT (or, ``solver="FLUSI"``, a FLUSI) PARAMS.ini -> :class:`RunSetup`.

    ``restart_time`` is the time of the flow fields the run was started from
    (``[Physics] read_from_files=1``, ``input_files=ux_000001896682.h5 ...``: WABBIT names its
    field files after the time times 10^6), None for a start from the initial condition.
    Both solvers read the same ``[Insects]`` keys (their shared insect module); FLUSI keeps the
    end time, viscosity and mean flow in ``[Time] Tmax``, ``[ReynoldsNumber] nu`` and
    ``[MeanFlow]``, and its torque origin in ``[Geometry] x0, y0, z0``; its ``BodyMotion``
    default ("yes") is FLUSI's. Both default the pivots to (0, -/+ b_body, 0), b_body = 0.1.
    A WABBIT file of several insects (``[Insect1]``, ``[Insect2]``, ... in place of
    ``[Insects]``) is read for insect 1. Defaults taken where a key that matters is missing
    (pivots, WABBIT's mean flow) are said in ``notes``.
    """
    if solver not in ("WABBIT", "FLUSI"):
        raise CFDDataError(f"solver must be 'WABBIT' or 'FLUSI', got {solver!r}")
    ini, where = _ini_with(path, "Insects", fallback="Insect1")
    notes: list[str] = []
    if ini["Insects"] is ini.get("Insect1"):
        more = sorted(k for k in ini if re.fullmatch(r"Insect\d+", k) and k != "Insect1")
        notes.append(
            "PARAMS.ini: [Insect1] read (insect 1)"
            + (f"; {', '.join(more)} not modelled" if more else "")
        )
    infile = _get(ini, "Insects", "infile", "str", None, where)
    motion_r = _get(ini, "Insects", "FlappingMotion_right", "str", "none", where)
    motion_l = _get(ini, "Insects", "FlappingMotion_left", "str", "none", where)
    b = _get(ini, "Insects", "b_body", "float", 0.1, where)
    pivots = (np.array([0.0, -b, 0.0]), np.array([0.0, b, 0.0]))
    for side, pivot in zip("rl", pivots):
        missing = _get(ini, "Insects", f"x_pivot_{side}", "vector", None, where) is None
        if missing and solver == "WABBIT":
            notes.append(
                f"PARAMS.ini gives no x_pivot_{side}; the solver's default {pivot.tolist()}"
            )
    if solver == "FLUSI":
        flow = _flusi_flow(ini, where)
        body_motion = _get(ini, "Insects", "BodyMotion", "str", "yes", where)
    else:
        read_files = bool(_get(ini, "Physics", "read_from_files", "float", 0.0, where))
        restart = None
        files = _get(ini, "Physics", "input_files", "str", "", where)
        m = re.search(r"_(\d{6,})\.h5", files)
        if read_files and m:
            restart = int(m.group(1)) / 1e6
        u = _get(ini, "ACM-new", "u_mean_set", "vector", None, where)
        if u is None:  # WABBIT's default (1, 0, 0) acts through these (module_ACM, rhs_ACM)
            imposed = [
                what
                for what, on in (
                    ("its sponge", _get(ini, "Sponge", "use_sponge", "bool", False, where)),
                    (
                        "its mean-flow forcing",
                        _get(ini, "ACM-new", "forcing", "bool", False, where),
                    ),
                    (
                        "its initial condition inicond=meanflow",
                        _get(ini, "ACM-new", "inicond", "str", "", where).lower() == "meanflow",
                    ),
                )
                if on
            ]
            u = np.array([1.0, 0.0, 0.0]) if imposed else np.zeros(3)
            notes.append(
                "PARAMS.ini gives no [ACM-new] u_mean_set: "
                + (
                    f"WABBIT's default (1, 0, 0), imposed by {' and '.join(imposed)}"
                    if imposed
                    else "still air (WABBIT's default (1, 0, 0) acts only through a sponge, "
                    "mean-flow forcing or inicond=meanflow, none of them on here)"
                )
            )
        if u.size != 3:
            raise CFDDataError(f"{where}ACM-new::u_mean_set must have 3 values, got {u.tolist()}")
        if _get(ini, "ACM-new", "nu", "float", None, where) is None:
            ini.setdefault("ACM-new", {})["nu"] = 0.1  # WABBIT's default (module_ACM.f90)
            notes.append("PARAMS.ini gives no [ACM-new] nu: WABBIT's default 0.1 R^2 f")
        flow = {
            "time_max": _get(ini, "Time", "time_max", "float", where=where),
            "nu": _get(ini, "ACM-new", "nu", "float", None, where),
            "u_mean": tuple(float(x) for x in u),
            "read_from_files": read_files,
            "restart_time": restart,
        }
        body_motion = _get(ini, "Insects", "BodyMotion", "str", "tethered", where)
    both = _get(ini, "Insects", "WingShape", "str", "none", where)
    flow["notes"] = tuple(notes) + tuple(flow.get("notes", ()))
    return RunSetup(
        **flow,
        solver=solver,
        yawpitchroll_0_deg=_vec3(ini, "yawpitchroll_0", where),
        eta0_deg=_get(ini, "Insects", "eta0", "float", 0.0, where),
        x_pivot_r=_vec3(ini, "x_pivot_r", where, pivots[0]),
        x_pivot_l=_vec3(ini, "x_pivot_l", where, pivots[1]),
        body_type=_get(ini, "Insects", "BodyType", "str", "nobody", where),
        body_motion=body_motion,
        right_wing=_get(ini, "Insects", "RightWing", "bool", True, where),
        left_wing=_get(ini, "Insects", "LeftWing", "bool", True, where),
        motion_right=motion_r,
        motion_left=motion_l,
        kinematics_file_right=_motion_file(motion_r, infile),
        kinematics_file_left=_motion_file(motion_l, infile),
        wing_shape=_get(ini, "Insects", "WingShapeR", "str", both, where),
        wing_shape_left=_get(ini, "Insects", "WingShapeL", "str", both, where),
        wing_thickness=_get(ini, "Insects", "WingThickness", "float", None, where),
    )


# ---------------------------------------------------------------------------- wing angles
@dataclass(frozen=True)
class PeriodicHermite:
    """Periodic cubic Hermite interpolant (WABBIT ``hermite_eval``).

    ``values`` [rad] and ``slopes`` [rad per wingbeat period] at the n nodes tau_j = j/n,
    j = 0..n-1, of one period (tau = t f; tau = 1 is node 0 again). On [tau_j, tau_j+1] with
    s = (tau - tau_j) n: Q = h00(s) Q_j + h10(s) Q'_j / n + h01(s) Q_j+1 + h11(s) Q'_j+1 / n,
    h00 = 2s^3 - 3s^2 + 1, h10 = s^3 - 2s^2 + s, h01 = -2s^3 + 3s^2, h11 = s^3 - s^2.
    The derivatives returned are those of this piecewise cubic (continuous first derivative,
    piecewise-linear second derivative).
    """

    values: tuple[float, ...]
    slopes: tuple[float, ...]

    def __post_init__(self):
        v = np.asarray(self.values, dtype=float)
        d = np.asarray(self.slopes, dtype=float)
        if v.ndim != 1 or v.shape != d.shape or v.size < 2:
            raise CFDDataError(
                f"Hermite kinematics need as many values as slopes, at least 2; "
                f"got {v.size} values and {d.size} slopes"
            )
        for arr, what in ((v, "values"), (d, "slopes")):
            if not np.all(np.isfinite(arr)):
                raise CFDDataError(
                    f"Hermite {what} must be finite; node "
                    f"{int(np.argmax(~np.isfinite(arr)))} is not"
                )
        object.__setattr__(self, "values", tuple(v.tolist()))
        object.__setattr__(self, "slopes", tuple(d.tolist()))

    def evaluate(self, t, frequency: float = 1.0):
        """Value [rad], first and second time derivatives at times t (same interface as
        :meth:`ubet.kinematics.FourierSeries.evaluate`)."""
        v, d = np.asarray(self.values), np.asarray(self.slopes)
        n = v.size
        h = 1.0 / n
        tau = np.mod(np.asarray(t, dtype=float) * frequency, 1.0)
        j1 = np.minimum(np.floor(tau / h).astype(int), n - 1)
        j2 = (j1 + 1) % n
        s = (tau - j1 * h) / h
        a1, a2, b1, b2 = v[j1], v[j2], h * d[j1], h * d[j2]
        value = (
            (2 * s**3 - 3 * s**2 + 1) * a1
            + (s**3 - 2 * s**2 + s) * b1
            + (-2 * s**3 + 3 * s**2) * a2
            + (s**3 - s**2) * b2
        )
        d1 = (
            (6 * s**2 - 6 * s) * a1
            + (3 * s**2 - 4 * s + 1) * b1
            + (-6 * s**2 + 6 * s) * a2
            + (3 * s**2 - 2 * s) * b2
        ) / h
        d2 = ((12 * s - 6) * a1 + (6 * s - 4) * b1 + (-12 * s + 6) * a2 + (6 * s - 2) * b2) / h**2
        return value, d1 * frequency, d2 * frequency**2


Series = FourierSeries | PeriodicHermite


@dataclass(frozen=True)
class WingAngles:
    """The three FLUSI/WABBIT angles of one wing: feathering ``alpha``, positional (stroke)
    ``phi`` and deviation ``theta`` [rad], each a periodic function of t in wingbeat periods.

    ``source`` names the file (or built-in motion), ``units`` and ``convention`` are those the
    file declared (already applied: the series hold the solver's angles in radians).
    """

    alpha: Series
    phi: Series
    theta: Series
    source: str = ""
    units: str = "degree"
    convention: str = "flusi"

    def evaluate(self, t, derivative: int = 0):
        """(alpha, phi, theta) at times t [1/f]: ``derivative`` 0 gives [rad], 1 [rad f],
        2 [rad f^2] (analytic for Fourier, the Hermite interpolant's own for Hermite)."""
        if derivative not in (0, 1, 2):
            raise CFDDataError(f"derivative must be 0, 1 or 2, got {derivative!r}")
        return tuple(s.evaluate(t, 1.0)[derivative] for s in (self.alpha, self.phi, self.theta))

    @classmethod
    def none(cls) -> WingAngles:
        """WABBIT's ``FlappingMotion=none``: phi = 0, alpha = 45 deg, theta = 0, at rest."""
        return cls(
            _constant(np.pi / 4),
            _constant(0.0),
            _constant(0.0),
            source="FlappingMotion=none",
            units="radiant",
        )


def _constant(value: float) -> FourierSeries:
    """A constant angle [rad] as a Fourier series without harmonics."""
    return FourierSeries(value, (), ())


def read_kinematics_ini(path) -> WingAngles:
    """A FLUSI/WABBIT kinematics ini (``[kinematics]``, ``type=fourier`` or ``hermite``).

    See the module docstring for the conventions: Fourier Q = a0/2 + sum ai cos + bi sin in
    t/T; Hermite values ``ai_*`` and derivatives ``bi_*`` at nodes j/n; ``units`` degree or
    radiant; ``convention=sisc`` negates theta. ``nfft_*`` must equal the number of
    coefficients given.
    """
    ini, where = _ini_with(path, "kinematics")
    kind = _get(ini, "kinematics", "type", "str", where=where).lower()
    units = _get(ini, "kinematics", "units", "str", "degree", where).lower()
    conv = _get(ini, "kinematics", "convention", "str", "flusi", where).lower()
    if kind not in ("fourier", "hermite"):
        raise CFDDataError(f"{where}kinematics::type must be fourier or hermite, got {kind!r}")
    if units not in ("degree", "deg", "radiant", "radian", "rad"):
        raise CFDDataError(f"{where}kinematics::units must be degree or radiant, got {units!r}")
    if conv not in ("flusi", "sisc", "siam-sisc"):
        raise CFDDataError(f"{where}kinematics::convention must be flusi or sisc, got {conv!r}")
    scale = np.pi / 180 if units in ("degree", "deg") else 1.0
    series: dict[str, Any] = {}
    for q in ("alpha", "phi", "theta"):
        n = _get(ini, "kinematics", f"nfft_{q}", "int", 0, where)
        coef = {}
        for c in ("ai", "bi"):
            arr = _get(ini, "kinematics", f"{c}_{q}", "vector", np.zeros(0), where)
            if arr.size != n:
                raise CFDDataError(f"{where}{c}_{q} has {arr.size} values but nfft_{q} = {n}")
            if not np.all(np.isfinite(arr)):
                raise CFDDataError(f"{where}{c}_{q} holds non-finite values")
            coef[c] = arr * scale
        sign = -1.0 if (q == "theta" and conv != "flusi") else 1.0
        if kind == "fourier":
            a0 = _get(ini, "kinematics", f"a0_{q}", "float", 0.0, where) * scale
            # FLUSI: a0/2 + ai cos + bi sin;  ubet FourierSeries: a0 + a sin + b cos
            series[q] = FourierSeries(
                sign * a0 / 2, tuple(sign * coef["bi"]), tuple(sign * coef["ai"])
            )
        else:
            if n < 2:
                raise CFDDataError(f"{where}Hermite kinematics need nfft_{q} >= 2 nodes, got {n}")
            series[q] = PeriodicHermite(tuple(sign * coef["ai"]), tuple(sign * coef["bi"]))
    return WingAngles(
        series["alpha"],
        series["phi"],
        series["theta"],
        source=str(path),
        units=units,
        convention=conv,
    )


# ---------------------------------------------------------------------------- wing shape
@dataclass(frozen=True)
class WingShape:
    """Polar planform of a FLUSI/WABBIT wing ini (lengths in R, wing frame): ``type=fourier``
    or ``type=linear``.

    Contour: x_w = x0 + R(theta) cos(theta - pi), y_w = y0 + R(theta) sin(theta - pi), theta in
    [0, 2 pi) (WABBIT's angle is atan2 about the centre plus pi). ``fourier``: R(theta) = a0/2 +
    sum_i ai cos(i theta) + bi sin(i theta). ``linear`` (``table`` = (theta_i, R_i), theta_i
    ascending, in rad): R linear between the points, and beyond the first and last point the
    end segments continued (as WABBIT fills its radius table; it does not wrap around, so a
    table should span 0 to 2 pi). y_w is spanwise from the pivot, x_w chordwise toward the
    leading edge. ``notes``: what of the file the planform leaves out (bristles).
    """

    a0: float
    ai: tuple[float, ...]
    bi: tuple[float, ...]
    x0: float
    y0: float
    table: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    notes: tuple[str, ...] = ()

    def radius(self, theta):
        theta = np.asarray(theta, dtype=float)
        if self.table is not None:
            th, rr = (np.asarray(v, dtype=float) for v in self.table)
            r = np.interp(theta, th, rr)
            lo, hi = theta < th[0], theta > th[-1]
            r = np.where(lo, rr[0] + (theta - th[0]) * (rr[1] - rr[0]) / (th[1] - th[0]), r)
            return np.where(
                hi, rr[-1] + (theta - th[-1]) * (rr[-1] - rr[-2]) / (th[-1] - th[-2]), r
            )
        i = np.arange(1, len(self.ai) + 1)
        return (
            self.a0 / 2
            + np.cos(np.multiply.outer(theta, i)) @ np.asarray(self.ai)
            + np.sin(np.multiply.outer(theta, i)) @ np.asarray(self.bi)
        )

    def contour(self, n: int = 8192):
        """``n`` contour points (x_w, y_w), counter-clockwise, not closed."""
        theta = 2 * np.pi * np.arange(n) / n
        r = self.radius(theta)
        if np.any(r <= 0):
            raise CFDDataError(
                "the polar wing shape has R(theta) <= 0 somewhere; its "
                f"{'points' if self.table is not None else 'Fourier coefficients'} do not "
                "describe a star-shaped wing"
            )
        return self.x0 - r * np.cos(theta), self.y0 - r * np.sin(theta)

    @property
    def area(self) -> float:
        """Area [R^2]: exactly (1/2) int R^2 dtheta = pi [(a0/2)^2 + (1/2) sum (ai^2 + bi^2)]
        for ``fourier``; of the fine contour polygon for ``linear``."""
        if self.table is not None:
            x, y = self.contour(65536)
            return float(0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))
        return float(
            np.pi * ((self.a0 / 2) ** 2 + 0.5 * np.sum(np.square(self.ai) + np.square(self.bi)))
        )

    def to_geometry(self, n_stations: int = 201, span_scale: float = 1.0) -> WingGeometry:
        """Chord table for ubet, span = the largest y_w (pivot to tip).

        The leading edge is the +x_w side: in FLUSI's wing frame x_w points toward the leading
        edge (in the bumblebee run of the tests the chordwise velocity of the span axis,
        -omega_z y, is toward +x_w in 97 % of the samples and for all but 0.003 % of the
        speed-weighted time). ubet measures x toward the trailing edge from the feather axis
        (x_w = 0), so x_leading = -max x_w(y), x_trailing = -min x_w(y), x_f = max x_w(y).
        Stations are cosine-spaced between the wing root (lowest contour point, y_min) and the
        tip; the chord is the extreme extent of the contour at each y. If the root lies off the
        pivot (y_min > 0) the table starts with chord 0 at r = 0 and the first station just
        outside y_min; the linear ramp in between adds an area of about
        y_1 c_1 / 2 (reported by the tests, under 0.1 % for the bumblebee).
        Any part of the contour behind the pivot (y_w < 0) is left out. ``span_scale`` is R
        [m] (1 for non-dimensional runs).
        """
        _check_stations(n_stations)
        x, y = self.contour()
        y_min, y_max = float(y.min()), float(y.max())
        if y_max <= 0:
            raise CFDDataError("the wing shape lies entirely at y_w <= 0 (behind the pivot)")
        s = _cosine_stations(n_stations)[1:]
        ys = max(y_min, 0.0) + (y_max - max(y_min, 0.0)) * s
        xe, ye = np.roll(x, -1), np.roll(y, -1)
        lead, trail = [], []
        for yy in ys[:-1]:
            cross = (y - yy) * (ye - yy) < 0
            xc = x[cross] + (yy - y[cross]) * (xe[cross] - x[cross]) / (ye[cross] - y[cross])
            lead.append(xc.max())
            trail.append(xc.min())
        tip = float(x[np.argmax(y)])
        lead.append(tip)
        trail.append(tip)
        r = np.concatenate([[0.0], ys / y_max])
        x_le = -np.concatenate([[0.0], lead])
        x_te = -np.concatenate([[0.0], trail])
        if y_min <= 0:
            r, x_le, x_te = r[1:], x_le[1:], x_te[1:]
            r[0] = 0.0
        R = y_max * span_scale
        return WingGeometry.from_outlines(R, r, x_le * span_scale, x_te * span_scale)


@dataclass(frozen=True)
class BladeShape:
    """Planform of a FLUSI/WABBIT wing ini given by its edges along the span (lengths in R,
    wing frame, x_w toward the leading edge): the membrane of a bristled wing.

    ``type=fourierY`` (WABBIT ``draw_blade_fourier``): the membrane spans 0 < y_w < L (L =
    ``y0w``); at y_w, with phi = arccos(1 - 2 y_w / L) and S(phi) = a0/2 + sum_i ai cos(i phi)
    + bi sin(i phi), the leading edge is at x_w = S(phi) and the trailing edge at
    S(2 pi - phi), so the chord is 2 sum_i bi sin(i phi) (no membrane where that is negative).
    ``type=kleemeier``: the rectangle |x_w| <= B/2, 0 <= y_w <= L. The bristles (thin rods, not
    membrane) are left out, as ``notes`` says.
    """

    kind: str  # "fourierY" or "kleemeier"
    length: float  # L [R]
    a0: float = 0.0
    ai: tuple[float, ...] = ()
    bi: tuple[float, ...] = ()
    width: float = 0.0  # B [R] (kleemeier)
    notes: tuple[str, ...] = ()

    def edges(self, y):
        """x_w of the leading and trailing edges at span positions ``y`` in [0, L]."""
        y = np.asarray(y, dtype=float)
        if self.kind == "kleemeier":
            half = 0.5 * self.width + 0.0 * y
            return half, -half
        phi = np.arccos(np.clip(1.0 - 2.0 * y / self.length, -1.0, 1.0))
        i = np.arange(1, len(self.ai) + 1)
        even = self.a0 / 2 + np.cos(np.multiply.outer(phi, i)) @ np.asarray(self.ai)
        odd = np.sin(np.multiply.outer(phi, i)) @ np.asarray(self.bi)
        lead, trail = even + odd, even - odd
        gap = lead < trail  # no membrane there: both edges at the middle
        mid = 0.5 * (lead + trail)
        return np.where(gap, mid, lead), np.where(gap, mid, trail)

    @property
    def area(self) -> float:
        """Membrane area [R^2] (midpoint rule on 20000 strips)."""
        y = (np.arange(20000) + 0.5) / 20000 * self.length
        lead, trail = self.edges(y)
        return float(np.sum(lead - trail) * self.length / 20000)

    def to_geometry(self, n_stations: int = 201, span_scale: float = 1.0) -> WingGeometry:
        """Chord table for ubet on cosine-spaced stations from the pivot to y_w = L (the span),
        x measured from the feather axis (x_w = 0) toward the trailing edge (as
        :meth:`WingShape.to_geometry`); ``span_scale`` is R [m]."""
        _check_stations(n_stations)
        r = _cosine_stations(n_stations)
        lead, trail = self.edges(r * self.length)
        if not np.any(lead - trail > 0):
            raise CFDDataError(
                f"the {self.kind} wing shape has no membrane (chord <= 0 everywhere)"
            )
        s = self.length * span_scale
        return WingGeometry.from_outlines(s, r, -lead * span_scale, -trail * span_scale)


def _check_stations(n_stations):
    if isinstance(n_stations, bool) or not isinstance(n_stations, int) or n_stations < 3:
        raise CFDDataError(f"n_stations must be an integer >= 3, got {n_stations!r}")


def _cosine_stations(n):
    """``n`` stations on [0, 1], cosine-spaced (denser at both ends)."""
    return 0.5 * (1 - np.cos(np.pi * np.linspace(0, 1, n)))


#: the planform file that can stand in for one the reader cannot use (``--wing-file``)
OUTLINE_CSV = "an outline CSV with columns r, x_le, x_te in units of R"
#: how to give it, in the messages of a folder without a usable planform
WING_FILE_HINT = (
    "--wing-file FILE (wing_file = FILE in a configuration): a WABBIT wing-shape ini or "
    + OUTLINE_CSV
)

#: ``[Wing] type`` values of a WABBIT wing ini that :func:`read_wing_shape_ini` reads
WING_SHAPE_TYPES = ("fourier", "linear", "fourierY", "kleemeier")


def _series(ini, where):
    """a0_wings (default 0, as WABBIT), ai_wings and bi_wings of a Fourier wing shape."""
    ai = _get(ini, "Wing", "ai_wings", "vector", where=where)
    bi = _get(ini, "Wing", "bi_wings", "vector", where=where)
    if ai.size != bi.size:
        raise CFDDataError(f"{where}ai_wings has {ai.size} values, bi_wings {bi.size}")
    n = _get(ini, "Wing", "nfft_wings", "int", ai.size, where)
    if n != ai.size:
        raise CFDDataError(f"{where}nfft_wings = {n} but {ai.size} coefficients are given")
    a0 = _get(ini, "Wing", "a0_wings", "float", 0.0, where)
    return a0, ai, bi


def read_wing_shape_ini(path) -> WingShape | BladeShape:
    """A FLUSI/WABBIT wing ini (``[Wing] type=`` one of :data:`WING_SHAPE_TYPES`, keys as WABBIT
    reads them: ``wings_geometry.f90`` ``Setup_Wing_from_inifile``) -> :class:`WingShape`
    (``fourier``, ``linear``) or :class:`BladeShape` (``fourierY``, ``kleemeier``). A wing
    whose planform the file does not fully give (a damage mask, membrane spanned between
    bristles, WABBIT's ``xy-points``) is refused with what to give instead."""
    ini, where = _ini_with(path, "Wing")
    kind = _get(ini, "Wing", "type", "str", where=where)
    known = {k.lower(): k for k in WING_SHAPE_TYPES}
    if kind.lower() not in known:
        raise CFDDataError(
            f"{where}wing shape type {kind!r} is not read (read are "
            f"{', '.join(WING_SHAPE_TYPES)}); give the planform as {OUTLINE_CSV}"
        )
    kind = known[kind.lower()]
    for key, what in (
        ("damaged", "a damage mask cuts the planform"),
        ("bristles_simplex", "membrane is spanned between the bristles"),
    ):
        if _get(ini, "Wing", key, "bool", False, where):
            raise CFDDataError(
                f"{where}{key} = yes: {what}, which is not read; give the planform as "
                + OUTLINE_CSV
            )
    notes: tuple[str, ...] = ()
    if _get(ini, "Wing", "bristles", "bool", False, where):
        notes = ("the bristles of the wing (bristles = yes) are left out of the planform",)
    x0 = _get(ini, "Wing", "x0w", "float", 0.0, where)
    y0 = _get(ini, "Wing", "y0w", "float", 0.0, where)
    if kind == "kleemeier":
        width = _get(ini, "Wing", "B_membrane", "float", 8.6 / 130, where)
        length = _get(ini, "Wing", "L_membrane", "float", 100 / 130, where)
        for name, v in (("B_membrane", width), ("L_membrane", length)):
            if not (np.isfinite(v) and v > 0):
                raise CFDDataError(f"{where}Wing::{name} must be a number > 0, got {v!r}")
        return BladeShape(kind, length, width=width, notes=notes)
    if kind == "linear":
        th = _get(ini, "Wing", "theta_i", "vector", where=where)
        rr = _get(ini, "Wing", "R_i", "vector", where=where)
        if th.ndim != 1 or th.shape != rr.shape or th.size < 2:
            raise CFDDataError(
                f"{where}theta_i and R_i must be rows of equal length >= 2; got "
                f"{th.size} and {rr.size} values"
            )
        if not np.all(np.isfinite(np.r_[th, rr, x0, y0])):
            raise CFDDataError(f"{where}theta_i, R_i, x0w and y0w must be finite")
        if np.any(np.diff(th) <= 0):
            raise CFDDataError(f"{where}theta_i must increase strictly (radians, 0 to 2 pi)")
        return WingShape(0.0, (), (), x0, y0, (tuple(th.tolist()), tuple(rr.tolist())), notes)
    a0, ai, bi = _series(ini, where)
    if not np.all(np.isfinite(np.r_[ai, bi, a0, x0, y0])):
        raise CFDDataError(f"{where}wing shape coefficients must be finite")
    if kind == "fourierY":
        if not y0 > 0:
            raise CFDDataError(
                f"{where}Wing::y0w is the blade length of a fourierY wing and must be > 0, "
                f"got {y0!r}"
            )
        return BladeShape(kind, y0, a0, tuple(ai.tolist()), tuple(bi.tolist()), notes=notes)
    return WingShape(a0, tuple(ai.tolist()), tuple(bi.tolist()), x0, y0, notes=notes)


# ---------------------------------------------------------------------------- run folder
@dataclass(frozen=True, eq=False)
class WabbitRun:
    """A WABBIT (or FLUSI) run folder: setup, wing angles, planform and one wing's logs.

    ``forces`` and ``moments`` are ``forces_<side>wing.t`` and ``moments_<side>wing.t`` (global
    frame, moments about the pivot; None where a WABBIT folder has no moments log), or the
    same from FLUSI's ``forces_part<colour>.t`` (see :func:`read_run`); ``kinematics`` is
    ``kinematics.t``. ``provenance["files"]`` names every file read, ``provenance["solver"]``
    and ``provenance["layout"]`` say whose logs they are,
    ``provenance["notes"]`` every substitution or repair made (a missing, empty or pointer file
    replaced, a spike row dropped, a restart resolved, ...).
    """

    folder: Path
    setup: RunSetup
    angles_right: WingAngles | None
    angles_left: WingAngles | None
    wing: WingGeometry | None
    forces: TimeHistory
    moments: TimeHistory | None  # None: a WABBIT folder without moments_<side>wing.t
    kinematics: TimeHistory
    provenance: dict = field(default_factory=dict)
    side: str = "right"


def _usable(path: Path, folder: Path, what: str, notes: list) -> Path | None:
    """``path`` if it is a file with content; the file it points to if it is a pointer (one
    line naming another file of the folder, as some job scripts leave for ``kine.ini``); None
    (with a note) if it is missing or empty."""
    if path.is_dir():
        raise CFDDataError(f"{path}: the {what} is a folder, not a file")
    if not path.is_file():
        return None
    try:
        text = path.read_text(errors="strict").strip()
    except (UnicodeDecodeError, OSError) as err:
        raise CFDDataError(f"{path}: the {what} is not a readable text file ({err})") from None
    if not text:
        notes.append(f"{what} {path.name!r} is empty; treated as missing")
        return None
    lines = [
        ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith(_COMMENT)
    ]
    if len(lines) == 1 and not any(ch in lines[0] for ch in "=[]") and len(lines[0].split()) == 1:
        target = (path.parent / lines[0]).resolve()
        if not target.is_file():
            raise CFDDataError(
                f"{path}: the {what} holds only the name {lines[0]!r} (a pointer "
                f"file), but {target} does not exist; give the file itself"
            )
        notes.append(f"{what} {path.name!r} is a pointer to {lines[0]!r}; read that file")
        return target
    return path


def _inis(folder: Path, keep):
    """The ``.ini`` files of ``folder`` (sorted) whose sections satisfy ``keep(sections)``; an
    ini that does not parse is skipped."""
    found = []
    for p in sorted(folder.glob("*.ini")):
        try:
            sections = read_ini(p, duplicate_keys="first")
        except CFDDataError:
            continue
        if keep(sections):
            found.append(p)
    return found


def params_file(folder, notes: list | None = None) -> Path:
    """The parameter file of a run folder: ``PARAMS.ini``, else the one ``.ini`` there with the
    ``[Insects]`` and ``[Time]`` sections of a WABBIT or FLUSI parameter file (runs name it as
    they like, e.g. ``PARAMS_diptera.ini``; WABBIT's own tools find it by its sections too),
    said in ``notes``."""
    folder = Path(folder)
    params = folder / "PARAMS.ini"
    if params.is_file():
        return params
    found = _inis(folder, lambda s: ("Insects" in s or "Insect1" in s) and "Time" in s)
    if len(found) == 1:
        if notes is not None:
            notes.append(f"parameter file {found[0].name} (no PARAMS.ini; its [Insects], [Time])")
        return found[0]
    if not found:
        raise CFDDataError(
            f"{folder}: no PARAMS.ini, nor another .ini with the [Insects] and [Time] sections "
            "of a WABBIT or FLUSI parameter file; not a WABBIT or FLUSI run folder"
        )
    raise CFDDataError(
        f"{folder}: no PARAMS.ini, and {len(found)} .ini files have the [Insects] and [Time] "
        f"sections of a parameter file ({', '.join(p.name for p in found)}); which one the run "
        "used is not known: a folder holding that one alone (or a link to it named PARAMS.ini) "
        "is read"
    )


def _kinematics_ini(folder: Path, name: str, notes) -> Path | None:
    path = _usable(folder / name, folder, "kinematics file", notes)
    if path is not None:
        return path
    # a kinematics ini other than the one named; not a parameter file
    cands = [
        p
        for p in _inis(folder, lambda s: "kinematics" in s and "Insects" not in s)
        if p.name != name
    ]
    if len(cands) != 1:
        raise CFDDataError(
            f"{folder}: PARAMS.ini names kinematics file {name!r}, which is missing or empty, "
            f"and there is not exactly one other kinematics ini ({[p.name for p in cands]}); "
            "give the kinematics file (kinematics_file = ...)"
        )
    notes.append(
        f"PARAMS.ini names kinematics file {name!r}, which is missing or empty; used "
        f"{cands[0].name}, the only kinematics ini in the folder"
    )
    return cands[0]


def _angles_for(folder: Path, motion: str, name: str | None, override, files, notes):
    if motion == "none":
        notes.append("FlappingMotion=none: phi = 0, alpha = 45 deg, theta = 0 (WABBIT)")
        return WingAngles.none()
    if override is not None:
        path = _usable(Path(override), folder, "kinematics file", notes)
        if path is None:
            raise CFDDataError(f"{override}: the kinematics file given is missing or empty")
    elif name is None:
        notes.append(f"built-in motion {motion!r} is not reproduced; no angles")
        return None
    else:
        path = _kinematics_ini(folder, name, notes)
    files.append(str(path))
    try:
        return read_kinematics_ini(path)
    except CFDDataError as err:
        raise CFDDataError(f"{path}: not a FLUSI/WABBIT kinematics ini ({err})") from None


def _shape_geometry(path: Path, notes: list) -> WingGeometry:
    """The planform of the wing-shape ini at ``path``, with its notes (bristles left out)."""
    shape = read_wing_shape_ini(path)
    notes.extend(f"{path.name}: {n}" for n in shape.notes)
    return shape.to_geometry()


def _wing(folder: Path, setup: RunSetup, side, override, files, notes) -> WingGeometry | None:
    """The planform of the ``side`` wing: ``override`` (a wing-shape ini or an outline CSV),
    else the wing-shape ini PARAMS.ini names, else its digitised outline table
    ``<stem>_outline_digitized.csv``."""
    if override is not None:
        path = _usable(Path(override), folder, "wing file", notes)
        if path is None:
            raise CFDDataError(f"{override}: the wing file given is missing or empty")
        files.append(str(path))
        if path.suffix.lower() == ".csv":
            return read_outline_csv(path)
        try:
            return _shape_geometry(path, notes)
        except CFDDataError as err:
            raise CFDDataError(
                f"{path}: not a WABBIT wing-shape ini ({err}); give a wing-shape "
                "ini or an outline CSV"
            ) from None
    shape = setup.wing_shape_file(side)
    if shape is None:
        notes.append(f"built-in wing shape {setup.shape_of(side)!r} is not read; no planform")
        return None
    path = _usable(folder / shape, folder, "wing shape file", notes)
    if path is not None:
        files.append(str(path))
        try:
            return _shape_geometry(path, notes)
        except CFDDataError as err:
            raise CFDDataError(
                f"{path}: not a WABBIT wing-shape ini ({err}); give the planform with "
                + WING_FILE_HINT
            ) from None
    outline = folder / f"{Path(shape).stem}_outline_digitized.csv"
    if outline.is_file():
        files.append(str(outline))
        notes.append(
            f"wing shape file {shape!r} is missing or empty; planform from the "
            f"digitised outline {outline.name}"
        )
        return read_outline_csv(outline)
    notes.append(
        f"wing shape file {shape!r} is missing or empty and there is no outline table; no planform"
    )
    return None


def drop_end_spikes(hist: TimeHistory, path: Path, notes: list) -> TimeHistory:
    """Drop trailing rows that jump by more than 10 times the largest step change of the rest of
    the log in some channel (WABBIT writes such a row at ``time_max``: forces of -56 after 1.1,
    angles of 0), recording each."""
    values = np.stack(list(hist.channels.values()), 1)
    n = values.shape[0]
    end, names = n, []
    while end > 3:
        jumps = np.abs(np.diff(values[: end - 1], axis=0)).max(axis=0)
        last = np.abs(values[end - 1] - values[end - 2])
        bad = last > 10.0 * np.maximum(jumps, 1e-12 * np.abs(values[: end - 1]).max(axis=0))
        if not bad.any():
            break
        names += [k for k, b in zip(hist.channels, bad) if b and k not in names]
        end -= 1
    if end == n:
        return hist
    note = (
        f"{path.name}: dropped the last {n - end} row(s) (t >= {hist.time[end]:g}): a spike, "
        f"more than 10 times the largest step change elsewhere ({', '.join(names[:4])})"
    )
    notes.append(note)
    keep = np.arange(n) < end
    return hist._subset(keep, note)


#: FLUSI's mask colours (module_insects.f90: color_body=1, color_l=2, color_r=3): its per-part
#: log is forces_part<colour>.t
FLUSI_COLOURS = {"body": 1, "left": 2, "right": 3}


def _solver(folder: Path) -> str:
    """ "WABBIT" if the folder has a WABBIT per-wing log (forces_<side>wing.t, moments_...),
    else "FLUSI" if it has FLUSI's per-part logs forces_part<N>.t, else "WABBIT"."""
    if any(
        (folder / f"{q}_{s}wing.t").is_file()
        for q in ("forces", "moments")
        for s in ("right", "left")
    ):
        return "WABBIT"
    return "FLUSI" if any(folder.glob("forces_part[0-9].t")) else "WABBIT"


def _read_log(
    path: Path, folder: Path, params: Path, restarts, notes, layout_notes=False
) -> TimeHistory:
    """A log of the run, its repairs (and, with ``layout_notes``, how its columns were named)
    recorded in ``notes``."""
    hist = read_t_file(
        path, restarts=restarts, provenance={"run": str(folder), "params": str(params)}
    )
    keys = ("notes", "read_as", "trimmed") if layout_notes else ("read_as", "trimmed")
    notes.extend(f"{path.name}: {n}" for k in keys for n in hist.provenance.get(k, []))
    return drop_end_spikes(hist, path, notes)


def _flusi_loads(
    folder: Path,
    setup: RunSetup,
    side: str,
    kin: TimeHistory,
    restarts,
    params: Path,
    files: list,
    notes: list,
):
    """One wing's force and moment about its pivot (global frame) from FLUSI's
    ``forces_part<colour>.t``.

    Columns (drag.f90 ``cal_drag``, header from flusi.f90 ``initialize_time_series_files``):
    time, Force (3), Force_unst (3), Torque (3), Torque_unst (3), aerodynamic and inertial
    power. The force is Force + Force_unst and the moment Torque + Torque_unst, as FLUSI's own
    ``aero_power`` takes them. A wing's torque is about A = (x0, y0, z0) + x_pivot_g, with
    (x0, y0, z0) from ``[Geometry]`` and x_pivot_g the pivot's offset from the body centre
    (global frame); the pivot is p = xc_body_g + x_pivot_g, so
    M_pivot = M_A + ((x0, y0, z0) - xc_body_g) x F, xc_body_g from kinematics.t.
    """
    colour = FLUSI_COLOURS[side]
    name = f"forces_part{colour}.t"
    path = folder / name
    if not path.is_file():
        have = sorted(q.name for q in folder.glob("forces_part*.t"))
        raise CFDDataError(
            f"{folder}: no {name}; a FLUSI run folder needs {name}, the log of "
            f"the {side} wing (mask colour {colour}; the folder has "
            f"{', '.join(have) or 'no forces_part*.t'})"
        )
    files.append(str(path))
    part = _read_log(path, folder, params, restarts, notes, layout_notes=True)
    need = [c for c in _FLUSI_PART[:12] if c not in part.channels]
    if need or "P_aero" not in part.channels:
        raise CFDDataError(
            f"{path}: {len(part.channels) + 1} columns ({', '.join(part.channels)}); only the "
            "15-column forces_part<N>.t of FLUSI's drag.f90 is read (an old FLUSI's 13-column "
            "file, drag_insect.f90, has other part numbers and torques about (x0, y0, z0), not "
            "the pivot)"
        )
    if setup.moment_origin is None:
        raise CFDDataError(
            f"{params}: no [Geometry] x0, y0, z0; FLUSI takes a wing's torque about "
            "(x0, y0, z0) plus the pivot's offset from the body centre, and its default x0 "
            "differs between versions (the box centre or 0): add x0=...; y0=...; z0=...; to "
            "[Geometry] as the run used"
        )
    missing = [f"xc_body_g_{c}" for c in "xyz" if f"xc_body_g_{c}" not in kin.channels]
    if missing:
        raise CFDDataError(
            f"{folder}: kinematics.t has no {', '.join(missing)} (the body "
            "centre), needed to move FLUSI's torques to the pivot"
        )
    t = part.time
    xc_log = np.stack([kin.channel(f"xc_body_g_{c}") for c in "xyz"], -1)
    if np.ptp(xc_log, axis=0).max() == 0:
        xc = np.broadcast_to(xc_log[0], (t.size, 3))
    elif t[0] < kin.time[0] or t[-1] > kin.time[-1]:
        raise CFDDataError(
            f"{folder}: the body moves and kinematics.t (t = {kin.time[0]:g} .. "
            f"{kin.time[-1]:g}) does not cover {name} (t = {t[0]:g} .. "
            f"{t[-1]:g}); the torques cannot be moved to the pivot"
        )
    else:
        xc = np.stack([np.interp(t, kin.time, xc_log[:, j]) for j in range(3)], -1)
    F = np.stack([part.channel(f"F{c}") + part.channel(f"F{c}_unst") for c in "xyz"], -1)
    M_A = np.stack([part.channel(f"M{c}") + part.channel(f"M{c}_unst") for c in "xyz"], -1)
    shift = np.asarray(setup.moment_origin) - xc  # A - p
    M_pivot = M_A + np.cross(shift, F)
    unst = np.stack([part.channel(c) for c in _FLUSI_PART[3:6] + _FLUSI_PART[9:12]])
    layout = (
        f"FLUSI {name} (the {side} wing, mask colour {colour}; 1 body, 2 left, 3 right "
        "wing): force = Force + Force_unst (columns 2-4 + 5-7), moment = Torque + "
        "Torque_unst (columns 8-10 + 11-13), global frame, as FLUSI's aero_power sums "
        "them"
        + ("; the _unst columns are all 0 (unst_corrections = 0)" if not np.any(unst) else "")
    )
    notes.append(layout)
    d = float(np.abs(shift).max())
    where = ", ".join(f"{v:g}" for v in setup.moment_origin)
    notes.append(
        f"{name}: the torques are about [Geometry] (x0, y0, z0) = ({where}) plus the "
        "pivot's offset from the body centre; "
        + (
            "that is the body centre xc_body_g of kinematics.t, so they are about the "
            f"{side}-wing pivot"
            if d == 0
            else f"moved to the {side}-wing pivot: M_pivot = M + ((x0, y0, z0) - xc_body_g) x F"
            f" (offset up to {d:.3g} R)"
        )
    )
    prov = {**part.provenance, "layout": layout}
    kw: dict[str, Any] = {
        "frame": "global",
        "time_units": "1/f",
        "frequency": 1.0,
        "provenance": prov,
    }
    forces = TimeHistory(
        t,
        {f"F{c}": F[:, j] for j, c in enumerate("xyz")},
        {f"F{c}": "rho R^4 f^2" for c in "xyz"},
        **kw,
    )
    moments = TimeHistory(
        t,
        {f"M{c}": M_pivot[:, j] for j, c in enumerate("xyz")},
        {f"M{c}": "rho R^5 f^2" for c in "xyz"},
        **kw,
    )
    return forces, moments


def read_run(
    folder,
    kinematics_file=None,
    restarts: str = "supersede",
    wing_file=None,
    side: str | None = None,
) -> WabbitRun:
    """Read a WABBIT or FLUSI run folder (PARAMS.ini, kinematics and wing inis, ``.t`` logs).

    The solver is told by the log names: WABBIT writes ``forces_<side>wing.t`` and
    ``moments_<side>wing.t``, FLUSI one ``forces_part<colour>.t`` per part (colour 2 the left,
    3 the right wing; read by :func:`_flusi_loads`, its torques moved to the pivot). Both
    write ``kinematics.t`` with the same columns.
    The kinematics file is ``kinematics_file`` if given, else the one PARAMS.ini names
    (``FlappingMotion_*`` and ``infile``); a pointer file (one line naming another file) is
    followed; if it is missing or empty, the only other kinematics ini of the folder is used.
    The planform is ``wing_file`` (wing-shape ini or outline CSV) if given, else
    ``WingShape=from_file::X.ini``, else (X missing or empty) ``X_outline_digitized.csv``, else
    None. ``restarts`` is passed to :func:`read_t_file` (default: resolve solver restarts and
    repeated rows, the last written value kept); trailing spike rows are dropped. ``side``
    chooses the wing whose force and moment logs are read (None: the right wing, or the left
    where PARAMS.ini has only the left, ``RightWing=no``, said in the notes; a WABBIT folder without
    ``moments_<side>wing.t`` gives the forces only: ``moments`` None, said in the notes). Every
    substitution is recorded in
    ``provenance["notes"]``, the solver and the force log's layout in ``provenance["solver"]``
    and ``provenance["layout"]``.
    """
    if side not in ("right", "left", None):
        raise CFDDataError(f"side must be 'right' or 'left', got {side!r}")
    folder = Path(folder)
    if not folder.is_dir():
        raise CFDDataError(
            f"{folder}: not a folder (a WABBIT or FLUSI run folder has PARAMS.ini and the .t logs)"
        )
    found: list[str] = []
    params = params_file(folder, found)
    solver = _solver(folder)
    setup = read_params(params, solver)
    files, notes = [str(params)], found + list(setup.notes)
    if side is None:
        side = "left" if setup.left_wing and not setup.right_wing else "right"
        if side == "left":
            notes.append("PARAMS.ini: RightWing=no, LeftWing=yes; the left wing")
    right = _angles_for(
        folder, setup.motion_right, setup.kinematics_file_right, kinematics_file, files, notes
    )
    left = _angles_for(
        folder, setup.motion_left, setup.kinematics_file_left, kinematics_file, files, notes
    )
    wing = _wing(folder, setup, side, wing_file, files, notes)
    names = (
        {"forces": f"forces_{side}wing.t", "moments": f"moments_{side}wing.t"}
        if solver == "WABBIT"
        else {}
    )
    logs = {}
    for key, name in {**names, "kinematics": "kinematics.t"}.items():
        path = folder / name
        if key == "moments" and not path.is_file():
            notes.append(
                f"no {name}: the forces only; the moment and power channels ("
                + ", ".join(MOMENT_CHANNELS)
                + ") are not available"
            )
            continue
        if not path.is_file():
            other = "left" if side == "right" else "right"
            hint = (
                f"; it has {name.replace(side, other)}: for the {other} wing give --side "
                f'{other} (side = "{other}" in a configuration\'s [[case]])'
                if key == "forces" and (folder / name.replace(side, other)).is_file()
                else ""
            )
            raise CFDDataError(
                f"{folder}: no {name}; the run folder needs the solver's "
                f"{name} log"
                + (
                    f" for the {side} wing (a FLUSI folder has forces_part<N>.t instead)"
                    if key != "kinematics"
                    else ""
                )
                + hint
            )
        files.append(str(path))
        logs[key] = _read_log(path, folder, params, restarts, notes, solver == "FLUSI")
    if solver == "FLUSI":
        logs["forces"], logs["moments"] = _flusi_loads(
            folder, setup, side, logs["kinematics"], restarts, params, files, notes
        )
        layout = logs["forces"].provenance["layout"]
    else:
        layout = f"WABBIT forces_{side}wing.t (Fx, Fy, Fz)" + (
            f" and moments_{side}wing.t (Mx, My, Mz about the {side}-wing pivot, columns 1-3)"
            if "moments" in logs
            else ""
        )
        layout += ", global frame"
    attach = dict(kinematics=right if side == "right" else left, wing=wing)
    forces = replace(logs["forces"], **attach)
    moments = replace(logs["moments"], **attach) if "moments" in logs else None
    prov = {
        "folder": str(folder),
        "solver": solver,
        "layout": layout,
        "files": files,
        "notes": notes,
    }
    return WabbitRun(
        folder, setup, right, left, wing, forces, moments, logs["kinematics"], prov, side
    )


def angle_errors_deg(
    run: WabbitRun, side: str = "right", t_min: float | None = None, t_max: float | None = None
) -> dict[str, float]:
    """Largest |angle rebuilt from the ini - angle logged in kinematics.t| [deg] per angle.

    ``side`` is "right" or "left"; the comparison window is t_min <= t < t_max [1/f] (whole log
    by default).
    """
    if side not in ("right", "left"):
        raise CFDDataError(f"side must be 'right' or 'left', got {side!r}")
    angles = run.angles_right if side == "right" else run.angles_left
    if angles is None:
        raise CFDDataError(f"the {side} wing of {run.folder} has no angles to compare")
    log = run.kinematics
    t = log.time
    keep = np.ones(t.size, bool)
    if t_min is not None:
        keep &= t >= t_min
    if t_max is not None:
        keep &= t < t_max
    if not keep.any():
        raise CFDDataError(f"no kinematics.t samples in the window {t_min} .. {t_max}")
    rebuilt = angles.evaluate(t[keep])
    s = side[0]
    return {
        q: float(np.degrees(np.max(np.abs(rebuilt[j] - log[f"{q}_{s}"][keep]))))
        for j, q in enumerate(("alpha", "phi", "theta"))
    }


def wing_motion(run: WabbitRun, side: str = "right", series: dict | None = None):
    """The rigid-wing motion of one wing of ``run`` for :func:`ubet.rigid.simulate_rigid`:
    its angles (from the ini, or ``series``: {"phi", "alpha", "theta"} -> series, e.g. the
    logged angles), FLUSI's stroke-plane angle ``eta0``, the tethered body attitude
    (``yawpitchroll_0`` = yaw, pitch, roll -> FLUSI's gamma, beta, psi), its pivot and the mean
    flow ``u_mean_set`` as free stream. Lengths in R, time in 1/f."""
    from ..rigid import WingAngleMotion

    if side not in ("right", "left"):
        raise CFDDataError(f"side must be 'right' or 'left', got {side!r}")
    angles = series or (run.angles_right if side == "right" else run.angles_left)
    if angles is None:
        raise CFDDataError(f"the {side} wing of {run.folder} has no kinematics to rebuild")
    if isinstance(angles, dict):
        angles = WingAngles(angles["alpha"], angles["phi"], angles["theta"], source="series")
    if run.setup.body_motion != "tethered":
        raise CFDDataError(
            f"{run.folder}: BodyMotion={run.setup.body_motion!r}; only tethered "
            "bodies (constant attitude) are modelled"
        )
    yaw, pitch, roll = run.setup.yawpitchroll_0
    pivot = run.setup.x_pivot_r if side == "right" else run.setup.x_pivot_l
    return WingAngleMotion(
        angles.phi,
        angles.alpha,
        angles.theta,
        side=side,
        stroke_plane=run.setup.eta0,
        body_attitude=(roll, pitch, yaw),
        pivot=pivot,
        free_stream=run.setup.u_mean,
    )
