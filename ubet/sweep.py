"""Design sweeps: one base case, ranges of kinematic and planform parameters, cycle means of
every point (optionally with posterior bands) into a chunked Zarr store, computed on
dask.distributed and resumable.

A sweep file (TOML)::

    [sweep]
    case = "chi_0.toml"        # base case, hover or rigid-wing (relative to this file)
    sampling = "grid"          # "grid", "sobol" or "lhs" (scipy.stats.qmc, scrambled, seeded)
    n_points = 64              # sobol/lhs only (grid: the product of the parameters' n)
    seed = 0                   # sobol/lhs and the choice of posterior draws
    chunk_size = 64            # points per task, per Zarr chunk and per vectorised forward
                               # call (64-128 are fastest; memory grows ~1.3 MiB per point)
    n_time = 200               # time steps per wingbeat
    n_span = 20                # span elements
    engine = "numpy"           # hover cases: "numpy", "torch" or "auto"
    channels = ["L", "D"]      # cycle means to store (default: all of the case's kind)
    posterior = "cal/posterior.nc"  # optional: bands on every cycle mean from posterior draws
    draws = 1000               # posterior draws used (default: all)
    quantiles = [0.03, 0.5, 0.97]

    [parameters.stroke_amplitude_deg]
    range = [80.0, 140.0]      # grid: with n = 4; or values = [80, 100, 120]
    n = 4

Parameters (:data:`PARAMETERS`) map onto the case dataclasses with :func:`dataclasses.replace`
(:func:`apply`): ``frequency`` [Hz], ``density`` [kg/m^3], ``stroke_amplitude_deg`` (peak-to-peak
flapping angle psi, or FLUSI's phi; the oscillating part of the series is scaled about its cycle
mean), ``rotation_amplitude_deg`` (peak-to-peak rotation angle at the outermost station, every
station's oscillating part scaled by the same factor; for rigid wings the feathering angle
alpha), ``span_scale`` (R times the factor, chord unchanged), ``chord_scale`` (chord and
feather-axis offset times the factor) and, for rigid wings, ``stroke_plane_deg``.

A chunk's points run through the forward model together (:func:`compute_chunk`): their
kinematics are stacked on a leading axis and the motion path (:mod:`ubet.sections`) evaluates
all of them in one vectorised call, with the same physics and values as one
:func:`ubet.simulate` (or :func:`ubet.rigid.simulate_case`) per point (:func:`cycle_means`),
the induced velocity included where the base case has it.

With a posterior (``ubet calibrate``'s ``posterior.nc``) each point also gets quantiles of its
cycle means over the posterior draws of the coefficients (the calibrated model: induced
velocity off, as it was fitted). Cycle means are linear in the unit responses of
:func:`calib.model.unit_responses`, so the draws cost one small matrix product per point; the
unit responses themselves are one forward run per term for a whole chunk. Those bands are
:class:`calib.sweep.Bands`, handed to :func:`run_sweep` by its caller (``ubet sweep``): this
module, like all of ``ubet``, never imports calib.

The store (Zarr v3, read with :func:`open_sweep`) holds the sampled parameters, one array per
channel on ``point``, ``<channel>_q`` on (``point``, ``quantile``) with bands, and ``done`` on
``chunk``. A chunk's arrays are written completely before its ``done`` flag is set (every Zarr
chunk file is written atomically), so a sweep that was killed resumes where it stopped and
recomputes only unfinished chunks; a store made by a different sweep is never touched without
``overwrite``.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from .errors import UBETError, check_keys
from .io import tables

__all__ = [
    "SweepError",
    "PARAMETERS",
    "SweepSpec",
    "load_sweep",
    "sample_points",
    "apply",
    "cycle_means",
    "prepare_batch",
    "compute_chunk",
    "run_sweep",
    "local_cluster",
    "open_sweep",
    "HOVER_CHANNELS",
    "RIGID_CHANNELS",
]


class SweepError(UBETError):
    """A sweep file, store or scheduler that cannot be used."""


#: parameter -> (kinds it applies to, meaning)
PARAMETERS = {
    "frequency": (("hover", "rigid"), "flapping frequency f [Hz]"),
    "density": (("hover", "rigid"), "air density rho [kg/m^3]"),
    "stroke_amplitude_deg": (("hover", "rigid"), "peak-to-peak flapping angle [deg]"),
    "rotation_amplitude_deg": (
        ("hover", "rigid"),
        "peak-to-peak rotation angle at the "
        "outermost station (rigid: feathering angle alpha) [deg]",
    ),
    "span_scale": (("hover", "rigid"), "wing length R times this factor [-]"),
    "chord_scale": (("hover", "rigid"), "chord and feather-axis offset times this factor [-]"),
    "stroke_plane_deg": (("rigid",), "stroke-plane angle eta [deg]"),
}
#: cycle means stored for a hover case (total of all components; see ubet.simulate)
HOVER_CHANNELS = ("L", "D", "M_f", "Y", "Z", "M", "L_plus", "D_plus")
#: cycle means stored for a rigid-wing case: global force, moment about the pivot, power
RIGID_CHANNELS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "M_xi", "P")
UNITS = {
    "L": "N",
    "D": "N",
    "Y": "N",
    "Z": "N",
    "M_f": "N m",
    "M": "N m",
    "L_plus": "1",
    "D_plus": "1",
    "Fx": "N",
    "Fy": "N",
    "Fz": "N",
    "Mx": "N m",
    "My": "N m",
    "Mz": "N m",
    "M_xi": "N m",
    "P": "W",
}
_FORMAT = "ubet-sweep/1"


# ------------------------------------------------------------------------- the sweep file
@dataclass(frozen=True)
class Range:
    """One swept parameter: ``values`` (grid) or ``low``..``high`` (grid with ``n``, sobol,
    lhs)."""

    name: str
    low: float | None = None
    high: float | None = None
    n: int | None = None
    values: tuple | None = None


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file; paths are absolute. Its fields but ``parameters`` and ``source``
    are the keys of ``[sweep]`` (read by :func:`ubet.io.tables.check`)."""

    case: str = tables.key(doc="the base case file, relative to the sweep file")
    parameters: tuple = tables.key((), file=False)
    sampling: Literal["grid", "sobol", "lhs"] = "grid"
    n_points: int | None = tables.key(None, low=1)
    seed: int = tables.key(0, low=0)
    chunk_size: int = tables.key(64, low=1)
    n_time: int = tables.key(200, low=2)
    n_span: int = tables.key(20, low=2)
    engine: Literal["auto", "numpy", "torch"] = "numpy"
    channels: tuple[str, ...] | None = None
    posterior: str | None = None
    draws: int | None = tables.key(None, low=1)
    quantiles: tuple[float, ...] = tables.key((0.03, 0.25, 0.5, 0.75, 0.97), low=0.0, high=1.0)
    source: str = tables.key("", file=False)

    @property
    def names(self):
        return tuple(p.name for p in self.parameters)


