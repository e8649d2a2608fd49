"""``slamfd generate``, ``slamfd info`` and ``slamfd relabel``: thin handlers over the dataset factory."""

from __future__ import annotations

import argparse
import sys


def register(subparsers) -> None:
    """Add the dataset subcommands to the ``slamfd`` parser."""
    from .spec import presets

    p = subparsers.add_parser(
        "generate", help="generate a labeled HDF5 dataset from a spec file or preset",
        description="Generate a labeled dataset. SPEC_OR_PRESET is a spec YAML file or one of the presets "
                    f"({', '.join(presets())}). An --out ending in .h5/.hdf5 gives one file; any other path "
                    "gives a shard directory.")
    p.add_argument("spec", metavar="SPEC_OR_PRESET")
    p.add_argument("--out", required=True, metavar="PATH", help="output file (.h5) or shard directory")
    p.add_argument("--seed", type=int, default=None, help="dataset seed (overrides the spec's; default 0)")
    p.add_argument("--workers", type=int, default=1, metavar="W", help="local worker processes (default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786 (needs slamfd[distributed])")
    p.add_argument("--resume", action="store_true", help="complete an interrupted generation")
    p.add_argument("--scale", type=float, default=1.0, metavar="F",
                   help="multiply every sequence's frame count by F (at least 1 frame each)")
    p.add_argument("--shard-frames", type=int, default=None, metavar="N", help="frames per shard (250)")
    p.add_argument("--compression", choices=("lzf", "gzip", "none"), default="lzf",
                   help="HDF5 compression (lzf: fastest; gzip: smaller and readable everywhere)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_generate)

    p = subparsers.add_parser("info", help="Table I-style counts and label-signal distribution of a dataset")
    p.add_argument("dataset", metavar="DATASET")
    p.set_defaults(func=_info)

    p = subparsers.add_parser("relabel", help="re-apply a label rule to the stored signals (no simulation)")
    p.add_argument("dataset", metavar="DATASET")
    p.add_argument("--rule", required=True, metavar="RULE.yaml", help="label rule YAML file")
    p.set_defaults(func=_relabel)


def _generate(args: argparse.Namespace) -> int:
    from .factory import DEFAULT_SHARD_FRAMES, GenerationInterrupted, generate

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, but was {args.workers}")
    try:
        report = generate(args.spec, args.out, seed=args.seed, workers=args.workers,
                          scheduler=args.scheduler, resume=args.resume, scale=args.scale,
                          progress=not args.no_progress,
                          shard_frames=args.shard_frames or DEFAULT_SHARD_FRAMES,
                          compression=None if args.compression == "none" else args.compression)
    except GenerationInterrupted as err:  # the shell's convention: 128 + the signal number
        print(f"slamfd generate: {err}", file=sys.stderr)
        return 128 + err.signum
    print(f"{report.path}: {report.frames} frames, {report.beams} returns, {report.shards_run} of "
          f"{report.shards} shards made in {report.seconds:.1f} s")
    return 0


def _info(args: argparse.Namespace) -> int:
    from .dataset import dataset_info, format_info

    print(format_info(dataset_info(args.dataset)))
    return 0


def _relabel(args: argparse.Namespace) -> int:
    from .dataset import relabel
    from .spec import load_rule_file

    counts = relabel(args.dataset, load_rule_file(args.rule))
    print(f"{args.dataset}: relabeled {counts['total']} frames ({counts['failure']} failure, "
          f"{counts['favorable']} favorable; {counts['changed']} changed)", file=sys.stdout)
    return 0
