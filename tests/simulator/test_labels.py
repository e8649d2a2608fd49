"""Label signals, local map, label rule: pure functions on hand-made point sets with analytic answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scenes import make_scene
from scenes.kinds import KIND_CODE
from simulator.labels import (
    PRIOR_WINDOW,
    SIGMA_CAP,
    V_MAX,
    LabelRule,
    ambiguity,
    crb_covariance,
    crb_sigmas,
    default_rule,
    fisher_information,
    labeled_frames,
    static_mask,
)
from simulator.localmap import LocalMap
from slam.match import (
    compose,
    inverse_transform,
    match_error,
    prepare,
    register,
    register_clouds,
    relative,
    transform,
)
from slamfd.core.errors import SpecError

SIGMA_R = 0.04


def ring(radius: float, n: int, center=(0.0, 0.0)):
    """Returns on a circle around ``center`` seen from the origin: points, inward normals, incidence."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    p = np.c_[center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)]
    normal = -np.c_[np.cos(a), np.sin(a)]
    beam = p / np.linalg.norm(p, axis=1, keepdims=True)
    incidence = np.arccos(np.clip(np.abs(np.sum(beam * normal, axis=1)), 0, 1))
    return p, normal, incidence


def wall(y: float, x0: float, x1: float, step: float):
    """Returns on the wall at height ``y`` between x0 and x1, seen from the origin."""
    x = np.arange(x0, x1, step)
    p = np.c_[x, np.full_like(x, y)]
    normal = np.tile([0.0, -np.sign(y)], (len(x), 1))
    return p, normal, np.arctan2(np.abs(x), abs(y))


# ------------------------------------------------------------------------------------------------ crb


def test_crb_ring_centred_on_vehicle_matches_closed_form():
    # every normal points at the vehicle: J = [n, 0], I_xx = I_yy = N / (2 sigma^2), yaw unobservable
    n = 360
    p, normal, inc = ring(10.0, n)
    assert np.allclose(inc, 0.0, atol=1e-6)
    sxy, syaw = crb_sigmas(p, normal, inc, sigma_r=SIGMA_R)
    assert sxy == pytest.approx(SIGMA_R * math.sqrt(2.0 / n), rel=1e-9)
    assert syaw == pytest.approx(SIGMA_CAP, rel=1e-6)


def test_crb_incidence_weight_and_clipping():
    n = 360
    p, normal, _ = ring(10.0, n)
    base, _ = crb_sigmas(p, normal, np.zeros(n))
    # 1 / cos^2(60 deg) = 4 times the information: half the sigma
    s60, _ = crb_sigmas(p, normal, np.full(n, np.deg2rad(60.0)))
    assert s60 == pytest.approx(base / 2.0, rel=1e-9)
    # 89.9 deg is clipped to 85 deg, and so is -89.9 deg
    s_clip, _ = crb_sigmas(p, normal, np.full(n, np.deg2rad(-89.9)))
    assert s_clip == pytest.approx(base * math.cos(np.deg2rad(85.0)), rel=1e-9)


def test_fisher_information_single_return():
    # one return at p = (3, 4), normal (0, -1), beta = 0: J = [0, -1, p_x n_y - p_y n_x] = [0, -1, -3]
    info = fisher_information([[3.0, 4.0]], [[0.0, -1.0]], [0.0], sigma_r=0.5)
    J = np.array([0.0, -1.0, -3.0])
    assert np.allclose(info, np.outer(J, J) / 0.25)


def test_crb_ignores_returns_without_a_normal():
    p, normal, inc = ring(10.0, 100)
    base = crb_sigmas(p, normal, inc)
    p2 = np.r_[p, [[1.0, 1.0]]]
    n2 = np.r_[normal, [[np.nan, np.nan]]]
    assert crb_sigmas(p2, n2, np.r_[inc, np.nan]) == pytest.approx(base)