@dataclass(frozen=True)
class RangeTable:
    """``[parameters.NAME]``: ``range`` (with ``n`` for a grid) or ``values`` (grid only)."""

    range: tuple[float, float] | None = tables.key(None, doc="[low, high]")
    n: int | None = tables.key(None, low=2, doc="points from low to high")
    values: tuple[float, ...] | None = None


@dataclass(frozen=True)
class SweepFile:
    """A sweep file: ``[sweep]`` (:class:`SweepSpec`) and ``[parameters.NAME]``
    (:class:`RangeTable`, NAME one of :data:`PARAMETERS`)."""

    sweep: dict
    parameters: dict[str, RangeTable] = tables.key(default_factory=dict)


def _range(name, table: RangeTable, sampling):
    where = f"[parameters.{name}]"
    if table.values is not None:
        if sampling != "grid":
            raise SweepError(
                f'{where}: values = [...] is for sampling = "grid"; {sampling} '
                "needs range = [low, high]"
            )
        if table.range is not None or table.n is not None:
            raise SweepError(f"{where}: give either values or range (+ n), not both")
        if not table.values:
            raise SweepError(f"{where}: values must be a non-empty list of numbers")
        return Range(name, values=table.values)
    if table.range is None:
        raise SweepError(f"{where}: missing range = [low, high]")
    lo, hi = table.range
    if not hi > lo:
        raise SweepError(f"{where}: range must have low < high, got [{lo:g}, {hi:g}]")
    if sampling == "grid":
        if table.n is None:
            raise SweepError(f"{where}: a grid needs n (points from low to high) with range")
    elif table.n is not None:
        raise SweepError(f"{where}: n is for grids; {sampling} takes [sweep] n_points")
    return Range(name, lo, hi, table.n)


