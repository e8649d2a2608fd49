"""Benchmark of the dataset factory: labeled frames per second, parallel efficiency, peak memory, stages.

Run ``python benchmarks/factory.py`` (``--help`` for the options). It measures, on static families (the
``fd`` kind of data):

1. labeled frames per second of ``generate`` with 1 and with 2 local workers, and the parallel
   efficiency ``fps(2) / (2 fps(1))`` (targets: >= 300 frames/s on a 2-core machine, >= 85 %);
2. peak RSS (this process and its workers, in a fresh process each) for N and 10 N frames
   (target ratio <= 1.2: memory must not grow with the dataset);
3. where the time goes: scene building, simulation, crb + local map, ambiguity, match and writing,
   summed over the workers (from ``GenerationReport.seconds_by_stage``);
4. the writing and reading cost and file size of lzf (the default), gzip (level 2) and no compression,
   each with the shuffle filter.

Timings are wall clock on the machine it runs on, the fastest of ``--repeat`` runs; numba functions are
compiled (and cached) by a warm-up run first, which is not timed. On a machine shared with other work
the wall-clock efficiency is bounded by the free cores, so the CPU time per frame (self + workers) and
its ratio between 1 and 2 workers are reported too, with the load average.

``--signals`` measures the whole command on that mixed spec with 2 workers, warm, with every label signal
(``--signals all``: the odometry-prior reading and both backends' aberrance; target >= 150 labeled frames/s)
and with the geometry signals only (``--signals geometry``), and where the time goes. ``--indoor`` measures
the whole command on the ``random-indoor`` preset against the ``indoor`` preset (target: within 20 % of
indoor's labeled frames/s). Both run their cases interleaved (``--repeat`` rounds of A, B) and report the
median run of each and the median of the per-round ratios, which a machine shared with other work
disturbs far less than the frames/s themselves, by wall time and by CPU time a frame (each tree's cases
against its own first case); ``--baseline TREE`` runs every case on a copy of the project tree too, in the
same rounds (a before/after comparison). Where ``PYTHONDONTWRITEBYTECODE`` is set, compile the copy first
(``python -m compileall TREE``): otherwise every one of its commands compiles the project's sources again.

Measured for ``--indoor`` (issue 17's speed target; scale 1, whole commands, CPU time a frame of the
command and its workers, 3 interleaved rounds each, medians; 2 cores shared with other work, load 2-7, and
the per-round CPU ratios spread over 0.63-0.90, so one ratio is good to about +-0.05):

- the tree of 699dd14: indoor 7.20, random-indoor 10.12 ms CPU a frame, ratio 0.718 (rounds 0.718, 0.711,
  0.799); against it, in the same rounds, 8954d73: indoor 6.62, random-indoor 7.92, ratio 0.836 (0.790,
  0.836, 0.889). 99c6719's own part (next item) is within the rounds' noise: the rest is the other
  commits between the two trees;
- 8954d73 without and with 99c6719 (the random world's scene building: 297 M -> 256 M instructions a
  world by callgrind, -14 %): indoor 5.51 / 5.62, random-indoor 7.50 / 7.28 ms, ratio 0.771 (0.735, 0.771,
  0.823) / 0.784 (0.904, 0.784, 0.634).

- c167864 on 2 idle cores (load 0.8-1.2), the first measurement without other work on the machine:
  indoor 366 frames/s and 4.8 ms CPU a frame, random-indoor 290 frames/s and 6.0 ms, ratio 0.792 by wall
  time and 0.795 by CPU (rounds 0.795, 0.797, 0.780): about 1 % short of 0.80, and steady.

- the merge that opens no shard twice (the parent checks each shard as it merges it, then the manifest
  against what it read; before, it opened the finished directory again, every shard's metadata checked a
  second time, about 20 ms a shard in the serial tail), against the tree before it, on 2 idle cores, 3
  rounds: indoor 388 / 368 frames/s (+5 %), random-indoor 302 / 298 (+1 %), ratio 0.780 / 0.811 by
  wall time (indoor, with 72 shards to random-indoor's 40, gains more). The same change on ``--signals``
  (8 shards), 5 rounds: 131 / 126 frames/s, within the rounds' spread (122-132 / 124-128).

A random indoor world costs about 70 ms of CPU to build (indoor's scenes 9 ms), 1.2 ms a frame of its 60,
half of it GEOS's clear region in ``scenes.routes.plan_route``: the union of the obstacles buffered by the
clearance, where GEOS's buffer fails at full precision on 78 of 118 plannings (the preset's 40 worlds and
60 more, every building drawn) and computes it again on a 1e-10 grid (19 ms against 4 ms). The routes hang
on that geometry: buffering the obstacles as a collection instead (no union, 11 against 22 ms) moves 16 of
the preset's 40 routes, so it is left as is.

Measured for ``--signals`` (issue 16's speed target) on 2 idle cores (c167864 plus 78928b1, load 0.6-1.3,
3 interleaved rounds, medians): every signal 121 frames/s (14.4 ms CPU a frame, 139 frames/s if both cores
were free for it; rounds 121, 116, 127), the geometry signals 186 frames/s (9.2 ms; 218 on free cores): 20 %
short of 150. Of the 14.4 ms: the backends 3.8, the match 3.0, the ambiguity 1.5, writing 0.7.

``--command`` measures the whole command as a user runs it instead: ``slamfd generate SPEC --out X.h5
--workers 2`` as a process, on a mixed spec of urban, roadside, repetitive-poles and mobile-objects
(``--command-frames`` a family), writing one ``.h5``, in two states:

1. cold: the first run after a fresh install (an empty numba cache: every kernel compiles; pip has
   compiled the bytecode at install), whose excess over the warm run is the first-run compile time;
2. warm: the caches filled (the fastest of ``--repeat`` runs). Target: >= 250 labeled frames/s.

It also reports where the time goes: the per-frame stages of the same spec and of urban alone with 1
worker (in this process), the start-up overhead (the command's wall time outside its generation: imports,
argument parsing, exit), the pool start-up (two forked workers up and running), the per-process numba
cache load, and the merge of the shards into one file.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# run as a script, this folder is on sys.path, and its slam.py (the SLAM benchmark) would hide the slam
# package the factory imports (the editable install's finder comes after sys.path): drop it
_HERE = str(Path(__file__).resolve().parent)
while _HERE in sys.path:
    sys.path.remove(_HERE)

FAMILIES = (
    "parallel-walls",
    "tunnel",
    "urban",
    "converging-roadsides",
    "roadside",
    "repetitive-poles",
    "vegetation",
    "concentric-arcs",
)


def bench_spec(frames: int, sequences: int = 16) -> dict:
    """A spec of ``frames`` frames over ``sequences`` static-family sequences."""
    per, extra = divmod(frames, sequences)
    return {
        "name": f"bench-{frames}",
        "sequences": [
            {"scene": FAMILIES[i % len(FAMILIES)], "frames": per + (1 if i < extra else 0)}
            for i in range(sequences)
            if per + (1 if i < extra else 0) > 0
        ],
    }


COMMAND_FAMILIES = ("urban", "roadside", "repetitive-poles", "mobile-objects")


def command_spec(frames: int) -> dict:
    """The mixed spec of the whole-command benchmark: ``frames`` frames of each command family."""
    return {
        "name": f"command-{frames}",
        "sequences": [{"scene": f, "frames": frames, "seed": i + 1} for i, f in enumerate(COMMAND_FAMILIES)],
    }


def run_command(
    spec: Path | str, out: Path, workers: int, env: dict, signals: str | None = None, extra=()
) -> dict:
    """``slamfd generate SPEC --out OUT --workers W [--signals S] [EXTRA...]`` as a process: wall time,
    and the generation's own time as the command reports it (``... made in S s``)."""
    import re

    exe = shutil.which("slamfd")
    cmd = [exe] if exe else [sys.executable, "-m", "slamfd.cli"]
    cmd += ["generate", str(spec), "--out", str(out), "--workers", str(workers), "--no-progress"]
    if signals is not None:
        cmd += ["--signals", signals]
    cmd += list(extra)
    if out.exists():
        out.unlink()
    t0, c0 = time.perf_counter(), os.times()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    wall, c1 = time.perf_counter() - t0, os.times()
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    m = re.search(r": (\d+) frames, .* made in ([0-9.]+) s", proc.stdout)
    frames, inner = int(m.group(1)), float(m.group(2))
    return {
        "frames": frames,
        "wall": wall,
        "fps": frames / wall,
        "generation": inner,
        "outside": wall - inner,
        "cpu": cpu,
        # what 2 free cores would give: the command's CPU time (itself and its workers) spread on both
        "fps_2_free_cores": frames / (cpu / 2) if cpu > 0 else float("inf"),
    }


