"""Ablation of the descriptor sets: which descriptors does the failure decision need?

Method (:func:`ablate`), with a training set TRAIN and a test set TEST:

1. **Sets.** Build the descriptor sets (:func:`descriptor_sets`): ``all`` (the 20 descriptors, the baseline);
   for every group ``G`` of :data:`GROUPS`, ``without G`` (all columns minus G's: leave-one-group-out)
   and ``only G`` (G's columns alone: single-group); then the user's named sets, if any
   (:func:`load_sets_file`, a YAML mapping ``name: [d1, d2, ...]``).
2. **Set runs.** For every set and every learner: fit the learner (its default hyper-parameters, see
   :mod:`detector.learn.methods`) on TRAIN's frames restricted to the set's columns, decide TEST's frames,
   and record the correct classification rate and the ROC AUC of the failure score (failure as the
   positive class, :func:`detector.experiments.evaluate.failure_auc`). The method ``rules`` learns nothing
   and reads exactly the 20 descriptors: it runs on the sets of all 20 columns only (``all``, and a user
   set that lists all 20 in order), never on subsets.
3. **Group effects.** For every group, the drop of the correct rate when the group is left out (``all``
   minus ``without G``, in percentage points), its mean and maximum over the learners, and the mean rate
   of ``only G`` (:meth:`Ablation.group_effects`). The group whose removal costs most is the one the
   decision needs most; the best ``only`` group is the one that says most on its own.
4. **Leave-one-family-out** (unless ``family=False``). For every scene family ``F`` of TEST: fit each
   learner on the TRAIN frames that are *not* of family F (all 20 columns), decide the TEST frames of F,
   and record the rate. Beside it, the *seen* rate: the ``all`` model's rate on the same frames, trained
   with F (TEST's environments are new in both cases, only the family is seen or not). The gap measures
   how well the decision generalizes to a kind of environment never seen. A family that is only in TRAIN
   cannot be tested and is skipped. The rules learn nothing, so their two rates are equal.
5. **Permutation importance** (unless ``repeats=0``), for **every** method of the run, of its ``all``
   model: :func:`sklearn.inspection.permutation_importance` on TEST, scored by the correct rate, with
   ``repeats`` shuffles of each descriptor; reported as the mean ± standard deviation of the drop of the
   correct rate, in percentage points. Descriptors that carry the same information (a count and its
   cardinal, d5 and d6 = d3 - d4) mask each other here, since the model still sees the twin: a descriptor
   unimportant by permutation may still belong to a group whose removal hurts (step 3), which is why the
   two are reported together.

Determinism: every learner has ``random_state=0`` (:data:`detector.learn.methods.DEFAULTS`), and the
permutations use ``random_state=0``; the numbers do not depend on ``jobs`` (each fit runs on one thread,
:func:`threadpoolctl.threadpool_limits`, and fits are independent).

Cost: 1 + 2 x 9 sets and up to 8 families make about 27 fits per learner. On the ``fd`` training split
(15,686 frames) a fit takes about 0.2 s (logistic), 2 s (mlp, hgb), 3 s (forest), 15 to 20 s (adaboost,
ensemble-mlp), on one thread; ``jobs`` runs that many fits at once. The default run there (6 learners,
162 fits, 5 shuffles) took 12 min of CPU, 57 % of it in ensemble-mlp and 26 % in adaboost; without those
two it is about a sixth. Leave out the slow learners (``methods``) or the family runs (``family=False``)
for a quick look.

Descriptor groups (:data:`GROUPS`; numbering of :mod:`detector.descriptors`). The groups **overlap**: a
descriptor can be in several (d17 is a count and a parallelism descriptor; d7 a count and a line-segment
descriptor), so ``without counts`` also removes part of the parallelism and concentricity groups, and the
drops of two groups do not add up.

=================  ==========================================  ==========================================
group              columns                                     what it is
=================  ==========================================  ==========================================
``counts``         d3 d4 d5 d7 d9 d11 d13 d15 d17 d19          how many: points, isolated points, elements,
                                                               and the elements of every class (odd from d5)
``cardinals``      d6 d8 d10 d12 d14 d16 d18 d20               how many points those elements hold (the even
                                                               descriptors from d6)
``parallelism``    d1 d17 d18                                  max incline difference, parallel segments
``concentricity``  d2 d19 d20                                  large-arc centres' diameter, concentric arcs
``line-segment``   d7 d8                                       line-segments and their cardinal
``circle-arc``     d9 d10                                      circle-arcs and their cardinal
``smooth-curve``   d11 d12                                     smooth-curves and their cardinal
``noisy-curve``    d13 d14                                     noisy-curves and their cardinal
``non-qualified``  d15 d16                                     non-qualified elements and their cardinal
=================  ==========================================  ==========================================

``counts`` and ``cardinals`` together are d3..d20, everything but the two geometric descriptors d1 and d2.

Library code only: it raises :class:`slamfd.core.errors.InputError` on bad input and reports progress through
an optional ``log`` callable; ``slamfd ablate`` (:mod:`.ablate_commands`) prints.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from slamfd.core.errors import InputError

from ..descriptors import DESCRIPTOR_NAMES
from ..learn.data import LearningSet, column_indices
from ..learn.methods import LEARNERS, TITLES, check_method
from .evaluate import failure_auc, markdown_table
from .names import GROUPS  # the documented descriptor groups (see the module docstring); they overlap

#: Random state of the permutations (the learners' own is in their defaults, also 0).
RANDOM_STATE = 0

#: Rough relative cost of one fit on 10,000 frames of 20 columns, to start the slow fits first.
_COST = {"ensemble-mlp": 14.0, "adaboost": 11.0, "forest": 2.0, "hgb": 1.5, "mlp": 1.3, "logistic": 0.1}
_TREES = ("adaboost", "forest", "hgb")


# ------------------------------------------------------------------------------------------------ sets


@dataclass(frozen=True)
class DescriptorSet:
    """A named list of descriptor columns to train and test on.

    Attributes
    ----------
    name : ``all``, ``without G``, ``only G`` or the user's name.
    kind : ``all``, ``without``, ``only`` or ``user``.
    group : the group G of a ``without``/``only`` set, else empty.
    columns : the descriptor columns, in the order the learner reads them.
    """

    name: str
    kind: str
    group: str
    columns: tuple[str, ...]

    @property
    def full(self) -> bool:
        """Whether this is exactly the 20 descriptors in order (the rules can run on it)."""
        return self.columns == DESCRIPTOR_NAMES


def descriptor_sets(
    user: dict[str, tuple[str, ...]] | None = None,
    groups: dict[str, tuple[str, ...]] | None = None,
    columns: tuple[str, ...] = DESCRIPTOR_NAMES,
) -> list[DescriptorSet]:
    """The sets of step 1: ``all``, ``without G`` for every group, ``only G`` for every group, then ``user``.

    Parameters
    ----------
    user : name -> columns, the user's sets (see :func:`load_sets_file`), appended in their order.
    groups : the groups (default :data:`GROUPS`).
    columns : every column (default d1..d20); the ``without``/``only`` sets keep this order.

    Raises
    ------
    InputError
        For a user set named like a built-in set, or a group column not in ``columns``.
    """
    groups = GROUPS if groups is None else groups
    columns = tuple(columns)
    sets = [DescriptorSet("all", "all", "", columns)]
    for g, cols in groups.items():
        column_indices(cols, columns)  # every group column exists
        sets.append(DescriptorSet(f"without {g}", "without", g, tuple(c for c in columns if c not in cols)))
    for g, cols in groups.items():
        sets.append(DescriptorSet(f"only {g}", "only", g, tuple(c for c in columns if c in cols)))
    taken = {s.name for s in sets}
    for name, cols in (user or {}).items():
        if name in taken:
            raise InputError(f"set {name!r}: the name of a built-in set; choose another name")
        sets.append(DescriptorSet(name, "user", "", tuple(cols)))
        taken.add(name)
    return sets


def load_sets_file(path, columns: tuple[str, ...] = DESCRIPTOR_NAMES) -> dict[str, tuple[str, ...]]:
    """Read a YAML file of named descriptor sets, ``{name: [column, ...], ...}``, and validate it.

    Example file::

        geometry: [d1, d2]
        counts_only: [d3, d4]

    Raises
    ------
    InputError
        On one line that names the file, the set and the bad value: an unreadable file, invalid YAML, a top
        level that is not a non-empty mapping, a set that is not a non-empty list, an unknown or repeated
        column, or a name of a built-in set.
    """
    import yaml

    from slamfd.core import yamlload

    try:
        text = Path(path).read_text()
    except OSError as err:
        raise InputError(f"{path}: cannot read the sets file: {err.strerror or err}") from None
    try:
        data = yamlload.load(text)
    except yaml.YAMLError as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"{path}: not valid YAML: {first}") from None
    if not isinstance(data, dict) or not data:
        kind = "empty" if data is None or data == {} else f"a {type(data).__name__}"
        raise InputError(
            f"{path}: must be a mapping of set name to a list of descriptor columns "
            f"(for example 'geometry: [d1, d2]'), but was {kind}"
        )
    builtin = {s.name for s in descriptor_sets(columns=columns)} if columns == DESCRIPTOR_NAMES else set()
    out: dict[str, tuple[str, ...]] = {}
    for name, cols in data.items():
        if not isinstance(name, str) or not name.strip():
            raise InputError(f"{path}: set {name!r}: a set name must be a non-empty string")
        if name in builtin:
            raise InputError(f"{path}: set {name!r}: the name of a built-in set; choose another name")
        if not isinstance(cols, list) or not cols:
            raise InputError(
                f"{path}: set {name!r}: must be a non-empty list of descriptor columns, but was {cols!r}"
            )
        for c in cols:
            if not isinstance(c, str) or c not in columns:
                raise InputError(
                    f"{path}: set {name!r}: unknown descriptor column {c!r}; columns: {','.join(columns)}"
                )
        dup = next((c for c in cols if cols.count(c) > 1), None)
        if dup is not None:
            raise InputError(f"{path}: set {name!r}: column {dup!r} is listed twice")
        out[name] = tuple(cols)
    return out


# --------------------------------------------------------------------------------------------- results


@dataclass
class SetResult:
    """One learner trained and tested on one descriptor set."""

    set: DescriptorSet
    method: str
    accuracy: float  # correct rate, a fraction
    auc: float  # ROC AUC of the failure score, NaN with one class in the test set
    frames: int  # test frames
    decision: np.ndarray = field(repr=False)
    seconds: float = 0.0


@dataclass
class FamilyResult:
    """One learner trained without one family and tested on that family's test frames."""

    family: str
    method: str
    train_frames: int  # training frames used (those not of the family)
    removed: int  # training frames of the family, left out
    test_frames: int
    failure_share: float  # share of the test frames labeled failure
    accuracy: float  # held out
    seen_accuracy: float  # the ``all`` model (trained with the family) on the same frames


