"""Experiment 3 of the paper, and detector-gated odometry: ``slamfd slam-eval``.

For a dataset (``kitti01``: a highway with traffic, where the true displacement of every frame is known):

1. Decide every frame with the detector (a model file, ``rules``, or the shipped default model) and with
   each comparison detector (the physics baselines).
2. For each backend (:data:`slam.BACKENDS`), run the plain odometry over every sequence, timed per frame,
   and compute the per-frame displacement errors against the truth (:mod:`slam.displacement`).
3. Table IV: aberrant estimates per tolerance for SLAM alone and for SLAM+FD (the keep rule), with the
   detector's precision and recall, and the kept-vs-aberrant curve as the score threshold moves
   (:mod:`slam.metrics`); Figure 3, the histogram of errors with and without FD.
4. Detector-gated odometry: the same backend, where the frames the detector flags do not use the scan
   matcher (the pose follows the wheel odometry, the map is not updated). Its APE beside the plain run's
   and beside the wheel odometry alone; and, as a reference, the run gated by the truth (the frames where
   the plain run was aberrant at 15 cm are skipped).
5. Gating by direction (:mod:`slam.directional`, as X-ICP does): the plain run's per-frame displacements
   fused with the odometry increments per direction of (x, y, yaw), the scan's component where its
   estimated Fisher information clears the odometry's by a factor and agrees with the odometry, the
   odometry's where it does not: on every frame, and on the frames the detector flags only (the backend
   keeps its map; the flagged frame keeps what its scan knows instead of being thrown away whole), with
   the truth's aberrant frames as the reference. Their APE beside the others.
6. A plain small-gicp pair registration (:func:`slam.gicp.pair_registration`) is timed on consecutive
   scan pairs in the same run, as the yardstick of the backends' per-frame times.

Everything is written to the output folder (see :func:`slam_eval`), with the configs that made it.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from slam.backend import Backend, dead_reckoning, run_odometry
from slam.displacement import displacement_errors, write_tum
from slam.gicp import PAIR_DOWNSAMPLING
from slam.metrics import (
    HEADLINE_CM,
    TABLE4_COLUMNS,
    TOLERANCES_CM,
    ape_rmse,
    keep_rule,
    kept_curve,
    precision_recall,
    table4,
)
from slamfd.core.errors import InputError

#: Comparison detectors run by default (they need no training): the physics baseline of Censi's bound.
DEFAULT_BASELINES: tuple[str, ...] = ("observability",)
#: Columns of ``by_family.csv``: per backend and family (circuit section), frame counts at 15 cm.
BY_FAMILY_COLUMNS: tuple[str, ...] = (
    "backend",
    "family",
    "frames",
    "flagged",
    "kept",
    f"aberrant_{HEADLINE_CM}cm",
    f"aberrant_kept_{HEADLINE_CM}cm",
)
#: Consecutive scan pairs timed with the plain small-gicp pair registration (spread over the dataset).
PAIR_TIMING_PAIRS = 200


@dataclass(frozen=True)
class Sequence:
    """The frames of a dataset that slam-eval needs.

    Attributes
    ----------
    t : (F,) seconds, on one clock (each sequence after the previous one). pose, odom : (F, 3) true and
        wheel-odometry poses, world frame.
    first : (F,) bool, True on the first frame of each sequence.
    scans : list of F arrays (N_k, 2) float64, metres, vehicle frame.
    family : (F,) str, the family (circuit section) of every frame, or None.
    """

    t: np.ndarray
    pose: np.ndarray
    odom: np.ndarray
    first: np.ndarray
    scans: list
    family: np.ndarray | None = None


def load_frames(path) -> Sequence:
    """Read what slam-eval needs from the dataset at ``path`` (every sequence)."""
    from slamfd.core.dataset import open_dataset

    with open_dataset(path) as ds:
        t = np.asarray(ds.frames["t"], dtype=np.float64)
        pose = np.asarray(ds.frames["pose"], dtype=np.float64)
        odom = np.asarray(ds.frames["odom"], dtype=np.float64)
        seq = np.asarray(ds.frames["sequence"], dtype=np.int64)
        family = np.array([str(f) for f in ds.frames["family"]]) if "family" in ds.frames else None
        scans = []
        for _, batch in ds.iter_scans(batch=512):
            scans += [np.asarray(s, dtype=np.float64) for s in batch]
    if len(t) < 2:
        raise InputError(f"{path}: slam-eval needs at least 2 frames, but the dataset has {len(t)}")
    first = np.r_[True, seq[1:] != seq[:-1]]
    return Sequence(_one_clock(t, first), pose, odom, first, scans, family)


#: The per-backend trajectory files slam-eval writes, ``<backend><suffix>``.
TRAJECTORY_SUFFIXES = ("-plain.tum", "-gated.tum", "-direction.tum", "-gated-direction.tum")


def _drop_stale_trajectories(out: Path, backends: list[str], say) -> None:
    """Remove the trajectory files an earlier run into ``out`` wrote for backends this run does not run,
    so that the folder holds one run (every other file is written again)."""
    from slam import BACKENDS

    for name in BACKENDS:
        if name in backends:
            continue
        for suffix in TRAJECTORY_SUFFIXES:
            stale = out / f"{name}{suffix}"
            if stale.is_file():
                stale.unlink()
                say(f"{stale}: removed, an earlier run's (this run has no {name})")


def _one_clock(t, first) -> np.ndarray:
    """Timestamps (F,) on one clock: each sequence starts one frame period after the previous one ends
    (every sequence of a dataset starts at t = 0, and a TUM file needs increasing times), and a frame whose
    logged time does not increase (a real log's clock can step back) is held
    :data:`realdata.rosbag.MIN_STEP` after the frame before it, as ``export-bag`` holds its bag times;
    every other time is kept as it is."""
    from realdata.rosbag import MIN_STEP

    t = t.copy()
    starts = np.flatnonzero(first)
    ends = np.r_[starts[1:], len(t)]
    steps = np.diff(t)[~first[1:]]
    period = float(np.median(steps)) if len(steps) else 1.0
    for a, b in zip(starts[1:], ends[1:], strict=True):
        t[a:b] += t[a - 1] + period - t[a]
    back = np.flatnonzero(np.diff(t) <= 0)
    for k in range(int(back[0]) + 1 if len(back) else len(t), len(t)):
        t[k] = max(t[k], t[k - 1] + MIN_STEP)
    return t


def run_backend(backend: Backend, frames: Sequence, gate=None, diagnostics: list | None = None):
    """Run ``backend`` over every sequence of ``frames`` (each anchored at its true first pose).

    Returns poses (F, 3), seconds (F,) and used_scan (F,) bool, sequences concatenated. A list given as
    ``diagnostics`` receives the run's (F, 6) diagnostics (:data:`slam.backend.DIAGNOSTIC_NAMES`).
    """
    F = len(frames.t)
    gate = np.zeros(F, dtype=bool) if gate is None else np.asarray(gate, dtype=bool)
    starts = np.flatnonzero(frames.first)
    ends = np.r_[starts[1:], F]
    poses, seconds, used = np.zeros((F, 3)), np.zeros(F), np.zeros(F, dtype=bool)
    diag = np.full((F, 6), np.nan)
    for a, b in zip(starts, ends, strict=True):
        tr = run_odometry(backend, frames.scans[a:b], frames.odom[a:b], frames.pose[a], gate[a:b])
        poses[a:b], seconds[a:b], used[a:b] = tr.poses, tr.seconds, tr.used_scan
        if tr.diagnostics is not None:
            diag[a:b] = tr.diagnostics
    if diagnostics is not None:
        diagnostics.append(diag)
    return poses, seconds, used


def odometry_trajectory(frames: Sequence) -> np.ndarray:
    """The wheel odometry alone (F, 3), each sequence re-anchored at its true first pose."""
    F = len(frames.t)
    starts = np.flatnonzero(frames.first)
    ends = np.r_[starts[1:], F]
    out = np.zeros((F, 3))
    for a, b in zip(starts, ends, strict=True):
        out[a:b] = dead_reckoning(frames.odom[a:b], frames.pose[a])
    return out


def time_pair_registration(frames: Sequence, pairs: int = PAIR_TIMING_PAIRS) -> np.ndarray:
    """Seconds of a plain small-gicp pair registration on up to ``pairs`` consecutive scan pairs."""
    from slam.backend import odometry_increments
    from slam.gicp import pair_registration

    idx = np.flatnonzero(~frames.first)
    if len(idx) > pairs:
        idx = idx[np.linspace(0, len(idx) - 1, pairs).round().astype(int)]
    inc = odometry_increments(frames.odom)
    out = np.zeros(len(idx))
    for i, k in enumerate(idx):
        t0 = time.perf_counter()
        pair_registration(frames.scans[k - 1], frames.scans[k], inc[k])
        out[i] = time.perf_counter() - t0
    return out


@dataclass
class Detector:
    """A detector's per-frame outputs on the dataset: name, decision (F,) +1/-1, failure score (F,), and
    the provenance of its model."""

    name: str
    decision: np.ndarray
    score: np.ndarray
    about: dict = field(default_factory=dict)


def _baseline_model(name: str):
    """A comparison detector as a :class:`detector.learn.modelfile.Model`: ``observability`` (learns
    nothing), ``degeneracy@DATASET[:SPLIT]`` (its threshold fitted there), ``rules``, or a model file."""
    from detector.config import DetectorConfig
    from detector.learn.modelfile import Model, package_version
    from detector.learn.predict import resolve_model
    from detector.physics import ObservabilityClassifier

    if name == "observability":
        est = ObservabilityClassifier()
        est.fit(np.zeros((1, len(est.columns))))
        return Model(est, "observability", est.columns, DetectorConfig().to_yaml(), version=package_version())
    if name == "degeneracy":
        raise InputError(
            "the degeneracy baseline fits its threshold on a training set: give degeneracy@DATASET "
            "or degeneracy@DATASET:train (never the dataset under test)"
        )
    if name.startswith("degeneracy@"):
        return _fit_degeneracy(name.partition("@")[2])
    return resolve_model(name)


def _fit_degeneracy(text: str):
    """Zhang's degeneracy baseline with its threshold fitted on ``PATH`` or ``PATH:SPLIT`` (the physics
    descriptors of every frame there are computed, about 50 ms a frame)."""
    from dataclasses import replace

    from detector.learn.data import dataset_and_split, load_learning_set
    from detector.learn.train import fit_method

    path, split = dataset_and_split(text)
    if not Path(path).exists():
        raise InputError(f"degeneracy@{text}: no such dataset {path}")
    ls = load_learning_set(path, physics=True)
    if split:
        ls = replace(ls.of_split(split), name=f"{ls.name} {split}")
    return fit_method(ls.select(("degeneracy",)), "degeneracy")


def resolve_detector(model=None, dataset=None):
    """The detector's :class:`detector.learn.modelfile.Model`: None is the shipped default model for
    ``dataset``'s rig (:func:`detector.learn.predict.resolve_model`); else see :func:`_baseline_model`."""
    from detector.learn.predict import resolve_model

    return resolve_model(None, dataset) if model is None else _baseline_model(str(model))


