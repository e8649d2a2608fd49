"""Training: fit a method on a learning set, and choose hyper-parameters by environment-grouped CV.

Cross-validation never puts one sequence in two folds (:func:`group_folds`): frames of one environment
are strongly correlated, so a fold that shares an environment with the training folds measures memory,
not generalization to a new place, the way the paper's FD test split is built.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from sklearn.base import clone
from sklearn.model_selection import GroupKFold

from slamfd.core.errors import InputError

from .data import LearningSet
from .methods import DEFAULTS, GRIDS, LEARNERS, fit_checked, make_estimator
from .modelfile import Model, package_version


def group_folds(groups: np.ndarray, n_splits: int = 5) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n_splits`` (train, validation) index pairs in which every group lies in exactly one validation fold.

    Parameters
    ----------
    groups : (F,) the sequence of every frame.
    n_splits : number of folds, at most the number of distinct groups.
    """
    groups = np.asarray(groups)
    n_groups = len(np.unique(groups))
    if n_groups < 2:
        raise InputError(f"cross-validation needs frames of at least 2 sequences, but there were {n_groups}")
    k = min(int(n_splits), n_groups)
    return list(GroupKFold(n_splits=k).split(np.zeros(len(groups)), groups=groups))


@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune`: every grid point's mean and standard deviation of the CV correct rate."""

    method: str
    best: dict
    rows: tuple  # (params dict, mean, std)

    def to_markdown(self) -> str:
        """The grid as a markdown table: each point's CV correct rate, the chosen one marked."""
        lines = [f"| {self.method} hyper-parameters | CV correct rate (mean ± std) |", "|---|---|"]
        for params, mean, std in self.rows:
            mark = " **(chosen)**" if params == self.best else ""
            lines.append(f"| {_fmt(params)} | {100 * mean:.2f} % ± {100 * std:.2f}{mark} |")
        return "\n".join(lines)


def _fmt(params: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in params.items()) or "(none)"


def tune(ls: LearningSet, method: str, grid: dict | None = None, n_splits: int = 5) -> TuneResult:
    """Grid search of ``method``'s hyper-parameters by environment-grouped cross-validation on ``ls``.

    Ties within 0.1 % keep the earlier grid point (the grids list simpler models first).
    """
    if method not in LEARNERS:
        raise InputError(
            f"method {method!r} has no hyper-parameters to tune; learners: {', '.join(LEARNERS)}"
        )
    grid = GRIDS[method] if grid is None else grid
    folds = group_folds(ls.groups, n_splits)
    keys = list(grid)
    rows = []
    for values in itertools.product(*(grid[k] for k in keys)):
        params = dict(zip(keys, values, strict=True))
        est = make_estimator(method, **params)
        rates = []
        for tr, va in folds:
            fitted = fit_checked(
                clone(est), ls.X[tr], ls.y[tr], method, f"{ls.path}: a cross-validation fold: "
            )
            rates.append(float(np.mean(fitted.predict(ls.X[va]) == ls.y[va])))
        rows.append((params, float(np.mean(rates)), float(np.std(rates))))
    top = max(r[1] for r in rows)
    best = next(r[0] for r in rows if r[1] >= top - 1e-3)
    return TuneResult(method, best, tuple(rows))


def fit_method(ls: LearningSet, method: str, params: dict | None = None, estimator=None) -> Model:
    """Fit ``method`` on every frame of ``ls`` and wrap it with its provenance.

    Parameters
    ----------
    ls : the training frames (all of them are used; select a split first with ``ls.of_split``).
    method : a method name of :data:`detector.learn.methods.METHODS`.
    params : hyper-parameters overriding the method's defaults.
    estimator : optional unfitted estimator built around ``method`` with ``params`` (a recipe's vote, gate
        or blend: :func:`detector.learn.predict.recipe_estimator`), fitted instead of the method alone.
    """
    if len(ls) == 0:
        raise InputError(f"{ls.path}: no frames to train on")
    if len(np.unique(ls.y)) < 2 and method != "rules":
        raise InputError(
            f"{ls.path}: the training frames are all labeled {int(ls.y[0]):+d}; a learner "
            f"needs both failure and favorable frames"
        )
    if method == "rules" and ls.columns != tuple(f"d{i}" for i in range(1, 21)):
        raise InputError("method 'rules' reads exactly the 20 descriptors d1..d20; drop --columns")
    params = dict(params or {})
    est = make_estimator(method, **params) if estimator is None else estimator
    est = fit_checked(est, ls.X, ls.y, method, f"{ls.path}: ")
    splits = sorted({str(s) for s in ls.split})
    return Model(
        estimator=est,
        method=method,
        columns=tuple(ls.columns),
        config_yaml=ls.config_yaml,
        spec_hash=ls.spec_hash,
        params={**DEFAULTS.get(method, {}), **params},
        trained_on={
            "name": ls.name,
            "path": ls.path,
            "frames": len(ls),
            "failures": int((ls.y == -1).sum()),
            "sequences": len(np.unique(ls.groups)),
            "splits": splits,
            "rig": _rig_of_path(ls.path),
        },
        version=package_version(),
    )


def _rig_of_path(path) -> dict:
    """The rig (:func:`detector.learn.data.rig_of`) of the dataset at ``path``; {} when it does not open."""
    from slamfd.core.dataset import open_dataset
    from slamfd.core.errors import SlamfdError

    from .data import rig_of

    try:
        with open_dataset(path) as ds:
            return rig_of(ds)
    except (SlamfdError, OSError, TypeError):
        return {}
