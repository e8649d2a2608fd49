"""Leave-one-log-out on real logs, against two references of different kinds (issues 16 and 17).

Usage::

    # import each log once (labels included), e.g. for the shared CARMEN logs and Killian (rtb-data):
    slamfd import-carmen intel-corrected.log.gz --out DIR/intel.h5      # ... one per log
    # a simulated training set labeled as a log (the shipped scanner model's recipe):
    slamfd generate indoor-logs --out il.h5 && slamfd label-as-log il.h5 --out il-aslog.h5
    python benchmarks/real_logs.py DIR/*.h5 --sim il-aslog.h5 --cache /tmp/real-logs --out report.md
    # real-to-sim: a set simulated in each log's building (slamfd scene-from-log LOG, new routes, labeled
    # as a log), named after its log; a fold never trains on the set of a log it scores:
    python benchmarks/real_logs.py DIR/*.h5 --sim random-indoor=ri-aslog.h5 \
        --sim real-to-sim@intel=r2s-intel-aslog.h5 ...   # one per log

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


def _features(path: Path, cache: Path, log, reference: bool = True) -> dict:
    """Features, labels and (with ``reference``) the correlative reference of one dataset, cached as npz;
    the odometry and the sequences are read from the dataset each time (cheap)."""
    from slamfd.core.dataset import open_dataset

    st = path.stat()
    key = cache / f"{path.stem}-{st.st_size}-{int(st.st_mtime)}.npz"
    with open_dataset(path) as ds:
        odom = np.asarray(ds.frames["odom"], dtype=np.float64)
        seq = np.asarray(ds.frames["sequence"])
    if key.is_file():
        z = np.load(key, allow_pickle=True)
        out = {k: z[k] for k in z.files}
        out.update(odom=odom, sequence=seq)
        return out
    from detector.learn.data import load_learning_set
    from realdata.reference import correlative_reference

    t0 = time.perf_counter()
    ls = load_learning_set(path, physics=True, registration=True)
    t1 = time.perf_counter()
    with open_dataset(path) as ds:
        poses = np.asarray(ds.frames["pose"], dtype=np.float64)
        scans = [xy for _, b in ds.iter_scans(batch=512) for xy in b] if reference else []
    corr = np.zeros(len(ls), bool)
    valid = np.zeros(len(ls), bool)
    for s in np.unique(seq) if reference else ():  # a simulated set: every sequence is a log of its own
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
        "split": np.asarray(ls.split, dtype=str),
        "odom_ratio": np.float64(ratio),
    }
    np.savez(key, **out)
    log(f"{path.name}: {len(ls)} frames, features {t1 - t0:.0f} s, correlative reference {t2 - t1:.0f} s")
    out.update(odom=odom, sequence=seq)
    return out


def _scanshape(path: Path, cache: Path, log) -> np.ndarray:
    """The scan-shape descriptors (F, 3) of one dataset (:mod:`detector.scanshape`), cached as npz (keyed
    like the features)."""
    from detector.learn.data import dataset_scanshape
    from slamfd.core.dataset import open_dataset

    st = path.stat()
    key = cache / f"scanshape-{path.stem}-{st.st_size}-{int(st.st_mtime)}.npz"
    if key.is_file():
        return np.load(key)["X"]
    t0 = time.process_time()
    with open_dataset(path) as ds:
        X = dataset_scanshape(ds)
    np.savez(key, X=X)
    log(f"{path.name}: scan-shape descriptors of {len(X)} frames, {time.process_time() - t0:.0f} s of CPU")
    return X


def _with_scanshape(d: dict, path: Path, cache: Path, log) -> dict:
    """The features ``d`` of :func:`_features` with the scan-shape descriptors appended as columns."""
    from detector.scanshape import SCANSHAPE_NAMES

    S = _scanshape(path, cache, log)
    cols = tuple(d["columns"].tolist())
    if SCANSHAPE_NAMES[0] in cols:
        return d
    return {**d, "X": np.c_[d["X"], S], "columns": np.array(cols + SCANSHAPE_NAMES, dtype=object)}


def _verifier_features(path: Path, cache: Path, log, seed: int) -> dict:
    """The CorAl verifier's features of one log, cached as npz: injected pairs (training, exact labels)
    and the pairs placed by small-gicp from the odometry prior (scoring, one a frame)."""
    from realdata.verifier import injected_pairs, registered_pairs
    from slamfd.core.dataset import open_dataset

    st = path.stat()
    key = cache / f"verifier-{path.stem}-{st.st_size}-{int(st.st_mtime)}-{seed}.npz"
    if key.is_file():
        z = np.load(key)
        return {k: z[k] for k in z.files}
    t0 = time.perf_counter()
    with open_dataset(path) as ds:
        scans = [xy for _, b in ds.iter_scans(batch=512) for xy in b]
        poses = np.asarray(ds.frames["pose"], dtype=np.float64)
        odom = np.asarray(ds.frames["odom"], dtype=np.float64)
        seq = np.asarray(ds.frames["sequence"])
    Xi, yi, _ = injected_pairs(scans, poses, seed=seed)
    Xr = registered_pairs(scans, odom, seq)
    out = {"injected_X": Xi, "injected_y": yi, "registered_X": Xr}
    np.savez(key, **out)
    log(f"{path.name}: verifier features of {len(yi)} + {len(Xr)} pairs, {time.perf_counter() - t0:.0f} s")
    return out


def _logset(name, d):
    from detector.experiments.logs import LogSet, with_window

    ok = np.asarray(d["correlative_valid"], bool)
    X, cols = with_window(
        np.asarray(d["X"], dtype=np.float64), tuple(d["columns"].tolist()), d["odom"], d["sequence"]
    )
    return LogSet(
        name,
        X,
        cols,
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


def _verifier_scores(paths, cache, log) -> dict:
    """Leave-one-log-out scores of the CorAl-style verifier: for every log, a forest trained on the pairs
    injected into the other logs (exact labels), scoring the log's pairs as small-gicp placed them."""
    from realdata.verifier import Verifier

    feats = {pp.stem: _verifier_features(pp, cache, log, seed=i) for i, pp in enumerate(paths)}
    out = {}
    for name in feats:
        X = np.vstack([f["injected_X"] for n, f in feats.items() if n != name])
        y = np.concatenate([f["injected_y"] for n, f in feats.items() if n != name])
        out[name] = Verifier(model="forest").fit(X, y).score(feats[name]["registered_X"])
    return out


