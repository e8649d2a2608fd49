"""``slamfd quickstart`` end to end at a reduced size: the report folder, its self-contained HTML page and
markdown twin, Table II against accuracies recomputed here, the example frames, the reuse of the dataset
on a second run, and the one-line errors of bad options."""

from __future__ import annotations

import base64
import csv
import re

import numpy as np
import pytest

from detector.experiments.quickstart import KINDS, LABEL_RULE, NAMES, quickstart, quickstart_spec
from detector.experiments.report import inline_html
from detector.learn.methods import METHODS, TITLES
from simulator.factory import stored_signals
from slamfd.cli import main
from slamfd.core.dataset import open_dataset
from slamfd.core.labelrule import LabelRule

SCALE = 0.05  # 2 frames in each of the 60 environments


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("quickstart") / "report"
    messages = []
    result = quickstart(out, scale=SCALE, workers=1, progress=False, log=messages.append)
    return result, messages


def _stored_labels_and_splits(path):
    """Labels and split of every frame, read from the dataset file (not from the learning set)."""
    with open_dataset(path) as ds:
        labels = np.asarray(ds.frames["label"], dtype=int)
        split = np.array([str(s) for s in ds.split_of_frames()])
        seq = np.asarray(ds.frames["sequence"])
    return labels, split, seq


@pytest.mark.slow
def test_the_dataset_covers_every_family_and_is_split_by_environment(run):
    result, messages = run
    spec = quickstart_spec()
    labels, split, seq = _stored_labels_and_splits(result.dataset)
    assert len(labels) == sum(max(1, round(s["frames"] * SCALE)) for s in spec["sequences"])
    assert set(result.learning_set.family) == {family for family, _name, _p in KINDS}
    train_envs, test_envs = set(seq[split == "train"]), set(seq[split == "test"])
    assert train_envs and test_envs and not train_envs & test_envs
    assert {"train", "test"} == set(split)
    assert any("[3/5]" in m for m in messages)  # progress went to the log, by stage
    with open_dataset(result.dataset) as ds:  # the labels read the geometry signals: no backend was run
        assert stored_signals(ds) == () and ds.attrs["label_rule"] == LabelRule(**LABEL_RULE).to_yaml()


@pytest.mark.slow
def test_report_html_is_self_contained_and_embeds_every_figure(run):
    result, _ = run
    out = result.out
    page = result.report_html.read_text(encoding="utf-8")
    assert result.report_html == out / "report.html"
    assert 'src="http' not in page and "<script" not in page and "<link" not in page
    srcs = re.findall(r'<img[^>]*\ssrc="([^"]*)"', page)
    assert len(srcs) == page.count("<img")
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    pngs = sorted(out.rglob("*.png"))
    # confusion matrices, ROC, per-family figure and one example frame per family
    assert len(pngs) == 3 + len({f for f, _n, _p in KINDS})
    embedded = {s.split(",", 1)[1] for s in srcs}
    for png in pngs:
        assert base64.b64encode(png.read_bytes()).decode() in embedded, png.name
    for title in ("Table I:", "Table II:", "Table III:", "per scene family", "Example frames"):
        assert title in page
    for m in METHODS:
        assert TITLES[m] in page
    # what was done and where to go next
    assert f"{len(result.learning_set)} frames" in page and "split by environment" in page
    for command in ("slamfd experiment 1", "slamfd train", "slamfd predict"):
        assert command in page


@pytest.mark.slow
def test_report_md_has_the_same_tables(run):
    result, _ = run
    md = result.report_md.read_text(encoding="utf-8")
    for stem in ("table1", "table2", "per_family"):
        table = (result.out / f"{stem}.md").read_text().strip()
        assert table in md, stem
    assert "Table III:" in md
    with open(result.out / "table3.csv") as fh:
        rows = list(csv.reader(fh))[1:]
    assert len(rows) == len(METHODS)
    for test, method, *cells in rows:
        line = f"| {test} | {TITLES[method]} | " + " | ".join(f"{float(c):.2f}" for c in cells) + " |"
        assert line in md
        assert sum(float(c) for c in cells) == pytest.approx(100.0, abs=1e-3)
    # the figures are linked relative to the report's folder, and exist
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md):
        assert (result.out / link).is_file(), link


@pytest.mark.slow
def test_table2_equals_accuracies_recomputed_from_the_decisions(run):
    result, _ = run
    ev = result.evaluation
    labels, split, _seq = _stored_labels_and_splits(result.dataset)
    y_test = labels[split == "test"]
    with open(result.out / "table2.csv") as fh:
        header, *rows = list(csv.reader(fh))
    assert len(rows) == 1 and rows[0][0] == result.test
    assert header[1:] == [TITLES[m] for m in METHODS]
    page = result.report_html.read_text(encoding="utf-8")
    table2_html = page.split("<h3>Table II:", 1)[1].split("</table>", 1)[0]
    row_html = re.search(r"<tr><td>" + re.escape(result.test) + r"</td>(.*?)</tr>", table2_html).group(1)
    html_cells = re.findall(r'<td class="num">([^<]*)</td>', row_html)
    rates = []
    for j, m in enumerate(METHODS):
        outcome = ev.outcomes[(m, result.test)]
        assert np.array_equal(outcome.y, y_test)  # the test frames, in dataset order
        decision = np.asarray(outcome.decision)
        assert set(np.unique(decision)) <= {-1, 1} and len(decision) == len(y_test)
        rate = 100.0 * float(np.sum(decision == y_test)) / len(y_test)
        rates.append(rate)
        assert float(rows[0][1 + j]) == pytest.approx(rate, abs=1e-4), m
        assert html_cells[j] == f"{rate:.2f}", m
    assert len(set(rates)) > 1 or len(y_test) < 10  # not one number copied into every column


