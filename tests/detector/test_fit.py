"""The compiled fits: TLS line, Taubin circle, Reinsch smoothing spline (validated against scipy)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline

from detector.fit import fit_circle, fit_line, polyline_distances, smoothing_spline, spline_polyline


@pytest.mark.parametrize("lam", [1e-4, 1e-2, 1.0, 100.0])
def test_reinsch_spline_equals_scipy_make_smoothing_spline(lam):
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 10, 60))
    y = np.c_[np.sin(t), np.cos(2 * t)] + rng.normal(0, 0.1, (60, 2))
    g, gamma = smoothing_spline(t, y, lam)
    for c in range(2):
        ref = make_smoothing_spline(t, y[:, c], lam=lam)
        np.testing.assert_allclose(g[:, c], ref(t), atol=1e-8)
        np.testing.assert_allclose(gamma[:, c], ref(t, 2), atol=1e-7)
    # the sampled polyline is the spline itself between the knots
    poly = spline_polyline(t, g, gamma, 4)
    tt = np.r_[np.concatenate([t[i] + (t[i + 1] - t[i]) * np.arange(4) / 4 for i in range(59)]), t[-1]]
    np.testing.assert_allclose(poly[:, 0], make_smoothing_spline(t, y[:, 0], lam=lam)(tt), atol=1e-8)


def test_spline_with_tiny_lambda_interpolates_and_huge_lambda_is_the_lstsq_line():
    t = np.linspace(0, 5, 30)
    y = (t**2)[:, None]
    g, _ = smoothing_spline(t, y, 1e-9)
    np.testing.assert_allclose(g[:, 0], y[:, 0], atol=1e-5)
    g, _ = smoothing_spline(t, y, 1e9)
    np.testing.assert_allclose(g[:, 0], np.polyval(np.polyfit(t, y[:, 0], 1), t), atol=1e-3)


@pytest.mark.parametrize("angle", [0.0, 0.3, np.pi / 2, 2.5, np.pi - 1e-3])
def test_tls_line_recovers_incline_in_0_pi(angle):
    s = np.linspace(-3, 3, 50)
    p = np.c_[1 + s * np.cos(angle), -2 + s * np.sin(angle)]
    cx, cy, th = fit_line(p)
    assert 0.0 <= th < np.pi
    assert abs(th - angle) < 1e-9
    np.testing.assert_allclose([cx, cy], [1, -2], atol=1e-12)


def test_taubin_recovers_exact_circle_and_flags_collinear_points():
    a = np.linspace(0.2, 1.4, 20)
    xc, yc, r = fit_circle(np.c_[3 + 7 * np.cos(a), -1 + 7 * np.sin(a)])
    np.testing.assert_allclose([xc, yc, r], [3, -1, 7], atol=1e-9)
    xc, yc, r = fit_circle(np.c_[np.arange(5.0), np.zeros(5)])
    assert not np.isfinite(r) or r > 1e6


def test_polyline_distance_is_exact_for_a_straight_polyline():
    poly = np.c_[np.linspace(0, 10, 41), np.zeros(41)]
    p = np.c_[np.linspace(0, 10, 11), np.linspace(-1, 1, 11)]
    out = np.empty(11)
    polyline_distances(p, poly, 4, 3, out)
    np.testing.assert_allclose(out, np.abs(p[:, 1]), atol=1e-12)
