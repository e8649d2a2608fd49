"""``slamfd quickstart``: the whole pipeline on a small dataset, in one call, with a report to open.

:func:`quickstart` generates a small labeled dataset of every Figure 1 family (:func:`quickstart_spec`:
the ten kinds of environment of the ``fd`` preset and two of mobile objects, five environments of each,
two of the five kept for testing, so that no environment is in both splits), computes the paper's 20
descriptors of every scan, trains every method of :data:`detector.learn.methods.METHODS` on the training
environments and tests it on the test environments. It writes into one folder:

- ``report.html``, one self-contained page (figures inlined), and its markdown twin ``report.md``;
- Tables I, II, III, ROC AUC and per-family rates as markdown and CSV, the confusion-matrix and ROC
  figures (:func:`detector.experiments.evaluate.write_evaluation`) and a per-family accuracy figure;
- ``examples/<family>.png``: one test frame of every family drawn as ``slamfd render --detector`` draws
  it, titled with its label and the decisions of the best learner and of the inference rules;
- ``data/``: the spec and the dataset, reused by the next run when they match.

Library code: progress goes to the ``log`` callable and tqdm bars (``progress``), errors are raised.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from slamfd.core import yamlload
from slamfd.core.errors import InputError

from ..config import DetectorConfig
from ..learn.data import LearningSet, load_learning_set
from ..learn.methods import LEARNERS, METHODS, TITLES
from ..rules import FAILURE, FAVORABLE
from .evaluate import Evaluation, evaluate, slug, tables, write_evaluation
from .names import QUICKSTART_OUT, QUICKSTART_SEED
from .report import Figure, Grid, Report, Section, Table

DEFAULT_OUT = QUICKSTART_OUT
SPEC_NAME = "quickstart"
#: The dataset seed: its environments are none of the presets' (which derive theirs from 0 or 2026).
SEED = QUICKSTART_SEED
#: The kinds of environment: (family, name, family parameters), every Figure 1 family, in the fd order.
KINDS: tuple[tuple[str, str, dict], ...] = (
    ("roadside", "roadside", {"boulder": False}),
    ("roadside", "roadside-boulder", {"boulder": True}),
    ("converging-roadsides", "converging-roadsides", {}),
    ("parallel-walls", "parallel-walls", {}),
    ("tunnel", "tunnel", {}),
    ("concentric-arcs", "concentric-arcs", {}),
    ("repetitive-poles", "poles-close", {"spacing": 2.0}),
    ("repetitive-poles", "poles-wide", {"spacing": 12.0}),
    ("vegetation", "vegetation", {}),
    ("urban", "urban", {}),
    ("mobile-objects", "traffic-open", {"static_in_range": False}),
    ("mobile-objects", "traffic-guardrails", {"static_in_range": True}),
)
#: Environments of every kind, which of them form the test split, and frames per environment.
ENVIRONMENTS = 5
TEST_ENVIRONMENTS = (2, 4)
FRAMES = 40
LABEL_RULE = {"match_translation": 0.15, "match_rotation_deg": 1.0}
#: The optional signal groups of the quickstart dataset (:func:`simulator.factory.check_signals`): none.
#: Its labels read the geometry signals only, and the backends' aberrance runs (every sequence restarts
#: them, 20 frames before its first) would take about half of the generation's time.
SIGNALS = "geometry"
NAMES = {FAILURE: "failure", FAVORABLE: "favorable"}


def quickstart_spec(
    frames: int = FRAMES, environments: int = ENVIRONMENTS, test=TEST_ENVIRONMENTS, seed: int = SEED
) -> dict:
    """The quickstart dataset spec (a dict for :func:`simulator.spec.load_spec`).

    ``environments`` environments of every kind of :data:`KINDS`, each ``frames`` frames and its own
    family instance (seed derived from ``seed`` and its position); the environments numbered in ``test``
    form the test split, the others the training split.
    """
    seqs = []
    for e in range(environments):
        for family, name, params in KINDS:
            entry = {"scene": family, "frames": int(frames), "split": "test" if e in test else "train"}
            entry["name"] = f"{name}-{e}"
            if params:
                entry["params"] = dict(params)
            seqs.append(entry)
    return {
        "name": SPEC_NAME,
        "description": f"slamfd quickstart: {len(KINDS)} kinds of environment (every Figure 1 family) x "
        f"{environments} environments; environments {', '.join(map(str, test))} of each kind form the "
        f"test split",
        "seed": int(seed),
        "sequences": seqs,
        "label_rule": dict(LABEL_RULE),
    }


@dataclass
class Example:
    """One drawn test frame."""

    family: str
    sequence: str
    frame: int  # row in the dataset
    index: int  # frame number within its sequence
    label: int
    decisions: dict  # method -> decision
    path: Path
    caption: str
    returns: int
    matches_stored: bool  # the re-simulated frame has the stored returns


@dataclass
class QuickstartResult:
    """What :func:`quickstart` made.

    ``learning_set`` is the whole dataset; ``test_rows`` the dataset rows of the test frames, in the order
    of the evaluation's decisions.
    """

    out: Path
    dataset: Path
    spec_path: Path
    evaluation: Evaluation
    learning_set: LearningSet
    test_rows: np.ndarray
    report_html: Path
    report_md: Path
    written: dict
    examples: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)
    lofo: object = None  # the leave-one-family-out run (:class:`detector.experiments.lofo.Lofo`), or None
    lofo_error: str = ""  # why there is none

    @property
    def test(self) -> str:
        """Name of the test set the quickstart evaluated on."""
        return self.evaluation.tests[0]


def check_options(out, scale, workers, seed) -> tuple[Path, float, int, int | None]:
    """Validate the options of :func:`quickstart`; an :class:`InputError` names the first bad one."""
    if out is None or str(out) == "":
        raise InputError("out: need a folder for the report")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"out: {out} is an existing file, not a folder; choose a folder for the report")
    try:
        scale = float(scale)
    except (TypeError, ValueError):
        raise InputError(f"scale: must be a number > 0, but was {scale!r}") from None
    if not math.isfinite(scale) or scale <= 0:
        raise InputError(f"scale: must be a number > 0, but was {scale!r}")
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InputError(f"workers: must be an integer >= 1, but was {workers!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise InputError(f"seed: must be an integer >= 0, but was {seed!r}")
    return out, scale, int(workers), None if seed is None else int(seed)


def quickstart(
    out=DEFAULT_OUT,
    scale: float = 1.0,
    seed: int | None = None,
    workers: int = 2,
    progress: bool = True,
    log=None,
) -> QuickstartResult:
    """Generate, describe, train and test every method, and write the report folder ``out``.

    Parameters
    ----------
    out : the report folder (created; files of an earlier run are overwritten, its dataset reused).
    scale : frame-count factor of the dataset (> 0; ``0.1`` for a tenth of the frames).
    seed : the dataset seed (default :data:`SEED`).
    workers : generation worker processes.
    progress : tqdm bars while generating and describing.
    log : optional callable ``(message)`` told of every stage.

    Raises
    ------
    InputError
        For a bad option; the errors of generation (SpecError, DatasetError) pass through.
    """
    out, scale, workers, seed = check_options(out, scale, workers, seed)
    say = log or (lambda _m: None)
    seconds: dict[str, float] = {}
    clock = time.perf_counter
    t_all = clock()
    out.mkdir(parents=True, exist_ok=True)
    data_dir = out / "data"
    data_dir.mkdir(parents=True, exist_ok=True)
    cfg = DetectorConfig()

    # 1. the dataset: generated on the first run, its descriptors computed once and stored in it
    say("[1/5] dataset: generate and describe (reused when it is already there)")
    t0 = clock()
    spec_path = _write_spec(data_dir / f"{SPEC_NAME}.yaml", quickstart_spec())
    from .paper import dataset_path, ensure_dataset

    if not dataset_path(data_dir, SPEC_NAME, scale, seed).exists():
        say("compiling the simulator and detector kernels (numba; cached after the first run)")
        warm_up()
    path = ensure_dataset(str(spec_path), data_dir, scale, seed, workers, progress, cfg, log, signals=SIGNALS)
    seconds["dataset (generate, describe)"] = clock() - t0

    # 2. the learning problem, split by environment
    t0 = clock()
    ls = load_learning_set(path, config=cfg)
    is_test = ls.split == "test"
    test_rows = np.flatnonzero(is_test)
    train = replace(ls.of_split("train"), name=f"{ls.name} train")
    test = replace(ls.of_split("test"), name=f"{ls.name} test")
    say(
        f"[2/5] {len(ls)} frames in {len(ls.sequence_names)} environments: {len(train)} train, "
        f"{len(test)} test"
    )

    # 3. every method: trained on the training environments, tested on the test environments
    say(f"[3/5] training and testing {len(METHODS)} methods")
    # one OpenMP thread: gradient boosting is ~20x slower with two threads on a busy 2-core machine (the
    # threads spin waiting for each other), and no faster than one on an idle machine of this size
    from threadpoolctl import threadpool_limits

    try:
        with threadpool_limits(limits=1, user_api="openmp"):
            ev = evaluate(train, [test], METHODS, progress=lambda m: say(f"  {TITLES[m]} ({m})"))
    except InputError as err:  # a scale too small for a method: say which scale is enough
        raise InputError(
            f"{err} (at --scale {scale:g} the quickstart trains on {len(train)} frames; "
            f"--scale 0.05 or more gives every method enough)"
        ) from None
    seconds["load descriptors, train and test every method"] = clock() - t0

    # 3b. the same methods, each family left out of training in turn (out-of-family accuracy)
    t0 = clock()
    say("  leave-one-family-out: every method trained without each family in turn")
    lofo, lofo_error = None, ""
    from .lofo import leave_one_family_out, write_lofo

    try:
        with threadpool_limits(limits=1, user_api="openmp"):
            lofo = leave_one_family_out(train, test, METHODS, jobs=workers)
    except InputError as err:  # a family whose absence leaves one label: no out-of-family figure
        lofo_error = str(err)
    seconds["leave-one-family-out"] = clock() - t0

    # 4. tables and figures
    say(f"[4/5] tables and figures into {out}")
    t0 = clock()
    written = write_evaluation(ev, out)
    if lofo is not None:
        written["tables"] = [*written["tables"], *write_lofo(lofo, out)]
    family_png = plot_family_rates(ev, ev.tests[0], out / f"per-family-{slug(ev.tests[0])}.png")
    seconds["tables and figures"] = clock() - t0

    # 5. example frames, then the report
    t0 = clock()
    best = ev.best_learner()
    say(f"[5/5] example frames (decided by {TITLES[best]} and the rules) and the report")
    examples = draw_examples(path, ls, test_rows, ev, [best, "rules"], out / "examples", log=log)
    seconds["example frames"] = clock() - t0
    seconds["total"] = clock() - t_all
    rep = build_report(ev, ls, train, test, path, spec_path, scale, written, family_png, examples, seconds)
    add_lofo_section(rep, ev, lofo, lofo_error)
    md_path, html_path = rep.write(out)
    return QuickstartResult(
        out=out,
        dataset=path,
        spec_path=spec_path,
        evaluation=ev,
        learning_set=ls,
        test_rows=test_rows,
        report_html=html_path,
        report_md=md_path,
        written=written,
        examples=examples,
        seconds=seconds,
        lofo=lofo,
        lofo_error=lofo_error,
    )


def warm_simulator() -> None:
    """Compile the simulator and labeler kernels (or load them from numba's cache): label one frame of a
    small urban scene, whose buildings, parked cars, trees and pedestrians reach every ray-casting kernel."""
    from scenes import make_scene
    from simulator.labels import labeled_frames

    for _ in labeled_frames(make_scene("urban", seed=0, frames=8), 0, 0, 1):
        pass


def warm_detector() -> None:
    """Compile the detector kernels (or load them from numba's cache): describe a synthetic scan with a
    wall, poles, a curved hedge, a noisy edge and scattered returns, as ``slamfd describe`` reads it."""
    from ..descriptors import SceneDescriptors

    rng = np.random.default_rng(0)
    wall = np.c_[np.linspace(-20.0, 20.0, 400), np.full(400, 6.0)]
    a = np.linspace(-2.6, -0.5, 12)
    poles = np.vstack([np.c_[cx + 0.3 * np.cos(a), 3.0 + 0.3 * np.sin(a)] for cx in (-9.0, -3.0, 3.0, 9.0)])
    t = np.linspace(1.2, 1.95, 250)
    hedge = np.c_[25.0 * np.cos(t), -32.0 + 25.0 * np.sin(t) - 10.0]
    edge = np.c_[np.linspace(-12.0, 12.0, 200), -6.0 + 0.25 * rng.standard_normal(200)]
    scattered = rng.uniform(-40.0, 40.0, (25, 2))
    xy = np.vstack([wall, poles, hedge, edge, scattered]).astype(np.float32)
    sensor = (np.arange(len(xy)) % 5).astype(np.int8)
    mounts = np.c_[np.linspace(-1.0, 3.0, 5), np.zeros(5), np.zeros(5)]
    origins = mounts[:, :2]  # a strided view, as ``compute_descriptors`` passes the dataset's mount poses
    SceneDescriptors(config=DetectorConfig(), sensor_origins=origins).transform([xy], sensor=[sensor])


def warm_up() -> None:
    """Compile the numba kernels once, before the generation pool starts: the simulator's in this process
    and, at the same time, the detector's in a child process.

    Both are cached by numba afterwards. Without this, on the first run every generation worker compiles
    the same simulator kernels and then the describe step compiles the detector's alone, on one core.
    A warm-up that fails is not an error: the kernels then compile where they are first used.
    """
    import multiprocessing

    # the platform's default start method, as the generation pool uses (fork on Linux: nothing to import)
    child = multiprocessing.get_context().Process(
        target=warm_detector, name="slamfd-warm-detector", daemon=True
    )
    child.start()
    try:
        warm_simulator()
    finally:
        child.join()


def _write_spec(path: Path, spec: dict) -> Path:
    text = "# slamfd quickstart dataset spec (written by `slamfd quickstart`)\n" + yaml.safe_dump(
        spec, sort_keys=False, default_flow_style=None
    )
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
    return path


# ------------------------------------------------------------------------------------------- figures


def plot_family_rates(ev: Evaluation, test: str, path: Path) -> Path:
    """Grouped bars: the correct rate of every method on every family of ``test``."""
    from matplotlib.figure import Figure

    families = list(ev.outcome(ev.methods[0], test).per_family())
    rates = np.array([[100.0 * ev.outcome(m, test).per_family()[f][1] for f in families] for m in ev.methods])
    fig = Figure(figsize=(max(7.0, 1.1 * len(families) + 2), 4.2))
    ax = fig.subplots()
    width = 0.8 / len(ev.methods)
    x = np.arange(len(families))
    for i, m in enumerate(ev.methods):
        ax.bar(x + (i - (len(ev.methods) - 1) / 2) * width, rates[i], width, label=TITLES[m])
    ax.set_xticks(x, families, rotation=25, ha="right", fontsize=8)
    ax.set_ylabel("correct classification rate (%)")
    ax.set_ylim(0, 128)
    ax.set_yticks(np.arange(0, 101, 20))
    ax.axhline(100, color="0.7", lw=0.6)
    ax.set_title(f"Correct rate per family on {test} (trained on {ev.train})", fontsize=10)
    ax.legend(fontsize=7, ncol=4, loc="upper center", frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def _scenes_of(ds):
    """A function ``sequence number -> (scene, simulation seed)`` for the open dataset ``ds``, building a
    scene as the factory did (a family from the stored spec's sequence: seed and parameters; a scene file
    from its stored YAML) and the seed its frames were simulated with (the noise seed included, so a
    dataset made with ``--noise-seed`` is drawn with its own noise).
    """
    from scenes import make_scene
    from simulator.factory import family_params, sim_seed
    from simulator.spec import parse_spec

    specs = parse_spec(yamlload.load(str(ds.attrs["spec"])), str(ds.path), Path.cwd()).sequences
    sequences = ds.sequences

    def scene(i: int):
        stored, seq = sequences[i], specs[i]
        seed = sim_seed(seq.seed, seq.noise_seed)
        if stored.get("scene_yaml"):
            from scenes.yamlio import scene_from_dict

            yaml = yamlload.load(stored["scene_yaml"])
            return scene_from_dict(yaml, stored.get("name") or stored["scene"]), seed
        return make_scene(seq.scene, seed=seq.seed, **family_params(seq)), seed

    return scene


def pick_examples(ls: LearningSet, test_rows: np.ndarray) -> list[tuple[str, int]]:
    """One test frame of every family, in dataset order: the middle frame of the family's first test
    environment. Returns ``(family, position in the test set)`` pairs."""
    picks = []
    fam = ls.family[test_rows]
    seq = ls.groups[test_rows]
    for f in dict.fromkeys(fam.tolist()):
        first = seq[fam == f][0]
        pos = np.flatnonzero((fam == f) & (seq == first))
        picks.append((f, int(pos[len(pos) // 2])))
    return picks


def draw_examples(dataset, ls: LearningSet, test_rows, ev: Evaluation, methods, out: Path, log=None):
    """Draw one test frame of every family with the decisions of ``methods`` (``render --detector``).

    The frame is simulated again from its sequence's scene and seed (frame k of a sequence depends only
    on the seed and k), drawn with the detector's clusters, fits and classes, and titled with its label
    and the decisions. Stale PNG files of ``out`` are removed first.
    """
    from simulator.render import render_png
    from slamfd.core.dataset import open_dataset

    from ..overlay import draw

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.png"):
        old.unlink()
    test = ev.tests[0]
    examples = []
    with open_dataset(dataset) as ds:
        index = np.asarray(ds.frames["index"])
        sequences = ds.sequences
        scene_of = _scenes_of(ds)
        for family, pos in pick_examples(ls, test_rows):
            row = int(test_rows[pos])
            i_seq = int(ls.groups[row])
            seq = sequences[i_seq]
            label = int(ls.y[row])
            decisions = {m: int(ev.outcome(m, test).decision[pos]) for m in methods}
            verdict = [
                f"{TITLES[m]}: {NAMES[d]} ({'correct' if d == label else 'wrong'})"
                for m, d in decisions.items()
            ]
            title = f"{family} ({seq['name']}): labeled {NAMES[label]} | " + " | ".join(verdict)
            path = out / f"{slug(family)}.png"
            if log:
                log(f"  drawing {path.name}")
            scene, seed = scene_of(i_seq)
            frame = render_png(
                scene,
                path,
                seed=seed,
                frame=int(index[row]),
                overlay=draw,
                title=title,
            )
            stored = np.asarray(ds.frame(row)["xy"], dtype=np.float64)
            same = stored.shape == np.shape(frame.xy) and bool(np.allclose(stored, frame.xy, atol=1e-3))
            caption = (
                f"**{family}**, environment `{seq['name']}`, frame {int(index[row])} ({frame.n} returns): "
                f"labeled **{NAMES[label]}**; "
                + "; ".join(
                    f"{TITLES[m]} decided **{NAMES[d]}** ({'correct' if d == label else 'wrong'})"
                    for m, d in decisions.items()
                )
                + "."
            )
            examples.append(
                Example(
                    family,
                    str(seq["name"]),
                    row,
                    int(index[row]),
                    label,
                    decisions,
                    path,
                    caption,
                    int(frame.n),
                    same,
                )
            )
    return examples


# -------------------------------------------------------------------------------------------- report


def dataset_rows(ls: LearningSet) -> list[list]:
    """Rows ``[family, kinds, train envs, test envs, train frames, test frames, train failure %, test
    failure %]`` in dataset order, then a total row."""
    names = np.asarray(ls.sequence_names)
    rows = []

    def summary(mask):
        tr, te = mask & (ls.split == "train"), mask & (ls.split == "test")
        fail = [100.0 * float(np.mean(ls.y[m] == FAILURE)) if m.any() else float("nan") for m in (tr, te)]
        return [
            len(np.unique(ls.groups[tr])),
            len(np.unique(ls.groups[te])),
            int(tr.sum()),
            int(te.sum()),
            *fail,
        ]

    for fam in dict.fromkeys(ls.family.tolist()):
        m = ls.family == fam
        kinds = dict.fromkeys(re.sub(r"-\d+$", "", str(n)) for n in names[np.unique(ls.groups[m])])
        rows.append([fam, ", ".join(kinds), *summary(m)])
    rows.append(
        [
            "all",
            f"{len({re.sub(r'-[0-9]+$', '', str(n)) for n in names})} kinds",
            *summary(np.ones(len(ls), bool)),
        ]
    )
    return rows


def build_report(ev, ls, train, test, dataset, spec_path, scale, written, family_png, examples, seconds):
    """The quickstart :class:`Report` (see :func:`quickstart`)."""
    items = {stem: (title, header, rows, md) for stem, title, header, rows, md in tables(ev).items}
    t = ev.tests[0]
    best = ev.best_learner()
    acc = {m: 100.0 * ev.outcome(m, t).accuracy for m in ev.methods}
    n_env = len(ls.sequence_names)
    n_tr_env, n_te_env = len(np.unique(train.groups)), len(np.unique(test.groups))
    families = list(dict.fromkeys(ls.family.tolist()))
    learners = ", ".join(f"{TITLES[m]} (`{m}`)" for m in LEARNERS if m in ev.methods)
    data = str(dataset)  # as the user gave the folder: what they type from where they ran quickstart

    rep = Report("slamfd quickstart: failure detection for 2D laser SLAM, end to end")
    rep.add(
        "What was done",
        f"`slamfd quickstart` simulated a small labeled dataset of **{len(ls)} frames** (scale {scale:g}) "
        f"in **{n_env} environments**: {len(families)} scene families of the paper's Figure 1 "
        f"({', '.join(families)}), in {len(KINDS)} kinds of environment, each environment its own family "
        f"instance. Every frame is labeled objectively (+1 favorable for SLAM, -1 failure) from its label "
        "signals (localization uncertainty, ambiguity and scan-match error) and the label rule, and "
        "described by the paper's 20 descriptors of its scan.",
        f"The frames are **split by environment**: {n_tr_env} environments ({len(train)} frames) to train, "
        f"{n_te_env} others ({len(test)} frames) to test, so that no environment is in both and the test "
        "measures the detector in places it has not seen.",
        f"{len(ev.methods)} methods decided every test frame: the paper's Inference Rules (`rules`, nothing "
        f"learned) and the learners {learners}, each trained on the training environments. The best learner, "
        f"**{TITLES[best]}**, classified **{acc[best]:.2f} %** of the test frames correctly; the inference "
        f"rules {acc['rules']:.2f} %.",
        Table(
            "Run",
            ["stage", "seconds"],
            [[k, float(v)] for k, v in seconds.items()],
            formats={1: ".1f"},
            note="Wall-clock time of this run; a later run into the same folder reuses the dataset.",
        ),
    )
    title1, h1, r1, _ = items["table1"]
    rep.add(
        "Dataset",
        f"Dataset file `{data}`, made from the spec `{spec_path}` (its seed and environments); a later "
        "run into the same folder reuses it.",
        Table(title1, h1, r1, files=("table1.md", "table1.csv")),
        Table(
            "Environments and frames per family",
            [
                "family",
                "kinds of environment",
                "train envs",
                "test envs",
                "train frames",
                "test frames",
                "train failure (%)",
                "test failure (%)",
            ],
            dataset_rows(ls),
        ),
    )
    title2, h2, r2, _ = items["table2"]
    title3, _h3, r3, _ = items["table3"]
    titlea, ha, ra, _ = items["roc_auc"]
    figs = {Path(p).name: Path(p) for p in written["figures"]}
    rep.add(
        "Results",
        Table(title2, h2, r2, files=("table2.md", "table2.csv")),
        Table(
            title3,
            ["test set", "method", "TN", "FP", "FN", "TP"],
            [[r[0], TITLES[r[1]], *r[2:]] for r in r3],
            files=("table3.md", "table3.csv"),
            note="TN: failure frames decided failure; FP: failure frames decided favorable; FN: favorable "
            "frames decided failure; TP: favorable frames decided favorable. The four cells of a method add "
            "up to 100. `table3.md` has the paper's layout.",
        ),
        Table(
            titlea,
            ha,
            [[r[0], TITLES[r[1]], *r[2:]] for r in ra],
            formats={2: ".3f"},
            files=("roc_auc.md", "roc_auc.csv"),
        ),
        Figure(figs[f"confusion-{slug(t)}.png"], f"Confusion matrices on {t} (% of its frames)."),
        Figure(figs[f"roc-{slug(t)}.png"], f"ROC curves of the failure score on {t}."),
    )
    titlef, hf, rf, _ = items["per_family"]
    rep.add(
        "Per-family accuracy",
        Table(titlef, hf, rf, files=("per_family.md", "per_family.csv")),
        Figure(family_png, f"Correct rate of every method on every family of {t}."),
    )
    if examples:
        rep.add(
            "Example frames",
            "One test frame of every family, drawn as `slamfd render FAMILY --detector` draws it: the scene "
            "(geometry coloured by kind), the vehicle and its rig, the returns, and the detector's "
            f"clusters, fits and classes. The title gives the frame's label and the decisions of "
            f"{TITLES[best]} (the best learner) and of the inference rules.",
            Grid(tuple(Figure(e.path, e.caption) for e in examples)),
        )
    rep.add(
        "Where to go next",
        "**The paper's experiments.** `slamfd experiment 1 --out exp1` trains on the training split of the "
        "fd preset (the paper's FD dataset, 18,971 frames in 100 environments) and tests on its test "
        "environments; `slamfd experiment 2 --out exp2` trains on all of fd and tests on the plaisir and "
        "amsterdam circuits, with mobile objects. Add `--scale 0.1` for a shorter run.",
        f"**One model, your data.** `slamfd train {data}:train --method {best} --out model.skops` "
        f"trains the best learner on the training environments and saves a model file; "
        f"`slamfd predict model.skops {data} --out decisions.csv` decides every frame of a dataset "
        "(`slamfd predict DATASET --out decisions.csv` uses the shipped default model). "
        "`slamfd evaluate --train A --test B --out DIR` makes these tables for any two datasets "
        "(`PATH:train`, `PATH:test` for one split).",
        "**Your own scenes.** `slamfd render tunnel --detector --out tunnel.png` draws a family's frame with "
        "the detector's output; `slamfd generate SPEC.yaml` makes a dataset from your own spec (the "
        f"quickstart's is `{spec_path}`). `slamfd --help` lists every command.",
    )
    return rep


def lofo_rows(ev: Evaluation, lofo) -> list[list]:
    """Rows ``[method, in-domain correct (%), in-domain balanced (%), out-of-family balanced (%),
    out-of-family correct (%), worst family, its out-of-family correct (%)]``, one per method."""
    from .lofo import balanced_accuracy

    t = ev.tests[0]
    rows = []
    for m in lofo.methods:
        o = ev.outcome(m, t)
        p = lofo.pooled(m)
        fam, rate = lofo.worst(m)
        rows.append(
            [
                TITLES[m],
                100.0 * o.accuracy,
                100.0 * balanced_accuracy(o.y, o.decision),
                100.0 * p["balanced"],
                100.0 * p["accuracy"],
                fam,
                100.0 * rate,
            ]
        )
    return rows


def add_lofo_section(rep: Report, ev: Evaluation, lofo, error: str = "") -> None:
    """The report's section on in-domain and leave-one-family-out accuracy, side by side; it goes before
    the example frames."""
    from .lofo import family_rows

    blocks: list = [
        "**In-domain** accuracy (the tables above) trains on the training environments of *every* family "
        "and tests on other environments of the same families: it measures how well a detector recognizes "
        "kinds of scene it was trained on, in places it has not seen. **Leave-one-family-out** accuracy "
        "trains on the training environments without one family (and without any sequence built from that "
        "family's primitives) and tests on that family's test environments: it measures whether the "
        "detector is right on a kind of scene it has never seen, which is what a user's own data asks of "
        "it. Both are given as the plain correct rate and as **balanced accuracy** (the mean of the recall "
        "of failure and of favorable): most families carry essentially one label, so a detector that "
        "recognizes the family and answers its usual label scores well in-domain, and plain accuracy "
        "rewards a constant answer; balanced accuracy pooled over the held-out frames does not.",
    ]
    if lofo is None:
        blocks.append(f"Leave-one-family-out was not run: {error}")
    else:
        blocks += [
            Table(
                "In-domain and leave-one-family-out (out-of-family) accuracy (%) per method",
                [
                    "method",
                    "in-domain correct",
                    "in-domain balanced",
                    "out-of-family balanced (pooled)",
                    "out-of-family correct (pooled)",
                    "worst family",
                    "its out-of-family correct",
                ],
                lofo_rows(ev, lofo),
                formats={1: ".1f", 2: ".1f", 3: ".1f", 4: ".1f", 6: ".1f"},
                files=("lofo.md", "lofo.csv"),
            ),
            Table(
                "Leave-one-family-out per family: correct rate (%) on the family's test frames, trained "
                "without it; in parentheses trained with it (in-domain)",
                *family_rows(lofo),
                files=("lofo.md", "lofo.csv"),
            ),
        ]
    section = Section("In-domain and leave-one-family-out accuracy", blocks)
    at = next((i for i, sec in enumerate(rep.sections) if sec.title == "Example frames"), None)
    if at is None:
        at = next(
            (i for i, sec in enumerate(rep.sections) if sec.title == "Where to go next"), len(rep.sections)
        )
    rep.sections.insert(at, section)
