"""The spline coefficient curves (local cubic B-splines over the angle of attack): the plate's
symmetries and C_D >= 0 hold for any admissible weights, the prior centre is Dickinson's
curves, the forward model is linear in the weights (the unit-response reduction is exact) on
every backend, and the calibration accepts the family."""

import textwrap

import numpy as np
import pytest
from conftest import DICKINSON_PARAMS, REFDATA, make_case, quarter_ellipse

from ubet import Coefficients
from ubet.backend import NUMPY
from ubet.coefficients import lift_drag, spline_curves
from ubet.errors import CoefficientError

ANGLES = np.radians(np.linspace(-270.0, 450.0, 4001))
RNG = np.random.default_rng(7)


def random_weights(n, rng=RNG):
    return rng.normal(0.0, 1.0, n - 1), rng.uniform(0.0, 3.0, n + 1)


def curves(a, wl, wd, derivatives=False):
    return spline_curves(a, wl, wd, xp=NUMPY, derivatives=derivatives)


@pytest.mark.parametrize("n", [2, 3, 4, 6, 9, 12])
def test_symmetries_hold_for_any_weights(n):
    wl, wd = random_weights(n)
    cl, cd, _, _ = curves(ANGLES, wl, wd)
    for other, sign in ((-ANGLES, -1.0), (np.pi - ANGLES, -1.0), (ANGLES + np.pi, 1.0)):
        ocl, ocd, _, _ = curves(other, wl, wd)
        assert np.max(np.abs(ocl - sign * cl)) <= 1e-12
        assert np.max(np.abs(ocd - cd)) <= 1e-12
    ends = curves(np.radians([0.0, 90.0, 180.0, -90.0]), wl, wd)[0]
    assert np.max(np.abs(ends)) <= 1e-12


@pytest.mark.parametrize("n", [2, 4, 6, 9])
def test_derivatives_are_continuous_and_match_finite_differences(n):
    wl, wd = random_weights(n)
    cl, cd, dcl, dcd = curves(ANGLES, wl, wd, derivatives=True)
    h = 1e-6
    up, down = curves(ANGLES + h, wl, wd), curves(ANGLES - h, wl, wd)
    assert np.max(np.abs((up[0] - down[0]) / (2 * h) - dcl)) <= 1e-6 * np.max(np.abs(dcl))
    assert np.max(np.abs((up[1] - down[1]) / (2 * h) - dcd)) <= 1e-6 * np.max(np.abs(dcd))
    # no kink at the folds 0, 90, 180 deg (C2 curves): one-sided slopes agree
    for a0 in np.radians([0.0, 90.0, 180.0]):
        left = curves(np.array([a0 - 1e-7]), wl, wd, True)
        right = curves(np.array([a0 + 1e-7]), wl, wd, True)
        assert abs(left[2][0] - right[2][0]) <= 1e-4 and abs(left[3][0] - right[3][0]) <= 1e-4


@pytest.mark.parametrize("n", [2, 3, 6, 9])
def test_drag_is_nonnegative_and_each_function_is_local(n):
    h = 90.0 / n
    deg = np.degrees(ANGLES)
    for j in range(n + 1):
        wd = np.zeros(n + 1)
        wd[j] = 1.0
        cd = curves(ANGLES, np.zeros(n - 1), wd)[1]
        assert cd.min() >= 0.0
        # zero farther than 2 knot steps from every image of its knot (j h + 180 m, -j h + 180 m)
        centres = np.concatenate(
            [j * h + 180.0 * np.arange(-3, 4), -j * h + 180 * np.arange(-3, 4)]
        )
        dist = np.min(np.abs(deg[:, None] - centres[None, :]), axis=1)
        assert np.all(cd[dist >= 2 * h + 1e-9] == 0.0) and np.all(cd[dist < 2 * h - 1e-9] > 0.0)
    for _ in range(20):
        wl, wd = random_weights(n)
        wd[RNG.random(n + 1) < 0.5] = 0.0  # zeros on the boundary of the admissible set
        assert curves(ANGLES, wl, wd)[1].min() >= 0.0


