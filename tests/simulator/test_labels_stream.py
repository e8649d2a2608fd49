"""The streaming labeler: keys and types, first frame, shard independence, profile."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenes.model import LineTrajectory, Polygon, Polyline, Scene
from simulator.labels import MAP_FRAMES, LabelRule, default_rule, labeled_frames

KEYS = {"crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error", "label"}


def _street(frames=16):
    blocks = tuple(
        Polygon([[x, 6], [x + 10, 6], [x + 10, 15], [x, 15]], kind="building") for x in (-20.0, -4.0, 12.0)
    )
    return Scene(
        "street",
        static=(Polyline([[-100, -5], [200, -5]], kind="curb"), *blocks),
        trajectory=LineTrajectory(np.zeros(3), 10.0, frames),
    )


def test_signals_keys_types_and_first_frame():
    out = list(labeled_frames(_street(), 3, 0, 4))
    assert [f.index for f, _ in out] == [0, 1, 2, 3]
    for _, s in out:
        assert set(s) == KEYS
        assert isinstance(s["crb_sigma_xy"], float) and isinstance(s["crb_sigma_yaw"], float)
        assert isinstance(s["ambiguity"], float)
        assert s["match_error"].shape == (2,) and s["match_error"].dtype == np.float64
        assert s["label"].dtype == np.int8 and s["label"] in (-1, 1)
        assert s["label"] == default_rule().apply(s)
    # frame 0 too has a local map (the route driven before it), so every signal is measured
    for _, s in out:
        assert np.isfinite(s["ambiguity"]) and np.isfinite(s["match_error"]).all()
        assert s["match_error"][0] < 0.15
    assert out[0][1]["label"] == 1  # the street is salient


def test_preroll_frames_come_before_frame_zero_and_leave_it_unchanged():
    from simulator.simulate import Simulator

    scene = _street()
    sim = Simulator(scene)
    pre = list(sim.preroll(3, 2))
    assert [f.index for f in pre] == [-2, -1]
    np.testing.assert_allclose([f.t for f in pre], [-0.16, -0.08])
    np.testing.assert_allclose(pre[0].pose, [-1.6, 0.0, 0.0])  # 10 m/s backwards along the route
    np.testing.assert_array_equal(pre[1].odom, pre[1].pose)
    # frame 0 is the same with or without a pre-roll, and pre-roll frames are not frame 0 shifted
    a = next(sim.frames(3, frames=1))
    b = next(Simulator(scene).frames(3, frames=1))
    np.testing.assert_array_equal(a.xy, b.xy)
    assert pre[1].xy.shape != a.xy.shape or not np.array_equal(pre[1].xy, a.xy)
    # and a pre-roll is reproducible
    np.testing.assert_array_equal(list(Simulator(scene).preroll(3, 2))[0].xy, pre[0].xy)


def test_results_do_not_depend_on_where_a_shard_begins():
    scene = _street()
    whole = list(labeled_frames(scene, 5, 0, 12))
    for start in (1, 4, 9):
        shard = list(labeled_frames(scene, 5, start, 12))
        assert [f.index for f, _ in shard] == list(range(start, 12))
        for (fa, sa), (fb, sb) in zip(whole[start:], shard, strict=True):
            assert fa.index == fb.index
            np.testing.assert_array_equal(fa.xy, fb.xy)
            for k in KEYS:
                np.testing.assert_array_equal(sa[k], sb[k], err_msg=f"frame {fa.index} {k}")


def test_no_warmup_starts_without_a_map():
    out = list(labeled_frames(_street(), 5, 6, 8, warmup=0))
    assert math.isnan(out[0][1]["ambiguity"])
    assert np.isfinite(out[1][1]["ambiguity"])
    assert MAP_FRAMES >= 1


def test_rule_argument_and_profile():
    prof = {}
    strict = LabelRule(crb_sigma_xy=0.0)  # any positive sigma fails
    out = list(labeled_frames(_street(), 1, 2, 5, rule=strict, profile=prof))
    assert all(s["label"] == -1 for _, s in out)
    assert prof["frames"] == 3
    for key in ("simulate", "crb+map", "ambiguity", "match"):
        assert prof[key] > 0.0


def test_bad_ranges():
    assert list(labeled_frames(_street(), 0, 3, 3)) == []
    with pytest.raises(ValueError, match="start"):
        list(labeled_frames(_street(), 0, 5, 2))
    with pytest.raises(ValueError, match="warmup"):
        list(labeled_frames(_street(), 0, 0, 2, warmup=-1))