def load_sweep(path) -> SweepSpec:
    """Read and check a sweep file; every error is one :class:`SweepError` line naming it."""
    from .io.cases import read_toml

    path = Path(path)
    data = read_toml(path, SweepError, "sweep file")
    try:
        return _parse(data, path)
    except SweepError as err:
        raise SweepError(f"{path}: {err}") from None


def _parse(data, path):
    if isinstance(data.get("parameters"), dict):  # the names first: "did you mean"
        check_keys(data["parameters"], PARAMETERS, "[parameters]", SweepError)
    top = tables.parse(SweepFile, data, "", SweepError)
    sw = tables.check(SweepSpec, top.sweep, "[sweep]", SweepError)
    sampling = sw.get("sampling", "grid")
    if not top.parameters:
        raise SweepError(
            f"no [parameters.NAME] table: nothing to sweep (valid names: {', '.join(PARAMETERS)})"
        )
    ranges = tuple(_range(k, v, sampling) for k, v in top.parameters.items())
    if sampling == "grid" and "n_points" in sw:
        raise SweepError(
            "[sweep] n_points is for sobol/lhs; a grid has the product of its parameters' n"
        )
    if sampling != "grid" and "n_points" not in sw:
        raise SweepError(f'[sweep] sampling = "{sampling}" needs n_points')
    case = (path.parent / sw["case"]).resolve()
    if not case.is_file():
        raise SweepError(f"[sweep] case {sw['case']!r} does not exist (looked for {case})")
    sw["case"] = str(case)
    if "posterior" in sw:
        posterior = (path.parent / sw["posterior"]).resolve()
        if not posterior.is_file():
            raise SweepError(
                f"[sweep] posterior {sw['posterior']!r} does not exist (looked for {posterior})"
            )
        sw["posterior"] = str(posterior)
    if sw.get("channels") == ():
        raise SweepError("[sweep] channels must be a non-empty list of names")
    return SweepSpec(**sw, parameters=ranges, source=str(path.resolve()))


def sample_points(spec: SweepSpec) -> np.ndarray:
    """The sweep's points, (n_points, n_parameters) in the order of ``spec.names``: a grid (the
    first parameter varies slowest) or a scrambled Sobol/Latin-hypercube sample, seeded."""
    if spec.sampling == "grid":
        axes = [
            np.asarray(p.values) if p.values is not None else np.linspace(p.low, p.high, p.n)
            for p in spec.parameters
        ]
        return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(axes))
    from scipy.stats import qmc

    d = len(spec.parameters)
    engine = (
        qmc.Sobol(d, scramble=True, rng=spec.seed)
        if spec.sampling == "sobol"
        else qmc.LatinHypercube(d, rng=spec.seed)
    )
    import warnings

    with warnings.catch_warnings():  # Sobol's "not a power of 2" balance warning
        warnings.simplefilter("ignore", UserWarning)
        unit = engine.random(spec.n_points)
    return qmc.scale(unit, [p.low for p in spec.parameters], [p.high for p in spec.parameters])


# ----------------------------------------------------------------- parameters -> the case
def case_kind(case) -> str:
    return "rigid" if hasattr(case, "motion") else "hover"


@functools.lru_cache(maxsize=256)
def _cycle_mean_and_ptp(series, n=4096):
    """Cycle mean and peak-to-peak range of a series (remembered: every point of a sweep scales
    the same series of its base case)."""
    v = series.evaluate(np.arange(n) / n, 1.0)[0]
    return float(np.mean(v)), float(v.max() - v.min())


def scale_series(series, factor):
    """The series with its oscillating part times ``factor`` about its cycle mean (Fourier: the
    harmonics; a periodic table: its values about their mean over the cycle)."""
    from .kinematics import FourierSeries, PeriodicTable

    if isinstance(series, FourierSeries):
        return FourierSeries(
            series.a0, tuple(factor * a for a in series.a), tuple(factor * b for b in series.b)
        )
    if isinstance(series, PeriodicTable):
        mean, _ = _cycle_mean_and_ptp(series)
        return PeriodicTable(series.tau, tuple(mean + factor * (v - mean) for v in series.values))
    raise SweepError(
        f"cannot scale the amplitude of a {type(series).__name__} (a logged "
        "angle); give the angle as a Fourier series or periodic table"
    )


