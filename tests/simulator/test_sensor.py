import numpy as np
import pytest

from simulator import LuxConfig, Rig
from slamfd.core.errors import SceneError


def test_default_lux_fan():
    cfg = LuxConfig()
    a = np.rad2deg(cfg.beam_angles())
    assert len(a) == 441
    assert a[0] == pytest.approx(50.0) and a[-1] == pytest.approx(-60.0)
    assert np.allclose(np.diff(a), -0.25)
    # the sweep lasts fov / 360 of a mirror turn at 12.5 Hz, starting at the left edge
    assert cfg.sweep_duration == pytest.approx(0.08 * 110 / 360)
    t = cfg.beam_times()
    assert t[0] == 0.0 and t[-1] == pytest.approx(cfg.sweep_duration)
    assert np.allclose(t, cfg.sweep_duration * (50.0 - a) / 110.0)


def test_focused_pattern_is_finest_in_the_centre():
    a = np.rad2deg(LuxConfig(focused=True).beam_angles())
    step = -np.diff(a)
    mid = 0.5 * (a[1:] + a[:-1])
    assert a[0] == pytest.approx(50.0) and a[-1] == pytest.approx(-60.0)
    assert np.allclose(step[np.abs(mid) < 10], 0.125)
    assert np.allclose(step[(np.abs(mid) > 10) & (np.abs(mid) < 30)], 0.25)
    assert np.allclose(step[np.abs(mid) > 30], 0.5)


def test_reflectivity_limited_range_follows_the_lidar_equation():
    cfg = LuxConfig()
    assert cfg.max_range_for(0.1) == pytest.approx(50.0)
    assert cfg.max_range_for(0.4) == pytest.approx(100.0)  # r_max ~ sqrt(rho)
    assert cfg.max_range_for(1.0) == pytest.approx(50.0 * np.sqrt(10.0))
    assert LuxConfig(range_at_10=100.0).max_range_for(1.0) == pytest.approx(200.0)  # capped at max_range


def test_exact_switches_every_noise_source_off():
    eff = LuxConfig.from_dict({"exact": True, "range_noise": 0.1}).effective
    assert (eff.range_noise, eff.quantization, eff.dropout, eff.grazing_limit) == (0.0, 0.0, 0.0, 90.0)
    assert LuxConfig.from_dict({"range_noise": 0.1}).effective.range_noise == 0.1


@pytest.mark.parametrize(
    "block, words",
    [
        ({"rnage_noise": 0.1}, ["sensor.rnage_noise", "unknown key", "range_noise", "dropout", "exact"]),
        ({"range_noise": -0.1}, ["sensor.range_noise", "must be >= 0", "-0.1"]),
        ({"dropout": 1.5}, ["sensor.dropout", "[0, 1)", "1.5"]),
        ({"max_echoes": 4}, ["sensor.max_echoes", "1 to 3", "4"]),
        ({"exact": "yes"}, ["sensor.exact", "true or false", "'yes'"]),
        ({"rate": 0}, ["sensor.rate", "must be > 0"]),
        ({"resolution": "fine"}, ["sensor.resolution", "number", "'fine'"]),
        ({"fov_left": -70}, ["sensor.fov_left", "fov_right"]),
        ({"grazing_limit": 95}, ["sensor.grazing_limit", "(0, 90]"]),
    ],
)
def test_sensor_block_errors_name_file_key_and_value(block, words):
    with pytest.raises(SceneError) as err:
        LuxConfig.from_dict(block, "street.yaml")
    msg = str(err.value)
    assert msg.startswith("street.yaml: ")
    for w in words:
        assert w in msg


def test_default_rig_sees_all_around():
    rig = Rig()
    assert rig.n == 5 and rig.names[0] == "front"
    cfg = LuxConfig()
    fan = cfg.beam_angles()
    dirs = (rig.mounts[:, 2:3] + fan[None, :]).ravel()
    # no gap between neighbouring beam directions (around the circle) is wider than the resolution
    d = np.sort(np.mod(dirs, 2 * np.pi))
    gaps = np.diff(np.concatenate([d, d[:1] + 2 * np.pi]))
    assert gaps.max() <= np.deg2rad(0.25) + 1e-12
    assert rig.n * len(fan) == 2205


def test_mounts_from_the_sensor_block():
    rig = Rig.from_dict({"mounts": [[1.0, 2.0, 90.0]]})
    assert np.allclose(rig.mounts, [[1.0, 2.0, np.pi / 2]])
    with pytest.raises(SceneError, match=r"s.yaml: sensor.mounts\[1\]: must be \[x, y, yaw_deg\]"):
        Rig.from_dict({"mounts": [[0, 0, 0], [1, 2]]}, "s.yaml")
    with pytest.raises(SceneError, match="sensor.mounts"):
        Rig.from_dict({"mounts": []}, "s.yaml")
