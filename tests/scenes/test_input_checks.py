"""Scene inputs that were crashing or silently accepted (issue 11): each now fails with one line, or warns."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from scenes import load_scene, make_scene, scene_from_dict
from scenes.model import LineTrajectory, WaypointTrajectory
from slamfd.core.errors import SceneError, SlamfdWarning, did_you_mean

WALL = {"static": [{"type": "polyline", "points": [[-50, 4], [50, 4]]}]}
LINE = {"type": "line", "start": [0, 0, 0], "speed": 5.0, "frames": 3}


def _scene(**extra):
    return scene_from_dict({**WALL, "trajectory": LINE, **extra}, "s.yaml")


def test_yaw_in_degrees_is_refused_with_the_unit():
    with pytest.raises(SceneError) as err:
        _scene(trajectory={**LINE, "start": [0, 0, 90]})
    msg = str(err.value)
    assert msg.startswith("s.yaml: trajectory.start: yaw is in radians") and "1.5708 rad" in msg
    assert "\n" not in msg
    with pytest.raises(SceneError, match=r"mobile\[0\]\.pose: yaw is in radians"):
        _scene(mobile=[{"type": "box", "size": [4, 2], "pose": [5, 0, -180]}])
    # just past a turn: radians unwrapped are as likely as degrees, and the message gives both readings
    with pytest.raises(SceneError) as err:
        _scene(mobile=[{"type": "box", "size": [4, 2], "pose": [5, 0, -7.5]}])
    msg = str(err.value)
    assert (
        "-7.5 degrees is -0.1309 rad" in msg
        and f"within one it is {math.remainder(-7.5, 2 * math.pi):.6g} rad" in msg
    )
    assert "within one" not in str(
        pytest.raises(SceneError, _scene, trajectory={**LINE, "start": [0, 0, 90]}).value
    )
    # a full turn either way is still a yaw in radians
    assert _scene(trajectory={**LINE, "start": [0, 0, -2 * math.pi]}).trajectory.start[2] == -2 * math.pi
    assert _scene(trajectory={**LINE, "start": [0, 0, 3.0]}).trajectory.start[2] == 3.0


def test_sensor_block_is_checked_by_load_scene(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(
        "static:\n  - {type: polyline, points: [[-50, 4], [50, 4]]}\n"
        "trajectory: {type: line, start: [0, 0, 0], frames: 2}\nsensor: {rate: -5}\n"
    )
    with pytest.raises(SceneError, match=rf"^{path}: sensor\.rate: .*-5"):
        load_scene(path)
    with pytest.raises(SceneError, match=r"did you mean 'range_noise'\?"):
        _scene(sensor={"range_nosie": 0.01})


def test_a_scene_without_trajectory_says_so():
    with pytest.warns(SlamfdWarning, match=r"s\.yaml: no trajectory: .*speed: 10\.0, frames: 50"):
        scene = scene_from_dict(dict(WALL), "s.yaml")
    assert isinstance(scene.trajectory, LineTrajectory)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _scene()  # with a trajectory: no warning


def test_waypoint_route_too_short_for_its_frames_is_refused():
    # 20 m at 10 m/s, one frame every 0.08 s (12.5 Hz): frames k with 0.8 k <= 20, so k = 0 .. 25
    traj = {"type": "waypoints", "points": [[0, 0], [20, 0]], "speed": 10.0}
    assert WaypointTrajectory(np.array([[0, 0], [20, 0]]), speed=10.0).route_frames(0.08) == 26
    assert _scene(trajectory={**traj, "frames": 26}).trajectory.frames == 26
    with pytest.raises(SceneError, match=r"trajectory\.frames: the route \(20\.0 m .* holds only 26 frames"):
        _scene(trajectory={**traj, "frames": 27})
    # at 25 Hz the same route holds 51 frames
    assert _scene(trajectory={**traj, "frames": 51}, sensor={"rate": 25.0}).trajectory.frames == 51


@pytest.mark.parametrize("family, key", [("mobile-objects", "ego_lane"), ("urban", "blocks")])
def test_auto_as_listed_by_slamfd_scenes_is_accepted(family, key):
    auto = make_scene(family, seed=4, **{key: "auto"})
    drawn = make_scene(family, seed=4)
    assert auto.params.get(key) == drawn.params.get(key)
    assert len(auto.static) == len(drawn.static) and len(auto.mobile) == len(drawn.mobile)
    with pytest.raises(SceneError, match="must be an integer"):
        make_scene(family, seed=4, **{key: "many"})


def test_did_you_mean():
    assert did_you_mean("ambiguty", ["ambiguity", "crb_sigma_xy"]) == "did you mean 'ambiguity'? "
    assert did_you_mean("qqq", ["ambiguity"]) == ""


def _ring(radius: float, n: int) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n)
    return np.c_[radius * np.cos(a), radius * np.sin(a)]


@pytest.mark.parametrize("radius, n", [(21.0, 720), (12.0, 300), (60.0, 2000)])
def test_a_curve_rounded_to_centimetres_warns_and_at_full_precision_does_not(radius, n):
    ring = _ring(radius, n)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _scene(static=[{"type": "polyline", "points": ring.tolist()}])
    with pytest.warns(
        SlamfdWarning, match=rf"s\.yaml: static\[1\]\.points: its {n} points zigzag .*full precision"
    ):
        _scene(static=[WALL["static"][0], {"type": "polyline", "points": np.round(ring, 2).tolist()}])


def test_zigzag_measures_the_change_of_the_turn_not_the_turn():
    from scenes.yamlio import zigzag

    # an even arc turns by the same angle at every vertex: no zigzag, whatever the curvature
    for n in (100, 720):
        assert zigzag(_ring(30.0, n)) == pytest.approx(0.0, abs=1e-9)
    # a straight line whose vertices alternate 1 cm off it, every 0.5 m: turns of +-2 atan(0.01 / 0.5)
    x = np.arange(0.0, 20.0, 0.5)
    saw = np.c_[x, 0.01 * (-1.0) ** np.arange(len(x))]
    turn = 2.0 * math.degrees(2.0 * math.atan(0.02 / 0.5))
    assert zigzag(saw) == pytest.approx(turn, rel=1e-6)
    # corners (a building's steps) and long segments are no curve: nothing measured
    steps = np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 2], [3, 2], [3, 3], [4, 3], [4, 4], [5, 4], [5, 5]])
    assert zigzag(steps) is None
    assert zigzag(_ring(300.0, 100)) is None  # 19 m segments


def test_no_scene_file_of_the_project_zigzags():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    folders = ("benchmarks", "docs", "scenes", "simulator", "realdata", "detector", "slam", "slamfd", "tests")
    files = [p for f in folders for p in (root / f).glob("**/*.yaml") if "static:" in p.read_text()]
    loaded = 0
    for path in files:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                load_scene(path)
            except SceneError:
                continue  # a spec or another YAML that is not a scene file
        loaded += 1
        assert not [w for w in caught if "zigzag" in str(w.message)], path
    assert loaded >= 20, loaded


def test_a_vehicle_inside_a_polygon_is_warned_of_and_a_closed_polyline_room_is_seen():
    from simulator import Simulator

    corners = [[-3.0, -4.0], [12.0, -4.0], [12.0, 4.0], [-3.0, 4.0]]
    sensor = {"mounts": [[0.2, 0.0, 0.0]], "fov_left": 135, "fov_right": -135, "exact": True}
    base = {"name": "room", "trajectory": {"type": "line", "start": [0, 0, 0], "speed": 1.0, "frames": 3}}
    solid = {**base, "sensor": sensor, "static": [{"type": "polygon", "points": corners, "kind": "wall"}]}
    with pytest.warns(SlamfdWarning, match=r"r\.yaml: static\[0\]: the vehicle starts inside this polygon"):
        scene = scene_from_dict(solid, "r.yaml")
    assert next(Simulator(scene).frames(0, 1)).xy.shape[0] == 0  # its edges face outward: nothing returns
    ring = {**base, "sensor": sensor, "static": [{"type": "polyline", "points": [*corners, corners[0]]}]}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene = scene_from_dict(ring, "r.yaml")
        outside = scene_from_dict({**solid, "trajectory": {**base["trajectory"], "start": [20, 0, 3.14]}})
    xy = next(Simulator(scene).frames(0, 1)).xy
    assert len(xy) == 1081  # every beam of the 270-degree scanner hits a wall of the room
    far = np.hypot(xy[:, 0] - 0.2, xy[:, 1])  # range from the sensor, at (0.2, 0) in the vehicle frame
    assert far.max() <= np.hypot(11.8, 4.0) + 1e-6 and far.min() >= 3.2 - 1e-6  # the room's far and near
    assert next(Simulator(outside).frames(0, 1)).xy.shape[0] > 0  # the solid seen from outside
