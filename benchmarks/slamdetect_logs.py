"""The two SLAM detector modes on real logs, trained on simulation only (issue 16 item 3).

Usage::

    slamfd generate indoor-logs --scale 0.5 --out il.h5
    slamfd import-carmen intel-corrected.log.gz --out logs/intel.h5        # ... one per log
    python benchmarks/slamdetect_logs.py logs/*.h5 --sim il.h5 [--modes modes.pkl] --cache DIR --out r.json

The scan and backend modes (detector/slamdetect.py, default settings) are trained per backend on ``--sim``
(both backends run over it; labels: the ``aberrance/<backend>`` rule at 15 cm); ``--modes`` adds the
detectors saved by benchmarks/slamdetect.py. Nothing is chosen on a log. Per log and pooled over the logs:
ROC AUC (with block-bootstrap 95 % intervals, blocks of 20 frames) against the log's real label, the
correlative reference (realdata/reference.py) and each backend's aberrance beyond the corrected poses'
noise (translation or rotation above the larger of the correlative reference's floor and three robust
spreads of the log's errors).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402

BACKENDS = ("kiss-icp", "small-gicp")


def columns(path: Path, cache: Path, reference: bool) -> dict:
    """Scan columns, the backends' plain runs and (logs) the correlative reference of one dataset, cached."""
    from detector.experiments.slameval import load_frames
    from detector.slamdetect import run_backend, scan_columns
    from slamfd.core.dataset import open_dataset

    key = cache / f"{path.stem}-{path.stat().st_size}.npz"
    if key.is_file():
        return dict(np.load(key))
    fr = load_frames(path)
    out = {"scan": scan_columns(fr)[0], "pose": fr.pose, "first": fr.first, "odom": fr.odom}
    for b in BACKENDS:
        out[f"{b}_poses"], out[f"{b}_diag"] = run_backend(b, fr)
    with open_dataset(path) as ds:
        out["real"] = np.asarray(ds.frames["label"]) == -1
    if reference:
        from realdata.reference import correlative_reference

        r = correlative_reference(fr.scans, fr.pose)
        out["correlative"], out["correlative_valid"] = r.failure, np.isfinite(r.returned)
    np.savez(key, **out)
    return out


def beyond_noise(poses, pose, first):
    """(F,) bool aberrant beyond the corrected poses' noise, (F,) bool has a displacement."""
    from realdata.reference import CorrelativeConfig, robust_spread
    from slam.displacement import displacement_errors

    e = displacement_errors(poses, pose, first)
    cfg = CorrelativeConfig()
    tt = max(cfg.tolerance[0], cfg.noise_factor * robust_spread(e[:, 0]))
    tr = max(cfg.tolerance[1], cfg.noise_factor * robust_spread(e[:, 1]))
    return (np.nan_to_num(e[:, 0]) > tt) | (np.nan_to_num(e[:, 1]) > tr), np.isfinite(e[:, 0])


def auc(y, s, reps: int = 200, block: int = 20) -> list:
    """ROC AUC and its block-bootstrap 95 % interval."""
    from sklearn.metrics import roc_auc_score

    if y.all() or not y.any():
        return [float("nan")] * 3
    rng = np.random.default_rng(0)
    bs = []
    for _ in range(reps):
        idx = rng.integers(0, max(1, len(y) - block + 1), max(1, len(y) // block))[:, None] + np.arange(block)
        idx = idx.ravel()[idx.ravel() < len(y)]
        if y[idx].any() and not y[idx].all():
            bs.append(roc_auc_score(y[idx], s[idx]))
    lo, hi = np.percentile(bs, [2.5, 97.5]) if bs else (np.nan, np.nan)
    return [float(roc_auc_score(y, s)), float(lo), float(hi)]


def main(argv=None):
    from sklearn.metrics import roc_auc_score

    from detector.slamdetect import (
        MODES,
        ModeDetector,
        aberrance_columns,
        aberrance_labels,
        load_modes,
        mode_matrix,
    )

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("logs", nargs="+", type=Path)
    ap.add_argument("--sim", required=True, type=Path, help="a simulated training dataset")
    ap.add_argument("--modes", default="", help="benchmarks/slamdetect.py --save-modes output (optional)")
    ap.add_argument("--cache", required=True, type=Path)
    ap.add_argument("--out", default="")
    a = ap.parse_args(argv)
    a.cache.mkdir(parents=True, exist_ok=True)
    sim = columns(a.sim, a.cache, reference=False)
    dets = {}
    for b in BACKENDS:
        y = aberrance_labels(aberrance_columns(sim[f"{b}_poses"], sim["pose"], sim["first"]), b)
        for m in MODES:
            X = mode_matrix(m, sim["scan"], sim[f"{b}_diag"], sim["first"])
            dets[a.sim.stem, b, m] = ModeDetector(m, b).fit(X, y)
    for d in load_modes(a.modes)[0] if a.modes else ():
        dets[Path(a.modes).stem, d.backend, d.mode] = d
    res, pooled = {}, {}
    for path in a.logs:
        c = columns(path, a.cache, reference=True)
        has = np.r_[False, ~c["first"][1:]]
        refs = {"real": (c["real"], has), "correlative": (c["correlative"], c["correlative_valid"] & has)}
        for b in BACKENDS:
            ab, ok = beyond_noise(c[f"{b}_poses"], c["pose"], c["first"])
            refs[f"aberrance/{b}"] = (ab, ok & has)
        r = res[path.stem] = {f"n/{k}": [int(y[ok].sum()), int(ok.sum())] for k, (y, ok) in refs.items()}
        for (tr, b, m), d in dets.items():
            s = d.score(mode_matrix(m, c["scan"], c[f"{b}_diag"], c["first"], d.window))
            for rn, (y, ok) in refs.items():
                if rn.startswith("aberrance/") and rn != f"aberrance/{b}":
                    continue
                r[f"{tr}|{b}|{m}|{rn}"] = auc(y[ok], s[ok])
                p = pooled.setdefault(f"{tr}|{b}|{m}|{rn}", ([], []))
                p[0].append(y[ok])
                p[1].append(s[ok])
        print(path.stem, json.dumps(r), flush=True)
    res["pooled"] = {
        k: float(roc_auc_score(np.concatenate(y), np.concatenate(s))) for k, (y, s) in pooled.items()
    }
    print(json.dumps(res["pooled"], indent=1))
    if a.out:
        Path(a.out).write_text(json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    main()
