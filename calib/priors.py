"""Priors of the calibrated coefficients: literature-centred defaults, each with its reason, and
overrides from a TOML table. A spec holds no PyMC state; :func:`build_priors` makes the variables.

Parametrisation: the translational coefficient curves are not calibrated through Dickinson's
eight constants (strongly correlated, weakly identified by time histories: PITFALLS.md) but
through standardised scale and offset factors about the literature curve of the chosen family,
``C_L(alpha) = lift_scale C_L,lit(alpha) + lift_offset`` and likewise for C_D, which the data
identify and NUTS samples well. The rotational coefficient is a scale on Eq. (12).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ubet.coefficients import DELAY_FIELDS, Coefficients
from ubet.errors import UBETError, check_keys

__all__ = [
    "PriorError",
    "Prior",
    "build_priors",
    "drop_blocks",
    "BLOCK_PREFIX",
    "FAMILIES",
    "LIBRARY",
    "NOISE",
    "default_priors",
    "priors_from_toml",
    "fourier_prior_means",
    "spline_prior_means",
    "spline_names",
    "spline_smoothness",
    "SPLINE_INTERVALS",
    "SPLINE_CD_LOG_SD",
]


class PriorError(UBETError):
    """An invalid prior specification."""


_DISTS = {
    "normal": ("mu", "sigma"),
    "truncated_normal": ("mu", "sigma", "lower", "upper"),
    "lognormal": ("mu", "sigma"),
    "halfnormal": ("sigma",),
    "beta": ("alpha", "beta"),
    "uniform": ("lower", "upper"),
}


@dataclass(frozen=True)
class Prior:
    """One prior: a distribution name, its parameters and why it was chosen."""

    dist: str
    params: dict
    reason: str = ""

    def __post_init__(self):
        if self.dist not in _DISTS:
            raise PriorError(
                f"unknown prior distribution {self.dist!r}; allowed: {', '.join(_DISTS)}"
            )
        check_keys(self.params, _DISTS[self.dist], f"a {self.dist} prior", PriorError)
        missing = [k for k in _DISTS[self.dist] if k not in self.params]
        if missing:
            raise PriorError(
                f"{self.dist} prior needs {', '.join(_DISTS[self.dist])}; missing "
                f"{', '.join(missing)}"
            )
        vals = {}
        for k, v in self.params.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise PriorError(
                    f"{self.dist} prior parameter {k} must be a finite number, got {v!r}"
                )
            vals[k] = float(v)
        for k in ("sigma", "alpha", "beta"):
            if k in vals and vals[k] <= 0:
                raise PriorError(f"{self.dist} prior parameter {k} must be > 0, got {vals[k]}")
        if "lower" in vals and vals["lower"] >= vals["upper"]:
            raise PriorError(
                f"{self.dist} prior needs lower < upper, got {vals['lower']} and {vals['upper']}"
            )
        object.__setattr__(self, "params", vals)

    def support(self) -> tuple[float, float]:
        """The interval the distribution's values lie in."""
        p = self.params
        if self.dist in ("truncated_normal", "uniform"):
            return p["lower"], p["upper"]
        if self.dist in ("lognormal", "halfnormal"):
            return 0.0, np.inf
        if self.dist == "beta":
            return 0.0, 1.0
        return -np.inf, np.inf

    def mean(self) -> float:
        p = self.params
        if self.dist in ("normal",):
            return p["mu"]
        if self.dist == "truncated_normal":
            from scipy.stats import truncnorm

            a, b = (p["lower"] - p["mu"]) / p["sigma"], (p["upper"] - p["mu"]) / p["sigma"]
            return float(truncnorm.mean(a, b, loc=p["mu"], scale=p["sigma"]))
        if self.dist == "lognormal":
            return float(np.exp(p["mu"] + 0.5 * p["sigma"] ** 2))
        if self.dist == "halfnormal":
            return p["sigma"] * np.sqrt(2 / np.pi)
        if self.dist == "beta":
            return p["alpha"] / (p["alpha"] + p["beta"])
        return 0.5 * (p["lower"] + p["upper"])


