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
    "DELAY_FIELDS",
    "NO_TERMS",
    "is_zero",
    "lift_drag_off",
    "spline_curves",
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
#: the fields holding the weights of the spline curves (tuples), after LIFT_DRAG_FIELDS in
#: :meth:`Coefficients.lift_drag_params`
SPLINE_FIELDS = ("cl_spline", "cd_spline")
#: the delayed fraction of each term that may be delayed: ``delay_<term>`` -> ``<term>``
#: (:func:`ubet.sections.delayed_part`)
DELAY_FIELDS = {
    "delay_rotational_drag": "rotational_drag",
    "delay_added_mass_tangential": "added_mass_tangential",
    "delay_added_mass_pitch_chordwise": "added_mass_pitch_chordwise",
}
#: every force and moment term off (with one term put back: that term alone), the
#: translational force's point back on the feather axis, where its zero coefficients skip it
NO_TERMS = dict(
    cl0=0.0,
    cl1=0.0,
    cd0=0.0,
    cd1=0.0,
    **{f"c{k}_h{n}": 0.0 for k in "ld" for n in HARMONICS},
    cl_spline=(),
    cd_spline=(),
    cm_a=0.0,
    cm_b=0.0,
    c_rot=0.0,
    c_rot_omega=0.0,
    added_mass_factor=0.0,
    added_mass_pitch_factor=0.0,
    added_mass_tangential=0.0,
    added_mass_pitch_chordwise=0.0,
    rotational_drag=0.0,
    spanwise_drag=0.0,
    spanwise_outflow=0.0,
    skin_friction=0.0,
    x_velocity_translational=None,
)


