"""Leave-one-log-out on real logs, against two references of different kinds (issues 16 and 17).

Usage::

    # import each log once (labels included), e.g. for the shared CARMEN logs and Killian (rtb-data):
    slamfd import-carmen intel-corrected.log.gz --out DIR/intel.h5      # ... one per log
    # a simulated training set labeled as a log (the shipped scanner model's recipe):
    slamfd generate indoor-logs --out il.h5 && slamfd label-as-log il.h5 --out il-aslog.h5
    python benchmarks/real_logs.py DIR/*.h5 --sim il-aslog.h5 --cache /tmp/real-logs --out report.md

For every log: the feature matrix (the 20 descriptors, the physics descriptors, the derived transfer
columns and the registration descriptors) and two references of scan-matching failure, cached in
``--cache`` (keyed by the file's size and modification time):

- ``real``: the dataset's label (realdata/labels.py: small-gicp from the odometry prior, crb, ambiguity);
- ``correlative``: realdata/reference.py, a likelihood-field grid search that shares no matcher or code
  with small-gicp or the registration descriptors.

Scorers: the shipped single-scanner model (fixed); the observability (Cramér-Rao) and degeneracy
baselines (fixed scores); and for each training regime (simulation, the other logs, both) and each
candidate variant (with the ``reg_spread_*`` columns, and without them) a model chosen and fitted without
the log it scores (detector/experiments/logs.py: nested choice of learner and column set). Per-log ROC
AUC with block-bootstrap 95 % intervals for logs with at least 30 failures, the others pooled; recall at
the top 20 % of each log's frames. The odometry of each log is checked beside it (median step of the
odometry over median step of the corrected poses), since a wrong odometry breaks the real label and the
registration descriptors but not the correlative reference.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# run as a script, this folder is first on sys.path, and its slam.py would shadow the slam package
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402


def _features(path: Path, cache: Path, log) -> dict:
    """Features, labels and the correlative reference of one dataset, cached as npz."""
    st = path.stat()
    key = cache / f"{path.stem}-{st.st_size}-{int(st.st_mtime)}.npz"
    if key.is_file():
        z = np.load(key, allow_pickle=True)
        return {k: z[k] for k in z.files}
    from detector.learn.data import load_learning_set
    from realdata.reference import correlative_reference
    from slamfd.core.dataset import open_dataset

    t0 = time.perf_counter()
    ls = load_learning_set(path, physics=True, registration=True)
    t1 = time.perf_counter()
    with open_dataset(path) as ds:
        scans = [xy for _, b in ds.iter_scans(batch=512) for xy in b]
        poses = np.asarray(ds.frames["pose"], dtype=np.float64)
        odom = np.asarray(ds.frames["odom"], dtype=np.float64)
        seq = np.asarray(ds.frames["sequence"])
    corr = np.zeros(len(scans), bool)
    valid = np.zeros(len(scans), bool)
    for s in np.unique(seq):  # a simulated set: every sequence is a log of its own
        idx = np.flatnonzero(seq == s)
        r = correlative_reference([scans[i] for i in idx], poses[idx])
        corr[idx], valid[idx] = r.failure, np.isfinite(r.returned)
    t2 = time.perf_counter()
    step = lambda p: np.hypot(*np.diff(p[:, :2], axis=0).T)  # noqa: E731
    ratio = float(np.median(step(odom)) / max(np.median(step(poses)), 1e-9)) if len(poses) > 1 else np.nan
    out = {
        "X": ls.X,
        "columns": np.array(ls.columns, dtype=object),
        "real": ls.y == -1,
        "correlative": corr,
        "correlative_valid": valid,
        "groups": ls.groups,
        "odom_ratio": np.float64(ratio),
    }
    np.savez(key, **out)
    log(f"{path.name}: {len(ls)} frames, features {t1 - t0:.0f} s, correlative reference {t2 - t1:.0f} s")
    return out


def _logset(name, d):
    from detector.experiments.logs import LogSet

    ok = np.asarray(d["correlative_valid"], bool)
    return LogSet(
        name,
        np.asarray(d["X"], dtype=np.float64),
        tuple(d["columns"].tolist()),
        {"real": np.asarray(d["real"], bool), "correlative": np.asarray(d["correlative"], bool)},
        {"correlative": ok, "real": np.ones(len(ok), bool)},
        np.asarray(d["groups"]),
    )


def _fixed_scores(logs, paths) -> dict:
    """The shipped scanner model's and the two baselines' scores of every log."""
    from detector.learn.data import column_indices
    from detector.learn.predict import resolve_model

    model = resolve_model(None, dataset=paths[0])
    out = {"shipped scanner model": {}, "observability": {}, "degeneracy": {}}
    lim = np.log10([0.05, np.deg2rad(0.33)])
    for L in logs:
        out["shipped scanner model"][L.name] = model.score(L.X[:, column_indices(model.columns, L.columns)])
        crb = L.cols(("crb_xy", "crb_yaw"))
        out["observability"][L.name] = np.max(crb - lim, axis=1)
        out["degeneracy"][L.name] = -L.cols(("degeneracy",))[:, 0]
    return out


def _fmt_rows(rows) -> str:
    cells = []
    for r in rows:
        ci = f" [{r['lo']:.2f}, {r['hi']:.2f}]" if np.isfinite(r["lo"]) else ""
        cells.append(
            f"{r['log']} ({r['failures']}/{r['frames']}): {r['auc']:.3f}{ci} / {100 * r['recall']:.0f} %"
        )
    return "; ".join(cells)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("datasets", nargs="+", help="imported real logs (.h5)")
    p.add_argument("--sim", default=None, help="a simulated training set labeled as a log (.h5)")
    p.add_argument("--cache", default="/tmp/slamfd-real-logs", help="cache folder of the features")
    p.add_argument("--out", default=None, help="write the markdown tables here")
    p.add_argument("--refs", default="real,correlative", help="references to score against")
    p.add_argument("--variants", default="full,no-spread", help="candidate variants")
    p.add_argument("--regimes", default="sim,logs,both", help="training regimes")
    p.add_argument("--boot", type=int, default=1000, help="bootstrap resamples")
    p.add_argument("--learners", default="logistic,forest", help="learners of the nested choice")
    args = p.parse_args(argv)

    from detector.experiments.logs import leave_one_log_out, log_table

    def log(m):
        print(m, file=sys.stderr, flush=True)

    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    paths = [Path(x) for x in args.datasets]
    data = {pp.stem: _features(pp, cache, log) for pp in paths}
    logs = [_logset(n, d) for n, d in data.items()]
    sim = _logset("sim", _features(Path(args.sim), cache, log)) if args.sim else None
    refs = args.refs.split(",")
    lines = ["# Leave-one-log-out on real logs", ""]
    lines += ["| log | frames | real failures | correlative failures | both | odometry step / pose step |"]
    lines += ["|---|---|---|---|---|---|"]
    for L in logs:
        r, c = L.labels["real"], L.labels["correlative"] & L.valid["correlative"]
        lines.append(
            f"| {L.name} | {len(r)} | {int(r.sum())} | {int(c.sum())} | {int((r & c).sum())} | "
            f"{float(data[L.name]['odom_ratio']):.2f} |"
        )
    if sim is not None:
        r, c = sim.labels["real"], sim.labels["correlative"]
        lines.append(f"| (sim) | {len(r)} | {int(r.sum())} | {int(c.sum())} | {int((r & c).sum())} | |")
    scorers = dict(_fixed_scores(logs, paths))
    chosen = {}
    for ref in refs:
        for regime in args.regimes.split(","):
            if regime != "logs" and sim is None:
                continue
            for variant in args.variants.split(","):
                t0 = time.perf_counter()
                sc = leave_one_log_out(
                    logs, sim, ref, regime, variant, log=log, learners=tuple(args.learners.split(","))
                )
                scorers[f"{ref}: trained on {regime}, {variant}"] = sc.scores
                chosen[f"{ref}: trained on {regime}, {variant}"] = sc.chosen
                log(f"{ref} {regime} {variant}: {time.perf_counter() - t0:.0f} s")
    for ref in refs:
        lines += ["", f"## Against the `{ref}` reference", ""]
        lines += [
            "ROC AUC [block-bootstrap 95 %] / recall at the top 20 % of each log's frames; (failures/frames)",
            "",
        ]
        for name, sc in scorers.items():
            if ":" in name and not name.startswith(f"{ref}:"):
                continue  # trained on another reference's labels
            lines.append(f"- **{name}**: {_fmt_rows(log_table(logs, sc, ref, n_boot=args.boot))}")
    lines += ["", "## Choices made inside the loop (learner:columns per left-out log)", ""]
    for name, ch in chosen.items():
        lines.append(f"- {name}: " + ", ".join(f"{k}={v}" for k, v in ch.items()))
    text = "\n".join(lines) + "\n"
    if args.out:
        Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
