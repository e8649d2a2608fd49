"""The ceiling of a SLAM failure detector (issue 16 item 1): how well the world predicts a run's aberrance.

Usage::

    python benchmarks/ceiling.py --seeds 0,1,2,3,4 --runs 10 --cache /tmp/kruns/cache --out ceiling.md
    python benchmarks/ceiling.py --preset amsterdam --frames 600 --seeds 0 --runs 10 --cache DIR --no-gated

For every seed S, the world is the one of ``slamfd generate PRESET --seed S`` (the scene of its first
sequence, :func:`simulator.factory.sequence_scene`), and run r is the frames of ``slamfd generate PRESET
--seed S --noise-seed r`` (run 0: no noise seed, the dataset's own frames): the sensor noise, dropouts and
odometry noise change, the geometry, the route and the traffic do not. The script drives
``simulator.simulate.Simulator`` with the factory's seeds (``simulator.factory.sim_seed``) instead of
``slamfd generate``: it needs no labels, only scans, odometry and truth. ``--frames`` shortens the preset
(``load_spec(..., scale=frames / preset frames)``: a circuit keeps every section, each shortened).

Both backends (``slam.BACKENDS``) run over every run, over the whole sequence (``run_backend``), as
``slamfd slam-eval`` runs them. Per frame, aberrance is the displacement error above 15 cm. Reported per
seed and backend:

- the aberrant share of each run;
- the **ceiling ROC AUC against a fresh draw**: run 0 is the draw a detector is tested on (the dataset's
  frames), and the share of runs 1..K-1 aberrant at a frame (the world's aberrance probability, estimated
  from K-1 draws) is the score; beside it the same with 1 and 3 of those runs (the estimate rises with the
  runs it has: the true probability's AUC is above the K-1 figure);
- one run's translation error as the score of another run's aberrance, over every ordered pair (mean);
- APE (translation RMSE, no alignment) of run 0 plain, **gated by its own truth** (it skips the scan
  matcher on its own aberrant frames) and gated by the world's probability (the frames where at least half
  of runs 1..K-1 are aberrant: what a detector that knew the world, not this draw, would give).

``--cache DIR`` stores each world's runs (``runs_<preset>_<seed>.npz``: per backend the aberrance columns
(K, F, 4) of :func:`detector.slamdetect.aberrance_columns` and run 0's poses and diagnostics; run 0's
truth, odometry and times), which
``benchmarks/slamdetect.py --kruns DIR`` trains and tests the detectors on; a cached world is not run again,
and one cached with fewer than K runs gets only the missing draws (``--verify R`` first re-runs its draw R
and stops unless the cache matches the code to the bit).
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
BACKENDS = ("kiss-icp", "small-gicp")


def world(seed: int, preset: str = "kitti01", frames: int | None = None):
    """The first sequence of ``preset`` at dataset seed ``seed`` (shortened to ``frames``) and its scene."""
    from simulator.factory import sequence_scene
    from simulator.spec import load_spec

    spec = load_spec(preset, seed=seed)
    if frames is not None and frames != spec.sequences[0].frames:
        spec = load_spec(preset, seed=seed, scale=frames / spec.sequences[0].frames)
    seq = spec.sequences[0]
    return seq, sequence_scene(seq)


def run_seed(seq, run: int) -> int:
    """The simulation seed of run ``run``: that of ``slamfd generate --noise-seed run`` (run 0: none)."""
    from simulator.factory import sim_seed

    return sim_seed(seq.seed, None if run == 0 else run)


def world_and_noise(seed: int, preset: str = "kitti01"):
    """The scene of the preset's first sequence at dataset seed ``seed``, that dataset's simulation seed
    and its frame count (kept for older callers; see :func:`world`)."""
    seq, scene = world(seed, preset)
    return scene, run_seed(seq, 0), seq.frames


def noise_seed(base: int, run: int) -> int:
    """Run 0: ``base``; run r > 0: ``SeedSequence([base, r])``, as :func:`simulator.factory.sim_seed`
    derives a noise seed r's simulation seed from the sequence's own (``base``)."""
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
    ``loo``: the share of the other K-1 runs aberrant at a frame scoring run j's aberrance (mean over j);
    ``fresh``: the share of runs 1..K-1 aberrant scoring run 0's aberrance, and ``fresh_m`` (m -> AUC) the
    same with the share of runs 1..m only."""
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
    fresh = {}
    if K >= 2 and A[0].any() and not A[0].all():
        for m in sorted({1, min(3, K - 1), K - 1}):
            fresh[m] = float(roc_auc_score(A[0], A[1 : m + 1].mean(axis=0)))
    return {
        "pair_mean": float(np.mean(pair)) if pair else nan,
        "pair_min": float(np.min(pair)) if pair else nan,
        "pair_max": float(np.max(pair)) if pair else nan,
        "loo_mean": float(np.mean(loo)) if loo else nan,
        "fresh": fresh.get(K - 1, nan),
        "fresh_m": fresh,
    }