def _table(logs, scorers: dict, ref: str, boot: int) -> list[str]:
    """A markdown table of every scorer against ``ref``: per log with >= 30 failures AUC [95 %] / recall
    at 20 %, the pooled others, the mean AUC and recall over the per-log rows, and the pooled AUC."""
    from detector.experiments.logs import log_table

    tables = {name: log_table(logs, sc, ref, n_boot=boot) for name, sc in scorers.items()}
    first = next(iter(tables.values()))
    big = [r for r in first if r["log"] not in ("pooled others", "mean", "pooled all")]
    small = [r for r in first if r["log"] == "pooled others"]
    head = [f"{r['log']} ({r['failures']}/{r['frames']})" for r in big]
    head += [f"pooled others ({r['failures']}/{r['frames']})" for r in small]
    lines = ["| scorer | " + " | ".join(head) + " | mean AUC | mean recall | pooled all |"]
    lines.append("|---" * (len(head) + 4) + "|")
    for name, rows in tables.items():
        by = {r["log"]: r for r in rows}
        cells = []
        for r in big + small:
            q = by[r["log"]]
            ci = f" [{q['lo']:.2f}, {q['hi']:.2f}]" if np.isfinite(q["lo"]) else ""
            cells.append(f"{q['auc']:.3f}{ci} / {100 * q['recall']:.0f} %")
        m, a = by.get("mean"), by["pooled all"]
        mean = [f"{m['auc']:.3f}", f"{100 * m['recall']:.0f} %"] if m else ["", ""]
        lines.append(f"| {name} | " + " | ".join(cells + mean + [f"{a['auc']:.3f}"]) + " |")
    return lines