@dataclass
class Importance:
    """Permutation importance of one descriptor for one method's ``all`` model, in correct-rate fractions."""

    method: str
    column: str
    mean: float
    std: float


@dataclass
class Ablation:
    """Everything :func:`ablate` measured."""

    train: str
    test: str
    train_frames: int
    test_frames: int
    methods: list[str]
    sets: list[DescriptorSet]
    results: dict[tuple[str, str], SetResult] = field(default_factory=dict)  # (set name, method)
    families: list[FamilyResult] = field(default_factory=list)
    importances: list[Importance] = field(default_factory=list)
    repeats: int = 0
    seconds: float = 0.0

    def result(self, set_name: str, method: str) -> SetResult | None:
        """The run of ``method`` on the set named ``set_name`` (None where the method does not apply)."""
        return self.results.get((set_name, method))

    @property
    def learners(self) -> list[str]:
        """The methods other than the rules, in run order."""
        return [m for m in self.methods if m != "rules"]

    def best_learner(self) -> str:
        """The method with the best correct rate on ``all`` (learners before the rules; ties: the first)."""
        pool = self.learners or self.methods
        return max(pool, key=lambda m: self.results[("all", m)].accuracy)

    def group_effects(self) -> list[dict]:
        """Step 3, one dict per group, the largest mean drop first: ``group``, ``columns``, ``mean_drop`` and
        ``max_drop`` (percentage points of correct rate lost without the group, over the learners),
        ``max_method`` (the learner losing most), ``only_rate`` (mean rate of the group alone, %)."""
        rows = []
        learners = self.learners
        for s in self.sets:
            if s.kind != "without" or not learners:
                continue
            base = {m: self.results[("all", m)].accuracy for m in learners}
            drops = {m: 100.0 * (base[m] - self.results[(s.name, m)].accuracy) for m in learners}
            only = [self.results[(f"only {s.group}", m)].accuracy for m in learners]
            worst = max(learners, key=lambda m: drops[m])
            rows.append(
                {
                    "group": s.group,
                    "columns": next(o.columns for o in self.sets if o.name == f"only {s.group}"),
                    "mean_drop": float(np.mean(list(drops.values()))),
                    "max_drop": drops[worst],
                    "max_method": worst,
                    "only_rate": 100.0 * float(np.mean(only)),
                }
            )
        rows.sort(key=lambda r: -r["mean_drop"])
        return rows

    def importance(self, method: str) -> dict[str, Importance]:
        """Permutation importance of each column for ``method``, by column name."""
        return {i.column: i for i in self.importances if i.method == method}


