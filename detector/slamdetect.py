"""A failure detector for one SLAM backend, in two modes (issue 16 item 3).

Both modes score every frame of a sequence with the probability that the backend's displacement estimate
of that frame is aberrant, learned from the backend's aberrance (the ``aberrance/<backend>`` label rule,
:class:`slamfd.core.labelrule.LabelRule`, translation above ``tolerance`` metres, snap-back frames
favorable by default, aberrant with ``snap_back="aberrant"``: see :func:`aberrance_labels`) on simulated
sequences:

``scan``
    What a SLAM has before it matches: the scan, the previous scans and the odometry increment. Per
    frame the registration descriptors (:mod:`detector.registration`: the scan registered onto the
    previous one from the odometry prior), the odometry increment's length and turn, and the scan's
    point count (log10); optionally the physics descriptors (:mod:`detector.physics`; off by default,
    they cost some 50-800 ms a frame against the registration's 15-70); then a **causal window**
    (:func:`causal_window`): the rolling max and mean of those columns over the last ``window`` frames of
    the sequence, the frame itself included and no later frame.
``backend``
    The scan columns and the backend's own record of its registration (:data:`slam.backend.DIAGNOSTIC_NAMES`:
    its cost per inlier, inlier share, Hessian at the solution, disagreement with the odometry's
    prediction; logs of the positive ones), with their causal window too.

Either mode learns from one run's labels (a 0/1 target, one draw of the noise), or from the world's
**aberrance probability** (:func:`aberrance_probability`: the share of K runs over the same world, with
independent sensor and odometry noise, that are aberrant at the frame): a soft target in [0, 1], fitted by
the log loss of :func:`soft_target_rows` (each frame once as aberrant with weight p and once as favorable
with weight 1 - p).

A frame is flagged when its score exceeds a threshold **calibrated on other sequences** than those
tested (:func:`calibrate`): the largest threshold whose keep rule (:func:`slam.metrics.keep_rule`) keeps
at most a target share of the aberrant estimates there.

Frames are read as :class:`detector.experiments.slameval.Sequence` records (scans, odometry, truth); the
odometry can be replaced with a logged robot's kind of error (:func:`intel_like_odometry`) to test a mode
away from the simulator's white odometry noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slamfd.core.errors import InputError

#: Modes, in report order.
MODES: tuple[str, ...] = ("scan", "backend")
#: Frames of the causal window (the frame itself and the ``WINDOW - 1`` before it).
WINDOW = 5
#: Metres: the aberrance tolerance the detector learns (Table IV's headline, 15 cm).
TOLERANCE = 0.15
#: How a snap-back frame (its displacement undoes the previous frame's aberrant one) can be labeled; the
#: first is the default, the ``aberrance/<backend>`` label rule's (docs/labels.md).
SNAP_BACK: tuple[str, ...] = ("favorable", "aberrant")
#: Per-frame scan columns before the window (the registration and physics descriptors are appended by name).
ODOMETRY_NAMES: tuple[str, ...] = ("odom_step", "odom_turn", "log_points")


def causal_window(X, first, window: int = WINDOW) -> np.ndarray:
    """Rolling max and mean of every column over the last ``window`` frames, never a later one.

    Parameters
    ----------
    X : (F, D) float, per-frame columns in frame order (NaN ignored; a window of NaN only gives NaN).
    first : (F,) bool, True on the first frame of each sequence: a window never reaches into the sequence
        before.
    window : int >= 1.

    Returns
    -------
    (F, 2 D): ``[max over frames k - window + 1 .. k, mean over the same frames]`` of each column.
    """
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise InputError(f"causal window: X must be (F, D), but has shape {X.shape}")
    first = np.asarray(first, dtype=bool).reshape(-1)
    if len(first) != len(X):
        raise InputError(f"causal window: {len(X)} frames but {len(first)} first flags")
    if window < 1:
        raise InputError(f"causal window: window must be >= 1, but was {window}")
    F, D = X.shape
    seq_start = np.maximum.accumulate(np.where(first | (np.arange(F) == 0), np.arange(F), 0))
    lo = np.maximum(np.arange(F) - window + 1, seq_start)
    out = np.full((F, 2 * D), np.nan)
    for k in range(F):
        w = X[lo[k] : k + 1]
        ok = np.isfinite(w)
        if not ok.any():
            continue
        with np.errstate(invalid="ignore"):
            out[k, :D] = np.where(ok.any(0), np.nanmax(np.where(ok, w, -np.inf), axis=0), np.nan)
            out[k, D:] = np.where(
                ok.any(0), np.nansum(np.where(ok, w, 0.0), axis=0) / ok.sum(0).clip(1), np.nan
            )
    return out


def window_names(names, window: int = WINDOW) -> list[str]:
    """Column names of :func:`causal_window` of columns ``names``."""
    return [f"{n}_max{window}" for n in names] + [f"{n}_mean{window}" for n in names]


def scan_columns(frames, odom=None, physics: bool = False) -> tuple[np.ndarray, list[str]]:
    """The per-frame scan columns (F, 3 + 6 [+ 3]) of ``frames`` (a slam-eval Sequence), before the window.

    ``odom`` : optional (F, 3) odometry poses replacing ``frames.odom`` (the registration prior and the
    increment read it). ``physics`` : append the three physics descriptors.
    """
    from slam.backend import odometry_increments

    from .physics import PHYSICS_NAMES, PhysicsDescriptors
    from .registration import REGISTRATION_NAMES, registration_descriptors

    odom = frames.odom if odom is None else np.asarray(odom, dtype=np.float64)
    seq = np.cumsum(frames.first)
    inc = odometry_increments(odom)
    inc[frames.first] = 0.0
    base = np.c_[
        np.hypot(inc[:, 0], inc[:, 1]),
        np.abs(inc[:, 2]),
        np.log10(1.0 + np.array([len(s) for s in frames.scans], dtype=np.float64)),
    ]
    reg = registration_descriptors(frames.scans, odom, seq)
    if not physics:
        return np.c_[base, reg], [*ODOMETRY_NAMES, *REGISTRATION_NAMES]
    phys = PhysicsDescriptors().transform(list(frames.scans), [(0.0, 0.0)] * len(frames.scans))
    return np.c_[base, reg, phys], [*ODOMETRY_NAMES, *REGISTRATION_NAMES, *PHYSICS_NAMES]


def backend_columns(diagnostics) -> tuple[np.ndarray, list[str]]:
    """The per-frame backend columns (F, 6) from a run's diagnostics (F, 6)
    (:data:`slam.backend.DIAGNOSTIC_NAMES`): log10 of the cost, the Hessian entries and the disagreement
    (with floors), the inlier share as is."""
    from slam.backend import DIAGNOSTIC_NAMES

    d = np.asarray(diagnostics, dtype=np.float64).reshape(-1, len(DIAGNOSTIC_NAMES))
    floors = {"residual": 1e-6, "hessian_xy": 1e-9, "hessian_yaw": 1e-9, "odom_translation": 1e-4,
              "odom_rotation": 1e-5}  # fmt: skip
    out = np.empty_like(d)
    for i, n in enumerate(DIAGNOSTIC_NAMES):
        out[:, i] = d[:, i] if n == "inliers" else np.log10(floors[n] + np.clip(d[:, i], 0.0, None))
    return out, [f"bk_{n}" for n in DIAGNOSTIC_NAMES]


def mode_matrix(mode: str, scan_cols, diagnostics, first, window: int = WINDOW) -> np.ndarray:
    """The feature matrix of ``mode`` (:data:`MODES`): per-frame columns and their causal window."""
    if mode not in MODES:
        raise InputError(f"unknown detector mode {mode!r}; modes: {', '.join(MODES)}")
    X = np.asarray(scan_cols, dtype=np.float64)
    if mode == "backend":
        X = np.c_[X, backend_columns(diagnostics)[0]]
    return np.c_[X, causal_window(X, first, window)]


def aberrance_columns(est, true, first) -> np.ndarray:
    """A run's aberrance (F, 4) as the factory stores it (:mod:`simulator.aberrance`: the one-frame and
    the two-frame displacement errors, translation m and rotation rad), per sequence; NaN where a frame
    has no frame (or two) before in its sequence."""
    from slam import displacement_errors
    from slamfd.core.poses import relative, wrap

    est = np.asarray(est, dtype=np.float64)
    true = np.asarray(true, dtype=np.float64)
    first = np.asarray(first, dtype=bool)
    out = np.full((len(est), 4), np.nan)
    out[:, :2] = displacement_errors(est, true, first)
    second = np.r_[True, True, first[2:] | first[1:-1]][: len(est)]
    for k in np.flatnonzero(~second):
        e = relative(relative(true[k - 2], true[k]), relative(est[k - 2], est[k]))
        out[k, 2:] = (np.hypot(e[0], e[1]), abs(float(wrap(e[2]))))
    return out


def aberrance_labels(
    aberrance, backend: str, tolerance: float = TOLERANCE, snap_back: str = "favorable"
) -> np.ndarray:
    """Labels (F,) +1 aberrant / 0 favorable from aberrance columns (F, 4), by the named label rule
    ``aberrance/<backend>`` (translation above ``tolerance`` metres; rotation not bounded, as in Table IV).

    ``snap_back`` (:data:`SNAP_BACK`) says how a snap-back frame is labeled, the frame whose displacement
    brings back an earlier aberrant estimate (its own error large, its two-frame error small):
    ``favorable`` (the default, the label rule's: a frame fails only when its own and its two-frame errors
    both exceed the tolerance) or ``aberrant`` (the frame's own error alone, the count of Table IV and of
    :func:`aberrant`, so the label is the metric the keep target is judged by).
    """
    from slamfd.core.labelrule import LabelRule

    if snap_back not in SNAP_BACK:
        raise InputError(f"snap-back frames: {snap_back!r} is not one of {', '.join(SNAP_BACK)}")
    a = np.asarray(aberrance, dtype=np.float64)
    if snap_back == "aberrant":  # the own error in place of the two-frame one: the rule reads it alone
        a = a.copy()
        a[..., 2:] = a[..., :2]
    rule = LabelRule(reading=f"aberrance/{backend}", match_translation=tolerance, match_rotation_deg=180.0)
    fail = rule.failures({f"aberrance/{backend}": a})["aberrance"]
    return np.asarray(fail, dtype=np.int64)


def aberrance_probability(
    aberrances, backend: str, tolerance: float = TOLERANCE, snap_back: str = "favorable"
) -> np.ndarray:
    """The per-frame aberrance probability (F,) over K runs of one world: the share of runs whose
    ``aberrance/<backend>`` label (:func:`aberrance_labels`, with ``tolerance`` and ``snap_back``) is
    aberrant at the frame.

    Parameters
    ----------
    aberrances : (K, F, 4) aberrance columns of K runs (:func:`aberrance_columns`), K >= 1, the same
        frames (same world and route, independent noise).
    """
    A = np.asarray(aberrances, dtype=np.float64)
    if A.ndim != 3 or A.shape[2] != 4 or len(A) < 1:
        raise InputError(f"aberrance probability: expected (K, F, 4) columns of K >= 1 runs, got {A.shape}")
    return np.mean([aberrance_labels(a, backend, tolerance, snap_back) for a in A], axis=0)


def soft_target_rows(X, p) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Rows that fit a classifier to the probabilities ``p`` by weighted log loss.

    A frame with p in {0, 1} is one row labeled p (weight 1); a frame with 0 < p < 1 is two rows, labeled
    1 with weight p and 0 with weight 1 - p. The weighted log loss of the rows is then the cross-entropy
    of the scores against p. Weights are None when every p is 0 or 1, so 0/1 probabilities fit exactly as
    hard labels do.

    Parameters
    ----------
    X : (F, D) features. p : (F,) probabilities in [0, 1].

    Returns
    -------
    X (R, D), y (R,) int 0/1, weights (R,) or None; R = F + (frames with 0 < p < 1).
    """
    X = np.asarray(X, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64).reshape(-1)
    if len(p) != len(X):
        raise InputError(f"soft target: {len(X)} frames but {len(p)} probabilities")
    if not np.all((p >= 0.0) & (p <= 1.0)):
        raise InputError("soft target: probabilities must lie in [0, 1] (and not be NaN)")
    mid = (p > 0.0) & (p < 1.0)
    if not mid.any():
        return X, p.astype(np.int64), None
    X2 = np.vstack([X, X[mid]])
    y2 = np.r_[(p > 0.0).astype(np.int64), np.zeros(int(mid.sum()), np.int64)]
    w2 = np.r_[np.where(mid, p, 1.0), 1.0 - p[mid]]
    return X2, y2, w2


