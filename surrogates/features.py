"""Residual data for the surrogate: per time sample, inputs built from the kinematics and from
UBET's own force components (normalised so that cases of different size and frequency share one
model), and the residual reference - UBET of the normalised lift and drag.

Channels are normalised with q = rho/2 U^2 S, U = 2 Phi r2 f (forces over q, moments about
the pivot over q R, power over q U), so that runs of different insects, sizes and frequencies
share one model: the paper's L+ and D+ (lift normal to the stroke plane and drag against the
motion) for hover case files, and for a solver's run folder (:func:`from_run`) every channel
the run logs: global force Fx+ Fy+ Fz+, moments Mx+ My+ Mz+, power P+, L+ D+ and M_xi+.
Which of a surrogate's channels corrects which channel of a hover result is decided once, in
:func:`hover_channel_map`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ubet.errors import UBETError
from ubet.frames import geometric_aoa, normalise, reference_force

__all__ = [
    "SurrogateError",
    "ResidualCase",
    "Preceding",
    "from_hover",
    "from_rigid",
    "from_run",
    "from_hover_run",
    "features",
    "FEATURE_NAMES",
    "CHANNELS",
    "RUN_CHANNELS",
    "DEFAULT_RUN_CHANNELS",
    "reversal_windows",
    "LAGS",
    "channel_label",
    "HOVER_OUTPUTS",
    "HOVER_DATA_CHANNELS",
    "hover_channel_map",
]

CHANNELS = ("L_plus", "D_plus")
#: every channel of a run folder (:func:`ubet.io.runs.run_case`), normalised
RUN_CHANNELS = (
    "Fx_plus",
    "Fy_plus",
    "Fz_plus",
    "Mx_plus",
    "My_plus",
    "Mz_plus",
    "P_plus",
    "L_plus",
    "D_plus",
    "M_xi_plus",
)
#: what a surrogate trained on run folders corrects unless told otherwise
DEFAULT_RUN_CHANNELS = ("Fx_plus", "Fy_plus", "Fz_plus", "L_plus", "D_plus", "P_plus")
#: the normalised channels of a hover result (:func:`ubet.simulate`) that a surrogate-corrected
#: prediction writes, each corrected where :func:`hover_channel_map` gives it a source
HOVER_OUTPUTS = ("L_plus", "D_plus", "Z_plus", "Y_plus", "M_f_plus", "M_plus")
#: a hover case file's data channels beyond L and D that the surrogate learns where the data
#: have them: the feather moment M_f [N m], the horizontal force Y [N] and the pitching moment
#: about the CG M [N m] (:func:`ubet.simulate`; the vertical force Z is the lift L there)
HOVER_DATA_CHANNELS = {"M_f": "M_f_plus", "Y": "Y_plus", "M": "M_plus"}
LAGS = tuple(np.round(np.arange(1, 11) * 0.05, 2))  # t/T of the preceding half stroke


class SurrogateError(UBETError):
    """Invalid surrogate input, training data or model file."""


@dataclass(frozen=True, eq=False)
class Preceding:
    """What came before a wingbeat that is not its own history (a run folder's wingbeat,
    :func:`from_run`), as the history inputs of :func:`features` read it: on the case's grid
    one period earlier (sample i at t/T - 1), UBET's total ``L_plus`` and ``D_plus``, the AoA
    at r2 ``aoa`` [rad] and the ``stroke`` sign (+-1), each (n,); all four 0 where the wing
    was still at rest, before ``start``, the t/T on the case's clock at which it started
    from rest (0.0 in a run's wingbeat 0; None where that lies before the preceding
    wingbeat). At rest the wing has no loads (the flow holds no history of it) and no
    velocity to take an angle of attack against; the input ``since_start`` says which
    samples' history is rest."""

    L_plus: np.ndarray
    D_plus: np.ndarray
    aoa: np.ndarray
    stroke: np.ndarray
    start: float | None = None

    @classmethod
    def rest(cls, n, start):
        """A wing at rest over the whole preceding wingbeat (n samples), set moving at
        ``start`` [t/T on the case's clock]."""
        z = np.zeros(n)
        return cls(z, z, z, z, float(start))