# -------------------------------------------------------------------------------------------- running


class _Fit(NamedTuple):
    """One fit of the run: ``method`` trained on TRAIN's ``rows`` and decided on TEST's ``where``, both
    restricted to the ``columns`` (indices into the learning sets' columns)."""

    kind: str  # "set" (step 2) or "family" (step 4)
    key: str  # the set's name or the family left out
    method: str
    rows: np.ndarray | None  # TRAIN rows; None: all
    columns: list[int]
    where: np.ndarray | None  # TEST rows; None: all
    repeats: int  # permutation-importance shuffles, 0 for none


class _Outcome(NamedTuple):
    """What one fit gives (:func:`_fit_decide`)."""

    decision: np.ndarray  # (frames,) +1 / -1 per TEST frame
    score: np.ndarray  # (frames,) failure score
    importance: tuple[np.ndarray, np.ndarray] | None  # mean and std drop per column, or None
    seconds: float


def _fit_decide(method, X_train, y_train, X_test, y_test, repeats) -> _Outcome:
    """One fit, on one thread: decisions, failure scores, permutation importances (or None), seconds."""
    from threadpoolctl import threadpool_limits

    from ..learn.methods import failure_score, fit_checked, make_estimator

    t0 = time.perf_counter()
    with threadpool_limits(1):
        est = fit_checked(make_estimator(method), X_train, y_train, method, "ablate: ")
        decision = np.asarray(est.predict(X_test))
        score = failure_score(est, X_test)
        imp = None
        if repeats:
            from sklearn.inspection import permutation_importance

            r = permutation_importance(
                est, X_test, y_test, scoring="accuracy", n_repeats=repeats, random_state=RANDOM_STATE
            )
            imp = (np.asarray(r.importances_mean), np.asarray(r.importances_std))
    return _Outcome(decision, score, imp, time.perf_counter() - t0)


