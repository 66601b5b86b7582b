"""Model coefficients of UBET with the paper's values as defaults, and the coefficient curves.

Every constant of the force model is a field of :class:`Coefficients`, so that calibration can
make any of them a random variable: a field may hold a PyTensor scalar instead of a float, and
the curves below then build a graph (they are written against the :mod:`ubet.backend` shim).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .backend import is_backend_value
from .errors import CoefficientError, real

__all__ = [
    "Coefficients",
    "lift_drag",
    "pitching_coefficient",
    "rotational_coefficient",
    "LIFT_DRAG_FIELDS",
    "is_zero",
]

DEG = np.pi / 180.0
#: the largest magnitude a numeric coefficient may have (a plausibility bound: beyond it the
#: forces overflow double precision)
MAX_MAGNITUDE = 1e6

#: Fields of :class:`Coefficients` that define C_L(alpha) and C_D(alpha), in call order.
LIFT_DRAG_FIELDS = (
    "cl0",
    "cl1",
    "cl_rate",
    "cl_shift_deg",
    "cd0",
    "cd1",
    "cd_rate",
    "cd_shift_deg",
    "cl_h2",
    "cl_h4",
    "cl_h6",
    "cl_h8",
    "cd_h2",
    "cd_h4",
    "cd_h6",
    "cd_h8",
)
#: the harmonics of the flexible curves: sin(k alpha) in C_L, cos(k alpha) in C_D
HARMONICS = (2, 4, 6, 8)


@dataclass(frozen=True)
class Coefficients:
    """All coefficients of the force and moment model.

    Translational (Dickinson et al. 1999, alpha in degrees in the source):
    ``C_L = cl0 + cl1 sin(cl_rate alpha - cl_shift_deg)``,
    ``C_D = cd0 - cd1 cos(cd_rate alpha - cd_shift_deg)``; the flexible curves add
    ``sum_k cl_hk sin(k alpha)`` and ``sum_k cd_hk cos(k alpha)``, k = 2, 4, 6, 8 (a plate's
    symmetries: C_L(0) = C_L(90 deg) = 0, C_L(180 - a) = -C_L(a), C_D(180 - a) = C_D(a)).
    Pitching moment about 0.195c (Han et al., Eq. 15): ``C_M = cm_a sin(t) cos(t) - cm_b sin(t)``.
    ``c_rot``: rotational coefficient of Eq. (10); ``None`` means Eq. (12),
    ``pi (0.75 - x_f / c)`` per span element; ``c_rot_scale`` multiplies either (the calibrated
    factor on Eq. 12); ``c_rot_omega`` adds ``c_rot_omega * omega_hat`` with the rotation rate
    omega_hat = |theta_r'| c_bar / U_t of Eq. (11) (0: the paper's constant).
    ``added_mass_factor`` multiplies the cylinder added mass ``pi/4 rho c^2`` of Eq. (6). The
    general terms (all off or equal to the paper's by default): ``added_mass_pitch_factor``
    multiplies the added mass of the angular acceleration separately (None:
    ``added_mass_factor``, the paper's single term),
    ``added_mass_tangential`` a chordwise added-mass force from the feather axis' chordwise
    acceleration, ``added_mass_pitch_chordwise`` the chordwise added-mass force of the pitching
    wing (Kirchhoff's -omega x P, :func:`ubet.forces.added_mass_pitch_chordwise`; 1 is
    potential flow), ``rotational_drag`` the rotational
    drag coefficient C_rd (Cai et al. 2021), ``spanwise_drag`` the drag coefficient of the flow
    along the span (general rigid-wing path; zero spanwise flow in hover). Centres of pressure
    are fractions of the chord from the
    leading edge: translational offset of Eqs. (16)-(17), rotational and added-mass forces.
    """

    cl0: float = 0.225
    cl1: float = 1.58
    cl_rate: float = 2.13
    cl_shift_deg: float = 7.20
    cd0: float = 1.92
    cd1: float = 1.55
    cd_rate: float = 2.04
    cd_shift_deg: float = 9.82
    cl_h2: float = 0.0
    cl_h4: float = 0.0
    cl_h6: float = 0.0
    cl_h8: float = 0.0
    cd_h2: float = 0.0
    cd_h4: float = 0.0
    cd_h6: float = 0.0
    cd_h8: float = 0.0
    cm_a: float = 1.451
    cm_b: float = 1.256
    c_rot: float | None = None
    c_rot_scale: float = 1.0
    c_rot_omega: float = 0.0
    added_mass_factor: float = 1.0
    added_mass_pitch_factor: float | None = None
    added_mass_tangential: float = 0.0
    added_mass_pitch_chordwise: float = 0.0
    rotational_drag: float = 0.0
    spanwise_drag: float = 0.0
    x_cp_translational: float = 0.1946
    x_cp_rotational: float = 0.5
    x_cp_added_mass: float = 0.5

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if is_backend_value(v) or (
                f.name in ("c_rot", "added_mass_pitch_factor") and v is None
            ):
                continue
            v = real(v, f"coefficient {f.name}", CoefficientError)
            if abs(v) > MAX_MAGNITUDE:
                raise CoefficientError(
                    f"coefficient {f.name} = {v:g} is beyond +-"
                    f"{MAX_MAGNITUDE:g}; no force coefficient is that large "
                    "(the paper's are of order 1)"
                )
            object.__setattr__(self, f.name, v)
        for name in ("x_cp_translational", "x_cp_rotational", "x_cp_added_mass"):
            v = getattr(self, name)
            if not is_backend_value(v) and not 0.0 <= v <= 1.0:
                raise CoefficientError(
                    f"{name} is a fraction of the chord from the leading edge and must lie in "
                    f"[0, 1]; got {v!r}"
                )
        if not is_backend_value(self.added_mass_factor) and self.added_mass_factor < 0:
            raise CoefficientError(
                f"added_mass_factor must be >= 0 (1 is the paper's cylinder); got "
                f"{self.added_mass_factor!r}"
            )

    @classmethod
    def names(cls):
        return [f.name for f in dataclasses.fields(cls)]

    def replace(self, **changes) -> Coefficients:
        """A copy with some fields changed (unknown names are an error listing the valid ones)."""
        from .errors import check_keys

        check_keys(changes, self.names(), "coefficients", CoefficientError)
        return dataclasses.replace(self, **changes)

    def lift_drag_params(self):
        return tuple(getattr(self, name) for name in LIFT_DRAG_FIELDS)


def lift_drag(
    alpha,
    cl0,
    cl1,
    cl_rate,
    cl_shift_deg,
    cd0,
    cd1,
    cd_rate,
    cd_shift_deg,
    *harmonics,
    xp,
    derivatives=True,
):
    """C_L, C_D [-] and their derivatives d/d alpha [1/rad]: Dickinson et al. (1999) plus the
    harmonics of the flexible curves (``cl_h2 .. cl_h8, cd_h2 .. cd_h8`` in the order of
    :data:`LIFT_DRAG_FIELDS`; omitted or exactly 0.0 harmonics cost nothing).

    ``alpha`` is the effective angle of attack [rad] (the source's sines take degrees: the rate
    multiplies alpha in either unit, the shift converts). ``derivatives`` False: the
    derivatives are not computed and returned as None (C_L, C_D unchanged).
    """
    arg_l = cl_rate * alpha - cl_shift_deg * DEG
    arg_d = cd_rate * alpha - cd_shift_deg * DEG
    cl = cl0 + cl1 * xp.sin(arg_l)
    cd = cd0 - cd1 * xp.cos(arg_d)
    dcl = dcd = None
    if derivatives:
        dcl, dcd = cl1 * cl_rate * xp.cos(arg_l), cd1 * cd_rate * xp.sin(arg_d)
    n = len(HARMONICS)
    for k, h in zip(HARMONICS, harmonics[:n]):
        if not is_zero(h):
            cl = cl + h * xp.sin(k * alpha)
            if derivatives:
                dcl = dcl + (h * k) * xp.cos(k * alpha)
    for k, h in zip(HARMONICS, harmonics[n:]):
        if not is_zero(h):
            cd = cd + h * xp.cos(k * alpha)
            if derivatives:
                dcd = dcd - (h * k) * xp.sin(k * alpha)
    return cl, cd, dcl, dcd


def is_zero(v):
    """A coefficient that is exactly 0.0 (not a backend variable): its term can be skipped."""
    return isinstance(v, (int, float)) and v == 0.0


def pitching_coefficient(sin_theta, cos_theta, co: Coefficients):
    """Eq. (15): C_M,0.195c = cm_a sin(theta) cos(theta) - cm_b sin(theta) [-], positive
    nose-up, theta the geometric angle of attack (given by its sine and cosine)."""
    return (co.cm_a * cos_theta - co.cm_b) * sin_theta


def rotational_coefficient(chord, x_f, co: Coefficients):
    """Eq. (12): c_rot = pi (0.75 - x_f / c) [-] per element, unless ``co.c_rot`` is set; times
    ``co.c_rot_scale``."""
    return co.c_rot_scale * _rotational_base(chord, x_f, co)


def _rotational_base(chord, x_f, co):
    if co.c_rot is None:
        # elements of a root cut-out have c = 0 and no rotational force whatever c_rot is
        from .backend import namespace

        xp = namespace(chord, x_f)
        has = chord > 0
        return np.pi * (0.75 - xp.where(has, x_f / xp.where(has, chord, 1.0), 0.0 * chord))
    return co.c_rot
