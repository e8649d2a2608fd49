"""Leave-one-log-out (detector/experiments/logs.py): the nested choice finds the informative column set
without the left-out log, the left-out log's scores come from a model fitted without it, the bootstrap
interval brackets the AUC, and logs with few failures are pooled."""

from __future__ import annotations

import numpy as np
import pytest

from detector.experiments.logs import (
    COLUMN_SETS,
    LogSet,
    _fit_score,
    bootstrap_auc,
    choose,
    leave_one_log_out,
    log_table,
)
from detector.learn.data import TRANSFER_REG_COLUMNS

COLS = TRANSFER_REG_COLUMNS
INF = COLS.index("reg_inliers")


def _log(name: str, n: int, seed: int, rate: float = 0.3, invert: bool = False) -> LogSet:
    """Failure iff reg_inliers < rate-quantile (a registration column only: 'transfer' cannot see it)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, len(COLS)))
    y = X[:, INF] < np.quantile(X[:, INF], rate)
    if invert:
        y = ~y
    return LogSet(name, X, COLS, {"ref": y}, {}, np.arange(n) // 50)


@pytest.fixture(scope="module")
def logs():
    return [_log(f"log{i}", 200, i) for i in range(4)]


def test_the_nested_choice_takes_the_registration_columns(logs):
    best, scores = choose(logs[1:], None, "ref", (("logistic", "transfer"), ("logistic", "transfer-reg")))
    assert best == ("logistic", "transfer-reg")
    assert scores[("logistic", "transfer-reg")] > 0.95 and scores[("logistic", "transfer")] < 0.75


@pytest.mark.slow
def test_the_left_out_log_is_scored_by_a_model_fitted_without_it(logs):
    # the left-out log's labels are inverted: a model that saw it could not rank it so badly
    odd = [*logs[:3], _log("odd", 200, 9, invert=True)]
    sc = leave_one_log_out(odd, None, "ref", "logs", "full")
    assert sc.chosen["odd"].endswith("transfer-reg")
    method, cset = sc.chosen["odd"].split(":")
    cols = [COLS.index(c) for c in COLUMN_SETS[cset]]
    X = np.vstack([s.X[:, cols] for s in odd[:3]])
    y = np.concatenate([s.labels["ref"] for s in odd[:3]])
    np.testing.assert_allclose(sc.scores["odd"], _fit_score(method, X, y, odd[3].X[:, cols]))
    rows = {r["log"]: r for r in log_table(odd, sc.scores, "ref", n_boot=50)}
    assert rows["odd"]["auc"] < 0.1  # ranked by what the other logs taught: the other way round


@pytest.mark.slow
def test_sim_only_training_makes_one_choice_for_every_log(logs):
    sim = _log("sim", 400, 11)
    sc = leave_one_log_out(logs, sim, "ref", "sim", "no-spread")
    assert len(set(sc.chosen.values())) == 1
    assert all(
        "spread" not in COLUMN_SETS[v.split(":")[1]] or v.endswith("no-spread") for v in sc.chosen.values()
    )
    assert not any(c in COLUMN_SETS["transfer-reg-no-spread"] for c in ("reg_spread_xy", "reg_spread_yaw"))


def test_the_rank_auc_is_sklearns():
    from sklearn.metrics import roc_auc_score

    from detector.experiments.logs import auc

    rng = np.random.default_rng(5)
    y = rng.random(300) < 0.25
    s = np.round(y + rng.normal(0, 1, 300), 1)  # with ties
    assert auc(y, s) == pytest.approx(roc_auc_score(y, s), abs=1e-12)


def test_bootstrap_interval_brackets_the_auc():
    rng = np.random.default_rng(0)
    y = rng.random(400) < 0.3
    s = y + rng.normal(0, 1.0, 400)
    a, lo, hi = bootstrap_auc(y, s, n_boot=300)
    assert lo < a < hi and 0.6 < a < 0.9 and hi - lo < 0.25
    assert bootstrap_auc(y, y.astype(float), n_boot=50) == (1.0, 1.0, 1.0)


def test_logs_with_few_failures_are_pooled():
    rng = np.random.default_rng(1)
    big = _log("big", 300, 1, rate=0.2)  # 60 failures
    small = [_log(f"s{i}", 100, 2 + i, rate=0.1) for i in range(3)]  # 10 failures each
    allx = [big, *small]
    scores = {L.name: -L.X[:, INF] + rng.normal(0, 0.01, len(L.X)) for L in allx}
    rows = log_table(allx, scores, "ref", min_failures=30, n_boot=50)
    names = [r["log"] for r in rows]
    assert names == ["big", "pooled others", "mean", "pooled all"]
    pooled = rows[1]
    assert pooled["failures"] == 30 and pooled["frames"] == 300
    assert rows[0]["recall"] == pytest.approx(1.0)  # 60 failures in the top 20 % (60 frames)


# --- the single-scanner recipe's nested choice ----------------------------------------------------------


def _scored_logs(seed: int = 0):
    """Three logs and two candidates' fixed scores: candidate A ranks the two 'plain' logs better than B,
    B ranks the 'odd' log perfectly and A ranks it backwards, so whether 'odd' is read flips the choice."""
    from detector.experiments.logs import Candidate

    rng = np.random.default_rng(seed)
    A = Candidate(("sim",), "transfer", "logistic")
    B = Candidate(("sim",), "transfer-reg", "logistic")
    logs, scores = [], {A: {}, B: {}}
    for name in ("plain0", "plain1", "odd"):
        y = rng.random(300) < 0.3
        logs.append(LogSet(name, rng.normal(size=(300, len(COLS))), COLS, {"ref": y}))
        if name == "odd":
            scores[A][name], scores[B][name] = 1.0 - y + 0.01 * rng.random(300), y + 0.01 * rng.random(300)
        else:
            scores[A][name] = y + rng.normal(0, 0.8, 300)
            scores[B][name] = y + rng.normal(0, 2.0, 300)
    return logs, scores, A, B


def test_the_recipe_choice_for_a_log_never_reads_that_log():
    from detector.experiments.logs import auc, choose_recipe, nested_recipe

    logs, scores, A, B = _scored_logs()
    by = {L.name: L for L in logs}
    a = {n: auc(by[n].labels["ref"], scores[A][n]) for n in by}
    b = {n: auc(by[n].labels["ref"], scores[B][n]) for n in by}
    assert min(a["plain0"], a["plain1"]) > max(b["plain0"], b["plain1"]) and a["odd"] < 0.05 < 0.95 < b["odd"]
    res = nested_recipe(logs, {}, (A, B), refs=("ref",), scores=scores, min_failures=1)
    assert res.chosen["odd"] == A  # chosen on the plain logs only: 'odd' would have turned it to B
    assert res.chosen["plain0"] == res.chosen["plain1"] == B == res.final  # 'odd' is read here
    for L in logs:
        others = [s for s in logs if s.name != L.name]
        assert (res.chosen[L.name], res.threshold[L.name]) == choose_recipe(others, scores, ("ref",), 1)[:2]
        np.testing.assert_array_equal(res.outer_scores()[L.name], scores[res.chosen[L.name]][L.name])
    # the outer log's own labels and scores can be anything: its choice and threshold stay
    flipped = [
        LogSet(s.name, s.X, s.columns, {"ref": ~s.labels["ref"]}) if s.name == "odd" else s for s in logs
    ]
    noisy = {c: {**v, "odd": np.random.default_rng(1).random(300)} for c, v in scores.items()}
    res2 = nested_recipe(flipped, {}, (A, B), refs=("ref",), scores=noisy, min_failures=1)
    assert (res2.chosen["odd"], res2.threshold["odd"]) == (res.chosen["odd"], res.threshold["odd"])


def test_the_recipe_candidates_are_fitted_on_simulation_only():
    from detector.experiments.logs import (
        COLUMN_SETS,
        Candidate,
        fit_candidate,
        nested_recipe,
        score_log,
    )

    sim = _log("sim", 400, 11)
    sim = LogSet("sim", sim.X, COLS, {"real": sim.labels["ref"]})
    # the real logs' labels are the opposite of the simulation's: a model fitted on them would rank well
    logs = [LogSet(f"log{i}", s.X, COLS, {"real": ~s.labels["ref"]}) for i, s in enumerate(_logs4())]
    cands = (Candidate(("sim",), "transfer", "logistic"), Candidate(("sim",), "transfer-reg", "logistic"))
    res = nested_recipe(logs, {"sim": sim}, cands, refs=("real",), min_failures=1)
    for L in logs:
        c = res.chosen[L.name]
        expect = score_log(fit_candidate(c, {"sim": sim}), L, COLUMN_SETS[c.columns])
        np.testing.assert_allclose(res.outer_scores()[L.name], expect)
    from detector.experiments.logs import auc

    assert auc(logs[0].labels["real"], res.scores[cands[1]]["log0"]) < 0.1  # ranked as the simulation taught


def _logs4():
    return [_log(f"log{i}", 200, i) for i in range(4)]


def test_the_threshold_is_the_best_balanced_accuracy_of_the_declared_grid():
    from detector.experiments.logs import THRESHOLDS, Candidate, choose_recipe

    rng = np.random.default_rng(3)
    A = Candidate(("sim",), "transfer", "logistic")
    for cut, expect in ((0.6, 0.6), (0.33, 0.35), (0.871, 0.85)):
        logs, scores = [], {A: {}}
        for i in range(3):
            s = rng.random(4000)
            logs.append(LogSet(f"l{i}", np.zeros((4000, 1)), ("d1",), {"ref": s >= cut}))
            scores[A][f"l{i}"] = s
        best, t, _ = choose_recipe(logs, scores, ("ref",), 1)
        assert best == A and t == expect and t in THRESHOLDS


def test_window_columns_are_causal_and_restart_with_each_sequence():
    from detector.experiments.logs import ODOMETRY_COLUMNS, WINDOW_COLUMNS, with_window

    F = 12
    X = np.arange(F * len(COLS), dtype=float).reshape(F, len(COLS))
    odom = np.c_[np.arange(F) * 0.5, np.zeros(F), np.arange(F) * 0.1]
    seq = np.r_[np.zeros(6, int), np.ones(6, int)]
    Xw, cols = with_window(X, COLS, odom, seq)
    assert cols == COLS + ODOMETRY_COLUMNS + WINDOW_COLUMNS
    step, turn = Xw[:, cols.index("odom_step")], Xw[:, cols.index("odom_turn")]
    np.testing.assert_allclose(step, np.where(np.arange(F) % 6 == 0, 0.0, 0.5))
    np.testing.assert_allclose(turn, np.where(np.arange(F) % 6 == 0, 0.0, 0.1), atol=1e-12)
    inl = cols.index("reg_inliers_max5"), cols.index("reg_inliers_mean5")
    np.testing.assert_allclose(Xw[:, inl[0]], X[:, INF])  # rising column: the max is the frame itself
    np.testing.assert_allclose(Xw[6, inl[1]], X[6, INF])  # a new sequence does not look back
    np.testing.assert_allclose(Xw[5, inl[1]], X[1:6, INF].mean())
    later = X.copy()
    later[8:] = -1e6  # later frames never reach an earlier frame's window
    np.testing.assert_array_equal(with_window(later, COLS, odom, seq)[0][:8], Xw[:8])


# --- real-to-sim candidates: sets simulated in the logs' own buildings --------------------------------


def _memory_world(n_logs: int = 4, n: int = 150):
    """Logs whose failures are random (nothing to learn), and for each log a real-to-sim set that is the
    log itself: a model that trained on a log's set ranks that log almost perfectly, any other at chance."""
    from detector.experiments.logs import Candidate

    rng = np.random.default_rng(7)
    logs, sims = [], {}
    for i in range(n_logs):
        X = rng.normal(size=(n, len(COLS)))
        y = rng.random(n) < 0.3
        logs.append(LogSet(f"log{i}", X, COLS, {"real": y}))
        sims[f"real-to-sim@log{i}"] = LogSet(f"real-to-sim@log{i}", X.copy(), COLS, {"real": y.copy()})
    sims["random-indoor"] = LogSet(
        "random-indoor", rng.normal(size=(n, len(COLS))), COLS, {"real": rng.random(n) < 0.3}
    )
    memorizer = Candidate(
        ("real-to-sim",), "transfer-reg", "forest", (("min_samples_leaf", 1), ("n_estimators", 25))
    )
    return logs, sims, memorizer


