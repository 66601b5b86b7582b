"""The public reference cases of ``../shared/refdata`` set up for UBET: kinematics, wing,
reference channels on a model time grid, and the model of the same channels as a function of
the coefficients. Used by the validation script and by calibration.

Cases (refdata README sections): 1a bumblebee (WABBIT, forward flight), 1b housefly (WABBIT,
single wing), 2 robotic fly (measured, hover), 3 two-dimensional flapping plate (Re 75).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import forces
from ..coefficients import Coefficients
from ..errors import CFDDataError
from ..frames import stroke_sign
from ..geometry import WingGeometry
from ..kinematics import FourierSeries, Kinematics, LoggedSeries
from .reference import read_flapping_plate, read_robofly_csv
from ..rigid import angular_velocity, simulate_rigid, stroke_plane_loads
from ..simulate import COMPONENTS, Case, Conditions, Discretisation, section_loads, simulate
from .wabbit import read_run, wing_motion

__all__ = ["DEFAULT_REFDATA", "ReferenceCase", "bumblebee", "housefly",
           "robofly", "flapping_plate", "metrics", "ALL"]

DEFAULT_REFDATA = Path(os.environ.get("UBET_REFDATA") or
                       Path(__file__).resolve().parents[3] / "shared" / "refdata")
QSM = "adaptive-cfd__QSM-insects"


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
    setup: dict = field(default_factory=dict, repr=False)  # motion, wing, frequency, density


def _wabbit_case(name, folder, cycle, n_time, n_span, kinematics, notes, grid="start"):
    run = read_run(folder)
    motion = wing_motion(run, "right")
    if kinematics == "log":
        k = run.kinematics
        keep = k.time < run.setup.time_max
        series = {a: LoggedSeries(k.time[keep], k.channel(f"{a}_r")[keep])
                  for a in ("alpha", "phi", "theta")}
        motion = dataclasses.replace(motion, **series)
        notes = notes + ("kinematics: the angles the solver logged (kinematics.t), splined",)
    forces_ = run.forces
    if grid == "start":   # the metric grid of the accuracy comparison: t = k + i/n
        t = cycle + np.arange(n_time) / n_time
    elif grid == "mid":
        t = cycle + (np.arange(n_time) + 0.5) / n_time
    else:
        raise CFDDataError(f"grid must be 'start' or 'mid', got {grid!r}")
    if t[-1] >= forces_.time[-1] or t[0] < forces_.time[0]:
        raise CFDDataError(f"{folder}: wingbeat {cycle} is not covered by the logs "
                           f"(t = {forces_.time[0]:g} .. {forces_.time[-1]:g})")
    # linear interpolation of the raw logs (restarts resolved, the last written value kept): a
    # spline would carry the spike of a solver's last row into the neighbouring samples
    ref_f = forces_.resample(t, method="linear")
    ref_m = run.moments.resample(t, method="linear")
    Fg = np.stack([ref_f.channel(c) for c in ("Fx", "Fy", "Fz")], -1)
    Mg = np.stack([ref_m.channel(c) for c in ("Mx", "My", "Mz")], -1)
    Mb = motion.body_matrix()
    M_, dM_, _ = motion.rotation(t, 1.0)
    omega_g = angular_velocity(M_, dM_) @ Mb           # body -> global: v_g = Mb^T v_b

    def channels(F, M_pivot):
        """Global force and moment about the wing pivot -> the compared channels."""
        sp = stroke_plane_loads(motion, t, 1.0, F @ Mb.T, M_pivot @ Mb.T)
        return {"Fx": F[:, 0], "Fy": F[:, 1], "Fz": F[:, 2], "Mx": M_pivot[:, 0],
                "My": M_pivot[:, 1], "Mz": M_pivot[:, 2], "P": -np.sum(M_pivot * omega_g, 1),
                **sp}

    reference = channels(Fg, Mg)

    def model(co: Coefficients, induced_velocity=None):
        ds = simulate_rigid(motion, run.wing, 1.0, 1.0, co, t=t, n_span=n_span,
                            induced_velocity=induced_velocity).sel(component="total")
        return channels(ds.F_global.values, ds.M_global.values)

    units = {k: ("rho R^4 f^2" if k[0] in "FLD" else "rho R^5 f^3" if k == "P"
                 else "rho R^5 f^2") for k in reference}
    notes = notes + (
        "right wing, global frame, non-dimensional (rho = R = f = 1)",
        "moments Mx, My, Mz: about the right-wing pivot, global frame. WABBIT's "
        "moments_rightwing.t columns 1-3 are about the pivot: -omega . M of both wings gives the "
        "bumblebee's aero_power.t to 1e-5 (the housefly's to 3%), about the body centre not",
        "P: aerodynamic power -omega . M_pivot, omega the wing's rotation relative to the body",
        "L, D, M_xi: force normal to the stroke plane, drag against the span axis' motion in "
        "it, moment about the span axis through the pivot (ubet.rigid.stroke_plane_loads), "
        "computed alike for model and reference",
        f"wingbeat {cycle}, {n_time} samples at t = {cycle} + "
        f"{'i' if grid == 'start' else '(i + 1/2)'}/{n_time}, linear interpolation",
    )
    return ReferenceCase(name, t, t - cycle, reference, units, model, notes,
                         {"folder": str(folder), **run.provenance},
                         {"motion": motion, "wing": run.wing, "frequency": 1.0, "density": 1.0})


def bumblebee(refdata=DEFAULT_REFDATA, cycle=2, n_time=200, n_span=40, grid="start"):
    """Refdata 1a: WABBIT bumblebee, tethered forward flight; the last full wingbeat."""
    return _wabbit_case("bumblebee", Path(refdata) / QSM / "example_CFD_data", cycle, n_time,
                        n_span, "ini", ("kinematics: bumblebee_new_kinematics.ini (Fourier)",),
                        grid)


def housefly(refdata=DEFAULT_REFDATA, cycle=1, n_time=200, n_span=40, grid="start"):
    """Refdata 1b: WABBIT housefly single wing. The Hermite ini does not reproduce the logged
    feathering angle before the restart at t = 1.8967 (advanced there by 0.02 T), so the model
    is driven by the logged angles."""
    return _wabbit_case("housefly", Path(refdata) / QSM / "phi120.00_phim20.00_dTau0.05", cycle,
                        n_time, n_span, "log",
                        ("the kinematics ini named in PARAMS.ini (kine.ini) is missing",), grid)


# Muijres et al. 2014 steady wingbeat, Ke et al.'s Fourier fits (refdata README F.1)
_ROBOFLY_STROKE = (3.9008, [4.2642, -2.9492, 0.3639, 0.2098], [65.0445, 3.5806, 0.1319, 0.7844])
_ROBOFLY_ROT = (4.2936, [59.6529, 1.6095, 9.8057, 5.8064, -2.8749, 0.6686, -0.6137, -1.0007],
                [1.8536, 5.1852, -8.4569, 3.9562, -3.0337, -2.8771, 0.8649, 0.0771])
_ROBOFLY_T0 = 0.0052824335  # s, time origin of the kinematics relative to the force data


def robofly(refdata=DEFAULT_REFDATA, n_time=400, n_span=60):
    """Refdata 2: measured robotic-fly forces (both wings, body weights) of Muijres et al. 2014
    against the hover model on Ke et al.'s kinematics fits and planform."""
    path = Path(refdata) / ("xijunke__Conceptual-design-and-application-of-insect-bioinspired-"
                            "FWMAV") / "aeroforce_for_steady_wingbeat_sheet1.csv"
    data = read_robofly_csv(path)
    f = data.frequency
    # stroke phi -> the paper's psi; rotation psi_rot with AoA = 90 deg - psi_rot sign(phi'),
    # i.e. theta_r = 90 deg - psi_rot on both half strokes (the paper's Eq. for theta)
    a0, a, b = _ROBOFLY_STROKE
    shift = 2 * np.pi * f * _ROBOFLY_T0
    psi = _shifted(a0, a, b, shift)
    r0, ra, rb = _ROBOFLY_ROT
    rot = _shifted(90.0 + r0, ra, rb, shift)  # theta_r = 90 + [..] since psi_rot = -[..]
    kin = Kinematics(psi, (1.0,), (rot,), root_rotation=None)  # rigid, untwisted wing
    wing = _fruitfly_wing()
    case = Case(kin, wing, Conditions(f), Coefficients(), Discretisation(n_time, n_span),
                name="robofly")
    t = np.arange(n_time) / (n_time * f)
    ref = data.resample(t, method="cubic", periodic=True)
    weight = 1.8e-6 * 9.81

    def model(co, induced_velocity=None):
        iv = True if induced_velocity is None else induced_velocity
        ds = simulate(dataclasses.replace(case, coefficients=co, induced_velocity=iv),
                      engine="numpy").sel(component="total")
        return {"F_vertical": 2.0 * ds.Z.values / weight}

    reference = {"F_vertical": -ref.channel("Fz")}
    notes = ("two wings (the data are probably both wings; lateral forces cancel)",
             "vertical force = -Fz of the file (the source code negates Fz; its mean is about "
             "-1 body weight); the horizontal channels are not compared: their frame and sign "
             "are undocumented",
             "kinematics: Ke et al.'s Fourier fits, time origin t0 = 5.2824 ms, no deviation, "
             "no twist, horizontal stroke plane; hover with the induced velocity of Eq. (1)",
             "wing: R = 3.004 mm from a root offset of 0.3289 mm, Ke et al.'s chord "
             "polynomial, feather axis at 0.3567 c")
    return ReferenceCase("robofly", t, t * f, reference, {"F_vertical": "m_body g"}, model,
                         notes, {"source": str(path), **dict(data.provenance)})