@dataclass(frozen=True)
class ResidualCase:
    """One wingbeat on a uniform grid of ``t_over_T``.

    ``kin``: normalised kinematic signals (n,); ``ubet``: component -> channel -> (n,) of the
    (calibrated) model; ``reference``: channel -> (n,) or None for a case without data.
    """

    name: str
    t_over_T: np.ndarray
    stroke: np.ndarray
    kin: dict
    ubet: dict
    reference: dict | None
    #: the channels of ``reference`` and ``ubet["total"]`` (L+ and D+ of every case; a run
    #: folder's all; a hover case's total holds its other outputs too, :data:`HOVER_OUTPUTS`);
    #: the components hold L+ and D+ only (they are inputs)
    channels: tuple = CHANNELS
    #: run constants: ``advance_ratio`` |U_inf| / U and ``reduced_frequency`` pi f c_mean / U
    scalars: dict = field(default_factory=dict)
    #: the wingbeat before this one (:class:`Preceding`: a run folder's), or None: the wingbeat
    #: is periodic, its own history (hover case files, a measured steady wingbeat)
    preceding: Preceding | None = None

    @property
    def residual(self):
        if self.reference is None:
            raise SurrogateError(f"case {self.name!r} has no reference data")
        return {ch: self.reference[ch] - self.ubet["total"][ch] for ch in self.channels}


def _kin_signals(angle, dangle, ddangle, amplitude, f, aoa, pitch_rate, v_t, U):
    mean = 0.5 * (angle.max() + angle.min())
    return {
        "angle": (angle - mean) / (0.5 * amplitude),
        "rate": dangle / (np.pi * f * amplitude),
        "acceleration": ddangle / (2 * np.pi**2 * f**2 * amplitude),
        "aoa": aoa,
        "pitch_rate": pitch_rate / (2 * np.pi * f),
        "speed": v_t / U,
    }


def from_hover(case, reference=None, name=None):
    """A hover case (``ubet.simulate.Case``; its coefficients are the calibrated ones) and an
    optional reference ``{"L": ..., "D": ...}`` [N] on the case's time grid, with any of
    :data:`HOVER_DATA_CHANNELS` too (``"M_f"``, ``"M"`` [N m], ``"Y"`` [N]), normalised here
    as :func:`ubet.simulate` normalises its channels (forces over q, moments over q c_bar).
    Its channels are L+ and D+ and those of the reference; ``ubet["total"]`` holds every
    channel of :data:`HOVER_OUTPUTS` (what a corrected prediction writes)."""
    from ubet import simulate

    ds = simulate(case, engine="numpy")
    f = case.conditions.frequency
    t = ds.t_over_T.values
    r2 = case.wing.r2
    el = case.wing.elements(case.discretisation.n_span)
    i = int(np.argmin(np.abs(el.r - r2)))
    st = case.kinematics.evaluate(ds.time.values, f, el.r / case.wing.span)
    stroke = ds.stroke.values
    aoa = geometric_aoa(st.theta_r[i], stroke)
    pitch = stroke * st.dtheta_r[i]
    kin = _kin_signals(
        ds.psi.values,
        ds.dpsi.values,
        ds.ddpsi.values,
        ds.attrs["flapping_amplitude_rad"],
        f,
        aoa,
        pitch,
        np.abs(r2 * ds.dpsi.values),
        ds.attrs["U_m_s"],
    )
    ubet = {
        str(c): {ch: ds[ch].sel(component=c).values for ch in CHANNELS} for c in ds.component.values
    }
    ubet["total"].update({ch: ds[ch].sel(component="total").values for ch in HOVER_OUTPUTS})
    ref, channels = None, CHANNELS
    if reference is not None:
        unknown = [k for k in reference if k not in ("L", "D", *HOVER_DATA_CHANNELS)]
        if unknown:
            raise SurrogateError(
                f"unknown hover reference channel {', '.join(map(str, unknown))}; valid: L, D, "
                f"{', '.join(HOVER_DATA_CHANNELS)}"
            )
        extra = tuple(HOVER_DATA_CHANNELS[k] for k in HOVER_DATA_CHANNELS if k in reference)
        channels = CHANNELS + extra
        rho, U, S, cbar = (
            case.conditions.density,
            ds.attrs["U_m_s"],
            case.wing.area,
            case.wing.mean_chord,
        )
        ref = {}
        for k in ("L", "D", *HOVER_DATA_CHANNELS):
            if k in reference:  # L and D: _check_ref names either where missing
                chord = cbar if k in ("M_f", "M") else None
                ref[f"{k}_plus"] = normalise(np.asarray(reference[k], float), rho, U, S, chord)
    scalars = _scalars(0.0, f, case.wing.mean_chord, ds.attrs["U_m_s"])
    return ResidualCase(
        name or case.name, t, stroke, kin, ubet, _check_ref(ref, t, channels), channels, scalars
    )


