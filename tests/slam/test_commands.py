"""``slamfd slam-eval`` end to end on a small two-sequence dataset: the files, their counts recounted
independently, the keep rule across the sequence boundary, and bad input."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from slam.displacement import read_tum
from slam.metrics import TABLE4_COLUMNS, TOLERANCES_CM, ape_rmse
from slamfd.cli import main

SPEC = {
    "name": "slam-tiny",
    "seed": 3,
    "sequences": [
        {"scene": "urban", "frames": 14, "split": "test", "name": "urban-0"},
        {"scene": "parallel-walls", "frames": 12, "split": "test", "name": "walls-0"},
    ],
}


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory):
    from simulator.factory import generate

    d = tmp_path_factory.mktemp("slam")
    data = d / "tiny.h5"
    generate(SPEC, data, progress=False)
    out = d / "out"
    args = ["slam-eval", str(data), "--model", "rules", "--out", str(out), "--quiet"]
    code = main([*args, "--baseline", "observability", "--baseline", f"degeneracy@{data}"])
    assert code == 0
    return data, out


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_table4_csv_has_the_contract_columns_and_one_row_per_backend_and_tolerance(evaluated):
    _, out = evaluated
    with open(out / "table4.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == TABLE4_COLUMNS
    rows = _rows(out / "table4.csv")
    assert [(r["backend"], int(r["tolerance_cm"])) for r in rows] == [
        (b, t) for b in ("kiss-icp", "small-gicp") for t in TOLERANCES_CM
    ]


@pytest.mark.slow
def test_counts_match_a_recount_of_the_per_frame_errors(evaluated):
    _, out = evaluated
    frames = _rows(out / "errors.csv")
    assert len(frames) == 26
    for r in _rows(out / "table4.csv"):
        b, tol = r["backend"], int(r["tolerance_cm"])
        err = [float(f[f"{b}_translation"]) for f in frames]
        kept = [f["kept"] == "1" for f in frames]
        valid = [e == e for e in err]  # NaN on the first frame of each sequence
        slam = sum(v and e * 100 > tol for e, v in zip(err, valid, strict=True))
        slam_fd = sum(v and k and e * 100 > tol for e, v, k in zip(err, valid, kept, strict=True))
        assert int(r["slam"]) == slam and int(r["slam_fd"]) == slam_fd
        assert int(r["kept"]) == sum(kept) and int(r["total"]) == 24 == sum(valid)


@pytest.mark.slow
def test_keep_column_is_the_keep_rule_per_sequence(evaluated):
    _, out = evaluated
    frames = _rows(out / "errors.csv")
    d = [int(f["decision"]) for f in frames]
    for k, f in enumerate(frames):
        expected = k not in (0, 14) and d[k] == 1 and d[k - 1] == 1
        assert (f["kept"] == "1") == expected
    assert np.isnan(float(frames[14]["kiss-icp_translation"]))


@pytest.mark.slow
def test_trajectories_summary_and_configs(evaluated):
    from slamfd.core.dataset import open_dataset

    data, out = evaluated
    with open_dataset(data) as ds:
        pose = np.asarray(ds.frames["pose"])
    t, truth = read_tum(out / "truth.tum")
    assert np.allclose(truth[:, :2], pose[:, :2], atol=1e-8)
    s = json.loads((out / "summary.json").read_text())
    for b in ("kiss-icp", "small-gicp"):
        _, gated = read_tum(out / f"{b}-gated.tum")
        assert s["backends"][b]["ape_gated_m"] == pytest.approx(ape_rmse(t, gated, truth), abs=1e-6)
        _, plain = read_tum(out / f"{b}-plain.tum")
        assert np.allclose(plain[[0, 14], :2], pose[[0, 14], :2], atol=1e-8)  # each sequence anchored
    # the reference: the same backend gated on the frames its plain run got wrong by more than 15 cm
    from detector.experiments.slameval import load_frames, make_backends, run_backend

    frames = load_frames(data)
    rows = _rows(out / "errors.csv")
    for b in make_backends(["kiss-icp", "small-gicp"]):
        err = np.array([float(f[f"{b.name}_translation"]) for f in rows])
        oracle, _, used = run_backend(b, frames, gate=np.nan_to_num(err) > 0.15)
        assert s["backends"][b.name]["ape_gated_by_truth_m"] == pytest.approx(
            ape_rmse(t, oracle, truth), abs=1e-6
        )
    cfg = json.loads((out / "config.json").read_text())
    assert [c["backend"] for c in cfg["backends"]] == ["kiss-icp", "small-gicp"]
    assert cfg["backends"][0]["voxel_size"] == 0.5 and cfg["detector"]["method"] == "rules"
    assert (out / "figure3.png").stat().st_size > 0 and (out / "report.md").read_text().count("Table IV") == 2
    baselines = _rows(out / "baselines.csv")
    assert [r["detector"] for r in baselines[:10:9]] == ["observability", f"degeneracy@{data}"]
    assert len(baselines) == 36


@pytest.mark.slow
def test_baseline_counts_follow_their_own_decisions(evaluated):
    from detector.learn.data import load_learning_set
    from detector.physics import DegeneracyClassifier
    from slam.metrics import keep_rule

    data, out = evaluated
    ls = load_learning_set(data, physics=True).select(("degeneracy",))
    decision = DegeneracyClassifier().fit(ls.X, ls.y).predict(ls.X)
    first = np.zeros(len(decision), dtype=bool)
    first[[0, 14]] = True
    keep = keep_rule(decision, first)
    frames = _rows(out / "errors.csv")
    for r in _rows(out / "baselines.csv"):
        if r["detector"] != f"degeneracy@{data}":
            continue
        err = np.array([float(f[f"{r['backend']}_translation"]) for f in frames])
        bad = np.nan_to_num(err, nan=0.0) * 100 > int(r["tolerance_cm"])
        assert int(r["kept"]) == keep.sum() and int(r["slam_fd"]) == (bad & keep).sum()


@pytest.mark.slow
def test_same_input_gives_identical_outputs(evaluated, tmp_path):
    data, out = evaluated
    code = main(
        [
            "slam-eval",
            str(data),
            "--model",
            "rules",
            "--out",
            str(tmp_path),
            "--quiet",
            "--backend",
            "small-gicp",
            "--baseline",
            "none",
        ]
    )
    assert code == 0
    assert (tmp_path / "small-gicp-plain.tum").read_text() == (out / "small-gicp-plain.tum").read_text()
    assert (tmp_path / "small-gicp-gated.tum").read_text() == (out / "small-gicp-gated.tum").read_text()
    ours = [r for r in _rows(out / "table4.csv") if r["backend"] == "small-gicp"]
    assert _rows(tmp_path / "table4.csv") == ours


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["slam-eval", "nope.h5", "--out", "x"], "nope.h5: no such dataset"),
        (["slam-eval", "{data}", "--out", "{tmp}", "--baseline", "degeneracy"], "degeneracy@DATASET"),
        (["slam-eval", "{data}", "--out", "{tmp}", "--model", "nothing.skops"], "nothing.skops"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(evaluated, tmp_path, capsys, args, message):
    data, _ = evaluated
    args = [a.format(data=data, tmp=tmp_path) for a in args]
    assert main(args) == 2
    # one error line (a warning line may come first: a model trained with another scikit-learn is loaded)
    err = [x for x in capsys.readouterr().err.strip().splitlines() if not x.startswith("slamfd: warning:")]
    assert len(err) == 1 and message in err[0] and err[0].startswith("slamfd slam-eval: error:")


def test_unknown_backend_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["slam-eval", "x.h5", "--out", "y", "--backend", "pml"])
    assert exc.value.code == 2 and "invalid choice: 'pml'" in capsys.readouterr().err


@pytest.mark.slow
def test_by_family_counts_match_a_recount(evaluated):
    _, out = evaluated
    frames = _rows(out / "errors.csv")
    rows = _rows(out / "by_family.csv")
    assert [(r["backend"], r["family"]) for r in rows] == [
        (b, f) for b in ("kiss-icp", "small-gicp") for f in ("urban", "parallel-walls")
    ]
    for r in rows:
        mine = [f for f in frames if f["family"] == r["family"]]
        bad = [f for f in mine if float(f[f"{r['backend']}_translation"] or "nan") > 0.15]
        assert int(r["frames"]) == len(mine) == (14 if r["family"] == "urban" else 12)
        assert int(r["flagged"]) == sum(f["decision"] == "-1" for f in mine)
        assert int(r["kept"]) == sum(f["kept"] == "1" for f in mine)
        assert int(r["aberrant_15cm"]) == len(bad)
        assert int(r["aberrant_kept_15cm"]) == sum(f["kept"] == "1" for f in bad)


@pytest.mark.slow
def test_backend_settings_file_reaches_the_run_and_config_json(evaluated, tmp_path):
    data, _ = evaluated
    cfg = tmp_path / "backends.yaml"
    cfg.write_text("kiss-icp: {restart_after: 30.0, voxel_size: 1.0}\n")
    out = tmp_path / "out"
    args = ["slam-eval", str(data), "--model", "rules", "--out", str(out), "--quiet", "--baseline", "none"]
    assert main([*args, "--backend", "kiss-icp", "--config", str(cfg)]) == 0
    written = json.loads((out / "config.json").read_text())["backends"]
    assert [(c["backend"], c["voxel_size"], c["restart_after"]) for c in written] == [("kiss-icp", 1.0, 30.0)]


def test_one_clock_holds_a_time_that_steps_back_and_keeps_every_other():
    from detector.experiments.slameval import _one_clock
    from realdata.rosbag import MIN_STEP

    # a real log's clock steps back at frame 3 (Intel's does at its frame 295); then a second sequence
    t = np.array([0.0, 0.1, 0.2, 0.15, 0.3, 0.0, 0.1])
    first = np.array([True, False, False, False, False, True, False])
    out = _one_clock(t, first)
    want = [0.0, 0.1, 0.2, 0.2 + MIN_STEP, 0.3, 0.4, 0.5]  # the next sequence one median period later
    np.testing.assert_allclose(out, want, rtol=0, atol=1e-12)
    assert np.all(np.diff(out) > 0)
    kept = np.array([0.0, 0.1, 0.25, 0.3])
    assert _one_clock(kept, np.r_[True, False, False, False]).tolist() == kept.tolist()  # bit for bit


@pytest.mark.slow
def test_a_run_into_an_earlier_runs_folder_leaves_no_trajectory_of_another_backend(evaluated, tmp_path):
    import shutil

    data, out = evaluated
    again = tmp_path / "again"
    shutil.copytree(out, again)  # both backends' files, then a run of one
    args = ["slam-eval", str(data), "--model", "rules", "--out", str(again), "--quiet", "--baseline", "none"]
    assert main([*args, "--backend", "small-gicp"]) == 0
    assert sorted(p.name for p in again.glob("*.tum")) == sorted(
        ["truth.tum", "odometry.tum", *(f"small-gicp{s}" for s in ("-plain.tum", "-gated.tum"))]
        + [p.name for p in out.glob("small-gicp-*direction.tum")]
    )
