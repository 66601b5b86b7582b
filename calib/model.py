"""Calibration of UBET coefficients against reference time histories: spec -> build -> fit ->
predict.

Structure that makes NUTS fast (PITFALLS.md): with the induced velocity off, every channel of
the model is linear in the coefficient-curve factors, c_rot, the added-mass factor and the C_M
constants, and linear in each centre of pressure given those. So each case is reduced once, by
the physics code itself (:func:`ubet.rigid.simulate_rigid` or :func:`ubet.simulate`), to *unit
responses*: the channel histories for one unit of each term with the centre of pressure at the
leading edge and at the trailing edge. The model is then

    mu(t) = sum_k  m_k(params) [R0_k(t) + x_k(params) (R1_k(t) - R0_k(t))]

which is exact (tested against the direct physics to 1e-12) and costs a few vector operations.
No equation is copied: the unit responses are computed by the forward model.
"""

from __future__ import annotations

import dataclasses
import json
import time as _time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ubet.coefficients import DELAY_FIELDS, Coefficients
from ubet.errors import CoefficientError, UBETError

from . import likelihood as lik
from .priors import (
    FAMILIES,
    LIBRARY_TERMS,
    SPLINE_INTERVALS,
    Prior,
    PriorError,
    build_priors,
    default_priors,
    drop_blocks,
    fourier_curves,
    spline_names,
    spline_smoothness,
)

__all__ = [
    "CalibrationError",
    "Term",
    "terms_for",
    "unit_responses",
    "CalibrationCase",
    "CalibrationSpec",
    "SAMPLERS",
    "build",
    "fit",
    "Fitter",
    "predict",
    "coefficient_curves",
    "mean_model",
    "to_coefficients",
    "posterior_params",
    "posterior_mean_coefficients",
    "posterior_terms",
    "channel_scale",
    "one_period",
]


class CalibrationError(UBETError):
    """Data and model that do not fit together (channels, times, settings)."""


#: the NUTS implementations (:func:`calib.compat.sample`): PyMC's own, or numpyro's in JAX;
#: "auto" picks by the job's size (:func:`resolve_sampler`)
SAMPLERS = ("auto", "pymc", "numpyro")
#: "auto" takes numpyro (when installed) from this many draws, tuning included, over all chains.
#: Since its compile is cached and the priors are vectors (session 10) numpyro is the faster
#: from 2 x (100 + 100) on: the default housefly model, quiet machine, 20.5-21.5 s against 33.9
#: s (PyMC's short tuning left it 455 leapfrog steps per draw, numpyro's 114), 2 x (200 + 200)
#: 20.0 against 48.3 s (BENCHMARKS.md, session 11); 4 x (1000 + 1000) 22-28 s against 77 s.
#: Below it, PyMC's sampler (smoke tests of a few draws, where numpyro's fixed cost dominates)
AUTO_NUMPYRO_MIN_DRAWS = 400
#: how a posterior's ``sampler`` attribute names them
SAMPLER_LABELS = {"pymc": "pymc.sample NUTS", "numpyro": "numpyro NUTS (pymc.sample)"}


ZERO = dict(
    cl0=0.0,
    cl1=0.0,
    cd0=0.0,
    cd1=0.0,
    cm_a=0.0,
    cm_b=0.0,
    c_rot=0.0,
    added_mass_factor=0.0,
    x_cp_translational=0.0,
    x_cp_rotational=0.0,
    x_cp_added_mass=0.0,
)
#: the basis functions of the flexible family, as ubet coefficients
_FOURIER = {name: {("cd0" if name == "cd_h0" else name): 1.0} for name in FAMILIES["fourier"]}
LIT = Coefficients()


def _spline_unit(name, n=SPLINE_INTERVALS):
    """The ubet coefficients of one basis function of the spline family."""
    w = {k: 0.0 for k in spline_names(n)}
    w[name] = 1.0
    return _spline_coefficients(w, n)


def _spline_coefficients(p, n=SPLINE_INTERVALS):
    names = spline_names(n)
    return dict(
        cl_spline=tuple(p[k] for k in names[: n - 1]), cd_spline=tuple(p[k] for k in names[n - 1 :])
    )


@dataclass(frozen=True)
class Term:
    """One linear term: the coefficients that produce its unit response, the parameter that
    multiplies it and the centre-of-pressure parameter (if any) it depends on."""

    name: str
    coefficients: dict
    multiplier: str
    cp: str | None