def _scalars(u_inf, f, mean_chord, U):
    """Run constants that carry across insects: advance ratio |U_inf| / U and reduced frequency
    pi f c_mean / U, with the paper's reference velocity U = 2 Phi r2 f [-]."""
    return {"advance_ratio": float(u_inf) / U, "reduced_frequency": np.pi * f * mean_chord / U}


def from_rigid(
    motion,
    wing,
    frequency,
    density,
    coefficients,
    t,
    name,
    reference=None,
    n_span=40,
    viscosity=None,
):
    """A rigid-wing case (:mod:`ubet.rigid`), induced velocity off; ``reference`` holds the
    stroke-plane ``L`` and ``D`` (dimensional, as :func:`ubet.rigid.stroke_plane_loads`);
    ``viscosity`` [m^2/s] for the skin friction. The wingbeat is taken as periodic (its own
    history: ``preceding`` None)."""
    return _rigid(
        motion, wing, frequency, density, coefficients, t, name, reference, n_span, viscosity
    )[0]


def _rigid(
    motion,
    wing,
    frequency,
    density,
    coefficients,
    t,
    name,
    reference=None,
    n_span=40,
    viscosity=None,
):
    from ubet.frames import stroke_sign
    from ubet.rigid import simulate_rigid, stroke_plane_loads

    ds = simulate_rigid(
        motion,
        wing,
        frequency,
        density,
        coefficients,
        t=t,
        n_span=n_span,
        induced_velocity=False,
        viscosity=viscosity,
    )
    q = reference_force(density, ds.attrs["U_m_s"], wing.area)
    ubet = {}
    for c in ds.component.values:
        sp = stroke_plane_loads(
            motion,
            t,
            frequency,
            ds.F_body.sel(component=c).values,
            ds.M_body.sel(component=c).values,
        )
        ubet[str(c)] = {"L_plus": sp["L"] / q, "D_plus": sp["D"] / q}
    phi, dphi, ddphi = motion.phi.evaluate(np.asarray(t), frequency)
    stroke = stroke_sign(dphi, ddphi)
    tt = np.asarray(t) * frequency
    tt = tt - np.floor(tt[0])
    aoa = ds.aoa_r2.values
    kin = _kin_signals(
        phi,
        dphi,
        ddphi,
        ds.attrs["stroke_amplitude_rad"],
        frequency,
        aoa,
        np.gradient(aoa, np.asarray(t)),
        ds.v_t_r2.values,
        ds.attrs["U_m_s"],
    )
    ref = None
    if reference is not None:
        ref = {"L_plus": np.asarray(reference["L"]) / q, "D_plus": np.asarray(reference["D"]) / q}
    scalars = _scalars(
        np.linalg.norm(motion.free_stream_body()), frequency, wing.mean_chord, ds.attrs["U_m_s"]
    )
    return ResidualCase(name, tt, stroke, kin, ubet, _check_ref(ref, tt), CHANNELS, scalars), ds


def _scale(channel, q, U, R):
    """The normalisation of a run channel: q for forces, q R for moments, q U for power."""
    return q * U if channel == "P" else q * R if channel[0] == "M" else q


def _check_run_channels(channels):
    bad = [c for c in channels if c not in RUN_CHANNELS]
    if bad or not channels:
        raise SurrogateError(
            f"unknown run channel {', '.join(bad) or '(none given)'}; valid: "
            f"{', '.join(RUN_CHANNELS)}"
        )