def _both_classes(y: np.ndarray, what: str) -> None:
    if len(np.unique(y)) < 2:
        raise InputError(
            f"{what}: the training frames are all labeled {int(y[0]):+d}; a learner needs both failure "
            f"and favorable frames"
        )


def _cost(method: str, rows: int, cols: int, repeats: int) -> float:
    w = _COST.get(method, 0.01) * rows / 1e4
    if method in _TREES:
        w *= max(cols, 1) / 20
    return w * (1 + 0.05 * repeats)


def _check_run(train: LearningSet, test: LearningSet, methods, repeats: int) -> list[str]:
    """Step 0: the checked method names; raises InputError on what :func:`ablate` refuses."""
    methods = [check_method(m) for m in methods]
    if not methods:
        raise InputError("ablate: no methods to run")
    if len(set(methods)) != len(methods):
        raise InputError("ablate: a method is listed twice")
    if tuple(test.columns) != tuple(train.columns):
        raise InputError(
            f"test set {test.name!r} has the columns {','.join(test.columns)}, the training set "
            f"{','.join(train.columns)}"
        )
    if len(train) == 0 or len(test) == 0:
        raise InputError(f"ablate: {'training' if len(train) == 0 else 'test'} set has no frames")
    if repeats < 0:
        raise InputError(f"repeats: must be >= 0, but was {repeats}")
    if "rules" in methods and tuple(train.columns) != DESCRIPTOR_NAMES:
        raise InputError("method 'rules' reads exactly the 20 descriptors d1..d20; load all of them")
    if any(m != "rules" for m in methods):
        _both_classes(train.y, train.name)
    return methods


def _set_fits(sets: list[DescriptorSet], methods: list[str], columns, repeats: int) -> list[_Fit]:
    """Step 2's fits: every method on every set (the rules on the full sets only), all frames; the
    permutation importance on ``all`` only."""
    fits = []
    for s in sets:
        idx = column_indices(s.columns, columns)
        for m in methods:
            if m == "rules" and not s.full:
                continue
            fits.append(_Fit("set", s.name, m, None, idx, None, repeats if s.kind == "all" else 0))
    return fits


def _family_fits(
    train: LearningSet, test: LearningSet, families: list[str], methods: list[str]
) -> list[_Fit]:
    """Step 4's fits: every method on all columns, trained without each family and tested on its frames."""
    fits = []
    all_idx = list(range(len(train.columns)))
    for fam in families:
        keep = np.flatnonzero(train.family != fam)
        if len(keep) == 0:
            raise InputError(f"family {fam!r}: every training frame is of that family; nothing to train on")
        if any(m != "rules" for m in methods):
            _both_classes(train.y[keep], f"{train.name} without family {fam!r}")
        where = np.flatnonzero(test.family == fam)
        fits.extend(_Fit("family", fam, m, keep, all_idx, where, 0) for m in methods)
    return fits