def _amplitude_factor(series, target_deg, what):
    _, ptp = _cycle_mean_and_ptp(series)
    if ptp <= 0:
        raise SweepError(f"the base case's {what} does not vary, so its amplitude cannot be scaled")
    if not target_deg > 0:
        raise SweepError(f"{what} amplitude must be > 0 deg, got {target_deg!r}")
    return np.radians(target_deg) / ptp


def _scaled_wing(wing, values):
    s, c = values.get("span_scale", 1.0), values.get("chord_scale", 1.0)
    if s == 1.0 and c == 1.0:
        return wing
    if not (s > 0 and c > 0):
        raise SweepError(f"span_scale and chord_scale must be > 0, got {s!r}, {c!r}")
    xf = wing.feather_axis_offset
    xf = c * xf if np.ndim(xf) == 0 else tuple(c * v for v in xf)
    return dataclasses.replace(
        wing, span=s * wing.span, chord=tuple(c * v for v in wing.chord), feather_axis_offset=xf
    )


def apply(case, values: dict, n_time=None, n_span=None):
    """``case`` (a :class:`~ubet.simulate.Case` or :class:`~ubet.rigid.RigidCase`) with the
    swept ``values`` {parameter: value} and the discretisation, by ``dataclasses.replace``."""
    kind = case_kind(case)
    bad = [k for k in values if kind not in PARAMETERS.get(k, ((),))[0]]
    if bad:
        raise SweepError(
            f"parameter(s) {', '.join(bad)} do not apply to a {kind} case; valid: "
            + ", ".join(k for k, (kinds, _) in PARAMETERS.items() if kind in kinds)
        )
    wing = _scaled_wing(case.wing, values)
    if kind == "hover":
        from .simulate import Discretisation

        kin, cond = case.kinematics, case.conditions
        angles = {}  # one replace: the Kinematics checks its angles once
        if "stroke_amplitude_deg" in values:
            k = _amplitude_factor(kin.psi, values["stroke_amplitude_deg"], "flapping angle psi")
            angles["psi"] = scale_series(kin.psi, k)
        if "rotation_amplitude_deg" in values:
            k = _amplitude_factor(
                kin.rotation[-1],
                values["rotation_amplitude_deg"],
                "rotation angle at the outermost station",
            )
            angles["rotation"] = tuple(scale_series(s, k) for s in kin.rotation)
        if angles:
            kin = dataclasses.replace(kin, **angles)
        cond = dataclasses.replace(
            cond, **{k: values[k] for k in ("frequency", "density") if k in values}
        )
        disc = case.discretisation
        disc = Discretisation(n_time or disc.n_time, n_span or disc.n_span)
        return dataclasses.replace(
            case, kinematics=kin, wing=wing, conditions=cond, discretisation=disc
        )
    motion = case.motion
    if "stroke_amplitude_deg" in values:
        k = _amplitude_factor(motion.phi, values["stroke_amplitude_deg"], "positional angle phi")
        motion = dataclasses.replace(motion, phi=scale_series(motion.phi, k))
    if "rotation_amplitude_deg" in values:
        k = _amplitude_factor(
            motion.alpha, values["rotation_amplitude_deg"], "feathering angle alpha"
        )
        motion = dataclasses.replace(motion, alpha=scale_series(motion.alpha, k))
    if "stroke_plane_deg" in values:
        motion = dataclasses.replace(
            motion, stroke_plane=float(np.radians(values["stroke_plane_deg"]))
        )
    extra = {k: values[k] for k in ("frequency", "density") if k in values}
    return dataclasses.replace(
        case,
        motion=motion,
        wing=wing,
        n_time=n_time or case.n_time,
        n_span=n_span or case.n_span,
        **extra,
    )


# ------------------------------------------------------------------------ one point, a chunk
def cycle_means(case, channels, engine="numpy") -> np.ndarray:
    """Cycle means of ``channels`` (total of all components) of one case, by the forward model
    itself (:func:`ubet.simulate` or :func:`ubet.rigid.simulate_case`): the reference of
    :func:`compute_chunk`, which gives the same values for many cases at once."""
    if case_kind(case) == "hover":
        from .simulate import simulate

        ds = simulate(case, engine=engine).sel(component="total")
        return np.array([float(ds[ch].mean()) for ch in channels])
    from .rigid import simulate_case

    ds = simulate_case(case).sel(component="total")
    out = []
    for ch in channels:
        if ch == "P":
            v = ds.P_aero
        elif ch == "M_xi":
            v = ds.M_xi
        else:
            v = ds["F_global" if ch[0] == "F" else "M_global"].sel(axis=ch[1].lower())
        out.append(float(v.mean()))
    return np.array(out)


