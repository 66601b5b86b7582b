"""Calibration: the unit-response model is the physics, priors and configs fail clearly,
a small fit carries its provenance, and (slow) parameter recovery with honest coverage."""

import importlib.util
import json
import textwrap

import numpy as np
import pytest

pytest.importorskip("pymc")

from conftest import DICKINSON_PARAMS as PARAMS  # noqa: E402
from conftest import HOVER_T as T  # noqa: E402
from conftest import (  # noqa: E402
    REFDATA,
    make_case,
    quarter_ellipse,
    scipy_prior,
    symmetric_hover_run,
    symmetric_kinematics,
)

from calib.config import load_config  # noqa: E402
from calib.data import hover_run, rigid_run, synthetic_case  # noqa: E402
from calib.model import (  # noqa: E402
    CalibrationCase,
    CalibrationError,
    CalibrationSpec,
    Fitter,
    fit,
    mean_model,
    predict,
    unit_responses,
)
from calib.priors import Prior, PriorError, default_priors, priors_from_toml  # noqa: E402
from calib.report import coverage, identified  # noqa: E402
from ubet import Coefficients  # noqa: E402
from ubet.rigid import HoverMotion  # noqa: E402


def rigid_case_run(channels=("Fx", "Fz", "M_xi")):
    return symmetric_hover_run(channels, T)


def direct_coefficients(p):
    """The same parameters as ubet.Coefficients (possible because x_f = 0)."""
    return Coefficients(
        cl0=0.225 * p["lift_scale"] + p["lift_offset"],
        cl1=1.58 * p["lift_scale"],
        cd0=1.92 * p["drag_scale"] + p["drag_offset"],
        cd1=1.55 * p["drag_scale"],
        cm_a=p["cm_a"],
        cm_b=p["cm_b"],
        c_rot=0.75 * np.pi * p["rot_scale"],
        added_mass_factor=p["added_mass_factor"],
        x_cp_translational=p["x_cp_translational"],
        x_cp_rotational=p["x_cp_rotational"],
        x_cp_added_mass=p["x_cp_added_mass"],
    )


@pytest.mark.parametrize("runner", ["rigid", "hover"])
def test_unit_response_model_is_the_physics(runner):
    run = (
        rigid_case_run()
        if runner == "rigid"
        else hover_run(make_case(n_time=120, n_span=20), ("L", "D", "M_f", "M"))
    )
    mu = mean_model(unit_responses(run, "dickinson", ()), PARAMS, "dickinson")
    direct = run(direct_coefficients(PARAMS))
    for ch in direct:
        assert np.max(np.abs(mu[ch] - direct[ch])) <= 1e-12 * np.max(np.abs(direct[ch])), ch


def test_sine_family_is_the_physics():
    run = rigid_case_run()
    p = dict(PARAMS, lift_amplitude=1.1, drag_mean=1.5, drag_amplitude=0.9)
    mu = mean_model(unit_responses(run, "sine", ()), p, "sine")
    co = Coefficients(
        cl0=0.0,
        cl1=1.1,
        cl_rate=2.0,
        cl_shift_deg=0.0,
        cd0=1.5,
        cd1=0.9,
        cd_rate=2.0,
        cd_shift_deg=0.0,
        cm_a=p["cm_a"],
        cm_b=p["cm_b"],
        c_rot=0.75 * np.pi * p["rot_scale"],
        added_mass_factor=0.8,
        x_cp_translational=0.25,
        x_cp_rotational=0.45,
        x_cp_added_mass=0.55,
    )
    direct = run(co)
    for ch in direct:
        assert np.max(np.abs(mu[ch] - direct[ch])) <= 1e-12 * np.max(np.abs(direct[ch]))


@pytest.mark.parametrize(
    "spec, match",
    [
        (("gamma", {"a": 1}), "unknown prior distribution 'gamma'"),
        (("normal", {"mu": 1.0}), "missing sigma"),
        (("normal", {"mu": 1.0, "sigma": -1.0}), "sigma must be > 0"),
        (("normal", {"mu": np.nan, "sigma": 1.0}), "finite number"),
        (
            ("truncated_normal", {"mu": 0.5, "sigma": 0.1, "lower": 1.0, "upper": 0.0}),
            "lower < upper",
        ),
        (("normal", {"mu": 1.0, "sigma": 1.0, "sd": 2.0}), "unknown key 'sd'"),
    ],
)
def test_invalid_priors(spec, match):
    with pytest.raises(PriorError, match=match):
        Prior(*spec)


