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

**The single-scanner recipe** (:func:`nested_recipe`): the shipped single-scanner model is trained on
simulation only, and the logs only choose among :data:`SCANNER_CANDIDATES` (training set, column set,
learner and hyper-parameters, all declared here) and :data:`THRESHOLDS`. Every candidate is fitted once on
its simulated sets; for each outer log, :func:`choose_recipe` picks the candidate by its mean inner ROC AUC
and the threshold by its mean inner balanced accuracy, reading the other logs only, and the outer log is
scored by that choice. The same choice on every log is the shipped recipe.

**Real-to-sim candidates** (:data:`REAL_TO_SIM_CANDIDATES`) train on sets simulated in the buildings of
the logs (``real-to-sim@LOG``: new routes through the scene ``slamfd scene-from-log`` built from LOG). A
log is never scored by a model that saw its building: the outer log L by the candidate fitted without L's
set, and, inside the choice for L, every inner log j by it fitted without the sets of L and j
(:func:`real_to_sim_scores`, :func:`training_sets`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from slamfd.core.errors import InputError

from ..descriptors import DESCRIPTOR_NAMES
from ..learn.blend import BLENDS as _BLENDS
from ..learn.data import TRANSFER_COLUMNS, TRANSFER_REG_COLUMNS, TRANSFER_REG_SHAPE_COLUMNS, column_indices
from ..registration import REGISTRATION_NAMES
from ..slamdetect import WINDOW, causal_window, window_names
from .evaluate import at_flag_rate

REG_SPREAD = ("reg_spread_xy", "reg_spread_yaw")
#: The odometry increment of a frame: the length (m) and the absolute turn (rad) of the odometry's relative
#: pose from the frame before (0 on a sequence's first frame), what a SLAM has before it matches.
ODOMETRY_COLUMNS = ("odom_step", "odom_turn")
#: The columns whose causal window (:func:`detector.slamdetect.causal_window`, max and mean over the frame
#: and the ``WINDOW - 1`` frames before it) :func:`with_window` appends.
WINDOW_BASE = REGISTRATION_NAMES + ODOMETRY_COLUMNS
WINDOW_COLUMNS = tuple(window_names(WINDOW_BASE, WINDOW))


def without_spread(columns) -> tuple[str, ...]:
    """``columns`` without the ``reg_spread_*`` columns and their window columns."""
    return tuple(c for c in columns if not any(c == s or c.startswith(f"{s}_") for s in REG_SPREAD))


#: Named column sets of the candidates.
COLUMN_SETS = {
    "paper": DESCRIPTOR_NAMES,
    "transfer": TRANSFER_COLUMNS,
    "transfer-reg": TRANSFER_REG_COLUMNS,
    "transfer-reg-no-spread": without_spread(TRANSFER_REG_COLUMNS),
    "transfer-reg-window": TRANSFER_REG_COLUMNS + ODOMETRY_COLUMNS + WINDOW_COLUMNS,
    "transfer-reg-window-no-spread": without_spread(TRANSFER_REG_COLUMNS + ODOMETRY_COLUMNS + WINDOW_COLUMNS),
    "transfer-reg-shape": TRANSFER_REG_SHAPE_COLUMNS,
    "transfer-reg-shape-no-spread": without_spread(TRANSFER_REG_SHAPE_COLUMNS),
}


def with_window(X, columns, odom, sequence) -> tuple[np.ndarray, tuple[str, ...]]:
    """Append the odometry increment (:data:`ODOMETRY_COLUMNS`) and the causal window of
    :data:`WINDOW_BASE` (:data:`WINDOW_COLUMNS`) to features ``X`` (F, D) with names ``columns`` (which
    must hold the registration descriptors).

    Parameters
    ----------
    X : (F, D) float64, frames in order.
    columns : the D names.
    odom : (F, 3) odometry poses (x m, y m, yaw rad), world frame.
    sequence : (F,) the sequence of every frame; a window never reaches into the sequence before.

    Returns
    -------
    ``(X', columns')``, ``X'`` of shape (F, D + 2 + 2 * 8).
    """
    from slam.backend import odometry_increments

    X = np.asarray(X, dtype=np.float64)
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    seq = np.asarray(sequence).reshape(-1)
    if not (len(X) == len(odom) == len(seq)):
        raise InputError(f"with_window: {len(X)} frames, {len(odom)} odometry poses, {len(seq)} sequences")
    first = np.r_[True, seq[1:] != seq[:-1]] if len(seq) else np.zeros(0, bool)
    inc = odometry_increments(odom) if len(odom) else np.zeros((0, 3))
    inc[first] = 0.0
    odo = np.c_[np.hypot(inc[:, 0], inc[:, 1]), np.abs(inc[:, 2])]
    cols = tuple(columns) + ODOMETRY_COLUMNS
    X = np.c_[X, odo]
    base = X[:, column_indices(WINDOW_BASE, cols)]
    return np.c_[X, causal_window(base, first, WINDOW)], cols + WINDOW_COLUMNS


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


# --- The single-scanner recipe: trained on simulation, chosen by nested leave-one-log-out --------------


@dataclass(frozen=True)
class Candidate:
    """One candidate recipe of the single-scanner model: what it trains on and how.

    Attributes
    ----------
    train : names of the simulated sets (labeled as a log) it is fitted on, together.
    columns : a column set name of :data:`COLUMN_SETS`.
    method : a learner of :data:`detector.learn.methods.LEARNERS`.
    params : hyper-parameters as sorted ``(name, value)`` pairs (hashable).
    """

    train: tuple
    columns: str
    method: str
    params: tuple = ()
    blend: str = ""

    @property
    def name(self) -> str:
        """``train+train/columns/method(k=v,...)[+blend]``, one line."""
        kw = ",".join(f"{k}={v}" for k, v in self.params)
        name = f"{'+'.join(self.train)}/{self.columns}/{self.method}" + (f"({kw})" if kw else "")
        return name + (f"+{self.blend}" if self.blend else "")

    def without_spread(self) -> Candidate:
        """The same candidate on its column set without the ``reg_spread_*`` columns."""
        if self.columns.startswith("transfer-reg") and not self.columns.endswith("no-spread"):
            return Candidate(self.train, f"{self.columns}-no-spread", self.method, self.params, self.blend)
        return self


#: The learners of the recipe's candidates, with their declared hyper-parameters.
RECIPE_LEARNERS = (
    ("logistic", (("C", 0.1),)),
    ("forest", (("min_samples_leaf", 10),)),
    ("forest", (("min_samples_leaf", 40),)),
    ("hgb", (("learning_rate", 0.05), ("max_leaf_nodes", 15), ("max_iter", 200))),
)
#: The simulated training sets of the recipe's candidates (names of the presets, labeled as a log).
RECIPE_TRAIN = (("indoor-logs",), ("random-indoor",), ("indoor-logs", "random-indoor"))
#: The column sets of the recipe's candidates.
RECIPE_COLUMNS = ("paper", "transfer", "transfer-reg", "transfer-reg-window", "transfer-reg-shape")
#: Blends of the recipe's candidates (:data:`detector.learn.blend.BLENDS`): the learner's failure
#: probability and the observability baseline's margin averaged by rank, on the column sets that hold
#: ``crb_xy`` and ``crb_yaw`` and that a model file can read (:data:`BLEND_COLUMNS`).
BLENDS = _BLENDS
BLEND_COLUMNS = ("transfer-reg", "transfer-reg-shape")
#: Every candidate of the single-scanner recipe, declared here: the nested loop chooses among these and
#: nothing else. 3 training sets x 5 column sets x 4 learners = 60, and the 3 x 2 x 4 of
#: :data:`BLEND_COLUMNS` blended with the observability baseline (:data:`BLENDS`) = 24 more.
SCANNER_CANDIDATES: tuple[Candidate, ...] = tuple(
    Candidate(t, c, m, p) for t in RECIPE_TRAIN for c in RECIPE_COLUMNS for m, p in RECIPE_LEARNERS
) + tuple(
    Candidate(t, c, m, p, b)
    for b in BLENDS
    for c in BLEND_COLUMNS
    for t in RECIPE_TRAIN
    for m, p in RECIPE_LEARNERS
)
#: Decision thresholds on the failure probability among which the threshold is calibrated.
THRESHOLDS: tuple[float, ...] = tuple(round(0.05 * k, 2) for k in range(1, 20))
#: A log enters an inner criterion under a reference only with at least this many failures under it.
INNER_MIN_FAILURES = 10


#: The training-set name of the real-to-sim candidates: every simulated set built from a log's scene
#: (``slamfd scene-from-log``), named ``real-to-sim@<log name>``, except those built from a held-out log.
REAL_TO_SIM = "real-to-sim"
#: The real-to-sim candidates (2 training sets x 2 column sets x 2 learners = 8, from the declared grid):
#: the real-to-sim sets alone or with ``random-indoor``; ``transfer-reg`` with or without the causal
#: window; logistic regression (C = 0.1) or a forest with leaves of at least 40.
REAL_TO_SIM_CANDIDATES: tuple[Candidate, ...] = tuple(
    Candidate(t, c, m, p)
    for t in ((REAL_TO_SIM,), (REAL_TO_SIM, "random-indoor"))
    for c in ("transfer-reg", "transfer-reg-window")
    for m, p in (RECIPE_LEARNERS[0], RECIPE_LEARNERS[2])
)


def source_log(sim_name: str) -> str | None:
    """The log a simulated set was built from, by its name (``real-to-sim@intel`` -> ``intel``); None
    for a set built from no log."""
    head, sep, log = str(sim_name).partition("@")
    return log if sep and head == REAL_TO_SIM and log else None


def is_real_to_sim(cand: Candidate) -> bool:
    """Whether ``cand`` trains on sets built from logs (its training set depends on the held-out logs)."""
    return REAL_TO_SIM in cand.train


def training_sets(cand: Candidate, sims: dict, exclude=()) -> list[str]:
    """Names of the simulated sets of ``sims`` that ``cand`` is fitted on with the logs ``exclude`` held
    out: every name of ``cand.train``, :data:`REAL_TO_SIM` standing for every ``real-to-sim@LOG`` set whose
    LOG is not in ``exclude``. A set built from a held-out log is never among them.

    Raises
    ------
    InputError
        For a training-set name with no set in ``sims``, or no real-to-sim set left.
    """
    exclude = set(exclude)
    out, missing = [], []
    for t in cand.train:
        if t == REAL_TO_SIM:
            got = sorted(n for n in sims if source_log(n) is not None and source_log(n) not in exclude)
            if not got:
                missing.append(f"{REAL_TO_SIM}@LOG (a log other than {', '.join(sorted(exclude)) or 'none'})")
            out += got
        elif t in sims:
            out.append(t)
        else:
            missing.append(t)
    if missing:
        raise InputError(f"candidate {cand.name}: no simulated set named {', '.join(missing)}")
    return out


def fit_candidate(cand: Candidate, sims: dict, ref: str = "real", exclude=()):
    """The estimator of ``cand`` fitted on its simulated sets (``sims``: name -> :class:`LogSet`), labeled
    by ``ref``; frames with a non-finite feature are left out. ``exclude``: names of logs held out, whose
    real-to-sim sets are left out (:func:`training_sets`; no effect on other candidates)."""
    from threadpoolctl import threadpool_limits

    from ..learn.methods import make_estimator

    cols = COLUMN_SETS[cand.columns]
    X, y = _stack([sims[t] for t in training_sets(cand, sims, exclude)], ref, cols)
    if len(np.unique(y)) < 2:
        raise InputError(f"candidate {cand.name}: its training frames hold one class only")
    est = make_estimator(cand.method, **dict(cand.params))
    if cand.blend:
        from ..learn.blend import blended

        est = blended(est, cand.blend, cols)
    with threadpool_limits(1):
        return est.fit(X, np.where(y, -1, 1))


def score_log(estimator, L: LogSet, columns) -> np.ndarray:
    """Failure scores (F,) of every frame of ``L`` by ``estimator`` on ``columns``; ``inf`` where a feature
    is not finite (such a frame is decided failure, as :meth:`detector.learn.modelfile.Model.score`)."""
    from threadpoolctl import threadpool_limits

    from ..learn.methods import failure_score

    X = L.cols(columns)
    ok = np.isfinite(X).all(axis=1)
    out = np.full(len(X), np.inf)
    if ok.any():
        with threadpool_limits(1):
            out[ok] = failure_score(estimator, X[ok])
    return out


def _balanced(y, decide) -> float:
    """Balanced accuracy of failure decisions ``decide`` (bool) for failures ``y`` (bool); NaN with one
    class."""
    if y.all() or not y.any():
        return float("nan")
    return 0.5 * (float(decide[y].mean()) + float((~decide[~y]).mean()))


def inner_criteria(
    logs: list[LogSet], scores: dict, refs, min_failures: int = INNER_MIN_FAILURES
) -> tuple[dict, dict]:
    """The criteria of the choice on ``logs`` (the inner logs, never the one scored after).

    Parameters
    ----------
    logs : the logs the choice may read.
    scores : candidate -> log name -> (F,) failure scores.
    refs : references; a log enters a reference's mean with at least ``min_failures`` failures under it.

    Returns
    -------
    ``(auc, balanced)``: candidate -> the mean over ``refs`` of the mean per-log ROC AUC; and candidate ->
    (len(THRESHOLDS),) the same mean of the per-log balanced accuracy at every threshold of
    :data:`THRESHOLDS`.
    """
    auc_of, bal_of = {}, {}
    for cand, per_log in scores.items():
        a_ref, b_ref = [], []
        for ref in refs:
            a_log, b_log = [], []
            for L in logs:
                m = L.mask(ref)
                y = L.labels[ref][m]
                if int(y.sum()) < min_failures or y.all():
                    continue
                s = np.asarray(per_log[L.name])[m]
                a_log.append(auc(y, s))
                b_log.append([_balanced(y, s >= t) for t in THRESHOLDS])
            if a_log:
                a_ref.append(float(np.mean(a_log)))
                b_ref.append(np.mean(np.asarray(b_log), axis=0))
        auc_of[cand] = float(np.mean(a_ref)) if a_ref else float("nan")
        bal_of[cand] = np.mean(np.asarray(b_ref), axis=0) if b_ref else np.full(len(THRESHOLDS), np.nan)
    return auc_of, bal_of


def choose_recipe(logs: list[LogSet], scores: dict, refs, min_failures: int = INNER_MIN_FAILURES):
    """The candidate with the best inner mean ROC AUC (:func:`inner_criteria`) on ``logs``, and its
    calibrated threshold: the one of :data:`THRESHOLDS` with the best inner mean balanced accuracy (the
    lower of tied ones). Reads only ``logs``. Returns ``(candidate, threshold, auc criteria)``."""
    auc_of, bal_of = inner_criteria(logs, scores, refs, min_failures)
    ranked = [c for c in scores if np.isfinite(auc_of[c])]
    if not ranked:
        raise InputError("choose_recipe: no inner log has enough failures to choose on")
    best = max(ranked, key=lambda c: auc_of[c])
    bal = np.where(np.isfinite(bal_of[best]), bal_of[best], -np.inf)
    return best, float(THRESHOLDS[int(np.argmax(bal))]), auc_of


@dataclass
class RecipeResult:
    """The nested choice of :func:`nested_recipe`.

    Attributes
    ----------
    scores : candidate -> log name -> (F,) failure scores (every candidate is fitted on simulation only).
    chosen : outer log name -> the candidate chosen without it.
    threshold : outer log name -> the threshold calibrated without it.
    inner : outer log name -> candidate -> its inner criterion.
    final : the candidate chosen on every log (the shipped recipe), with ``final_threshold``.
    pair : real-to-sim candidate -> (outer log, inner log) -> the inner log's scores by the candidate
        fitted without the real-to-sim sets of both logs (:func:`real_to_sim_scores`). For a real-to-sim
        candidate, ``scores[c][L]`` is by the candidate fitted without L's set.
    """

    scores: dict
    chosen: dict = field(default_factory=dict)
    threshold: dict = field(default_factory=dict)
    inner: dict = field(default_factory=dict)
    final: Candidate | None = None
    final_threshold: float = float("nan")
    final_inner: dict = field(default_factory=dict)
    pair: dict = field(default_factory=dict)

    def outer_scores(self) -> dict:
        """Log name -> (F,) scores of the candidate chosen without that log."""
        return {name: self.scores[c][name] for name, c in self.chosen.items()}

    def outer_decisions(self) -> dict:
        """Log name -> (F,) bool failure decisions at the threshold calibrated without that log."""
        return {name: self.scores[c][name] >= self.threshold[name] for name, c in self.chosen.items()}


def nested_recipe(
    logs: list[LogSet],
    sims: dict,
    candidates=SCANNER_CANDIDATES,
    refs=("real", "correlative"),
    fit_ref: str = "real",
    min_failures: int = INNER_MIN_FAILURES,
    log: Callable[[str], None] | None = None,
    scores: dict | None = None,
    pair_scores: dict | None = None,
) -> RecipeResult:
    """Nested leave-one-log-out choice of the single-scanner recipe.

    Every candidate is fitted once on its simulated sets (labeled by ``fit_ref``; no real frame is ever
    trained on) and scores every log. For each outer log L, :func:`choose_recipe` picks the candidate and
    its threshold on the other logs only; L is scored by that choice. The final (shipped) choice is made
    the same way on every log. ``scores`` (candidate -> log -> scores) skips the fitting when given.

    A real-to-sim candidate (:func:`is_real_to_sim`) is fitted per held-out set of logs instead
    (:func:`real_to_sim_scores`): L is scored by it fitted without L's real-to-sim set, and within the
    choice for L each inner log j by it fitted without the sets of L and j, so that no log is ever
    scored, inside or outside, by a model that saw its building. ``pair_scores`` gives those inner
    scores when ``scores`` is given.
    """
    pair = dict(pair_scores or {})
    if scores is None:
        scores = {}
        for cand in candidates:
            if is_real_to_sim(cand):
                scores[cand], pair[cand] = real_to_sim_scores(cand, logs, sims, fit_ref)
            else:
                est = fit_candidate(cand, sims, fit_ref)
                scores[cand] = {L.name: score_log(est, L, COLUMN_SETS[cand.columns]) for L in logs}
            if log:
                log(f"fitted {cand.name}")
    missing = [c.name for c in scores if is_real_to_sim(c) and c not in pair]
    if missing:
        raise InputError(f"nested_recipe: no inner scores (pair_scores) of {', '.join(missing)}")
    out = RecipeResult(scores, pair=pair)
    for L in logs:
        inner = [s for s in logs if s.name != L.name]
        fold = {
            c: ({s.name: pair[c][(L.name, s.name)] for s in inner} if is_real_to_sim(c) else v)
            for c, v in scores.items()
        }
        out.chosen[L.name], out.threshold[L.name], out.inner[L.name] = choose_recipe(
            inner, fold, refs, min_failures
        )
        if log:
            log(f"outer {L.name}: {out.chosen[L.name].name} at {out.threshold[L.name]:g}")
    out.final, out.final_threshold, out.final_inner = choose_recipe(logs, scores, refs, min_failures)
    return out


def real_to_sim_scores(
    cand: Candidate, logs: list[LogSet], sims: dict, ref: str = "real"
) -> tuple[dict, dict]:
    """The scores of a real-to-sim candidate with the held-out logs' sets left out of its training.

    Returns
    -------
    ``(scores, pair)``: log name -> (F,) scores of the log by ``cand`` fitted without that log's set
    (:func:`training_sets` with ``exclude={log}``); and (k, j) -> (F_j,) scores of log j by ``cand``
    fitted without the sets of logs k and j (one fit for each pair, scoring both logs), for every two
    logs k != j.
    """
    cols = COLUMN_SETS[cand.columns]
    scores = {L.name: score_log(fit_candidate(cand, sims, ref, {L.name}), L, cols) for L in logs}
    pair = {}
    for a, A in enumerate(logs):
        for B in logs[a + 1 :]:
            est = fit_candidate(cand, sims, ref, {A.name, B.name})
            pair[(A.name, B.name)] = score_log(est, B, cols)
            pair[(B.name, A.name)] = score_log(est, A, cols)
    return scores, pair