def terms_for(family: str, terms=tuple(LIBRARY_TERMS)) -> list[Term]:
    """The linear terms of a coefficient family with the library ``terms`` switched on."""
    if family not in FAMILIES:
        raise PriorError(f"unknown coefficient family {family!r}; allowed: {', '.join(FAMILIES)}")
    xt, xr_, xa = "x_cp_translational", "x_cp_rotational", "x_cp_added_mass"
    if family == "fourier":
        curves = [Term(name, coefficients, name, xt) for name, coefficients in _FOURIER.items()]
    elif family == "spline":
        curves = [Term(name, _spline_unit(name), name, xt) for name in FAMILIES["spline"]]
    elif family == "dickinson":
        curves = [
            Term("lift", dict(cl0=LIT.cl0, cl1=LIT.cl1), "lift_scale", xt),
            Term("lift_one", dict(cl0=1.0), "lift_offset", xt),
            Term("drag", dict(cd0=LIT.cd0, cd1=LIT.cd1), "drag_scale", xt),
            Term("drag_one", dict(cd0=1.0), "drag_offset", xt),
        ]
    else:
        curves = [
            Term("lift_sin2", dict(cl1=1.0, cl_rate=2.0, cl_shift_deg=0.0), "lift_amplitude", xt),
            Term("drag_one", dict(cd0=1.0), "drag_mean", xt),
            Term("drag_cos2", dict(cd1=1.0, cd_rate=2.0, cd_shift_deg=0.0), "drag_amplitude", xt),
        ]
    split = "added_mass_pitch" in terms
    # a delayed term's second response is the term fully delayed (its "centre of pressure" the
    # delayed fraction, :data:`calib.priors.DELAYS`); its name, coefficient and multiplier agree
    delay = {term: field for field, term in DELAY_FIELDS.items()}

    def delayed(name):
        return Term(name, {name: 1.0, delay[name]: 0.0}, name, delay[name])

    library = [delayed("rotational_drag")] if "rotational_drag" in terms else []
    if split:
        library.append(
            Term(
                "added_mass_pitch",
                dict(added_mass_factor=0.0, added_mass_pitch_factor=1.0),
                "added_mass_pitch_factor",
                xa,
            )
        )
    for name in ("added_mass_tangential", "added_mass_pitch_chordwise"):
        if name in terms:
            library.append(delayed(name))
    if "spanwise_drag" in terms:
        library.append(Term("spanwise_drag", dict(spanwise_drag=1.0), "spanwise_drag", None))
    if "spanwise_outflow" in terms:
        library.append(
            Term("spanwise_outflow", dict(spanwise_outflow=1.0), "spanwise_outflow", None)
        )
    if "skin_friction" in terms:
        library.append(Term("skin_friction", dict(skin_friction=1.0), "skin_friction", None))
    added_mass = dict(added_mass_factor=1.0, **({"added_mass_pitch_factor": 0.0} if split else {}))
    return (
        curves
        + [
            Term("rotational", dict(c_rot=None), "rot_scale", xr_),
            Term("rotational_rate", dict(c_rot_omega=1.0), "rot_omega", xr_),
            Term("added_mass", added_mass, "added_mass_factor", xa),
            Term("cm_a", dict(cm_a=1.0), "cm_a", None),
            Term("cm_b", dict(cm_b=1.0), "cm_b", None),
        ]
        + library
    )


def unit_responses(run, family: str, terms=tuple(LIBRARY_TERMS)) -> dict:
    """``{term: (R0, R1)}`` where ``run(Coefficients) -> {channel: (n_t,) array}`` is the forward
    model of one case with the induced velocity off; R1 is None for terms without a centre of
    pressure."""
    out = {}
    for term in terms_for(family, terms):
        base = {**ZERO, **term.coefficients}
        try:
            r0 = run(Coefficients(**base))
        except CoefficientError:
            if term.name != "skin_friction":
                raise
            raise CalibrationError(
                "the skin friction (library term skin_friction) needs the fluid's kinematic "
                "viscosity nu [m^2/s], which this case does not give: add viscosity = ... to "
                "its case file's [conditions] (air at 20 C: 1.5e-5; a WABBIT run folder brings "
                "PARAMS.ini's nu; in code calib.data.rigid_run(..., viscosity=nu)), or use a "
                "model without that term"
            ) from None
        r1 = run(Coefficients(**{**base, term.cp: 1.0})) if term.cp else None
        out[term.name] = (r0, r1)
    return out


