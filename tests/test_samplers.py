"""The NUTS implementations of ``CalibrationSpec.sampler`` (calib.compat.sample): an unknown
name or a missing library is a one-line error, and numpyro's NUTS (in JAX) draws the posterior
PyMC's NUTS draws, to Monte Carlo error."""

import dataclasses
import importlib.util
import json
import sys

import numpy as np
import pytest

pytest.importorskip("pymc")

from conftest import DICKINSON_PARAMS as PARAMS  # noqa: E402
from conftest import HOVER_T as T  # noqa: E402
from conftest import symmetric_hover_run  # noqa: E402

from calib.compat import require_sampler  # noqa: E402
from calib.config import load_config  # noqa: E402
from calib.data import synthetic_case  # noqa: E402
from calib.model import CalibrationError, CalibrationSpec, Fitter, fit  # noqa: E402


def small_case(seed=1):
    run = symmetric_hover_run(("Fx", "Fz"), T)
    rng = np.random.default_rng(seed)
    return synthetic_case("c", run, T, PARAMS, "dickinson", 0.05, 0.8, rng)


def test_unknown_sampler_is_a_one_line_error(tmp_path):
    case = small_case()
    with pytest.raises(
        CalibrationError, match=r"^sampler must be one of auto, pymc, numpyro, got 'stan'$"
    ):
        CalibrationSpec((case,), sampler="stan")
    with pytest.raises(CalibrationError, match="sampler must be one of"):
        require_sampler("stan")
    cfg = tmp_path / "c.toml"
    cfg.write_text('[calibration]\nsampler = "stan"\n\n[[case]]\nname = "a"\nchannels = ["L"]\n')
    with pytest.raises(CalibrationError, match="sampler") as err:
        load_config(cfg)
    assert "\n" not in str(err.value) and "stan" in str(err.value)