def test_a_real_to_sim_fold_never_trains_on_the_set_of_a_held_out_log():
    from detector.experiments.logs import REAL_TO_SIM_CANDIDATES, source_log, training_sets

    logs, sims, memorizer = _memory_world()
    names = [L.name for L in logs]
    for cand in (memorizer, *REAL_TO_SIM_CANDIDATES):
        for k in names:
            for j in [*names, None]:
                held = {k} if j is None else {k, j}
                got = training_sets(cand, sims, held)
                sources = {source_log(t) for t in got} - {None}
                assert sources == set(names) - held  # every other log's set, none of the held-out ones
                assert ("random-indoor" in got) == ("random-indoor" in cand.train)
    assert source_log("random-indoor") is None and source_log("real-to-sim@") is None
    assert source_log("real-to-sim@intel") == "intel"
    with pytest.raises(Exception, match="no simulated set named"):
        training_sets(memorizer, {"random-indoor": sims["random-indoor"]}, ())


@pytest.mark.slow
def test_real_to_sim_scores_never_come_from_a_model_that_saw_the_log():
    from detector.experiments.logs import (
        COLUMN_SETS,
        Candidate,
        auc,
        fit_candidate,
        nested_recipe,
        score_log,
    )

    logs, sims, memorizer = _memory_world()
    cols = COLUMN_SETS[memorizer.columns]
    leaky = fit_candidate(memorizer, sims, "real", ())  # trained on every log's set: memory
    assert all(auc(L.labels["real"], score_log(leaky, L, cols)) > 0.95 for L in logs)
    plain = Candidate(("random-indoor",), "transfer-reg", "logistic")
    res = nested_recipe(logs, sims, (memorizer, plain), refs=("real",), min_failures=1)
    names = [L.name for L in logs]
    assert set(res.pair[memorizer]) == {(k, j) for k in names for j in names if k != j}
    for L in logs:
        # outer: fitted without L's set (and exactly that model)
        expect = score_log(fit_candidate(memorizer, sims, "real", {L.name}), L, cols)
        np.testing.assert_allclose(res.scores[memorizer][L.name], expect)
        assert auc(L.labels["real"], res.scores[memorizer][L.name]) < 0.7
        # inner: the choice for L read every inner log scored without its own set and L's
        assert res.inner[L.name][memorizer] < 0.7
        for j in names:
            if j != L.name:
                both = fit_candidate(memorizer, sims, "real", {L.name, j})
                by = {s.name: s for s in logs}
                np.testing.assert_allclose(res.pair[memorizer][(L.name, j)], score_log(both, by[j], cols))
    with pytest.raises(Exception, match="pair_scores"):
        nested_recipe(logs, sims, (), refs=("real",), scores=res.scores, min_failures=1)


