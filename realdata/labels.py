"""Label signals of a real log: the simulator's three signals, with the log's corrected poses as reference.

A real log has no ground truth. Its corrected poses (the output of a SLAM run, often with loop closures) are
the best reference there is, so the three label signals of :mod:`simulator.labels` are computed against
them, and the label rule then applies unchanged (``slamfd relabel`` works on them too). For every frame t:

1. ``crb``: the Cramér-Rao bound of the scan about the pose, from surface normals **estimated on the scan**
   (:func:`slamfd.core.observability.estimate_normals`: the minor principal axis of the returns within
   ``normal_radius``, or within
   ``small_radius`` on small and curved objects; a return whose neighbourhood is too small or not a line
   gets no normal and carries no information) and the incidence of each beam from the sensor. Same
   formula, units and cap as the simulated signal (:func:`slamfd.core.observability.crb_sigmas`), with the
   scanner's range noise ``sigma_r``, debiased for the normals' own error
   (:func:`slamfd.core.observability.estimated_crb`).
2. ``ambiguity``: :func:`simulator.labels.ambiguity` against the local map M_{t-1}, scored over the
   platform's motion-prior window (:meth:`RealLabelConfig.window`).
3. ``match``: the reference matcher (small-gicp, :mod:`slam.match`) started from the odometry prior
   against M_{t-1}, its error against the corrected relative pose (translation m, rotation rad).

The local map M_{t-1} holds the previous scans placed at their corrected poses, back over
``map_distance`` metres of travel (at least one scan, at most ``map_frames``): a distance, not a frame
count, so that a slow robot's map covers as much ground as a fast car's.

Where a real reference is weaker than the simulator's ground truth:

- the corrected poses are SLAM output, not truth: where that SLAM was wrong, ``match`` measures the
  disagreement between two estimates, and the local map is blurred by the same error;
- normals are estimated, so ``crb`` sees clutter (chairs, people, cables) as geometry, and misses surfaces
  sampled by fewer than ``k`` returns;
- mobile objects (people) and glass are in the scans and the map, with no label saying which they are;
- when the log's odometry equals its corrected poses (as in the corrected Radish logs), the matcher would
  start at the reference; the prior is then perturbed by seeded noise of the platform's odometry
  uncertainty (``odom_noise``), so that the matcher must find the pose itself. The noise comes from
  ``numpy.random.default_rng(seed)``: the same log and config give the same signals.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from simulator.labels import ambiguity
from slam.match import pose_error, prepare, register_clouds, relative, transform
from slamfd.core.errors import InputError
from slamfd.core.observability import NormalConfig, estimated_crb


@dataclass(frozen=True)
class RealLabelConfig:
    """Settings of the real-log label signals. Lengths in metres, angles in radians, speeds in m/s.

    Parameters
    ----------
    sigma_r : float, default 0.03
        Range noise of the scanner (a SICK LMS-style scanner: about 1 to 3 cm).
    normal_radius : float, default 2.0
        A return's neighbourhood is the returns within this distance (at most ``neighbours`` of them). It
        must span far beyond the range noise: on the simulated tunnel, normals from 0.5 m neighbourhoods
        are off by about a degree, and over a thousand returns that fakes observability along the walls
        (sigma_xy 0.02 m instead of unbounded); with 2 m the estimated bound agrees with the true one.
    neighbours : int, default 96
        At most this many nearest returns form the neighbourhood (itself included).
    min_neighbours : int, default 5
        A neighbourhood of fewer returns gives no normal.
    small_radius : float, default 0.3
        Where the neighbourhood within ``normal_radius`` is not a line (a pole, a corner, clutter), the
        returns within this distance (at least 3, at most 8) give the normal instead, if they are a line.
    normal_voxel : float, default 0.1
        Normals are estimated on the scan thinned to one return per cell of this size (every return takes
        its cell's normal): near the sensor returns are millimetres apart, and the nearest ``neighbours``
        would otherwise span less than the range noise and quantization can steer.
    link_max : float, default 0.6
        A neighbourhood only holds returns of the return's own surface: its connected component when
        returns closer than the detector's eq. 1 window (at most ``link_max``) are linked. Two walls of a
        narrow corridor are then never one neighbourhood.
    max_flatness : float, default 0.05
        A neighbourhood gives a normal only if its minor/major eigenvalue ratio is below this.
    map_distance : float, default 3.0
        The local map reaches back this far along the path (the car map of 5 frames at 10 m/s covers 4 m).
    map_frames : int, default 10
        ... and at most this many scans.
    max_speed : float, default 1.5
        The platform's maximum speed: with the time between scans, it sets the motion-prior window.
    min_window, max_window : float, default 0.5, 2.89
        Bounds of the window radius; the upper bound is the car's prior window (130 km/h at 12.5 Hz).
    period : float, default 0.2
        Time between scans where the log's timestamps are missing or not increasing, seconds.
    odom_noise : tuple of float, default (0.1, 0.05, 0.035)
        Perturbation of a prior that equals the reference: translation standard deviation
        ``a * travel + b`` per axis (a, b) and yaw standard deviation (rad, 2 degrees).
    seed : int, default 0
        Seed of that perturbation.
    match_downsampling, match_voxel, match_max_correspondence : float, default 0.1, 0.5, 0.5
        The reference matcher's downsampling voxel, Gaussian voxel size and correspondence cut-off for
        indoor scans (the car defaults of :mod:`slam.match` are 0.4, 2 and 1 m).
    """

    # the normals' settings default to NormalConfig's, their one home
    sigma_r: float = NormalConfig.sigma_r
    normal_radius: float = NormalConfig.normal_radius
    neighbours: int = NormalConfig.neighbours
    min_neighbours: int = NormalConfig.min_neighbours
    small_radius: float = NormalConfig.small_radius
    link_max: float = NormalConfig.link_max
    normal_voxel: float = NormalConfig.normal_voxel
    max_flatness: float = NormalConfig.max_flatness
    map_distance: float = 3.0
    map_frames: int = 10
    max_speed: float = 1.5
    min_window: float = 0.5
    max_window: float = 2.89
    period: float = 0.2
    odom_noise: tuple = (0.1, 0.05, 0.035)
    seed: int = 0
    match_downsampling: float = 0.1
    match_voxel: float = 0.5
    match_max_correspondence: float = 0.5

    def window(self, dt: float, travel: float) -> float:
        """Radius of the motion-prior window for a scan ``dt`` s and ``travel`` m after the previous one:
        ``max_speed * dt``, at least 1.25 times the travel (the truth lies inside with a margin), within
        ``[min_window, max_window]``."""
        w = max(self.max_speed * dt, 1.25 * travel, self.min_window)
        return float(min(w, max(self.max_window, 1.25 * travel)))

    def to_dict(self) -> dict:
        """The settings as a plain dict (tuples as lists), for YAML."""
        d = asdict(self)
        d["odom_noise"] = list(self.odom_noise)
        return d


def _same_poses(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.allclose(a, b, atol=1e-9))


def label_signals(
    scans, poses, odom, t=None, config: RealLabelConfig | None = None, origin=(0.0, 0.0), progress=None
) -> dict[str, np.ndarray]:
    """The three label signals of every frame of a real log.

    Parameters
    ----------
    scans : list of F arrays (N_k, 2), metres, each scan in its robot frame.
    poses : array (F, 3), the log's corrected poses (the reference), world frame.
    odom : array (F, 3), the odometry poses (their relative motion is the matcher's prior).
    t : array (F,), seconds, or None (then ``config.period`` apart).
    config : :class:`RealLabelConfig`.
    origin : (2,) the sensor centre in the robot frame, for incidence angles.
    progress : optional callable ``(k)`` told after each frame.

    Returns
    -------
    dict with ``crb_sigma_xy`` (F,), ``crb_sigma_yaw`` (F,), ``ambiguity`` (F,) and ``match_error`` (F, 2),
    float64; the first frame (no map) has NaN ``ambiguity`` and ``match_error``, as a NaN signal never fails
    the rule.
    """
    cfg = config or RealLabelConfig()
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    F = len(scans)
    if len(poses) != F or len(odom) != F:
        raise InputError(
            f"{F} scans need {F} poses and odometry poses, but there were {len(poses)} and {len(odom)}"
        )
    times = np.asarray(t, dtype=np.float64) if t is not None else np.arange(F) * cfg.period
    perturb = _same_poses(poses, odom)
    rng = np.random.default_rng(cfg.seed)
    out = {
        "crb_sigma_xy": np.full(F, np.nan),
        "crb_sigma_yaw": np.full(F, np.nan),
        "ambiguity": np.full(F, np.nan),
        "match_error": np.full((F, 2), np.nan),
    }
    clouds = [None] * F
    # travelled distance along the reference path, for the distance-bounded map
    steps = np.r_[0.0, np.hypot(*np.diff(poses[:, :2], axis=0).T)]
    path = np.cumsum(steps)
    for k in range(F):
        xy = np.asarray(scans[k], dtype=np.float64).reshape(-1, 2)
        out["crb_sigma_xy"][k], out["crb_sigma_yaw"][k] = estimated_crb(xy, origin, cfg)
        clouds[k] = prepare(xy, downsampling=cfg.match_downsampling)
        if k == 0:
            if progress:
                progress(k)
            continue
        first = k - 1
        while first > 0 and k - first < cfg.map_frames and path[k - 1] - path[first - 1] <= cfg.map_distance:
            first -= 1
        ref = poses[k - 1]
        map_xy = np.concatenate(
            [
                transform(relative(ref, poses[j]), np.asarray(scans[j], dtype=np.float64))
                for j in range(first, k)
            ]
        )
        true_delta = relative(ref, poses[k])
        prior = relative(odom[k - 1], odom[k])
        travel = float(math.hypot(true_delta[0], true_delta[1]))
        if perturb:
            a, b, s_yaw = cfg.odom_noise
            prior = prior + np.r_[rng.normal(0.0, a * travel + b, 2), rng.normal(0.0, s_yaw)]
        dt = times[k] - times[k - 1]
        if not np.isfinite(dt) or dt <= 0:
            dt = cfg.period
        out["ambiguity"][k] = ambiguity(xy, map_xy, true_delta, window=cfg.window(dt, travel))
        targets = [(clouds[j], relative(ref, poses[j])) for j in range(first, k)]
        est = register_clouds(clouds[k], targets, prior, cfg.match_voxel, cfg.match_max_correspondence)
        out["match_error"][k] = pose_error(true_delta, est)
        if progress:
            progress(k)
    return out
