"""The car recipe's soft vote with a monotone learner: the constraint's signs, that the fitted failure
probability really is monotone in every constrained column (even against labels that are not), that the
vote is the mean of its members, and that the model file keeps it."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import VotingClassifier

from detector.learn.blend import ObservabilityBlend
from detector.learn.gate import OdometryGate
from detector.learn.modelfile import Model, load_model, package_version, save_model
from detector.learn.monotone import FAILURE_DIRECTION, monotonic_cst
from detector.learn.predict import DEFAULT_RECIPE, DEFAULT_SCANNER_RECIPE, recipe_estimator

COLUMNS = DEFAULT_RECIPE["columns"].split(",")
GAP = COLUMNS.index("shape_odom_gap")
LEARNER = [c for c in COLUMNS if c != "shape_odom_gap"]


def _data(seed=0, n=600):
    """Failure where crb_xy lies in a middle band (not monotone on purpose), or reg_inliers is low."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 1.0, (n, len(COLUMNS)))
    X[:, GAP] = rng.exponential(6.0, n)  # a few above the rule's 20
    crb, inl = X[:, COLUMNS.index("crb_xy")], X[:, COLUMNS.index("reg_inliers")]
    y = np.where(((crb > 0.3) & (crb < 0.6)) | (inl < 0.2), -1, 1)
    return X, y


def test_every_column_the_car_recipe_learns_from_has_a_physical_direction():
    assert set(LEARNER) <= set(FAILURE_DIRECTION)
    cst = monotonic_cst(LEARNER)
    assert cst[LEARNER.index("crb_xy")] == -1  # the favorable probability falls as the bound grows
    assert cst[LEARNER.index("reg_inliers")] == 1 and cst[LEARNER.index("shape_ambiguity")] == 1
    assert monotonic_cst(["d1", "reg_spread_xy"]) == [0, -1]


def test_the_recipe_is_a_soft_vote_behind_the_rule():
    est = recipe_estimator(DEFAULT_RECIPE, COLUMNS)
    assert isinstance(est, OdometryGate) and est.gate_column == GAP and est.k == 20.0
    vote = est.estimator
    assert isinstance(vote, VotingClassifier) and vote.voting == "soft"
    hgb = vote.estimators[1][1].named_steps["model"]
    assert list(hgb.monotonic_cst) == monotonic_cst(LEARNER)
    # without a vote the recipe is the plain method behind the rule, and the scanner's a blend
    plain = recipe_estimator({k: v for k, v in DEFAULT_RECIPE.items() if k != "vote"}, COLUMNS)
    assert not isinstance(plain.estimator, VotingClassifier)
    scanner = recipe_estimator(DEFAULT_SCANNER_RECIPE, ["crb_xy", "crb_yaw", "reg_inliers"])
    assert isinstance(scanner, ObservabilityBlend)


def test_every_direction_agrees_with_the_labels_of_the_recipes_stored_frames():
    # the directions come from the physics, not from a fit; the simulated labels must not contradict them:
    # in each column's most telling dataset of the recipe (tests/detector/data, 1,416 frames) its rank
    # correlation with failure has the declared sign, and no dataset says the other with any strength
    from scipy.stats import spearmanr

    from tests.detector import recipe_data

    sets = recipe_data.load()[0]
    for column, direction in FAILURE_DIRECTION.items():
        r = []
        for ls in sets:
            x, fail = ls.X[:, ls.columns.index(column)], ls.y == -1
            ok = np.isfinite(x)
            r.append(spearmanr(x[ok], fail[ok]).statistic)
        r = np.array(r)
        strongest = r[np.argmax(np.abs(r))]
        assert abs(strongest) > 0.08 and np.sign(strongest) == direction, (column, r)
        assert np.all(r * direction > -0.1), (column, r)


@pytest.fixture(scope="module")
def fitted():
    X, y = _data()
    return X, recipe_estimator(DEFAULT_RECIPE, COLUMNS).fit(X, y)


@pytest.mark.slow
@pytest.mark.parametrize("column", ["crb_xy", "reg_inliers", "reg_spread_xy", "shape_ambiguity"])
def test_the_monotone_member_is_monotone_in_each_constrained_column(fitted, column):
    _, est = fitted
    # the vote's members see the labels encoded: class 0 is -1 (failure)
    member = est.estimator_.named_estimators_["second"]
    sweep = np.linspace(-0.5, 1.5, 81)  # past the training range too
    rng = np.random.default_rng(1)
    for row in rng.uniform(0.0, 1.0, (20, len(LEARNER))):
        grid = np.repeat(row[None], len(sweep), axis=0)
        grid[:, LEARNER.index(column)] = sweep
        p_fail = member.predict_proba(grid)[:, 0]
        steps = np.diff(p_fail) * FAILURE_DIRECTION[column]
        assert np.all(steps >= -1e-12), column
    # the band of crb_xy is failing in the labels: the unconstrained forest follows it, the member cannot
    if column == "crb_xy":
        forest = est.estimator_.named_estimators_["first"]
        grid = np.repeat(np.full((1, len(LEARNER)), 0.5), 3, axis=0)
        grid[:, LEARNER.index("crb_xy")] = [0.1, 0.45, 0.9]
        grid[:, LEARNER.index("reg_inliers")] = 0.9
        f = forest.predict_proba(grid)[:, 0]
        assert f[1] > f[0] and f[1] > f[2]


@pytest.mark.slow
def test_the_vote_is_the_mean_of_its_members_and_the_rule_overrides_it(fitted, tmp_path):
    X, est = fitted
    members = est.estimator_.named_estimators_
    Xl = X[:, [COLUMNS.index(c) for c in LEARNER]]
    mean = (members["first"].predict_proba(Xl) + members["second"].predict_proba(Xl)) / 2
    p = est.predict_proba(X)[:, 0]
    free = X[:, GAP] <= 20.0
    np.testing.assert_allclose(p[free], mean[free, 0])
    assert np.all(p[~free] == 1.0) and (~free).any()
    model = Model(
        estimator=est, method="forest", columns=tuple(COLUMNS), config_yaml="", version=package_version()
    )
    save_model(model, tmp_path / "m.skops")
    back = load_model(tmp_path / "m.skops")
    np.testing.assert_array_equal(back.score(X), model.score(X))