def aberrant(errors, tolerance: float = TOLERANCE) -> np.ndarray:
    """(F,) bool: Table IV's aberrant frames, translation error (``errors`` column 0) above ``tolerance``."""
    e = np.asarray(errors, dtype=np.float64)
    e = e[:, 0] if e.ndim == 2 else e
    return np.nan_to_num(e) > tolerance


def kept_shares(score, threshold: float, errors, first, tolerance: float = TOLERANCE) -> tuple[float, float]:
    """Under the keep rule with favorable = ``score <= threshold``: the share of aberrant estimates kept
    and the share of good frames kept (frames with a displacement only)."""
    from slam.metrics import keep_rule

    keep = keep_rule(np.where(np.asarray(score) <= threshold, 1, -1), first)
    has = np.isfinite(np.asarray(errors, dtype=np.float64).reshape(len(keep), -1)[:, 0])
    ab = aberrant(errors, tolerance) & has
    good = has & ~ab
    return (
        float((keep & ab).sum() / ab.sum()) if ab.any() else float("nan"),
        float((keep & good).sum() / good.sum()) if good.any() else float("nan"),
    )


def calibrate(score, errors, first, target: float, tolerance: float = TOLERANCE) -> float:
    """The largest score threshold whose keep rule keeps at most ``target`` of the aberrant estimates on
    these (calibration) frames; -inf when none does."""
    s = np.asarray(score, dtype=np.float64)
    cands = np.unique(s[np.isfinite(s)])
    best = -np.inf
    lo, hi = 0, len(cands) - 1
    while lo <= hi:  # the aberrant share kept grows with the threshold
        mid = (lo + hi) // 2
        ab_kept, _ = kept_shares(s, cands[mid], errors, first, tolerance)
        if ab_kept <= target:
            best, lo = float(cands[mid]), mid + 1
        else:
            hi = mid - 1
    return best


