"""Posterior bands for design sweeps (``ubet sweep`` with ``posterior = ...``): the posterior
draws of a calibration as matrices over the linear terms, so that every sweep point's cycle
means under all draws cost one small matrix product. :func:`ubet.sweep.run_sweep` takes
:meth:`Bands.from_posterior` as its ``posterior_bands``; the physics package never imports
calib."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ubet.sweep import SweepError, case_kind

from .data import hover_run, rigid_run
from .model import (
    posterior_params,
    posterior_terms,
    response_matrices,
    terms_for,
    unit_responses,
)

__all__ = ["Bands"]


@dataclass(frozen=True)
class Bands:
    """Posterior draws as matrices over the linear terms: a draw's cycle mean of a channel is
    ``M @ a0 + MX @ a1`` with a0 the terms' unit-response cycle means (centre of pressure at
    the leading edge) and a1 their change to the trailing edge, the rows of
    :func:`calib.model.response_matrices` of the cycle means (see calib.model)."""

    family: str
    terms: tuple  # library terms the posterior was fitted with
    M: np.ndarray  # (draws, n_linear_terms): the multipliers
    MX: np.ndarray  # (draws, n_linear_terms): multiplier times centre of pressure
    quantiles: tuple

    @classmethod
    def from_posterior(cls, path, draws=None, seed=0, quantiles=(0.03, 0.5, 0.97)):
        """The bands of ``draws`` posterior draws (default: all; picked at random with
        ``seed``) of a ``posterior.nc`` of ``ubet calibrate``."""
        from .compat import load  # arviz and pymc: here only, not on every sweep worker

        idata = load(path)
        for key in ("family", "priors"):
            if key not in idata.attrs:
                raise SweepError(f"{path}: not a ubet posterior (no {key!r} attribute)")
        if int(idata.attrs.get("induced_velocity", 0)) != 0:
            raise SweepError(
                f"{path}: fitted with the induced velocity on, which the unit-"
                "response bands cannot reproduce"
            )
        family, terms = idata.attrs["family"], posterior_terms(idata)
        params = posterior_params(idata)
        n = max(np.size(v) for v in params.values())
        idx = np.arange(n)
        if draws is not None and draws < n:
            idx = np.sort(np.random.default_rng(seed).choice(n, draws, replace=False))
        p = {k: np.broadcast_to(np.asarray(v, float), (n,))[idx] for k, v in params.items()}
        lin = terms_for(family, terms)
        M = np.stack([p[t.multiplier] for t in lin], 1)
        MX = np.stack([p[t.multiplier] * p[t.cp] if t.cp else np.zeros(idx.size) for t in lin], 1)
        return cls(family, tuple(terms), M, MX, tuple(quantiles))

    def draws_of(self, case, channels) -> np.ndarray:
        """(draws, channels) cycle means of one ``case`` under the posterior draws, from its
        own forward runs (:func:`calib.data.hover_run`, :func:`calib.data.rigid_run`): the
        reference of :meth:`batch_draws`."""
        if case_kind(case) == "hover":
            run = hover_run(case, channels)
        else:
            run = rigid_run(
                case.motion,
                case.wing,
                case.frequency,
                case.density,
                case.times(),
                case.n_span,
                channels,
                viscosity=case.viscosity,
            )
        return self._draws(lambda co: {ch: np.mean(v) for ch, v in run(co).items()}, channels)

    def batch_draws(self, batch, channels) -> np.ndarray:
        """(n_cases, draws, channels) cycle means of every case of a batch
        (:func:`ubet.sweep.prepare_batch`) under the posterior draws: each unit response is
        one vectorised forward run of all the cases (induced velocity off, as fitted)."""
        return self._draws(
            lambda co: batch.cycle_means(channels, co, induced_velocity=False), channels
        )

    def _draws(self, run, channels):
        """The draws' cycle means from ``run(Coefficients) -> {channel: cycle means}`` (one
        number per channel, or an array of cases): ``A0 m + A1 (m x)`` with the response
        matrices of the unit responses (:func:`calib.model.response_matrices`)."""
        lin = terms_for(self.family, self.terms)
        mats = response_matrices(unit_responses(run, self.family, self.terms), lin)
        return np.stack([mats[ch][0] @ self.M.T + mats[ch][1] @ self.MX.T for ch in channels], -1)
