"""The reference cases set up for UBET (needs ../shared/refdata): frame conventions against the
solver's own log, and the baseline's sanity."""

import numpy as np
import pytest
from conftest import REFDATA

from ubet import Coefficients
from ubet.io.refcases import ALL, QSM
from ubet.io.wabbit import read_run, wing_motion

pytestmark = pytest.mark.skipif(
    not REFDATA.is_dir(),
    reason=f"reference data not found at {REFDATA}: these tests need ../shared/refdata",
)


@pytest.mark.parametrize(
    "folder, t_min", [("example_CFD_data", 0.0), ("phi120.00_phim20.00_dTau0.05", 1.8967)]
)
def test_wing_angular_velocity_matches_the_solver_log(folder, t_min):
    """FLUSI's rotation matrices rebuilt from the angles give the wing angular velocity the
    solver logged (rot_rel_r_w, wing frame). For the housefly only after the restart at
    t = 1.8967, before which the logged feathering angle differs from the ini (see VALIDATION)."""
    run = read_run(REFDATA / QSM / folder)
    k = run.kinematics
    keep = (k.time >= t_min) & (k.time < run.setup.time_max)
    t = k.time[keep]
    M, dM, _ = wing_motion(run, "right").rotation(t, 1.0)
    W = M @ np.swapaxes(dM, 1, 2)
    omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)
    logged = np.stack([k.channel(f"rot_rel_r_w_{a}")[keep] for a in "xyz"], -1)
    assert np.max(np.abs(omega - logged)) < 1e-5 * np.max(np.abs(logged))


@pytest.mark.parametrize("name", list(ALL))
def test_reference_cases_build_and_the_model_follows_the_data(name):
    case = ALL[name](REFDATA, n_time=200)
    model = case.model(Coefficients())
    for ch, ref in case.reference.items():
        assert np.all(np.isfinite(model[ch])) and np.all(np.isfinite(ref))
        # forces: same sign convention and phase (a sign or frame error gives a negative
        # correlation). Moments are not asserted: their reference point is undocumented and
        # the feather moment is poorly modelled (VALIDATION.md reports them as they are).
        if ch[0] in "FLDC":
            assert np.corrcoef(model[ch], ref)[0, 1] > 0.5, ch


def test_robofly_mean_vertical_force_supports_the_weight():
    case = ALL["robofly"](REFDATA, n_time=200)
    mean = float(np.mean(case.model(Coefficients())["F_vertical"]))
    assert mean == pytest.approx(float(np.mean(case.reference["F_vertical"])), rel=0.1)


def test_wabbit_wing_moments_are_about_the_pivot():
    """The solver's aerodynamic power (aero_power.t, all wings) equals -omega . M summed over
    both bumblebee wings when moments_*wing.t hold the moments about each wing's pivot: the
    reference point assumed by ubet.io.refcases (about the body centre it is far off)."""
    from ubet.io.wabbit import read_t_file
    from ubet.rigid import angular_velocity

    folder = REFDATA / QSM / "example_CFD_data"
    run = read_run(folder)
    t = np.linspace(2.0, 2.995, 200)
    power = read_t_file(
        folder / "aero_power.t",
        names=["P_aero", "P_inertial"],
        units={"P_aero": "rho R^5 f^3", "P_inertial": "rho R^5 f^3"},
        restarts="supersede",
    )
    p_ref = np.interp(t, power.time, power.channel("P_aero"))
    total, total_centre = 0.0, 0.0
    for side in ("right", "left"):
        motion = wing_motion(run, side)
        moments = read_t_file(
            folder / f"moments_{side}wing.t",
            names=["Mx", "My", "Mz", "Mx_iw", "My_iw", "Mz_iw"],
            restarts="supersede",
        )
        M = np.stack(
            [np.interp(t, moments.time, moments.channel(c)) for c in ("Mx", "My", "Mz")], -1
        )
        forces = read_t_file(
            folder / f"forces_{side}wing.t", names=["Fx", "Fy", "Fz"], restarts="supersede"
        )
        F = np.stack([np.interp(t, forces.time, forces.channel(c)) for c in ("Fx", "Fy", "Fz")], -1)
        Mb = motion.body_matrix()
        Mw, dMw, _ = motion.rotation(t, 1.0)
        omega_g = angular_velocity(Mw, dMw) @ Mb
        total = total - np.sum(M * omega_g, 1)
        lever = Mb.T @ np.asarray(motion.pivot)  # body centre -> pivot, global frame
        total_centre = total_centre - np.sum((M - np.cross(lever, F)) * omega_g, 1)
    rms = np.sqrt(np.mean(p_ref**2))
    assert np.sqrt(np.mean((total - p_ref) ** 2)) < 1e-4 * rms
    assert np.sqrt(np.mean((total_centre - p_ref) ** 2)) > 0.1 * rms
