"""Per-frame displacement errors, and trajectories in the TUM format.

The displacement of frame k is the pose of frame k in the pose of frame k - 1: ``d_k = P_{k-1}^-1 P_k``.
Its error is the displacement error of the estimate against the truth,

    E_k = (Q_{k-1}^-1 Q_k)^-1 (P_{k-1}^-1 P_k)

with P the estimated and Q the true poses: the translation error is ``|t(E_k)|`` (metres) and the rotation
error ``|yaw(E_k)|`` (radians). This is evo's relative pose error (RPE) with a delta of one frame, and the
test suite checks the two against each other on the same TUM files. Frame 0, and the first frame of each
sequence, have no displacement: their errors are NaN.

TUM format: one line a pose, ``timestamp tx ty tz qx qy qz qw`` (seconds, metres, unit quaternion);
planar poses have ``tz = qx = qy = 0``, ``qz = sin(yaw / 2)`` and ``qw = cos(yaw / 2)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slam.match import wrap
from slamfd.core.errors import InputError


def relative_rows(a, b) -> np.ndarray:
    """``relative(a[i], b[i])`` (:func:`slamfd.core.poses.relative`) of every row: (F, 3) from two (F, 3)
    pose arrays, with the same floating-point operations row by row (so the same bits), in one pass."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 3)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 3)
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    rot = np.empty((len(a), 2, 2))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1] = c, -s, s, c
    # relative() maps b's position by inverse_transform: (1, 2) @ (2, 2), one row at a time
    d = np.matmul(b[:, None, :2] - a[:, None, :2], rot)[:, 0]
    out = np.empty((len(a), 3))
    out[:, :2] = d
    out[:, 2] = wrap(b[:, 2] - a[:, 2])
    return out


def displacements(poses, first=None) -> np.ndarray:
    """Displacements (F, 3) of a trajectory (F, 3): row k is pose k in pose k - 1; NaN where ``first``.

    ``first`` : optional (F,) bool, True on the first frame of each sequence (frame 0 always is).
    """
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    first = _first(first, len(poses))
    out = np.full_like(poses, np.nan)
    k = np.flatnonzero(~first)
    out[k] = relative_rows(poses[k - 1], poses[k])
    return out


def _first(first, n: int) -> np.ndarray:
    f = np.zeros(n, dtype=bool) if first is None else np.asarray(first, dtype=bool).copy()
    if f.shape != (n,):
        raise InputError(f"first: need one entry a frame ({n}), but the shape was {f.shape}")
    if n:
        f[0] = True
    return f


def displacement_errors(estimated, true, first=None) -> np.ndarray:
    """Translation (m) and absolute rotation (rad) error (F, 2) of every frame's estimated displacement.

    Parameters
    ----------
    estimated, true : (F, 3) trajectories (x, y, yaw), same frame for both.
    first : optional (F,) bool, True on the first frame of each sequence; those rows are NaN.
    """
    est = np.asarray(estimated, dtype=np.float64).reshape(-1, 3)
    ref = np.asarray(true, dtype=np.float64).reshape(-1, 3)
    if est.shape != ref.shape:
        raise InputError(f"displacement errors: {len(est)} estimated poses but {len(ref)} true ones")
    first = _first(first, len(est))
    de, dt = displacements(est, first), displacements(ref, first)
    out = np.full((len(est), 2), np.nan)
    k = np.flatnonzero(~first)
    e = relative_rows(dt[k], de[k])
    out[k, 0] = np.hypot(e[:, 0], e[:, 1])
    out[k, 1] = np.abs(wrap(e[:, 2]))
    return out


def write_tum(path, t, poses) -> Path:
    """Write a planar trajectory in the TUM format.

    Parameters
    ----------
    path : output file.
    t : (F,) timestamps, seconds, strictly increasing.
    poses : (F, 3) poses (x, y, yaw), metres and radians.
    """
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if len(t) != len(poses):
        raise InputError(f"{path}: {len(t)} timestamps but {len(poses)} poses")
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise InputError(
            f"{path}: TUM timestamps must increase, but frame {k} has t = {t[k]} after {t[k - 1]}"
        )
    half = 0.5 * poses[:, 2]
    rows = np.c_[t, poses[:, :2], np.zeros((len(t), 3)), np.sin(half), np.cos(half)]
    path = Path(path)
    np.savetxt(path, rows, fmt="%.9f", delimiter=" ")
    return path


def read_tum(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a planar TUM trajectory: timestamps (F,) and poses (F, 3) (the yaw of each quaternion)."""
    rows = np.loadtxt(path, ndmin=2)
    if rows.shape[1] != 8:
        raise InputError(f"{path}: a TUM line has 8 numbers, but this file has {rows.shape[1]}")
    qx, qy, qz, qw = rows[:, 4:8].T
    yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return rows[:, 0], np.c_[rows[:, 1:3], wrap(yaw)]
