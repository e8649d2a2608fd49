"""``slamfd export-bag``, ``slamfd import-bag`` and ``slamfd bag-info``: thin handlers over
:mod:`realdata.rosbag`."""

from __future__ import annotations

import argparse
import sys


def _say(command: str):
    return lambda msg: print(f"slamfd {command}: note: {msg}", file=sys.stderr)


def _export(args: argparse.Namespace) -> int:
    from .rosbag import export_bag

    res = export_bag(
        args.dataset,
        args.out,
        storage=args.storage,
        sequence=args.sequence,
        merged=not args.no_merged,
        say=_say("export-bag"),
    )
    per = res["seconds"] / res["frames"] * 1e3 if res["frames"] else 0.0
    print(
        f"{res['path']}: {res['frames']} frames, {res['messages']} messages, {res['bytes'] / 1e6:.2f} MB "
        f"({res['bytes'] / max(res['frames'], 1) / 1e3:.1f} kB a frame), {res['storage']}; "
        f"{res['seconds']:.1f} s ({per:.2f} ms a frame); scans on {', '.join(res['topics'])}"
        f"{' and /scan (merged)' if res['merged'] else ''}"
    )
    return 0


def _import(args: argparse.Namespace) -> int:
    from slamfd.core.dataset import open_dataset

    from .commands import default_labeler
    from .rosbag import import_bag

    labeler = None if args.no_labels else default_labeler()
    out = import_bag(
        args.bag,
        args.out,
        scans=args.scan,
        odom=args.odom,
        pose=args.pose,
        base_frame=args.base_frame,
        split="" if args.split == "none" else args.split,
        labeler=labeler,
        force=args.force,
        compression=None if args.compression == "none" else args.compression,
        say=_say("import-bag"),
    )
    with open_dataset(out) as ds:
        frames, returns = len(ds), ds.n_beams
        flagged = int((ds.frames["label"] == -1).sum())
    print(
        f"{out}: {frames} frames, {returns} returns from {len(args.scan)} scan topic(s) of {args.bag}; "
        f"{flagged} labeled failure"
    )
    return 0


def _info(args: argparse.Namespace) -> int:
    from .rosbag import bag_info, format_bag_info

    print(format_bag_info(bag_info(args.bag)))
    return 0


def register(subparsers) -> None:
    """Add ``export-bag``, ``import-bag`` and ``bag-info`` to the ``slamfd`` subcommands."""
    p = subparsers.add_parser(
        "export-bag",
        help="write a dataset as a ROS 2 bag (LaserScan per sensor, tf, odometry, labels)",
        description="Write a dataset as a ROS 2 bag: sensor_msgs/LaserScan on /scan/<sensor> (and "
        "MultiEchoLaserScan on /echoes/<sensor> for multi-echo data), /tf_static mounts, /tf and "
        "/odom odometry, /ground_truth, /slamfd/label. See docs/ros.md.",
    )
    p.add_argument("dataset", metavar="DATASET", help="a dataset file or shard directory")
    p.add_argument("--out", required=True, metavar="BAG", help="the bag directory to create")
    p.add_argument(
        "--storage", choices=("mcap", "sqlite3"), default="mcap", help="bag storage (default mcap)"
    )
    p.add_argument(
        "--sequence",
        type=int,
        default=None,
        metavar="N",
        help="write only sequence N (0-based, as slamfd info lists them); default: every "
        "sequence, "
        "one after the other on the bag's clock",
    )
    p.add_argument(
        "--no-merged",
        action="store_true",
        help="leave out /scan, the rig's nearest echoes as one 360-degree LaserScan in base_link "
        "(written for a rig of several sensors, for slam_toolbox)",
    )
    p.set_defaults(func=_export)

    p = subparsers.add_parser(
        "import-bag",
        help="import a ROS 1 or ROS 2 bag's laser scans and odometry as a dataset file",
        description="Read LaserScan (or MultiEchoLaserScan) topics of a ROS 1 (.bag) or ROS 2 bag, merged "
        "per "
        "frame with their /tf_static mounts, and odometry, into a dataset file, so that predict, "
        "info and evaluate run on it. See docs/ros.md.",
    )
    p.add_argument("bag", metavar="BAG", help="a ROS 1 .bag file or a ROS 2 bag directory")
    p.add_argument(
        "--scan",
        action="append",
        required=True,
        metavar="TOPIC",
        help="a scan topic; repeat for several sensors (the first one makes the frames)",
    )
    p.add_argument("--odom", default=None, metavar="TOPIC", help="odometry topic (nav_msgs/Odometry)")
    p.add_argument(
        "--pose",
        default=None,
        metavar="TOPIC",
        help="reference pose topic (Odometry, PoseStamped or PoseWithCovarianceStamped); "
        "default: the odometry",
    )
    p.add_argument(
        "--base-frame",
        default=None,
        metavar="FRAME",
        help="robot frame of the mounts (default: the odometry's child frame, else base_link)",
    )
    p.add_argument("--out", required=True, metavar="DATASET", help="dataset file to write (e.g. run.h5)")
    p.add_argument(
        "--split",
        choices=("train", "test", "none"),
        default="test",
        help="split of the sequence (none: no split)",
    )
    p.add_argument(
        "--no-labels",
        action="store_true",
        help="leave the label signals NaN (every label +1) instead of computing them",
    )
    p.add_argument("--force", action="store_true", help="replace an existing --out")
    p.add_argument("--compression", choices=("lzf", "gzip", "none"), default="lzf", help="HDF5 compression")
    p.set_defaults(func=_import)

    p = subparsers.add_parser(
        "bag-info",
        help="list a bag's topics, types and counts as ros2 bag info does",
        description="Print a ROS 1 or ROS 2 bag's storage, size, duration and topics.",
    )
    p.add_argument("bag", metavar="BAG", help="a ROS 1 .bag file or a ROS 2 bag directory")
    p.set_defaults(func=_info)
