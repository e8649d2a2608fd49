"""Real-to-sim (issue 17 item 4): a scene file from a CARMEN log, checked on a log of known geometry.

The log is written here: a 10 x 6 m room with a pillar of radius 0.25 m, scanned by the simulator with an
exact (noise-free) 180-beam, 1-degree scanner along a loop around the pillar, its ranges written as
``FLASER`` records at the true poses, as a corrected log holds them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from realdata.carmen import read_log
from realdata.scene_from_log import SceneFromLogConfig, fit_circle, occupancy, scene_from_log
from scenes import load_scene, scene_from_dict
from scenes.model import LineTrajectory
from simulator import simulate
from slamfd.cli import main
from slamfd.core.errors import InputError

ROOM = [[0.0, 0.0], [10.0, 0.0], [10.0, 6.0], [0.0, 6.0]]
PILLAR = (6.0, 3.0, 0.25)
SENSOR = {"mounts": [[0.0, 0.0, 0.0]], "fov_left": 89.0, "fov_right": -90.0, "resolution": 1.0, "rate": 5.0}
SENSOR.update(
    max_range=40.0, range_at_10=40.0, min_range=0.01, max_echoes=1, exact=True, sweep=1e-6
)  # no motion blur
#: How far a rebuilt wall may lie from the true one, metres (the grid cell is 0.1 m).
WALL_TOLERANCE = 0.1
NO_RETURN = 50.0


def _truth():
    return scene_from_dict(
        {
            "name": "room",
            "static": [
                {"type": "polyline", "points": [*ROOM, ROOM[0]], "kind": "wall"},
                {"type": "circle", "center": list(PILLAR[:2]), "radius": PILLAR[2]},
            ],
            "trajectory": {
                "type": "waypoints",
                "points": [[2, 1.5], [8.5, 1.5], [8.5, 4.5], [2, 4.5], [2, 1.6]],
                "speed": 2.0,
                "frames": 47,
                "smoothing": 0.5,
            },
            "sensor": SENSOR,
        }
    )


def _at(scene, pose):
    """The frame of ``scene`` seen from ``pose`` (3,), standing still."""
    still = dataclasses.replace(scene, trajectory=LineTrajectory(np.asarray(pose), speed=0.0, frames=1))
    return next(iter(simulate(still, seed=0, frames=1)))


def _carmen_ranges(frame) -> np.ndarray:
    """The 180 readings of a frame in CARMEN order (beam i at -90 + i degrees), NO_RETURN where none."""
    r = np.full(180, NO_RETURN)
    i = np.rint(np.degrees(frame.angle) + 90.0).astype(int)
    r[i] = frame.range
    return r


@pytest.fixture(scope="module")
def room_log(tmp_path_factory):
    truth = _truth()
    lines = []
    poses = []
    for k, frame in enumerate(simulate(truth, seed=0)):
        x, y, yaw = frame.pose
        rs = " ".join(f"{v:.4f}" for v in _carmen_ranges(frame))
        lines.append(
            f"FLASER 180 {rs} {x:.6f} {y:.6f} {yaw:.6f} {x:.6f} {y:.6f} {yaw:.6f} {k + 1.0} h {k + 1.0}"
        )
        poses.append(frame.pose)
    path = tmp_path_factory.mktemp("log") / "room.log"
    path.write_text("\n".join(lines) + "\n")
    return path, np.array(poses)


@pytest.fixture(scope="module")
def built(room_log):
    return scene_from_log(room_log[0])


def test_the_walls_come_back_within_the_tolerance(built):
    walls = [o for o in built.scene.static if o.kind == "wall"]
    assert walls and all(type(o).__name__ == "Polyline" for o in walls)
    rebuilt = shapely.MultiLineString([o.points for o in walls])
    boundary = shapely.Polygon(ROOM).exterior
    # every vertex of every rebuilt wall lies on a true wall ...
    vertices = np.vstack([o.points for o in walls])
    assert shapely.distance(shapely.points(vertices), boundary).max() <= WALL_TOLERANCE
    # ... and the true walls are covered: every 10 cm of them within the tolerance of a rebuilt wall, but for
    # the corners' last decimetres (where the fan sees the wall at grazing incidence)
    samples = shapely.line_interpolate_point(boundary, np.arange(0.0, boundary.length, 0.1))
    near = shapely.distance(samples, rebuilt) <= WALL_TOLERANCE
    assert near.mean() >= 0.95, near.mean()
    assert built.wall_length == pytest.approx(boundary.length, rel=0.1)
    # a room is a few polylines, not hundreds of fragments
    assert built.polylines <= 4


def test_the_pillar_is_one_circle(built):
    (circle,) = [o for o in built.scene.static if type(o).__name__ == "Circle"]
    assert np.hypot(*(circle.center - PILLAR[:2])) <= 0.05
    assert circle.radius == pytest.approx(PILLAR[2], abs=0.05)
    assert built.circles == 1


def test_the_sensor_block_and_the_trajectory_follow_the_log(built, room_log):
    s = built.data["sensor"]
    assert (s["fov_right"], s["fov_left"], s["resolution"], s["mounts"]) == (
        -90.0,
        89.0,
        1.0,
        [[0.0, 0.0, 0.0]],
    )
    # every beam of the closed room returns, so the log's largest reading (9.4 m) is no no-return code: the
    # sensor block keeps the scanner's own 80 m
    assert s["max_range"] == 80.0
    traj = built.scene.trajectory
    poses = room_log[1]
    # the waypoints are the log's positions (steps under 1 cm merged)
    assert shapely.distance(shapely.points(poses[:, :2]), shapely.LineString(traj.points)).max() < 0.011
    assert traj.speed == 0.5 and traj.frames == traj.route_frames(1 / s["rate"])


def test_the_file_round_trips_through_load_scene(built, tmp_path):
    path = tmp_path / "room.yaml"
    built.dump(path)
    again = load_scene(path)
    assert len(again.static) == len(built.scene.static)
    for a, b in zip(again.static, built.scene.static, strict=True):
        assert type(a) is type(b) and a.kind == b.kind
        np.testing.assert_array_equal(
            getattr(a, "points", getattr(a, "center", None)), getattr(b, "points", getattr(b, "center", None))
        )
    np.testing.assert_array_equal(again.trajectory.points, built.scene.trajectory.points)
    assert again.sensor == built.scene.sensor


def test_simulating_the_rebuilt_scene_gives_the_logged_ranges(built, room_log):
    exact = dataclasses.replace(built.scene, sensor={**built.scene.sensor, "exact": True})
    clog = read_log(room_log[0])
    diffs = []
    for scan in clog.scans[::4]:
        logged = np.full(180, np.nan)
        logged[np.rint(np.degrees(scan.angle) + 90).astype(int)] = scan.range
        sim = _carmen_ranges(_at(exact, scan.pose))
        sim[sim == NO_RETURN] = np.nan
        diffs.append(sim - logged)
    d = np.abs(np.concatenate(diffs))
    seen = np.isfinite(d)
    assert seen.mean() >= 0.97  # the rebuilt room is closed: nearly every beam returns
    assert np.median(d[seen]) <= 0.03 and np.quantile(d[seen], 0.9) <= 0.1, (
        np.median(d[seen]),
        np.quantile(d[seen], 0.9),
    )


def test_no_trajectory_and_the_command(room_log, tmp_path, capsys):
    path = tmp_path / "room.yaml"
    assert main(["scene-from-log", str(room_log[0]), "--out", str(path), "--no-trajectory"]) == 0
    out = capsys.readouterr().out
    assert "1 circles" in out and "no trajectory" in out
    with pytest.warns(Warning, match="no trajectory"):
        scene = load_scene(path)
    assert isinstance(scene.trajectory, LineTrajectory)
    # an existing file is refused without --force
    assert main(["scene-from-log", str(room_log[0]), "--out", str(path)]) == 2
    assert "exists; --force" in capsys.readouterr().err


def test_occupancy_keeps_cells_hit_by_enough_scans():
    pts = np.array([[0.01, 0.01], [0.02, 0.03], [0.05, 0.05], [1.01, 1.01], [1.02, 1.02]])
    scan = np.array([0, 1, 2, 0, 0])  # cell (0, 0) seen by 3 scans, cell (10, 10) by one scan twice
    np.testing.assert_allclose(occupancy(pts, scan, 0.1, 3), [[0.08 / 3, 0.09 / 3]])
    assert len(occupancy(pts, scan, 0.1, 1)) == 2


def test_fit_circle_on_an_arc_and_a_degenerate_blob():
    a = np.linspace(-1.0, 1.5, 12)
    centre, radius = fit_circle(np.column_stack([2 + 0.3 * np.cos(a), -1 + 0.3 * np.sin(a)]), 0.4)
    np.testing.assert_allclose(centre, [2, -1], atol=1e-9)
    assert radius == pytest.approx(0.3, abs=1e-9)
    # collinear points have no plausible circle: the centroid and half the extent
    centre, radius = fit_circle([[0, 0], [0.1, 0], [0.2, 0]], 0.4)
    np.testing.assert_allclose(centre, [0.1, 0])
    assert radius == pytest.approx(0.1)


def test_bad_settings_are_one_line():
    with pytest.raises(InputError, match="cell must be a finite number > 0"):
        SceneFromLogConfig(cell=0).check()
    with pytest.raises(InputError, match="min_scans must be >= 1"):
        SceneFromLogConfig(min_scans=0).check()


def test_a_log_with_no_surface_is_refused(tmp_path):
    path = tmp_path / "far.log"
    path.write_text("FLASER 2 30.0 30.0 0 0 0 0 0 0 1.0 h 1.0\nFLASER 2 40.0 40.0 1 0 0 1 0 0 2.0 h 2.0\n")
    with pytest.raises(InputError, match="nothing to build a scene of"):
        scene_from_log(path)


def test_a_log_whose_scans_carry_no_poses_is_refused(room_log, tmp_path):
    lines = []
    for line in room_log[0].read_text().splitlines():
        f = line.split()
        f[182:188] = ["0"] * 6  # x y theta of the laser and of the odometry, as in a raw log
        lines.append(" ".join(f))
    path = tmp_path / "raw.log"
    path.write_text("\n".join(lines) + "\n")
    n = len(lines)
    with pytest.raises(
        InputError, match=rf"raw\.log: its {n} scans all lie at the pose \[0\.0, 0\.0, 0\.0\]"
    ):
        scene_from_log(path)
