"""The ceiling of a SLAM failure detector (issue 16 item 1): how well does one run's per-frame aberrance
predict another's over the same world?

Usage::

    python benchmarks/ceiling.py --seeds 0,1 --runs 3 --out ceiling.md [--frames 1101]

For every seed S, the world is the one of ``slamfd generate kitti01 --seed S`` (the kitti01-like scene
built from the sequence seed the spec derives from S), and run r simulates it with the noise seed of that
dataset for r = 0 (the same frames as the generated dataset) and with independent noise seeds for r > 0
(``SeedSequence([sim_seed, r])``): the sensor noise, dropouts and odometry noise change, the geometry,
the route and the traffic do not. The factory ties the two together (the simulation seed is derived from
the scene seed, ``simulator.factory.sim_seed``), so this script drives ``simulator.simulate.Simulator``
directly instead of ``slamfd generate``: it needs no labels, only scans, odometry and truth.

Both backends (``slam.BACKENDS``) run over every run (detector/experiments/slameval.py's
``run_backend``). Per frame, aberrance is the displacement error above 15 cm. Reported per seed and
backend:

- the aberrant share of each run;
- the **ceiling ROC AUC**: one run's translation error as the score of another run's aberrance, over
  every ordered pair of runs (mean and range), and the K-1 other runs' aberrance probability as the score
  (leave one run out);
- APE (translation RMSE, no alignment) plain and **gated by the truth** (the run skips the scan matcher on
  its own aberrant frames), and gated by *another* run's aberrant frames (what a detector that knew the
  world's hard frames, but not this run's noise, would give).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

# run as a script, this folder is first on sys.path, and its slam.py would shadow the slam package
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402

TOL = 0.15


def world_and_noise(seed: int, preset: str = "kitti01"):
    """The scene of the preset's single sequence at dataset seed ``seed`` and that dataset's noise seed."""
    from scenes import make_scene
    from simulator.factory import family_params, sim_seed
    from simulator.spec import load_spec

    spec = load_spec(preset, seed=seed)
    seq = spec.sequences[0]
    return make_scene(seq.scene, seed=seq.seed, **family_params(seq)), sim_seed(seq.seed), seq.frames


def noise_seed(base: int, run: int) -> int:
    """Run 0: the dataset's own noise seed; run r > 0: an independent one."""
    if run == 0:
        return int(base)
    return int(np.random.SeedSequence([int(base), int(run)]).generate_state(1)[0])


def simulate_run(scene, seed: int, frames: int):
    """slam-eval's frames (detector.experiments.slameval.Sequence) of one run."""
    from detector.experiments.slameval import Sequence
    from simulator.simulate import Simulator

    t, pose, odom, scans = [], [], [], []
    for f in Simulator(scene).frames(seed=seed, frames=frames):
        t.append(f.t)
        pose.append(f.pose)
        odom.append(f.odom)
        scans.append(np.asarray(f.xy, dtype=np.float64))
    first = np.zeros(len(t), bool)
    first[0] = True
    return Sequence(np.asarray(t), np.asarray(pose), np.asarray(odom), first, scans)


def ceiling_auc(errors: list[np.ndarray], tol: float = TOL) -> dict:
    """Ceiling ROC AUCs from the translation errors (F,) of K >= 2 runs (NaN on frames without one).

    ``pair``: run i's error scoring run j's aberrance (error > tol), for every ordered pair i != j;
    ``loo``: the share of the other K-1 runs aberrant at a frame scoring run j's aberrance."""
    from sklearn.metrics import roc_auc_score

    E = np.vstack(errors)
    ok = np.isfinite(E).all(axis=0)
    E = E[:, ok]
    A = E > tol
    K = len(E)
    pair, loo = [], []
    for j in range(K):
        if A[j].all() or not A[j].any():
            continue
        for i in range(K):
            if i != j:
                pair.append(roc_auc_score(A[j], E[i]))
        others = np.delete(A, j, axis=0).mean(axis=0)
        loo.append(roc_auc_score(A[j], others))
    nan = float("nan")
    return {
        "pair_mean": float(np.mean(pair)) if pair else nan,
        "pair_min": float(np.min(pair)) if pair else nan,
        "pair_max": float(np.max(pair)) if pair else nan,
        "loo_mean": float(np.mean(loo)) if loo else nan,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="0,1,2,3,4")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--frames", type=int, default=None, help="frames per run (default the preset's)")
    p.add_argument("--backends", default="kiss-icp,small-gicp")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)

    from detector.experiments.slameval import make_backends, run_backend
    from slam.displacement import displacement_errors
    from slam.metrics import ape_rmse

    def log(m):
        print(m, file=sys.stderr, flush=True)

    lines = [
        f"# Ceiling: {args.runs} runs of independent sensor and odometry noise over one world per seed",
        "",
        "| seed | backend | aberrant @15 cm per run (%) | ceiling AUC, run i -> run j: mean [min, max] | "
        "ceiling AUC, other runs' share | APE plain (m) | APE gated by own truth (m) | "
        "APE gated by another run's aberrance (m) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for seed in [int(s) for s in args.seeds.split(",")]:
        scene, base, frames = world_and_noise(seed)
        frames = args.frames or frames
        runs = []
        for r in range(args.runs):
            t0 = time.perf_counter()
            runs.append(simulate_run(scene, noise_seed(base, r), frames))
            log(f"seed {seed} run {r}: {frames} frames simulated in {time.perf_counter() - t0:.0f} s")
        for name in args.backends.split(","):
            errs, ape, ape_own, ape_other = [], [], [], []
            for fr in runs:
                (b,) = make_backends([name])
                plain, _, _ = run_backend(b, fr)
                e = displacement_errors(plain, fr.pose, fr.first)[:, 0]
                errs.append(e)
                ape.append(ape_rmse(fr.t, plain, fr.pose))
                (b,) = make_backends([name])
                own, _, _ = run_backend(b, fr, gate=np.nan_to_num(e) > TOL)
                ape_own.append(ape_rmse(fr.t, own, fr.pose))
            for r, fr in enumerate(runs):  # gated by the next run's aberrant frames
                other = errs[(r + 1) % len(runs)]
                (b,) = make_backends([name])
                g, _, _ = run_backend(b, fr, gate=np.nan_to_num(other) > TOL)
                ape_other.append(ape_rmse(fr.t, g, fr.pose))
            c = ceiling_auc(errs)
            shares = " / ".join(f"{100 * np.nanmean(e > TOL):.1f}" for e in errs)

            def mr(v):
                return f"{np.mean(v):.2f} [{np.min(v):.2f}, {np.max(v):.2f}]"

            lines.append(
                f"| {seed} | {name} | {shares} | {c['pair_mean']:.3f} [{c['pair_min']:.3f}, "
                f"{c['pair_max']:.3f}] | {c['loo_mean']:.3f} | {mr(ape)} | {mr(ape_own)} | {mr(ape_other)} |"
            )
            log(lines[-1])
    text = "\n".join(lines) + "\n"
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
