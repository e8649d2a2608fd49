"""``slamfd import-carmen``: a real CARMEN log into a dataset file, a thin handler over
:func:`realdata.importer.import_carmen`; ``slamfd label-as-log``: a simulated dataset labeled the way a
real log is (:func:`realdata.aslog.label_as_log`)."""

from __future__ import annotations

import argparse
import math
import sys
import time

from .names import ODOMETRY_MODES, RECORD_TYPES


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, but was {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, but was {text}")
    return value


def _fov(text: str) -> float:
    value = _positive(text)
    if value > 360:
        raise argparse.ArgumentTypeError(f"must be at most 360 degrees, but was {text}")
    return value


def default_labeler():
    """The real-log labeler, :func:`realdata.labels.label_signals`."""
    from realdata.labels import label_signals

    return label_signals


def _import(args: argparse.Namespace) -> int:
    from .importer import import_carmen

    labeler = None if args.no_labels else default_labeler()
    say = lambda msg: print(f"slamfd import-carmen: note: {msg}", file=sys.stderr)  # noqa: E731
    t0 = time.perf_counter()
    out = import_carmen(
        args.log,
        args.out,
        record=args.record,
        fov=math.radians(args.fov),
        max_range=args.max_range,
        split="" if args.split == "none" else args.split,
        odometry=args.odometry,
        period=args.period,
        labeler=labeler,
        force=args.force,
        compression=None if args.compression == "none" else args.compression,
        say=say,
        skip_bad_lines=args.skip_bad_lines,
    )
    seconds = time.perf_counter() - t0
    from slamfd.core.dataset import open_dataset

    with open_dataset(out) as ds:
        record = ds.sensors.get("settings", "")
        seq = ds.sequences[0]
        frames, returns = len(ds), ds.n_beams
        flagged = int((ds.frames["label"] == -1).sum())
    from slamfd.core import yamlload

    block = yamlload.load(record) or {}
    if labeler is None:
        labels = "no label signals (NaN), every label +1 (--no-labels)"
    else:
        labels = f"labeled by the default rule: {flagged} failure"
    print(
        f"{out}: {frames} frames, {returns} returns of {block.get('record', '?')} "
        f"({block.get('laser', '?')} laser) from {args.log}, sequence {seq['name']!r} "
        f"[{seq['split'] or '-'}]; {labels}; {seconds:.1f} s"
    )
    return 0


def _label_as_log(args: argparse.Namespace) -> int:
    from .aslog import label_as_log

    t0 = time.perf_counter()
    r = label_as_log(args.dataset, args.out, force=args.force, progress=not args.quiet)
    print(
        f"{r['out']}: {r['frames']} frames labeled as a real log: {r['failure']} failure, "
        f"{r['changed']} labels changed from {args.dataset}; {time.perf_counter() - t0:.1f} s"
    )
    return 0


def _scene_from_log(args: argparse.Namespace) -> int:
    from pathlib import Path

    from slamfd.core.errors import InputError

    from .scene_from_log import SceneFromLogConfig, scene_from_log

    out = Path(args.out)
    if out.exists() and not args.force:
        raise InputError(f"{out}: exists; --force replaces it")
    config = SceneFromLogConfig(
        cell=args.cell,
        min_scans=args.min_scans,
        max_range=args.use_range,
        tolerance=args.tolerance,
        speed=args.speed,
    )
    built = scene_from_log(
        args.log,
        config,
        record=args.record,
        fov=math.radians(args.fov),
        max_range=args.max_range,
        trajectory=not args.no_trajectory,
        skip_bad_lines=args.skip_bad_lines,
    )
    built.dump(out)
    route = (
        f"the log's path as {len(built.data['trajectory']['points'])} waypoints"
        if "trajectory" in built.data
        else "no trajectory (set one)"
    )
    print(
        f"{out}: {built.polylines} wall polylines ({built.wall_length:.0f} m), {built.circles} circles "
        f"from {built.scans} scans of {args.log} ({built.cells} occupied cells of {args.cell:g} m); "
        f"{route}; {built.seconds:.1f} s"
    )
    return 0


def register(subparsers) -> None:
    """Add ``import-carmen``, ``label-as-log`` and ``scene-from-log`` to the ``slamfd`` subcommands."""
    p = subparsers.add_parser(
        "label-as-log",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="copy a dataset with the label signals a real log gets (to train for real logs)",
        description="Write a copy of DATASET whose label signals are computed as import-carmen computes a "
        "real "
        "log's: each sequence taken as a log, its true poses as the corrected poses and its "
        "odometry as the odometry; crb from normals estimated on the scan, ambiguity over the "
        "robot prior window, match by small-gicp with indoor voxels. The dataset's label rule "
        "decides them. Train on the copy for the failures the real labels count. The signals are "
        "computed on the dataset's stored returns (float32): on an imported log they agree with the "
        "import's (computed on the log's own readings) to about 1e-5 relative, so a frame at a threshold "
        "can change label.",
    )
    p.add_argument("dataset", metavar="DATASET", help="a dataset .h5 file (simulated or imported)")
    p.add_argument("--out", required=True, metavar="OUT.h5", help="the new dataset file")
    p.add_argument("--force", action="store_true", help="replace OUT if it exists")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_label_as_log)

    p = subparsers.add_parser(
        "import-carmen",
        help="import a real CARMEN laser log as a dataset file (frames, returns, rig)",
        description="Write the laser scans of a real CARMEN log (plain, .gz or one-file .zip) as a dataset "
        "file of the simulated schema, one frame a laser record, so that info, describe, predict "
        "and evaluate work on it. Records: FLASER, RLASER (old format), ROBOTLASER1/2, "
        "RAWLASER1-4 (new format); ODOM gives the odometry. By default the front laser is taken "
        "(FLASER and ROBOTLASER1, else RAWLASER1), else the rear one.",
    )
    p.add_argument("log", metavar="LOG", help="the CARMEN log file")
    p.add_argument("--out", required=True, metavar="DATASET", help="dataset file to write (e.g. intel.h5)")
    p.add_argument(
        "--record",
        choices=RECORD_TYPES,
        default=None,
        metavar="TYPE",
        help=f"take only this record type ({', '.join(RECORD_TYPES)}); default: the front laser",
    )
    p.add_argument(
        "--fov",
        type=_fov,
        default=180.0,
        metavar="DEG",
        help="field of view of FLASER/RLASER records, degrees, first beam on the right at -FOV/2 "
        "(default 180: 180 beams one degree apart; give 181 for 181 beams over 180 degrees)",
    )
    p.add_argument(
        "--max-range",
        type=_positive,
        default=None,
        metavar="M",
        help="readings at or above it are no return (default: the record's maximum_range, or "
        "the largest reading of an old-format log)",
    )
    p.add_argument(
        "--split",
        choices=("train", "test", "none"),
        default="test",
        help="split of the sequence (none: no split; default test)",
    )
    p.add_argument(
        "--odometry",
        choices=ODOMETRY_MODES,
        default="auto",
        help="odometry reading: auto takes the first of chained, interpolate, preceding-chained, "
        "preceding, record whose median step is 0.7-1.4 times the corrected poses' and refuses the "
        "log when none is; chained/interpolate: ODOM records interpolated at the scan times (chained "
        "into one trajectory where they restart at every scan); preceding(-chained): the last ODOM "
        "line before each scan; record: the laser records' own fields",
    )
    p.add_argument(
        "--period",
        type=_positive,
        default=None,
        metavar="S",
        help="seconds a frame for records without a timestamp (default: their median interval)",
    )
    p.add_argument(
        "--no-labels",
        action="store_true",
        help="leave the label signals NaN (every label +1) instead of computing them",
    )
    p.add_argument("--force", action="store_true", help="replace an existing --out")
    p.add_argument("--compression", choices=("lzf", "gzip", "none"), default="lzf", help="HDF5 compression")
    p.add_argument(
        "--skip-bad-lines",
        action="store_true",
        help="skip malformed lines of the log (a garbage line, a cut last line) and say how many, instead "
        "of refusing the log (the default: strict)",
    )
    p.set_defaults(func=_import)

    p = subparsers.add_parser(
        "scene-from-log",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="build a scene file from a real CARMEN log (walls as polylines, blobs as circles)",
        description="Place the scans of a real CARMEN log at its corrected poses, thin them on an occupancy "
        "grid, and write the walls as polylines and the small blobs as circles into a scene file, with the "
        "log's scanner as its sensor block and the log's path as its trajectory. A spec sequence "
        "`scene: OUT.yaml` then drives new routes through the building. Never build a scene from a log "
        "that is then used to test.",
    )
    p.add_argument("log", metavar="LOG", help="the CARMEN log file (plain, .gz or one-file .zip)")
    p.add_argument("--out", required=True, metavar="SCENE.yaml", help="the scene file to write")
    p.add_argument("--cell", type=_positive, default=0.1, metavar="M", help="occupancy grid cell, metres")
    p.add_argument(
        "--min-scans", type=int, default=3, metavar="N", help="a cell is kept when N different scans hit it"
    )
    p.add_argument(
        "--use-range", type=_positive, default=20.0, metavar="M", help="returns farther than M m are left out"
    )
    p.add_argument(
        "--tolerance",
        type=_positive,
        default=0.08,
        metavar="M",
        help="Douglas-Peucker tolerance of the walls",
    )
    p.add_argument("--speed", type=_positive, default=0.5, metavar="M/S", help="speed along the log's path")
    p.add_argument("--no-trajectory", action="store_true", help="write no trajectory (set one yourself)")
    p.add_argument("--record", choices=RECORD_TYPES, default=None, metavar="TYPE", help="as import-carmen")
    p.add_argument("--fov", type=_fov, default=180.0, metavar="DEG", help="as import-carmen")
    p.add_argument("--max-range", type=_positive, default=None, metavar="M", help="as import-carmen")
    p.add_argument("--skip-bad-lines", action="store_true", help="as import-carmen")
    p.add_argument("--force", action="store_true", help="replace an existing --out")
    p.set_defaults(func=_scene_from_log)
