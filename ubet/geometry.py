"""Wing planform: chord distribution, feather-axis offset, area, mean chord, r2, span elements."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import GeometryError, positive, real_array

__all__ = ["WingGeometry", "SpanElements"]

#: plausibility bounds of a planform: span R [m] (insects 1e-3 .. 0.1, robots up to 1,
#: non-dimensional runs 1), the largest chord as a multiple of R, and how far the feather axis
#: may lie outside a section, in multiples of the largest chord
SPAN_RANGE = (1e-6, 1e3)
MAX_CHORD_OVER_SPAN = 10.0
MAX_FEATHER_AXIS_OUTSIDE = 1.0


def _plausible(R, r, c, xf):
    """Raise :class:`GeometryError` for a span, chord or feather-axis offset outside the
    plausibility bounds above."""
    if not SPAN_RANGE[0] <= R <= SPAN_RANGE[1]:
        raise GeometryError(
            f"wing span R [m] = {R:g} is outside the plausible range "
            f"{SPAN_RANGE[0]:g} .. {SPAN_RANGE[1]:g} m (lengths are in metres)"
        )
    c_max = float(np.max(c))
    if c_max > MAX_CHORD_OVER_SPAN * R:
        raise GeometryError(
            f"the largest chord, {c_max:g} m, is {c_max / R:.3g} times the span "
            f"R = {R:g} m; at most {MAX_CHORD_OVER_SPAN:g} R is plausible for a "
            "blade-element model (chords and span are both in metres)"
        )
    outside = np.maximum(-xf, xf - c) / c_max  # > 0: ahead of the LE or behind the TE
    k = int(np.argmax(outside))
    if outside[k] > MAX_FEATHER_AXIS_OUTSIDE:
        where = "ahead of the leading edge" if xf[k] < 0 else "behind the trailing edge"
        raise GeometryError(
            f"feather-axis offset x_f = {xf[k]:g} m at r/R = {r[k]:g} lies {outside[k]:.3g} "
            f"largest chords ({c_max:g} m) {where} (the chord there is {c[k]:g} m); the "
            f"feather axis must lie within {MAX_FEATHER_AXIS_OUTSIDE:g} largest chord of the "
            "section (x_f is measured from the leading edge back, in metres)"
        )


@dataclass(frozen=True)
class SpanElements:
    """Midpoints of ``n`` equal span strips: radius r [m], width dr [m], chord c [m], x_f [m].
    Many wings at once (:mod:`ubet.sections`): r, chord, x_f (n_wings, n) and dr
    (n_wings, 1, 1)."""

    r: np.ndarray
    dr: float | np.ndarray
    chord: np.ndarray
    x_f: np.ndarray

    @property
    def r_over_R(self):
        return self.r / (self.r[-1] + 0.5 * self.dr)


@dataclass(frozen=True)
class WingGeometry:
    """Planform of one wing, chord piecewise linear in r between table points.

    Parameters
    ----------
    span : float
        Wing length R from the pivot on the flapping axis to the tip [m].
    r_over_R : sequence of float
        Table stations r/R, strictly increasing from 0 to 1.
    chord : sequence of float
        Chord c at each station [m]; > 0 inside the span (0 is allowed at the tip and for a
        root cut-out: leading zeros).
    feather_axis_offset : float or sequence of float
        x_f, distance from the leading edge back to the feather axis [m] (0: axis on the leading
        edge, as for the paper's wing); a scalar or one value per station.
    """

    span: float
    r_over_R: tuple[float, ...]
    chord: tuple[float, ...]
    feather_axis_offset: float | tuple[float, ...] = 0.0

    def __post_init__(self):
        R = positive(self.span, "wing span R [m]", GeometryError)
        r = real_array(self.r_over_R, "chord table r/R", GeometryError)
        c = real_array(self.chord, "chord table c [m]", GeometryError)
        if r.size != c.size:
            raise GeometryError(f"chord table has {r.size} stations but {c.size} chords")
        if r.size < 2:
            raise GeometryError("chord table needs at least 2 stations (r/R = 0 and 1)")
        if np.any(np.diff(r) <= 0):
            raise GeometryError(f"chord table r/R must be strictly increasing; got {r.tolist()}")
        if abs(r[0]) > 1e-12 or abs(r[-1] - 1.0) > 1e-12:
            raise GeometryError(
                "chord table must cover the span from r/R = 0 to r/R = 1; got "
                f"{float(r[0]):g} to {float(r[-1]):g}"
            )
        # chord > 0 inside the span; zeros are allowed at the tip and in a root cut-out
        # (leading zeros, e.g. a wing that starts some way out from the pivot)
        first = int(np.argmax(c > 0)) if np.any(c > 0) else c.size
        inner = c[max(first, 1) : -1]
        if np.any(c < 0) or np.any(inner <= 0):
            bad = np.flatnonzero(c < 0)
            k = int(bad[0]) if bad.size else max(first, 1) + int(np.argmax(inner <= 0))
            raise GeometryError(
                f"chord must be > 0 inside the span (0 is allowed only in a root cut-out and at "
                f"the tip); c = {float(c[k]):g} m at r/R = {float(r[k]):g}"
            )
        if np.all(c == 0):
            raise GeometryError("chord is zero everywhere; the wing has no area")
        xf = real_array(
            np.atleast_1d(self.feather_axis_offset), "feather-axis offset x_f [m]", GeometryError
        )
        if xf.size not in (1, r.size):
            raise GeometryError(
                f"feather-axis offset x_f must be a scalar or one value per chord station "
                f"({r.size}); got {xf.size} values"
            )
        _plausible(R, r, c, np.broadcast_to(xf, r.shape))
        object.__setattr__(self, "span", R)
        object.__setattr__(self, "r_over_R", tuple(r.tolist()))
        object.__setattr__(self, "chord", tuple(c.tolist()))
        object.__setattr__(
            self, "feather_axis_offset", float(xf[0]) if xf.size == 1 else tuple(xf.tolist())
        )

    @classmethod
    def from_outlines(cls, span, r_over_R, x_leading, x_trailing):
        """Planform from leading- and trailing-edge outlines x [m], measured from the feather
        axis (x = 0) positive toward the trailing edge, so x_leading <= 0 < x_trailing."""
        xl = real_array(x_leading, "leading-edge outline x [m]", GeometryError)
        xt = real_array(x_trailing, "trailing-edge outline x [m]", GeometryError)
        if xl.shape != xt.shape:
            raise GeometryError(
                f"leading and trailing edge outlines differ in length ({xl.size} vs {xt.size})"
            )
        return cls(span, r_over_R, tuple((xt - xl).tolist()), tuple((-xl).tolist()))

    def _fine(self, n=20000):
        r = (np.arange(n) + 0.5) / n
        return r * self.span, np.interp(r, self.r_over_R, self.chord), self.span / n

    @property
    def area(self) -> float:
        """Wing area S = int c dr [m^2] (exact for the piecewise-linear chord)."""
        c, r = np.asarray(self.chord), np.asarray(self.r_over_R) * self.span
        return float(np.sum(0.5 * (c[1:] + c[:-1]) * np.diff(r)))

    @property
    def mean_chord(self) -> float:
        """c_bar = S / R [m]."""
        return self.area / self.span

    @property
    def r2(self) -> float:
        """Radius of the second moment of area, sqrt(int c r^2 dr / S) [m]."""
        r, c, dr = self._fine()
        return float(np.sqrt(np.sum(c * r**2) * dr / np.sum(c * dr)))

    def elements(self, n: int) -> SpanElements:
        """``n`` equal span strips, quantities at their midpoints (midpoint rule)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise GeometryError(f"number of span elements must be a positive integer, got {n!r}")
        dr = self.span / n
        r = (np.arange(n) + 0.5) * dr
        x = r / self.span
        xf = np.interp(
            x, self.r_over_R, np.broadcast_to(self.feather_axis_offset, (len(self.r_over_R),))
        )
        return SpanElements(r=r, dr=dr, chord=np.interp(x, self.r_over_R, self.chord), x_f=xf)