def cache_path(cache: str, preset: str, seed: int) -> str:
    return os.path.join(cache, f"runs_{preset}_{seed}.npz")


def one_run(seq, scene, r: int, backends=BACKENDS):
    """Run ``r`` of one world: its frames and, per backend, (aberrance columns (F, 4), poses, diagnostics)."""
    from detector.slamdetect import aberrance_columns, run_backend

    fr = simulate_run(scene, run_seed(seq, r), seq.frames)
    res = {}
    for b in backends:
        poses, diag = run_backend(b, fr)
        res[b] = (aberrance_columns(poses, fr.pose, fr.first), poses, diag)
    return fr, res


def make_runs(seq, scene, runs: int, backends=BACKENDS, log=print, have: dict | None = None) -> dict:
    """Simulate ``runs`` draws of one world and run every backend over each: a dict of arrays (see the
    module docstring, ``--cache``). ``have``: a cached dict of fewer runs, extended with the missing draws
    (runs ``len(have)`` to ``runs - 1``; the draws are independent, so the cached ones are kept)."""
    out: dict = {}
    start = 0
    if have is not None:
        out = {k: (list(v) if k.endswith("_errors") else v) for k, v in have.items()}
        start = min(len(out[f"{b}_errors"]) for b in backends)
        for b in backends:
            out[f"{b}_errors"] = out[f"{b}_errors"][:start]
    for r in range(start, runs):
        t0 = time.perf_counter()
        fr, res = one_run(seq, scene, r, backends)
        if r == 0:
            out.update(t=fr.t, pose=fr.pose, odom=fr.odom, first=fr.first)
        for b in backends:
            cols, poses, diag = res[b]
            out.setdefault(f"{b}_errors", []).append(cols)
            if r == 0:
                out[f"{b}_poses"], out[f"{b}_diag"] = poses, diag
        log(f"{seq.scene} seed {seq.seed} run {r}: {seq.frames} frames in {time.perf_counter() - t0:.0f} s")
    return {k: np.asarray(v) for k, v in out.items()}


def verify_run(seq, scene, runs: dict, r: int, backends=BACKENDS) -> dict:
    """Re-run cached draw ``r`` with the current code: per backend the largest absolute difference of its
    aberrance columns from the cached ones (0.0: the cache matches the code)."""
    _, res = one_run(seq, scene, r, backends)
    out = {}
    for b in backends:
        a, c = res[b][0], runs[f"{b}_errors"][r]
        same = np.isnan(a) == np.isnan(c)
        out[b] = float(np.nanmax(np.abs(a - c))) if same.all() else float("inf")
    return out


def load_runs(cache: str, preset: str, seed: int) -> dict:
    return dict(np.load(cache_path(cache, preset, seed)))


