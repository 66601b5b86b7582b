"""Every call into PyMC and ArviZ whose form differs between the Python 3.11 stack (PyMC 5.x,
ArviZ 0.2x: ``InferenceData``) and PyMC 6 / ArviZ 1.x (``xarray.DataTree``) lives here, so that
moving to the new stack changes this one file."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

__all__ = [
    "pm",
    "az",
    "sample",
    "SAMPLERS",
    "require_sampler",
    "CompiledNUTS",
    "summary",
    "diagnostics",
    "loo",
    "compare",
    "save",
    "load",
    "versions",
    "posterior_draws",
]

# PyTensor's graph rewrite local_greedy_distributor is super-linear on large gradients
# (PITFALLS.md); our graphs are small, but keep the known-good setting.
os.environ.setdefault("PYTENSOR_FLAGS", "optimizer_excluding=local_greedy_distributor")

# pip's PyTensor finds no BLAS to link and warns, at its first compile, that operations "will
# be severely degraded". The calibration's log density has no BLAS operation (its ops are
# elementwise sums: BENCHMARKS.md, "BLAS"), so for this package the warning is noise: that one
# message is silenced, nothing else.
warnings.filterwarnings(
    "ignore", message="PyTensor could not link to a BLAS installation", category=UserWarning
)

import arviz as az  # noqa: E402
import pymc as pm  # noqa: E402

from .model import SAMPLERS, CalibrationError  # noqa: E402

#: numpyro's default maximum tree depth (PyMC's NUTS has the same): 2**10 - 1 leapfrog steps
NUMPYRO_MAX_TREE_DEPTH = 10


def _single_threaded_xla():
    """Eigen's kernels (matrix products, e.g. the dense mass matrix's) single-threaded in XLA's
    CPU backend (``--xla_cpu_multi_thread_eigen=false``; by default multi-threaded), so that
    each chain is one thread, as a PyMC chain is one process: threads that split one small
    kernel between busy cores are the oversubscription cliff of the speed issue. Only
    effective before jax starts its backend, so it is set before jax is imported; a value the
    user gave is kept."""
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_multi_thread_eigen" not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} --xla_cpu_multi_thread_eigen=false".strip()


def require_sampler(sampler):
    """Check that ``sampler`` is known and its libraries import; a one-line error otherwise."""
    if sampler not in SAMPLERS:
        raise CalibrationError(f"sampler must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    if sampler == "auto":  # numpyro only where installed (calib.model.resolve_sampler)
        return
    if sampler == "numpyro":
        import sys

        if "jax" not in sys.modules:
            _single_threaded_xla()
        try:
            import jax
            import numpyro  # noqa: F401
        except ImportError as err:
            raise CalibrationError(
                "sampler 'numpyro' needs jax and numpyro (pip install -e '.[fast]', or "
                f"choose sampler 'pymc'): {err}"
            ) from None
        _persistent_jax_cache(jax)


#: environment variable naming the folder of JAX's persistent compilation cache for the numpyro
#: sampler (empty: no cache); default ``$XDG_CACHE_HOME/ubet/jax`` (``~/.cache/ubet/jax``)
JAX_CACHE_ENV = "UBET_JAX_CACHE_DIR"


def _persistent_jax_cache(jax):
    """JAX's persistent compilation cache (``jax_compilation_cache_dir``) in the user's cache
    folder: the XLA compile of numpyro's sampler for a model (seconds) is then paid once per
    model and machine, not once per fit. The folder is ``$UBET_JAX_CACHE_DIR`` when set (empty
    turns the cache off), else ``$XDG_CACHE_HOME/ubet/jax`` or ``~/.cache/ubet/jax``; a cache
    folder the user gave JAX (``JAX_COMPILATION_CACHE_DIR``) is kept. Entries are keyed by the
    compiled program (data included), jax's version and the XLA flags, so a stale entry is
    never used; the folder can be deleted at any time."""
    if jax.config.jax_compilation_cache_dir:
        return
    path = os.environ.get(JAX_CACHE_ENV)
    if path is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        path = os.path.join(base, "ubet", "jax")
    if path:
        jax.config.update("jax_compilation_cache_dir", path)
        # every program, not only those that took over a second to compile (JAX's default):
        # the initial-point check and the post-processing are compiled anew in every
        # process otherwise, about 1 s together (measured)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)


class _jitted_jax_logp:
    """While active, PyMC's JAX log density is jitted where it is called on values:
    ``sample_jax_nuts`` checks each chain's jittered initial point with the *un-jitted*
    function, which JAX then runs primitive by primitive, compiling each one (about 90 small
    XLA programs, 4-5 s for the default model; measured). Jitted, that check is one compile
    of the whole function (cached on disk with the rest, ``_persistent_jax_cache``). Where
    the function is traced (numpyro's sampler) it is the original, so the sampler's program
    and draws are unchanged (a nested jit there measured slower). PyMC 5.x's module attribute
    ``get_jaxified_logp``, which ``sample_jax_nuts`` looks up, is wrapped and restored on
    exit."""

    def __init__(self, pmjax):
        self.pmjax = pmjax

    def __enter__(self):
        import jax

        self.original = original = self.pmjax.get_jaxified_logp

        def jitted(*args, **kwargs):
            logp = original(*args, **kwargs)
            compiled = jax.jit(logp)

            def either(inputs):
                traced = any(isinstance(v, jax.core.Tracer) for v in jax.tree.leaves(inputs))
                return logp(inputs) if traced else compiled(inputs)

            return either

        self.pmjax.get_jaxified_logp = jitted
        return self

    def __exit__(self, *exc):
        self.pmjax.get_jaxified_logp = self.original
        return False


def sample(
    model,
    *,
    draws,
    tune,
    chains,
    cores,
    random_seed,
    target_accept,
    progressbar,
    init="jitter+adapt_full",
    sampler="pymc",
):
    """NUTS with a dense mass matrix (the coefficient factors are correlated: it halves the
    tree depth and removed the divergences seen with a diagonal one), by ``sampler``:

    - ``"pymc"``: PyMC's own NUTS (Python tree building on PyTensor's C log density), ``cores``
      worker processes;
    - ``"numpyro"``: numpyro's NUTS on the log density compiled by PyTensor's JAX linker, the
      whole sampler inside XLA (``pm.sample(nuts_sampler="numpyro")``), every chain in this
      process: with ``cores > 1`` the chains run side by side on XLA's CPU thread pool
      (``chain_method="parallel"``: one XLA host device per chain, PyMC makes 100; the pool
      has one thread per core of the machine, Eigen kernels single-threaded), with
      ``cores = 1`` vectorised on one thread (``"vectorized"``). Its mass matrix is numpyro's
      dense windowed adaptation (``dense_mass=True``) and its initial points PyMC's jitter
      (``init`` is PyMC's only). The sample stats are PyMC's names for numpyro's
      (``diverging``, ``n_steps``, ``tree_depth``, ``energy``...) plus
      ``reached_max_treedepth`` (a tree of 2**10 - 1 leapfrog steps), which PyMC's sampler
      reports itself."""
    import warnings

    require_sampler(sampler)
    common = dict(
        draws=draws,
        tune=tune,
        chains=chains,
        random_seed=random_seed,
        target_accept=target_accept,
        progressbar=progressbar,
        compute_convergence_checks=False,
    )
    if sampler == "numpyro":
        # what pm.sample(nuts_sampler="numpyro") runs, called directly: pm.sample first
        # assigns PyMC's own step methods, which builds PyTensor's gradient of the model
        # (seconds) that numpyro never uses (it differentiates the JAX log density itself)
        import pymc.sampling.jax as pmjax

        with _jitted_jax_logp(pmjax):
            idata = pmjax.sample_numpyro_nuts(
                **common,
                model=model,
                chain_method="parallel" if cores > 1 and chains > 1 else "vectorized",
                nuts_kwargs={"dense_mass": True, "max_tree_depth": NUMPYRO_MAX_TREE_DEPTH},
            )
        steps = idata.sample_stats["n_steps"]
        idata.sample_stats["reached_max_treedepth"] = steps >= 2**NUMPYRO_MAX_TREE_DEPTH - 1
        return idata
    with model, warnings.catch_warnings():
        # PyMC labels its dense-mass-matrix adaptation "experimental"; it is what we use
        warnings.filterwarnings("ignore", message="QuadPotentialFullAdapt is an experimental")
        idata = pm.sample(**common, cores=cores, init=init)
    return idata


class CompiledNUTS:
    """:func:`sample` for one model whose log density and gradient are compiled once, then
    sampled any number of times, e.g. on new data swapped into the model's ``pm.Data``
    containers. For the same seed, data and settings it draws what :func:`sample` draws (to
    rounding: after a data swap the compiled sums can differ in the last bit; tested). It
    repeats PyMC's ``init_nuts`` for ``jitter+adapt_full`` (per-chain seeds, uniform jitter of
    the model's initial point with up to 10 retries, a dense adaptive mass matrix seeded with
    the first chain's seed) with the compiled pieces kept between calls, and hands PyMC's NUTS
    to ``pm.sample``. The compile (seconds to tens of seconds on a busy machine) is paid once
    instead of per fit; with ``cores=1`` the chains also run in this process, with no worker
    start-up."""

    JITTER_RETRIES = 10  # PyMC's default jitter_max_retries

    def __init__(self, model, target_accept):
        from pymc.initial_point import make_initial_point_fn

        self.model, self.target_accept = model, target_accept
        self._fn = model.logp_dlogp_function(ravel_inputs=True)
        self._fn.trust_input = True
        self._jittered = make_initial_point_fn(
            model=model, overrides=None, jitter_rvs=set(model.free_RVs), return_transformed=True
        )
        self._names = [v.name for v in model.value_vars]

    def _logp(self, point):
        from pymc.blocking import DictToArrayBijection

        return self._fn([DictToArrayBijection.map(point).data], extra_vars={})[0]

    def _start(self, seed):
        """PyMC's ``_init_jitter`` for one chain."""
        rng = np.random.default_rng(seed)
        for i in range(self.JITTER_RETRIES + 1):
            point = self._jittered(seed)
            if np.isfinite(self._logp(point)):
                break
            if i == self.JITTER_RETRIES:
                self.model.check_start_vals(point)  # says which variable is bad
            seed = rng.integers(2**30, dtype=np.int64)
        return point

    def sample(self, *, draws, tune, chains, cores, random_seed, progressbar):
        from pymc.blocking import DictToArrayBijection
        from pymc.step_methods.hmc import quadpotential
        from pymc.util import get_random_generator

        # pm.sample's per-chain seeds, as it hands them to init_nuts
        seeds = [rng.integers(2**30) for rng in get_random_generator(random_seed).spawn(chains)]
        starts = [self._start(s) for s in seeds]
        data = [DictToArrayBijection.map(p).data for p in starts]
        n = data[0].size
        import warnings

        with self.model, warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="QuadPotentialFullAdapt is an experimental")
            potential = quadpotential.QuadPotentialFullAdapt(
                n, np.mean(data, axis=0), np.eye(n), 10, rng=seeds[0]
            )
            step = pm.NUTS(
                potential=potential,
                model=self.model,
                rng=seeds[0],
                initial_point=starts[0],
                logp_dlogp_func=self._fn,
                target_accept=self.target_accept,
            )
            starts = [{k: v for k, v in p.items() if k in self._names} for p in starts]
            return pm.sample(
                draws=draws,
                tune=tune,
                chains=chains,
                cores=cores,
                step=step,
                initvals=starts,
                random_seed=random_seed,
                progressbar=progressbar,
                compute_convergence_checks=False,
            )