@dataclass(frozen=True)
class CalibrationCase:
    """One reference case reduced for calibration.

    ``observed`` and every unit response are on the same time grid ``t``; ``run`` is kept so
    that prediction on the case and checks against the direct physics are possible.
    """

    name: str
    t: np.ndarray
    observed: dict
    units: dict
    responses: dict
    run: object = field(repr=False, compare=False)
    provenance: dict = field(default_factory=dict)
    cycle_means: dict = field(default_factory=dict)  # channel -> (mean, sd) extra likelihood
    period: float = 0.0  # wingbeat period in the units of t (0: the span of a uniform t)

    def __post_init__(self):
        if not self.period > 0:
            object.__setattr__(self, "period", one_period(self.t))

    @property
    def phase(self):
        return (self.t - self.t[0]) / self.period

    @classmethod
    def from_run(
        cls,
        name,
        run,
        t,
        observed,
        units,
        family,
        provenance=None,
        cycle_means=None,
        terms=tuple(LIBRARY_TERMS),
        period=0.0,
    ):
        observed = {k: np.asarray(v, float) for k, v in observed.items()}
        responses = unit_responses(run, family, terms)
        first = next(iter(responses.values()))[0]
        missing = [c for c in observed if c not in first]
        if missing:
            raise CalibrationError(
                f"case {name!r}: the model has no channel "
                f"{', '.join(missing)}; it has {', '.join(first)}"
            )
        for ch, y in observed.items():
            if y.shape != (len(t),):
                raise CalibrationError(
                    f"case {name!r}: channel {ch} has {y.size} samples but the kinematics give "
                    f"{len(t)} time steps; the data and kinematics do not match"
                )
            if not np.all(np.isfinite(y)):
                raise CalibrationError(f"case {name!r}: channel {ch} has NaN or inf values")
        return cls(
            name,
            np.asarray(t, float),
            observed,
            dict(units),
            responses,
            run,
            {**dict(provenance or {}), "terms": list(terms)},
            dict(cycle_means or {}),
            float(period),
        )


def one_period(t):
    """The wingbeat period of samples that cover one wingbeat uniformly: n times the step."""
    t = np.asarray(t, float)
    if t.size < 2:
        return 1.0
    return float(t.size * np.median(np.diff(t)))


@dataclass(frozen=True)
class CalibrationSpec:
    """What to calibrate; holds no PyMC state."""

    cases: tuple
    family: str = "fourier"
    likelihood: str = "periodic"  # "periodic", "ar1" or "iid" (calib.likelihood)
    priors: dict | None = None  # name -> Prior or float (fixed); None: defaults
    draws: int = 1000
    tune: int = 1000
    chains: int = 4
    cores: int = 2
    target_accept: float = 0.95
    terms: tuple = tuple(LIBRARY_TERMS)  # library terms switched on (calib.priors.LIBRARY)
    sampler: str = "auto"  # NUTS implementation: one of SAMPLERS (calib.compat.sample)

    def __post_init__(self):
        if self.sampler not in SAMPLERS:
            raise CalibrationError(
                f"sampler must be one of {', '.join(SAMPLERS)}, got {self.sampler!r}"
            )
        if self.likelihood not in lik.KINDS:
            raise CalibrationError(
                f"likelihood must be one of {', '.join(lik.KINDS)}, got {self.likelihood!r}"
            )
        if not self.cases:
            raise CalibrationError("a calibration needs at least one case")
        names = [c.name for c in self.cases]
        if len(set(names)) != len(names):
            raise CalibrationError(f"case names must be unique, got {names}")
        for n in names:
            if not isinstance(n, str) or not n or set(n) & set("/\\"):
                raise CalibrationError(
                    f"case name {n!r} must be a non-empty string without / "
                    "or \\ (it names output files: bands_<name>.png)"
                )
        object.__setattr__(self, "terms", tuple(self.terms))
        for c in self.cases:
            if tuple(c.provenance.get("terms", self.terms)) != self.terms:
                raise CalibrationError(
                    f"case {c.name!r} was reduced with the terms {c.provenance.get('terms')} "
                    f"but the calibration uses {list(self.terms)}: build the case with the "
                    "same terms"
                )
        priors = dict(default_priors(self.family, self.terms))
        for k, v in (self.priors or {}).items():
            if k not in priors:
                raise PriorError(
                    f"unknown parameter {k!r} for family {self.family!r}; valid: "
                    f"{', '.join(priors)}"
                )
            priors[k] = v
        # a centre of pressure and a delayed fraction (a term's second response) lie in [0, 1]
        for name in {t.cp for t in terms_for(self.family, self.terms) if t.cp}:
            p = priors[name]
            lo, hi = p.support() if isinstance(p, Prior) else (p, p)
            if not 0.0 <= lo <= hi <= 1.0:
                raise PriorError(
                    f"the prior of {name} takes values in [{lo:g}, {hi:g}]; {name} is a "
                    "fraction (of the chord, or of its term's loads delayed) and its prior "
                    "must lie within [0, 1] (a truncated_normal with lower and upper in it, a "
                    "beta, a uniform, or a fixed value)"
                )
        object.__setattr__(self, "priors", priors)

    @property
    def free(self):
        return [k for k, v in self.priors.items() if isinstance(v, Prior)]


