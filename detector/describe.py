"""Describe a whole dataset: the 20 descriptors of every frame, stored in it, and the rules' summary."""

from __future__ import annotations

import numpy as np

from slamfd.core.errors import InputError

from .config import DetectorConfig
from .descriptors import DESCRIPTOR_NAMES


def describe_dataset(
    path,
    config: DetectorConfig | None = None,
    batch: int = 512,
    progress: bool = False,
    registration: bool | None = None,
    physics: bool | None = None,
    scanshape: bool | None = None,
) -> int:
    """Compute the 20 descriptors of every frame of a dataset and store them in it, tagged with the config;
    with the registration descriptors (:mod:`detector.registration`) and the physics descriptors
    (:mod:`detector.physics`) after them when asked.

    Parameters
    ----------
    path : str or Path
        Dataset file or shard directory (``slamfd.core.dataset.open_dataset``), opened for appending.
    config : DetectorConfig, optional
    batch : int
        Frames read at a time.
    progress : bool
        Show the progress (:func:`slamfd.core.progress.progress_bar`).
    registration : bool, optional
        Also compute and store the registration descriptors (columns
        :data:`detector.registration.REGISTRATION_NAMES` after ``d1`` ... ``d20``), which ``predict`` and
        ``evaluate`` then read instead of registering every scan again. Default (None): when the dataset
        is seen by one scanner (an imported log), whose default model reads them.
    physics : bool, optional
        Also compute and store the physics descriptors (:data:`detector.physics.PHYSICS_NAMES`); default
        (None) as ``registration``.
    scanshape : bool, optional
        Also compute and store the scan-shape descriptors (:data:`detector.scanshape.SCANSHAPE_NAMES`,
        after the others), which the ``physics-reg-shape`` and ``transfer-reg-shape`` columns read; default
        (None) as ``registration`` (the single-scanner default model reads them).

    Returns
    -------
    int
        Number of frames described.
    """
    from slamfd.core.dataset import open_dataset

    from .learn.data import (
        compute_descriptors,
        dataset_physics,
        dataset_registration,
        dataset_scanshape,
        is_single_scanner,
    )
    from .physics import PHYSICS_NAMES
    from .registration import REGISTRATION_NAMES
    from .scanshape import SCANSHAPE_NAMES

    cfg = config or DetectorConfig()
    if batch < 1:
        raise InputError(f"batch must be >= 1, but was {batch}")
    with open_dataset(path, mode="a") as ds:
        values = compute_descriptors(ds, cfg, batch=batch, progress=progress)
        names = DESCRIPTOR_NAMES
        single = is_single_scanner(ds)
        if registration or (registration is None and single):
            values = np.c_[values, dataset_registration(ds, progress=progress)]
            names = names + REGISTRATION_NAMES
        if physics or (physics is None and single):
            values = np.c_[values, dataset_physics(ds, progress=progress, stored=False)]
            names = names + PHYSICS_NAMES
        if scanshape or (scanshape is None and single):
            values = np.c_[values, dataset_scanshape(ds, progress=progress, stored=False)]
            names = names + SCANSHAPE_NAMES
        ds.write_descriptors(values, names, cfg.to_yaml())
        return len(ds)


def decision_summary(values: np.ndarray, labels: np.ndarray | None = None) -> str:
    """One line on what the paper's rules decide for descriptors ``values`` (F, 20): how many frames they
    flag as failures, and, given the frames' ``labels`` (+1/-1), how often they agree with them."""
    from .rules import apply_rules

    decided = apply_rules(np.asarray(values, dtype=np.float64)) if len(values) else np.zeros(0, int)
    n, flagged = len(decided), int(np.sum(decided == -1))
    line = f"rules: {flagged} of {n} frames flagged as failures ({100 * flagged / max(n, 1):.1f} %)"
    if labels is not None and n:
        labels = np.asarray(labels)
        agree = int(np.sum(decided == labels))
        fails = int(np.sum(labels == -1))
        caught = int(np.sum((decided == -1) & (labels == -1)))
        line += (
            f"; they agree with the stored labels on {agree} ({100 * agree / n:.1f} %) and flag "
            f"{caught} of the {fails} labeled failures"
        )
    return line
