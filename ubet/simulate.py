"""The paper's hover case: its conditions and resolution, and the labelled result of one wingbeat.

The kinematics are the special case of a rigid-wing motion (:func:`ubet.frames.hover_rotation`)
and run on the one motion path (:mod:`ubet.sections`): :func:`wing_loads` is the whole model on
any backend (NumPy, torch or PyTensor); :func:`simulate` runs it on NumPy or torch and returns
an ``xarray.Dataset`` of one wingbeat.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from .coefficients import Coefficients
from .errors import ConditionsError, UBETError, positive, within
from .frames import (
    geometric_aoa,
    hover_rotation,
    lift_drag_feather,
    moment_about,
    normalise,
    reference_velocity,
    require_flapping,
    reversal_weight,
    stroke_sign,
)
from .geometry import SpanElements, WingGeometry
from .kinematics import Kinematics, KinematicState
from .sections import (
    COMPONENTS,
    hover_twist,
    motion_loads,
    periodic_lag,
    section_kinematics,
    section_loads,
)

__all__ = [
    "HoverSections",
    "prepare_hover",
    "HoverBatch",
    "prepare_hover_batch",
    "hover_channels",
    "Conditions",
    "Case",
    "Discretisation",
    "wing_loads",
    "simulate",
    "COMPONENTS",
    "section_loads",
]


#: plausibility bounds of the conditions (outside them a value is a typo or a unit slip, and
#: the forces, which grow as f^2, overflow or vanish)
FREQUENCY_RANGE = (1e-3, 1e5)  # [Hz]
DENSITY_RANGE = (1e-6, 1e5)  # [kg/m^3]
#: the resolution: at least 8 time steps per wingbeat, and a memory cap on n_time x n_span
#: (the forward model holds a few dozen float64 arrays of n_span x n_time: measured 200 bytes
#: per element-step on NumPy, 550 on torch)
MIN_TIME_STEPS = 8
MAX_ELEMENT_STEPS = 5e7
BYTES_PER_ELEMENT_STEP = 600


#: kinematic viscosity of air at 20 C and sea level [m^2/s] (for the skin friction)
AIR_VISCOSITY = 1.5e-5


@dataclass(frozen=True)
class Conditions:
    """Flight conditions: flapping frequency f [Hz], air density rho [kg/m^3], the centre of
    gravity in the body's longitudinal plane (y backward, z up from the wing pivot) [m] and
    the fluid's kinematic viscosity nu [m^2/s] (None: not given; only the skin friction,
    ``Coefficients.skin_friction``, needs it)."""

    frequency: float
    density: float = 1.225
    cg_y: float = 0.0
    cg_z: float = 0.0
    viscosity: float | None = None

    def __post_init__(self):
        f = positive(self.frequency, "flapping frequency f [Hz]", ConditionsError)
        object.__setattr__(
            self,
            "frequency",
            within(
                f,
                "flapping frequency f [Hz]",
                *FREQUENCY_RANGE,
                ConditionsError,
                "insects beat at 5 .. 1000 Hz, robotic wings in oil at 0.1 Hz, non-dimensional "
                "runs at 1",
            ),
        )
        rho = positive(self.density, "air density rho [kg/m^3]", ConditionsError)
        object.__setattr__(
            self,
            "density",
            within(
                rho,
                "air density rho [kg/m^3]",
                *DENSITY_RANGE,
                ConditionsError,
                "air is 1.225, water 1000, non-dimensional runs 1",
            ),
        )
        for name in ("cg_y", "cg_z"):
            object.__setattr__(
                self,
                name,
                within(
                    getattr(self, name), f"centre of gravity {name} [m]", -1e3, 1e3, ConditionsError
                ),
            )
        if self.viscosity is not None:
            nu = positive(self.viscosity, "kinematic viscosity nu [m^2/s]", ConditionsError)
            object.__setattr__(self, "viscosity", nu)


@dataclass(frozen=True)
class Discretisation:
    """Time steps per wingbeat and span elements (midpoint rule in both)."""

    n_time: int = 1000
    n_span: int = 100

    def __post_init__(self):
        for name, low in (("n_time", MIN_TIME_STEPS), ("n_span", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise UBETError(
                    f"{name} must be a whole number >= {low}, got {v!r}"
                    + (" (fewer time steps cannot resolve a wingbeat)" if name == "n_time" else "")
                )
        steps = int(self.n_time) * int(self.n_span)
        if steps > MAX_ELEMENT_STEPS:
            raise UBETError(
                f"n_time x n_span = {self.n_time} x {self.n_span} = {steps:.3g} element-steps "
                f"would need about {steps * BYTES_PER_ELEMENT_STEP / 2**30:.3g} GiB of memory; "
                f"at most {MAX_ELEMENT_STEPS:.0e} are allowed (about "
                f"{MAX_ELEMENT_STEPS * BYTES_PER_ELEMENT_STEP / 2**30:.0f} GiB); lower n_time or "
                "n_span (the defaults 1000 x 100 suffice for cycle means)"
            )


@dataclass(frozen=True)
class Case:
    """Everything one simulation needs."""

    kinematics: Kinematics
    wing: WingGeometry
    conditions: Conditions
    coefficients: Coefficients = field(default_factory=Coefficients)
    discretisation: Discretisation = field(default_factory=Discretisation)
    name: str = "case"
    induced_velocity: bool = True


def wing_loads(
    state: KinematicState,
    el: SpanElements,
    flapping_amplitude,
    rho,
    co: Coefficients,
    induced_velocity: bool = True,
    sk=None,
    total_only: bool = False,
    viscosity=None,
):
    """The paper's hover kinematics ``state`` on the one motion path: the rotation of
    :func:`ubet.frames.hover_rotation` with the rotation angle theta_r as twist
    (:func:`ubet.sections.hover_twist`) through :func:`ubet.sections.motion_loads`, on any
    backend (NumPy, torch or PyTensor arrays and coefficients).

    Returns ``{component: loads}`` with span-integrated ``F_zeta``, ``F_eta`` [N] (wing frame),
    ``M_xi`` [N m] about the feather axis, ``F_body`` and ``M_pivot`` (body-frame triples, the
    moment about the pivot) and the aerodynamic power ``P`` [W], each over time (n_time,).
    ``sk``: this state's section kinematics where already computed (:class:`HoverSections`).
    Many cases at once (:class:`HoverBatch`): the arrays with a leading axis of cases, as in
    :mod:`ubet.sections` (``psi`` (n_cases, 1, n_t), ``theta_r`` (n_cases, n_span, n_t),
    ``flapping_amplitude`` and ``rho`` (n_cases, 1, 1)), and the loads (n_cases, n_time).
    ``total_only``: only the total, ``{"total": loads}`` (:func:`ubet.sections.motion_loads`);
    ``viscosity`` [m^2/s] for the skin friction (None: not known).
    """
    M, dM, ddM = hover_rotation(state.psi, state.dpsi, state.ddpsi)
    loads, _ = motion_loads(
        M,
        dM,
        ddM,
        el,
        el.r[..., -1:, None] + 0.5 * el.dr,  # R: (1, 1), or (n_motions, 1, 1)
        (0.0, 0.0, 0.0),
        hover_twist(state),
        flapping_amplitude,
        rho,
        co,
        induced_velocity,
        sk=sk,
        total_only=total_only,
        viscosity=viscosity,
        # the hover state is one wingbeat of evenly spaced samples (t = i / (n_t f))
        lag=lambda tau: periodic_lag(state.psi.shape[-1], tau),
    )
    out = {}
    for name in loads:
        f_zeta, _, f_eta = loads[name]["F_wing"]
        out[name] = {
            "F_zeta": f_zeta,
            "F_eta": f_eta,
            "M_xi": loads[name]["M_xi"],
            "F_body": loads[name]["F"],
            "M_pivot": loads[name]["M"],
            "P": loads[name]["P"],
        }
    return out


@dataclass(frozen=True)
class HoverSections:
    """What :func:`simulate` computes of a hover case before the coefficients enter (NumPy):
    the times, span elements, kinematic state, stroke sign, flapping amplitude and section
    kinematics, for many coefficient sets on one case (``simulate(case, sections=...)``, e.g.
    a calibration's unit responses). Made by :func:`prepare_hover`."""

    kinematics: Kinematics
    wing: WingGeometry
    frequency: float
    discretisation: Discretisation
    t: np.ndarray
    el: SpanElements
    state: KinematicState
    stroke: np.ndarray
    psi_f: float
    sk: dict


def _hover_state(case: Case):
    """Times, span elements, kinematic state, stroke sign and flapping amplitude of ``case``."""
    kin, wing, f = case.kinematics, case.wing, case.conditions.frequency
    n_t, n_s = case.discretisation.n_time, case.discretisation.n_span
    t = np.arange(n_t) / (n_t * f)
    el = wing.elements(n_s)
    state = kin.evaluate(t, f, el.r / wing.span)
    stroke = stroke_sign(state.dpsi, state.ddpsi)
    return t, el, state, stroke, require_flapping(kin.flapping_amplitude(f))


def prepare_hover(case: Case) -> HoverSections:
    """The kinematics of ``case`` once (:class:`HoverSections`)."""
    t, el, state, stroke, psi_f = _hover_state(case)
    sk = _hover_sections(state, el)
    # read-only: the Datasets made from these share their arrays, and every run reads them
    for a in (t, stroke, *(getattr(state, f.name) for f in dataclasses.fields(state))):
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    return HoverSections(
        case.kinematics,
        case.wing,
        case.conditions.frequency,
        case.discretisation,
        t,
        el,
        state,
        stroke,
        psi_f,
        sk,
    )


def _hover_sections(state: KinematicState, el: SpanElements) -> dict:
    """The section kinematics of the paper's kinematics (one case, or many stacked)."""
    M, dM, ddM = hover_rotation(state.psi, state.dpsi, state.ddpsi)
    return section_kinematics(
        M, dM, ddM, el.r, el.chord, el.x_f, (0.0, 0.0, 0.0), hover_twist(state)
    )


def _per_case(cases, part, value):
    """``value(case.<part>)`` for each case as an (n_cases, 1) array, computed once per distinct
    ``part`` object (a sweep's points share the base case's wing unless they change it)."""
    memo: dict = {}
    out = []
    for c in cases:
        obj = getattr(c, part)
        if id(obj) not in memo:
            memo[id(obj)] = value(obj)
        out.append(memo[id(obj)])
    return np.asarray(out, dtype=float)[:, None]


@dataclass(frozen=True, eq=False)
class HoverBatch:
    """Many hover cases of one discretisation, stacked on a leading axis of cases as in
    :mod:`ubet.sections`, with their kinematics computed once (:func:`prepare_hover_batch`):
    each case's times, span elements, kinematic state, stroke sign and flapping amplitude from
    the same function as :func:`simulate` (``_hover_state``), and the section kinematics of all
    in one vectorised call. :meth:`channels` runs the forward model of :func:`simulate` on all
    of them at once (:func:`wing_loads`, :func:`hover_channels`); each case's values are those
    of its own :func:`simulate` (to rounding: tested to 1e-12)."""

    cases: tuple
    el: SpanElements  # r, chord, x_f (n_cases, n_span); dr (n_cases, 1, 1)
    state: KinematicState  # psi and rates (n_cases, 1, n_t); theta_r... (n_cases, n_span, n_t)
    stroke: np.ndarray  # (n_cases, n_t)
    psi_f: np.ndarray  # (n_cases, 1, 1)
    sk: dict
    numbers: dict  # (n_cases, 1): density, frequency, area, mean_chord, r2, cg_y, cg_z
    viscosity: np.ndarray | None = None  # (n_cases, 1, 1); None where a case gives none

    def channels(
        self,
        coefficients: Coefficients | None = None,
        induced_velocity=None,
        engine="numpy",
        total_only=False,
    ) -> dict:
        """:func:`hover_channels` of every case, arrays (component, n_cases, n_time).
        ``coefficients`` and ``induced_velocity`` default to the cases' (which
        :func:`prepare_hover_batch` checked are the same for all); ``engine`` as in
        :func:`simulate` (NumPy reuses the prepared section kinematics); ``total_only``: the
        total alone (a component axis of length 1)."""
        first = self.cases[0]
        co = first.coefficients if coefficients is None else coefficients
        iv = first.induced_velocity if induced_velocity is None else induced_velocity
        n = self.numbers
        rho, f, r2 = n["density"], n["frequency"], n["r2"]
        loads = loads_numpy(
            self.state,
            self.el,
            self.psi_f,
            rho[:, :, None],
            co,
            engine,
            iv,
            sk=self.sk,
            total_only=total_only,
            viscosity=self.viscosity,
        )
        U = reference_velocity(self.psi_f[:, :, 0], r2, f)
        cg = (n["cg_y"], n["cg_z"])
        dpsi = self.state.dpsi[:, 0, :]
        return hover_channels(loads, dpsi, self.stroke, rho, U, n["area"], n["mean_chord"], cg)

    def cycle_means(
        self, channels, coefficients=None, induced_velocity=None, engine="numpy"
    ) -> dict:
        """``{channel: (n_cases,)}``: the cycle means of the totals of :meth:`channels`."""
        ch = self.channels(coefficients, induced_velocity, engine, total_only=True)
        return {k: ch[k][0].mean(axis=-1) for k in channels}


def prepare_hover_batch(cases) -> HoverBatch:
    """The kinematics of many hover cases at once (:class:`HoverBatch`); they must share the
    discretisation, coefficients and induced-velocity switch."""
    cases = tuple(cases)
    if not cases:
        raise UBETError("a batch of hover cases needs at least one case")
    first = cases[0]
    for c in cases[1:]:
        if (
            c.discretisation != first.discretisation
            or c.coefficients != first.coefficients
            or c.induced_velocity != first.induced_velocity
        ):
            raise UBETError(
                f"case {c.name!r} differs from {first.name!r} in its discretisation, "
                "coefficients or induced_velocity; a batch needs them equal"
            )
    parts = [_hover_state(c) for c in cases]

    def stacked(values):
        a = np.stack(values)
        return a[:, None, :] if a.ndim == 2 else a  # over time: (n_cases, 1, n_t)

    state = KinematicState(
        **{
            f.name: stacked([getattr(p[2], f.name) for p in parts])
            for f in dataclasses.fields(KinematicState)
        }
    )
    el = SpanElements(
        r=np.stack([p[1].r for p in parts]),
        dr=np.array([p[1].dr for p in parts])[:, None, None],
        chord=np.stack([p[1].chord for p in parts]),
        x_f=np.stack([p[1].x_f for p in parts]),
    )
    stroke = np.stack([p[3] for p in parts])
    psi_f = np.array([p[4] for p in parts], dtype=float)[:, None, None]
    numbers = {
        k: _per_case(cases, "conditions", lambda c, k=k: getattr(c, k))
        for k in ("density", "frequency", "cg_y", "cg_z")
    }
    numbers.update(
        {
            k: _per_case(cases, "wing", lambda w, k=k: getattr(w, k))
            for k in ("area", "mean_chord", "r2")
        }
    )
    viscosity = per_case_viscosity([c.conditions.viscosity for c in cases])
    return HoverBatch(
        cases, el, state, stroke, psi_f, _hover_sections(state, el), numbers, viscosity
    )


def per_case_viscosity(viscosities):
    """A batch's kinematic viscosities as an (n_cases, 1, 1) array; None where one case gives
    none (the skin friction then refuses the batch)."""
    if any(nu is None for nu in viscosities):
        return None
    return np.array(viscosities, dtype=float)[:, None, None]


def _check_sections(sections: HoverSections, case: Case):
    same = (
        sections.kinematics is case.kinematics
        and sections.wing is case.wing
        and sections.frequency == case.conditions.frequency
        and sections.discretisation == case.discretisation
    )
    if not same:
        raise UBETError(
            f"case {case.name!r}: the prepared sections are of another case (kinematics, wing, "
            "frequency or discretisation differ); prepare them from this case (prepare_hover)"
        )


def _engine(engine: str) -> str:
    if engine not in ("auto", "numpy", "torch"):
        raise UBETError(f"engine must be 'auto', 'numpy' or 'torch', got {engine!r}")
    if engine == "numpy":
        return engine
    try:
        import torch  # noqa: F401
    except ImportError:
        if engine == "torch":
            raise UBETError(
                "engine='torch' needs torch installed (pip install torch==2.13.0)"
            ) from None
        return "numpy"
    return "torch"


def _on_torch(state: KinematicState, el: SpanElements):
    """The same arrays as float64 torch tensors (the forward model is ~10x faster there, because
    torch's vectorised sin/cos are; results agree with NumPy to rounding)."""
    import torch

    def t(a):
        return torch.from_numpy(np.ascontiguousarray(a, dtype=float))

    state = dataclasses.replace(
        state, **{f.name: t(getattr(state, f.name)) for f in dataclasses.fields(state)}
    )
    dr = t(el.dr) if isinstance(el.dr, np.ndarray) else el.dr  # a batch's (n_cases, 1, 1)
    el = SpanElements(r=t(el.r), dr=dr, chord=t(el.chord), x_f=t(el.x_f))
    return state, el


def loads_numpy(
    state,
    el,
    psi_f,
    rho,
    co,
    engine="auto",
    induced_velocity=True,
    sk=None,
    total_only=False,
    viscosity=None,
):
    """:func:`wing_loads` with NumPy inputs and outputs, computed on ``engine`` (``sk``, the
    section kinematics where already computed, serves NumPy only)."""
    if _engine(engine) == "numpy":
        return wing_loads(
            state, el, psi_f, rho, co, induced_velocity, sk, total_only, viscosity=viscosity
        )
    import torch

    def scalar(v):  # a batch's per-case numbers (n_cases, 1, 1) as tensors
        return torch.from_numpy(np.asarray(v, dtype=float)) if isinstance(v, np.ndarray) else v

    with torch.no_grad():
        out = wing_loads(
            *_on_torch(state, el),
            scalar(psi_f),
            scalar(rho),
            co,
            induced_velocity,
            total_only=total_only,
            viscosity=scalar(viscosity),
        )
    return {
        k: {
            n: tuple(x.numpy() for x in v) if isinstance(v, tuple) else v.numpy()
            for n, v in vals.items()
        }
        for k, vals in out.items()
    }


def hover_channels(loads, dpsi, stroke, rho, U, area, mean_chord, cg) -> dict:
    """The channels of :func:`simulate` from the loads of :func:`wing_loads`, as arrays
    (component, ..., n_time) with the total first (only the total where ``loads`` has only
    it, ``total_only``): wing-frame ``F_zeta``, ``F_eta``, ``M_xi``;
    ``L``, ``D``, ``M_f`` (Eqs. 18-20); body-frame ``X``, ``Y``, ``Z``; ``M`` about the CG at
    (y, z) = ``cg``; and ``L_plus``, ``D_plus``, ``Y_plus``, ``Z_plus``, ``M_f_plus``,
    ``M_plus`` normalised with ``U``, ``area`` S and ``mean_chord`` c_bar. ``dpsi`` and
    ``stroke`` over time; for many cases at once (n_cases, n_time), with ``rho``, ``U``,
    ``area``, ``mean_chord`` and ``cg`` (n_cases, 1) arrays or numbers."""

    def stacked(name, axis=None):
        """(component, ..., n_t), the total first (and alone for loads of the total only)."""
        comps = ("total",) if "total" in loads else COMPONENTS
        per = [loads[c][name] if axis is None else loads[c][name][axis] for c in comps]
        return np.array(per if "total" in loads else [np.sum(per, axis=0), *per])

    fz, fe, mxi = stacked("F_zeta"), stacked("F_eta"), stacked("M_xi")
    L, D, Mf = lift_drag_feather(fz, fe, mxi, reversal_weight(dpsi, stroke))
    X, Y, Z = (stacked("F_body", i) for i in range(3))
    # pitching moment about the CG at (y, z) = (cg_y, cg_z), x component (positive nose-down:
    # a lift behind the CG gives M > 0, the sign of the paper's Table 3)
    M = moment_about(tuple(stacked("M_pivot", i) for i in range(3)), (X, Y, Z), (0.0, *cg))[0]
    out = {"F_zeta": fz, "F_eta": fe, "M_xi": mxi, "L": L, "D": D, "M_f": Mf}
    out.update({"X": X, "Y": Y, "Z": Z, "M": M})
    for k in ("L", "D", "Y", "Z"):
        out[k + "_plus"] = normalise(out[k], rho, U, area)
    for k in ("M_f", "M"):
        out[k + "_plus"] = normalise(out[k], rho, U, area, mean_chord)
    return out


def simulate(case: Case, engine: str = "auto", sections: HoverSections | None = None) -> xr.Dataset:
    """One wingbeat of ``case`` with NumPy: forces, moments and coefficients per component.

    Returns a Dataset on ``time`` and ``component`` (total, translational, rotational,
    added_mass) with wing-frame F_zeta, F_eta, M_xi; lift L, drag D, M_f (Eqs. 18-20); body-frame
    X, Y, Z and pitching moment M about the CG (section 3.2); and the normalised ``*_plus``
    versions with U = 2 Psi_F r2 f. Units are in each variable's attrs. ``engine`` "torch"
    runs the same equations on torch tensors (the default "auto" when torch is installed).
    ``sections``: this case's kinematics prepared once (:func:`prepare_hover`), for many
    coefficient sets on one case; they run on NumPy.
    """
    kin, wing, cond = case.kinematics, case.wing, case.conditions
    f, rho = cond.frequency, cond.density
    n_t, n_s = case.discretisation.n_time, case.discretisation.n_span
    if sections is None:
        t, el, state, stroke, psi_f = _hover_state(case)
        loads = loads_numpy(
            state,
            el,
            psi_f,
            rho,
            case.coefficients,
            engine,
            case.induced_velocity,
            viscosity=cond.viscosity,
        )
    else:
        _check_sections(sections, case)
        t, el, state = sections.t, sections.el, sections.state
        stroke, psi_f = sections.stroke, sections.psi_f
        loads = wing_loads(
            state,
            el,
            psi_f,
            rho,
            case.coefficients,
            case.induced_velocity,
            sk=sections.sk,
            viscosity=cond.viscosity,
        )

    comps = ["total", *COMPONENTS]
    S, cbar, r2 = wing.area, wing.mean_chord, wing.r2
    U = reference_velocity(psi_f, r2, f)
    ch = hover_channels(loads, state.dpsi, stroke, rho, U, S, cbar, (cond.cg_y, cond.cg_z))
    dims = ("component", "time")
    forces_ = {k: ch[k] for k in ("F_zeta", "F_eta", "L", "D", "X", "Y", "Z")}
    moments = {k: ch[k] for k in ("M_xi", "M_f", "M")}
    long = {
        "F_zeta": "wing-frame force along the flapping axis",
        "F_eta": "wing-frame force normal to the feather axis in the stroke plane",
        "L": "lift (Eq. 18)",
        "D": "drag (Eqs. 19-20)",
        "X": "body-frame lateral force (x, left)",
        "Y": "body-frame horizontal force (y, backward)",
        "Z": "body-frame vertical force",
        "M_xi": "moment about the feather axis (+xi)",
        "M_f": "pitching moment about the feather axis, nose-up positive (Eqs. 19-20)",
        "M": "pitching moment about the centre of gravity, nose-down positive (section 3.2)",
    }
    data: dict[str, Any] = {}
    for k, v in forces_.items():
        data[k] = (dims, v, {"units": "N", "long_name": long[k]})
    for k, v in moments.items():
        data[k] = (dims, v, {"units": "N m", "long_name": long[k]})
    for k in ("L", "D", "Y", "Z"):
        data[k + "_plus"] = (
            dims,
            ch[k + "_plus"],
            {"units": "1", "long_name": f"{k}+ = 2 {k} / (rho U^2 S)"},
        )
    for k in ("M_f", "M"):
        data[k + "_plus"] = (
            dims,
            ch[k + "_plus"],
            {"units": "1", "long_name": f"{k}+ = 2 {k} / (rho U^2 S c_bar)"},
        )
    theta_mean = state.theta_r_stations.mean(axis=0)
    data.update(
        {
            "psi": ("time", state.psi, {"units": "rad", "long_name": "flapping angle"}),
            "dpsi": ("time", state.dpsi, {"units": "rad s-1"}),
            "ddpsi": ("time", state.ddpsi, {"units": "rad s-2"}),
            "stroke": ("time", stroke, {"units": "1", "long_name": "+1 upstroke, -1 downstroke"}),
            "theta_r_stations": (
                ("station", "time"),
                state.theta_r_stations,
                {"units": "rad", "long_name": "rotation angle at the stations"},
            ),
            "theta_r_mean": (
                "time",
                theta_mean,
                {
                    "units": "rad",
                    "long_name": "rotation angle, mean of the stations (as in the paper's Fig. 13)",
                },
            ),
            "aoa_mean": (
                "time",
                geometric_aoa(theta_mean, stroke),
                {"units": "rad", "long_name": "geometric angle of attack of theta_r_mean"},
            ),
        }
    )
    ds = xr.Dataset(
        data,
        coords={
            "time": ("time", t, {"units": "s"}),
            "component": list(comps),
            "t_over_T": ("time", t * f, {"units": "1"}),
            "station": ("station", np.asarray(kin.stations), {"units": "1", "long_name": "r/R"}),
        },
        attrs={
            "case": case.name,
            "frequency_Hz": f,
            "density_kg_m3": rho,
            "span_m": wing.span,
            "area_m2": S,
            "mean_chord_m": cbar,
            "r2_m": r2,
            "flapping_amplitude_rad": psi_f,
            "U_m_s": U,
            "cg_y_m": cond.cg_y,
            "cg_z_m": cond.cg_z,
            "n_time": n_t,
            "n_span": n_s,
            "model": "UBET (Truong et al.), one wing",
            "induced_velocity": int(case.induced_velocity),
        },
    )
    return ds
