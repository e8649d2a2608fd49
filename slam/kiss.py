"""KISS-ICP (Vizzo et al., RA-L 2023) on 2D scans: the returns as 3D points at z = 0.

The stages are KISS-ICP's own (the ``kiss-icp`` package): range clipping, the double voxel downsampling,
the adaptive correspondence threshold, point-to-point ICP against the voxel hash map with a robust
kernel, and the map update. Only the loop around them is written here (it is
``kiss_icp.kiss_icp.KissICP.register_frame``), for two reasons:

1. the initial guess is the wheel-odometry increment (:attr:`KissIcpConfig.prior` ``odometry``, what a
   car has) or KISS-ICP's constant-velocity model (``constant-velocity``, KISS-ICP's default);
2. a gated frame (``use_scan`` False) skips ICP, the threshold update and the map update: the pose
   follows the wheel odometry. When the scan is used again after more than
   :attr:`KissIcpConfig.restart_after` metres without a map update, the stale map is dropped and a new
   one starts from that scan at the predicted pose (registering against a map left far behind turned
   the whole trajectory by 43 degrees on ``kitti01``).

Every point lies at z = 0, so the ICP residuals have no z component and the estimate stays in the plane
(z, roll and pitch stay at their zero start); each pose is still projected onto SE(2) after each frame.
Deskewing is off: a frame's points come without KISS-ICP's normalised per-point times.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slamfd.core.poses import matrix, planar

from .backend import Backend, check_config

_PRIORS = ("odometry", "constant-velocity")


@dataclass(frozen=True)
class KissIcpConfig:
    """KISS-ICP settings (its own names, grouped as in ``kiss_icp.config``), tuned for 2D car scans.

    Attributes
    ----------
    voxel_size : float, default 0.5
        Map voxel size, metres (KISS-ICP's default is max_range / 100; 0.5 m keeps enough points of a 2D
        scan, which has some 1500 returns against a 3D scan's 100,000).
    max_range, min_range : float, default 100.0 and 0.5
        Returns outside [min_range, max_range], metres, are dropped; the map also forgets points farther
        than max_range from the vehicle.
    max_points_per_voxel : int, default 20
    initial_threshold : float, default 2.0
        Metres: the correspondence threshold before any motion was seen.
    min_motion_th : float, default 0.1
        Metres: motion below this does not update the adaptive threshold.
    max_num_iterations : int, default 500
    convergence_criterion : float, default 1e-4
    max_num_threads : int, default 1
        One thread, so that runs are reproducible and timings comparable (KISS-ICP's 0 means all cores).
    prior : {"odometry", "constant-velocity"}, default "odometry"
        The initial guess of each registration.
    restart_after : float, default 10.0
        Metres. After gated frames, a scan that comes more than this far (by odometry) from the last map
        update is not registered against that stale map: the map restarts from it at the predicted pose.
    """

    voxel_size: float = field(default=0.5, metadata={"min": 0.0, "strict": True})
    max_range: float = field(default=100.0, metadata={"min": 0.0, "strict": True})
    min_range: float = field(default=0.5, metadata={"min": 0.0})
    max_points_per_voxel: int = field(default=20, metadata={"min": 1})
    initial_threshold: float = field(default=2.0, metadata={"min": 0.0, "strict": True})
    min_motion_th: float = field(default=0.1, metadata={"min": 0.0})
    max_num_iterations: int = field(default=500, metadata={"min": 1})
    convergence_criterion: float = field(default=1e-4, metadata={"min": 0.0, "strict": True})
    max_num_threads: int = field(default=1, metadata={"min": 0})
    prior: str = "odometry"
    restart_after: float = field(default=10.0, metadata={"min": 0.0})

    def __post_init__(self):
        check_config(self)
        if self.prior not in _PRIORS:
            from slamfd.core.errors import InputError

            raise InputError(
                f"KissIcpConfig.prior should be one of {', '.join(_PRIORS)}, but was {self.prior!r}"
            )
        if self.min_range >= self.max_range:
            from slamfd.core.errors import InputError

            raise InputError(
                f"KissIcpConfig.min_range should be below max_range ({self.max_range}), "
                f"but was {self.min_range}"
            )

    def kiss_config(self):
        """The equivalent ``kiss_icp.config.KISSConfig`` (deskew off)."""
        from kiss_icp.config import KISSConfig
        from kiss_icp.config.config import (
            AdaptiveThresholdConfig,
            DataConfig,
            MappingConfig,
            RegistrationConfig,
        )

        return KISSConfig(
            data=DataConfig(max_range=self.max_range, min_range=self.min_range, deskew=False),
            mapping=MappingConfig(voxel_size=self.voxel_size, max_points_per_voxel=self.max_points_per_voxel),
            registration=RegistrationConfig(
                max_num_iterations=self.max_num_iterations,
                convergence_criterion=self.convergence_criterion,
                max_num_threads=self.max_num_threads,
            ),
            adaptive_threshold=AdaptiveThresholdConfig(
                initial_threshold=self.initial_threshold, min_motion_th=self.min_motion_th
            ),
        )


def _require_kiss():
    try:
        import kiss_icp  # noqa: F401
    except ModuleNotFoundError:
        from slamfd.core.errors import InputError

        raise InputError(
            'the kiss-icp backend needs the kiss-icp package: pip install -e ".[slam]"'
        ) from None


class KissIcpBackend(Backend):
    """KISS-ICP as a :class:`~slam.backend.Backend` (see the module docstring).

    Parameters
    ----------
    config : :class:`KissIcpConfig`, default ``KissIcpConfig()``.
    """

    name = "kiss-icp"
    config_type = KissIcpConfig

    def __init__(self, config: KissIcpConfig | None = None):
        super().__init__(config or KissIcpConfig())
        _require_kiss()
        from kiss_icp.preprocess import get_preprocessor
        from kiss_icp.registration import get_registration

        # stateless: made once, not at every start
        self._kiss = self.config.kiss_config()
        self._preprocessor = get_preprocessor(self._kiss)
        self._registration = get_registration(self._kiss)

    def prepare(self, xy):
        """KISS-ICP's preprocessing of a scan ``xy`` (N, 2): (frame (M, 3), the map's points; source
        (S, 3), the registration's), the range clipping and the double voxel downsampling."""
        return self._voxelize(xy)

    def start(self, pose, xy, prepared=None) -> None:
        """Start a run at ``pose`` (3,) with the first scan ``xy`` (N, 2) in the sensor frame (m)."""
        from kiss_icp.mapping import get_voxel_hash_map
        from kiss_icp.threshold import get_threshold_estimator

        self._threshold = get_threshold_estimator(self._kiss)
        self._map = get_voxel_hash_map(self._kiss)
        self._pose = matrix(np.asarray(pose, dtype=np.float64))
        self._before = None  # the pose (4, 4) of the frame before, None at the start (no motion yet)
        self._stale = 0.0  # metres travelled since the last map update
        frame, _ = self._voxelize(xy) if prepared is None else prepared
        self._map.update(frame, self._pose)

    def _diagnostics(self, source, pose_T, guess_T, max_distance: float, kernel: float) -> np.ndarray:
        """The record (:data:`slam.backend.DIAGNOSTIC_NAMES`) of the registration that gave ``pose_T``:
        KISS-ICP's point-to-point correspondences (nearest map point within ``max_distance``) at the
        solution, their Geman-McClure weights (``kernel``) in the Hessian (order x, y, yaw) per inlier."""
        from scipy.spatial import cKDTree

        from .backend import diagnostics_record, no_diagnostics

        cloud = np.asarray(self._map.point_cloud(), dtype=np.float64).reshape(-1, 3)
        if len(cloud) == 0 or len(source) == 0:
            return no_diagnostics()
        p = np.asarray(source, dtype=np.float64)[:, :2] @ pose_T[:2, :2].T + pose_T[:2, 3]
        dist, idx = cKDTree(cloud[:, :2]).query(p, distance_upper_bound=max_distance)
        ok = np.isfinite(dist)
        n = int(ok.sum())
        if n == 0:
            return diagnostics_record(np.nan, 0.0, np.full((3, 3), np.nan), planar(guess_T), planar(pose_T))
        r2 = dist[ok] ** 2
        w = kernel**2 / (kernel + r2) ** 2
        lever = p[ok] - pose_T[:2, 3]  # d(R p + t)/d yaw = perp(R p)
        J = np.zeros((n, 2, 3))
        J[:, 0, 0] = J[:, 1, 1] = 1.0
        J[:, 0, 2], J[:, 1, 2] = -lever[:, 1], lever[:, 0]
        H = np.einsum("n,nij,nik->jk", w, J, J) / max(float(w.sum()), 1e-12)
        return diagnostics_record(float(r2.mean()), n / len(p), H, planar(guess_T), planar(pose_T))

    def _voxelize(self, xy):
        from kiss_icp.voxelization import voxel_down_sample

        pts = np.zeros((len(xy), 3))
        pts[:, :2] = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        frame = self._preprocessor.preprocess(pts, np.zeros(len(pts)), np.eye(4))
        v = self.config.voxel_size
        frame_down = voxel_down_sample(frame, v * 0.5)
        return frame_down, voxel_down_sample(frame_down, v * 1.5)

    def step(self, xy, odom_delta, use_scan: bool = True, prepared=None) -> np.ndarray:
        """Register scan ``xy`` (N, 2) from the odometry prior ``odom_delta`` (3,); return the pose (3,).

        With ``use_scan`` False the scan is skipped and the pose follows the odometry.
        """
        odom_T = matrix(np.asarray(odom_delta, dtype=np.float64))
        if not use_scan:
            new_pose = self._pose @ odom_T
            self._stale += float(np.hypot(odom_delta[0], odom_delta[1]))
        else:
            frame_down, source = self._voxelize(xy) if prepared is None else prepared
            guess = self._pose @ (odom_T if self.config.prior == "odometry" else self._velocity())
            if self._stale + float(np.hypot(odom_delta[0], odom_delta[1])) > self.config.restart_after:
                self._map.clear()
                guess = self._pose @ odom_T
            self._stale = 0.0
            if len(source) == 0 or self._map.empty():
                new_pose = guess
            else:
                sigma = self._threshold.get_threshold()
                new_pose = self._registration.align_points_to_map(
                    points=source,
                    voxel_map=self._map,
                    initial_guess=guess,
                    max_correspondance_distance=3.0 * sigma,
                    kernel=sigma,
                )
                self._threshold.update_model_deviation(np.linalg.inv(guess) @ new_pose)
                if self.record_diagnostics:
                    self.diagnostics = self._diagnostics(source, new_pose, guess, 3.0 * sigma, sigma)
            new_pose = matrix(planar(new_pose))
            self._map.update(frame_down, new_pose)
        self._before = self._pose
        self._pose = new_pose
        return planar(new_pose)

    def _velocity(self) -> np.ndarray:
        """The constant-velocity model's motion (4, 4): the last frame's displacement (made only when
        the ``constant-velocity`` prior asks for it)."""
        if self._before is None:
            return np.eye(4)
        return np.linalg.inv(self._before) @ self._pose
