"""The indoor families (scenes/families/indoor.py): geometric promises, determinism, YAML and labels."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from scenes import make_scene, semantic_label
from scenes.families import MARGIN, ROBOT_CLEARANCE, ROBOT_SCANNER_RANGE, ROBOT_SPEED
from scenes.families.indoor import hall_extent
from scenes.model import Polygon, Polyline
from scenes.registry import FAMILIES, pole_window
from scenes.yamlio import dump_scene, load_scene, scene_to_dict

INDOOR = ("corridor", "office", "hall", "warehouse-aisles")
ROUTE = 100 * ROBOT_SPEED * 0.08  # default frames at the default speed, metres


def all_points(scene) -> np.ndarray:
    return np.vstack([o.points for o in scene.static if not hasattr(o, "center")])


@pytest.mark.parametrize("name", INDOOR)
def test_indoor_families_are_registered_with_a_robot_speed(name):
    f = FAMILIES[name]
    assert not f.circuit and f.spec.names[:2] == ("frames", "speed")
    scene = make_scene(name, seed=0)
    assert scene.params["speed"] == ROBOT_SPEED == 1.0 == scene.trajectory.speed
    assert scene.trajectory.frames == 100
    for p in f.spec.params[2:]:
        assert p.help and (p.type is not float or p.unit or "remission" in p.help or "fraction" in p.help), p


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("name", INDOOR)
def test_polygons_are_valid_and_the_robot_keeps_clear(name, seed):
    scene = make_scene(name, seed=seed)
    scene.validate_kinds()
    for o in scene.static:
        if isinstance(o, Polygon):
            poly = shapely.Polygon(o.points)
            assert poly.is_valid and poly.area > 0
    route = shapely.LineString([(0, 0), (ROUTE, 0)])
    c = scene.compile()
    segs = shapely.linestrings(c.seg.reshape(-1, 2, 2))
    assert shapely.distance(segs, route).min() >= ROBOT_CLEARANCE - 1e-9


@pytest.mark.parametrize("name", INDOOR)
def test_same_seed_same_scene(name):
    a, b, c = make_scene(name, seed=11), make_scene(name, seed=11), make_scene(name, seed=12)
    np.testing.assert_array_equal(a.compile().seg, b.compile().seg)
    assert a.params == b.params and a.params != c.params
    assert not np.array_equal(a.compile().seg, c.compile().seg)


@pytest.mark.parametrize("name", INDOOR)
def test_yaml_round_trip(tmp_path, name):
    scene = make_scene(name, seed=4, frames=20)
    path = tmp_path / "s.yaml"
    dump_scene(scene, path)
    back = load_scene(path)
    assert back.family == name and back.params == scene.params
    assert scene_to_dict(back) == scene_to_dict(scene)
    np.testing.assert_array_equal(back.compile().seg, scene.compile().seg)
    assert semantic_label(back) == semantic_label(scene)


# ------------------------------------------------------------------------------------------- corridor


@pytest.mark.parametrize("seed", range(6))
def test_corridor_walls_are_parallel_and_as_far_apart_as_asked(seed):
    scene = make_scene("corridor", seed=seed, doors=False)
    p = scene.params
    assert 1.5 <= p["width"] <= 4.0
    left, right = scene.static
    assert np.all(left.points[:, 1] == left.points[0, 1]) and np.all(right.points[:, 1] == right.points[0, 1])
    assert left.points[0, 1] - right.points[0, 1] == pytest.approx(p["width"])
    assert (left.points[0, 1] + right.points[0, 1]) / 2 == pytest.approx(-p["offset"])
    for w in (left, right):
        assert w.points[:, 0].min() <= -MARGIN and w.points[:, 0].max() >= ROUTE + MARGIN
    assert semantic_label(scene) == -1


def test_corridor_doors_are_regular_flush_by_default_and_recessed_on_request():
    flush = make_scene("corridor", seed=2, doors=True)
    p = flush.params
    assert p["door_depth"] == 0.0 and 2.2 <= p["door_spacing"] <= 2.8
    doors = [o for o in flush.static if o.reflectivity == p["door_reflectivity"]]
    lefts = sorted(o.points[0, 0] for o in doors if o.points[0, 1] > 0)
    np.testing.assert_allclose(np.diff(lefts), p["door_spacing"], rtol=1e-9)
    # flush: every wall point is on one of the two lines
    ys = np.unique(np.round(all_points(flush)[:, 1], 12))
    assert len(ys) == 2 and ys[1] - ys[0] == pytest.approx(p["width"])
    assert semantic_label(flush) == -1
    recessed = make_scene("corridor", seed=2, doors=True, door_depth=0.05)
    ys = np.unique(np.round(np.abs(all_points(recessed)[:, 1] + recessed.params["offset"]), 9))
    np.testing.assert_allclose(ys, [p["width"] / 2, p["width"] / 2 + 0.05], atol=1e-9)
    # recessed doors at the default pitch (2.2-2.8 m) repeat within the car prior's reach (2.97 m at 1 m/s)
    assert semantic_label(recessed) == -1
    assert semantic_label(make_scene("corridor", seed=2, doors=True, door_depth=0.05, door_spacing=3.5)) == 1


def test_corridor_rejects_a_width_the_robot_does_not_fit_in():
    from scenes import SceneError

    with pytest.raises(SceneError, match="corridor: params.width: must keep the robot 0.5 m"):
        make_scene("corridor", width=1.2, offset=0.2)
    with pytest.raises(SceneError, match="params.door_width: must be less than door_spacing"):
        make_scene("corridor", doors=True, door_spacing=0.9, door_width=0.95)


# --------------------------------------------------------------------------------------------- office


@pytest.mark.parametrize("seed", range(3))
def test_office_has_doorways_with_corners_rooms_and_furniture(seed):
    # the layout without the panes cut into its corridor walls afterwards (tests/simulator/test_glass.py
    # holds that they only split the walls)
    scene = make_scene("office", seed=seed, glass=0.0)
    p = scene.params
    half = p["width"] / 2
    walls = [o for o in scene.static if isinstance(o, Polyline)]
    furniture = [o for o in scene.static if isinstance(o, Polygon)]
    assert furniture and all(o.kind == "building" for o in furniture)
    for side in (1, -1):
        # the corridor wall of this side: pieces on y = side * half with gaps (doorways) between them
        pieces = sorted(
            (o.points[:, 0].min(), o.points[:, 0].max())
            for o in walls
            if len(o.points) == 2 and np.all(o.points[:, 1] == side * half)
        )
        gaps = np.array([b[0] - a[1] for a, b in zip(pieces, pieces[1:], strict=False)])
        near = np.array([abs(a[1]) < 20 for a in pieces[:-1]])
        assert len(gaps) > 50 and np.all(gaps[near] > 0.5)
        np.testing.assert_allclose(gaps, min(p["door_width"], gaps.max()), rtol=1e-9)
        # rooms: U-shaped polylines behind the wall, with corners (right angles) at the back
        rooms = [o for o in walls if len(o.points) == 4 and np.all(side * o.points[:, 1] >= half - 1e-9)]
        assert len(rooms) >= len(gaps)
        for r in rooms[:10]:
            d = np.diff(r.points, axis=0)
            assert np.all(np.abs((d[:-1] * d[1:]).sum(axis=1)) < 1e-9)  # consecutive edges perpendicular
        # every doorway opens into a room
        for (_, a), (b, _) in zip(pieces, pieces[1:], strict=False):
            assert any(r.points[:, 0].min() <= a and b <= r.points[:, 0].max() for r in rooms)
    # furniture stands inside the rooms, off the corridor
    for o in furniture:
        assert np.all(np.abs(o.points[:, 1]) > half + 0.3)
    assert semantic_label(scene) == 1


# ----------------------------------------------------------------------------------------------- hall


@pytest.mark.parametrize("seed", range(4))
def test_hall_is_a_closed_room_of_the_size_asked_around_the_route(seed):
    scene = make_scene("hall", seed=seed, pillars=False)
    p = scene.params
    (room,) = scene.static
    assert 40 <= p["width"] <= 120 and 40 <= p["length"] <= 120
    np.testing.assert_array_equal(room.points[0], room.points[-1])
    (x0, y0), (x1, y1) = room.points.min(axis=0), room.points.max(axis=0)
    assert y1 - y0 == pytest.approx(p["width"]) and y0 == -y1
    assert x1 - x0 == pytest.approx(max(p["length"], ROUTE + p["width"]))
    assert x0 < 0 and x1 > ROUTE and (x0 + x1) / 2 == pytest.approx(ROUTE / 2)
    reach = min(p["width"] / 2, -x0)
    assert semantic_label(scene) == (-1 if reach > ROBOT_SCANNER_RANGE else 1)


def test_hall_label_follows_what_a_robot_scanner_reaches():
    assert semantic_label(make_scene("hall", width=100.0, length=100.0, pillars=False)) == -1
    assert semantic_label(make_scene("hall", width=50.0, length=100.0, pillars=False)) == 1
    with_pillars = make_scene("hall", width=100.0, length=100.0, pillars=True, pillar_spacing=12.0)
    assert semantic_label(with_pillars) == 1
    pillars = [o for o in with_pillars.static if isinstance(o, Polygon)]
    centres = np.array([o.points.mean(axis=0) for o in pillars])
    assert len(pillars) >= 16
    np.testing.assert_allclose(np.diff(np.unique(np.round(centres[:, 1], 9))), 12.0)
    assert np.abs(centres[:, 1]).min() == pytest.approx(6.0)
    # a route too long for the hall stretches the hall
    x0, x1, _ = hall_extent(dict(with_pillars.params, frames=3000))
    assert x1 - x0 >= 3000 * 0.08 + 100.0 - 1e-9


# ----------------------------------------------------------------------------------- warehouse aisles


@pytest.mark.parametrize("seed", range(4))
def test_warehouse_uprights_repeat_at_exactly_the_spacing_before_the_back_panels(seed):
    scene = make_scene("warehouse-aisles", seed=seed)
    p = scene.params
    uprights = [o for o in scene.static if isinstance(o, Polygon)]
    panels = [o for o in scene.static if isinstance(o, Polyline)]
    assert all(o.kind == "pole" for o in uprights) and len(panels) == 2
    half = p["aisle"] / 2
    for side in (1, -1):
        row = [o for o in uprights if np.sign(o.points[0, 1]) == side]
        xs = np.sort([o.points[:, 0].mean() for o in row])
        np.testing.assert_allclose(np.diff(xs), p["spacing"], rtol=1e-9)
        assert xs.min() <= -MARGIN + 2 * p["spacing"] and xs.max() >= ROUTE + MARGIN - p["spacing"]
        # the uprights face the aisle at its half width
        assert min(np.abs(o.points[:, 1]).min() for o in row) == pytest.approx(half)
        sizes = {round(float(np.ptp(o.points[:, 0])), 12) for o in row}
        assert sizes == {round(p["upright_size"], 12)}
        (panel,) = [o for o in panels if np.sign(o.points[0, 1]) == side]
        assert np.all(panel.points[:, 1] == side * (half + p["rack_depth"]))
    assert semantic_label(scene) == (-1 if p["spacing"] <= pole_window(1.0) else 1)


def test_warehouse_label_follows_the_motion_window_at_the_robot_speed():
    assert pole_window(1.0) == pytest.approx((130 / 3.6 + 1.0) * 0.08)  # 2.97 m
    assert semantic_label(make_scene("warehouse-aisles", spacing=1.35)) == -1
    assert semantic_label(make_scene("warehouse-aisles", spacing=2.9)) == -1
    assert semantic_label(make_scene("warehouse-aisles", spacing=3.1)) == 1
    assert semantic_label(make_scene("warehouse-aisles", spacing=3.1, speed=3.0)) == -1
