"""Analytic ground truth for the ray caster, and agreement with a shapely reference caster."""

import dataclasses

import numpy as np
import pytest
import shapely

from scenes.kinds import KIND_CODE
from scenes.model import Box, Circle, Disc, Polygon, Polyline, Volume, WaypointTrajectory
from simulator import Simulator
from simulator.raycast import _acos01, shapely_cast

from .util import beam_range, render, scene, wall_x

CENTRE = 200  # beam index of angle 0 in the default fan (+50 - 200 * 0.25)


def test_beam_facing_a_wall_at_distance_d_returns_d():
    for d in (0.5, 7.3, 42.0, 120.0):
        f = render(scene([wall_x(d)]))
        assert f.angle[f.beam == CENTRE][0] == 0.0
        assert beam_range(f, 0, CENTRE) == pytest.approx(d, abs=1e-12)
        # every other beam: d / cos(a), and the point lies on the wall
        assert np.allclose(f.range, d / np.cos(f.angle), atol=1e-9)
        assert np.allclose(f.xy[:, 0], d, atol=1e-9)


def test_tangent_beam_hits_a_circle_and_a_just_missing_beam_does_not():
    # the centre beam runs along y = 0; a circle of radius 1 centred at (10, 1) touches it at (10, 0)
    f = render(scene([Circle([10.0, 1.0], 1.0)]))
    assert beam_range(f, 0, CENTRE) == pytest.approx(10.0, abs=1e-9)
    f = render(scene([Circle([10.0, 1.0], 1.0 - 1e-9)]))
    assert beam_range(f, 0, CENTRE) is None
    f = render(scene([Circle([10.0, 0.0], 1.0)]))
    assert beam_range(f, 0, CENTRE) == pytest.approx(9.0, abs=1e-12)


def test_the_nearest_of_two_walls_wins():
    for order in ((wall_x(20.0), wall_x(8.0)), (wall_x(8.0), wall_x(20.0))):
        f = render(scene(order))
        assert np.allclose(f.xy[:, 0], 8.0)
        assert set(f.object.tolist()) == {[o.points[0, 0] for o in order].index(8.0)}


def test_max_range_and_reflectivity_limit():
    # reflectivity 1 reaches 50 * sqrt(10) = 158.1 m; with range_at_10 = 100 the 200 m cap applies
    assert beam_range(render(scene([wall_x(150.0, 1.0)])), 0, CENTRE) == pytest.approx(150.0)
    assert beam_range(render(scene([wall_x(160.0, 1.0)])), 0, CENTRE) is None
    assert beam_range(render(scene([wall_x(199.0, 1.0)], range_at_10=100.0)), 0, CENTRE) == pytest.approx(199)
    assert beam_range(render(scene([wall_x(201.0, 1.0)], range_at_10=100.0)), 0, CENTRE) is None
    # 10 % remission: about 50 m
    assert beam_range(render(scene([wall_x(49.0, 0.1)])), 0, CENTRE) == pytest.approx(49.0)
    assert beam_range(render(scene([wall_x(51.0, 0.1)])), 0, CENTRE) is None
    # the beam at 45 degrees reaches the 10 % wall at 30 m only at 42.4 m: still seen; at 40 m: 56.6 m, lost
    f = render(scene([wall_x(40.0, 0.1)]))
    assert f.range.max() <= 50.0 and beam_range(f, 0, 20) is None
    # closer than the minimum range: no return
    assert render(scene([wall_x(0.1)], min_range=0.3)).n == 0  # 0.1 / cos(60 deg) = 0.2 m
    assert render(scene([wall_x(0.2)], min_range=0.3)).range.min() >= 0.3


def test_a_far_wall_still_occludes_what_is_behind_it():
    # a dark wall beyond its reflectivity range hides a bright one behind it
    f = render(scene([wall_x(60.0, 0.1), wall_x(70.0, 1.0)]))
    assert f.n == 0


