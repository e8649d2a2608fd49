"""The dataset factory: sharded, parallel or distributed generation of labeled datasets, with resume.

A spec's sequences are cut into shards (sequence, frame range). Each shard is simulated and labeled on
its own (frame k of a sequence depends only on the sequence seed and k, so a shard needs nothing from
another one), and written atomically to ``shards/`` of the work directory: into a temporary file that is
renamed when complete. A kill -9 therefore loses at most the shards in flight, and ``resume=True`` runs
exactly the shards whose file is missing, so no frame is lost or repeated.

Output (the finalization choice):
- ``out`` without an HDF5 suffix is a **shard directory**: ``shards/*.h5``, ``generation.json`` (the
  spec and seed it was started with), ``.lock`` and, once every shard is done, ``manifest.json``, which
  makes it a dataset that :func:`simulator.dataset.open_dataset` opens as one.
- ``out`` ending in ``.h5`` or ``.hdf5`` is generated in the shard directory ``<out>.parts`` and then
  merged, one shard at a time, into the single file ``out``; the parts are removed afterwards.

A second generation into the same output is refused while the first holds the lock (``fcntl.flock``
on ``.lock``). Shards run in this process for ``workers=1``, on a local process pool for more, or on a
Dask distributed cluster when ``scheduler`` (an address, or a ``dask.distributed.Client``) is given;
Dask workers must see the output directory (a shared file system). The arrays are identical whatever
the engine and the worker count.

Seeds: the scene of a sequence is ``make_scene(scene, seed=sequence_seed, **params)``; the simulation
and labeling seed is derived from it, ``SeedSequence(sequence_seed).spawn(1)[0]``.

Sensor: a sequence's ``sensor:`` and ``platform:`` (:mod:`simulator.profiles`) replace the scene's
``sensor:`` block before it is simulated, so the frames, the labels (the odometry and the ambiguity
window), the ``sensor`` column of ``/sequences`` and the rig in ``/sensors`` all come from it.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
import yaml

from scenes.errors import DatasetError, SlamfdError, SpecError
from scenes.yamlio import scene_to_dict

from .dataset import (
    BEAM_COLUMNS,
    DEFAULT_COMPRESSION,
    MANIFEST,
    DatasetWriter,
    dumps_yaml,
    merge_parts,
    open_dataset,
    write_manifest,
)
from .spec import DatasetSpec, SequenceSpec, load_spec, parse_rule

DEFAULT_SHARD_FRAMES = 250
STATE_FILE = "generation.json"
LOCK_FILE = ".lock"
SHARD_DIR = "shards"
H5_SUFFIXES = (".h5", ".hdf5")


@dataclass(frozen=True)
class Shard:
    """Frames ``start`` .. ``stop - 1`` of sequence ``sequence`` of a spec."""

    sequence: int
    start: int
    stop: int

    @property
    def frames(self) -> int:
        return self.stop - self.start

    @property
    def file(self) -> str:
        return f"{SHARD_DIR}/s{self.sequence:05d}-{self.start:08d}-{self.stop:08d}.h5"


def plan_shards(spec: DatasetSpec, shard_frames: int = DEFAULT_SHARD_FRAMES) -> list[Shard]:
    """Cut every sequence of ``spec`` into shards of at most ``shard_frames`` frames, in dataset order."""
    if shard_frames < 1:
        raise ValueError(f"shard_frames must be >= 1, but was {shard_frames}")
    shards = []
    for i, seq in enumerate(spec.sequences):
        n = -(-seq.frames // shard_frames)
        bounds = np.linspace(0, seq.frames, n + 1).round().astype(int)  # near-equal shards
        shards += [Shard(i, int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    return shards


def sim_seed(sequence_seed: int) -> int:
    """The simulation and labeling seed of a sequence, derived from its seed."""
    return int(np.random.SeedSequence(int(sequence_seed)).spawn(1)[0].generate_state(1)[0])


# ------------------------------------------------------------------------------------------------ shard


@dataclass(frozen=True)
class ShardJob:
    """Everything a worker needs to make one shard (picklable)."""

    shard: Shard
    seq: SequenceSpec
    directory: str
    attrs: dict
    rule: dict
    rule_source: str
    labeler: Callable | None = None
    scene_maker: Callable | None = None
    compression: str | None = DEFAULT_COMPRESSION


@dataclass
class ShardResult:
    """What a worker reports back: the shard, its size and where its time went (seconds)."""

    shard: Shard
    frames: int
    beams: int
    seconds: dict = field(default_factory=dict)


@lru_cache(maxsize=8)
def _scene_cached(maker: Callable, scene: str, seed: int, params_yaml: str, sensor_yaml: str = ""):
    made = maker(scene, seed=seed, **yaml.safe_load(params_yaml))
    if not sensor_yaml:
        return made
    block = yaml.safe_load(sensor_yaml)
    seq = SequenceSpec(scene=scene, frames=1, seed=seed, sensor=block["sensor"], platform=block["platform"])
    return replace(made, sensor=seq.sensor_block(made.sensor, made.source or scene))


def _sensor_yaml(seq: SequenceSpec) -> str:
    """The sequence's ``sensor``/``platform`` values as a cache key; empty when it has neither."""
    if seq.sensor is None and seq.platform is None:
        return ""
    return dumps_yaml({"sensor": seq.sensor, "platform": seq.platform})


