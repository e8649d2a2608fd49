"""Registration descriptors (detector/registration.py): the spread of the solutions sees a corridor, the
first frame of a sequence registers onto itself, and nothing to register is fully degenerate."""

from __future__ import annotations

import numpy as np
import pytest

from detector.registration import DEGENERATE, REGISTRATION_NAMES, registration_descriptors

SPREAD = REGISTRATION_NAMES.index("reg_spread_xy")
INLIERS = REGISTRATION_NAMES.index("reg_inliers")


def _corridor():
    xs = np.linspace(-10.0, 10.0, 400)
    return np.r_[np.c_[xs, np.full_like(xs, 1.5)], np.c_[xs, np.full_like(xs, -1.5)]]


def _room():
    xs, ys = np.linspace(-4.0, 4.0, 300), np.linspace(-3.0, 3.0, 200)
    return np.r_[
        np.c_[xs, np.full_like(xs, 3.0)],
        np.c_[xs, np.full_like(xs, -3.0)],
        np.c_[np.full_like(ys, 4.0), ys],
        np.c_[np.full_like(ys, -4.0), ys],
    ]


def _pair(world, step=0.3, seed=0):
    rng = np.random.default_rng(seed)
    scans = [world + rng.normal(0, 0.01, world.shape), world - [step, 0.0] + rng.normal(0, 0.01, world.shape)]
    return registration_descriptors(scans, np.array([[0.0, 0.0, 0.0], [step, 0.0, 0.0]]))


def test_the_solutions_spread_along_a_corridor_and_agree_in_a_room():
    corridor, room = _pair(_corridor()), _pair(_room())
    assert 10 ** corridor[1, SPREAD] > 0.1  # a 0.3 m perturbation along the walls is not undone
    assert 10 ** room[1, SPREAD] < 0.05  # the end walls pull every start to the same pose
    assert corridor[1, INLIERS] > 0.9 and room[1, INLIERS] > 0.9


def test_the_first_frame_of_a_sequence_registers_onto_itself():
    rng = np.random.default_rng(1)
    a, b = _room() + rng.normal(0, 0.01, (1000, 2)), _corridor()
    d = registration_descriptors([a, b, a], np.zeros((3, 3)), sequence=[0, 1, 1])
    assert d[0, INLIERS] == pytest.approx(1.0) and 10 ** d[0, SPREAD] < 0.02
    # frame 1 starts sequence 1: it is registered onto itself, not onto frame 0 of another sequence
    alone = registration_descriptors([b], np.zeros((1, 3)))
    np.testing.assert_array_equal(d[1], alone[0])


def test_too_few_points_are_fully_degenerate_and_bad_odometry_is_refused():
    d = registration_descriptors([np.zeros((2, 2)), _room()], np.zeros((2, 3)))
    np.testing.assert_array_equal(d[0], DEGENERATE)
    np.testing.assert_array_equal(d[1], DEGENERATE)  # its previous scan had nothing to register onto
    with pytest.raises(ValueError, match="odometry"):
        registration_descriptors([_room()], np.zeros((2, 3)))