def _pid(_) -> int:
    return os.getpid()


def pool_startup(workers: int = 2) -> float:
    """Seconds for the factory's local pool to fork ``workers`` workers and run a trivial task on each."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from simulator.factory import _worker_init

    t0 = time.perf_counter()
    with ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("fork"),
        initializer=_worker_init,
        initargs=(None, os.getpid()),
    ) as pool:
        list(pool.map(_pid, range(workers)))
    return time.perf_counter() - t0


def numba_load(env: dict) -> float:
    """Seconds a fresh process spends on its first labeled frame beyond a later one (the numba cache load)."""
    code = "\n".join(
        [
            "import time",
            "from scenes import make_scene",
            "from simulator.labels import labeled_frames",
            "scene = make_scene('urban', seed=1, frames=8)",
            "t0 = time.perf_counter(); list(labeled_frames(scene, 1, 6, 7)); t1 = time.perf_counter()",
            "list(labeled_frames(scene, 1, 7, 8)); t2 = time.perf_counter()",
            "print((t1 - t0) - (t2 - t1))",
        ]
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def command_bench(frames: int, repeat: int, root: Path) -> dict:
    """The whole ``slamfd generate`` command, cold and warm, and where its time goes."""
    import yaml

    from simulator.factory import generate

    spec = root / "command.yaml"
    spec.write_text(yaml.safe_dump(command_spec(frames), sort_keys=False))
    cache = root / "fresh-caches"
    # pip compiles the bytecode at install time: a fresh install lacks only the numba cache
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache / "numba"))
    res = {"load_average": os.getloadavg(), "frames_per_family": frames}
    res["cold"] = run_command(spec, root / "cold.h5", 2, env)
    warm = [run_command(spec, root / "warm.h5", 2, env) for _ in range(repeat)]
    res["warm"] = min(warm, key=lambda r: r["wall"])
    res["compile_seconds"] = res["cold"]["wall"] - res["warm"]["wall"]
    res["pool_startup"] = min(pool_startup() for _ in range(3))
    res["numba_load"] = numba_load(env)
    stages = {}
    urban = {"name": "urban", "sequences": [{"scene": "urban", "frames": frames, "seed": 1}]}
    mixed = command_spec(frames)
    runs = (("mixed-1w", mixed, 1), ("mixed-2w", mixed, 2), ("urban-1w", urban, 1))
    for name, sp, workers in runs:
        out = root / f"{name}.h5"
        rep = generate(sp, out, workers=workers, progress=False)
        stages[name] = {
            "frames": rep.frames,
            "seconds": rep.seconds,
            "fps": rep.frames / rep.seconds,
            "ms_per_frame": {k: 1e3 * v / rep.frames for k, v in rep.seconds_by_stage.items()},
            "merge": rep.seconds_by_stage.get("merge", 0.0),
        }
        out.unlink()
    res["stages"] = stages
    # the merge's own work, which the factory does while the last shards are made: a finished shard
    # directory of the same spec merged into one file
    from slamfd.core.dataset import merge_parts

    generate(mixed, root / "parts", workers=2, progress=False)
    t0, c0 = time.perf_counter(), time.process_time()
    merge_parts(root / "parts", root / "merged.h5")
    res["merge_work"] = {"seconds": time.perf_counter() - t0, "cpu": time.process_time() - c0}
    return res


def _median_run(runs: list[dict]) -> dict:
    """The run of median wall time (the lower middle one of an even count), with every run's fps."""
    ordered = sorted(runs, key=lambda r: r["wall"])
    return dict(ordered[(len(ordered) - 1) // 2], all_fps=[r["fps"] for r in runs])


def interleaved(cases: dict, repeat: int, root: Path, baseline: Path | None = None) -> dict:
    """Run each case (name -> (spec or preset, workers, signals, extra arguments)) ``repeat`` times,
    interleaved (ABAB...), so that the load of a shared machine falls on every case alike; per case the
    median run, and per other case the median of the per-round fps ratios against the first case. With
    ``baseline`` (a copy of the project tree, put first on PYTHONPATH) every case also runs on it, in
    the same rounds, as ``NAME@baseline``."""
    env = dict(os.environ)
    envs = {"": env}
    if baseline is not None:
        envs["@baseline"] = dict(env, PYTHONPATH=os.pathsep.join([str(baseline), env.get("PYTHONPATH", "")]))
    cases = {name + tag: (*case, e) for tag, e in envs.items() for name, case in cases.items()}
    runs: dict[str, list] = {name: [] for name in cases}
    for _ in range(repeat):
        for name, (spec, workers, signals, extra, e) in cases.items():
            runs[name].append(run_command(spec, root / "bench.h5", workers, e, signals, extra))
            print(f"  {name}: {runs[name][-1]['fps']:.0f} frames/s", file=sys.stderr, flush=True)
    res = {name: _median_run(r) for name, r in runs.items()}
    for name, r in runs.items():
        res[name]["all_ms_cpu"] = [1e3 * x["cpu"] / x["frames"] for x in r]
    for tag in envs:  # each tree's cases against its own first case
        names = [name for name in cases if name.endswith(tag) and (tag or "@" not in name)]
        for name in names[1:]:
            pairs = list(zip(runs[names[0]], runs[name], strict=True))
            ratios = [b["fps"] / a["fps"] for a, b in pairs]
            # frames/s on free cores: the CPU time a frame, which the load disturbs less than the wall time
            cpu_ratios = [(a["cpu"] / a["frames"]) / (b["cpu"] / b["frames"]) for a, b in pairs]
            res[name].update(
                ratio=statistics.median(ratios),
                ratios=ratios,
                cpu_ratio=statistics.median(cpu_ratios),
                cpu_ratios=cpu_ratios,
            )
    return res


def warm_up(spec, signals, baseline: Path | None, root: Path, extra=()) -> None:
    """One untimed run (numba caches filled), on the baseline tree too."""
    env = dict(os.environ)
    run_command(spec, root / "bench.h5", 2, env, signals, extra)
    if baseline is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(baseline), env.get("PYTHONPATH", "")])
        run_command(spec, root / "bench.h5", 2, env, signals, extra)


