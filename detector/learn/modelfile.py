"""Model files: a trained method with what it was trained on, in skops' safe format (never pickle).

A model file (``.skops``) holds a dict with two entries:

- ``estimator``: the fitted scikit-learn estimator (a pipeline of :mod:`detector.learn.methods`);
- ``meta``: plain data that says how to use it and where it came from:

  ==================  ======================================================================================
  ``format``          ``slamfd-model/1``
  ``method``          the method name (``adaboost``, ...)
  ``params``          its hyper-parameters (YAML)
  ``columns``         the descriptor columns it reads, in order (``d1`` ... ``d20``, or a subset)
  ``config``          the detector config YAML that computed its training descriptors
  ``spec_hash``       SHA-256 of the training dataset's spec YAML
  ``trained_on``      the training dataset's name, its frame counts and the split used
  ``slamfd_version``  the package version that trained it
  ==================  ======================================================================================

Loading only ever instantiates the types listed in :data:`TRUSTED` (scikit-learn's estimators that the
methods use and this package's own transformers); a file that needs any other type is refused, so a model
file can be shared like a data file.
"""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slamfd.core import yamlload
from slamfd.core.dataset import dumps_yaml
from slamfd.core.errors import SlamfdError

from ..config import DetectorConfig
from .methods import failure_score

FORMAT = "slamfd-model/1"
SUFFIX = ".skops"

#: Types a model file may instantiate beyond those skops trusts by default (numpy, builtins and
#: scikit-learn's estimators): this package's own transformers and the learners' fitted internals.
TRUSTED: tuple[str, ...] = (
    "detector.learn.blend.ObservabilityBlend",
    "detector.learn.gate.OdometryGate",
    "detector.learn.methods.SignedLog1p",
    "detector.physics.DegeneracyClassifier",
    "detector.physics.ObservabilityClassifier",
    "detector.rules.RuleClassifier",
    # HistGradientBoosting's fitted loss, link and binner: trusted by skops' default list from a version
    # above the declared floor (0.11 refuses them, and with them the shipped car model)
    "sklearn._loss._loss.CyHalfBinomialLoss",
    "sklearn._loss.link.Interval",
    "sklearn._loss.link.LogitLink",
    "sklearn._loss.loss.HalfBinomialLoss",
    "sklearn.ensemble._hist_gradient_boosting.binning._BinMapper",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
    "sklearn.neural_network._stochastic_optimizers.AdamOptimizer",
    "sklearn.tree._tree.Tree",
    "sklearn.utils._bunch.Bunch",  # VotingClassifier's named_estimators_ (the car recipe's soft vote)
)


class ModelError(SlamfdError):
    """A model file is missing, unreadable, unsafe, or does not fit the data it is asked to decide."""


