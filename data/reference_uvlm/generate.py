"""Generate the UVLM reference cases of this folder with Ptera Software (see README.md here).

Each case is a rigid flat rectangular wing in hover, flapping sinusoidally about a vertical
flapping axis through its root and pitching sinusoidally about a spanwise feather axis. The
script simulates it with Ptera Software's unsteady ring vortex-lattice method (free wake) and
writes, per case NAME:

* ``NAME.toml``: a ubet case file describing the same wing and kinematics (ubet's frames);
* ``NAME.csv``: the UVLM loads of one wing over the last simulated wingbeat, in ubet's frames
  and signs (``t [s], t/T [-], L [N], D [N], M_f [N m], psi [deg], theta_r [deg]``);
* ``NAME_all_cycles.csv``: the same columns for every simulated step, from the start.

and ``summary.csv`` (one row per case: parameters, cycle means per simulated cycle, run time).

Ptera Software is the optional ``reference`` extra of the project (``pip install
'ubet[reference]'``, about 1.3 GB with vtk and mujoco); nothing else in the project needs it.
Run from anywhere:

    python data/reference_uvlm/generate.py [--overwrite] [--only NAME ...] [--out DIR]

Existing output files are never replaced unless ``--overwrite`` is given.

Frames (derivation in README.md). ubet body axes: x left (the span at psi = 0), y backward,
z up (flapping axis, lift). Ptera Software geometry axes G: x aft, y right, z up. The map used
here is the proper rotation ubet x -> G y, ubet y -> G -z, ubet z -> G -x, so the flapping axis
is G x and the small climb "freestream" of the solver (along G +x) flows along ubet -z, i.e.
downward through the stroke plane, with the wake. The wing's intrinsic x-y'-z'' angles are then
(-psi, theta_r - 90 deg, 0): a flap about the flapping axis followed by a pitch about the
rotated span (feather) axis.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

# ---------------------------------------------------------------------------------------------
# Fixed settings (shared by every case)
# ---------------------------------------------------------------------------------------------
SPAN = 0.05                # R, pivot (wing root) to tip [m]
DENSITY = 1.225            # rho [kg/m^3]
NU = 15.06e-6              # kinematic viscosity [m^2/s] (only used by the vortex-core growth model)
CLIMB_SPEED = 0.1          # solver "freestream" [m/s], downward through the stroke plane (hover
                           # proxy: the solver needs a positive speed); about 2% of the mean tip speed
N_CHORDWISE = 5            # panels along the chord (uniform)
N_SPANWISE = 12            # panels along the span (uniform)
STEPS_PER_CYCLE = 100      # time steps per wingbeat (also the CSV sampling)
N_CYCLES = 4               # wingbeats simulated; the last one is written
MAX_WAKE_CYCLES = None     # wake truncation in wingbeats (None: the whole wake is kept)
AIRFOIL = "naca0012"       # Ptera Software uses the mean camber line only: a flat plate


@dataclass(frozen=True)
class CaseSpec:
    """Kinematics and wing of one case.

    psi(t) = (Phi/2) cos(2 pi f t)           (downstroke first: t/T in (0, 1/2))
    theta_r(t) = 90 + (90 - alpha_mid) sin(2 pi f (t + lead T))   [deg]

    ``lead`` > 0 advances the rotation (the wing passes theta_r = 90 deg, i.e. flips, ``lead`` T
    before each stroke reversal), < 0 delays it, 0 is symmetric rotation. ``pivot`` is the
    feather axis position from the leading edge as a fraction of the chord (0: leading edge,
    0.25: quarter chord).
    """

    name: str
    frequency: float        # f [Hz]
    stroke_deg: float       # Phi, peak-to-peak flapping amplitude [deg]
    alpha_mid_deg: float    # geometric AoA at mid-stroke [deg]
    lead: float             # rotation phase lead [T]
    pivot: float            # feather axis from the leading edge [chord]
    aspect_ratio: float     # R / c (one wing)

    @property
    def chord(self) -> float:
        return SPAN / self.aspect_ratio

    @property
    def x_f(self) -> float:
        return self.pivot * self.chord

    @property
    def pitch_amplitude_deg(self) -> float:
        return 90.0 - self.alpha_mid_deg

    @property
    def rotation_phase_deg(self) -> float:
        return 360.0 * self.lead

    def psi_deg(self, t):
        return 0.5 * self.stroke_deg * np.cos(2 * np.pi * self.frequency * t)

    def dpsi(self, t):
        return -0.5 * self.stroke_deg * 2 * np.pi * self.frequency * np.sin(
            2 * np.pi * self.frequency * t)

    def ddpsi(self, t):
        return -0.5 * self.stroke_deg * (2 * np.pi * self.frequency) ** 2 * np.cos(
            2 * np.pi * self.frequency * t)

    def theta_r_deg(self, t):
        return 90.0 + self.pitch_amplitude_deg * np.sin(
            2 * np.pi * self.frequency * t + np.radians(self.rotation_phase_deg))


CASES = (
    CaseSpec("uvlm_base", 25.0, 120.0, 45.0, 0.00, 0.00, 4.0),
    CaseSpec("uvlm_adv", 25.0, 120.0, 45.0, +0.05, 0.00, 4.0),
    CaseSpec("uvlm_del", 25.0, 120.0, 45.0, -0.05, 0.00, 4.0),
    CaseSpec("uvlm_small_stroke", 30.0, 80.0, 60.0, 0.00, 0.25, 3.0),
    CaseSpec("uvlm_large_stroke", 20.0, 140.0, 30.0, +0.05, 0.25, 3.5),
    CaseSpec("uvlm_low_aoa_del", 22.0, 100.0, 35.0, -0.05, 0.25, 3.5),
    CaseSpec("uvlm_high_aoa_adv", 28.0, 130.0, 55.0, +0.05, 0.00, 3.0),   # +0.08 T: see README
    CaseSpec("uvlm_mid", 24.0, 90.0, 40.0, +0.02, 0.25, 4.0),
)


# ---------------------------------------------------------------------------------------------
# The ubet case file
# ---------------------------------------------------------------------------------------------
def _num(x: float) -> str:
    return repr(float(round(x, 12)))


def case_toml(spec: CaseSpec, settings: dict) -> str:
    phase = np.radians(spec.rotation_phase_deg)
    amp = spec.pitch_amplitude_deg
    lead_word = ("advanced" if spec.lead > 0 else "delayed" if spec.lead < 0 else "symmetric")
    desc = (f"UVLM reference: rigid flat rectangular wing AR {spec.aspect_ratio:g}, hover, "
            f"Phi {spec.stroke_deg:g} deg, mid-stroke AoA {spec.alpha_mid_deg:g} deg, rotation "
            f"{lead_word} {abs(spec.lead):g} T, feather axis at {spec.pivot:g} c, "
            f"f {spec.frequency:g} Hz")
    src = (f"pterasoftware {settings['version']} UnsteadyRingVortexLatticeMethodSolver, free "
           f"wake, {settings['n_chordwise']}x{settings['n_spanwise']} panels, "
           f"{settings['steps_per_cycle']} steps per cycle, {settings['n_cycles']} cycles (last "
           f"one in {spec.name}.csv); generated by data/reference_uvlm/generate.py")
    lines = [
        "# UVLM reference case; generated by data/reference_uvlm/generate.py: do not edit by hand.",
        "# The loads of the last simulated wingbeat are in the .csv of the same name.",
        "[case]",
        f'name = "{spec.name}"',
        f'description = "{desc}"',
        f'source = "{src}"',
        "",
        "[conditions]",
        f"frequency = {_num(spec.frequency)}",
        f"density = {_num(DENSITY)}",
        "cg_position = [0.0, 0.0]",
        "",
        "[wing]",
        f"span = {_num(SPAN)}",
        "r_over_R = [0.0, 1.0]",
        f"chord = [{_num(spec.chord)}, {_num(spec.chord)}]",
        f"feather_axis_offset = {_num(spec.x_f)}",
        "",
        "[kinematics]",
        'root_rotation_deg = "free"',
        "",
        "[kinematics.psi_deg]",
        "a0 = 0.0",
        "a = [0.0]",
        f"b = [{_num(0.5 * spec.stroke_deg)}]",
        "",
        "[[kinematics.rotation_deg]]",
        "station = 1.0",
        "a0 = 90.0",
        f"a = [{_num(amp * math.cos(phase))}]",
        f"b = [{_num(amp * math.sin(phase))}]",
        "",
    ]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# The Ptera Software problem
# ---------------------------------------------------------------------------------------------
def build_solver(ps, spec: CaseSpec, settings: dict):
    """The unsteady problem of ``spec`` and its UVLM solver (not yet run)."""
    T = 1.0 / spec.frequency
    x_f = spec.x_f

    def section(**kw):
        return ps.geometry.wing_cross_section.WingCrossSection(
            airfoil=ps.geometry.airfoil.Airfoil(name=AIRFOIL), chord=spec.chord, **kw)

    sections = [section(num_spanwise_panels=settings["n_spanwise"], spanwise_spacing="uniform"),
                section(num_spanwise_panels=None, Lp_Wcsp_Lpp=(0.0, SPAN, 0.0))]
    # Leading edge root at (-x_f, 0, 0): the feather axis at the root (the pivot) is the origin,
    # which is also the airplane's CG, so the solver's moments are about the pivot.
    wing = ps.geometry.wing.Wing(wing_cross_sections=sections, name="wing",
                                 Ler_Gs_Cgs=(-x_f, 0.0, 0.0),
                                 num_chordwise_panels=settings["n_chordwise"],
                                 chordwise_spacing="uniform")
    airplane = ps.geometry.airplane.Airplane(wings=[wing], name=spec.name)
    wcs_movements = [
        ps.movements.wing_cross_section_movement.WingCrossSectionMovement(
            base_wing_cross_section=wcs) for wcs in airplane.wings[0].wing_cross_sections]
    # angle 1 (about G x, the flapping axis) = -psi = (Phi/2) sin(2 pi f t - 90 deg)
    # angle 2 (about the flapped span axis y') = theta_r - 90 = A sin(2 pi f t + phase)
    pitch_amp = spec.pitch_amplitude_deg
    wing_movement = ps.movements.wing_movement.WingMovement(
        base_wing=airplane.wings[0], wing_cross_section_movements=wcs_movements,
        ampAngles_Gs_to_Wn_ixyz=(0.5 * spec.stroke_deg, pitch_amp, 0.0),
        periodAngles_Gs_to_Wn_ixyz=(T, T if pitch_amp else 0.0, 0.0),
        spacingAngles_Gs_to_Wn_ixyz=("sine", "sine", "sine"),
        phaseAngles_Gs_to_Wn_ixyz=(-90.0, spec.rotation_phase_deg if pitch_amp else 0.0, 0.0),
        rotationPointOffset_Gs_Ler=(x_f, 0.0, 0.0),
    )
    airplane_movement = ps.movements.airplane_movement.AirplaneMovement(
        base_airplane=airplane, wing_movements=[wing_movement])
    op = ps.operating_point.OperatingPoint(rho=DENSITY, vCg__E=settings["climb_speed"],
                                           alpha=0.0, beta=0.0, nu=NU)
    op_movement = ps.movements.operating_point_movement.OperatingPointMovement(
        base_operating_point=op)
    wake = ({} if settings["max_wake_cycles"] is None
            else {"max_wake_cycles": settings["max_wake_cycles"]})
    movement = ps.movements.movement.Movement(
        airplane_movements=[airplane_movement], operating_point_movement=op_movement,
        delta_time=T / settings["steps_per_cycle"],
        num_steps=settings["steps_per_cycle"] * settings["n_cycles"], **wake)
    problem = ps.problems.UnsteadyProblem(movement=movement)
    return ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver(
        unsteady_problem=problem)


def wing_state(wing, x_f: float):
    """psi, theta_r [rad] measured on the solver's panels, and the unit vectors e_xi, e_eta,
    e_zeta of ubet's wing frame in geometry axes G, at one time step."""
    panels = wing.panels
    le_root = np.asarray(panels[0, 0].Flpp_G_Cg)
    le_tip = np.asarray(panels[0, -1].Frpp_G_Cg)
    te_tip = np.asarray(panels[-1, -1].Brpp_G_Cg)
    e_xi = (le_tip - le_root) / np.linalg.norm(le_tip - le_root)
    # ubet: e_xi = cos(psi) x + sin(psi) y -> G: (0, cos psi, -sin psi)
    psi = math.atan2(-e_xi[2], e_xi[1])
    e_zeta = np.array([-1.0, 0.0, 0.0])
    e_eta = np.cross(e_zeta, e_xi)
    chord = (te_tip - le_tip) / np.linalg.norm(te_tip - le_tip)
    # ubet: chord (LE -> TE) = -cos(theta_r) e_eta - sin(theta_r) e_zeta
    theta_r = math.atan2(-chord @ e_zeta, -chord @ e_eta)
    pivot = le_root + x_f * chord
    return psi, theta_r, e_xi, e_eta, e_zeta, pivot


