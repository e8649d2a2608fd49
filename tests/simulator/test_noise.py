"""Sensor noise statistics: range noise, quantization, dropouts, grazing dropouts."""

import numpy as np
import pytest

from scenes.model import Polyline
from simulator import Simulator, frame_rng

from .util import scene, wall_x


def _returns(sc, frames):
    sim = Simulator(sc)
    return [sim.render(k, frame_rng(7, k), (0, 0, 0)) for k in range(frames)], sim


def test_range_noise_sigma_within_5_percent():
    sc = scene([wall_x(20.0)], exact=False, quantization=0.0, dropout=0.0, range_noise=0.04)
    frames, _ = _returns(sc, 40)
    err = np.concatenate([f.range - 20.0 / np.cos(f.angle) for f in frames])
    assert len(err) > 15000
    assert np.std(err) == pytest.approx(0.04, rel=0.05)
    assert abs(np.mean(err)) < 0.002
    # the point moves along its beam with the range
    f = frames[0]
    assert np.allclose(np.hypot(*f.xy.T), f.range)


def test_quantization_step():
    sc = scene([wall_x(20.013)], exact=False, quantization=0.04, dropout=0.0, range_noise=0.0)
    (f,), _ = _returns(sc, 1)
    q = f.range / 0.04
    assert np.allclose(q, np.round(q), atol=1e-9)
    true = 20.013 / np.cos(f.angle)
    assert np.all(np.abs(f.range - true) <= 0.02 + 1e-9)
    assert len(np.unique(np.round(q))) > 50


def test_dropout_rate():
    sc = scene([wall_x(20.0)], exact=False, quantization=0.0, range_noise=0.0, dropout=0.1)
    frames, sim = _returns(sc, 40)
    n_beams = 40 * len(sim.angles)
    got = sum(f.n for f in frames)
    p = 1 - got / n_beams
    assert p == pytest.approx(0.1, abs=4 * np.sqrt(0.1 * 0.9 / n_beams))
    # which beams drop changes from frame to frame
    assert not np.array_equal(frames[0].beam, frames[1].beam)


def test_grazing_dropouts():
    # a wall along the heading: beams near the axis meet it at grazing incidence
    wall = Polyline([[-10.0, 2.0], [300.0, 2.0]])
    sc = scene([wall], exact=False, quantization=0.0, range_noise=0.0, dropout=0.0, grazing_limit=79.9)
    (f,), _ = _returns(sc, 1)
    assert f.n > 0 and np.rad2deg(f.incidence).max() <= 79.9
    (g,), _ = _returns(scene([wall]), 1)  # exact: the grazing returns are kept
    assert np.rad2deg(g.incidence).max() > 85.0
    assert g.n - f.n == np.sum(np.rad2deg(g.incidence) > 79.9)


def test_exact_mode_returns_lie_on_the_geometry():
    sc = scene([wall_x(20.0)], exact=True, range_noise=0.5, dropout=0.5)
    frames, sim = _returns(sc, 3)
    for f in frames:
        assert f.n == len(sim.angles)
        assert np.allclose(f.xy[:, 0], 20.0, atol=1e-9)
