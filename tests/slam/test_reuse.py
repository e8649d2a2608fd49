"""What the speed-ups of the SLAM code may not change: the matcher's kept clouds, the backends' shared
preprocessing and skipped diagnostics, the row-wise relative poses, and the streamed aberrance runs. Each
is compared with the plain computation it replaces, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from scenes import make_scene
from simulator import aberrance
from simulator.factory import sim_seed
from simulator.simulate import Simulator
from slam import BACKENDS, run_odometry
from slam import match as m
from slam.displacement import displacement_errors, relative_rows
from slamfd.core.errors import SlamfdError
from slamfd.core.poses import relative, wrap


def _bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def _cloud_arrays(cloud):
    return np.asarray(cloud.points()), np.asarray(cloud.covs())


@pytest.fixture(scope="module")
def urban():
    sim = Simulator(make_scene("urban", seed=4, frames=40))
    seed = sim_seed(4)
    return sim, seed, list(sim.frames(seed, frames=40))


def test_prepare_keeps_recent_clouds_only_for_the_same_bits_and_settings(urban):
    _, _, frames = urban
    xy = frames[0].xy
    m._recent.clear()
    first = m.prepare(xy)
    assert m.prepare(xy.copy()) is first  # the same bits: the kept cloud
    fresh = m._prepare(np.asarray(xy, dtype=np.float64), m.MAX_POINTS, m.DOWNSAMPLING)
    for a, b in zip(_cloud_arrays(first), _cloud_arrays(fresh), strict=True):
        assert np.array_equal(_bits(a), _bits(b))  # what a fresh preparation gives
    assert m.prepare(xy, downsampling=0.2) is not first  # other settings
    assert m.prepare(xy, max_points=None) is not first
    moved = xy.copy()
    moved[0, 0] = np.nextafter(moved[0, 0], np.inf)  # one bit of one point
    assert m.prepare(moved) is not first
    for f in frames[1 : m.RECENT + 2]:  # more than RECENT newer scans push it out
        m.prepare(f.xy)
    assert len(m._recent) == m.RECENT and m.prepare(xy) is not first


def test_relative_rows_gives_the_bits_of_relative():
    rng = np.random.default_rng(3)
    a = rng.normal(0.0, 50.0, (500, 3))
    b = a + rng.normal(0.0, 2.0, (500, 3))
    a[:, 2], b[:, 2] = wrap(a[:, 2]), wrap(b[:, 2] * 3.0)
    one = np.array([relative(p, q) for p, q in zip(a, b, strict=True)])
    assert np.array_equal(_bits(relative_rows(a, b)), _bits(one))
    assert relative_rows(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0, 3)


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_shared_preprocessing_and_no_diagnostics_keep_the_poses(urban, name):
    sim, _, frames = urban
    scans = [f.xy for f in frames[:25]]
    odom = np.array([f.odom for f in frames[:25]])
    cls = BACKENDS[name]
    plain = run_odometry(cls(), scans, odom, frames[0].pose)
    quick = run_odometry(cls(), scans, odom, frames[0].pose, diagnostics=False)
    assert quick.diagnostics is None and np.isfinite(plain.diagnostics[1:, 1]).all()
    assert np.array_equal(_bits(plain.poses), _bits(quick.poses))
    # one backend's preparation fed to a run of another instance of the same config
    prep, run = cls(), cls()
    inc = [relative(odom[k - 1], odom[k]) for k in range(1, len(odom))]
    run.start(frames[0].pose, None, prepared=prep.prepare(scans[0]))
    poses = [run.step(None, inc[k - 1], prepared=prep.prepare(scans[k])) for k in range(1, len(scans))]
    assert np.array_equal(_bits(poses), _bits(plain.poses[1:]))


def _reference(sim, seed, start, stop, names):
    """The aberrance by separate runs (run_odometry) over every block and its pre-roll."""
    B, P = aberrance.BLOCK, aberrance.PREROLL
    out = {b: np.full((stop - start, aberrance.WIDTH), np.nan) for b in names}
    for block in range(start // B, (stop - 1) // B + 1):
        lo, hi = block * B - P, min((block + 1) * B, stop)
        run = aberrance._frames(sim, seed, lo, hi, {})
        scans, odom = [r[0] for r in run], np.array([r[1] for r in run])
        pose = np.array([r[2] for r in run])
        first = max(block * B, start)
        for b in names:
            cls = BACKENDS[b]
            rows = aberrance._errors(run_odometry(cls(), scans, odom, pose[0]).poses, pose)[first - lo :]
            out[b][first - start : first - start + len(rows)] = rows
    return out


@pytest.mark.slow
def test_streamed_runs_equal_separate_runs_over_each_block(urban, monkeypatch):
    sim, seed, frames = urban
    monkeypatch.setattr(aberrance, "BLOCK", 12)
    monkeypatch.setattr(aberrance, "PREROLL", 5)
    names = sorted(BACKENDS)
    for start, stop in ((0, 30), (9, 31), (12, 13), (23, 40)):  # starts at, inside and just before blocks
        got = aberrance.sequence_aberrance(sim, seed, start, stop, {}, names)
        ref = _reference(sim, seed, start, stop, names)
        for b in names:
            assert np.isfinite(got[b][:, :2]).all()
            assert np.array_equal(_bits(got[b]), _bits(ref[b])), (b, start, stop)
    # the errors themselves: the displacement errors of the plain trajectories
    est = np.array([f.pose for f in frames[:6]])
    assert np.array_equal(_bits(aberrance._errors(est, est)[1:, :2]), _bits(np.zeros((5, 2))))
    assert np.array_equal(_bits(aberrance._errors(est, est)[:, :2]), _bits(displacement_errors(est, est)))


def test_streamed_runs_refuse_frames_out_of_order(urban):
    sim, seed, frames = urban
    runs = aberrance.ShardAberrance(sim, seed, 3, 6, ["small-gicp"])
    with pytest.raises(SlamfdError, match="frame 4 given where frame 3 was expected"):
        runs.add(4, frames[4].xy, frames[4].odom, frames[4].pose)
    with pytest.raises(SlamfdError, match="frames 3..5 were not given"):
        runs.columns()
    assert aberrance.ShardAberrance(sim, seed, 3, 6, []).columns() == {}
