"""Calibrated predictions on any case: a hover or rigid-wing case file, or a solver's run folder,
with two kinds of bands, labelled:

* **coefficient**: the spread of the model over the posterior draws of its coefficients alone;
* **predictive**: the same plus the fitted discrepancy/noise model (the periodic discrepancy
  and white noise the calibration found, in units of each channel's standard deviation,
  scaled to this case's predicted standard deviation), i.e. where new CFD should fall.

A third kind, **surrogate** (calibrated UBET plus a residual surrogate's correction), needs
both calib and surrogates, so it is composed above them (``ubetcli.compose``) and only written
here (``pred["surrogate"]``).

Writes ``prediction.csv`` (posterior-mean model and both bands over time, units in the
header), ``prediction.json`` (what was predicted from what: posterior, target, bands, cycle
means, notes) and ``prediction.png``. ``ubet validate`` scores these files against CFD.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ubet.errors import CFDDataError, UBETError
from ubet.rigid import RigidCase

from .model import (
    CalibrationError,
    channel_scale,
    mean_model,
    posterior_params,
    posterior_terms,
    predict,
    to_coefficients,
    unit_responses,
)

__all__ = [
    "Target",
    "load_target",
    "load_posterior",
    "predict_target",
    "fitted_channels",
    "posterior_coefficients",
    "PROBS",
    "BANDS",
]

PROBS = (0.03, 0.25, 0.5, 0.75, 0.97)
BANDS = {
    "coefficient": "the model over the posterior draws of its coefficients",
    "predictive": "coefficient draws plus the fitted discrepancy/noise model",
    "surrogate": "posterior mean plus the residual surrogate's zero-mean correction, with "
    "the surrogate's (conformal, distance-widened) 94% band; its 50% band is "
    "the 94% one scaled as for a normal distribution",
}


class Target:
    """What to predict: ``run(Coefficients) -> {channel: values}`` at times ``t`` [s or 1/f],
    ``phase`` t/T of the samples, ``units``, ``channels`` it can give, ``origin`` (a dict naming
    the case file or run folder and wingbeat, written to prediction.json), ``notes``."""

    def __init__(
        self, name, run, t, phase, units, channels, origin, notes=(), time_unit="s", reference=None
    ):
        self.name, self.run, self.t, self.phase = name, run, np.asarray(t), np.asarray(phase)
        self.units, self.channels, self.origin, self.notes = units, channels, origin, notes
        self.time_unit = time_unit
        self.reference = reference  # the run folder's ReferenceCase (surrogate input)


def load_target(path, channels=None, cycle=None, n_time=200, **run_options) -> Target:
    """A run folder (WABBIT/FLUSI) or a case file (hover or rigid-wing TOML) as a target;
    ``run_options``: a run folder's ``wing_file``, ``kinematics_file`` (in place of those its
    PARAMS.ini names) and ``side`` (:func:`ubet.io.runs.run_case`)."""
    from ubet.io import load_case

    from .data import hover_run, model_unit, rigid_run

    path = Path(path)
    if path.is_dir():
        from ubet.io.runs import run_case

        try:
            ref = run_case(path, cycle=cycle, n_time=n_time, **run_options)
        except CFDDataError as err:
            raise CalibrationError(str(err)) from None
        chans = tuple(channels or ("Fx", "Fy", "Fz"))
        bad = [c for c in chans if c not in ref.reference]
        if bad:
            raise CalibrationError(
                f"{path}: no channel {', '.join(bad)}; a run folder gives "
                f"{', '.join(ref.reference)}"
            )

        def run(co):
            out = ref.model(co, induced_velocity=False)
            return {c: out[c] for c in chans}

        return Target(
            ref.name,
            run,
            ref.t,
            ref.t_over_T,
            {c: ref.units[c] for c in chans},
            chans,
            {
                "kind": "run",
                "path": str(path.resolve()),
                "cycle": ref.provenance["cycle"],
                "grid": ref.provenance["grid"],
                "n_time": int(ref.t.size),
                "side": ref.provenance["side"],
            },
            ref.notes,
            time_unit="1/f",
            reference=ref,
        )
    case = load_case(path)
    if isinstance(case, RigidCase):  # a rigid-wing case file
        chans = tuple(channels or ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "P"))
        f = case.frequency
        phase = case.cycle + np.arange(case.n_time) / case.n_time
        t = phase / f
        run = rigid_run(
            case.motion, case.wing, f, case.density, t, case.n_span, chans, case.viscosity
        )
        cycle_ = case.cycle
    else:
        chans = tuple(channels or ("L", "D", "M_f", "Y", "Z", "M"))
        n = case.discretisation.n_time
        f = case.conditions.frequency
        phase = np.arange(n) / n
        t = phase / f
        run = hover_run(case, chans)
        cycle_ = 0
    # (rigid_run and hover_run refuse channels their kind of case does not have)
    units = {c: model_unit(c) for c in chans}
    return Target(
        case.name,
        run,
        t,
        phase - cycle_,
        units,
        chans,
        {"kind": "case_file", "path": str(path.resolve()), "cycle": cycle_, "n_time": int(t.size)},
        (),
    )


def fitted_channels(idata) -> dict:
    """channel -> the fitted cases ("case:channel" tags) whose noise model it has."""
    out: dict[str, list] = {}
    for tag in idata.observed_data.data_vars:
        case, ch = str(tag).split(":", 1)
        out.setdefault(ch, []).append(str(tag))
    return out


def load_posterior(path, error=CalibrationError):
    """A posterior.nc of ``ubet calibrate`` as InferenceData, or ``error`` in one line if the
    file is missing, not netCDF or not a ubet posterior (a forward-model result.nc, say);
    cheap, so callers open it before any simulation."""
    from .compat import load

    path = Path(path)
    hint = "give the posterior.nc that `ubet calibrate` wrote"
    if path.is_dir():
        raise error(f"posterior {path} is a folder; {hint} (DIR/posterior.nc)")
    if not path.is_file():
        raise error(f"posterior {path} does not exist; {hint}")
    try:
        idata = load(path)
    except Exception as err:  # noqa: BLE001 - h5py/netCDF say OSError, ValueError, KeyError
        raise error(
            f"posterior {path} is not a readable netCDF file ({type(err).__name__}); {hint}"
        ) from None
    missing = [k for k in ("family", "likelihood") if k not in idata.attrs]
    if missing or "posterior" not in idata.groups():
        raise error(
            f"{path} is not a ubet posterior (no {(missing or ['posterior'])[0]!r} "
            f"{'attribute' if missing else 'group'}; a result.nc of `ubet predict`?); "
            f"{hint}"
        )
    return idata


def predict_target(posterior, target: Target, random_seed=0) -> dict:
    """Posterior-mean model, coefficient and predictive bands and cycle means of ``target``
    from a saved posterior (path or InferenceData). ``out["surrogate"]`` is left empty: the
    surrogate-corrected band is composed above calib and surrogates (``ubetcli.compose``) and
    written by :func:`write_prediction` where it is filled in."""
    idata = load_posterior(posterior) if isinstance(posterior, (str, Path)) else posterior
    for key in ("family", "likelihood"):
        if key not in idata.attrs:
            raise CalibrationError(
                f"{posterior}: not a ubet posterior (no {key!r} attribute); "
                "give the posterior.nc that ubet calibrate wrote"
            )
    if int(idata.attrs.get("induced_velocity", 0)) != 0:
        raise CalibrationError(
            f"{posterior}: fitted with the induced velocity on, which the "
            "unit-response prediction cannot reproduce"
        )
    family = idata.attrs["family"]
    responses = unit_responses(target.run, family, posterior_terms(idata))
    post = {k: float(np.mean(v)) for k, v in posterior_params(idata).items()}
    mean = mean_model(responses, post, family)
    fitted = fitted_channels(idata)
    noise, notes = {}, list(target.notes)
    from . import likelihood as lik

    for ch in target.channels:
        if ch not in fitted:
            notes.append(f"{ch}: not a calibrated channel; coefficient band only")
            continue
        tag = fitted[ch][0]
        noise[ch] = lik.noise_draws(idata, tag, channel_scale(mean[ch]))
        notes.append(
            f"{ch}: predictive band with the discrepancy/noise model fitted to {tag}"
            f", scaled to this case's predicted standard deviation"
        )
    ds = predict(
        idata, responses, family, target.phase, noise=noise, random_seed=random_seed, probs=PROBS
    )
    out = {
        "t": target.t,
        "phase": target.phase,
        "mean": mean,
        "coefficient": {},
        "predictive": {},
        "cycle_means": {},
        "notes": notes,
        "family": family,
        "likelihood": idata.attrs["likelihood"],
        "terms": list(posterior_terms(idata)),
    }
    for ch in target.channels:
        out["coefficient"][ch] = ds[f"mu:{ch}"].values
        cm = {
            "mean": float(np.mean(mean[ch])),
            "coefficient": [float(v) for v in ds[f"mean:{ch}"].values],
        }
        if ch in noise:
            out["predictive"][ch] = ds[f"y:{ch}"].values
            cm["predictive"] = [float(v) for v in ds[f"ymean:{ch}"].values]
        out["cycle_means"][ch] = cm
    out["surrogate"] = {}
    return out


def posterior_coefficients(posterior, draws=4, random_seed=0, error=CalibrationError):
    """(mean, [draw, ...]) Coefficients of a posterior (path or InferenceData): the posterior
    mean and ``draws`` draws picked at random (seeded); a bad file is ``error`` in one line."""
    idata = load_posterior(posterior, error) if isinstance(posterior, (str, Path)) else posterior
    family = idata.attrs["family"]
    params = posterior_params(idata)
    n = max(np.size(v) for v in params.values())
    rng = np.random.default_rng(random_seed)
    pick = rng.choice(n, size=min(draws, n), replace=False) if draws else []
    mean = to_coefficients({k: float(np.mean(v)) for k, v in params.items()}, family)
    out = [
        to_coefficients(
            {k: float(v if np.ndim(v) == 0 else v[i]) for k, v in params.items()}, family
        )
        for i in pick
    ]
    return mean, out


def write_prediction(pred: dict, target: Target, out, posterior, overwrite=False) -> list:
    """prediction.csv, prediction.json, prediction.png in folder ``out``."""
    import matplotlib.pyplot as plt

    from ubet.io import check_writable
    from ubet.io.cases import atomic_path
    from ubet.plots import figure_bands

    out = Path(out)
    files = [out / n for n in ("prediction.csv", "prediction.json", "prediction.png")]
    check_writable(files, overwrite)
    cols = {f"t [{target.time_unit}]": pred["t"], "t/T [-]": pred["phase"]}
    for ch in target.channels:
        u = target.units[ch]
        cols[f"{ch} mean [{u}]"] = pred["mean"][ch]
        for kind in ("coefficient", "predictive", "surrogate"):
            if ch in pred.get(kind, {}):
                for p, v in zip(PROBS, pred[kind][ch]):
                    cols[f"{ch} {kind} q{p:.2f} [{u}]"] = v
    values = np.column_stack(list(cols.values()))
    if not np.all(np.isfinite(values)):
        raise UBETError("the prediction is not finite; nothing written")
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "prediction.csv") as tmp:
        np.savetxt(tmp, values, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    meta = {
        "format": "ubet-prediction/1",
        "name": target.name,
        "target": target.origin,
        "posterior": str(Path(posterior).resolve()) if isinstance(posterior, (str, Path)) else None,
        "family": pred["family"],
        "likelihood": pred["likelihood"],
        "terms": pred["terms"],
        "channels": list(target.channels),
        "units": target.units,
        "time_unit": target.time_unit,
        "quantiles": list(PROBS),
        "bands": {k: v for k, v in BANDS.items() if k == "coefficient" or pred.get(k)},
        "cycle_means": pred["cycle_means"],
        "notes": list(pred["notes"]),
    }
    with atomic_path(out / "prediction.json") as tmp:
        tmp.write_text(json.dumps(meta, indent=2, allow_nan=False))
    rows = []
    for ch in target.channels:
        cm = pred["cycle_means"][ch]
        rows.append(
            {
                "channel": ch,
                "unit": target.units[ch],
                "mean": pred["mean"][ch],
                "bands": {
                    k: (pred[k][ch][0], pred[k][ch][-1])
                    for k in ("coefficient", "predictive", "surrogate")
                    if ch in pred.get(k, {})
                },
                "title": f"{ch}: cycle mean {cm['mean']:.4g} (94% coefficient "
                f"{cm['coefficient'][0]:.4g} .. {cm['coefficient'][-1]:.4g})",
            }
        )
    fig = figure_bands(pred["phase"], rows, f"{target.name}: calibrated UBET")
    with atomic_path(out / "prediction.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return files
