"""``slamfd slam-eval``'s direction-gated run: its trajectory is the plain run fused per direction with the
odometry (recomputed here from the written files), its APE is evo's on that trajectory, and ``--direction
off`` leaves it out."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from slam.displacement import read_tum
from slam.metrics import ape_rmse
from slamfd.cli import main

SPEC = {
    "name": "slam-dir",
    "seed": 5,
    "sequences": [
        {"scene": "corridor", "frames": 10, "split": "test", "name": "corridor-0"},
        {"scene": "urban", "frames": 8, "split": "test", "name": "urban-0"},
    ],
}


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    from simulator.factory import generate

    d = tmp_path_factory.mktemp("slamdir")
    path = d / "dir.h5"
    generate(SPEC, path, progress=False)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("rule", ["threshold", "weighted"])
def test_direction_run_is_the_plain_run_fused_with_the_odometry(data, tmp_path, rule):
    from detector.experiments.slameval import load_frames
    from slam.directional import DirectionConfig, fuse_trajectory, scan_information

    out = tmp_path / "out"
    args = ["slam-eval", str(data), "--model", "rules", "--out", str(out), "--quiet", "--baseline", "none"]
    assert main([*args, "--backend", "small-gicp", "--direction", rule, "--direction-ratio", "30"]) == 0
    frames = load_frames(data)
    cfg = DirectionConfig(rule=rule, ratio=30.0)
    infos = np.stack([scan_information(xy, cfg) for xy in frames.scans])
    t, plain = read_tum(out / "small-gicp-plain.tum")
    expected, _ = fuse_trajectory(plain, frames.odom, frames.first, infos, cfg)
    _, fused = read_tum(out / "small-gicp-direction.tum")
    np.testing.assert_allclose(fused[:, :2], expected[:, :2], atol=1e-6)
    s = json.loads((out / "summary.json").read_text())
    b = s["backends"]["small-gicp"]
    _, truth = read_tum(out / "truth.tum")
    assert b["ape_direction_m"] == pytest.approx(ape_rmse(t, fused, truth), abs=1e-6)
    assert 0.0 <= b["direction_scan_directions_mean"] <= 3.0
    config = json.loads((out / "config.json").read_text())
    assert config["direction_gate"]["rule"] == rule and config["direction_gate"]["ratio"] == 30.0
    with open(out / "errors.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert "small-gicp_direction_translation" in rows[0]
    # the flagged frames only (the detector's decisions), and the truth's aberrant frames as the reference
    flagged = np.array([int(r["decision"]) == -1 for r in rows])
    expected, _ = fuse_trajectory(plain, frames.odom, frames.first, infos, cfg, where=flagged)
    _, gated = read_tum(out / "small-gicp-gated-direction.tum")
    np.testing.assert_allclose(gated[:, :2], expected[:, :2], atol=1e-6)
    assert b["ape_gated_direction_m"] == pytest.approx(ape_rmse(t, gated, truth), abs=1e-6)
    aberrant = np.array([float(r["small-gicp_translation"]) > 0.15 for r in rows])  # NaN compares False
    oracle, _ = fuse_trajectory(plain, frames.odom, frames.first, infos, cfg, where=aberrant)
    assert b["ape_gated_direction_by_truth_m"] == pytest.approx(ape_rmse(t, oracle, truth), abs=1e-4)
    assert "gated by direction" in (out / "report.md").read_text()


@pytest.mark.slow
def test_direction_off_writes_no_direction_run(data, tmp_path):
    out = tmp_path / "off"
    args = ["slam-eval", str(data), "--model", "rules", "--out", str(out), "--quiet", "--baseline", "none"]
    assert main([*args, "--backend", "kiss-icp", "--direction", "off"]) == 0
    assert not (out / "kiss-icp-direction.tum").exists()
    s = json.loads((out / "summary.json").read_text())
    assert s["backends"]["kiss-icp"]["ape_direction_m"] != s["backends"]["kiss-icp"]["ape_direction_m"]  # NaN
    assert json.loads((out / "config.json").read_text())["direction_gate"] is None


def test_a_bad_direction_setting_is_one_line(tmp_path):
    from detector.experiments.slameval import direction_config
    from slamfd.core.errors import InputError

    with pytest.raises(InputError, match="unknown field 'ratios'"):
        direction_config({"ratios": 3})
    with pytest.raises(InputError, match="ratio should be > 0"):
        direction_config({"ratio": -1.0})