@pytest.mark.parametrize(
    "name, prior",
    [
        ("delay_rotational_drag", 2.0),
        ("delay_added_mass_tangential", ("truncated_normal", (0.5, 0.2, 0.0, 3.0))),
        ("x_cp_rotational", ("normal", (0.5, 0.2))),
        ("x_cp_added_mass", ("lognormal", (-1.0, 0.3))),
    ],
)
def test_a_fraction_whose_prior_leaves_zero_to_one_is_refused(name, prior):
    """A delayed fraction and a centre of pressure are fractions (a term's second response):
    a prior that puts values outside [0, 1] would extrapolate the unit responses, so the spec
    refuses it in one message; a beta, a uniform inside, or a fixed value inside pass."""
    from calib.priors import LIBRARY_TERMS

    run = rigid_case_run()
    terms = tuple(LIBRARY_TERMS)
    truth = {
        k: v if isinstance(v, float) else v.mean() for k, v in default_priors("fourier").items()
    }
    case = synthetic_case(
        "c", run, T, truth, "fourier", 0.05, 0.0, np.random.default_rng(0), terms=terms
    )
    if isinstance(prior, tuple):
        dist, values = prior
        keys = {"truncated_normal": ("mu", "sigma", "lower", "upper")}.get(dist, ("mu", "sigma"))
        prior = Prior(dist, dict(zip(keys, values)))
    with pytest.raises(
        PriorError, match=f"the prior of {name} takes values in .*within \\[0, 1\\]"
    ):
        CalibrationSpec((case,), terms=terms, priors={name: prior})
    for fine in (
        0.3,
        Prior("beta", {"alpha": 2.0, "beta": 3.0}),
        Prior("uniform", {"lower": 0.1, "upper": 0.9}),
    ):
        CalibrationSpec((case,), terms=terms, priors={name: fine})


def test_prior_overrides_from_toml():
    p = priors_from_toml(
        {"lift_scale": {"dist": "normal", "mu": 0.8, "sigma": 0.1}, "cm_a": {"fixed": 1.0}},
        "dickinson",
    )
    assert p["lift_scale"].params == {"mu": 0.8, "sigma": 0.1} and p["cm_a"] == 1.0
    with pytest.raises(PriorError, match="Did you mean 'lift_scale'"):
        priors_from_toml({"lift_scal": {"dist": "normal", "mu": 1, "sigma": 1}}, "dickinson")
    with pytest.raises(PriorError, match="takes no other keys"):
        priors_from_toml({"cm_a": {"fixed": 1.0, "mu": 2.0}})
    with pytest.raises(PriorError, match="unknown coefficient family"):
        default_priors("polynomial")


def test_data_and_kinematics_must_match():
    run = rigid_case_run(("Fx",))
    with pytest.raises(CalibrationError, match="do not match"):
        CalibrationCase.from_run("c", run, T, {"Fx": np.zeros(T.size - 3)}, {}, "dickinson")
    with pytest.raises(CalibrationError, match="has no channel Fy"):
        CalibrationCase.from_run("c", run, T, {"Fy": np.zeros(T.size)}, {}, "dickinson")
    with pytest.raises(CalibrationError, match="NaN"):
        CalibrationCase.from_run("c", run, T, {"Fx": np.full(T.size, np.nan)}, {}, "dickinson")


CONFIG = textwrap.dedent("""
    [calibration]
    draws = 100
    [[case]]
    name = "hf"
    reference = "housefly"
    refdata = "REFDATA"
    n_time = 60
    channels = ["Fx", "Fz"]
""")


@pytest.mark.parametrize(
    "old, new, match",
    [
        ("draws = 100", "drawz = 100", "Did you mean 'draws'"),
        ('channels = ["Fx", "Fz"]', 'channels = ["Fx", "Fw"]', "no channel Fw"),
        ('reference = "housefly"', 'reference = "mosquito"', "unknown reference case"),
        ('channels = ["Fx", "Fz"]', "", "missing key 'channels' in \\[\\[case\\]\\] #1 'hf'"),
        (
            'reference = "housefly"',
            'reference = "housefly"\ncase_file = "x.toml"',
            "exactly one of",
        ),
    ],
)
def test_bad_config(tmp_path, old, new, match):
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    text = CONFIG.replace("REFDATA", str(REFDATA)).replace(old, new)
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises((CalibrationError, PriorError), match=match):
        load_config(path)


