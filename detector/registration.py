"""Registration descriptors: how well-posed is the registration the SLAM is about to solve?

The paper's descriptors and the physics descriptors read one scan. A scan matcher fails, though, on the
registration of a scan against what came before it, from the odometry's guess; on real logs most failures
are of that kind. These six descriptors read the scan, the previous scan of its sequence and the odometry
increment between them (all of which a SLAM has before it matches), and nothing of the truth. small-gicp
(VGICP, 0.5 m Gaussian voxels, 1 m correspondences) registers the scan onto the previous one from the
odometry prior, and again from four perturbed priors (0.3 m along x, along y, and 5 degrees either way):

=====================  =================================================================================
``reg_lambda_xy``      log10 of the smallest eigenvalue of the translational block of the Hessian that
                       small-gicp reports at the solution from the prior, per inlier
``reg_lambda_yaw``     log10 of the yaw entry of that Hessian, per inlier
``reg_condition``      log10 of the condition number of its translational block
``reg_inliers``        the share of the scan's points with a correspondence at the solution
``reg_spread_xy``      log10 (1e-4 + the largest distance, m) between the solution from the prior and the
                       solutions from the perturbed priors: a narrow basin of convergence
``reg_spread_yaw``     log10 (1e-5 + the largest yaw difference, rad) between those solutions
=====================  =================================================================================

small-gicp regularizes every voxel's covariance towards a plane, so its Hessian is far more even than a
point-to-line one: the degeneracy of a corridor shows in the spread of the solutions (measured: 0.29 m
between two straight walls, 0.013 m in a closed room) more than in the eigenvalues. Both kinds are kept:
on the real logs the Hessian's smallest eigenvalue alone ranked the failures best of the six.

The first frame of a sequence has no previous scan: it is registered onto itself from the identity (the
descriptors of a perfect overlap). A scan with too few points for small-gicp gets the values of a fully
degenerate registration (no information, no inliers, the widest spread).
"""

from __future__ import annotations

import math

import numpy as np

from slam.match import matrix, planar, prepare, relative, wrap
from slamfd.core.errors import InputError

#: Column names of the registration descriptors, in order (their one home).
REGISTRATION_NAMES: tuple[str, ...] = (
    "reg_lambda_xy",
    "reg_lambda_yaw",
    "reg_condition",
    "reg_inliers",
    "reg_spread_xy",
    "reg_spread_yaw",
)
#: Perturbations of the odometry prior (x m, y m, yaw rad) for the spread of the solutions.
PERTURBATIONS = (
    (0.3, 0.0, 0.0),
    (0.0, 0.3, 0.0),
    (0.0, 0.0, math.radians(5.0)),
    (0.0, 0.0, -math.radians(5.0)),
)
#: The descriptors of a registration with nothing to register.
DEGENERATE = np.array([-9.0, -9.0, 9.0, 0.0, 1.0, 1.0])
_TINY = 1e-9


def _align(source, target, prior):
    import small_gicp

    voxels = small_gicp.GaussianVoxelMap(0.5)
    voxels.insert(target)
    return small_gicp.align(
        voxels,
        source,
        init_T_target_source=matrix(prior),
        max_correspondence_distance=1.0,
        max_iterations=30,
    )


def pair_descriptors(source, target, prior) -> np.ndarray:
    """The six descriptors (6,) of registering the prepared cloud ``source`` onto ``target`` (both from
    :func:`slam.match.prepare`, or None) from ``prior`` (3,), the odometry's guess of the source's pose
    in the target's frame."""
    if source is None or target is None:
        return DEGENERATE.copy()
    prior = np.asarray(prior, dtype=np.float64)
    first = _align(source, target, prior)
    poses = [planar(first.T_target_source)]
    poses += [planar(_align(source, target, prior + np.asarray(d)).T_target_source) for d in PERTURBATIONS]
    P = np.asarray(poses)
    # the Hessian's order is (rx, ry, rz, tx, ty, tz): keep yaw, x, y
    H = np.asarray(first.H, dtype=np.float64)[np.ix_([2, 3, 4], [2, 3, 4])]
    n = max(int(first.num_inliers), 1)
    if not np.all(np.isfinite(H)):
        return DEGENERATE.copy()
    ev = np.linalg.eigvalsh(H[1:, 1:])
    spread_xy = float(np.max(np.hypot(P[:, 0] - P[0, 0], P[:, 1] - P[0, 1])))
    spread_yaw = float(np.max(np.abs(wrap(P[:, 2] - P[0, 2]))))
    return np.array(
        [
            math.log10(max(ev[0], _TINY) / n),
            math.log10(max(H[0, 0], _TINY) / n),
            math.log10(max(ev[1], _TINY) / max(ev[0], _TINY)),
            first.num_inliers / max(source.size(), 1),
            math.log10(1e-4 + spread_xy),
            math.log10(1e-5 + spread_yaw),
        ]
    )


def registration_descriptors(scans, odom, sequence=None, progress=None) -> np.ndarray:
    """The registration descriptors (F, 6) of F scans in order.

    Parameters
    ----------
    scans : F arrays (N_k, 2), metres, each scan in its vehicle frame.
    odom : array (F, 3), the odometry poses: the prior of scan k is ``relative(odom[k-1], odom[k])``.
    sequence : array (F,), the sequence of every frame (a scan is never registered onto another sequence's);
        default one sequence.
    progress : optional callable told after each frame.
    """
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    F = len(scans)
    if len(odom) != F:
        raise InputError(f"{F} scans need {F} odometry poses, but there were {len(odom)}")
    seq = np.zeros(F, dtype=np.int64) if sequence is None else np.asarray(sequence).reshape(F)
    out = np.empty((F, len(REGISTRATION_NAMES)))
    prev = None
    for k in range(F):
        cloud = prepare(np.asarray(scans[k], dtype=np.float64).reshape(-1, 2), downsampling=0.1)
        if k == 0 or seq[k] != seq[k - 1]:
            out[k] = pair_descriptors(cloud, cloud, np.zeros(3))
        else:
            out[k] = pair_descriptors(cloud, prev, relative(odom[k - 1], odom[k]))
        prev = cloud
        if progress is not None:
            progress(k)
    return out