def _fit_arrays(fit: _Fit, train: LearningSet, test: LearningSet):
    """``X_train, y_train, X_test, y_test`` of one fit."""
    Xtr = train.X[:, fit.columns] if fit.rows is None else train.X[np.ix_(fit.rows, fit.columns)]
    ytr = train.y if fit.rows is None else train.y[fit.rows]
    Xte = test.X[:, fit.columns] if fit.where is None else test.X[np.ix_(fit.where, fit.columns)]
    yte = test.y if fit.where is None else test.y[fit.where]
    return Xtr, ytr, Xte, yte


def _run_fits(fits: list[_Fit], train: LearningSet, test: LearningSet, jobs: int, log) -> list[_Outcome]:
    """Run every fit, ``jobs`` at a time, the costliest first; the outcomes in the order of ``fits``."""
    from sklearn.utils.parallel import Parallel, delayed

    def cost(f: _Fit) -> float:
        return _cost(f.method, len(train) if f.rows is None else len(f.rows), len(f.columns), f.repeats)

    order = sorted(range(len(fits)), key=lambda i: -cost(fits[i]))
    out: dict[int, _Outcome] = {}
    runs = Parallel(n_jobs=max(int(jobs), 1), return_as="generator")(
        delayed(_fit_decide)(fits[i].method, *_fit_arrays(fits[i], train, test), fits[i].repeats)
        for i in order
    )
    for k, (i, res) in enumerate(zip(order, runs, strict=True), 1):
        out[i] = res
        if log:
            f = fits[i]
            y = test.y if f.where is None else test.y[f.where]
            rate = 100.0 * float(np.mean(res.decision == y))
            what = f.key if f.kind == "set" else f"without family {f.key}"
            log(f"[{k}/{len(fits)}] {what}, {f.method}: {rate:.2f} % correct ({res.seconds:.1f} s)")
    return [out[i] for i in range(len(fits))]


def _collect_sets(ab: Ablation, fits: list[_Fit], outcomes: list[_Outcome], test: LearningSet) -> None:
    """Step 2's results and step 5's importances into ``ab``."""
    by_name = {s.name: s for s in ab.sets}
    for f, res in zip(fits, outcomes, strict=True):
        if f.kind != "set":
            continue
        s = by_name[f.key]
        ab.results[(s.name, f.method)] = SetResult(
            set=s,
            method=f.method,
            accuracy=float(np.mean(res.decision == test.y)),
            auc=failure_auc(test.y, res.score),
            frames=len(test),
            decision=res.decision,
            seconds=float(res.seconds),
        )
        if res.importance is not None:
            mean, std = res.importance
            for c, mu, sd in zip(s.columns, mean, std, strict=True):
                ab.importances.append(Importance(f.method, c, float(mu), float(sd)))


def _collect_families(
    ab: Ablation, fits: list[_Fit], outcomes: list[_Outcome], train: LearningSet, test: LearningSet
) -> None:
    """Step 4's results into ``ab``, beside the ``all`` model's rate on the same frames (needs step 2's)."""
    for f, res in zip(fits, outcomes, strict=True):
        if f.kind != "family":
            continue
        y = test.y[f.where]
        seen = ab.results[("all", f.method)].decision[f.where]
        ab.families.append(
            FamilyResult(
                family=f.key,
                method=f.method,
                train_frames=len(f.rows),
                removed=len(train) - len(f.rows),
                test_frames=len(f.where),
                failure_share=float(np.mean(y == -1)),
                accuracy=float(np.mean(res.decision == y)),
                seen_accuracy=float(np.mean(seen == y)),
            )
        )