@pytest.mark.slow
def test_small_fit_has_groups_provenance_and_predicts(tmp_path):
    import arviz as az

    from calib.compat import load, save

    rng = np.random.default_rng(0)
    case = synthetic_case("syn", rigid_case_run(), T, PARAMS, "dickinson", 0.05, 0.8, rng)
    spec = CalibrationSpec(
        (case,),
        family="dickinson",
        likelihood="ar1",
        terms=(),
        draws=150,
        tune=150,
        chains=2,
        cores=1,
    )
    idata = fit(spec, random_seed=11, progressbar=False)
    for group in (
        "posterior",
        "posterior_predictive",
        "observed_data",
        "log_likelihood",
        "sample_stats",
    ):
        assert group in idata.groups()
    assert idata.attrs["random_seed"] == 11 and "pymc" in json.loads(idata.attrs["versions"])
    assert set(json.loads(idata.attrs["diagnostics"])) >= {
        "rhat_max",
        "ess_bulk_min",
        "ess_tail_min",
        "divergences",
        "bfmi",
    }
    path = save(idata, tmp_path / "post.nc")
    back = load(path)
    np.testing.assert_allclose(
        back.posterior["lift_scale"].values, idata.posterior["lift_scale"].values
    )
    assert np.isfinite(az.loo(idata).elpd_loo)
    cov = coverage(idata, case, "Fx")
    y = idata.posterior_predictive["syn:Fx"].values.reshape(-1, T.size)
    lo, hi = np.quantile(y, [0.03, 0.97], axis=0)
    obs = case.observed["Fx"]
    assert cov["inside_94"] == np.mean((obs >= lo) & (obs <= hi))
    # AR(1) data fitted with the AR(1) likelihood: most samples inside the 94% band
    assert cov["inside_94"] > 0.6, cov
    # prediction on new kinematics without data: the bands of the mean are the quantiles of
    # the model at the posterior draws
    from calib.model import mean_model, posterior_params

    new = rigid_run(
        HoverMotion(symmetric_kinematics(amplitude_deg=40.0)),
        quarter_ellipse(),
        30.0,
        1.225,
        T,
        n_span=20,
        channels=("Fz",),
    )
    responses = unit_responses(new, "dickinson", ())
    ds = predict(idata, responses, "dickinson", T.size)
    q = ds["mu:Fz"].values
    draws = {k: np.asarray(v).reshape(-1)[:, None] for k, v in posterior_params(idata).items()}
    direct = mean_model(responses, draws, "dickinson")["Fz"]
    np.testing.assert_allclose(
        q,
        np.quantile(direct, ds["quantile"].values, axis=0),
        rtol=1e-10,
        atol=1e-12 * np.abs(direct).max(),
    )


@pytest.mark.slow
def test_parameter_recovery_coverage():
    """6 seeded replicates, coefficients drawn from their priors, AR(1) noise: the 94%
    intervals of the identified parameters should cover the truth in about 94% of them. The
    pooled rate over replicates and parameters is the test's power; each
    parameter alone is checked against gross failure only. 6 replicates, not 10: the suite
    must stay under 15 minutes on a loaded machine (README), and a replicate's trees are
    deep (70-85 leapfrog steps per draw after these 200 tuning steps; 400 + 150 gave 32 but
    cost 19 s a replicate against 15 s)."""

    run = rigid_case_run()
    priors = default_priors("dickinson", ())
    names = identified(
        CalibrationSpec(
            (
                synthetic_case(
                    "probe", run, T, PARAMS, "dickinson", 0.05, 0.8, np.random.default_rng(0)
                ),
            ),
            family="dickinson",
            likelihood="ar1",
            terms=(),
        )
    )
    hits = {n: 0 for n in names}
    n_rep = 6
    fitter = None
    for rep in range(n_rep):
        rng = np.random.default_rng(1000 + rep)
        truth = {}
        for name, p in priors.items():
            if not isinstance(p, Prior):  # a fixed parameter keeps its value
                truth[name] = float(p)
                continue
            truth[name] = float(scipy_prior(p).rvs(random_state=rng))
        case = synthetic_case("rep", run, T, truth, "dickinson", 0.05, 0.8, rng)
        if fitter is None:  # one model, compiled once; each replicate swaps in its data
            fitter = Fitter(
                CalibrationSpec(
                    (case,),
                    family="dickinson",
                    likelihood="ar1",
                    terms=(),
                    draws=200,
                    tune=200,
                    chains=2,
                    cores=1,  # chains in-process: xdist's two workers use both cores
                )
            )
        idata = fitter.fit(random_seed=rep, progressbar=False, cases=(case,))
        for n in names:
            lo, hi = np.quantile(idata.posterior[n].values.reshape(-1), [0.03, 0.97])
            hits[n] += int(lo <= truth[n] <= hi)
    rates = {n: h / n_rep for n, h in hits.items()}
    print("coverage of the 94% intervals:", rates)
    pooled = sum(hits.values()) / (n_rep * len(names))
    # binomial: 6 draws at p = 0.94 give at most 2 with probability 0.02%
    assert all(h >= 3 for h in hits.values()), rates
    assert 0.85 <= pooled <= 1.0, pooled


