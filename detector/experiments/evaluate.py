"""Evaluation (paper section V-B/C): train every method, decide every test set, and tabulate.

The tables follow the paper:

- **Table I**: frames annotated failure and favorable in every set (:func:`table1`).
- **Table II**: the correct classification rate of each method on each test set.
- **Table III**: the confusion matrix of each method on each test set, in percent of the test set's frames,
  ordered ``TN FP / FN TP`` where *negative* means SLAM failure (-1): TN are failure frames decided
  failure, FP failure frames decided favorable, FN favorable frames decided failure, TP favorable frames
  decided favorable. The four cells add up to 100.

Beyond the paper: the correct rate per scene family, and the ROC AUC of each method's failure score
(failure as the positive class of the ROC, since the score rises with the likelihood of failure).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from sklearn.metrics import roc_auc_score, roc_curve

from slamfd.core.errors import InputError

from ..learn.data import LearningSet
from ..learn.methods import METHODS, TITLES, check_method
from ..learn.modelfile import Model
from ..learn.train import fit_method
from ..rules import FAILURE, FAVORABLE


def confusion_percent(y_true: np.ndarray, y_pred: np.ndarray) -> np.ndarray:
    """The paper's confusion matrix, (2, 2) float64 in percent of all frames: ``[[TN, FP], [FN, TP]]``.

    Negative is failure (-1), positive favorable (+1). An empty set gives zeros.
    """
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    n = len(y_true)
    if n == 0:
        return np.zeros((2, 2))
    neg, pos = y_true == FAILURE, y_true == FAVORABLE
    c = np.array(
        [
            [np.sum(neg & (y_pred == FAILURE)), np.sum(neg & (y_pred == FAVORABLE))],
            [np.sum(pos & (y_pred == FAILURE)), np.sum(pos & (y_pred == FAVORABLE))],
        ],
        dtype=np.float64,
    )
    return 100.0 * c / n


def failure_auc(y_true: np.ndarray, score: np.ndarray) -> float:
    """ROC AUC of a failure score against the labels (failure positive); NaN with one class only."""
    y_true = np.asarray(y_true)
    if len(np.unique(y_true)) < 2:
        return float("nan")
    return float(roc_auc_score(y_true == FAILURE, score))


@dataclass
class Outcome:
    """One method on one test set: decisions, scores and their summaries."""

    method: str
    test: str
    decision: np.ndarray
    score: np.ndarray
    y: np.ndarray
    family: np.ndarray

    @property
    def accuracy(self) -> float:
        """Correct rate: share of frames whose decision equals the label (NaN without frames)."""
        return float(np.mean(self.decision == self.y)) if len(self.y) else float("nan")

    @property
    def confusion(self) -> np.ndarray:
        """Confusion matrix (2, 2) in percent of the frames (:func:`confusion_percent`)."""
        return confusion_percent(self.y, self.decision)

    @property
    def auc(self) -> float:
        """ROC AUC of the failure score against the labels."""
        return failure_auc(self.y, self.score)

    @property
    def flagged(self) -> float:
        """Share of frames decided failure."""
        return float(np.mean(self.decision == FAILURE)) if len(self.y) else float("nan")

    def per_family(self) -> dict[str, tuple[int, float]]:
        """family -> (frames, correct rate)."""
        out = {}
        for fam in sorted(set(self.family.tolist())):
            m = self.family == fam
            out[fam] = (int(m.sum()), float(np.mean(self.decision[m] == self.y[m])))
        return out


@dataclass
class Evaluation:
    """Every method trained on one set and decided on each test set."""

    train: str
    tests: list[str]
    methods: list[str]
    outcomes: dict[tuple[str, str], Outcome] = field(default_factory=dict)
    models: dict[str, Model] = field(default_factory=dict)
    counts: dict[str, dict[str, int]] = field(default_factory=dict)  # Table I

    def outcome(self, method: str, test: str) -> Outcome:
        """The outcome of ``method`` on the test set named ``test``."""
        return self.outcomes[(method, test)]

    def best_learner(self) -> str:
        """The method (rules excluded) with the best mean correct rate over the test sets."""
        learners = [m for m in self.methods if m != "rules"] or self.methods
        return max(learners, key=lambda m: np.mean([self.outcome(m, t).accuracy for t in self.tests]))


def counts_of(ls: LearningSet) -> dict[str, int]:
    """Frame counts of ``ls``: ``failure``, ``favorable`` and ``total``."""
    return {
        "failure": int(np.sum(ls.y == FAILURE)),
        "favorable": int(np.sum(ls.y == FAVORABLE)),
        "total": len(ls),
    }


def evaluate(
    train: LearningSet, tests: list[LearningSet], methods=METHODS, params: dict | None = None, progress=None
) -> Evaluation:
    """Train each of ``methods`` on ``train`` and decide every set of ``tests``.

    Parameters
    ----------
    train : the training frames.
    tests : the test sets; their names must differ.
    methods : method names (default every method: the rules and the learners).
    params : method -> hyper-parameter overrides.
    progress : optional callable ``(message)`` told as each method starts.
    """
    names = [t.name for t in tests]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError(f"two test sets are named {dup!r}; give each its own dataset or split")
    methods = [check_method(m) for m in methods]
    for t in tests:
        if t.columns != train.columns:
            raise InputError(
                f"test set {t.name!r} has the columns {','.join(t.columns)}, the training set "
                f"{','.join(train.columns)}"
            )
    ev = Evaluation(train=train.name, tests=names, methods=list(methods))
    ev.counts[train.name] = {"role": "train", **counts_of(train)}
    for t in tests:
        ev.counts.setdefault(t.name, {"role": "test", **counts_of(t)})
    for m in methods:
        if progress is not None:
            progress(m)
        tr, tests_m = _columns_for(m, train, tests)
        model = fit_method(tr, m, (params or {}).get(m))
        ev.models[m] = model
        for name, t in tests_m.items():
            ev.outcomes[(m, name)] = Outcome(m, name, model.predict(t.X), model.score(t.X), t.y, t.family)
    return ev


def _columns_for(method: str, train: LearningSet, tests: list[LearningSet]):
    """The training set and the test sets (by name) with the columns ``method`` reads: a physics baseline's
    own (:data:`detector.learn.methods.METHOD_COLUMNS`), every other method its learner columns
    (:attr:`detector.learn.data.LearningSet.learner_columns`)."""
    from ..descriptors import DESCRIPTOR_NAMES
    from ..learn.methods import METHOD_COLUMNS

    own = {**METHOD_COLUMNS, "rules": DESCRIPTOR_NAMES}
    cols = own.get(method) or train.learner_columns
    missing = [c for c in cols if c not in train.columns]
    if missing:
        raise InputError(
            f"method {method!r} reads the column {missing[0]!r}, which the training set lacks; "
            f"load it with physics=True (slamfd evaluate --baselines)"
        )
    if tuple(cols) == tuple(train.columns):
        return train, {t.name: t for t in tests}
    return train.select(cols), {t.name: t.select(cols) for t in tests}


# ---------------------------------------------------------------------------------------------- tables


def table1(ev: Evaluation) -> list[list]:
    """Rows ``[set, role, failure, favorable, total]`` (role ``train`` or ``test``)."""
    return [[name, c["role"], c["failure"], c["favorable"], c["total"]] for name, c in ev.counts.items()]


def table2(ev: Evaluation) -> list[list]:
    """Rows ``[test set, rate of method 1 (%), ...]`` in the order of ``ev.methods``."""
    return [[t, *[100.0 * ev.outcome(m, t).accuracy for m in ev.methods]] for t in ev.tests]


def table3(ev: Evaluation) -> list[list]:
    """Rows ``[test set, method, TN, FP, FN, TP]`` in percent."""
    rows = []
    for t in ev.tests:
        for m in ev.methods:
            rows.append([t, m, *ev.outcome(m, t).confusion.ravel().tolist()])
    return rows


def table_auc(ev: Evaluation, rate: float = 0.2) -> list[list]:
    """Rows ``[test set, method, ROC AUC, flagged (%), recall (%), recall (%) and precision (%) when the
    ``rate`` share of frames with the highest failure scores is flagged]``."""
    rows = []
    for t in ev.tests:
        for m in ev.methods:
            o = ev.outcome(m, t)
            fail = o.y == FAILURE
            recall = 100.0 * float(np.mean(o.decision[fail] == FAILURE)) if fail.any() else float("nan")
            r_at, p_at = at_flag_rate(o.y, o.score, rate)
            rows.append([t, m, o.auc, 100.0 * o.flagged, recall, 100.0 * r_at, 100.0 * p_at])
    return rows


def at_flag_rate(y_true, score, rate: float) -> tuple[float, float]:
    """Recall and precision of failures when the ``rate`` share of frames with the highest scores is flagged.

    Frames tied at the threshold score are flagged in the proportion that makes the rate exact, and the
    result is the expectation over which of them are (so a score of only 0 and 1, like the rules', gets a
    definite answer). NaN when there is no frame or no failure.

    Examples
    --------
    >>> at_flag_rate(np.array([-1, -1, 1, 1]), np.array([0.9, 0.1, 0.8, 0.2]), 0.5)
    (0.5, 0.5)
    >>> at_flag_rate(np.array([-1, 1, 1, 1]), np.array([1.0, 1.0, 0.0, 0.0]), 0.25)
    (0.5, 0.5)
    """
    y_true, score = np.asarray(y_true), np.asarray(score, dtype=np.float64)
    n, fail = len(y_true), np.asarray(y_true) == FAILURE
    if n == 0 or not fail.any():
        return float("nan"), float("nan")
    k = rate * n  # frames to flag (may be fractional: the expectation handles it)
    order = np.sort(np.unique(score))[::-1]
    flagged_fail = flagged = 0.0
    for v in order:
        at = score == v
        m, f = int(at.sum()), int(np.sum(at & fail))
        take = min(m, k - flagged)
        if take <= 0:
            break
        flagged += take
        flagged_fail += f * take / m
    return float(flagged_fail / fail.sum()), float(flagged_fail / flagged) if flagged else float("nan")


def table_family(ev: Evaluation) -> list[list]:
    """Rows ``[test set, family, frames, failure share (%), rate of each method (%)]``."""
    rows = []
    for t in ev.tests:
        first = ev.outcome(ev.methods[0], t)
        for fam, (n, _) in first.per_family().items():
            m_fail = 100.0 * float(np.mean(first.y[first.family == fam] == FAILURE))
            rows.append(
                [t, fam, n, m_fail, *[100.0 * ev.outcome(m, t).per_family()[fam][1] for m in ev.methods]]
            )
    return rows


def _cell(v, spec: str = ".2f") -> str:
    if isinstance(v, float):
        return "n/a" if np.isnan(v) else format(v, spec)
    return str(v)


def markdown_table(header: list[str], rows: list[list], formats: dict[int, str] | None = None) -> str:
    """A markdown table; floats with 2 decimals unless ``formats`` (column index -> format spec) says."""
    formats = formats or {}
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += [
        "| " + " | ".join(_cell(v, formats.get(i, ".2f")) for i, v in enumerate(r)) + " |" for r in rows
    ]
    return "\n".join(lines)


def table3_markdown(ev: Evaluation, methods=None) -> str:
    """Table III in the paper's layout: one column per method, two rows (TN FP / FN TP) per test set."""
    methods = list(methods or ev.methods)
    header = ["test set", *[TITLES[m] for m in methods]]
    rows = []
    for t in ev.tests:
        c = {m: ev.outcome(m, t).confusion for m in methods}
        rows.append([t, *[f"TN {c[m][0, 0]:.2f} · FP {c[m][0, 1]:.2f}" for m in methods]])
        rows.append(["", *[f"FN {c[m][1, 0]:.2f} · TP {c[m][1, 1]:.2f}" for m in methods]])
    return markdown_table(header, rows)