def _build_dist(dist, name, p, pm, shape):
    """The PyMC distribution ``dist`` with parameters ``p`` (floats or arrays)."""
    if dist == "normal":
        return pm.Normal(name, mu=p["mu"], sigma=p["sigma"], shape=shape)
    if dist == "truncated_normal":
        return pm.TruncatedNormal(
            name, mu=p["mu"], sigma=p["sigma"], lower=p["lower"], upper=p["upper"], shape=shape
        )
    if dist == "lognormal":
        return pm.LogNormal(name, mu=p["mu"], sigma=p["sigma"], shape=shape)
    if dist == "halfnormal":
        return pm.HalfNormal(name, sigma=p["sigma"], shape=shape)
    if dist == "beta":
        return pm.Beta(name, alpha=p["alpha"], beta=p["beta"], shape=shape)
    return pm.Uniform(name, lower=p["lower"], upper=p["upper"], shape=shape)


#: the vector variables :func:`build_priors` samples are named ``prior_block[<dist>]``
BLOCK_PREFIX = "prior_block"


def build_priors(priors: dict, pm) -> dict:
    """``{name: Prior}`` as PyMC variables in the current model, ``{name: scalar tensor}``.

    The priors of one distribution share one vector random variable, ``prior_block[<dist>]``
    (elementwise parameters, in the order given), and each named parameter is a
    ``pm.Deterministic`` of its element, so the posterior keeps the names. The log density is
    the same sum of the same terms as with one scalar variable per prior; the compiled
    program is a few vector operations instead of dozens of scalar ones (each TruncatedNormal
    with its interval transform alone is about 100 PyTensor nodes): measured on the default
    housefly model (30 values), one JAX log density and gradient 125 -> 40-56 us, and with
    the jitted initial points (:mod:`calib.compat`) the whole 4 x (1000 + 1000) fit 43 -> 23 s
    (BENCHMARKS.md, session 10). :func:`drop_blocks` takes the vector variables out of a
    posterior."""
    groups: dict[str, list[str]] = {}
    for name, prior in priors.items():
        groups.setdefault(prior.dist, []).append(name)
    out = {}
    for dist, names in groups.items():
        params = {k: np.array([priors[n].params[k] for n in names]) for k in _DISTS[dist]}
        block = _build_dist(dist, f"{BLOCK_PREFIX}[{dist}]", params, pm, len(names))
        for i, name in enumerate(names):
            out[name] = pm.Deterministic(name, block[i])
    return out


def drop_blocks(posterior):
    """A posterior (``xarray.Dataset``) without :func:`build_priors`' vector variables and
    their dimensions: the named parameters alone, as with one variable per prior."""
    blocks = [v for v in posterior.data_vars if str(v).startswith(BLOCK_PREFIX + "[")]
    dims = {d for v in blocks for d in posterior[v].dims} - {"chain", "draw"}
    return posterior.drop_vars(blocks).drop_dims(list(dims), errors="ignore")


#: harmonics k of the flexible family (a subset of ubet.coefficients.HARMONICS)
FOURIER_HARMONICS = (2, 4, 6)


def fourier_curves(alpha, p):
    """C_L, C_D of the flexible family at angles ``alpha`` [rad] (a NumPy array) for weights
    ``p`` (floats, arrays of draws broadcasting against alpha, or PyTensor scalars)."""
    cl = sum(p[f"cl_h{k}"] * np.sin(k * alpha) for k in FOURIER_HARMONICS)
    cd = p["cd_h0"] + sum(p[f"cd_h{k}"] * np.cos(k * alpha) for k in FOURIER_HARMONICS)
    return cl, cd


