"""The two SLAM backends: a known displacement recovered on an urban pair, the expected failure along a
tunnel's axis, detector-gated odometry, configs and the registry."""

from __future__ import annotations

import re

import numpy as np
import pytest

from detector.experiments.slameval import make_backends
from scenes import make_scene
from simulator import simulate
from slam import BACKENDS, KissIcpConfig, SmallGicpConfig, dead_reckoning, run_odometry
from slam.backend import odometry_increments
from slam.match import compose, relative
from slamfd.core.errors import InputError

#: The odometry prior is this far off the true displacement (x, y metres, yaw radians, vehicle frame).
PRIOR_OFFSET = np.array([0.4, 0.25, np.deg2rad(1.0)])
#: Both backends recover an urban displacement within 5 cm and 0.2 degree from that prior.
URBAN_TOLERANCE = (0.05, np.deg2rad(0.2))


def _pair(family, seed):
    frames = list(simulate(make_scene(family, seed=seed), seed=0, frames=2))
    true = relative(frames[0].pose, frames[1].pose)
    odom = np.array([frames[0].pose, compose(frames[0].pose, compose(true, PRIOR_OFFSET))])
    return [f.xy.astype(np.float64) for f in frames], odom, frames[0].pose, true


@pytest.mark.parametrize("name", sorted(BACKENDS))
@pytest.mark.parametrize("seed", [1, 2])
def test_urban_pair_displacement_is_recovered(name, seed):
    scans, odom, start, true = _pair("urban", seed)
    tr = run_odometry(BACKENDS[name](), scans, odom, start)
    e = relative(true, relative(tr.poses[0], tr.poses[1]))
    assert np.hypot(e[0], e[1]) < URBAN_TOLERANCE[0]
    assert abs(e[2]) < URBAN_TOLERANCE[1]
    assert np.allclose(tr.poses[0], start)


@pytest.mark.parametrize("name", sorted(BACKENDS))
@pytest.mark.parametrize("seed", [1, 2])
def test_tunnel_pair_fails_along_the_road_axis(name, seed):
    scans, odom, start, true = _pair("tunnel", seed)
    tr = run_odometry(BACKENDS[name](), scans, odom, start)
    e = relative(true, relative(tr.poses[0], tr.poses[1]))
    axis = true[:2] / np.hypot(true[0], true[1])  # the road axis: the direction the car drives
    along = abs(e[0] * axis[0] + e[1] * axis[1])
    across = abs(-e[0] * axis[1] + e[1] * axis[0])
    # the walls fix the lateral offset and the yaw, but nothing fixes the position along the tunnel
    assert along > 0.25
    assert across < 0.03 and abs(e[2]) < np.deg2rad(0.2)


@pytest.fixture(scope="module")
def short_run():
    frames = list(simulate(make_scene("urban", seed=3), seed=1, frames=12))
    scans = [f.xy.astype(np.float64) for f in frames]
    return scans, np.array([f.odom for f in frames]), frames[0].pose


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_gated_frames_follow_wheel_odometry(name, short_run):
    scans, odom, start = short_run
    gate = np.zeros(len(scans), dtype=bool)
    gate[[3, 4, 5, 9]] = True
    tr = run_odometry(BACKENDS[name](), scans, odom, start, gate=gate)
    inc = odometry_increments(odom)
    for k in np.flatnonzero(gate):
        assert np.allclose(tr.poses[k], compose(tr.poses[k - 1], inc[k]), atol=1e-12)
    assert tr.used_scan.tolist() == (~gate).tolist()
    # the scan matcher did move the other frames off the odometry
    plain = run_odometry(BACKENDS[name](), scans, odom, start)
    free = np.flatnonzero(~gate)[1:]
    assert max(np.abs(relative(plain.poses[k - 1], plain.poses[k]) - inc[k]).max() for k in free) > 1e-3


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_gated_run_is_wheel_odometry_when_all_flagged_and_plain_when_none(name, short_run):
    scans, odom, start = short_run
    every = run_odometry(BACKENDS[name](), scans, odom, start, gate=np.ones(len(scans), dtype=bool))
    assert np.allclose(every.poses, dead_reckoning(odom, start), atol=1e-9)
    plain = run_odometry(BACKENDS[name](), scans, odom, start)
    none = run_odometry(BACKENDS[name](), scans, odom, start, gate=np.zeros(len(scans), dtype=bool))
    assert np.array_equal(plain.poses, none.poses)  # same input, same arrays