@dataclass(frozen=True)
class Coefficients:
    """All coefficients of the force and moment model.

    Translational (Dickinson et al. 1999, alpha in degrees in the source):
    ``C_L = cl0 + cl1 sin(cl_rate alpha - cl_shift_deg)``,
    ``C_D = cd0 - cd1 cos(cd_rate alpha - cd_shift_deg)``; the flexible curves add
    ``sum_k cl_hk sin(k alpha)`` and ``sum_k cd_hk cos(k alpha)``, k = 2, 4, 6, 8 (a plate's
    symmetries: C_L(0) = C_L(90 deg) = 0, C_L(180 - a) = -C_L(a), C_D(180 - a) = C_D(a)).
    The spline curves add ``sum_j cl_spline[j] L_j(alpha)`` and ``sum_j cd_spline[j] D_j(alpha)``
    (:func:`spline_curves`: local cubic B-splines on n equal intervals of 0..90 deg with the
    same symmetries; ``cd_spline`` holds n + 1 weights >= 0, ``cl_spline`` n - 1; both empty:
    off).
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
    along the span (general rigid-wing path; zero spanwise flow in hover), ``spanwise_outflow``
    the coefficient of the tipward force of the root-to-tip flow a revolving wing drives
    (:func:`ubet.forces.spanwise_outflow`), ``skin_friction`` a multiple of Blasius' laminar
    skin friction on both sides of the wing (:func:`ubet.forces.skin_friction`; needs the
    fluid's kinematic viscosity). Centres of pressure
    are fractions of the chord from the
    leading edge: translational offset of Eqs. (16)-(17), rotational and added-mass forces.
    ``x_velocity_translational``: the chord point (fraction of the chord from the leading edge)
    whose velocity through the air gives the translational force's dynamic pressure and angle
    of attack, pitching included (0.75: the three-quarter chord of thin-airfoil theory,
    :func:`ubet.forces.chord_point_motion`); None the feather axis, the paper's model.

    Delays (:func:`ubet.sections.delayed_part`): a fraction ``delay_<term>`` in [0, 1] of the
    loads of the rotational drag, the tangential added mass and the chordwise added mass of
    pitching comes through a causal first-order lag of time constant ``delay_time``
    [wingbeats], the rest at once: ``(1 - a) L(t) + a lag(L)(t)``. They act only where their
    term is on (each term is 0 by default, so the paper's model has no delay). Their defaults
    are the fractions the least-squares fits of the WABBIT bumblebee and housefly runs agreed
    on at a lag of 0.03 wingbeats (VALIDATION.md section 7, "Unsteady lags"); 0 switches a
    delay off.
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
    cl_spline: tuple[float, ...] = ()
    cd_spline: tuple[float, ...] = ()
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
    spanwise_outflow: float = 0.0
    skin_friction: float = 0.0
    x_cp_translational: float = 0.1946
    x_cp_rotational: float = 0.5
    x_cp_added_mass: float = 0.5
    x_velocity_translational: float | None = None
    delay_time: float = 0.03
    delay_rotational_drag: float = 0.4
    delay_added_mass_tangential: float = 1.0
    delay_added_mass_pitch_chordwise: float = 0.7

    def __post_init__(self):
        self._check_spline()
        for f in dataclasses.fields(self):
            if f.name in SPLINE_FIELDS:
                continue
            v = getattr(self, f.name)
            if is_backend_value(v) or (
                f.name in ("c_rot", "added_mass_pitch_factor", "x_velocity_translational")
                and v is None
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
        of_chord = "a fraction of the chord from the leading edge"
        fractions = {
            **dict.fromkeys(
                (
                    "x_cp_translational",
                    "x_cp_rotational",
                    "x_cp_added_mass",
                    "x_velocity_translational",
                ),
                of_chord,
            ),
            **dict.fromkeys(DELAY_FIELDS, "the delayed fraction of its term's loads"),
        }
        for name, what in fractions.items():
            v = getattr(self, name)
            if v is not None and not is_backend_value(v) and not 0.0 <= v <= 1.0:
                raise CoefficientError(f"{name} is {what} and must lie in [0, 1]; got {v!r}")
        if is_backend_value(self.delay_time):
            raise CoefficientError(
                "delay_time must be a number (its lag is built once on the time grid); the "
                "delay fractions may be backend values"
            )
        if not 0.0 < self.delay_time <= 1.0:
            raise CoefficientError(
                "delay_time is the time constant of the delays' lag in wingbeats and must lie "
                f"in (0, 1] (the delays of the reversal forces measured 0.01-0.05); got "
                f"{self.delay_time!r}"
            )
        if not is_backend_value(self.added_mass_factor) and self.added_mass_factor < 0:
            raise CoefficientError(
                f"added_mass_factor must be >= 0 (1 is the paper's cylinder); got "
                f"{self.added_mass_factor!r}"
            )

    def _check_spline(self):
        for name in SPLINE_FIELDS:
            v = getattr(self, name)
            if is_backend_value(v) or not isinstance(v, (tuple, list, np.ndarray)):
                raise CoefficientError(
                    f"coefficient {name} must be a tuple of weights (numbers or backend "
                    f"scalars), got {type(v).__name__}"
                )
            w = tuple(
                x if is_backend_value(x) else real(x, f"coefficient {name}", CoefficientError)
                for x in v
            )
            for j, x in enumerate(w):
                if is_backend_value(x):
                    continue
                if abs(x) > MAX_MAGNITUDE:
                    raise CoefficientError(
                        f"coefficient {name} has a weight {x:g} beyond +-{MAX_MAGNITUDE:g}"
                    )
                if name == "cd_spline" and x < 0:
                    raise CoefficientError(
                        f"coefficient cd_spline[{j}] = {x:g} is negative; the spline C_D takes "
                        "weights >= 0 (its basis functions are >= 0, so such weights keep "
                        "C_D >= 0 at every angle)"
                    )
            object.__setattr__(self, name, w)
        n_l, n_d = len(self.cl_spline), len(self.cd_spline)
        if (n_l or n_d) and (n_d < 3 or n_l != n_d - 2):
            raise CoefficientError(
                "the spline curves on n intervals take n + 1 >= 3 weights of C_D (cd_spline) "
                f"and n - 1 of C_L (cl_spline); got {n_d} and {n_l}"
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
        """The arguments of :func:`lift_drag` after alpha: the fields of
        :data:`LIFT_DRAG_FIELDS`, then the spline weights (``cl_spline``, then ``cd_spline``)."""
        return (
            *(getattr(self, name) for name in LIFT_DRAG_FIELDS),
            *self.cl_spline,
            *self.cd_spline,
        )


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
    :data:`LIFT_DRAG_FIELDS`; omitted or exactly 0.0 harmonics, and exactly 0.0 ``cl1`` or
    ``cd1``, cost nothing), plus the spline
    curves when 2n further weights follow (n - 1 of C_L, n + 1 of C_D:
    :meth:`Coefficients.lift_drag_params`, :func:`spline_curves`).

    ``alpha`` is the effective angle of attack [rad] (the source's sines take degrees: the rate
    multiplies alpha in either unit, the shift converts). ``derivatives`` False: the
    derivatives are not computed and returned as None (C_L, C_D unchanged).
    """
    zero = 0.0 * alpha
    cl, cd, dcl, dcd = cl0 + zero, cd0 + zero, zero, zero
    if not is_zero(cl1):  # exactly 0.0 (e.g. a unit response of another term): no sine
        arg_l = cl_rate * alpha - cl_shift_deg * DEG
        cl = cl + cl1 * xp.sin(arg_l)
        if derivatives:
            dcl = (cl1 * cl_rate) * xp.cos(arg_l)
    if not is_zero(cd1):
        arg_d = cd_rate * alpha - cd_shift_deg * DEG
        cd = cd - cd1 * xp.cos(arg_d)
        if derivatives:
            dcd = (cd1 * cd_rate) * xp.sin(arg_d)
    if not derivatives:
        dcl = dcd = None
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
    spline = harmonics[2 * n :]
    if spline:
        if len(spline) % 2:
            raise CoefficientError(
                f"lift_drag takes 2n spline weights (n - 1 of C_L, n + 1 of C_D); got {len(spline)}"
            )
        m = len(spline) // 2
        scl, scd, sdcl, sdcd = spline_curves(
            alpha, spline[: m - 1], spline[m - 1 :], xp=xp, derivatives=derivatives
        )
        cl, cd = cl + scl, cd + scd
        if derivatives:
            dcl, dcd = dcl + sdcl, dcd + sdcd
    return cl, cd, dcl, dcd


