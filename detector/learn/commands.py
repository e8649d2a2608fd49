"""``slamfd train``, ``slamfd predict``, ``slamfd evaluate`` and ``slamfd train-default``: thin handlers."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from slamfd.core.errors import InputError

from .names import BASELINES, LEARNERS, METHODS

COLUMNS_HELP = (
    "descriptor columns, or a column set: paper (the 20, default), transfer "
    "(sensor-normalized, with the physics descriptors) or transfer-reg (transfer and the "
    "registration descriptors)"
)


def load_set(text: str, columns=None, progress: bool = False, physics: bool = False, also=()):
    """Load ``PATH[:SPLIT]`` as a learning set named after the dataset (and the split); ``also``: more
    columns to load (a recipe's), which the learners do not read unless ``columns`` names them."""
    from dataclasses import replace

    from .data import (
        dataset_and_split,
        expand_columns,
        load_learning_set,
        needs_physics,
        needs_registration,
        needs_scanshape,
    )

    path, split = dataset_and_split(text)
    chosen = expand_columns(columns)
    wanted = [*(chosen or ()), *also]
    ls = load_learning_set(
        path,
        progress=progress,
        physics=physics or needs_physics(wanted),
        registration=needs_registration(wanted),
        scanshape=needs_scanshape(wanted),
    )
    if chosen is not None:
        # the learners read the chosen columns; the rules and the physics baselines keep their own
        ls = replace(ls, features=tuple(ls.select(chosen).columns))
    if split:
        ls = replace(ls.of_split(split), name=f"{ls.name} {split}")
    return ls


def _train(args) -> int:
    from .modelfile import save_model
    from .train import fit_method, tune

    ls = load_set(args.dataset, args.columns, progress=not args.quiet)
    ls = ls.select(ls.learner_columns)
    params = {}
    if args.tune:
        result = tune(ls, args.method)
        print(result.to_markdown())
        params = result.best
    model = fit_method(ls, args.method, params)
    save_model(model, args.out)
    acc = float((model.predict(ls.X) == ls.y).mean())
    print(
        f"{args.out}: {args.method} on {len(ls)} frames of {ls.name} ({len(ls.columns)} columns), "
        f"{100 * acc:.2f} % correct on its training frames"
    )
    return 0


def _predict(args) -> int:
    from .data import dataset_and_split
    from .predict import default_model_path, default_model_reason, predict_dataset, resolve_model

    dataset, split = dataset_and_split(args.dataset)
    out_dir = Path(args.out).parent
    if not out_dir.is_dir():  # before any work
        raise InputError(f"{args.out}: the folder {out_dir} does not exist")
    model = resolve_model(args.model, dataset=dataset if args.model is None else None)
    pred = predict_dataset(dataset, model, progress=not args.quiet, split=split, strict=args.strict)
    pred.write_csv(args.out)
    flagged = int((pred.decision == -1).sum())
    if args.model is None:
        how = f" ({default_model_path(dataset).name}, {default_model_reason(dataset)})"
    elif args.model == "rules":
        how = ""
    else:
        how = f" ({args.model})"
    which = f" of the {split} split" if split else ""
    print(
        f"{args.out}: {len(pred)} frames{which} decided by {model.method}{how}; {flagged} flagged failure "
        f"({100 * flagged / max(len(pred), 1):.1f} %)"
        + (f", {pred.nan_frames} of them for NaN descriptors" if pred.nan_frames else "")
    )
    return 0


def _evaluate(args) -> int:
    from ..experiments.evaluate import evaluate, tables, write_evaluation

    methods = _methods(args.methods)
    if args.baselines:
        methods += [b for b in BASELINES if b not in methods]
    physics = any(m in BASELINES for m in methods)
    say = None if args.quiet else (lambda m: print(f"evaluate: {m}", file=sys.stderr))
    if not args.test and not args.lofo:
        raise InputError("evaluate: give --test TEST (repeatable), or --lofo for leave-one-family-out")
    if args.gate is not None and not args.lofo:
        raise InputError("evaluate: --gate works with --lofo only")
    if args.recipe and not args.lofo:
        raise InputError("evaluate: --recipe works with --lofo only")
    from .data import joined

    also = _recipe_columns() if args.recipe else ()
    steps = _Steps("evaluate", len(methods), quiet=args.quiet)
    sets = []
    for t in args.train:
        steps.note(f"loading {t}")
        sets.append(load_set(t, args.columns, progress=not args.quiet, physics=physics, also=also))
    train = sets[0] if len(sets) == 1 else joined(sets)
    tests = []
    for t in args.test or ():
        steps.note(f"loading {t}")
        tests.append(load_set(t, args.columns, progress=not args.quiet, physics=physics, also=also))
    if args.lofo:
        return _lofo(args, train, tests, methods, say, sets)
    ev = evaluate(train, tests, methods, progress=None if args.quiet else steps.method)
    steps.note("writing the tables and figures")
    written = write_evaluation(ev, args.out)
    print(tables(ev).items[1][4])  # Table II
    print(f"{args.out}: {len(written['tables'])} table files and {len(written['figures'])} figures")
    return 0


class _Steps:
    """Progress lines of a command made of steps: ``evaluate: forest (3/7), 12 s``, on stderr."""

    def __init__(self, command: str, methods: int, quiet: bool = False):
        import time

        self.command, self.methods, self.quiet = command, methods, quiet
        self.clock, self.done = time.perf_counter, 0
        self.start = self.clock()

    def note(self, message: str) -> None:
        if not self.quiet:
            seconds = self.clock() - self.start
            print(f"{self.command}: {message}, {seconds:.0f} s", file=sys.stderr, flush=True)

    def method(self, name: str) -> None:
        """Told as each method starts: its name, its rank among the methods and the time so far."""
        self.done += 1
        self.note(f"{name} ({self.done}/{self.methods})")


def _gate(text: str | None) -> dict | None:
    """``--gate COLUMN:K`` as ``{"column": COLUMN, "k": K}`` (None when not given)."""
    if text is None:
        return None
    column, sep, k = text.rpartition(":")
    try:
        value = float(k)
    except ValueError:
        value = float("nan")
    if not sep or not column or not math.isfinite(value):
        raise InputError(f"--gate takes COLUMN:K, a column name and a finite number, not {text!r}")
    return {"column": column, "k": value}


def _recipe_columns() -> list[str]:
    from .data import expand_columns
    from .predict import DEFAULT_RECIPE

    return list(expand_columns(DEFAULT_RECIPE["columns"]))


def _lofo(args, train, tests, methods, say, sets) -> int:
    """``evaluate --lofo``: leave one family out of TRAIN, decide its frames of TEST (or of TRAIN)."""
    from ..experiments.lofo import family_markdown, joined_sequences, leave_one_family_out, title, write_lofo
    from .predict import DEFAULT_RECIPE

    if len(tests) > 1:
        raise InputError(f"evaluate --lofo takes at most one --test, but was given {len(tests)}")
    lo = leave_one_family_out(
        train,
        tests[0] if tests else None,
        methods,
        train_sequences=joined_sequences(sets) if len(sets) > 1 else None,
        log=say,
        gate=_gate(args.gate),
        recipe=dict(DEFAULT_RECIPE) if args.recipe else None,
    )
    written = write_lofo(lo, args.out)
    print(f"{title(lo)}\n\n{family_markdown(lo)}")
    print(f"{args.out}: {', '.join(p.name for p in written)}")
    return 0


def _train_default(args) -> int:
    from .predict import DEFAULT_MODEL, DEFAULT_SCANNER_MODEL, train_default_model

    log = None if args.quiet else (lambda m: print(m, file=sys.stderr))
    out = args.out or (DEFAULT_SCANNER_MODEL if args.scanner else DEFAULT_MODEL)
    model = train_default_model(
        args.data,
        out,
        scale=args.scale,
        workers=args.workers,
        progress=not args.quiet,
        log=log,
        scanner=args.scanner,
    )
    print(
        f"{out}: {model.method} trained on {model.trained_on['frames']} frames of {model.trained_on['name']}"
    )
    return 0


def _methods(text: str | None) -> list[str]:
    if not text:
        return list(METHODS)
    names = [m.strip() for m in text.split(",") if m.strip()]
    bad = [m for m in names if m not in METHODS]
    if bad or not names:
        raise InputError(
            f"--methods: unknown method {bad[0] if bad else text!r}; methods: {', '.join(METHODS)}"
        )
    return names


def register(subparsers) -> None:
    """Add the decision subcommands."""
    fmt = argparse.ArgumentDefaultsHelpFormatter
    p = subparsers.add_parser(
        "train",
        formatter_class=fmt,
        help="train a learner on a dataset's descriptors and save a model file",
        description="Train one method on the labeled frames of DATASET (PATH, or PATH:train / PATH:test "
        "for one split) and save it as a skops model file that also records the descriptor config, the "
        "columns, the training data's spec hash and the slamfd version.",
    )
    p.add_argument(
        "dataset", metavar="DATASET", help="dataset file or shard directory, optionally :train or :test"
    )
    p.add_argument("--method", required=True, choices=LEARNERS, help="the learner")
    p.add_argument("--out", required=True, metavar="MODEL.skops", help="model file to write")
    p.add_argument("--columns", default=None, metavar="d1,d5,...", help=COLUMNS_HELP)
    p.add_argument(
        "--tune",
        action="store_true",
        help="choose hyper-parameters by 5-fold cross-validation grouped by sequence first",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_train)

    p = subparsers.add_parser(
        "predict",
        formatter_class=fmt,
        help="decide every frame of a dataset (CSV: frame,decision,score)",
        description="Decide every frame of DATASET (or, with DATASET:train / DATASET:test, the frames of one "
        "split) with a model file, the method 'rules', or (without either) a shipped default model, "
        "chosen by the dataset's rig: a dataset seen by one scanner (an imported log, a robot's 2D lidar) "
        "gets the single-scanner model (logistic regression on the transfer, registration and scan-shape "
        "columns averaged by rank with the observability baseline, default-scanner-model.skops), any other "
        "the car rig's (a forest and a gradient boosting monotone in each column's physical direction, "
        "averaged, on the physics, registration and scan-shape columns behind an odometry rule, "
        "default-model.skops); the output line names the one used. Writes frame,decision,score: "
        "decision +1 favorable or -1 failure; score higher for a more likely failure. One dataset a run: "
        "decide several with one run each, each with its own --out.",
    )
    p.add_argument(
        "model",
        nargs="?",
        default=None,
        metavar="MODEL",
        help="a model file (slamfd train) or 'rules'; default: the shipped default model for DATASET's rig",
    )
    p.add_argument(
        "dataset", metavar="DATASET", help="dataset file or shard directory, optionally :train or :test"
    )
    p.add_argument("--out", required=True, metavar="FILE.csv", help="CSV file to write")
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse a model trained on another rig (sensors, field of view, resolution, range) than the "
        "dataset's, instead of a warning",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_predict)

    p = subparsers.add_parser(
        "evaluate",
        formatter_class=fmt,
        help="train every method and write Tables I-III, ROC AUC and figures",
        description="Train every method on TRAIN and decide each TEST: Table II (correct rates), Table III "
        "(confusion matrices in percent, TN FP / FN TP, negative = failure), per-family rates and "
        "ROC AUC, as markdown and CSV, with confusion-matrix and ROC figures (PNG).",
    )
    p.add_argument(
        "--train",
        required=True,
        action="append",
        metavar="TRAIN",
        help="training dataset (PATH or PATH:SPLIT); repeat to train on several together",
    )
    p.add_argument(
        "--test",
        action="append",
        metavar="TEST",
        help="test dataset (PATH or PATH:SPLIT); repeat for several (required unless --lofo)",
    )
    p.add_argument(
        "--lofo",
        action="store_true",
        help="leave-one-family-out instead: for every family, train on TRAIN without it (and without "
        "every sequence built from its primitives) and decide its frames of TEST (default: of TRAIN); "
        "per-family correct and balanced rates, pooled balanced accuracy (lofo.csv, lofo.md)",
    )
    p.add_argument(
        "--gate",
        default=None,
        metavar="COLUMN:K",
        help="with --lofo: put every learner behind a rule, failure where COLUMN exceeds K, as the shipped "
        "car model is (shape_odom_gap:20; load the column with --columns); the rules and baselines run "
        "without it",
    )
    p.add_argument(
        "--recipe",
        action="store_true",
        help="with --lofo: also the shipped car model's recipe (its learners, vote, gate and threshold, "
        "on its own columns, which are loaded; train as slamfd train-default does, with two --train: "
        "mixed and random-road), as the method 'recipe'",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="report folder")
    p.add_argument(
        "--methods", default=None, metavar="M1,M2", help=f"methods (default all: {','.join(METHODS)})"
    )
    p.add_argument("--columns", default=None, metavar="d1,d5,...", help=COLUMNS_HELP)
    p.add_argument(
        "--baselines",
        action="store_true",
        help="add the physics baselines: observability (Cramér-Rao bound from estimated normals) and "
        "degeneracy (Zhang's degeneracy factor), computed from the scans",
    )
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=_evaluate)

    p = subparsers.add_parser(
        "train-default",
        formatter_class=fmt,
        help="retrain the shipped default model by its recipe",
        description="Generate the recommended training mix (preset 'mixed') into --data if needed, train the "
        "default model's method on its training split and save it (by default over the shipped "
        "model file).",
    )
    p.add_argument("--data", default="slamfd-data", metavar="DIR", help="folder for the generated dataset")
    p.add_argument(
        "--scanner",
        action="store_true",
        help="remake the single-scanner default model instead, by its own recipe (simulation labeled as "
        "a real log, chosen on real logs: docs/real-logs.md), the one predict uses for a dataset seen by "
        "one scanner",
    )
    p.add_argument("--scale", type=float, default=None, metavar="F", help="shrink the training mix")
    p.add_argument("--workers", type=int, default=2, metavar="W", help="generation worker processes")
    p.add_argument(
        "--out", default=None, metavar="MODEL.skops", help="where to write (default: the shipped file)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=_train_default)