def prepare_batch(cases):
    """Many cases of one kind and discretisation as one batch for the forward model:
    :class:`ubet.simulate.HoverBatch` or :class:`ubet.rigid.RigidBatch`, whose
    ``cycle_means(channels, coefficients=None, induced_velocity=None)`` gives
    ``{channel: (n_cases,)}`` in one vectorised call."""
    if case_kind(cases[0]) == "hover":
        from .simulate import prepare_hover_batch

        return prepare_hover_batch(cases)
    from .rigid import prepare_rigid_batch

    return prepare_rigid_batch(cases)


def compute_chunk(base, names, points, channels, n_time, n_span, engine="numpy", bands=None):
    """Cycle means (n, channels) of each row of ``points`` (n, parameters) applied to
    ``base``, all rows in one vectorised forward call (:func:`prepare_batch`; the same values
    as :func:`cycle_means` of each point, to rounding); with ``bands``
    (``calib.sweep.Bands``: ``batch_draws(batch, channels)`` and ``quantiles``) also their
    quantiles (n, channels, quantiles). Runs on a worker."""
    if engine != "numpy":
        try:
            import torch

            torch.set_num_threads(1)  # one thread per worker: no oversubscription
        except ImportError:
            pass
    cases = [
        apply(base, dict(zip(names, (float(v) for v in row))), n_time, n_span) for row in points
    ]
    batch = prepare_batch(cases)
    if case_kind(base) == "hover":
        m = batch.cycle_means(channels, engine=engine)
    else:
        m = batch.cycle_means(channels)
    means = np.stack([m[ch] for ch in channels], -1)
    q = None
    if bands is not None:
        draws = bands.batch_draws(batch, channels)  # (n, draws, channels)
        q = np.moveaxis(np.quantile(draws, bands.quantiles, axis=1), 0, -1)
    return {"means": means, "quantiles": q}


# ------------------------------------------------------------------------------ the store
def _fingerprint(spec: SweepSpec, channels) -> str:
    """What makes two sweeps the same: every setting and the bytes of the files they read."""
    h = hashlib.sha256()
    d = dataclasses.asdict(spec)
    d.pop("source")
    d["channels"] = list(channels)
    h.update(json.dumps(d, sort_keys=True, default=str).encode())
    for p in (spec.case, spec.posterior):
        if p:
            h.update(Path(p).read_bytes())
    return h.hexdigest()


