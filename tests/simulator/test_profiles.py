"""Sensor profiles and platform motion priors in dataset specs (simulator/profiles.py): the frames of a
profile, overrides, errors, the ambiguity window of a declared platform, and no change without them."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from scenes import make_scene
from scenes.model import Circle, LineTrajectory, Scene
from scenes.profiles import PLATFORMS, PROFILES
from scenes.sensor import LuxConfig
from simulator.factory import generate, sim_seed
from simulator.labels import PRIOR_WINDOW, labeled_frames, prior_window
from simulator.simulate import Simulator
from simulator.spec import load_spec
from slamfd.cli import main as cli_main
from slamfd.core.dataset import BEAM_COLUMNS, open_dataset

#: a closed room of walls (a closed polyline, seen from inside) around the vehicle at the origin
ROOM = """\
name: room
static:
  - {type: polyline, points: [[-4, -3], [6, -3], [6, 3], [-4, 3], [-4, -3]], reflectivity: 0.8, kind: wall}
trajectory: {type: line, start: [0, 0, 0], speed: 0.5, frames: 10}
"""

#: the Lux settings YAML of /sensors as it was before the platform prior existed
LUX_SETTINGS_KEYS = [
    "rate",
    "fov_left",
    "fov_right",
    "resolution",
    "focused",
    "min_range",
    "max_range",
    "range_at_10",
    "range_noise",
    "quantization",
    "dropout",
    "grazing_limit",
    "max_echoes",
    "echo_gap",
    "sweep",
    "odom_noise",
    "odom_yaw_noise",
    "exact",
]


def _spec(tmp_path, sequences, name="spec.yaml"):
    (tmp_path / "room.yaml").write_text(ROOM)
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"name": "profiles", "sequences": sequences}))
    return path


def _generate(tmp_path, sequences, out="out.h5", **kw):
    spec = _spec(tmp_path, sequences, f"{out}.yaml")
    generate(spec, tmp_path / out, progress=False, **kw)
    return tmp_path / out


def _frames(path):
    with open_dataset(path) as ds:
        table = {c: ds.frames[c].copy() for c in ds.frames}
        return [ds.frame(k) for k in range(len(ds))], table, ds.sequences, ds.sensors


def _arrays(path) -> dict:
    with open_dataset(path) as ds:
        out = {f"frames/{c}": ds.frames[c].copy() for c in ds.frames}
        for c in BEAM_COLUMNS:
            out[f"beams/{c}"] = np.concatenate([ds.frame(k)[c] for k in range(len(ds))])
    return out


def _assert_identical(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].dtype == b[key].dtype and a[key].tobytes() == b[key].tobytes(), key


def _degrees(frame):
    return np.rad2deg(frame["angle"].astype(np.float64))


# ------------------------------------------------------------------------------------------- profiles


@pytest.mark.parametrize(
    "profile, left, step, beams, rate",
    [
        ("sick-lms", 90.0, 1.0, 181, 75.0),
        ("hokuyo-utm", 135.0, 0.25, 1081, 40.0),
    ],
)
def test_a_profile_sets_the_beams_the_field_of_view_the_rig_and_the_rate(
    tmp_path, profile, left, step, beams, rate
):
    path = _generate(tmp_path, [{"scene": "room.yaml", "frames": 3, "sensor": profile}])
    frames, table, sequences, sensors = _frames(path)
    for f in frames:
        deg = _degrees(f)
        assert len(deg) == beams  # every beam of the one sensor returns once from the closed room
        assert np.all(f["sensor"] == 0) and np.all(f["echo"] == 0)
        np.testing.assert_allclose(deg, left - step * np.arange(beams), atol=1e-4)  # left edge to right
        assert deg.max() == pytest.approx(left, abs=1e-4) and deg.min() == pytest.approx(-left, abs=1e-4)
    np.testing.assert_allclose(table["t"], np.arange(3) / rate)
    assert sensors["mount_poses"].shape == (1, 3)
    np.testing.assert_allclose(sensors["mount_poses"], [[0.2, 0.0, 0.0]])
    settings = yaml.safe_load(sensors["settings"])
    assert settings["resolution"] == step and settings["fov_left"] == left and settings["rate"] == rate
    assert yaml.safe_load(sequences[0]["sensor"]) == PROFILES[profile]  # the block it was simulated with


def test_the_lux_profile_is_the_default_rig(tmp_path):
    plain = _generate(tmp_path, [{"scene": "parallel-walls", "frames": 3, "seed": 2}], "plain.h5")
    lux = _generate(
        tmp_path, [{"scene": "parallel-walls", "frames": 3, "seed": 2, "sensor": "lux"}], "lux.h5"
    )
    _assert_identical(_arrays(plain), _arrays(lux))
    frames, _, _, sensors = _frames(lux)
    assert sensors["mount_poses"].shape == (5, 3) and set(np.unique(frames[0]["sensor"])) == set(range(5))


def test_overrides_on_a_profile_apply(tmp_path):
    # two scan patterns, so two datasets (a dataset holds one rig)
    hokuyo = {"scene": "room.yaml", "frames": 2, "sensor": {"profile": "hokuyo-utm", "resolution": 0.5}}
    frames, table, _, _ = _frames(_generate(tmp_path, [hokuyo], "hokuyo.h5"))
    assert [len(f["angle"]) for f in frames] == [541, 541]
    np.testing.assert_allclose(_degrees(frames[0]), 135.0 - 0.5 * np.arange(541), atol=1e-4)
    np.testing.assert_allclose(table["t"], [0.0, 1 / 40])
    sick = {"scene": "room.yaml", "frames": 2, "sensor": {"profile": "sick-lms", "fov_left": 45, "rate": 5}}
    frames, table, sequences, _ = _frames(_generate(tmp_path, [sick], "sick.h5"))
    assert [len(f["angle"]) for f in frames] == [136, 136]
    np.testing.assert_allclose(_degrees(frames[0]), 45.0 - np.arange(136), atol=1e-4)
    np.testing.assert_allclose(table["t"], [0.0, 1 / 5])
    assert yaml.safe_load(sequences[0]["sensor"]) == {**PROFILES["sick-lms"], "fov_left": 45.0, "rate": 5.0}
    # a mapping without a profile is merged over the scene's own block (the five-Lux defaults here)
    spec = load_spec(
        {"name": "x", "sequences": [{"scene": "tunnel", "frames": 1, "sensor": {"range_noise": 0.02}}]}
    )
    assert spec.sequences[0].sensor_block() == {"range_noise": 0.02}


def test_same_spec_and_seed_give_identical_arrays(tmp_path):
    seqs = [
        {
            "scene": "parallel-walls",
            "frames": 4,
            "seed": 5,
            "sensor": "hokuyo-utm",
            "platform": "indoor-robot",
        }
    ]
    a = _generate(tmp_path, seqs, "a.h5")
    b = _generate(tmp_path, seqs, "b.h5", shard_frames=2)
    _assert_identical(_arrays(a), _arrays(b))


# --------------------------------------------------------------------------------------------- errors


def _cli_error(tmp_path, capsys, sequence, *needles):
    spec = _spec(tmp_path, [{"scene": "room.yaml", "frames": 2, **sequence}])
    code = cli_main(["generate", str(spec), "--out", str(tmp_path / "never.h5")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and str(spec) in err, err
    for needle in needles:
        assert needle in err, err
    assert not (tmp_path / "never.h5").exists()


def test_an_unknown_profile_is_one_line_naming_the_spec_and_key(tmp_path, capsys):
    _cli_error(
        tmp_path,
        capsys,
        {"sensor": "sick-lsm"},
        "sequences[0].sensor:",
        "unknown sensor profile",
        "did you mean 'sick-lms'?",
        "'sick-lsm'",
    )
    _cli_error(
        tmp_path,
        capsys,
        {"sensor": {"profile": "hokuyo"}},
        "sequences[0].sensor.profile:",
        "did you mean 'hokuyo-utm'?",
    )
    _cli_error(tmp_path, capsys, {"sensor": 3}, "sequences[0].sensor:", "profile name")


def test_an_unknown_or_bad_sensor_key_is_one_line_naming_the_spec_and_key(tmp_path, capsys):
    _cli_error(
        tmp_path,
        capsys,
        {"sensor": {"profile": "sick-lms", "resolutoin": 0.5}},
        "sequences[0].sensor.resolutoin:",
        "unknown key",
        "did you mean 'resolution'?",
    )
    _cli_error(
        tmp_path, capsys, {"sensor": {"range_noise": -1}}, "sequences[0].sensor.range_noise:", "must be >= 0"
    )
    _cli_error(
        tmp_path,
        capsys,
        {"sensor": {"profile": "sick-lms", "fov_left": -95}},
        "sequences[0].sensor.fov_left:",
        "must be > fov_right",
    )
    _cli_error(tmp_path, capsys, {"sensor": {"mounts": [[0, 0]]}}, "sequences[0].sensor.mounts[0]:")
    _cli_error(
        tmp_path,
        capsys,
        {"platform": {"max_sped": 2}},
        "sequences[0].platform.max_sped:",
        "did you mean 'max_speed'?",
    )
    _cli_error(
        tmp_path, capsys, {"platform": {"max_speed": 0}}, "sequences[0].platform.max_speed:", "must be > 0"
    )
    _cli_error(tmp_path, capsys, {"platform": "robot"}, "sequences[0].platform:", "unknown platform")


def test_sequences_with_different_rigs_are_refused(tmp_path, capsys):
    spec = _spec(
        tmp_path,
        [{"scene": "room.yaml", "frames": 2, "sensor": "sick-lms"}, {"scene": "room.yaml", "frames": 2}],
    )
    assert cli_main(["generate", str(spec), "--out", str(tmp_path / "never.h5")]) == 2
    err = capsys.readouterr().err
    assert "sequences[1].scene: is seen by another rig (5 sensors, 110 deg at 0.25 deg, 200 m) than " in err
    assert "sequences[0] (1 sensor, 180 deg at 1 deg, 80 m)" in err and not (tmp_path / "never.h5").exists()


def test_a_scene_files_own_sensor_counts_and_so_does_the_scan_pattern(tmp_path, capsys):
    robot = yaml.safe_load(ROOM)
    robot["sensor"] = {"mounts": [[0.2, 0.0, 0.0]], "fov_left": 135, "fov_right": -135, "max_range": 30}
    (tmp_path / "robot.yaml").write_text(yaml.safe_dump(robot))
    cases = {  # the second sequence's sensor: what the refusal names
        None: "sequences[1].scene: is seen by another rig (5 sensors, 110 deg at 0.25 deg, 200 m)",
        "sick-lms": "sequences[1].sensor: is seen by another rig (1 sensor, 180 deg at 1 deg, 80 m)",
    }
    for sensor, line in cases.items():
        second = {"scene": "tunnel", "frames": 2, **({"sensor": sensor} if sensor else {})}
        spec = tmp_path / "mixed.yaml"
        spec.write_text(
            yaml.safe_dump({"name": "m", "sequences": [{"scene": "robot.yaml", "frames": 2}, second]})
        )
        assert cli_main(["generate", str(spec), "--out", str(tmp_path / "never.h5")]) == 2
        err = capsys.readouterr().err.strip()
        assert line in err and "than sequences[0] (1 sensor, 270 deg at 0.25 deg, 30 m)" in err, err
    # the same rig and scan pattern, another rate, noise and platform: one dataset
    second = {
        "scene": "tunnel",
        "frames": 2,
        "sensor": {"profile": "hokuyo-utm", "rate": 10, "range_noise": 0.05},
    }
    spec.write_text(
        yaml.safe_dump({"name": "m", "sequences": [{"scene": "robot.yaml", "frames": 2}, second]})
    )
    assert len(load_spec(spec).sequences) == 2


# ------------------------------------------------------------------------------------------- platform


def _pole_row(sensor, spacing=2.0, frames=6):
    """Poles every ``spacing`` m on both sides of a straight road, far beyond the scored range."""
    xs = np.arange(-200.0, 400.0, spacing)
    poles = tuple(Circle(np.array([x, y]), 0.1, reflectivity=0.5, kind="pole") for x in xs for y in (-4, 4))
    return Scene(
        "poles", poles, trajectory=LineTrajectory(np.zeros(3), speed=5.0, frames=frames), sensor=dict(sensor)
    )


def test_prior_window_is_max_speed_times_the_period():
    assert prior_window(LuxConfig()) == PRIOR_WINDOW == pytest.approx(130 / 3.6 * 0.08)
    assert prior_window(LuxConfig(rate=25.0)) == PRIOR_WINDOW  # undeclared: the car prior, any rate
    assert prior_window(LuxConfig(max_speed=10.0)) == pytest.approx(0.8)
    assert prior_window(LuxConfig(max_speed=10.0, rate=40.0)) == pytest.approx(0.25)
    assert prior_window(LuxConfig.from_dict(PLATFORMS["car"])) == pytest.approx(PRIOR_WINDOW)


def test_a_declared_platform_prior_changes_the_ambiguity_window():
    # poles every 2 m: inside the car window (2.89 m), outside a 10 m/s platform's (0.8 m at 12.5 Hz)
    car = list(labeled_frames(_pole_row({}), 7, 0, 6))
    slow = list(labeled_frames(_pole_row({"max_speed": 10.0}), 7, 0, 6))
    amb_car = np.array([s["ambiguity"] for _, s in car])
    amb_slow = np.array([s["ambiguity"] for _, s in slow])
    assert np.all(amb_car > 0.5), amb_car  # a pole shifted by one spacing explains the scan
    assert np.all(amb_slow < 0.05), amb_slow  # that shift is outside the prior window
    for (a, _), (b, _) in zip(car, slow, strict=True):  # the frames themselves are the same
        assert a.xy.tobytes() == b.xy.tobytes() and a.odom.tobytes() == b.odom.tobytes()


def test_a_declared_odometry_uncertainty_drives_the_odometry_noise():
    def odom_error(sensor):
        sim = Simulator(_pole_row(sensor, frames=40))
        frames = list(sim.frames(seed=3))
        return np.abs(frames[-1].odom[:2] - frames[-1].pose[:2]).max(), frames

    car, car_frames = odom_error({})
    robot, robot_frames = odom_error(PLATFORMS["indoor-robot"])
    exact, _ = odom_error({"odom_noise": 0.0, "odom_yaw_noise": 0.0})
    assert exact < 1e-9 < car < robot
    for a, b in zip(car_frames, robot_frames, strict=True):  # same returns: odometry draws come first
        assert a.xy.tobytes() == b.xy.tobytes()


def test_a_platform_in_a_spec_reaches_the_labels_and_the_odometry(tmp_path):
    base = {"scene": "parallel-walls", "frames": 4, "seed": 9}
    plain = _arrays(_generate(tmp_path, [base], "plain.h5"))
    robot = _arrays(
        _generate(tmp_path, [{**base, "platform": {"max_speed": 5.0, "odom_noise": 0.2}}], "robot.h5")
    )
    assert plain["beams/xy"].tobytes() == robot["beams/xy"].tobytes()
    assert not np.allclose(plain["frames/odom"][1:], robot["frames/odom"][1:])
    assert not np.allclose(plain["frames/ambiguity"][1:], robot["frames/ambiguity"][1:])


def test_a_spec_without_sensor_or_platform_gives_the_frames_of_the_scene_itself(tmp_path):
    path = _generate(tmp_path, [{"scene": "repetitive-poles", "frames": 3, "seed": 4}])
    scene = make_scene("repetitive-poles", seed=4, frames=3)
    direct = list(labeled_frames(scene, sim_seed(4), 0, 3))
    frames, table, sequences, sensors = _frames(path)
    for k, (frame, signals) in enumerate(direct):
        np.testing.assert_array_equal(frames[k]["xy"], frame.xy.astype(frames[k]["xy"].dtype))
        np.testing.assert_array_equal(table["odom"][k], frame.odom)
        np.testing.assert_array_equal(table["ambiguity"][k], signals["ambiguity"])
    assert sequences[0]["sensor"] == "{}\n"
    assert list(yaml.safe_load(sensors["settings"])) == LUX_SETTINGS_KEYS  # no platform key added
    assert "sensor" not in load_spec({"name": "x", "sequences": [{"scene": "tunnel", "frames": 1}]}).to_yaml()


def test_a_rig_that_a_family_draws_is_checked_when_the_shards_are_gathered(tmp_path, capsys):
    # random-world's indoor variant draws a single scanner when it builds its scene, which the spec's
    # check cannot see: the shards' own /sensors are compared before the dataset is written
    spec = tmp_path / "mixed.yaml"
    spec.write_text(
        yaml.safe_dump(
            {
                "name": "m",
                "sequences": [
                    {"scene": "random-world", "frames": 2, "params": {"variant": "indoor"}},
                    {"scene": "tunnel", "frames": 2},
                ],
            }
        )
    )
    assert cli_main(["generate", str(spec), "--out", str(tmp_path / "never.h5"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(
        "sequence 1 (tunnel) was seen by another rig (5 sensors, 110 deg at 0.25 deg, 200 m) than sequence 0 "
        "(1 sensor, 180 deg at 1 deg, 80 m); a dataset holds one rig (/sensors): generate them as separate "
        f"datasets (and remove {tmp_path / 'never.h5.parts'})"
    ), err
    assert len(err.splitlines()) == 1 and not (tmp_path / "never.h5").exists()
