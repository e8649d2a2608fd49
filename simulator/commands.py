"""Simulator subcommands: ``slamfd render``."""

from __future__ import annotations

import argparse

from slamfd.core.cliargs import seed as seed_type
from slamfd.core.errors import InputError


def load(name_or_path: str, seed: int = 0):
    """A scene from a family or circuit name, or a YAML scene file (``scenes.make_scene`` takes both)."""
    from scenes import make_scene

    return make_scene(name_or_path, seed=seed)


def _render(args) -> int:
    from .render import is_dataset_path, render_dataset_png, render_png

    overlay = args.overlay_factory if getattr(args, "detector", False) else None
    _check_out(args.out)
    if is_dataset_path(args.scene):
        if args.seed is not None:
            raise InputError(
                f"--seed {args.seed}: {args.scene} is a dataset, whose frames are stored; --seed draws a "
                f"scene: drop it"
            )
        rec = render_dataset_png(args.scene, args.frame, args.out, overlay=overlay, extent=args.extent)
        decision = "" if rec["decision"] is None else f", rules {rec['decision']:+d}"
        print(
            f"{args.out}: {args.scene} frame {args.frame} ({rec['sequence']}), {len(rec['xy'])} returns, "
            f"label {rec['label']:+d}{decision}"
        )
        return 0
    seed = 0 if args.seed is None else args.seed
    scene = load(args.scene, seed=seed)
    f = render_png(scene, args.out, seed=seed, frame=args.frame, overlay=overlay, extent=args.extent)
    print(f"{args.out}: {scene.name}, frame {f.index} (t = {f.t:.2f} s), {f.n} returns")
    return 0


def _check_out(out) -> None:
    """Refuse an output file whose folder does not exist (rather than an OS error after the work)."""
    from pathlib import Path

    parent = Path(out).parent
    if not parent.is_dir():
        raise InputError(f"--out {out}: the folder {parent} does not exist")


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:  # also refuses nan
        raise argparse.ArgumentTypeError(f"must be > 0, but was {text}")
    return value


def register(subparsers) -> None:
    """Add ``render`` to the ``slamfd`` subcommands."""
    p = subparsers.add_parser(
        "render",
        help="draw a scene or a stored dataset frame, with its returns, to a PNG",
        description="Draw a scene family or a YAML scene (the geometry, the rig, the trajectory and the "
        "returns of one frame, coloured by kind), or frame K of a dataset (its stored returns in the "
        "vehicle frame, its label, the signal that fails and the label signals) into a PNG file. "
        "--detector adds the detector's clusters and fits (and, for a dataset frame, the rules' decision).",
    )
    p.add_argument(
        "scene",
        metavar="FAMILY_YAML_OR_DATASET",
        help="a family or circuit name (see `slamfd scenes`), a YAML scene file, or a dataset (.h5 file or "
        "shard directory)",
    )
    p.add_argument(
        "--seed",
        type=seed_type,
        default=None,
        help="scene and simulation seed (default 0; not for a dataset)",
    )
    p.add_argument(
        "--frame",
        type=int,
        default=0,
        metavar="K",
        help="frame to draw (negative counts from the end; of a dataset: its frame number there)",
    )
    p.add_argument(
        "--extent",
        type=_positive_float,
        default=None,
        metavar="M",
        help="half width of the view in metres (default: fit the returns, at most 120)",
    )
    p.add_argument("--out", required=True, metavar="FILE.png", help="output PNG file")
    p.set_defaults(func=_render)