def test_command_line_sampler_fails_before_any_case_is_read(tmp_path, monkeypatch, capsys):
    from ubetcli.main import main

    cfg = tmp_path / "c.toml"
    cfg.write_text(
        '[[case]]\nname = "a"\ncase_file = "does_not_exist.toml"\n'
        'data = "does_not_exist.csv"\nchannels = ["L"]\n'
    )
    monkeypatch.setitem(sys.modules, "numpyro", None)
    for name, match in (("stan", "sampler must be one of"), ("numpyro", "needs jax and numpyro")):
        assert main(["calibrate", str(cfg), "--out", str(tmp_path / "o"), "--sampler", name]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("ubet calibrate: error: ") and match in err, err
        assert "\n" not in err and "does_not_exist" not in err
    assert not (tmp_path / "o").exists()


def test_missing_numpyro_is_a_one_line_error_before_any_work(monkeypatch):
    monkeypatch.setitem(sys.modules, "numpyro", None)  # `import numpyro` raises ImportError
    spec = CalibrationSpec((small_case(),), family="dickinson", terms=(), sampler="numpyro")
    msg = r"^sampler 'numpyro' needs jax and numpyro \(pip install -e '\.\[fast\]'"
    for call in (lambda: require_sampler("numpyro"), lambda: fit(spec), lambda: Fitter(spec)):
        with pytest.raises(CalibrationError, match=msg) as err:
            call()
        assert "\n" not in str(err.value)
    require_sampler("pymc")  # PyMC's own needs nothing more


def test_auto_takes_numpyro_for_large_jobs_where_installed(monkeypatch):
    from calib.model import AUTO_NUMPYRO_MIN_DRAWS, resolve_sampler

    case = small_case()
    small = CalibrationSpec((case,), family="dickinson", terms=(), draws=50, tune=50, chains=2)
    big = CalibrationSpec((case,), family="dickinson", terms=(), draws=1000, tune=1000, chains=4)
    assert big.sampler == "auto" and 4 * 2000 >= AUTO_NUMPYRO_MIN_DRAWS > 2 * 100
    assert resolve_sampler(small).sampler == "pymc"
    named = dataclasses.replace(big, sampler="pymc")
    assert resolve_sampler(named) is named
    monkeypatch.setitem(sys.modules, "numpyro", None)  # not importable
    assert resolve_sampler(big).sampler == "pymc"
    monkeypatch.delitem(sys.modules, "numpyro")
    if importlib.util.find_spec("numpyro") is not None and importlib.util.find_spec("jax"):
        assert resolve_sampler(big).sampler == "numpyro"
    # a Fitter keeps PyMC's compile: "auto" is pymc there
    fitter = Fitter(small)
    assert fitter.spec.sampler == "pymc"


@pytest.mark.slow
def test_numpyro_posterior_agrees_with_pymc():
    """The same model and data sampled by both: every free parameter's posterior mean agrees
    within 4 combined Monte Carlo standard errors, its sd within 15%; no divergences, and the
    diagnostics read numpyro's sample stats (tree depth, saturation) as PyMC's. Slow: two
    compiles and two samplings of 2 x (400 + 400), about a minute on a loaded machine."""
    pytest.importorskip("numpyro")
    import arviz as az

    spec = CalibrationSpec(
        (small_case(),),
        family="dickinson",
        likelihood="iid",
        terms=(),
        draws=400,
        tune=400,
        chains=2,
        cores=2,
    )

    runs = {
        s: fit(dataclasses.replace(spec, sampler=s), random_seed=4, progressbar=False)
        for s in ("pymc", "numpyro")
    }
    a, b = runs["pymc"], runs["numpyro"]
    assert b.attrs["sampler"].startswith("numpyro")
    assert "numpyro" in json.loads(b.attrs["versions"])
    for name in spec.free:
        ma, mb = (float(r.posterior[name].mean()) for r in (a, b))
        se = np.hypot(*(float(az.mcse(r, var_names=[name])[name]) for r in (a, b)))
        assert abs(ma - mb) < 4 * se, (name, ma, mb, se)
        sa, sb = (float(r.posterior[name].std()) for r in (a, b))
        assert abs(sa - sb) < 0.15 * sa, (name, sa, sb)
    d = json.loads(b.attrs["diagnostics"])
    assert d["divergences"] == 0 and d["rhat_max"] < 1.02
    assert 1 <= d["treedepth_max"] <= 10 and d["treedepth_saturated"] == 0.0
    steps = b.sample_stats["n_steps"].values
    assert np.array_equal(b.sample_stats["reached_max_treedepth"].values, steps >= 1023)


def test_numpyro_draws_what_pm_sample_draws():
    """calib.compat.sample calls PyMC's numpyro entry point directly (skipping pm.sample's
    step assignment and its PyTensor gradient): for the same seed and settings the draws are
    pm.sample(nuts_sampler="numpyro")'s, bit for bit."""
    pytest.importorskip("numpyro")
    from calib.compat import NUMPYRO_MAX_TREE_DEPTH, pm, sample

    with pm.Model() as model:
        a = pm.Normal("a", 0.0, 1.0)
        pm.HalfNormal("b", 1.0)
        pm.Potential("p", pm.logp(pm.Normal.dist(a, 0.5), 0.3))
    kw = dict(draws=20, tune=20, chains=2, random_seed=5, target_accept=0.9, progressbar=False)
    ours = sample(model, cores=2, sampler="numpyro", **kw)
    with model:
        theirs = pm.sample(
            **kw,
            compute_convergence_checks=False,
            nuts_sampler="numpyro",
            nuts_sampler_kwargs={
                "chain_method": "parallel",
                "nuts_kwargs": {"dense_mass": True, "max_tree_depth": NUMPYRO_MAX_TREE_DEPTH},
            },
        )
    for name in ("a", "b"):
        np.testing.assert_array_equal(ours.posterior[name].values, theirs.posterior[name].values)


class _FakeJax:
    """The part of ``jax`` that calib.compat's persistent-cache set-up touches."""

    class config:  # noqa: N801 (jax's own name)
        jax_compilation_cache_dir = None

        @classmethod
        def update(cls, name, value):
            setattr(cls, name, value)


@pytest.mark.parametrize(
    "env, user, expected",
    [
        ({"UBET_JAX_CACHE_DIR": "/x/cache"}, None, "/x/cache"),
        ({"UBET_JAX_CACHE_DIR": ""}, None, None),  # empty: no cache
        ({"XDG_CACHE_HOME": "/x/xdg"}, None, "/x/xdg/ubet/jax"),
        ({"UBET_JAX_CACHE_DIR": "/x/cache"}, "/mine", "/mine"),  # the user's JAX setting kept
    ],
)
def test_jax_compilation_cache_folder(monkeypatch, env, user, expected):
    from calib.compat import _persistent_jax_cache

    for name in ("UBET_JAX_CACHE_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(name, raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    fake = _FakeJax()
    monkeypatch.setattr(_FakeJax.config, "jax_compilation_cache_dir", user)
    _persistent_jax_cache(fake)
    assert fake.config.jax_compilation_cache_dir == expected


def test_jax_compilation_cache_default_is_the_user_cache_folder(monkeypatch, tmp_path):
    from calib.compat import _persistent_jax_cache

    for name in ("UBET_JAX_CACHE_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    fake = _FakeJax()
    monkeypatch.setattr(_FakeJax.config, "jax_compilation_cache_dir", None)
    _persistent_jax_cache(fake)
    assert fake.config.jax_compilation_cache_dir == str(tmp_path / ".cache" / "ubet" / "jax")
