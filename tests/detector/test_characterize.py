"""Characterization (IV-C) on analytic shapes: one approximation per element, in the paper's order."""

from __future__ import annotations

import numpy as np
import pytest

from detector import DetectorConfig, extract
from detector.characterize import CIRCLE, CLASS_NAMES, LINE, NOISY, NON_QUALIFIED, SMOOTH

from .shapes import l_corner, noisy_arc, noisy_line

#: Stated tolerance on the incline of an 8 m, 80-point line with 2 cm noise (about 10 x the fit's std. error).
INCLINE_TOL = np.radians(1.0)


@pytest.mark.parametrize("angle", [0.0, 0.4, np.pi / 2, 2.0, np.pi - 0.01])
def test_noisy_line_is_a_line_segment_with_its_incline(angle):
    rng = np.random.default_rng(int(angle * 100))
    a = extract(noisy_line(rng, angle))
    el = a.elements
    assert len(el) == 1 and el.cls[0] == LINE
    th = el.line[0, 2]
    diff = abs(th - angle) % np.pi
    assert min(diff, np.pi - diff) < INCLINE_TOL
    e = el.element(0)
    assert e.cls == "line-segment" and e.delta1 <= 0.05 and e.delta2 >= 0.8 and len(e.index) == 80


def test_arc_is_a_circle_arc_with_its_centre_and_radius():
    rng = np.random.default_rng(7)
    el = extract(noisy_arc(rng, center=(12.0, -4.0), radius=6.0)).elements
    assert len(el) == 1 and el.cls[0] == CIRCLE
    np.testing.assert_allclose(el.circle[0], [12.0, -4.0, 6.0], atol=0.1)
    e = el.element(0)
    assert e.cls == "circle-arc" and abs(e.params["radius"] - 6.0) < 0.1
    # the line was tried first and refused
    assert el.delta[0, 0, 0] > 0.05


def test_l_corner_is_neither_line_nor_circle_but_a_smooth_curve():
    rng = np.random.default_rng(2)
    el = extract(l_corner(rng)).elements
    assert len(el) == 1
    assert el.cls[0] not in (LINE, CIRCLE)
    assert el.cls[0] == SMOOTH
    # both simpler fits were tried and refused on their consistency measures
    assert el.delta[0, 0, 0] > 0.05 and el.delta[0, 1, 0] > 0.05
    assert el.delta[0, 2, 0] <= 0.05 and el.delta[0, 2, 1] >= 0.8


@pytest.mark.parametrize("seed", range(4))
def test_random_scatter_is_noisy_or_non_qualified(seed):
    rng = np.random.default_rng(seed)
    el = extract(rng.uniform([5.0, 5.0], [8.0, 8.0], (200, 2))).elements
    assert len(el) == 1 and el.cls[0] in (NOISY, NON_QUALIFIED)


def test_hedge_band_is_noisy_curve():
    # a 30 cm deep band of returns along a 6 m hedge: a silhouette, but dispersed well beyond sensor noise
    rng = np.random.default_rng(5)
    x = np.linspace(4.0, 10.0, 150)
    xy = np.c_[x, 5.0 + rng.uniform(-0.15, 0.15, 150)]
    el = extract(xy).elements
    assert len(el) == 1 and CLASS_NAMES[el.cls[0]] == "noisy-curve"


def test_every_element_is_inspectable():
    rng = np.random.default_rng(1)
    corner = l_corner(rng) + (0, 12)  # visible from the origin
    xy = np.r_[noisy_line(rng, 0.3, center=(5, 8)), noisy_arc(rng), corner]
    a = extract(xy)
    el = a.elements
    assert sorted(el.cls.tolist()) == [LINE, CIRCLE, SMOOTH]
    assert np.array_equal(np.sort(el.index), np.arange(xy.shape[0]))  # every point in exactly one element
    for j in range(len(el)):
        e = el.element(j)
        assert np.array_equal(np.unique(a.labels[e.index]), [j])
        assert np.isfinite(e.delta1) and 0.0 <= e.delta2 <= 1.0
    classes = el.point_class(xy.shape[0])
    assert set(classes.tolist()) == {LINE, CIRCLE, SMOOTH}


def test_short_straight_element_is_not_a_line_segment():
    # 40 cm long: shorter than min_line_length (1 m), so the line is refused whatever its residuals
    rng = np.random.default_rng(9)
    el = extract(noisy_line(rng, 0.7, length=0.4, n=12, noise=0.005)).elements
    assert len(el) == 1 and el.cls[0] != LINE and el.delta[0, 0, 0] < 0.01
    short = noisy_line(rng, 0.7, length=0.4, n=12, noise=0.005)
    assert extract(short, config=DetectorConfig(min_line_length=0.0)).elements.cls[0] == LINE