def test_ground_truth_on_a_known_wall():
    yaw = 0.3
    c, s = np.cos(yaw), np.sin(yaw)
    # a wall perpendicular to the heading, 10 m ahead of a vehicle at (5, -2) heading 0.3 rad
    p = np.array([5.0, -2.0]) + 10.0 * np.array([c, s])
    t = np.array([-s, c])
    wall = Polyline([p - 80 * t, p + 80 * t], kind="guardrail")
    f = render(scene([Circle([-50, -50], 1.0), wall], start=(5.0, -2.0, yaw)))
    assert f.n > 300
    assert np.all(f.object == 1) and np.all(f.kind == KIND_CODE["guardrail"])
    assert np.allclose(f.normal, [-1.0, 0.0], atol=1e-12)  # vehicle frame, toward the sensor
    assert np.allclose(f.incidence, np.abs(f.angle), atol=1e-9)
    assert np.allclose(f.range * np.cos(f.angle), 10.0, atol=1e-9)


def test_circle_normal_and_incidence():
    f = render(scene([Circle([10.0, 0.0], 2.0)]))
    hit = f.xy  # the sensor is at the origin of a vehicle at the world origin
    n = (hit - [10.0, 0.0]) / 2.0
    assert np.allclose(f.normal, n, atol=1e-9)
    d = hit / np.linalg.norm(hit, axis=1, keepdims=True)
    assert np.allclose(np.cos(f.incidence), -np.sum(d * n, axis=1), atol=1e-9)


def test_polygon_back_faces_never_shadow_the_front():
    sq = Polygon([[10, -1], [12, -1], [12, 1], [10, 1]])
    for poly in (sq, Polygon(sq.points[::-1])):  # both orientations
        f = render(scene([poly]))
        assert beam_range(f, 0, CENTRE) == pytest.approx(10.0)
        assert np.all(f.xy[:, 0] <= 12.0 + 1e-9) and np.all(f.xy[:, 0] >= 10.0 - 1e-9)


def test_mobile_box_is_hit_at_its_pose_at_the_beam_time():
    u = 20.0  # closing speed, m/s; the front face starts at x = 15
    box = Box([4.0, 40.0], [17.0, 0.0, 0.0], [-u, 0.0], kind="truck")
    sc = scene([], mobile=[box])
    sim = Simulator(sc)
    f = render(sc, k=2)
    assert np.all(f.kind == KIND_CODE["truck"]) and np.all(f.object == 0)
    face = 15.0 - u * f.stamp
    assert np.allclose(f.range * np.cos(f.angle), face, atol=1e-9)
    assert f.stamp.min() == pytest.approx(2 * sim.period)
    assert np.allclose(f.normal, [-1.0, 0.0])


def test_turning_box_matches_its_corners():
    box = Box([4.0, 2.0], [12.0, 3.0, 0.2], [1.0, -2.0], yaw_rate=0.8)
    f = render(scene([], mobile=[box], sweep=0.0), k=3)
    t = 3 / 12.5
    corners = box.corners_at(t)
    world = f.xy  # vehicle at the origin, no motion
    # every return lies on one edge of the box at time t
    d = np.full(len(world), np.inf)
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        e = b - a
        u = np.clip(((world - a) @ e) / (e @ e), 0, 1)
        d = np.minimum(d, np.linalg.norm(world - (a + u[:, None] * e), axis=1))
    assert f.n > 5 and d.max() < 1e-9


def test_mobile_disc():
    disc = Disc(0.5, [10.0, -3.0], [0.0, 12.5 * 3.0 / 2.0])  # reaches y = 0 at t = 0.16 s, frame 2
    f = render(scene([], mobile=[disc], sweep=0.0), k=2)
    assert beam_range(f, 0, CENTRE) == pytest.approx(9.5)
    assert np.all(f.kind == KIND_CODE["pedestrian"])


