"""Deciding a dataset: every frame's decision and failure score, from a model file, the rules, or the
shipped default model.

The default model (``detector/data/default-model.skops``) is trained by :func:`train_default_model` on the
recommended training mix (the ``mixed`` preset); ``docs/default-model.md`` gives the command and its
measured figures.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamfd.core.errors import InputError

from ..config import DetectorConfig
from ..descriptors import DESCRIPTOR_NAMES
from .data import column_indices, dataset_descriptors, joined
from .methods import LEARNERS, METHODS, make_estimator
from .modelfile import Model, load_model, package_version

DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "data" / "default-model.skops"
#: How the default model is made: ``slamfd train-default`` runs exactly this recipe. The car model: the
#: training splits of ``mixed`` at a tenth and of ``random-road`` (at ten times the recipe's scale: all of
#: it), the physics and registration columns and the scan's self-ambiguity (no point count, no
#: family-shaped descriptor), a decision forest and a gradient boosting whose failure probability is
#: monotone in each column by its physical direction (:mod:`detector.learn.monotone`), averaged (``vote``),
#: behind a rule (failure where the registration disagrees with the odometry by more than 20 expected
#: errors, :mod:`detector.learn.gate`), a threshold of 0.5 on the failure probability. Chosen among
#: declared candidates (training mix, column set, causal window, learner, threshold, the rule's bound) by
#: leave-one-family-out pooled balanced accuracy (the protocol of ``slamfd evaluate --lofo``, which does
#: not run a vote) and the pytest kit's Figure 1 cases (docs/decision.md gives the candidates, the rule and
#: the figures), never by the held-out scenes of ``benchmarks/heldout_car.py``.
DEFAULT_RECIPE = {
    "presets": ["mixed", {"preset": "random-road", "relative_scale": 10.0}],
    "scale": 0.1,
    "seed": None,
    "split": "train",
    "method": "forest",
    "columns": "crb_xy,crb_yaw,degeneracy/d3,reg_lambda_xy,reg_lambda_yaw,reg_condition,reg_inliers,"
    "reg_spread_xy,reg_spread_yaw,shape_ambiguity,shape_odom_gap",
    "vote": {"method": "hgb", "params": {"max_iter": 100, "max_leaf_nodes": 15}, "monotone": True},
    "gate": {"column": "shape_odom_gap", "k": 20.0},
    "threshold": 0.5,
}
#: The default model of a dataset seen by ONE scanner (an imported robot log, a user's own 2D lidar): the
#: car model above reads a 180-beam scan as a sparse, failing car scene and flags nearly every frame.
DEFAULT_SCANNER_MODEL = DEFAULT_MODEL.with_name("default-scanner-model.skops")
#: How the single-scanner default model is made (``slamfd train-default --scanner``): trained on simulation
#: only, the training split of the ``presets`` labeled as a real log (:func:`realdata.aslog.label_as_log`).
#: The training set, columns, learner, hyper-parameters and decision threshold (on the failure probability)
#: were chosen among the declared candidates of :data:`detector.experiments.logs.SCANNER_CANDIDATES` and
#: :data:`~detector.experiments.logs.THRESHOLDS` by nested leave-one-log-out over ten real logs
#: (``benchmarks/real_logs.py``; docs/real-logs.md gives the held-out figures). ``blend``: the learner's
#: probability averaged by rank with the observability baseline (:mod:`detector.learn.blend`).
DEFAULT_SCANNER_RECIPE = {
    "presets": ["random-indoor"],
    "scale": 1.0,
    "seed": None,
    "split": "train",
    "method": "logistic",
    "params": {"C": 0.1},
    "columns": "transfer-reg-shape",
    "blend": "observability",
    "label_as_log": True,
    "threshold": 0.95,
}
#: Columns of the CSV that ``slamfd predict`` writes (one home for them).
PREDICTION_COLUMNS = ("frame", "decision", "score")


def rules_model() -> Model:
    """The paper's inference rules as a :class:`Model` (nothing to train)."""
    return Model(
        estimator=make_estimator("rules"),
        method="rules",
        columns=DESCRIPTOR_NAMES,
        config_yaml=DetectorConfig().to_yaml(),
        version=package_version(),
    )


def single_scanner(dataset) -> bool:
    """Whether the dataset at ``dataset`` is seen by one scanner (its rig has one sensor)."""
    from slamfd.core.dataset import open_dataset

    from .data import is_single_scanner

    with open_dataset(dataset) as ds:
        return is_single_scanner(ds)


