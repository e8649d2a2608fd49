"""A dataset as a learning problem: descriptor matrix, labels, and the frame's environment and family.

The descriptors are the ones stored in the dataset by ``slamfd describe`` when they were computed with the
requested detector config; otherwise they are computed here, in memory (the dataset is not changed).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from scenes.rig import SCAN_PATTERN, describe_rig  # noqa: F401 (describe_rig re-exported)
from slamfd.core import yamlload
from slamfd.core.errors import InputError

from ..config import DetectorConfig
from ..descriptors import DESCRIPTOR_NAMES
from ..physics import PHYSICS_NAMES
from ..registration import REGISTRATION_NAMES
from ..scanshape import SCANSHAPE_NAMES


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
    features : the columns a learner reads, when they were chosen (see :attr:`learner_columns`).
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
    features: tuple[str, ...] | None = None

    @property
    def learner_columns(self) -> tuple[str, ...]:
        """The columns a learner reads: the chosen ``features``, or every column but the physics ones
        (loaded only for the physics baselines)."""
        if self.features is not None:
            return self.features
        extra = (*PHYSICS_NAMES, *DERIVED_COLUMNS, *REGISTRATION_NAMES, *SCANSHAPE_NAMES)
        return tuple(c for c in self.columns if c not in extra)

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


#: The sensor-normalized *transfer* columns, derived from the 20 descriptors and the physics descriptors.
#: The paper's cardinals count points, so they scale with the beam count and field of view of one sensor;
#: divided by ``d3`` (the points of the scan) they become shares that another scanner sees alike. The
#: element counts (d5, d7, ... d19) and the two geometric spreads (d1, d2) are kept as they are, the
#: degeneracy factor (a sum over returns) is taken per return, and the Cramer-Rao bounds are physical
#: already. ``--columns transfer`` selects them (docs/real-logs.md measures what they buy).
SHARE_COLUMNS: tuple[str, ...] = tuple(f"d{k}/d3" for k in (4, 6, 8, 10, 12, 14, 16, 18, 20))
TRANSFER_COLUMNS: tuple[str, ...] = (
    ("d1", "d2")
    + tuple(f"d{k}" for k in (5, 7, 9, 11, 13, 15, 17, 19))
    + SHARE_COLUMNS
    + ("crb_xy", "crb_yaw", "degeneracy/d3")
)
#: Columns computed from the descriptors and the physics descriptors (loaded with ``physics=True``).
DERIVED_COLUMNS: tuple[str, ...] = SHARE_COLUMNS + ("degeneracy/d3",)
#: The transfer columns and the registration descriptors (:mod:`detector.registration`), which read the
#: previous scan and the odometry increment too.
TRANSFER_REG_COLUMNS: tuple[str, ...] = TRANSFER_COLUMNS + REGISTRATION_NAMES
#: The physics and registration columns of the car's default recipe (no point count, no family-shaped
#: descriptor).
PHYSICS_REG_COLUMNS: tuple[str, ...] = ("crb_xy", "crb_yaw", "degeneracy/d3") + REGISTRATION_NAMES
#: Those and the scan-shape descriptors (:mod:`detector.scanshape`): the odometry gap, the worst direction
#: of the full Fisher information and the self-ambiguity within the motion-prior window.
PHYSICS_REG_SHAPE_COLUMNS: tuple[str, ...] = PHYSICS_REG_COLUMNS + SCANSHAPE_NAMES
#: The transfer-reg columns and the scan-shape descriptors (a candidate set of the single-scanner recipe).
TRANSFER_REG_SHAPE_COLUMNS: tuple[str, ...] = TRANSFER_REG_COLUMNS + SCANSHAPE_NAMES
#: Named column sets that ``columns`` accepts instead of a list.
COLUMN_SETS: dict[str, tuple[str, ...]] = {
    "paper": DESCRIPTOR_NAMES,
    "transfer": TRANSFER_COLUMNS,
    "transfer-reg": TRANSFER_REG_COLUMNS,
    "physics-reg": PHYSICS_REG_COLUMNS,
    "physics-reg-shape": PHYSICS_REG_SHAPE_COLUMNS,
    "transfer-reg-shape": TRANSFER_REG_SHAPE_COLUMNS,
}


def derived_columns(descriptors: np.ndarray, physics: np.ndarray) -> np.ndarray:
    """The :data:`DERIVED_COLUMNS` (F, 10) of descriptors (F, 20) and physics descriptors (F, 3)."""
    descriptors = np.asarray(descriptors, dtype=np.float64).reshape(-1, len(DESCRIPTOR_NAMES))
    physics = np.asarray(physics, dtype=np.float64).reshape(-1, len(PHYSICS_NAMES))
    points = np.maximum(descriptors[:, 2], 1.0)  # d3; an empty scan has shares of 0
    shares = descriptors[:, [k - 1 for k in (4, 6, 8, 10, 12, 14, 16, 18, 20)]] / points[:, None]
    return np.c_[shares, physics[:, 2] - np.log10(points)]


def expand_columns(columns) -> list[str] | None:
    """A column list (list or comma-separated string, or a set name of :data:`COLUMN_SETS`) as names."""
    if columns is None:
        return None
    if isinstance(columns, str) and columns.strip() in COLUMN_SETS:
        return list(COLUMN_SETS[columns.strip()])
    return [c.strip() for c in (columns.split(",") if isinstance(columns, str) else columns)]


def needs_physics(columns) -> bool:
    """Whether ``columns`` (names) read the physics descriptors or columns derived from them."""
    return any(c in PHYSICS_NAMES or c in DERIVED_COLUMNS for c in (columns or ()))


def needs_registration(columns) -> bool:
    """Whether ``columns`` (names) read the registration descriptors."""
    return any(c in REGISTRATION_NAMES for c in (columns or ()))


def needs_scanshape(columns) -> bool:
    """Whether ``columns`` (names) read the scan-shape descriptors (:mod:`detector.scanshape`)."""
    return any(c in SCANSHAPE_NAMES for c in (columns or ()))


def dataset_registration(ds, progress: bool = False) -> np.ndarray:
    """The registration descriptors (F, 6) of the open dataset ``ds`` (:mod:`detector.registration`)."""
    from slamfd.core.progress import progress_bar

    from ..registration import registration_descriptors

    scans = [xy for _, batch in ds.iter_scans(batch=512) for xy in batch]
    bar = progress_bar(len(ds), "registration", progress, leave=False)
    out = registration_descriptors(
        scans,
        np.asarray(ds.frames["odom"]),
        np.asarray(ds.frames["sequence"]),
        progress=(lambda _k: bar.update(1)) if bar is not None else None,
    )
    if bar is not None:
        bar.close()
    return out


def is_single_scanner(ds) -> bool:
    """Whether the open dataset ``ds`` is seen by one scanner (its rig has one sensor)."""
    try:
        return len(np.asarray(ds.sensors.get("mount_poses"), dtype=np.float64).reshape(-1, 3)) == 1
    except (TypeError, ValueError):
        return False


def _stored_columns(ds, columns) -> np.ndarray | None:
    """The stored descriptor ``columns`` (F, len(columns)) of the open dataset ``ds``, or None unless
    ``slamfd describe`` stored every one of them."""
    stored = ds.descriptors
    if stored is None or not set(columns) <= set(stored.names):
        return None
    names = list(stored.names)
    return np.asarray(stored.values, dtype=np.float64)[:, [names.index(n) for n in columns]]


def stored_registration(ds) -> np.ndarray | None:
    """The registration descriptors (F, 6) that ``slamfd describe`` stored beside the 20 descriptors of the
    open dataset ``ds`` (they depend on the scans, the odometry and the sequences only, not on the detector
    config), or None when none are stored."""
    return _stored_columns(ds, REGISTRATION_NAMES)


def feature_matrix(ds, X, physics: bool, registration: bool, progress: bool = False, scanshape: bool = False):
    """The descriptors ``X`` (F, 20) of the open dataset ``ds`` with the physics and derived columns, the
    registration descriptors and the scan-shape descriptors (the stored ones when ``slamfd describe`` stored
    them, else computed now) appended as asked: ``(matrix, column names)``."""
    names = DESCRIPTOR_NAMES
    if physics:
        phys = dataset_physics(ds, progress=progress)
        X = np.c_[X, phys, derived_columns(X, phys)]
        names = names + PHYSICS_NAMES + DERIVED_COLUMNS
    if registration:
        reg = stored_registration(ds)
        X = np.c_[X, dataset_registration(ds, progress=progress) if reg is None else reg]
        names = names + REGISTRATION_NAMES
    if scanshape:
        X = np.c_[X, dataset_scanshape(ds, progress=progress)]
        names = names + SCANSHAPE_NAMES
    return X, names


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
    from slamfd.core.progress import progress_bar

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
    computed them with ``config`` (the first 20 stored columns; the registration descriptors may follow),
    else computed now (and not stored)."""
    stored = ds.descriptors
    n = len(DESCRIPTOR_NAMES)
    if stored is not None and tuple(stored[1][:n]) == DESCRIPTOR_NAMES and same_config(stored[2], config):
        return np.asarray(stored[0], dtype=np.float64)[:, :n]
    return compute_descriptors(ds, config, progress=progress)