def _decisions(logs, result, ref: str) -> str:
    """Per log: the balanced accuracy and the flagged share at the threshold calibrated without it."""
    from detector.experiments.logs import _balanced

    dec = result.outer_decisions()
    cells = []
    for L in logs:
        m = L.mask(ref)
        y, d = L.labels[ref][m], dec[L.name][m]
        b = _balanced(y, d)
        cells.append(f"{L.name} {b:.2f} / {100 * d.mean():.0f} % at {result.threshold[L.name]:g}")
    return "; ".join(cells)


def _inputs_digest(paths, sim_items) -> str:
    """A digest of the inputs of the candidates' scores: every log's and simulated set's path, size and
    modification time (as the feature cache keys them) and the sets' names. The fitting code is not in
    it: after changing how a candidate is fitted, empty ``--cache`` of its ``scores-*`` files."""
    import hashlib

    h = hashlib.sha256()
    for pp in [*paths, *(Path(x.partition("=")[2] or x) for x in sim_items)]:
        st = Path(pp).stat()
        h.update(f"{pp}|{st.st_size}|{int(st.st_mtime)}|".encode())
    for item in sim_items:
        h.update(item.partition("=")[0].encode())
    return h.hexdigest()[:16]


def _reads_scanshape(cand) -> bool:
    """Whether ``cand`` reads the scan-shape descriptors."""
    from detector.experiments.logs import COLUMN_SETS
    from detector.scanshape import SCANSHAPE_NAMES

    return any(c in SCANSHAPE_NAMES for c in COLUMN_SETS[cand.columns])


def _candidate_scores(cand, logs, sims) -> dict:
    """Log name -> (F,) scores of every log by ``cand`` fitted on its simulated sets."""
    from detector.experiments.logs import COLUMN_SETS, fit_candidate, score_log

    est = fit_candidate(cand, sims)
    return {L.name: score_log(est, L, COLUMN_SETS[cand.columns]) for L in logs}


def _cached(cache: Path, digest: str, cand, compute, log):
    """``compute()`` of ``cand`` (its scores), pickled in ``cache`` under the inputs' digest and the
    candidate's name, so that a rerun with new candidates fits only those."""
    import hashlib
    import pickle

    key = cache / f"scores-{digest}-{hashlib.sha256(cand.name.encode()).hexdigest()[:16]}.pkl"
    if key.is_file():
        return pickle.loads(key.read_bytes())
    t0 = time.process_time()
    out = compute()
    key.write_bytes(pickle.dumps(out))
    log(f"fitted {cand.name}: {time.process_time() - t0:.1f} s of CPU")
    return out


