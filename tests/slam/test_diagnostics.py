"""Backend diagnostics (slam.backend.DIAGNOSTIC_NAMES): each backend's own record of its registration."""

from __future__ import annotations

import numpy as np
import pytest

from slam import BACKENDS, run_odometry
from slam.backend import DIAGNOSTIC_NAMES, diagnostics_record

COL = {n: i for i, n in enumerate(DIAGNOSTIC_NAMES)}


def _room(step=0.05):
    """A closed 10 m x 6 m room's walls with a pillar, sampled every ``step`` m (world frame)."""
    pts = []
    for a, b in (((-5, -3), (5, -3)), ((5, -3), (5, 3)), ((5, 3), (-5, 3)), ((-5, 3), (-5, -3))):
        n = int(np.hypot(b[0] - a[0], b[1] - a[1]) / step)
        s = np.linspace(0, 1, n, endpoint=False)[:, None]
        pts.append(np.asarray(a) + s * (np.asarray(b) - np.asarray(a)))
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    pts.append(np.c_[1.5 + 0.4 * np.cos(t), 1.0 + 0.4 * np.sin(t)])
    return np.vstack(pts)


def _in_frame(world, pose):
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = world - pose[:2]
    return np.c_[c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]]


@pytest.mark.parametrize("name", list(BACKENDS))
def test_a_perfectly_matched_pair_has_a_small_residual_and_full_inliers(name):
    world = _room()
    poses = np.array([[0.0, 0.0, 0.0], [0.3, 0.1, 0.05]])
    scans = [_in_frame(world, p) for p in poses]
    cls = BACKENDS[name]
    tr = run_odometry(cls(cls.config_type()), scans, poses, poses[0])  # odometry exact
    d = tr.diagnostics
    assert d.shape == (2, len(DIAGNOSTIC_NAMES))
    assert np.all(np.isnan(d[0]))  # frame 0 registers nothing
    # the scans are the same points; the maps are downsampled (KISS-ICP keeps a point every 0.25 m along a
    # wall, so the nearest map point lies up to about 12 cm along it): within 10 cm RMS. small-gicp's cost
    # is a squared Mahalanobis distance (plane-regularized covariances): far below 1 for a perfect match
    assert d[1, COL["residual"]] < {"kiss-icp": 1e-2, "small-gicp": 0.1}[name]
    # KISS-ICP: every point has its correspondence. small-gicp's VGICP pairs a point with its 1 m voxel's
    # mean, within 0.3 m: its share depends on where the voxel grid falls (0.35 here, 0.61 for the scan
    # onto itself at the origin), so only a floor is asserted
    assert d[1, COL["inliers"]] > {"kiss-icp": 0.97, "small-gicp": 0.25}[name]
    # point-to-point ICP on 0.25 m-downsampled walls settles within a few cm of the exact prior
    assert d[1, COL["odom_translation"]] < 0.05 and d[1, COL["odom_rotation"]] < 0.01
    assert d[1, COL["hessian_xy"]] > 0 and d[1, COL["hessian_yaw"]] > 1.0  # a room constrains every axis


@pytest.mark.parametrize("name", list(BACKENDS))
def test_a_gated_frame_has_no_record_and_a_bad_prior_shows_as_disagreement(name):
    world = _room()
    poses = np.array([[0.0, 0.0, 0.0], [0.3, 0.1, 0.05], [0.6, 0.2, 0.1]])
    odom = poses.copy()
    odom[2] = [0.6 + 0.25, 0.2, 0.1]  # the odometry overshoots the last step by 25 cm
    scans = [_in_frame(world, p) for p in poses]
    cls = BACKENDS[name]
    tr = run_odometry(cls(cls.config_type()), scans, odom, poses[0], gate=[False, True, False])
    assert np.all(np.isnan(tr.diagnostics[1]))
    # the scan pulls the estimate back towards the truth, 25 cm from the odometry's prediction (KISS-ICP's
    # robust kernel, started 25 cm off, stops about 5 cm short)
    assert 0.15 < tr.diagnostics[2, COL["odom_translation"]] < 0.28


def test_diagnostics_record_reads_the_hessian_and_the_disagreement():
    H = np.diag([4.0, 2.0, 9.0])
    r = diagnostics_record(0.01, 0.5, H, [0.0, 0.0, 0.0], [3.0, 4.0, -0.2])
    assert r.tolist() == pytest.approx([0.01, 0.5, 2.0, 9.0, 5.0, 0.2])
