"""The odometry model's later terms (simulator/simulate.py): yaw error per radian turned, scale bias, slip
while turning and heavy tails, each checked against its analytic effect on the increments."""

from __future__ import annotations

import numpy as np
import pytest

from scenes.model import LineTrajectory, Scene, WaypointTrajectory, wrap_angle
from scenes.sensor import LuxConfig
from simulator.simulate import Simulator, odometry_model

N = 3000
RATE = 10.0


def circle(radius: float, speed: float = 1.0) -> WaypointTrajectory:
    turns = (N + 10) * speed / RATE / (2 * np.pi * radius) + 0.1
    a = np.linspace(0.0, 2 * np.pi * turns, int(turns * 2 * np.pi * radius / 0.01))
    pts = np.column_stack([radius * np.sin(a), radius * (1 - np.cos(a))])
    return WaypointTrajectory(pts, speed=speed, frames=N, smoothing=0.01)


def increments(trajectory, seed: int = 0, **sensor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True and odometry increments (N - 2, 3) in the previous frame (the first one left out: the route's
    heading starts from its extrapolation), and the kernel streams (N,)."""
    scene = Scene("odom", trajectory=trajectory, sensor={"rate": RATE, "sweep": 0.0, **sensor})
    pose, odom, streams = Simulator(scene).plan(seed, 0, N)

    def rel(p):
        d = p[1:, :2] - p[:-1, :2]
        c, s = np.cos(p[:-1, 2]), np.sin(p[:-1, 2])
        return np.column_stack(
            [c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], wrap_angle(np.diff(p[:, 2]))]
        )

    return rel(pose)[1:], rel(odom)[1:], streams


PLAIN = {"odom_noise": 0.0, "odom_yaw_noise": 0.0}


def test_the_yaw_error_grows_with_the_angle_turned():
    sigma = 0.05
    errors = {}
    for radius in (4.0, 16.0):
        true, odo, _ = increments(circle(radius), odom_turn_noise=sigma, **PLAIN)
        e = wrap_angle(odo[:, 2] - true[:, 2])
        turned = np.abs(true[:, 2])
        np.testing.assert_allclose(turned, 0.1 / radius, rtol=0.02)  # 0.1 m a frame on the circle
        assert np.std(e / turned) == pytest.approx(sigma, rel=0.08)  # sigma rad per rad turned
        np.testing.assert_allclose(odo[:, :2], true[:, :2], atol=1e-12)  # the translation is exact
        errors[radius] = np.std(e)
    assert errors[4.0] / errors[16.0] == pytest.approx(4.0, rel=0.12)  # four times the angle, four times
    true, odo, _ = increments(
        LineTrajectory(np.zeros(3), speed=1.0, frames=N), odom_turn_noise=sigma, **PLAIN
    )
    np.testing.assert_array_equal(odo[:, 2], true[:, 2])  # driving straight: no yaw error at all


def test_the_turn_noise_takes_no_draw_of_its_own():
    _, _, plain = increments(circle(5.0))
    _, _, turn = increments(circle(5.0), odom_turn_noise=0.1, odom_scale=0.02, odom_slip=0.05)
    np.testing.assert_array_equal(plain, turn)  # the ray caster's streams are unchanged
    assert odometry_model(LuxConfig()) is None
    assert odometry_model(LuxConfig(odom_turn_noise=0.1)) is not None


def test_scale_bias_and_slip_are_exact_without_noise():
    true, odo, _ = increments(LineTrajectory(np.zeros(3), speed=2.0, frames=N), odom_scale=0.1, **PLAIN)
    np.testing.assert_allclose(odo[:, 0], 1.1 * true[:, 0], rtol=1e-12)
    slip = 0.2
    true, odo, _ = increments(circle(5.0), odom_slip=slip, **PLAIN)
    np.testing.assert_allclose(odo[:, 2], (1 - slip) * true[:, 2], rtol=1e-9, atol=1e-15)
    d = np.hypot(true[:, 0], true[:, 1])
    np.testing.assert_allclose(odo[:, 1], true[:, 1] - slip * d * true[:, 2], atol=1e-12)  # it skids outward


def test_heavy_tails_widen_the_share_of_increments_they_draw():
    traj = LineTrajectory(np.zeros(3), speed=1.0, frames=N)
    true, odo, _ = increments(traj, odom_noise=0.01, odom_yaw_noise=0.0, odom_tail=0.2, odom_tail_scale=8.0)
    z = (odo[:, 0] - true[:, 0]) / (0.01 * np.hypot(true[:, 0], true[:, 1]))
    # a scale mixture: 80 % N(0, 1) and 20 % N(0, 64); P(|z| > 4) = 0.8 * 6.3e-5 + 0.2 * 0.617 = 0.123
    assert np.mean(np.abs(z) > 4.0) == pytest.approx(0.123, abs=0.025)
    plain_true, plain_odo, _ = increments(traj, odom_noise=0.01, odom_yaw_noise=0.0)
    zp = (plain_odo[:, 0] - plain_true[:, 0]) / (0.01 * np.hypot(plain_true[:, 0], plain_true[:, 1]))
    assert np.mean(np.abs(zp) > 4.0) < 0.002 and np.std(zp) == pytest.approx(1.0, rel=0.06)
