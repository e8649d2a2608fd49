"""``slamfd ablate``: the ablation of the descriptor sets (:mod:`.ablate`), one command."""

from __future__ import annotations

import argparse
import os
import sys

from slamfd.core.errors import InputError


def _ablate(args) -> int:
    from ..learn.commands import _methods, load_set
    from ..learn.methods import LEARNERS, TITLES
    from .ablate import ablate, load_sets_file, write_ablation

    methods = list(LEARNERS) if args.methods is None else _methods(args.methods)
    user = load_sets_file(args.sets) if args.sets else None  # a bad file fails before the data load
    if args.repeats < 0:
        raise InputError(f"--repeats must be >= 0, but was {args.repeats}")
    if args.jobs < 1:
        raise InputError(f"--jobs must be >= 1, but was {args.jobs}")
    say = None if args.quiet else (lambda m: print(f"ablate: {m}", file=sys.stderr))
    train = load_set(args.train, progress=not args.quiet)
    test = load_set(args.test, progress=not args.quiet)
    ab = ablate(
        train,
        test,
        methods,
        user_sets=user,
        repeats=args.repeats,
        family=not args.no_family,
        jobs=args.jobs,
        log=say,
    )
    written = write_ablation(ab, args.out)

    print(
        f"ablation: trained on {ab.train} ({ab.train_frames} frames), tested on {ab.test} ({ab.test_frames})"
    )
    print(
        "all 20 descriptors: "
        + ", ".join(f"{m} {100 * ab.result('all', m).accuracy:.2f} %" for m in ab.methods)
    )
    effects = ab.group_effects()
    if effects:
        g = effects[0]
        alone = max(effects, key=lambda e: e["only_rate"])
        print(
            f"group that matters most: {g['group']} (without it {g['mean_drop']:.2f} pp lost on average, "
            f"{g['max_drop']:.2f} pp for {g['max_method']}); best alone: {alone['group']} "
            f"({alone['only_rate']:.2f} % on average)"
        )
    if ab.families:
        best = ab.best_learner()
        rates = [f for f in ab.families if f.method == best]
        worst = min(rates, key=lambda f: f.accuracy)
        print(
            f"leave-one-family-out, {TITLES[best]}: "
            + ", ".join(f"{f.family} {100 * f.accuracy:.1f} %" for f in rates)
            + f" (worst {worst.family})"
        )
    if ab.importances:
        imp = sorted(ab.importance(ab.best_learner()).values(), key=lambda i: -i.mean)[:3]
        print(
            f"permutation importance, {ab.best_learner()}: "
            + ", ".join(f"{i.column} {100 * i.mean:.2f} pp" for i in imp)
        )
    print(
        f"{args.out}: {written['report'].name} with {len(written['tables']) // 2} tables (markdown, CSV) and "
        f"{len(written['figures'])} figures; {ab.seconds:.1f} s"
    )
    return 0


def register(subparsers) -> None:
    """Add ``ablate``."""
    from ..learn.names import LEARNERS, METHODS
    from .names import GROUPS

    groups = "; ".join(f"{g}: {' '.join(c)}" for g, c in GROUPS.items())
    p = subparsers.add_parser(
        "ablate",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="ablation of the descriptor sets: leave-one-group-out, single groups, families, importance",
        description="Train every learner on TRAIN and decide TEST with all 20 descriptors, without each "
        "descriptor group, with each group alone and with the sets of --sets; then leave-one-family-out "
        "(train on TRAIN without family F, decide TEST's frames of F) and the permutation importance of "
        "every descriptor for every method's all-descriptor model. Writes correct rates and ROC AUC, group "
        "effects, family rates and importances as markdown and CSV, heat maps and a bar chart (PNG), and "
        f"ablation.md with every table. Groups (they overlap): {groups}. Every random_state is 0. "
        "Cost: about 27 fits per learner; ensemble-mlp and adaboost are the slow ones "
        "(15-20 s a fit on 15k frames): choose --methods, --no-family or more --jobs for a quick look.",
    )
    p.add_argument("--train", required=True, metavar="TRAIN", help="training dataset (PATH or PATH:SPLIT)")
    p.add_argument("--test", required=True, metavar="TEST", help="test dataset (PATH or PATH:SPLIT)")
    p.add_argument("--out", required=True, metavar="DIR", help="report folder")
    p.add_argument(
        "--methods",
        default=None,
        metavar="M1,M2",
        help=f"methods (default every learner: {','.join(LEARNERS)}; also: {','.join(METHODS[:1])}, "
        "which runs on the full sets only)",
    )
    p.add_argument(
        "--sets",
        default=None,
        metavar="FILE.yaml",
        help="extra named sets, a YAML mapping such as 'geometry: [d1, d2]'",
    )
    p.add_argument(
        "--repeats",
        type=int,
        default=5,
        metavar="N",
        help="shuffles per descriptor of the permutation importance (0: none)",
    )
    p.add_argument("--no-family", action="store_true", help="skip leave-one-family-out")
    p.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        metavar="J",
        help="fits run at once (processes, one thread each; the numbers do not depend on it)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=_ablate)