def test_crb_corridor_axis_huge_across_small():
    # two parallel walls y = +-4 along x: the bound is singular along the corridor axis only
    pa, na, ia = wall(4.0, -30, 30, 0.05)
    pb, nb, ib = wall(-4.0, -30, 30, 0.05)
    cov = crb_covariance(np.r_[pa, pb], np.r_[na, nb], np.r_[ia, ib])
    sigma_along, sigma_across = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
    assert sigma_along > 100.0
    assert sigma_across < 0.01
    assert math.sqrt(cov[2, 2]) < 0.01  # yaw is seen by the walls
    sxy, _ = crb_sigmas(np.r_[pa, pb], np.r_[na, nb], np.r_[ia, ib])
    assert sxy == pytest.approx(sigma_along, rel=1e-6)


def test_crb_corner_is_observable():
    pa, na, ia = wall(4.0, -30, 30, 0.05)
    # a second wall x = 12 facing the vehicle closes the corridor axis
    y = np.arange(-4, 4, 0.05)
    pc = np.c_[np.full_like(y, 12.0), y]
    nc = np.tile([-1.0, 0.0], (len(y), 1))
    ic = np.arctan2(np.abs(y), 12.0)
    sxy, syaw = crb_sigmas(np.r_[pa, pc], np.r_[na, nc], np.r_[ia, ic])
    assert sxy < 0.01 and syaw < 0.01


def test_crb_concentric_arcs_unobservable_in_rotation_about_centre():
    # arcs of radius 20 and 30 around (0, 25): rotating about the centre moves nothing
    c = (0.0, 25.0)
    p1, n1, _ = ring(20.0, 400, center=c)
    p2, n2, _ = ring(30.0, 400, center=c)
    p, n = np.r_[p1, p2], np.r_[n1, n2]
    sxy, syaw = crb_sigmas(p, n, np.zeros(len(p)))
    assert syaw > 10.0
    assert sxy > 100.0  # rotating about a centre 25 m away drags the translation with it


