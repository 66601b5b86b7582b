"""Figures in the style of the paper's Fig. 13 (kinematics, D+, L+, M_f+ with their parts) and
Fig. 14 (Y+, M+), and the global force and pivot moment of a rigid-wing case. Functions take
``ax=None``, return the figure and never show it."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = [
    "plot_kinematics",
    "plot_components",
    "figure_forces",
    "figure_body",
    "figure_rigid",
    "figure_bands",
]

_STYLE = {
    "total": dict(color="k", lw=1.8),
    "translational": dict(color="C0", ls="--"),
    "rotational": dict(color="C3", ls="-."),
    "added_mass": dict(color="C2", ls=":"),
}
_LABEL = {
    "L_plus": "$L^+$",
    "D_plus": "$D^+$",
    "M_f_plus": "$M_f^+$",
    "Y_plus": "$Y^+$",
    "Z_plus": "$Z^+$",
    "M_plus": "$M^+$",
}


def _axes(ax):
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.5, 3.2), constrained_layout=True)
    return ax.figure, ax


def plot_kinematics(ds, ax=None):
    """psi and the station-mean theta_r [deg] (left), their rates psi'/f, theta_r'/f (right)."""
    fig, ax = _axes(ax)
    t = ds.t_over_T.values
    f = ds.attrs["frequency_Hz"]
    ax.plot(t, np.degrees(ds.psi), "k", label=r"$\psi$")
    ax.plot(t, np.degrees(ds.theta_r_mean), "C0", label=r"$\theta_r$ (mean of stations)")
    ax.set_xlabel("t/T")
    ax.set_ylabel("angle [deg]")
    rates = ax.twinx()
    rates.plot(t, ds.dpsi / f, "k:", lw=1, label=r"$\dot\psi^+ = \dot\psi/f$")
    dtheta = np.gradient(np.unwrap(ds.theta_r_mean.values), ds.time.values)
    rates.plot(t, dtheta / f, "C0:", lw=1, label=r"$\dot\theta_r^+$")
    rates.set_ylabel("rate / f [rad]")
    lines = ax.get_lines() + rates.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], fontsize=7, loc="lower left")
    ax.set_xlim(0, 1)
    return fig


def plot_components(ds, name, ax=None, reference=None):
    """``name`` (e.g. "L_plus") vs t/T: total and translational, rotational, added-mass parts;
    ``reference`` an optional (t/T, values, label) curve such as CFD."""
    fig, ax = _axes(ax)
    t = ds.t_over_T.values
    for comp in ds.component.values:
        ax.plot(
            t, ds[name].sel(component=comp), label=str(comp).replace("_", " "), **_STYLE[str(comp)]
        )
    if reference is not None:
        rt, rv, rlabel = reference
        ax.plot(rt, rv, color="C1", lw=1.4, label=rlabel)
    ax.axhline(0, color="0.7", lw=0.5)
    mean = float(ds[name].sel(component="total").mean())
    ax.set_title(f"{_LABEL.get(name, name)}: cycle mean {mean:.3f}", fontsize=9)
    ax.set_xlabel("t/T")
    ax.set_ylabel(f"{_LABEL.get(name, name)} [-]")
    ax.set_xlim(0, 1)
    ax.legend(fontsize=7)
    return fig


def figure_forces(ds, title=None):
    """Four panels like one column of the paper's Fig. 13."""
    fig, axes = plt.subplots(4, 1, figsize=(6, 10), sharex=True, constrained_layout=True)
    plot_kinematics(ds, axes[0])
    for ax, name in zip(axes[1:], ("D_plus", "L_plus", "M_f_plus")):
        plot_components(ds, name, ax)
    fig.suptitle(title or ds.attrs.get("case", ""))
    return fig


def figure_body(cases: dict, title="Body-frame force and moment (Fig. 14)"):
    """Y+ and M+ for each case in ``{label: Dataset}``, side by side."""
    fig, axes = plt.subplots(
        2,
        len(cases),
        figsize=(4 * len(cases), 5.5),
        sharex=True,
        squeeze=False,
        constrained_layout=True,
    )
    for j, (label, ds) in enumerate(cases.items()):
        for i, name in enumerate(("Y_plus", "M_plus")):
            plot_components(ds, name, axes[i, j])
        axes[0, j].set_title(f"{label}\n" + axes[0, j].get_title(), fontsize=9)
    fig.suptitle(title)
    return fig


def figure_rigid(ds, title=None):
    """A rigid-wing result (:func:`ubet.rigid.simulate_case`): global-frame force and moment
    about the pivot over t/T, total, one line per axis with its cycle mean."""
    fig, axes = plt.subplots(2, 1, figsize=(6, 5.5), sharex=True, constrained_layout=True)
    t = ds.t_over_T.values
    for ax, name, symbol in zip(axes, ("F_global", "M_global"), ("F", "M")):
        var = ds[name].sel(component="total")
        for k, axis in enumerate(ds.axis.values):
            v = var.sel(axis=axis)
            ax.plot(t, v, color=f"C{k}", label=f"${symbol}_{axis}$, mean {float(v.mean()):.3g}")
        ax.axhline(0, color="0.7", lw=0.5)
        ax.set_ylabel(f"${symbol}$ [{var.attrs['units']}]")
        ax.legend(fontsize=7)
    axes[0].set_title("force, global frame", fontsize=9)
    axes[1].set_title("moment about the wing pivot, global frame", fontsize=9)
    axes[1].set_xlabel("t/T")
    start = np.floor(t[0] + 1e-9)
    axes[1].set_xlim(start, start + 1)
    fig.suptitle(title or ds.attrs.get("case", ""))
    return fig


def figure_bands(phase, rows, title):
    """One panel per channel over t/T: the 94% bands (``bands``: kind -> (lo, hi), drawn
    widest first, "predictive" lighter than "coefficient"), the model's ``mean`` and, where
    given, the ``reference``. ``rows``: dicts with channel, unit, mean, bands, reference
    (optional) and title."""
    fig, axes = plt.subplots(
        len(rows),
        1,
        figsize=(6.5, 1.9 * len(rows) + 0.6),
        sharex=True,
        squeeze=False,
        constrained_layout=True,
    )
    shade = {"surrogate": ("C2", 0.25), "predictive": ("C0", 0.18), "coefficient": ("C0", 0.45)}
    for ax, row in zip(axes[:, 0], rows):
        for kind, (color, alpha) in shade.items():
            if kind in row["bands"]:
                lo, hi = row["bands"][kind]
                ax.fill_between(phase, lo, hi, color=color, alpha=alpha, lw=0, label=f"94% {kind}")
        ax.plot(phase, row["mean"], color="C0", lw=1.2, label="model (posterior mean)")
        if row.get("reference") is not None:
            ax.plot(phase, row["reference"], color="C1", lw=1.2, label="reference")
        ax.set_title(row["title"], fontsize=8)
        ax.set_ylabel(f"{row['channel']} [{row['unit']}]", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel("t/T (wingbeat phase)")
    fig.suptitle(title, fontsize=9)
    return fig
