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