def test_crb_no_returns_is_capped_not_infinite():
    sxy, syaw = crb_sigmas(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    assert sxy == pytest.approx(SIGMA_CAP) and syaw == pytest.approx(SIGMA_CAP)
    assert math.isfinite(sxy) and math.isfinite(syaw)


def test_static_mask_uses_ground_truth_kinds():
    names = ("none", "wall", "pole", "vegetation", "dust", "car", "pedestrian", "tree")
    kinds = [KIND_CODE[k] for k in names]
    assert static_mask(kinds).tolist() == [False, True, True, False, False, False, False, True]
    assert static_mask([99, -1]).tolist() == [False, False]


# ------------------------------------------------------------------------------------------ ambiguity


def _sample_world(rng, segments, circles, n_seg=2000, n_circ=16):
    pts = []
    for x0, y0, x1, y1 in segments:
        u = rng.uniform(0, 1, n_seg)[:, None]
        pts.append(np.array([x0, y0]) + u * np.array([x1 - x0, y1 - y0]))
    for cx, cy, r in circles:
        a = rng.uniform(0, 2 * np.pi, n_circ)
        pts.append(np.c_[cx + r * np.cos(a), cy + r * np.sin(a)])
    return np.vstack(pts)


def _scan(rng, world, pose, noise=0.02, max_range=40.0):
    p = inverse_transform(pose, world)
    p = p[np.hypot(p[:, 0], p[:, 1]) < max_range]
    return p + rng.normal(0.0, noise, p.shape)


def _map_and_scan(world, step=0.8, frames=5, seed=0):
    """A local map of ``frames`` scans taken every ``step`` m along x, and the next scan."""
    rng = np.random.default_rng(seed)
    lm = LocalMap(frames)
    for k in range(frames):
        pose = np.array([step * k, 0.0, 0.0])
        lm.add(pose, _scan(rng, world, pose))
    pose = np.array([step * frames, 0.0, 0.0])
    return _scan(rng, world, pose), lm.points(), relative(lm.last_pose, pose)


def _poles(spacing, y=3.0):
    xs = np.arange(-60.0, 60.0, spacing)
    return [(x, s, 0.15) for x in xs for s in (-y, y)]


def test_prior_window_is_vmax_times_dt():
    assert V_MAX == pytest.approx(130 / 3.6)
    assert PRIOR_WINDOW == pytest.approx(130 / 3.6 / 12.5)


def test_ambiguity_poles_inside_window_flagged_wider_not():
    rng = np.random.default_rng(1)
    close = _sample_world(rng, [], _poles(2.0))
    wide = _sample_world(rng, [], _poles(10.0))
    a_close = ambiguity(*_map_and_scan(close))
    a_wide = ambiguity(*_map_and_scan(wide))
    assert a_close > 0.5
    assert a_wide < 0.1


def test_ambiguity_corridor_flagged_corner_not():
    rng = np.random.default_rng(2)
    walls = [(-60, 5, 60, 5), (-60, -5, 60, -5)]
    corridor = _sample_world(rng, walls, [])
    corner = _sample_world(rng, walls + [(15, -5, 15, -1), (15, -1, 20, -1), (-8, 5, -8, 1)], [])
    assert ambiguity(*_map_and_scan(corridor)) > 0.5
    assert ambiguity(*_map_and_scan(corner)) < 0.1


def test_ambiguity_walls_with_sparse_distinct_poles_not_flagged():
    # a corridor is ambiguous, but a few poles spaced wider than the window remove it
    rng = np.random.default_rng(3)
    walls = [(-60, 5, 60, 5), (-60, -5, 60, -5)]
    scene = _sample_world(rng, walls, _poles(10.0))
    assert ambiguity(*_map_and_scan(scene)) < 0.3


def test_ambiguity_weak_gradient_is_not_a_second_mode():
    # roadsides converging at 4 deg: a 0.6 m shift moves the slanted one by only 4 cm, so far candidates
    # score almost as well as the truth, but only on the flank of its peak: not an ambiguity
    rng = np.random.default_rng(5)
    slope = np.tan(np.deg2rad(4.0))
    scene = _sample_world(rng, [(-60, 5, 60, 5), (-60, -3 - slope * 120, 60, -3)], [], n_seg=4000)
    assert ambiguity(*_map_and_scan(scene)) < 0.1


def test_ambiguity_no_map_is_nan():
    assert math.isnan(ambiguity(np.ones((10, 2)), np.zeros((0, 2)), np.zeros(3)))


# ---------------------------------------------------------------------------------------------- match


def test_match_recovers_known_displacement_on_salient_scene():
    rng = np.random.default_rng(4)
    segs = [
        (-40, -8, 40, -8),
        (-40, 9, 40, 9),
        (10, -8, 10, -4),
        (10, -4, 14, -4),
        (-5, 9, -5, 5),
        (25, 9, 25, 3),
        (25, 3, 30, 3),
    ]
    world = _sample_world(rng, segs, [(6.0, 4.0, 0.3), (-12.0, -3.0, 0.3)])
    scan, map_xy, true = _map_and_scan(world, step=0.9)
    prior = true + np.array([0.3, -0.2, np.deg2rad(2.0)])
    err = match_error(scan, map_xy, prior, true)
    assert err.shape == (2,) and err.dtype == np.float64
    assert err[0] < 0.02
    assert err[1] < np.deg2rad(0.2)
    # the error is measured against the truth: a wrong "truth" 0.5 m off shows up as 0.5 m
    wrong = match_error(scan, map_xy, prior, true + np.array([0.5, 0.0, 0.0]))
    assert wrong[0] == pytest.approx(0.5, abs=0.03)


def test_match_from_prepared_clouds_placed_at_their_poses():
    rng = np.random.default_rng(6)
    world = _sample_world(
        rng, [(-40, -8, 40, -8), (-40, 9, 40, 9), (10, -8, 10, -4), (-5, 9, -5, 5)], [(6.0, 4.0, 0.3)]
    )
    a, b = np.array([0.0, 0.0, 0.0]), np.array([0.9, 0.1, 0.02])
    scan_a, scan_b = _scan(rng, world, a), _scan(rng, world, b)
    prior = b + np.array([0.2, -0.1, 0.01])
    est = register_clouds(prepare(scan_b), [(prepare(scan_a), np.zeros(3))], prior)
    assert np.hypot(*(est[:2] - b[:2])) < 0.02 and abs(est[2] - b[2]) < np.deg2rad(0.2)
    assert np.hypot(*(register(scan_b, scan_a, prior)[:2] - b[:2])) < 0.02
    # a map frame placed at its pose: the same scan given in a frame 1 m behind, with that pose
    shifted = inverse_transform(np.array([-1.0, 0.0, 0.0]), scan_a)
    est2 = register_clouds(prepare(scan_b), [(prepare(shifted), np.array([-1.0, 0.0, 0.0]))], prior)
    assert np.hypot(*(est2[:2] - b[:2])) < 0.02
    # and the same map frame at a wrong pose drags the estimate with it
    est3 = register_clouds(prepare(scan_b), [(prepare(shifted), np.zeros(3))], prior)
    assert np.hypot(*(est3[:2] - (b[:2] + [1.0, 0.0]))) < 0.05


def test_match_without_map_returns_prior_error():
    prior = np.array([1.0, 0.0, 0.0])
    err = match_error(np.ones((50, 2)), np.zeros((0, 2)), prior, np.array([0.8, 0.0, 0.0]))
    assert err == pytest.approx([0.2, 0.0])


# ------------------------------------------------------------------------------------- se2, local map

poses = st.tuples(st.floats(-100, 100), st.floats(-100, 100), st.floats(-3.1, 3.1)).map(lambda t: np.array(t))


@settings(max_examples=50, deadline=None)
@given(poses, poses)
def test_relative_and_compose_are_inverse(a, b):
    d = relative(a, b)
    back = compose(a, d)
    assert np.allclose(back[:2], b[:2], atol=1e-9)
    assert math.isclose(math.remainder(back[2] - b[2], 2 * math.pi), 0.0, abs_tol=1e-9)
    pts = np.array([[1.0, 2.0], [-3.0, 0.5]])
    assert np.allclose(inverse_transform(a, transform(a, pts)), pts)


def test_local_map_window_and_frame():
    lm = LocalMap(2)
    assert len(lm) == 0 and lm.points().shape == (0, 2)
    lm.add([0.0, 0.0, 0.0], [[1.0, 0.0]])
    lm.add([1.0, 0.0, np.pi / 2], [[1.0, 0.0]])  # world (1, 1)
    lm.add([2.0, 0.0, np.pi / 2], [[0.0, 1.0]])  # world (1, 0): the first frame drops out
    assert len(lm) == 2
    world = lm.points_world()
    assert np.allclose(world, [[1.0, 1.0], [1.0, 0.0]])
    # in the newest frame (x=2, y=0, facing +y): world (1, 1) is 1 ahead and 1 to the left
    assert np.allclose(lm.points(), [[1.0, 1.0], [0.0, 1.0]])
    # the frames' poses in the newest frame (facing +y): the older one, 1 m towards -x, is on its left
    (c1, p1), (c2, p2) = lm.clouds()
    assert c1 is None and c2 is None
    assert np.allclose(p1, [0.0, 1.0, 0.0]) and np.allclose(p2, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="frames"):
        LocalMap(0)


# ----------------------------------------------------------------------------------------------- rule


def _signals(sxy=0.01, syaw=0.001, amb=0.01, merr=(0.01, 0.001)):
    return {"crb_sigma_xy": sxy, "crb_sigma_yaw": syaw, "ambiguity": amb, "match_error": np.array(merr)}


def test_rule_defaults_match_table_iv_and_shipped_file():
    rule = default_rule()
    assert rule == LabelRule()
    assert rule.match_translation == 0.15
    assert rule.match_rotation_deg == 1.0


def test_rule_apply_each_signal_fails_alone():
    rule = LabelRule()
    assert rule.apply(_signals()) == 1
    assert rule.apply(_signals()).dtype == np.int8
    assert rule.apply(_signals(sxy=rule.crb_sigma_xy * 1.01)) == -1
    assert rule.apply(_signals(syaw=np.deg2rad(rule.crb_sigma_yaw_deg) * 1.01)) == -1
    assert rule.apply(_signals(amb=rule.ambiguity * 1.01)) == -1
    assert rule.apply(_signals(merr=(0.151, 0.0))) == -1
    assert rule.apply(_signals(merr=(0.0, np.deg2rad(1.01)))) == -1
    # at the threshold is not above it
    assert rule.apply(_signals(merr=(0.15, np.deg2rad(1.0)))) == 1


def test_rule_apply_nan_never_fails_and_batches():
    rule = LabelRule()
    assert rule.apply(_signals(amb=np.nan, merr=(np.nan, np.nan))) == 1
    assert rule.apply(_signals(sxy=1.0, amb=np.nan, merr=(np.nan, np.nan))) == -1
    batch = {
        "crb_sigma_xy": np.array([0.01, 1.0, 0.01, 0.01]),
        "crb_sigma_yaw": np.zeros(4),
        "ambiguity": np.array([0.0, 0.0, 2.0, np.nan]),
        "match_error": np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.2, 0.0]]),
    }
    labels = rule.apply(batch)
    assert labels.dtype == np.int8 and labels.tolist() == [1, -1, -1, -1]
    f = rule.failures(batch)
    assert f["crb"].tolist() == [False, True, False, False]
    assert f["ambiguity"].tolist() == [False, False, True, False]
    assert f["match"].tolist() == [False, False, False, True]