def _create_store(path, spec, names, points, channels, fingerprint):
    import zarr

    n, cs = len(points), spec.chunk_size
    n_chunks = -(-n // cs)
    g = zarr.open_group(str(path), mode="w")
    g.attrs.update(
        {
            "format": _FORMAT,
            "fingerprint": fingerprint,
            "complete": False,
            "sweep": json.dumps(dataclasses.asdict(spec), default=str),
            "case": spec.case,
            "kind": "",
            "channels": list(channels),
            "parameters": list(names),
            "posterior": spec.posterior or "",
            "n_time": spec.n_time,
            "n_span": spec.n_span,
            "engine": spec.engine,
            "ubet_version": _version(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
    )
    for j, name in enumerate(names):
        a = g.create_array(
            name,
            shape=(n,),
            chunks=(cs,),
            dtype="float64",
            dimension_names=("point",),
            attributes={"long_name": PARAMETERS[name][1]},
        )
        a[:] = points[:, j]
    for ch in channels:
        g.create_array(
            ch,
            shape=(n,),
            chunks=(cs,),
            dtype="float64",
            fill_value=np.nan,
            dimension_names=("point",),
            attributes={
                "units": UNITS.get(ch, ""),
                "long_name": f"cycle mean of {ch} (UBET, total)",
            },
        )
    if spec.posterior:
        nq = len(spec.quantiles)
        q = g.create_array(
            "quantile", shape=(nq,), chunks=(nq,), dtype="float64", dimension_names=("quantile",)
        )
        q[:] = np.asarray(spec.quantiles)
        for ch in channels:
            g.create_array(
                f"{ch}_q",
                shape=(n, nq),
                chunks=(cs, nq),
                dtype="float64",
                fill_value=np.nan,
                dimension_names=("point", "quantile"),
                attributes={
                    "units": UNITS.get(ch, ""),
                    "long_name": f"quantiles "
                    f"of the cycle mean of {ch} over the posterior draws "
                    "(calibrated model, induced velocity off)",
                },
            )
    g.create_array(
        "done",
        shape=(n_chunks,),
        chunks=(1,),
        dtype="uint8",
        fill_value=0,
        dimension_names=("chunk",),
        attributes={"long_name": "1 once every array of the chunk is written"},
    )
    return g


def _version():
    from . import __version__

    return __version__


def _open_for_resume(path, fingerprint, overwrite):
    """The existing store to resume, or None to create one (removing an old one if allowed)."""
    import zarr

    path = Path(path)
    if not path.exists():
        return None
    if overwrite:
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()
        return None
    try:
        g = zarr.open_group(str(path), mode="r+")
        same = g.attrs.get("format") == _FORMAT and g.attrs.get("fingerprint") == fingerprint
    except Exception:
        g, same = None, False
    if g is None or g.attrs.get("format") != _FORMAT:
        raise SweepError(
            f"{path} exists and is not a ubet sweep store; choose another --out or pass --overwrite"
        )
    if not same:
        raise SweepError(
            f"{path} holds a different sweep (other settings, base case or "
            "posterior); pass --overwrite to start it again or choose another "
            "--out"
        )
    return g


def _write_chunk(g, k, cs, channels, result, bands):
    lo = k * cs
    hi = lo + result["means"].shape[0]
    for j, ch in enumerate(channels):
        g[ch][lo:hi] = result["means"][:, j]
        if bands is not None:
            g[f"{ch}_q"][lo:hi, :] = result["quantiles"][:, j, :]
    g["done"][k] = 1  # only now: the chunk is complete


# ---------------------------------------------------------------------------- the sweep
def run_sweep(
    spec_or_path,
    out,
    scheduler=None,
    workers=None,
    overwrite=False,
    progress=True,
    posterior_bands=None,
    _after_chunk=None,
):
    """Run a sweep into the Zarr store ``out`` and return its path.

    ``scheduler``: None for a new dask.distributed LocalCluster of ``workers`` processes with
    one thread each (default: the machine's cores), an address (``tcp://host:8786``) for an
    existing cluster, or ``"synchronous"`` to compute in this process without dask. Finished
    chunks of an existing store of the same sweep are kept (resume); ``overwrite`` starts
    again. A sweep with a posterior needs ``posterior_bands(path, draws, seed, quantiles)``,
    which returns the draws' bands (``calib.sweep.Bands.from_posterior``; ubet does not import
    calib, ``ubet sweep`` passes it). ``_after_chunk(k)`` is called after chunk ``k`` is
    written (tests use it to stop a sweep part way).
    """
    spec = spec_or_path if isinstance(spec_or_path, SweepSpec) else load_sweep(spec_or_path)
    from .io import load_case

    try:
        base = load_case(spec.case)
    except UBETError as err:
        raise SweepError(f"base case: {err}") from None
    kind = case_kind(base)
    valid = HOVER_CHANNELS if kind == "hover" else RIGID_CHANNELS
    channels = tuple(spec.channels or valid)
    bad = [c for c in channels if c not in valid]
    if bad:
        raise SweepError(
            f"channel(s) {', '.join(bad)} are not cycle means of a {kind} case; "
            f"valid: {', '.join(valid)}"
        )
    names = spec.names
    points = sample_points(spec)
    apply(base, dict(zip(names, points[0])), spec.n_time, spec.n_span)  # fail early
    bands = None
    if spec.posterior:
        if posterior_bands is None:
            raise SweepError(
                "[sweep] posterior: bands need the calibration package; run the "
                "sweep with `ubet sweep`, or pass posterior_bands="
                "calib.sweep.Bands.from_posterior"
            )
        bands = posterior_bands(spec.posterior, spec.draws, spec.seed, spec.quantiles)
    try:  # the first point through the whole model before any store is written
        compute_chunk(base, names, points[:1], channels, spec.n_time, spec.n_span, "numpy", bands)
    except UBETError as err:
        raise SweepError(f"the sweep's first point: {err}") from None
    fp = _fingerprint(spec, channels)
    g = _open_for_resume(out, fp, overwrite)
    if g is None:
        g = _create_store(out, spec, names, points, channels, fp)
        g.attrs["kind"] = kind
    cs = spec.chunk_size
    done = np.asarray(g["done"][:])
    todo = [int(k) for k in np.flatnonzero(done == 0)]
    args = (names, channels, spec.n_time, spec.n_span, spec.engine)
    bar = _progress(len(done), int(done.sum()), progress, f"sweep {Path(out).name}")
    try:
        if scheduler == "synchronous":
            for k in todo:
                res = compute_chunk(
                    base,
                    names,
                    points[k * cs : (k + 1) * cs],
                    channels,
                    spec.n_time,
                    spec.n_span,
                    spec.engine,
                    bands,
                )
                _finish(g, k, cs, channels, res, bands, bar, _after_chunk)
        elif todo:
            _run_distributed(
                g, base, points, todo, cs, args, bands, scheduler, workers, bar, _after_chunk
            )
    finally:
        bar.close()
    if int(np.asarray(g["done"][:]).sum()) == len(done):
        g.attrs["complete"] = True
    return Path(out)


def _finish(g, k, cs, channels, res, bands, bar, hook):
    _write_chunk(g, k, cs, channels, res, bands)
    bar.update(1)
    if hook is not None:
        hook(k)


def _progress(total, initial, enabled, desc):
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, disable=not enabled, desc=desc, unit="chunk")


class _ThreadEnv:
    """One BLAS/OpenMP thread in the worker processes a LocalCluster spawns (they inherit the
    environment), restored afterwards in this process."""

    KEYS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")

    def __enter__(self):
        self.old = {k: os.environ.get(k) for k in self.KEYS}
        os.environ.update({k: "1" for k in self.KEYS})

    def __exit__(self, *exc):
        for k, v in self.old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def local_cluster(n_workers: int):
    """A dask.distributed LocalCluster of ``n_workers`` processes with one thread each (and one
    BLAS/OpenMP thread, :class:`_ThreadEnv`), for :func:`run_sweep`. Its workers keep glibc's
    own allocator thresholds: dask's nanny sets MALLOC_TRIM_THRESHOLD_, which also fixes the
    threshold above which arrays are mapped afresh from the system, so that every array of a
    chunk (megabytes) costs new zeroed pages; measured, that adds a third to a chunk's CPU
    time."""
    import logging

    import dask
    from dask.distributed import LocalCluster

    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    with _ThreadEnv(), dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
        return LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )


def _run_distributed(g, base, points, todo, cs, args, bands, scheduler, workers, bar, hook):
    try:
        from dask.distributed import Client, as_completed
    except ImportError as err:  # pragma: no cover - depends on the install
        raise SweepError(
            f'sweeps need dask.distributed (pip install -e ".[sweep]"), or '
            f"--scheduler synchronous: {err}"
        ) from None
    names, channels, n_time, n_span, engine = args
    cluster = None
    try:
        if scheduler is None:
            cluster = local_cluster(workers or os.cpu_count() or 1)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout="5s")
            except (OSError, TimeoutError) as err:
                raise SweepError(
                    f"cannot reach the dask scheduler at {scheduler!r}: {err}"
                ) from None
        with client:
            base_f = client.scatter(base, broadcast=True)
            bands_f = client.scatter(bands, broadcast=True) if bands is not None else None
            futures = {
                client.submit(
                    compute_chunk,
                    base_f,
                    names,
                    points[k * cs : (k + 1) * cs],
                    channels,
                    n_time,
                    n_span,
                    engine,
                    bands_f,
                    key=f"ubet-sweep-chunk-{k}-{id(g)}",
                    pure=False,
                ): k
                for k in todo
            }
            for fut in as_completed(futures):
                k = futures[fut]
                res = fut.result()
                fut.release()
                _finish(g, k, cs, channels, res, bands, bar, hook)
    finally:
        if cluster is not None:
            cluster.close()


def open_sweep(path):
    """A sweep store as an ``xarray.Dataset`` (parameters and cycle means on ``point``;
    ``<channel>_q`` on (``point``, ``quantile``); ``done`` on ``chunk``)."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise SweepError(f"sweep store {path} does not exist")
    return xr.open_zarr(str(path), consolidated=False)
