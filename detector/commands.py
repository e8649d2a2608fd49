"""Detector subcommands: ``slamfd describe`` and the ``--detector`` option of ``slamfd render``."""

from __future__ import annotations

import numpy as np

from scenes.cliargs import positive_int as _positive_int
from scenes.errors import InputError

from .config import DetectorConfig
from .descriptors import DESCRIPTOR_NAMES


def describe_dataset(
    path, config: DetectorConfig | None = None, batch: int = 512, progress: bool = False
) -> int:
    """Compute the 20 descriptors of every frame of a dataset and store them in it, tagged with the config.

    Parameters
    ----------
    path : str or Path
        Dataset file or shard directory (``simulator.dataset.open_dataset``), opened for appending.
    config : DetectorConfig, optional
    batch : int
        Frames read at a time.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    int
        Number of frames described.
    """
    from simulator.dataset import open_dataset

    from .learn.data import compute_descriptors

    cfg = config or DetectorConfig()
    if batch < 1:
        raise InputError(f"--batch must be >= 1, but was {batch}")
    with open_dataset(path, mode="a") as ds:
        values = compute_descriptors(ds, cfg, batch=batch, progress=progress)
        ds.write_descriptors(values, DESCRIPTOR_NAMES, cfg.to_yaml())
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


def _describe(args) -> int:
    from pathlib import Path

    cfg = DetectorConfig()
    if args.config:
        path = Path(args.config)
        try:
            text = path.read_text()
        except OSError as err:
            raise InputError(f"{path}: cannot read the detector config: {err.strerror or err}") from None
        cfg = DetectorConfig.from_yaml(text, str(path))
    n = describe_dataset(args.dataset, cfg, batch=args.batch, progress=not args.quiet)
    if not args.quiet:
        from simulator.dataset import open_dataset

        with open_dataset(args.dataset) as ds:
            desc = ds.descriptors
            print(f"described {n} frames of {args.dataset}")
            print(decision_summary(desc.values, ds.frames["label"]))
    return 0


def register(subparsers) -> None:
    """Add ``describe`` and, when the simulator registered ``render``, its ``--detector`` option."""
    from .overlay import draw

    p = subparsers.add_parser(
        "describe",
        help="compute the 20 scene descriptors of a dataset and store them in it",
        description="Compute the paper's 20 scene descriptors for every frame of DATASET and store them in "
        "/descriptors, tagged with the detector config that made them; then print one line on the "
        "decisions of the paper's rules against the stored labels.",
    )
    p.add_argument("dataset", metavar="DATASET", help="dataset file or shard directory (changed in place)")
    p.add_argument(
        "--config",
        metavar="CONFIG.yaml",
        help="detector config YAML (DetectorConfig keys; default: the paper's settings)",
    )
    p.add_argument("--batch", type=_positive_int, default=512, help="frames read at a time")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    p.set_defaults(func=_describe)

    render = subparsers.choices.get("render")
    if render is not None:
        render.add_argument(
            "--detector", action="store_true", help="overlay the detector's clusters, fits and classes"
        )
        render.set_defaults(overlay_factory=draw)
