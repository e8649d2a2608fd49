"""``slamfd slam-eval --modes/--ceiling``: the two-mode SLAM detectors' ROC AUC beside Table IV."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from detector.slamdetect import (
    ModeDetector,
    kept_shares,
    load_modes,
    mode_matrix,
    read_ceiling,
    roc_auc,
    save_modes,
)
from slamfd.cli import main
from slamfd.core.errors import InputError

from .test_commands import SPEC

CEILING = """| seed | backend | aberrant % | pair AUC | LOO AUC | APE | own | other |
|---|---|---|---|---|---|---|---|
| 0 | kiss-icp | 20.0 / 21.0 | 0.612 [0.600, 0.630] | 0.655 | 1.0 | 2.0 | 3.0 |
| 0 | small-gicp | 30.0 / 31.0 | 0.580 [0.570, 0.590] | 0.601 | 1.0 | 2.0 | 3.0 |
"""


def _fitted(mode, backend, seed):
    """A detector fitted on random columns of the mode's width (9 scan columns, 6 backend ones)."""
    rng = np.random.default_rng(seed)
    F = 60
    X = mode_matrix(
        mode, rng.normal(size=(F, 9)), rng.uniform(0.1, 1, size=(F, 6)), np.r_[True, [False] * 59]
    )
    det = ModeDetector(mode, backend).fit(X, (X[:, 3] > 0).astype(int))
    det.threshold = 0.5
    return det


@pytest.mark.slow
def test_slam_eval_reports_each_mode_against_each_backend(tmp_path):
    from simulator.factory import generate

    data = tmp_path / "tiny.h5"
    generate(SPEC, data, progress=False)
    dets = [_fitted(m, b, i) for i, (m, b) in enumerate([(m, b) for m in ("scan", "backend")
                                                         for b in ("kiss-icp", "small-gicp")])]  # fmt: skip
    save_modes(tmp_path / "modes.pkl", dets, {"calibrated_on": "nothing (a test)"})
    (tmp_path / "ceiling.md").write_text(CEILING)
    out = tmp_path / "out"
    args = ["slam-eval", str(data), "--model", "rules", "--out", str(out), "--quiet", "--baseline", "none"]
    args += ["--backend", "small-gicp", "--modes", str(tmp_path / "modes.pkl")]
    assert main([*args, "--ceiling", str(tmp_path / "ceiling.md")]) == 0
    with open(out / "modes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    # one row a detector of a backend that ran (kiss-icp's detectors have no run to score)
    assert [(r["backend"], r["mode"]) for r in rows] == [("small-gicp", "scan"), ("small-gicp", "backend")]
    # recount one row from the run's own errors and diagnostics
    from detector.experiments.slameval import load_frames, make_backends, run_backend
    from detector.slamdetect import scan_columns
    from slam.displacement import displacement_errors

    frames = load_frames(data)
    (b,) = make_backends(["small-gicp"])
    diag = []
    plain, _, _ = run_backend(b, frames, diagnostics=diag)
    err = displacement_errors(plain, frames.pose, frames.first)
    det = dets[3]  # small-gicp, backend mode
    score = det.score(mode_matrix("backend", scan_columns(frames)[0], diag[0], frames.first))
    row = rows[1]
    auc = roc_auc(score, err)
    assert (row["roc_auc"] == "nan") if auc != auc else float(row["roc_auc"]) == pytest.approx(auc, abs=1e-5)
    ab, good = kept_shares(score, 0.5, err, frames.first)
    assert (
        row["good_kept_share"] == "nan"
        if good != good
        else float(row["good_kept_share"]) == pytest.approx(good)
    )
    report = (out / "report.md").read_text()
    assert "SLAM detector modes" in report
    assert "seed 0: another run's error | 0.61 |" in report and "aberrant share | 0.66 |" in report


def test_mode_file_and_ceiling_round_trip_and_refusals(tmp_path):
    det = _fitted("scan", "kiss-icp", 0)
    save_modes(tmp_path / "m.pkl", [det], {"trained_on": "x"})
    (back,), about = load_modes(tmp_path / "m.pkl")
    X = mode_matrix("scan", np.ones((5, 9)), None, np.r_[True, [False] * 4])
    np.testing.assert_array_equal(back.score(X), det.score(X))
    assert about == {"trained_on": "x"} and back.threshold == 0.5
    (tmp_path / "bad.pkl").write_bytes(b"not a pickle")
    with pytest.raises(InputError, match="not a mode-detector file"):
        load_modes(tmp_path / "bad.pkl")
    with pytest.raises(InputError, match="no such mode-detector file"):
        load_modes(tmp_path / "none.pkl")
    (tmp_path / "c.md").write_text(CEILING)
    assert read_ceiling(tmp_path / "c.md") == {
        "kiss-icp": [(0, 0.612, 0.655)],
        "small-gicp": [(0, 0.58, 0.601)],
    }
    (tmp_path / "e.md").write_text("nothing\n")
    with pytest.raises(InputError, match="no ceiling rows"):
        read_ceiling(tmp_path / "e.md")