def default_model_path(dataset=None) -> Path:
    """The shipped default model for ``dataset``: :data:`DEFAULT_SCANNER_MODEL` for a single-scanner
    dataset, :data:`DEFAULT_MODEL` (the car rig's) otherwise or when no dataset is given."""
    return DEFAULT_SCANNER_MODEL if dataset is not None and single_scanner(dataset) else DEFAULT_MODEL


def default_model_reason(dataset=None) -> str:
    """Why :func:`default_model_path` takes its model for ``dataset``, in words (for predict's line)."""
    if default_model_path(dataset) == DEFAULT_SCANNER_MODEL:
        return "the default model for a dataset seen by one scanner"
    if dataset is None:
        return "the default model"
    return "the default model for a dataset seen by several scanners (the car rig)"


def resolve_model(method_or_model=None, dataset=None) -> Model:
    """A model from a model file path, the method name ``rules``, or None for the shipped default model
    (the one for ``dataset``'s rig when a dataset is given: :func:`default_model_path`)."""
    if method_or_model is None:
        path = default_model_path(dataset)
        if not path.is_file():
            raise InputError(
                f"the default model {path} is missing from this installation; give a "
                f"model file (slamfd train) or the method 'rules'"
            )
        return load_model(path)
    text = str(method_or_model)
    if text == "rules":
        return rules_model()
    if text in LEARNERS and not Path(text).exists():
        raise InputError(
            f"method {text!r} must be trained first: slamfd train DATASET --method {text} --out "
            f"MODEL.skops, then give MODEL.skops; only 'rules' decides without training"
        )
    if not Path(text).exists() and Path(text).suffix != ".skops":
        raise InputError(
            f"{text!r} is neither a model file nor a method that needs no training (methods: "
            f"{', '.join(METHODS)})"
        )
    if Path(text).suffix != ".skops" and _is_dataset(text):
        raise InputError(
            f"{text} is a dataset, not a model file: predict decides one dataset (slamfd predict [MODEL] "
            f"DATASET --out FILE.csv); run it once for each dataset, each with its own --out"
        )
    return load_model(text)


def _is_dataset(path) -> bool:
    """Whether ``path`` opens as a slamfd dataset (a file or a shard directory)."""
    from slamfd.core.dataset import open_dataset
    from slamfd.core.errors import SlamfdError

    try:
        with open_dataset(path):
            return True
    except (SlamfdError, OSError):
        return False


@dataclass(frozen=True)
class Predictions:
    """Per-frame decisions (+1 / -1, int64) and failure scores (float64) of one dataset, and the dataset's
    frame numbers they belong to (every frame, or those of one split)."""

    decision: np.ndarray
    score: np.ndarray
    method: str
    frames: np.ndarray | None = None
    #: frames with a NaN descriptor (decided failure).
    nan_frames: int = 0

    def __len__(self) -> int:
        return len(self.decision)

    def write_csv(self, path) -> Path:
        """Write ``frame,decision,score``, one row a frame (atomically)."""
        path = Path(path)
        if not path.parent.is_dir():
            raise InputError(f"{path}: the folder {path.parent} does not exist")
        tmp = path.with_name(f".{path.name}.tmp")
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(PREDICTION_COLUMNS)
            frames = range(len(self)) if self.frames is None else self.frames.tolist()
            for k, d, s in zip(frames, self.decision.tolist(), self.score.tolist(), strict=True):
                w.writerow([k, d, f"{s:.6g}"])
        tmp.replace(path)
        return path


def rig_mismatch(model: Model, ds) -> str | None:
    """Why ``model`` was trained on another rig than dataset ``ds``'s, naming both, or None when they agree
    (or the model file records no rig: older files)."""
    from .data import describe_rig, rig_of

    trained = (model.trained_on or {}).get("rig") or {}
    if not trained:
        return None
    here = rig_of(ds)
    differ = [k for k in trained if k in here and not np.isclose(float(trained[k]), float(here[k]))]
    if not differ:
        return None
    return (
        f"the model ({model.method}, trained on {model.trained_on.get('name', '?')}) was trained on "
        f"{describe_rig(trained)}, but {ds.path} is seen by {describe_rig(here)}: its decisions may not "
        f"hold here"
    )