def from_run(ref, coefficients, name=None, channels=RUN_CHANNELS, with_reference=True):
    """A run folder's wingbeat (:class:`ubet.io.runs.ReferenceCase` of
    :func:`ubet.io.runs.run_case` or :mod:`ubet.io.refcases`) under ``coefficients``: the
    model channels from ``ref.model(coefficients, induced_velocity=False)`` (the reference's own
    definitions), the inputs from the same rigid-wing simulation, all normalised (module
    docstring). ``channels``: a subset of :data:`RUN_CHANNELS`. Its history
    (:func:`_preceding`): rest in the run's wingbeat 0 (the wing starts from rest), else the
    wingbeat before, simulated alike."""
    _check_run_channels(channels)
    s = ref.setup
    rc, ds = _rigid(
        s["motion"],
        s["wing"],
        s["frequency"],
        s["density"],
        coefficients,
        ref.t,
        name or ref.name,
        None,
        s.get("n_span", 40),
        s.get("viscosity"),
    )
    U, R = ds.attrs["U_m_s"], s["wing"].span
    q = reference_force(s["density"], U, s["wing"].area)
    model = ref.model(coefficients, induced_velocity=False)
    total = {}
    reference = {} if with_reference else None
    for ch in channels:
        raw = ch[: -len("_plus")]
        k = _scale(raw, q, U, R)
        total[ch] = np.asarray(model[raw], float) / k
        if with_reference:
            reference[ch] = np.asarray(ref.reference[raw], float) / k
    ubet = {c: dict(v) for c, v in rc.ubet.items()}
    ubet["total"] = {**ubet["total"], **total}
    return ResidualCase(
        rc.name,
        rc.t_over_T,
        rc.stroke,
        rc.kin,
        ubet,
        _check_ref(reference, rc.t_over_T, channels),
        tuple(channels),
        rc.scalars,
        _preceding(ref, coefficients, rc),
    )


def _preceding(ref, coefficients, rc):
    """The wingbeat before a run folder's wingbeat ``rc`` (:class:`Preceding`) under
    ``coefficients``: rest where it lies before the time the run's wing started from rest
    (``ref.setup["start"]``, :func:`ubet.io.runs.run_start`: a run's wingbeat 0), else the
    same rigid-wing simulation one period earlier; None (periodic: the wingbeat is its own
    history) where the motion is not known there (a run resumed from saved fields whose
    logged angles begin inside this wingbeat's predecessor)."""
    from ubet.errors import KinematicsError

    s = ref.setup
    f, n = s["frequency"], rc.t_over_T.size
    t_prev = np.asarray(ref.t, float) - 1.0 / f
    shift = float(np.floor(ref.t[0] * f + 1e-9))  # the case's clock: t f - shift
    start = s.get("start")
    start_T = None if start is None else start * f - shift
    if start is not None:
        moving = t_prev * f >= start * f - 1e-9
        if not moving.any():
            return Preceding.rest(n, start_T)
        if not moving.all():
            raise SurrogateError(
                f"{rc.name}: the wingbeat before this one straddles the run's start (t = "
                f"{start:g} s); the history features need whole wingbeats after it"
            )
    try:
        prev, _ = _rigid(
            s["motion"],
            s["wing"],
            f,
            s["density"],
            coefficients,
            t_prev,
            rc.name,
            None,
            s.get("n_span", 40),
            s.get("viscosity"),
        )
    except KinematicsError:
        return None
    total = prev.ubet["total"]
    return Preceding(total["L_plus"], total["D_plus"], prev.kin["aoa"], prev.stroke, start_T)


