"""The correlative reference (realdata/reference.py) on synthetic scans with known answers: the field's
values, a pose recovered by exhaustive search, a structured room that never fails, a featureless corridor
whose starts do not return, a corrected pose off by half a metre, and the same arrays on a second run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from realdata.reference import CorrelativeConfig, correlative_reference, likelihood_field, match
from slamfd.core.errors import InputError
from slamfd.core.poses import inverse_transform, relative


def _segments(segs, step=0.05) -> np.ndarray:
    """Points every ``step`` metres along segments ((x0, y0), (x1, y1)), world frame."""
    out = []
    for (x0, y0), (x1, y1) in segs:
        n = max(int(math.hypot(x1 - x0, y1 - y0) / step), 2)
        t = np.linspace(0.0, 1.0, n)
        out.append(np.c_[x0 + t * (x1 - x0), y0 + t * (y1 - y0)])
    return np.vstack(out)


#: A 12 m x 8 m room with an inner corner and two boxes: every pose is pinned down.
ROOM = _segments(
    [
        ((0, 0), (12, 0)),
        ((12, 0), (12, 8)),
        ((12, 8), (4, 8)),
        ((4, 8), (4, 5)),
        ((4, 5), (0, 5)),
        ((0, 5), (0, 0)),
        ((7, 2), (8, 2)),
        ((8, 2), (8, 3)),
        ((8, 3), (7, 3)),
        ((7, 3), (7, 2)),
        ((10, 5), (10.5, 6)),
    ]
)
#: Two parallel walls 3 m apart and 200 m long: nothing fixes the position along them.
CORRIDOR = _segments([((-100, -1.5), (100, -1.5)), ((-100, 1.5), (100, 1.5))])


def _scan(world, pose, rng, max_range=6.0, noise=0.01) -> np.ndarray:
    """The world points within ``max_range`` of ``pose``, in its frame, with range-like noise."""
    near = world[np.hypot(*(world - pose[:2]).T) < max_range]
    return inverse_transform(pose, near) + rng.normal(0.0, noise, near.shape)


def _log(world, poses, seed=0):
    rng = np.random.default_rng(seed)
    return [_scan(world, p, rng) for p in poses]


def test_the_field_is_the_gaussian_of_the_distance_to_the_nearest_point():
    pts = np.array([[0.0, 0.0], [1.0, 0.0]])
    f = likelihood_field(pts, resolution=0.05, sigma_hit=0.1)
    for x, y in [(0.025, 0.025), (0.125, 0.075), (0.525, 0.025), (0.975, -0.125)]:
        i, j = np.floor((np.array([x, y]) - f.origin) / 0.05).astype(int)
        cx, cy = f.origin + (np.array([i, j]) + 0.5) * 0.05
        d = np.min(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy))
        expected = math.exp(-0.5 * (d / 0.1) ** 2) if d <= 0.4 else 0.0
        assert f.values[i, j] == pytest.approx(expected, abs=1e-12)
    assert f.values[0].max() == f.values[-1].max() == f.values[:, 0].max() == 0.0  # border


def test_exhaustive_search_recovers_a_known_pose():
    rng = np.random.default_rng(3)
    ref, true = np.array([3.0, 2.5, 0.1]), np.array([3.6, 2.3, 0.25])
    map_xy = _scan(ROOM, ref, rng, max_range=12.0)
    scan = _scan(ROOM, true, rng, max_range=12.0)
    delta = relative(ref, true)
    f = likelihood_field(map_xy, 0.05, 0.1)
    start = delta + np.array([0.2, -0.15, math.radians(4.0)])
    pose, score = match(f, scan, start, np.array([0.4, 0.4, math.radians(8.0)]), CorrelativeConfig())
    assert np.hypot(*(pose[:2] - delta[:2])) < 0.03
    assert abs(pose[2] - delta[2]) < math.radians(0.4)
    assert score > 0.8


def _path(n, step, start=(2.0, 2.5, 0.0)):
    x0, y0, th = start
    return np.array([[x0 + k * step, y0 + 0.02 * k, th + 0.01 * k] for k in range(n)])


def test_a_structured_room_never_fails_and_every_start_returns():
    poses = _path(12, 0.6)
    ref = correlative_reference(_log(ROOM, poses), poses)
    assert np.isnan(ref.returned[0]) and not ref.failure[0]
    assert np.all(ref.returned[1:] == 1.0)
    assert not ref.failure.any()
    assert np.nanmax(ref.offset_xy) < 0.05 and np.nanmax(ref.offset_yaw) < math.radians(0.5)


def test_a_featureless_corridor_fails_because_the_starts_do_not_return():
    poses = np.array([[0.6 * k, 0.0, 0.0] for k in range(8)])
    ref = correlative_reference(_log(CORRIDOR, poses), poses)
    assert np.all(ref.returned[1:] < 0.75)
    assert ref.failure[1:].all()


def test_a_corrected_pose_half_a_metre_off_fails_by_disagreement():
    poses = _path(12, 0.6)
    scans = _log(ROOM, poses)
    wrong = poses.copy()
    wrong[6, 1] += 0.5  # the corrected pose of frame 6 is 0.5 m off across the room
    ref = correlative_reference(scans, wrong)
    assert ref.failure[6] and ref.offset_xy[6] > 0.4
    # frame 7 is matched against a map holding frame 6's misplaced scan, but the others pin it down
    assert not ref.failure[[1, 2, 3, 4, 5]].any()


def test_the_same_log_and_config_give_identical_arrays():
    poses = _path(6, 0.6)
    scans = _log(ROOM, poses)
    a, b = correlative_reference(scans, poses), correlative_reference(scans, poses)
    for name in ("returned", "offset_xy", "offset_yaw", "score", "failure", "tolerance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_bad_settings_are_one_line():
    with pytest.raises(InputError, match="start_sigmas"):
        CorrelativeConfig(start_sigmas=4.0, window=3.0)
    with pytest.raises(InputError, match="resolution"):
        CorrelativeConfig(resolution=0.0)
    with pytest.raises(InputError, match="poses"):
        correlative_reference([np.zeros((5, 2))] * 3, np.zeros((2, 3)))
