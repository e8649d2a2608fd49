"""Per-frame displacement errors: exact on injected errors, TUM round trips, evo's RPE on the same files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slam.displacement import displacement_errors, displacements, read_tum, write_tum
from slam.match import compose, relative
from slamfd.core.errors import InputError


def _trajectory(deltas, start=(2.0, -1.0, 0.3)):
    poses = [np.asarray(start, dtype=np.float64)]
    for d in deltas[1:]:
        poses.append(compose(poses[-1], d))
    return np.array(poses)


def _deltas(n=40, seed=0):
    rng = np.random.default_rng(seed)
    d = np.c_[rng.uniform(0.5, 2.0, n), rng.normal(0, 0.05, n), rng.normal(0, 0.02, n)]
    d[0] = 0.0
    return d


def test_injected_error_is_recovered_exactly():
    true_d = _deltas()
    truth = _trajectory(true_d)
    injected = np.array([0.12, -0.05, 0.02])
    est_d = true_d.copy()
    est_d[17] = compose(true_d[17], injected)  # frame 17's displacement is off by ``injected``
    est = _trajectory(est_d)
    err = displacement_errors(est, truth)
    assert np.isnan(err[0]).all()
    assert err[17, 0] == pytest.approx(np.hypot(0.12, 0.05), abs=1e-12)
    assert err[17, 1] == pytest.approx(0.02, abs=1e-12)
    others = np.delete(np.arange(1, len(err)), 16)
    assert np.abs(err[others]).max() < 1e-12  # a displacement error stays in its own frame


def test_first_frames_of_sequences_have_no_displacement():
    truth = _trajectory(_deltas(10))
    first = np.zeros(10, dtype=bool)
    first[6] = True
    d = displacements(truth, first)
    assert np.isnan(d[[0, 6]]).all() and np.isfinite(d[[1, 5, 7, 9]]).all()
    err = displacement_errors(truth + [0.0, 0.0, 0.0], truth, first)
    assert np.isnan(err[[0, 6]]).all() and np.allclose(err[[1, 2, 3, 4, 5, 7, 8, 9]], 0.0)


def test_lengths_must_agree():
    with pytest.raises(InputError, match="3 estimated poses but 4"):
        displacement_errors(np.zeros((3, 3)), np.zeros((4, 3)))


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_tum_round_trip(seed):
    rng = np.random.default_rng(seed)
    poses = np.c_[rng.uniform(-500, 500, (20, 2)), rng.uniform(-np.pi + 1e-6, np.pi, 20)]
    t = np.cumsum(rng.uniform(0.01, 1.0, 20))
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        write_tum(Path(d) / "a.tum", t, poses)
        t2, p2 = read_tum(Path(d) / "a.tum")
    assert np.allclose(t2, t, atol=1e-9)
    assert np.allclose(p2[:, :2], poses[:, :2], atol=1e-8)
    assert np.allclose(np.angle(np.exp(1j * (p2[:, 2] - poses[:, 2]))), 0.0, atol=1e-8)


def test_tum_refuses_timestamps_that_do_not_increase(tmp_path):
    with pytest.raises(InputError, match="frame 2 has t = 0.1"):
        write_tum(tmp_path / "a.tum", [0.0, 0.1, 0.1], np.zeros((3, 3)))


def test_errors_match_evo_relative_pose_error_on_the_same_files(tmp_path):
    from evo.core import metrics
    from evo.tools import file_interface

    rng = np.random.default_rng(4)
    true_d = _deltas(60, seed=2)
    est_d = np.array(
        [compose(d, [rng.normal(0, 0.1), rng.normal(0, 0.05), rng.normal(0, 0.01)]) for d in true_d]
    )
    est_d[0] = 0.0
    truth, est = _trajectory(true_d), _trajectory(est_d)
    t = 0.08 * np.arange(60)
    write_tum(tmp_path / "truth.tum", t, truth)
    write_tum(tmp_path / "est.tum", t, est)
    _, truth2 = read_tum(tmp_path / "truth.tum")
    _, est2 = read_tum(tmp_path / "est.tum")
    ours = displacement_errors(est2, truth2)[1:]
    ref = file_interface.read_tum_trajectory_file(str(tmp_path / "truth.tum"))
    got = file_interface.read_tum_trajectory_file(str(tmp_path / "est.tum"))
    for relation, col in (
        (metrics.PoseRelation.translation_part, 0),
        (metrics.PoseRelation.rotation_angle_rad, 1),
    ):
        rpe = metrics.RPE(relation, delta=1, delta_unit=metrics.Unit.frames, all_pairs=False)
        rpe.process_data((ref, got))
        assert len(rpe.error) == len(ours)
        assert np.allclose(rpe.error, ours[:, col], atol=1e-6)
    assert ours[:, 0].max() > 0.1  # the check compares real errors, not zeros


def test_relative_is_the_inverse_of_compose():
    a, b = np.array([1.0, 2.0, 0.5]), np.array([0.3, -0.2, 0.1])
    assert np.allclose(relative(a, compose(a, b)), b)


def test_the_poses_one_angle_wrap_gives_the_array_wraps_bits():
    """relative, compose, inverse and planar wrap their yaw one float at a time (``_wrap1``): the very bits
    of :func:`slamfd.core.poses.wrap`, at the edges (+-pi and their neighbours, multiples of pi, -0.0,
    huge and tiny angles) and on random ones."""
    from slamfd.core.poses import _wrap1, wrap

    pi = np.pi
    edges = [0.0, -0.0, pi, -pi, np.nextafter(pi, 0), np.nextafter(-pi, 0), np.nextafter(pi, 4)]
    edges += [np.nextafter(-pi, -4), 3 * pi, -3 * pi, 2 * pi, -2 * pi, 1e-300, -1e-300, 1e300, -1e300]
    angles = np.r_[edges, np.random.default_rng(3).normal(0, 20, 20_000)]
    got = np.array([_wrap1(a) for a in angles])
    assert np.array_equal(got.view(np.uint64), np.asarray(wrap(angles)).view(np.uint64))
    assert _wrap1(-pi) == pi and np.isnan(_wrap1(np.nan))
