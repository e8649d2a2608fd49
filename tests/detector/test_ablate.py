"""``slamfd ablate``: the ablation finds the one informative group, counts families right, and refuses bad
sets files with a message that names the file and the set."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from detector.descriptors import DESCRIPTOR_NAMES
from detector.experiments.ablate import GROUPS, ablate, descriptor_sets, load_sets_file, write_ablation
from detector.learn.data import LearningSet
from slamfd.cli import main as cli_main
from slamfd.core.errors import InputError, SpecError

METHODS = ("logistic", "forest")
INFORMATIVE = GROUPS["circle-arc"]  # d9, d10: the only columns that carry the label
FAMILIES = ("tunnel", "urban", "vegetation")


def _set(n_seq: int, per_seq: int, split: str, seed: int) -> LearningSet:
    """Uniform random descriptors; the label is +1 when d9 + d10 > 1 (balanced), -1 otherwise."""
    rng = np.random.default_rng(seed)
    n = n_seq * per_seq
    X = rng.uniform(0.0, 1.0, (n, 20))
    i9, i10 = DESCRIPTOR_NAMES.index("d9"), DESCRIPTOR_NAMES.index("d10")
    y = np.where(X[:, i9] + X[:, i10] > 1.0, 1, -1).astype(np.int64)
    groups = np.repeat(np.arange(n_seq), per_seq)
    family = np.array([FAMILIES[g % len(FAMILIES)] for g in groups], dtype=object)
    # unequal family sizes, so a count taken from the wrong family or split shows
    keep = ~((family == "vegetation") & (np.arange(n) % per_seq >= per_seq // 2))
    return LearningSet(
        name=f"synthetic {split}",
        path=f"synthetic-{split}.h5",
        X=X[keep],
        y=y[keep],
        columns=DESCRIPTOR_NAMES,
        groups=groups[keep],
        sequence_names=np.array([f"s{i}" for i in range(n_seq)], dtype=object),
        family=family[keep],
        split=np.array([split] * int(keep.sum()), dtype=object),
        spec_hash="0" * 64,
        config_yaml="",
    )


@pytest.fixture(scope="module")
def data():
    return _set(6, 90, "train", 1), _set(6, 60, "test", 2)


@pytest.fixture(scope="module")
def result(data):
    train, test = data
    return ablate(train, test, METHODS, user_sets={"geometry": ("d1", "d2")}, repeats=3, jobs=1)


@pytest.mark.slow
def test_removing_the_informative_group_drops_to_chance_and_alone_it_suffices(result, data):
    _, test = data
    assert 0.4 < float(np.mean(test.y == 1)) < 0.6  # balanced: chance is about 0.5
    for m in METHODS:
        assert result.result("all", m).accuracy > 0.9
        assert 0.4 <= result.result("without circle-arc", m).accuracy <= 0.6, m
        assert result.result("only circle-arc", m).accuracy > 0.9, m
        # a disjoint group carries nothing: removing it costs (almost) nothing
        base = result.result("all", m).accuracy
        assert result.result("without parallelism", m).accuracy >= base - 0.05, m
        assert 0.4 <= result.result("only parallelism", m).accuracy <= 0.6, m
        assert 0.4 <= result.result("geometry", m).accuracy <= 0.6, m
    effects = result.group_effects()
    assert effects[0]["group"] == "circle-arc"
    assert effects[0]["columns"] == INFORMATIVE
    assert effects[0]["mean_drop"] > 30.0


@pytest.mark.slow
def test_sets_cover_every_group_both_ways(result):
    names = [s.name for s in result.sets]
    assert names[0] == "all" and names[-1] == "geometry"
    for g, cols in GROUPS.items():
        without = next(s for s in result.sets if s.name == f"without {g}")
        only = next(s for s in result.sets if s.name == f"only {g}")
        assert set(without.columns) == set(DESCRIPTOR_NAMES) - set(cols)
        assert set(only.columns) == set(cols)
    with pytest.raises(InputError, match="built-in"):
        descriptor_sets(user={"all": ("d1",)})


@pytest.mark.slow
def test_permutation_importance_ranks_the_informative_columns_first(result):
    for m in METHODS:
        imp = result.importance(m)
        assert set(imp) == set(DESCRIPTOR_NAMES)
        informative = min(imp[c].mean for c in INFORMATIVE)
        others = max(imp[c].mean for c in DESCRIPTOR_NAMES if c not in INFORMATIVE)
        assert informative > 0.1 and informative > others + 0.05, m


@pytest.mark.slow
def test_leave_one_family_out_counts_frames_independently(result, data):
    train, test = data
    assert {f.family for f in result.families} == set(FAMILIES)
    assert len(result.families) == len(FAMILIES) * len(METHODS)
    for f in result.families:
        assert f.test_frames == int(np.sum(test.family == f.family))
        assert f.removed == int(np.sum(train.family == f.family))
        assert f.train_frames == len(train) - f.removed
        y = test.y[test.family == f.family]
        assert f.failure_share == pytest.approx(float(np.mean(y == -1)))
        # the label rule is the same in every family: leaving one out still generalizes
        assert f.accuracy > 0.85


@pytest.mark.slow
def test_written_csv_equals_the_results(result, tmp_path):
    written = write_ablation(result, tmp_path)
    for name in ("ablation.md", "correct_rate.png", "importance.png", "family.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert all(p.exists() for p in written["tables"])

    def rows(stem):
        with open(tmp_path / f"{stem}.csv", newline="") as fh:
            return list(csv.DictReader(fh))

    rate, auc = rows("correct_rate"), rows("roc_auc")
    assert [r["set"] for r in rate] == [s.name for s in result.sets]
    for r_rate, r_auc in zip(rate, auc, strict=True):
        for m in METHODS:
            res = result.result(r_rate["set"], m)
            assert float(r_rate[m]) == 100.0 * res.accuracy
            assert float(r_auc[m]) == res.auc
    for r in rows("family"):
        for m in METHODS:
            f = next(f for f in result.families if f.family == r["family"] and f.method == m)
            assert int(r["test frames"]) == f.test_frames
            assert float(r[f"{m} held out (%)"]) == 100.0 * f.accuracy
            assert float(r[f"{m} seen (%)"]) == 100.0 * f.seen_accuracy
    imp = {r["column"]: r for r in rows("importance")}
    for m in METHODS:
        for c, i in result.importance(m).items():
            assert float(imp[c][f"{m} mean (pp)"]) == 100.0 * i.mean
            assert float(imp[c][f"{m} std (pp)"]) == 100.0 * i.std
    report = (tmp_path / "ablation.md").read_text()
    assert "without circle-arc" in report and "Leave-one-family-out" in report


@pytest.mark.slow
def test_jobs_do_not_change_the_numbers(data):
    train, test = data
    small = train.subset(np.arange(0, len(train), 3))
    a = ablate(small, test, ("logistic",), repeats=2, family=False, jobs=1)
    b = ablate(small, test, ("logistic",), repeats=2, family=False, jobs=2)
    assert {k: r.accuracy for k, r in a.results.items()} == {k: r.accuracy for k, r in b.results.items()}
    assert [(i.column, i.mean) for i in a.importances] == [(i.column, i.mean) for i in b.importances]
    assert a.families == []


BAD_SETS = [
    ("unknown-column", "geometry: [d1, d2]\nwide: [d3, d21]\n", ["'wide'", "'d21'"]),
    ("empty-list", "geometry: [d1, d2]\nnothing: []\n", ["'nothing'", "non-empty list"]),
    ("not-a-list", "single: d1\n", ["'single'", "non-empty list"]),
    ("not-a-mapping", "- [d1, d2]\n- [d3]\n", ["mapping"]),
    ("repeated", "twice: [d1, d1]\n", ["'twice'", "'d1'", "twice"]),
]


@pytest.mark.parametrize(("stem", "text", "needles"), BAD_SETS, ids=[b[0] for b in BAD_SETS])
def test_malformed_sets_file_names_the_file_and_the_set(tmp_path, stem, text, needles):
    path = tmp_path / f"{stem}.yaml"
    path.write_text(text)
    with pytest.raises((InputError, SpecError)) as info:
        load_sets_file(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: ")
    for needle in needles:
        assert needle in msg


def test_good_sets_file_keeps_names_and_order(tmp_path):
    path = tmp_path / "sets.yaml"
    path.write_text("geometry: [d2, d1]\ncounts_only: [d3, d4]\n")
    assert load_sets_file(path) == {"geometry": ("d2", "d1"), "counts_only": ("d3", "d4")}


def test_cli_rejects_a_bad_sets_file_before_loading_data(tmp_path, capsys):
    path = tmp_path / "sets.yaml"
    path.write_text("wide: [d3, d99]\n")
    missing = str(tmp_path / "no-such-dataset.h5")
    code = cli_main(
        ["ablate", "--train", missing, "--test", missing, "--out", str(tmp_path / "out"), "--sets", str(path)]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert str(path) in err and "'wide'" in err and "'d99'" in err
    assert not (tmp_path / "out").exists()


def test_cli_rejects_an_unknown_method(tmp_path, capsys):
    missing = str(tmp_path / "no-such-dataset.h5")
    code = cli_main(
        ["ablate", "--train", missing, "--test", missing, "--out", str(tmp_path), "--methods", "svm"]
    )
    assert code == 2
    assert "'svm'" in capsys.readouterr().err