@dataclass(frozen=True)
class Tables:
    """Every table of an evaluation as (title, header, rows, markdown)."""

    items: tuple

    def write(self, out: Path) -> list[Path]:
        """Write every table as ``out/STEM.csv``; return the paths written."""
        written = []
        for stem, _title, header, rows, _md in self.items:
            path = out / f"{stem}.csv"
            with open(path, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(header)
                w.writerows([[f"{v:.4f}" if isinstance(v, float) else v for v in r] for r in rows])
            written.append(path)
            (out / f"{stem}.md").write_text(_md + "\n")
            written.append(out / f"{stem}.md")
        return written

    def markdown(self) -> str:
        """Every table as markdown, each under a ``###`` title."""
        return "\n\n".join(f"### {title}\n\n{md}" for _stem, title, _h, _r, md in self.items)


def tables(ev: Evaluation) -> Tables:
    """Tables I, II, III, ROC AUC and per-family rates of ``ev``."""
    titles = [TITLES[m] for m in ev.methods]
    t1 = table1(ev)
    h1 = ["set", "role", "failure", "favorable", "total"]
    t2 = table2(ev)
    h2 = ["test set", *titles]
    t3 = table3(ev)
    h3 = ["test set", "method", "TN", "FP", "FN", "TP"]
    ta = table_auc(ev)
    ha = [
        "test set",
        "method",
        "ROC AUC",
        "flagged (%)",
        "recall (%)",
        "recall @20% (%)",
        "precision @20% (%)",
    ]
    tf = table_family(ev)
    hf = ["test set", "family", "frames", "failure (%)", *titles]
    return Tables(
        (
            ("table1", "Table I: frames annotated failure and favorable", h1, t1, markdown_table(h1, t1)),
            (
                "table2",
                f"Table II: correct classification rate (%), trained on {ev.train}",
                h2,
                t2,
                markdown_table(h2, t2),
            ),
            (
                "table3",
                "Table III: confusion matrices (% of frames; negative = failure)",
                h3,
                t3,
                table3_markdown(ev),
            ),
            (
                "roc_auc",
                "ROC AUC of the failure score; frames flagged and failures caught; failures caught (recall) "
                "and precision when the 20 % of frames with the highest scores are flagged",
                ha,
                ta,
                markdown_table(ha, ta, {2: ".3f"}),
            ),
            (
                "per_family",
                "Correct classification rate (%) per scene family",
                hf,
                tf,
                markdown_table(hf, tf),
            ),
        )
    )


# --------------------------------------------------------------------------------------------- figures


def plot_confusions(ev: Evaluation, test: str, path: Path) -> Path:
    """One panel per method: the percent confusion matrix on ``test``."""
    from matplotlib.figure import Figure

    n = len(ev.methods)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig = Figure(figsize=(3.2 * cols, 3.0 * rows))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, m in zip(axes.ravel(), ev.methods, strict=False):
        o = ev.outcome(m, test)
        c = o.confusion
        ax.imshow(c, cmap="Blues", vmin=0, vmax=100)
        for (i, j), v in np.ndenumerate(c):
            name = [["TN", "FP"], ["FN", "TP"]][i][j]
            ax.text(
                j, i, f"{name}\n{v:.1f} %", ha="center", va="center", color="white" if v > 50 else "black"
            )
        ax.set_xticks([0, 1], ["failure", "favorable"])
        ax.set_yticks([0, 1], ["failure", "favorable"])
        ax.set_xlabel("decided")
        ax.set_ylabel("labeled")
        ax.set_title(f"{TITLES[m]}\n{100 * o.accuracy:.2f} % correct", fontsize=9)
    fig.suptitle(f"Confusion matrices on {test} (trained on {ev.train})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def plot_roc(ev: Evaluation, test: str, path: Path) -> Path:
    """ROC curves of the failure score of every method on ``test`` (failure as the positive class)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 4.5))

    ax = fig.subplots()
    for m in ev.methods:
        o = ev.outcome(m, test)
        if len(np.unique(o.y)) < 2:
            continue
        fpr, tpr, _ = roc_curve(o.y == FAILURE, o.score)
        ax.plot(
            fpr,
            tpr,
            label=f"{TITLES[m]} (AUC {o.auc:.3f})",
            lw=1.5,
            ls="--" if m == "rules" else "-",
            marker="o" if m == "rules" else None,
        )
    ax.plot([0, 1], [0, 1], color="grey", lw=0.8, ls=":")
    ax.set_xlabel("favorable frames flagged (false positive rate)")
    ax.set_ylabel("failures caught (true positive rate)")
    ax.set_title(f"ROC on {test} (trained on {ev.train})", fontsize=10)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def slug(name: str) -> str:
    """``name`` as a file-name stem: characters other than letters, digits, ``-`` and ``_`` become ``-``."""
    return "".join(ch if ch.isalnum() or ch in "-_" else "-" for ch in name).strip("-") or "test"


def write_evaluation(ev: Evaluation, out) -> dict:
    """Write every table (CSV and markdown) and figure (PNG) of ``ev`` into ``out``; returns what was written
    as ``{"tables": [...], "figures": [...], "markdown": text}``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tb = tables(ev)
    written = tb.write(out)
    figures = []
    for t in ev.tests:
        figures.append(plot_confusions(ev, t, out / f"confusion-{slug(t)}.png"))
        figures.append(plot_roc(ev, t, out / f"roc-{slug(t)}.png"))
    md = tb.markdown()
    (out / "evaluation.md").write_text(f"# Evaluation: trained on {ev.train}\n\n{md}\n")
    return {"tables": written, "figures": figures, "markdown": md}