def indoor_bench(repeat: int, root: Path, baseline: Path | None = None, scale: float = 1.0) -> dict:
    """``slamfd generate`` of the ``random-indoor`` preset against the ``indoor`` preset (every signal, 2
    workers, warm), interleaved; the target is random-indoor at >= 80 % of indoor's labeled frames/s."""
    extra = ("--scale", f"{scale:g}") if scale != 1.0 else ()
    for preset in ("random-indoor", "indoor"):  # a frame a sequence compiles every kernel they use
        warm_up(preset, None, baseline, root, ("--scale", "0.001"))
    res = {"load_average": os.getloadavg(), "scale": scale}
    cases = {"indoor": ("indoor", 2, None, extra), "random-indoor": ("random-indoor", 2, None, extra)}
    res.update(interleaved(cases, repeat, root, baseline))
    return res


def signals_bench(frames: int, repeat: int, root: Path, baseline: Path | None = None) -> dict:
    """The whole ``slamfd generate`` command on the mixed spec with 2 workers, warm, with every label
    signal (``--signals all``: the prior reading and both backends' aberrance) and with the geometry
    signals only (``--signals geometry``), interleaved; medians."""
    import yaml

    spec = root / "command.yaml"
    spec.write_text(yaml.safe_dump(command_spec(frames), sort_keys=False))
    warm_up(spec, "all", baseline, root)
    res = {"load_average": os.getloadavg(), "frames_per_family": frames}
    cases = {"geometry": (spec, 2, "geometry", ()), "all": (spec, 2, "all", ())}
    res.update(interleaved(cases, repeat, root, baseline))
    from simulator.factory import generate

    rep = generate(command_spec(frames), root / "stages.h5", workers=2, progress=False)
    res["ms_per_frame"] = {k: 1e3 * v / rep.frames for k, v in rep.seconds_by_stage.items()}
    res["balance"] = pool_balance(frames, root)
    return res


