"""Motion distortion: the vehicle moves during the sweep and the points carry it."""

import numpy as np
import pytest

from scenes.model import Polyline
from simulator import Simulator

from .util import render, scene, wall_x


def test_wall_skew_for_a_known_speed():
    v, d = 20.0, 30.0
    sc = scene([wall_x(d)], speed=v, frames=5)
    sim = Simulator(sc)
    k = 3
    f = render(sc, k=k)
    t0 = k * sim.period
    assert f.t == t0 and np.allclose(f.pose, [v * t0, 0.0, 0.0])
    # beam at angle a fires at tau(a) = T (50 deg - a) / 110 deg; the sensor has advanced v tau by then,
    # so the wall appears at x = (d - v t0) - v tau(a) in the vehicle frame at t0: a skew of v T overall
    T = 0.08 * 110.0 / 360.0
    tau = T * (np.deg2rad(50.0) - f.angle) / np.deg2rad(110.0)
    assert np.allclose(f.stamp - t0, tau, atol=1e-12)
    assert np.allclose(f.xy[:, 0], d - v * t0 - v * tau, atol=1e-9)
    skew = f.xy[f.beam == 0, 0][0] - f.xy[f.beam == f.beam.max(), 0][0]
    assert skew == pytest.approx(v * T, abs=1e-9)


def test_no_sweep_no_distortion():
    v, d = 20.0, 30.0
    f = render(scene([wall_x(d)], speed=v, frames=5, sweep=0.0), k=3)
    assert np.allclose(f.xy[:, 0], d - v * 3 / 12.5, atol=1e-9)
    assert np.all(f.stamp == f.t)


def test_wall_along_the_motion_shows_no_skew_across_it():
    # a wall parallel to the motion: the points stay on y = 2 while they slide along it
    v = 15.0
    wall = Polyline([[-100.0, 2.0], [400.0, 2.0]])
    f = render(scene([wall], speed=v, frames=3, mounts=[[0.0, 0.0, 90.0]]), k=1)
    assert f.n > 100
    assert np.allclose(f.xy[:, 1], 2.0, atol=1e-9)