def stored_physics(ds) -> np.ndarray | None:
    """The physics descriptors (F, 3) that ``slamfd describe`` stored beside the 20 descriptors of the open
    dataset ``ds`` (they depend on the scans and the stored sensor settings only, not on the detector
    config), or None when none are stored."""
    return _stored_columns(ds, PHYSICS_NAMES)


def dataset_physics(ds, progress: bool = False, stored: bool = True) -> np.ndarray:
    """The physics descriptors (F, 3) of the open dataset ``ds`` (:mod:`detector.physics`), seen from the
    sensor of a single-sensor rig, or from the vehicle origin for a rig of several sensors, with the range
    noise of the stored sensor settings (default 0.03 m): the ones ``slamfd describe`` stored, unless
    ``stored`` is False or none are stored, else computed now."""
    if stored:
        values = stored_physics(ds)
        if values is not None:
            return values

    from ..physics import PhysicsDescriptors

    origin, sigma_r = _sensor_origin_noise(ds)
    tr = PhysicsDescriptors(sigma_r=sigma_r)
    out = np.zeros((len(ds), 3))
    from slamfd.core.progress import progress_bar

    bar = progress_bar(len(ds), "physics", progress, leave=False)
    for start, scans in ds.iter_scans(batch=512):
        out[start : start + len(scans)] = tr.transform(scans, [origin] * len(scans))
        if bar is not None:
            bar.update(len(scans))
    if bar is not None:
        bar.close()
    return out


