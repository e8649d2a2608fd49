"""The reference scan matcher of the ``match`` label signal: small-gicp on 2D scans, plus SE(2) helpers.

small-gicp registers 3D clouds. A 2D scan padded with z = 0 gives degenerate covariances (two zero
eigenvalues, so the plane regularisation cannot tell the surface normal from the vertical axis and GICP
falls back to point-to-point behaviour). Instead every 2D point is extruded into two copies at
z = -h and z = +h: a wall becomes a vertical plane, a pole a vertical cylinder, and GICP's plane
regularisation then sees the true in-plane normal. The 6-DoF result is projected back to (x, y, yaw).

Poses and relative poses are (x, y, yaw) float64 arrays of shape (3,), metres and radians.
"""

from __future__ import annotations

import numpy as np
import small_gicp

#: Half-height of the two z layers a 2D point is extruded to, metres.
EXTRUDE_HALF_HEIGHT = 0.25
#: Voxel size of the downsampling before registration, metres (one centroid per occupied cell).
DOWNSAMPLING = 0.4
#: Neighbours used for the covariance of each point.
NUM_NEIGHBORS = 10
#: Correspondences farther than this are rejected, metres.
MAX_CORRESPONDENCE = 1.0
#: Gauss-Newton iterations at most (small-gicp's default).
MAX_ITERATIONS = 20
#: The downsampled scan keeps at most this many points (every k-th), for speed: a dense vegetation
#: scan has thousands of occupied cells.
MAX_SOURCE_POINTS = 600
#: The downsampled map keeps at most this many points.
MAX_TARGET_POINTS = 1500


def wrap(a):
    """Wrap angles (radians) to (-pi, pi]."""
    w = np.mod(np.asarray(a, dtype=np.float64) + np.pi, 2.0 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def transform(pose, xy) -> np.ndarray:
    """Map points ``xy`` (N, 2) from the frame of ``pose`` (3,) to its parent frame."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return xy @ np.array([[c, s], [-s, c]]) + (pose[0], pose[1])


def inverse_transform(pose, xy) -> np.ndarray:
    """Map points ``xy`` (N, 2) from the parent frame into the frame of ``pose`` (3,)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2) - (pose[0], pose[1])
    return xy @ np.array([[c, -s], [s, c]])


def relative(a, b) -> np.ndarray:
    """Pose of ``b`` in the frame of ``a`` (both (3,) in the same parent frame): ``a^-1 * b``."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    d = inverse_transform(a, b[None, :2])[0]
    return np.array([d[0], d[1], float(wrap(b[2] - a[2]))])


def compose(a, b) -> np.ndarray:
    """Pose ``a * b``: ``b`` (3,) given in the frame of ``a`` (3,), expressed in ``a``'s parent frame."""
    p = transform(a, np.asarray(b, dtype=np.float64)[None, :2])[0]
    return np.array([p[0], p[1], float(wrap(a[2] + b[2]))])


def _matrix(pose) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = pose[:2]
    return T


def _pose(T) -> np.ndarray:
    return np.array([T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])])


def voxel_downsample(xy, voxel: float) -> np.ndarray:
    """The centroid of the points (N, 2) in each occupied ``voxel`` x ``voxel`` cell: (M, 2), M <= N."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        return xy
    keys = np.floor(xy / voxel).astype(np.int64)
    _, inv = np.unique(keys[:, 0] * 2_000_003 + keys[:, 1], return_inverse=True)
    inv = inv.reshape(-1)
    count = np.bincount(inv)
    return np.c_[np.bincount(inv, xy[:, 0]) / count, np.bincount(inv, xy[:, 1]) / count]


def _cloud(xy: np.ndarray, max_points: int | None = None):
    """Downsample in 2D, extrude to two z layers, estimate covariances; return (PointCloud, KdTree)."""
    down = voxel_downsample(xy, DOWNSAMPLING)
    if max_points is not None and len(down) > max_points:
        down = down[:: int(np.ceil(len(down) / max_points))]
    n = len(down)
    pts = np.zeros((2 * n, 3))
    pts[:n, :2] = down
    pts[n:, :2] = down
    pts[:n, 2] = -EXTRUDE_HALF_HEIGHT
    pts[n:, 2] = EXTRUDE_HALF_HEIGHT
    cloud = small_gicp.PointCloud(pts)
    tree = small_gicp.KdTree(cloud)
    small_gicp.estimate_covariances(cloud, tree, NUM_NEIGHBORS)
    return cloud, tree


def register(scan_xy, map_xy, prior_delta, *, registration_type: str = "GICP") -> np.ndarray:
    """Register a scan against a map with small-gicp, starting from ``prior_delta``.

    Parameters
    ----------
    scan_xy : array of shape (N, 2), metres, frame t (the scan's vehicle frame).
    map_xy : array of shape (M, 2), metres, frame t-1 (the map's frame).
    prior_delta : array of shape (3,), the initial guess of the pose of frame t in frame t-1.
    registration_type : "GICP" (default), "ICP" or "PLANE_ICP".

    Returns
    -------
    array of shape (3,): the estimated pose of frame t in frame t-1. With fewer than
    ``NUM_NEIGHBORS`` points on either side the prior is returned unchanged (nothing to match).
    """
    scan_xy = np.asarray(scan_xy, dtype=np.float64).reshape(-1, 2)
    map_xy = np.asarray(map_xy, dtype=np.float64).reshape(-1, 2)
    prior_delta = np.asarray(prior_delta, dtype=np.float64)
    if len(scan_xy) < NUM_NEIGHBORS or len(map_xy) < NUM_NEIGHBORS:
        return prior_delta.copy()
    target, tree = _cloud(map_xy, MAX_TARGET_POINTS)
    source, _ = _cloud(scan_xy, MAX_SOURCE_POINTS)
    result = small_gicp.align(
        target,
        source,
        tree,
        init_T_target_source=_matrix(prior_delta),
        registration_type=registration_type,
        max_correspondence_distance=MAX_CORRESPONDENCE,
        max_iterations=MAX_ITERATIONS,
    )
    return _pose(result.T_target_source)


def match_error(scan_xy, map_xy, prior_delta, true_delta) -> np.ndarray:
    """Error of the reference matcher (small-gicp) against the truth: the ``match`` label signal.

    Parameters
    ----------
    scan_xy : array of shape (N, 2), metres, frame t. Every return (mobile objects and vegetation
        included: a real matcher sees them).
    map_xy : array of shape (M, 2), metres, frame t-1: the local map M_{t-1}.
    prior_delta : array of shape (3,), the odometry prior of the pose of frame t in frame t-1.
    true_delta : array of shape (3,), the true pose of frame t in frame t-1.

    Returns
    -------
    float64 array of shape (2,): translation error (metres) and absolute rotation error (radians) of
    the estimate ``true_delta^-1 * estimate``.
    """
    est = register(scan_xy, map_xy, prior_delta)
    err = relative(np.asarray(true_delta, dtype=np.float64), est)
    return np.array([np.hypot(err[0], err[1]), abs(err[2])], dtype=np.float64)
