"""What needs calib and surrogates together, so lives above both: the surrogate-corrected band
of a calibrated prediction, the posterior reader a surrogate's training takes, and the
posterior bands a sweep takes. calib and surrogates import neither each other nor this."""

from __future__ import annotations

import numpy as np

from ubet import Coefficients

__all__ = ["surrogate_bands", "posterior_reader", "sweep_bands"]

#: the 50% half width of a normal distribution over its 94% half width
_Q50_OVER_Q94 = 0.6745 / 1.8808


def surrogate_bands(target, mean, surrogate, notes):
    """channel -> 5 quantile rows (``calib.predict.PROBS``) of the surrogate-corrected prediction
    of a run-folder ``target`` (``calib.predict.Target``): the posterior mean ``mean`` plus the
    surrogate's zero-mean correction (normalised in the surrogate, brought back to the
    channel's units with the ratio of the model's channel to its normalised value), with the
    surrogate's 94% band and the 50% one scaled as for a normal distribution. Appends to
    ``notes``."""
    from calib.model import CalibrationError
    from surrogates.train import corrected_run, surrogate_coefficients

    if target.reference is None:
        raise CalibrationError(
            "--surrogate corrects run folders (their kinematics and wing); "
            "for a hover case file use `ubet predict CASE --surrogate`"
        )
    out_s, info = corrected_run(target.reference, surrogate)
    model_s = target.reference.model(
        surrogate_coefficients(surrogate, Coefficients()), induced_velocity=False
    )
    notes.extend(f"surrogate: {n}" for n in info["notes"])
    bands = {}
    for ch in target.channels:
        s = out_s.get(f"{ch}_plus")
        if s is None:
            notes.append(f"{ch}: the surrogate does not correct this channel")
            continue
        base = s["ubet"]
        scale = float(np.dot(model_s[ch], base) / np.dot(base, base))  # units per normalised
        value = mean[ch] + (s["corrected"] - base) * scale
        lo = value - (s["corrected"] - s["lo"]) * scale
        hi = value + (s["hi"] - s["corrected"]) * scale
        bands[ch] = np.stack(
            [
                lo,
                value - (value - lo) * _Q50_OVER_Q94,
                value,
                value + (hi - value) * _Q50_OVER_Q94,
                hi,
            ]
        )
    return bands


def posterior_reader(path, draws, seed):
    """``read_posterior`` of ``surrogates.train``: (mean, [draw, ...]) Coefficients of a
    ``posterior.nc`` (``calib.predict.posterior_coefficients``), a bad file a SurrogateError."""
    from surrogates.features import SurrogateError

    try:
        from calib.predict import posterior_coefficients
    except ImportError as err:  # pragma: no cover - depends on the install
        raise SurrogateError(
            "a posterior in the configuration needs the calib extra (pip "
            f"install -e '.[calib]'): {err}"
        ) from None
    return posterior_coefficients(path, draws, seed, error=SurrogateError)


def sweep_bands(path, draws, seed, quantiles):
    """``posterior_bands`` of ``ubet.sweep.run_sweep``: ``calib.sweep.Bands`` of a posterior
    (calib imported only for a sweep that has one)."""
    try:
        from calib.sweep import Bands
    except ImportError as err:  # pragma: no cover - depends on the install
        from ubet.sweep import SweepError

        raise SweepError(
            f'posterior bands need the calib extra (pip install -e ".[calib]"): {err}'
        ) from None
    return Bands.from_posterior(path, draws, seed, quantiles)
