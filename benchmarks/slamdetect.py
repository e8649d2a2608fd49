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

The training label: ``--snap-back favorable`` (the default, the ``aberrance/<backend>`` rule's) or
``aberrant`` (a frame's own error alone, Table IV's count), at ``--label-tolerance`` metres (default 0.15,
the metric's; every reported figure stays at 15 cm). ``--select`` chooses among label candidates without a
test seed: per backend and candidate, the mode fitted on the train worlds and calibrated on the
calibration worlds (its good frames kept there), and a cross-validation over the kitti01 worlds of both
(each world held out in turn, calibrated on another, fitted on the rest)::

    python benchmarks/slamdetect.py --kruns DIR --train kitti01:5,kitti01:6,amsterdam:0 \
        --calibrate kitti01:7 --select favorable:0.15,aberrant:0.15,aberrant:0.12 --out sel.md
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


def _labels_errors(c, b, snap_back="favorable", label_tolerance=0.15):
    from detector.slamdetect import aberrance_columns, aberrance_labels

    ab = aberrance_columns(c[f"{b}_poses"], c["pose"], c["first"])
    return aberrance_labels(ab, b, label_tolerance, snap_back), ab[:, :2]


def evaluate(data, train, calib, test, margin, out, gate=("small-gicp",), save=None, snap_back="favorable",
             label_tolerance=0.15, train_odometry=("sim",)):  # fmt: skip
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
                for odo in train_odometry:
                    c = _load(data, s, odo)
                    y, _ = _labels_errors(c, b, snap_back, label_tolerance)
                    Xs.append(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"]))
                    ys.append(y)
            det = ModeDetector(mode, b).fit(np.vstack(Xs), np.concatenate(ys))
            sc, er, fi = [], [], []
            for s, odo in ((s, odo) for s in calib for odo in train_odometry):
                c = _load(data, s, odo)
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
        if tuple(train_odometry) != ("sim",):
            about["odometry"] = list(train_odometry)
        if (snap_back, label_tolerance) != ("favorable", 0.15):  # the default's file stays as it was
            about |= {"snap_back": snap_back, "label_tolerance": label_tolerance}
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


def evaluate_kruns(cache, train, calib, test, margin, out, modes=("scan",), save=None, snap_back="favorable",
                   label_tolerance=0.15, targets=("draw", "probability")):  # fmt: skip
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
            for target in targets:
                Xs, ys = [], []
                for w in train:
                    c = worlds[w]
                    Xs.append(mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"]))
                    ab = c[f"{b}_errors"]
                    ys.append(
                        aberrance_labels(ab[0], b, label_tolerance, snap_back)
                        if target == "draw"
                        else aberrance_probability(ab, b, label_tolerance, snap_back)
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
            for target in targets:
                rs = [r for r in summary if r[:3] == [b, mode, target]]
                auc = np.array([r[6] for r in rs])
                ceil = np.array([r[7] for r in rs])
                ok = sum(r[8] <= TARGETS[mode] and r[9] >= GOOD[mode] for r in rs)
                goal = f"<= {100 * TARGETS[mode]:.1f} % aberrant, >= {100 * GOOD[mode]:.0f} % good"
                lines.append(f"| {b} | {mode} | {target} | {np.median(auc):.3f} / {auc.min():.3f} | "
                             f"{np.median(ceil):.3f} / {ceil.min():.3f} | {ok} of {len(rs)} "
                             f"({goal}) |")  # fmt: skip
    print("\n".join(lines[-2 - len(targets) * len(BACKENDS) * len(modes) :]), flush=True)
    if save:
        from detector.slamdetect import save_modes

        about = {"trained_on": f"worlds {train} (K-run caches)", "calibrated_on": f"worlds {calib}",
                 "margin": margin, "targets": TARGETS}  # fmt: skip
        if (snap_back, label_tolerance) != ("favorable", 0.15):  # the default's file stays as it was
            about |= {"snap_back": snap_back, "label_tolerance": label_tolerance}
        save_modes(save, dets, about)
    text = "\n".join(lines) + "\n"
    if out:
        with open(out, "w") as fh:
            fh.write(text)
    return summary


def select_label(cache, train, calib, candidates, margin, out, mode="backend"):
    """Label candidates ``(snap_back, label_tolerance)`` compared on the train and calibration worlds only.

    Per backend and candidate: fitted on ``train`` (run 0's labels), calibrated on ``calib`` at ``margin``
    of the target, and read on the calibration worlds (ROC AUC, aberrant and good frames kept, snap-back
    frames kept); then a cross-validation over the kitti01 worlds of ``train`` and ``calib``: each world h
    held out in turn, the threshold calibrated on another world c, the mode fitted on the others (with the
    non-kitti01 training worlds), the figures read on h. The candidate chosen is the one with the most
    (backend, fold) cases within the keep target (<= 3 % aberrant, >= 60 % good), ties to the larger mean
    share of good frames kept on the calibration worlds.
    """
    from detector.slamdetect import (
        ModeDetector,
        aberrance_labels,
        calibrate,
        kept_shares,
        mode_matrix,
        roc_auc,
    )

    worlds = {w: kruns_features(cache, *w) for w in {*train, *calib}}
    kit = sorted(w for w in {*train, *calib} if w[0] == "kitti01")
    other = [w for w in train if w[0] != "kitti01"]
    X = {(b, w): mode_matrix(mode, c["scan"], c.get(f"{b}_diag"), c["first"]) for w, c in worlds.items()
         for b in BACKENDS}  # fmt: skip

    def err(w, b):
        return worlds[w][f"{b}_errors"][0]

    def fit_cal(b, cand, fit_on, cal_on):
        y = [aberrance_labels(err(w, b), b, cand[1], cand[0]) for w in fit_on]
        det = ModeDetector(mode, b).fit(np.vstack([X[b, w] for w in fit_on]), np.concatenate(y))
        det.threshold = calibrate(np.concatenate([det.score(X[b, w]) for w in cal_on]),
                                  np.vstack([err(w, b)[:, :2] for w in cal_on]),
                                  np.concatenate([worlds[w]["first"] for w in cal_on]),
                                  margin * TARGETS[mode])  # fmt: skip
        return det

    def read(det, b, w):
        e, fi = err(w, b), worlds[w]["first"]
        sc = det.score(X[b, w])
        from slam.metrics import keep_rule

        keep = keep_rule(np.where(sc <= det.threshold, 1, -1), fi)
        ab = np.nan_to_num(e[:, 0]) > 0.15
        snap = ab & ~(np.fmin(e[:, 0], np.nan_to_num(e[:, 2], nan=np.inf)) > 0.15)
        abk, gk = kept_shares(sc, det.threshold, e[:, :2], fi)
        return roc_auc(sc, e[:, :2]), abk, gk, int((keep & ab).sum()), int(ab.sum()), int((keep & snap).sum())

    lines = ["| backend | candidate | fitted on | calibrated on | read on | ROC AUC | aberrant kept | "
             "good kept | snap-backs kept |", "|" + "---|" * 9]  # fmt: skip
    score = {}
    for cand in candidates:
        n_ok, cal_good = 0, []
        for b in BACKENDS:
            cases = [(list(train), list(calib), w) for w in calib]
            cases += [
                ([*(k for k in kit if k not in (h, c)), *other], [c], h) for h in kit for c in kit if c != h
            ]
            for i, (fit_on, cal_on, h) in enumerate(cases):
                det = fit_cal(b, cand, fit_on, cal_on)
                auc, abk, gk, nk, na, nsnap = read(det, b, h)
                if i < len(calib):
                    cal_good.append(gk)
                else:
                    n_ok += abk <= TARGETS[mode] and gk >= GOOD[mode]
                name = "/".join(f"{p}:{s}" for p, s in fit_on)
                lines.append(f"| {b} | {cand[0]} {cand[1]:.2f} | {name} | "
                             f"{'/'.join(f'{p}:{s}' for p, s in cal_on)} | {h[0]}:{h[1]} | {auc:.3f} | "
                             f"{100 * abk:.2f} % ({nk} of {na}) | {100 * gk:.1f} % | {nsnap} |")  # fmt: skip
                print(lines[-1], flush=True)
        score[cand] = (n_ok, float(np.mean(cal_good)))
    lines += ["", "| candidate | CV cases within the keep target | mean good kept on the calibration "
              "worlds |", "|---|---|---|"]  # fmt: skip
    for cand, (n_ok, g) in score.items():
        lines.append(
            f"| {cand[0]} {cand[1]:.2f} | {n_ok} of {2 * len(kit) * (len(kit) - 1)} | {100 * g:.1f} % |"
        )
    best = max(candidates, key=lambda c: score[c])
    lines.append(f"\nchosen: --snap-back {best[0]} --label-tolerance {best[1]}")
    print("\n".join(lines[-len(candidates) - 4 :]), flush=True)
    if out:
        with open(out, "w") as fh:
            fh.write("\n".join(lines) + "\n")
    return best, score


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
    ap.add_argument("--targets", default="draw,probability", help="with --kruns: draw, probability or both")
    ap.add_argument("--snap-back", default="favorable", choices=("favorable", "aberrant"),
                    help="how the training label counts a snap-back frame")  # fmt: skip
    ap.add_argument(
        "--label-tolerance", type=float, default=0.15, help="metres: the training label's tolerance"
    )
    ap.add_argument("--select", default="", help="with --kruns: label candidates SNAP:TOL,... (no test seed)")
    ap.add_argument(
        "--train-odometry",
        default="sim",
        help="odometries whose runs the detectors are fitted and calibrated on: sim, intel or sim,intel",
    )
    a = ap.parse_args(argv)
    train_odometry = tuple(a.train_odometry.split(","))
    if not train_odometry or set(train_odometry) - set(ODOMETRIES):
        ap.error(f"--train-odometry: give some of {', '.join(ODOMETRIES)}, not {a.train_odometry!r}")
    if a.kruns:

        def worlds(t):
            return [_world(x) for x in t.split(",") if x]

        if a.select:
            cands = [(x.split(":")[0], float(x.split(":")[1])) for x in a.select.split(",") if x]
            select_label(a.kruns, worlds(a.train), worlds(a.calibrate), cands, a.margin, a.out)
            return
        evaluate_kruns(a.kruns, worlds(a.train), worlds(a.calibrate), worlds(a.test), a.margin, a.out,
                       tuple(a.modes.split(",")), a.save_modes or None, a.snap_back, a.label_tolerance,
                       tuple(a.targets.split(",")))  # fmt: skip
        return

    def ints(t):
        return [int(x) for x in t.split(",") if x]

    for s in ints(a.features):
        features(a.data, s)
    if a.test or a.save_modes:
        evaluate(a.data, ints(a.train), ints(a.calibrate), ints(a.test), a.margin, a.out,
                 [g for g in a.gate.split(",") if g], a.save_modes or None, a.snap_back, a.label_tolerance,
                 train_odometry)  # fmt: skip


if __name__ == "__main__":
    main()