#: Coefficient-curve families: which parameters shape C_L and C_D.
FAMILIES = {
    # flexible curves: C_L = sum cl_hk sin(k alpha), C_D = cd_h0 + sum cd_hk cos(k alpha),
    # k in FOURIER_HARMONICS (the plate's symmetries hold for any weights; a GP-like smoothness
    # prior centred on Dickinson's curves, C_D > 0 enforced on a grid)
    "fourier": (
        *(f"cl_h{k}" for k in FOURIER_HARMONICS),
        *(f"cd_h{k}" for k in (0, *FOURIER_HARMONICS)),
    ),
    # scale/offset about Dickinson et al. (1999)
    "dickinson": ("lift_scale", "lift_offset", "drag_scale", "drag_offset"),
    # spline curves (ubet.coefficients.spline_curves): local cubic B-splines on
    # SPLINE_INTERVALS equal intervals of 0..90 deg with the plate's symmetries for any weights;
    # C_D > 0 exactly (log-normal weights); a random-walk prior centred on Dickinson's curves.
    # Filled in below, with the names of spline_names(SPLINE_INTERVALS).
    "spline": (),
    # C_L = lift_amplitude sin(2 alpha), C_D = drag_mean - drag_amplitude cos(2 alpha)
    # (Wang, Birch & Dickinson 2004 form; literature values 1.2, 1.4, 1.0)
    "sine": ("lift_amplitude", "drag_mean", "drag_amplitude"),
}

_COMMON: dict[str, Prior | float] = {
    "cm_a": Prior(
        "normal",
        {"mu": 1.451, "sigma": 0.5},
        "Han et al. hawkmoth fit, Eq. (15); sd about a third of the value: the wing "
        "shape and Reynolds number differ from the robotic hawkmoth",
    ),
    "cm_b": Prior("normal", {"mu": 1.256, "sigma": 0.5}, "as cm_a"),
    "rot_scale": Prior(
        "normal",
        {"mu": 1.0, "sigma": 0.4},
        "scale on c_rot = pi(0.75 - x_f/c) (Eq. 12); Sane & Dickinson measured "
        "values within about 40% of the theory over their range of rotation rates",
    ),
    # slope of c_rot in the rotation rate of Eq. (11); fixed at the paper's 0 unless a prior is
    # given, e.g. [priors.rot_omega] dist = "normal", mu = 0, sigma = 3 (Sane & Dickinson 2002
    # saw c_rot rise by about 1 over omega_hat = 0.17-0.37)
    "rot_omega": 0.0,
    "added_mass_factor": Prior(
        "truncated_normal",
        {"mu": 1.0, "sigma": 0.3, "lower": 0.0, "upper": 3.0},
        "multiplies the cylinder added mass pi/4 rho c^2 (Eq. 6); the "
        "flat-plate potential-flow value is 1, real wings within ~30%",
    ),
    "x_cp_translational": Prior(
        "truncated_normal",
        {"mu": 0.1946, "sigma": 0.1, "lower": 0.0, "upper": 1.0},
        "offset of Eqs. (16)-(17) in chords from the leading edge; "
        "translational centres of pressure lie in 0.1-0.5 c",
    ),
    "x_cp_rotational": Prior(
        "truncated_normal",
        {"mu": 0.5, "sigma": 0.15, "lower": 0.0, "upper": 1.0},
        "the paper assumes mid-chord and names it a likely error source",
    ),
    "x_cp_added_mass": Prior(
        "truncated_normal",
        {"mu": 0.5, "sigma": 0.15, "lower": 0.0, "upper": 1.0},
        "as x_cp_rotational",
    ),
}

_FAMILY: dict[str, dict[str, Prior | float]] = {
    "dickinson": {
        "lift_scale": Prior(
            "normal",
            {"mu": 1.0, "sigma": 0.3},
            "Dickinson's C_L was measured on a Drosophila wing at Re ~ 200; "
            "other wings and Re differ by up to ~30% in peak C_L",
        ),
        "lift_offset": Prior(
            "normal",
            {"mu": 0.0, "sigma": 0.2},
            "shift of the whole curve, of the order of the scatter between "
            "published C_L(alpha) fits",
        ),
        "drag_scale": Prior("normal", {"mu": 1.0, "sigma": 0.3}, "as lift_scale"),
        "drag_offset": Prior("normal", {"mu": 0.0, "sigma": 0.2}, "as lift_offset"),
    },
    "sine": {
        "lift_amplitude": Prior(
            "normal",
            {"mu": 1.2, "sigma": 0.4},
            "Wang et al. (2004) quasi-steady fit, 1.2 sin(2 alpha)",
        ),
        "drag_mean": Prior("normal", {"mu": 1.4, "sigma": 0.4}, "Wang et al. (2004): 1.4"),
        "drag_amplitude": Prior("normal", {"mu": 1.0, "sigma": 0.4}, "Wang et al. (2004): 1.0"),
    },
}

