"""RuleClassifier: the paper's IV-E inference rules, first match wins."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone

from detector import RuleClassifier, SceneDescriptors
from slamfd.core.errors import InputError

from .shapes import l_corner, noisy_line, raycast


def _d(**counts):
    """A descriptor row from element counts: lines, arcs, smooth, noisy, nq, parallel, concentric."""
    d = np.zeros(20)
    keys = {"lines": 6, "arcs": 8, "smooth": 10, "noisy": 12, "nq": 14, "parallel": 16, "concentric": 18}
    for k, v in counts.items():
        d[keys[k]] = v
    d[4] = sum(counts.get(k, 0) for k in ("lines", "arcs", "smooth", "noisy", "nq"))
    return d


CASES = [
    (_d(lines=2, parallel=2), -1),  # only parallel line-segments
    (_d(arcs=2, concentric=2), -1),  # only concentric circle-arcs
    (_d(noisy=3), -1),  # only noisy elements
    (_d(nq=2), -1),  # only non-qualified elements (checked before the two-element rule)
    (_d(smooth=1, noisy=4), 1),  # at least one smooth curve
    (_d(lines=2, parallel=0), 1),  # two non-parallel lines
    (_d(lines=1, arcs=1), 1),  # two elements in {line, arc, nq}
    (_d(lines=2, parallel=2, noisy=1), 1),  # not only parallel lines: two lines count
    (_d(lines=1), -1),  # one roadside: otherwise
    (_d(lines=1, noisy=2), -1),  # otherwise
    (np.zeros(20), -1),  # empty scan
]


def test_rules_on_descriptor_rows():
    X = np.array([c for c, _ in CASES])
    np.testing.assert_array_equal(RuleClassifier().predict(X), [y for _, y in CASES])


def test_rules_on_scans_end_to_end():
    rng = np.random.default_rng(0)
    walls = raycast([(-20, 4, 20, 4), (-20, -4, 20, -4)], noise=0.04, rng=rng)
    corner = l_corner(rng) + (0.0, 12.0)
    d = SceneDescriptors().transform([walls, np.r_[walls, corner], noisy_line(rng, 0.3)])
    np.testing.assert_array_equal(RuleClassifier().predict(d), [-1, 1, -1])


def test_fit_is_a_no_op_that_records_classes_and_clones():
    X = np.array([c for c, _ in CASES])
    clf = clone(RuleClassifier()).fit(X, [y for _, y in CASES])
    np.testing.assert_array_equal(clf.classes_, [-1, 1])
    assert clf.n_features_in_ == 20
    assert clf.score(X, [y for _, y in CASES]) == 1.0


@pytest.mark.parametrize("X", [np.zeros((3, 19)), np.full((2, 20), np.inf)])
def test_bad_descriptors_are_rejected(X):
    with pytest.raises(InputError):
        RuleClassifier().predict(X)


def test_nan_descriptors_are_decided_failure():
    """One behaviour with Model.predict (docs/decision.md): a frame that could not be described is -1."""
    np.testing.assert_array_equal(RuleClassifier().predict(np.full((2, 20), np.nan)), [-1, -1])
