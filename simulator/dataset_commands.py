"""``slamfd generate``, ``slamfd info`` and ``slamfd relabel``: thin handlers over the dataset factory."""

from __future__ import annotations

import argparse
import sys

from slamfd.core.cliargs import positive_int as _positive_int
from slamfd.core.cliargs import seed as seed_type


def _scale(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, but was {text!r}") from None
    if not value > 0 or value == float("inf"):  # also refuses nan
        raise argparse.ArgumentTypeError(f"must be a number > 0, but was {text}")
    return value


def _preset_names() -> tuple[str, ...]:
    """The built-in presets' names, as :func:`simulator.spec.presets` lists them, without importing
    :mod:`simulator.spec` (numpy): the help of ``slamfd generate`` shows them at once."""
    from pathlib import Path

    return tuple(sorted(p.stem for p in (Path(__file__).parent / "presets").glob("*.yaml")))


def register(subparsers) -> None:
    """Add the dataset subcommands to the ``slamfd`` parser."""
    p = subparsers.add_parser(
        "generate",
        help="generate a labeled HDF5 dataset from a spec file or preset",
        description="Generate a labeled dataset. An --out ending in .h5/.hdf5 gives one file; any other path "
        "gives a shard directory. Its folder must exist. See docs/dataset-spec.md for the spec "
        "format and docs/dataset-layout.md for what the dataset holds.",
    )
    p.add_argument(
        "spec",
        metavar="SPEC_OR_PRESET",
        help=f"a dataset spec YAML file, or a preset: {', '.join(_preset_names())}",
    )
    p.add_argument("--out", required=True, metavar="PATH", help="output file (.h5) or shard directory")
    p.add_argument(
        "--seed",
        type=seed_type,
        default=None,
        help="dataset seed (overrides the spec's seed, which defaults to 0)",
    )
    p.add_argument(
        "--noise-seed",
        type=seed_type,
        default=None,
        metavar="N",
        help="an independent draw of the sensor and odometry noise over the same worlds (overrides the "
        "spec's noise_seed; default none: the noise the seed gives)",
    )
    p.add_argument("--workers", type=_positive_int, default=1, metavar="W", help="local worker processes")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="Dask scheduler address, e.g. tcp://host:8786 (needs slamfd[distributed])",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="complete an interrupted generation into the same --out (which must exist)",
    )
    p.add_argument(
        "--scale",
        type=_scale,
        default=1.0,
        metavar="F",
        help="multiply every sequence's frame count by F (at least 1 frame each)",
    )
    p.add_argument(
        "--shard-frames",
        type=_positive_int,
        default=None,
        metavar="N",
        help="at most N frames per shard (default 250); from 100 up, shards hold whole 100-frame backend "
        "blocks (the default gives 200-frame shards)",
    )
    p.add_argument(
        "--compression",
        choices=("lzf", "gzip", "none"),
        default="lzf",
        help="HDF5 compression (lzf: fastest; gzip: smaller and readable everywhere)",
    )
    p.add_argument(
        "--signals",
        default="all",
        metavar="LIST",
        help="comma-separated label-signal groups to compute besides the geometry ones: prior (the "
        "odometry-prior reading), kiss-icp, small-gicp (each backend's aberrance), backends (both), "
        "all (default); 'geometry' computes no backend, for speed. See docs/labels.md",
    )
    p.add_argument(
        "--quiet",
        "--no-progress",
        dest="quiet",
        action="store_true",
        help="no progress bar (--no-progress is the former name)",
    )
    p.set_defaults(func=_generate)

    p = subparsers.add_parser(
        "info",
        help="Table I-style counts, label rule and label-signal distribution of a dataset",
        description="Print a dataset's counts of favorable and failure frames per split, family and "
        "sequence, its stored label rule, whether descriptors are stored, and the distribution "
        "of every label signal (quantiles, NaN count, frames failing the rule).",
    )
    p.add_argument("dataset", metavar="DATASET", help="dataset file (.h5) or shard directory")
    p.add_argument(
        "--by",
        choices=("sequence", "family", "none"),
        default="sequence",
        help="the last counts table: one row a sequence, one row a sequence family, or none",
    )
    p.add_argument("--json", action="store_true", help="print everything as one JSON document instead")
    p.set_defaults(func=_info)

    p = subparsers.add_parser(
        "relabel",
        help="re-apply a label rule to the stored signals (no simulation; changes DATASET)",
        description="Re-apply label thresholds to the stored label signals, without re-simulating. The "
        "dataset is changed in place: /frames/label and its label_rule attribute. RULE.yaml "
        "gives some or all thresholds (crb_sigma_xy, crb_sigma_yaw_deg, ambiguity, "
        "match_translation, match_rotation_deg; or a spec-like {label_rule: {...}}) and may name the "
        "rule's reading (reading: geometry, prior or aberrance/<backend>); the ones it "
        "does not give keep the dataset's current value. See docs/labels.md.",
    )
    p.add_argument(
        "dataset", metavar="DATASET", help="dataset file (.h5) or shard directory, changed in place"
    )
    p.add_argument("--rule", required=True, metavar="RULE.yaml", help="label rule YAML file (thresholds)")
    p.set_defaults(func=_relabel)


def _check_output(out: str, resume: bool) -> None:
    """Refuse an --out whose folder does not exist, and --resume with nothing to resume."""
    from pathlib import Path

    from slamfd.core.errors import InputError

    path = Path(out)
    if not path.parent.is_dir():
        raise InputError(f"--out {out}: the folder {path.parent} does not exist (create it first)")
    if resume and not (path.exists() or path.with_name(path.name + ".parts").exists()):
        raise InputError(
            f"--resume: nothing to resume at {out} (no such dataset or interrupted generation); "
            f"leave out --resume to start it"
        )


def _generate(args: argparse.Namespace) -> int:
    from .factory import DEFAULT_SHARD_FRAMES, GenerationInterrupted, generate

    _check_output(args.out, args.resume)
    try:
        report = generate(
            args.spec,
            args.out,
            seed=args.seed,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            scale=args.scale,
            progress=not args.quiet,
            shard_frames=args.shard_frames or DEFAULT_SHARD_FRAMES,
            compression=None if args.compression == "none" else args.compression,
            signals=args.signals,
            noise_seed=args.noise_seed,
        )
    except GenerationInterrupted as err:  # the shell's convention: 128 + the signal number
        print(f"slamfd generate: {err}", file=sys.stderr)
        return 128 + err.signum
    print(
        f"{report.path}: {report.frames} frames, {report.beams} returns, {report.shards_run} of "
        f"{report.shards} shards made in {report.seconds:.1f} s"
    )
    return 0


def _info(args: argparse.Namespace) -> int:
    from slamfd.core.dataset import dataset_info, format_info, info_json

    info = dataset_info(args.dataset)
    print(info_json(info) if args.json else format_info(info, by=args.by))
    return 0


def _relabel(args: argparse.Namespace) -> int:
    from slamfd.core.dataset import relabel

    from .spec import read_rule_file

    counts = relabel(args.dataset, read_rule_file(args.rule))
    rule = ", ".join(
        f"{k} {v:g}" if not isinstance(v, str) else f"{k} {v}" for k, v in counts["rule"].items()
    )
    print(
        f"{args.dataset}: relabeled {counts['total']} frames ({counts['failure']} failure, "
        f"{counts['favorable']} favorable; {counts['changed']} changed) with {rule}",
        file=sys.stdout,
    )
    return 0