#: The term library beyond the paper's three terms, each linear in its coefficient; a
#: calibration switches them on by name (``terms = [...]`` in the config; default: all).
LIBRARY = {
    "rotational_drag": Prior(
        "truncated_normal",
        {"mu": 3.46, "sigma": 1.5, "lower": 0.0, "upper": 10.0},
        "C_rd of the rotational drag (Cai et al. 2021): each chord point "
        "moving normal to the wing meets the drag of a plate broadside, "
        "Dickinson's C_D(90 deg) = 3.46; sd wide, the value of a rotating "
        "plate is not well known",
    ),
    "added_mass_pitch_factor": Prior(
        "truncated_normal",
        {"mu": 1.0, "sigma": 0.5, "lower": 0.0, "upper": 3.0},
        "added mass of the angular acceleration (Whitney & Wood "
        "2010 Eq. 2.40), the flat-plate value is 1; wider than "
        "added_mass_factor: fitted values of 0.3-0.7 are reported",
    ),
    "spanwise_drag": Prior(
        "truncated_normal",
        {"mu": 0.1, "sigma": 0.5, "lower": 0.0, "upper": 5.0},
        "C_sf of the drag of the spanwise flow (forward flight): skin "
        "friction of both sides at Re ~ 1000 is about 0.1; the edges add "
        "pressure drag, so the sd is wide",
    ),
    "spanwise_outflow": Prior(
        "truncated_normal",
        {"mu": 0.1, "sigma": 0.3, "lower": 0.0, "upper": 3.0},
        "C_so of the tipward force of the root-to-tip flow of a revolving "
        "wing (ubet.forces.spanwise_outflow): tipward, so >= 0; skin "
        "friction of both sides under a flow as fast as the wing at "
        "Re ~ 1000 is about 0.1; sd wide, the form is empirical",
    ),
    "skin_friction": Prior(
        "truncated_normal",
        {"mu": 1.0, "sigma": 2.0, "lower": 0.0, "upper": 10.0},
        "C_f, a multiple of Blasius' laminar skin friction of both sides "
        "(ubet.forces.skin_friction): 1 is the attached laminar plate; "
        "separated flow, thickness and edges raise it, so the sd is wide; "
        "friction opposes the motion, so >= 0",
    ),
    "added_mass_tangential": Prior(
        "normal",
        {"mu": 0.0, "sigma": 0.5},
        "chordwise added mass (van Veen et al. 2022 keep such a "
        "term); zero for a flat plate in potential flow, so centred "
        "on 0",
    ),
    # Weakly informative: potential flow gives 1 (Kirchhoff), plain least squares on the WABBIT
    # housefly and bumblebee 0.20-0.22 (VALIDATION.md section 7); mu 0.5, sd 0.5 holds both
    # within 1 sd. Lower bound 0: the force is -omega x P of a momentum of the plate's own
    # motion, and a separated flow can shed it but not reverse it.
    "added_mass_pitch_chordwise": Prior(
        "truncated_normal",
        {"mu": 0.5, "sigma": 0.5, "lower": 0.0, "upper": 3.0},
        "chordwise added mass of the pitching wing (Kirchhoff's "
        "-omega x P): 1 in potential flow, about 0.2 fitted to "
        "CFD of insect wings; centred between, sd covers both",
    ),
}
#: The delayed fraction of each reversal term that has a delay
#: (:data:`ubet.coefficients.DELAY_FIELDS`, the lag of ``delay_time``), centred on the forward
#: model's defaults: the fractions the least-squares fits of the WABBIT housefly and bumblebee
#: agreed on (0.44 / 0.35, 1.00 / 1.00, 0.69 / 0.72; VALIDATION.md section 7, "Unsteady
#: lags"). The sd 0.2 lets a run move them by about the two insects' spread and more, but not
#: freely (free lag weights were curve fitting there). Each enters as its term's second
#: response, as a centre of pressure does.
DELAYS = {
    field: Prior(
        "truncated_normal",
        {"mu": getattr(Coefficients(), field), "sigma": 0.2, "lower": 0.0, "upper": 1.0},
        f"delayed fraction of {term}'s loads (lag of {Coefficients().delay_time:g} wingbeats); "
        "centred on the fraction fitted to two WABBIT runs",
    )
    for field, term in DELAY_FIELDS.items()
}
#: which library term each parameter switches on
LIBRARY_TERMS = {
    "rotational_drag": "rotational_drag",
    "added_mass_pitch": "added_mass_pitch_factor",
    "added_mass_tangential": "added_mass_tangential",
    "added_mass_pitch_chordwise": "added_mass_pitch_chordwise",
    "spanwise_drag": "spanwise_drag",
    "spanwise_outflow": "spanwise_outflow",
    "skin_friction": "skin_friction",
}