def from_hover_run(ref, coefficients, name=None, channels=RUN_CHANNELS, with_reference=True):
    """A measured hover wingbeat (:class:`ubet.io.runs.ReferenceCase` whose ``setup`` holds the
    hover ``case``, the number of ``wings`` the forces are of and the ``weight`` [N] they are
    given over, with a ``F_vertical`` reference: :func:`ubet.io.refcases.robofly`) under
    ``coefficients``, induced velocity off like :func:`from_run`: inputs and model from the
    same hover simulation (:func:`from_hover`), per wing, normalised by q. Its channels are
    those of ``channels`` it measures: Fz+ (the vertical force) and L+ where the model's lift
    is that vertical force (a horizontal stroke plane: checked, not assumed); every other
    channel is missing for this run (not in ``ResidualCase.channels``), not zero."""
    from ubet import simulate

    _check_run_channels(channels)
    s = ref.setup
    if not {"case", "wings", "weight"} <= set(s) or "F_vertical" not in ref.reference:
        raise SurrogateError(
            f"{ref.name}: not a hover reference run (needs setup case, wings, weight and a "
            "F_vertical reference)"
        )
    import dataclasses

    n = ref.t.size
    case = dataclasses.replace(
        s["case"],
        induced_velocity=False,
        coefficients=coefficients,
        discretisation=dataclasses.replace(s["case"].discretisation, n_time=n),
    )
    ds = simulate(case, engine="numpy").sel(component="total")
    if not np.allclose(ds.t_over_T.values, np.asarray(ref.t_over_T) % 1.0, atol=1e-9):
        raise SurrogateError(f"{ref.name}: the reference is not on the hover model's time grid")
    q = reference_force(case.conditions.density, ds.attrs["U_m_s"], case.wing.area)
    measured = {"Fz_plus": ds.Z.values}
    lift = ds.L.values
    if np.allclose(lift, ds.Z.values, rtol=1e-9, atol=1e-12 * np.max(np.abs(lift))):
        measured["L_plus"] = lift
    have = tuple(c for c in channels if c in measured)
    if not have:
        raise SurrogateError(
            f"{ref.name} measures {', '.join(channel_label(c) for c in measured)} only; "
            f"asked for {', '.join(channel_label(c) for c in channels)}"
        )
    vertical = np.asarray(ref.reference["F_vertical"], float) * s["weight"] / s["wings"] / q
    rc = from_hover(case, name=name or ref.name)
    ubet = {c: dict(v) for c, v in rc.ubet.items()}
    ubet["total"] = {**ubet["total"], **{c: measured[c] / q for c in have}}
    reference = {c: vertical for c in have} if with_reference else None
    return ResidualCase(
        rc.name,
        rc.t_over_T,
        rc.stroke,
        rc.kin,
        ubet,
        _check_ref(reference, rc.t_over_T, have),
        have,
        rc.scalars,
    )


def channel_label(channel):
    """``Fx_plus`` -> ``Fx+`` (the CSV name)."""
    return channel.replace("_plus", "+")


#: why a surrogate channel has no counterpart in a hover case (:func:`hover_channel_map`)
_NOT_HOVER = {
    "Fx_plus": "a run folder's global-frame force of its right wing in FLUSI's axes (x forward, "
    "y left); a hover case's horizontal forces are its body-frame X (left) and Y (backward) "
    "of one wing, and no mapping between the two frames is defined",
    "Mx_plus": "a moment about a run folder's wing pivot in FLUSI's global axes over q R; a hover "
    "case's M+ is about the CG over q c_bar",
    "M_xi_plus": "a run folder's moment about its right wing's span axis over q R (its sign is "
    "the wing side's); a hover case's M_f+ is stroke * M_xi over q c_bar",
    "P_plus": "a hover result has no power channel",
}
_NOT_HOVER["Fy_plus"] = _NOT_HOVER["Fx_plus"]
_NOT_HOVER["My_plus"] = _NOT_HOVER["Mz_plus"] = _NOT_HOVER["Mx_plus"]


