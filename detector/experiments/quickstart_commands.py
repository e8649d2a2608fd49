"""``slamfd quickstart``: generate, describe, train and test every method, and write a report to open."""

from __future__ import annotations

import argparse
import sys

from slamfd.core.cliargs import seed as seed_type


def _quickstart(args) -> int:
    from ..learn.names import TITLES
    from .quickstart import quickstart

    def log(message: str) -> None:
        print(f"quickstart: {message}", file=sys.stderr, flush=True)

    from simulator.factory import GenerationInterrupted

    try:
        result = quickstart(
            args.out,
            scale=args.scale,
            seed=args.seed,
            workers=args.workers,
            progress=not args.quiet,
            log=None if args.quiet else log,
        )
    except GenerationInterrupted as err:  # the shell's convention: 128 + the signal number (130: Ctrl-C)
        print(
            f"slamfd quickstart: interrupted; the frames made so far are kept in {args.out}: run the same "
            f"slamfd quickstart command again to resume",
            file=sys.stderr,
        )
        return 128 + err.signum
    ev = result.evaluation
    if not args.quiet:
        best = ev.best_learner()
        t = result.test
        print(
            f"{len(result.learning_set)} frames; on {t}: {TITLES[best]} "
            f"{100 * ev.outcome(best, t).accuracy:.2f} % correct, Inference Rules "
            f"{100 * ev.outcome('rules', t).accuracy:.2f} % ({result.seconds['total']:.0f} s)"
        )
        print(f"report (open it in a browser): {result.report_html.resolve()}")
    else:
        print(result.report_html.resolve())
    return 0


def register(subparsers) -> None:
    """Add ``quickstart``."""
    from .names import QUICKSTART_OUT as DEFAULT_OUT
    from .names import QUICKSTART_SEED as SEED

    p = subparsers.add_parser(
        "quickstart",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="the whole pipeline on a small dataset, with a report (report.html) to open",
        description="Generate a small labeled dataset of every Figure 1 family (split by environment), "
        "compute the 20 descriptors, train and test every method (the inference rules and the learners) "
        "and write a report folder: report.html (self-contained, figures inline), report.md, Tables I-III "
        "(markdown and CSV), confusion-matrix, ROC and per-family figures, and example frames with the "
        "detector's decisions. A second run into the same folder reuses the dataset.",
    )
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help="report folder")
    p.add_argument(
        "--scale",
        type=float,
        default=1.0,
        metavar="F",
        help="shrink the dataset by F (> 0; below 0.05 too few frames are left for the MLPs: refused)",
    )
    p.add_argument("--workers", type=int, default=2, metavar="W", help="generation worker processes")
    p.add_argument("--seed", type=seed_type, default=None, help=f"dataset seed (default {SEED})")
    p.add_argument("--quiet", action="store_true", help="no progress; print only the report's path")
    p.set_defaults(func=_quickstart)
