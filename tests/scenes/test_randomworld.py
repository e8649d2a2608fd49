"""The ``random-world`` family (scenes/randomworld.py) and planned routes (scenes/routes.py): invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from scenes import make_scene, semantic_label
from scenes.model import Circle, Disc, LineTrajectory, Polygon, Polyline, Scene, WaypointTrajectory
from scenes.randomworld import RANDOM_WORLD, TUNNEL_REACH, door_leaf, walking_legs
from scenes.registry import FAMILIES, UNLABELED
from scenes.routes import ROUTE_STEP, clearance_of, fillet, plan_route, turn_rates
from scenes.sensor import LuxConfig
from slamfd.core.errors import SceneError


def _arrays(scene: Scene) -> list[np.ndarray]:
    traj = scene.trajectory
    out = [traj.points if isinstance(traj, WaypointTrajectory) else traj.start]
    for o in scene.static:
        out.append(o.center if isinstance(o, Circle) else o.points)
    out += [v.points for v in scene.volumes]
    for m in scene.mobile:
        out.append(m.center if isinstance(m, Disc) else m.pose)
    return out


@pytest.mark.parametrize("variant", ["road", "indoor"])
def test_the_same_seed_gives_the_same_world_and_another_seed_another(variant):
    a = make_scene("random-world", seed=5, variant=variant, frames=30)
    b = make_scene("random-world", seed=5, variant=variant, frames=30)
    c = make_scene("random-world", seed=6, variant=variant, frames=30)
    assert a.params == b.params and a.sensor == b.sensor
    for x, y in zip(_arrays(a), _arrays(b), strict=True):
        np.testing.assert_array_equal(x, y)
    assert a.params != c.params


def test_fixing_a_parameter_at_its_drawn_value_leaves_the_world_unchanged():
    a = make_scene("random-world", seed=11, frames=20)
    given = {k: a.params[k] for k in RANDOM_WORLD.names}
    b = make_scene("random-world", seed=11, **given)
    for x, y in zip(_arrays(a), _arrays(b), strict=True):
        np.testing.assert_array_equal(x, y)
    # one factor fixed: the others are drawn as before
    c = make_scene("random-world", seed=11, frames=20, odom_noise=0.5)
    assert c.params["odom_noise"] == 0.5 and c.sensor["odom_noise"] == 0.5
    assert {k: v for k, v in c.params.items() if k != "odom_noise"} == {
        k: v for k, v in a.params.items() if k != "odom_noise"
    }


@pytest.mark.parametrize("seed", range(4))
def test_the_primitives_are_family_names_and_the_label_is_objective_only(seed):
    for variant in ("road", "indoor"):
        scene = make_scene("random-world", seed=seed, variant=variant, frames=40)
        prims = scene.params["primitives"]
        assert prims and prims == sorted(prims)
        assert set(prims) <= set(FAMILIES) - {"random-world"}
        assert not any(FAMILIES[p].circuit for p in prims)
        assert semantic_label(scene) == UNLABELED
        scene.validate_kinds()


@pytest.mark.parametrize("seed", range(6))
def test_the_sequence_factors_reach_the_sensor_block(seed):
    scene = make_scene("random-world", seed=seed, frames=25)
    p, cfg = scene.params, LuxConfig.from_dict(scene.sensor)
    assert cfg.period == pytest.approx(p["subsample"] / p["rate"])
    fov = 180.0 if p["variant"] == "indoor" else 110.0
    assert cfg.sweep_duration == pytest.approx(fov / 360.0 / p["rate"])  # subsampling keeps the sweep
    for key in ("range_noise", "dropout", "odom_noise", "odom_yaw_noise", "odom_turn_noise", "odom_tail"):
        assert getattr(cfg, key) == p[key]
    assert cfg.max_speed == pytest.approx(p["prior_factor"] * p["speed"])
    assert scene.trajectory.route_frames(cfg.period) >= p["frames"]


def test_the_labeler_takes_the_drawn_local_map_length():
    from simulator.labels import local_map_length

    scene = make_scene("random-world", seed=2, frames=10, map_frames=3, map_spacing=0.45)
    assert local_map_length(scene) == (3, 0.45)
    assert local_map_length(make_scene("tunnel", seed=0)) == (5, 0.8)


@pytest.mark.parametrize("seed", range(5))
def test_an_indoor_route_keeps_its_clearance_and_its_turn_rate(seed):
    scene = make_scene("random-world", seed=seed, variant="indoor", frames=80)
    p, traj = scene.params, scene.trajectory
    clearance = p["route_clearance"]
    assert clearance_of(traj.points, scene.static) >= clearance - 1e-6
    period = p["subsample"] / p["rate"]
    rates = turn_rates(traj, period, p["frames"])
    assert rates.max() <= p["turn_rate"] * 1.001
    # the labeler's pre-roll drives back along the first leg: that stretch is clear too
    first = traj.points[1] - traj.points[0]
    back = traj.points[0] - first / np.linalg.norm(first) * (p["map_frames"] - 1) * p["map_spacing"]
    assert clearance_of(np.vstack([back, traj.points[:1]]), scene.static) >= clearance - 1e-6


def test_planned_routes_in_a_cluttered_room_keep_clear_and_turn_within_the_limit():
    box = np.array([[0, 0], [30, 0], [30, 20], [0, 20], [0, 0]], float)
    static = [
        Polyline(box),
        Circle((10, 10), 1.0),
        Circle((20, 5), 0.5),
        Polygon([[15, 12], [18, 12], [18, 15]]),
    ]
    for seed in range(4):
        route = plan_route(
            np.random.default_rng(seed), shapely.Polygon(box), static, 80.0, 1.0, 1.2, 0.6, lead=3.0
        )
        assert clearance_of(route, static) >= 0.6 - 1e-9
        length = np.hypot(*np.diff(route, axis=0).T).sum()
        assert length >= 80.0
        traj = WaypointTrajectory(route, speed=1.0, frames=300, smoothing=ROUTE_STEP)
        assert turn_rates(traj, 0.2, 300).max() <= 1.2
        assert turn_rates(traj, 0.2, 300).max() > 0.5  # the robot does turn
    with pytest.raises(SceneError, match="route"):
        plan_route(np.random.default_rng(0), shapely.Polygon(box).buffer(-9.5), [], 10.0, 1.0, 1.0, 0.6)


def test_a_fillet_rounds_a_right_angle_with_its_radius():
    r = 2.0
    out = fillet(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]), r, step=0.01)
    # tangent points at r * tan(45 deg) = r from the corner; the arc's centre is (10 - r, r)
    arc = out[(out[:, 0] > 10.0 - r + 1e-9) & (out[:, 1] < r - 1e-9)]
    assert len(arc) > 10
    np.testing.assert_allclose(np.hypot(arc[:, 0] - (10 - r), arc[:, 1] - r), r, atol=1e-9)
    assert np.hypot(*np.diff(out, axis=0).T).max() <= 0.01 + 1e-12
    np.testing.assert_array_equal(out[0], [0, 0])
    np.testing.assert_array_equal(out[-1], [10, 10])
    with pytest.raises(SceneError, match="too short"):
        fillet(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 2.0)


def test_walking_legs_one_leg_stands_while_the_other_swings():
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 6.0]])
    legs = walking_legs(path, 1.2, 0.0, 0.35, 0.06, 0.1)
    assert all(isinstance(d, Disc) and d.kind == "person" for d in legs)
    for t in np.linspace(0.3, 12.0, 97):
        active = [d for d in legs if d.active_at(t)]
        assert 1 <= len(active) <= 4  # two legs (at a phase boundary both phases of a leg)
        assert any(np.all(d.velocity == 0) for d in active)
        # every leg stays beside the body's path (a swing cuts the corner by less than a step)
        for d in active:
            c = d.center_at(t)
            assert shapely.distance(shapely.LineString(path), shapely.Point(c)) <= 0.1 + 0.35
    # on a straight path a standing foot is exactly its spread to the side, left leg left, right leg right
    straight = walking_legs(np.array([[0.0, 0.0], [20.0, 0.0]]), 1.0, 0.0, 0.4, 0.05, 0.12)
    feet = np.array([d.center for d in straight if np.all(d.velocity == 0) and 0 < d.center[0] < 19])
    np.testing.assert_allclose(np.abs(feet[:, 1]), 0.12, atol=1e-12)
    assert set(np.sign(feet[:, 1])) == {-1.0, 1.0}
    # a swing ends where the next stance starts: the feet do not jump
    swings = [d for d in legs if np.any(d.velocity != 0)]
    stances = {(round(d.active[0], 9)): d for d in legs if np.all(d.velocity == 0)}
    for d in swings:
        nxt = stances.get(round(d.active[1], 9))
        if nxt is not None and nxt.active[0] < 8.0:
            end = d.center_at(d.active[1])
            assert min(np.hypot(*(end - s.center)) for s in legs if np.all(s.velocity == 0)) < 1e-9


def test_closed_door_blocks_the_beam_and_an_open_one_does_not():
    from simulator.simulate import Simulator

    # a wall at x = 5 with a 1 m doorway at y in [-0.5, 0.5], a back wall at x = 9
    walls = [
        Polyline([[5.0, -20.0], [5.0, -0.5]]),
        Polyline([[5.0, 0.5], [5.0, 20.0]]),
        Polyline([[9.0, -20.0], [9.0, 20.0]]),
    ]
    sensor = {
        "mounts": [[0.0, 0.0, 0.0]],
        "fov_left": 1.0,
        "fov_right": -1.0,
        "resolution": 1.0,
        "exact": True,
    }

    def centre_return(doors):
        still = LineTrajectory(np.zeros(3), speed=0.0, frames=1)  # no motion during the sweep
        scene = Scene("door", static=tuple(walls + doors), trajectory=still, sensor=sensor)
        f = Simulator(scene).render(0, np.random.default_rng(0), np.zeros(3))
        k = np.flatnonzero((f.beam == 1) & (f.echo == 0))[0]
        return f.range[k], scene.objects()[f.object[k]].kind

    closed = door_leaf((5.0, -0.5), 1.0, math.pi / 2, 0.0)
    opened = door_leaf((5.0, -0.5), 1.0, math.pi / 2, -math.pi / 2)  # swung into the room beyond
    assert centre_return([closed]) == (pytest.approx(5.0, abs=1e-9), "door")
    assert centre_return([opened]) == (pytest.approx(9.0, abs=1e-9), "wall")
    np.testing.assert_allclose(opened.points[1], [6.0, -0.5], atol=1e-12)


def test_indoor_worlds_hold_people_clutter_and_doors_with_their_kinds():
    kinds = set()
    for seed in range(8):
        scene = make_scene("random-world", seed=seed, variant="indoor", frames=20, clutter=5.0, people=0.8)
        kinds |= {o.kind for o in scene.objects()}
    assert {"person", "clutter", "door", "wall"} <= kinds


@pytest.mark.parametrize("name", ["corridor", "office", "warehouse-aisles"])
def test_people_walk_the_indoor_families_without_moving_their_geometry(name):
    from scenes.kinds import KIND_CODE
    from simulator.simulate import Simulator

    plain = make_scene(name, seed=4, frames=30)
    busy = make_scene(name, seed=4, frames=30, people=30.0)
    assert not plain.mobile and busy.mobile and all(m.kind == "person" for m in busy.mobile)
    for a, b in zip(_arrays(plain), _arrays(busy), strict=False):  # the same static geometry and route
        np.testing.assert_array_equal(a, b)
    assert len(plain.static) == len(busy.static)
    frames = list(Simulator(busy).frames(seed=0, frames=30))
    person = KIND_CODE["person"]
    assert sum(int((f.kind == person).sum()) for f in frames) > 0
    first = busy.first_mobile_id
    for f in frames:  # every person return is a leg's
        assert np.all(f.object[f.kind == person] >= first)


def _walls_close_on_both_sides(scene, reach: float) -> bool:
    """Whether, at some metre of the route, a wall, guardrail or curb lies within ``reach`` on both sides
    (shapely: a perpendicular segment of that length to each side crosses one)."""
    kinds = ("wall", "guardrail", "curb")
    lines = [o.points for o in scene.static if isinstance(o, Polyline) and o.kind in kinds]
    walls = shapely.union_all([shapely.LineString(p) for p in lines])
    tr = scene.trajectory
    for s in np.arange(1.0, tr.length - 1.0, 1.0):
        p = tr.point_at_distance(s)
        d = tr.point_at_distance(s + 0.5) - tr.point_at_distance(s - 0.5)
        n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
        left, right = shapely.LineString([p, p + reach * n]), shapely.LineString([p, p - reach * n])
        if left.intersects(walls) and right.intersects(walls):
            return True
    return False


def test_a_road_world_names_tunnel_where_walls_close_in_on_both_sides():
    # leave-one-family-out holds a random world out with every family it names: a stretch walled on both
    # sides within the tunnel family's reach is a tunnel's primitive, and only then
    named = []
    for seed in range(12):
        scene = make_scene("random-world", seed=seed, variant="road")
        tunnel = "tunnel" in scene.params["primitives"]
        assert tunnel == _walls_close_on_both_sides(scene, TUNNEL_REACH), seed
        assert not tunnel or "parallel-walls" in scene.params["primitives"]
        named.append(tunnel)
    assert named.count(True) == 1  # seed 8