def test_prior_centre_is_dickinson_within_the_basis_error():
    from calib.priors import SPLINE_INTERVALS, spline_names, spline_prior_means

    a = np.radians(np.linspace(0.0, 90.0, 181))
    cl, cd, _, _ = lift_drag(a, *Coefficients().lift_drag_params(), xp=NUMPY)
    n = SPLINE_INTERVALS
    p = spline_prior_means(n)
    names = spline_names(n)
    assert all(p[k] >= 0 for k in names[n - 1 :])
    scl, scd, _, _ = curves(a, [p[k] for k in names[: n - 1]], [p[k] for k in names[n - 1 :]])
    # Dickinson's C_L(90 deg) = 0.10 is not 0: the basis (C_L(90) = 0 exactly) misses it there
    assert np.max(np.abs(scl - cl)) <= abs(cl[-1]) + 0.005
    assert np.sqrt(np.mean((scl - cl) ** 2)) <= 0.025
    assert np.max(np.abs(scd - cd)) <= 0.025
    # and the error falls with more knots
    p9 = spline_prior_means(9)
    n9 = spline_names(9)
    scd9 = curves(a, [p9[k] for k in n9[:8]], [p9[k] for k in n9[8:]])[1]
    assert np.max(np.abs(scd9 - cd)) < np.max(np.abs(scd - cd))


def test_lift_drag_adds_the_spline_weights_after_the_harmonics():
    wl, wd = random_weights(6)
    co = Coefficients(cl0=0.0, cl1=0.0, cd0=0.0, cd1=0.0, cl_spline=wl, cd_spline=wd)
    got = lift_drag(ANGLES, *co.lift_drag_params(), xp=NUMPY)
    ref = curves(ANGLES, wl, wd, derivatives=True)
    for g, r in zip(got, ref):
        assert np.max(np.abs(g - r)) <= 1e-12
    # the literature curves plus a spline: the sum
    both = lift_drag(ANGLES, *Coefficients(cl_spline=wl, cd_spline=wd).lift_drag_params(), xp=NUMPY)
    lit = lift_drag(ANGLES, *Coefficients().lift_drag_params(), xp=NUMPY)
    assert np.max(np.abs(both[1] - lit[1] - ref[1])) <= 1e-12


@pytest.mark.parametrize(
    "fields, match",
    [
        ({"cd_spline": (1.0, 2.0)}, "n \\+ 1 >= 3 weights of C_D"),
        ({"cd_spline": (1.0, 2.0, 3.0, 4.0)}, "got 4 and 0"),
        ({"cl_spline": (1.0,)}, "got 0 and 1"),
        ({"cl_spline": 1.0, "cd_spline": (1.0, 1.0, 1.0)}, "must be a tuple of weights"),
        ({"cl_spline": (np.nan,), "cd_spline": (1.0, 1.0, 1.0)}, "cl_spline"),
        ({"cl_spline": (1.0,), "cd_spline": (1.0, 1e9, 1.0)}, "beyond"),
        (
            {"cl_spline": (1.0,), "cd_spline": (1.0, -0.5, 1.0)},
            "cd_spline\\[1\\] = -0.5 is negative",
        ),
    ],
)
def test_bad_spline_weights(fields, match):
    with pytest.raises(CoefficientError, match=match):
        Coefficients(**fields)
    with pytest.raises(CoefficientError, match="n - 1 of C_L"):
        spline_curves(ANGLES, (1.0, 2.0), (1.0, 1.0, 1.0), xp=NUMPY)


def test_negative_drag_weight_is_named_before_the_induced_velocity_solve():
    """A negative C_D weight is refused where the coefficients are made, naming the weight,
    not later by the hover solve with advice about Dickinson's constants; zero is admissible."""
    with pytest.raises(CoefficientError, match="weights >= 0") as err:
        Coefficients(
            cl0=0.0,
            cl1=0.0,
            cd0=0.0,
            cd1=0.0,
            cl_spline=(0.0,) * 5,
            cd_spline=(1.0, 1.0, 1.0, -0.2, 1.0, 1.0, 1.0),
        )
    assert "Dickinson" not in str(err.value) and "cd_spline[3] = -0.2" in str(err.value)
    co = Coefficients(cl_spline=(0.0,) * 5, cd_spline=(0.0,) * 7)
    assert co.cd_spline == (0.0,) * 7


