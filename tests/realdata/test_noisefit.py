"""realdata.noisefit: range noise, dropouts, quantization and mixed pixels fitted back from scans whose noise
is known (an analytic room, the simulator), the profile it writes, and the fitted table the random indoor
world draws from."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from realdata.noisefit import (
    BeamScan,
    _mixed_pixels,
    beam_scans_of_frames,
    fit_noise,
    load_profile,
    sensor_block,
    write_profile,
)
from scenes import make_scene
from scenes.profiles import FITTED_INDOOR, PROFILES
from scenes.sensor import LuxConfig
from slamfd.core.errors import InputError

#: A 12 m x 8 m room (corners, counter-clockwise) seen from inside, off its centre.
ROOM = np.array([[-4.0, -3.0], [8.0, -3.0], [8.0, 5.0], [-4.0, 5.0]])


def room_ranges(angles: np.ndarray, origin) -> np.ndarray:
    """Exact ranges (B,) from ``origin`` to the room's walls along beams at ``angles`` (radians)."""
    d = np.c_[np.cos(angles), np.sin(angles)]
    best = np.full(len(angles), np.inf)
    for p, q in zip(ROOM, np.roll(ROOM, -1, axis=0), strict=True):
        e = q - p
        den = d[:, 0] * (-e[1]) - d[:, 1] * (-e[0])
        w = p - origin
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[0] * (-e[1]) - w[1] * (-e[0])) / den
            s = (d[:, 0] * w[1] - d[:, 1] * w[0]) / den
        hit = (t > 0) & (s >= 0) & (s <= 1)
        best = np.where(hit & (t < best), t, best)
    return best


def analytic_scans(sigma, dropout, quantization, n=300, seed=0):
    """Scans of the room, 361 beams over 180 degrees, with gaussian range noise, dropouts and quantization."""
    rng = np.random.default_rng(seed)
    angles = np.deg2rad(np.linspace(-90.0, 90.0, 361))
    out = []
    for _ in range(n):
        origin = rng.uniform([-2.0, -1.5], [6.0, 3.5])
        yaw = rng.uniform(-math.pi, math.pi)
        r = room_ranges(angles + yaw, origin) + rng.normal(0.0, sigma, len(angles))
        if quantization:
            r = np.round(r / quantization) * quantization
        r[rng.random(len(angles)) < dropout] = np.nan
        out.append(BeamScan(r, angles))
    return out


@pytest.mark.parametrize(
    ("sigma", "dropout", "quantization"), [(0.005, 0.0, 0.01), (0.02, 0.03, 0.01), (0.04, 0.08, 0.0)]
)
def test_the_fit_recovers_the_noise_of_an_analytic_room(sigma, dropout, quantization):
    fit = fit_noise(analytic_scans(sigma, dropout, quantization))
    assert fit.quantization == quantization
    assert fit.range_noise == pytest.approx(sigma, rel=0.05)
    assert fit.dropout == pytest.approx(dropout, abs=0.004)
    assert fit.beams > 20_000 and fit.samples > 20_000
    # the noise is the same at every range: each filled table row agrees with the fit
    rows = [r for r in fit.noise_by_range if not math.isnan(r[2])]
    assert len(rows) >= 3
    for lo, _, value, count in rows:
        assert count >= 30 and math.sqrt(max(value**2 - quantization**2 / 12, 0)) == pytest.approx(
            sigma, rel=0.2
        ), lo


def test_the_fit_recovers_the_simulators_noise_and_dropouts():
    # the office family seen by the sick-lms profile with known noise; the dropout the fit must find is the
    # share of returns the simulator actually dropped (against the same frames without dropouts)
    sensor = {**PROFILES["sick-lms"], "range_noise": 0.02, "dropout": 0.04, "rate": 5.0}
    scene = dataclasses.replace(make_scene("office", seed=3, frames=150), sensor=sensor)
    frames = list(scene_frames(scene))
    fit = fit_noise(beam_scans_of_frames(frames, LuxConfig.from_dict(sensor)))
    clean = dataclasses.replace(scene, sensor={**sensor, "dropout": 0.0})
    dropped = 1.0 - sum(f.n for f in frames) / sum(f.n for f in scene_frames(clean))
    assert fit.range_noise == pytest.approx(0.02, rel=0.05)
    assert fit.quantization == 0.01
    assert fit.dropout == pytest.approx(dropped, abs=0.006)
    assert fit.dropout == pytest.approx(0.04, abs=0.01)
    # the simulator has no mixed pixels: what the test finds at its edges is geometry seen edge-on (3 %
    # here), far below the 20-56 % of the edges of the shared real logs
    assert fit.mixed_pixel_rate < 0.1