def summary(idata, var_names):
    return az.summary(idata, var_names=var_names, hdi_prob=0.94)


def diagnostics(idata, var_names) -> dict:
    """R-hat, bulk and tail ESS, divergences after tuning, BFMI per chain (the energy
    diagnostic), the share of draws that hit the maximum tree depth and the deepest tree."""
    rhat = az.rhat(idata, var_names=var_names)
    ess_bulk = az.ess(idata, var_names=var_names, method="bulk")
    ess_tail = az.ess(idata, var_names=var_names, method="tail")
    stats = idata.sample_stats
    div = int(stats["diverging"].sum()) if "diverging" in stats else 0
    bfmi = np.atleast_1d(az.bfmi(idata)).tolist()
    # PyMC's NUTS: reached_max_treedepth per draw, tree_depth the depth reached
    saturated = (
        float(stats["reached_max_treedepth"].mean()) if "reached_max_treedepth" in stats else 0.0
    )
    depth = int(stats["tree_depth"].max()) if "tree_depth" in stats else None
    return {
        "rhat_max": float(max(float(rhat[v].max()) for v in rhat.data_vars)),
        "ess_bulk_min": float(min(float(ess_bulk[v].min()) for v in ess_bulk.data_vars)),
        "ess_tail_min": float(min(float(ess_tail[v].min()) for v in ess_tail.data_vars)),
        "divergences": div,
        "bfmi": [float(b) for b in bfmi],
        "treedepth_saturated": saturated,
        "treedepth_max": depth,
    }


def loo(idata):
    return az.loo(idata, pointwise=True)


def compare(named_idata: dict):
    return az.compare(named_idata, ic="loo")


def save(idata, path):
    path = Path(path)
    idata.to_netcdf(str(path))
    return path


def load(path):
    return az.from_netcdf(str(path))


def posterior_draws(idata, name) -> np.ndarray:
    """All draws of a scalar parameter, chains stacked: shape (n_draws,)."""
    return idata.posterior[name].values.reshape(-1)


def versions() -> dict:
    import sys

    import pytensor
    import scipy

    import ubet

    return {
        "ubet": ubet.__version__,
        "pymc": pm.__version__,
        "arviz": az.__version__,
        "pytensor": pytensor.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        **{
            name: sys.modules[name].__version__
            for name in ("jax", "numpyro")
            if name in sys.modules  # the numpyro sampler ran in this process
        },
    }
