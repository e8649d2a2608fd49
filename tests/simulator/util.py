"""Small scene builders shared by the simulator tests."""

from __future__ import annotations

import numpy as np

from scenes.model import LineTrajectory, Polyline, Scene
from simulator import Simulator, frame_rng

EXACT_ONE = {"exact": True, "mounts": [[0.0, 0.0, 0.0]]}


def scene(static=(), volumes=(), mobile=(), start=(0.0, 0.0, 0.0), speed=0.0, frames=3, **sensor):
    """A scene with a straight trajectory; ``sensor`` is the YAML sensor block (default: one exact
    sensor at the rear axle looking forward)."""
    block = dict(EXACT_ONE)
    block.update(sensor)
    return Scene(
        "test",
        tuple(static),
        tuple(volumes),
        tuple(mobile),
        LineTrajectory(np.array(start, dtype=float), speed=speed, frames=frames),
        sensor=block,
    )


def wall_x(d, reflectivity=1.0, half=500.0, kind="wall"):
    """A wall along the line x = d (world frame)."""
    return Polyline([[d, -half], [d, half]], reflectivity=reflectivity, kind=kind)


def render(sc, k=0, seed=0):
    """Frame ``k`` of scene ``sc``."""
    sim = Simulator(sc)
    return sim.render(k, frame_rng(seed, k), (0.0, 0.0, 0.0))


def beam_range(frame, sensor, beam, echo=0):
    """The range of one return, or None."""
    m = (frame.sensor == sensor) & (frame.beam == beam) & (frame.echo == echo)
    return float(frame.range[m][0]) if m.any() else None
