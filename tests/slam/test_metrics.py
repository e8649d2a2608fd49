"""Table IV metrics: the keep rule, the counts, precision and recall, the kept curve and the APE."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slam.metrics import (
    TABLE4_COLUMNS,
    TOLERANCES_CM,
    ape_rmse,
    keep_rule,
    kept_curve,
    precision_recall,
    table4,
)
from slamfd.core.errors import InputError


def test_keep_rule_exact_with_first_frame_and_runs_of_flagged_frames():
    d = np.array([1, 1, -1, 1, 1, -1, -1, -1, 1, 1, 1])
    expected = [False, True, False, False, True, False, False, False, False, True, True]
    assert keep_rule(d).tolist() == expected
    # frame 0 is never kept, even when favorable; a run of flagged frames drops the frame after it too
    assert not keep_rule([1, 1])[0] and keep_rule([1, 1])[1]
    first = np.zeros(len(d), dtype=bool)
    first[4] = True  # a new sequence starts at frame 4: its first frame has no displacement
    assert keep_rule(d, first).tolist() == [
        False,
        True,
        False,
        False,
        False,
        False,
        False,
        False,
        False,
        True,
        True,
    ]


def test_keep_rule_refuses_other_codes():
    with pytest.raises(InputError, match="frame 2 has 0"):
        keep_rule([1, -1, 0])


def _brute_keep(d, first):
    return [k > 0 and not first[k] and d[k] == 1 and d[k - 1] == 1 for k in range(len(d))]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from([1, -1]), min_size=1, max_size=40), st.integers(0, 2**31))
def test_keep_rule_equals_its_definition(decisions, seed):
    first = np.random.default_rng(seed).random(len(decisions)) < 0.1
    assert keep_rule(decisions, first).tolist() == _brute_keep(decisions, first)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.integers(2, 60))
def test_table_counts_match_an_independent_count(seed, n):
    rng = np.random.default_rng(seed)
    errors = np.c_[rng.exponential(0.2, n), rng.exponential(0.01, n)]
    errors[0] = np.nan
    keep = rng.random(n) < 0.5
    keep[0] = False
    rows = table4("b", errors, keep)
    assert [r.tolerance_cm for r in rows] == list(TOLERANCES_CM)
    for r in rows:
        slam = slam_fd = kept = total = 0
        for k in range(1, n):
            total += 1
            bad = errors[k, 0] * 100.0 > r.tolerance_cm
            slam += bad
            kept += keep[k]
            slam_fd += bad and keep[k]
        assert (r.slam, r.slam_fd, r.kept, r.total) == (slam, slam_fd, kept, total)
        assert r.as_list() == [getattr(r, c) for c in TABLE4_COLUMNS]


def test_table_on_a_hand_made_case():
    errors = np.array([[np.nan, np.nan], [0.04, 0], [0.16, 0], [0.5, 0], [0.9, 0], [0.12, 0]])
    keep = np.array([False, True, True, False, False, True])
    r = {row.tolerance_cm: row for row in table4("x", errors, keep)}
    assert (r[5].slam, r[5].slam_fd, r[5].kept, r[5].total) == (4, 2, 3, 5)
    assert (r[15].slam, r[15].slam_fd) == (3, 1)
    assert (r[50].slam, r[50].slam_fd) == (1, 0)  # 0.5 m is not above 50 cm
    assert (r[80].slam, r[80].slam_fd) == (1, 0)
    pr = {p["tolerance_cm"]: p for p in precision_recall(errors, keep)}
    assert pr[15]["dropped"] == 2 and pr[15]["true_detections"] == 2
    assert pr[15]["precision"] == 1.0 and pr[15]["recall"] == pytest.approx(2 / 3)
    assert pr[80]["recall"] == 1.0 and pr[80]["precision"] == 0.5


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.integers(2, 40))
def test_kept_curve_equals_the_keep_rule_at_every_threshold(seed, n):
    rng = np.random.default_rng(seed)
    errors = np.c_[rng.exponential(0.2, n), np.zeros(n)]
    errors[0] = np.nan
    score = rng.integers(0, 6, n).astype(float)  # ties on purpose
    th, kept, ab = kept_curve(errors, score)
    assert len(th) == len(np.unique(score)) + 1 and kept[0] == 0
    for t, k, a in zip(th, kept, ab, strict=True):
        keep = keep_rule(np.where(score <= t, 1, -1))
        assert k == keep.sum()
        assert a == (keep & (errors[:, 0] > 0.15)).sum()
    assert kept[-1] == n - 1


def test_ape_of_a_constant_offset_and_of_a_growing_drift():
    t = 0.1 * np.arange(50)
    truth = np.c_[np.arange(50.0), np.zeros(50), np.zeros(50)]
    assert ape_rmse(t, truth + [0.0, 1.0, 0.0], truth) == pytest.approx(1.0, abs=1e-9)
    drift = truth.copy()
    drift[:, 1] = 0.01 * np.arange(50)
    assert ape_rmse(t, drift, truth) == pytest.approx(np.sqrt(np.mean((0.01 * np.arange(50)) ** 2)), abs=1e-9)
    assert ape_rmse(t, truth, truth) == pytest.approx(0.0, abs=1e-12)