def _spline_params():
    from calib.priors import spline_prior_means

    p = {
        **DICKINSON_PARAMS,
        **{
            k: v * (1.0 + 0.3 * np.sin(i)) for i, (k, v) in enumerate(spline_prior_means(6).items())
        },
        "rotational_drag": 2.5,
        "added_mass_pitch_factor": 0.6,
        "added_mass_tangential": 0.3,
        "rot_omega": 0.4,
        "spanwise_drag": 0.5,
        "spanwise_outflow": 0.15,
        "skin_friction": 0.7,
        "added_mass_pitch_chordwise": 0.4,
        "delay_rotational_drag": 0.3,
        "delay_added_mass_tangential": 0.8,
        "delay_added_mass_pitch_chordwise": 0.5,
    }
    return p


def test_unit_responses_are_linear_in_the_spline_weights():
    """The forward model with weights w equals the A0/A1 reduction, hover and forward flight."""
    pytest.importorskip("pymc")
    from calib.data import rigid_run
    from calib.model import (
        mean_model,
        response_matrices,
        terms_for,
        to_coefficients,
        unit_responses,
    )
    from ubet import FourierSeries
    from ubet.rigid import WingAngleMotion

    p = _spline_params()
    motion = WingAngleMotion(
        FourierSeries(0.0, [1.0], [0.1]),
        FourierSeries(0.3, [0.5], [0.0]),
        FourierSeries(0.0, [0.1], [0.0]),
        free_stream=(0.5, 1.5, -0.3),
    )
    run = rigid_run(
        motion,
        quarter_ellipse(),
        1.0,
        1.0,
        np.arange(64) / 64,
        n_span=12,
        channels=("Fx", "Fy", "Fz", "Mx", "M_xi", "P"),
        viscosity=1e-3,
    )
    responses = unit_responses(run, "spline")
    mu = mean_model(responses, p, "spline")
    direct = run(to_coefficients(p, "spline"))
    terms = [t for t in terms_for("spline") if t.name in responses]
    m = np.array([p[t.multiplier] for t in terms])
    mx = np.array([p[t.multiplier] * p[t.cp] if t.cp else 0.0 for t in terms])
    for ch, (a0, a1) in response_matrices(responses, terms).items():
        scale = np.max(np.abs(direct[ch]))
        assert np.max(np.abs(mu[ch] - direct[ch])) <= 1e-12 * scale, ch
        assert np.max(np.abs(a0 @ m + a1 @ mx - direct[ch])) <= 1e-12 * scale, ch


def test_spline_curves_on_pytensor_and_torch_match_numpy_with_gradients():
    """The hover path with the induced velocity (Newton solve through the spline curves) on
    NumPy, PyTensor and torch, and the gradient in a spline weight."""
    pytensor = pytest.importorskip("pytensor")
    torch = pytest.importorskip("torch")
    import pytensor.tensor as pt

    from calib.priors import spline_prior_means
    from ubet.frames import stroke_sign  # noqa: F401  (wing_loads' inputs as in test_backends)
    from ubet.simulate import _on_torch, wing_loads

    case = make_case(n_time=120, n_span=16)
    el = case.wing.elements(16)
    t = np.arange(120) / (120 * 38.5)
    st = case.kinematics.evaluate(t, 38.5, el.r / case.wing.span)
    psi_f = case.kinematics.flapping_amplitude(38.5)
    w = list(spline_prior_means(6).values())
    base = dict(cl0=0.0, cl1=0.0, cd0=0.0, cd1=0.0)

    def total(co, st=st, el=el):
        return wing_loads(st, el, psi_f, 1.225, co)["translational"]["F_zeta"]

    ref = total(Coefficients(**base, cl_spline=tuple(w[:5]), cd_spline=tuple(w[5:])))
    sym = [pt.dscalar(f"w{i}") for i in range(len(w))]
    out = total(Coefficients(**base, cl_spline=tuple(sym[:5]), cd_spline=tuple(sym[5:])))
    got = pytensor.function(sym, out)(*w)
    assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref))
    tw = [torch.tensor(v, dtype=torch.float64, requires_grad=True) for v in w]
    tout = total(
        Coefficients(**base, cl_spline=tuple(tw[:5]), cd_spline=tuple(tw[5:])), *_on_torch(st, el)
    )
    assert np.max(np.abs(tout.detach().numpy() - ref)) <= 1e-12 * np.max(np.abs(ref))
    tout.sum().backward()
    h = 1e-6
    plus, minus = list(w), list(w)
    plus[7] += h
    minus[7] -= h
    fd = (
        total(Coefficients(**base, cl_spline=tuple(plus[:5]), cd_spline=tuple(plus[5:]))).sum()
        - total(Coefficients(**base, cl_spline=tuple(minus[:5]), cd_spline=tuple(minus[5:]))).sum()
    ) / (2 * h)
    assert float(tw[7].grad) == pytest.approx(fd, rel=1e-6)