@lru_cache(maxsize=8)
def _rule_cached(rule_yaml: str, source: str):
    return parse_rule(yaml.safe_load(rule_yaml) or {}, source)


def _default_labeler():
    from simulator.labels import labeled_frames

    return labeled_frames


def _default_scene_maker():
    try:
        from scenes import make_scene
    except ImportError:  # a scenes package that does not re-export it
        from scenes.registry import make_scene
    return make_scene


def _frame_family(scene, t: float) -> tuple[str, int]:
    """The scene family of the frame at time ``t`` (a circuit's section family) and its Figure 1 label."""
    try:
        from scenes.registry import section_at, semantic_label
    except ImportError:  # a scene package without the registry: the scene's own family, no label
        return str(scene.family or scene.name or ""), 0
    return str(section_at(scene, t) or scene.name or ""), int(semantic_label(scene, t))


def family_params(seq: SequenceSpec) -> dict:
    """The ``make_scene`` parameters of a sequence: its ``params``, plus ``frames`` when the family takes
    it (a family's route is as long as its frame count) and the spec does not set it."""
    params = dict(seq.params)
    if "frames" in params:
        return params
    try:
        from scenes.registry import FAMILIES
    except ImportError:
        return params
    family = FAMILIES.get(seq.scene)
    if family is not None and "frames" in {p.name for p in family.spec.params}:
        params["frames"] = seq.frames
    return params


def run_shard(job: ShardJob) -> ShardResult:
    """Simulate, label and write one shard; the file appears only when it is complete."""
    t0 = time.perf_counter()
    maker = job.scene_maker or _default_scene_maker()
    labeler = job.labeler or _default_labeler()
    seq, shard = job.seq, job.shard
    scene = _scene_cached(maker, seq.scene, seq.seed, dumps_yaml(family_params(seq)), _sensor_yaml(seq))
    rule = _rule_cached(dumps_yaml(job.rule), job.rule_source)
    t1 = time.perf_counter()
    cols: dict[str, list] = {c: [] for c in ("t", "index", "pose", "odom", "label", "crb_sigma_xy",
                                             "crb_sigma_yaw", "ambiguity", "match_error", "family",
                                             "semantic")}
    beams: dict[str, list] = {c: [] for c in BEAM_COLUMNS}
    counts = []
    profile: dict = {}
    extra = {"profile": profile} if _accepts_profile(labeler) else {}
    frames_iter = labeler(scene, sim_seed(seq.seed), shard.start, shard.stop, rule=rule, **extra)
    for j, (frame, sig) in enumerate(frames_iter):
        k = shard.start + j
        if int(getattr(frame, "index", k)) != k:
            raise SlamfdError(f"labeler gave frame {frame.index} where frame {k} of sequence "
                              f"{shard.sequence} ({seq.scene}) was expected")
        n = len(frame.xy)
        counts.append(n)
        cols["t"].append(frame.t)
        cols["index"].append(getattr(frame, "index", k))
        cols["pose"].append(frame.pose)
        cols["odom"].append(frame.odom)
        cols["label"].append(sig["label"])
        for s in ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error"):
            cols[s].append(sig[s])
        family, semantic = _frame_family(scene, float(frame.t))
        cols["family"].append(family.encode()[:32])
        cols["semantic"].append(semantic)
        for c in BEAM_COLUMNS:
            value = getattr(frame, c, None)
            if value is None:  # a simulator without normals/incidence: NaN, never a silent zero
                value = np.full((n, 2) if c == "normal" else n, np.nan)
            beams[c].append(value)
    if len(counts) != shard.frames:
        raise SlamfdError(f"labeler gave {len(counts)} frames for frames {shard.start}..{shard.stop - 1} "
                          f"of sequence {shard.sequence} ({seq.scene}), expected {shard.frames}")
    t2 = time.perf_counter()
    frames = {c: np.asarray(v) for c, v in cols.items()}
    frames["sequence"] = np.full(len(counts), shard.sequence, np.int32)
    flat = {c: np.concatenate(v) if v else np.zeros(0) for c, v in beams.items()}
    row = {"name": seq.name or scene.name, "family": scene.family or "", "split": seq.split,
           "scene": seq.scene, "seed": seq.seed, "frames": seq.frames, "params": dumps_yaml(scene.params),
           "sensor": dumps_yaml(dict(scene.sensor or {})),
           # a scene file can move or change: keep the scene itself (a family rebuilds from seed + params)
           "scene_yaml": dumps_yaml(scene_to_dict(scene)) if _is_scene_file(seq.scene) else ""}
    attrs = dict(job.attrs, shard_sequence=shard.sequence, shard_start=shard.start, shard_stop=shard.stop)
    path = Path(job.directory) / shard.file
    with DatasetWriter(path, attrs, [row], _sensors_of(scene), compression=job.compression,
                       size_hint=(len(counts), int(sum(counts)))) as w:
        w.append(frames, flat, np.asarray(counts))
    t3 = time.perf_counter()
    seconds = {"scene": t1 - t0, "label": t2 - t1, "write": t3 - t2}
    seconds.update({k: v for k, v in profile.items() if k != "frames"})
    return ShardResult(shard, len(counts), int(sum(counts)), seconds)


