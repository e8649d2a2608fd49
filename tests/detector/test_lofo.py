"""Leave-one-family-out (``slamfd evaluate --lofo``): a held-out family goes out of training with every
sequence built from its primitives, the scores are recomputed from the decisions, and the command writes
its table."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from detector.descriptors import DESCRIPTOR_NAMES
from detector.experiments.lofo import (
    balanced_accuracy,
    leave_one_family_out,
    primitive_families,
    sequence_families,
    table_rows,
    title,
    write_lofo,
)
from detector.learn.data import LearningSet
from detector.learn.gate import gated
from detector.learn.methods import make_estimator
from slamfd.cli import main
from slamfd.core.errors import InputError

I1, I9 = DESCRIPTOR_NAMES.index("d1"), DESCRIPTOR_NAMES.index("d9")
#: (family, sequences, frames each); "random-world" sequences are built from tunnel's primitives
LAYOUT = (("tunnel", 2, 60), ("urban", 3, 60), ("vegetation", 3, 40), ("random-world", 2, 60))


def _synthetic(seed: int = 0) -> tuple[LearningSet, list[dict]]:
    """Urban and vegetation: favorable iff d9 > 0.5, d1 in [0, 1]. Tunnel and the random worlds built from
    its primitives: d1 = 5 and always failure, so only a model that saw either knows what d1 = 5 means."""
    rng = np.random.default_rng(seed)
    X, y, groups, family, sequences = [], [], [], [], []
    g = 0
    for fam, n_seq, per in LAYOUT:
        for _ in range(n_seq):
            x = rng.uniform(0.0, 1.0, (per, 20))
            if fam in ("tunnel", "random-world"):
                x[:, I1] = 5.0
                lab = np.full(per, -1)
            else:
                lab = np.where(x[:, I9] > 0.5, 1, -1)
            X.append(x)
            y.append(lab)
            groups.append(np.full(per, g))
            family.append(np.full(per, fam, dtype=object))
            params = "primitives: [tunnel, {family: urban, density: 0.2}]\n" if fam == "random-world" else ""
            sequences.append({"family": fam, "params": params})
            g += 1
    n = sum(len(v) for v in y)
    ls = LearningSet(
        name="synthetic",
        path="",
        X=np.vstack(X),
        y=np.concatenate(y).astype(np.int64),
        columns=DESCRIPTOR_NAMES,
        groups=np.concatenate(groups),
        sequence_names=np.array([f"s{i}" for i in range(g)], dtype=object),
        family=np.concatenate(family),
        split=np.array(["train"] * n, dtype=object),
        spec_hash="0" * 64,
        config_yaml="",
    )
    return ls, sequences


@pytest.fixture(scope="module")
def data():
    return _synthetic()


def test_primitive_families_reads_lists_mappings_and_yaml():
    assert primitive_families("primitives: [tunnel, {family: urban}]") == {"tunnel", "urban"}
    assert primitive_families({"families": {"roadside": 0.3, "poles": 0.7}}) == {"roadside", "poles"}
    assert primitive_families({"families": "tunnel", "primitives": ["urban"]}) == {"tunnel", "urban"}
    assert primitive_families({"spacing": 2.0}) == set()
    assert primitive_families("not: [valid") == set()


def test_a_sequence_contains_its_family_and_its_primitives(data):
    ls, sequences = data
    fams = sequence_families(ls, sequences)
    assert fams[0] == {"tunnel"} and fams[2] == {"urban"}
    assert fams[8] == fams[9] == {"random-world", "tunnel", "urban"}


@pytest.mark.slow
def test_random_worlds_of_the_family_go_out_of_training_with_it(data):
    ls, sequences = data
    lo = leave_one_family_out(ls, methods=("forest",), train_sequences=sequences)
    frames = {fam: n * per for fam, n, per in LAYOUT}
    t = lo.score("tunnel", "forest")
    # without tunnel: neither its 2 sequences nor the 2 random worlds built from it
    assert t.removed_sequences == 4 and t.train_frames == len(ls) - frames["tunnel"] - frames["random-world"]
    u = lo.score("urban", "forest")  # the random worlds name urban too
    assert u.removed_sequences == 5 and u.train_frames == len(ls) - frames["urban"] - frames["random-world"]
    v = lo.score("vegetation", "forest")
    assert v.removed_sequences == 3 and v.train_frames == len(ls) - frames["vegetation"]
    w = lo.score("random-world", "forest")
    assert w.removed_sequences == 2 and w.test_frames == frames["random-world"]
    # never having seen d1 = 5 labeled failure, the model reads the tunnel frames by d9 only
    assert t.accuracy < 0.75
    # with the random worlds left in training (no primitives named), it would have known
    plain = [{"family": s["family"], "params": ""} for s in sequences]
    leak = leave_one_family_out(ls, methods=("forest",), train_sequences=plain)
    assert leak.score("tunnel", "forest").accuracy > 0.95


def test_decisions_are_those_of_a_model_fitted_without_the_family(data):
    ls, sequences = data
    lo = leave_one_family_out(ls, methods=("logistic",), train_sequences=sequences)
    keep = ~np.isin(ls.groups, [0, 1, 8, 9])  # tunnel and the random worlds
    est = make_estimator("logistic").fit(ls.X[keep], ls.y[keep])
    where = ls.family == "tunnel"
    np.testing.assert_array_equal(lo.decisions["logistic"][where], est.predict(ls.X[where]))
    # the held-out failure scores are that model's probability of failure (for calibrating a threshold)
    proba = est.predict_proba(ls.X[where])[:, list(est.classes_).index(-1)]
    np.testing.assert_allclose(lo.failure_scores["logistic"][where], proba)
    assert not lo.has_seen  # tested on the training set itself: no in-domain figure


def test_a_gate_puts_every_learner_behind_the_rule_and_leaves_the_rules_alone(data):
    ls, sequences = data
    gate = {"column": "d2", "k": 0.9}
    lo = leave_one_family_out(ls, methods=("logistic", "rules"), train_sequences=sequences, gate=gate)
    plain = leave_one_family_out(ls, methods=("rules",), train_sequences=sequences)
    keep = ~np.isin(ls.groups, [0, 1, 8, 9])  # without tunnel and the random worlds built from it
    est = gated(make_estimator("logistic"), gate, DESCRIPTOR_NAMES).fit(ls.X[keep], ls.y[keep])
    where = ls.family == "tunnel"
    np.testing.assert_array_equal(lo.decisions["logistic"][where], est.predict(ls.X[where]))
    # the rule decides failure above k whatever the learner says, and the learner reads the 19 others
    ruled = ls.X[:, DESCRIPTOR_NAMES.index("d2")] > 0.9
    assert ruled.sum() > 20 and np.all(lo.decisions["logistic"][ruled] == -1)
    assert est.estimator_.n_features_in_ == 19
    np.testing.assert_array_equal(lo.decisions["rules"], plain.decisions["rules"])
    assert "d2 > 0.9" in title(lo)
    header, rows = table_rows(lo)  # lofo.csv says which methods ran behind the rule
    gate = header.index("gate")
    assert {r[1]: r[gate] for r in rows} == {"logistic": "d2 > 0.9", "rules": ""}
    assert {r[gate] for r in table_rows(plain)[1]} == {""}


RECIPE = {
    "method": "logistic",
    "columns": "d1,d2,d5,d9",
    "vote": {"method": "hgb", "params": {"max_iter": 20}},
    "gate": {"column": "d2", "k": 0.9},
    "threshold": 0.6,
}


def test_a_recipe_runs_as_one_more_method_fitted_as_its_estimator(data):
    from detector.experiments.lofo import RECIPE as NAME
    from detector.experiments.lofo import family_rows
    from detector.learn.predict import recipe_estimator

    ls, sequences = data
    lo = leave_one_family_out(ls, methods=("rules",), train_sequences=sequences, recipe=RECIPE)
    assert lo.methods == ["rules", NAME]
    names = ["d1", "d2", "d5", "d9"]
    idx = [DESCRIPTOR_NAMES.index(c) for c in names]
    keep = ~np.isin(ls.groups, [0, 1, 8, 9])  # without tunnel and the random worlds built from it
    est = recipe_estimator(RECIPE, names).fit(ls.X[keep][:, idx], ls.y[keep])
    where = ls.family == "tunnel"
    p = est.predict_proba(ls.X[where][:, idx])[:, list(est.classes_).index(-1)]
    np.testing.assert_allclose(lo.failure_scores[NAME][where], p)
    # failure at the recipe's threshold on the failure probability, as the shipped model decides
    np.testing.assert_array_equal(lo.decisions[NAME][where], np.where(p >= 0.6, -1, 1))
    header, rows = table_rows(lo)
    assert {r[1]: r[header.index("gate")] for r in rows} == {"rules": "", NAME: "d2 > 0.9"}
    assert family_rows(lo)[0][-1] == "Recipe"
    with pytest.raises(InputError, match="the recipe reads the column 'shape_odom_gap'"):
        leave_one_family_out(
            ls, methods=(), train_sequences=sequences, recipe={**RECIPE, "columns": "d1,shape_odom_gap"}
        )


def test_joined_sets_keep_each_sequence_row_with_its_frames(data):
    from dataclasses import replace

    from detector.experiments.lofo import joined_sequences
    from detector.learn.data import joined

    ls, sequences = data
    a = replace(ls, name="a")
    b = replace(ls.of_split("train"), name="b")
    both = joined([a, b])
    rows = [*sequences, *sequences]  # as joined_sequences gives them for sets read from files
    fams = sequence_families(both, rows)
    assert all(both.family[both.groups == g][0] in fams[g] for g in np.unique(both.groups))
    assert fams[len(sequences) + 8] == {"random-world", "tunnel", "urban"}  # b's random world, moved up
    assert joined_sequences([a, b]) == [{}] * (2 * len(sequences))  # no files: empty rows, right count


def test_a_gate_on_a_column_the_learners_lack_is_one_error(data):
    ls, sequences = data
    with pytest.raises(InputError, match="'shape_odom_gap', which 'logistic' does not read"):
        leave_one_family_out(
            ls, methods=("logistic",), train_sequences=sequences, gate={"column": "shape_odom_gap", "k": 20}
        )


def test_pooled_balanced_accuracy_is_recomputed_from_the_decisions(data, tmp_path):
    ls, sequences = data
    lo = leave_one_family_out(ls, methods=("logistic", "rules"), train_sequences=sequences)
    for m in ("logistic", "rules"):
        d = lo.decisions[m]
        rec = [np.mean(d[ls.y == c] == c) for c in (-1, 1)]
        assert lo.pooled(m)["balanced"] == pytest.approx(np.mean(rec))
        assert lo.pooled(m)["accuracy"] == pytest.approx(np.mean(d == ls.y))
        for fam, *_ in LAYOUT:
            w = ls.family == fam
            assert lo.score(fam, m).balanced == pytest.approx(balanced_accuracy(ls.y[w], d[w]))
    # tunnel and the random worlds are all failure: the rules (all-failure here? whatever they decide)
    # score balanced = plain accuracy there, since one label is present
    s = lo.score("tunnel", "logistic")
    assert s.balanced == pytest.approx(s.accuracy) and np.isnan(s.auc)
    csv_path, md_path = write_lofo(lo, tmp_path)
    rows = list(csv.DictReader(open(csv_path)))
    assert len(rows) == 4 * 2 + 2
    pooled = {r["method"]: r for r in rows if r["family"] == "pooled"}
    assert float(pooled["logistic"]["held-out balanced (%)"]) == pytest.approx(
        100 * lo.pooled("logistic")["balanced"], abs=1e-3
    )
    assert "pooled balanced accuracy" in md_path.read_text()


def test_a_constant_answer_scores_half_in_balanced_accuracy():
    y = np.array([-1] * 90 + [1] * 10)
    assert balanced_accuracy(y, np.full(100, -1)) == 0.5
    assert np.mean(np.full(100, -1) == y) == 0.9


@pytest.mark.slow
def test_seen_scores_with_a_separate_test_set(data):
    ls, sequences = data
    test, _ = _synthetic(seed=1)
    lo = leave_one_family_out(ls, test, methods=("forest",), train_sequences=sequences)
    assert lo.has_seen
    s = lo.score("tunnel", "forest")
    assert s.seen_accuracy > 0.95 > 0.75 > s.accuracy  # seen: it knows d1 = 5; held out: it does not


def test_evaluate_lofo_command_writes_the_table(tiny_dataset, tmp_path, capsys):
    out = tmp_path / "lofo"
    code = main(
        [
            "evaluate",
            "--train",
            f"{tiny_dataset}:train",
            "--test",
            f"{tiny_dataset}:test",
            "--lofo",
            "--methods",
            "logistic,rules",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert code == 0
    rows = list(csv.DictReader(open(out / "lofo.csv")))
    fams = {r["family"] for r in rows} - {"pooled"}
    assert fams == {"tunnel", "urban", "parallel-walls", "converging-roadsides"}
    for r in rows:
        if r["family"] != "pooled":
            assert int(r["train frames"]) == 36 and int(r["sequences removed"]) == 1  # 3 x 12 frames kept
            assert r["seen correct (%)"] != ""
    assert "pooled balanced accuracy" in capsys.readouterr().out


def test_evaluate_without_test_or_lofo_is_one_line(tiny_dataset, tmp_path, capsys):
    code = main(["evaluate", "--train", str(tiny_dataset), "--out", str(tmp_path / "x"), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--lofo" in err[0]


@pytest.mark.parametrize(
    "extra, named",
    [
        (["--lofo", "--gate", "d5"], "COLUMN:K"),
        (["--lofo", "--gate", "d5:many"], "COLUMN:K"),
        (["--lofo", "--gate", "nope:20"], "'nope'"),
        (["--test", "T", "--gate", "d5:20"], "--lofo only"),
        (["--test", "T", "--recipe"], "--recipe works with --lofo only"),
    ],
)
def test_a_bad_gate_is_one_line(tiny_dataset, tmp_path, capsys, extra, named):
    extra = [f"{tiny_dataset}:test" if a == "T" else a for a in extra]
    argv = ["evaluate", "--train", f"{tiny_dataset}:train", *extra, "--methods", "logistic"]
    code = main([*argv, "--out", str(tmp_path / "x"), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0]