def roc_auc(score, errors, tolerance: float = TOLERANCE) -> float:
    """ROC AUC of ``score`` against Table IV's aberrance (frames with a displacement only)."""
    from sklearn.metrics import roc_auc_score

    e = np.asarray(errors, dtype=np.float64)
    e = e[:, 0] if e.ndim == 2 else e
    ok = np.isfinite(e) & np.isfinite(score)
    y = e[ok] > tolerance
    if y.all() or not y.any():
        return float("nan")
    return float(roc_auc_score(y, np.asarray(score)[ok]))


@dataclass
class ModeDetector:
    """One mode's learner for one backend: gradient-boosted trees on :func:`mode_matrix`, and a threshold.

    Attributes
    ----------
    mode, backend : str.
    window : int, the causal window.
    threshold : float, flag a frame whose score exceeds it (set by :meth:`calibrate`).
    target : ``draw`` (fitted on one run's 0/1 labels) or ``probability`` (on the K-run aberrance
        probability, :func:`aberrance_probability`), set by :meth:`fit`.
    """

    mode: str
    backend: str
    window: int = WINDOW
    threshold: float = float("inf")
    model: object = field(default=None, repr=False)
    target: str = "draw"

    def fit(self, X, y) -> ModeDetector:
        """Learn from ``X`` (F, D) and targets ``y`` (F,): labels 1 aberrant / 0 favorable, or aberrance
        probabilities in [0, 1] (then by the weighted log loss of :func:`soft_target_rows`; with only 0
        and 1 the fit is the labels' own)."""
        from sklearn.ensemble import HistGradientBoostingClassifier

        y = np.asarray(y, dtype=np.float64).reshape(-1)
        Xr, yr, w = soft_target_rows(X, y)
        if len(np.unique(yr)) < 2:
            raise InputError(f"{self.mode} detector for {self.backend}: the training labels have one class")
        self.target = "draw" if w is None else "probability"
        self.model = HistGradientBoostingClassifier(
            max_iter=200,
            learning_rate=0.05,
            max_leaf_nodes=15,
            l2_regularization=1.0,
            early_stopping=False,
            random_state=0,
        ).fit(Xr, yr, sample_weight=w)
        return self

    def score(self, X) -> np.ndarray:
        """Failure scores (F,): the learned probability of aberrance."""
        if self.model is None:
            raise InputError(f"{self.mode} detector for {self.backend}: not fitted")
        return self.model.predict_proba(np.asarray(X, dtype=np.float64))[:, 1]

    def calibrate(self, X, errors, first, target: float) -> float:
        """Set :attr:`threshold` on calibration frames (see :func:`calibrate`) and return it."""
        self.threshold = calibrate(self.score(X), errors, first, target)
        return self.threshold

    def decide(self, X) -> np.ndarray:
        """Decisions (F,) +1 favorable / -1 failure at :attr:`threshold`."""
        return np.where(self.score(X) <= self.threshold, 1, -1)