def _shifted(a0, a, b, phase):
    """Degrees series a0 + sum a_i sin(i w t) + b_i cos(i w t) evaluated at t + t0."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    i = np.arange(1, a.size + 1)
    c, s = np.cos(i * phase), np.sin(i * phase)
    return FourierSeries.from_degrees(a0, a * c - b * s, b * c + a * s)


def _fruitfly_wing(n=41):
    x_root, length = 0.3289e-3, 3.004e-3
    span = x_root + length
    rh = np.linspace(0.0, 1.0, n)
    poly = [-40.83, 87.2, -59.43, 11.86, -3.754, 4.938, -5.782e-5]
    c = np.clip(np.polyval(poly, rh), 0.0, None) * 0.8854e-3
    c[-1] = 0.0
    r = (x_root + rh * length) / span
    r_over_R = np.r_[0.0, r]
    chord = np.r_[0.0, c]
    chord[1] = 0.0
    return WingGeometry(span, r_over_R, chord, 0.356737 * chord)


def flapping_plate(refdata=DEFAULT_REFDATA, source="EXP", n_time=400, cycle=3):
    """Refdata 3: the 2D hovering plate of Wang, Birch & Dickinson 2004 (Re 75), per unit span.

    x(t) = 1.4 c cos(2 pi f t), chord angle alpha(t) = pi/2 + pi/4 sin(2 pi f t), c = 1,
    f = 0.25; the section model is :func:`ubet.simulate.section_loads` with the 2D motion
    (V_T = |x'|, theta_r = alpha, a_n = x'' sin(theta_r) + (c/2) theta_r'', no induced flow),
    normalised like the data: C_L = L / (rho/2 U_max^2 c 1.2), C_D = D / (... 1.4)."""
    folder = Path(refdata) / "barbagroup__petibm-examples"
    cl = read_flapping_plate(folder / f"CL_{source}.dat", drop_unordered=True)
    cd = read_flapping_plate(folder / f"CD_{source}.dat", drop_unordered=True)
    f, c, amp = 0.25, 1.0, 1.4
    t = (cycle + np.arange(n_time) / n_time) / f
    w = 2 * np.pi * f
    x = amp * np.cos(w * t)
    dx, ddx = -amp * w * np.sin(w * t), -amp * w**2 * np.cos(w * t)
    th = np.pi / 2 + np.pi / 4 * np.sin(w * t)
    dth, ddth = np.pi / 4 * w * np.cos(w * t), -np.pi / 4 * w**2 * np.sin(w * t)
    u_max = w * amp
    stroke = stroke_sign(dx, ddx)
    del x

    def model(co, induced_velocity=None):
        sin_r, cos_r = np.sin(th), np.cos(th)
        theta = forces.geometric_aoa(th, stroke)
        a_n = forces.added_mass_acceleration(1.0, c, 0.0, 0.0 * dx, ddx, sin_r, cos_r, ddth)
        out = section_loads(theta, sin_r, cos_r, stroke, np.abs(dx), dth, a_n, None, c, 0.0,
                            1.0, co)
        fz = sum(out[k][0] for k in COMPONENTS)
        fe = sum(out[k][1] for k in COMPONENTS)
        q = 0.5 * u_max**2 * c
        return {"C_L": fz / (q * 1.2), "C_D": -stroke * fe / (q * 1.4)}

    tt = t * f
    reference = {"C_L": np.interp(tt, cl.time, cl.channel("C_L")),
                 "C_D": np.interp(tt, cd.time, cd.channel("C_D"))}
    notes = ("two-dimensional: the per-unit-span section model, no induced velocity",
             f"digitised {source} data, wingbeat {cycle}, linearly interpolated",
             "x(t) and alpha(t) from the repository's scripts (refdata README section 3)")
    return ReferenceCase(f"plate_{source}", t, tt - cycle, reference, {"C_L": "1", "C_D": "1"},
                         model, notes, {"CL": dict(cl.provenance), "CD": dict(cd.provenance)})


def metrics(model: dict, reference: dict) -> dict:
    """Per channel: normalised RMS error RMS(model - ref) / RMS(ref), cycle means and the
    cycle-mean error (model - ref)."""
    out = {}
    for ch, ref in reference.items():
        m = model[ch]
        out[ch] = {
            "nrmse": float(np.sqrt(np.mean((m - ref) ** 2)) / np.sqrt(np.mean(ref**2))),
            "mean_ref": float(np.mean(ref)), "mean_model": float(np.mean(m)),
            "mean_error": float(np.mean(m) - np.mean(ref)),
            "corr": float(np.corrcoef(m, ref)[0, 1]),
        }
    return out


ALL = {"bumblebee": bumblebee, "housefly": housefly, "robofly": robofly,
       "plate_EXP": flapping_plate}