def _is_scene_file(name: str) -> bool:
    return str(name).lower().endswith((".yaml", ".yml"))


def _sensors_of(scene) -> dict:
    """``/sensors`` attributes: mount poses (S, 3) (vehicle frame, m and rad), names and settings YAML."""
    from dataclasses import asdict

    from .rig import Rig
    from .sensor import LuxConfig

    block = dict(getattr(scene, "sensor", {}) or {})
    rig = Rig.from_dict(block, scene.name)
    settings = asdict(LuxConfig.from_dict(block, scene.name))
    if settings["max_speed"] is None:  # no platform prior declared: the settings as they were before it
        del settings["max_speed"]
    return {"mount_poses": rig.mounts, "names": [str(n) for n in rig.names], "settings": dumps_yaml(settings)}


def _accepts_profile(fn: Callable) -> bool:
    import inspect

    try:
        return "profile" in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


# -------------------------------------------------------------------------------------------- engines


def _worker_init(lock_fd: int | None = None) -> None:
    """Set up a forked worker: drop its copy of the lock (so only the parent holds it) and use one thread
    (the workers are the parallelism: no BLAS/OpenMP oversubscription)."""
    if lock_fd is not None:
        try:
            os.close(lock_fd)
        except OSError:
            pass
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - scikit-learn brings it
        return
    threadpool_limits(1)


def _run_local(jobs: list[ShardJob], workers: int, lock_fd: int | None = None) -> Iterator[ShardResult]:
    if workers <= 1:
        for job in jobs:
            yield run_shard(job)
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)) or 1, initializer=_worker_init,
                             initargs=(lock_fd,)) as pool:
        futures = [pool.submit(run_shard, job) for job in jobs]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _run_dask(jobs: list[ShardJob], scheduler) -> Iterator[ShardResult]:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise SlamfdError("--scheduler needs Dask distributed: pip install slamfd[distributed]") from None
    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler) if own else scheduler
    except OSError as err:
        raise SlamfdError(f"cannot reach the Dask scheduler at {scheduler}: {err}") from None
    try:
        futures = client.map(run_shard, jobs, pure=False)
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        if own:
            client.close()


# ------------------------------------------------------------------------------------------- generate


