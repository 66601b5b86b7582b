"""Scores of a model time history against a reference one (CFD or measurement), on the metric
definitions of the accuracy comparison (VALIDATION.md section 7): NRMSE = RMS(model - ref) /
RMS(ref); cycle-mean error, absolute and relative to |mean ref|; correlation; the lag that
best aligns the two (circular, in wingbeats); and the share of the reference inside a band
with the band's mean width over RMS(ref)."""

from __future__ import annotations

import numpy as np

__all__ = ["metrics", "lag", "band_scores"]


def metrics(model: dict, reference: dict) -> dict:
    """Per channel: normalised RMS error RMS(model - ref) / RMS(ref), cycle means and the
    cycle-mean error (model - ref), its ratio to |mean ref|, correlation and lag."""
    out = {}
    for ch, ref in reference.items():
        m = np.asarray(model[ch], float)
        ref = np.asarray(ref, float)
        rms = float(np.sqrt(np.mean(ref**2)))
        mean_ref, mean_model = float(np.mean(ref)), float(np.mean(m))
        out[ch] = {
            "nrmse": float(np.sqrt(np.mean((m - ref) ** 2)) / rms) if rms > 0 else float("inf"),
            "mean_ref": mean_ref,
            "mean_model": mean_model,
            "mean_error": mean_model - mean_ref,
            "mean_error_rel": (mean_model - mean_ref) / abs(mean_ref) if mean_ref else None,
            "mean_over_rms": abs(mean_ref) / rms if rms > 0 else None,
            "corr": (
                float(np.corrcoef(m, ref)[0, 1]) if np.std(m) > 0 and np.std(ref) > 0 else None
            ),
            "lag": lag(m, ref),
        }
    return out


def lag(model, reference) -> float:
    """The shift [wingbeats, in (-1/2, 1/2]] of ``model`` that maximises its circular
    cross-correlation with ``reference`` (samples uniform over one wingbeat); positive: the
    model lags the reference."""
    m = np.asarray(model, float) - np.mean(model)
    r = np.asarray(reference, float) - np.mean(reference)
    n = m.size
    xc = np.fft.irfft(np.fft.rfft(m) * np.conj(np.fft.rfft(r)), n)
    k = int(np.argmax(xc))
    k = k - n if k > n // 2 else k
    return k / n


def band_scores(lo, hi, reference) -> dict:
    """Share of ``reference`` samples inside [lo, hi] and the band's mean width / RMS(ref)."""
    ref = np.asarray(reference, float)
    rms = float(np.sqrt(np.mean(ref**2)))
    return {
        "inside": float(np.mean((ref >= lo) & (ref <= hi))),
        "width_over_rms": float(np.mean(np.asarray(hi) - np.asarray(lo)) / rms)
        if rms > 0
        else None,
    }