def to_coefficients(params, family) -> Coefficients:
    """The ubet coefficients equivalent to calibration parameter values (floats)."""
    p = dict(params)
    common = dict(
        cm_a=p["cm_a"],
        cm_b=p["cm_b"],
        c_rot=None,
        c_rot_scale=p["rot_scale"],
        c_rot_omega=p.get("rot_omega", 0.0),
        added_mass_factor=p["added_mass_factor"],
        added_mass_pitch_factor=p.get("added_mass_pitch_factor"),
        added_mass_tangential=p.get("added_mass_tangential", 0.0),
        added_mass_pitch_chordwise=p.get("added_mass_pitch_chordwise", 0.0),
        rotational_drag=p.get("rotational_drag", 0.0),
        spanwise_drag=p.get("spanwise_drag", 0.0),
        spanwise_outflow=p.get("spanwise_outflow", 0.0),
        skin_friction=p.get("skin_friction", 0.0),
        x_cp_translational=p["x_cp_translational"],
        x_cp_rotational=p["x_cp_rotational"],
        x_cp_added_mass=p["x_cp_added_mass"],
        **{field: p.get(field, 0.0) for field in DELAY_FIELDS},
    )
    if family == "fourier":
        return Coefficients(
            cl0=0.0,
            cl1=0.0,
            cd0=p["cd_h0"],
            cd1=0.0,
            **{k: p[k] for k in _FOURIER if k != "cd_h0"},
            **common,
        )
    if family == "spline":
        return Coefficients(cl0=0.0, cl1=0.0, cd0=0.0, cd1=0.0, **_spline_coefficients(p), **common)
    if family == "dickinson":
        return Coefficients(
            cl0=LIT.cl0 * p["lift_scale"] + p["lift_offset"],
            cl1=LIT.cl1 * p["lift_scale"],
            cd0=LIT.cd0 * p["drag_scale"] + p["drag_offset"],
            cd1=LIT.cd1 * p["drag_scale"],
            **common,
        )
    return Coefficients(
        cl0=0.0,
        cl1=p["lift_amplitude"],
        cl_rate=2.0,
        cl_shift_deg=0.0,
        cd0=p["drag_mean"],
        cd1=p["drag_amplitude"],
        cd_rate=2.0,
        cd_shift_deg=0.0,
        **common,
    )


def posterior_params(idata, priors=None) -> dict:
    """Every parameter: all posterior draws (chains stacked) of a free one, the value of a fixed
    one. ``priors`` as in a spec (Prior or float); default: those saved in ``idata.attrs``."""
    from .compat import posterior_draws

    if priors is None:
        priors = json.loads(idata.attrs["priors"])
        # a posterior from before the delays (session 14) was fitted without them
        for fraction, term in DELAY_FIELDS.items():
            if term in priors and fraction not in priors:
                priors[fraction] = 0.0
    return {
        name: (posterior_draws(idata, name) if isinstance(p, (Prior, dict)) else float(p))
        for name, p in priors.items()
    }


def posterior_mean_coefficients(idata) -> Coefficients:
    """Coefficients at the posterior mean of a saved calibration."""
    params = {k: float(np.mean(v)) for k, v in posterior_params(idata).items()}
    return to_coefficients(params, idata.attrs["family"])


def mean_model(responses, params, family):
    """``{channel: mu(t)}`` from unit responses and parameter values (floats, arrays of draws
    with a trailing axis, or PyTensor scalars). The terms are those the responses were built
    with. NumPy values take the matrix form ``mu = A0 m + A1 (m x)`` (:func:`_mean_matrix`: one
    matrix product for all draws); PyTensor ones the term-by-term sum below."""
    terms = [t for t in terms_for(family) if t.name in responses]
    used = [params[t.multiplier] for t in terms] + [params[t.cp] for t in terms if t.cp]
    if terms and all(isinstance(v, (int, float, np.number, np.ndarray)) for v in used):
        return _mean_matrix(responses, params, terms)
    out = {}
    for term in terms_for(family):
        if term.name not in responses:
            continue
        r0, r1 = responses[term.name]
        m = params[term.multiplier]
        x = params[term.cp] if term.cp else None
        for ch, y0 in r0.items():
            contrib = m * (y0 if x is None else y0 + x * (r1[ch] - y0))
            out[ch] = contrib if ch not in out else out[ch] + contrib
    return out


def response_matrices(responses, terms):
    """``{channel: (A0, A1)}``, each ``(n_t, n_terms)``: the terms' unit responses with the
    centre of pressure at the leading edge (A0) and their change to the trailing edge (A1, zero
    for terms without one), so that ``mu = A0 m + A1 (m x)``."""
    out = {}
    for ch in responses[terms[0].name][0]:
        a0 = np.stack([responses[t.name][0][ch] for t in terms], -1)
        a1 = np.stack(
            [
                responses[t.name][1][ch] - responses[t.name][0][ch]
                if t.cp
                else np.zeros_like(responses[t.name][0][ch])
                for t in terms
            ],
            -1,
        )
        out[ch] = (a0, a1)
    return out