def decide(
    path, model, label: str, name: str | None = None, progress: bool = False, physics_cache=None
) -> Detector:
    """Decide every frame of the dataset at ``path`` with the resolved ``model``; ``label`` says which
    model was asked for (``default``, a method or a file). A model that reads only physics descriptors
    takes them from ``physics_cache`` (a dict, filled on first use), so that two baselines compute them
    once."""
    from detector.learn.data import column_indices, dataset_physics, spec_hash
    from detector.learn.predict import Predictions, predict_dataset
    from detector.physics import PHYSICS_NAMES
    from slamfd.core.dataset import open_dataset

    physics_only = physics_cache is not None and all(c in PHYSICS_NAMES for c in model.columns)
    if physics_only:
        if "X" not in physics_cache:
            with open_dataset(path) as ds:
                physics_cache["X"] = dataset_physics(ds, progress=progress)
        X = physics_cache["X"][:, column_indices(model.columns, PHYSICS_NAMES)]
        pred = Predictions(model.predict(X), model.score(X), model.method)
    else:
        pred = predict_dataset(path, model, progress=progress)
    with open_dataset(path) as ds:
        own_hash = spec_hash(str(ds.attrs.get("spec", "")))
    about = {
        "model": label,
        "method": model.method,
        "trained_on": (model.trained_on or {}).get("name", "nothing (no training)"),
        "trained_on_this_dataset": bool(model.spec_hash) and model.spec_hash == own_hash,
    }
    return Detector(
        name or label,
        np.asarray(pred.decision, dtype=np.int64),
        np.asarray(pred.score, dtype=np.float64),
        about,
    )