def test_smoothness_prior_is_a_random_walk_about_dickinson():
    from calib.priors import spline_names, spline_prior_means, spline_smoothness, spline_walk_sd

    centre = spline_prior_means(6)
    assert spline_smoothness(centre) == pytest.approx(0.0, abs=1e-24)
    # not penalised: a level shift of C_L, a common factor on C_D (the walk is on log C_D)
    shifted = {k: (v + 0.7 if k.startswith("cl") else 1.8 * v) for k, v in centre.items()}
    assert spline_smoothness(shifted) == pytest.approx(0.0, abs=1e-12)
    for name, value in (("cl_s3", centre["cl_s3"] + 0.2), ("cd_s3", centre["cd_s3"] * np.exp(0.2))):
        bumped = dict(centre)
        bumped[name] = value  # two steps of 0.2 each (in log for C_D)
        assert spline_smoothness(bumped) == pytest.approx(-((0.2 / spline_walk_sd(6)) ** 2))
    assert spline_walk_sd(6) == pytest.approx(0.5)
    assert len(spline_names(6)) == 12


def test_spline_family_priors_and_model():
    pytest.importorskip("pymc")
    from conftest import symmetric_kinematics

    from calib.data import rigid_run
    from calib.model import CalibrationCase, CalibrationSpec, build
    from calib.priors import (
        FAMILIES,
        SPLINE_CD_LOG_SD,
        PriorError,
        default_priors,
        priors_from_toml,
        spline_prior_means,
    )
    from ubet.rigid import HoverMotion

    pri = default_priors("spline")
    centre = spline_prior_means(6)
    assert set(FAMILIES["spline"]) <= set(pri)
    for k in FAMILIES["spline"]:
        p = pri[k]
        if k.startswith("cd_s"):  # log-normal, median at Dickinson's projection
            assert p.dist == "lognormal" and p.params["sigma"] == SPLINE_CD_LOG_SD
            assert np.exp(p.params["mu"]) == pytest.approx(centre[k], rel=1e-12)
        else:
            assert p.dist == "normal"
    with pytest.raises(PriorError, match="Did you mean 'cd_s2'"):
        priors_from_toml({"cd_s22": {"fixed": 1.0}}, "spline")
    # a C_D weight must stay > 0 (its smoothness prior is on the log)
    for bad in (
        {"fixed": 0.0},
        {"dist": "normal", "mu": 1.0, "sigma": 0.5},
        {"dist": "truncated_normal", "mu": 1.0, "sigma": 0.5, "lower": -1.0, "upper": 5.0},
    ):
        with pytest.raises(PriorError, match="cd_s2.*must be > 0"):
            priors_from_toml({"cd_s2": bad}, "spline")
    ok = {"dist": "truncated_normal", "mu": 1.0, "sigma": 0.5, "lower": 0.0, "upper": 5.0}
    assert priors_from_toml({"cd_s2": ok, "cl_s2": {"fixed": -1.0}}, "spline")["cl_s2"] == -1.0
    t = np.arange(60) / (60 * 38.5)
    run = rigid_run(
        HoverMotion(symmetric_kinematics()), quarter_ellipse(), 38.5, 1.225, t, 10, viscosity=1.5e-5
    )
    obs = run(Coefficients())
    case = CalibrationCase.from_run("c", run, t, obs, {}, "spline")
    model = build(CalibrationSpec((case,), family="spline"))
    names = [v.name for v in model.potentials]
    assert "spline_smoothness" in names and "cd_positive" not in names
    assert model.compile_logp()(model.initial_point()) > -np.inf


