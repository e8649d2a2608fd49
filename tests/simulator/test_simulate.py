"""The simulate API: frame fields, ordering, determinism, sharding and odometry."""

import dataclasses

import numpy as np
import pytest

from scenes.model import Box, Circle, LineTrajectory, Polygon, Scene, Volume, WaypointTrajectory
from simulator import Frame, Simulator, simulate
from simulator.simulate import BLOCK, trajectory_poses

from .util import wall_x

FIELDS = [f.name for f in dataclasses.fields(Frame)]


def _street(frames=12, sensor=None):
    building = Polygon([[10, 6], [18, 6], [18, 12], [10, 12]])
    static = (wall_x(60.0), wall_x(-30.0), Circle([20.0, -5.0], 0.3), building)
    volumes = (Volume("vegetation", [[25, 4], [40, 4], [40, 7], [25, 7]], density=1.5),)
    mobile = (Box([4.5, 1.8], [30, -2.0, 0.0], [-8.0, 0.0]),)
    # the last segment goes on (same direction) far enough for BLOCK + 9 frames: no frame past the end
    traj = WaypointTrajectory([[0, 0], [20, 0], [35, 10], [95, 50]], speed=12.0, frames=frames)
    return Scene("street", static, volumes, mobile, traj, sensor=sensor or {})


def _same(a: Frame, b: Frame) -> bool:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
                return False
        elif x != y:
            return False
    return True


def test_frame_fields_and_order():
    frames = list(simulate(_street(), seed=3))
    assert len(frames) == 12 and [f.index for f in frames] == list(range(12))
    f = frames[4]
    assert f.t == pytest.approx(4 / 12.5)
    n = f.n
    assert n > 1000
    assert f.xy.shape == (n, 2) and f.xy.dtype == np.float64
    assert f.normal.shape == (n, 2)
    dtypes = {"sensor": np.int8, "echo": np.int8, "object": np.int32, "kind": np.int16, "stamp": np.float64}
    for name, dt in dtypes.items():
        assert getattr(f, name).dtype == dt and getattr(f, name).shape == (n,)
    assert f.pose.shape == (3,) and f.odom.shape == (3,)
    assert set(np.unique(f.sensor)) == set(range(5))
    key = (f.sensor.astype(np.int64) * 10000 + f.beam) * 10 + f.echo
    assert np.all(np.diff(key) > 0)  # ordered by sensor, beam, echo
    assert np.all(f.stamp >= f.t) and np.all(f.stamp <= f.t + 0.08 * 110 / 360 + 1e-12)
    assert np.allclose(f.pose, _street().trajectory.pose_at(f.t))


def test_frames_override_and_start():
    assert len(list(simulate(_street(), frames=3))) == 3
    assert [f.index for f in simulate(_street(), start=10)] == [10, 11]
    assert [f.index for f in simulate(_street(), start=5, frames=30)] == list(range(5, 35))
    with pytest.raises(ValueError, match="frames must be an integer >= 0, but was -1"):
        simulate(_street(), frames=-1)
    with pytest.raises(ValueError, match="seed"):
        simulate(_street(), seed=1.5)


def test_same_seed_same_frames_and_other_seed_other_frames():
    a = list(simulate(_street(), seed=11))
    b = list(simulate(_street(), seed=11))
    c = list(simulate(_street(), seed=12))
    assert all(_same(x, y) for x, y in zip(a, b, strict=True))
    assert not any(_same(x, y) for x, y in zip(a, c, strict=True))


def test_sharded_frames_are_byte_identical():
    full = list(simulate(_street(frames=12), seed=5))
    for start, m in ((0, 4), (4, 5), (9, 3), (7, 1)):
        part = list(simulate(_street(frames=12), seed=5, start=start, frames=m))
        assert all(_same(x, y) for x, y in zip(part, full[start : start + m], strict=True))


def test_consecutive_shards_of_one_scene_object_match_the_full_run():
    # the second and third shard start from the remembered odometry of the previous one
    full = list(simulate(_street(frames=12), seed=8))
    sc = _street(frames=12)
    parts = [f for a, m in ((0, 4), (4, 5), (9, 3)) for f in simulate(sc, seed=8, start=a, frames=m)]
    assert all(_same(x, y) for x, y in zip(parts, full, strict=True))
    # and going back to an earlier start still works
    again = list(simulate(sc, seed=8, start=2, frames=2))
    assert all(_same(x, y) for x, y in zip(again, full[2:4], strict=True))


def test_odometry_without_noise_follows_the_truth():
    for f in simulate(_street(sensor={"odom_noise": 0.0, "odom_yaw_noise": 0.0})):
        assert np.allclose(f.odom, f.pose, atol=1e-9)


def test_odometry_noise_is_one_percent_of_the_distance():
    sim = Simulator(_street(frames=3))
    true = sim.pose(1 * sim.period)
    errs = []
    for seed in range(400):
        f = list(sim.frames(seed=seed, frames=2))[1]
        c, s = np.cos(true[2]), np.sin(true[2])
        e = f.odom[:2] - true[:2]
        errs.append([c * e[0] + s * e[1], -s * e[0] + c * e[1], f.odom[2] - true[2]])
    errs = np.array(errs)
    d = 12.0 / 12.5  # metres per frame
    assert np.std(errs[:, 0]) == pytest.approx(0.01 * d, rel=0.15)
    assert np.std(errs[:, 1]) == pytest.approx(0.01 * d, rel=0.15)
    assert np.std(errs[:, 2]) == pytest.approx(0.001 * d, rel=0.15)


def test_invalid_sensor_block_is_rejected_when_simulating():
    from slamfd.core.errors import SceneError

    with pytest.raises(SceneError, match="street: sensor.foo: unknown key"):
        simulate(_street(sensor={"foo": 1}))


@pytest.mark.parametrize(
    "traj",
    [
        LineTrajectory([3.0, -2.0, 2.9], speed=13.3),
        WaypointTrajectory([[0, 0], [20, 0], [35, 10], [10, 40]], speed=12.0),
        WaypointTrajectory(np.random.default_rng(0).uniform(-100, 100, (30, 2)), speed=7.0, smoothing=3.0),
    ],
)
def test_vectorized_poses_are_pose_at_bit_for_bit(traj):
    t = np.concatenate([np.arange(500) * 0.08, np.arange(500) * 0.08 + 0.0244, [-3.0, 1e3]])
    want = np.array([traj.pose_at(x) for x in t])
    assert trajectory_poses(traj, t).tobytes() == want.tobytes()
    # and the same in blocks of any size
    parts = np.vstack([trajectory_poses(traj, t[a : a + 37]) for a in range(0, len(t), 37)])
    assert parts.tobytes() == want.tobytes()


def test_shards_across_planning_blocks_are_byte_identical():
    sc = _street(frames=BLOCK + 9, sensor={"mounts": [[3.5, 0.0, 0.0]]})
    full = list(simulate(sc, seed=2))
    for start, m in ((BLOCK - 2, 5), (BLOCK + 3, 6), (1, BLOCK)):
        part = list(
            simulate(
                _street(frames=BLOCK + 9, sensor={"mounts": [[3.5, 0.0, 0.0]]}), seed=2, start=start, frames=m
            )
        )
        assert all(_same(x, y) for x, y in zip(part, full[start : start + m], strict=True))
    # frame k's randomness depends on (seed, k) only: the other frames' streams start elsewhere
    _, _, streams = Simulator(sc).plan(2, 0, BLOCK + 9)
    assert len(np.unique(streams)) == BLOCK + 9
    assert not np.array_equal(Simulator(sc).plan(3, 0, 4)[2], streams[:4])