def extract_loads(solver, spec: CaseSpec, settings: dict) -> dict:
    """Per time step: t, ubet-frame L, D, M_f and the measured angles, for all steps."""
    dt = solver.delta_time
    rows = {k: [] for k in ("t", "L", "D", "M_f", "psi", "theta_r", "F_xi", "pivot_err")}
    for step, problem in enumerate(solver.steady_problems):
        wing = problem.airplanes[0].wings[0]
        force = np.zeros(3)
        moment = np.zeros(3)   # about the airplane CG = the pivot (origin)
        for panel in np.ravel(wing.panels):
            force += panel.forces_GP1
            moment += panel.moments_GP1_CgP1
        psi, theta_r, e_xi, e_eta, e_zeta, pivot = wing_state(wing, spec.x_f)
        t = step * dt
        dpsi, ddpsi = spec.dpsi(t), spec.ddpsi(t)
        scale = 0.5 * spec.stroke_deg * 2 * np.pi * spec.frequency
        stroke = np.sign(ddpsi) if abs(dpsi) <= 1e-9 * scale else np.sign(dpsi)
        f_zeta, f_eta, m_xi = force @ e_zeta, force @ e_eta, moment @ e_xi
        rows["t"].append(t)
        rows["L"].append(f_zeta)                 # Eq. (18)
        rows["D"].append(-stroke * f_eta)        # Eqs. (19)-(20)
        rows["M_f"].append(stroke * m_xi)        # nose-up positive
        rows["psi"].append(psi)
        rows["theta_r"].append(theta_r)
        rows["F_xi"].append(force @ e_xi)
        rows["pivot_err"].append(float(np.linalg.norm(pivot)))
    return {k: np.asarray(v) for k, v in rows.items()}