@dataclass
class Model:
    """A trained decision method and its provenance.

    Attributes
    ----------
    estimator : the fitted estimator; ``predict`` gives +1 / -1.
    method : method name.
    columns : descriptor columns the estimator reads, in order.
    config_yaml : detector config YAML of those descriptors.
    spec_hash : SHA-256 of the training dataset's spec.
    params : hyper-parameters.
    trained_on : provenance of the training data (name, path, frames, failures, split).
    version : slamfd version that trained it.
    """

    estimator: object
    method: str
    columns: tuple[str, ...]
    config_yaml: str
    spec_hash: str = ""
    params: dict = field(default_factory=dict)
    trained_on: dict = field(default_factory=dict)
    version: str = ""

    @property
    def config(self) -> DetectorConfig:
        """The detector configuration the model's descriptors were computed with."""
        return DetectorConfig.from_yaml(self.config_yaml)

    def _check_width(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(self.columns):
            raise ModelError(
                f"model ({self.method}) reads {len(self.columns)} descriptor columns "
                f"({','.join(self.columns)}), but was given an array of shape {X.shape}"
            )
        return X

    def predict(self, X) -> np.ndarray:
        """Decisions (n,), int64, +1 favorable / -1 failure, for descriptor rows (n, len(columns)).

        A row with a NaN descriptor (a scan that could not be described: too few returns, a registration
        that did not run) is decided -1, failure, whatever the method: SLAM should not trust what the
        detector cannot see. The estimator never sees such a row. ``RuleClassifier`` decides it alike."""
        X = self._check_width(X)
        nan = np.isnan(X).any(axis=1)
        out = np.full(len(X), -1, dtype=np.int64)
        if (~nan).any():
            out[~nan] = np.asarray(self.estimator.predict(X[~nan]), dtype=np.int64)
        return out

    def score(self, X) -> np.ndarray:
        """Failure scores (n,), higher for a more likely failure (:func:`methods.failure_score`); ``inf``
        for a row with a NaN descriptor (decided failure by :meth:`predict`)."""
        X = self._check_width(X)
        nan = np.isnan(X).any(axis=1)
        out = np.full(len(X), np.inf)
        if (~nan).any():
            out[~nan] = failure_score(self.estimator, X[~nan])
        return out

    def meta(self) -> dict:
        """The model's metadata as stored in its file: format, method, parameters, columns, config."""
        return {
            "format": FORMAT,
            "method": self.method,
            "params": dumps_yaml(self.params),
            "columns": list(self.columns),
            "config": self.config_yaml,
            "spec_hash": self.spec_hash,
            "trained_on": dumps_yaml(self.trained_on),
            "slamfd_version": self.version,
        }


def package_version() -> str:
    """The installed slamfd version, recorded in every model file."""
    from slamfd.core.dataset import slamfd_version

    return slamfd_version()


def save_model(model: Model, path) -> Path:
    """Write ``model`` to ``path`` (skops format), atomically; returns the path."""
    import skops.io as sio

    path = Path(path)
    if not path.parent.is_dir():
        raise ModelError(f"{path}: the folder {path.parent} does not exist")
    if not model.version:
        model.version = package_version()
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        # deflated: tree ensembles store many small arrays (AdaBoost of 300 trees: 7.6 MB stored, 0.6 MB so)
        sio.dump(
            {"estimator": model.estimator, "meta": model.meta()},
            tmp,
            compression=zipfile.ZIP_DEFLATED,
            compresslevel=9,
        )
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _load_error(sio, path: Path, err: Exception) -> ModelError:
    """The one-line :class:`ModelError` of a model file that ``skops.io.load`` refused or failed on: the
    untrusted types it names, or whether the file is a skops file at all (read again only on this path, so
    a good file is parsed once: 0.5 s of the car model's 1.1 s)."""
    try:
        untrusted = sio.get_untrusted_types(file=path)
    except Exception as first:
        return ModelError(f"{path}: not a slamfd model file ({_first_line(first)})")
    unsafe = sorted(set(untrusted) - set(TRUSTED))
    if unsafe:
        return ModelError(
            f"{path}: refused: the file would instantiate types that are not trusted: {', '.join(unsafe[:5])}"
        )
    return ModelError(f"{path}: unreadable model file ({_first_line(err)})")


def _load_quietly(sio, path: Path, trusted: list[str]):
    """``skops.io.load`` with scikit-learn's version warnings (one an estimator: 19 lines for the shipped car
    model) gathered into one :class:`~slamfd.core.errors.SlamfdWarning` naming both versions; any other
    warning passes as it came."""
    import warnings

    from sklearn.exceptions import InconsistentVersionWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InconsistentVersionWarning)
        doc = sio.load(path, trusted=trusted)
    versions = set()
    for w in caught:
        if isinstance(w.message, InconsistentVersionWarning):
            versions.add((w.message.original_sklearn_version, w.message.current_sklearn_version))
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if versions:
        from slamfd.core.errors import SlamfdWarning

        (trained, here), *_ = sorted(versions)
        warnings.warn(
            f"{path}: trained with scikit-learn {trained}, loaded with {here}: its decisions may differ "
            "slightly; a model retrained here gives this version's",
            SlamfdWarning,
            stacklevel=3,
        )
    return doc


