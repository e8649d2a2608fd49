"""Leave-one-family-out evaluation (``slamfd evaluate --lofo``): is a detector right where it was not trained?

Method (:func:`leave_one_family_out`), with a training set TRAIN and a test set TEST (TEST may be TRAIN
itself):

1. **Families of a sequence** (:func:`sequence_families`). A sequence *contains* its own family, the
   family of every one of its frames (a circuit's sections), and every family named by its ``params``
   under ``primitives`` or ``families``: a procedural world composed of the primitives of several
   families says so there, as a list of family names, a list of mappings with a ``family`` key, or a
   mapping whose keys are family names.
2. **Held out.** For every family F of TEST's frames: fit each method on the TRAIN frames of the
   sequences that do **not** contain F (so a random world built from F's primitives goes out of training
   with F), and decide the TEST frames *of* F (their own family is F). When TEST is TRAIN, those frames
   were never in training either.
3. **Seen** (in-domain). Beside it, each method fitted on every TRAIN frame decides the same frames. With a
   TEST of other environments (the quickstart's test split), the gap between the two measures how well the
   decision carries to a kind of environment never seen; with TEST = TRAIN the seen figure is a training
   accuracy and says little, so :func:`leave_one_family_out` leaves it out then.
4. **Scores.** Per family: the correct rate, the balanced accuracy (the mean of the recall of failure and
   of favorable over the classes present: on a family of one label it is that label's recall, so a
   constant answer cannot score well on every family at once) and the ROC AUC of the failure score where
   both labels occur. **Pooled** over every held-out frame (each frame is decided by the model that did not
   see its family): the balanced accuracy, the headline figure, and the plain correct rate. A family of
   one label rewards a constant answer with plain accuracy; pooled over families of both labels, balanced
   accuracy does not.

Determinism: every learner has ``random_state=0``; the fits are independent and run on one thread each
(``jobs`` of them at once), so the numbers do not depend on ``jobs``.

Library code: it raises :class:`slamfd.core.errors.InputError` and reports through an optional ``log``.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from slamfd.core.errors import InputError

from ..descriptors import DESCRIPTOR_NAMES
from ..learn.data import LearningSet, column_indices
from ..learn.methods import LEARNERS, METHOD_COLUMNS, TITLES, check_method, check_trainable
from ..rules import FAILURE, FAVORABLE
from .evaluate import failure_auc, markdown_table

#: Keys of a sequence's ``params`` that name the families whose primitives it is built from.
PRIMITIVE_KEYS = ("primitives", "families")


def _names(value) -> set[str]:
    """Family names in a ``primitives``/``families`` parameter value (see the module docstring)."""
    if value is None:
        return set()
    if isinstance(value, str):
        return {value}
    if isinstance(value, Mapping):
        return {str(k) for k in value}
    if isinstance(value, Sequence):
        out = set()
        for v in value:
            if isinstance(v, Mapping):
                if "family" in v:
                    out.add(str(v["family"]))
            elif v is not None:
                out.add(str(v))
        return out
    return {str(value)}


def primitive_families(params) -> set[str]:
    """The families a sequence's ``params`` (a mapping, or its YAML text) says it is built from.

    Examples
    --------
    >>> sorted(primitive_families("primitives: [tunnel, {family: urban, density: 2}]"))
    ['tunnel', 'urban']
    >>> sorted(primitive_families({"families": {"roadside": 0.5}, "spacing": 3}))
    ['roadside']
    >>> primitive_families("")
    set()
    """
    if isinstance(params, (str, bytes)):
        text = params.decode() if isinstance(params, bytes) else params
        try:
            params = yaml.safe_load(text) if text.strip() else {}
        except yaml.YAMLError:
            return set()
    if not isinstance(params, Mapping):
        return set()
    out: set[str] = set()
    for key in PRIMITIVE_KEYS:
        out |= _names(params.get(key))
    return out


def dataset_sequences(ls: LearningSet) -> list[dict] | None:
    """The ``/sequences`` table of the dataset ``ls`` was loaded from, or None when there is no such file."""
    from slamfd.core.dataset import open_dataset

    if not ls.path or not Path(ls.path).exists():
        return None
    with open_dataset(ls.path) as ds:
        return [dict(s) for s in ds.sequences]


def joined_sequences(sets: Sequence[LearningSet]) -> list[dict]:
    """The ``/sequences`` rows of several learning sets in the numbering of
    :func:`detector.learn.data.joined` (each set's sequences after those of the sets before; a set without
    a file gives empty rows)."""
    rows: list[dict] = []
    for s in sets:
        n = max(len(s.sequence_names), int(np.max(s.groups)) + 1 if len(s.groups) else 0)
        own = dataset_sequences(s) or []
        rows += [*own[:n], *[{}] * (n - len(own))]
    return rows


def sequence_families(ls: LearningSet, sequences: list[dict] | None = None) -> dict[int, frozenset]:
    """Sequence number -> every family the sequence contains (step 1 of the module docstring).

    Parameters
    ----------
    ls : the frames; ``ls.groups`` numbers their sequences.
    sequences : the ``/sequences`` rows (dicts with ``family`` and ``params``), indexed by sequence number;
        default: read from ``ls.path`` (none for a learning set without a file: frame families only).
    """
    if sequences is None:
        sequences = dataset_sequences(ls)
    out: dict[int, set[str]] = {}
    for g, fam in zip(ls.groups.tolist(), ls.family.tolist(), strict=True):
        out.setdefault(int(g), set()).add(str(fam))
    for g, fams in out.items():
        if sequences is not None and 0 <= g < len(sequences):
            row = sequences[g]
            if row.get("family"):
                fams.add(str(row["family"]))
            fams |= primitive_families(row.get("params", ""))
    return {g: frozenset(f) for g, f in out.items()}


def balanced_accuracy(y_true, y_pred) -> float:
    """Mean over the labels present in ``y_true`` of the share of their frames decided as such; NaN when
    empty. On one label only, that label's recall.

    Examples
    --------
    >>> balanced_accuracy(np.array([-1, -1, -1, 1]), np.array([-1, -1, -1, -1]))
    0.5
    >>> balanced_accuracy(np.array([1, 1]), np.array([1, -1]))
    0.5
    """
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    if len(y_true) == 0:
        return float("nan")
    recalls = [float(np.mean(y_pred[y_true == c] == c)) for c in (FAILURE, FAVORABLE) if np.any(y_true == c)]
    return float(np.mean(recalls))


@dataclass(frozen=True)
class FamilyScore:
    """One method on the frames of one held-out family."""

    family: str
    method: str
    test_frames: int
    failure_share: float
    train_frames: int  # training frames used without the family
    removed_sequences: int  # training sequences left out with it (its own and those built from it)
    accuracy: float
    balanced: float
    auc: float
    seen_accuracy: float | None  # the model trained with every family, on the same frames (None: not run)
    seen_balanced: float | None


@dataclass
class Lofo:
    """Every family's held-out scores and the pooled ones (see :func:`leave_one_family_out`)."""

    train: str
    test: str
    methods: list[str]
    families: list[str]
    scores: dict[tuple[str, str], FamilyScore] = field(default_factory=dict)
    decisions: dict[str, np.ndarray] = field(default_factory=dict)  # method -> held-out decision, test order
    seen_decisions: dict[str, np.ndarray] = field(default_factory=dict)
    #: method -> held-out failure score (test order; higher: more likely a failure), NaN off the families
    failure_scores: dict[str, np.ndarray] = field(default_factory=dict)
    y: np.ndarray | None = None  # the test labels of the held-out frames (test order)
    tested: np.ndarray | None = None  # bool: test frames of a held-out family (all, normally)
    seconds: float = 0.0
    gate: dict | None = None  # the rule in front of every learner ({"column", "k"}), or None
    recipe: dict | None = None  # the recipe run as the method RECIPE, or None

    def score(self, family: str, method: str) -> FamilyScore:
        """The score of ``method`` on the held-out ``family``."""
        return self.scores[(family, method)]

    def pooled(self, method: str, seen: bool = False) -> dict[str, float]:
        """``balanced`` and ``accuracy`` over every held-out frame (``seen``: of the in-domain model)."""
        d = (self.seen_decisions if seen else self.decisions).get(method)
        if d is None:
            return {"balanced": float("nan"), "accuracy": float("nan")}
        y, d = self.y[self.tested], d[self.tested]
        return {"balanced": balanced_accuracy(y, d), "accuracy": float(np.mean(d == y))}

    def worst(self, method: str) -> tuple[str, float]:
        """The family with the lowest held-out correct rate for ``method`` and that rate."""
        fam = min(self.families, key=lambda f: self.scores[(f, method)].accuracy)
        return fam, self.scores[(fam, method)].accuracy

    @property
    def has_seen(self) -> bool:
        """Whether the in-domain (every family seen) models were run too."""
        return bool(self.seen_decisions)