def _mean_matrix(responses, params, terms):
    """:func:`mean_model` for NumPy values: floats give ``(n_t,)``; draws, arrays ``(n, 1)`` (a
    trailing axis, as :func:`_draws` makes them) or ``(n,)``, give ``(n, n_t)``."""

    def column(v):
        v = np.asarray(v, dtype=float)
        return v.reshape(-1) if v.ndim else v

    m = [column(params[t.multiplier]) for t in terms]
    mx = [m[i] * column(params[t.cp]) if t.cp else 0.0 * m[i] for i, t in enumerate(terms)]
    M = np.stack(np.broadcast_arrays(*m), -1)  # (T,) or (n, T)
    MX = np.stack(np.broadcast_arrays(*mx), -1)
    return {
        ch: M @ a0.T + MX @ a1.T for ch, (a0, a1) in response_matrices(responses, terms).items()
    }


def mean_graph(responses, params, family, pt):
    """:func:`mean_model` for PyTensor parameters in matrix form, ``mu = A0 m + A1 (m x)`` per
    channel (:func:`response_matrices`), written as elementwise sums rather than ``Dot``
    (PyTensor links no BLAS here): fewer graph nodes, hence a cheaper log density for NUTS. The
    same sum as :func:`mean_model` (tested)."""
    terms = [t for t in terms_for(family) if t.name in responses]
    m = pt.stack([pt.as_tensor_variable(params[t.multiplier]) for t in terms])
    mx = pt.stack(
        [
            pt.as_tensor_variable(params[t.multiplier] * params[t.cp])
            if t.cp
            else pt.as_tensor_variable(0.0)
            for t in terms
        ]
    )
    return {
        ch: (a0 * m[None, :]).sum(axis=1) + (a1 * mx[None, :]).sum(axis=1)
        for ch, (a0, a1) in response_matrices(responses, terms).items()
    }


def channel_scale(y):
    """The unit in which a channel's residual and noise are modelled: its standard deviation."""
    s = float(np.std(y))
    return s if s > 0 else 1.0


def _bases(spec):
    if spec.likelihood != "periodic":
        return {c.name: None for c in spec.cases}
    return {c.name: lik.PeriodicBasis(c.phase) for c in spec.cases}


#: angles at which the flexible family's C_D must be positive (a soft barrier, 0.01 wide)
_CD_GRID = np.radians(np.linspace(0.0, 90.0, 19))


def build(spec: CalibrationSpec):
    """The PyMC model, with coords ``case``, ``channel``, ``time``."""
    import pytensor.tensor as pt

    from .compat import pm

    coords = {"case": [c.name for c in spec.cases]}
    bases = _bases(spec)
    priors = {name: p for name, p in (spec.priors or {}).items() if isinstance(p, Prior)}
    noise = {}  # (case, channel) -> {key: name}
    for case in spec.cases:
        for ch in case.observed:
            names = lik.noise_names(spec.likelihood, f"{case.name}:{ch}")
            noise[case.name, ch] = names
            priors.update({names[k]: p for k, p in lik.noise_priors(spec.likelihood).items()})
    with pm.Model(coords=coords) as model:
        built = build_priors(priors, pm)  # one vector variable per distribution
        params = {name: built.get(name, p) for name, p in (spec.priors or {}).items()}
        if spec.family == "fourier":
            _, cd = fourier_curves(_CD_GRID, params)
            pm.Potential("cd_positive", pm.math.sum(pm.math.log(pm.math.sigmoid(cd / 0.01))))
        if spec.family == "spline":
            pm.Potential("spline_smoothness", spline_smoothness(params))
        for case in spec.cases:
            mu = mean_graph(case.responses, params, spec.family, pt)
            data = _data_values(case)
            for ch in case.observed:
                tag = f"{case.name}:{ch}"
                # data as shared variables, not constants: a model can be refitted to new data
                # without recompiling (:class:`Fitter`)
                inv = pm.Data(f"inv_scale[{tag}]", data[f"inv_scale[{tag}]"])
                ys = pm.Data(f"y[{tag}]", data[f"y[{tag}]"])
                lik.add_likelihood(
                    pm,
                    spec.likelihood,
                    tag,
                    ys - mu[ch] * inv,
                    {k: built[name] for k, name in noise[case.name, ch].items()},
                    bases[case.name],
                )
            for ch, (mean, sd) in case.cycle_means.items():
                pm.Potential(
                    f"loglik_mean[{case.name}:{ch}]",
                    pm.logp(pm.Normal.dist(mean, sd), pm.math.mean(mu[ch])),
                )
    return model