@pytest.mark.slow
def test_examples_show_one_test_frame_per_family_with_its_decisions(run):
    result, _ = run
    ev = result.evaluation
    labels, split, _seq = _stored_labels_and_splits(result.dataset)
    test_rows = np.flatnonzero(split == "test")
    best = ev.best_learner()
    assert [e.family for e in result.examples] == list(dict.fromkeys(result.learning_set.family[test_rows]))
    page = result.report_html.read_text(encoding="utf-8")
    for e in result.examples:
        assert split[e.frame] == "test" and result.learning_set.family[e.frame] == e.family
        assert e.label == labels[e.frame]
        pos = int(np.flatnonzero(test_rows == e.frame)[0])
        for m in (best, "rules"):
            assert e.decisions[m] == ev.outcome(m, result.test).decision[pos]
        assert e.matches_stored  # the re-simulated frame is the stored one
        assert e.path.is_file() and e.path.parent == result.out / "examples"
        assert f"labeled **{NAMES[e.label]}**" in e.caption and f"`{e.sequence}`" in e.caption
        assert inline_html(e.caption) in page


@pytest.mark.slow
def test_a_second_run_reuses_the_dataset_and_rewrites_the_report(run, capsys, monkeypatch):
    result, _ = run
    # the leave-one-family-out fits (half of a run) are the first run's: the same frames and seed give the
    # same table, and the first run's tests check it; this run checks the reuse and the rewritten report
    import detector.experiments.lofo as lofo

    monkeypatch.setattr(lofo, "leave_one_family_out", lambda *a, **k: result.lofo)
    data_mtime = result.dataset.stat().st_mtime_ns
    (result.out / "report.html").write_text("stale")
    code = main(["quickstart", "--out", str(result.out), "--scale", str(SCALE), "--workers", "1"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    # progress by stage on stderr; where the report is, last, on stdout
    stages = [line for line in captured.err.splitlines() if re.match(r"quickstart: \[\d/5\]", line)]
    assert [s.split()[1] for s in stages] == ["[1/5]", "[2/5]", "[3/5]", "[4/5]", "[5/5]"]
    assert "generating" not in captured.err  # the dataset was there already
    assert captured.out.strip().splitlines()[-1].endswith(str(result.report_html.resolve()))
    assert result.dataset.stat().st_mtime_ns == data_mtime
    page = result.report_html.read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and "Table II:" in page


@pytest.mark.parametrize(
    "args, word",
    [
        (["--scale", "0"], "scale"),
        (["--scale", "nan"], "scale"),
        (["--workers", "0"], "workers"),
    ],
)
def test_bad_options_give_one_line_and_exit_code_2(tmp_path, capsys, args, word):
    out = tmp_path / "never"
    assert main(["quickstart", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("slamfd quickstart: error:") and word in err
    assert not out.exists()


def test_a_seed_out_of_range_is_an_argument_error(tmp_path, capsys):
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as exit_:
        main(["quickstart", "--out", str(out), "--seed", "-1"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        err[-1]
        == "slamfd quickstart: error: argument --seed: must be an integer from 0 to 2**63 - 1, but was -1"
    )
    assert not out.exists()


def test_an_out_that_is_a_file_is_refused(tmp_path, capsys):
    out = tmp_path / "report.txt"
    out.write_text("not a folder")
    assert main(["quickstart", "--out", str(out), "--scale", str(SCALE)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(out) in err and "is a file" in err
    assert out.read_text() == "not a folder"


@pytest.mark.slow
def test_report_sets_in_domain_and_leave_one_family_out_accuracy_side_by_side(run):
    result, _ = run
    md = result.report_md.read_text(encoding="utf-8")
    assert "## In-domain and leave-one-family-out accuracy" in md
    lo = result.lofo
    if lo is None:  # at this scale a family's absence may leave one label: the report says why
        assert result.lofo_error and result.lofo_error in md
        return
    test = result.learning_set.subset(result.test_rows)
    assert set(lo.families) == set(test.family.tolist())
    for m in lo.methods:
        d = lo.decisions[m]
        recalls = [np.mean(d[test.y == c] == c) for c in (-1, 1) if np.any(test.y == c)]
        assert lo.pooled(m)["balanced"] == pytest.approx(np.mean(recalls))
        # the in-domain column is the evaluation's own decisions
        ev_d = result.evaluation.outcome(m, result.test).decision
        np.testing.assert_array_equal(lo.seen_decisions[m], ev_d)
    assert (result.out / "lofo.csv").is_file()


@pytest.mark.slow
def test_a_scale_too_small_for_a_method_is_one_line_naming_a_scale_that_is_enough(tmp_path, capsys):
    from slamfd.cli import main

    assert main(["quickstart", "--scale", "0.01", "--out", str(tmp_path / "qs"), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    last = err.splitlines()[-1]  # after the stages it logged
    assert "Traceback" not in err and last.startswith("slamfd quickstart: error: "), err
    assert "method 'ensemble-mlp' needs at least 50 training frames" in last
    assert last.endswith(
        "(at --scale 0.01 the quickstart trains on 36 frames; --scale 0.05 or more gives every method enough)"
    )