def pool_balance(frames: int, root: Path, workers: int = 2) -> dict:
    """The shards' CPU seconds (every signal; each shard made in this process, one at a time) and the
    makespan of a ``workers`` pool on free cores that takes them as the factory hands them out (the
    longest first, each to the first idle worker): what the wall time of the pool would be on a machine
    of its own, which a shared machine's load hides."""
    import simulator.factory as factory
    from simulator.spec import load_spec

    spec = load_spec(command_spec(frames))
    cpu: dict = {}
    plain = factory.run_shard

    def timed(job):
        c0 = time.process_time()
        result = plain(job)
        cpu[job.shard] = time.process_time() - c0
        return result

    factory.run_shard = timed  # workers=1 runs the shards through this module's name
    try:
        factory.generate(command_spec(frames), root / "balance.h5", workers=1, progress=False)
    finally:
        factory.run_shard = plain
    ends = [0.0] * workers
    for shard in sorted(factory.plan_shards(spec), key=lambda s: -s.frames):  # the factory's order
        i = ends.index(min(ends))
        ends[i] += cpu[shard]
    total = sum(cpu.values())
    return {"shards": len(cpu), "shard_cpu": total, "makespan": max(ends), "ideal": total / workers}


def print_interleaved(res: dict, cases: tuple, target: str, repeat: int) -> None:
    """The medians of an interleaved run (:func:`interleaved`) and the ratio of its two cases."""
    load = ", ".join(f"{v:.2f}" for v in res["load_average"])
    print(f"slamfd generate, 2 workers, warm, {repeat} interleaved rounds (medians); load before {load}")
    for tag in ("", "@baseline"):
        if cases[0] + tag not in res:
            continue
        for name in cases:
            r = res[name + tag]
            rounds = ", ".join(f"{v:.0f}" for v in r["all_fps"])
            cpu = ", ".join(f"{v:.2f}" for v in r["all_ms_cpu"])
            print(
                f"  {name + tag}: {r['fps']:.0f} labeled frames/s ({r['frames']} frames in "
                f"{r['wall']:.2f} s; {1e3 * r['cpu'] / r['frames']:.1f} ms CPU a frame, "
                f"{r['fps_2_free_cores']:.0f} frames/s on 2 free cores; rounds {rounds} frames/s, "
                f"{cpu} ms CPU a frame)"
            )
        r = res[cases[1] + tag]
        per = ", ".join(f"{v:.3f}" for v in r["cpu_ratios"])
        print(
            f"  {cases[1]}/{cases[0]}{tag}: median ratio {r['ratio']:.3f} (wall), "
            f"{r['cpu_ratio']:.3f} (CPU a frame; rounds {per})  [target: {target}]"
        )
    if "ms_per_frame" in res:
        ms = ", ".join(f"{k} {v:.2f}" for k, v in res["ms_per_frame"].items() if k not in ("label", "merge"))
        print(f"  ms/frame with every signal (summed over workers, in process): {ms}")
    if "balance" in res:
        b = res["balance"]
        print(
            f"  pool balance, every signal: {b['shards']} shards of {b['shard_cpu']:.2f} CPU-s; 2 workers on "
            f"free cores would end in {b['makespan']:.2f} s (both busy to the end: {b['ideal']:.2f} s)"
        )


