"""The nine families: each one's geometric promise checked analytically, and what all of them share."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from scenes import make_scene, semantic_label
from scenes.families import CLEARANCE, MARGIN, ROBOT_CLEARANCE, SENSOR_REACH
from scenes.model import Box, Circle, Polygon, Polyline, WaypointTrajectory
from scenes.registry import FAMILIES, pole_window

#: The Figure 1 and indoor families (the random world has a label of its own, 0:
#: tests/scenes/test_randomworld.py).
NINE = [name for name, f in FAMILIES.items() if not f.circuit and name != "random-world"]
#: The indoor families (scenes.families.indoor): a robot keeps ROBOT_CLEARANCE from the walls, not CLEARANCE.
INDOOR = ("corridor", "office", "hall", "warehouse-aisles")


def vehicle_xy(scene, step: int = 1) -> np.ndarray:
    """The vehicle's positions (F, 2) at every ``step``-th frame."""
    traj = scene.trajectory
    return np.array([traj.pose_at(k * 0.08)[:2] for k in range(0, traj.frames, step)])


def segment_distances(xy: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distances (N, S) from points (N, 2) to segments (S, 4)."""
    a, b = seg[None, :, :2], seg[None, :, 2:]
    ab = b - a
    u = np.clip(((xy[:, None, :] - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(xy[:, None, :] - (a + u[..., None] * ab), axis=-1)


def static_clearance(scene, xy: np.ndarray) -> float:
    """Least distance from the points ``xy`` to any static surface."""
    c = scene.compile()
    best = math.inf
    if len(c.seg):
        best = segment_distances(xy, c.seg).min()
    if len(c.circle):
        d = np.linalg.norm(xy[:, None, :] - c.circle[None, :, :2], axis=-1) - c.circle[None, :, 2]
        best = min(best, d.min())
    return float(best)


def box_gap(box: Box, t: float, xy: np.ndarray) -> float:
    """Distance from the point ``xy`` to the box at time ``t`` (0 inside)."""
    x, y, yaw = box.pose_at(t)
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = xy[0] - x, xy[1] - y
    lx, ly = abs(c * dx + s * dy) - box.size[0] / 2, abs(-s * dx + c * dy) - box.size[1] / 2
    return math.hypot(max(lx, 0.0), max(ly, 0.0))


def near_route(points: np.ndarray, length: float, within: float) -> np.ndarray:
    """Which points are within ``within`` of the straight route from (0, 0) to (length, 0)."""
    dx = np.maximum(np.maximum(-points[:, 0], points[:, 0] - length), 0.0)
    return np.hypot(dx, points[:, 1]) <= within


# ---------------------------------------------------------------------------------- shared promises


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("name", NINE)
def test_every_family_is_a_valid_scene_the_vehicle_can_drive(name, seed):
    scene = make_scene(name, seed=seed)
    assert scene.family == name and scene.name == name
    assert scene.params["frames"] == 100 == scene.trajectory.frames
    scene.validate_kinds()
    for obj in (*scene.static, *scene.volumes):
        if not isinstance(obj, (Circle, Polyline)):
            poly = shapely.Polygon(obj.points)
            assert poly.is_valid and poly.exterior.is_simple and poly.area > 0, (name, obj.kind)
    xy = vehicle_xy(scene)
    assert static_clearance(scene, xy) >= (ROBOT_CLEARANCE if name in INDOOR else CLEARANCE) - 1e-9
    for k, t in enumerate(np.arange(scene.trajectory.frames) * 0.08):
        for m in scene.mobile:
            if isinstance(m, Box):
                assert box_gap(m, t, xy[k]) > 1.0, (name, t)
    assert semantic_label(scene) in (-1, 1)


@pytest.mark.parametrize("name", NINE)
def test_the_route_is_as_long_as_the_frames_ask(name):
    scene = make_scene(name, seed=3, frames=250, speed=12.0)
    traj = scene.trajectory
    assert traj.frames == 250 and traj.speed == 12.0
    if isinstance(traj, WaypointTrajectory):
        assert traj.length >= 250 * 12.0 * 0.08


@pytest.mark.parametrize("name", NINE)
def test_same_seed_same_scene_other_seed_other_params(name):
    a, b, c = make_scene(name, seed=7), make_scene(name, seed=7), make_scene(name, seed=8)
    ca, cb = a.compile(), b.compile()
    np.testing.assert_array_equal(ca.seg, cb.seg)
    np.testing.assert_array_equal(ca.circle, cb.circle)
    np.testing.assert_array_equal(ca.vseg, cb.vseg)
    assert [m.pose_at(1.0).tolist() for m in a.mobile] == [m.pose_at(1.0).tolist() for m in b.mobile]
    assert a.params == b.params
    assert a.params != c.params


def test_fixing_one_parameter_leaves_the_draws_of_the_others():
    free, fixed = make_scene("tunnel", seed=5), make_scene("tunnel", seed=5, left=4.4)
    assert fixed.params["left"] == 4.4
    assert {k: v for k, v in fixed.params.items() if k != "left"} == {
        k: v for k, v in free.params.items() if k != "left"
    }


# ------------------------------------------------------------------------------------ each family


@pytest.mark.parametrize("seed", range(4))
def test_roadside_has_exactly_one_side_in_view(seed):
    scene = make_scene("roadside", seed=seed)
    length = 100 * 10.0 * 0.08
    (line,) = scene.static
    assert isinstance(line, Polyline) and len(line.points) == 2
    y = line.points[:, 1]
    side = 1 if scene.params["side"] == "left" else -1
    assert y[0] == y[1] == pytest.approx(side * scene.params["offset"])
    # it runs past both ends by more than the sensor can see
    assert line.points[:, 0].min() <= -SENSOR_REACH and line.points[:, 0].max() >= length + SENSOR_REACH
    assert semantic_label(scene) == -1


@pytest.mark.parametrize("seed", range(4))
def test_roadside_with_a_boulder_has_salient_boulders_on_the_other_side(seed):
    scene = make_scene("roadside", seed=seed, boulder=True)
    line, *boulders = scene.static
    assert boulders and all(isinstance(b, Polygon) and b.kind == "boulder" for b in boulders)
    side = np.sign(line.points[0, 1])
    assert all(np.all(np.sign(b.points[:, 1]) == -side) for b in boulders)
    centres = np.array([b.points.mean(axis=0) for b in boulders])
    gaps = np.diff(np.sort(centres[:, 0]))
    spacing = scene.params["boulder_spacing"]
    assert np.all((gaps > 0.5 * spacing) & (gaps < 1.5 * spacing))
    near = near_route(centres, 80.0, 60.0)
    assert near.any()  # one is in view during the drive
    assert semantic_label(scene) == 1


def test_roadside_without_boulder_has_nothing_on_the_open_side():
    for seed in range(6):
        scene = make_scene("roadside", seed=seed)
        pts = np.vstack([o.points for o in scene.static])
        near = near_route(pts, 80.0, 60.0) | (np.abs(pts[:, 1]) < 60.0)
        assert len(set(np.sign(pts[near, 1]))) == 1


@pytest.mark.parametrize("seed", range(4))
def test_parallel_walls_are_parallel(seed):
    scene = make_scene("parallel-walls", seed=seed)
    left, right = scene.static
    d_left, d_right = np.diff(left.points, axis=0)[0], np.diff(right.points, axis=0)[0]
    assert d_left[0] * d_right[1] - d_left[1] * d_right[0] == 0.0  # cross product
    assert left.points[0, 1] == scene.params["left"] and right.points[0, 1] == -scene.params["right"]
    assert semantic_label(scene) == -1


@pytest.mark.parametrize("seed", range(4))
def test_converging_roadsides_are_at_the_angle_asked(seed):
    scene = make_scene("converging-roadsides", seed=seed)
    straight, slanted = scene.static
    angle = math.radians(scene.params["angle"])
    assert np.all(np.diff(straight.points[:, 1]) == 0.0)
    seg = np.diff(slanted.points, axis=0)
    seg = seg[np.hypot(*seg.T) > 1e-6]
    np.testing.assert_allclose(np.abs(np.arctan2(seg[:, 1], seg[:, 0])), angle, atol=1e-9)
    # the slanted side keeps between min_gap and min_gap + gap_range of the route
    dist = np.abs(slanted.points[:, 1])
    assert dist.min() >= scene.params["min_gap"] - 1e-9
    assert dist.max() <= scene.params["min_gap"] + scene.params["gap_range"] + 1e-9
    # the two sides are on opposite sides of the road
    assert np.sign(straight.points[0, 1]) == -np.sign(slanted.points[0, 1])
    assert semantic_label(scene) == 1
    assert semantic_label(make_scene("converging-roadsides", seed=seed, angle=1.0)) == -1


@pytest.mark.parametrize("seed", range(4))
def test_tunnel_walls_are_close_long_and_without_openings(seed):
    scene = make_scene("tunnel", seed=seed)
    walls = scene.static
    assert len(walls) == 2 and all(isinstance(w, Polyline) and len(w.points) == 2 for w in walls)
    offsets = sorted(w.points[0, 1] for w in walls)
    assert -5.0 <= offsets[0] <= -2.5 and 2.5 <= offsets[1] <= 5.0
    for w in walls:
        assert w.points[0, 1] == w.points[1, 1]
        assert w.points[:, 0].min() <= -SENSOR_REACH and w.points[:, 0].max() >= 80.0 + SENSOR_REACH
    assert semantic_label(scene) == -1


@pytest.mark.parametrize("seed", range(5))
def test_repetitive_poles_are_identical_at_exactly_the_spacing(seed):
    scene = make_scene("repetitive-poles", seed=seed)
    p = scene.params
    poles = [o for o in scene.static if isinstance(o, Circle)]
    others = [o for o in scene.static if not isinstance(o, Circle)]
    assert {o.radius for o in poles} == {p["pole_radius"]}
    assert {o.reflectivity for o in poles} == {p["reflectivity"]}
    rows = {}
    for o in poles:
        rows.setdefault(o.center[1], []).append(o.center[0])
    assert len(rows) == p["rows"]
    for xs in rows.values():
        np.testing.assert_allclose(np.diff(np.sort(xs)), p["spacing"], rtol=1e-9)
        assert min(xs) <= -SENSOR_REACH and max(xs) >= 80.0 + SENSOR_REACH
    # nothing else but, for a single row, one featureless straight roadside
    assert len(others) == (1 if p["rows"] == 1 and p["roadside"] else 0)
    for o in others:
        assert len(o.points) == 2 and o.points[0, 1] == o.points[1, 1]


def test_repetitive_poles_label_follows_the_motion_window():
    assert pole_window(10.0) == pytest.approx((130 / 3.6 + 10.0) * 0.08)  # the ambiguity signal's reach
    assert semantic_label(make_scene("repetitive-poles", spacing=3.6)) == -1
    assert semantic_label(make_scene("repetitive-poles", spacing=3.8)) == 1
    assert semantic_label(make_scene("repetitive-poles", spacing=3.8, speed=20.0)) == -1


@pytest.mark.parametrize("seed", range(4))
def test_concentric_arcs_share_a_centre_and_the_vehicle_keeps_its_radius(seed):
    scene = make_scene("concentric-arcs", seed=seed, frames=300)
    island, *rings = scene.static
    assert isinstance(island, Circle)
    centre = island.center
    radii = scene.params["radii"]
    assert island.radius == radii[0]
    for ring, r in zip(rings, radii[1:], strict=True):
        np.testing.assert_allclose(np.hypot(*(ring.points - centre).T), r, rtol=1e-12)
        np.testing.assert_allclose(ring.points[0], ring.points[-1], atol=1e-9)  # closed
    drive = scene.params["drive_radius"]
    assert radii[0] + CLEARANCE <= drive <= radii[1] - CLEARANCE
    traj = scene.trajectory
    for t in np.arange(0.0, 300 * 0.08, 0.08):
        x, y, yaw = traj.pose_at(t)
        assert math.hypot(x - centre[0], y - centre[1]) == pytest.approx(drive, abs=3e-3)
        if t > 0.5:  # the heading is tangent to the circle (after the first smoothing window)
            radial = math.atan2(y - centre[1], x - centre[0])
            turn = -1.0 if scene.params["clockwise"] else 1.0
            off = math.remainder(yaw - radial - turn * math.pi / 2, 2 * math.pi)
            assert off == pytest.approx(0.0, abs=1e-3)
    assert semantic_label(scene) == -1


def test_concentric_arcs_reject_a_drive_radius_on_a_ring():
    from scenes import SceneError

    with pytest.raises(SceneError, match=r"concentric-arcs: params.drive: must keep the vehicle 2 m"):
        make_scene("concentric-arcs", radii=[10.0, 13.0], drive=0.5)
    with pytest.raises(SceneError, match=r"params.radii: must be at least 2 increasing radii"):
        make_scene("concentric-arcs", radii=[10.0, 9.0])


@pytest.mark.parametrize("seed", range(4))
def test_vegetation_has_only_volumes_and_dust_on_the_road(seed):
    scene = make_scene("vegetation", seed=seed, dust=True)
    assert scene.static == ()
    kinds = {v.type for v in scene.volumes}
    assert kinds == {"vegetation", "dust"}
    road = shapely.LineString([(0, 0), (80, 0)])
    for v in scene.volumes:
        poly = shapely.Polygon(v.points)
        if v.type == "vegetation":
            assert poly.distance(road) >= scene.params["hedge_offset"] - 1e-9
        else:
            assert poly.bounds[1] < 0 < poly.bounds[3]  # the dust covers the road
    assert not any(v.type == "dust" for v in make_scene("vegetation", seed=seed, dust=False).volumes)


@pytest.mark.parametrize("seed", range(3))
def test_mobile_objects_has_dense_traffic_and_nothing_static_by_default(seed):
    scene = make_scene("mobile-objects", seed=seed)
    p = scene.params
    assert scene.static == () and scene.volumes == ()
    assert len(scene.mobile) >= 10
    assert all(isinstance(m, Box) and m.kind in ("car", "truck") for m in scene.mobile)
    # cars in view at every frame
    for t in np.arange(0, 100) * 0.08:
        xy = scene.trajectory.pose_at(t)[:2]
        assert min(math.dist(xy, m.pose_at(t)[:2]) for m in scene.mobile) < 60.0
    # every car keeps to a lane centre and to its lane's speed; no two cars of a lane overlap, ever
    width = p["lane_width"]
    lanes = {}
    for m in scene.mobile:
        lanes.setdefault(round(m.pose[1], 6), []).append(m)
    assert len(lanes) <= p["lanes"] + p["oncoming"]
    for ms in lanes.values():
        assert len({m.velocity[0] for m in ms}) == 1
        ms = sorted(ms, key=lambda m: m.pose[0])
        xs = np.array([m.pose[0] for m in ms])
        half = np.array([m.size[0] / 2 for m in ms])
        assert np.all(np.diff(xs) - half[1:] - half[:-1] >= 4.0 - 1e-9)  # bumper to bumper
    offsets = np.array(sorted(lanes))
    assert np.all(np.diff(offsets) >= width - 1e-6)
    guarded = make_scene("mobile-objects", seed=seed, static_in_range=True)
    assert [o.kind for o in guarded.static] == ["guardrail", "guardrail"]


@pytest.mark.parametrize("seed", range(3))
def test_urban_is_rich_enough_for_the_raycast_benchmark(seed):
    scene = make_scene("urban", seed=seed, blocks=8, rows=2)
    c = scene.compile()
    assert len(c.seg) >= 500 and len(c.circle) >= 50
    kinds = {o.kind for o in scene.static}
    assert {"building", "tree", "pole", "parked-car"} <= kinds
    assert semantic_label(scene) == 1
    default = make_scene("urban", seed=seed).compile()
    assert len(default.seg) >= 500 and len(default.circle) >= 50


def test_urban_blocks_param_counts_blocks_along_the_street():
    few = make_scene("urban", seed=0, blocks=2, rows=1, carpark_fraction=0.0)
    many = make_scene("urban", seed=0, blocks=10, rows=1, carpark_fraction=0.0)
    span = [
        np.ptp(np.vstack([o.points for o in s.static if o.kind == "building"])[:, 0]) for s in (few, many)
    ]
    assert span[1] > 4 * span[0]


def test_urban_pedestrians_walk_on_the_sidewalks():
    scene = make_scene("urban", seed=1, pedestrians=4.0)
    half = scene.params["street_width"] / 2
    walkers = scene.mobile
    assert walkers and all(m.kind == "pedestrian" for m in walkers)
    for m in walkers:
        assert half - scene.params["sidewalk"] < abs(m.center[1]) < half
        assert m.velocity[1] == 0.0 and 0.8 <= abs(m.velocity[0]) <= 1.6


def test_geometry_extends_past_the_route_by_the_margin():
    for name in ("roadside", "parallel-walls", "tunnel", "repetitive-poles", "vegetation"):
        scene = make_scene(name, seed=0)
        c = scene.compile()
        xs = np.concatenate([c.seg[:, [0, 2]].ravel(), c.circle[:, 0], c.vseg[:, [0, 2]].ravel()])
        assert xs.min() <= -MARGIN + 25.0 and xs.max() >= 80.0 + MARGIN - 25.0, name