def _random_scene(rng, n_seg=25, n_circ=8, n_poly=4, turning=False):
    static = []
    for _ in range(n_seg):
        p = rng.uniform(-40, 40, 2)
        static.append(Polyline([p, p + rng.uniform(-15, 15, 2), p + rng.uniform(-15, 15, 2)]))
    while len(static) < n_seg + n_poly:
        # random simple polygons (often not convex); the vehicle must be outside them
        c = rng.uniform(-30, 30, 2)
        ring = shapely.Point(c).buffer(4.0).exterior
        at = np.sort(rng.uniform(0, 1, 6))
        pts = np.array([ring.interpolate(x, normalized=True).coords[0] for x in at])
        pts = c + (pts - c) * rng.uniform(0.3, 1.0, (6, 1))
        poly = shapely.Polygon(pts)
        if poly.is_valid and poly.distance(shapely.Point(0, 0)) > 8.0:
            static.append(Polygon(pts))
    for _ in range(n_circ):
        static.append(Circle(rng.uniform(-30, 30, 2), float(rng.uniform(0.1, 1.0))))
    mobile = [Box([4.5, 1.8], [*rng.uniform(-20, 20, 2), rng.uniform(-3, 3)]) for _ in range(2)]
    mobile = [m for m in mobile if np.hypot(*m.pose[:2]) > 8.0]
    start = (*rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi))
    rig = [
        [3.7, 0.0, 0.0],
        [3.5, 0.85, 75.0],
        [-0.9, 0.85, 150.0],
        [-0.9, -0.85, -145.0],
        [3.5, -0.85, -70.0],
    ]
    sc = scene(
        static,
        mobile=mobile,
        start=start,
        speed=15.0,
        frames=5,
        mounts=rig,
        min_range=0.0,
        range_at_10=1000.0,
    )
    if turning:  # a tight turn: the heading changes by about 0.5 degree a sweep (the focused fan, too)
        route = WaypointTrajectory(
            [[0, 0], [2.5, 0], [2.5 + 5 * np.cos(0.8), 5 * np.sin(0.8)]], speed=15.0, frames=5, smoothing=2.0
        )
        sc = dataclasses.replace(sc, trajectory=route, sensor={**sc.sensor, "focused": True})
    return sc


@pytest.mark.slow
@pytest.mark.parametrize("seed, turning", [(0, False), (1, False), (2, False), (3, True), (4, True)])
def test_agrees_with_a_shapely_reference_caster(seed, turning):
    rng = np.random.default_rng(seed)
    sc = _random_scene(rng, turning=turning)
    sim = Simulator(sc)
    k = 2
    p0, p1 = sim.pose(k * sim.period), sim.pose(k * sim.period + sim.sweep)
    assert (abs(p1[2] - p0[2]) > 0.005) == turning
    f = render(sc, k=k)
    ox, oy, dx, dy, _ = sim.rays(k)
    ref = shapely_cast(ox, oy, dx, dy, sc, max_dist=200.0, t=0.0, quad_segs=1024).reshape(ox.shape)
    ours = np.full(ox.shape, np.inf)
    inc = np.zeros(ox.shape)
    pole = np.zeros(ox.shape, dtype=bool)
    ours[f.sensor, f.beam] = f.range
    inc[f.sensor, f.beam] = f.incidence
    pole[f.sensor, f.beam] = f.kind == KIND_CODE["pole"]
    # shapely circles are inscribed polygons (chord error < 3e-7 m here): leave out oblique beams on them
    keep = ~(pole & (inc > np.deg2rad(60)))
    assert keep.sum() > 0.8 * ox.size
    both = np.isfinite(ours) & np.isfinite(ref) & keep
    assert np.array_equal(np.isfinite(ours)[keep], np.isfinite(ref)[keep])
    assert both.sum() > 1000
    assert np.abs(ours[both] - ref[both]).max() < 1e-6