def predict_dataset(
    path, model: Model, progress: bool = False, split: str | None = None, strict: bool = False
) -> Predictions:
    """Decide every frame of the dataset at ``path`` with ``model`` (only the frames of ``split``,
    ``train`` or ``test``, when given).

    The descriptors are computed with the model's own detector config (the stored ones are used when they
    were made with it) and the model's columns are taken from them. A frame with a NaN descriptor is
    decided failure (:meth:`Model.predict`); :attr:`Predictions.nan_frames` counts them.

    A model trained on another rig (sensor count, field of view, resolution, maximum range: what its file
    records) gives a :class:`~slamfd.core.errors.SlamfdWarning` naming both rigs; with ``strict`` an
    :class:`~slamfd.core.errors.InputError` instead, before any descriptor is computed.
    """
    import warnings

    from slamfd.core.dataset import open_dataset
    from slamfd.core.errors import SlamfdWarning

    from .data import feature_matrix, needs_physics, needs_registration, needs_scanshape

    with open_dataset(path) as ds:
        mismatch = rig_mismatch(model, ds)
        if mismatch and strict:
            raise InputError(f"refused (--strict): {mismatch}")
        if mismatch:
            warnings.warn(mismatch, SlamfdWarning, stacklevel=2)
        X, names = feature_matrix(
            ds,
            dataset_descriptors(ds, model.config, progress=progress),
            needs_physics(model.columns),
            needs_registration(model.columns),
            progress,
            needs_scanshape(model.columns),
        )
        frames = np.arange(len(ds))
        if split is not None:
            frames = frames[np.asarray(ds.frames["split"]) == split]
            if not len(frames):
                raise InputError(f"{path}: no frames in the {split!r} split")
    X = X[frames][:, column_indices(model.columns, names)]
    nan = int(np.isnan(X).any(axis=1).sum())
    return Predictions(model.predict(X), model.score(X), model.method, frames, nan_frames=nan)


def train_default_model(
    data_dir,
    out=None,
    scale: float | None = None,
    workers: int = 1,
    progress: bool = True,
    log=None,
    scanner: bool = False,
    learning_sets=None,
    rig: dict | None = None,
) -> Model:
    """Train the default model by :data:`DEFAULT_RECIPE` (or, with ``scanner``, the single-scanner one by
    :data:`DEFAULT_SCANNER_RECIPE`), at ``scale`` if given, and save it to ``out``.

    ``learning_sets`` (optional): one :class:`~detector.learn.data.LearningSet` per preset of the recipe, in
    its order, with the recipe's columns, loaded earlier from the datasets that the recipe generates at this
    scale; their ``split`` frames are trained on instead of generating and describing the datasets in
    ``data_dir`` (a test retrains the recipe from stored descriptors), and ``rig`` is the rig settings
    (:func:`detector.learn.data.rig_of`) they were seen by.
    """
    from .data import expand_columns
    from .modelfile import save_model
    from .train import fit_method

    r = dict(DEFAULT_SCANNER_RECIPE if scanner else DEFAULT_RECIPE)
    if scale is not None:
        r["scale"] = float(scale)
    if learning_sets is None:
        sets, paths = _recipe_sets(r, data_dir, workers, progress, log)
        names, rig = [p.name for p in paths], (_common_rig(paths) if len(paths) > 1 else None)
    else:
        n = len(r.get("presets") or [r["preset"]])
        if len(learning_sets) != n:
            raise InputError(f"learning_sets: the recipe reads {n} datasets, not {len(learning_sets)}")
        columns = expand_columns(r.get("columns"))
        sets = [(s if columns is None else s.select(columns)).of_split(r["split"]) for s in learning_sets]
        names = [Path(str(s.path)).name for s in learning_sets]
    ls = sets[0] if len(sets) == 1 else joined(sets)
    extra = {key: r[key] for key in ("gate", "blend", "vote") if r.get(key)}
    # more than the method alone: the recipe's estimator is fitted in place of the plain method
    est = recipe_estimator(r, ls.columns) if extra else None
    model = fit_method(ls, r["method"], r.get("params"), estimator=est)
    model.params.update(extra)
    if rig is not None:
        model.trained_on["rig"] = rig
    if r.get("threshold") is not None:
        model = with_threshold(model, float(r["threshold"]))
    model.trained_on["recipe"] = r
    # not this machine's folder: the recipe says how to remake it
    model.trained_on["path"] = "+".join(names)
    save_model(model, out or (DEFAULT_SCANNER_MODEL if scanner else DEFAULT_MODEL))
    return model