def test_a_blend_candidate_is_fitted_as_the_learner_averaged_by_rank_with_the_observability_margin():
    from detector.experiments.logs import SCANNER_CANDIDATES, Candidate, auc, fit_candidate, score_log
    from detector.learn.blend import ObservabilityBlend

    rng = np.random.default_rng(5)
    X = rng.normal(size=(400, len(COLS)))
    crb = [COLS.index("crb_xy"), COLS.index("crb_yaw")]
    X[:, crb] = rng.normal([-1.6, -2.4], 0.4, size=(400, 2))
    margin = np.max(X[:, crb] - np.log10([0.05, np.deg2rad(0.33)]), axis=1)
    y = (X[:, INF] < -0.8) | (margin > 0.3)  # a registration failure or an unobservable scan
    sim = LogSet("sim", X, COLS, {"real": y})
    plain = Candidate(("sim",), "transfer-reg", "logistic")
    blend = Candidate(("sim",), "transfer-reg", "logistic", (), "observability")
    assert blend.name == "sim/transfer-reg/logistic+observability" and blend != plain
    assert blend.without_spread().blend == "observability"
    est = fit_candidate(blend, {"sim": sim})
    assert isinstance(est, ObservabilityBlend) and est.crb_columns == tuple(crb)
    s = score_log(est, sim, COLS)
    np.testing.assert_array_equal(s, est.blend_score(X))
    assert ((s >= 0) & (s <= 1)).all() and auc(y, s) > 0.8
    # the declared candidates: every blend reads a column set that holds the bound's columns
    blends = [c for c in SCANNER_CANDIDATES if c.blend]
    assert blends and all({"crb_xy", "crb_yaw"} <= set(COLUMN_SETS[c.columns]) for c in blends)
    assert len({c.name for c in SCANNER_CANDIDATES}) == len(SCANNER_CANDIDATES)