signal_values = st.floats(0.0, 2.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(signal_values, signal_values, signal_values, signal_values, signal_values),
    st.sampled_from(
        ["crb_sigma_xy", "crb_sigma_yaw_deg", "ambiguity", "match_translation", "match_rotation_deg"]
    ),
    st.floats(1.0, 100.0),
)
def test_rule_raising_a_threshold_never_turns_favorable_into_failure(values, key, factor):
    sig = {
        "crb_sigma_xy": values[0],
        "crb_sigma_yaw": values[1] / 50,
        "ambiguity": values[2],
        "match_error": np.array([values[3] / 5, values[4] / 50]),
    }
    rule = LabelRule()
    looser = LabelRule(**{**rule.to_dict(), key: getattr(rule, key) * factor})
    assert looser.apply(sig) >= rule.apply(sig)
    # the label is -1 exactly when one of the signals exceeds its threshold
    f = rule.failures(sig)
    assert (rule.apply(sig) == -1) == bool(f["crb"] | f["ambiguity"] | f["match"])


def test_rule_is_frozen():
    with pytest.raises(AttributeError):
        LabelRule().ambiguity = 2.0


def test_rule_yaml_round_trip_and_partial_dict():
    rule = LabelRule(
        crb_sigma_xy=0.2, crb_sigma_yaw_deg=0.5, ambiguity=0.4, match_translation=0.3, match_rotation_deg=2.0
    )
    assert LabelRule.from_yaml(rule.to_yaml()) == rule
    partial = LabelRule.from_dict({"match_translation": 0.3}, "spec.yaml")
    assert partial.match_translation == 0.3 and partial.crb_sigma_xy == LabelRule().crb_sigma_xy
    assert LabelRule.from_dict({"ambiguity": 1}).ambiguity == 1.0


