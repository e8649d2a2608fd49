"""The scene data model: trajectories against analytic poses, mobile motion and activity windows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenes.model import Box, Disc, LineTrajectory, Scene, WaypointTrajectory


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5, math.pi])
def test_line_trajectory_is_the_analytic_straight_line(yaw):
    traj = LineTrajectory([3.0, -2.0, yaw], speed=12.0, frames=10)
    for t in (0.0, 0.08, 1.5, 40.0):
        x, y, h = traj.pose_at(t)
        assert x == pytest.approx(3.0 + 12.0 * t * math.cos(yaw))
        assert y == pytest.approx(-2.0 + 12.0 * t * math.sin(yaw))
        assert h == pytest.approx(yaw if yaw != -math.pi else math.pi)


def test_line_trajectory_wraps_its_yaw():
    assert LineTrajectory([0, 0, 3 * math.pi / 2]).pose_at(1.0)[2] == pytest.approx(-math.pi / 2)


def test_waypoints_follow_arc_length():
    traj = WaypointTrajectory([[0, 0], [10, 0], [10, 10]], speed=2.0)
    assert traj.length == 20.0
    np.testing.assert_allclose(
        traj.point_at_distance([0.0, 4.0, 10.0, 15.0, 20.0]), [[0, 0], [4, 0], [10, 0], [10, 5], [10, 10]]
    )
    np.testing.assert_allclose(traj.pose_at(7.5)[:2], [10, 5])  # 15 m along at 2 m/s
    # past the end it goes on along the last segment
    np.testing.assert_allclose(traj.pose_at(12.5)[:2], [10, 15])
    assert traj.pose_at(12.5)[2] == pytest.approx(math.pi / 2)


def test_waypoint_heading_turns_smoothly_through_a_corner():
    traj = WaypointTrajectory([[0, 0], [10, 0], [10, 10]], speed=1.0, smoothing=2.0)
    assert traj.pose_at(5.0)[2] == pytest.approx(0.0)
    assert traj.pose_at(10.0)[2] == pytest.approx(math.pi / 4)  # chord from (8, 0) to (10, 2)
    assert traj.pose_at(15.0)[2] == pytest.approx(math.pi / 2)
    yaw = np.array([traj.pose_at(t)[2] for t in np.arange(0.0, 20.0, 0.05)])
    # 90 degrees spread over the 4 m of the smoothing window: no step larger than a 0.05 m share of it
    assert np.abs(np.diff(yaw)).max() < (math.pi / 2) / (4.0 / 0.05) * 1.6


def test_waypoint_position_is_continuous_and_at_constant_speed():
    traj = WaypointTrajectory([[0, 0], [10, 0], [10, 10], [0, 20]], speed=3.0)
    xy = np.array([traj.pose_at(t)[:2] for t in np.arange(0.0, 10.0, 0.01)])
    step = np.hypot(*np.diff(xy, axis=0).T)
    assert step.max() == pytest.approx(0.03, abs=1e-9)  # never faster than 3 m/s
    assert step.min() > 0.03 * math.cos(math.radians(67.5)) - 1e-9  # at worst the chord across a corner


def test_box_on_a_turn_follows_the_circle_exactly():
    # a car at 10 m/s turning at 0.5 rad/s drives a circle of radius 20 m about (0, 20)
    box = Box([4.5, 1.8], [0.0, 0.0, 0.0], [10.0, 0.0], yaw_rate=0.5)
    for t in (0.0, 1.0, 3.0, 2 * math.pi):
        x, y, yaw = box.pose_at(t)
        assert math.hypot(x, y - 20.0) == pytest.approx(20.0)
        assert yaw == pytest.approx(0.5 * t)
    np.testing.assert_allclose(box.pose_at(2 * math.pi)[:2], [0.0, 40.0], atol=1e-9)  # half a turn
    np.testing.assert_allclose(box.pose_at(4 * math.pi)[:2], [0.0, 0.0], atol=1e-9)  # a full turn


def test_activity_windows():
    always = Disc(0.3, [0, 0])
    late = Box([4, 2], [0, 0, 0], active=(5.0, 8.0))
    assert always.active == (-math.inf, math.inf) and bool(always.active_at(1e9))
    assert list(late.active_at([4.9, 5.0, 8.0, 8.1])) == [False, True, True, False]
    scene = Scene("s", mobile=(always, late))
    assert list(scene.mobile_active(1.0)) == [0]
    assert list(scene.mobile_active(4.0, 5.5)) == [0, 1]
    with pytest.raises(ValueError, match="start <= end"):
        Box([4, 2], [0, 0, 0], active=(2.0, 1.0))