def scene_frames(scene):
    from simulator import simulate

    return simulate(scene, seed=1, frames=150)


def test_mixed_pixels_are_counted_per_edge():
    step = np.r_[np.full(50, 2.0), np.full(50, 5.0)]
    mixed = np.r_[np.full(50, 2.0), [3.5], np.full(50, 5.0)]
    assert _mixed_pixels(step) == (1, 0)
    assert _mixed_pixels(mixed) == (1, 1)
    assert _mixed_pixels(np.r_[mixed, np.full(30, 2.0)]) == (2, 1)  # and back down: a clean edge
    assert _mixed_pixels(np.full(40, 3.0)) == (0, 0)


def test_the_profile_is_a_valid_sensor_block_and_round_trips(tmp_path):
    fit = fit_noise(analytic_scans(0.01, 0.02, 0.01, n=60))
    path = write_profile(fit, tmp_path / "profile.yaml", source="room")
    block = load_profile(path)
    assert block == sensor_block(fit)
    cfg = LuxConfig.from_dict(block)
    assert cfg.range_noise == round(fit.range_noise, 4) and cfg.dropout == round(fit.dropout, 4)
    assert (cfg.fov_left, cfg.fov_right, cfg.max_echoes) == (90.0, -90.0, 1)


def test_refusals(tmp_path):
    with pytest.raises(InputError, match="half_window must be >= 2"):
        fit_noise([], half_window=1)
    with pytest.raises(InputError, match="returns lie on a surface"):
        fit_noise([BeamScan(np.full(20, np.nan), np.linspace(-1, 1, 20))])
    with pytest.raises(InputError, match="ranges but"):
        fit_noise([BeamScan(np.ones(20), np.linspace(-1, 1, 19))])
    bad = tmp_path / "bad.yaml"
    bad.write_text("fit: {}\n")
    from slamfd.core.errors import DatasetError

    with pytest.raises(DatasetError, match="needs a 'sensor:' mapping"):
        load_profile(bad)


def test_the_random_indoor_world_draws_its_noise_within_the_fitted_ranges():
    lo, hi = FITTED_INDOOR["range_noise"]
    dlo, dhi = FITTED_INDOOR["dropout"]
    assert 0 < lo < hi and 0 <= dlo <= dhi < 0.9
    for seed in range(8):
        scene = make_scene("random-world", seed=seed, variant="indoor", frames=5)
        cfg = LuxConfig.from_dict(scene.sensor)
        assert lo <= cfg.range_noise <= hi and dlo <= cfg.dropout <= dhi
        assert scene.params["range_noise"] == cfg.range_noise
    given = make_scene("random-world", seed=0, variant="indoor", frames=5, range_noise=0.05, dropout=0.1)
    assert (given.sensor["range_noise"], given.sensor["dropout"]) == (0.05, 0.1)
    road = make_scene("random-world", seed=0, variant="road", frames=5)
    assert 0.005 <= road.sensor["range_noise"] <= 0.06  # the road variant keeps its own range


@pytest.mark.skipif(
    not __import__("pathlib").Path(__file__).parents[3].joinpath("shared/data/carmen").is_dir(),
    reason="the shared CARMEN logs (../shared/data/carmen/) are not here",
)
def test_the_stored_table_is_what_the_logs_give():
    from importlib import resources
    from pathlib import Path

    import yaml

    from realdata.noisefit import fit_log

    table = yaml.safe_load(resources.files("scenes").joinpath("data/fitted_noise.yaml").read_text())
    logs = Path(__file__).parents[3] / "shared/data/carmen"
    fit = fit_log(logs / "intel-corrected.log.gz")
    assert table["logs"]["intel-corrected.log.gz"]["range_noise"] == pytest.approx(fit.range_noise, abs=1e-6)
    assert table["logs"]["intel-corrected.log.gz"]["dropout"] == pytest.approx(fit.dropout, abs=1e-6)
