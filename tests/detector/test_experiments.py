"""Experiments 1 and 2 end to end at a reduced size, the reuse of generated data, and the default model."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest
import yaml

from detector.experiments.paper import dataset_path, ensure_dataset, experiment1
from detector.learn import load_model
from detector.learn.predict import DEFAULT_MODEL, DEFAULT_RECIPE, predict_dataset, resolve_model
from simulator.factory import stored_signals
from simulator.spec import load_spec
from slamfd.cli import main
from slamfd.core.dataset import ABERRANCE_PREFIX, PRIOR_SIGNALS, open_dataset
from slamfd.core.errors import DatasetError
from tests.common import TINY_SPEC


@pytest.mark.slow
def test_experiment1_trains_on_fd_train_and_tests_on_unseen_fd_environments(tmp_path):
    scale = 0.01
    # the geometry signals only (the experiment's labels read nothing else): no backend runs
    result = experiment1(
        tmp_path / "out",
        data_dir=tmp_path / "data",
        scale=scale,
        methods=["rules", "logistic"],
        progress=False,
        signals="geometry",
    )
    ev = result.evaluation
    spec = load_spec("fd", scale=scale)
    n_test = sum(s.frames for s in spec.sequences if s.split == "test")
    n_train = sum(s.frames for s in spec.sequences if s.split == "train")
    assert ev.counts["fd train"]["total"] == n_train and ev.counts["fd test"]["total"] == n_test
    with open(tmp_path / "out" / "table2.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[1][0] == "fd test"
    for j, m in enumerate(["rules", "logistic"]):
        o = ev.outcome(m, "fd test")
        assert len(o.y) == n_test
        assert float(rows[1][1 + j]) == pytest.approx(100 * np.mean(o.decision == o.y), abs=1e-4)
    # the data folder is reused: a second run generates nothing and gives the same table
    path = dataset_path(tmp_path / "data", "fd", scale, None)
    with open_dataset(path) as ds:
        assert stored_signals(ds) == ()
        assert not [c for c in ds.frames.columns if c in PRIOR_SIGNALS or c.startswith(ABERRANCE_PREFIX)]
    mtime = path.stat().st_mtime_ns
    again = experiment1(
        tmp_path / "out2",
        data_dir=tmp_path / "data",
        scale=scale,
        methods=["rules", "logistic"],
        progress=False,
        signals="geometry",
    )
    assert path.stat().st_mtime_ns == mtime
    assert (
        again.evaluation.outcome("logistic", "fd test").accuracy == ev.outcome("logistic", "fd test").accuracy
    )
    # asking for a signal group the stored dataset lacks is refused in one line, and the file is kept
    with pytest.raises(DatasetError, match=r"made without the kiss-icp signals that were asked for"):
        experiment1(
            tmp_path / "out3", data_dir=tmp_path / "data", scale=scale, progress=False, signals="kiss-icp"
        )
    assert path.stat().st_mtime_ns == mtime


@pytest.mark.slow
def test_a_dataset_made_from_another_spec_is_not_silently_reused(tmp_path):
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(TINY_SPEC, sort_keys=False))
    path = ensure_dataset(str(spec), tmp_path, progress=False)  # 9 frames
    other = dataset_path(tmp_path, "kitti01", 0.05, None)
    path.rename(other)  # now the file's name says kitti01 but it holds the tiny spec
    with pytest.raises(DatasetError, match="made from another spec"):
        ensure_dataset("kitti01", tmp_path, scale=0.05, progress=False)


def test_experiment_command_bad_input_is_one_line(tmp_path, capsys):
    assert main(["experiment", "1", "--out", str(tmp_path), "--scale", "0", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "scale" in err and len(err.splitlines()) == 1


# ------------------------------------------------------------------------------------- the default model


@pytest.mark.slow
def test_shipped_default_model_carries_its_recipe_and_predict_uses_it(tiny_dataset, tmp_path):
    from detector.describe import describe_dataset
    from detector.learn.data import expand_columns

    model = load_model(DEFAULT_MODEL)
    assert model.trained_on["recipe"] == DEFAULT_RECIPE
    assert model.method == DEFAULT_RECIPE["method"]
    assert model.spec_hash and model.columns == tuple(expand_columns(DEFAULT_RECIPE["columns"]))
    # trained on the car rig: five sensors, 110 degrees at 0.25 degrees (predict warns on another rig)
    rig = model.trained_on["rig"]
    assert rig["sensors"] == 5 and rig["fov_left"] - rig["fov_right"] == 110 and rig["resolution"] == 0.25
    assert model.trained_on["threshold"] == DEFAULT_RECIPE["threshold"]
    assert model.trained_on["path"] == "mixed-x0.1.h5+random-road.h5"
    # on a copy of the tiny dataset that stores the model's physics, registration and scan-shape columns
    # (computed once, instead of by each predict)
    described = tmp_path / "tiny.h5"
    shutil.copy(tiny_dataset, described)
    describe_dataset(described, registration=True, physics=True, scanshape=True)
    default = predict_dataset(described, resolve_model(None))
    explicit = predict_dataset(described, model)
    np.testing.assert_array_equal(default.decision, explicit.decision)
    assert default.method == explicit.method == model.method and len(default.decision) == 96
