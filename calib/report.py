"""What a calibration reports: bands per case and channel, coverage, before/after errors,
posterior against prior, coefficient curves, pair plot; and the ``ubet calibrate`` job."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ubet.coefficients import DELAY_FIELDS  # noqa: E402
from ubet.io.scores import band_scores, metrics  # noqa: E402

from .model import (  # noqa: E402
    LIT,
    CalibrationSpec,
    coefficient_curves,
    fit,
    mean_model,
    posterior_params,
    resolve_sampler,
    terms_for,
)
from .priors import SPLINE_INTERVALS, Prior  # noqa: E402

__all__ = [
    "bands",
    "coverage",
    "cycle_mean_band",
    "before_after",
    "prior_posterior",
    "band_figure",
    "curves_figure",
    "pair_figure",
    "run_calibration",
    "literature_params",
]


def literature_params(family):
    """Parameter values that reproduce the literature coefficients (the 'before')."""
    p = {
        "cm_a": LIT.cm_a,
        "cm_b": LIT.cm_b,
        "rot_scale": 1.0,
        "rot_omega": 0.0,
        "added_mass_factor": 1.0,
        "x_cp_translational": LIT.x_cp_translational,
        "x_cp_rotational": 0.5,
        "x_cp_added_mass": 0.5,
    }
    # the paper's model: no rotational drag or tangential added mass, one added-mass factor
    p.update(
        rotational_drag=0.0,
        added_mass_pitch_factor=1.0,
        added_mass_tangential=0.0,
        added_mass_pitch_chordwise=0.0,
        spanwise_drag=0.0,
        spanwise_outflow=0.0,
        skin_friction=0.0,
        **{field: 0.0 for field in DELAY_FIELDS},
    )
    if family == "fourier":
        from .priors import fourier_prior_means

        p.update(fourier_prior_means())
    elif family == "spline":
        from .priors import spline_prior_means

        p.update(spline_prior_means(SPLINE_INTERVALS))
    elif family == "dickinson":
        p.update(lift_scale=1.0, lift_offset=0.0, drag_scale=1.0, drag_offset=0.0)
    else:
        p.update(lift_amplitude=1.2, drag_mean=1.4, drag_amplitude=1.0)
    return p


def bands(idata, case, channel, probs=(0.03, 0.25, 0.75, 0.97)):
    """Quantiles over time of the posterior predictive (``y``) and of the mean (``mu``)."""
    y = idata.posterior_predictive[f"{case.name}:{channel}"].values
    y = y.reshape(-1, y.shape[-1])
    return {"y": np.quantile(y, probs, axis=0), "probs": probs}


def coverage(idata, case, channel):
    """Fraction of the reference samples inside the 94% and 50% predictive bands."""
    q = bands(idata, case, channel)["y"]
    obs = case.observed[channel]
    return {
        "inside_94": band_scores(q[0], q[3], obs)["inside"],
        "inside_50": band_scores(q[1], q[2], obs)["inside"],
    }


def cycle_mean_band(idata, case, channel):
    """Reference cycle mean and the 3/25/50/75/97% quantiles of the predicted cycle mean."""
    y = idata.posterior_predictive[f"{case.name}:{channel}"].values
    m = y.reshape(-1, y.shape[-1]).mean(axis=1)
    q = np.quantile(m, [0.03, 0.25, 0.5, 0.75, 0.97])
    return {"reference": float(np.mean(case.observed[channel])), "quantiles": [float(v) for v in q]}


def before_after(spec: CalibrationSpec, idata, case=None, observed=None):
    """Per case and channel: metrics with the literature coefficients and with the posterior
    mean. ``case``/``observed`` evaluate another case (prediction) instead of the fitted ones."""
    post = {k: float(np.mean(v)) for k, v in posterior_params(idata, spec.priors).items()}
    lit = {
        **literature_params(spec.family),
        **{k: v for k, v in (spec.priors or {}).items() if not isinstance(v, Prior)},
    }
    out = {}
    for c in [case] if case is not None else spec.cases:
        obs = observed if observed is not None else c.observed
        before = metrics(mean_model(c.responses, lit, spec.family), obs)
        after = metrics(mean_model(c.responses, post, spec.family), obs)
        out[c.name] = {ch: {"before": before[ch], "after": after[ch]} for ch in obs}
    return out


def prior_posterior(idata, spec):
    rows = []
    for name, p in spec.priors.items():
        if not isinstance(p, Prior):
            rows.append({"parameter": name, "fixed": p})
            continue
        d = idata.posterior[name].values.reshape(-1)
        lo, hi = np.quantile(d, [0.03, 0.97])
        rows.append(
            {
                "parameter": name,
                "prior": f"{p.dist}{p.params}",
                "prior_mean": p.mean(),
                "post_mean": float(d.mean()),
                "post_sd": float(d.std()),
                "eti94_lo": float(lo),
                "eti94_hi": float(hi),
            }
        )
    return rows


def band_figure(idata, case, channels=None):
    channels = list(channels or case.observed)
    fig, axes = plt.subplots(
        len(channels),
        1,
        figsize=(6.5, 1.9 * len(channels) + 0.6),
        sharex=True,
        squeeze=False,
        constrained_layout=True,
    )
    n = case.t.size
    period = (case.t[-1] - case.t[0]) * n / (n - 1) if n > 1 else 1.0  # one wingbeat
    tt = (case.t - case.t[0]) / period
    for ax, ch in zip(axes[:, 0], channels):
        q = bands(idata, case, ch)["y"]
        ax.fill_between(tt, q[0], q[3], color="C0", alpha=0.25, lw=0, label="94% predictive")
        ax.fill_between(tt, q[1], q[2], color="C0", alpha=0.5, lw=0, label="50% predictive")
        ax.plot(tt, case.observed[ch], color="C1", lw=1.2, label="reference")
        cov = coverage(idata, case, ch)["inside_94"]
        ax.set_ylabel(f"{ch} [{case.units.get(ch, '')}]", fontsize=8)
        ax.set_title(f"{ch}: {100 * cov:.0f}% of the reference inside the 94% band", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel("t/T")
    fig.suptitle(f"{case.name}: posterior predictive", fontsize=10)
    return fig


def curves_figure(idata, family):
    alpha = np.linspace(0, 90, 91)
    cl, cd = coefficient_curves(idata, family, alpha)
    fig, ax = plt.subplots(figsize=(5.5, 3.5), constrained_layout=True)
    for c, name, color in ((cl, "C_L", "C0"), (cd, "C_D", "C3")):
        q = np.quantile(c, [0.03, 0.25, 0.5, 0.75, 0.97], axis=0)
        ax.fill_between(alpha, q[0], q[4], color=color, alpha=0.2, lw=0)
        ax.fill_between(alpha, q[1], q[3], color=color, alpha=0.4, lw=0)
        ax.plot(alpha, q[2], color=color, label=f"{name} posterior (50%, 94% bands)")
    from ubet.backend import NUMPY
    from ubet.coefficients import lift_drag

    a = np.radians(alpha)
    lcl, lcd, _, _ = lift_drag(a, *LIT.lift_drag_params(), xp=NUMPY)
    ax.plot(alpha, lcl, "C0--", lw=1, label="C_L Dickinson et al. 1999")
    ax.plot(alpha, lcd, "C3--", lw=1, label="C_D Dickinson et al. 1999")
    ax.set_xlabel("angle of attack [deg]")
    ax.set_ylabel("coefficient [-]")
    ax.legend(fontsize=7)
    return fig


def pair_figure(idata, var_names):
    import arviz as az

    axes = az.plot_pair(
        idata,
        var_names=var_names,
        kind="kde",
        marginals=True,
        figsize=(1.6 * len(var_names), 1.6 * len(var_names)),
    )
    return np.atleast_1d(axes).ravel()[0].figure


def run_calibration(
    spec: CalibrationSpec, out, random_seed=0, progressbar=True, overwrite=False, say=None
):
    """Fit and write posterior.nc, summary.json, diagnostics, figures to ``out``; ``say(text)``,
    if given, is told each phase as it starts (the compile before the sampler's bars, the
    report after them)."""
    from ubet.io import check_writable

    from .compat import save

    out = Path(out)
    files = [out / "posterior.nc", out / "summary.json", out / "curves.png", out / "pair.png"]
    files += [out / f"bands_{c.name}.png" for c in spec.cases]
    from ubet.io import atomic_path

    check_writable(files, overwrite)
    spec = resolve_sampler(spec)
    if say:
        say(
            f"building the model and sampling: {spec.sampler} NUTS, {spec.chains} chains x "
            f"({spec.tune} + {spec.draws}) draws, after its compile"
        )
    idata = fit(spec, random_seed=random_seed, progressbar=progressbar)
    if say:
        say("writing posterior.nc, summary.json and figures")
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "posterior.nc") as tmp:
        save(idata, tmp)
    diag = json.loads(idata.attrs["diagnostics"])
    summary = {
        "diagnostics": diag,
        "warnings": _warnings(diag),
        "parameters": prior_posterior(idata, spec),
        "before_after": before_after(spec, idata),
        "coverage": {c.name: {ch: coverage(idata, c, ch) for ch in c.observed} for c in spec.cases},
        "cycle_means": {
            c.name: {ch: cycle_mean_band(idata, c, ch) for ch in c.observed} for c in spec.cases
        },
        "sampler": idata.attrs["sampler"],
        "random_seed": random_seed,
        "versions": json.loads(idata.attrs["versions"]),
        "wall_time_s": idata.attrs["wall_time_s"],
        "identified_by_channels": identified(spec),
    }
    summary = _json_safe(summary)  # NaN (R-hat of one chain) -> null: strict JSON
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2, allow_nan=False))
    for c in spec.cases:
        fig = band_figure(idata, c)
        fig.savefig(out / f"bands_{c.name}.png", dpi=110)
        plt.close(fig)
    fig = curves_figure(idata, spec.family)
    fig.savefig(out / "curves.png", dpi=110)
    plt.close(fig)
    fig = pair_figure(idata, [n for n in spec.free if n in identified(spec)][:6] or spec.free[:4])
    fig.savefig(out / "pair.png", dpi=90)
    plt.close(fig)
    return idata, summary


def identified(spec):
    """Parameters that the chosen channels can inform at all: a parameter whose unit responses
    are identically zero in every observed channel (e.g. C_M and centres of pressure for force
    channels) keeps its prior."""
    names = set()
    for c in spec.cases:
        terms = terms_for(spec.family, spec.terms)
        # rounding-level responses (e.g. spanwise drag in hover, 1e-17) inform nothing
        scale = {
            ch: max(max(np.max(np.abs(c.responses[t.name][0][ch])) for t in terms), 1e-300)
            for ch in c.observed
        }
        for term in terms:
            r0, r1 = c.responses[term.name]
            for ch in c.observed:
                if np.max(np.abs(r0[ch])) > 1e-12 * scale[ch]:
                    names.add(term.multiplier)
                if term.cp and np.max(np.abs(r1[ch] - r0[ch])) > 1e-12 * max(
                    np.max(np.abs(r0[ch])), 1e-300
                ):
                    names.add(term.cp)
    return sorted(n for n in names if n in spec.free)


def _json_safe(obj):
    """``obj`` with every NaN or inf float replaced by None (JSON null), recursively."""
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj


def _finite(v):
    return v is not None and bool(np.isfinite(v))


def _warnings(diag):
    w = []
    if not _finite(diag["rhat_max"]):
        w.append(
            "R-hat is undefined (written as null): it needs 2 or more chains (chains = 1 "
            "cannot show that chains agree)"
        )
    elif diag["rhat_max"] > 1.01:
        w.append(f"R-hat up to {diag['rhat_max']:.3f} (> 1.01): chains disagree")
    for key, what in (("ess_bulk_min", "bulk"), ("ess_tail_min", "tail")):
        if not _finite(diag[key]):
            w.append(f"{what} ESS is undefined (written as null)")
        elif diag[key] < 400:
            w.append(f"{what} ESS down to {diag[key]:.0f} (< 400)")
    if diag["divergences"]:
        w.append(f"{diag['divergences']} divergent transitions after tuning")
    bfmi = [b for b in diag["bfmi"] if _finite(b)]
    if bfmi and min(bfmi) < 0.3:
        w.append(
            f"BFMI down to {min(bfmi):.2f} (< 0.3): the energy diagnostic says the "
            "sampler explores the tails poorly"
        )
    if diag.get("treedepth_saturated", 0.0) > 0.01:
        w.append(
            f"{100 * diag['treedepth_saturated']:.0f}% of draws hit the maximum tree "
            f"depth ({diag.get('treedepth_max')}): the posterior is badly scaled or "
            "strongly correlated; sampling is slow and may be incomplete"
        )
    return w