def hover_channel_map(channels):
    """How a surrogate of ``channels`` applies to a hover case, the one place it is decided:
    ``(source, unused)``, ``source`` every channel of :data:`HOVER_OUTPUTS` -> the surrogate
    channel whose correction it takes (None: none), ``unused`` each surrogate channel no
    output takes -> why. The same quantities only:

    - L+ and D+: the paper's lift and drag (Eqs. 18-20) of a hover case are a run folder's
      stroke-plane loads (:func:`ubet.frames.stroke_plane_loads`: the force along the stroke
      plane's normal and against the span axis' motion in it), both over q;
    - Z+: the hover kinematics turn the wing's zeta axis onto the body's vertical
      (:func:`ubet.frames.hover_rotation`: x_w = z), so the vertical force Z is the lift
      F_zeta: Z+ = L+, one force, corrected by the same channel as L+; that is the surrogate's
      L+, else its Fz+ (a run folder's global vertical force, the robofly's measured force,
      :func:`from_hover_run`); where both are there Fz+ is unused (its definition matches a
      hover case only through that identity, L+'s by construction);
    - Y+, M_f+ and M+: from the surrogate's own Y+, M_f+ and M+ (learnt on hover case files
      whose data have them, :data:`HOVER_DATA_CHANNELS`); no run-folder channel is the same
      quantity (``_NOT_HOVER``).
    """
    have = list(channels)
    vertical = next((c for c in ("L_plus", "Fz_plus") if c in have), None)
    source = {ch: None for ch in HOVER_OUTPUTS}
    source.update(
        {
            "L_plus": vertical,
            "Z_plus": vertical,
            "D_plus": "D_plus" if "D_plus" in have else None,
        }
    )
    source.update({ch: ch for ch in HOVER_DATA_CHANNELS.values() if ch in have})
    used = set(source.values())
    unused = {}
    for ch in have:
        if ch in used:
            continue
        if ch == "Fz_plus":
            unused[ch] = (
                "a hover case's vertical force is its lift (Z+ = L+: horizontal stroke plane), "
                "one force with one source, the surrogate's L+"
            )
        else:
            unused[ch] = _NOT_HOVER.get(ch, "not a channel of a hover case")
    return source, unused


def _check_ref(reference, t, channels=CHANNELS):
    if reference is None:
        return None
    out = {}
    for ch in channels:
        if ch not in reference:
            raise SurrogateError(f"reference data need channel {ch}; got {', '.join(reference)}")
        v = np.asarray(reference[ch], float)
        if v.shape != t.shape:
            raise SurrogateError(f"reference {ch} has {v.size} samples, the case {t.size}")
        if not np.all(np.isfinite(v)):
            raise SurrogateError(f"reference {ch} holds NaN or inf")
        out[ch] = v
    return out


def _since_reversal(t, stroke, before=None, start=None):
    """Time since the half stroke began [T] and phase within it [-], per sample of the
    wingbeat ``t`` (t/T, uniform) with stroke sign ``stroke``. A half stroke begins at a
    reversal (the first sample of the new sign, timed by the grid) or, after rest, at
    ``start`` (the t/T the wing started moving); it ends at the next reversal, the wingbeat
    after taken as this one. ``before``: the stroke sign over the preceding wingbeat, one
    period earlier on the same grid, 0 where the wing was at rest (None: the wingbeat's own,
    a periodic cycle). Without a beginning in the preceding wingbeat or this one the time
    counts from this wingbeat's first sample, and without an end the half stroke ends with
    it."""
    n = t.size
    dt = (t[-1] - t[0]) / (n - 1) if n > 1 else 1.0
    ext = np.concatenate([stroke if before is None else before, stroke, stroke])
    t_ext = np.concatenate([t - 1.0, t, t + 1.0])
    ev = np.flatnonzero((ext[1:] != ext[:-1]) & (ext[1:] != 0)) + 1  # reversals and starts
    off = np.zeros(ev.size)  # a start: from `start`, not from its first sample
    after_rest = ext[ev - 1] == 0
    if np.any(after_rest):
        if start is None:
            raise SurrogateError("a preceding wingbeat at rest needs the time its wing started")
        off[after_rest] = t_ext[ev[after_rest]] - start
    j = np.arange(n, 2 * n)  # this wingbeat in ext
    begin, off_b, end = np.full(n, n), np.zeros(n), np.full(n, 2 * n)
    if ev.size:
        k = np.searchsorted(ev, j, side="right") - 1  # the last beginning at or before j
        found = k >= 0
        begin[found], off_b[found] = ev[k[found]], off[k[found]]
        later = k + 1 < ev.size
        end[later] = ev[k[later] + 1]
    since = (j - begin) * dt + off_b
    phase = since / ((end - begin) * dt + off_b)
    return since, phase