def make_backends(names, config=None) -> list[Backend]:
    """Backends by name (:data:`slam.BACKENDS`).

    ``config``: optional mapping of backend name to a mapping of its config fields (the rest keep their
    defaults), or the path of a YAML file holding one, for example
    ``{"kiss-icp": {"restart_after": 30.0}, "small-gicp": {"max_correspondence": 1.0}}``.
    """
    from slam import BACKENDS
    from slam.backend import config_from_dict

    where = "backend config"
    if config is not None and not isinstance(config, dict):
        import yaml

        from slamfd.core import yamlload

        where = str(config)
        if not Path(config).is_file():
            raise InputError(f"{config}: no such backend config file")
        try:
            config = yamlload.load(Path(config).read_text()) or {}
        except yaml.YAMLError as err:
            raise InputError(f"{where}: not YAML ({str(err).splitlines()[0]})") from None
        if not isinstance(config, dict):
            raise InputError(f"{where}: should map backend names to their settings, but was {config!r}")
    config = config or {}
    for key in config:
        if key not in BACKENDS:
            raise InputError(f"{where}: unknown backend {key!r}; backends: {', '.join(BACKENDS)}")
    out = []
    for n in names:
        if n not in BACKENDS:
            raise InputError(f"unknown backend {n!r}; backends: {', '.join(BACKENDS)}")
        cls = BACKENDS[n]
        out.append(cls(config_from_dict(cls.config_type, config.get(n), f"{where}: {n}")))
    if not out:
        raise InputError("slam-eval needs at least one backend")
    if len(set(names)) != len(names):
        raise InputError(f"backend {next(n for n in names if list(names).count(n) > 1)!r} is given twice")
    return out


