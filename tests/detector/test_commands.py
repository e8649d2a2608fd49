"""``slamfd describe`` stores every frame's descriptors, tagged with the config; ``render --detector``."""

from __future__ import annotations

import numpy as np

import simulator.labels as labels
import slamfd.core.dataset as dataset
from detector import DESCRIPTOR_NAMES, DetectorConfig, SceneDescriptors
from slamfd.cli import build_parser
from slamfd.cli import main as cli_main

from .shapes import l_corner, raycast


def _write_dataset(path, scans):
    n = len(scans)
    counts = np.array([len(s) for s in scans])
    nb = int(counts.sum())
    frames = {
        "t": np.arange(n) * 0.08, "sequence": np.zeros(n, int), "index": np.arange(n),
        "pose": np.zeros((n, 3)), "odom": np.zeros((n, 3)), "label": np.ones(n, int),
        "crb_sigma_xy": np.zeros(n), "crb_sigma_yaw": np.zeros(n), "ambiguity": np.zeros(n),
        "match_error": np.zeros((n, 2)), "family": np.array([b"urban"] * n), "semantic": np.zeros(n, int),
    }  # fmt: skip
    beams = {c: np.zeros((nb, *shape)) for c, (_, shape) in dataset.BEAM_COLUMNS.items()}
    beams["xy"] = np.concatenate(scans) if nb else np.zeros((0, 2))
    attrs = {"seed": 0, "spec": "name: t\n", "label_rule": labels.LabelRule().to_yaml()}
    seq = {
        "name": "a",
        "family": "urban",
        "split": "",
        "scene": "urban",
        "seed": 0,
        "frames": n,
        "params": "{}\n",
    }
    with dataset.DatasetWriter(path, attrs, [seq]) as w:
        w.append(frames, beams, counts)


def test_describe_stores_descriptors_and_config(tmp_path):
    rng = np.random.default_rng(0)
    walls = raycast([(-20, 4, 20, 4), (-20, -4, 20, -4)], noise=0.04, rng=rng)
    scans = [walls, np.zeros((0, 2)), l_corner(rng) + (0.0, 12.0), walls[:100]]
    path = tmp_path / "d.h5"
    _write_dataset(path, scans)
    cfg = DetectorConfig(c=0.35)
    (tmp_path / "cfg.yaml").write_text(cfg.to_yaml())
    assert (
        cli_main(["describe", str(path), "--config", str(tmp_path / "cfg.yaml"), "--batch", "3", "--quiet"])
        == 0
    )
    with dataset.open_dataset(path) as ds:
        values, names, config_yaml = ds.descriptors
    stored = [s.astype(np.float32) for s in scans]  # what the dataset holds
    np.testing.assert_array_equal(values, SceneDescriptors(config=cfg).transform(stored))
    assert list(names) == list(DESCRIPTOR_NAMES)
    assert DetectorConfig.from_yaml(config_yaml) == cfg
    assert values[0, 6] == 2 and values[1].sum() == 0


def test_describe_bad_config_is_one_line_error(tmp_path, capsys):
    path = tmp_path / "d.h5"
    _write_dataset(path, [np.zeros((5, 2))])
    (tmp_path / "bad.yaml").write_text("detector: {tau2: 3.0}\n")
    assert cli_main(["describe", str(path), "--config", str(tmp_path / "bad.yaml"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "tau2" in err and "3.0" in err and "\n" not in err


def test_render_gets_the_detector_overlay(monkeypatch):
    import detector.overlay

    parser = build_parser()
    args = parser.parse_args(["render", "x.yaml", "--detector", "--out", "x.png"])
    assert args.detector
    calls = []
    monkeypatch.setattr(detector.overlay, "draw", lambda *a: calls.append(a) or "drawn")
    # the overlay loads the detector when it draws, not when the command registers
    assert args.overlay_factory("ax", "frame", None) == "drawn" and calls == [("ax", "frame", None)]


def test_describe_measures_rho_from_each_returns_sensor(tmp_path):
    """On a generated dataset, ``describe`` uses the stored rig: rho of eq. 1 from the sensor centre."""
    from simulator.factory import generate

    out = tmp_path / "u.h5"
    generate({"name": "u", "sequences": [{"scene": "urban", "frames": 2, "seed": 4}]}, out, progress=False)
    cfg = DetectorConfig(c=0.6)  # wide windows, so where rho is measured from changes the clusters
    from detector.describe import describe_dataset

    assert describe_dataset(out, cfg) == 2
    with dataset.open_dataset(out) as ds:
        values = ds.descriptors[0]
        mounts = np.asarray(ds.sensors["mount_poses"])[:, :2]
        scans = [ds.frame(k)["xy"] for k in range(2)]
        ids = [ds.frame(k)["sensor"] for k in range(2)]
    by_sensor = SceneDescriptors(config=cfg, sensor_origins=mounts).transform(scans, sensor=ids)
    np.testing.assert_array_equal(values, by_sensor)
    # and from the vehicle origin the clusters are not the same ones (d5: number of elements)
    assert not np.array_equal(SceneDescriptors(config=cfg).transform(scans)[:, 4], by_sensor[:, 4])
