"""The ceiling of the real-log label (issue 16 item 1): how well one run of the label predicts another.

Usage::

    python benchmarks/ceiling_logs.py LOG [LOG ...] --runs 10 --cache DIR --out ceiling_logs.md
    python benchmarks/ceiling_logs.py LOG ... --prior log        # the label exactly as import-carmen makes it

LOG is a CARMEN log as ``slamfd import-carmen`` takes it (plain, ``.gz`` or a one-file ``.zip``); the script
reads it as the import does (:func:`realdata.carmen.read_log` with the import's defaults, the odometry of
``--odometry auto``, the laser mount's position as the sensor origin) and computes the real label
(:func:`realdata.labels.label_signals`, then the default label rule) K times, run r with
``RealLabelConfig(seed=r)``: run 0 is the label of the import itself.

The label's randomness is the start of its reference matcher: where the prior equals the reference (the log's
odometry is its corrected poses, as in Killian's and Örebro's records), the prior is perturbed by seeded noise
of the platform's odometry uncertainty (``RealLabelConfig.odom_noise``). ``--prior``:

- ``reference`` (default): every log's prior is drawn about the corrected relative pose (the label computed
  with ``odom = poses``), as the label does for a log without an odometry of its own; the K runs are K
  independent starts within the odometry uncertainty, the real-log twin of the simulator's K noise draws;
- ``log``: the log's own odometry, exactly the import's label. Where that odometry is not the corrected poses
  the seed is never read, so the K runs are identical and the script runs the log once.

Only ``match`` depends on the start: ``crb`` and ``ambiguity`` read the scan, the map and the corrected
relative pose. Runs 1..K-1 therefore replay run 0's ``crb`` and ``ambiguity`` values call by call
(``--no-replay`` computes them again, for a check that the replay changes nothing).

Reported per log (per log where run 0 has at least ``--min-failures`` failures, the others pooled):

- failures per run (run 0, and the mean [min, max] over the runs);
- ROC AUC of one run's label (the 0/1 failure as the score) against another's, over every ordered pair:
  mean [min, max] (with a 0/1 score it is the mean of the true-positive and true-negative rates);
- ROC AUC of the share of the other K-1 runs failing a frame against that run's label (mean over runs);
- the agreement: the share of frames two runs label alike (mean and min over pairs), and of frames all K
  runs label alike.

``--cache DIR`` keeps each log's K runs of signals (``labels_<log>_<prior>.npz``); a cached log with fewer
than K runs gets the missing ones.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from contextlib import contextmanager

# run as a script, this folder is first on sys.path, and its slam.py would shadow the slam package
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402

PRIORS = ("reference", "log")


def read(path):
    """``(name, scans, poses, odom, t, origin, is_pose)`` of a CARMEN log, read as ``import-carmen`` does."""
    from realdata.carmen import read_log
    from realdata.importer import fill_times, log_name

    clog = read_log(path)
    scans = [np.asarray(s.xy, dtype=np.float64) for s in clog.scans]
    F = len(scans)
    t, _, _ = fill_times(np.array([s.t for s in clog.scans], dtype=np.float64))
    poses = np.array([s.pose for s in clog.scans], dtype=np.float64).reshape(F, 3)
    choice = clog.choose_odometry("auto")
    mount = np.array([s.mount for s in clog.scans], dtype=np.float64).reshape(F, 3)[0]
    name = log_name(path).removesuffix("-corrected")
    return name, scans, poses, np.asarray(choice.odom, dtype=np.float64), t, mount[:2].copy(), choice.is_pose


@contextmanager
def replaying(record: dict | None):
    """Within it, ``realdata.labels``' ``estimated_crb`` and ``ambiguity`` return, call by call, the values
    of a recorded run (``record`` holds the lists ``crb`` and ``ambiguity``); ``record=None``: unchanged."""
    import realdata.labels as rl

    if record is None:
        yield
        return
    saved = rl.estimated_crb, rl.ambiguity
    crb, amb = iter(record["crb"]), iter(record["ambiguity"])
    rl.estimated_crb = lambda *a, **k: next(crb)
    rl.ambiguity = lambda *a, **k: next(amb)
    try:
        yield
    finally:
        rl.estimated_crb, rl.ambiguity = saved


@contextmanager
def recording(record: dict):
    """Within it, every ``estimated_crb`` and ``ambiguity`` result of ``realdata.labels`` is appended to
    ``record["crb"]`` and ``record["ambiguity"]``."""
    import realdata.labels as rl

    saved = rl.estimated_crb, rl.ambiguity
    record.setdefault("crb", [])
    record.setdefault("ambiguity", [])

    def crb(*a, **k):
        record["crb"].append(saved[0](*a, **k))
        return record["crb"][-1]

    def amb(*a, **k):
        record["ambiguity"].append(saved[1](*a, **k))
        return record["ambiguity"][-1]

    rl.estimated_crb, rl.ambiguity = crb, amb
    try:
        yield
    finally:
        rl.estimated_crb, rl.ambiguity = saved


def label_runs(log, runs: int, prior: str = "reference", have: dict | None = None, replay=True, log_fn=print):
    """The K runs of the real label's signals of one log: a dict of arrays (K, F) ``crb_sigma_xy``,
    ``crb_sigma_yaw``, ``ambiguity`` and (K, F, 2) ``match_error``; ``have`` a cached dict of fewer runs."""
    from realdata.labels import RealLabelConfig, label_signals

    name, scans, poses, odom, t, origin, _ = log
    start_odom = poses if prior == "reference" else odom
    keys = ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error")
    out = {k: list(have[k]) for k in keys} if have else {k: [] for k in keys}
    record: dict = {}
    for r in range(len(out["match_error"]), runs):
        t0 = time.perf_counter()
        cfg = RealLabelConfig(seed=r)
        if r == 0 or not replay:
            ctx = recording(record) if r == 0 else replaying(None)
        else:
            if not record:  # run 0 came from the cache: replay its stored values
                record = {
                    "crb": list(zip(out["crb_sigma_xy"][0], out["crb_sigma_yaw"][0], strict=True)),
                    "ambiguity": list(out["ambiguity"][0][1:]),
                }
            ctx = replaying({"crb": list(record["crb"]), "ambiguity": list(record["ambiguity"])})
        with ctx:
            sig = label_signals(scans, poses, start_odom, t, config=cfg, origin=origin)
        for k in keys:
            out[k].append(sig[k])
        log_fn(f"{name} ({prior}) run {r}: {len(scans)} frames in {time.perf_counter() - t0:.0f} s")
    return {k: np.asarray(v) for k, v in out.items()}


def labels_of(signals: dict) -> np.ndarray:
    """Failure (True) per run and frame, (K, F), by the default label rule."""
    from simulator.labels import default_rule

    rule = default_rule()
    K = len(signals["match_error"])
    return np.vstack([rule.apply({k: v[r] for k, v in signals.items()}) < 0 for r in range(K)])


def agreement(L: np.ndarray) -> dict:
    """Ceiling figures of K runs' failure labels ``L`` (K, F) bool (see the module docstring)."""
    from sklearn.metrics import roc_auc_score

    K = len(L)
    pair, agree, loo = [], [], []
    for j in range(K):
        for i in range(K):
            if i != j:
                agree.append(float(np.mean(L[i] == L[j])))
                if L[j].any() and not L[j].all():
                    pair.append(roc_auc_score(L[j], L[i].astype(float)))
        if K > 1 and L[j].any() and not L[j].all():
            loo.append(roc_auc_score(L[j], np.delete(L, j, axis=0).mean(axis=0)))
    nan = float("nan")
    return {
        "frames": L.shape[1],
        "fail0": int(L[0].sum()),
        "fail": L.sum(axis=1),
        "pair": (np.mean(pair), np.min(pair), np.max(pair)) if pair else (nan, nan, nan),
        "loo": float(np.mean(loo)) if loo else nan,
        "agree": (np.mean(agree), np.min(agree)) if agree else (1.0, 1.0),
        "unanimous": float(np.mean(L.all(axis=0) | (~L).all(axis=0))),
    }


