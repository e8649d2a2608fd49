"""``slamfd experiment``: the paper's experiments 1 and 2, each one command."""

from __future__ import annotations

import argparse
import sys

from slamfd.core.cliargs import seed as seed_type
from slamfd.core.errors import InputError

from ..learn.commands import _methods


def _experiment(args) -> int:
    from .paper import experiment1, experiment2

    log = None if args.quiet else (lambda m: print(f"experiment {args.number}: {m}", file=sys.stderr))
    kw = dict(
        data_dir=args.data,
        scale=args.scale,
        seed=args.seed,
        workers=args.workers,
        methods=_methods(args.methods),
        columns=args.columns,
        progress=not args.quiet,
        log=log,
        signals=args.signals,
    )
    if args.number == 1:
        if args.train != "fd":
            raise InputError(
                f"--train applies to experiment 2 only, but was given {args.train!r} for experiment 1"
            )
        result = experiment1(args.out, **kw)
    else:
        result = experiment2(args.out, train=args.train, **kw)
    ev = result.evaluation
    from ..learn.names import TITLES
    from .evaluate import markdown_table, table2, table3_markdown

    print(markdown_table(["test set", *[TITLES[m] for m in ev.methods]], table2(ev)))
    best = ev.best_learner()
    print(f"\nTable III, {TITLES[best]} and the rules:")
    print(table3_markdown(ev, [m for m in ("rules", best) if m in ev.methods]))
    print(f"\n{args.out}: tables (markdown, CSV) and figures (PNG)")
    return 0


def register(subparsers) -> None:
    """Add ``experiment``."""
    from ..learn.names import METHODS

    p = subparsers.add_parser(
        "experiment",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="run the paper's experiment 1 or 2 end to end (generate, describe, train, test, tables)",
        description="Experiment 1: train on the fd training split, test on the fd test split (unseen "
        "environments). Experiment 2: train on all of fd (or --train mixed), test on the plaisir "
        "and amsterdam circuits (mobile objects present). Datasets are generated into --data on "
        "first use and reused afterwards.",
    )
    p.add_argument("number", type=int, choices=(1, 2), metavar="{1,2}", help="which experiment")
    p.add_argument("--out", required=True, metavar="DIR", help="report folder (tables and figures)")
    p.add_argument("--data", default=None, metavar="DIR", help="dataset folder (default OUT/data)")
    p.add_argument("--scale", type=float, default=1.0, metavar="F", help="shrink every preset by F")
    p.add_argument("--seed", type=seed_type, default=None, help="dataset seed (default: each preset's own)")
    p.add_argument("--workers", type=int, default=2, metavar="W", help="generation worker processes")
    p.add_argument("--train", default="fd", choices=("fd", "mixed"), help="experiment 2's training set")
    p.add_argument("--methods", default=None, metavar="M1,M2", help=f"methods (default {','.join(METHODS)})")
    p.add_argument("--columns", default=None, metavar="d1,d5,...", help="descriptor columns (default all 20)")
    p.add_argument(
        "--signals",
        default=None,
        metavar="GROUPS",
        help="optional signal groups its datasets get, as slamfd generate --signals takes them (default "
        "all; geometry, which the experiments' labels read, skips the backends' runs)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=_experiment)