def direction_config(direction):
    """The :class:`slam.directional.DirectionConfig` of ``direction`` (see :func:`slam_eval`), or None."""
    from slam.backend import config_from_dict
    from slam.directional import DirectionConfig

    if direction is False or direction is None:
        return None
    if direction is True:
        return DirectionConfig()
    if isinstance(direction, DirectionConfig):
        return direction
    return config_from_dict(DirectionConfig, direction, "direction gate")


@dataclass
class BackendResult:
    """Everything measured for one backend."""

    name: str
    config: dict
    plain: np.ndarray
    gated: np.ndarray
    errors: np.ndarray
    gated_errors: np.ndarray
    seconds: np.ndarray
    gated_seconds: np.ndarray
    rows: list
    pr: list
    ape_plain: float
    ape_gated: float
    ape_oracle: float
    baseline_rows: dict = field(default_factory=dict)
    direction: np.ndarray | None = None
    direction_errors: np.ndarray | None = None
    direction_from_scan: np.ndarray | None = None
    ape_direction: float = float("nan")
    gated_direction: np.ndarray | None = None
    ape_gated_direction: float = float("nan")
    ape_gated_direction_oracle: float = float("nan")


def slam_eval(
    dataset,
    out,
    model=None,
    backends=("kiss-icp", "small-gicp"),
    baselines=DEFAULT_BASELINES,
    backend_config=None,
    pair_pairs: int = PAIR_TIMING_PAIRS,
    progress: bool = False,
    log=None,
    modes=None,
    ceiling=None,
    direction=True,
) -> dict:
    """Run experiment 3 and the gated odometry on ``dataset``; write the results into the folder ``out``.

    Parameters
    ----------
    dataset : a dataset path (file or shard directory).
    out : output folder (created).
    model : the detector: a model file, ``rules``, or None for the shipped default model.
    backends : backend names (:data:`slam.BACKENDS`).
    backend_config : optional per-backend config fields, a mapping or a YAML file (see
        :func:`make_backends`); every config used is written to ``config.json``.
    baselines : comparison detectors (``observability``, ``degeneracy@TRAIN[:SPLIT]``, ``rules`` or model
        files); their Table IV counts go to ``baselines.csv``.
    pair_pairs : consecutive scan pairs timed with the plain small-gicp pair registration.
    progress : show progress bars while descriptors are computed.
    log : optional callable taking a str: one line at each stage, with the elapsed time.
    modes : optional path of the two-mode SLAM detectors (:func:`detector.slamdetect.save_modes`): each
        mode's ROC AUC against its backend's aberrance, and its keep rule's shares, go to ``modes.csv``
        and the report beside Table IV.
    ceiling : optional path of ``benchmarks/ceiling.py``'s Markdown output, shown beside them.
    direction : the direction gate (:mod:`slam.directional`): True for the default
        :class:`slam.directional.DirectionConfig`, a config or a mapping of its fields, or False to skip
        it (it estimates the normals of every scan, some 30 ms a frame).

    Returns
    -------
    dict: the summary also written as ``summary.json``.

    Writes
    ------
    ``table4.csv`` (:data:`slam.metrics.TABLE4_COLUMNS`), ``baselines.csv``, ``precision_recall.csv``,
    ``curve.csv``, ``errors.csv`` (per frame), ``report.md`` and ``report.html``, ``figure3.png``,
    ``curve.png``, ``config.json`` (backends' configs, detector, dataset), ``summary.json`` and TUM
    trajectories ``truth.tum``, ``odometry.tum``, ``<backend>-plain.tum``, ``<backend>-gated.tum``,
    ``<backend>-direction.tum``, ``<backend>-gated-direction.tum``.
    """
    t_start = time.perf_counter()
    _log = log or (lambda s: None)

    def say(text: str) -> None:
        _log(f"[{time.perf_counter() - t_start:6.1f} s] {text}")

    out = Path(out)
    bks = make_backends(list(backends), backend_config)
    detector_model = resolve_detector(model, dataset)  # bad names fail here, before any work
    baseline_models = [resolve_detector(str(b)) for b in baselines]
    mode_detectors = None
    if modes is not None:
        from detector.slamdetect import load_modes, read_ceiling

        mode_detectors, mode_about = load_modes(modes)
    ceiling_rows = read_ceiling(ceiling) if ceiling is not None else None
    dir_cfg = direction_config(direction)
    out.mkdir(parents=True, exist_ok=True)
    _drop_stale_trajectories(out, [b.name for b in bks], say)
    frames = load_frames(dataset)
    F = len(frames.t)
    say(f"{dataset}: {F} frames, {int(frames.first.sum())} sequence(s)")
    det = decide(dataset, detector_model, "default" if model is None else str(model), progress=progress)
    comps, physics = [], {}
    for b, m in zip(baselines, baseline_models, strict=True):
        comps.append(decide(dataset, m, str(b), progress=progress, physics_cache=physics))
        say(f"baseline {b}: {int((comps[-1].decision == -1).sum())} of {F} frames flagged")
    flagged = det.decision == -1
    keep = keep_rule(det.decision, frames.first)
    say(
        f"detector ({det.about['method']}): {int(flagged.sum())} of {F} frames flagged, "
        f"{int(keep.sum())} kept"
    )

    write_tum(out / "truth.tum", frames.t, frames.pose)
    odo = odometry_trajectory(frames)
    write_tum(out / "odometry.tum", frames.t, odo)
    ape_odom = ape_rmse(frames.t, odo, frames.pose)

    infos = None
    if dir_cfg is not None:
        from slam.directional import scan_information

        infos = np.stack([scan_information(xy, dir_cfg) for xy in frames.scans])
        say(f"direction gate: the scans' information ({dir_cfg.rule}, ratio {dir_cfg.ratio:g})")

    results, runs = [], {}
    for b in bks:
        diag = []
        plain, sec, _ = run_backend(b, frames, diagnostics=diag)
        gated, gsec, _ = run_backend(b, frames, gate=flagged)
        err = displacement_errors(plain, frames.pose, frames.first)
        runs[b.name] = (err, diag[0])
        gerr = displacement_errors(gated, frames.pose, frames.first)
        # the same gate drawn from the truth: the plain run's aberrant frames (a reference, not a detector)
        oracle, _, _ = run_backend(b, frames, gate=np.nan_to_num(err[:, 0]) > HEADLINE_CM / 100.0)
        r = BackendResult(
            name=b.name,
            config=b.describe(),
            plain=plain,
            gated=gated,
            errors=err,
            gated_errors=gerr,
            seconds=sec,
            gated_seconds=gsec,
            rows=table4(b.name, err, keep),
            pr=precision_recall(err, keep),
            ape_plain=ape_rmse(frames.t, plain, frames.pose),
            ape_gated=ape_rmse(frames.t, gated, frames.pose),
            ape_oracle=ape_rmse(frames.t, oracle, frames.pose),
        )
        for c in comps:
            r.baseline_rows[c.name] = table4(b.name, err, keep_rule(c.decision, frames.first))
        write_tum(out / f"{b.name}-plain.tum", frames.t, plain)
        write_tum(out / f"{b.name}-gated.tum", frames.t, gated)
        if infos is not None:
            from slam.directional import fuse_trajectory

            r.direction, r.direction_from_scan = fuse_trajectory(
                plain, frames.odom, frames.first, infos, dir_cfg
            )
            r.direction_errors = displacement_errors(r.direction, frames.pose, frames.first)
            r.ape_direction = ape_rmse(frames.t, r.direction, frames.pose)
            write_tum(out / f"{b.name}-direction.tum", frames.t, r.direction)
            # the detector's flag: the frame's scan is fused by direction, the others kept whole
            r.gated_direction, _ = fuse_trajectory(plain, frames.odom, frames.first, infos, dir_cfg, flagged)
            r.ape_gated_direction = ape_rmse(frames.t, r.gated_direction, frames.pose)
            write_tum(out / f"{b.name}-gated-direction.tum", frames.t, r.gated_direction)
            truth_gate = np.nan_to_num(err[:, 0]) > HEADLINE_CM / 100.0
            od, _ = fuse_trajectory(plain, frames.odom, frames.first, infos, dir_cfg, truth_gate)
            r.ape_gated_direction_oracle = ape_rmse(frames.t, od, frames.pose)
        results.append(r)
        say(
            f"{b.name}: {1000 * np.median(sec[1:]):.2f} ms a frame, APE plain {r.ape_plain:.2f} m, "
            f"gated {r.ape_gated:.2f} m"
            + (f", by direction {r.ape_direction:.2f} m" if infos is not None else "")
        )
    pair_sec = time_pair_registration(frames, pair_pairs)
    summary = _summary(dataset, det, comps, results, ape_odom, pair_sec, keep, flagged)
    if mode_detectors is not None or ceiling_rows is not None:
        summary["modes"] = _modes(
            out, mode_detectors, mode_about if modes else {}, runs, frames, ceiling_rows
        )
        say(f"detector modes: {len(summary['modes']['rows'])} rows")
    _write_tables(out, det, comps, results, frames, keep)
    _figures(out, results, keep, det, frames)
    summary["wall_seconds"] = time.perf_counter() - t_start
    (out / "config.json").write_text(
        json.dumps(
            {
                "dataset": str(dataset),
                "detector": det.about,
                "baselines": [c.about for c in comps],
                "backends": [r.config for r in results],
                "tolerances_cm": list(TOLERANCES_CM),
                "direction_gate": None if dir_cfg is None else asdict(dir_cfg),
                "pair_registration": {
                    "pairs": int(len(pair_sec)),
                    "registration": "GICP",
                    "downsampling": PAIR_DOWNSAMPLING,
                },
            },
            indent=2,
        )
        + "\n"
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    _report(out, summary, results, comps)
    return summary


#: Columns of ``modes.csv``: each SLAM detector mode against its backend's aberrance at 15 cm.
MODES_COLUMNS: tuple[str, ...] = (
    "backend",
    "mode",
    "roc_auc",
    "threshold",
    "aberrant_kept_share",
    "good_kept_share",
)


def _modes(out, detectors, about, runs, frames, ceiling) -> dict:
    """The two-mode detectors' figures (and the ceiling's) on this dataset: written to ``modes.csv``."""
    rows = []
    if detectors:
        from detector.slamdetect import mode_rows, scan_columns

        rows = mode_rows(detectors, scan_columns(frames)[0], runs, frames.first, HEADLINE_CM / 100.0)
    _csv(
        out / "modes.csv",
        MODES_COLUMNS,
        [[_g(r[c]) if isinstance(r[c], float) else r[c] for c in MODES_COLUMNS] for r in rows],
    )
    return {
        "about": about,
        "rows": [{c: r[c] for c in MODES_COLUMNS} for r in rows],
        "ceiling": {k: [list(v) for v in rs] for k, rs in (ceiling or {}).items()},
    }


def _row_at(rows, tol=HEADLINE_CM):
    return next(r for r in rows if r.tolerance_cm == tol)


def _summary(dataset, det, comps, results, ape_odom, pair_sec, keep, flagged) -> dict:
    s = {
        "dataset": str(dataset),
        "detector": det.about,
        "frames": int(len(keep)),
        "flagged": int(flagged.sum()),
        "kept": int(keep.sum()),
        "ape_odometry_m": ape_odom,
        "pair_registration_ms": {
            "mean": 1000 * float(pair_sec.mean()) if len(pair_sec) else float("nan"),
            "median": 1000 * float(np.median(pair_sec)) if len(pair_sec) else float("nan"),
            "pairs": int(len(pair_sec)),
        },
        "backends": {},
    }
    for r in results:
        h = _row_at(r.rows)
        good = h.total - h.slam
        good_kept = h.kept - h.slam_fd
        s["backends"][r.name] = {
            "table4": [dict(zip(TABLE4_COLUMNS, row.as_list(), strict=True)) for row in r.rows],
            "kept_share_all": h.kept / h.total,
            "good_frames": good,
            "good_kept": good_kept,
            "kept_share_good": good_kept / good if good else float("nan"),
            "aberrant_kept_share": h.slam_fd / h.slam if h.slam else float("nan"),
            "ape_plain_m": r.ape_plain,
            "ape_gated_m": r.ape_gated,
            "ape_gated_by_truth_m": r.ape_oracle,
            "ape_direction_m": r.ape_direction,
            "ape_gated_direction_m": r.ape_gated_direction,
            "ape_gated_direction_by_truth_m": r.ape_gated_direction_oracle,
            "direction_scan_directions_mean": (
                float(np.nanmean(r.direction_from_scan))
                if r.direction_from_scan is not None
                else float("nan")
            ),
            "ms_per_frame": {
                "mean": 1000 * float(r.seconds[1:].mean()),
                "median": 1000 * float(np.median(r.seconds[1:])),
            },
            "gated_ms_per_frame": {"mean": 1000 * float(r.gated_seconds[1:].mean())},
            "baselines": {
                name: {
                    "kept": _row_at(rows).kept,
                    "slam_fd": _row_at(rows).slam_fd,
                    "slam": _row_at(rows).slam,
                }
                for name, rows in r.baseline_rows.items()
            },
        }
    return s


def _csv(path, header, rows) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def _g(v) -> str:
    return "nan" if v != v else f"{v:.6g}"


def _write_tables(out, det, comps, results, frames, keep) -> None:
    _csv(out / "table4.csv", TABLE4_COLUMNS, [row.as_list() for r in results for row in r.rows])
    _csv(
        out / "baselines.csv",
        ("detector",) + TABLE4_COLUMNS,
        [[name, *row.as_list()] for r in results for name, rows in r.baseline_rows.items() for row in rows],
    )
    _csv(
        out / "precision_recall.csv",
        ("backend", "tolerance_cm", "aberrant", "dropped", "true_detections", "precision", "recall"),
        [
            [
                r.name,
                p["tolerance_cm"],
                p["aberrant"],
                p["dropped"],
                p["true_detections"],
                _g(p["precision"]),
                _g(p["recall"]),
            ]
            for r in results
            for p in r.pr
        ],
    )
    rows = []
    for r in results:
        th, kept, ab = kept_curve(r.errors, det.score, frames.first)
        rows += [[r.name, _g(float(a)), int(b), int(c)] for a, b, c in zip(th, kept, ab, strict=True)]
    _csv(out / "curve.csv", ("backend", "threshold", "kept", f"aberrant_kept_{HEADLINE_CM}cm"), rows)
    fam = frames.family if frames.family is not None else np.full(len(keep), "")
    rows = []
    for r in results:
        ab = np.nan_to_num(r.errors[:, 0]) > HEADLINE_CM / 100.0
        for f in dict.fromkeys(fam.tolist()):
            m = fam == f
            rows.append(
                [
                    r.name,
                    f,
                    int(m.sum()),
                    int((det.decision[m] == -1).sum()),
                    int(keep[m].sum()),
                    int(ab[m].sum()),
                    int((ab & keep)[m].sum()),
                ]
            )
    _csv(out / "by_family.csv", BY_FAMILY_COLUMNS, rows)
    header = ["frame", "family", "decision", "score", "kept"]
    for r in results:
        header += [
            f"{r.name}_translation",
            f"{r.name}_rotation",
            f"{r.name}_gated_translation",
            f"{r.name}_gated_rotation",
        ]
        if r.direction_errors is not None:
            header += [f"{r.name}_direction_translation", f"{r.name}_direction_rotation"]
    body = []
    for k in range(len(keep)):
        row = [k, fam[k], int(det.decision[k]), _g(float(det.score[k])), int(keep[k])]
        for r in results:
            row += [_g(float(v)) for v in (*r.errors[k], *r.gated_errors[k])]
            if r.direction_errors is not None:
                row += [_g(float(v)) for v in r.direction_errors[k]]
        body.append(row)
    _csv(out / "errors.csv", header, body)


def _figures(out, results, keep, det, frames) -> None:
    from matplotlib.figure import Figure

    n = len(results)
    fig = Figure(figsize=(5.5 * n, 4))
    axes = fig.subplots(1, n, squeeze=False)
    for ax, r in zip(axes[0], results, strict=True):
        e = 100.0 * r.errors[:, 0]
        ok = np.isfinite(e)
        low = 0.1  # cm: smaller errors are drawn in the first bin
        bins = np.geomspace(low, max(200.0, float(np.nanmax(e)) * 1.01), 50)
        shown = np.clip(e, low, None)
        ax.hist(shown[ok], bins=bins, histtype="step", lw=1.5, label=f"SLAM ({int(ok.sum())} frames)")
        ax.hist(
            shown[ok & keep],
            bins=bins,
            histtype="stepfilled",
            alpha=0.5,
            label=f"SLAM+FD ({int((ok & keep).sum())} kept)",
        )
        ax.axvline(HEADLINE_CM, color="k", ls="--", lw=0.8, label=f"{HEADLINE_CM} cm")
        ax.set_xscale("log")
        ax.set_xlabel("displacement translation error (cm)")
        ax.set_ylabel("frames")
        ax.set_title(f"{r.name}")
        ax.legend(fontsize=8)
    fig.suptitle("Figure 3: displacement errors with and without the failure detector")
    fig.tight_layout()
    fig.savefig(out / "figure3.png", dpi=110)

    fig = Figure(figsize=(6, 4.5))

    ax = fig.subplots()
    for r in results:
        _, kept, ab = kept_curve(r.errors, det.score, frames.first)
        ax.plot(kept, ab, label=r.name)
        h = _row_at(r.rows)
        ax.plot([h.kept], [h.slam_fd], "o", color=ax.lines[-1].get_color())
    ax.set_xlabel("frames kept")
    ax.set_ylabel(f"aberrant estimates kept ({HEADLINE_CM} cm)")
    ax.set_title(
        "Aberrant kept against frames kept, as the score threshold moves\n(dot: the detector's decisions)"
    )
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=110)