HEADER = [
    "| log | frames | failures, run 0 | failures per run: mean [min, max] | ROC AUC, run i -> run j: "
    "mean [min, max] | ROC AUC, other runs' share | agreement, pairs: mean (min) | "
    "frames alike in all runs |",
    "|---|---|---|---|---|---|---|---|",
]


def row(name: str, a: dict) -> str:
    f = a["fail"]
    p = a["pair"]
    return (
        f"| {name} | {a['frames']:,} | {a['fail0']} | {f.mean():.1f} [{f.min()}, {f.max()}] | "
        f"{p[0]:.3f} [{p[1]:.3f}, {p[2]:.3f}] | {a['loo']:.3f} | "
        f"{100 * a['agree'][0]:.1f} % ({100 * a['agree'][1]:.1f} %) | {100 * a['unanimous']:.1f} % |"
    )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("logs", nargs="+", metavar="LOG", help="CARMEN logs, as import-carmen takes them")
    p.add_argument("--runs", type=int, default=10, help="K: runs of the label (run 0 the import's)")
    p.add_argument("--prior", choices=PRIORS, default="reference", help="the matcher's start (see above)")
    p.add_argument("--cache", default=None, help="folder for the runs' signals (read when there)")
    p.add_argument("--min-failures", type=int, default=30, help="per-log rows from this many failures")
    p.add_argument("--no-replay", action="store_true", help="recompute crb and ambiguity on every run")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)

    def log_fn(m):
        print(m, file=sys.stderr, flush=True)

    lines = [
        f"# Real-label ceiling: {args.runs} runs of the real label's seeded start (prior: {args.prior})",
        "",
        *HEADER,
    ]
    small = []
    for path in args.logs:
        log = read(path)
        name, is_pose = log[0], log[6]
        runs = args.runs
        if args.prior == "log" and not np.allclose(log[2], log[3], atol=1e-9):
            runs = 1  # the seed is never read: every run is run 0
            log_fn(f"{name}: the odometry is not the corrected poses, so the label does not read its seed")
        cpath = os.path.join(args.cache, f"labels_{name}_{args.prior}.npz") if args.cache else None
        have = dict(np.load(cpath)) if cpath and os.path.exists(cpath) else None
        if have is not None and len(have["match_error"]) >= runs:
            sig = {k: v[:runs] for k, v in have.items()}
        else:
            sig = label_runs(log, runs, args.prior, have, not args.no_replay, log_fn)
            if cpath:
                os.makedirs(args.cache, exist_ok=True)
                np.savez(cpath, **sig)
        L = labels_of(sig)
        if runs < args.runs:
            L = np.repeat(L, args.runs, axis=0)
        a = agreement(L)
        same = bool(np.allclose(log[2], log[3], atol=1e-9))
        log_fn(f"{name}: odometry steps the poses' {is_pose}, odometry the poses {same}; {row(name, a)}")
        if a["fail0"] >= args.min_failures:
            lines.append(row(name, a))
        else:
            small.append((name, L))
    if small:
        L = np.hstack([s[1] for s in small])
        lines.append(row("pooled: " + ", ".join(s[0] for s in small), agreement(L)))
    text = "\n".join(lines) + "\n"
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