@dataclass
class GenerationReport:
    """What :func:`generate` did.

    Attributes
    ----------
    path : the dataset (file or shard directory).
    frames : total frames in the dataset.
    beams : total returns.
    shards : number of shards of the plan.
    shards_run : shards made by this call (the rest existed already: resume).
    seconds : wall-clock time of this call.
    seconds_by_stage : summed worker time per stage (scene, label, write) of the shards made.
    """

    path: Path
    frames: int
    beams: int
    shards: int
    shards_run: int
    seconds: float
    seconds_by_stage: dict = field(default_factory=dict)

    @property
    def frames_per_second(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else float("inf")


class _Lock:
    def __init__(self, directory: Path, out: Path):
        self.path = directory / LOCK_FILE
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._fd)
            raise DatasetError(f"{out}: another slamfd generate is writing into it (lock {self.path} is "
                               f"held); wait for it to finish or choose another --out") from None
        os.ftruncate(self._fd, 0)
        os.write(self._fd, f"{os.getpid()}\n".encode())

    @property
    def fd(self) -> int:
        return self._fd

    def release(self) -> None:
        fcntl.flock(self._fd, fcntl.LOCK_UN)
        os.close(self._fd)


def _state(spec: DatasetSpec, rule_yaml: str) -> dict:
    return {"spec": spec.to_yaml(), "seed": spec.seed, "label_rule": rule_yaml}


def _check_finished(path: Path, state: dict, resume: bool, out: Path) -> bool:
    """True when ``path`` is a finished dataset made by the same spec (resume: nothing to do)."""
    if not resume:
        raise DatasetError(f"{out}: already exists; remove it, choose another --out, or pass --resume")
    with open_dataset(path) as ds:
        same = ds.attrs.get("spec") == state["spec"] and int(ds.attrs.get("seed", -1)) == state["seed"]
    if not same:
        raise DatasetError(f"{out}: refusing to resume: it was generated from a different spec or seed")
    return True


def generate(spec_or_preset, out, seed: int | None = None, workers: int = 1, scheduler=None,
             resume: bool = False, scale: float = 1.0, progress: bool = True, *,
             labeler: Callable | None = None, scene_maker: Callable | None = None,
             shard_frames: int = DEFAULT_SHARD_FRAMES,
             compression: str | None = DEFAULT_COMPRESSION) -> GenerationReport:
    """Generate a labeled dataset from a spec or preset into ``out``.

    Parameters
    ----------
    spec_or_preset : a spec file path, a preset name, a spec dict or a :class:`DatasetSpec`.
    out : the output: a shard directory, or a ``.h5``/``.hdf5`` file (see the module docstring).
    seed : the dataset seed (overrides the spec's).
    workers : local worker processes (1: in this process).
    scheduler : a Dask scheduler address (or ``Client``); then ``workers`` is ignored.
    resume : complete an interrupted generation of the same spec and seed.
    scale : frame-count factor for the spec (at least one frame per sequence).
    progress : show a progress bar on stderr (only when stderr is a terminal).
    labeler : ``labeler(scene, seed, start, stop, rule=rule)`` yielding ``(frame, signals)``; default
        :func:`simulator.labels.labeled_frames`. Must be picklable for workers > 1 or Dask.
    scene_maker : ``scene_maker(scene, seed=..., **params)``; default :func:`scenes.make_scene`.
    shard_frames : at most this many frames a shard.
    compression : ``"gzip"``, ``"lzf"`` or None.

    Returns
    -------
    GenerationReport

    Raises
    ------
    SpecError
        A bad spec (one line naming the key and value).
    DatasetError
        The output is locked by another generation, exists (without ``resume``), or was started with a
        different spec or seed.
    """
    start_time = time.perf_counter()
    spec = load_spec(spec_or_preset, seed=seed, scale=scale)
    rule_yaml = parse_rule(spec.label_rule, f"{spec.source}: label_rule").to_yaml()  # with defaults
    state = _state(spec, rule_yaml)
    out = Path(out)
    single = out.suffix.lower() in H5_SUFFIXES
    work = out.with_name(out.name + ".parts") if single else out
    if single and out.exists() and not work.exists() and _check_finished(out, state, resume, out):
        return _report(out, plan_shards(spec, shard_frames), 0, start_time, {})
    if work.exists() and not work.is_dir():
        raise DatasetError(f"{work}: exists and is not a directory")
    if int(shard_frames) < 1:
        raise SpecError(f"shard_frames must be >= 1, but was {shard_frames}")
    fresh = not work.exists()
    work.mkdir(parents=True, exist_ok=True)
    try:
        lock = _Lock(work, out)
    except BaseException:
        if fresh:
            shutil.rmtree(work, ignore_errors=True)
        raise
    try:
        state_path = work / STATE_FILE
        if (work / MANIFEST).exists() and not single:
            _check_finished(work, state, resume, out)
            return _report(out, plan_shards(spec, shard_frames), 0, start_time, {})
        if state_path.exists():
            old = json.loads(state_path.read_text())
            if not resume:
                raise DatasetError(f"{out}: holds an unfinished generation; pass --resume to complete it, "
                                   f"or choose another --out")
            shard_frames = int(old.pop("shard_frames", shard_frames))  # the plan of the first run
            if old != state:
                raise DatasetError(f"{out}: refusing to resume: it was started with a different spec, "
                                   f"seed or label rule (seed {old.get('seed')} vs {state['seed']})")
        else:
            foreign = [p.name for p in work.iterdir() if p.name != LOCK_FILE]
            if foreign:
                raise DatasetError(f"{out}: exists and is not a slamfd generation (holds {foreign[0]})")
            tmp = work / f".{STATE_FILE}.tmp"
            tmp.write_text(json.dumps({**state, "shard_frames": shard_frames}, indent=1))
            os.replace(tmp, state_path)
        (work / SHARD_DIR).mkdir(exist_ok=True)
        for stale in (work / SHARD_DIR).glob("*.tmp-*"):  # temp files of killed workers
            stale.unlink()
        shards = plan_shards(spec, shard_frames)
        todo = [s for s in shards if not (work / s.file).exists()]
        attrs = {"seed": spec.seed, "spec": state["spec"], "label_rule": rule_yaml}
        jobs = [ShardJob(s, spec.sequences[s.sequence], str(work), attrs, spec.label_rule,
                         f"{spec.source}: label_rule", labeler, scene_maker, compression) for s in todo]
        stages: dict[str, float] = {}
        bar = _progress_bar(spec.total_frames, sum(s.frames for s in shards) - sum(s.frames for s in todo),
                            progress)
        try:
            if scheduler is not None:
                runner = _run_dask(jobs, scheduler)
            else:
                runner = _run_local(jobs, workers, lock.fd)
            for res in runner:
                for k, v in res.seconds.items():
                    stages[k] = stages.get(k, 0.0) + v
                if bar is not None:
                    bar.update(res.frames)
        finally:
            if bar is not None:
                bar.close()
        _finalize(work, spec, attrs, shards)
        if single:
            for stale in out.parent.glob(f"{out.name}.tmp-*"):  # a merge that was killed
                stale.unlink()
            merge_parts(work, out, compression=compression)
            shutil.rmtree(work)
    except BaseException:
        # a run that failed before writing any shard (a bad scene file, an unreachable scheduler, ...)
        # leaves nothing behind, so the corrected command starts afresh instead of asking for --resume
        if fresh and not _has_shards(work):
            lock.release()
            lock = None
            shutil.rmtree(work, ignore_errors=True)
        raise
    finally:
        if lock is not None:
            lock.release()
    return _report(out, shards, len(todo), start_time, stages)