def _data_values(case):
    """The values of a case's ``pm.Data`` containers: each channel scaled by its standard
    deviation, and the inverse scale that brings the model's mean to the same units."""
    out = {}
    for ch, y in case.observed.items():
        scale = channel_scale(y)
        out[f"inv_scale[{case.name}:{ch}]"] = np.asarray(1.0 / scale)
        out[f"y[{case.name}:{ch}]"] = y / scale
    return out


def _draws(params):
    return {k: (v[:, None] if np.ndim(v) else v) for k, v in params.items()}


def _pointwise_loglik(spec, idata):
    """Pointwise log likelihood (:func:`calib.likelihood.pointwise`), computed from the draws
    with NumPy."""
    from .compat import posterior_draws

    params = _draws(posterior_params(idata, spec.priors))
    nc, nd = idata.posterior.sizes["chain"], idata.posterior.sizes["draw"]
    bases = _bases(spec)
    blocks = []
    for case in spec.cases:
        mu = mean_model(case.responses, params, spec.family)
        for ch, y in case.observed.items():
            scale = channel_scale(y)
            tag = f"{case.name}:{ch}"
            draws = {
                k: posterior_draws(idata, name)
                for k, name in lik.noise_names(spec.likelihood, tag).items()
            }
            resid = (y[None, :] - np.broadcast_to(mu[ch], (nc * nd, y.size))) / scale
            ll = lik.pointwise(spec.likelihood, resid, draws, bases[case.name])
            blocks.append((ll - np.log(scale)).reshape(nc, nd, -1))
    return np.concatenate(blocks, axis=-1)


def _predictive(responses, params, noise, family, rng, phase):
    """Mean and predictive draws ``{channel: (n_draws, n_t)}``; ``noise`` maps channel to the
    noise draws of :func:`calib.likelihood.noise_draws` (data units)."""
    n_t = len(phase)
    mu = mean_model(responses, _draws(params), family)
    pred = {}
    for ch, m in mu.items():
        m = np.broadcast_to(m, (m.shape[0] if np.ndim(m) == 2 else 1, n_t))
        if ch not in noise:
            pred[ch] = m
            continue
        e = lik.simulate(noise[ch]["kind"], noise[ch], phase, rng)
        pred[ch] = m + e
    return {ch: np.asarray(v) for ch, v in mu.items()}, pred


def resolve_sampler(spec: CalibrationSpec) -> CalibrationSpec:
    """The spec with ``sampler = "auto"`` replaced by the sampler it runs with: numpyro where
    jax and numpyro are installed and the job has at least :data:`AUTO_NUMPYRO_MIN_DRAWS`
    draws (tuning included, all chains), else PyMC's. A named sampler is kept."""
    if spec.sampler != "auto":
        return spec
    import importlib.util

    def importable(name):
        try:
            return importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):  # a module set to None in sys.modules, say
            return False

    big = spec.chains * (spec.draws + spec.tune) >= AUTO_NUMPYRO_MIN_DRAWS
    installed = importable("jax") and importable("numpyro")
    return dataclasses.replace(spec, sampler="numpyro" if big and installed else "pymc")


def fit(spec: CalibrationSpec, random_seed: int = 0, progressbar: bool = True):
    """Sample the posterior with NUTS (``spec.sampler``: :func:`calib.compat.sample`, "auto"
    by :func:`resolve_sampler`). Returns ArviZ data with posterior, sample stats, log
    likelihood, posterior predictive and observed data; the provenance (the sampler that ran,
    seed, versions, data files, timings, diagnostics) is in ``idata.attrs``."""
    from .compat import require_sampler

    spec = resolve_sampler(spec)
    require_sampler(spec.sampler)  # before the build: a missing library fails at once
    t0 = _time.perf_counter()
    idata = _sample(build(spec), spec, random_seed, progressbar)
    return _finish(spec, idata, random_seed, _time.perf_counter() - t0)


def _sample(model, spec: CalibrationSpec, random_seed, progressbar):
    """:func:`calib.compat.sample` of ``model`` with the spec's sampler and settings."""
    from .compat import sample

    return sample(
        model,
        draws=spec.draws,
        tune=spec.tune,
        chains=spec.chains,
        cores=spec.cores,
        random_seed=random_seed,
        target_accept=spec.target_accept,
        progressbar=progressbar,
        sampler=spec.sampler,
    )