def recipe_main(args, log) -> int:
    """The nested leave-one-log-out choice of the single-scanner recipe and its sim-to-real table."""
    import json

    from detector.experiments.logs import SCANNER_CANDIDATES, _balanced, nested_recipe, source_log
    from detector.learn.predict import resolve_model

    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    paths = [Path(x) for x in args.datasets]
    data = {pp.stem: _features(pp, cache, log) for pp in paths}
    if not args.no_scanshape:
        data = {pp.stem: _with_scanshape(data[pp.stem], pp, cache, log) for pp in paths}
    logs = [_logset(n, d) for n, d in data.items()]
    sims = {}
    for item in args.sim or ():
        name, _, path = item.partition("=")
        d = _features(Path(path), cache, log, reference=False)
        if not args.no_scanshape and source_log(name) is None:  # the real-to-sim candidates do not read them
            d = _with_scanshape(d, Path(path), cache, log)
        keep = np.asarray(d["split"]) == "train"  # the recipe trains on the training split
        d = {k: (v[keep] if np.ndim(v) and len(v) == len(keep) else v) for k, v in d.items()}
        sims[name] = _logset(name, d)
        log(f"sim {name}: {len(sims[name].X)} frames, {int(sims[name].labels['real'].sum())} failures")
    refs = args.refs.split(",")
    t0 = time.perf_counter()
    digest = _inputs_digest(paths, args.sim or ())
    candidates = tuple(c for c in SCANNER_CANDIDATES if not (args.no_scanshape and _reads_scanshape(c)))
    cand_scores = {
        c: _cached(cache, digest, c, lambda c=c: _candidate_scores(c, logs, sims), log) for c in candidates
    }
    res = nested_recipe(logs, sims, candidates, refs, log=log, scores=cand_scores)
    log(f"nested choice: {time.perf_counter() - t0:.0f} s")
    ns_cands = tuple(dict.fromkeys(c.without_spread() for c in candidates))
    ns_scores = {c: res.scores[c] for c in ns_cands if c in res.scores}

    for c in ns_cands:
        if c not in ns_scores:
            ns_scores[c] = _cached(cache, digest, c, lambda c=c: _candidate_scores(c, logs, sims), log)
    scorers = {"recipe, nested (held out)": res.outer_scores()}
    if not args.no_spread_ablation:
        res_ns = nested_recipe(logs, sims, ns_cands, refs, scores=ns_scores)
        scorers["... without reg_spread_*"] = res_ns.outer_scores()
    res_all = res_r2s = None
    if any(source_log(n) is not None for n in sims):  # real-to-sim sets: their candidates join the choice
        from detector.experiments.logs import REAL_TO_SIM_CANDIDATES, real_to_sim_scores

        t0 = time.perf_counter()
        r2s_scores, r2s_pair = {}, {}
        for c in REAL_TO_SIM_CANDIDATES:
            r2s_scores[c], r2s_pair[c] = _cached(
                cache, digest, c, lambda c=c: real_to_sim_scores(c, logs, sims), log
            )
            log(f"fitted {c.name} per held-out log and pair of logs")
        log(f"real-to-sim candidates: {time.perf_counter() - t0:.0f} s")
        res_all = nested_recipe(
            logs, sims, (), refs, scores={**res.scores, **r2s_scores}, pair_scores=r2s_pair
        )
        res_r2s = nested_recipe(logs, sims, (), refs, scores=r2s_scores, pair_scores=r2s_pair)
        scorers["recipe with the real-to-sim candidates, nested (held out)"] = res_all.outer_scores()
        scorers["real-to-sim candidates only, nested (held out)"] = res_r2s.outer_scores()
    fixed = _fixed_scores(logs, paths)
    scorers["shipped scanner model (file)"] = fixed["shipped scanner model"]
    scorers["observability baseline"] = fixed["observability"]
    scorers["degeneracy baseline"] = fixed["degeneracy"]
    if not args.no_verifier:
        import pickle

        key = cache / f"verifier-scores-{_inputs_digest(paths, ())}.pkl"
        if not key.is_file():
            key.write_bytes(pickle.dumps(_verifier_scores(paths, cache, log)))
        scorers["CorAl-style verifier (trained on the other logs)"] = pickle.loads(key.read_bytes())
    lines = ["# The single-scanner recipe by nested leave-one-log-out", ""]
    lines += ["| log | frames | real failures | correlative failures | both | odometry step / pose step |"]
    lines += ["|---|---|---|---|---|---|"]
    for L in logs:
        r, c = L.labels["real"], L.labels["correlative"] & L.valid["correlative"]
        lines.append(
            f"| {L.name} | {len(r)} | {int(r.sum())} | {int(c.sum())} | {int((r & c).sum())} | "
            f"{float(data[L.name]['odom_ratio']):.2f} |"
        )
    for name, S in sims.items():
        lines.append(f"| (sim) {name} | {len(S.X)} | {int(S.labels['real'].sum())} | | | |")
    for ref in refs:
        lines += ["", f"## Against the `{ref}` reference", "", *_table(logs, scorers, ref, args.boot)]
        lines += ["", "At the threshold calibrated without the log (balanced accuracy / flagged):"]
        lines += [_decisions(logs, res, ref)]
        if res_all is not None:
            lines += ["", "... with the real-to-sim candidates:", _decisions(logs, res_all, ref)]
    model = resolve_model(None, dataset=paths[0])
    if "threshold" in model.trained_on:
        t = float(model.trained_on["threshold"])
        lines += ["", f"The shipped scanner model at its threshold {t:g} (balanced accuracy / flagged):"]
        for ref in refs:
            cells = []
            for L in logs:
                m = L.mask(ref)
                d = fixed["shipped scanner model"][L.name][m] >= t
                cells.append(f"{L.name} {_balanced(L.labels[ref][m], d):.2f} / {100 * d.mean():.0f} %")
            lines.append(f"- {ref}: " + "; ".join(cells))
    lines += ["", "## Choices", ""]
    lines.append(f"- final (every log): {res.final.name} at threshold {res.final_threshold:g}")
    if not args.no_spread_ablation:
        lines.append(f"- final without reg_spread_*: {res_ns.final.name} at {res_ns.final_threshold:g}")
    for name, c in res.chosen.items():
        lines.append(f"- without {name}: {c.name} at {res.threshold[name]:g}")
    for title, rr in (("with the real-to-sim candidates", res_all), ("real-to-sim only", res_r2s)):
        if rr is None:
            continue
        lines += ["", f"### {title}", ""]
        lines.append(f"- final (every log): {rr.final.name} at threshold {rr.final_threshold:g}")
        for name, c in rr.chosen.items():
            inner = rr.inner[name]
            lines.append(f"- without {name}: {c.name} at {rr.threshold[name]:g} (inner {inner[c]:.3f})")
    lines += ["", "## Inner criterion of every candidate on every log (mean AUC over the references)", ""]
    top = res_all if res_all is not None else res
    for c in sorted(top.final_inner, key=lambda c: -top.final_inner[c]):
        lines.append(f"- {c.name}: {top.final_inner[c]:.3f}")
    text = "\n".join(lines) + "\n"
    if args.out:
        Path(args.out).write_text(text)
        final = {
            "train": list(res.final.train),
            "columns": res.final.columns,
            "method": res.final.method,
            "params": dict(res.final.params),
            "blend": res.final.blend,
            "threshold": res.final_threshold,
        }
        if res_all is not None:
            final["with_real_to_sim"] = {
                "name": res_all.final.name,
                "threshold": res_all.final_threshold,
                "chosen": {k: c.name for k, c in res_all.chosen.items()},
            }
        Path(args.out).with_suffix(".json").write_text(json.dumps(final, indent=1))
    print(text)
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("datasets", nargs="+", help="imported real logs (.h5)")
    p.add_argument(
        "--sim",
        action="append",
        help="a simulated training set labeled as a log: NAME=PATH.h5 (repeat); in --mode regimes one PATH. "
        "NAME real-to-sim@LOG: a set simulated in the scene built from LOG (slamfd scene-from-log), which "
        "the real-to-sim candidates train on whenever LOG is not held out",
    )
    p.add_argument(
        "--mode",
        default="recipe",
        choices=("recipe", "regimes"),
        help="recipe: the single-scanner recipe's nested choice (sim-trained); regimes: sim / logs / both",
    )
    p.add_argument("--no-verifier", action="store_true", help="leave the CorAl-style verifier out")
    p.add_argument(
        "--no-scanshape",
        action="store_true",
        help="skip the scan-shape descriptors (detector/scanshape.py) and the candidates that read them",
    )
    p.add_argument(
        "--no-spread-ablation", action="store_true", help="leave out the choice without reg_spread_*"
    )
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

    if args.mode == "recipe":
        return recipe_main(args, log)
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    paths = [Path(x) for x in args.datasets]
    data = {pp.stem: _features(pp, cache, log) for pp in paths}
    logs = [_logset(n, d) for n, d in data.items()]
    sim = None
    if args.sim:
        sim = _logset("sim", _features(Path(args.sim[0].partition("=")[2] or args.sim[0]), cache, log))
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