FEATURE_NAMES = (
    (
        "advance_ratio",
        "reduced_frequency",
        "phase",
        "since_reversal",
        "since_start",
        "stroke",
        "angle",
        "rate",
        "acceleration",
        "aoa",
        "pitch_rate",
        "speed",
        "L_trans",
        "L_rot",
        "L_am",
        "D_trans",
        "D_rot",
        "D_am",
    )
    + tuple(f"L_lag{lag:.2f}" for lag in LAGS)
    + tuple(f"D_lag{lag:.2f}" for lag in LAGS)
    + tuple(f"aoa_lag{lag:.2f}" for lag in LAGS)
)


def features(case: ResidualCase) -> np.ndarray:
    """Inputs (n, len(FEATURE_NAMES)), all non-dimensional: the run constants (advance ratio,
    reduced frequency), phase and time since the half stroke began [T] (a reversal, or the
    start from rest), the time since the wing started from rest [T] capped at the history's
    span max(LAGS) (that span wherever the whole preceding half stroke moved: periodic cases
    everywhere), the normalised stroke angle, rate and acceleration, AoA and pitch rate at
    r2, speed, UBET's L+ and D+ components, and the history of the preceding half stroke:
    UBET's total L+, D+ and the AoA at lags of 0.05..0.5 T, taken from the wingbeat itself
    where it is periodic (``case.preceding`` None) and else from ``case.preceding`` (a run's
    wingbeat before, or rest: 0)."""
    t, n = case.t_over_T, case.t_over_T.size
    comp = case.ubet
    now = {
        "L_plus": comp["total"]["L_plus"],
        "D_plus": comp["total"]["D_plus"],
        "aoa": case.kin["aoa"],
        "stroke": case.stroke,
    }
    pre = case.preceding
    before = now if pre is None else _check_preceding(pre, n, case.name)
    start = None if pre is None else pre.start
    if start is not None and start > t[0] + 1e-9:
        raise SurrogateError(
            f"case {case.name!r}: its wing starts from rest at t/T = {start:g}, after the "
            f"wingbeat's first sample ({t[0]:g})"
        )
    since, phase = _since_reversal(t, case.stroke, None if pre is None else before["stroke"], start)
    span = float(LAGS[-1])
    since_start = np.full(n, span) if start is None else np.minimum(t - start, span)
    sc = case.scalars
    cols = [
        np.full(n, float(sc.get("advance_ratio", 0.0))),
        np.full(n, float(sc.get("reduced_frequency", 0.0))),
        phase,
        since,
        since_start,
        case.stroke,
    ]
    cols += [case.kin[k] for k in ("angle", "rate", "acceleration", "aoa", "pitch_rate", "speed")]
    for ch in ("L_plus", "D_plus"):
        cols += [comp[c][ch] for c in ("translational", "rotational", "added_mass")]
    for key in ("L_plus", "D_plus", "aoa"):
        series = np.concatenate([before[key], now[key]])  # sample i of the wingbeat at n + i
        for lag in LAGS:
            m = int(round(lag * n))
            cols.append(series[n - m : 2 * n - m])
    X = np.column_stack(cols)
    if not np.all(np.isfinite(X)):
        raise SurrogateError(f"case {case.name!r}: non-finite surrogate inputs")
    return X


def _check_preceding(pre, n, name):
    """The history series of :class:`Preceding` ``pre`` as arrays of n samples, checked."""
    out = {}
    for key in ("L_plus", "D_plus", "aoa", "stroke"):
        v = np.asarray(getattr(pre, key), float)
        if v.shape != (n,):
            raise SurrogateError(
                f"case {name!r}: the preceding wingbeat's {key} has shape {v.shape}, the "
                f"wingbeat {n} samples"
            )
        out[key] = v
    if not np.all(np.isin(out["stroke"], (-1.0, 0.0, 1.0))):
        raise SurrogateError(f"case {name!r}: the preceding stroke sign must be -1, 0 or +1")
    return out


def reversal_windows(case: ResidualCase, half_width=0.05):
    """Boolean mask of the samples within ``half_width`` T of a stroke reversal (the 0.1 T
    windows of the evaluation)."""
    t = case.t_over_T
    change = np.flatnonzero(case.stroke != np.roll(case.stroke, 1))
    mask = np.zeros(t.size, bool)
    for i in change:
        d = np.abs(((t - t[i]) + 0.5) % 1.0 - 0.5)
        mask |= d <= half_width
    return mask
