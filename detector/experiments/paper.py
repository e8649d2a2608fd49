"""The paper's experiments 1 and 2 (section V-B), each one call, on datasets the factory makes.

1. Train on the ``fd`` training split, test on the ``fd`` test split. The two splits are different
   environments (different family instances), as in the paper.
2. Train on the whole of ``fd`` (no mobile objects), test on the ``plaisir`` and ``amsterdam`` circuits
   (mobile objects present). ``train="mixed"`` trains on the recommended training mix instead (every
   family, traffic included, and circuit sections), whose environments are disjoint from the test circuits'.

Datasets are generated on first use into a data folder and reused afterwards (:func:`ensure_dataset`); the
descriptors are computed once and stored in them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from slamfd.core.errors import DatasetError

from ..config import DetectorConfig
from ..learn.data import LearningSet, load_learning_set, same_config
from ..learn.methods import METHODS
from .evaluate import Evaluation, evaluate, write_evaluation


def dataset_path(data_dir, preset: str, scale: float, seed: int | None) -> Path:
    """Where :func:`ensure_dataset` keeps ``preset`` at ``scale`` and ``seed``."""
    tag = f"{preset}" + ("" if scale == 1.0 else f"-x{scale:g}") + ("" if seed is None else f"-seed{seed}")
    return Path(data_dir) / f"{tag}.h5"


def ensure_dataset(
    preset: str,
    data_dir,
    scale: float = 1.0,
    seed: int | None = None,
    workers: int = 1,
    progress: bool = True,
    config: DetectorConfig | None = None,
    log=None,
    *,
    signals=None,
) -> Path:
    """Generate ``preset`` (a preset name or spec file) into ``data_dir`` unless it is there, and store its
    descriptors.

    An interrupted earlier generation is resumed. A file of the same name made from another spec (an older
    version of the preset), or without a signal group that ``signals`` asks for, is refused rather than
    silently reused. ``signals`` names the optional signal groups to compute, as
    :func:`simulator.factory.generate` takes them (None: all; ``"geometry"``: none of the optional ones,
    which skips the backends' aberrance runs); a stored dataset holding more is reused.

    Returns
    -------
    Path of the dataset file.
    """
    from simulator.factory import check_signals, generate, stored_signals
    from simulator.spec import load_spec
    from slamfd.core.dataset import DATASET_REVISION, dataset_revision, open_dataset

    from ..describe import describe_dataset

    data_dir = Path(data_dir)
    data_dir.mkdir(parents=True, exist_ok=True)
    spec = load_spec(preset, seed=seed, scale=scale)
    name = Path(preset).stem if Path(preset).suffix in (".yaml", ".yml") else preset
    path = dataset_path(data_dir, name, scale, seed)
    cfg = config or DetectorConfig()
    wanted = check_signals(signals)
    if path.exists():
        with open_dataset(path) as ds:
            stored = str(ds.attrs.get("spec", ""))
            desc = ds.descriptors
            revision = dataset_revision(ds.attrs)
            missing = [g for g in wanted if g not in stored_signals(ds)]
        has_desc = desc is not None and same_config(desc[2], cfg)
        if stored != spec.to_yaml():
            raise DatasetError(
                f"{path}: made from another spec than {preset} at scale {scale:g}; delete it "
                f"or choose another data folder"
            )
        if revision != DATASET_REVISION:  # the same spec gives other arrays now: not the data asked for
            raise DatasetError(
                f"{path}: made by dataset revision {revision}, and this slamfd makes revision "
                f"{DATASET_REVISION}; delete it (it is generated again) or choose another data folder"
            )
        if missing:
            raise DatasetError(
                f"{path}: made without the {', '.join(missing)} signals that were asked for; delete it "
                f"(it is generated again) or choose another data folder"
            )
    else:
        resume = path.with_name(path.name + ".parts").is_dir()
        if log:
            log(f"generating {preset} (scale {scale:g}, {spec.total_frames} frames) into {path}")
        generate(spec, path, workers=workers, resume=resume, progress=progress, signals=wanted)
        has_desc = False
    if not has_desc:
        if log:
            log(f"computing the 20 descriptors of {path.name}")
        describe_dataset(path, cfg, progress=progress)
    return path


@dataclass
class ExperimentResult:
    """An experiment's evaluation and where its report went."""

    number: int
    evaluation: Evaluation
    out: Path
    written: dict


def _load(path: Path, columns, config) -> LearningSet:
    return load_learning_set(path, config=config, columns=columns)


def experiment1(
    out,
    data_dir=None,
    scale: float = 1.0,
    seed: int | None = None,
    workers: int = 1,
    methods=METHODS,
    columns=None,
    progress: bool = True,
    log=None,
    signals=None,
) -> ExperimentResult:
    """Experiment 1: train on the fd training split, test on the fd test split (unseen environments).

    ``signals``: the optional signal groups its dataset gets (:func:`ensure_dataset`; None: all of them;
    ``"geometry"``, which the experiment's labels read, skips the backends' runs).
    """
    out = Path(out)
    data_dir = Path(data_dir) if data_dir else out / "data"
    cfg = DetectorConfig()
    path = ensure_dataset("fd", data_dir, scale, seed, workers, progress, cfg, log, signals=signals)
    fd = _load(path, columns, cfg)
    train = fd.of_split("train")
    test = fd.of_split("test")
    train = _renamed(train, f"{fd.name} train")
    test = _renamed(test, f"{fd.name} test")
    ev = evaluate(train, [test], methods, progress=_say(log))
    return ExperimentResult(1, ev, out, write_evaluation(ev, out))


def experiment2(
    out,
    data_dir=None,
    scale: float = 1.0,
    seed: int | None = None,
    workers: int = 1,
    methods=METHODS,
    columns=None,
    train: str = "fd",
    progress: bool = True,
    log=None,
    signals=None,
) -> ExperimentResult:
    """Experiment 2: train on all of ``train`` (``fd`` as in the paper, or ``mixed``), test on plaisir and
    amsterdam. ``signals`` as :func:`experiment1`'s."""
    out = Path(out)
    data_dir = Path(data_dir) if data_dir else out / "data"
    cfg = DetectorConfig()

    def dataset(preset: str) -> LearningSet:
        path = ensure_dataset(preset, data_dir, scale, seed, workers, progress, cfg, log, signals=signals)
        return _load(path, columns, cfg)

    tr = dataset(train)
    tests = [dataset(p) for p in ("plaisir", "amsterdam")]
    ev = evaluate(tr, tests, methods, progress=_say(log))
    return ExperimentResult(2, ev, out, write_evaluation(ev, out))


def _renamed(ls: LearningSet, name: str) -> LearningSet:
    from dataclasses import replace

    return replace(ls, name=name)


def _say(log):
    if log is None:
        return None
    return lambda method: log(f"training and testing {method}")
