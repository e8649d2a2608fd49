"""A dataset as a learning problem: descriptor matrix, labels, and the frame's environment and family.

The descriptors are the ones stored in the dataset by ``slamfd describe`` when they were computed with the
requested detector config; otherwise they are computed here, in memory (the dataset is not changed).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenes.errors import InputError

from ..config import DetectorConfig
from ..descriptors import DESCRIPTOR_NAMES
from ..physics import PHYSICS_NAMES


@dataclass(frozen=True)
class LearningSet:
    """The frames of one dataset, ready for a learner.

    Attributes
    ----------
    name : display name (the dataset spec's ``name``, else the file name).
    path : the dataset path.
    X : (F, D) float64, the descriptor columns ``columns`` of every frame.
    y : (F,) int64, the stored label, +1 favorable, -1 failure.
    columns : the D descriptor column names.
    groups : (F,) int64, the sequence (environment) of every frame: cross-validation never splits one.
    sequence_names : (S,) str, name of every sequence.
    family : (F,) str, the family of every frame (a circuit frame takes its section's family).
    split : (F,) str, ``train``, ``test`` or empty.
    spec_hash : SHA-256 of the dataset's stored spec YAML (hex), which identifies the training data.
    config_yaml : the detector config that computed ``X``.
    """

    name: str
    path: str
    X: np.ndarray
    y: np.ndarray
    columns: tuple[str, ...]
    groups: np.ndarray
    sequence_names: np.ndarray
    family: np.ndarray
    split: np.ndarray
    spec_hash: str
    config_yaml: str

    def __len__(self) -> int:
        return len(self.y)

    def subset(self, mask) -> LearningSet:
        """The frames where ``mask`` (bool (F,) or an index array) holds."""
        from dataclasses import replace

        return replace(
            self,
            X=self.X[mask],
            y=self.y[mask],
            groups=self.groups[mask],
            family=self.family[mask],
            split=self.split[mask],
        )

    def of_split(self, split: str) -> LearningSet:
        """The frames of ``split`` (``train`` or ``test``); an error if there are none."""
        mask = self.split == split
        if not mask.any():
            raise InputError(f"{self.path}: no frames in the {split!r} split")
        return self.subset(mask)

    def select(self, columns) -> LearningSet:
        """The same frames with only ``columns`` (names among :attr:`columns`), in that order."""
        from dataclasses import replace

        idx = column_indices(columns, self.columns)
        return replace(self, X=self.X[:, idx], columns=tuple(self.columns[i] for i in idx))


def column_indices(columns, available) -> list[int]:
    """Indices of ``columns`` in ``available``; an error that lists the available names otherwise."""
    available = list(available)
    cols = [c.strip() for c in (columns.split(",") if isinstance(columns, str) else columns)]
    if not cols or any(not c for c in cols):
        raise InputError(f"columns: need a comma-separated list of descriptor names, but was {columns!r}")
    missing = [c for c in cols if c not in available]
    if missing:
        raise InputError(f"unknown descriptor column {missing[0]!r}; columns: {','.join(available)}")
    if len(set(cols)) != len(cols):
        dup = next(c for c in cols if cols.count(c) > 1)
        raise InputError(f"columns: {dup!r} is listed twice")
    return [available.index(c) for c in cols]


def spec_hash(spec_yaml: str) -> str:
    """SHA-256 (hex) of a dataset's spec YAML."""
    return hashlib.sha256(spec_yaml.encode()).hexdigest()


def compute_descriptors(ds, config: DetectorConfig, batch: int = 512, progress: bool = False) -> np.ndarray:
    """The 20 descriptors of every frame of the open dataset ``ds``, (F, 20), without storing them."""
    from ..descriptors import SceneDescriptors, validate_scan

    mounts = ds.sensors.get("mount_poses")
    origins = None if mounts is None else np.asarray(mounts, dtype=np.float64)[:, :2]
    transformer = SceneDescriptors(config=config, sensor_origins=origins)
    values = np.zeros((len(ds), len(DESCRIPTOR_NAMES)))
    it = ds.iter_scans(batch=batch)
    sensors = ds.iter_scans(batch=batch, column="sensor") if origins is not None else None
    from simulator.progress import progress_bar

    bar = progress_bar(len(ds), f"describe {Path(str(ds.path)).name}", progress, leave=False)
    try:
        for start, scans in it:
            ids = None if sensors is None else next(sensors)[1]
            try:
                values[start : start + len(scans)] = transformer.transform(scans, sensor=ids)
            except InputError:
                for i, xy in enumerate(scans):  # name the dataset and the frame, not the batch slot
                    validate_scan(xy, f"{ds.path}: frame {start + i}")
                raise
            if bar is not None:
                bar.update(len(scans))
    finally:
        if bar is not None:
            bar.close()
    return values


def dataset_descriptors(ds, config: DetectorConfig, progress: bool = False) -> np.ndarray:
    """The 20 descriptors (F, 20) of the open dataset ``ds``: the stored ones when ``slamfd describe``
    computed them with ``config``, else computed now (and not stored)."""
    stored = ds.descriptors
    if stored is not None and tuple(stored[1]) == DESCRIPTOR_NAMES and same_config(stored[2], config):
        return np.asarray(stored[0], dtype=np.float64)
    return compute_descriptors(ds, config, progress=progress)


def dataset_physics(ds, progress: bool = False) -> np.ndarray:
    """The physics descriptors (F, 3) of the open dataset ``ds`` (:mod:`detector.physics`), seen from the
    sensor of a single-sensor rig, or from the vehicle origin for a rig of several sensors, with the range
    noise of the stored sensor settings (default 0.03 m)."""
    import yaml

    from ..physics import PhysicsDescriptors

    origin, sigma_r = (0.0, 0.0), 0.03
    try:
        mounts = np.asarray(ds.sensors.get("mount_poses"), dtype=np.float64).reshape(-1, 3)
        if len(mounts) == 1:
            origin = (float(mounts[0, 0]), float(mounts[0, 1]))
    except (TypeError, ValueError):  # no rig stored, or one of several sensors: the vehicle origin
        pass
    try:
        settings = yaml.safe_load(str(ds.sensors.get("settings", "")) or "{}")
        if isinstance(settings, dict) and isinstance(settings.get("range_noise"), (int, float)):
            sigma_r = float(settings["range_noise"])
    except yaml.YAMLError:
        pass
    tr = PhysicsDescriptors(sigma_r=sigma_r)
    out = np.zeros((len(ds), 3))
    from simulator.progress import progress_bar

    bar = progress_bar(len(ds), "physics", progress, leave=False)
    for start, scans in ds.iter_scans(batch=512):
        out[start : start + len(scans)] = tr.transform(scans, [origin] * len(scans))
        if bar is not None:
            bar.update(len(scans))
    if bar is not None:
        bar.close()
    return out


def load_learning_set(
    path, config: DetectorConfig | None = None, columns=None, progress: bool = False, physics: bool = False
) -> LearningSet:
    """Open a dataset and return it as a :class:`LearningSet`.

    Parameters
    ----------
    path : a dataset file or shard directory.
    config : the detector config of the descriptors (default ``DetectorConfig()``). Stored descriptors are
        used only if they were computed with this config; otherwise they are computed here.
    columns : descriptor column names to keep (a list, or a comma-separated string); default all 20.
    progress : show a progress bar while computing descriptors.
    physics : also compute the physics descriptors (:data:`detector.physics.PHYSICS_NAMES`, for the
        physics baselines) and append them as columns.

    Raises
    ------
    DatasetError, InputError
        For a dataset that cannot be read, or unknown columns.
    """
    from simulator.dataset import open_dataset

    cfg = config or DetectorConfig()
    with open_dataset(path) as ds:
        X = dataset_descriptors(ds, cfg, progress=progress)
        if physics:
            X = np.c_[X, dataset_physics(ds, progress=progress)]
        y = np.asarray(ds.frames["label"], dtype=np.int64)
        seq = np.asarray(ds.frames["sequence"], dtype=np.int64)
        family = np.array([_text(f) for f in ds.frames["family"]], dtype=object)
        split = ds.split_of_frames().astype(object)
        names = np.array([s["name"] or s["scene"] for s in ds.sequences], dtype=object)
        spec = str(ds.attrs.get("spec", ""))
        try:
            import yaml

            title = (yaml.safe_load(spec) or {}).get("name") or Path(str(path)).stem
        except Exception:  # a spec that is not YAML still names nothing
            title = Path(str(path)).stem
    bad = ~np.isin(y, (-1, 1))
    if bad.any():
        raise InputError(
            f"{path}: frame {int(np.flatnonzero(bad)[0])} has label {int(y[bad][0])}; labels must be +1 or -1"
        )
    ls = LearningSet(
        name=str(title),
        path=str(path),
        X=X,
        y=y,
        columns=DESCRIPTOR_NAMES + (PHYSICS_NAMES if physics else ()),
        groups=seq,
        sequence_names=names,
        family=family,
        split=split,
        spec_hash=spec_hash(spec),
        config_yaml=cfg.to_yaml(),
    )
    return ls if columns is None else ls.select(columns)


def _text(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


def same_config(yaml_text: str, cfg: DetectorConfig) -> bool:
    """Whether a stored detector config YAML is ``cfg`` (an unreadable one is not)."""
    try:
        return DetectorConfig.from_yaml(yaml_text) == cfg
    except Exception:  # stored by an older or foreign config schema: recompute
        return False