#: The pseudo-method of :func:`leave_one_family_out`'s ``recipe``: a shipped model's recipe (its learner,
#: vote, gate and decision threshold, on its own columns), fitted as ``slamfd train-default`` fits it.
RECIPE = "recipe"


def method_title(method: str) -> str:
    """The table title of ``method`` (a method name or :data:`RECIPE`)."""
    return "Recipe" if method == RECIPE else TITLES[method]


def _columns(method: str, ls: LearningSet, recipe: dict | None = None) -> list[int]:
    if method == RECIPE:
        from ..learn.data import expand_columns

        cols = expand_columns(recipe["columns"])
        missing = [c for c in cols if c not in ls.columns]
        if missing:
            raise InputError(
                f"the recipe reads the column {missing[0]!r}, which the training set lacks; load it with "
                "--columns"
            )
        return column_indices(cols, ls.columns)
    own = {**METHOD_COLUMNS, "rules": DESCRIPTOR_NAMES}
    cols = own.get(method) or ls.learner_columns
    missing = [c for c in cols if c not in ls.columns]
    if missing:
        raise InputError(
            f"method {method!r} reads the column {missing[0]!r}, which the training set lacks"
            + ("; load it with physics=True (evaluate --baselines)" if method in METHOD_COLUMNS else "")
        )
    return column_indices(cols, ls.columns)


