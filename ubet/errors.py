"""Exception classes and the validators that raise them.

Every error on user input is a subclass of :class:`UBETError` (itself a ``ValueError``) and says
what was wrong, what is allowed and, where it helps, how to fix it.
"""

from __future__ import annotations

import difflib
import numbers

import numpy as np

__all__ = [
    "UBETError",
    "KinematicsError",
    "GeometryError",
    "ConditionsError",
    "CoefficientError",
    "CaseFileError",
    "OutputError",
    "OutputExistsError",
    "NonFiniteError",
    "CFDDataError",
]


class UBETError(ValueError):
    """Base class of every input error raised by ubet."""


class KinematicsError(UBETError):
    """Invalid wing kinematics (Fourier series, time tables, span stations)."""


class GeometryError(UBETError):
    """Invalid wing geometry (span, chord table, outlines, feather axis)."""


class ConditionsError(UBETError):
    """Invalid flight conditions (frequency, density, centre of gravity)."""


class CoefficientError(UBETError):
    """Invalid aerodynamic model coefficient."""


class CaseFileError(UBETError):
    """A case file (TOML) that is malformed, incomplete or has unknown keys."""


class CFDDataError(UBETError):
    """Reference data (CFD or measurement) that is malformed, incomplete or inconsistent."""


class OutputError(UBETError):
    """An output path that cannot be written (under a regular file, read-only, a folder where a
    file belongs)."""


class OutputExistsError(OutputError):
    """An output file exists and overwriting was not asked for."""


class NonFiniteError(UBETError):
    """A result holds NaN or inf (the inputs overflow double precision); nothing is written."""


def real(value, name: str, error=UBETError) -> float:
    """A finite real number, or ``error`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise error(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not np.isfinite(value):
        raise error(f"{name} must be finite, got {value!r}")
    return value


def positive(value, name: str, error=UBETError) -> float:
    """A finite real number > 0, or ``error``."""
    value = real(value, name, error)
    if value <= 0:
        raise error(f"{name} must be > 0, got {value!r}")
    return value


def within(value, name: str, low: float, high: float, error=UBETError, hint: str = "") -> float:
    """A finite real number in [low, high], or ``error`` naming ``name``, the range and ``hint``
    (the plausibility bounds of case inputs: outside them the input is a typo or a unit slip)."""
    value = real(value, name, error)
    if not low <= value <= high:
        raise error(
            f"{name} = {value:g} is outside the plausible range {low:g} .. {high:g}"
            + (f"; {hint}" if hint else "")
        )
    return value


def real_array(values, name: str, error=UBETError, ndim: int = 1) -> np.ndarray:
    """A read-only float array of finite values with ``ndim`` dimensions, or ``error``."""
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{name} must be an array of real numbers, got {values!r}") from None
    if arr.ndim != ndim:
        raise error(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0].tolist()
        value = float(arr[tuple(bad)])
        raise error(f"{name} must hold finite numbers only; entry {bad} is {value:g}")
    arr.setflags(write=False)
    return arr


def check_keys(given, valid, where: str, error=CaseFileError) -> None:
    """Raise ``error`` for any key of ``given`` that is not in ``valid``, with suggestions."""
    valid = list(valid)
    for key in given:
        if key not in valid:
            hint = difflib.get_close_matches(key, valid, n=1)
            did = f" Did you mean {hint[0]!r}?" if hint else ""
            raise error(f"unknown key {key!r} in {where}.{did} Valid keys: {', '.join(valid)}")