def check_kinematics(spec: CaseSpec, loads: dict) -> float:
    """Largest difference [deg] between the solver's measured angles and the prescribed ones."""
    t = loads["t"]
    d_psi = np.degrees(loads["psi"]) - spec.psi_deg(t)
    d_theta = np.degrees(loads["theta_r"]) - spec.theta_r_deg(t)
    return float(max(np.max(np.abs(d_psi)), np.max(np.abs(d_theta))))


def write_csv(path: Path, spec: CaseSpec, loads: dict, settings: dict,
              last_cycle: bool = True) -> None:
    """The loads of the last wingbeat (time from 0 to T) or, with ``last_cycle`` False, of
    every simulated step (time from the start of the run)."""
    n, k = settings["steps_per_cycle"], settings["n_cycles"] - 1
    T = 1.0 / spec.frequency
    if last_cycle:
        sl = slice(k * n, (k + 1) * n)
        t = loads["t"][sl] - k * T
    else:
        sl = slice(0, loads["t"].size)
        t = loads["t"]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t [s]", "t/T [-]", "L [N]", "D [N]", "M_f [N m]", "psi [deg]",
                    "theta_r [deg]"])
        for i in range(t.size):
            w.writerow([f"{t[i]:.10g}", f"{t[i] / T:.10g}", f"{loads['L'][sl][i]:.8e}",
                        f"{loads['D'][sl][i]:.8e}", f"{loads['M_f'][sl][i]:.8e}",
                        f"{np.degrees(loads['psi'][sl][i]):.8f}",
                        f"{np.degrees(loads['theta_r'][sl][i]):.8f}"])