def test_fitter_draws_what_fit_draws_and_swaps_only_data():
    """A Fitter compiled on one data set and refitted to another draws what fit() draws for
    the other: the same seeds, starts, mass matrix and NUTS, so the draws agree to rounding
    (after a swap the compiled sums can round differently in the last bit; NUTS amplifies
    such differences over many iterations, as it does any change of floating-point order, so
    only a few are compared); a case that differs in more than its data is refused."""
    import dataclasses

    run = rigid_case_run(("Fx", "Fz"))
    a, b = (
        synthetic_case("c", run, T, PARAMS, "dickinson", 0.05, 0.8, np.random.default_rng(seed))
        for seed in (1, 2)
    )
    spec = CalibrationSpec(
        (a,), family="dickinson", likelihood="ar1", terms=(), draws=3, tune=3, chains=2, cores=1
    )
    fitter = Fitter(spec)
    fitter.fit(random_seed=0, progressbar=False)
    got = fitter.fit(random_seed=3, progressbar=False, cases=(b,))
    ref = fit(dataclasses.replace(spec, cases=(b,)), random_seed=3, progressbar=False)
    for v in ref.posterior.data_vars:
        np.testing.assert_allclose(
            got.posterior[v].values, ref.posterior[v].values, rtol=1e-9, atol=1e-12, err_msg=v
        )
    np.testing.assert_allclose(
        got.log_likelihood["y"].values, ref.log_likelihood["y"].values, rtol=1e-9
    )
    assert not np.allclose(
        got.posterior["lift_scale"].values,
        fitter.fit(random_seed=3, progressbar=False).posterior["lift_scale"].values,
    )  # the data were swapped back
    other = synthetic_case(
        "c",
        rigid_case_run(("Fx", "M_xi")),
        T,
        PARAMS,
        "dickinson",
        0.05,
        0.8,
        np.random.default_rng(1),
    )
    with pytest.raises(CalibrationError, match="more than its observed values"):
        fitter.fit(cases=(other,))
    with pytest.raises(CalibrationError, match="must be the fitter's cases"):
        fitter.fit(cases=(dataclasses.replace(b, name="d"),))


def test_parameters_map_onto_coefficients():
    from calib.model import to_coefficients

    run = rigid_case_run()
    for family, extra in (
        ("dickinson", {"rot_omega": 0.7}),
        ("sine", dict(lift_amplitude=1.1, drag_mean=1.5, drag_amplitude=0.9)),
    ):
        p = dict(PARAMS, **extra)
        mu = mean_model(unit_responses(run, family, ()), p, family)
        direct = run(to_coefficients(p, family))
        for ch in direct:
            assert np.max(np.abs(mu[ch] - direct[ch])) <= 1e-12 * np.max(np.abs(direct[ch]))


