"""Simulator subcommands: ``slamfd render``."""

from __future__ import annotations

import argparse


def load(name_or_path: str, seed: int = 0):
    """A scene from a family or circuit name, or a YAML scene file (``scenes.make_scene`` takes both)."""
    from scenes import make_scene

    return make_scene(name_or_path, seed=seed)


def _render(args) -> int:
    from .render import render_png

    scene = load(args.scene, seed=args.seed)
    overlay = args.overlay_factory if getattr(args, "detector", False) else None
    f = render_png(scene, args.out, seed=args.seed, frame=args.frame, overlay=overlay, extent=args.extent)
    print(f"{args.out}: {scene.name}, frame {f.index} (t = {f.t:.2f} s), {f.n} returns")
    return 0


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:  # also refuses nan
        raise argparse.ArgumentTypeError(f"must be > 0, but was {text}")
    return value


def _non_negative(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, but was {value}")
    return value


def register(subparsers) -> None:
    """Add ``render`` to the ``slamfd`` subcommands."""
    p = subparsers.add_parser(
        "render",
        help="draw a scene, the rig, the trajectory and one frame's returns to a PNG",
        description="Draw a scene family or a YAML scene, the five-Lux rig, the trajectory and the returns "
        "of one frame (coloured by kind) into a PNG file.",
    )
    p.add_argument(
        "scene", metavar="FAMILY_OR_YAML", help="a family name (see `slamfd scenes`) or a YAML scene file"
    )
    p.add_argument("--seed", type=_non_negative, default=0, help="scene and simulation seed (default 0)")
    p.add_argument("--frame", type=_non_negative, default=0, help="frame number to draw (default 0)")
    p.add_argument("--extent", type=_positive_float, default=None, help="half width of the view in metres")
    p.add_argument("--out", required=True, metavar="FILE.png", help="output PNG file")
    p.set_defaults(func=_render)