NOISE = {
    "sigma": "half-normal on each channel's noise scale with sd equal to the channel's own "
    "standard deviation (weakly informative, in the data's units)",
    "rho": Prior(
        "beta",
        {"alpha": 8.0, "beta": 1.0},
        "AR(1) coefficient of the residual: blade-element residuals at 100+ samples "
        "per cycle are strongly autocorrelated (whole reversal events are missed), "
        "so the prior favours rho near 1 (mean 0.89)",
    ),
}


#: prior sd of the flexible curves' weights: a squared-exponential GP over alpha (variance
#: 0.6^2, length-scale 25 deg) has spectral sd proportional to exp(-(k l)^2 / 4) at harmonic k
_GP_SD, _GP_LENGTH = 0.6, np.radians(25.0)


def _gp_sd(k):
    return float(_GP_SD * np.exp(-((k * _GP_LENGTH) ** 2) / 4.0))


def fourier_prior_means() -> dict[str, float]:
    """Dickinson et al.'s curves projected (least squares over 0-90 deg) onto the flexible
    basis: the centre of the flexible family's prior."""
    from ubet.backend import NUMPY
    from ubet.coefficients import lift_drag

    a = np.radians(np.linspace(0.0, 90.0, 181))
    cl, cd, _, _ = lift_drag(a, *Coefficients().lift_drag_params(), xp=NUMPY)
    ks = FOURIER_HARMONICS
    wl = np.linalg.lstsq(np.column_stack([np.sin(k * a) for k in ks]), cl, rcond=None)[0]
    wd = np.linalg.lstsq(
        np.column_stack([np.ones_like(a)] + [np.cos(k * a) for k in ks]), cd, rcond=None
    )[0]
    out = {f"cl_h{k}": float(w) for k, w in zip(ks, wl)}
    out.update({f"cd_h{k}": float(w) for k, w in zip((0, *ks), wd)})
    return out


def _fourier_family():
    means = fourier_prior_means()
    out = {}
    for name, mu in means.items():
        k = int(name.split("_h")[1])
        sd = 0.6 if k == 0 else _gp_sd(k)
        out[name] = Prior(
            "normal",
            {"mu": mu, "sigma": sd},
            f"Dickinson et al. (1999) projected on the basis; sd {sd:.2f} from a "
            "squared-exponential GP over alpha (sd 0.6, length-scale 25 deg)",
        )
    return out


_FAMILY["fourier"] = _fourier_family()


