"""Per-frame time of each SLAM backend beside a plain small-gicp pair registration, on the same frames.

Each backend (KISS-ICP, small-gicp scan-to-map) runs the plain odometry over the dataset, one thread;
the yardstick is one ``small_gicp.align`` GICP registration of each scan against the previous one
(:func:`slam.gicp.pair_registration`). Also prints each backend's aberrant frames at 15 cm and its APE,
so that a speed change that costs accuracy shows.

Usage::

    python benchmarks/slam.py [DATASET] [--frames N]

Without a dataset, the ``kitti01`` preset at scale 0.25 (275 frames) is generated into a temporary folder.
"""

from __future__ import annotations

import os
import sys

# this file is named like the package it measures: import the package, not this script
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from detector.experiments.slameval import load_frames, run_backend, time_pair_registration  # noqa: E402
from slam import BACKENDS, ape_rmse, displacement_errors  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset", nargs="?", help="a dataset (default: kitti01 at scale 0.25, generated)")
    ap.add_argument("--frames", type=int, default=None, help="use only the first N frames")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = args.dataset
        if path is None:
            from simulator.factory import generate

            path = Path(tmp) / "kitti01.h5"
            t0 = time.perf_counter()
            generate("kitti01", path, scale=0.25, progress=False)
            print(f"generated kitti01 at scale 0.25 in {time.perf_counter() - t0:.1f} s")
        frames = load_frames(path)
    if args.frames:
        n = args.frames
        frames = replace(
            frames,
            t=frames.t[:n],
            pose=frames.pose[:n],
            odom=frames.odom[:n],
            first=frames.first[:n],
            scans=frames.scans[:n],
            family=None if frames.family is None else frames.family[:n],
        )
    print(f"{len(frames.t)} frames, {np.mean([len(s) for s in frames.scans]):.0f} returns a frame")
    print(f"{'':34s} {'mean ms':>8s} {'median ms':>10s} {'aberrant@15cm':>14s} {'APE m':>8s}")
    for name, cls in BACKENDS.items():
        poses, sec, _ = run_backend(cls(), frames)
        err = displacement_errors(poses, frames.pose, frames.first)
        ab = int(np.sum(err[:, 0] > 0.15))
        ape = ape_rmse(frames.t, poses, frames.pose)
        print(
            f"{name:34s} {1000 * sec[1:].mean():8.2f} {1000 * np.median(sec[1:]):10.2f} {ab:14d} {ape:8.2f}"
        )
    pair = time_pair_registration(frames, pairs=len(frames.t))
    print(f"{'small-gicp pair registration':34s} {1000 * pair.mean():8.2f} {1000 * np.median(pair):10.2f}")


if __name__ == "__main__":
    main()