@pytest.mark.parametrize(
    ("d", "words"),
    [
        ({"match_tolerance": 0.1}, ["spec.yaml", "match_tolerance", "unknown"]),
        ({"match_translation": -0.1}, ["spec.yaml", "match_translation", "-0.1"]),
        ({"ambiguity": "high"}, ["spec.yaml", "ambiguity", "'high'", "number"]),
        ({"crb_sigma_xy": True}, ["spec.yaml", "crb_sigma_xy", "True"]),
        ({"crb_sigma_xy": float("inf")}, ["spec.yaml", "crb_sigma_xy", "inf"]),
        ([0.1, 0.2], ["spec.yaml", "mapping"]),
    ],
)
def test_rule_from_dict_rejects_bad_values_naming_them(d, words):
    with pytest.raises(SpecError) as err:
        LabelRule.from_dict(d, "spec.yaml")
    for w in words:
        assert w in str(err.value)


def test_rule_from_yaml_bad_text_and_file(tmp_path):
    with pytest.raises(SpecError, match="rule.yaml"):
        LabelRule.from_yaml("a: [1,", "rule.yaml")
    path = tmp_path / "r.yaml"
    path.write_text("match_rotation_deg: -2\n")
    with pytest.raises(SpecError, match="r.yaml: match_rotation_deg"):
        LabelRule.load(path)
    with pytest.raises(SpecError, match="missing.yaml"):
        LabelRule.load(tmp_path / "missing.yaml")