def intel_like_odometry(pose, first, seed: int = 0, sigma_xy: float = 0.05, sigma_yaw_deg: float = 2.6,
                        slip: float = 0.15, rho: float = 0.7) -> np.ndarray:  # fmt: skip
    """Odometry poses (F, 3) with a logged indoor robot's kind of error, from the true poses.

    Each true increment gets an error that is correlated from step to step (AR(1) with coefficient
    ``rho``, marginal standard deviations ``sigma_xy`` metres per axis and ``sigma_yaw_deg`` degrees a
    step, about Intel's odometry against its corrected poses), and slip while turning: a yaw error of
    ``slip`` times the true turn (the wheels under-report it) and a lateral drift of ``slip`` times the
    turn times the step length. Each sequence starts at its true first pose.
    """
    from slamfd.core.poses import compose, relative

    pose = np.asarray(pose, dtype=np.float64)
    first = np.asarray(first, dtype=bool)
    rng = np.random.default_rng(seed)
    sd = np.array([sigma_xy, sigma_xy, np.radians(sigma_yaw_deg)])
    out = pose.copy()
    e = np.zeros(3)
    for k in range(len(pose)):
        if first[k] or k == 0:
            out[k], e = pose[k], np.zeros(3)
            continue
        d = relative(pose[k - 1], pose[k])
        e = rho * e + np.sqrt(1.0 - rho**2) * sd * rng.standard_normal(3)
        step = float(np.hypot(d[0], d[1]))
        noisy = d + e + np.array([0.0, slip * d[2] * step, -slip * d[2]])
        out[k] = compose(out[k - 1], noisy)
    return out