def test_volume_returns_are_stochastic_and_echoes_are_ordered():
    hedge = Volume("vegetation", [[10, -30], [13, -30], [13, 30], [10, 30]], density=1.0)
    sc = scene([wall_x(14.0)], volumes=[hedge])
    frames = [render(sc, k=k) for k in range(4)]
    veg = KIND_CODE["vegetation"]
    for f in frames:
        v = f.kind == veg
        assert v.any() and (f.kind == KIND_CODE["wall"]).any()
        assert np.all(np.isnan(f.normal[v])) and np.all(np.isnan(f.incidence[v]))
        assert np.all(f.object[v] == 1)
        x = f.xy[v, 0]
        assert np.all((x >= 10.0 - 1e-9) & (x <= 13.0 + 1e-9))
        # within a beam, echo numbers count up from 0 and ranges grow with them
        key = f.sensor.astype(int) * 10000 + f.beam
        for b in np.unique(key):
            m = key == b
            assert np.array_equal(f.echo[m], np.arange(m.sum()))
            assert np.all(np.diff(f.range[m]) > 0)
        assert f.echo.max() <= 2
    a, b = frames[0], frames[1]
    assert not np.array_equal(a.range, b.range) or a.n != b.n


def test_beer_lambert_depth_and_pass_through():
    lam, thick = 0.5, 2.0
    slab = Volume("dust", [[10, -40], [10 + thick, -40], [10 + thick, 40], [10, 40]], density=lam)
    sc = scene([], volumes=[slab], max_echoes=1, frames=200)
    sim = Simulator(sc)
    from simulator import frame_rng

    n_beams, hits, depth = 0, 0, []
    for k in range(60):
        f = sim.render(k, frame_rng(0, k), (0, 0, 0))
        rays = np.abs(np.tan(sim.angles)) * 10 < 40  # beams that cross the slab through its front face
        n_beams += rays.sum()
        m = rays[f.beam]
        hits += m.sum()
        depth.append(f.xy[m, 0] - 10.0)
    # a beam at angle a crosses thick / cos(a) of dust: expected pass-through exp(-lam * thick / cos a)
    a = sim.angles[np.abs(np.tan(sim.angles)) * 10 < 40]
    expected = np.sum(1 - np.exp(-lam * thick / np.cos(a))) * 60
    assert hits == pytest.approx(expected, rel=0.05)
    depth = np.concatenate(depth)
    assert np.all((depth >= 0) & (depth <= thick + 1e-9))


def test_mobile_objects_exist_only_in_their_activity_window():
    box = Box([2.0, 30.0], [11.0, 0.0, 0.0], active=(0.1, 0.2))
    disc = Disc(0.5, [6.0, 0.0], active=(0.3, 10.0))
    sc = scene([wall_x(20.0)], mobile=[box, disc], sweep=0.0, frames=6)
    ranges = [beam_range(render(sc, k=k), 0, CENTRE) for k in range(5)]  # t = 0, 0.08, 0.16, 0.24, 0.32
    assert ranges == [
        pytest.approx(20.0),
        pytest.approx(20.0),
        pytest.approx(10.0),
        pytest.approx(20.0),
        pytest.approx(5.5),
    ]
    # within a sweep: the box appears at t = 0.1, in the middle of frame 1's sweep (0.08 .. 0.104)
    f = render(scene([wall_x(20.0)], mobile=[box], frames=3), k=1)
    near = f.range * np.cos(f.angle) < 15.0
    m = np.abs(f.angle) < np.deg2rad(55.0)  # the beams that can meet the box (30 m wide, 10 m ahead)
    assert near.any() and (~near).any()
    assert np.array_equal(near[m], f.stamp[m] >= 0.1)


