"""The two-mode SLAM failure detector on kitti01 (issue 16 item 3): train, calibrate, test.

Usage::

    slamfd generate kitti01 --seed S --out /tmp/k01/k01_S.h5      # for every seed used
    python benchmarks/slamdetect.py --features 0,1,2 --data /tmp/k01     # per-seed columns, cached
    python benchmarks/slamdetect.py --train 5,6 --calibrate 7 --test 0,1,2,3,4 --data /tmp/k01 --out r.md

Per seed and odometry (``sim``: the dataset's own white-noise odometry; ``intel``: an Intel-like error,
:func:`detector.slamdetect.intel_like_odometry`, over the same scans and truth), the cache holds the scan
columns and, per backend, the plain run's poses and diagnostics. Models are trained on the train seeds'
``sim`` odometry (labels: the ``aberrance/<backend>`` rule on the run's own aberrance), thresholds
calibrated on the calibration seeds at a share of the target (``--margin``), and every test seed is
reported with both odometries: ROC AUC against the backend's aberrance at 15 cm, the shares of aberrant
estimates and of good frames kept, and the APE plain, gated by the detector and gated by the truth.

With K runs per world (``benchmarks/ceiling.py --cache DIR``), one draw against the probability::

    python benchmarks/ceiling.py --seeds 5,6,7 --runs 10 --no-gated --cache DIR        # and 0-4, the tests
    python benchmarks/slamdetect.py --kruns DIR --train kitti01:5,kitti01:6 --calibrate kitti01:7 \
        --test 0,1,2,3,4 --out k.md

Every world's run 0 (the frames of ``slamfd generate``, no ``--noise-seed``) gives the features (cached
as ``scan_<preset>_<seed>.npz`` beside the runs) and the draw the detector is tested and calibrated on.
Each mode is fitted twice on the same frames: on run 0's ``aberrance/<backend>`` labels (``draw``) and on
the share of the K runs so labeled (``probability``, :func:`detector.slamdetect.aberrance_probability`).
Each test seed's row carries the ceiling: the ROC AUC of the share of runs 1..K-1 aberrant against run
0's aberrance (:func:`ceiling.ceiling_auc`, ``fresh``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402

BACKENDS = ("kiss-icp", "small-gicp")
ODOMETRIES = ("sim", "intel")
TARGETS = {"scan": 0.034, "backend": 0.03}
#: The share of good frames each mode's keep target asks to keep (issue 16).
GOOD = {"scan": 0.40, "backend": 0.60}


def _cache(data, seed, odo):
    return os.path.join(data, "cache", f"k01_{seed}_{odo}.npz")


def features(data: str, seed: int) -> None:
    """Compute and cache one seed's columns and plain runs, for both odometries."""
    from detector.experiments.slameval import load_frames
    from detector.slamdetect import intel_like_odometry, run_backend, scan_columns

    os.makedirs(os.path.join(data, "cache"), exist_ok=True)
    frames = load_frames(os.path.join(data, f"k01_{seed}.h5"))
    for odo in ODOMETRIES:
        path = _cache(data, seed, odo)
        if os.path.exists(path):
            continue
        t0 = time.perf_counter()
        odom = frames.odom if odo == "sim" else intel_like_odometry(frames.pose, frames.first, 1000 + seed)
        cols, _ = scan_columns(frames, odom)
        out = {"scan": cols, "odom": odom, "pose": frames.pose, "first": frames.first, "t": frames.t}
        for b in BACKENDS:
            poses, diag = run_backend(b, frames, odom)
            out[f"{b}_poses"], out[f"{b}_diag"] = poses, diag
        np.savez(path, **out)
        print(f"seed {seed} {odo}: {time.perf_counter() - t0:.0f} s", flush=True)


def _load(data, seed, odo):
    return dict(np.load(_cache(data, seed, odo)))


def _labels_errors(c, b):
    from detector.slamdetect import aberrance_columns, aberrance_labels

    ab = aberrance_columns(c[f"{b}_poses"], c["pose"], c["first"])
    return aberrance_labels(ab, b), ab[:, :2]