CONFIG = textwrap.dedent("""
    [calibration]
    family = "FAMILY"
    draws = 100
    [[case]]
    name = "hf"
    reference = "housefly"
    refdata = "REFDATA"
    n_time = 60
    channels = ["Fx", "Fz"]
""")


def test_config_accepts_the_spline_family(tmp_path):
    pytest.importorskip("pymc")
    from calib.config import load_config
    from calib.model import CalibrationError
    from calib.priors import PriorError

    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    path = tmp_path / "c.toml"
    path.write_text(CONFIG.replace("REFDATA", str(REFDATA)).replace("FAMILY", "spline"))
    spec = load_config(path)
    assert spec.family == "spline" and "cd_s0" in spec.priors and "cd_h0" not in spec.priors
    path.write_text(CONFIG.replace("REFDATA", str(REFDATA)).replace("FAMILY", "splines"))
    with pytest.raises((CalibrationError, PriorError), match="did you mean 'spline'"):
        load_config(path)


def test_posterior_curves_are_the_forward_model_curves():
    """coefficient_curves (curves.png) evaluates the same spline_curves as the forward model,
    draw by draw, and C_D > 0 for every draw of the log-normal priors."""
    pytest.importorskip("pymc")
    import dataclasses
    import json

    import xarray as xr

    from calib.model import coefficient_curves, to_coefficients
    from calib.priors import Prior, default_priors, spline_names
    from calib.report import curves_figure, literature_params

    priors = default_priors("spline")
    rng = np.random.default_rng(3)
    draws = {}
    for name, p in priors.items():
        if not isinstance(p, Prior):
            continue
        if p.dist == "lognormal":
            draws[name] = np.exp(rng.normal(p.params["mu"], p.params["sigma"], (2, 5)))
            continue
        lo, hi = p.params.get("lower", -np.inf), p.params.get("upper", np.inf)
        draws[name] = np.clip(rng.normal(p.params.get("mu", 0.5), 0.3, (2, 5)), lo, hi)
    post = xr.Dataset({k: (("chain", "draw"), v) for k, v in draws.items()})

    class Data:
        posterior = post
        attrs = {
            "priors": json.dumps(
                {
                    k: (dataclasses.asdict(v) if isinstance(v, Prior) else v)
                    for k, v in priors.items()
                }
            ),
            "family": "spline",
        }

    alpha = np.linspace(0.0, 90.0, 31)
    cl, cd = coefficient_curves(Data, "spline", alpha)
    assert cl.shape == cd.shape == (10, 31) and cd.min() > 0.0
    names = spline_names(6)
    for i in (0, 7):
        p = {k: float(v.reshape(-1)[i]) for k, v in draws.items()}
        co = to_coefficients({**literature_params("spline"), **p}, "spline")
        ref = lift_drag(np.radians(alpha), *co.lift_drag_params(), xp=NUMPY)
        assert np.max(np.abs(cl[i] - ref[0])) <= 1e-12 and np.max(np.abs(cd[i] - ref[1])) <= 1e-12
        assert co.cd_spline == tuple(p[k] for k in names[5:])
    curves_figure(Data, "spline")


def _spline_prior_draw(rng, n=6):
    """One draw of the spline weights from their joint prior: independent normals about the
    centre times the random walk of the deviation (a Gaussian), for C_L of the weights, for
    C_D of their logs (log-normal weights)."""
    from calib.priors import (
        SPLINE_CD_LOG_SD,
        SPLINE_SD,
        spline_names,
        spline_prior_means,
        spline_walk_sd,
    )

    names = spline_names(n)
    centre = spline_prior_means(n)
    out = {}
    for block, sd, log in (
        (names[: n - 1], SPLINE_SD, False),
        (names[n - 1 :], SPLINE_CD_LOG_SD, True),
    ):
        m = len(block)
        diff = np.diff(np.eye(m), axis=0)
        cov = np.linalg.inv(np.eye(m) / sd**2 + diff.T @ diff / spline_walk_sd(n) ** 2)
        mu = np.array([np.log(centre[k]) if log else centre[k] for k in block])
        z = rng.multivariate_normal(mu, cov)
        out.update(zip(block, map(float, np.exp(z) if log else z)))
    return {k: out[k] for k in names}