def _pct(a, b) -> str:
    return "n/a" if not b else f"{a} / {b} ({100.0 * a / b:.1f} %)"


def _report(out, summary, results, comps) -> None:
    from detector.experiments.report import Figure, Report, Table

    rep = Report("SLAM with and without the failure detector")
    d = summary["detector"]
    rep.add(
        "Setup",
        f"Dataset ```{summary['dataset']}```: {summary['frames']} frames. Detector: ```{d['model']}``` "
        f"({d['method']}, trained on {d['trained_on']}"
        + (", **which is this dataset**" if d["trained_on_this_dataset"] else "")
        + f"); it flags {summary['flagged']} frames and the keep rule keeps {summary['kept']}. "
        f"Wall time {summary.get('wall_seconds', float('nan')):.1f} s. Backend configs: ```config.json```.",
    )
    for r in results:
        header = ["", *[f"{row.tolerance_cm} cm" for row in r.rows]]
        rows = [["SLAM", *[row.slam for row in r.rows]], ["SLAM+FD", *[row.slam_fd for row in r.rows]]]
        b = summary["backends"][r.name]
        h = _row_at(r.rows)
        rep.add(
            f"Table IV: {r.name}",
            Table(f"Aberrant displacement estimates ({r.name})", header, rows, files=("table4.csv",)),
            f"Frames kept: {_pct(h.kept, h.total)} of all; good frames kept at {HEADLINE_CM} cm: "
            f"{_pct(b['good_kept'], b['good_frames'])}; aberrant estimates kept at {HEADLINE_CM} cm: "
            f"{_pct(h.slam_fd, h.slam)}.",
            Table(
                "Precision and recall of the detector against aberrance",
                ["tolerance (cm)", "aberrant", "dropped", "precision", "recall"],
                [[p["tolerance_cm"], p["aberrant"], p["dropped"], p["precision"], p["recall"]] for p in r.pr],
                files=("precision_recall.csv",),
            ),
        )
    if "modes" in summary:
        m = summary["modes"]
        rows = [
            [r["backend"], r["mode"], r["roc_auc"], r["aberrant_kept_share"], r["good_kept_share"]]
            for r in m["rows"]
        ]
        for name, crows in m["ceiling"].items():
            for seed, pair, loo in crows:
                rows.append([name, f"ceiling, seed {seed}: another run's error", pair, "", ""])
                rows.append([name, f"ceiling, seed {seed}: the other runs' aberrant share", loo, "", ""])
        rep.add(
            "SLAM detector modes",
            f"Each mode's score against its backend's aberrance ({HEADLINE_CM} cm) on this dataset; the "
            "kept shares are the keep rule's at the threshold calibrated on other sequences "
            f"({m['about'].get('calibrated_on', 'see the mode file')}). The ceiling rows are the ROC AUC of "
            "one run's errors (and of the other runs' aberrant share) against another run's aberrance over "
            "the same world: the most a detector that reads the world, not this run's noise, can be "
            "expected to reach. The backend mode reads the run's own state and can exceed them.",
            Table(
                "ROC AUC and shares kept",
                ["backend", "mode", "ROC AUC", "aberrant kept", "good kept"],
                rows,
                files=("modes.csv",),
            ),
        )
    with open(out / "by_family.csv", newline="") as fh:
        fam_rows = list(csv.reader(fh))[1:]
    if fam_rows:
        rep.add(
            "By section",
            Table(
                f"Flagged, kept and aberrant ({HEADLINE_CM} cm) frames per family",
                ["backend", "family", "frames", "flagged", "kept", "aberrant", "aberrant kept"],
                fam_rows,
                files=("by_family.csv",),
            ),
        )
    if comps:
        rows = []
        for r in results:
            for name, brows in r.baseline_rows.items():
                h = _row_at(brows)
                rows.append([r.name, name, h.slam, h.slam_fd, h.kept, h.total])
        rep.add(
            "Physics baselines",
            Table(
                f"At {HEADLINE_CM} cm",
                ["backend", "detector", "SLAM", "SLAM+FD", "kept", "total"],
                rows,
                files=("baselines.csv",),
            ),
        )
    rows = [["wheel odometry", "", summary["ape_odometry_m"]]]
    for r in results:
        rows += [
            [r.name, "plain", r.ape_plain],
            [r.name, "gated by the detector", r.ape_gated],
            [
                r.name,
                f"gated by the truth (its aberrant frames at {HEADLINE_CM} cm; a reference)",
                r.ape_oracle,
            ],
        ]
        if r.direction is not None:
            rows += [
                [r.name, "gated by direction, every frame", r.ape_direction],
                [r.name, "flagged frames gated by direction (the map kept)", r.ape_gated_direction],
                [r.name, "aberrant frames gated by direction (a reference)", r.ape_gated_direction_oracle],
            ]
    rep.add(
        "Detector-gated odometry",
        f"Flagged frames ({summary['flagged']} of {summary['frames']}) do not use the scan matcher: the "
        "pose follows the wheel odometry and the map is not updated. The run gated by the truth skips "
        "the frames where the plain run was aberrant: what a detector that knew the truth would give. "
        "The run gated by direction fuses each of the plain run's displacements with the odometry "
        "increment: the scan's component in the directions its information constrains (estimated "
        "normals; the eigenvalues of the information whitened by the odometry's covariance above the "
        "ratio in config.json) and where it agrees with the odometry (within max_sigmas of its standard "
        "deviation), the odometry's in the others. The flagged frames gated by direction: the plain run "
        "(its map kept up to date), where only the frames the detector flags are fused by direction.",
        Table("APE (translation RMSE, m, no alignment)", ["backend", "run", "APE"], rows),
    )
    pr = summary["pair_registration_ms"]
    rows = [
        [
            r.name,
            summary["backends"][r.name]["ms_per_frame"]["mean"],
            summary["backends"][r.name]["ms_per_frame"]["median"],
        ]
        for r in results
    ]
    rows.append([f"plain small-gicp pair registration ({pr['pairs']} pairs)", pr["mean"], pr["median"]])
    rep.add("Time", Table("Per-frame time (ms)", ["", "mean", "median"], rows))
    rep.add(
        "Figures",
        Figure(out / "figure3.png", "Figure 3: displacement errors with and without FD"),
        Figure(out / "curve.png", "Aberrant estimates kept against frames kept"),
    )
    rep.write(out)