def gated_apes(seq, scene, runs: dict, backend: str, tol: float = TOL) -> tuple[float, float, float]:
    """Run 0's APE plain, gated by its own aberrant frames and gated by the other runs' probability."""
    from detector.slamdetect import run_backend
    from slam.metrics import ape_rmse

    fr = simulate_run(scene, run_seed(seq, 0), seq.frames)
    E = runs[f"{backend}_errors"][:, :, 0]
    own = np.nan_to_num(E[0]) > tol
    world_p = (np.nan_to_num(E[1:]) > tol).mean(axis=0)
    plain = ape_rmse(fr.t, runs[f"{backend}_poses"], fr.pose)
    g_own, _ = run_backend(backend, fr, gate=own)
    g_world, _ = run_backend(backend, fr, gate=world_p >= 0.5)
    return plain, ape_rmse(fr.t, g_own, fr.pose), ape_rmse(fr.t, g_world, fr.pose)


HEADER = [
    "| seed | backend | aberrant @15 cm per run (%) | ceiling AUC, run i -> run j: mean [min, max] | "
    "ceiling AUC, other runs' share | ceiling AUC vs the fresh draw (run 0): 1 / 3 / K-1 runs | "
    "APE plain (m) | APE gated by own truth (m) | APE gated by the world (m) |",
    "|---|---|---|---|---|---|---|---|---|",
]


def row(seed: int, name: str, runs: dict, apes=None, tol: float = TOL) -> str:
    """One Markdown row of the ceiling table (``detector.slamdetect.read_ceiling`` reads columns 1-5)."""
    E = runs[f"{name}_errors"][:, :, 0]
    c = ceiling_auc(list(E), tol)
    shares = " / ".join(f"{100 * np.nanmean(e > tol):.1f}" for e in E)
    fresh = " / ".join(f"{v:.3f}" for v in c["fresh_m"].values())
    a = ["", "", ""] if apes is None else [f"{v:.2f}" for v in apes]
    return (
        f"| {seed} | {name} | {shares} | {c['pair_mean']:.3f} [{c['pair_min']:.3f}, {c['pair_max']:.3f}] | "
        f"{c['loo_mean']:.3f} | {fresh} | {a[0]} | {a[1]} | {a[2]} |"
    )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--preset", default="kitti01")
    p.add_argument("--seeds", default="0,1,2,3,4")
    p.add_argument("--runs", type=int, default=10, help="K: draws of each world (run 0 the dataset's)")
    p.add_argument("--frames", type=int, default=None, help="frames of the sequence (default the preset's)")
    p.add_argument("--backends", default=",".join(BACKENDS))
    p.add_argument("--cache", default=None, help="folder for the runs (read when there, written when not)")
    p.add_argument("--no-gated", action="store_true", help="skip the gated APE runs")
    p.add_argument(
        "--verify",
        type=int,
        default=None,
        metavar="R",
        help="re-run cached draw R of each cached world and stop unless it matches to the bit",
    )
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    backends = tuple(args.backends.split(","))

    def log(m):
        print(m, file=sys.stderr, flush=True)

    lines = [
        f"# Ceiling: {args.runs} runs of independent sensor and odometry noise over one world per seed "
        f"({args.preset})",
        "",
        *HEADER,
    ]
    for seed in [int(s) for s in args.seeds.split(",") if s]:
        seq, scene = world(seed, args.preset, args.frames)
        path = cache_path(args.cache, args.preset, seed) if args.cache else None
        have = load_runs(args.cache, args.preset, seed) if path and os.path.exists(path) else None
        if have is not None and args.verify is not None:
            diff = verify_run(seq, scene, have, args.verify, backends)
            log(f"seed {seed}: cached run {args.verify} re-run, largest difference {diff}")
            if any(v != 0.0 for v in diff.values()):
                raise SystemExit(f"seed {seed}: cached run {args.verify} differs from the code's: {diff}")
        if have is not None and min(len(have[f"{b}_errors"]) for b in backends) >= args.runs:
            runs = {k: (v[: args.runs] if k.endswith("_errors") else v) for k, v in have.items()}
        else:
            runs = make_runs(seq, scene, args.runs, backends, log, have=have)
            if path:
                os.makedirs(args.cache, exist_ok=True)
                np.savez(path, **runs)
        for name in backends:
            apes = None if args.no_gated else gated_apes(seq, scene, runs, name)
            lines.append(row(seed, name, runs, apes))
            log(lines[-1])
    text = "\n".join(lines) + "\n"
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