class Fitter:
    """A calibration model built and compiled once and fitted to many data sets on the same
    cases (e.g. the replicates of a parameter-recovery study): only the observed data change
    between fits, swapped into the model's ``pm.Data`` containers. ``Fitter(spec).fit(seed)``
    draws what :func:`fit` draws for the same spec and seed (to rounding, tested:
    :class:`calib.compat.CompiledNUTS`); the model build
    and the compile of its log density and gradient are paid once, and with ``spec.cores = 1``
    the chains run in this process, one after the other, without worker processes. With
    ``spec.sampler = "numpyro"`` only the model build is kept: each fit compiles the log
    density with the new data through :func:`calib.compat.sample` (PyMC's translation to
    JAX, ``get_jaxified_graph``, makes the data constants); "auto" is PyMC's here, whose
    compile is the one a Fitter keeps."""

    def __init__(self, spec: CalibrationSpec):
        from .compat import CompiledNUTS, require_sampler

        if spec.sampler == "auto":
            spec = dataclasses.replace(spec, sampler="pymc")
        require_sampler(spec.sampler)
        self.spec = spec
        self.model = build(spec)
        self._nuts = (
            CompiledNUTS(self.model, spec.target_accept) if spec.sampler == "pymc" else None
        )

    def _swap(self, cases):
        """The spec with ``cases`` in place of its cases; they must differ in observed values
        only (names, channels, time grid, unit responses, cycle-mean terms the same)."""
        cases = tuple(cases)
        old = self.spec.cases
        if [c.name for c in cases] != [c.name for c in old]:
            raise CalibrationError(
                f"the new cases {[c.name for c in cases]} must be the "
                f"fitter's cases {[c.name for c in old]}, in that order"
            )
        for new, ref in zip(cases, old):
            same = (
                list(new.observed) == list(ref.observed)
                and np.array_equal(new.t, ref.t)
                and new.cycle_means == ref.cycle_means
                and list(new.responses) == list(ref.responses)
                and all(_same_response(new.responses[k], ref.responses[k]) for k in ref.responses)
            )
            if not same:
                raise CalibrationError(
                    f"case {new.name!r} differs from the fitted one in more than its observed "
                    "values (channels, times, unit responses or cycle-mean terms): build a new "
                    "Fitter for it"
                )
            for ch, y in new.observed.items():
                if np.shape(y) != ref.observed[ch].shape or not np.all(np.isfinite(y)):
                    raise CalibrationError(
                        f"case {new.name!r}: channel {ch} must have "
                        f"{ref.observed[ch].size} finite samples"
                    )
        return dataclasses.replace(self.spec, cases=cases)

    def fit(self, random_seed: int = 0, progressbar: bool = True, cases=None):
        """:func:`fit` of the spec, or of the spec with ``cases`` (same cases, new observed
        data) in place of its cases."""
        from .compat import pm

        spec = self.spec if cases is None else self._swap(cases)
        t0 = _time.perf_counter()
        data = {}
        for case in spec.cases:
            data.update(_data_values(case))
        pm.set_data(data, model=self.model)
        if self._nuts is None:
            idata = _sample(self.model, spec, random_seed, progressbar)
        else:
            idata = self._nuts.sample(
                draws=spec.draws,
                tune=spec.tune,
                chains=spec.chains,
                cores=spec.cores,
                random_seed=random_seed,
                progressbar=progressbar,
            )
        return _finish(spec, idata, random_seed, _time.perf_counter() - t0)


def _same_response(a, b):
    r0, r1 = a
    s0, s1 = b
    if (r1 is None) != (s1 is None) or list(r0) != list(s0):
        return False
    return all(
        np.array_equal(r0[ch], s0[ch]) and (r1 is None or np.array_equal(r1[ch], s1[ch]))
        for ch in r0
    )


