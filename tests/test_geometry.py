"""Wing geometry: area, mean chord, r2, elements, and bad input."""

import numpy as np
import pytest
from conftest import quarter_ellipse, rectangle

from ubet import GeometryError, WingGeometry


def test_rectangle_closed_form():
    w = rectangle(span=0.05, chord=0.015)
    assert w.area == pytest.approx(0.05 * 0.015, rel=1e-12)
    assert w.mean_chord == pytest.approx(0.015, rel=1e-12)
    assert w.r2 == pytest.approx(0.05 / np.sqrt(3), rel=1e-8)


def test_quarter_ellipse_r2_is_half_span():
    w = quarter_ellipse(n=401)
    assert w.r2 / w.span == pytest.approx(0.5, rel=1e-3)
    assert w.area == pytest.approx(np.pi / 4 * 0.06 * 0.028, rel=1e-3)


def test_elements_are_midpoints_and_integrate_the_area():
    w = quarter_ellipse()
    el = w.elements(400)
    assert el.r[0] == pytest.approx(0.5 * el.dr)
    assert np.sum(el.chord) * el.dr == pytest.approx(w.area, rel=1e-4)


def test_outlines_give_chord_and_feather_axis():
    w = WingGeometry.from_outlines(
        0.05, [0, 0.5, 1], [-0.002, -0.003, -0.001], [0.010, 0.012, 0.004]
    )
    np.testing.assert_allclose(w.chord, [0.012, 0.015, 0.005])
    np.testing.assert_allclose(w.feather_axis_offset, [0.002, 0.003, 0.001])
    el = w.elements(2)
    np.testing.assert_allclose(el.x_f, [0.0025, 0.002])


@pytest.mark.parametrize(
    "chord, match",
    [
        ((0.01, -0.01, 0.0), "chord must be > 0"),
        ((0.01, 0.0, 0.0), "chord must be > 0"),
        ((-0.01, 0.01, 0.0), "chord must be > 0"),
    ],
)
def test_bad_chord(chord, match):
    with pytest.raises(GeometryError, match=match):
        WingGeometry(0.05, (0.0, 0.5, 1.0), chord)


@pytest.mark.parametrize("span", [0.0, -0.05, np.nan, np.inf])
def test_bad_span(span):
    with pytest.raises(GeometryError, match="span"):
        rectangle(span=span)


def test_bad_chord_table_stations():
    with pytest.raises(GeometryError, match="strictly increasing"):
        WingGeometry(0.05, (0.0, 0.6, 0.4, 1.0), (0.01,) * 4)
    with pytest.raises(GeometryError, match="from r/R = 0 to r/R = 1"):
        WingGeometry(0.05, (0.1, 1.0), (0.01, 0.01))
    with pytest.raises(GeometryError, match="stations but"):
        WingGeometry(0.05, (0.0, 1.0), (0.01, 0.01, 0.01))


def test_root_cut_out_is_allowed_but_not_a_gap():
    w = WingGeometry(0.05, (0.0, 0.1, 0.2, 1.0), (0.0, 0.0, 0.01, 0.0))
    assert w.area == pytest.approx(0.5 * 0.01 * 0.005 + 0.5 * 0.01 * 0.04)
    with pytest.raises(GeometryError, match="root cut-out"):
        WingGeometry(0.05, (0.0, 0.1, 0.2, 1.0), (0.0, 0.01, 0.0, 0.0))
    with pytest.raises(GeometryError, match="zero everywhere"):
        WingGeometry(0.05, (0.0, 1.0), (0.0, 0.0))