def test_cycle_mean_likelihood_is_in_the_model():
    from calib.model import build

    rng = np.random.default_rng(0)
    case = synthetic_case("syn", rigid_case_run(("Fz",)), T, PARAMS, "dickinson", 0.05, 0.8, rng)
    case = CalibrationCase(
        case.name,
        case.t,
        case.observed,
        case.units,
        case.responses,
        case.run,
        case.provenance,
        {"Fz": (float(np.mean(case.observed["Fz"])), 1e-3)},
    )
    model = build(CalibrationSpec((case,), family="dickinson", terms=()))
    names = [p.name for p in model.potentials]
    assert "loglik_mean[syn:Fz]" in names and "loglik[syn:Fz]" in names
    # the cycle-mean term is a normal log density in the given mean with the given sd: its
    # second difference in the mean is -d^2/sd^2 at any point of the parameters
    point = model.initial_point()
    assert np.isfinite(model.compile_logp()(point))
    m0, d = float(np.mean(case.observed["Fz"])), 3e-3

    def potential(mean):
        c = CalibrationCase(
            case.name,
            case.t,
            case.observed,
            case.units,
            case.responses,
            case.run,
            case.provenance,
            {"Fz": (mean, 1e-3)},
        )
        mod = build(CalibrationSpec((c,), family="dickinson", terms=()))
        pot = next(p for p in mod.potentials if p.name == "loglik_mean[syn:Fz]")
        pot = mod.replace_rvs_by_values([pot])[0]  # a function of the values, not draws
        return float(mod.compile_fn(pot, inputs=mod.value_vars, on_unused_input="ignore")(point))

    second = potential(m0 + d) + potential(m0 - d) - 2 * potential(m0)
    assert second == pytest.approx(-((d / 1e-3) ** 2), rel=1e-9)