def print_command(res: dict) -> None:
    c, w = res["cold"], res["warm"]
    load = ", ".join(f"{v:.2f}" for v in res["load_average"])
    print(
        f"slamfd generate (process, 2 workers, one .h5, {w['frames']} frames of "
        f"{', '.join(COMMAND_FAMILIES)}); load average before {load}"
    )
    print(
        f"  warm: {w['fps']:.0f} labeled frames/s ({w['wall']:.2f} s; generation {w['generation']:.2f} s, "
        f"outside it {w['outside']:.2f} s)  [target >= 250]"
    )
    print(
        f"  cold (first run after a fresh install): {c['fps']:.0f} frames/s ({c['wall']:.2f} s); "
        f"first-run compile time {res['compile_seconds']:.2f} s"
    )
    print(
        f"  pool start-up (2 forked workers) {res['pool_startup'] * 1e3:.0f} ms; numba cache load per "
        f"process {res['numba_load'] * 1e3:.0f} ms"
    )
    for name, st in res["stages"].items():
        ms = dict(st["ms_per_frame"])
        inner = sum(ms.get(k, 0.0) for k in ("simulate", "crb+map", "ambiguity", "match"))
        ms["labeler other"] = ms.get("label", 0.0) - inner
        parts = ", ".join(f"{k} {v:.2f}" for k, v in ms.items() if k not in ("label", "merge"))
        print(
            f"  {name}: {st['fps']:.0f} frames/s in process; ms/frame (summed over workers): {parts}; "
            f"merge after the last shard {st['merge']:.2f} s"
        )
    m = res["merge_work"]
    print(
        f"  merge work of the {w['frames']} frames (done while the last shards are made): "
        f"{m['seconds']:.2f} s ({m['cpu']:.2f} s CPU)"
    )