#: intervals of the spline family's knots over 0..90 deg (15 deg apart; chosen before any
#: scoring, the middle of the 6-10 knots the issue suggests: VALIDATION.md section 7)
SPLINE_INTERVALS = 6
#: prior sd of each C_L spline weight about Dickinson's projection (about a third of the peak
#: C_L, as the dickinson family's 30% scale), and of the random walk of the weights' deviation
#: from it per knot step, for 15 deg steps (scaled with the square root of the step: a
#: discretised Brownian motion, whatever the number of knots). The C_D weights take the same
#: walk in log units, and their own sd :data:`SPLINE_CD_LOG_SD`.
SPLINE_SD, SPLINE_WALK_SD = 0.5, 0.5
#: prior sd of the log of each C_D spline weight about the log of Dickinson's projection (a
#: factor 1.65 per sd; the random walk of the log deviation has SPLINE_WALK_SD): C_D is a positive
#: coefficient whose uncertainty is relative (a plate's C_D ranges from about 0.1-0.4 edgewise
#: to 3.5 broadside), so its weights are log-normal, C_D = Dickinson x a smooth positive factor.
#: A truncated normal at 0 (until issue 8's second spline pass) let the bumblebee's posterior
#: pile at the bound, where NUTS diverged (VALIDATION.md section 7).
SPLINE_CD_LOG_SD = 0.5


def spline_walk_sd(n):
    """The sd of one knot step of the spline family's random walk on n intervals."""
    return SPLINE_WALK_SD * float(np.sqrt((90.0 / n) / 15.0))


def spline_names(n):
    """The weights of the spline family on n intervals: C_L at the inner knots, C_D at all."""
    return (*(f"cl_s{j}" for j in range(1, n)), *(f"cd_s{j}" for j in range(n + 1)))


def spline_prior_means(n) -> dict[str, float]:
    """Dickinson et al.'s curves projected (least squares over 0-90 deg; C_D's weights
    nonnegative) onto the spline basis on n intervals: the centre of the spline family's
    prior."""
    from scipy.optimize import nnls

    from ubet.backend import NUMPY
    from ubet.coefficients import lift_drag, spline_curves

    a = np.radians(np.linspace(0.0, 90.0, 181))
    cl, cd, _, _ = lift_drag(a, *Coefficients().lift_drag_params(), xp=NUMPY)
    eye_l, eye_d = np.eye(n - 1), np.eye(n + 1)
    bl = np.column_stack(
        [spline_curves(a, eye_l[j], np.zeros(n + 1), xp=NUMPY)[0] for j in range(n - 1)]
    )
    bd = np.column_stack(
        [spline_curves(a, np.zeros(n - 1), eye_d[j], xp=NUMPY)[1] for j in range(n + 1)]
    )
    wl = np.linalg.lstsq(bl, cl, rcond=None)[0]
    wd = nnls(bd, cd)[0]
    return dict(zip(spline_names(n), (float(w) for w in (*wl, *wd))))


def _spline_family(n=SPLINE_INTERVALS):
    out = {}
    for name, mu in spline_prior_means(n).items():
        if name.startswith("cd_s"):
            out[name] = Prior(
                "lognormal",
                {"mu": float(np.log(mu)), "sigma": SPLINE_CD_LOG_SD},
                f"Dickinson et al. (1999) projected on the spline basis (the median); sd "
                f"{SPLINE_CD_LOG_SD:g} in log (C_D's uncertainty is relative), with a random walk "
                "of the log deviation across knots (spline_smoothness); > 0, so C_D > 0 at every "
                "angle",
            )
        else:
            out[name] = Prior(
                "normal",
                {"mu": mu, "sigma": SPLINE_SD},
                f"Dickinson et al. (1999) projected on the spline basis; sd {SPLINE_SD:g} (about "
                "a third of the peak C_L), with a random walk of the deviation across knots "
                "(spline_smoothness)",
            )
    return out


FAMILIES["spline"] = spline_names(SPLINE_INTERVALS)
_FAMILY["spline"] = _spline_family()


