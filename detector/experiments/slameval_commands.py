"""``slamfd slam-eval``: SLAM with and without the failure detector (a thin handler)."""

from __future__ import annotations

import sys
from pathlib import Path

from slamfd.core.errors import InputError


def _slam_eval(args) -> int:
    from detector.experiments.slameval import DEFAULT_BASELINES, slam_eval
    from slam import BACKENDS

    if not Path(args.dataset).exists():
        raise InputError(f"{args.dataset}: no such dataset")
    backends = args.backend or list(BACKENDS)
    baselines = DEFAULT_BASELINES if args.baseline is None else tuple(b for b in args.baseline if b != "none")
    direction = False if args.direction == "off" else {"rule": args.direction}
    if direction and args.direction_ratio is not None:
        direction["ratio"] = args.direction_ratio
    log = None if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    s = slam_eval(
        args.dataset,
        args.out,
        model=args.model,
        backends=backends,
        baselines=baselines,
        backend_config=args.config,
        log=log,
        modes=args.modes,
        ceiling=args.ceiling,
        direction=direction,
    )
    for name, b in s["backends"].items():
        h = next(r for r in b["table4"] if r["tolerance_cm"] == 15)
        print(
            f"{name}: at 15 cm SLAM {h['slam']} aberrant, SLAM+FD {h['slam_fd']} of {h['kept']} kept "
            f"({h['total']} frames); APE plain {b['ape_plain_m']:.2f} m, gated {b['ape_gated_m']:.2f} m"
            + ("" if args.direction == "off" else f", by direction {b['ape_direction_m']:.2f} m")
        )
    print(f"{args.out}: table4.csv, report.md, figure3.png ({s['wall_seconds']:.1f} s)")
    return 0


def register(sub) -> None:
    """Add the ``slam-eval`` command to the subparsers ``sub``."""
    from slam import BACKEND_NAMES as BACKENDS

    p = sub.add_parser(
        "slam-eval",
        help="SLAM with and without the failure detector: Table IV, Figure 3, detector-gated odometry",
        description=(
            "Run each SLAM backend on DATASET alone and with the failure detector: Table IV (aberrant "
            "displacement estimates per tolerance, table4.csv), Figure 3, precision and recall, the "
            "kept-vs-aberrant curve, the physics baselines, and the detector-gated odometry's APE."
        ),
    )
    p.add_argument("dataset", metavar="DATASET", help="a dataset file or shard directory (e.g. kitti01)")
    p.add_argument(
        "--model",
        default=None,
        help="the detector: a model file or 'rules' (default: the shipped default model)",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--backend",
        action="append",
        choices=list(BACKENDS),
        metavar="NAME",
        help=f"a backend to run (repeatable; default all: {', '.join(BACKENDS)})",
    )
    p.add_argument(
        "--baseline",
        action="append",
        metavar="DETECTOR",
        help="a comparison detector: observability, degeneracy@TRAIN_DATASET[:SPLIT], rules or a model "
        "file (repeatable; default "
        "observability; 'none' for none)",
    )
    p.add_argument(
        "--modes",
        metavar="MODES.pkl",
        default=None,
        help="two-mode SLAM detectors (scan only, backend state) saved by benchmarks/slamdetect.py "
        "--save-modes: each mode's ROC AUC against each backend's aberrance, beside Table IV (modes.csv)",
    )
    p.add_argument(
        "--ceiling",
        metavar="CEILING.md",
        default=None,
        help="benchmarks/ceiling.py's output: its ceiling ROC AUCs shown beside the modes",
    )
    p.add_argument(
        "--config",
        metavar="BACKENDS.yaml",
        default=None,
        help="backend settings: a YAML mapping of backend name to config fields, e.g. "
        "'kiss-icp: {restart_after: 30}' (default: each backend's defaults; all written to config.json)",
    )
    p.add_argument(
        "--direction",
        choices=("threshold", "weighted", "off"),
        default="threshold",
        help="gating by direction: each displacement fused with the odometry per direction of (x, y, yaw), "
        "the scan's component where its information clears the odometry's by --direction-ratio "
        "(threshold) or weighted by it (weighted); off skips it (default threshold)",
    )
    p.add_argument(
        "--direction-ratio",
        type=float,
        default=None,
        metavar="R",
        help="the direction gate's ratio of scan to odometry information (default: DirectionConfig's)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_slam_eval)