def stored_scanshape(ds) -> np.ndarray | None:
    """The scan-shape descriptors (F, 3) that ``slamfd describe`` stored in the open dataset ``ds``, or None
    when none are stored."""
    return _stored_columns(ds, SCANSHAPE_NAMES)


def _sensor_origin_noise(ds) -> tuple[tuple[float, float], float]:
    """The sensor centre of a single-sensor rig (else the vehicle origin) and the stored range noise
    (default 0.03 m) of the open dataset ``ds``."""
    import yaml

    origin, sigma_r = (0.0, 0.0), 0.03
    try:
        mounts = np.asarray(ds.sensors.get("mount_poses"), dtype=np.float64).reshape(-1, 3)
        if len(mounts) == 1:
            origin = (float(mounts[0, 0]), float(mounts[0, 1]))
    except (TypeError, ValueError):
        pass
    try:
        settings = yamlload.load(str(ds.sensors.get("settings", "")) or "{}")
        if isinstance(settings, dict) and isinstance(settings.get("range_noise"), (int, float)):
            sigma_r = float(settings["range_noise"])
    except yaml.YAMLError:
        pass
    return origin, sigma_r


def dataset_scanshape(ds, progress: bool = False, stored: bool = True) -> np.ndarray:
    """The scan-shape descriptors (F, 3) of the open dataset ``ds`` (:mod:`detector.scanshape`): the stored
    ones unless ``stored`` is False or none are stored, else computed now, seen from the sensor of a
    single-sensor rig (else the vehicle origin), with the stored range noise and the odometry model of the
    ``indoor-robot`` platform for a single-scanner dataset, of the ``car`` otherwise."""
    if stored:
        values = stored_scanshape(ds)
        if values is not None:
            return values
    from scenes.profiles import PLATFORMS
    from slamfd.core.progress import progress_bar

    from ..scanshape import scanshape_descriptors

    origin, sigma_r = _sensor_origin_noise(ds)
    platform = PLATFORMS["indoor-robot" if is_single_scanner(ds) else "car"]
    scans = [xy for _, batch in ds.iter_scans(batch=512) for xy in batch]
    bar = progress_bar(len(ds), "scan shape", progress, leave=False)
    out = scanshape_descriptors(
        scans,
        np.asarray(ds.frames["odom"]),
        np.asarray(ds.frames["sequence"]),
        origin=origin,
        sigma_r=sigma_r,
        platform=platform,
        progress=(lambda _k: bar.update(1)) if bar is not None else None,
    )
    if bar is not None:
        bar.close()
    return out


