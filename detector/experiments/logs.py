"""Leave-one-log-out evaluation on real logs, against several references, with nested choices.

Every log is a :class:`LogSet`: its feature matrix, and one failure label per *reference* (a reference is
a way of saying which frames are scan-matching failures: the real-log label of :mod:`realdata.labels`, the
correlative matcher of :mod:`realdata.reference`, ...). For every log L held out and every training
*regime* (``sim``: a simulated set; ``logs``: the other logs; ``both``), :func:`leave_one_log_out`:

1. **chooses** a candidate (a learner and a column set, :data:`CANDIDATES`) by an inner split of the
   training data only: the other logs are dealt into ``inner_folds`` groups (by name order), each group
   validated by a model fitted on the rest (with the simulated set in ``both``); in ``sim`` the simulated
   sequences are grouped the same way. The score of a candidate is its mean per-group ROC AUC. The left-out
   log is never seen by the choice;
2. **fits** the chosen candidate on all the training data, labeled by the same reference, and scores L.

The metrics need no decision threshold (ROC AUC, recall at a fixed share of flagged frames), so no
threshold is chosen. Fixed scorers (a shipped model, a physics baseline) are scored the same way, with
nothing fitted.

Per log (:func:`log_table`): ROC AUC with a **block-bootstrap** 95 % interval (consecutive frames are
correlated, so blocks of ``block`` frames are resampled, :func:`bootstrap_auc`) only for logs with at
least ``min_failures`` failures under the reference; the others are **pooled** into one row (their frames
together, each scored by its own fold's model). Recall when each log's top ``rate`` share of frames by
score is flagged (:func:`detector.experiments.evaluate.at_flag_rate`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from slamfd.core.errors import InputError

from ..learn.data import TRANSFER_COLUMNS, TRANSFER_REG_COLUMNS, column_indices
from .evaluate import at_flag_rate

REG_SPREAD = ("reg_spread_xy", "reg_spread_yaw")
#: Named column sets of the candidates.
COLUMN_SETS = {
    "transfer": TRANSFER_COLUMNS,
    "transfer-reg": TRANSFER_REG_COLUMNS,
    "transfer-reg-no-spread": tuple(c for c in TRANSFER_REG_COLUMNS if c not in REG_SPREAD),
}
#: Candidates of the nested choice: (learner, column set), with the ``reg_spread_*`` columns or without.
CANDIDATES = {
    "full": (
        ("logistic", "transfer"),
        ("logistic", "transfer-reg"),
        ("forest", "transfer"),
        ("forest", "transfer-reg"),
    ),
    "no-spread": (
        ("logistic", "transfer"),
        ("logistic", "transfer-reg-no-spread"),
        ("forest", "transfer"),
        ("forest", "transfer-reg-no-spread"),
    ),
}
#: Learner settings of the loop (fewer trees than the default forest, for 2 cores).
PARAMS = {"forest": {"n_estimators": 60}, "logistic": {}}
REGIMES = ("sim", "logs", "both")


@dataclass
class LogSet:
    """One log (or a simulated set): features and a failure label per reference.

    Attributes
    ----------
    name : the log's name.
    X : (F, D) float64 features, columns ``columns``.
    labels : reference name -> (F,) bool, True for a failure.
    valid : reference name -> (F,) bool, the frames the reference judges (others are not scored).
    groups : (F,) int, the sequence of each frame (for a simulated set's inner folds); default all 0.
    """

    name: str
    X: np.ndarray
    columns: tuple
    labels: dict
    valid: dict = field(default_factory=dict)
    groups: np.ndarray | None = None

    def mask(self, ref: str) -> np.ndarray:
        """(F,) bool: the frames ``ref`` judges whose features are all finite."""
        return self.valid.get(ref, np.ones(len(self.X), bool)) & np.isfinite(self.X).all(axis=1)

    def cols(self, names) -> np.ndarray:
        """The features of the columns ``names``, (F, len(names))."""
        return self.X[:, column_indices(names, self.columns)]


def auc(y, s) -> float:
    """ROC AUC of score ``s`` for failures ``y`` (bool); NaN with one class. The Mann-Whitney statistic
    from mid-ranks (ties count one half), equal to ``sklearn.metrics.roc_auc_score`` and faster, for the
    bootstrap.

    Examples
    --------
    >>> auc(np.array([True, False, True, False]), np.array([0.9, 0.1, 0.5, 0.5]))
    0.875
    """
    from scipy.stats import rankdata

    y = np.asarray(y, bool)
    n1 = int(y.sum())
    n0 = len(y) - n1
    if n1 == 0 or n0 == 0:
        return float("nan")
    r = rankdata(np.asarray(s, dtype=np.float64))
    return float((r[y].sum() - n1 * (n1 + 1) / 2.0) / (n1 * n0))


def bootstrap_auc(y, s, n_boot: int = 1000, block: int = 25, seed: int = 0) -> tuple[float, float, float]:
    """ROC AUC and its 95 % moving-block bootstrap interval: ``n_boot`` resamples of ceil(F / block) blocks
    of ``block`` consecutive frames (a log's frames are correlated in time). Resamples of one class are
    dropped. Returns ``(auc, low, high)``."""
    y, s = np.asarray(y, bool), np.asarray(s, dtype=np.float64)
    a = auc(y, s)
    F = len(y)
    if np.isnan(a) or F < 2:
        return a, float("nan"), float("nan")
    b = max(1, min(int(block), F))
    rng = np.random.default_rng(seed)
    n_blocks = -(-F // b)
    vals = []
    for _ in range(int(n_boot)):
        starts = rng.integers(0, F - b + 1, n_blocks)
        idx = (starts[:, None] + np.arange(b)[None, :]).ravel()[:F]
        v = auc(y[idx], s[idx])
        if not np.isnan(v):
            vals.append(v)
    if not vals:
        return a, float("nan"), float("nan")
    lo, hi = np.percentile(vals, [2.5, 97.5])
    return a, float(lo), float(hi)


def _fit_score(method: str, X, y, Xte) -> np.ndarray:
    from threadpoolctl import threadpool_limits

    from ..learn.methods import failure_score, make_estimator

    with threadpool_limits(1):
        est = make_estimator(method, **PARAMS.get(method, {})).fit(X, np.where(y, -1, 1))
        return failure_score(est, Xte)


def _stack(sets: list[LogSet], ref: str, cols) -> tuple[np.ndarray, np.ndarray]:
    Xs, ys = [], []
    for s in sets:
        m = s.mask(ref)
        Xs.append(s.cols(cols)[m])
        ys.append(s.labels[ref][m])
    return np.vstack(Xs), np.concatenate(ys)


def _sim_parts(sim: LogSet, k: int) -> list[LogSet]:
    """The simulated set cut into ``k`` parts by sequence (sequence number modulo k)."""
    g = np.zeros(len(sim.X), int) if sim.groups is None else np.asarray(sim.groups)
    parts = []
    for i in range(k):
        m = (g % k) == i
        parts.append(
            LogSet(
                f"{sim.name}[{i}]",
                sim.X[m],
                sim.columns,
                {r: v[m] for r, v in sim.labels.items()},
                {r: v[m] for r, v in sim.valid.items()},
                g[m],
            )
        )
    return parts


def choose(
    train_logs: list[LogSet], sim: LogSet | None, ref: str, candidates, inner_folds: int = 3, cache=None
) -> tuple[tuple[str, str], dict]:
    """The candidate (learner, column set) with the best mean inner-fold ROC AUC, and every candidate's
    score (step 1 of the module docstring). Validation folds are groups of ``train_logs`` (or of the
    simulated sequences when there are no logs); the simulated set, when given with logs, is always in
    the inner training data."""
    if train_logs:
        names = sorted(s.name for s in train_logs)
        by = {s.name: s for s in train_logs}
        k = min(inner_folds, len(names))
        groups = [[by[n] for n in names[i::k]] for i in range(k)]
        base = [sim] if sim is not None else []
    elif sim is not None:
        groups = [[p] for p in _sim_parts(sim, inner_folds)]
        base = []
    else:
        raise InputError("choose: nothing to train on")
    scores = {}
    for cand in candidates:
        method, cset = cand
        cols = COLUMN_SETS[cset]
        vals = []
        for i, val in enumerate(groups):
            rest = [s for j, g in enumerate(groups) if j != i for s in g] + base
            key = (ref, cand, tuple(sorted(s.name for s in rest)))
            Xtr, ytr = _stack(rest, ref, cols)
            if len(np.unique(ytr)) < 2:
                continue
            fold = []
            for v in val:
                m = v.mask(ref)
                vk = key + (v.name,)
                if cache is not None and vk in cache:
                    sc = cache[vk]
                else:
                    sc = _fit_score(method, Xtr, ytr, v.cols(cols)[m])
                    if cache is not None:
                        cache[vk] = sc
                fold.append(auc(v.labels[ref][m], sc))
            fold = [f for f in fold if not np.isnan(f)]
            if fold:
                vals.append(float(np.mean(fold)))
        scores[cand] = float(np.mean(vals)) if vals else float("nan")
    best = max(candidates, key=lambda c: -np.inf if np.isnan(scores[c]) else scores[c])
    return best, scores


@dataclass
class Scored:
    """A scorer's failure scores on every log (log name -> (F,) float64), the choice made per log."""

    name: str
    scores: dict = field(default_factory=dict)
    chosen: dict = field(default_factory=dict)


def leave_one_log_out(
    logs: list[LogSet],
    sim: LogSet | None,
    ref: str,
    regime: str,
    variant: str = "full",
    inner_folds: int = 3,
    log: Callable[[str], None] | None = None,
    learners: tuple | None = None,
) -> Scored:
    """Scores of every log by a model chosen and fitted without it (module docstring), for one reference,
    training regime (``sim``, ``logs`` or ``both``) and candidate variant (``full`` or ``no-spread``);
    ``learners`` keeps only the candidates of those learners (default all)."""
    if regime not in REGIMES:
        raise InputError(f"regime must be one of {', '.join(REGIMES)}, but was {regime!r}")
    if regime != "logs" and sim is None:
        raise InputError(f"regime {regime!r} needs a simulated training set")
    cands = tuple(c for c in CANDIDATES[variant] if learners is None or c[0] in learners)
    if not cands:
        raise InputError(f"no candidate of the learners {learners} in the variant {variant!r}")
    out = Scored(f"{regime}/{variant}")
    cache: dict = {}
    fixed = None
    for L in logs:
        others = [s for s in logs if s.name != L.name] if regime != "sim" else []
        use_sim = sim if regime in ("sim", "both") else None
        if regime == "sim" and fixed is not None:
            best = fixed
        else:
            best, _ = choose(others, use_sim, ref, cands, inner_folds, cache)
            if regime == "sim":
                fixed = best
        method, cset = best
        cols = COLUMN_SETS[cset]
        Xtr, ytr = _stack(others + ([use_sim] if use_sim is not None else []), ref, cols)
        out.scores[L.name] = _fit_score(method, Xtr, ytr, L.cols(cols))
        out.chosen[L.name] = f"{method}:{cset}"
        if log:
            log(f"{ref} {regime}/{variant}: {L.name} <- {method} on {cset}")
    return out


def _row(name, y, a, lo, hi, r) -> dict:
    return {
        "log": name,
        "frames": len(y),
        "failures": int(y.sum()),
        "auc": a,
        "lo": lo,
        "hi": hi,
        "recall": r,
    }


def log_table(
    logs: list[LogSet], scores: dict, ref: str, min_failures: int = 30, rate: float = 0.2, n_boot: int = 1000
) -> list[dict]:
    """Rows for one scorer and reference: every log with at least ``min_failures`` failures (AUC with its
    bootstrap interval, recall at ``rate``), then ``pooled others`` (the rest together), then ``mean``
    (the mean AUC and recall over the per-log rows) and ``pooled all`` (every frame together: it also
    rewards telling the logs apart, so it is reported, not judged)."""
    rows, small_y, small_s, all_y, all_s = [], [], [], [], []
    for L in logs:
        m = L.mask(ref)
        y, s = L.labels[ref][m], np.asarray(scores[L.name])[m]
        all_y.append(y)
        all_s.append(s)
        if int(y.sum()) >= min_failures:
            a, lo, hi = bootstrap_auc(y, s, n_boot=n_boot)
            r, _ = at_flag_rate(np.where(y, -1, 1), s, rate)
            rows.append(
                {
                    "log": L.name,
                    "frames": len(y),
                    "failures": int(y.sum()),
                    "auc": a,
                    "lo": lo,
                    "hi": hi,
                    "recall": r,
                }
            )
        else:
            small_y.append(y)
            small_s.append(s)
    per = list(rows)
    if small_y:
        y, s = np.concatenate(small_y), np.concatenate(small_s)
        a, lo, hi = bootstrap_auc(y, s, n_boot=n_boot)
        r, _ = at_flag_rate(np.where(y, -1, 1), s, rate)
        rows.append(
            {
                "log": "pooled others",
                "frames": len(y),
                "failures": int(y.sum()),
                "auc": a,
                "lo": lo,
                "hi": hi,
                "recall": r,
            }
        )
    if per:
        rows.append(
            {
                "log": "mean",
                "frames": sum(r["frames"] for r in per),
                "failures": sum(r["failures"] for r in per),
                "auc": float(np.mean([r["auc"] for r in per])),
                "lo": float("nan"),
                "hi": float("nan"),
                "recall": float(np.mean([r["recall"] for r in per])),
            }
        )
    y, s = np.concatenate(all_y), np.concatenate(all_s)
    rows.append(
        {
            "log": "pooled all",
            "frames": len(y),
            "failures": int(y.sum()),
            "auc": auc(y, s),
            "lo": float("nan"),
            "hi": float("nan"),
            "recall": at_flag_rate(np.where(y, -1, 1), s, rate)[0],
        }
    )
    return rows