def _fit_decide(method, X_train, y_train, X_test, gate=None, names=()):
    """Fit ``method`` (behind the rule ``gate`` over the columns ``names``, if given) and decide X_test."""
    from threadpoolctl import threadpool_limits

    from ..learn.methods import failure_score, fit_checked, make_estimator

    with threadpool_limits(1):
        est = make_estimator(method)
        if gate is not None:
            from ..learn.gate import gated

            est = gated(est, gate, names)
        est = fit_checked(est, X_train, y_train, method, "leave-one-family-out: ")
        return np.asarray(est.predict(X_test)), failure_score(est, X_test)


def _fit_decide_recipe(recipe: dict, names, X_train, y_train, X_test):
    """Fit ``recipe``'s estimator on the columns ``names`` and decide X_test: failure where its failure
    probability reaches the recipe's ``threshold`` (as the shipped model decides), else by its own
    ``predict``."""
    from threadpoolctl import threadpool_limits

    from ..learn.methods import failure_score
    from ..learn.predict import recipe_estimator

    with threadpool_limits(1):
        est = recipe_estimator(recipe, names).fit(X_train, y_train)
        score = failure_score(est, X_test)
        if recipe.get("threshold") is None:
            return np.asarray(est.predict(X_test)), score
        return np.where(score >= float(recipe["threshold"]), FAILURE, FAVORABLE), score


def _gated_methods(methods: list[str], gate: dict | None, cols: dict, columns) -> set[str]:
    """The methods that run behind ``gate``: every learner (the rules and baselines never).

    Raises
    ------
    InputError
        When a learner's columns lack the gate's column, or the gate is malformed.
    """
    if gate is None:
        return set()
    from ..learn.gate import gated

    out = set()
    for m in methods:
        if m in LEARNERS:
            names = [columns[i] for i in cols[m]]
            if isinstance(gate, dict) and "column" in gate and str(gate["column"]) not in names:
                raise InputError(
                    f"the gate reads the column {str(gate['column'])!r}, which {m!r} does not read "
                    "(load it with --columns)"
                )
            gated(None, gate, names)  # validates the gate (its k) against the columns
            out.add(m)
    return out


class _LofoFit(NamedTuple):
    """One fit: ``method`` trained on TRAIN's ``rows`` and decided on TEST's ``where`` (None: all frames);
    ``family`` is the family left out, None for the model that saw every family."""

    family: str | None
    method: str
    rows: np.ndarray | None
    where: np.ndarray | None


