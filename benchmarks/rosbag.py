"""Benchmark of ``slamfd export-bag`` and ``import-bag``: bag size and seconds a frame, per storage.

Run by hand (never part of the tests)::

    python benchmarks/rosbag.py DATASET [--sequence N] [--out DIR]

Exports the dataset (or one sequence of it) to a ROS 2 bag in mcap and in sqlite3 storage, prints the size
a frame and the writing time a frame, imports the mcap bag back (every echo topic) and prints its time a
frame and whether the frames came back exactly, then the topic list as ``ros2 bag info`` shows it.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from realdata.rosbag import bag_info, export_bag, format_bag_info, import_bag
from slamfd.core.dataset import open_dataset


def same_frames(a_path, b_path, sequence=None) -> bool:
    with open_dataset(a_path) as a, open_dataset(b_path) as b:
        ks = np.arange(len(a)) if sequence is None else np.flatnonzero(a.frames["sequence"] == sequence)
        if len(ks) != len(b):
            return False
        for c in ("t", "pose", "odom", "label"):
            if not np.array_equal(a.frames[c][ks], b.frames[c]):
                return False
        for j, k in enumerate(ks):
            fa, fb = a.frame(int(k)), b.frame(j)
            if not all(np.array_equal(fa[c], fb[c]) for c in ("range", "angle", "sensor", "echo", "stamp")):
                return False
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset")
    ap.add_argument("--sequence", type=int, default=None)
    ap.add_argument("--out", default=None, help="directory for the bags (default: a temporary one)")
    args = ap.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="slamfd-bag-"))
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for storage in ("mcap", "sqlite3"):
        bag = out / f"bag-{storage}"
        shutil.rmtree(bag, ignore_errors=True)
        cpu = time.process_time()
        res = results[storage] = export_bag(args.dataset, bag, storage=storage, sequence=args.sequence)
        cpu = time.process_time() - cpu
        F = res["frames"]
        print(
            f"export {storage:7s}: {F} frames, {res['messages']} messages, {res['bytes'] / 1e6:.2f} MB, "
            f"{res['bytes'] / F / 1e3:.1f} kB a frame, {res['seconds']:.2f} s, "
            f"{res['seconds'] / F * 1e3:.2f} ms a frame ({cpu / F * 1e3:.2f} ms CPU)"
        )
    bag = out / "bag-mcap"
    info = bag_info(bag)
    # the rig's order (import-bag numbers the sensors in --scan order); every echo when there are echoes
    scans = [
        t.replace("/scan/", "/echoes/") if "/echoes/" + t[len("/scan/") :] in info["topics"] else t
        for t in results["mcap"]["topics"]
    ]
    back = out / "back.h5"
    t0, cpu = time.perf_counter(), time.process_time()
    import_bag(bag, back, scans=scans, force=True)
    sec, cpu = time.perf_counter() - t0, time.process_time() - cpu
    print(
        f"import mcap   : {sec:.2f} s, {sec / F * 1e3:.2f} ms a frame ({cpu / F * 1e3:.2f} ms CPU), "
        f"frames exact: "
        f"{same_frames(args.dataset, back, args.sequence)}"
    )
    print(format_bag_info(info))


if __name__ == "__main__":
    main()