@pytest.mark.parametrize("start_x, speed", [(0.0, 0.0), (-1.05, 5.0)])
def test_sensor_inside_a_dust_cloud(start_x, speed):
    # a dust square around the sensor and a wall 15 m ahead. In the second case the sensor starts 5 cm
    # outside the cloud and drives in during the first sweep (inside state from the crossings' parity).
    lam = 0.05
    cloud = Volume("dust", [[-1.0, -40.0], [40.0, -40.0], [40.0, 40.0], [-1.0, 40.0]], density=lam)
    sc = scene(
        [wall_x(start_x + 15.0)],
        volumes=[cloud],
        start=(start_x, 0.0, 0.0),
        speed=speed,
        max_echoes=1,
        min_range=0.0,
        frames=40,
    )
    sim = Simulator(sc)
    from simulator import frame_rng

    dust, total, expected = 0, 0, 0.0
    for k in range(10):
        f = sim.render(k, frame_rng(3, k), (0, 0, 0))
        total += f.n
        dust += np.sum(f.kind == KIND_CODE["dust"])
        ox, oy, dx, dy, _ = sim.rays(k)
        # path length inside the dust before the wall: from max(origin, -1) to the wall
        wall = start_x + 15.0
        inside = (wall - np.maximum(ox[0], -1.0)) / dx[0]
        expected += np.sum(1.0 - np.exp(-lam * inside))
    assert total == 10 * len(sim.angles)  # every beam returns: dust or the wall
    assert dust == pytest.approx(expected, abs=4 * np.sqrt(expected))


def test_a_beam_through_many_hedges_keeps_the_nearest_crossings():
    hedges = [
        Volume("vegetation", [[x, -0.5], [x + 0.5, -0.5], [x + 0.5, 0.5], [x, 0.5]], density=0.3)
        for x in np.arange(5.0, 17.0, 1.0)
    ]  # 12 hedges: 24 crossings on the centre beam
    sc = scene([], volumes=hedges, min_range=0.0)
    f = render(sc)
    c = f.beam == CENTRE
    x = f.xy[c, 0]
    # the returns lie inside hedges, nearest first, and within the 16 kept crossings (8 hedges)
    assert np.all(np.diff(x) > 0)
    assert np.all(((x - 5.0) % 1.0) <= 0.5 + 1e-9)
    assert np.all(x <= 12.5 + 1e-9)


def test_a_full_circle_fan_agrees_with_shapely():
    # one sensor scanning 360 degrees: spans wrap around +-pi and the half-plane culling is off
    rng = np.random.default_rng(9)
    sc = _random_scene(rng, n_seg=30, n_circ=0, n_poly=3)
    sc = dataclasses.replace(
        sc,
        sensor={
            "exact": True,
            "mounts": [[0.5, 0.2, 30.0]],
            "fov_left": 180.0,
            "fov_right": -179.5,
            "resolution": 0.5,
            "range_at_10": 1000.0,
            "min_range": 0.0,
        },
    )
    sim = Simulator(sc)
    f = render(sc, k=1)
    ox, oy, dx, dy, _ = sim.rays(1)
    ref = shapely_cast(ox, oy, dx, dy, sc, t=0.0).reshape(ox.shape)
    ours = np.full(ox.shape, np.inf)
    ours[f.sensor, f.beam] = f.range
    assert ox.shape == (1, 720)
    assert np.array_equal(np.isfinite(ours), np.isfinite(ref))
    both = np.isfinite(ours)
    assert both.sum() > 300 and np.abs(ours[both] - ref[both]).max() < 1e-6


def test_kernel_arccos_matches_numpy():
    x = np.concatenate([np.linspace(0.0, 1.0, 20001), [0.5, np.nextafter(0.5, 1.0), 1e-300, 1.0 - 1e-16]])
    got = np.array([_acos01(v) for v in x])
    assert np.max(np.abs(got - np.arccos(x))) <= 4.5e-16
    assert got[0] == np.pi / 2 and got[20000] == 0.0
    assert np.isnan(_acos01(np.nan))