def _held_out_fits(
    train: LearningSet, test: LearningSet, families: list[str], methods: list[str], frame_sets: list
) -> list[_LofoFit]:
    """Every method without each family: trained on the frames whose sequence does not contain it
    (``frame_sets``: the families of every training frame's sequence), decided on that family's frames."""
    fits = []
    for fam in families:
        keep = np.flatnonzero([fam not in s for s in frame_sets])
        where = np.flatnonzero(test.family == fam)
        if len(keep) == 0:
            raise InputError(f"family {fam!r}: every training sequence contains it; nothing to train on")
        if len(np.unique(train.y[keep])) < 2 and any(m != "rules" for m in methods):
            raise InputError(
                f"{train.name} without family {fam!r}: every training frame is labeled "
                f"{int(train.y[keep][0]):+d}; a learner needs both failure and favorable frames"
            )
        for m in methods:  # before any fit: a fold too small for a method is one line, not a traceback
            check_trainable(m, train.y[keep], f"{train.name} without family {fam!r}: ")
        fits.extend(_LofoFit(fam, m, keep, where) for m in methods)
    return fits


def _run_lofo_fits(
    fits: list[_LofoFit],
    cols: dict,
    train: LearningSet,
    test: LearningSet,
    jobs: int,
    log,
    gate: dict | None = None,
    gated_methods=(),
    recipe: dict | None = None,
):
    """Every fit's ``(decisions, failure scores)``, ``jobs`` at a time, in the order of ``fits``."""
    from sklearn.utils.parallel import Parallel, delayed

    def job(f: _LofoFit):
        idx = cols[f.method]
        Xtr = train.X[:, idx] if f.rows is None else train.X[np.ix_(f.rows, idx)]
        ytr = train.y if f.rows is None else train.y[f.rows]
        Xte = test.X[:, idx] if f.where is None else test.X[np.ix_(f.where, idx)]
        if f.method == RECIPE:
            return delayed(_fit_decide_recipe)(recipe, [train.columns[i] for i in idx], Xtr, ytr, Xte)
        if f.method in gated_methods:
            names = [train.columns[i] for i in idx]
            return delayed(_fit_decide)(f.method, Xtr, ytr, Xte, gate, names)
        return delayed(_fit_decide)(f.method, Xtr, ytr, Xte)

    results = Parallel(n_jobs=max(int(jobs), 1), return_as="generator")(job(f) for f in fits)
    out = []
    for k, (f, res) in enumerate(zip(fits, results, strict=True), 1):
        out.append(res)
        if log:
            what = f"without {f.family}" if f.family is not None else "with every family"
            log(f"[{k}/{len(fits)}] {what}, {f.method}")
    return out


def _family_score(lo: Lofo, f: _LofoFit, train: LearningSet, test: LearningSet, score) -> FamilyScore:
    """The scores of one held-out fit ``f`` from ``lo``'s decisions (and its seen model's, if run) and the
    failure ``score`` (every TEST frame) of its method."""
    y, d = test.y[f.where], lo.decisions[f.method][f.where]
    sd = lo.seen_decisions.get(f.method)
    removed = len(np.unique(train.groups)) - len(np.unique(train.groups[f.rows]))
    return FamilyScore(
        family=f.family,
        method=f.method,
        test_frames=len(f.where),
        failure_share=float(np.mean(y == FAILURE)),
        train_frames=len(f.rows),
        removed_sequences=int(removed),
        accuracy=float(np.mean(d == y)),
        balanced=balanced_accuracy(y, d),
        auc=failure_auc(y, score[f.where]),
        seen_accuracy=None if sd is None else float(np.mean(sd[f.where] == y)),
        seen_balanced=None if sd is None else balanced_accuracy(y, sd[f.where]),
    )


