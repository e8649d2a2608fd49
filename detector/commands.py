"""Detector subcommands: ``slamfd describe`` and the ``--detector`` option of ``slamfd render``."""

from __future__ import annotations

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


def _describe(args) -> int:
    cfg = DetectorConfig()
    if args.config:
        with open(args.config) as fh:
            cfg = DetectorConfig.from_yaml(fh.read())
    n = describe_dataset(args.dataset, cfg, batch=args.batch, progress=not args.quiet)
    if not args.quiet:
        print(f"described {n} frames of {args.dataset}")
    return 0


def register(subparsers) -> None:
    """Add ``describe`` and, when the simulator registered ``render``, its ``--detector`` option."""
    from .overlay import draw

    p = subparsers.add_parser(
        "describe",
        help="compute the 20 scene descriptors of a dataset and store them in it",
        description="Compute the paper's 20 scene descriptors for every frame of DATASET and store them in "
        "/descriptors, tagged with the detector config that made them.",
    )
    p.add_argument("dataset", metavar="DATASET", help="dataset file or shard directory")
    p.add_argument("--config", help="detector config YAML (DetectorConfig keys)")
    p.add_argument("--batch", type=int, default=512, help="frames per batch (default 512)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_describe)

    render = subparsers.choices.get("render")
    if render is not None:
        render.add_argument(
            "--detector", action="store_true", help="overlay the detector's clusters, fits and classes"
        )
        render.set_defaults(overlay_factory=draw)
