"""Gated APE on kitti01-like datasets (issue 16): plain, skipped (the scan of a flagged frame not used, the
map not updated) and fused by direction (slam.directional on the plain run's flagged frames), for the
truth's aberrant frames and the two-mode detectors of benchmarks/slamdetect.py, and by direction on every
frame.

Usage::

    python benchmarks/slamdetect.py --train 5,6 --calibrate 7 --save-modes /tmp/k01/modes.pkl --data /tmp/k01
    python benchmarks/gating.py --modes /tmp/k01/modes.pkl --out gating.json \\
        0:/tmp/k01/k01_0.h5:/tmp/k01/cache/k01_0_sim.npz  1:/tmp/k01/k01_1.h5  ...

Each argument is ``NAME:DATASET[:CACHE]``; a CACHE is benchmarks/slamdetect.py's per-seed npz (scan columns
and plain runs), without one they are computed. Prints one JSON line per dataset and backend; ``--out``
collects them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402

BACKENDS = ("kiss-icp", "small-gicp")


def one(name, h5, cache, detectors, cfg) -> dict:
    """The APE figures of one dataset (see the module docstring)."""
    from detector.experiments.slameval import load_frames
    from detector.slamdetect import mode_matrix, run_backend, scan_columns
    from slam.backend import dead_reckoning
    from slam.directional import fuse_trajectory, scan_information
    from slam.displacement import displacement_errors
    from slam.metrics import ape_rmse

    fr = load_frames(h5)
    if cache and os.path.exists(cache):
        c = dict(np.load(cache))
    else:
        c = {"scan": scan_columns(fr)[0]}
        for b in BACKENDS:
            c[f"{b}_poses"], c[f"{b}_diag"] = run_backend(b, fr)
    infos = np.stack([scan_information(x, cfg) for x in fr.scans])
    t, pose, odom, first = fr.t, fr.pose, fr.odom, fr.first
    out = {"odometry": ape_rmse(t, dead_reckoning(odom, pose[0]), pose)}
    for b in BACKENDS:
        P = c[f"{b}_poses"]
        err = displacement_errors(P, pose, first)
        r = {"plain": ape_rmse(t, P, pose), "aberrant": int((np.nan_to_num(err[:, 0]) > 0.15).sum())}
        r["direction"] = ape_rmse(t, fuse_trajectory(P, odom, first, infos, cfg)[0], pose)
        gates = {"truth": np.nan_to_num(err[:, 0]) > 0.15}
        for d in detectors:
            if d.backend == b:
                X = mode_matrix(d.mode, c["scan"], c[f"{b}_diag"], first, d.window)
                gates[d.mode] = d.score(X) > d.threshold
        for g, gate in gates.items():
            r[f"{g}:flagged"] = int(gate.sum())
            r[f"{g}:skipped"] = ape_rmse(t, run_backend(b, fr, odom, gate=gate)[0], pose)
            fused, _ = fuse_trajectory(P, odom, first, infos, cfg, where=gate)
            r[f"{g}:direction"] = ape_rmse(t, fused, pose)
        out[b] = r
        print(name, b, json.dumps(r), flush=True)
    return out


def main(argv=None):
    from detector.slamdetect import load_modes
    from slam.directional import DirectionConfig

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("datasets", nargs="+", metavar="NAME:DATASET[:CACHE]")
    ap.add_argument("--modes", required=True, help="benchmarks/slamdetect.py --save-modes output")
    ap.add_argument("--ratio", type=float, default=None, help="DirectionConfig.ratio (default its own)")
    ap.add_argument("--max-sigmas", type=float, default=None, help="DirectionConfig.max_sigmas")
    ap.add_argument("--out", default="")
    a = ap.parse_args(argv)
    kw = {k: v for k, v in (("ratio", a.ratio), ("max_sigmas", a.max_sigmas)) if v is not None}
    cfg = DirectionConfig(**kw)
    detectors, _ = load_modes(a.modes)
    res = {}
    for arg in a.datasets:
        name, h5, *rest = arg.split(":")
        res[name] = one(name, h5, rest[0] if rest else "", detectors, cfg)
        if a.out:
            with open(a.out, "w") as fh:
                json.dump(res, fh, indent=1)


if __name__ == "__main__":
    main()