def _cubic_bspline(x, xp):
    """The centred cardinal cubic B-spline of unit knot spacing and its derivative d/dx."""
    ax = xp.abs(x)
    a, b = xp.clip(2.0 - ax, 0.0, 2.0), xp.clip(1.0 - ax, 0.0, 1.0)
    return (a * a * a - 4.0 * (b * b * b)) / 6.0, xp.sign(x) * (4.0 * (b * b) - a * a) / 2.0


def spline_images(n):
    """Per knot j = 0..n of the spline curves (centre j h, h = 90 deg / n): the images of the
    centre under the plate's symmetries that reach the fundamental range 0..90 deg, as
    ``(position [rad], sign of the C_L image)``. Reflection about 0 or 90 deg flips C_L and
    keeps C_D."""
    h = 0.5 * np.pi / n
    out = []
    for j in range(n + 1):
        c = j * h
        images = {round(c / h): 1.0, round(-c / h): -1.0, round((np.pi - c) / h): -1.0}
        if j == 0 or j == n:  # on a symmetry axis: the image coincides with the centre
            images = {j: 1.0}
        out.append(
            [(i * h, sgn) for i, sgn in images.items() if -2 * h < i * h < 0.5 * np.pi + 2 * h]
        )
    return out


def spline_curves(alpha, cl_weights, cd_weights, xp, derivatives=False):
    """The spline curves: C_L, C_D [-] (and d/d alpha [1/rad], else None) at angles ``alpha``
    [rad] of the weights ``cl_weights`` (n - 1) and ``cd_weights`` (n + 1), n >= 2 intervals.

    Basis: cubic B-splines centred on the knots j h, h = 90 deg / n, each summed over its images
    under the plate's symmetries (C_L odd about 0 and 90 deg, C_D even about both, period 180
    deg), so every weight vector gives C_L(0) = C_L(90 deg) = 0, C_L(-a) = -C_L(a),
    C_L(180 - a) = -C_L(a), C_D(-a) = C_D(a), C_D(180 - a) = C_D(a), curves twice continuously
    differentiable in alpha. The C_D basis functions are >= 0, so C_D >= 0 everywhere for
    weights >= 0; each function is nonzero only within 2h of its knot (local: data at some
    angles leave the weights of the others to their prior). C_L has no functions at the knots
    0 and 90 deg (their odd images cancel). Weights may be floats, arrays broadcasting against
    alpha (draws) or backend scalars; exactly 0.0 weights cost nothing.
    """
    n = len(cd_weights) - 1
    if n < 2 or len(cl_weights) != n - 1:
        raise CoefficientError(
            f"the spline curves on n >= 2 intervals take n + 1 weights of C_D and n - 1 of C_L; "
            f"got {len(cd_weights)} and {len(cl_weights)}"
        )
    h = 0.5 * np.pi / n
    # fold alpha onto u in [0, 90 deg]: period 180 deg, then the reflection about 90 deg
    t = alpha - np.pi * xp.floor(alpha * (1.0 / np.pi))
    upper = t > 0.5 * np.pi
    u = xp.where(upper, np.pi - t, t)
    s = xp.where(upper, -1.0, 1.0)
    images = spline_images(n)
    cl = cd = dcl = dcd = 0.0 * u
    for j, (wl, wd) in enumerate(zip((0.0, *cl_weights, 0.0), cd_weights)):
        if is_zero(wl) and is_zero(wd):
            continue
        fl = fd = gl = gd = 0.0
        for c, sgn in images[j]:
            b, db = _cubic_bspline((u - c) * (1.0 / h), xp)
            fd, gd = fd + b, gd + db
            fl, gl = fl + sgn * b, gl + sgn * db
        if not is_zero(wl):
            cl = cl + wl * (s * fl)
            if derivatives:
                dcl = dcl + wl * gl * (1.0 / h)  # d(s f(u))/d alpha = s^2 f'(u)
        if not is_zero(wd):
            cd = cd + wd * fd
            if derivatives:
                dcd = dcd + wd * (s * gd) * (1.0 / h)
    if not derivatives:
        dcl = dcd = None
    return cl, cd, dcl, dcd


def is_zero(v):
    """A coefficient that is exactly 0.0 (not a backend variable): its term can be skipped."""
    return isinstance(v, (int, float)) and v == 0.0


def lift_drag_off(co: Coefficients) -> bool:
    """C_L and C_D exactly 0 at every angle: every amplitude of :func:`lift_drag` is exactly
    0.0 (e.g. the unit response of another term), so the translational force can be skipped."""
    harmonics = (getattr(co, f) for f in LIFT_DRAG_FIELDS if f[2:4] == "_h")
    amplitudes = (co.cl0, co.cl1, co.cd0, co.cd1, *harmonics, *co.cl_spline, *co.cd_spline)
    return all(is_zero(v) for v in amplitudes)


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
