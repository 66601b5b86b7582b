"""A solver's run folder as a model case: the wing's motion and planform rebuilt from the
folder, the logged forces, moments and power on the model's time grid, and the same channels of
the model as a function of the coefficients.

    ref = run_case("path/to/run")               # WABBIT/FLUSI: PARAMS.ini, *.ini, *.t logs
    ref.reference["Fz"], ref.model(Coefficients())["Fz"]

Every choice the reader makes (the wingbeat, which kinematics, a pointer or empty file, a
restart, a spike row) is in ``ref.notes``. The bundled public runs are rows of
``reference_runs.toml`` beside this module (:func:`reference_run`).
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..coefficients import Coefficients
from ..errors import CFDDataError, UBETError, check_keys, within
from ..kinematics import LoggedSeries
from ..rigid import angular_velocity, prepare_rigid, rigid_loads, stroke_plane_loads
from ..sections import START_DURATION
from .wabbit import MOMENT_CHANNELS, WING_FILE_HINT, angle_errors_deg, read_run, wing_motion

__all__ = [
    "ReferenceCase",
    "run_case",
    "reference_run",
    "REFERENCE_RUNS",
    "DEFAULT_REFDATA",
    "RUN_OPTIONS",
    "KINEMATICS_TOLERANCE_DEG",
    "run_start",
]

DEFAULT_REFDATA = Path(
    os.environ.get("UBET_REFDATA") or Path(__file__).resolve().parents[3] / "shared" / "refdata"
)
#: the keyword options of :func:`run_case` a configuration may set
RUN_OPTIONS = (
    "cycle",
    "side",
    "kinematics",
    "kinematics_file",
    "wing_file",
    "n_time",
    "n_span",
    "grid",
    "start_duration",
)
#: the kinematics ini drives the model (kinematics = "auto") where it reproduces every angle the
#: solver logged over the wingbeat to within this [deg]; else the logged angles do
KINEMATICS_TOLERANCE_DEG = 0.1


@dataclass(frozen=True, eq=False)
class ReferenceCase:
    """A reference case on the model's time grid ``t``.

    ``reference``: channel -> values (same units as the model's); ``model(co,
    induced_velocity=None)`` -> channel -> values for coefficients ``co`` (``None`` keeps the
    case's own choice of the induced-velocity model); ``notes`` says what was assumed.
    """

    name: str
    t: np.ndarray
    t_over_T: np.ndarray
    reference: dict
    units: dict
    model: object = field(repr=False)
    notes: tuple = ()
    provenance: dict = field(default_factory=dict)
    setup: dict = field(default_factory=dict, repr=False)  # run_case: motion, wing, frequency, ...


def _grid(times, cycle, n_time, grid, folder):
    """The model times of wingbeat ``cycle`` ("start": t = k + i/n, "mid": k + (i + 1/2)/n,
    "auto": start where the logs cover t = k, else mid) and the default wingbeat: the last one
    the logs cover."""
    if grid not in ("start", "mid", "auto"):
        raise CFDDataError(f"grid must be 'start', 'mid' or 'auto', got {grid!r}")
    if grid == "auto":
        k = cycle if cycle is not None else int(np.floor(times[-1] - (n_time - 1) / n_time))
        grid = "start" if k >= times[0] else "mid"
        return _grid(times, cycle, n_time, grid, folder)
    off = 0.0 if grid == "start" else 0.5
    first, last = times[0], times[-1]
    if cycle is None:
        cycle = int(np.floor(last - (n_time - 1 + off) / n_time))
        if cycle + off / n_time < first:
            raise CFDDataError(
                f"{folder}: the logs (t = {first:g} .. {last:g} wingbeats) do not "
                "cover a whole wingbeat"
            )
    if isinstance(cycle, bool) or not isinstance(cycle, (int, np.integer)):
        raise CFDDataError(f"cycle must be a whole wingbeat number, got {cycle!r}")
    t = cycle + (np.arange(n_time) + off) / n_time
    if t[-1] >= last or t[0] < first:
        hint = (
            " (the logs start after t = 0: use grid = 'mid' for wingbeat 0)"
            if grid == "start" and t[0] < first <= t[0] + 0.5 / n_time
            else ""
        )
        raise CFDDataError(
            f"{folder}: wingbeat {cycle} is not covered by the logs "
            f"(t = {first:g} .. {last:g}){hint}"
        )
    return int(cycle), t, grid


def run_case(
    folder,
    name=None,
    cycle=None,
    side=None,
    kinematics="auto",
    kinematics_file=None,
    wing_file=None,
    n_time=200,
    n_span=40,
    grid="auto",
    notes=(),
    start_duration=START_DURATION,
) -> ReferenceCase:
    """A WABBIT/FLUSI run folder as a :class:`ReferenceCase` of one wing (``side``; None: the
    right wing, or the only one PARAMS.ini has, as in :func:`ubet.io.wabbit.read_run`).

    ``cycle``: the wingbeat [k, k+1) compared (default: the last whole one the logs cover);
    ``grid`` "start" (t = k + i/n_time, the accuracy comparison's grid), "mid"
    (t = k + (i + 1/2)/n_time) or "auto" (start, or mid where the logs begin after t = k, as
    in wingbeat 0); the logs are linearly interpolated (a spline would carry a spike into its
    neighbours).
    ``kinematics``: "ini" (the kinematics file), "log" (the angles the solver logged in
    kinematics.t, splined) or "auto" (the ini where it reproduces the logged angles of the
    wingbeat to :data:`KINEMATICS_TOLERANCE_DEG`, else the log, saying so).
    ``kinematics_file``, ``wing_file``: overrides of the files PARAMS.ini names.
    ``setup``: the wing's ``motion`` and planform ``wing``, ``frequency`` and ``density`` (1),
    ``n_span``, ``start``, the time the wing started from rest (:func:`run_start`), and
    ``viscosity``, PARAMS.ini's nu [R^2 f] (None where it gives none).
    ``start_duration``: the wingbeats over which the model gives the added-mass impulse of that
    start (:func:`ubet.sections.started_from_rest`; it reaches wingbeat 0 only), 0 for none.
    Channels: global force Fx, Fy, Fz and moment Mx, My, Mz about the wing's pivot,
    aerodynamic power P = -omega . M, and the stroke-plane loads L, D, M_xi.
    """
    folder = Path(folder)
    if kinematics not in ("auto", "ini", "log"):
        raise CFDDataError(f"kinematics must be 'auto', 'ini' or 'log', got {kinematics!r}")
    for what, v in (("n_time", n_time), ("n_span", n_span)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 4 <= v <= 100000:
            raise CFDDataError(f"{what} must be a whole number from 4 to 100000, got {v!r}")
    run = read_run(folder, kinematics_file, wing_file=wing_file, side=side)
    side = run.side
    if run.wing is None:  # the notes that say why (the others, e.g. restarts, are noise here)
        said = "; ".join(n for n in run.provenance["notes"] if "planform" in n) or "none found"
        raise CFDDataError(
            f"{folder}: no planform could be read ({said}); give it with {WING_FILE_HINT}"
        )
    notes = tuple(notes) + tuple(run.provenance["notes"])
    cycle, t, grid = _grid(run.forces.time, cycle, n_time, grid, folder)
    angles = run.angles_right if side == "right" else run.angles_left
    log = run.kinematics
    use_log = kinematics == "log" or angles is None
    if kinematics == "ini" and angles is None:
        raise CFDDataError(
            f"{folder}: the {side} wing has no kinematics ini to rebuild; use kinematics = 'log'"
        )
    if kinematics == "auto" and angles is not None:
        err = angle_errors_deg(run, side, t_min=cycle, t_max=cycle + 1)
        worst = max(err, key=lambda k: err[k])
        use_log = err[worst] > KINEMATICS_TOLERANCE_DEG
        if use_log:
            notes += (
                f"kinematics: the ini differs from the logged angles by up to "
                f"{err[worst]:.3g} deg ({worst}) in wingbeat {cycle}; the model is driven "
                "by the logged angles (kinematics.t), splined",
            )
        else:
            notes += (
                f"kinematics: the ini, which reproduces the logged angles of wingbeat "
                f"{cycle} to {err[worst]:.2g} deg",
            )
    elif use_log:
        notes += ("kinematics: the angles the solver logged (kinematics.t), splined",)
    else:
        notes += ("kinematics: the ini (kinematics = 'ini')",)
    if use_log:
        missing = [
            f"{a}_{side[0]}"
            for a in ("alpha", "phi", "theta")
            if f"{a}_{side[0]}" not in log.channels
        ]
        if missing:
            raise CFDDataError(
                f"{folder}: kinematics.t has no column {', '.join(missing)}; "
                "kinematics = 'log' needs the logged angles"
            )
        series = {
            a: LoggedSeries(log.time, log.channel(f"{a}_{side[0]}"))
            for a in ("alpha", "phi", "theta")
        }
        motion = wing_motion(run, side, series)
    else:
        motion = wing_motion(run, side)
    _check_gaps(run.forces.time, t, folder, cycle)
    start = run_start(run.forces.time)
    ref_f = run.forces.resample(t, method="linear")
    Fg = np.stack([ref_f.channel(c) for c in ("Fx", "Fy", "Fz")], -1)
    if run.moments is None:  # the forces only (said in the run's notes)
        Mg = np.zeros_like(Fg)
    else:
        ref_m = run.moments.resample(t, method="linear")
        Mg = np.stack([ref_m.channel(c) for c in ("Mx", "My", "Mz")], -1)
    Mb = motion.body_matrix()
    M_, dM_, _ = motion.rotation(t, 1.0)
    omega_g = angular_velocity(M_, dM_) @ Mb  # body -> global: v_g = Mb^T v_b

    def channels(F, M_pivot):
        """Global force and moment about the wing pivot -> the compared channels."""
        sp = stroke_plane_loads(motion, t, 1.0, F @ Mb.T, M_pivot @ Mb.T)
        return {
            "Fx": F[:, 0],
            "Fy": F[:, 1],
            "Fz": F[:, 2],
            "Mx": M_pivot[:, 0],
            "My": M_pivot[:, 1],
            "Mz": M_pivot[:, 2],
            "P": -np.sum(M_pivot * omega_g, 1),
            **sp,
        }

    reference = channels(Fg, Mg)
    if run.moments is None:
        reference = {k: v for k, v in reference.items() if k not in MOMENT_CHANNELS}

    wing = run.wing

    start_duration = within(
        start_duration, "start_duration [wingbeats]", 0.0, 0.5, CFDDataError, "0: no impulse"
    )
    impulse = start is not None and start_duration > 0
    if impulse and t[0] < start + start_duration:
        notes += (
            f"the start from rest at t = {start:g}: the added-mass impulse of the wing's "
            f"velocities then, spread over {start_duration:g} wingbeats (start_duration)",
        )
    try:
        sections = prepare_rigid(  # once for every co
            motion,
            wing,
            1.0,
            t=t,
            n_span=n_span,
            start=start if impulse else None,
            start_duration=start_duration,
            viscosity=run.setup.nu,
        )
    except UBETError as err:
        flapping = getattr(run.setup, f"motion_{side}")
        raise CFDDataError(
            f"{folder}, {side} wing: {err}"
            + (f" (PARAMS.ini: FlappingMotion_{side}={flapping})" if flapping == "none" else "")
        ) from None
    notes += (
        (f"viscosity nu = {run.setup.nu:g} R^2 f (PARAMS.ini), for the skin friction",)
        if run.setup.nu is not None
        else ("PARAMS.ini gives no viscosity nu: the skin friction cannot be computed",)
    )

    def model(co: Coefficients, induced_velocity=None):
        loads = rigid_loads(sections, 1.0, co, induced_velocity)
        return channels(loads["F_global"][0], loads["M_global"][0])

    units = {
        k: ("rho R^4 f^2" if k[0] in "FLD" else "rho R^5 f^3" if k == "P" else "rho R^5 f^2")
        for k in reference
    }
    moment_notes = (
        f"moments Mx, My, Mz: about the {side}-wing pivot, global frame ("
        + (
            f"WABBIT's moments_{side}wing.t columns 1-3)"
            if run.provenance["solver"] == "WABBIT"
            else f"FLUSI's {run.provenance['layout'].split()[1]} Torque + Torque_unst, referred "
            "to the pivot)"
        ),
        "P: aerodynamic power -omega . M_pivot, omega the wing's rotation relative to the body",
    )
    notes += (
        f"{side} wing, global frame, non-dimensional (rho = R = f = 1)",
        *(moment_notes if run.moments is not None else ()),
        "L, D, M_xi: force normal to the stroke plane, drag against the span axis' motion in "
        "it, moment about the span axis through the pivot (ubet.rigid.stroke_plane_loads), "
        "computed alike for model and reference",
        f"wingbeat {cycle}, {n_time} samples at t = {cycle} + "
        f"{'i' if grid == 'start' else '(i + 1/2)'}/{n_time}, linear interpolation",
    )
    return ReferenceCase(
        name or folder.name,
        t,
        t - cycle,
        reference,
        units,
        model,
        notes,
        {**run.provenance, "cycle": cycle, "side": side, "grid": grid},
        {
            "motion": motion,
            "wing": run.wing,
            "frequency": 1.0,
            "density": 1.0,
            "n_span": n_span,
            "start": start,
            "viscosity": run.setup.nu,
        },
    )


def run_start(times):
    """The time [1/f] at which the run's wing started from rest, or None where the logs do not
    show it. A solver starts a run at t = 0, the wing set moving in a fluid that holds no
    history of it (WABBIT and FLUSI log their first step at t = 0 or one step later): logs
    that begin within 1.5 of their typical steps of t = 0 are such a start (0.0); logs that
    begin later are of a run resumed from saved fields whose earlier logs are not in the
    folder, and what preceded them is not known (None)."""
    times = np.asarray(times, float)
    step = float(np.median(np.diff(times))) if times.size > 1 else 0.0
    return 0.0 if times.size and 0.0 <= times[0] <= 1.5 * step else None


def _check_gaps(times, t, folder, cycle):
    """Refuse a wingbeat in which the logs have a hole (e.g. a restart that resumed later than
    the last written step): more than 5 times the median time step between two samples."""
    inside = times[(times >= t[0] - 1e-9) & (times <= t[-1] + 1e-9)]
    if inside.size < 2:
        raise CFDDataError(f"{folder}: fewer than 2 logged samples in wingbeat {cycle}")
    steps = np.diff(np.r_[times[times < t[0]][-1:], inside, times[times > t[-1]][:1]])
    typical = float(np.median(np.diff(times)))
    k = int(np.argmax(steps))
    if steps[k] > 5.0 * typical:
        raise CFDDataError(
            f"{folder}: the logs have a gap of {steps[k]:.3g} wingbeats (the "
            f"typical step is {typical:.3g}) in wingbeat {cycle}; choose another "
            "cycle or fill the gap"
        )


def _table() -> dict:
    text = resources.files("ubet.io").joinpath("reference_runs.toml").read_text()
    return tomllib.loads(text)


#: the bundled public reference runs: name -> folder under refdata and run_case settings
REFERENCE_RUNS = _table()


def reference_run(key, refdata=DEFAULT_REFDATA, **overrides) -> ReferenceCase:
    """A bundled reference run (a row of ``reference_runs.toml``) with its settings, any of
    them overridden by keyword (:data:`RUN_OPTIONS`)."""
    if key not in REFERENCE_RUNS:
        raise CFDDataError(f"unknown reference run {key!r}; valid: {', '.join(REFERENCE_RUNS)}")
    row = dict(REFERENCE_RUNS[key])
    check_keys(overrides, RUN_OPTIONS, f"reference run {key!r} options", CFDDataError)
    folder = Path(refdata) / row.pop("run")
    notes = (row.pop("description", ""),) + tuple(row.pop("notes", ()))
    return run_case(folder, name=key, notes=notes, **{**row, **overrides})
