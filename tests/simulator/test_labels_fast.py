"""The fast paths of the ambiguity signal give exactly what their plain definitions give."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import maximum_filter

from simulator.labels import (
    _best_far_peak,
    _first_per_cell,
    _kernel,
    _likelihood_field,
    _likelihood_field_separable,
    _thin,
)
from simulator.labels import _distance_lut as distance_lut


def _stamped(px, py, x0, y0, res, nx, ny, kernel, kr):
    """The definition: the max over map points of the kernel centred on the point's cell."""
    grid = np.zeros((nx, ny), dtype=np.uint8)
    for x, y in zip(px, py, strict=True):
        i, j = int(np.floor((x - x0) / res)), int(np.floor((y - y0) / res))
        if 0 <= i < nx and 0 <= j < ny:
            lo_i, lo_j = max(i - kr, 0), max(j - kr, 0)
            hi_i, hi_j = min(i + kr + 1, nx), min(j + kr + 1, ny)
            sub = kernel[lo_i - i + kr : hi_i - i + kr, lo_j - j + kr : hi_j - j + kr]
            grid[lo_i:hi_i, lo_j:hi_j] = np.maximum(grid[lo_i:hi_i, lo_j:hi_j], sub)
    return grid


@pytest.mark.parametrize("sigma,res", [(0.15, 0.1), (0.3, 0.1), (0.15, 0.05)])
def test_two_pass_field_equals_stamping(sigma, res):
    rng = np.random.default_rng(4)
    kernel, kr = _kernel(sigma, res)
    lut = distance_lut(kernel.tobytes(), kr)
    assert lut is not None
    # a wall along x, one along y, random clutter, and points outside the grid
    t = rng.uniform(-6, 6, 300)
    pts = np.vstack(
        [np.c_[t, np.full_like(t, 1.3)], np.c_[np.full_like(t, -2.2), t], rng.uniform(-8, 8, (200, 2))]
    )
    px, py = pts[:, 0].copy(), pts[:, 1].copy()
    args = (px, py, -5.0, -4.5, res, int(10 / res), int(9 / res))
    want = _stamped(*args, kernel, kr)
    assert want.max() == 255 and (want > 0).mean() > 0.1
    np.testing.assert_array_equal(_likelihood_field_separable(*args, lut, kr), want)
    np.testing.assert_array_equal(_likelihood_field(*args, kernel, kr), want)


def test_distance_lut_refuses_a_kernel_not_monotone_in_distance():
    kernel, kr = _kernel(0.15, 0.1)
    bad = kernel.copy()
    bad[kr, kr + 2] = 250  # farther than its neighbour (kr, kr + 1) but higher
    assert distance_lut(bad.tobytes(), kr) is None


def test_best_far_peak_is_argmax_of_far_local_maxima():
    rng = np.random.default_rng(1)
    for _ in range(50):
        cube = np.round(rng.random((3, 9, 9)), 1)  # ties are common
        cube[:, 0, :] = -np.inf
        far = rng.random((9, 9)) < 0.6
        peak = cube >= maximum_filter(cube, size=3, mode="constant", cval=-np.inf)
        masked = np.where(far[None] & peak, cube, -np.inf)
        want = int(np.argmax(masked)) if np.isfinite(masked).any() else -1
        assert _best_far_peak(cube, far) == want
    assert _best_far_peak(np.zeros((3, 4, 4)), np.zeros((4, 4), dtype=bool)) == -1


def test_thinning_keeps_first_point_of_each_cell_in_scan_order():
    rng = np.random.default_rng(2)
    xy = rng.uniform(-30, 30, (2000, 2))
    keys = np.floor(xy / 0.3).astype(np.int64)
    _, first = np.unique(keys[:, 0] * 2_000_003 + keys[:, 1], return_index=True)
    np.testing.assert_array_equal(_first_per_cell(keys[:, 0].copy(), keys[:, 1].copy()), np.sort(first))
    thin, cells = _thin(xy, 0.3, 10_000)
    assert cells == len(first)
    np.testing.assert_array_equal(thin, xy[np.sort(first)])
