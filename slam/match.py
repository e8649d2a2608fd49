"""The reference scan matcher of the ``match`` label signal: small-gicp on 2D scans.

The SE(2) helpers it uses live in :mod:`slamfd.core.poses` and are re-exported here.

The matcher is small-gicp's VGICP: the target (the local map) is a Gaussian voxel map (voxels of
:data:`VOXEL_RESOLUTION`) into which the preprocessed clouds of the map frames are inserted, each at its
pose, and the source (the scan) is registered against it from the odometry prior. A scan's preprocessed
cloud (:func:`prepare`) is made once and serves first as a source, then as a part of the next maps.

small-gicp registers 3D clouds. A 2D scan padded with z = 0 gives degenerate covariances (two zero
eigenvalues, so the plane regularisation cannot tell the surface normal from the vertical axis and GICP
falls back to point-to-point behaviour). Instead every 2D point is extruded into two copies at
z = -h and z = +h: a wall becomes a vertical plane, a pole a vertical cylinder, and GICP's plane
regularisation then sees the true in-plane normal. The 6-DoF result is projected back to (x, y, yaw).

Poses and relative poses are (x, y, yaw) float64 arrays of shape (3,), metres and radians.
"""

from __future__ import annotations

__all__ = [
    "compose",
    "inverse_transform",
    "match_error",
    "matrix",
    "planar",
    "pose_error",
    "prepare",
    "register",
    "register_clouds",
    "register_clouds_at",
    "relative",
    "transform",
    "voxel_downsample",
    "wrap",
]

import numpy as np
import small_gicp

from slamfd.core.poses import compose, inverse_transform, matrix, planar, relative, transform, wrap

#: Half-height of the two z layers a 2D point is extruded to, metres.
EXTRUDE_HALF_HEIGHT = 0.25
#: Voxel size of the downsampling before registration, metres (one centroid per occupied cell).
DOWNSAMPLING = 0.4
#: Neighbours used for the covariance of each point.
NUM_NEIGHBORS = 10
#: A scan keeps at most this many downsampled points (every k-th), for speed: a dense vegetation scan
#: has thousands of occupied cells.
MAX_POINTS = 600
#: Voxel size of the target's Gaussian voxel map, metres (2 m was the most accurate of 1 and 2 m on the
#: Figure 1 cases: median translation errors 2-10 mm on salient scenes).
VOXEL_RESOLUTION = 2.0
#: Correspondences farther than this are rejected, metres.
MAX_CORRESPONDENCE = 1.0
#: Gauss-Newton iterations at most (small-gicp's default).
MAX_ITERATIONS = 20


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


#: How many of the newest :func:`prepare` results are kept (see :func:`prepare`).
RECENT = 8
_recent: list = []  # (settings, xy (N, 2) copy, cloud), newest last


def prepare(xy, max_points: int | None = MAX_POINTS, downsampling: float = DOWNSAMPLING):
    """Preprocess a 2D scan for small-gicp: downsample, extrude to two z layers, estimate covariances.

    Parameters
    ----------
    xy : array of shape (N, 2), metres, the scan's frame.
    max_points : keep at most this many downsampled points (every k-th); None keeps all.
    downsampling : voxel size of the downsampling, metres (default :data:`DOWNSAMPLING`, for car scans).

    Returns
    -------
    ``small_gicp.PointCloud`` with covariances, or None when the scan has fewer than
    ``NUM_NEIGHBORS`` downsampled points (nothing to match).

    Notes
    -----
    The result depends on ``xy``, ``max_points`` and ``downsampling`` alone, so the last :data:`RECENT`
    results are kept: a scan whose points are bit for bit those of a recent call with the same settings
    gets that call's cloud (the label matcher and the small-gicp backend prepare each frame once between
    them). Nothing in the project changes a cloud after it is made (registration and voxel-map
    insertion only read it).
    """
    xy = np.ascontiguousarray(xy, dtype=np.float64).reshape(-1, 2)
    settings = (max_points, float(downsampling), len(xy))
    bits = xy.view(np.uint64)
    for i in range(len(_recent) - 1, -1, -1):
        entry = _recent[i]
        if entry[0] == settings and np.array_equal(entry[1].view(np.uint64), bits):
            return entry[2]
    cloud = _prepare(xy, max_points, downsampling)
    _recent.append((settings, xy.copy(), cloud))
    if len(_recent) > RECENT:
        del _recent[0]
    return cloud