def run_backend(name: str, frames, odom=None, gate=None) -> tuple[np.ndarray, np.ndarray]:
    """Run backend ``name`` (:data:`slam.BACKENDS`, default config) over every sequence of ``frames``,
    each anchored at its true first pose: estimated poses (F, 3) and diagnostics (F, 6)."""
    from slam import BACKENDS, run_odometry

    if name not in BACKENDS:
        raise InputError(f"unknown backend {name!r}; backends: {', '.join(BACKENDS)}")
    odom = frames.odom if odom is None else np.asarray(odom, dtype=np.float64)
    F = len(frames.scans)
    gate = np.zeros(F, dtype=bool) if gate is None else np.asarray(gate, dtype=bool)
    starts = np.flatnonzero(frames.first)
    ends = np.r_[starts[1:], F]
    poses, diag = np.zeros((F, 3)), np.full((F, 6), np.nan)
    cls = BACKENDS[name]
    for a, b in zip(starts, ends, strict=True):
        tr = run_odometry(cls(cls.config_type()), frames.scans[a:b], odom[a:b], frames.pose[a], gate[a:b])
        poses[a:b], diag[a:b] = tr.poses, tr.diagnostics
    return poses, diag


#: The format tag of a saved set of mode detectors (:func:`save_modes`).
MODES_FORMAT = "slamfd-slam-modes/1"