def ablate(
    train: LearningSet,
    test: LearningSet,
    methods=LEARNERS,
    user_sets: dict[str, tuple[str, ...]] | None = None,
    repeats: int = 5,
    family: bool = True,
    jobs: int = 1,
    log: Callable[[str], None] | None = None,
) -> Ablation:
    """Run the ablation of the module docstring.

    Parameters
    ----------
    train, test : learning sets with the same columns (normally all 20 descriptors).
    methods : method names (default every learner); ``rules`` runs on the full sets only.
    user_sets : name -> columns, extra sets (:func:`load_sets_file`).
    repeats : shuffles per descriptor of the permutation importance; 0 skips it.
    family : run leave-one-family-out.
    jobs : fits run at once (processes); the results do not depend on it.
    log : optional callable told of every finished fit.

    Raises
    ------
    InputError
        For unknown methods or columns, different columns in ``train`` and ``test``, or training frames of
        one label only.
    """
    t_start = time.perf_counter()
    methods = _check_run(train, test, methods, repeats)
    groups = {g: cols for g, cols in GROUPS.items() if set(cols) <= set(train.columns)}
    sets = descriptor_sets(user=user_sets, groups=groups, columns=tuple(train.columns))
    ab = Ablation(
        train=train.name,
        test=test.name,
        train_frames=len(train),
        test_frames=len(test),
        methods=methods,
        sets=sets,
        repeats=int(repeats),
    )
    families = sorted(set(test.family.tolist())) if family else []
    fits = _set_fits(sets, methods, train.columns, repeats) + _family_fits(train, test, families, methods)
    if log:
        log(
            f"{len(fits)} fits ({len(sets)} sets, {len(families)} families, {len(methods)} methods) on "
            f"{len(train)} training frames, {jobs} at a time"
        )
    outcomes = _run_fits(fits, train, test, jobs, log)
    _collect_sets(ab, fits, outcomes, test)
    _collect_families(ab, fits, outcomes, train, test)
    ab.seconds = time.perf_counter() - t_start
    return ab


# --------------------------------------------------------------------------------------------- tables


@dataclass(frozen=True)
class Table:
    """One table: ``rows`` go to the CSV (floats exactly, None/NaN as an empty cell), ``md`` is markdown."""

    stem: str
    title: str
    header: list[str]
    rows: list[list]
    md: str


def _pct(v: float | None) -> float | None:
    return None if v is None else 100.0 * v


def _md(v, spec: str = ".2f") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return format(v, spec) if isinstance(v, float) else str(v)


def _result_value(ab: Ablation, s: DescriptorSet, m: str, what: str) -> float | None:
    r = ab.result(s.name, m)
    if r is None:
        return None
    return 100.0 * r.accuracy if what == "rate" else r.auc


def table_sets(ab: Ablation) -> Table:
    """The table of the descriptor sets of ``ab``: name, kind, group and columns."""
    header = ["set", "kind", "group", "columns", "column names"]
    rows = [[s.name, s.kind, s.group, len(s.columns), " ".join(s.columns)] for s in ab.sets]
    return Table("sets", "The descriptor sets", header, rows, markdown_table(header, rows))


def table_rates(ab: Ablation, what: str = "rate") -> Table:
    """``what="rate"``: correct rate (%) per set and method; ``"auc"``: ROC AUC of the failure score."""
    header = ["set", "kind", "columns", *ab.methods]
    rows = [
        [s.name, s.kind, len(s.columns), *[_result_value(ab, s, m, what) for m in ab.methods]]
        for s in ab.sets
    ]
    md_rows = []
    for s, r in zip(ab.sets, rows, strict=True):
        cells = []
        for m, v in zip(ab.methods, r[3:], strict=True):
            if v is None or what == "auc" or s.kind == "all":
                cells.append(_md(v, ".4f" if what == "auc" else ".2f"))
            else:
                cells.append(f"{v:.2f} ({v - _result_value(ab, ab.sets[0], m, 'rate'):+.2f})")
        md_rows.append([f"`{s.name}`", s.kind, len(s.columns), *cells])
    md_header = ["set", "kind", "columns", *[TITLES[m] for m in ab.methods]]
    if what == "auc":
        title = "ROC AUC of the failure score per descriptor set and method (failure positive)"
        return Table("roc_auc", title, header, rows, markdown_table(md_header, md_rows))
    title = (
        f"Correct classification rate (%) per descriptor set and method, trained on {ab.train}, tested on "
        f"{ab.test}; in parentheses the change from `all`, in percentage points"
    )
    return Table("correct_rate", title, header, rows, markdown_table(md_header, md_rows))


def table_groups(ab: Ablation) -> Table:
    """The table of each descriptor group's effect: the drop in correct rate without it, its rate alone."""
    header = ["group", "columns", "mean drop without (pp)", "max drop without (pp)", "learner"]
    header.append("only rate (%)")
    rows = [
        [g["group"], " ".join(g["columns"]), g["mean_drop"], g["max_drop"], g["max_method"], g["only_rate"]]
        for g in ab.group_effects()
    ]
    md_rows = [[f"`{r[0]}`", r[1], _md(r[2]), _md(r[3]), TITLES[r[4]], _md(r[5])] for r in rows]
    title = (
        "Group effects over the learners: the drop of the correct rate when the group is left out "
        "(`all` minus `without G`, percentage points; the largest first) and the mean rate of the group alone"
    )
    return Table("groups", title, header, rows, markdown_table(header, md_rows))