def _finish(spec, idata, random_seed, wall):
    """The log likelihood, posterior predictive, observed data and provenance of a fit."""
    from .compat import diagnostics, versions

    idata.posterior = drop_blocks(idata.posterior)  # the named parameters alone
    idata.attrs["likelihood"] = spec.likelihood
    ll = _pointwise_loglik(spec, idata)
    idata.add_groups(
        {
            "log_likelihood": xr.Dataset(
                {"y": (("chain", "draw", "obs"), ll)},
                coords={"chain": idata.posterior.chain, "draw": idata.posterior.draw},
            )
        }
    )
    params = posterior_params(idata, spec.priors)
    rng = np.random.default_rng(random_seed)
    pp, obs = {}, {}
    nc, nd = idata.posterior.sizes["chain"], idata.posterior.sizes["draw"]
    for case in spec.cases:
        noise = {
            ch: lik.noise_draws(idata, f"{case.name}:{ch}", channel_scale(y))
            for ch, y in case.observed.items()
        }
        _, pred = _predictive(case.responses, params, noise, spec.family, rng, case.phase)
        for ch in case.observed:
            pp[f"{case.name}:{ch}"] = (
                ("chain", "draw", f"time_{case.name}"),
                pred[ch].reshape(nc, nd, -1),
            )
            obs[f"{case.name}:{ch}"] = ((f"time_{case.name}",), case.observed[ch])
    coords = {f"time_{c.name}": c.t for c in spec.cases}
    idata.add_groups(
        {
            "posterior_predictive": xr.Dataset(
                pp, coords={"chain": idata.posterior.chain, "draw": idata.posterior.draw, **coords}
            ),
            "observed_data": xr.Dataset(obs, coords=coords),
        }
    )
    diag = diagnostics(idata, spec.free)
    idata.attrs.update(
        {
            "sampler": SAMPLER_LABELS[spec.sampler],
            "random_seed": int(random_seed),
            "family": spec.family,
            "likelihood": spec.likelihood,
            "terms": json.dumps(spec.terms),
            "n_harmonics": lik.N_HARMONICS,
            "k_min": lik.K_MIN,
            "induced_velocity": 0,  # the unit-response reduction is exact with it off
            "draws": spec.draws,
            "tune": spec.tune,
            "chains": spec.chains,
            "versions": json.dumps(versions()),
            "wall_time_s": wall,
            "diagnostics": json.dumps(diag),
            "priors": json.dumps(
                {
                    k: (dataclasses.asdict(v) if isinstance(v, Prior) else v)
                    for k, v in spec.priors.items()
                }
            ),
            "cases": json.dumps({c.name: c.provenance for c in spec.cases}),
        }
    )
    return idata


def posterior_terms(idata):
    """The library terms a saved posterior was fitted with (older files: none)."""
    return tuple(json.loads(idata.attrs["terms"])) if "terms" in idata.attrs else ()


def predict(
    idata, responses, family, phase, noise=None, random_seed=0, probs=(0.03, 0.25, 0.5, 0.75, 0.97)
):
    """Bands on new kinematics from a posterior: ``responses`` from :func:`unit_responses` of the
    new case, ``phase`` its samples' t/T (or the number of samples of one wingbeat). Returns a
    Dataset of quantiles of the mean (``mu``) and, if ``noise`` (channel -> noise draws of
    :func:`calib.likelihood.noise_draws`) is given, of the predictive (``y``), plus cycle-mean
    quantiles of both."""
    if np.ndim(phase) == 0:
        phase = np.arange(int(phase)) / int(phase)
    n_t = len(phase)
    params = posterior_params(idata)
    rng = np.random.default_rng(random_seed)
    mu, pred = _predictive(responses, params, noise or {}, family, rng, phase)
    q = np.asarray(probs)
    data = {}
    for ch in mu:
        m = np.broadcast_to(mu[ch], (max(np.shape(mu[ch])[0], 1), n_t))
        data[f"mu:{ch}"] = (("quantile", "time"), np.quantile(m, q, axis=0))
        data[f"mean:{ch}"] = (("quantile",), np.quantile(m.mean(axis=1), q))
        if noise and ch in noise:
            data[f"y:{ch}"] = (("quantile", "time"), np.quantile(pred[ch], q, axis=0))
            data[f"ymean:{ch}"] = (("quantile",), np.quantile(pred[ch].mean(axis=1), q))
    return xr.Dataset(data, coords={"quantile": q})


def coefficient_curves(idata, family, alpha_deg=None):
    """Posterior C_L(alpha), C_D(alpha) draws, (n_draws, n_alpha) each, from every parameter's
    draws or fixed value (:func:`posterior_params`); alpha 0..90 deg by 1 deg by default."""
    alpha_deg = np.linspace(0, 90, 91) if alpha_deg is None else alpha_deg
    from ubet.backend import NUMPY
    from ubet.coefficients import lift_drag

    a = np.radians(alpha_deg)[None, :]
    p = _draws(posterior_params(idata))
    if family == "fourier":
        cl, cd = fourier_curves(a, p)
    elif family == "spline":
        from ubet.coefficients import spline_curves

        w = _spline_coefficients(p)
        cl, cd, _, _ = spline_curves(a, w["cl_spline"], w["cd_spline"], xp=NUMPY)
    elif family == "dickinson":
        cl_lit, cd_lit, _, _ = lift_drag(a, *LIT.lift_drag_params(), xp=NUMPY)
        cl = p["lift_scale"] * cl_lit + p["lift_offset"]
        cd = p["drag_scale"] * cd_lit + p["drag_offset"]
    else:
        cl = p["lift_amplitude"] * np.sin(2 * a)
        cd = p["drag_mean"] - p["drag_amplitude"] * np.cos(2 * a)
    shape = (max(np.shape(cl)[0], np.shape(cd)[0]), a.shape[1])
    return np.broadcast_to(cl, shape), np.broadcast_to(cd, shape)
