"""The learners, model files, group-aware cross-validation, train/predict/evaluate."""

from __future__ import annotations

import csv
import shutil
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.metrics import accuracy_score, confusion_matrix, roc_auc_score

from detector import DetectorConfig
from detector.descriptors import DESCRIPTOR_NAMES
from detector.experiments.evaluate import confusion_percent, evaluate, write_evaluation
from detector.learn import (
    LEARNERS,
    LearningSet,
    ModelError,
    fit_method,
    group_folds,
    load_learning_set,
    load_model,
    save_model,
)
from detector.learn.methods import failure_score, make_estimator
from slamfd.cli import main
from slamfd.core.errors import InputError

FAST = {"ensemble-mlp": {"n_estimators": 3}, "forest": {"n_estimators": 30}, "adaboost": {"n_estimators": 30}}


def toy_set(n: int = 400, seed: int = 0, informative=(0,)) -> LearningSet:
    """20 descriptor columns of noise; failure (-1) exactly when the sum of ``informative`` columns is > 0."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 20))
    y = np.where(X[:, list(informative)].sum(axis=1) > 0, -1, 1)
    groups = np.arange(n) // 20
    fam = np.array(["a", "b"], dtype=object)[groups % 2]
    return LearningSet(
        name="toy",
        path="toy",
        X=X,
        y=y,
        columns=DESCRIPTOR_NAMES,
        groups=groups,
        sequence_names=np.array([f"s{g}" for g in range(groups.max() + 1)], dtype=object),
        family=fam,
        split=np.where(groups % 5 == 4, "test", "train").astype(object),
        spec_hash="0" * 64,
        config_yaml=DetectorConfig().to_yaml(),
    )


# ------------------------------------------------------------------------------------------- learners


@pytest.mark.slow
@pytest.mark.parametrize("method", LEARNERS)
def test_every_learner_scores_failure_higher_and_decides_it(method):
    ls = toy_set()
    tr, te = ls.of_split("train"), ls.of_split("test")
    est = make_estimator(method, **FAST.get(method, {})).fit(tr.X, tr.y)
    score = failure_score(est, te.X)
    assert score.shape == (len(te),)
    assert roc_auc_score(te.y == -1, score) > 0.9  # high score means failure, not favorable
    assert accuracy_score(te.y, est.predict(te.X)) > 0.8
    assert set(np.unique(est.predict(te.X))) <= {-1, 1}


def test_rules_score_is_one_exactly_for_a_failure_decision():
    d = np.zeros((3, 20))
    d[0, [4, 10]] = 1  # one smooth curve: favorable
    d[1, [4, 6, 16]] = 1  # one line, parallel: failure
    est = make_estimator("rules")
    np.testing.assert_array_equal(est.predict(d), [1, -1, -1])
    np.testing.assert_array_equal(failure_score(est, d), [0.0, 1.0, 1.0])


def test_unknown_method_and_parameter_name_the_problem():
    with pytest.raises(InputError, match="unknown method 'boost'.*adaboost"):
        make_estimator("boost")
    with pytest.raises(InputError, match="logistic"):
        make_estimator("logistic", depth=3)


# ------------------------------------------------------------------------------------ cross-validation


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 12), min_size=4, max_size=80), st.integers(2, 6))
def test_group_folds_never_split_a_sequence(groups, k):
    groups = np.array(groups)
    if len(np.unique(groups)) < 2:
        with pytest.raises(InputError, match="at least 2 sequences"):
            group_folds(groups, k)
        return
    folds = group_folds(groups, k)
    seen = np.zeros(len(groups), dtype=int)
    for tr, va in folds:
        assert not set(groups[tr]) & set(groups[va])  # a sequence is on one side only
        seen[va] += 1
    np.testing.assert_array_equal(seen, 1)  # every frame is validated exactly once


# ---------------------------------------------------------------------------------------- model files


@pytest.mark.slow
def test_model_file_round_trip_gives_identical_decisions_and_scores(tmp_path):
    ls = toy_set()
    for method in ("adaboost", "mlp", "hgb", "ensemble-mlp", "forest", "logistic"):
        model = fit_method(ls, method, FAST.get(method))
        path = save_model(model, tmp_path / f"{method}.skops")
        back = load_model(path)
        np.testing.assert_array_equal(back.predict(ls.X), model.predict(ls.X))
        np.testing.assert_array_equal(back.score(ls.X), model.score(ls.X))
        assert back.method == method and back.columns == DESCRIPTOR_NAMES
        assert back.spec_hash == ls.spec_hash and back.config == DetectorConfig()
        assert back.trained_on["frames"] == len(ls) and back.version


def test_a_model_from_another_scikit_learn_is_one_warning_and_decides_the_same(tmp_path, monkeypatch):
    import warnings

    import sklearn
    import sklearn.base

    from slamfd.core.errors import SlamfdWarning

    ls = toy_set()
    model = fit_method(ls, "forest", {"n_estimators": 5})  # 5 trees and the pipeline: a warning each, unsaid
    with monkeypatch.context() as m:
        m.setattr(sklearn.base, "__version__", "0.0.1")  # what __getstate__ stores as the training version
        path = save_model(model, tmp_path / "old.skops")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        back = load_model(path)
    assert [w.category for w in caught] == [SlamfdWarning]  # one line, not one an estimator
    assert f"trained with scikit-learn 0.0.1, loaded with {sklearn.__version__}" in str(caught[0].message)
    np.testing.assert_array_equal(back.predict(ls.X), model.predict(ls.X))


def test_model_from_another_config_or_column_set_is_refused(tmp_path):
    ls = toy_set().select("d1,d5,d7")
    path = save_model(fit_method(ls, "logistic"), tmp_path / "m.skops")
    assert load_model(path, config=DetectorConfig(), columns=["d1", "d5", "d7"]).columns == ("d1", "d5", "d7")
    with pytest.raises(ModelError, match=r"another detector config \(c: model 0.3, given 0.4\)"):
        load_model(path, config=DetectorConfig(c=0.4))
    with pytest.raises(ModelError, match="reads the columns d1,d5,d7, but was given d1,d5"):
        load_model(path, columns="d1,d5")
    with pytest.raises(ModelError, match="reads 3 descriptor columns"):
        load_model(path).predict(np.zeros((2, 20)))


def test_not_a_model_file_and_untrusted_types_are_refused(tmp_path):
    import skops.io as sio

    bad = tmp_path / "bad.skops"
    bad.write_bytes(b"not a zip at all")
    with pytest.raises(ModelError, match="not a slamfd model file"):
        load_model(bad)
    with pytest.raises(ModelError, match="no such model file"):
        load_model(tmp_path / "missing.skops")
    evil = tmp_path / "evil.skops"
    sio.dump({"estimator": replace, "meta": {}}, evil)  # a function: never instantiated on load
    with pytest.raises(ModelError, match="not trusted"):
        load_model(evil)
    plain = tmp_path / "plain.skops"
    sio.dump({"estimator": 1, "meta": {"format": "other"}}, plain)
    with pytest.raises(ModelError, match="slamfd-model/1 expected"):
        load_model(plain)


# ------------------------------------------------------------------------------- on a generated dataset


def test_learning_set_reads_the_stored_descriptors_and_splits(tiny_dataset):
    from slamfd.core.dataset import open_dataset

    ls = load_learning_set(tiny_dataset)
    with open_dataset(tiny_dataset) as ds:
        np.testing.assert_array_equal(ls.X, ds.descriptors[0])
        np.testing.assert_array_equal(ls.y, ds.frames["label"])
    assert len(ls) == 96 and ls.columns == DESCRIPTOR_NAMES
    train, test = ls.of_split("train"), ls.of_split("test")
    assert len(train) == len(test) == 48
    assert not set(train.groups) & set(test.groups)  # environments disjoint
    assert set(ls.family) == {"tunnel", "urban", "parallel-walls", "converging-roadsides"}
    other = load_learning_set(tiny_dataset, config=DetectorConfig(c=0.5))  # not stored: computed now
    assert other.config_yaml != ls.config_yaml and other.X.shape == ls.X.shape


@pytest.mark.slow
def test_evaluate_tables_match_independent_metrics(tiny_dataset, tmp_path):
    ls = load_learning_set(tiny_dataset)
    train, test = ls.of_split("train"), ls.of_split("test")
    ev = evaluate(train, [replace(test, name="tiny test")], ["rules", "logistic", "forest"])
    write_evaluation(ev, tmp_path)
    with open(tmp_path / "table2.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["test set", "Inference Rules", "Logistic Regression", "Decision Forests"]
    with open(tmp_path / "table3.csv") as fh:
        t3 = {(r["test set"], r["method"]): r for r in csv.DictReader(fh)}
    with open(tmp_path / "roc_auc.csv") as fh:
        auc = {r["method"]: r for r in csv.DictReader(fh)}
    for j, method in enumerate(["rules", "logistic", "forest"]):
        model = fit_method(train, method)  # retrained independently: training is deterministic
        pred = model.predict(test.X)
        assert float(rows[1][1 + j]) == pytest.approx(100 * accuracy_score(test.y, pred), abs=1e-4)
        cm = confusion_matrix(test.y, pred, labels=[-1, 1], normalize="all") * 100  # [[TN FP] [FN TP]]
        got = [float(t3[("tiny test", method)][k]) for k in ("TN", "FP", "FN", "TP")]
        np.testing.assert_allclose(got, cm.ravel(), atol=1e-4)
        assert float(auc[method]["ROC AUC"]) == pytest.approx(
            roc_auc_score(test.y == -1, model.score(test.X)), abs=1e-4
        )
    for name in ("table1", "table2", "table3", "roc_auc", "per_family"):
        assert (tmp_path / f"{name}.md").read_text().startswith("| ")
    assert (tmp_path / "confusion-tiny-test.png").stat().st_size > 1000
    assert (tmp_path / "roc-tiny-test.png").stat().st_size > 1000
    with open(tmp_path / "per_family.csv") as fh:
        fam = list(csv.DictReader(fh))
    assert sum(int(r["frames"]) for r in fam) == len(test)


def test_confusion_percent_is_ordered_like_the_paper():
    y = np.array([-1, -1, -1, 1, 1, 1, 1, 1])
    p = np.array([-1, -1, 1, -1, 1, 1, 1, 1])
    np.testing.assert_allclose(confusion_percent(y, p), [[25.0, 12.5], [12.5, 50.0]])


def test_train_and_predict_commands_write_a_model_and_the_csv(tiny_dataset, tmp_path, capsys):
    model = tmp_path / "m.skops"
    assert (
        main(
            [
                "train",
                f"{tiny_dataset}:train",
                "--method",
                "logistic",
                "--out",
                str(model),
                "--columns",
                "d3,d5,d7,d8",
                "--quiet",
            ]
        )
        == 0
    )
    out = tmp_path / "p.csv"
    assert main(["predict", str(model), str(tiny_dataset), "--out", str(out), "--quiet"]) == 0
    with open(out) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["frame", "decision", "score"]
    assert [int(r[0]) for r in rows[1:]] == list(range(96))
    m = load_model(model)
    ls = load_learning_set(tiny_dataset, columns=m.columns)
    np.testing.assert_array_equal([int(r[1]) for r in rows[1:]], m.predict(ls.X))
    np.testing.assert_allclose([float(r[2]) for r in rows[1:]], m.score(ls.X), rtol=1e-5)
    assert main(["predict", "rules", str(tiny_dataset), "--out", str(out), "--quiet"]) == 0
    with open(out) as fh:
        rules = [int(r[1]) for r in list(csv.reader(fh))[1:]]
    from detector import RuleClassifier

    np.testing.assert_array_equal(rules, RuleClassifier().predict(load_learning_set(tiny_dataset).X))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["predict", "adaboost", "{ds}", "--out", "{tmp}/p.csv"], "must be trained first"),
        (["predict", "nonsense", "{ds}", "--out", "{tmp}/p.csv"], "neither a model file nor a method"),
        (["predict", "rules", "{ds}", "--out", "{tmp}/no/such/p.csv"], "does not exist"),
        (
            ["train", "{ds}", "--method", "logistic", "--out", "{tmp}/m.skops", "--columns", "d1,d99"],
            "unknown descriptor column 'd99'",
        ),
        pytest.param(
            ["train", "{ds}:test", "--method", "hgb", "--out", "{tmp}/no/m.skops"],
            "does not exist",
            marks=pytest.mark.slow,  # trains before it finds the folder missing
        ),
        (
            ["evaluate", "--train", "{ds}", "--test", "{ds}", "--out", "{tmp}/e", "--methods", "rules,svm"],
            "unknown method 'svm'",
        ),
        (["predict", "{tmp}/missing.skops", "{ds}", "--out", "{tmp}/p.csv"], "no such model file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tiny_dataset, tmp_path, capsys, argv, message):
    argv = [a.format(ds=tiny_dataset, tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_a_learner_needs_both_classes():
    ls = toy_set()
    with pytest.raises(InputError, match="all labeled"):
        fit_method(ls.subset(ls.y == 1), "logistic")


def test_recall_at_a_flag_rate_breaks_ties_by_expectation():
    from detector.experiments.evaluate import at_flag_rate

    rng = np.random.default_rng(3)
    y = np.where(rng.random(500) < 0.3, -1, 1)
    score = rng.random(500)  # no ties: the top 20 % exactly
    top = np.argsort(-score)[:100]
    r, p = at_flag_rate(y, score, 0.2)
    assert r == pytest.approx(np.sum(y[top] == -1) / np.sum(y == -1))
    assert p == pytest.approx(np.mean(y[top] == -1))
    binary = (y == -1).astype(float)  # a perfect 0/1 score, like the rules': 30 % score 1
    r, p = at_flag_rate(y, binary, 0.2)
    assert p == pytest.approx(1.0) and r == pytest.approx(100 / np.sum(y == -1))
    assert np.isnan(at_flag_rate(np.ones(5), np.zeros(5), 0.2)[0])  # no failure: undefined


def test_derived_transfer_columns_are_shares_of_the_scan_and_degeneracy_per_return():
    from detector.learn.data import DERIVED_COLUMNS, TRANSFER_COLUMNS, derived_columns, expand_columns

    d = np.zeros((2, 20))
    d[0, 2], d[0, 3], d[0, 5], d[0, 19] = 50.0, 5.0, 45.0, 10.0  # d3 = 50 points: d4, d6, d20
    phys = np.array([[-2.0, -3.0, 4.0], [3.0, 3.0, -12.0]])  # log10 of the factors
    out = derived_columns(d, phys)
    assert out.shape == (2, len(DERIVED_COLUMNS))
    np.testing.assert_allclose(out[0, :9], [0.1, 0.9, 0, 0, 0, 0, 0, 0, 0.2])
    np.testing.assert_allclose(out[:, 9], [4.0 - np.log10(50.0), -12.0])  # an empty scan: d3 counts as 1
    assert expand_columns("transfer") == list(TRANSFER_COLUMNS)
    assert expand_columns(" d1, d5") == ["d1", "d5"]
    # no column of the transfer set counts the points of one sensor
    assert not {"d3", "d4", "d6", "degeneracy"} & set(TRANSFER_COLUMNS)


@pytest.mark.slow
def test_transfer_columns_train_predict_and_evaluate_round_trip(tiny_dataset, tmp_path):
    from detector.describe import describe_dataset
    from detector.learn.data import TRANSFER_COLUMNS

    ls = load_learning_set(tiny_dataset, columns="transfer")
    assert ls.columns == TRANSFER_COLUMNS and ls.learner_columns == TRANSFER_COLUMNS
    full = load_learning_set(tiny_dataset, physics=True)
    k = full.columns.index("d8/d3")
    np.testing.assert_allclose(full.X[:, k], full.X[:, 7] / np.maximum(full.X[:, 2], 1))
    # the commands run on a copy that stores the physics descriptors (computed once, not by each command);
    # the decisions are compared with those on the columns computed above from the original
    described = tmp_path / "tiny.h5"
    shutil.copy(tiny_dataset, described)
    describe_dataset(described, physics=True, registration=False, scanshape=False)
    model = tmp_path / "t.skops"
    argv = [
        "train",
        f"{described}:train",
        "--method",
        "forest",
        "--columns",
        "transfer",
        "--out",
        str(model),
        "--quiet",
    ]
    assert main(argv) == 0
    m = load_model(model)
    assert m.columns == TRANSFER_COLUMNS
    out = tmp_path / "p.csv"
    assert main(["predict", str(model), str(described), "--out", str(out), "--quiet"]) == 0
    with open(out) as fh:
        decisions = [int(r[1]) for r in list(csv.reader(fh))[1:]]
    np.testing.assert_array_equal(decisions, m.predict(ls.X))
    # evaluate: the learners read the transfer columns, the rules their 20 and the baselines their own
    rep = tmp_path / "rep"
    assert (
        main(
            [
                "evaluate",
                "--train",
                f"{described}:train",
                "--test",
                f"{described}:test",
                "--out",
                str(rep),
                "--methods",
                "rules,forest",
                "--baselines",
                "--columns",
                "transfer",
                "--quiet",
            ]
        )
        == 0
    )
    rows = list(csv.DictReader(open(rep / "roc_auc.csv")))
    assert {r["method"] for r in rows} == {"rules", "forest", "observability", "degeneracy"}


@pytest.mark.slow
def test_transfer_reg_columns_read_the_registration_of_each_frame_onto_the_previous(tiny_dataset):
    from detector.learn.data import TRANSFER_REG_COLUMNS
    from detector.registration import REGISTRATION_NAMES, registration_descriptors
    from slamfd.core.dataset import open_dataset

    ls = load_learning_set(tiny_dataset, columns="transfer-reg")
    assert ls.columns == TRANSFER_REG_COLUMNS
    with open_dataset(tiny_dataset) as ds:
        scans = [xy for _, b in ds.iter_scans(batch=64) for xy in b]
        odom, seq = np.asarray(ds.frames["odom"]), np.asarray(ds.frames["sequence"])
    want = registration_descriptors(scans, odom, seq)
    np.testing.assert_array_equal(ls.X[:, -len(REGISTRATION_NAMES) :], want)


@pytest.mark.parametrize(("method", "n"), [("mlp", 19), ("ensemble-mlp", 49)])
def test_a_set_too_small_for_early_stopping_is_one_line_and_the_floor_trains(method, n):
    from dataclasses import fields

    from detector.learn.methods import MIN_TRAIN_FRAMES

    big = toy_set(n=400, seed=3)
    rows = np.concatenate([np.flatnonzero(big.y == -1)[: n // 2], np.flatnonzero(big.y == 1)[: n - n // 2]])

    def subset(k):
        arrays = {f.name: getattr(big, f.name) for f in fields(big)}
        per_frame = {a: v[rows[:k]] for a, v in arrays.items() if isinstance(v, np.ndarray) and len(v) == 400}
        return replace(big, **per_frame)

    assert MIN_TRAIN_FRAMES[method] == n + 1
    with pytest.raises(
        InputError, match=rf"^toy: method '{method}' needs at least {n + 1} training frames with 2 "
    ):
        fit_method(subset(n), method, FAST.get(method))
    rows = np.concatenate([rows, np.flatnonzero(big.y == 1)[n - n // 2 : n - n // 2 + 1]])
    model = fit_method(subset(n + 1), method, FAST.get(method))  # the floor itself trains
    assert set(np.unique(model.estimator.predict(big.X))) <= {-1, 1}


def test_a_bagged_member_without_frames_in_its_split_is_one_line_and_other_errors_pass():
    from detector.learn.methods import fit_checked

    class Failing:
        def __init__(self, message):
            self.message = message

        def fit(self, X, y):
            raise ValueError(self.message)

    X, y = np.zeros((60, 2)), np.tile([-1, 1], 30)
    with pytest.raises(
        InputError, match=r"^ablate: method 'ensemble-mlp': a member of the ensemble drew none"
    ):
        fit_checked(
            Failing("Sample weights must contain at least one non-zero number."),
            X,
            y,
            "ensemble-mlp",
            "ablate: ",
        )
    with pytest.raises(ValueError, match="a bug"):  # any other error is not the input's
        fit_checked(Failing("a bug"), X, y, "ensemble-mlp")
