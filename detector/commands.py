"""Detector subcommands: ``slamfd describe`` and the ``--detector`` option of ``slamfd render``."""

from __future__ import annotations

import argparse

from slamfd.core.cliargs import positive_int as _positive_int
from slamfd.core.errors import InputError


def _describe(args) -> int:
    from pathlib import Path

    from .config import DetectorConfig
    from .describe import decision_summary, describe_dataset

    cfg = DetectorConfig()
    if args.config:
        path = Path(args.config)
        try:
            text = path.read_text()
        except OSError as err:
            raise InputError(f"{path}: cannot read the detector config: {err.strerror or err}") from None
        cfg = DetectorConfig.from_yaml(text, str(path))
    n = describe_dataset(
        args.dataset,
        cfg,
        batch=args.batch,
        progress=not args.quiet,
        registration=args.registration,
        physics=args.physics,
        scanshape=args.scanshape,
    )
    if not args.quiet:
        from slamfd.core.dataset import open_dataset

        from .descriptors import DESCRIPTOR_NAMES
        from .physics import PHYSICS_NAMES
        from .registration import REGISTRATION_NAMES
        from .scanshape import SCANSHAPE_NAMES

        with open_dataset(args.dataset) as ds:
            desc = ds.descriptors
            kinds = [
                kind
                for kind, cols in (
                    ("registration", REGISTRATION_NAMES),
                    ("physics", PHYSICS_NAMES),
                    ("scan-shape", SCANSHAPE_NAMES),
                )
                if set(cols) <= set(desc.names)
            ]
            extra = f" and the {' and '.join(kinds)} descriptors" if kinds else ""
            print(f"described {n} frames of {args.dataset}{extra}")
            print(decision_summary(desc.values[:, : len(DESCRIPTOR_NAMES)], ds.frames["label"]))
    return 0


def _draw(ax, frame, to_world=None):
    """:func:`detector.overlay.draw`, imported when ``render --detector`` draws (it loads the detector)."""
    from .overlay import draw

    return draw(ax, frame, to_world)


def register(subparsers) -> None:
    """Add ``describe`` and, when the simulator registered ``render``, its ``--detector`` option."""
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
    p.add_argument(
        "--registration",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also store the registration descriptors (small-gicp registration of each scan onto the "
        "previous one), which predict and evaluate then reuse; default: for a dataset seen by one scanner "
        "(an imported log), whose default model reads them",
    )
    p.add_argument(
        "--physics",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also store the physics descriptors (Cramér-Rao bounds and degeneracy factor from estimated "
        "normals), which the transfer column sets and the physics baselines read; default: as "
        "--registration",
    )
    p.add_argument(
        "--scanshape",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also store the scan-shape descriptors (the registration's disagreement with the odometry, "
        "the worst direction of the full Fisher information, the scan's self-ambiguity within the "
        "motion-prior window), which the physics-reg-shape and transfer-reg-shape columns read; default: as "
        "--registration",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    p.set_defaults(func=_describe)

    render = subparsers.choices.get("render")
    if render is not None:
        render.add_argument(
            "--detector", action="store_true", help="overlay the detector's clusters, fits and classes"
        )
        render.set_defaults(overlay_factory=_draw)