def load_learning_set(
    path,
    config: DetectorConfig | None = None,
    columns=None,
    progress: bool = False,
    physics: bool = False,
    registration: bool = False,
    scanshape: bool = False,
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
        physics baselines) and the columns derived from them (:data:`DERIVED_COLUMNS`), and append them.
        Implied when ``columns`` names any of them (``columns="transfer"``).
    registration : also compute the registration descriptors (:data:`REGISTRATION_NAMES`); implied when
        ``columns`` names any of them (``columns="transfer-reg"``).
    scanshape : also compute the scan-shape descriptors (:data:`detector.scanshape.SCANSHAPE_NAMES`);
        implied when ``columns`` names any of them (``columns="physics-reg-shape"``).

    Raises
    ------
    DatasetError, InputError
        For a dataset that cannot be read, or unknown columns.
    """
    from slamfd.core.dataset import open_dataset

    cfg = config or DetectorConfig()
    columns = expand_columns(columns)
    physics = physics or needs_physics(columns)
    registration = registration or needs_registration(columns)
    scanshape = scanshape or needs_scanshape(columns)
    with open_dataset(path) as ds:
        X, column_names = feature_matrix(
            ds, dataset_descriptors(ds, cfg, progress=progress), physics, registration, progress, scanshape
        )
        y = np.asarray(ds.frames["label"], dtype=np.int64)
        seq = np.asarray(ds.frames["sequence"], dtype=np.int64)
        family = np.array([_text(f) for f in ds.frames["family"]], dtype=object)
        split = ds.split_of_frames().astype(object)
        names = np.array([s["name"] or s["scene"] for s in ds.sequences], dtype=object)
        spec = str(ds.attrs.get("spec", ""))
        try:
            from slamfd.core import yamlload

            title = (yamlload.load(spec) or {}).get("name") or Path(str(path)).stem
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
        columns=column_names,
        groups=seq,
        sequence_names=names,
        family=family,
        split=split,
        spec_hash=spec_hash(spec),
        config_yaml=cfg.to_yaml(),
    )
    if columns is None:
        return ls
    chosen = ls.select(columns)
    return replace(chosen, features=chosen.columns)


def _text(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


def same_config(yaml_text: str, cfg: DetectorConfig) -> bool:
    """Whether a stored detector config YAML is ``cfg`` (an unreadable one is not)."""
    try:
        return DetectorConfig.from_yaml(yaml_text) == cfg
    except Exception:  # stored by an older or foreign config schema: recompute
        return False


def rig_of(ds) -> dict:
    """What a model must share with the data it decides: the dataset's sensor count and the sensor settings
    that shape a scan (field of view, resolution, maximum range), from ``/sensors``; {} when none is
    stored."""
    out: dict = {}
    try:
        mounts = np.asarray(ds.sensors.get("mount_poses"), dtype=np.float64).reshape(-1, 3)
        out["sensors"] = int(len(mounts))
    except (TypeError, ValueError):
        return {}
    try:
        settings = yamlload.load(str(ds.sensors.get("settings", "")) or "{}")
    except Exception:  # an unreadable settings record: the sensor count alone
        settings = {}
    if isinstance(settings, dict):
        for key in SCAN_PATTERN:
            if isinstance(settings.get(key), (int, float)) and not isinstance(settings.get(key), bool):
                out[key] = float(settings[key])
    return out


def dataset_and_split(text: str) -> tuple[str, str | None]:
    """``PATH`` or ``PATH:SPLIT`` (SPLIT ``train`` or ``test``): a dataset, or the frames of one split."""
    path, split = text, None
    if not Path(text).exists():
        head, sep, tail = text.rpartition(":")
        if sep and tail in ("train", "test"):
            path, split = head, tail
        elif sep and head and "/" not in tail and Path(head).exists():
            from slamfd.core.errors import InputError

            raise InputError(
                f"{text}: no split {tail!r}; a dataset's splits are train and test (PATH:train, PATH:test), "
                f"or give PATH alone for every frame"
            )
    return path, split


def joined(sets):
    """One :class:`~detector.learn.data.LearningSet` of the frames of ``sets`` (same columns), their
    sequences kept apart: a frame's group still indexes its sequence's name."""
    from dataclasses import replace

    groups, offset = [], 0
    for s in sets:
        groups.append(np.asarray(s.groups) + offset)
        offset += max(len(s.sequence_names), int(np.max(s.groups)) + 1 if len(s.groups) else 0)
    return replace(
        sets[0],
        name="+".join(s.name for s in sets),
        path="+".join(str(s.path) for s in sets),
        X=np.vstack([s.X for s in sets]),
        y=np.concatenate([s.y for s in sets]),
        groups=np.concatenate(groups),
        sequence_names=np.concatenate([np.asarray(s.sequence_names) for s in sets]),
        family=np.concatenate([s.family for s in sets]),
        split=np.concatenate([s.split for s in sets]),
        spec_hash="+".join(s.spec_hash for s in sets),
    )
