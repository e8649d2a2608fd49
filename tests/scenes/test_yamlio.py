"""Scene YAML: the round trip, and every rejected case with the exact message it gives."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from scenes import SceneError, dump_scene, load_scene, make_scene, scene_from_dict, scene_to_dict
from scenes.model import Box, Circle, Disc, LineTrajectory, Polygon, Polyline, WaypointTrajectory
from tests.common import ROOT

CORRIDOR = ROOT / "scenes" / "data" / "my-corridor.yaml"


def _write(tmp_path, text: str, name: str = "my.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _error(tmp_path, text: str) -> str:
    path = _write(tmp_path, text)
    with pytest.raises(SceneError) as exc:
        load_scene(path)
    message = str(exc.value)
    assert "\n" not in message
    return message.replace(str(path), "my.yaml")


def assert_same_scene(a, b):
    ca, cb = a.compile(), b.compile()
    for field in (
        "seg",
        "seg_object",
        "circle",
        "circle_object",
        "vseg",
        "vseg_volume",
        "volume_density",
        "object_kind",
        "object_reflectivity",
    ):
        np.testing.assert_array_equal(getattr(ca, field), getattr(cb, field), err_msg=field)
    assert len(a.mobile) == len(b.mobile)
    for m, n in zip(a.mobile, b.mobile, strict=True):
        assert type(m) is type(n)
        for t in (0.0, 3.3):
            if isinstance(m, Box):
                np.testing.assert_array_equal(m.corners_at(t), n.corners_at(t))
            else:
                np.testing.assert_array_equal(m.center_at(t), n.center_at(t))
        assert m.active == n.active and m.kind == n.kind and m.reflectivity == n.reflectivity
    ta, tb = a.trajectory, b.trajectory
    assert type(ta) is type(tb) and ta.speed == tb.speed and ta.frames == tb.frames
    for t in (0.0, 1.7, 4.0):
        np.testing.assert_array_equal(ta.pose_at(t), tb.pose_at(t))
    assert (a.name, a.family, a.params, a.sensor) == (b.name, b.family, b.params, b.sensor)


# ------------------------------------------------------------------------------------------ reading


def test_the_design_example_loads_with_its_values_and_defaults():
    scene = load_scene(CORRIDOR)
    wall, pole, building = scene.static
    assert isinstance(wall, Polyline) and wall.kind == "wall"
    np.testing.assert_array_equal(wall.points, [[-100, 4], [300, 4]])
    assert isinstance(pole, Circle) and pole.radius == 0.15 and pole.reflectivity == 0.5  # the default
    assert isinstance(building, Polygon) and building.kind == "building"
    (hedge,) = scene.volumes
    assert hedge.type == "vegetation" and hedge.density == 3.0 and hedge.reflectivity == 0.3
    (car,) = scene.mobile
    assert car.kind == "car" and car.yaw_rate == 0.0
    np.testing.assert_allclose(car.pose_at(2.0), [54.0, 1.5, 0.0])
    assert isinstance(scene.trajectory, LineTrajectory) and scene.trajectory.frames == 50
    assert scene.sensor == {"range_noise": 0.04, "dropout": 0.01}
    assert scene.family is None


def test_waypoints_trajectory_and_active_window(tmp_path):
    scene = load_scene(
        _write(
            tmp_path,
            """
name: w
mobile:
  - {type: disc, radius: 0.3, center: [5, 5], velocity: [1, 0], active: [2.0, 4.5], kind: cyclist}