def _prepare(xy, max_points, downsampling):
    down = voxel_downsample(xy, downsampling)
    if max_points is not None and len(down) > max_points:
        down = down[:: int(np.ceil(len(down) / max_points))]
    n = len(down)
    if n < NUM_NEIGHBORS:
        return None
    pts = np.zeros((2 * n, 3))
    pts[:n, :2] = down
    pts[n:, :2] = down
    pts[:n, 2] = -EXTRUDE_HALF_HEIGHT
    pts[n:, 2] = EXTRUDE_HALF_HEIGHT
    cloud = small_gicp.PointCloud(pts)
    tree = small_gicp.KdTree(cloud)
    small_gicp.estimate_covariances(cloud, tree, NUM_NEIGHBORS)
    return cloud


def register_clouds(
    source,
    targets,
    prior_delta,
    voxel_resolution: float = VOXEL_RESOLUTION,
    max_correspondence: float = MAX_CORRESPONDENCE,
) -> np.ndarray:
    """Register a prepared scan against prepared map clouds placed at their poses (VGICP).

    Parameters
    ----------
    source : cloud from :func:`prepare` (frame t), or None.
    targets : iterable of (cloud, pose) pairs: a cloud from :func:`prepare` (None is skipped) and the
        pose (3,) of its frame in the map frame t-1.
    prior_delta : array of shape (3,), the initial guess of the pose of frame t in frame t-1.
    voxel_resolution, max_correspondence : metres, the Gaussian voxel size and the correspondence cut-off
        (defaults :data:`VOXEL_RESOLUTION` and :data:`MAX_CORRESPONDENCE`, tuned on car scans).

    Returns
    -------
    array of shape (3,): the estimated pose of frame t in frame t-1; the prior itself when either side
    is empty.
    """
    return register_clouds_at(source, targets, prior_delta, (voxel_resolution,), max_correspondence)[0]


def register_clouds_at(
    source,
    targets,
    prior_delta,
    voxel_resolutions=(VOXEL_RESOLUTION,),
    max_correspondence: float = MAX_CORRESPONDENCE,
) -> list:
    """:func:`register_clouds` at each Gaussian voxel size of ``voxel_resolutions`` (metres), the
    targets' transforms made once for all of them: a list of (3,) estimates, one a voxel size, each the
    same as :func:`register_clouds` at that size."""
    prior_delta = np.asarray(prior_delta, dtype=np.float64)
    placed = [
        (cloud, matrix(np.asarray(pose, dtype=np.float64))) for cloud, pose in targets if cloud is not None
    ]
    if source is None or not placed:
        return [prior_delta.copy() for _ in voxel_resolutions]
    init = matrix(prior_delta)
    out = []
    for resolution in voxel_resolutions:
        voxels = small_gicp.GaussianVoxelMap(resolution)
        for cloud, T in placed:
            voxels.insert(cloud, T)
        result = small_gicp.align(
            voxels,
            source,
            init_T_target_source=init,
            max_correspondence_distance=max_correspondence,
            max_iterations=MAX_ITERATIONS,
        )
        out.append(planar(result.T_target_source))
    return out


def register(scan_xy, map_xy, prior_delta) -> np.ndarray:
    """Register a scan (N, 2), frame t, against a map (M, 2), frame t-1, from ``prior_delta`` (3,).

    The map is prepared as one cloud (all its points, downsampled). Returns the estimated pose (3,) of
    frame t in frame t-1, or the prior when either side has too few points.
    """
    return register_clouds(prepare(scan_xy), [(prepare(map_xy, None), np.zeros(3))], prior_delta)


def pose_error(true_delta, estimate) -> np.ndarray:
    """Translation (m) and absolute rotation (rad) error (2,) of ``estimate`` against ``true_delta``."""
    err = relative(np.asarray(true_delta, dtype=np.float64), np.asarray(estimate, dtype=np.float64))
    return np.array([np.hypot(err[0], err[1]), abs(err[2])], dtype=np.float64)


def match_error(scan_xy, map_xy, prior_delta, true_delta) -> np.ndarray:
    """Error of the reference matcher (small-gicp VGICP) against the truth: the ``match`` label signal.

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
    return pose_error(true_delta, register(scan_xy, map_xy, prior_delta))