@pytest.mark.parametrize(
    ("config", "key", "value"),
    [
        (KissIcpConfig, "voxel_size", 0.0),
        (KissIcpConfig, "max_num_iterations", 0),
        (SmallGicpConfig, "max_correspondence", -1.0),
        (SmallGicpConfig, "lru_horizon", float("nan")),
    ],
)
def test_bad_config_values_are_named(config, key, value):
    with pytest.raises(InputError, match=rf"{config.__name__}\.{key} should be .*, but was {value!r}"):
        config(**{key: value})


def test_kiss_prior_and_ranges_are_checked():
    with pytest.raises(InputError, match="prior should be one of odometry, constant-velocity, but was 'imu'"):
        KissIcpConfig(prior="imu")
    with pytest.raises(InputError, match="min_range should be below max_range"):
        KissIcpConfig(min_range=50.0, max_range=40.0)


def test_backend_registry_names_the_valid_ones():
    with pytest.raises(InputError, match="unknown backend 'pml'; backends: kiss-icp, small-gicp"):
        make_backends(["pml"])
    with pytest.raises(InputError, match="'kiss-icp' is given twice"):
        make_backends(["kiss-icp", "kiss-icp"])
    b = make_backends(["small-gicp"])[0]
    assert b.describe()["backend"] == "small-gicp" and b.describe()["max_correspondence"] == 0.3


def test_run_odometry_checks_its_inputs(short_run):
    scans, odom, start = short_run
    with pytest.raises(InputError, match="12 scans but 11 odometry poses"):
        run_odometry(BACKENDS["kiss-icp"](), scans, odom[:-1], start)
    with pytest.raises(InputError, match="one entry a frame"):
        run_odometry(BACKENDS["kiss-icp"](), scans, odom, start, gate=np.zeros(3, dtype=bool))


def test_plain_pair_registration_recovers_the_urban_displacement():
    from slam.gicp import pair_registration

    scans, odom, start, true = _pair("urban", 1)
    est = pair_registration(scans[0], scans[1], relative(odom[0], odom[1]))
    e = relative(true, est)
    assert np.hypot(e[0], e[1]) < URBAN_TOLERANCE[0] and abs(e[2]) < URBAN_TOLERANCE[1]


def test_backend_settings_from_a_mapping_or_a_yaml_file(tmp_path):
    kiss, gicp = make_backends(
        ["kiss-icp", "small-gicp"], {"kiss-icp": {"restart_after": 30.0, "prior": "constant-velocity"}}
    )
    assert kiss.config == KissIcpConfig(restart_after=30.0, prior="constant-velocity")
    assert gicp.config == SmallGicpConfig()
    f = tmp_path / "b.yaml"
    f.write_text("small-gicp: {max_correspondence: 1.0, lru_horizon: 4}\n")
    (gicp,) = make_backends(["small-gicp"], f)
    assert gicp.config == SmallGicpConfig(max_correspondence=1.0, lru_horizon=4)


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ({"kiss-icp": {"voxel": 1.0}}, "kiss-icp: unknown field 'voxel'; KissIcpConfig fields: voxel_size, "),
        ({"pml": {}}, "unknown backend 'pml'; backends: kiss-icp, small-gicp"),
        (
            {"small-gicp": {"lru_horizon": 0}},
            "small-gicp: SmallGicpConfig.lru_horizon should be >= 1, but was 0",
        ),
        ({"kiss-icp": [1, 2]}, "should be a mapping of KissIcpConfig fields"),
    ],
)
def test_bad_backend_settings_are_named(config, message):
    with pytest.raises(InputError, match=re.escape(message)):
        make_backends(["kiss-icp", "small-gicp"], config)


def test_backend_settings_file_errors(tmp_path):
    with pytest.raises(InputError, match="no such backend config file"):
        make_backends(["kiss-icp"], tmp_path / "none.yaml")
    f = tmp_path / "b.yaml"
    f.write_text("- kiss-icp\n")
    with pytest.raises(InputError, match="should map backend names to their settings"):
        make_backends(["kiss-icp"], f)