def cycle_means(loads: dict, settings: dict) -> dict:
    n, m = settings["steps_per_cycle"], settings["n_cycles"]
    out = {}
    for name in ("L", "D", "M_f"):
        out[name] = [float(np.mean(loads[name][k * n:(k + 1) * n])) for k in range(m)]
    last, prev = (slice((m - 1) * n, m * n), slice((m - 2) * n, (m - 1) * n)) if m > 1 else (None,) * 2
    if last is not None:
        L1, L0 = loads["L"][last], loads["L"][prev]
        out["L_cycle_rms_change"] = float(np.sqrt(np.mean((L1 - L0) ** 2)) /
                                          np.sqrt(np.mean(L1 ** 2)))
    return out


def sign_check(ps) -> None:
    """Print the solver's loads for a flat plate translating at +10 deg AoA (static geometry,
    unsteady solver, prescribed wake): lift must come out along G +z (up) and the induced drag
    along the freestream (G +x), which checks that ``panel.forces_GP1`` are the forces on the
    wing in geometry axes."""
    def plate(pitch_deg, alpha_deg):
        sections = [ps.geometry.wing_cross_section.WingCrossSection(
                        airfoil=ps.geometry.airfoil.Airfoil(name=AIRFOIL), chord=0.0125,
                        num_spanwise_panels=8, spanwise_spacing="uniform"),
                    ps.geometry.wing_cross_section.WingCrossSection(
                        airfoil=ps.geometry.airfoil.Airfoil(name=AIRFOIL), chord=0.0125,
                        num_spanwise_panels=None, Lp_Wcsp_Lpp=(0.0, SPAN, 0.0))]
        wing = ps.geometry.wing.Wing(wing_cross_sections=sections,
                                     angles_Gs_to_Wn_ixyz=(0.0, pitch_deg, 0.0),
                                     num_chordwise_panels=4, chordwise_spacing="uniform")
        airplane = ps.geometry.airplane.Airplane(wings=[wing])
        wm = ps.movements.wing_movement.WingMovement(
            base_wing=airplane.wings[0], wing_cross_section_movements=[
                ps.movements.wing_cross_section_movement.WingCrossSectionMovement(
                    base_wing_cross_section=x) for x in airplane.wings[0].wing_cross_sections])
        am = ps.movements.airplane_movement.AirplaneMovement(base_airplane=airplane,
                                                             wing_movements=[wm])
        op = ps.operating_point.OperatingPoint(rho=DENSITY, vCg__E=5.0, alpha=alpha_deg)
        movement = ps.movements.movement.Movement(
            airplane_movements=[am], num_chords=10,
            operating_point_movement=ps.movements.operating_point_movement.
            OperatingPointMovement(base_operating_point=op))
        solver = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver(
            unsteady_problem=ps.problems.UnsteadyProblem(movement=movement))
        solver.run(prescribed_wake=True, calculate_streamlines=False, show_progress=False)
        last = solver.steady_problems[-1].airplanes[0].wings[0]
        force = sum(np.asarray(p.forces_GP1) for p in np.ravel(last.panels))
        q = 0.5 * DENSITY * 5.0**2 * SPAN * 0.0125
        chord_dir = np.round(np.asarray(last.WnX_G), 3)
        print(f"plate pitch {pitch_deg:+g} deg, operating-point alpha {alpha_deg:+g} deg: "
              f"freestream (G) {np.round(op.vInf_GP1__E, 3)}, chord LE->TE (G) {chord_dir}, "
              f"force (G) {force} N, C_z = {force[2] / q:.4f}")
    plate(10.0, 0.0)    # leading edge up: chord LE->TE points aft and down
    plate(0.0, 10.0)    # the same AoA from the freestream direction
    plate(-10.0, 0.0)   # negative AoA