trajectory: {type: waypoints, points: [[0, 0], [10, 0], [10, 10]], speed: 5, frames: 20, smoothing: 1.0}
""",
        )
    )
    traj = scene.trajectory
    assert isinstance(traj, WaypointTrajectory) and traj.length == 20.0 and traj.smoothing == 1.0
    (disc,) = scene.mobile
    assert isinstance(disc, Disc) and disc.active == (2.0, 4.5) and disc.kind == "cyclist"
    assert list(scene.mobile_active(1.0)) == [] and list(scene.mobile_active(1.0, 2.0)) == [0]


def test_floats_without_a_dot_are_numbers(tmp_path):
    scene = load_scene(_write(tmp_path, "static:\n  - {type: circle, center: [0, 3], radius: 1e-1}\n"))
    assert scene.static[0].radius == pytest.approx(0.1)
    assert scene.name == "my"  # the file stem when there is no name


# --------------------------------------------------------------------------------------- round trip


def test_round_trip_of_the_design_example(tmp_path):
    scene = load_scene(CORRIDOR)
    dump_scene(scene, tmp_path / "out.yaml")
    assert_same_scene(scene, load_scene(tmp_path / "out.yaml"))


@pytest.mark.parametrize(
    "name,params",
    [
        ("urban", {"pedestrians": 2.0, "frames": 20}),
        ("mobile-objects", {"static_in_range": True, "frames": 20}),
        ("vegetation", {"dust": True, "frames": 20}),
        ("concentric-arcs", {"frames": 20}),
        ("kitti01-like", {"frames": 150}),
    ],
)
def test_round_trip_of_generated_scenes(tmp_path, name, params):
    scene = make_scene(name, seed=4, **params)
    path = tmp_path / "out.yaml"
    dump_scene(scene, path)
    again = load_scene(path)
    assert_same_scene(scene, again)
    assert scene_to_dict(again) == scene_to_dict(scene)


@pytest.mark.skipif(not hasattr(yaml, "CSafeDumper"), reason="PyYAML built without libyaml")
@pytest.mark.parametrize("name", ["mobile-objects", "repetitive-poles", "parallel-walls"])
def test_libyaml_and_python_give_the_same_scene_text_and_objects(name):
    """The scene dumper and the loader run on libyaml when PyYAML has it: the same text, the same objects,
    and a malformed file's error is the Python parser's."""
    from scenes.yamlio import _Dumper, _PyDumper
    from slamfd.core import yamlload

    d = scene_to_dict(make_scene(name, seed=2))
    text = yaml.dump(d, Dumper=_Dumper, sort_keys=False, width=110, allow_unicode=True)
    assert _Dumper is not _PyDumper
    assert text == yaml.dump(d, Dumper=_PyDumper, sort_keys=False, width=110, allow_unicode=True)
    fast = yamlload.load(text, strict=True)
    assert fast == yaml.load(text, Loader=yamlload.StrictLoader) == d  # noqa: S506 - a SafeLoader
    bad = text.replace("[", "[[", 1)
    with pytest.raises(yaml.YAMLError) as fast_err:
        yamlload.load(bad, strict=True)
    with pytest.raises(yaml.YAMLError) as python_err:
        yaml.load(bad, Loader=yamlload.StrictLoader)  # noqa: S506 - a SafeLoader
    assert str(fast_err.value) == str(python_err.value) and "^" in str(fast_err.value)  # with its snippet


def test_dump_writes_one_flow_mapping_per_object(tmp_path):
    dump_scene(load_scene(CORRIDOR), tmp_path / "out.yaml")
    text = (tmp_path / "out.yaml").read_text()
    assert "- {type: circle, center: [40.0, -3.0], radius: 0.15, reflectivity: 0.5, kind: pole}" in text
    assert yaml.safe_load(text)["trajectory"] == {
        "type": "line",
        "start": [0.0, 0.0, 0.0],
        "speed": 10.0,
        "frames": 50,
    }


# ----------------------------------------------------------------------------------------- rejected


REJECTED = [
    (
        "static:\n  - {type: circle, center: [1, 2], radius: 0.3}\n"
        "  - {type: circle, center: [1, 2], radius: -0.5}\n",
        "my.yaml: static[1].radius: must be > 0, but was -0.5",
    ),
    (
        "static:\n  - {type: circle, center: [1, 2], radiuss: 0.3}\n",
        "my.yaml: static[0]: unknown key (did you mean 'radius'? valid keys: center, kind, radius, "
        "reflectivity, type), but was 'radiuss'",
    ),
    (
        "statics: []\n",
        "my.yaml: (top level): unknown key (did you mean 'static'? valid keys: family, mobile, name, params, "
        "sensor, static, trajectory, volumes), but was 'statics'",
    ),
    (
        "trajectory: {type: line, start: [0, 0, 0], sped: 3}\n",
        "my.yaml: trajectory: unknown key (did you mean 'speed'? valid keys: frames, speed, start, type), "
        "but was 'sped'",
    ),
    (
        "static:\n  - {type: polygon, points: [[0, 0], [4, 4], [4, 0], [0, 4]]}\n",
        "my.yaml: static[0].points: must be a simple polygon (Self-intersection[2 2]), "
        "but was [[0, 0], [4, 4], [4, 0], [0, 4]]",
    ),
    (
        "volumes:\n  - {type: dust, points: [[0, 0], [1, 1], [2, 2]]}\n",
        "my.yaml: volumes[0].points: must be a simple polygon (Self-intersection[1 1]), "
        "but was [[0, 0], [1, 1], [2, 2]]",
    ),
    (
        "static:\n  - {type: polygon, points: [[0, 0], [1, 0], [0, 1], [0, 0]]}\n",
        "my.yaml: static[0].points: has a zero-length edge (points 3 and 0 coincide; a polygon closes "
        "itself, do not repeat its first point), but was [[0, 0], [1, 0], [0, 1], [0, 0]]",
    ),
    (
        "static:\n  - {type: polygon, points: [[0, 0], [1, 0]]}\n",
        "my.yaml: static[0].points: must have at least 3 points, but was [[0, 0], [1, 0]]",
    ),
    (
        "static:\n  - {type: polyline, points: [[0, 0]]}\n",
        "my.yaml: static[0].points: must have at least 2 points, but was [[0, 0]]",
    ),
    (
        "static:\n  - {type: polyline, points: [[0, 0], [.nan, 1]]}\n",
        "my.yaml: static[0].points[1][0]: must be a finite number, but was nan",
    ),
    (
        "static:\n  - {type: polyline, points: [[0, 0], [1, 1]], reflectivity: 1.5}\n",
        "my.yaml: static[0].reflectivity: must be <= 1, but was 1.5",
    ),
    (
        "static:\n  - {type: circle, center: [0, 0], radius: 1, reflectivity: 0}\n",
        "my.yaml: static[0].reflectivity: must be > 0, but was 0",
    ),
    (
        "static:\n  - {type: circle, center: [0, 0], radius: 1, kind: car}\n",
        "my.yaml: static[0].kind: must be one of boulder, building, clutter, curb, door, glass, guardrail, "
        "parked-car, pole, tree, wall, but was 'car'",
    ),
    (
        "mobile:\n  - {type: box, size: [4, 2], pose: [0, 0, 0], kind: wall}\n",
        "my.yaml: mobile[0].kind: must be one of car, cyclist, pedestrian, person, truck, but was 'wall'",
    ),
    (
        "static:\n  - {type: spline, points: [[0, 0], [1, 1]]}\n",
        "my.yaml: static[0].type: must be one of circle, polygon, polyline, but was 'spline'",
    ),
    (
        "static:\n  - {type: circle, center: [0, 0], radius: yes}\n",
        "my.yaml: static[0].radius: must be a number, but was True",
    ),
    (
        "static:\n  - {type: circle, center: [0, 0, 0], radius: 1}\n",
        "my.yaml: static[0].center: must be a list of 2 numbers, but was [0, 0, 0]",
    ),
    ("static:\n  - {type: circle, radius: 1}\n", "my.yaml: static[0].center: is required, but was None"),
    ("static: {type: circle}\n", "my.yaml: static: must be a list, but was {'type': 'circle'}"),
    (
        "trajectory: {type: spiral, start: [0, 0, 0]}\n",
        "my.yaml: trajectory.type: must be one of line, waypoints, but was 'spiral'",
    ),
    (
        "trajectory: {type: waypoints, points: [[0, 0], [1, 1]], frames: 0}\n",
        "my.yaml: trajectory.frames: must be >= 1, but was 0",
    ),
    (
        "trajectory: {type: line, start: [0, 0, 0], frames: 2.5}\n",
        "my.yaml: trajectory.frames: must be an integer, but was 2.5",
    ),
    (
        "trajectory: {type: line, start: [0, 0, 0], speed: -1}\n",
        "my.yaml: trajectory.speed: must be >= 0, but was -1",
    ),
    (
        "trajectory: {type: line, start: [0, 0, .inf]}\n",
        "my.yaml: trajectory.start[2]: must be a finite number, but was inf",
    ),
    (
        "mobile:\n  - {type: box, size: [4, 0], pose: [0, 0, 0]}\n",
        "my.yaml: mobile[0].size[1]: must be > 0, but was 0.0",
    ),
    (
        "mobile:\n  - {type: disc, radius: 0.3, center: [0, 0], active: [5, 1]}\n",
        "my.yaml: mobile[0].active: must be [start, end] with start <= end, but was [5, 1]",
    ),
    ("sensor: [1, 2]\n", "my.yaml: sensor: must be a mapping, but was [1, 2]"),
    ("- 1\n- 2\n", "my.yaml: (top level): must be a mapping, but was [1, 2]"),
    (
        "name: a\nname: b\n",
        "my.yaml: line 2, column 1: malformed YAML: while reading a mapping found duplicate key 'name'",
    ),
    (
        "name: x\nstatic:\n  - {type: circle, center: [1, 2], radius: 0.3\ntrajectory: {type: line}\n",
        "my.yaml: line 4, column 11: malformed YAML: while parsing a flow mapping expected ',' or '}', "
        "but got ':'",
    ),
]


@pytest.mark.parametrize("text,message", REJECTED, ids=[m.split(": ", 2)[1][:40] for _, m in REJECTED])
def test_rejected_with_one_line_naming_file_path_and_value(tmp_path, text, message):
    assert _error(tmp_path, text) == message


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(SceneError, match=r"nope\.yaml: no such scene file$"):
        load_scene(tmp_path / "nope.yaml")


def test_long_values_are_cut_to_one_short_line(tmp_path):
    pts = [[float(i), 0.0] for i in range(200)] + [[100.0, 5.0], [150.0, -5.0]]
    message = _error(tmp_path, yaml.safe_dump({"static": [{"type": "polygon", "points": pts}]}))
    assert message.startswith("my.yaml: static[0].points: must be a simple polygon")
    assert message.endswith(", ...]") and len(message) < 200


def test_scene_from_dict_names_its_source():
    with pytest.raises(SceneError, match=r"^inline: volumes\[0\]\.density: must be > 0, but was -2$"):
        hedge = {"type": "vegetation", "points": [[0, 0], [1, 0], [0, 1]], "density": -2}
        scene_from_dict({"volumes": [hedge]}, "inline")


@pytest.mark.parametrize("variant, seed", [("road", 5), ("road", 0), ("indoor", 1)])
def test_a_random_world_round_trips_and_a_yaw_past_a_turn_is_written_within_one(tmp_path, variant, seed):
    # the road of random-world road seed 5 turns past 2 pi: 23 of its vehicles have a yaw of -7.5 rad,
    # which the loader refuses as a yaw in degrees; the file holds it within a turn instead
    scene = make_scene("random-world", seed=seed, variant=variant)
    far = [m for m in scene.mobile if isinstance(m, Box) and abs(m.pose[2]) > 2 * np.pi]
    assert bool(far) == ((variant, seed) == ("road", 5))
    path = tmp_path / "out.yaml"
    dump_scene(scene, path)
    again = load_scene(path)
    ca, cb = scene.compile(), again.compile()
    for field in ("seg", "circle", "vseg", "object_kind", "object_reflectivity"):
        np.testing.assert_array_equal(getattr(ca, field), getattr(cb, field), err_msg=field)
    for m, n in zip(scene.mobile, again.mobile, strict=True):
        if isinstance(m, Box):
            np.testing.assert_array_equal(m.pose[:2], n.pose[:2])
            assert abs(n.pose[2]) <= 2 * np.pi
            # the same heading: within a turn, and to the last bits of its sine and cosine
            assert math.remainder(m.pose[2] - n.pose[2], 2 * np.pi) == pytest.approx(0.0, abs=1e-12)
            np.testing.assert_allclose(m.corners_at(3.3), n.corners_at(3.3), rtol=0, atol=1e-9)
        else:
            np.testing.assert_array_equal(m.center_at(3.3), n.center_at(3.3))
    assert scene_to_dict(again) == scene_to_dict(scene)  # written again, the same file
