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
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FAMILIES = ("parallel-walls", "tunnel", "urban", "converging-roadsides", "roadside", "repetitive-poles",
            "vegetation", "concentric-arcs")


def bench_spec(frames: int, sequences: int = 16) -> dict:
    """A spec of ``frames`` frames over ``sequences`` static-family sequences."""
    per, extra = divmod(frames, sequences)
    return {"name": f"bench-{frames}", "sequences": [
        {"scene": FAMILIES[i % len(FAMILIES)], "frames": per + (1 if i < extra else 0)}
        for i in range(sequences) if per + (1 if i < extra else 0) > 0]}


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
        res = {"frames": report.frames, "workers": workers, "seconds": wall, "fps": report.frames / wall,
               "cpu_ms_per_frame": 1e3 * cpu / report.frames, "stages": report.seconds_by_stage,
               "bytes": size, "beams": report.beams}
        if best is None or res["seconds"] < best["seconds"]:
            best = res
    return best


def peak_rss_mb(frames: int, workers: int, root: Path) -> float:
    """Peak RSS (MB) of a fresh process generating ``frames`` frames: max of itself and its workers."""
    code = "\n".join([
        "import json, resource, sys",
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})",
        "from pathlib import Path",
        "from factory import run_generate",
        f"run_generate({frames}, {workers}, Path({str(root)!r}))",
        "me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss",
        "kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss",
        "print(json.dumps([me, kids]))",
    ])
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    me, kids = json.loads(out.strip().splitlines()[-1])
    return max(me, kids) / 1024.0


def compression_costs(frames: int, root: Path) -> dict:
    """Seconds to write and bytes of one shard's arrays under each compression (same data)."""
    import numpy as np

    from simulator.dataset import BEAM_COLUMNS, FRAME_COLUMNS, DatasetWriter, open_dataset
    from simulator.factory import generate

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
        out[str(comp)] = {"write_ms_per_frame": 1e3 * (t1 - t0) / len(counts),
                          "read_ms_per_frame": 1e3 * (t2 - t1) / len(counts),
                          "bytes_per_frame": path.stat().st_size / len(counts)}
    shutil.rmtree(src, ignore_errors=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000, help="frames of the throughput runs (2000)")
    ap.add_argument("--repeat", type=int, default=2, help="runs per configuration, the fastest is kept (2)")
    ap.add_argument("--rss-frames", type=int, default=100, help="N of the N / 10 N memory runs (100)")
    ap.add_argument("--no-rss", action="store_true", help="skip the memory runs")
    ap.add_argument("--json", type=Path, default=None, help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    root = Path(tempfile.mkdtemp(prefix="slamfd-bench-"))
    try:
        run_generate(16, 1, root)  # warm-up: numba compilation and caches, not timed
        res = {"load_average": os.getloadavg(),
               "w1": run_generate(args.frames, 1, root, repeat=args.repeat),
               "w2": run_generate(args.frames, 2, root, repeat=args.repeat)}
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
    print(f"labeled frames/s: 1 worker {w1['fps']:.1f} ({w1['frames']} frames in {w1['seconds']:.1f} s), "
          f"2 workers {w2['fps']:.1f} ({w2['seconds']:.1f} s); "
          f"parallel efficiency {100 * res['efficiency']:.0f} %"
          f"  [targets: >= 300 frames/s, >= 85 %]")
    print(f"  CPU time per frame: 1 worker {w1['cpu_ms_per_frame']:.1f} ms, 2 workers "
          f"{w2['cpu_ms_per_frame']:.1f} ms (CPU efficiency {100 * res['cpu_efficiency']:.0f} %); "
          f"load average before the runs "
          f"{', '.join(f'{v:.2f}' for v in res['load_average'])} (other processes share the cores)")
    total = sum(w1["stages"].get(k, 0.0) for k in ("scene", "label", "write"))
    per = 1e3 * total / w1["frames"]
    print(f"where the time goes (1 worker, {w1['frames']} frames, {per:.1f} ms/frame):")
    for key in ("scene", "simulate", "crb+map", "ambiguity", "match", "write"):
        v = w1["stages"].get(key, 0.0)
        print(f"  {key:<10} {1e3 * v / w1['frames']:8.2f} ms/frame  {100 * v / total:5.1f} %")
    print(f"  returns per frame {w1['beams'] / w1['frames']:.0f}, "
          f"stored {w1['bytes'] / w1['frames'] / 1e3:.1f} kB/frame (lzf)")
    if "rss_mb" in res:
        (n, a), (m, b) = res["rss_mb"].items()
        print(f"peak RSS: {n} frames {a:.0f} MB, {m} frames {b:.0f} MB, ratio {res['rss_ratio']:.2f} "
              f"[target <= 1.2]")
    print("compression (one shard's arrays):")
    for comp, c in res["compression"].items():
        print(f"  {comp:<5} write {c['write_ms_per_frame']:.2f} ms/frame, read {c['read_ms_per_frame']:.2f} "
              f"ms/frame, {c['bytes_per_frame'] / 1e3:.1f} kB/frame")
    if args.json:
        args.json.write_text(json.dumps(res, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
