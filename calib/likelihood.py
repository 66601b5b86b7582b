"""The discrepancy (noise) models of the calibration, each written once: its log-likelihood in the
PyMC model, its pointwise terms for ArviZ, and its simulation for predictive bands.

Residuals are modelled in units of each channel's standard deviation (``scale``).

``periodic`` (the default): the residual is a zero-mean periodic discrepancy plus white noise,

    y(t) = mu(t) + delta(t) + eps(t),   delta(t) = sum_k a_k cos(2 pi k t/T) + b_k sin(2 pi k t/T),
    a_k, b_k ~ N(0, s_k^2),  s_k = tau k^-decay,  k = 1 .. K,   eps ~ N(0, sigma^2),

a periodic Gaussian process in its spectral (Fourier) form with no constant term. The cycle mean
of the residual is therefore left to the white noise alone (sd sigma / sqrt(n)): the physics must
carry the cycle mean, while the discrepancy absorbs what the physics misses within the wingbeat.
The harmonic coefficients are integrated out analytically: with the basis orthogonalised against
the constant on the sample grid (exactly the Fourier basis on a uniform grid over one wingbeat)
the covariance has eigenvalues ``|phi_j|^2 s_j^2 + sigma^2`` on the basis and ``sigma^2`` off it.

``ar1``: stationary AR(1) residual with lag-one correlation rho; ``iid``: white noise.

By default (a configuration file's ``hold_means``, :func:`cycle_mean_observations`) each
channel's observed cycle mean enters once more as its own observation,
``mean(mu) ~ N(mean(y), (r |mean(y)|)^2)``, through
:attr:`calib.model.CalibrationCase.cycle_means`: the mean is then held to about r of itself
whatever the discrepancy model, at the price of the shape where the physics cannot match both
(small with the default terms: VALIDATION.md section 7).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "KINDS",
    "N_HARMONICS",
    "PeriodicBasis",
    "add_likelihood",
    "noise_names",
    "noise_priors",
    "pointwise",
    "simulate",
    "noise_draws",
    "cycle_mean_observations",
    "CYCLE_MEAN_REL_SD",
    "CYCLE_MEAN_MIN_OVER_RMS",
]

KINDS = ("periodic", "ar1", "iid")
#: harmonics of the periodic discrepancy (features down to 1/20 of a wingbeat); fewer where the
#: grid has too few samples
N_HARMONICS = 20
#: the lowest harmonic of the discrepancy: the cycle mean and the harmonics below K_MIN (the
#: wingbeat's gross shape) are left to the physics and the white noise; the discrepancy takes
#: the short events (reversals) the quasi-steady terms cannot follow. A discrepancy from the
#: first harmonic competes with the physics for the gross shape and wins: measured on the
#: housefly (wingbeat 1, Fx/Fy/Fz NRMSE of the posterior mean), K_MIN = 1: 0.14/0.21/0.38,
#: 3: 0.12/0.28/0.23, 8: 0.062/0.18/0.185, i.i.d. noise: 0.065/0.18/0.18
K_MIN = 8


#: default relative sd of a cycle-mean observation: the wingbeat-to-wingbeat scatter of the CFD's
#: own cycle means (WABBIT bumblebee, wingbeats 1 and 2: 0.7% in Fx, 1.3% in Fy, 2.2% in Fz)
CYCLE_MEAN_REL_SD = 0.02
#: channels whose |cycle mean| is below this fraction of their RMS get no cycle-mean observation
#: (a relative error of a mean near zero means little; issue 8's criterion uses 0.2 RMS)
CYCLE_MEAN_MIN_OVER_RMS = 0.2


def cycle_mean_observations(
    observed, rel_sd=CYCLE_MEAN_REL_SD, min_over_rms=CYCLE_MEAN_MIN_OVER_RMS
):
    """``{channel: (mean, sd)}`` for :attr:`calib.model.CalibrationCase.cycle_means`: the cycle
    mean of each observed channel (arrays of one wingbeat, uniform in time) with sd ``rel_sd``
    times its magnitude, for the channels whose ``|mean| > min_over_rms * RMS``."""
    from .model import CalibrationError  # here: calib.model imports this module

    if not (np.isfinite(rel_sd) and rel_sd > 0):
        raise CalibrationError(
            f"the relative sd of a cycle-mean observation must be > 0, got {float(rel_sd):g}"
        )
    out = {}
    for ch, y in observed.items():
        y = np.asarray(y, float)
        mean, rms = float(np.mean(y)), float(np.sqrt(np.mean(y**2)))
        if abs(mean) > min_over_rms * rms:
            out[ch] = (mean, rel_sd * abs(mean))
    return out


class PeriodicBasis:
    """The discrepancy basis of one case: phases t/T of its samples, harmonic numbers, the
    orthonormalised basis ``Q`` (n, 2K) orthogonal to the constant, the squared norms of the raw
    Fourier columns, and the orthonormal complement (for pointwise terms)."""

    def __init__(self, phase, n_harmonics=N_HARMONICS, k_min=None):
        phase = np.asarray(phase, float)
        n = phase.size
        k_min = K_MIN if k_min is None else k_min
        K = int(max(k_min, min(n_harmonics, (n - 2) // 2)))
        k = np.repeat(np.arange(k_min, K + 1), 2)
        raw = fourier(phase, K, k_min)
        q, _ = np.linalg.qr(np.column_stack([np.ones(n), raw]))
        self.phase, self.k, self.n_harmonics = phase, k.astype(float), K
        self.Q = q[:, 1:]
        self.norm2 = np.sum(raw**2, axis=0)
        self._complement = None

    @property
    def complement(self):
        if self._complement is None:
            from scipy.linalg import null_space

            self._complement = null_space(self.Q.T)
        return self._complement


def fourier(phase, K, k_min=1):
    """Columns cos(2 pi k phase), sin(2 pi k phase), k = k_min..K, interleaved."""
    w = 2.0 * np.pi * np.outer(np.asarray(phase, float), np.arange(k_min, K + 1))
    out = np.empty((w.shape[0], 2 * w.shape[1]))
    out[:, 0::2], out[:, 1::2] = np.cos(w), np.sin(w)
    return out


def noise_names(kind, tag):
    """Names of the noise parameters of one case and channel."""
    if kind == "periodic":
        return {"sigma": f"sigma[{tag}]", "tau": f"tau[{tag}]", "decay": f"decay[{tag}]"}
    if kind == "ar1":
        return {"sigma": f"sigma[{tag}]", "rho": f"rho[{tag}]"}
    return {"sigma": f"sigma[{tag}]"}


def _needs_basis(basis: PeriodicBasis | None) -> PeriodicBasis:
    if basis is None:
        raise ValueError("the periodic likelihood needs its PeriodicBasis of the case's phases")
    return basis


def noise_priors(kind) -> dict:
    """The priors of one channel's noise parameters, by key of :func:`noise_names`: sigma
    and tau half-normal with sd 1 (in units of the channel's standard deviation), the decay
    of the periodic spectrum truncated normal 1 +- 0.5 on [0, 4], the AR(1) coefficient
    :data:`calib.priors.NOISE`'s."""
    from .priors import NOISE, Prior

    out = {"sigma": Prior("halfnormal", {"sigma": 1.0})}
    if kind == "periodic":
        out["tau"] = Prior("halfnormal", {"sigma": 1.0})
        out["decay"] = Prior(
            "truncated_normal", {"mu": 1.0, "sigma": 0.5, "lower": 0.0, "upper": 4.0}
        )
    elif kind == "ar1":
        rho = NOISE["rho"]
        assert isinstance(rho, Prior)  # NOISE also holds the sigma prior's description
        out["rho"] = rho
    return out


def add_likelihood(pm, kind, tag, resid, noise, basis: PeriodicBasis | None = None):
    """Add the log-likelihood of the scaled residual ``resid`` (a PyTensor vector) to the
    current PyMC model, with the noise parameters ``noise`` (``{key: tensor}`` by the keys of
    :func:`noise_names`; :func:`calib.model.build` makes them from :func:`noise_priors`)."""
    sigma = noise["sigma"]
    if kind == "periodic":
        basis = _needs_basis(basis)
        tau, decay = noise["tau"], noise["decay"]
        n, m = basis.Q.shape
        lam = basis.norm2 * tau**2 * pm.math.exp(-2.0 * decay * np.log(basis.k)) + sigma**2
        z = (basis.Q * resid[:, None]).sum(axis=0)  # elementwise: no BLAS call
        rr = pm.math.sum(resid**2)
        ll = -0.5 * (
            pm.math.sum(z**2 / lam)
            + (rr - pm.math.sum(z**2)) / sigma**2
            + pm.math.sum(pm.math.log(lam))
            + (n - m) * pm.math.log(sigma**2)
            + n * np.log(2 * np.pi)
        )
    elif kind == "ar1":
        rho = noise["rho"]
        innov = resid[1:] - rho * resid[:-1]
        s_in = sigma * pm.math.sqrt(1.0 - rho**2)
        ll = pm.logp(pm.Normal.dist(0.0, sigma), resid[0]) + pm.math.sum(
            pm.logp(pm.Normal.dist(0.0, s_in), innov)
        )
    else:
        ll = pm.math.sum(pm.logp(pm.Normal.dist(0.0, sigma), resid))
    pm.Potential(f"loglik[{tag}]", ll)


def pointwise(kind, resid, draws, basis: PeriodicBasis | None = None):
    """Pointwise log-likelihood terms (n_draws, n) of scaled residuals (n_draws, n) that sum to
    the model's log-likelihood: the conditional terms of the AR(1) factorisation, or, for the
    periodic model, the terms along the covariance's eigenvectors (whitened components)."""
    from scipy.stats import norm

    sigma = draws["sigma"][:, None]
    if kind == "iid":
        return norm.logpdf(resid, 0, sigma)
    if kind == "ar1":
        rho = draws["rho"][:, None]
        innov = resid[:, 1:] - rho * resid[:, :-1]
        return np.concatenate(
            [
                norm.logpdf(resid[:, :1], 0, sigma),
                norm.logpdf(innov, 0, sigma * np.sqrt(1 - rho**2)),
            ],
            axis=1,
        )
    basis = _needs_basis(basis)
    lam = (
        basis.norm2[None, :]
        * draws["tau"][:, None] ** 2
        * basis.k[None, :] ** (-2.0 * draws["decay"][:, None])
        + sigma**2
    )
    z = resid @ basis.Q
    w = resid @ basis.complement
    return np.concatenate([norm.logpdf(z, 0, np.sqrt(lam)), norm.logpdf(w, 0, sigma)], axis=1)


def simulate(kind, draws, phase, rng):
    """Noise realisations (n_draws, n) in data units at phases t/T, one per draw of the noise
    parameters (``draws``: arrays in data units for sigma and tau)."""
    phase = np.asarray(phase, float)
    sigma = np.asarray(draws["sigma"], float)
    nd, n = sigma.size, phase.size
    white = rng.normal(0.0, 1.0, (nd, n)) * sigma[:, None]
    if kind == "iid":
        return white
    if kind == "ar1":
        rho = np.asarray(draws["rho"], float)
        e = np.empty((nd, n))
        s_in = sigma * np.sqrt(1 - rho**2)
        e[:, 0] = white[:, 0]
        innov = rng.normal(0.0, 1.0, (nd, n)) * s_in[:, None]
        for i in range(1, n):
            e[:, i] = rho * e[:, i - 1] + innov[:, i]
        return e
    K, k_min = int(draws.get("n_harmonics", N_HARMONICS)), int(draws.get("k_min", K_MIN))
    k = np.repeat(np.arange(k_min, K + 1), 2).astype(float)
    s = np.asarray(draws["tau"], float)[:, None] * k[None, :] ** (
        -np.asarray(draws["decay"], float)[:, None]
    )
    a = rng.normal(0.0, 1.0, (nd, k.size)) * s
    return a @ fourier(phase, K, k_min).T + white


def noise_draws(idata, tag, scale):
    """The noise parameter draws of channel ``tag`` ("case:channel") of a fitted posterior, in
    data units (sigma and tau times the channel's scale)."""
    kind = idata.attrs.get("likelihood", "ar1")
    out = {"kind": kind}
    if kind == "periodic":  # the basis the posterior was fitted with
        out.update(
            n_harmonics=int(idata.attrs.get("n_harmonics", N_HARMONICS)),
            k_min=int(idata.attrs.get("k_min", K_MIN)),
        )
    for key, name in noise_names(kind, tag).items():
        v = idata.posterior[name].values.reshape(-1)
        out[key] = v * scale if key in ("sigma", "tau") else v
    return out