def leave_one_family_out(
    train: LearningSet,
    test: LearningSet | None = None,
    methods=LEARNERS,
    seen: bool | None = None,
    train_sequences: list[dict] | None = None,
    jobs: int = 1,
    log: Callable[[str], None] | None = None,
    gate: dict | None = None,
    recipe: dict | None = None,
) -> Lofo:
    """Run the leave-one-family-out evaluation of the module docstring.

    Parameters
    ----------
    train : the training frames (every family).
    test : the frames to decide (default ``train``: each family's own frames, decided by a model trained
        without it).
    methods : method names (default the learners); ``rules`` learns nothing, so its held-out and seen
        decisions are the same.
    seen : also fit every method on all of ``train`` and score it on the same frames (default: only when
        ``test`` is another set than ``train``).
    train_sequences : the ``/sequences`` rows of ``train`` (default read from ``train.path``), whose
        ``params`` name the families a sequence is built from.
    jobs : fits run at once (processes); the results do not depend on it.
    log : optional callable told of every finished fit.
    gate : optional rule ``{"column": NAME, "k": K}`` in front of every learner (:func:`detector.learn.gate.
        gated`: failure where column NAME exceeds K, else the learner on the other columns), as the car
        recipe's ``gate``; the rules and baselines run without it.
    recipe : optional shipped-model recipe (:data:`detector.learn.predict.DEFAULT_RECIPE`-like: ``method``,
        ``params``, ``vote``, ``gate``, ``threshold``, ``columns``), run as one more method, :data:`RECIPE`,
        on its own columns (which ``train`` must hold), fitted as ``slamfd train-default`` fits it and
        deciding at its threshold; ``gate`` does not apply to it (it has its own).

    Raises
    ------
    InputError
        For unknown methods, different columns in ``train`` and ``test``, fewer than two families, a
        held-out training set of one label only, or a gate whose column a learner lacks.
    """
    t0 = time.perf_counter()
    same = test is None or test is train
    test = train if test is None else test
    seen = (not same) if seen is None else bool(seen)
    methods = [check_method(m) for m in methods] + ([RECIPE] if recipe is not None else [])
    if not methods or len(set(methods)) != len(methods):
        raise InputError("lofo: give each method once, at least one")
    if tuple(test.columns) != tuple(train.columns):
        raise InputError(
            f"test set {test.name!r} has the columns {','.join(test.columns)}, the training set "
            f"{','.join(train.columns)}"
        )
    families = sorted(set(test.family.tolist()))
    if len(set(train.family.tolist())) < 2:
        raise InputError(f"lofo: {train.name} has frames of one family only; nothing to leave out")
    contains = sequence_families(train, train_sequences)
    frame_sets = [contains[int(g)] for g in train.groups.tolist()]
    cols = {m: _columns(m, train, recipe) for m in methods}
    gated_methods = _gated_methods(methods, gate, cols, train.columns)
    fits = _held_out_fits(train, test, families, methods, frame_sets)
    if seen:
        fits += [_LofoFit(None, m, None, None) for m in methods]

    lo = Lofo(train=train.name, test=test.name, methods=methods, families=families, gate=gate, recipe=recipe)
    lo.y = test.y.copy()
    lo.tested = np.isin(test.family, families)
    held = {m: np.zeros(len(test), dtype=np.int64) for m in methods}
    held_score = {m: np.full(len(test), np.nan) for m in methods}
    results = _run_lofo_fits(fits, cols, train, test, jobs, log, gate, gated_methods, recipe)
    for f, (decision, score) in zip(fits, results, strict=True):
        if f.family is None:
            lo.seen_decisions[f.method] = decision
        else:
            held[f.method][f.where], held_score[f.method][f.where] = decision, score
    lo.decisions, lo.failure_scores = held, held_score
    for f in fits:
        if f.family is not None:
            lo.scores[(f.family, f.method)] = _family_score(lo, f, train, test, held_score[f.method])
    lo.seconds = time.perf_counter() - t0
    return lo


# ---------------------------------------------------------------------------------------------- tables


def _md(v, spec=".1f") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return format(v, spec) if isinstance(v, float) else str(v)


def _pct(v):
    return None if v is None else 100.0 * v