# ------------------------------------------------------------------------- local map over a distance


@pytest.mark.parametrize(
    "step, behind",
    [
        (0.08, [3.2, 2.4, 1.6, 0.8, 0.0]),  # a robot at 1 m/s: every tenth frame
        (0.4, [3.2, 2.4, 1.6, 0.8, 0.0]),  # 5 m/s: every other frame
        (0.8, [3.2, 2.4, 1.6, 0.8, 0.0]),  # the car at 10 m/s: the last five frames, as before
        (0.96, [3.84, 2.88, 1.92, 0.96, 0.0]),  # faster than the spacing: still the last five frames
    ],
)
def test_local_map_spreads_its_frames_over_a_distance(step, behind):
    from simulator.localmap import map_buffer

    lm = LocalMap(5, 0.8, map_buffer(step))
    for k in range(100):
        lm.add([step * k, 0.0, 0.0], [[0.0, 0.0]])
    xs = lm.points_world()[:, 0]
    np.testing.assert_allclose(xs[-1] - xs, behind, atol=1e-9)
    assert len(lm) == 5


def test_a_short_buffer_keeps_the_last_frames():
    lm = LocalMap(5)  # buffer = frames: no choice, the last five whatever the spacing
    for k in range(9):
        lm.add([0.08 * k, 0.0, 0.0], [[0.0, 0.0]])
    np.testing.assert_allclose(lm.points_world()[:, 0], [0.32, 0.4, 0.48, 0.56, 0.64])
    with pytest.raises(ValueError, match="buffer"):
        LocalMap(5, 0.8, 4)


def test_slow_frames_do_not_depend_on_where_a_shard_begins():
    scene = make_scene("corridor", seed=3, doors=True, door_depth=0.05, frames=40)  # 1 m/s
    whole = list(labeled_frames(scene, 2, 0, 40))
    shard = list(labeled_frames(scene, 2, 31, 40))
    for (fa, sa), (fb, sb) in zip(whole[31:], shard, strict=True):
        assert fa.index == fb.index
        assert sa["ambiguity"] == sb["ambiguity"]
        np.testing.assert_array_equal(sa["match_error"], sb["match_error"])


def test_the_same_aisle_in_the_same_prior_window_is_ambiguous_at_any_speed():
    # rack uprights every 1.35 m before their back panels, a 180 deg / 1 deg scanner with 30 m range, the
    # car's 2.9 m prior window: a shift by one pitch fits. With a map of the last five frames the robot
    # at 1 m/s saw only 0.3 m of aisle behind it and got 0.15-0.45 (favorable); over 3.2 m it fails too.
    import dataclasses

    from scenes.profiles import PROFILES

    sick = {**PROFILES["sick-lms"], "max_range": 30.0, "rate": 12.5}
    shares = {}
    for speed in (12.0, 1.0):
        amb = []
        for seed in range(3):
            scene = make_scene("warehouse-aisles", seed=seed, spacing=1.35, speed=speed, frames=8)
            scene = dataclasses.replace(scene, sensor=sick)
            amb += [s["ambiguity"] for _, s in labeled_frames(scene, 1, 2, 8)]
        shares[speed] = np.mean(np.asarray(amb) > default_rule().ambiguity)
    assert shares[12.0] >= 0.8 and shares[1.0] >= 0.6, shares