def table_family(ab: Ablation) -> Table:
    """The table of each family's correct rate held out and seen, with its test and train frame counts."""
    fams = sorted({f.family for f in ab.families})
    by = {(f.family, f.method): f for f in ab.families}
    header = ["family", "test frames", "failure (%)", "train frames used", "train frames removed"]
    for m in ab.methods:
        header += [f"{m} held out (%)", f"{m} seen (%)"]
    rows, md_rows = [], []
    for fam in fams:
        first = by[(fam, ab.methods[0])]
        row = [fam, first.test_frames, 100.0 * first.failure_share, first.train_frames, first.removed]
        cells = []
        for m in ab.methods:
            f = by[(fam, m)]
            row += [100.0 * f.accuracy, 100.0 * f.seen_accuracy]
            cells.append(f"{100 * f.accuracy:.2f} ({100 * f.seen_accuracy:.2f})")
        rows.append(row)
        md_rows.append([f"`{fam}`", row[1], _md(row[2], ".1f"), row[3], row[4], *cells])
    md_header = [
        "family",
        "test frames",
        "failure (%)",
        "trained on",
        "removed",
        *[TITLES[m] for m in ab.methods],
    ]
    title = (
        "Leave-one-family-out: correct rate (%) on the test frames of each family, trained without it; in "
        "parentheses the rate of the model trained with it (`all`)"
    )
    return Table("family", title, header, rows, markdown_table(md_header, md_rows))


def table_importance(ab: Ablation) -> Table:
    """The table of each column's permutation importance (pp of correct rate), by method."""
    methods = [m for m in ab.methods if ab.importance(m)]
    header = ["column", "groups", "mean over methods (pp)"]
    for m in methods:
        header += [f"{m} mean (pp)", f"{m} std (pp)"]
    member = {c: [g for g, cols in GROUPS.items() if c in cols] for c in DESCRIPTOR_NAMES}
    cols = [c for c in ab.sets[0].columns]
    rows, md_rows = [], []
    for c in cols:
        vals = [ab.importance(m)[c] for m in methods]
        mean = 100.0 * float(np.mean([v.mean for v in vals])) if vals else float("nan")
        row = [c, " ".join(member.get(c, [])), mean]
        for v in vals:
            row += [100.0 * v.mean, 100.0 * v.std]
        rows.append(row)
        md_rows.append(
            [c, row[1], _md(mean, ".3f"), *[f"{100 * v.mean:.3f} ± {100 * v.std:.3f}" for v in vals]]
        )
    md_header = ["column", "groups", "mean", *[TITLES[m] for m in methods]]
    title = (
        f"Permutation importance of every descriptor (drop of the correct rate on {ab.test}, percentage "
        f"points, mean ± std over {ab.repeats} shuffles) for the `all` model of every method"
    )
    return Table("importance", title, header, rows, markdown_table(md_header, md_rows))


def tables(ab: Ablation) -> list[Table]:
    """Every table of ``ab``: sets, correct rate, ROC AUC, group effects, then family and importance."""
    out = [table_sets(ab), table_rates(ab, "rate"), table_rates(ab, "auc")]
    if ab.learners:
        out.append(table_groups(ab))
    if ab.families:
        out.append(table_family(ab))
    if ab.importances:
        out.append(table_importance(ab))
    return out


def _csv_cell(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return repr(float(v)) if isinstance(v, float | np.floating) else v


def write_table(t: Table, out: Path) -> list[Path]:
    """``out/STEM.csv`` and ``out/STEM.md``."""
    path = out / f"{t.stem}.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(t.header)
        w.writerows([[_csv_cell(v) for v in r] for r in t.rows])
    md = out / f"{t.stem}.md"
    md.write_text(f"### {t.title}\n\n{t.md}\n")
    return [path, md]


# -------------------------------------------------------------------------------------------- figures


def _heat(values: np.ndarray, rows: list[str], cols: list[str], title: str, path: Path, vmin: float) -> Path:
    import matplotlib
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1.3 * len(cols) + 3.0, 0.32 * len(rows) + 1.6))
    ax = fig.subplots()
    masked = np.ma.masked_invalid(values)
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
    im = ax.imshow(masked, cmap=cmap, vmin=vmin, vmax=100.0, aspect="auto")
    for (i, j), v in np.ndenumerate(values):
        if not np.isnan(v):
            ax.text(
                j, i, f"{v:.1f}", ha="center", va="center", fontsize=7, color="white" if v < 80 else "black"
            )
    ax.set_xticks(range(len(cols)), cols, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(rows)), rows, fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label="correct rate (%)", fraction=0.04)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def plot_rates(ab: Ablation, path: Path) -> Path:
    """Heat map of the correct rate per set (rows) and method (columns)."""
    v = np.array(
        [
            [np.nan if (x := _result_value(ab, s, m, "rate")) is None else x for m in ab.methods]
            for s in ab.sets
        ]
    )
    lo = float(min(50.0, np.floor(np.nanmin(v) / 10) * 10))
    title = f"Correct rate (%) per descriptor set, trained on {ab.train}, tested on {ab.test}"
    return _heat(v, [s.name for s in ab.sets], [TITLES[m] for m in ab.methods], title, path, lo)