def spline_smoothness(params, n=SPLINE_INTERVALS):
    """Log density of the spline family's smoothness prior: a Gaussian random walk across
    neighbouring knots of the weights' deviation from Dickinson's projection, C_L and C_D apart:
    of ``w - centre`` for C_L, of ``log(w / centre)`` for C_D, step sd :func:`spline_walk_sd`
    (in log units for C_D), up to a constant; on top of the weights' own priors. ``params``
    maps the weight names to floats or PyTensor scalars (C_D weights > 0); a NumPy value for
    floats."""
    centre = spline_prior_means(n)
    names = spline_names(n)
    total = 0.0
    sd = spline_walk_sd(n)
    for block, log in ((names[: n - 1], False), (names[n - 1 :], True)):
        if log:
            dev = [_log(params[k] * (1.0 / centre[k])) for k in block]
        else:
            dev = [params[k] - centre[k] for k in block]
        for a, b in zip(dev[:-1], dev[1:]):
            total = total - 0.5 * ((b - a) / sd) ** 2
    return total


def _log(v):
    """log of a number or array (NumPy), else of a PyTensor variable."""
    if isinstance(v, (int, float, np.number, np.ndarray)):
        return np.log(v)
    import pytensor.tensor as pt

    return pt.log(v)


def default_priors(family: str = "fourier", terms=tuple(LIBRARY_TERMS)) -> dict[str, Prior | float]:
    """The default priors of a family with the library ``terms`` switched on."""
    if family not in FAMILIES:
        raise PriorError(f"unknown coefficient family {family!r}; allowed: {', '.join(FAMILIES)}")
    bad = [t for t in terms if t not in LIBRARY_TERMS]
    if bad:
        raise PriorError(
            f"unknown library term(s) {', '.join(map(repr, bad))}; allowed: "
            f"{', '.join(LIBRARY_TERMS)}"
        )
    return {
        **_FAMILY[family],
        **_COMMON,
        **{LIBRARY_TERMS[t]: LIBRARY[LIBRARY_TERMS[t]] for t in terms},
        **{f: DELAYS[f] for f, term in DELAY_FIELDS.items() if term in terms},
    }


def priors_from_toml(
    table: dict, family: str = "fourier", terms=tuple(LIBRARY_TERMS)
) -> dict[str, Prior | float]:
    """Defaults with ``table`` overriding: ``{name: {dist = "...", <params>}}``; a parameter can
    be fixed with ``{fixed = value}``."""
    priors = dict(default_priors(family, terms))
    check_keys(table, list(priors), f"[priors] (family {family!r})", PriorError)
    for name, spec in table.items():
        if not isinstance(spec, dict):
            raise PriorError(
                f'[priors.{name}] must be a table like {{dist = "normal", mu = 1, '
                f"sigma = 0.2}} or {{fixed = 1.0}}"
            )
        spec = dict(spec)
        if "fixed" in spec:
            if len(spec) != 1:
                raise PriorError(f"[priors.{name}] fixed = value takes no other keys")
            value = spec["fixed"]
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not np.isfinite(value)
            ):
                raise PriorError(f"[priors.{name}] fixed must be a finite number, got {value!r}")
            priors[name] = float(value)
            _check_positive_weight(name, family, priors[name])
            continue
        if "dist" not in spec:
            raise PriorError(f"[priors.{name}] needs dist = one of {', '.join(_DISTS)}")
        dist = spec.pop("dist")
        priors[name] = Prior(dist, spec, "user override")
        _check_positive_weight(name, family, priors[name])
    return priors


#: distributions supported on x >= 0 (truncated_normal and uniform qualify with lower >= 0)
_POSITIVE = ("lognormal", "halfnormal", "beta")


def _check_positive_weight(name, family, prior):
    """A C_D weight of the spline family must be > 0: the basis functions are >= 0, so
    positive weights keep C_D > 0 at every angle, and the smoothness prior is on their log."""
    if family != "spline" or not name.startswith("cd_s"):
        return
    if isinstance(prior, float):
        ok = prior > 0
    else:
        ok = prior.dist in _POSITIVE or prior.params.get("lower", -1.0) >= 0
    if not ok:
        raise PriorError(
            f"[priors.{name}] a C_D weight of the spline family must be > 0 (C_D > 0 at every "
            f"angle; its smoothness prior is on the log): give a fixed value > 0 or a prior on "
            f"x > 0 ({', '.join(_POSITIVE)}, or truncated_normal / uniform with lower >= 0)"
        )