def load_model(path, config: DetectorConfig | str | None = None, columns=None) -> Model:
    """Read a model file.

    Parameters
    ----------
    path : a ``.skops`` file written by :func:`save_model`.
    config : if given, the detector config (or its YAML) the caller's descriptors were computed with; a
        model trained on descriptors of another config is refused.
    columns : if given, the descriptor columns the caller provides; a model trained on another column set
        is refused.

    Raises
    ------
    ModelError
        One line naming the file and the problem.
    """
    import skops.io as sio

    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such model file")
    try:  # one pass: skops refuses, before instantiating anything, a type outside its defaults and TRUSTED
        doc = _load_quietly(sio, path, list(TRUSTED))
    except Exception as err:
        raise _load_error(sio, path, err) from None
    meta = doc.get("meta") if isinstance(doc, dict) else None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or "estimator" not in doc:
        raise ModelError(f"{path}: not a slamfd model file (format {FORMAT} expected)")
    model = Model(
        estimator=fill_missing_params(doc["estimator"]),
        method=str(meta["method"]),
        columns=tuple(meta["columns"]),
        config_yaml=str(meta["config"]),
        spec_hash=str(meta.get("spec_hash", "")),
        params=yamlload.load(meta.get("params") or "{}") or {},
        trained_on=yamlload.load(meta.get("trained_on") or "{}") or {},
        version=str(meta.get("slamfd_version", "")),
    )
    if config is not None:
        cfg = config if isinstance(config, DetectorConfig) else DetectorConfig.from_yaml(config)
        if cfg != model.config:
            diff = _config_diff(model.config, cfg)
            raise ModelError(
                f"{path}: refused: the model was trained on descriptors of another detector config ({diff})"
            )
    if columns is not None:
        cols = tuple(c.strip() for c in (columns.split(",") if isinstance(columns, str) else columns))
        if cols != model.columns:
            raise ModelError(
                f"{path}: refused: the model reads the columns {','.join(model.columns)}, "
                f"but was given {','.join(cols)}"
            )
    return model


def fill_missing_params(estimator):
    """Give every scikit-learn estimator inside ``estimator`` (itself, pipeline steps, wrapped and fitted
    sub-estimators) each constructor parameter it lacks, at the parameter's default; return ``estimator``.

    A model file written by a newer scikit-learn holds no attribute for a parameter that version removed
    (``LogisticRegression(multi_class=...)``, removed in 1.8), while an older scikit-learn still reads it in
    ``predict_proba`` and ``get_params``: without it, a model file made with scikit-learn 1.9 fails on the
    declared floor (1.6) with an AttributeError. The default is what the newer version behaves as, since
    removing a parameter keeps its default's behaviour.
    """
    import inspect

    from sklearn.base import BaseEstimator

    seen: set[int] = set()
    todo = [estimator]
    while todo:
        obj = todo.pop()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        if isinstance(obj, BaseEstimator):
            for name, par in inspect.signature(type(obj).__init__).parameters.items():
                named = par.kind in (par.POSITIONAL_OR_KEYWORD, par.KEYWORD_ONLY)
                if named and name != "self" and par.default is not par.empty and not hasattr(obj, name):
                    setattr(obj, name, par.default)
            todo.extend(vars(obj).values())
        elif isinstance(obj, (list, tuple)):
            todo.extend(obj)
        elif isinstance(obj, dict):
            todo.extend(obj.values())
    return estimator


def _config_diff(a: DetectorConfig, b: DetectorConfig) -> str:
    da, db = a.to_dict(), b.to_dict()
    keys = [k for k in da if da[k] != db.get(k)]
    return ", ".join(f"{k}: model {da[k]!r}, given {db.get(k)!r}" for k in keys[:3]) or "differs"


def _first_line(err: Exception) -> str:
    text = str(err).strip().splitlines()
    return (text[0] if text else type(err).__name__)[:200]