def _has_shards(work: Path) -> bool:
    """Whether a work directory holds at least one finished shard file."""
    shard_dir = work / SHARD_DIR
    return shard_dir.is_dir() and any(".tmp-" not in p.name for p in shard_dir.iterdir())


def _finalize(work: Path, spec: DatasetSpec, attrs: dict, shards: list[Shard]) -> None:
    """Write ``manifest.json`` from the shard files on disk (so it also covers shards of earlier runs)."""
    import h5py

    parts, rows = [], {}
    for s in shards:
        path = work / s.file
        with h5py.File(path, "r") as f:
            n = f["frames/t"].shape[0]
            nb = f["beams/xy"].shape[0]
            if n != s.frames:
                raise DatasetError(f"{path}: holds {n} frames, expected {s.frames}")
            if s.sequence not in rows:
                g = f["sequences"]
                rows[s.sequence] = {c: _scalar(g[c][0]) for c in g}
        parts.append({"file": s.file, "sequence": s.sequence, "start": s.start, "stop": s.stop,
                      "frames": n, "beams": nb})
    sequences = [rows[i] for i in range(len(spec.sequences))]
    write_manifest(work, attrs, sequences, parts)


def _scalar(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def _report(out: Path, shards: list[Shard], run: int, start_time: float, stages: dict) -> GenerationReport:
    with open_dataset(out) as ds:
        frames, beams = len(ds), ds.n_beams
    return GenerationReport(out, frames, beams, len(shards), run, time.perf_counter() - start_time, stages)


def _progress_bar(total: int, initial: int, enabled: bool):
    if not enabled or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="frame", unit_scale=True, dynamic_ncols=True,
                desc="generate", file=sys.stderr)
