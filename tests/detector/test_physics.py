"""Physics baselines: the observability (Cramér-Rao) and degeneracy classifiers, on built scans and scenes."""

from __future__ import annotations

import numpy as np
import pytest

from detector import DetectorConfig
from detector.descriptors import DESCRIPTOR_NAMES
from detector.learn import fit_method, load_model, save_model
from detector.learn.data import LearningSet
from detector.learn.methods import failure_score, make_estimator
from detector.physics import PHYSICS_NAMES, DegeneracyClassifier, ObservabilityClassifier, PhysicsDescriptors
from scenes import make_scene
from simulator import simulate


def corridor_scan(rng, length=20.0, width=2.0, step=0.05, noise=0.01):
    x = np.arange(-length, length, step)
    y = rng.normal(0, noise, (2, x.size))
    return np.r_[np.c_[x, width / 2 + y[0]], np.c_[x, -width / 2 + y[1]]]


def room_scan(rng, step=0.05, noise=0.01):
    """A 6 m x 4 m room around the sensor, with a box in a corner: walls in two directions."""
    edges = []
    for (x0, y0), (x1, y1) in [
        ((-3, -2), (3, -2)),
        ((3, -2), (3, 2)),
        ((3, 2), (-3, 2)),
        ((-3, 2), (-3, -2)),
        ((1.5, 1.0), (2.5, 1.0)),
        ((1.5, 1.0), (1.5, 2.0)),
    ]:
        n = int(np.hypot(x1 - x0, y1 - y0) / step)
        t = np.linspace(0, 1, n)
        edges.append(np.c_[x0 + t * (x1 - x0), y0 + t * (y1 - y0)])
    xy = np.concatenate(edges)
    return xy + rng.normal(0, noise, xy.shape)


def test_a_hand_built_corridor_fails_and_a_room_passes():
    rng = np.random.default_rng(0)
    X = PhysicsDescriptors(sigma_r=0.01).transform([corridor_scan(rng), room_scan(rng)])
    assert X.shape == (2, len(PHYSICS_NAMES))
    obs = ObservabilityClassifier().fit(X[:, :2])
    np.testing.assert_array_equal(obs.predict(X[:, :2]), [-1, 1])
    assert X[0, 0] > np.log10(0.5) and X[1, 0] < np.log10(0.01)  # unbounded along the corridor; metres-tight
    deg = DegeneracyClassifier().fit(X[:, 2:], [-1, 1])  # the threshold that separates the two
    np.testing.assert_array_equal(deg.predict(X[:, 2:]), [-1, 1])
    assert X[0, 2] < X[1, 2] - 2  # the corridor's Hessian is degenerate by orders of magnitude


@pytest.mark.parametrize(("family", "expected"), [("corridor", -1), ("office", 1)])
def test_simulated_corridor_is_flagged_and_office_passed(family, expected):
    scene = make_scene(family, seed=1, frames=8)
    scans = [f.xy for f in simulate(scene, seed=1, frames=8)]
    X = PhysicsDescriptors(sigma_r=0.04).transform(scans)
    obs = ObservabilityClassifier().fit(X[:, :2])
    assert np.mean(obs.predict(X[:, :2]) == expected) >= 0.85


def test_degeneracy_threshold_is_fitted_to_separate_the_training_frames():
    rng = np.random.default_rng(2)
    v = np.r_[rng.normal(0, 0.5, 50), rng.normal(4, 0.5, 50)][:, None]
    y = np.r_[np.full(50, -1), np.full(50, 1)]
    clf = DegeneracyClassifier().fit(v, y)
    assert v[y == -1].max() < clf.threshold_ < v[y == 1].min()  # any separating value: here well apart
    np.testing.assert_array_equal(clf.predict(v), y)
    s = failure_score(clf, v)  # higher for more degenerate
    assert s[y == -1].min() > s[y == 1].max()
    fixed = DegeneracyClassifier(threshold=10.0).fit(v, y)
    assert fixed.threshold_ == 10.0 and (fixed.predict(v) == -1).all()


def test_baselines_read_their_own_columns_and_survive_a_model_file(tmp_path):
    rng = np.random.default_rng(4)
    X = np.c_[rng.normal(size=(60, 20)), rng.normal(-2, 1, (60, 3))]
    y = np.where(X[:, 20] > -2, -1, 1)
    ls = LearningSet(
        name="toy",
        path="toy",
        X=X,
        y=y,
        columns=DESCRIPTOR_NAMES + PHYSICS_NAMES,
        groups=np.arange(60) // 10,
        sequence_names=np.array(["s"] * 6, dtype=object),
        family=np.array(["a"] * 60, dtype=object),
        split=np.array(["train"] * 60, dtype=object),
        spec_hash="",
        config_yaml=DetectorConfig().to_yaml(),
    )
    model = fit_method(ls.select(ObservabilityClassifier.columns), "observability")
    back = load_model(save_model(model, tmp_path / "obs.skops"))
    sub = ls.select(ObservabilityClassifier.columns).X
    np.testing.assert_array_equal(back.predict(sub), model.predict(sub))
    assert back.columns == ("crb_xy", "crb_yaw")
    with pytest.raises(Exception, match="reads the columns crb_xy,crb_yaw"):
        make_estimator("observability").fit(np.zeros((3, 3)))