def plot_family(ab: Ablation, path: Path) -> Path:
    """Heat map of the held-out correct rate per family (rows) and method (columns)."""
    fams = sorted({f.family for f in ab.families})
    by = {(f.family, f.method): 100.0 * f.accuracy for f in ab.families}
    v = np.array([[by[(fam, m)] for m in ab.methods] for fam in fams])
    lo = float(min(50.0, np.floor(np.nanmin(v) / 10) * 10))
    title = "Leave-one-family-out: correct rate (%) on the family, trained without it"
    return _heat(v, fams, [TITLES[m] for m in ab.methods], title, path, lo)


def plot_importance(ab: Ablation, path: Path) -> Path:
    """Bars of the permutation importance (mean ± std) of every descriptor, one bar per method."""
    from matplotlib.figure import Figure

    methods = [m for m in ab.methods if ab.importance(m)]
    cols = list(ab.sets[0].columns)
    fig = Figure(figsize=(max(8.0, 0.6 * len(cols) + 2), 4.0))
    ax = fig.subplots()
    width = 0.8 / max(len(methods), 1)
    x = np.arange(len(cols))
    for k, m in enumerate(methods):
        imp = ab.importance(m)
        ax.bar(
            x - 0.4 + width * (k + 0.5),
            [100 * imp[c].mean for c in cols],
            width,
            yerr=[100 * imp[c].std for c in cols],
            label=TITLES[m],
            capsize=1.5,
            error_kw={"lw": 0.6},
        )
    ax.axhline(0, color="grey", lw=0.6)
    ax.set_xticks(x, cols)
    ax.set_ylabel("drop of the correct rate (pp)")
    ax.set_title(f"Permutation importance on {ab.test} ({ab.repeats} shuffles per descriptor)", fontsize=9)
    ax.legend(fontsize=7, ncol=min(len(methods), 3))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def write_ablation(ab: Ablation, out) -> dict:
    """Write every table (CSV and markdown), the figures (PNG) and ``ablation.md`` (all tables) into ``out``.

    Returns
    -------
    ``{"tables": [paths], "figures": [paths], "report": path}``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tbs = tables(ab)
    written = [p for t in tbs for p in write_table(t, out)]
    figures = [plot_rates(ab, out / "correct_rate.png")]
    if ab.families:
        figures.append(plot_family(ab, out / "family.png"))
    if ab.importances:
        figures.append(plot_importance(ab, out / "importance.png"))
    lines = [
        f"# Ablation of the descriptor sets: trained on {ab.train}, tested on {ab.test}",
        "",
        f"- training frames: {ab.train_frames}; test frames: {ab.test_frames}",
        f"- methods: {', '.join(ab.methods)}",
        f"- sets: {len(ab.sets)}; leave-one-family-out: {'yes' if ab.families else 'no'}; permutation "
        f"importance: {f'{ab.repeats} shuffles per descriptor' if ab.importances else 'no'}",
        "- random_state 0 for every learner and permutation",
        f"- wall time: {ab.seconds:.1f} s",
        "",
        "The groups overlap (see `detector/experiments/ablate.py`), so their drops do not add up."
        " Permutation importance of one descriptor is small when a twin descriptor carries the "
        "same information; read it with the group effects.",
    ]
    if ab.learners:
        g = ab.group_effects()[0]
        best = ab.best_learner()
        lines += [
            "",
            f"Best learner on `all`: {TITLES[best]}, {100 * ab.results[('all', best)].accuracy:.2f} %. "
            f"The group whose removal costs most: `{g['group']}` ({g['mean_drop']:.2f} pp on average, "
            f"{g['max_drop']:.2f} pp for {TITLES[g['max_method']]}).",
        ]
    for t in tbs:
        lines += ["", f"## {t.title}", "", t.md]
    lines += [""] + [f"![{p.stem}]({p.name})" for p in figures]
    report = out / "ablation.md"
    report.write_text("\n".join(lines) + "\n")
    return {"tables": written, "figures": figures, "report": report}
