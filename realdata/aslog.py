"""Label a simulated dataset the way a real log is labeled: ``slamfd label-as-log``.

A detector trained in simulation is judged on real logs against the labels of :mod:`realdata.labels`,
which differ from the simulator's own in what they can know: normals estimated on the scan instead of the
true ones, the matcher's indoor voxel sizes, the prior window of a robot and a map of the scans around the
reference path. :func:`label_as_log` gives a simulated dataset those same labels: every sequence is taken
as if it were a log, with its true poses as the corrected poses and its simulated odometry as the
odometry, and :func:`realdata.labels.label_signals` computes the signals; the dataset's label rule then
decides them. Training on such a copy asks the learner for the failures that the real labels count
(docs/real-logs.md measures what this changes).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import yaml

from slamfd.core.errors import InputError

#: Root attribute naming where the label signals of a dataset come from.
LABEL_SOURCE_ATTR = "label_source"
LABEL_SOURCE = "realdata.labels: labeled as a real log (estimated normals, indoor matcher)"


def _origin(ds) -> np.ndarray:
    """The sensor centre of a single-sensor rig, or the vehicle origin for a rig of several sensors."""
    try:
        mounts = np.asarray(ds.sensors.get("mount_poses"), dtype=np.float64).reshape(-1, 3)
    except (TypeError, ValueError):
        return np.zeros(2)
    return mounts[0, :2].copy() if len(mounts) == 1 else np.zeros(2)


def label_as_log(path, out, config=None, force: bool = False, progress: bool = False) -> dict:
    """Write a copy of the dataset file ``path`` to ``out`` with the label signals of a real log.

    Parameters
    ----------
    path : a dataset ``.h5`` file (simulated or imported).
    out : the new dataset file; refused if it exists, unless ``force``.
    config : :class:`realdata.labels.RealLabelConfig` (default: its defaults, those of ``import-carmen``).
    progress : draw a progress bar over the frames.

    Returns
    -------
    dict with ``frames``, ``failure``, ``changed`` (labels that differ from the source's) and ``out``.
    """
    from simulator.labels import LabelRule, default_rule
    from slamfd.core.dataset import open_dataset
    from slamfd.core.progress import progress_bar

    from .labels import RealLabelConfig, label_signals

    path, out = Path(path), Path(out)
    if not path.is_file():
        raise InputError(
            f"{path}: no such dataset file"
            if not path.exists()
            else f"{path}: label-as-log reads one .h5 dataset file, not a shard directory"
        )
    if out.resolve() == path.resolve():
        raise InputError(f"{out}: the output must be a new file, not the dataset itself")
    if out.is_dir():
        raise InputError(f"{out}: is a directory; label-as-log writes one dataset file")
    if out.exists() and not force:
        raise InputError(f"{out}: exists; --force replaces it")
    if not out.parent.is_dir():
        raise InputError(f"{out.parent}: the output folder does not exist")
    cfg = config or RealLabelConfig()
    with open_dataset(path) as ds:
        F = len(ds)
        seq = np.asarray(ds.frames["sequence"])
        poses, odom = np.asarray(ds.frames["pose"]), np.asarray(ds.frames["odom"])
        t = np.asarray(ds.frames["t"])
        old = np.asarray(ds.frames["label"]).copy()
        origin = _origin(ds)
        rule_text = ds.attrs.get("label_rule", "") or ""
        signals = {
            "crb_sigma_xy": np.full(F, np.nan),
            "crb_sigma_yaw": np.full(F, np.nan),
            "ambiguity": np.full(F, np.nan),
            "match_error": np.full((F, 2), np.nan),
        }
        every = [np.asarray(xy, dtype=np.float64) for _, batch in ds.iter_scans(batch=512) for xy in batch]
        bar = progress_bar(F, "label-as-log", progress, leave=False)
        for s in np.unique(seq):
            rows = np.flatnonzero(seq == s)
            scans = [every[k] for k in rows]
            step = (lambda _k: bar.update(1)) if bar is not None else None
            got = label_signals(scans, poses[rows], odom[rows], t[rows], cfg, origin, progress=step)
            for k, v in got.items():
                signals[k][rows] = v
        if bar is not None:
            bar.close()
    rule = LabelRule.from_yaml(rule_text, f"{path}: label_rule") if rule_text.strip() else default_rule()
    from slamfd.core.dataset import signals_of

    labels = np.asarray(rule.apply(signals_of(signals)), dtype=np.int8).reshape(F)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    try:
        shutil.copyfile(path, tmp)
        with open_dataset(tmp, mode="a") as ds:
            ds.write_signals(
                signals,
                labels,
                rule.to_yaml(),
                {
                    LABEL_SOURCE_ATTR: LABEL_SOURCE,
                    "real_label_config": yaml.safe_dump(cfg.to_dict(), sort_keys=False),
                },
            )
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return {
        "frames": F,
        "failure": int(np.sum(labels == -1)),
        "changed": int(np.sum(labels != old)),
        "out": str(out),
    }