def _recipe_sets(r: dict, data_dir, workers: int, progress: bool, log) -> tuple[list, list[Path]]:
    """The ``split`` frames (:class:`~detector.learn.data.LearningSet`, with the recipe's columns) of every
    dataset of recipe ``r`` and their paths: each preset generated into ``data_dir`` and described unless it
    is there, and labeled as a real log when the recipe says so."""
    from ..experiments.paper import ensure_dataset
    from .data import load_learning_set

    sets, paths = [], []
    for entry in r.get("presets") or [r["preset"]]:
        preset, factor = _preset_entry(entry)
        size = round(r["scale"] * factor, 9)
        path = ensure_dataset(preset, data_dir, size, r["seed"], workers, progress, log=log)
        if r.get("label_as_log"):
            from realdata.aslog import label_as_log

            logged = path.with_name(f"{path.stem}-aslog{path.suffix}")
            if not logged.exists() or logged.stat().st_mtime < path.stat().st_mtime:
                label_as_log(path, logged, force=True, progress=progress)
            path = logged
        sets.append(load_learning_set(path, columns=r.get("columns")).of_split(r["split"]))
        paths.append(path)
    return sets, paths


def recipe_estimator(recipe: dict, columns):
    """The unfitted estimator of ``recipe`` (a :data:`DEFAULT_RECIPE`-like dict) for features named
    ``columns``, in this order of wrapping:

    - ``method`` with ``params``;
    - ``vote`` (``{"method", "params", "monotone"}``): averaged with a second learner by their class
      probabilities (scikit-learn's soft ``VotingClassifier``); with ``monotone``, that learner's failure
      probability is constrained monotone in each column by its physical direction
      (:mod:`detector.learn.monotone`);
    - ``gate`` (``{"column", "k"}``): behind a rule, failure where the column exceeds k
      (:mod:`detector.learn.gate`); the learners read every other column;
    - ``blend``: averaged by rank with a baseline (:mod:`detector.learn.blend`).

    Raises
    ------
    InputError
        For an unknown method or hyper-parameter, or a gate or blend the columns cannot feed.
    """
    columns = list(columns)
    gate = recipe.get("gate")
    ruled = gate.get("column") if isinstance(gate, dict) else None
    learner_columns = [c for c in columns if c != ruled]
    est = make_estimator(recipe["method"], **(recipe.get("params") or {}))
    vote = recipe.get("vote")
    if vote:
        from sklearn.ensemble import VotingClassifier

        from .monotone import monotonic_cst

        params = dict(vote.get("params") or {})
        if vote.get("monotone"):
            params["monotonic_cst"] = monotonic_cst(learner_columns)
        other = make_estimator(vote["method"], **params)
        est = VotingClassifier([("first", est), ("second", other)], voting="soft")
    if recipe.get("gate"):
        from .gate import gated

        est = gated(est, recipe["gate"], columns)
    if recipe.get("blend"):
        from .blend import blended

        est = blended(est, recipe["blend"], columns)
    return est


def _preset_entry(entry) -> tuple[str, float]:
    """A recipe's ``presets`` entry as ``(preset, factor)``: a preset name (factor 1), or a mapping
    ``{"preset": NAME, "relative_scale": F}``, generated at F times the recipe's ``scale``."""
    if isinstance(entry, str):
        return entry, 1.0
    return str(entry["preset"]), float(entry.get("relative_scale", 1.0))


def _common_rig(paths) -> dict:
    """The rig settings (:func:`detector.learn.data.rig_of`) that every dataset of ``paths`` shares."""
    from slamfd.core.dataset import open_dataset

    from .data import rig_of

    rigs = []
    for p in paths:
        with open_dataset(p) as ds:
            rigs.append(rig_of(ds))
    return {k: v for k, v in rigs[0].items() if all(k in g and np.isclose(g[k], v) for g in rigs[1:])}


def with_threshold(model: Model, threshold: float) -> Model:
    """``model`` deciding failure where its failure probability is at least ``threshold`` (a calibrated
    decision threshold): its estimator wrapped in scikit-learn's ``FixedThresholdClassifier``, the
    threshold recorded in ``params`` and ``trained_on``. The scores are unchanged."""
    from dataclasses import replace

    from sklearn.frozen import FrozenEstimator
    from sklearn.model_selection import FixedThresholdClassifier

    from ..rules import FAILURE, FAVORABLE

    if not 0.0 < threshold < 1.0:
        raise InputError(f"a decision threshold on the failure probability lies in (0, 1), not {threshold:g}")
    est = FixedThresholdClassifier(
        FrozenEstimator(model.estimator),
        threshold=threshold,
        pos_label=FAILURE,
        response_method="predict_proba",
    )
    # fitting a frozen estimator fits nothing: these two rows only let the wrapper take its classes
    est.fit(np.zeros((2, len(model.columns))), np.array([FAILURE, FAVORABLE]))
    return replace(
        model,
        estimator=est,
        params={**model.params, "threshold": threshold},
        trained_on={**model.trained_on, "threshold": threshold},
    )