def test_flexible_family_and_term_library_are_the_physics():
    """Every library term and the flexible curves reduce exactly to unit responses."""
    from calib.model import to_coefficients
    from calib.priors import fourier_prior_means
    from ubet import FourierSeries
    from ubet.rigid import WingAngleMotion

    run = rigid_case_run()
    p = {
        **PARAMS,
        **fourier_prior_means(),
        "cl_h4": 0.2,
        "cd_h6": -0.1,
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
    forward = WingAngleMotion(
        FourierSeries(0.0, [1.0], [0.1]),
        FourierSeries(0.3, [0.5], [0.0]),
        FourierSeries(0.0, [0.1], [0.0]),
        free_stream=(0.5, 1.5, -0.3),
    )
    fwd = rigid_run(
        forward,
        quarter_ellipse(),
        1.0,
        1.0,
        np.arange(64) / 64,
        n_span=12,
        channels=("Fx", "Fy", "Fz", "Mx", "M_xi", "P"),
        viscosity=1e-3,
    )
    for r in (run, fwd):
        mu = mean_model(unit_responses(r, "fourier"), p, "fourier")
        direct = r(to_coefficients(p, "fourier"))
        for ch in direct:
            assert np.max(np.abs(mu[ch] - direct[ch])) <= 1e-12 * np.max(np.abs(direct[ch])), ch
    # with the pitch term off, added mass is the paper's single factor
    mu0 = mean_model(unit_responses(run, "fourier", ("rotational_drag",)), p, "fourier")
    direct0 = run(
        to_coefficients(
            {
                k: v
                for k, v in p.items()
                if k
                not in (
                    "added_mass_pitch_factor",
                    "added_mass_tangential",
                    "spanwise_drag",
                    "spanwise_outflow",
                    "skin_friction",
                    "added_mass_pitch_chordwise",
                )
            },
            "fourier",
        )
    )
    for ch in direct0:
        assert np.max(np.abs(mu0[ch] - direct0[ch])) <= 1e-12 * np.max(np.abs(direct0[ch]))


def test_grouped_priors_are_the_scalar_priors():
    """build_priors' one vector variable per distribution: its log density is the sum of the
    priors' densities (scipy) at the named parameters' values, and, Jacobians included, that
    of one float64 scalar variable per prior; each named parameter is its element."""
    from calib.compat import pm
    from calib.priors import BLOCK_PREFIX, _build_dist, build_priors

    priors = {
        "a": Prior("normal", {"mu": 0.5, "sigma": 2.0}),
        "b": Prior("truncated_normal", {"mu": 1.0, "sigma": 2.0, "lower": 0.0, "upper": 10.0}),
        "c": Prior("lognormal", {"mu": -1.0, "sigma": 0.5}),
        "d": Prior("halfnormal", {"sigma": 1.5}),
        "e": Prior("beta", {"alpha": 8.0, "beta": 1.0}),
        "f": Prior("uniform", {"lower": -1.0, "upper": 3.0}),
        "g": Prior("normal", {"mu": -2.0, "sigma": 0.3}),
        "h": Prior("truncated_normal", {"mu": 0.0, "sigma": 1.0, "lower": -1.0, "upper": 1.0}),
    }
    with pm.Model() as grouped:
        built = build_priors(priors, pm)
    with pm.Model() as scalar:  # float64 parameters (Python floats become float32 constants)
        for name, p in priors.items():
            _build_dist(p.dist, name, {k: np.float64(v) for k, v in p.params.items()}, pm, None)
    assert len(grouped.free_RVs) == 6 and len(scalar.free_RVs) == 8
    rng = np.random.default_rng(4)
    point = {k: rng.normal(size=np.shape(v)) for k, v in grouped.initial_point().items()}
    outs = grouped.replace_rvs_by_values([built[n] for n in priors])
    values = grouped.compile_fn(outs, inputs=grouped.value_vars)(point)
    density = sum(float(scipy_prior(p).logpdf(v)) for p, v in zip(priors.values(), values))
    # PyMC's truncated-normal normaliser differs from scipy's in the ninth digit
    assert grouped.compile_logp(jacobian=False)(point) == pytest.approx(density, rel=1e-9)
    order = {}
    for name, p in priors.items():
        order.setdefault(p.dist, []).append(name)
    spoint = {}
    for key, v in point.items():
        dist, suffix = key[len(BLOCK_PREFIX) + 1 :].split("]")
        for i, name in enumerate(order[dist]):
            spoint[name + suffix] = v[i]
    assert set(spoint) == set(scalar.initial_point())
    assert grouped.compile_logp()(point) == pytest.approx(scalar.compile_logp()(spoint), rel=1e-12)
    outs = scalar.replace_rvs_by_values([scalar[n] for n in priors])
    direct = scalar.compile_fn(outs, inputs=scalar.value_vars)(spoint)
    np.testing.assert_allclose(values, direct, rtol=1e-14)


def test_periodic_likelihood_is_the_gaussian_process_density():
    """The analytic periodic-discrepancy log-likelihood equals the multivariate normal density
    with covariance Phi S Phi^T + sigma^2 I, and its pointwise terms sum to it."""
    import pytensor.tensor as pt
    from scipy.stats import multivariate_normal

    from calib import likelihood as lik
    from calib.compat import pm

    n = 64
    phase = np.arange(n) / n
    basis = lik.PeriodicBasis(phase)
    r = np.random.default_rng(3).normal(size=n)
    vals = {"sigma": 0.3, "tau": 0.7, "decay": 1.3}
    with pm.Model() as model:
        noise = {k: pt.as_tensor_variable(v) for k, v in vals.items()}
        lik.add_likelihood(pm, "periodic", "c", pt.as_tensor_variable(r), noise, basis)
    pot = model.potentials[0].eval()
    K, k0 = basis.n_harmonics, lik.K_MIN
    phi = lik.fourier(phase, K, k0)
    s2 = (vals["tau"] * np.repeat(np.arange(k0, K + 1), 2) ** -vals["decay"]) ** 2
    cov = phi @ np.diag(s2) @ phi.T + vals["sigma"] ** 2 * np.eye(n)
    ref = multivariate_normal(np.zeros(n), cov).logpdf(r)
    assert float(pot) == pytest.approx(ref, rel=1e-10)
    pw = lik.pointwise("periodic", r[None, :], {k: np.array([v]) for k, v in vals.items()}, basis)
    assert float(pw.sum()) == pytest.approx(ref, rel=1e-10)


def test_periodic_discrepancy_has_zero_cycle_mean():
    from calib import likelihood as lik

    phase = np.arange(200) / 200
    e = lik.simulate(
        "periodic",
        {"sigma": np.zeros(50), "tau": np.full(50, 2.0), "decay": np.full(50, 0.5)},
        phase,
        np.random.default_rng(0),
    )
    assert np.std(e) > 0.5 and np.max(np.abs(e.mean(axis=1))) < 1e-12


@pytest.mark.slow
def test_parameter_recovery_coverage_flexible_family_and_term_library():
    """6 seeded replicates of the default model (flexible curves and every library term, the
    delayed fractions of the three delayed terms with them) on a hover case, truths drawn
    from the priors (C_D > 0 kept), i.i.d. noise of 5% of each channel's sd, fitted with the
    i.i.d. likelihood: the 94% intervals of the identified parameters cover the truth in
    about 94% of them (pooled over replicates and parameters; each parameter alone against
    gross failure). 6 replicates, not 10: this posterior's trees
    stay deep (about 90 leapfrog steps per draw even after 1000 tuning steps, 150-700 after
    the 150 used here), so each replicate costs 40-80 s."""

    from calib.model import to_coefficients  # noqa: F401  (the mapping is tested above)
    from calib.priors import LIBRARY_TERMS

    run = rigid_case_run()
    terms = tuple(LIBRARY_TERMS)
    priors = default_priors("fourier", terms)
    a = np.radians(np.linspace(0, 90, 19))
    hits, n_rep, names, fitter = None, 6, None, None
    for rep in range(n_rep):
        rng = np.random.default_rng(2000 + rep)
        while True:
            truth = {
                n: (
                    float(p)
                    if not isinstance(p, Prior)
                    else float(scipy_prior(p).rvs(random_state=rng))
                )
                for n, p in priors.items()
            }
            cd = truth["cd_h0"] + sum(truth[f"cd_h{k}"] * np.cos(k * a) for k in (2, 4, 6))
            if cd.min() > 0.05:
                break
        case = synthetic_case("rep", run, T, truth, "fourier", 0.05, 0.0, rng, terms=terms)
        if fitter is None:  # one model, compiled once; each replicate swaps in its data
            spec = CalibrationSpec(
                (case,),
                family="fourier",
                likelihood="iid",
                terms=terms,
                draws=150,
                tune=150,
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
    print("coverage of the 94% intervals:", rates)
    assert {
        "rotational_drag",
        "added_mass_pitch_factor",
        "added_mass_tangential",
        "added_mass_pitch_chordwise",
        "delay_rotational_drag",
        "delay_added_mass_tangential",
        "delay_added_mass_pitch_chordwise",
        "cl_h2",
        "cd_h0",
    } <= set(names)
    pooled = sum(hits.values()) / (n_rep * len(names))
    # binomial: 6 draws at p = 0.94 give at most 2 with probability 0.02%
    assert all(h >= 3 for h in hits.values()), rates
    assert 0.85 <= pooled <= 1.0, pooled


@pytest.mark.slow
def test_calibrate_command_line_with_the_default_model(tmp_path, capsys):
    """`ubet calibrate` end to end on the WABBIT housefly with the default model (flexible
    curves, the term library, periodic discrepancy): posterior, summary and figures, with the
    model's switches recorded in the posterior, and each phase said as it starts."""
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    from calib.compat import load
    from ubetcli.main import main

    config = tmp_path / "c.toml"
    config.write_text(
        CONFIG.replace("REFDATA", str(REFDATA)).replace(
            "draws = 100", "draws = 100\ntune = 100\nchains = 2"
        )
    )
    out = tmp_path / "out"
    assert main(["calibrate", str(config), "--out", str(out)]) in (0, None)
    said = capsys.readouterr().out
    # 2 x (100 + 100) draws: "auto"'s threshold for numpyro, where it is installed
    fast = all(importlib.util.find_spec(m) is not None for m in ("jax", "numpyro"))
    phases = [
        "reading the cases and building their unit responses ...",
        f"building the model and sampling: {'numpyro' if fast else 'pymc'} NUTS, 2 chains x "
        "(100 + 100) draws",
        "writing posterior.nc, summary.json and figures ...",
    ]
    at = [said.find(p) for p in phases]
    assert all(i >= 0 for i in at) and at == sorted(at), said
    for name in ("posterior.nc", "summary.json", "curves.png", "bands_hf.png"):
        assert (out / name).is_file(), name
    idata = load(out / "posterior.nc")
    assert idata.attrs["family"] == "fourier" and idata.attrs["likelihood"] == "periodic"
    assert json.loads(idata.attrs["terms"]) == [
        "rotational_drag",
        "added_mass_pitch",
        "added_mass_tangential",
        "added_mass_pitch_chordwise",
        "spanwise_drag",
        "spanwise_outflow",
        "skin_friction",
    ]
    assert idata.attrs["induced_velocity"] == 0
    summary = json.loads((out / "summary.json").read_text())
    assert "rotational_drag" in summary["identified_by_channels"]
    assert "cm_a" not in summary["identified_by_channels"]


def test_mean_graph_is_the_mean_model():
    """The matrix form used inside the PyMC model gives the same channels as mean_model."""
    import pytensor
    import pytensor.tensor as pt

    from calib.model import mean_graph
    from calib.priors import fourier_prior_means

    run = rigid_case_run()
    responses = unit_responses(run, "fourier")
    p = {
        **PARAMS,
        **fourier_prior_means(),
        "rotational_drag": 2.5,
        "rot_omega": 0.3,
        "added_mass_pitch_factor": 0.6,
        "added_mass_tangential": 0.3,
        "spanwise_drag": 0.5,
        "spanwise_outflow": 0.15,
        "skin_friction": 0.7,
        "added_mass_pitch_chordwise": 0.4,
        "delay_rotational_drag": 0.3,
        "delay_added_mass_tangential": 0.8,
        "delay_added_mass_pitch_chordwise": 0.5,
    }
    sym = {k: pt.dscalar(k) for k in p}
    graph = mean_graph(responses, sym, "fourier", pt)
    fn = pytensor.function(list(sym.values()), list(graph.values()), on_unused_input="ignore")
    got = dict(zip(graph, fn(*p.values())))
    ref = mean_model(responses, p, "fourier")
    for ch in ref:
        assert np.max(np.abs(got[ch] - ref[ch])) <= 1e-12 * np.max(np.abs(ref[ch])), ch


def test_terms_without_a_response_are_not_identified():
    """Spanwise drag has no spanwise flow to act on in hover: its unit response is rounding
    noise, and the parameter is named as not identified by the channels."""
    from calib.priors import LIBRARY_TERMS

    terms = tuple(LIBRARY_TERMS)
    run = rigid_case_run()
    c = CalibrationCase.from_run("h", run, T, run(Coefficients()), {}, "fourier", terms=terms)
    names = identified(CalibrationSpec((c,), terms=terms))
    assert "spanwise_drag" not in names and "rotational_drag" in names


def test_rigid_run_is_simulate_rigid_totals():
    """rigid_run, its kinematics prepared once, returns exactly simulate_rigid's total loads
    (induced velocity off) for every channel and coefficient set, in any call order."""
    from ubet import FourierSeries
    from ubet.rigid import WingAngleMotion, simulate_rigid

    forward = WingAngleMotion(
        FourierSeries(0.0, [1.0], [0.1]),
        FourierSeries(0.3, [0.5], [0.0]),
        FourierSeries(0.0, [0.1], [0.0]),
        free_stream=(0.5, 1.5, -0.3),
    )
    t = np.arange(64) / 64
    channels = ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "M_xi", "P")
    run = rigid_run(forward, quarter_ellipse(), 1.0, 1.1, t, n_span=12, channels=channels)
    sets = [
        Coefficients(),
        Coefficients().replace(cl1=1.1, spanwise_drag=0.5, c_rot_omega=0.7),
        Coefficients(),
    ]
    got = [run(co) for co in sets]
    for co, out in zip(sets, got):
        ds = simulate_rigid(
            forward, quarter_ellipse(), 1.0, 1.1, co, t=t, n_span=12, induced_velocity=False
        ).sel(component="total")
        want = {
            "M_xi": ds.M_xi.values,
            "P": ds.P_aero.values,
            **{
                f"{q}{a}": ds[f"{q}_global"].sel(axis=a.lower()).values for q in "FM" for a in "xyz"
            },
        }
        assert list(out) == list(channels)
        for ch in channels:
            np.testing.assert_array_equal(out[ch], want[ch], err_msg=ch)
    for ch in channels:
        np.testing.assert_array_equal(got[0][ch], got[2][ch])


def test_only_pytensors_blas_link_warning_is_silenced():
    """pip's PyTensor warns that it could not link a BLAS; our log density has no BLAS op
    (BENCHMARKS.md), so calib silences that message and no other."""
    import subprocess
    import sys

    code = (
        "import warnings, calib.compat\n"
        "warnings.warn('PyTensor could not link to a BLAS installation. x', UserWarning)\n"
        "warnings.warn('another PyTensor warning', UserWarning)\n"
    )
    err = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stderr
    assert "could not link" not in err and "another PyTensor warning" in err