def save_modes(path, detectors, about: dict | None = None) -> None:
    """Write fitted :class:`ModeDetector` objects (a list) and their provenance ``about`` to ``path``."""
    import pickle

    with open(path, "wb") as fh:
        pickle.dump({"format": MODES_FORMAT, "detectors": list(detectors), "about": about or {}}, fh)


def load_modes(path) -> tuple[list, dict]:
    """The detectors and provenance saved by :func:`save_modes` at ``path`` (a file this project wrote:
    it is unpickled)."""
    import pickle
    from pathlib import Path

    if not Path(path).is_file():
        raise InputError(f"{path}: no such mode-detector file")
    try:
        with open(path, "rb") as fh:
            d = pickle.load(fh)
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError) as err:
        raise InputError(f"{path}: not a mode-detector file ({type(err).__name__})") from None
    if not isinstance(d, dict) or d.get("format") != MODES_FORMAT:
        raise InputError(f"{path}: not a mode-detector file (expected format {MODES_FORMAT})")
    return d["detectors"], d.get("about", {})


def mode_rows(detectors, scan_cols, runs: dict, first, tolerance: float = TOLERANCE) -> list[dict]:
    """Each detector's figures on one dataset: ROC AUC against its backend's aberrance and the shares of
    aberrant estimates and of good frames its keep rule keeps at its threshold. A detector fitted on the
    aberrance probability is named ``<mode> (probability)``.

    Parameters
    ----------
    detectors : :class:`ModeDetector` objects.
    scan_cols : (F, 9) :func:`scan_columns` of the dataset (as the detectors were trained).
    runs : backend name -> (errors (F, 2), diagnostics (F, 6)) of its plain run.
    first : (F,) bool.
    """
    rows = []
    for det in detectors:
        if det.backend not in runs:
            continue
        err, diag = runs[det.backend]
        score = det.score(mode_matrix(det.mode, scan_cols, diag, first, det.window))
        ab_kept, good_kept = kept_shares(score, det.threshold, err, first, tolerance)
        rows.append(
            {
                "backend": det.backend,
                # a detector fitted on the K-run aberrance probability says so (old files: one draw)
                "mode": det.mode if getattr(det, "target", "draw") == "draw" else f"{det.mode} (probability)",
                "roc_auc": roc_auc(score, err, tolerance),
                "threshold": float(det.threshold),
                "aberrant_kept_share": ab_kept,
                "good_kept_share": good_kept,
                "score": score,
            }
        )
    return rows


def read_ceiling(path) -> dict:
    """The ceiling ROC AUCs per backend from ``benchmarks/ceiling.py``'s Markdown output: backend ->
    list of (seed, pair mean, leave-one-run-out) rows."""
    import re
    from pathlib import Path

    if not Path(path).is_file():
        raise InputError(f"{path}: no such ceiling file")
    out: dict = {}
    for line in Path(path).read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 5 and re.fullmatch(r"\d+", cells[0]):
            try:
                pair = float(cells[3].split()[0])
                loo = float(cells[4].split()[0])
            except (ValueError, IndexError):
                continue
            out.setdefault(cells[1], []).append((int(cells[0]), pair, loo))
    if not out:
        raise InputError(f"{path}: no ceiling rows (| seed | backend | ... |) in it")
    return out
