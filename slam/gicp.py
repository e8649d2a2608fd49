"""A small-gicp scan-to-map odometry (Koide, small_gicp, JOSS 2024), and a plain pair registration.

Scan-to-map odometry, per frame:

1. Preprocess the scan as the ``match`` label signal does (:func:`slam.match.prepare`): voxel
   downsampling, every 2D point extruded into two copies at z = +-h so that GICP's plane regularisation
   sees the in-plane surface normal, covariances from the nearest neighbours.
2. Predict the pose: the previous estimate composed with the wheel-odometry increment.
3. Register the scan against the world-frame Gaussian voxel map (small-gicp's VGICP) from the
   prediction; project the 6-DoF result onto SE(2).
4. Insert the scan into the map at the estimated pose. The map forgets voxels that no scan touched in
   the last :attr:`SmallGicpConfig.lru_horizon` insertions (small-gicp's LRU), so it stays local.

A gated frame (``use_scan`` False) skips steps 3 and 4: the pose is the prediction. When the scan is used
again after more than :attr:`SmallGicpConfig.restart_after` metres without a map update, the stale map is
dropped and a new one starts from that scan at the predicted pose.

:func:`pair_registration` is the reference that per-frame times are compared with: one plain small-gicp
GICP registration of a scan against the previous scan (``small_gicp.align`` on the extruded points,
with its own preprocessing).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import small_gicp

from slamfd.core.poses import matrix, planar

from . import match
from .backend import Backend, check_config


@dataclass(frozen=True)
class SmallGicpConfig:
    """Settings of the small-gicp scan-to-map odometry.

    Attributes
    ----------
    downsampling : float, default 0.4
        Metres: voxel size of the scan downsampling (the label matcher's
        :data:`slam.match.DOWNSAMPLING`).
    max_points : int, default 600
        At most this many downsampled points a scan (every k-th), for speed.
    voxel_resolution : float, default 1.0
        Metres: voxel size of the Gaussian voxel map.
    max_correspondence : float, default 0.3
        Metres: correspondences farther than this are rejected. With 1.0 m (small-gicp's default) the
        moving traffic of a highway drags the estimate back along the road; 0.3 m was the best of 1.0, 0.5
        and 0.3 m on the ``kitti01`` preset (a backend setting, chosen once; the detector never saw it).
    max_iterations : int, default 20
        Gauss-Newton iterations at most (small-gicp's default).
    lru_horizon : int, default 10
        A map voxel not touched by the last ``lru_horizon`` insertions is removed.
    restart_after : float, default 10.0
        Metres without a map update (gated frames) after which the map restarts from the next used scan.
    """

    downsampling: float = field(default=0.4, metadata={"min": 0.0, "strict": True})
    max_points: int = field(default=600, metadata={"min": 10})
    voxel_resolution: float = field(default=1.0, metadata={"min": 0.0, "strict": True})
    max_correspondence: float = field(default=0.3, metadata={"min": 0.0, "strict": True})
    max_iterations: int = field(default=20, metadata={"min": 1})
    lru_horizon: int = field(default=10, metadata={"min": 1})
    restart_after: float = field(default=10.0, metadata={"min": 0.0})

    def __post_init__(self):
        check_config(self)


class SmallGicpBackend(Backend):
    """small-gicp VGICP scan-to-map odometry as a :class:`~slam.backend.Backend` (see the module docstring).

    Parameters
    ----------
    config : :class:`SmallGicpConfig`, default ``SmallGicpConfig()``.
    """

    name = "small-gicp"
    config_type = SmallGicpConfig

    def __init__(self, config: SmallGicpConfig | None = None):
        super().__init__(config or SmallGicpConfig())

    def _prepare(self, xy):
        return match.prepare(xy, max_points=self.config.max_points, downsampling=self.config.downsampling)

    def prepare(self, xy):
        """The scan's matcher cloud, ``(cloud,)``: :func:`slam.match.prepare` at this config's downsampling
        and point cap (``cloud`` None when the scan has too few points)."""
        return (self._prepare(xy),)

    def _new_map(self) -> None:
        self._map = small_gicp.GaussianVoxelMap(self.config.voxel_resolution)
        self._map.set_lru(horizon=self.config.lru_horizon, clear_cycle=1)
        self._inserted = 0

    def start(self, pose, xy, prepared=None) -> None:
        """Start a run at ``pose`` (3,) with the first scan ``xy`` (N, 2) in the sensor frame (m)."""
        self._new_map()
        self._pose = np.asarray(pose, dtype=np.float64).copy()
        self._stale = 0.0  # metres travelled since the last map update
        (cloud,) = self.prepare(xy) if prepared is None else prepared
        if cloud is not None:
            self._map.insert(cloud, matrix(self._pose))
            self._inserted += 1

    def step(self, xy, odom_delta, use_scan: bool = True, prepared=None) -> np.ndarray:
        """Register scan ``xy`` (N, 2) from the odometry prior ``odom_delta`` (3,); return the pose (3,).

        With ``use_scan`` False the scan is skipped and the pose follows the odometry.
        """
        odom_delta = np.asarray(odom_delta, dtype=np.float64)
        guess = match.compose(self._pose, odom_delta)
        step = float(np.hypot(odom_delta[0], odom_delta[1]))
        if not use_scan:
            self._pose = guess
            self._stale += step
            return guess.copy()
        if self._stale + step > self.config.restart_after:
            self._new_map()
        self._stale = 0.0
        (cloud,) = self.prepare(xy) if prepared is None else prepared
        pose = guess
        if cloud is not None and self._inserted > 0 and self._map.size() > 0:
            result = small_gicp.align(
                self._map,
                cloud,
                init_T_target_source=matrix(guess),
                max_correspondence_distance=self.config.max_correspondence,
                max_iterations=self.config.max_iterations,
            )
            pose = planar(result.T_target_source)
            if self.record_diagnostics:
                self.diagnostics = _gicp_diagnostics(result, cloud.size(), guess, pose)
        if cloud is not None:
            self._map.insert(cloud, matrix(pose))
            self._inserted += 1
        self._pose = pose
        return pose.copy()


def _gicp_diagnostics(result, n_points: int, guess, pose) -> np.ndarray:
    """The record (:data:`slam.backend.DIAGNOSTIC_NAMES`) of one small-gicp registration: its error and
    Hessian (order rx, ry, rz, tx, ty, tz; kept: x, y, yaw) per inlier."""
    from .backend import diagnostics_record

    n = max(int(result.num_inliers), 1)
    H = np.asarray(result.H, dtype=np.float64)[np.ix_([3, 4, 2], [3, 4, 2])] / n
    # small-gicp's error is half the sum of squared (Mahalanobis) residuals
    return diagnostics_record(
        2.0 * float(result.error) / n, result.num_inliers / max(n_points, 1), H, guess, pose
    )


def _extruded(xy) -> np.ndarray:
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    n = len(xy)
    pts = np.zeros((2 * n, 3))
    pts[:n, :2] = xy
    pts[n:, :2] = xy
    pts[:n, 2] = -match.EXTRUDE_HALF_HEIGHT
    pts[n:, 2] = match.EXTRUDE_HALF_HEIGHT
    return pts


#: Metres: the downsampling of :func:`pair_registration` (the label matcher's).
PAIR_DOWNSAMPLING = match.DOWNSAMPLING


def pair_registration(
    target_xy, source_xy, prior_delta=(0.0, 0.0, 0.0), downsampling: float = PAIR_DOWNSAMPLING
) -> np.ndarray:
    """One plain small-gicp GICP registration of a scan (N, 2) against another (M, 2).

    ``small_gicp.align`` does its own preprocessing (downsampling at ``downsampling`` metres, covariances,
    k-d tree) on the extruded points. Returns the pose (3,) of the source scan's frame in the target's,
    from ``prior_delta`` (3,).
    """
    result = small_gicp.align(
        _extruded(target_xy),
        _extruded(source_xy),
        init_T_target_source=matrix(np.asarray(prior_delta, dtype=np.float64)),
        registration_type="GICP",
        downsampling_resolution=downsampling,
        max_correspondence_distance=1.0,
    )
    return planar(result.T_target_source)