@pytest.mark.slow
def test_parameter_recovery_coverage_spline_family():
    """12 seeded replicates of the spline family with every library term on a hover case,
    truths drawn from the priors (the weights from their joint prior, random walk included),
    i.i.d. noise of 5% of each channel's sd, fitted with the i.i.d. likelihood: the 94%
    intervals of the spline weights cover the truth in about 94% of them. The other
    coefficients are fixed at their truths (their recovery beside flexible curves is
    tests/test_calib.py's flexible-family test): with all of them free and 10 replicates this
    test took 408 s of the suite's 15 minutes (quiet machine); the weights are what is new.
    2 x (400 tune + 150) draws: with 150 tuning steps the dense mass matrix was not adapted
    (trees of depth 7, against 4-5 after 400): the longer tuning makes a replicate about three
    times cheaper. 12 replicates, not the 20 of the previous version: the suite must stay under
    15 minutes on a loaded machine (README); the pooled rate carries the test's power."""
    pytest.importorskip("pymc")
    from conftest import HOVER_T, scipy_prior, symmetric_hover_run

    from calib.data import synthetic_case
    from calib.model import CalibrationSpec, Fitter
    from calib.priors import LIBRARY_TERMS, Prior, default_priors
    from calib.report import identified

    t = HOVER_T
    run = symmetric_hover_run(("Fx", "Fz", "M_xi"), t)
    terms = tuple(LIBRARY_TERMS)
    priors = default_priors("spline", terms)
    # the coefficients other than the weights: one draw from their priors, fixed for every
    # replicate (and in the model); the weights: a fresh draw from their joint prior each time
    rng = np.random.default_rng(2999)
    others = {}
    for k, p in priors.items():
        if k.startswith(("cl_s", "cd_s")):
            continue
        others[k] = float(p if not isinstance(p, Prior) else scipy_prior(p).rvs(random_state=rng))
    spec_priors = {k: others.get(k, p) for k, p in priors.items()}
    hits, n_rep, names, fitter = None, 12, None, None
    for rep in range(n_rep):
        rng = np.random.default_rng(3000 + rep)
        truth = {**others, **_spline_prior_draw(rng)}
        case = synthetic_case("rep", run, t, truth, "spline", 0.05, 0.0, rng, terms=terms)
        if fitter is None:  # one model, compiled once; each replicate swaps in its data
            spec = CalibrationSpec(
                (case,),
                family="spline",
                priors=spec_priors,
                likelihood="iid",
                terms=terms,
                draws=150,
                tune=400,
                chains=2,
                cores=1,  # chains in-process: xdist's two workers use both cores
            )
            names = identified(spec)
            hits = {n: 0 for n in names}
            fitter = Fitter(spec)
        idata = fitter.fit(random_seed=rep, progressbar=False, cases=(case,))
        for n in names:
            lo, hi = np.quantile(idata.posterior[n].values.reshape(-1), [0.03, 0.97])
            hits[n] += int(lo <= truth[n] <= hi)
    rates = {n: h / n_rep for n, h in hits.items()}
    print(f"replicates whose 94% interval holds the truth, of {n_rep}:", hits)
    assert {"cl_s2", "cd_s3"} <= set(names) and not set(names) & set(others), names
    pooled = sum(hits.values()) / (n_rep * len(names))
    # binomial: 12 draws at p = 0.94 give at most 7 with probability 0.04%
    assert all(h >= 8 for h in hits.values()), rates
    assert 0.85 <= pooled <= 1.0, pooled


def test_case_files_take_spline_weights_as_lists():
    from ubet.errors import CaseFileError
    from ubet.io.tables import parse

    co = parse(Coefficients, {"cl_spline": [1, 2, 3], "cd_spline": [0.5] * 5}, "[coefficients]")
    assert co.cl_spline == (1.0, 2.0, 3.0) and co.cd_spline == (0.5,) * 5
    with pytest.raises(CaseFileError, match="cd_spline must be a list of real numbers"):
        parse(Coefficients, {"cl_spline": [1.0], "cd_spline": [1, "x", 1]}, "[coefficients]")
    with pytest.raises(CaseFileError, match="got 2 and 1"):
        parse(Coefficients, {"cl_spline": [1.0], "cd_spline": [1, 1]}, "[coefficients]")