# ---------------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------------
def parse_args(argv=None):
    p = argparse.ArgumentParser(
        description="Generate the UVLM (Ptera Software) reference cases: NAME.toml (ubet case "
                    "file) and NAME.csv (loads of one wing over the last wingbeat) per case, "
                    "and summary.csv. Needs pterasoftware installed (the 'reference' extra).",
        epilog="Cases: " + ", ".join(c.name for c in CASES))
    p.add_argument("--out", type=Path, default=HERE, help="output folder (default: this folder)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    p.add_argument("--only", nargs="+", metavar="NAME", help="run only these cases")
    p.add_argument("--n-chordwise", type=int, default=N_CHORDWISE,
                   help=f"chordwise panels (default {N_CHORDWISE})")
    p.add_argument("--n-spanwise", type=int, default=N_SPANWISE,
                   help=f"spanwise panels (default {N_SPANWISE})")
    p.add_argument("--steps-per-cycle", type=int, default=STEPS_PER_CYCLE,
                   help=f"time steps per wingbeat (default {STEPS_PER_CYCLE})")
    p.add_argument("--cycles", type=int, default=N_CYCLES,
                   help=f"wingbeats simulated, the last one written (default {N_CYCLES})")
    p.add_argument("--max-wake-cycles", type=int, default=MAX_WAKE_CYCLES,
                   help="truncate the wake to this many wingbeats (default: keep it all)")
    p.add_argument("--climb-speed", type=float, default=CLIMB_SPEED,
                   help=f"solver freestream, downward through the stroke plane [m/s] "
                        f"(default {CLIMB_SPEED})")
    p.add_argument("--no-summary", action="store_true", help="do not write summary.csv")
    p.add_argument("--sign-check", action="store_true",
                   help="only print the solver's loads for a plate translating at +-10 deg AoA "
                        "(the frame check of README.md) and exit")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        from importlib.metadata import version

        import pterasoftware as ps
    except ImportError:
        print("error: pterasoftware is not installed; install the optional extra: "
              "pip install 'ubet[reference]' (or pip install pterasoftware)", file=sys.stderr)
        return 2
    if args.sign_check:
        sign_check(ps)
        return 0
    names = [c.name for c in CASES]
    if args.only:
        unknown = [n for n in args.only if n not in names]
        if unknown:
            print(f"error: unknown case(s) {', '.join(unknown)}; valid: {', '.join(names)}",
                  file=sys.stderr)
            return 2
    specs = [c for c in CASES if not args.only or c.name in args.only]
    if args.cycles < 2 or args.steps_per_cycle < 20 or args.n_chordwise < 1 or args.n_spanwise < 1:
        print("error: need --cycles >= 2, --steps-per-cycle >= 20 and at least one panel each "
              "way", file=sys.stderr)
        return 2
    settings = {"version": version("pterasoftware"), "n_chordwise": args.n_chordwise,
                "n_spanwise": args.n_spanwise, "steps_per_cycle": args.steps_per_cycle,
                "n_cycles": args.cycles, "max_wake_cycles": args.max_wake_cycles,
                "climb_speed": args.climb_speed}
    args.out.mkdir(parents=True, exist_ok=True)
    targets = [args.out / f"{s.name}{ext}" for s in specs
               for ext in (".toml", ".csv", "_all_cycles.csv")]
    if not args.no_summary:
        targets.append(args.out / "summary.csv")
    existing = [str(p) for p in targets if p.exists()]
    if existing and not args.overwrite:
        print(f"error: {len(existing)} output file(s) exist (first: {existing[0]}); pass "
              "--overwrite to replace them", file=sys.stderr)
        return 2

    summary = []
    for spec in specs:
        solver = build_solver(ps, spec, settings)
        t0 = time.process_time()
        w0 = time.perf_counter()
        solver.run(prescribed_wake=False, calculate_streamlines=False, show_progress=False)
        cpu, wall = time.process_time() - t0, time.perf_counter() - w0
        loads = extract_loads(solver, spec, settings)
        err = check_kinematics(spec, loads)
        if err > 1e-6:
            print(f"error: {spec.name}: the solver's wing angles differ from the prescribed ones "
                  f"by {err:.3g} deg", file=sys.stderr)
            return 1
        pivot_err = float(np.max(loads["pivot_err"]))
        if pivot_err > 1e-9:
            print(f"error: {spec.name}: the pivot moved by {pivot_err:.3g} m", file=sys.stderr)
            return 1
        (args.out / f"{spec.name}.toml").write_text(case_toml(spec, settings))
        write_csv(args.out / f"{spec.name}.csv", spec, loads, settings)
        write_csv(args.out / f"{spec.name}_all_cycles.csv", spec, loads, settings,
                  last_cycle=False)
        means = cycle_means(loads, settings)
        row = {"name": spec.name, "frequency [Hz]": spec.frequency,
               "Phi [deg]": spec.stroke_deg, "alpha_mid [deg]": spec.alpha_mid_deg,
               "rotation_lead [T]": spec.lead, "feather_axis [c]": spec.pivot,
               "AR [-]": spec.aspect_ratio, "chord [m]": spec.chord,
               "cpu [s]": round(cpu, 1), "wall [s]": round(wall, 1),
               "L_last [N]": means["L"][-1], "D_last [N]": means["D"][-1],
               "M_f_last [N m]": means["M_f"][-1],
               "L_cycles [N]": " ".join(f"{v:.6g}" for v in means["L"]),
               "D_cycles [N]": " ".join(f"{v:.6g}" for v in means["D"]),
               "L_rms_change_last_two [-]": means["L_cycle_rms_change"],
               "max_angle_error [deg]": err}
        summary.append(row)
        print(f"{spec.name}: cpu {cpu:.1f} s, wall {wall:.1f} s; mean L per cycle "
              f"{', '.join(f'{v:.4g}' for v in means['L'])} N; mean D last "
              f"{means['D'][-1]:.4g} N; last-two-cycle rms change of L "
              f"{means['L_cycle_rms_change']:.2%}", flush=True)
    if not args.no_summary and summary:
        write_summary(args.out / "summary.csv", summary)
    return 0


def write_summary(path: Path, rows: list[dict]) -> None:
    """Write ``rows`` to summary.csv, keeping the rows of other known cases already there (so
    that ``--only`` updates just the cases it ran), in the order of CASES."""
    known = {c.name: i for i, c in enumerate(CASES)}
    merged = {}
    if path.exists():
        with path.open(newline="") as fh:
            for old in csv.DictReader(fh):
                if old.get("name") in known and list(old) == list(rows[0]):
                    merged[old["name"]] = old
    merged.update({r["name"]: r for r in rows})
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(merged[n] for n in sorted(merged, key=known.__getitem__))


if __name__ == "__main__":
    sys.exit(main())