def evaluate(data, train, calib, test, margin, out, gate=("small-gicp",), save=None):
    from detector.experiments.slameval import Sequence, load_frames
    from detector.slamdetect import MODES, ModeDetector, kept_shares, mode_matrix, roc_auc, run_backend
    from slam.metrics import ape_rmse

    lines = ["| backend | mode | odometry | seed | aberrant | ROC AUC | aberrant kept | good kept | "
             "APE plain | APE gated | APE truth-gated |", "|" + "---|" * 11]  # fmt: skip
    summary, dets, truth_gated = [], [], {}
    for b in BACKENDS:
        for mode in MODES:
            Xs, ys = [], []
            for s in train:
                c = _load(data, s, "sim")
                y, _ = _labels_errors(c, b)
                Xs.append(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"]))
                ys.append(y)
            det = ModeDetector(mode, b).fit(np.vstack(Xs), np.concatenate(ys))
            sc, er, fi = [], [], []
            for s in calib:
                c = _load(data, s, "sim")
                sc.append(det.score(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"])))
                er.append(_labels_errors(c, b)[1])
                fi.append(c["first"])
            from detector.slamdetect import calibrate

            det.threshold = calibrate(np.concatenate(sc), np.vstack(er), np.concatenate(fi),
                                      margin * TARGETS[mode])  # fmt: skip
            dets.append(det)
            for odo in ODOMETRIES:
                for s in test:
                    c = _load(data, s, odo)
                    _, err = _labels_errors(c, b)
                    score = det.score(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"]))
                    auc = roc_auc(score, err)
                    abk, gk = kept_shares(score, det.threshold, err, c["first"])
                    ape = [ape_rmse(c["t"], c[f"{b}_poses"], c["pose"]), np.nan, np.nan]
                    if b in gate and odo == "sim":  # the gated runs with the dataset's own odometry only
                        fr = load_frames(os.path.join(data, f"k01_{s}.h5"))
                        fr = Sequence(fr.t, fr.pose, c["odom"], fr.first, fr.scans, fr.family)
                        g, _ = run_backend(b, fr, c["odom"], gate=score > det.threshold)
                        if (b, s) not in truth_gated:
                            o, _ = run_backend(b, fr, c["odom"], gate=np.nan_to_num(err[:, 0]) > 0.15)
                            truth_gated[b, s] = ape_rmse(c["t"], o, c["pose"])
                        ape[1], ape[2] = ape_rmse(c["t"], g, c["pose"]), truth_gated[b, s]
                    n_ab = int((np.nan_to_num(err[:, 0]) > 0.15).sum())
                    row = [b, mode, odo, s, n_ab, auc, abk, gk, *ape]
                    summary.append(row)
                    lines.append("| " + " | ".join(_fmt(v) for v in row) + " |")
                    print(lines[-1], flush=True)
    if save:
        from detector.slamdetect import save_modes

        about = {"trained_on": f"kitti01 seeds {train}", "calibrated_on": f"kitti01 seeds {calib}",
                 "margin": margin, "targets": TARGETS}  # fmt: skip
        save_modes(save, dets, about)
    text = "\n".join(lines) + "\n"
    if out:
        with open(out, "w") as fh:
            fh.write(text)
    return summary


def _ceiling_module():
    import importlib.util

    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "ceiling.py")
    spec = importlib.util.spec_from_file_location("slamfd_bench_ceiling", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _world(text: str) -> tuple[str, int]:
    """``PRESET:SEED`` or ``SEED`` (kitti01)."""
    preset, _, seed = text.rpartition(":")
    return preset or "kitti01", int(seed)


def kruns_features(cache: str, preset: str, seed: int) -> dict:
    """One cached world's runs and run 0's scan columns (computed and cached when missing)."""
    from detector.slamdetect import scan_columns

    ceiling = _ceiling_module()
    runs = ceiling.load_runs(cache, preset, seed)
    path = os.path.join(cache, f"scan_{preset}_{seed}.npz")
    if not os.path.exists(path):
        t0 = time.perf_counter()
        seq, scene = ceiling.world(seed, preset, len(runs["t"]))
        fr = ceiling.simulate_run(scene, ceiling.run_seed(seq, 0), seq.frames)
        if not np.array_equal(fr.pose, runs["pose"]) or not np.array_equal(fr.odom, runs["odom"]):
            raise RuntimeError(f"{preset} seed {seed}: run 0 differs from the cached one")
        np.savez(path, scan=scan_columns(fr)[0])
        print(f"{preset} seed {seed}: scan columns in {time.perf_counter() - t0:.0f} s", flush=True)
    runs["scan"] = np.load(path)["scan"]
    return runs


def evaluate_kruns(cache, train, calib, test, margin, out, modes=("scan",), save=None):
    """Each mode fitted on one draw and on the K-run probability; tested on run 0 of every test world."""
    from detector.slamdetect import (
        ModeDetector,
        aberrance_labels,
        aberrance_probability,
        calibrate,
        kept_shares,
        mode_matrix,
        roc_auc,
    )

    ceiling = _ceiling_module()
    worlds = {w: kruns_features(cache, *w) for w in {*train, *calib, *test}}
    lines = ["| backend | mode | target | world | seed | aberrant | ROC AUC | ceiling AUC | aberrant kept | "
             "good kept | ceiling good kept |", "|" + "---|" * 11]  # fmt: skip
    summary, dets = [], []
    for b in BACKENDS:
        for mode in modes:
            for target in ("draw", "probability"):
                Xs, ys = [], []
                for w in train:
                    c = worlds[w]
                    Xs.append(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"]))
                    ab = c[f"{b}_errors"]
                    ys.append(
                        aberrance_labels(ab[0], b) if target == "draw" else aberrance_probability(ab, b)
                    )
                det = ModeDetector(mode, b).fit(np.vstack(Xs), np.concatenate(ys))
                sc, er, fi = [], [], []
                for w in calib:
                    c = worlds[w]
                    sc.append(det.score(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"])))
                    er.append(c[f"{b}_errors"][0][:, :2])
                    fi.append(c["first"])
                det.threshold = calibrate(np.concatenate(sc), np.vstack(er), np.concatenate(fi),
                                          margin * TARGETS[mode])  # fmt: skip
                dets.append(det)
                for w in test:
                    c = worlds[w]
                    err = c[f"{b}_errors"][0][:, :2]
                    score = det.score(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"]))
                    abk, gk = kept_shares(score, det.threshold, err, c["first"])
                    ceil = ceiling.ceiling_auc(list(c[f"{b}_errors"][:, :, 0]))["fresh"]
                    # the world's probability (runs 1..K-1) as the score, its threshold set on this very
                    # draw: the good frames a detector of the world could keep within the target
                    world_p = (np.nan_to_num(c[f"{b}_errors"][1:, :, 0]) > 0.15).mean(axis=0)
                    th = calibrate(world_p, err, c["first"], TARGETS[mode])
                    ceil_gk = kept_shares(world_p, th, err, c["first"])[1]
                    n_ab = int((np.nan_to_num(err[:, 0]) > 0.15).sum())
                    row = [b, mode, target, w[0], w[1], n_ab, roc_auc(score, err), ceil, abk, gk, ceil_gk]
                    summary.append(row)
                    lines.append("| " + " | ".join(_fmt(v) for v in row) + " |")
                    print(lines[-1], flush=True)
    lines += ["", "| backend | mode | target | ROC AUC median / worst | ceiling median / worst | "
              "seeds within the keep target |", "|---|---|---|---|---|---|"]  # fmt: skip
    for b in BACKENDS:
        for mode in modes:
            for target in ("draw", "probability"):
                rs = [r for r in summary if r[:3] == [b, mode, target]]
                auc = np.array([r[6] for r in rs])
                ceil = np.array([r[7] for r in rs])
                ok = sum(r[8] <= TARGETS[mode] and r[9] >= GOOD[mode] for r in rs)
                goal = f"<= {100 * TARGETS[mode]:.1f} % aberrant, >= {100 * GOOD[mode]:.0f} % good"
                lines.append(f"| {b} | {mode} | {target} | {np.median(auc):.3f} / {auc.min():.3f} | "
                             f"{np.median(ceil):.3f} / {ceil.min():.3f} | {ok} of {len(rs)} "
                             f"({goal}) |")  # fmt: skip
    print("\n".join(lines[-2 - 2 * len(BACKENDS) * len(modes) :]), flush=True)
    if save:
        from detector.slamdetect import save_modes

        about = {"trained_on": f"worlds {train} (K-run caches)", "calibrated_on": f"worlds {calib}",
                 "margin": margin, "targets": TARGETS}  # fmt: skip
        save_modes(save, dets, about)
    text = "\n".join(lines) + "\n"
    if out:
        with open(out, "w") as fh:
            fh.write(text)
    return summary


def _fmt(v):
    if isinstance(v, float):
        return "nan" if v != v else f"{v:.3f}"
    return str(v)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="/tmp/k01")
    ap.add_argument("--features", default="")
    ap.add_argument("--train", default="5,6")
    ap.add_argument("--calibrate", default="7")
    ap.add_argument("--test", default="")
    ap.add_argument("--margin", type=float, default=0.75, help="calibrate at this share of each target")
    ap.add_argument("--gate", default="small-gicp", help="backends whose gated runs (APE) are made ('' none)")
    ap.add_argument("--out", default="")
    ap.add_argument("--save-modes", default="", help="write the fitted detectors here (slam-eval --modes)")
    ap.add_argument(
        "--kruns", default="", help="a benchmarks/ceiling.py --cache folder: one draw vs probability"
    )
    ap.add_argument("--modes", default="scan", help="with --kruns: the modes to fit (scan,backend)")
    a = ap.parse_args(argv)
    if a.kruns:

        def worlds(t):
            return [_world(x) for x in t.split(",") if x]

        evaluate_kruns(a.kruns, worlds(a.train), worlds(a.calibrate), worlds(a.test), a.margin, a.out,
                       tuple(a.modes.split(",")), a.save_modes or None)  # fmt: skip
        return

    def ints(t):
        return [int(x) for x in t.split(",") if x]

    for s in ints(a.features):
        features(a.data, s)
    if a.test or a.save_modes:
        evaluate(a.data, ints(a.train), ints(a.calibrate), ints(a.test), a.margin, a.out, a.gate.split(","),
                 a.save_modes or None)  # fmt: skip


if __name__ == "__main__":
    main()
