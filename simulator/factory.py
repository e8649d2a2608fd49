"""The dataset factory: sharded, parallel or distributed generation of labeled datasets, with resume.

A spec's sequences are cut into shards (sequence, frame range). Each shard is simulated and labeled on
its own (frame k of a sequence depends only on the sequence seed and k, so a shard needs nothing from
another one), and written atomically to ``shards/`` of the work directory: into a temporary file that is
renamed when complete. A kill -9 therefore loses at most the shards in flight, and ``resume=True`` runs
exactly the shards whose file is missing, so no frame is lost or repeated.

Output (the finalization choice):
- ``out`` without an HDF5 suffix is a **shard directory**: ``shards/*.h5``, ``generation.json`` (the
  spec and seed it was started with), ``.lock`` and, once every shard is done, ``manifest.json``, which
  makes it a dataset that :func:`slamfd.core.dataset.open_dataset` opens as one.
- ``out`` ending in ``.h5`` or ``.hdf5`` is generated in the shard directory ``<out>.parts`` and
  merged, one shard at a time and in plan order as the shards arrive (while the rest are made), into
  ``<out>.tmp-<pid>``, renamed to ``out`` when complete; the parts are removed afterwards. A resumed run
  merges the same way, so it writes the bytes of an uninterrupted one.

A second generation into the same output is refused while the first holds the lock (``fcntl.flock``
on ``.lock``). Shards run in this process for ``workers=1``, on a local process pool for more, or on a
Dask distributed cluster when ``scheduler`` (an address, or a ``dask.distributed.Client``) is given;
Dask workers must see the output directory (a shared file system). The arrays are identical whatever
the engine and the worker count.

Faults (see ``tests/simulator/test_faults.py`` and ``benchmarks/faults.py``):

- the pool's workers die with this process, even by kill -9 (``PR_SET_PDEATHSIG`` and a watchdog);
- Ctrl-C, SIGTERM and SIGHUP stop the pool at once (workers killed, their shards in flight dropped) and
  raise :class:`GenerationInterrupted`, whose one line gives the ``--resume`` command;
- a worker that dies, a full disk or a file-size limit is one :class:`~slamfd.core.errors.DatasetError` line;
  the shards are built in memory and written in one piece, so a full disk never fails inside HDF5;
- ``--resume`` refuses a generation of another spec, seed, label rule or
  :data:`~slamfd.core.dataset.DATASET_REVISION`.

Seeds: the scene of a sequence is ``make_scene(scene, seed=sequence_seed, **params)``; the simulation
and labeling seed is derived from it, ``SeedSequence(sequence_seed).spawn(1)[0]``, or, with a spec's
``noise_seed`` n (``--noise-seed``), from it and n (:func:`sim_seed`): the same world with another noise.

Sensor: a sequence's ``sensor:`` and ``platform:`` (:mod:`scenes.profiles`) replace the scene's
``sensor:`` block before it is simulated, so the frames, the labels (the odometry and the ambiguity
window), the ``sensor`` column of ``/sequences`` and the rig in ``/sensors`` all come from it.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

from scenes.yamlio import scene_to_dict
from slamfd.core import yamlload
from slamfd.core.dataset import (
    ABERRANCE_PREFIX,
    BEAM_COLUMNS,
    DATASET_REVISION,
    DEFAULT_COMPRESSION,
    MANIFEST,
    PRIOR_SIGNALS,
    DatasetWriter,
    dataset_revision,
    dumps_yaml,
    open_dataset,
    signals_of,
    write_manifest,
)
from slamfd.core.errors import DatasetError, InputError, SceneError, SlamfdError, SpecError
from slamfd.core.progress import progress_bar

from .spec import DatasetSpec, SequenceSpec, load_spec, parse_rule

DEFAULT_SHARD_FRAMES = 250
STATE_FILE = "generation.json"
#: ``shard_plan`` of a generation state whose shards hold whole backend blocks (:func:`plan_shards`).
SHARD_PLAN = "blocks"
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
        """Number of frames of the shard."""
        return self.stop - self.start

    @property
    def file(self) -> str:
        """The shard's file, relative to the output's parts folder."""
        return f"{SHARD_DIR}/s{self.sequence:05d}-{self.start:08d}-{self.stop:08d}.h5"


def plan_shards(
    spec: DatasetSpec, shard_frames: int = DEFAULT_SHARD_FRAMES, blocks: bool = True
) -> list[Shard]:
    """Cut every sequence of ``spec`` into shards of at most ``shard_frames`` frames, in dataset order.

    With ``shard_frames`` >= :data:`simulator.aberrance.BLOCK` a shard holds whole backend blocks (frames
    ``b * BLOCK`` .. ``(b + 1) * BLOCK - 1``, the last block of a sequence what is left), as near-equal
    in blocks as they fit: a shard that started inside a block would run the backends again over the
    block's frames before it. Smaller shards, and every shard with ``blocks`` False (the plan of a
    generation started before the block plan, which its ``--resume`` keeps), are near-equal in frames.
    The plan changes no array (a frame's signals do not depend on where its shard starts)."""
    from .aberrance import BLOCK

    if shard_frames < 1:
        raise InputError(f"shard_frames must be >= 1, but was {shard_frames}")
    shards = []
    for i, seq in enumerate(spec.sequences):
        if blocks and shard_frames >= BLOCK:
            nb = -(-seq.frames // BLOCK)
            n = -(-nb // (shard_frames // BLOCK))
            bounds = np.minimum(np.linspace(0, nb, n + 1).round().astype(int) * BLOCK, seq.frames)
        else:
            n = -(-seq.frames // shard_frames)
            bounds = np.linspace(0, seq.frames, n + 1).round().astype(int)  # near-equal shards
        shards += [Shard(i, int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    return shards


def sim_seed(sequence_seed: int, noise_seed: int | None = None) -> int:
    """The simulation and labeling seed of a sequence, derived from its seed (and its noise seed).

    The world (scene, route, traffic) comes from ``sequence_seed`` alone; this seed draws the noise: the
    sensor noise and dropouts and the odometry noise of every frame (the pre-roll too). ``noise_seed``
    None: ``SeedSequence(sequence_seed).spawn(1)[0]`` (every dataset made before noise seeds existed);
    an integer n: ``SeedSequence([that seed, n])``, an independent draw over the same world.
    """
    base = int(np.random.SeedSequence(int(sequence_seed)).spawn(1)[0].generate_state(1)[0])
    if noise_seed is None:
        return base
    return int(np.random.SeedSequence([base, int(noise_seed)]).generate_state(1)[0])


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
    signals: tuple = ()


#: The optional signal groups of a generation (``signals=``, ``--signals``): ``prior`` (the odometry-prior
#: reading, :mod:`simulator.prior`) and one per registered SLAM backend (its aberrance,
#: :mod:`simulator.aberrance`). The geometry signals are always computed.
def optional_signals() -> tuple[str, ...]:
    """Names of the optional label signals: the prior and every installed SLAM backend."""
    from .aberrance import backend_names

    return ("prior", *backend_names())


def check_signals(signals) -> tuple[str, ...]:
    """The optional signal groups ``signals`` asks for, in :func:`optional_signals` order; None: all of
    them. ``geometry`` is accepted and implied; ``backends`` means every backend.

    Raises
    ------
    SpecError
        For an unknown name (with the valid ones).
    """
    valid = optional_signals()
    if signals is None:
        return valid
    if isinstance(signals, str):
        signals = [s for s in signals.split(",") if s.strip()]
    names = {str(s).strip() for s in signals}
    if "all" in names:
        return valid
    if "backends" in names:
        names = (names - {"backends"}) | set(valid[1:])
    unknown = sorted(names - set(valid) - {"geometry"})
    if unknown:
        raise SpecError(
            f"signals: unknown signal group {unknown[0]!r} "
            f"(valid: geometry, {', '.join(valid)}, backends, all)"
        )
    return tuple(v for v in valid if v in names)


def stored_signals(ds) -> tuple[str, ...]:
    """The optional signal groups (:func:`optional_signals` names) an open dataset ``ds`` holds: ``prior``
    when it has every :data:`slamfd.core.dataset.PRIOR_SIGNALS` column, a backend's name when it has that
    backend's ``aberrance_<backend>`` column."""
    from slamfd.core.dataset import ABERRANCE_PREFIX, PRIOR_SIGNALS

    columns = set(ds.frames.columns)
    held = {"prior"} if set(PRIOR_SIGNALS) <= columns else set()
    held |= {c[len(ABERRANCE_PREFIX) :] for c in columns if c.startswith(ABERRANCE_PREFIX)}
    return tuple(g for g in optional_signals() if g in held)


@dataclass
class ShardResult:
    """What a worker reports back: the shard, its size and where its time went (seconds)."""

    shard: Shard
    frames: int
    beams: int
    seconds: dict = field(default_factory=dict)


@lru_cache(maxsize=8)
def _scene_cached(maker: Callable, scene: str, seed: int, params_yaml: str, sensor_yaml: str = ""):
    made = maker(scene, seed=seed, **yamlload.load(params_yaml))
    if not sensor_yaml:
        return made
    block = yamlload.load(sensor_yaml)
    seq = SequenceSpec(scene=scene, frames=1, seed=seed, sensor=block["sensor"], platform=block["platform"])
    return replace(made, sensor=seq.sensor_block(made.sensor, made.source or scene))


def _sensor_yaml(seq: SequenceSpec) -> str:
    """The sequence's ``sensor``/``platform`` values as a cache key; empty when it has neither."""
    if seq.sensor is None and seq.platform is None:
        return ""
    return dumps_yaml({"sensor": seq.sensor, "platform": seq.platform})


@lru_cache(maxsize=8)
def _rule_cached(rule_yaml: str, source: str):
    return parse_rule(yamlload.load(rule_yaml) or {}, source)


def _default_labeler():
    from simulator.labels import labeled_frames

    return labeled_frames


def _default_scene_maker():
    from scenes import make_scene

    return make_scene


def _frame_family(scene, t: float) -> tuple[str, int]:
    """The scene family of the frame at time ``t`` (a circuit's section family) and its Figure 1 label."""
    from scenes.registry import section_at, semantic_label

    return str(section_at(scene, t) or scene.name or ""), int(semantic_label(scene, t))


def family_params(seq: SequenceSpec) -> dict:
    """The ``make_scene`` parameters of a sequence: its ``params``, plus ``frames`` when the family takes
    it (a family's route is as long as its frame count) and the spec does not set it."""
    params = dict(seq.params)
    if "frames" in params:
        return params
    from scenes.registry import FAMILIES

    family = FAMILIES.get(seq.scene)
    if family is not None and "frames" in {p.name for p in family.spec.params}:
        params["frames"] = seq.frames
    return params


def sequence_scene(seq: SequenceSpec, scene_maker: Callable | None = None):
    """The scene sequence ``seq`` is simulated in, exactly as :func:`run_shard` makes it (its family's
    ``make_scene`` with the sequence seed and :func:`family_params`, its ``sensor``/``platform`` applied):
    with ``Simulator(scene).frames(sim_seed(seq.seed, seq.noise_seed))`` it gives a dataset's frames."""
    maker = scene_maker or _default_scene_maker()
    return _scene_cached(maker, seq.scene, seq.seed, dumps_yaml(family_params(seq)), _sensor_yaml(seq))


def run_shard(job: ShardJob) -> ShardResult:
    """Simulate, label and write one shard; the file appears only when it is complete."""
    t0 = time.perf_counter()
    maker = job.scene_maker or _default_scene_maker()
    labeler = job.labeler or _default_labeler()
    seq, shard = job.seq, job.shard
    scene = _scene_cached(maker, seq.scene, seq.seed, dumps_yaml(family_params(seq)), _sensor_yaml(seq))
    rule = _rule_cached(dumps_yaml(job.rule), job.rule_source)
    t1 = time.perf_counter()
    cols: dict[str, list] = {
        c: []
        for c in (
            "t",
            "index",
            "pose",
            "odom",
            "label",
            "crb_sigma_xy",
            "crb_sigma_yaw",
            "ambiguity",
            "match_error",
            "family",
            "semantic",
        )
    }
    beams: dict[str, list] = {c: [] for c in BEAM_COLUMNS}
    counts = []
    profile: dict = {}
    extra = {"profile": profile} if _accepts_profile(labeler) else {}
    # a labeler that cannot give the prior signals (one that takes no ``prior``) stores none
    prior = "prior" in job.signals and _accepts(labeler, "prior")
    if prior:
        extra["prior"] = True
    backends = [b for b in job.signals if b != "prior"]
    prior_cols: dict[str, list] = {}
    label_rule = rule if rule.reading == "geometry" else replace(rule, reading="geometry")
    noise = sim_seed(seq.seed, seq.noise_seed)
    from .aberrance import ShardAberrance
    from .labels import simulator_of

    # the backends' runs, fed each frame as it is made (nothing to do without backends); they share the
    # labeler's simulator (its ray-caster tables are built once)
    aberrance = ShardAberrance(lambda: simulator_of(scene), noise, shard.start, shard.stop, backends, profile)
    frames_iter = labeler(scene, noise, shard.start, shard.stop, rule=label_rule, **extra)
    for j, (frame, sig) in enumerate(frames_iter):
        _check_stop()  # a stop signal swallowed by a finalizer (in this process: workers=1)
        k = shard.start + j
        if int(getattr(frame, "index", k)) != k:
            raise SlamfdError(
                f"labeler gave frame {frame.index} where frame {k} of sequence "
                f"{shard.sequence} ({seq.scene}) was expected"
            )
        n = len(frame.xy)
        counts.append(n)
        cols["t"].append(frame.t)
        cols["index"].append(getattr(frame, "index", k))
        cols["pose"].append(frame.pose)
        cols["odom"].append(frame.odom)
        cols["label"].append(sig["label"])
        for s in ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error"):
            cols[s].append(sig[s])
        if prior:
            for s in PRIOR_SIGNALS:
                prior_cols.setdefault(s, []).append(sig.get(s, np.nan))
        aberrance.add(k, frame.xy, frame.odom, frame.pose)
        family, semantic = _frame_family(scene, float(frame.t))
        cols["family"].append(family.encode()[:32])
        cols["semantic"].append(semantic)
        for c in BEAM_COLUMNS:
            value = getattr(frame, c, None)
            if value is None:  # a simulator without normals/incidence: NaN, never a silent zero
                value = np.full((n, 2) if c == "normal" else n, np.nan)
            beams[c].append(value)
    if len(counts) != shard.frames:
        raise SlamfdError(
            f"labeler gave {len(counts)} frames for frames {shard.start}..{shard.stop - 1} "
            f"of sequence {shard.sequence} ({seq.scene}), expected {shard.frames}"
        )
    frames = {c: np.asarray(v) for c, v in cols.items()}
    for c, v in prior_cols.items():
        frames[c] = np.asarray(v, dtype=np.float64)
    for name, v in aberrance.columns().items():
        frames[ABERRANCE_PREFIX + name] = v
    if rule.reading != "geometry":  # a reading the labeler does not see (a backend's aberrance)
        sig = signals_of(frames)
        sig.update({c: frames[c] for c in PRIOR_SIGNALS if c in frames})
        sig.update({"aberrance/" + b: frames[ABERRANCE_PREFIX + b] for b in backends})
        frames["label"] = np.asarray(rule.apply(sig), dtype=np.int8).reshape(len(counts))
    t2 = time.perf_counter()
    frames["sequence"] = np.full(len(counts), shard.sequence, np.int32)
    flat = {c: np.concatenate(v) if v else np.zeros(0) for c, v in beams.items()}
    row = {
        "name": seq.name or scene.name,
        "family": scene.family or scene.name or "",
        "split": seq.split,
        "scene": seq.scene,
        "seed": seq.seed,
        "frames": seq.frames,
        "params": dumps_yaml(scene.params),
        "sensor": dumps_yaml(dict(scene.sensor or {})),
        # a scene file can move or change: keep the scene itself (a family rebuilds from seed + params)
        "scene_yaml": dumps_yaml(scene_to_dict(scene)) if _is_scene_file(seq.scene) else "",
    }
    attrs = dict(job.attrs, shard_sequence=shard.sequence, shard_start=shard.start, shard_stop=shard.stop)
    path = Path(job.directory) / shard.file
    with DatasetWriter(
        path,
        attrs,
        [row],
        _sensors_of(scene),
        compression=job.compression,
        size_hint=(len(counts), int(sum(counts))),
        memory=True,
    ) as w:
        w.append(frames, flat, np.asarray(counts))
    t3 = time.perf_counter()
    seconds = {"scene": t1 - t0, "label": t2 - t1, "write": t3 - t2}
    seconds.update({k: v for k, v in profile.items() if k != "frames"})
    return ShardResult(shard, len(counts), int(sum(counts)), seconds)


def _is_scene_file(name: str) -> bool:
    return str(name).lower().endswith((".yaml", ".yml"))


#: The odometry model's terms added after the first datasets, at their "off" values (kept out of
#: ``/sensors`` settings when off, so the settings of a plain sequence are what they were).
_PLAIN_ODOMETRY = {
    "odom_turn_noise": 0.0,
    "odom_scale": 0.0,
    "odom_slip": 0.0,
    "odom_tail": 0.0,
    "odom_tail_scale": 8.0,
}


def _sensors_of(scene) -> dict:
    """``/sensors`` attributes: mount poses (S, 3) (vehicle frame, m and rad), names and settings YAML."""
    from dataclasses import asdict

    from scenes.rig import Rig
    from scenes.sensor import LuxConfig

    block = dict(getattr(scene, "sensor", {}) or {})
    rig = Rig.from_dict(block, scene.name)
    settings = asdict(LuxConfig.from_dict(block, scene.name))
    if settings["max_speed"] is None:  # no platform prior declared: the settings as they were before it
        del settings["max_speed"]
    for key, plain in _PLAIN_ODOMETRY.items():  # the odometry model's later terms, when off: likewise
        if settings.get(key) == plain:
            del settings[key]
    return {"mount_poses": rig.mounts, "names": [str(n) for n in rig.names], "settings": dumps_yaml(settings)}


def _accepts_profile(fn: Callable) -> bool:
    return _accepts(fn, "profile")


def _accepts(fn: Callable, name: str) -> bool:
    """Whether ``fn`` takes a keyword ``name``."""
    import inspect

    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


# -------------------------------------------------------------------------------------------- engines


def _worker_init(lock_fd: int | None = None, parent: int | None = None) -> None:
    """Set up a forked worker: tie its life to the parent's, leave Ctrl-C to the parent, drop its copy of
    the lock (so only the parent holds it) and use one thread (the workers are the parallelism: no
    BLAS/OpenMP oversubscription)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a terminal's Ctrl-C reaches the whole group: the
    for sig in _STOP_SIGNALS:  # parent stops the pool; SIGTERM kills a worker
        signal.signal(sig, signal.SIG_DFL)
    if parent is not None:
        _die_with_parent(parent)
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


#: prctl(2) option: the signal this process gets when its parent dies (Linux).
PR_SET_PDEATHSIG = 1
#: Seconds between a worker's checks that its parent is alive (where no parent-death signal exists).
WATCH_PERIOD = 1.0


def _die_with_parent(parent: int) -> None:
    """End this worker when process ``parent`` dies, even by kill -9.

    A worker forked by the pool holds copies of the pool's pipes, so the parent's death never reaches it
    as an end of file: it would wait on its task pipe forever. On Linux the kernel sends it SIGKILL when
    the parent dies (``PR_SET_PDEATHSIG``); everywhere a daemon thread also checks ``getppid`` every
    :data:`WATCH_PERIOD` seconds. A shard in flight leaves only its temporary file, removed by
    ``--resume``.
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - a libc without prctl: the watchdog alone
            pass
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(WATCH_PERIOD)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="slamfd-parent-watch", daemon=True).start()


def _prewarm(job: ShardJob) -> None:
    """Label the first frame of ``job`` in this process before the pool forks, so that the workers
    inherit the numba kernels loaded (or, on a first run, compiled) once, instead of each loading or
    compiling its own copy (measured: 0.44 s of CPU a worker with the cache warm)."""
    maker = job.scene_maker or _default_scene_maker()
    labeler = job.labeler or _default_labeler()
    seq, shard = job.seq, job.shard
    scene = _scene_cached(maker, seq.scene, seq.seed, dumps_yaml(family_params(seq)), _sensor_yaml(seq))
    rule = _rule_cached(dumps_yaml(job.rule), job.rule_source)
    for _ in labeler(scene, sim_seed(seq.seed, seq.noise_seed), shard.start, shard.start + 1, rule=rule):
        pass
    # the backends import their packages when first made (kiss-icp brings pydantic: 0.27 s a process):
    # made here once, the workers inherit them
    from slam import BACKENDS

    for name in job.signals:
        if name in BACKENDS:
            BACKENDS[name](BACKENDS[name].config_type())


def _stop_pool(pool, futures) -> None:
    """Stop a process pool now: kill the workers (their shards in flight leave only temporary files) and
    wait for them, so no process outlives the call. The pool then fails every pending future (cancelling
    them first would make Python 3.11's pool thread trip over the cancelled ones)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        try:
            proc.kill()
        except (OSError, ValueError):  # already gone or closed
            pass
    for proc in procs:
        try:
            proc.join(timeout=10)
        except (OSError, ValueError, AssertionError):
            pass
    pool.shutdown(wait=True, cancel_futures=True)


def _run_local(jobs: list[ShardJob], workers: int, lock_fd: int | None = None) -> Iterator[ShardResult]:
    if workers <= 1:
        for job in jobs:
            yield run_shard(job)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # fork: the workers start at once with the parent's imports and numba kernels loaded
    ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
    if ctx is not None and jobs:
        _prewarm(jobs[0])
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(jobs)) or 1,
        mp_context=ctx,
        initializer=_worker_init,
        initargs=(lock_fd, os.getpid()),
    )
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    futures: list = []
    try:
        futures = [pool.submit(run_shard, job) for job in jobs]
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            _check_stop()
            for fut in sorted(done, key=futures.index):
                try:
                    result = fut.result()
                except BrokenProcessPool:
                    raise WorkerLost("a worker process died (killed by a signal, or out of memory)") from None
                yield result
    except BaseException:  # a failed shard, a lost worker, Ctrl-C, SIGTERM, or the generator closed early
        _stop_pool(pool, futures)
        raise
    pool.shutdown(wait=True)


class WorkerLost(SlamfdError):
    """A worker process of the local pool died without reporting (kill -9, the out-of-memory killer)."""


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
    seconds_by_stage : summed worker time per stage (scene, label, write and the labeler's own stages)
        of the shards made, and ``merge``: the parent's wall time from the last shard to the finished
        dataset (manifest, and for a ``.h5`` output the merge into one file).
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
        """Frames generated per second of wall time."""
        return self.frames / self.seconds if self.seconds > 0 else float("inf")


class _Lock:
    def __init__(self, directory: Path, out: Path):
        self.path = directory / LOCK_FILE
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._fd)
            raise DatasetError(
                f"{out}: another slamfd generate is writing into it (lock {self.path} is "
                f"held); wait for it to finish or choose another --out"
            ) from None
        os.ftruncate(self._fd, 0)
        os.write(self._fd, f"{os.getpid()}\n".encode())

    @property
    def fd(self) -> int:
        return self._fd

    def release(self) -> None:
        fcntl.flock(self._fd, fcntl.LOCK_UN)
        os.close(self._fd)


def _state(spec: DatasetSpec, rule_yaml: str, signals: tuple = ()) -> dict:
    return {
        "spec": spec.to_yaml(),
        "seed": spec.seed,
        "label_rule": rule_yaml,
        "signals": list(signals),
        "revision": DATASET_REVISION,
    }


def _check_finished(path: Path, state: dict, resume: bool, out: Path) -> bool:
    """True when ``path`` is a finished dataset made by the same spec (resume: nothing to do)."""
    if not resume:
        raise DatasetError(f"{out}: already exists; remove it, choose another --out, or pass --resume")
    with open_dataset(path) as ds:
        same = ds.attrs.get("spec") == state["spec"] and int(ds.attrs.get("seed", -1)) == state["seed"]
        revision = dataset_revision(ds.attrs)
    if not same:
        raise DatasetError(f"{out}: refusing to resume: it was generated from a different spec or seed")
    _check_revision(revision, out)
    return True


def _check_revision(revision: int, out: Path) -> None:
    if revision != DATASET_REVISION:
        raise DatasetError(
            f"{out}: refusing to resume: it was made by dataset revision {revision}, and this "
            f"slamfd makes revision {DATASET_REVISION} (the same spec and seed give other "
            f"arrays); remove it and generate again, or choose another --out"
        )


class GenerationInterrupted(SlamfdError):
    """A generation stopped by Ctrl-C, SIGTERM or SIGHUP; the message says what is kept and how to resume.

    Attributes
    ----------
    signum : the signal number (``signal.SIGINT`` for Ctrl-C).
    """

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = int(signum)

    def __reduce__(self):
        return type(self), (str(self), self.signum)


class _Signalled(BaseException):
    """Raised in the main thread by the SIGTERM/SIGHUP handler, like KeyboardInterrupt for SIGINT."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


#: Signals that stop a generation cleanly (besides SIGINT, which Python turns into KeyboardInterrupt).
_STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


#: The stop signal received by the running generation (None: none), see :class:`_stop_signals`.
_RECEIVED: int | None = None


class _stop_signals:
    """While active (in the main thread): SIGINT raises KeyboardInterrupt and SIGTERM and SIGHUP raise
    :class:`_Signalled`, and SIGXFSZ is ignored, so a file-size limit gives a write error (reported,
    resumable) instead of killing us.

    A signal's exception can land in a finalizer or a weakref callback, where Python swallows it ("Exception
    ignored in ..."): so the signal is also remembered, the swallowed exception is not printed, and
    :func:`_check_stop` raises it again at the next safe point (each frame, each finished shard, and every
    half second while the pool works)."""

    def __enter__(self):
        global _RECEIVED
        _RECEIVED = None
        self._old = {}
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGINT, *_STOP_SIGNALS):
            self._old[sig] = signal.signal(sig, self._raise)
        if hasattr(signal, "SIGXFSZ"):
            self._old[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        self._hook = sys.unraisablehook
        sys.unraisablehook = self._unraisable
        return self

    @staticmethod
    def _raise(signum, frame):
        global _RECEIVED
        _RECEIVED = signum
        raise KeyboardInterrupt if signum == signal.SIGINT else _Signalled(signum)

    def _unraisable(self, info) -> None:
        if _RECEIVED is not None and isinstance(info.exc_value, (KeyboardInterrupt, _Signalled)):
            return  # raised again by _check_stop
        self._hook(info)

    def __exit__(self, *exc):
        global _RECEIVED
        _RECEIVED = None
        for sig, handler in self._old.items():
            signal.signal(sig, handler)
        if self._old:
            sys.unraisablehook = self._hook


def _check_stop() -> None:
    """Raise the stop signal received (if any): KeyboardInterrupt for SIGINT, else :class:`_Signalled`."""
    if _RECEIVED is not None:
        raise KeyboardInterrupt if _RECEIVED == signal.SIGINT else _Signalled(_RECEIVED)


def _out_of_space(err: OSError) -> bool:
    """Whether ``err`` (an OSError, or h5py's wrapping of one) means a full disk or a file-size limit."""
    if getattr(err, "errno", None) in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):
        return True
    text = str(err)
    return any(f"errno = {e}," in text for e in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)) or any(
        m in text for m in ("No space left", "File too large", "Disk quota exceeded")
    )


def _resume_command(spec_or_preset, out, seed, scale, noise_seed=None) -> str:
    spec = str(spec_or_preset) if isinstance(spec_or_preset, (str, os.PathLike)) else "SPEC"
    cmd = f"slamfd generate {spec} --out {out}"
    if seed is not None:
        cmd += f" --seed {seed}"
    if noise_seed is not None:
        cmd += f" --noise-seed {noise_seed}"
    if scale != 1.0:
        cmd += f" --scale {scale:g}"
    return cmd + " --resume"


def generate(
    spec_or_preset,
    out,
    seed: int | None = None,
    workers: int = 1,
    scheduler=None,
    resume: bool = False,
    scale: float = 1.0,
    progress: bool = True,
    *,
    labeler: Callable | None = None,
    scene_maker: Callable | None = None,
    shard_frames: int = DEFAULT_SHARD_FRAMES,
    compression: str | None = DEFAULT_COMPRESSION,
    signals=None,
    noise_seed: int | None = None,
) -> GenerationReport:
    """Generate a labeled dataset from a spec or preset into ``out``.

    Parameters
    ----------
    spec_or_preset : a spec file path, a preset name, a spec dict or a :class:`DatasetSpec`.
    out : the output: a shard directory, or a ``.h5``/``.hdf5`` file (see the module docstring).
    seed : the dataset seed (overrides the spec's).
    workers : local worker processes (1: in this process).
    scheduler : a Dask scheduler address (or ``Client``); then ``workers`` is ignored.
    resume : complete an interrupted generation of the same spec, seed and dataset revision.
    scale : frame-count factor for the spec (at least one frame per sequence).
    progress : show a progress bar on stderr (only when stderr is a terminal, see
        :func:`slamfd.core.progress.progress_bar`).
    labeler : ``labeler(scene, seed, start, stop, rule=rule)`` yielding ``(frame, signals)``; default
        :func:`simulator.labels.labeled_frames`. Must be picklable for workers > 1 or Dask.
    scene_maker : ``scene_maker(scene, seed=..., **params)``; default :func:`scenes.make_scene`.
    shard_frames : at most this many frames a shard.
    compression : ``"gzip"``, ``"lzf"`` or None.
    signals : the optional signal groups to compute besides the geometry ones (:func:`check_signals`):
        ``prior`` and backend names (``kiss-icp``, ``small-gicp``), ``backends`` for all of them, or a
        comma-separated string of them; None (default): all. ``--resume`` needs the same groups.
    noise_seed : the noise draw (overrides the spec's ``noise_seed``): the same worlds (scenes, routes,
        traffic) with independent sensor, dropout and odometry noise (:func:`sim_seed`); None (default):
        the spec's, or none, which gives the bytes of every dataset made before noise seeds existed.
        ``--resume`` needs the same one (it is part of the stored spec).

    Returns
    -------
    GenerationReport

    Raises
    ------
    SpecError
        A bad spec (one line naming the key and value).
    DatasetError
        The output is locked by another generation, exists (without ``resume``), was started with a
        different spec, seed or dataset revision, or the disk is full (the finished shards are kept).
    GenerationInterrupted
        Ctrl-C, SIGTERM or SIGHUP (in the main thread): the pool is stopped (no worker outlives it), the
        shards in flight are dropped, the finished ones kept, and the message gives the command that
        completes the dataset.
    """
    request = _Request(
        spec_or_preset,
        Path(out),
        seed,
        workers,
        scheduler,
        resume,
        scale,
        progress,
        labeler,
        scene_maker,
        shard_frames,
        compression,
        check_signals(signals),
        noise_seed,
    )
    out = request.out
    run = _Run()
    with _stop_signals():
        try:
            return _generate(request, run)
        except (KeyboardInterrupt, _Signalled) as err:
            signum = getattr(err, "signum", signal.SIGINT)
            finished = _finished(out, run)
            if finished is not None:  # the signal came after the dataset was complete
                return finished
            raise GenerationInterrupted(
                _stopped(request, f"interrupted by {signal.Signals(signum).name}", run), signum
            ) from None
        except WorkerLost as err:
            raise DatasetError(_stopped(request, str(err), run)) from None
        except OSError as err:
            if not _out_of_space(err):
                raise
            why = f"no space left to write (disk full or file size limit: {_first_line(err)})"
            raise DatasetError(_stopped(request, why, run)) from None


class _Request(NamedTuple):
    """The arguments of one :func:`generate` call (see there), ``out`` as a Path."""

    spec_or_preset: object
    out: Path
    seed: int | None
    workers: int
    scheduler: object
    resume: bool
    scale: float
    progress: bool
    labeler: Callable | None
    scene_maker: Callable | None
    shard_frames: int
    compression: str | None
    signals: tuple = ()
    noise_seed: int | None = None


@dataclass
class _Run:
    """How far a generation got: filled in by :func:`_generate` as it goes, read by :func:`generate`'s
    handlers to say what a stopped generation kept (:func:`_stopped`, :func:`_finished`).

    Attributes
    ----------
    start : ``time.perf_counter()`` when the generation started.
    work : the shard directory, once it exists.
    plan : every shard of the spec, once planned (None before).
    run : how many of them this call makes.
    stages : summed worker seconds per stage of the shards made so far.
    merge : the merge of a ``.h5`` output, while it runs.
    """

    start: float = field(default_factory=time.perf_counter)
    work: Path | None = None
    plan: list[Shard] | None = None
    run: int = 0
    stages: dict = field(default_factory=dict)
    merge: _Merge | None = None


class _Target(NamedTuple):
    """Where and what a generation writes: the loaded spec, its rule (YAML, with the defaults), the
    state that ``--resume`` compares, whether ``out`` is one ``.h5`` file and the shard directory."""

    spec: DatasetSpec
    rule_yaml: str
    state: dict
    single: bool
    work: Path

    @classmethod
    def of(cls, request: _Request) -> _Target:
        spec = load_spec(
            request.spec_or_preset, seed=request.seed, scale=request.scale, noise_seed=request.noise_seed
        )
        rule_yaml = parse_rule(spec.label_rule, f"{spec.source}: label_rule").to_yaml()  # with defaults
        out = request.out
        single = out.suffix.lower() in H5_SUFFIXES
        work = out.with_name(out.name + ".parts") if single else out
        return cls(spec, rule_yaml, _state(spec, rule_yaml, request.signals), single, work)


def _finished(out: Path, run: _Run) -> GenerationReport | None:
    """The report of a generation whose dataset is complete (a ``.h5`` renamed into place, or a shard
    directory with its manifest) although a stop signal came: its leftover parts are removed. None when
    the dataset is not complete."""
    single = out.suffix.lower() in H5_SUFFIXES
    if run.plan is None or not (out.is_file() if single else (out / MANIFEST).is_file()):
        return None
    work = out.with_name(out.name + ".parts")
    if single and work.is_dir():
        _remove_parts(work, out)
    return _report(out, run.plan, run.run, run.start, run.stages)


def _stopped(request: _Request, why: str, run: _Run) -> str:
    """The one line saying why a generation stopped, what it kept and how to complete it."""
    out = request.out
    if out.suffix.lower() in H5_SUFFIXES and out.is_file():  # renamed into place only when complete
        return f"{out}: {why}; the dataset {out} is complete"
    work = run.work
    if work is None or not Path(work).is_dir():
        return f"{out}: {why}; nothing was kept, run the command again"
    done = _count_shards(Path(work))
    total = "?" if run.plan is None else len(run.plan)
    command = _resume_command(request.spec_or_preset, out, request.seed, request.scale, request.noise_seed)
    if request.signals != optional_signals():
        command = command.replace(" --resume", f" --signals {_groups(request.signals)} --resume")
    return (
        f"{out}: {why}; {done} of {total} shards are finished and kept in {work}; complete the dataset "
        f"with: {command}"
    )


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def _generate(request: _Request, run: _Run) -> GenerationReport:
    """The stages of :func:`generate`: check the output, take the lock, adopt or write the generation
    state, make the missing shards (merging a ``.h5`` output as they arrive) and finish the dataset."""
    run.start = time.perf_counter()
    target = _Target.of(request)
    out, work = request.out, target.work
    if int(request.shard_frames) < 1:
        raise SpecError(f"shard_frames must be >= 1, but was {request.shard_frames}")
    if target.single and out.exists() and _check_finished(out, target.state, request.resume, out):
        if work.is_dir():  # killed after the merge, while removing the parts: finish that
            _remove_parts(work, out)
        return _report(out, plan_shards(target.spec, request.shard_frames), 0, run.start, {})
    if work.exists() and not work.is_dir():
        raise DatasetError(f"{work}: exists and is not a directory")
    fresh = not work.exists()
    work.mkdir(parents=True, exist_ok=True)
    try:
        lock = _Lock(work, out)
    except BaseException:
        if fresh:
            shutil.rmtree(work, ignore_errors=True)
        raise
    run.work = work
    try:
        if (work / MANIFEST).exists() and not target.single:
            _check_finished(work, target.state, request.resume, out)
            return _report(out, plan_shards(target.spec, request.shard_frames), 0, run.start, {})
        shard_frames, blocks = _adopt_state(request, target)
        (work / SHARD_DIR).mkdir(exist_ok=True)
        _remove_temporary(work)
        run.plan = plan_shards(target.spec, shard_frames, blocks)
        _make_shards(request, target, run, lock.fd)
    except BaseException as err:
        if run.merge is not None:
            run.merge.abort()
        # a run that failed before writing any shard (a bad scene file, an unreachable scheduler, ...)
        # leaves nothing behind, so the corrected command starts afresh instead of asking for --resume;
        # so does a fresh run that a scene or spec refused after some shards (a circuit whose sections do
        # not fit the --scale): the same spec fails again on --resume, and a corrected one cannot resume it
        if work.is_dir():
            _remove_temporary(work)
        refused = isinstance(err, (SceneError, SpecError))
        if fresh and (refused or not _has_shards(work)):
            lock.release()
            lock = None
            shutil.rmtree(work, ignore_errors=True)
        raise
    finally:
        if lock is not None:
            lock.release()
    return _report(out, run.plan, run.run, run.start, run.stages)


def _adopt_state(request: _Request, target: _Target) -> tuple[int, bool]:
    """Check the work directory's generation state against this one (``--resume``: same spec, seed, rule
    and revision) or write it when the directory is new; return the shard size of the plan and whether
    its shards hold whole backend blocks (:func:`plan_shards`; a resumed generation keeps the plan of its
    first run: ``shard_plan`` ``blocks`` in its state, near-equal shards in a state without it)."""
    work, out = target.work, request.out
    state, shard_frames = target.state, request.shard_frames
    state_path = work / STATE_FILE
    if state_path.exists():
        try:
            old = json.loads(state_path.read_text())
        except ValueError as err:
            raise DatasetError(
                f"{state_path}: not valid JSON ({err}); remove {work} and generate again"
            ) from None
        if not request.resume:
            raise DatasetError(
                f"{out}: holds an unfinished generation; pass --resume to complete it, "
                f"or choose another --out"
            )
        if not isinstance(old, dict):
            raise DatasetError(f"{state_path}: not a generation state (a JSON object was expected)")
        _check_revision(int(old.pop("revision", 0)), out)
        shard_frames = int(old.pop("shard_frames", shard_frames))  # the plan of the first run
        blocks = old.pop("shard_plan", None) == SHARD_PLAN
        if old != {k: v for k, v in state.items() if k != "revision"}:
            raise DatasetError(
                f"{out}: refusing to resume: it was started with a different spec, "
                f"seed, label rule or signals (seed {old.get('seed')} vs {state['seed']}, signals "
                f"{_groups(old.get('signals', []))} vs {_groups(state['signals'])})"
            )
        return shard_frames, blocks
    foreign = [p.name for p in work.iterdir() if p.name != LOCK_FILE]
    if foreign:
        raise DatasetError(f"{out}: exists and is not a slamfd generation (holds {foreign[0]})")
    tmp = work / f".{STATE_FILE}.tmp"
    tmp.write_text(json.dumps({**state, "shard_frames": shard_frames, "shard_plan": SHARD_PLAN}, indent=1))
    os.replace(tmp, state_path)
    return shard_frames, True


def _groups(signals) -> str:
    return ",".join(["geometry", *signals])


def _make_shards(request: _Request, target: _Target, run: _Run, lock_fd: int) -> None:
    """Make the shards of ``run.plan`` whose file is missing, on the chosen engine, merging a ``.h5``
    output in plan order as they arrive; then write the manifest (and move the merged file into place)."""
    spec, work, shards = target.spec, target.work, run.plan
    todo = [s for s in shards if not (work / s.file).exists()]
    run.run = len(todo)
    attrs = {"seed": spec.seed, "spec": target.state["spec"], "label_rule": target.rule_yaml}
    jobs = [
        ShardJob(
            s,
            spec.sequences[s.sequence],
            str(work),
            attrs,
            spec.label_rule,
            f"{spec.source}: label_rule",
            request.labeler,
            request.scene_maker,
            request.compression,
            request.signals,
        )
        for s in todo
    ]
    # the longest shards first (in plan order among equals): the pool's workers then end together, the
    # shortest shards filling in at the end (the merge still takes them in plan order)
    jobs.sort(key=lambda job: -job.shard.frames)
    stages = run.stages
    bar = progress_bar(
        spec.total_frames,
        "generate",
        request.progress,
        initial=sum(s.frames for s in shards) - sum(s.frames for s in todo),
    )
    if request.scheduler is not None:
        runner = _run_dask(jobs, request.scheduler)
    else:
        runner = _run_local(jobs, request.workers, lock_fd)
    merge = run.merge = _Merge(work, request.out, shards, request.compression) if target.single else None
    try:
        for res in runner:
            _check_stop()
            for k, v in res.seconds.items():
                stages[k] = stages.get(k, 0.0) + v
            if bar is not None:
                bar.update(res.frames)
            if merge is not None:  # merge the shards done so far, in order, while the rest are made
                merge.advance(res.shard)
    finally:
        runner.close()  # an interrupted loop stops the pool here, not at garbage collection
        if bar is not None:
            bar.close()
    _check_stop()
    t_merge = time.perf_counter()
    _finalize(work, spec, attrs, shards)
    if merge is not None:
        merge.finish()
        shutil.rmtree(work)
    stages["merge"] = time.perf_counter() - t_merge


class _Merge:
    """The merge of a ``.h5`` output's shards into one file, run as the shards arrive (in plan order, so
    that the file is the one :func:`slamfd.core.dataset.merge_parts` makes of the finished directory: a
    resumed run gives the same bytes)."""

    def __init__(self, work: Path, out: Path, shards: list[Shard], compression):
        self.work, self.out, self.shards, self.compression = work, out, shards, compression
        self.done = {s for s in shards if (work / s.file).exists()}
        self.merger = None
        self.next = 0

    def advance(self, shard: Shard | None = None) -> None:
        """Note ``shard`` as made and merge every shard whose turn has come."""
        from slamfd.core.dataset import PartMerger

        if shard is not None:
            self.done.add(shard)
        while self.next < len(self.shards) and self.shards[self.next] in self.done:
            if self.merger is None:
                for stale in self.out.parent.glob(f"{self.out.name}.tmp-*"):  # a merge that was killed
                    stale.unlink()
                _check_room(self.work, self.out, self.shards)
                self.merger = PartMerger(self.out, self.compression)
            self.merger.add(self.work / self.shards[self.next].file)
            self.next += 1

    def finish(self) -> None:
        """Merge what is left and move the file into place (after the manifest is written)."""
        self.advance()
        self.merger.close(self.work)  # checks the manifest against the shards read: none is opened again
        self.merger = None

    def abort(self) -> None:
        if self.merger is not None:
            self.merger.abort()
            self.merger = None


def _check_room(work: Path, out: Path, shards: list[Shard]) -> None:
    """Refuse to start a merge that cannot fit: the free space of ``out``'s file system and the
    process's file-size limit against the size of the parts made so far, scaled to every frame (a merge
    stopped midway by a full disk fails inside HDF5's buffered writes, which h5py cannot report cleanly).

    Raises
    ------
    OSError
        ``ENOSPC`` or ``EFBIG``, naming the sizes.
    """
    import resource

    made = [s for s in shards if (work / s.file).exists()]
    size = sum((work / s.file).stat().st_size for s in made)
    scale = sum(s.frames for s in shards) / max(1, sum(s.frames for s in made))
    needed = int(1.02 * size * scale) + 65536
    free = shutil.disk_usage(out.parent).free
    if needed > free:
        raise OSError(
            errno.ENOSPC,
            f"the merged file needs about {needed / 1e6:.1f} MB and {free / 1e6:.1f} MB are free",
        )
    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    if soft != resource.RLIM_INFINITY and needed > soft:
        raise OSError(
            errno.EFBIG,
            f"the merged file needs about {needed / 1e6:.1f} MB, over the file size "
            f"limit of {soft / 1e6:.1f} MB (ulimit -f)",
        )


def _remove_temporary(work: Path) -> None:
    """Remove the temporary files of shards in flight when their worker was killed (under the lock)."""
    for stale in (work / SHARD_DIR).glob("*.tmp-*"):
        stale.unlink(missing_ok=True)


def _remove_parts(work: Path, out: Path) -> None:
    """Remove the work directory of a merged ``out`` (under its lock, so never under a running job)."""
    lock = _Lock(work, out)
    try:
        shutil.rmtree(work)
    finally:
        lock.release()


def _count_shards(work: Path) -> int:
    shard_dir = work / SHARD_DIR
    return sum(".tmp-" not in p.name for p in shard_dir.iterdir()) if shard_dir.is_dir() else 0


def _has_shards(work: Path) -> bool:
    """Whether a work directory holds at least one finished shard file."""
    shard_dir = work / SHARD_DIR
    return shard_dir.is_dir() and any(".tmp-" not in p.name for p in shard_dir.iterdir())


def _finalize(work: Path, spec: DatasetSpec, attrs: dict, shards: list[Shard]) -> None:
    """Write ``manifest.json`` from the shard files on disk (so it also covers shards of earlier runs)."""
    import h5py

    parts, rows, rigs = [], {}, []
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
                rigs.append((s.sequence, _rig_of_shard(f)))
                _check_rig(rigs, rows, path)
        parts.append(
            {
                "file": s.file,
                "sequence": s.sequence,
                "start": s.start,
                "stop": s.stop,
                "frames": n,
                "beams": nb,
            }
        )
    sequences = [rows[i] for i in range(len(spec.sequences))]
    write_manifest(work, attrs, sequences, parts)


def _rig_of_shard(f) -> tuple:
    """The mounts (S, 3) and the scan pattern (:data:`scenes.rig.SCAN_PATTERN`) of a shard's
    ``/sensors``."""
    from scenes.rig import SCAN_PATTERN

    settings = yamlload.load(str(_scalar(f["sensors"].attrs.get("settings", b"")) or "{}")) or {}
    mounts = np.asarray(f["sensors"].attrs["mount_poses"], dtype=np.float64).reshape(-1, 3)
    return mounts, {k: settings.get(k) for k in SCAN_PATTERN}


def _check_rig(rigs: list, rows: dict, path: Path) -> None:
    """Refuse shards whose sequences were seen by another rig than the first sequence's: a rig that a
    family draws when it builds its scene (``random-world``'s variants), which the spec's check cannot
    see (:func:`simulator.spec._check_one_rig`)."""
    from scenes.rig import describe_rig

    (first, (m0, p0)), (seq, (m, p)) = rigs[0], rigs[-1]
    if m.shape != m0.shape or not np.allclose(m, m0) or p != p0:
        work = path.parent.parent
        raise DatasetError(
            f"{path}: sequence {seq} ({rows[seq].get('name') or rows[seq].get('scene')}) was seen by "
            f"another rig ({describe_rig({'sensors': len(m), **p})}) than sequence {first} "
            f"({describe_rig({'sensors': len(m0), **p0})}); a "
            f"dataset holds one rig (/sensors): generate them as separate datasets (and remove {work})"
        )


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
