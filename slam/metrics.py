"""Table IV and what goes past it: the keep rule, aberrant counts, precision and recall, the kept-vs-aberrant
curve, and the absolute trajectory error.

1. **Aberrant estimate** at tolerance tau: a frame whose displacement translation error exceeds tau
   (the paper's Table IV counts translation only; tolerances :data:`TOLERANCES_CM`). Frames without a
   displacement (the first of each sequence) are never aberrant and never counted.
2. **Keep rule** (the paper's SLAM+FD): frame k is kept when the detector calls frame k favorable *and*
   frame k - 1 favorable too, so that both scans of the displacement are trusted. The first frame of a
   sequence is never kept (it has no displacement).
3. **Table IV row**: ``slam`` aberrant frames among all ``total`` displacements; ``slam_fd`` aberrant frames
   among the ``kept`` ones.
4. **Precision and recall** of the detector against aberrance: a frame the keep rule drops is a
   detection; precision = aberrant dropped / dropped, recall = aberrant dropped / aberrant.
5. **Kept-vs-aberrant curve**: favorable means ``score <= threshold``; as the threshold moves over every
   distinct score, the keep rule gives the kept frames and the aberrant frames among them.
6. **APE**: evo's absolute pose error, translation part, RMSE in metres, with no alignment: every
   trajectory starts at the true first pose, so drift is what it measures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slamfd.core.errors import InputError

#: Table IV's tolerances, centimetres (the paper's columns).
TOLERANCES_CM: tuple[int, ...] = (5, 10, 15, 20, 30, 40, 50, 65, 80)
#: The columns of ``table4.csv`` (their one home).
TABLE4_COLUMNS: tuple[str, ...] = ("backend", "tolerance_cm", "slam", "slam_fd", "kept", "total")
#: The tolerance the targets are stated at, centimetres.
HEADLINE_CM = 15
FAVORABLE, FAILURE = 1, -1


def keep_rule(decision, first=None) -> np.ndarray:
    """The paper's keep rule: (F,) bool, True where frame k and frame k - 1 are both favorable (+1).

    Parameters
    ----------
    decision : (F,) +1 favorable / -1 failure.
    first : optional (F,) bool, True on the first frame of each sequence (frame 0 always is): never kept.
    """
    d = np.asarray(decision).reshape(-1)
    bad = ~np.isin(d, (FAVORABLE, FAILURE))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"keep rule: decisions must be +1 or -1, but frame {k} has {d[k].item()!r}")
    fav = d == FAVORABLE
    keep = np.zeros(len(d), dtype=bool)
    keep[1:] = fav[1:] & fav[:-1]
    if first is not None:
        first = np.asarray(first, dtype=bool)
        if first.shape != keep.shape:
            raise InputError(f"keep rule: first has shape {first.shape}, decisions {keep.shape}")
        keep &= ~first
    return keep


def aberrant(errors, tolerance_m: float) -> np.ndarray:
    """(F,) bool: the frames whose translation error (column 0 of ``errors`` (F, 2)) exceeds the tolerance."""
    e = np.asarray(errors, dtype=np.float64).reshape(-1, 2)[:, 0]
    return np.isfinite(e) & (e > tolerance_m)


@dataclass(frozen=True)
class Table4Row:
    """One backend at one tolerance: aberrant counts for SLAM alone and for SLAM+FD, and frame counts."""

    backend: str
    tolerance_cm: int
    slam: int
    slam_fd: int
    kept: int
    total: int

    def as_list(self) -> list:
        """The row's values in the order of :data:`TABLE4_COLUMNS`."""
        return [getattr(self, c) for c in TABLE4_COLUMNS]


def table4(backend: str, errors, keep, tolerances_cm=TOLERANCES_CM) -> list[Table4Row]:
    """Table IV rows of one backend: its per-frame errors (F, 2) and the keep mask (F,)."""
    errors = np.asarray(errors, dtype=np.float64).reshape(-1, 2)
    keep = np.asarray(keep, dtype=bool)
    if keep.shape != (len(errors),):
        raise InputError(f"table4: {len(errors)} frames of errors but a keep mask of shape {keep.shape}")
    valid = np.isfinite(errors[:, 0])
    rows = []
    for tol in tolerances_cm:
        ab = aberrant(errors, tol / 100.0)
        rows.append(
            Table4Row(
                backend,
                int(tol),
                int(ab.sum()),
                int((ab & keep).sum()),
                int((keep & valid).sum()),
                int(valid.sum()),
            )
        )
    return rows


