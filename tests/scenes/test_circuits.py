"""Circuits: chained sections with their families, traffic that follows the road, scaled circuits."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
import shapely

from scenes import make_scene, section_at, semantic_label
from scenes.families import CLEARANCE, FRAME_DT
from scenes.families._base import ROUTE_TAIL
from scenes.families.traffic import REACH
from scenes.model import Box, Circle, WaypointTrajectory
from scenes.registry import FAMILIES
from slamfd.core.errors import SceneError

CIRCUITS = ["plaisir-like", "amsterdam-like", "kitti01-like"]


@pytest.fixture(scope="module")
def circuits():
    frames = {"plaisir-like": 8000, "amsterdam-like": 2500, "kitti01-like": 2500}
    return {name: make_scene(name, seed=0, frames=frames[name]) for name in CIRCUITS}


def lane_offsets(scene) -> np.ndarray:
    lanes = scene.params["lanes"]
    w, same, ego = lanes["width"], lanes["same"], lanes["ego"]
    d = [(i - ego) * w for i in range(same)]
    left = d[-1] + w / 2
    d += [left + lanes["median"] + w / 2 + j * w for j in range(lanes["oncoming"])]
    return np.array(d)


@pytest.mark.parametrize("name", CIRCUITS)
def test_a_20000_frame_circuit_is_many_km_of_geometry(name):
    scene = make_scene(name, seed=1, frames=20000)  # how fast: benchmarks/, not here
    c = scene.compile()
    assert scene.trajectory.length >= 20000 * scene.trajectory.speed * 0.08  # many km
    assert len(c.seg) >= 1000  # thousands of segments for plaisir, over a thousand on the highways


@pytest.mark.parametrize("name", CIRCUITS)
def test_sections_tile_the_route_and_keep_their_family(name, circuits):
    scene = circuits[name]
    traj = scene.trajectory
    assert isinstance(traj, WaypointTrajectory) and scene.family == name
    sections = scene.params["sections"]
    assert sections[0]["start"] == 0.0
    for a, b in zip(sections, sections[1:], strict=False):
        assert b["start"] == pytest.approx(a["end"], abs=1e-9) and a["end"] > a["start"]
    assert sections[-1]["end"] == pytest.approx(traj.length, abs=1e-6)
    assert traj.length >= traj.frames * traj.speed * 0.08
    for sec in sections:
        assert sec["family"] in FAMILIES and not FAMILIES[sec["family"]].circuit
        assert sec["label"] == FAMILIES[sec["family"]].label(sec["params"])
        assert sec["params"].get("speed", traj.speed) == traj.speed
    # section_at and semantic_label agree with the intervals
    for k in range(0, traj.frames, 97):
        t = k * 0.08
        s = traj.speed * t
        (sec,) = [x for x in sections if x["start"] <= s < x["end"]]
        assert section_at(scene, t) == sec["family"] and semantic_label(scene, t) == sec["label"]


def test_plaisir_starts_in_a_car_park_and_passes_roundabouts_dusty_and_rural_roads():
    counts = Counter()
    for seed in range(3):
        scene = make_scene("plaisir-like", seed=seed)
        sections = scene.params["sections"]
        assert sections[0]["family"] == "urban" and sections[0]["params"]["carpark_fraction"] == 0.8
        assert 13000 <= scene.trajectory.length <= 16000  # about 14 km
        for sec in sections:
            counts[sec["family"]] += 1
            if sec["family"] == "vegetation" and sec["params"]["dust"]:
                counts["dusty"] += 1
        assert any(m.active != (-math.inf, math.inf) for m in scene.mobile)  # some traffic
    assert counts["concentric-arcs"] >= 3 and counts["roadside"] >= 6 and counts["dusty"] >= 1


@pytest.mark.parametrize("name", ["amsterdam-like", "kitti01-like"])
def test_highways_carry_traffic_everywhere(name, circuits):
    scene = circuits[name]
    sections = scene.params["sections"]
    assert all(sec["traffic"] > 0 for sec in sections)
    families = Counter(sec["family"] for sec in make_scene(name, seed=0, frames=15000).params["sections"])
    assert families["mobile-objects"] >= 1
    for t in np.arange(0.0, scene.trajectory.frames * 0.08, 10.0):
        assert len(scene.mobile_active(t)) > 0


def test_kitti01_is_about_1100_frames():
    scene = make_scene("kitti01-like", seed=2)
    assert scene.trajectory.frames == 1101 == scene.params["frames"]
    assert {s["family"] for s in scene.params["sections"]} <= {
        "mobile-objects",
        "converging-roadsides",
        "roadside",
        "parallel-walls",
    }


@pytest.mark.parametrize("name", CIRCUITS)
def test_no_static_geometry_stands_on_the_route(name, circuits):
    scene = circuits[name]
    route = shapely.LineString(scene.trajectory.points)
    c = scene.compile()
    lines = shapely.linestrings(c.seg.reshape(-1, 2, 2))
    tree = shapely.STRtree(lines)
    assert len(tree.query(route, predicate="dwithin", distance=CLEARANCE - 0.3)) == 0
    circles = [o for o in scene.static if isinstance(o, Circle)]
    for o in circles:
        assert route.distance(shapely.Point(o.center)) >= o.radius + CLEARANCE - 0.3


@pytest.mark.parametrize("name", CIRCUITS)
def test_cars_follow_their_lanes_and_stay_near_the_vehicle(name, circuits):
    scene = circuits[name]
    route = shapely.LineString(scene.trajectory.points)
    lanes = np.abs(lane_offsets(scene))
    widest = lanes.max() + 1.0  # and the road may curve (the reach is measured along it)
    for m in scene.mobile[:: max(1, len(scene.mobile) // 300)]:
        t0, t1 = m.active
        assert 0.0 <= t0 < t1
        for t in (t0, 0.5 * (t0 + t1), t1):
            x, y, _ = m.pose_at(t)
            assert np.abs(lanes - route.distance(shapely.Point(x, y))).min() < 0.05
            vehicle = scene.trajectory.pose_at(t)[:2]
            assert math.dist(vehicle, (x, y)) <= 1.1 * REACH + widest


@pytest.mark.parametrize("name", CIRCUITS)
def test_a_car_drives_on_seamlessly_from_one_section_to_the_next(name, circuits):
    scene = circuits[name]
    ends = {}
    for m in scene.mobile:
        ends[(tuple(m.size), m.reflectivity, round(m.active[1], 6))] = m
    handed = 0
    for m in scene.mobile:
        before = ends.get((tuple(m.size), m.reflectivity, round(m.active[0], 6)))
        if before is None or before is m:
            continue
        t = m.active[0]
        np.testing.assert_allclose(before.pose_at(t)[:2], m.pose_at(t)[:2], atol=1e-6)
        turn = math.remainder(before.pose_at(t)[2] - m.pose_at(t)[2], 2 * math.pi)
        assert turn == pytest.approx(0, abs=1e-9)
        handed += 1
    assert handed > 10


@pytest.mark.parametrize("name", CIRCUITS)
def test_no_car_runs_into_the_vehicle(name, circuits):
    scene = circuits[name]
    traj = scene.trajectory
    for k in range(0, traj.frames, 5):
        t = k * 0.08
        x, y, _ = traj.pose_at(t)
        for i in scene.mobile_active(t):
            box = scene.mobile[i]
            bx, by, yaw = box.pose_at(t)
            c, s = math.cos(yaw), math.sin(yaw)
            lx = abs(c * (x - bx) + s * (y - by)) - box.size[0] / 2
            ly = abs(-s * (x - bx) + c * (y - by)) - box.size[1] / 2
            assert math.hypot(max(lx, 0), max(ly, 0)) > 1.0


def test_roundabouts_are_concentric_and_driven_around():
    scene = make_scene("plaisir-like", seed=0, frames=4000)
    traj = scene.trajectory
    rounds = [s for s in scene.params["sections"] if s["family"] == "concentric-arcs"]
    assert rounds
    for sec in rounds:
        drive = sec["params"]["drive_radius"]
        # halfway along the section the vehicle is on the ring of radius drive about the island
        mid = traj.point_at_distance(0.5 * (sec["start"] + sec["end"]))
        islands = [o for o in scene.static if isinstance(o, Circle) and o.radius == sec["params"]["radii"][0]]
        assert min(abs(math.dist(mid, o.center) - drive) for o in islands) < 0.01


@pytest.mark.parametrize("name", CIRCUITS)
def test_same_seed_same_circuit(name):
    a, b = make_scene(name, seed=3, frames=800), make_scene(name, seed=3, frames=800)
    np.testing.assert_array_equal(a.compile().seg, b.compile().seg)
    np.testing.assert_array_equal(a.trajectory.points, b.trajectory.points)
    assert [m.pose.tolist() + list(m.active) for m in a.mobile] == [
        m.pose.tolist() + list(m.active) for m in b.mobile
    ]
    assert a.params == b.params
    assert make_scene(name, seed=4, frames=800).params != a.params


def test_boxes_are_boxes():
    scene = make_scene("amsterdam-like", seed=0, frames=300)
    assert scene.mobile and all(isinstance(m, Box) and m.kind in ("car", "truck") for m in scene.mobile)


# ------------------------------------------------------------------------------------------------ scale

#: Full-size frame counts whose scaled counts below are whole numbers.
FULL = {"plaisir-like": 20000, "amsterdam-like": 8000, "kitti01-like": 2000}


def _seen(scene) -> list:
    """For each section, the frames whose pose is in it."""
    traj = scene.trajectory
    s = np.arange(traj.frames) * traj.speed * FRAME_DT
    return [np.flatnonzero((sec["start"] <= s) & (s < sec["end"])) for sec in scene.params["sections"]]


@pytest.mark.parametrize("scale", [0.05, 0.2])
@pytest.mark.parametrize("name", CIRCUITS)
def test_a_scaled_circuit_has_every_section_of_the_full_size_one_each_shortened(name, scale):
    full = make_scene(name, seed=0, frames=FULL[name])
    frames = round(FULL[name] * scale)
    small = make_scene(name, seed=0, frames=frames, scale=scale)
    big, few = full.params["sections"], small.params["sections"]
    assert len(big) >= 5
    assert [sec["family"] for sec in few] == [sec["family"] for sec in big]
    assert [sec["label"] for sec in few] == [sec["label"] for sec in big]  # the same section parameters
    assert small.params["scale"] == scale and small.trajectory.frames == frames
    traj = small.trajectory
    drive = frames * traj.speed * FRAME_DT
    assert traj.length >= drive + ROUTE_TAIL - 1e-6
    for sec in few:
        assert sec["end"] > sec["start"] and sec["start"] < drive
    assert all(sec["end"] <= drive for sec in few[:-1])
    assert all(len(k) >= 2 for k in _seen(small))  # every section is driven through, for 2 frames or more
    # the road sections (the last runs on to the end of the route) are shortened by one factor <= scale
    ratios = [
        (a["end"] - a["start"]) / (b["end"] - b["start"])
        for a, b in zip(few[:-1], big[:-1], strict=True)
        if a["family"] != "concentric-arcs"
    ]
    assert max(ratios) == pytest.approx(min(ratios), rel=1e-3)
    assert ratios[0] <= scale * 1.01 and ratios[0] > 0.2 * scale
    rounds = [(a, b) for a, b in zip(few, big, strict=True) if a["family"] == "concentric-arcs"]
    assert (name == "plaisir-like") == bool(rounds)
    for a, b in rounds:  # a roundabout keeps its size
        assert a["params"]["radii"] == b["params"]["radii"]


def test_the_full_size_circuit_is_round_frames_over_scale():
    a = make_scene("kitti01-like", seed=5, frames=55, scale=55 / 1101)
    b = make_scene("kitti01-like", seed=5, frames=1101)
    assert [s["family"] for s in a.params["sections"]] == [s["family"] for s in b.params["sections"]]
    assert a.params["sections"][0]["end"] < b.params["sections"][0]["end"]


def test_the_kitti01_preset_scaled_keeps_its_mix_of_sections():
    from simulator.factory import family_params
    from simulator.spec import load_spec

    (seq,) = load_spec("kitti01", scale=0.05).sequences
    (whole,) = load_spec("kitti01").sequences
    assert seq.frames == 55 and seq.params["scale"] == pytest.approx(55 / 1101)
    assert "scale" not in whole.params
    assert "scale: 0.0499" in load_spec("kitti01", scale=0.05).to_yaml()
    scene = make_scene(seq.scene, seed=seq.seed, **family_params(seq))
    families = [s["family"] for s in scene.params["sections"]]
    assert len(set(families)) > 1
    assert families == [
        s["family"]
        for s in make_scene(whole.scene, seed=whole.seed, **family_params(whole)).params["sections"]
    ]
    assert all(len(k) >= 2 for k in _seen(scene))
    # families are not circuits: they only get fewer frames
    assert all("scale" not in s.params for s in load_spec("fd", scale=0.05).sequences)


def test_a_scale_too_small_for_the_sections_names_the_fewest_frames():
    with pytest.raises(SceneError, match=r"kitti01-like: params\.scale: .*at least (\d+) frames") as err:
        make_scene("kitti01-like", seed=0, frames=5, scale=5 / 1101)
    least = int(err.value.args[0].split("at least ")[1].split()[0])
    assert 5 < least < 1101
    make_scene("kitti01-like", seed=0, frames=least, scale=least / 1101)
    with pytest.raises(SceneError, match="at least"):
        make_scene("kitti01-like", seed=0, frames=least - 1, scale=(least - 1) / 1101)
    with pytest.raises(SceneError, match="must be <= 1"):
        make_scene("kitti01-like", seed=0, scale=1.5)


@pytest.mark.parametrize("name", CIRCUITS)
def test_same_seed_and_scale_same_scaled_circuit(name):
    frames = round(FULL[name] * 0.1)
    a, b = (make_scene(name, seed=7, frames=frames, scale=0.1) for _ in range(2))
    assert a.params["sections"] == b.params["sections"]
    np.testing.assert_array_equal(a.trajectory.points, b.trajectory.points)
    np.testing.assert_array_equal(a.compile().seg, b.compile().seg)
    assert [m.pose.tolist() + list(m.active) for m in a.mobile] == [
        m.pose.tolist() + list(m.active) for m in b.mobile
    ]


def test_a_scale_too_small_names_the_frames_needed_and_the_scale_rounded():
    with pytest.raises(SceneError) as err:
        make_scene("kitti01-like", seed=0, frames=1, scale=1 / 1101)
    assert str(err.value) == (
        "kitti01-like: params.scale: the 6 sections of the full-size circuit (1101 frames) do not fit in 1 "
        "frame with 2 frames or more each; they need at least 17 frames (scale >= 0.0154), but was 0.000908"
    )
