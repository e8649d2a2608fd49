"""Gating by direction (as X-ICP does): the scan where it constrains the pose, the odometry where it does not.

Rejecting a whole scan throws away what it knows: a corridor fixes the pose across the corridor and the
heading, and leaves only the position along it to the odometry. Per frame, the scan's displacement
estimate ``d_s`` (the backend's, frame k in frame k-1) and the odometry increment ``d_o`` are fused per
direction of (x, y, yaw):

1. the correction the scan makes to the odometry, in frame k: ``delta = d_o^-1 d_s`` (3,);
2. the scan's information ``I`` (3, 3) about the pose of frame k (the registration's Hessian, or the
   Fisher information of the scan, :func:`scan_information`), whitened by the odometry increment's
   covariance ``C = S S`` (:func:`odometry_covariance`): ``A = S I S``, unitless, with eigenvalues
   ``lambda_i`` and eigenvectors ``u_i``. ``lambda_i`` says how many times more the scan knows about the
   direction ``S u_i`` than the odometry does;
3. the kept correction ``W delta`` with ``W = S (sum_i w_i u_i u_i^T) S^-1``, and the fused displacement
   ``d_o (+) W delta``:

   - ``rule = "threshold"``: ``w_i = 1`` where ``lambda_i >= ratio``, else 0 (the scan's component where
     its eigenvalue clears the threshold, the odometry's otherwise);
   - ``rule = "weighted"``: ``w_i = lambda_i / (lambda_i + ratio)``: with ``ratio = 1`` this is the
     information-weighted fusion ``(I + C^-1)^-1 (I d_s + C^-1 d_o)`` to first order; a larger ``ratio``
     discounts the scan's information by that factor (a Fisher information is a bound the matcher does
     not reach).

   A direction also falls back to the odometry where the scan's component of the correction exceeds
   ``max_sigmas`` of the odometry's standard deviations there (the scan contradicts its prior: a wrong
   match, not a better estimate).

A fully constrained scan (every ``lambda_i`` above the threshold, the correction within the gate) gives
the scan's estimate unchanged;
an unconstrained one (``I = 0``) gives the odometry's. :func:`fuse_trajectory` applies it to a whole
run: the backend's per-frame displacements fused with the odometry and composed from the first pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from slamfd.core.errors import InputError
from slamfd.core.poses import compose, relative, wrap

from .backend import check_config

RULES: tuple[str, ...] = ("threshold", "weighted")


@dataclass(frozen=True)
class DirectionConfig:
    """Settings of the direction gate.

    Attributes
    ----------
    odom_noise : float, default 0.01
        Odometry translation error per metre travelled, per axis (the car platform's 1 %).
    odom_yaw_noise : float, default 0.001
        Odometry yaw error, radians per metre travelled.
    odom_turn_noise : float, default 0.0
        Odometry yaw error, radians per radian turned.
    min_sigma_xy : float, default 0.005
        Metres: the floor of the increment's translational sigma (a standing vehicle's odometry is not
        exact).
    min_sigma_yaw : float, default 0.0005
        Radians: the floor of its yaw sigma.
    ratio : float, default 10.0
        The threshold on the whitened eigenvalues (``rule = "threshold"``), or the discount of the scan's
        information (``rule = "weighted"``); see the module docstring.
    rule : {"threshold", "weighted"}, default "threshold"
    sigma_r : float, default 0.03
        Metres: the range noise of the scan in :func:`scan_information`.
    max_sigmas : float, default 3.0
        The consistency gate: a direction keeps the scan's component only where that component of the
        correction is at most this many of the odometry's standard deviations in that direction
        (``|u_i^T S^-1 delta| <= max_sigmas``); farther, the scan contradicts the odometry there and the
        odometry's is taken. ``inf``: no gate (the information alone decides).

    The defaults (ratio 10, 3 sigmas) were chosen on ``kitti01`` seeds 5-7 (the APE of the plain runs of
    both backends fused by direction, geometric mean over the six runs, among ratios 10, 100, 1000 and
    gates of 2, 3, 5 sigmas and none); seeds 0-4 are what ``docs/slam.md`` reports.
    """

    odom_noise: float = field(default=0.01, metadata={"min": 0.0})
    odom_yaw_noise: float = field(default=0.001, metadata={"min": 0.0})
    odom_turn_noise: float = field(default=0.0, metadata={"min": 0.0})
    min_sigma_xy: float = field(default=0.005, metadata={"min": 0.0, "strict": True})
    min_sigma_yaw: float = field(default=0.0005, metadata={"min": 0.0, "strict": True})
    ratio: float = field(default=10.0, metadata={"min": 0.0, "strict": True})
    rule: str = "threshold"
    sigma_r: float = field(default=0.03, metadata={"min": 0.0, "strict": True})
    max_sigmas: float = 3.0

    def __post_init__(self):
        check_config(self)
        ms = self.max_sigmas
        if not (isinstance(ms, (int, float)) and not isinstance(ms, bool) and ms > 0 and ms == ms):
            raise InputError(f"DirectionConfig.max_sigmas should be > 0 (or inf), but was {ms!r}")
        if self.rule not in RULES:
            raise InputError(
                f"DirectionConfig.rule should be one of {', '.join(RULES)}, but was {self.rule!r}"
            )


def odometry_covariance(odom_delta, config: DirectionConfig | None = None) -> np.ndarray:
    """The covariance (3, 3) of an odometry increment ``odom_delta`` (3,): diagonal, ``(s_xy^2, s_xy^2,
    s_yaw^2)`` with ``s_xy = odom_noise * d`` and ``s_yaw = odom_yaw_noise * d + odom_turn_noise * |dyaw|``
    (``d`` the distance, metres), each at least its floor. Units m^2 and rad^2, frame of the increment."""
    c = config or DirectionConfig()
    d = math.hypot(float(odom_delta[0]), float(odom_delta[1]))
    sxy = max(c.odom_noise * d, c.min_sigma_xy)
    syaw = max(c.odom_yaw_noise * d + c.odom_turn_noise * abs(float(odom_delta[2])), c.min_sigma_yaw)
    return np.diag([sxy**2, sxy**2, syaw**2])


def direction_weights(
    info, odom_cov, ratio: float, rule: str = "threshold", correction=None, max_sigmas: float = math.inf
) -> tuple[np.ndarray, np.ndarray]:
    """The correction filter ``W`` (3, 3) and the whitened eigenvalues (3,) ascending (module docstring).

    Parameters
    ----------
    info : (3, 3) the scan's information about the pose (x, y, yaw): 1/m^2, 1/(m rad), 1/rad^2.
    odom_cov : (3, 3) the odometry increment's covariance, symmetric positive definite.
    ratio, rule, max_sigmas : see :class:`DirectionConfig`.
    correction : (3,) the scan's correction ``delta`` to the odometry, needed with a finite
        ``max_sigmas`` (a direction whose component exceeds it gets weight 0).
    """
    if rule not in RULES:
        raise InputError(f"direction gate: rule should be one of {', '.join(RULES)}, but was {rule!r}")
    info = np.asarray(info, dtype=np.float64).reshape(3, 3)
    cov = np.asarray(odom_cov, dtype=np.float64).reshape(3, 3)
    if not np.all(np.isfinite(info)):
        return np.zeros((3, 3)), np.zeros(3)
    c_lam, c_vec = np.linalg.eigh(0.5 * (cov + cov.T))
    if c_lam[0] <= 0.0:
        raise InputError(f"direction gate: the odometry covariance must be positive definite ({c_lam[0]:g})")
    S = (c_vec * np.sqrt(c_lam)) @ c_vec.T
    S_inv = (c_vec / np.sqrt(c_lam)) @ c_vec.T
    lam, u = np.linalg.eigh(S @ (0.5 * (info + info.T)) @ S)
    lam = np.maximum(lam, 0.0)
    w = (lam >= ratio).astype(np.float64) if rule == "threshold" else lam / (lam + ratio)
    if correction is not None and math.isfinite(max_sigmas):
        e = u.T @ (S_inv @ np.asarray(correction, dtype=np.float64).reshape(3))
        w = np.where(np.abs(e) <= max_sigmas, w, 0.0)
    return S @ ((u * w) @ u.T) @ S_inv, lam


def fuse(
    scan_delta, odom_delta, info, odom_cov, ratio: float, rule: str = "threshold", max_sigmas=math.inf
) -> np.ndarray:
    """The fused displacement (3,) of one frame (frame k in frame k-1, metres and radians).

    Parameters
    ----------
    scan_delta : (3,) the scan matcher's displacement estimate.
    odom_delta : (3,) the odometry increment.
    info : (3, 3) the scan's information about the pose of frame k, in frame k (order x, y, yaw).
    odom_cov : (3, 3) the odometry increment's covariance (:func:`odometry_covariance`).
    ratio, rule, max_sigmas : see :class:`DirectionConfig`.

    Examples
    --------
    A corridor along x: the scan knows y and yaw, not x; x comes from the odometry.

    >>> info = np.diag([0.0, 1e8, 1e8]); cov = np.diag([1e-4, 1e-4, 1e-6])
    >>> np.round(fuse([1.3, 0.02, 0.01], [1.0, 0.0, 0.0], info, cov, ratio=100.0), 6).tolist()
    [1.0, 0.02, 0.01]
    """
    d_o = np.asarray(odom_delta, dtype=np.float64).reshape(3)
    delta = relative(d_o, np.asarray(scan_delta, dtype=np.float64).reshape(3))
    delta[2] = wrap(delta[2])
    W, _ = direction_weights(info, odom_cov, ratio, rule, delta, max_sigmas)
    return compose(d_o, W @ delta)


def scan_information(xy, config: DirectionConfig | None = None, origin=(0.0, 0.0)) -> np.ndarray:
    """The Fisher information (3, 3) of a scan about its pose, from normals estimated on the scan.

    As :func:`slamfd.core.observability.estimated_crb` builds it: the information of
    :func:`slamfd.core.observability.fisher_information` with the estimated normals, less each return's
    expected share of the normals' error (information along the surface that the surface does not give).

    Parameters
    ----------
    xy : (N, 2) metres, the scan in its vehicle frame.
    config : :class:`DirectionConfig` (its ``sigma_r``).
    origin : (2,) the sensor centre in that frame, for the incidence angles.

    Returns
    -------
    (3, 3) in the order (x, y, yaw), units 1/m^2, 1/(m rad), 1/rad^2; zero for a scan without a normal.
    """
    from slamfd.core.observability import MAX_INCIDENCE_DEG, estimate_normals, fisher_information

    c = config or DirectionConfig()
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    normal, beta, var = estimate_normals(xy, origin)
    ok = np.isfinite(beta)
    if not ok.any():
        return np.zeros((3, 3))
    p, n, var = xy[ok], normal[ok], var[ok]
    info = fisher_information(p, n, beta[ok], sigma_r=c.sigma_r)
    t = np.c_[-n[:, 1], n[:, 0]]
    w = 1.0 / (c.sigma_r**2 * np.cos(np.minimum(beta[ok], np.deg2rad(MAX_INCIDENCE_DEG))) ** 2)
    K = np.c_[t, p[:, 0] * t[:, 1] - p[:, 1] * t[:, 0]]
    return info - (K * (w * var)[:, None]).T @ K


def fuse_trajectory(poses, odom, first, infos, config: DirectionConfig | None = None, where=None):
    """A run's trajectory gated by direction: its per-frame displacements fused with the odometry's.

    Parameters
    ----------
    poses : (F, 3) the backend's estimated poses (world frame), sequences concatenated.
    odom : (F, 3) the odometry poses (only their increments are used).
    first : (F,) bool, True on the first frame of each sequence (its pose is kept: the anchor).
    infos : (F, 3, 3) each frame's scan information (:func:`scan_information`), in its own frame.
    config : :class:`DirectionConfig`.
    where : optional (F,) bool, the frames to fuse; the others keep the backend's displacement
        (default: every frame).

    Returns
    -------
    fused : (F, 3) poses, each sequence starting at the backend's first pose.
    from_scan : (F,) float, the directions of each frame taken from the scan, the trace of its ``W``
        (``rule = "threshold"``: a count 0-3; ``"weighted"``: the sum of the weights); 3 where the frame
        was not fused, NaN on first frames.
    """
    c = config or DirectionConfig()
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    first = np.asarray(first, dtype=bool).reshape(-1)
    F = len(poses)
    infos = np.asarray(infos, dtype=np.float64).reshape(-1, 3, 3)
    if not (len(odom) == len(first) == len(infos) == F):
        raise InputError(
            f"direction gate: {F} poses, {len(odom)} odometry poses, {len(first)} first flags and "
            f"{len(infos)} information matrices (one each a frame)"
        )
    where = np.ones(F, dtype=bool) if where is None else np.asarray(where, dtype=bool).reshape(-1)
    if len(where) != F:
        raise InputError(f"direction gate: {F} frames but {len(where)} entries in the fused-frame mask")
    out = poses.copy()
    from_scan = np.full(F, 3.0)
    for k in range(F):
        if first[k] or k == 0:
            from_scan[k] = np.nan
            continue
        d_s = relative(poses[k - 1], poses[k])
        if where[k]:
            d_o = relative(odom[k - 1], odom[k])
            delta = relative(d_o, d_s)
            delta[2] = wrap(delta[2])
            W_, _ = direction_weights(
                infos[k], odometry_covariance(d_o, c), c.ratio, c.rule, delta, c.max_sigmas
            )
            d_s = compose(d_o, W_ @ delta)
            from_scan[k] = float(np.trace(W_))
        out[k] = compose(out[k - 1], d_s)
    return out, from_scan