def precision_recall(errors, keep, tolerances_cm=TOLERANCES_CM) -> list[dict]:
    """Per tolerance: the detector's precision and recall of aberrance (dropped frames are detections).

    Returns a list of dicts ``tolerance_cm, aberrant, dropped, true_detections, precision, recall`` (NaN
    precision when nothing is dropped, NaN recall when nothing is aberrant).
    """
    errors = np.asarray(errors, dtype=np.float64).reshape(-1, 2)
    valid = np.isfinite(errors[:, 0])
    dropped = valid & ~np.asarray(keep, dtype=bool)
    out = []
    for tol in tolerances_cm:
        ab = aberrant(errors, tol / 100.0)
        tp = int((ab & dropped).sum())
        out.append(
            {
                "tolerance_cm": int(tol),
                "aberrant": int(ab.sum()),
                "dropped": int(dropped.sum()),
                "true_detections": tp,
                "precision": tp / dropped.sum() if dropped.any() else float("nan"),
                "recall": tp / ab.sum() if ab.any() else float("nan"),
            }
        )
    return out


def kept_curve(errors, score, first=None, tolerance_cm: float = HEADLINE_CM):
    """Aberrant estimates kept against frames kept, as the score threshold moves.

    Parameters
    ----------
    errors : (F, 2) per-frame errors.
    score : (F,) failure scores (higher: more likely a failure); a frame is favorable when
        ``score <= threshold``.
    first : optional (F,) bool, first frames of sequences.
    tolerance_cm : the aberrance tolerance.

    Returns
    -------
    thresholds, kept, aberrant_kept : arrays (T,) over every distinct score (ascending), plus one
    threshold below them all (nothing kept).
    """
    score = np.asarray(score, dtype=np.float64).reshape(-1)
    errors = np.asarray(errors, dtype=np.float64).reshape(-1, 2)
    if len(score) != len(errors):
        raise InputError(f"kept curve: {len(errors)} frames of errors but {len(score)} scores")
    ab = aberrant(errors, tolerance_cm / 100.0)
    valid = np.isfinite(errors[:, 0])
    # a frame is kept once the threshold reaches the larger score of it and its predecessor
    need = np.full(len(score), np.inf)
    need[1:] = np.maximum(score[1:], score[:-1])
    first_mask = np.zeros(len(score), dtype=bool) if first is None else np.asarray(first, dtype=bool)
    need[first_mask | ~valid] = np.inf
    if len(score):
        need[0] = np.inf
    levels = np.unique(score)
    thresholds = np.r_[levels[0] - 1.0, levels] if len(levels) else np.zeros(1)
    order = np.sort(need)
    order_ab = np.sort(need[ab])
    kept = np.searchsorted(order, thresholds, side="right")
    aberrant_kept = np.searchsorted(order_ab, thresholds, side="right")
    return thresholds, kept.astype(np.int64), aberrant_kept.astype(np.int64)


def ape_rmse(t, estimated, true) -> float:
    """evo's APE (translation part, RMSE, metres, no alignment) of a planar trajectory against the truth.

    ``t`` (F,) seconds; ``estimated`` and ``true`` (F, 3) planar poses in the same world frame.
    """
    from evo.core import metrics

    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((evo_trajectory(t, true), evo_trajectory(t, estimated)))
    return float(ape.get_statistic(metrics.StatisticsType.rmse))


def evo_trajectory(t, poses):
    """A planar trajectory (F, 3) with timestamps (F,) as an ``evo.core.trajectory.PoseTrajectory3D``."""
    from evo.core.trajectory import PoseTrajectory3D

    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    half = 0.5 * poses[:, 2]
    xyz = np.c_[poses[:, :2], np.zeros(len(poses))]
    wxyz = np.c_[np.cos(half), np.zeros((len(poses), 2)), np.sin(half)]
    return PoseTrajectory3D(
        positions_xyz=xyz, orientations_quat_wxyz=wxyz, timestamps=np.asarray(t, dtype=np.float64)
    )