def _cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def run_generate(frames: int, workers: int, root: Path, compression: str = "lzf", repeat: int = 1) -> dict:
    """Generate the bench spec ``repeat`` times; keep the fastest run (the least disturbed by other load)."""
    from simulator.factory import generate

    best = None
    for _ in range(repeat):
        out = root / f"g-{frames}-{workers}-{compression}"
        shutil.rmtree(out, ignore_errors=True)
        cpu0, t0 = _cpu_seconds(), time.perf_counter()
        report = generate(bench_spec(frames), out, workers=workers, progress=False, compression=compression)
        wall, cpu = time.perf_counter() - t0, _cpu_seconds() - cpu0
        size = sum(p.stat().st_size for p in out.rglob("*.h5"))
        shutil.rmtree(out, ignore_errors=True)
        res = {
            "frames": report.frames,
            "workers": workers,
            "seconds": wall,
            "fps": report.frames / wall,
            "cpu_ms_per_frame": 1e3 * cpu / report.frames,
            "stages": report.seconds_by_stage,
            "bytes": size,
            "beams": report.beams,
        }
        if best is None or res["seconds"] < best["seconds"]:
            best = res
    return best


def peak_rss_mb(frames: int, workers: int, root: Path) -> float:
    """Peak RSS (MB) of a fresh process generating ``frames`` frames: max of itself and its workers."""
    code = "\n".join(
        [
            "import json, resource, sys",
            f"sys.path.insert(0, {str(Path(__file__).parent)!r})",
            "from pathlib import Path",
            "from factory import run_generate",
            f"run_generate({frames}, {workers}, Path({str(root)!r}))",
            "me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss",
            "kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss",
            "print(json.dumps([me, kids]))",
        ]
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    me, kids = json.loads(out.strip().splitlines()[-1])
    return max(me, kids) / 1024.0


def compression_costs(frames: int, root: Path) -> dict:
    """Seconds to write and bytes of one shard's arrays under each compression (same data)."""
    import numpy as np

    from simulator.factory import generate
    from slamfd.core.dataset import BEAM_COLUMNS, FRAME_COLUMNS, DatasetWriter, open_dataset

    src = root / "comp-src"
    shutil.rmtree(src, ignore_errors=True)
    generate(bench_spec(frames, 1), src, progress=False, compression=None)
    with open_dataset(src) as ds:
        fr = {c: ds.frames[c] for c in FRAME_COLUMNS}
        counts = np.diff(ds.frames["beam_offset"])
        bm = {c: np.concatenate([ds.frame(k)[c] for k in range(len(ds))]) for c in BEAM_COLUMNS}
        seqs, attrs = ds.sequences, {k: ds.attrs[k] for k in ("seed", "spec", "label_rule")}
    out = {}
    for comp in ("gzip", "lzf", None):
        path = root / f"comp-{comp}.h5"
        t0 = time.perf_counter()
        with DatasetWriter(path, attrs, seqs, compression=comp) as w:
            w.append(fr, bm, counts)
        t1 = time.perf_counter()
        with open_dataset(path) as ds:
            for _ in ds.iter_scans(batch=64):
                pass
        t2 = time.perf_counter()
        out[str(comp)] = {
            "write_ms_per_frame": 1e3 * (t1 - t0) / len(counts),
            "read_ms_per_frame": 1e3 * (t2 - t1) / len(counts),
            "bytes_per_frame": path.stat().st_size / len(counts),
        }
    shutil.rmtree(src, ignore_errors=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000, help="frames of the throughput runs (2000)")
    ap.add_argument(
        "--repeat",
        type=int,
        default=2,
        help="runs per configuration, the fastest is kept (2); --signals/--indoor: rounds, median kept",
    )
    ap.add_argument("--rss-frames", type=int, default=100, help="N of the N / 10 N memory runs (100)")
    ap.add_argument("--no-rss", action="store_true", help="skip the memory runs")
    ap.add_argument("--json", type=Path, default=None, help="also write the results to this JSON file")
    ap.add_argument("--command", action="store_true", help="measure the whole slamfd generate command")
    ap.add_argument("--command-frames", type=int, default=250, help="frames a family of --command (250)")
    ap.add_argument(
        "--signals",
        action="store_true",
        help="measure the whole command on the --command spec with every label signal (the prior reading "
        "and the backends' aberrance) and with the geometry signals only (target: >= 150 frames/s on)",
    )
    ap.add_argument(
        "--indoor",
        action="store_true",
        help="measure the whole command on the random-indoor preset against the indoor preset, interleaved "
        "(target: random-indoor within 20 %% of indoor's frames/s)",
    )
    ap.add_argument("--scale", type=float, default=1.0, help="--indoor: the presets' --scale (1)")
    ap.add_argument(
        "--baseline",
        type=Path,
        default=None,
        help="--signals/--indoor: also run every case on this copy of the project tree (first on "
        "PYTHONPATH), in the same rounds: a before/after comparison under the same load",
    )
    args = ap.parse_args(argv)
    root = Path(tempfile.mkdtemp(prefix="slamfd-bench-"))
    if args.signals or args.indoor:
        try:
            if args.signals:
                res = signals_bench(args.command_frames, args.repeat, root, args.baseline)
                cases, target = ("geometry", "all"), "all >= 150 frames/s"
            else:
                res = indoor_bench(args.repeat, root, args.baseline, args.scale)
                cases, target = ("indoor", "random-indoor"), "random-indoor >= 0.80 of indoor"
        finally:
            shutil.rmtree(root, ignore_errors=True)
        print_interleaved(res, cases, target, args.repeat)
        if args.json:
            args.json.write_text(json.dumps(res, indent=1, default=str))
        return 0
    if args.command:
        try:
            res = command_bench(args.command_frames, args.repeat, root)
        finally:
            shutil.rmtree(root, ignore_errors=True)
        print_command(res)
        if args.json:
            args.json.write_text(json.dumps(res, indent=1, default=str))
        return 0
    try:
        run_generate(16, 1, root)  # warm-up: numba compilation and caches, not timed
        res = {
            "load_average": os.getloadavg(),
            "w1": run_generate(args.frames, 1, root, repeat=args.repeat),
            "w2": run_generate(args.frames, 2, root, repeat=args.repeat),
        }
        res["efficiency"] = res["w2"]["fps"] / (2.0 * res["w1"]["fps"])
        # CPU work per frame is what parallelism cannot hide; its ratio does not depend on other load
        res["cpu_efficiency"] = res["w1"]["cpu_ms_per_frame"] / res["w2"]["cpu_ms_per_frame"]
        if not args.no_rss:
            n = args.rss_frames
            res["rss_mb"] = {n: peak_rss_mb(n, 1, root), 10 * n: peak_rss_mb(10 * n, 1, root)}
            res["rss_ratio"] = res["rss_mb"][10 * n] / res["rss_mb"][n]
        res["compression"] = compression_costs(min(args.frames, 200), root)
    finally:
        shutil.rmtree(root, ignore_errors=True)

    w1, w2 = res["w1"], res["w2"]
    print(
        f"labeled frames/s: 1 worker {w1['fps']:.1f} ({w1['frames']} frames in {w1['seconds']:.1f} s), "
        f"2 workers {w2['fps']:.1f} ({w2['seconds']:.1f} s); "
        f"parallel efficiency {100 * res['efficiency']:.0f} %"
        f"  [targets: >= 300 frames/s, >= 85 %]"
    )
    print(
        f"  CPU time per frame: 1 worker {w1['cpu_ms_per_frame']:.1f} ms, 2 workers "
        f"{w2['cpu_ms_per_frame']:.1f} ms (CPU efficiency {100 * res['cpu_efficiency']:.0f} %); "
        f"load average before the runs "
        f"{', '.join(f'{v:.2f}' for v in res['load_average'])} (other processes share the cores)"
    )
    total = sum(w1["stages"].get(k, 0.0) for k in ("scene", "label", "write"))
    per = 1e3 * total / w1["frames"]
    print(f"where the time goes (1 worker, {w1['frames']} frames, {per:.1f} ms/frame):")
    for key in ("scene", "simulate", "crb+map", "ambiguity", "match", "write"):
        v = w1["stages"].get(key, 0.0)
        print(f"  {key:<10} {1e3 * v / w1['frames']:8.2f} ms/frame  {100 * v / total:5.1f} %")
    print(
        f"  returns per frame {w1['beams'] / w1['frames']:.0f}, "
        f"stored {w1['bytes'] / w1['frames'] / 1e3:.1f} kB/frame (lzf)"
    )
    if "rss_mb" in res:
        (n, a), (m, b) = res["rss_mb"].items()
        print(
            f"peak RSS: {n} frames {a:.0f} MB, {m} frames {b:.0f} MB, ratio {res['rss_ratio']:.2f} "
            f"[target <= 1.2]"
        )
    print("compression (one shard's arrays):")
    for comp, c in res["compression"].items():
        print(
            f"  {comp:<5} write {c['write_ms_per_frame']:.2f} ms/frame, read {c['read_ms_per_frame']:.2f} "
            f"ms/frame, {c['bytes_per_frame'] / 1e3:.1f} kB/frame"
        )
    if args.json:
        args.json.write_text(json.dumps(res, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