def table_rows(lo: Lofo) -> tuple[list[str], list[list]]:
    """The CSV table: one row per family and method, then a ``pooled`` row per method.

    Columns: family, method, test frames, failure (%), training frames used, sequences removed, held-out
    correct (%), held-out balanced (%), held-out ROC AUC, seen correct (%), seen balanced (%), and the rule
    the method ran behind (``COLUMN > K``; empty when it ran without one).
    """
    rule = f"{lo.gate['column']} > {float(lo.gate['k']):g}" if lo.gate else ""
    own = (lo.recipe or {}).get("gate")
    rules = {m: rule if m in LEARNERS else "" for m in lo.methods}
    if RECIPE in rules and isinstance(own, dict):
        rules[RECIPE] = f"{own['column']} > {float(own['k']):g}"
    header = [
        "family",
        "method",
        "test frames",
        "failure (%)",
        "train frames",
        "sequences removed",
        "held-out correct (%)",
        "held-out balanced (%)",
        "held-out ROC AUC",
        "seen correct (%)",
        "seen balanced (%)",
        "gate",
    ]
    rows = []
    for fam in lo.families:
        for m in lo.methods:
            s = lo.score(fam, m)
            rows.append(
                [
                    fam,
                    m,
                    s.test_frames,
                    100.0 * s.failure_share,
                    s.train_frames,
                    s.removed_sequences,
                    100.0 * s.accuracy,
                    100.0 * s.balanced,
                    s.auc,
                    _pct(s.seen_accuracy),
                    _pct(s.seen_balanced),
                    rules[m],
                ]
            )
    n = int(lo.tested.sum())
    fail = 100.0 * float(np.mean(lo.y[lo.tested] == FAILURE)) if n else float("nan")
    for m in lo.methods:
        p, q = lo.pooled(m), lo.pooled(m, seen=True) if lo.has_seen else None
        rows.append(
            [
                "pooled",
                m,
                n,
                fail,
                None,
                None,
                100.0 * p["accuracy"],
                100.0 * p["balanced"],
                None,
                None if q is None else 100.0 * q["accuracy"],
                None if q is None else 100.0 * q["balanced"],
                rules[m],
            ]
        )
    return header, rows


def family_rows(lo: Lofo) -> tuple[list[str], list[list]]:
    """Per family (rows) and method (columns): the held-out correct rate (%), with the seen one in
    parentheses when it was run, as text; then the pooled balanced accuracy and the pooled correct rate."""
    header = ["family", "test frames", "failure (%)", *[method_title(m) for m in lo.methods]]
    rows = []
    for fam in lo.families:
        first = lo.score(fam, lo.methods[0])
        cells = []
        for m in lo.methods:
            s = lo.score(fam, m)
            seen = f" ({100 * s.seen_accuracy:.1f})" if s.seen_accuracy is not None else ""
            cells.append(f"{100 * s.accuracy:.1f}{seen}")
        rows.append([fam, first.test_frames, _md(100.0 * first.failure_share), *cells])
    n = int(lo.tested.sum())
    for what in ("balanced", "accuracy"):
        cells = []
        for m in lo.methods:
            seen = f" ({100 * lo.pooled(m, True)[what]:.1f})" if lo.has_seen else ""
            cells.append(f"{100 * lo.pooled(m)[what]:.1f}{seen}")
        label = "pooled balanced accuracy" if what == "balanced" else "pooled correct rate"
        rows.append([label, n, "", *cells])
    return header, rows


def family_markdown(lo: Lofo) -> str:
    """:func:`family_rows` as a markdown table."""
    header, rows = family_rows(lo)
    return markdown_table(
        header, [[f"`{r[0]}`" if not str(r[0]).startswith("pooled") else f"**{r[0]}**", *r[1:]] for r in rows]
    )


def title(lo: Lofo) -> str:
    """The caption of the leave-one-family-out table of ``lo``."""
    seen = "; in parentheses the model trained with every family (seen)" if lo.has_seen else ""
    gate = (
        f"; every learner behind the rule {lo.gate['column']} > {float(lo.gate['k']):g} (failure)"
        if lo.gate
        else ""
    )
    return (
        f"Leave-one-family-out: correct rate (%) on each family's frames of {lo.test}, by a model trained on "
        f"{lo.train} without the family and without every sequence built from its primitives{seen}{gate}"
    )


def write_lofo(lo: Lofo, out) -> list[Path]:
    """``out/lofo.csv`` (every score) and ``out/lofo.md`` (:func:`family_markdown`)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    header, rows = table_rows(lo)
    path = out / "lofo.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow(
                [
                    ""
                    if v is None or (isinstance(v, float) and math.isnan(v))
                    else (f"{v:.4f}" if isinstance(v, float) else v)
                    for v in r
                ]
            )
    md = out / "lofo.md"
    md.write_text(f"### {title(lo)}\n\n{family_markdown(lo)}\n")
    return [path, md]
