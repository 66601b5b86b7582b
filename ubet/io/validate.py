"""``ubet validate``: a prediction (the folder ``ubet calibrate --predict`` wrote) scored against
reference data (a solver's run folder or a CSV time history with units), on the metric
definitions of :mod:`ubet.io.scores`: per channel NRMSE, cycle-mean error, correlation, lag,
and coverage and width of every band the prediction has. Writes ``scores.csv``,
``scores.json`` and ``validation.png``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import CFDDataError, UBETError
from .scores import band_scores, metrics

__all__ = ["read_prediction", "reference_at", "score_prediction", "write_scores"]

BAND_KINDS = ("coefficient", "predictive", "surrogate")


def read_prediction(folder) -> dict:
    """prediction.json + prediction.csv of a prediction folder -> dict with ``t``, ``phase``,
    ``mean`` and ``bands`` (kind -> channel -> (lo94, lo50, hi50, hi94))."""
    folder = Path(folder)
    meta_path, csv_path = folder / "prediction.json", folder / "prediction.csv"
    for p in (meta_path, csv_path):
        if not p.is_file():
            raise UBETError(
                f"{folder}: no {p.name}; give the folder that `ubet calibrate "
                "--predict` wrote (or a posterior.nc)"
            )
    try:
        meta = json.loads(meta_path.read_text())
        header = csv_path.read_text().splitlines()[0].split(",")
        data = np.loadtxt(csv_path, delimiter=",", skiprows=1, ndmin=2)
    except (ValueError, UnicodeDecodeError, IndexError) as err:
        raise UBETError(f"{folder}: prediction files unreadable ({err})") from None
    if meta.get("format") != "ubet-prediction/1" or data.shape[1] != len(header):
        raise UBETError(f"{folder}: not a ubet prediction (format {meta.get('format')!r})")
    col = {h: data[:, i] for i, h in enumerate(header)}
    unit = meta["units"]
    q = [f"{p:.2f}" for p in meta["quantiles"]]
    out = {"meta": meta, "t": data[:, 0], "phase": col["t/T [-]"], "mean": {}, "bands": {}}
    for ch in meta["channels"]:
        out["mean"][ch] = col[f"{ch} mean [{unit[ch]}]"]
        for kind in BAND_KINDS:
            names = [f"{ch} {kind} q{x} [{unit[ch]}]" for x in q]
            if all(n in col for n in names):
                v = [col[n] for n in names]
                out["bands"].setdefault(kind, {})[ch] = (v[0], v[1], v[-2], v[-1])
                if kind == "surrogate":
                    out.setdefault("surrogate_mid", {})[ch] = v[len(v) // 2]
    return out


def reference_at(against, pred: dict, **files) -> tuple[dict, dict, list]:
    """Reference channels at the prediction's times from a run folder or a CSV; returns
    (values, units, notes). ``files``: a run folder's ``wing_file`` and ``kinematics_file``
    in place of those its PARAMS.ini names (the wing is the prediction's side)."""
    against = Path(against)
    meta = pred["meta"]
    chans = meta["channels"]
    if against.is_dir():
        from .runs import run_case

        if meta.get("time_unit") != "1/f":
            raise UBETError(
                f"the prediction is in seconds; a run folder ({against}) is in "
                "wingbeats: predict the run folder itself, or validate against a CSV"
            )
        t = pred["t"]
        cycle = int(np.floor(t[0] + 1e-9))
        off = (t[0] - cycle) * t.size
        grid = "start" if abs(off) < 1e-6 else "mid" if abs(off - 0.5) < 1e-6 else None
        if grid is None:
            raise UBETError("the prediction's times are not on a wingbeat grid t = k + i/n")
        side = meta.get("target", {}).get("side", "right")
        try:
            ref = run_case(against, cycle=cycle, n_time=t.size, grid=grid, side=side, **files)
        except CFDDataError as err:
            raise UBETError(str(err)) from None
        if np.max(np.abs(ref.t - t)) > 1e-9:
            raise UBETError("the prediction's times do not match the run's wingbeat grid")
        missing = [c for c in chans if c not in ref.reference]
        if missing:
            raise UBETError(f"{against}: no channel {', '.join(missing)}")
        for c in chans:
            if ref.units[c] != meta["units"][c]:
                raise UBETError(
                    f"{c}: the prediction is in {meta['units'][c]!r}, the run in {ref.units[c]!r}"
                )
        return (
            {c: ref.reference[c] for c in chans},
            {c: ref.units[c] for c in chans},
            list(ref.notes),
        )
    from .reference import read_csv

    try:
        hist = read_csv(against)
    except CFDDataError as err:
        raise UBETError(str(err)) from None
    missing = [c for c in chans if c not in hist.channels]
    if missing:
        raise UBETError(
            f"{against}: no column {', '.join(missing)} (it has {', '.join(hist.channels)})"
        )
    for c in chans:
        if hist.units[c] != meta["units"][c]:
            raise UBETError(
                f"{against}: column {c} is in {hist.units[c]!r}, the prediction in "
                f"{meta['units'][c]!r}; convert one of them"
            )
    if hist.time_units != meta.get("time_unit", "s"):
        raise UBETError(
            f"{against}: time in {hist.time_units!r}, the prediction's in {meta.get('time_unit')!r}"
        )
    t = pred["t"]
    if t[0] < hist.time[0] - 1e-12 or t[-1] > hist.time[-1] + 1e-12:
        raise UBETError(
            f"{against}: covers t = {hist.time[0]:g} .. {hist.time[-1]:g}, the "
            f"prediction t = {t[0]:g} .. {t[-1]:g}"
        )
    res = hist.resample(t, method="linear")
    return (
        {c: res.channel(c) for c in chans},
        {c: hist.units[c] for c in chans},
        [f"{against}: linearly interpolated to the prediction's times"],
    )


def score_prediction(pred: dict, reference: dict) -> dict:
    """channel -> metrics of the posterior-mean model plus, per band kind, coverage and width
    of the 94% and 50% bands."""
    m = metrics(pred["mean"], reference)
    for ch, ref in reference.items():
        for kind, bands in pred["bands"].items():
            if ch in bands:
                lo94, lo50, hi50, hi94 = bands[ch]
                b94, b50 = band_scores(lo94, hi94, ref), band_scores(lo50, hi50, ref)
                m[ch][f"{kind}_inside_94"] = b94["inside"]
                m[ch][f"{kind}_width_94_over_rms"] = b94["width_over_rms"]
                m[ch][f"{kind}_inside_50"] = b50["inside"]
        if ch in pred["bands"].get("surrogate", {}):  # the corrected prediction itself
            mid = pred["surrogate_mid"][ch]
            m[ch]["surrogate_nrmse"] = metrics({ch: mid}, {ch: ref})[ch]["nrmse"]
    return m


def write_scores(scores, pred, reference, units, notes, out, overwrite=False) -> list:
    import matplotlib.pyplot as plt

    from ..plots import figure_bands
    from .cases import atomic_path, check_writable

    out = Path(out)
    files = [out / n for n in ("scores.csv", "scores.json", "validation.png")]
    check_writable(files, overwrite)
    keys = sorted({k for row in scores.values() for k in row})
    out.mkdir(parents=True, exist_ok=True)
    lines = [",".join(["channel", *keys])]
    for ch, row in scores.items():
        lines.append(",".join([ch, *("" if row.get(k) is None else f"{row[k]:.6g}" for k in keys)]))
    with atomic_path(out / "scores.csv") as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    meta = pred["meta"]
    text = json.dumps(
        {
            "prediction": meta.get("name"),
            "target": meta.get("target"),
            "units": units,
            "scores": scores,
            "notes": notes,
            "definitions": "NRMSE = RMS(model - ref) / RMS(ref); mean_error = mean model - mean "
            "ref, mean_error_rel = that / |mean ref|; lag in wingbeats (positive: "
            "the model lags); *_inside_94: share of the reference inside the 94% "
            "band; *_width_94_over_rms: its mean width / RMS(ref)",
        },
        indent=2,
        allow_nan=False,
    )
    with atomic_path(out / "scores.json") as tmp:
        tmp.write_text(text)
    rows = [
        {
            "channel": ch,
            "unit": units[ch],
            "mean": pred["mean"][ch],
            "reference": reference[ch],
            "bands": {k: (b[ch][0], b[ch][-1]) for k, b in pred["bands"].items() if ch in b},
            "title": f"{ch}: NRMSE {s['nrmse']:.3f}, cycle mean {s['mean_model']:.4g} vs "
            f"{s['mean_ref']:.4g}",
        }
        for ch, s in scores.items()
    ]
    fig = figure_bands(
        pred["phase"], rows, f"{meta.get('name')}: model and bands over the reference"
    )
    with atomic_path(out / "validation.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return files
