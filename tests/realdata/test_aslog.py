"""``slamfd label-as-log``: a simulated dataset labeled the way a real log is (realdata/aslog.py)."""

from __future__ import annotations

import numpy as np
import pytest

from realdata.aslog import LABEL_SOURCE, LABEL_SOURCE_ATTR, label_as_log
from realdata.labels import RealLabelConfig, label_signals
from simulator.factory import generate
from simulator.labels import default_rule
from slamfd.cli import main
from slamfd.core.dataset import open_dataset

SPEC = {
    "name": "aslog",
    "seed": 12,
    "sequences": [
        {
            "scene": "corridor",
            "frames": 6,
            "name": "corridor",
            "sensor": {"profile": "sick-lms", "rate": 1.5},
            "platform": "indoor-robot",
        },
        {
            "scene": "office",
            "frames": 6,
            "name": "office",
            "sensor": {"profile": "sick-lms", "rate": 1.5},
            "platform": "indoor-robot",
        },
    ],
}


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    path = tmp_path_factory.mktemp("aslog") / "sim.h5"
    generate(SPEC, path, progress=False)
    return path


def _table(path):
    with open_dataset(path) as ds:
        return {c: np.asarray(ds.frames[c]).copy() for c in ds.frames}, dict(ds.attrs), ds.n_beams


def test_the_copy_holds_the_signals_of_the_log_labeler_and_the_rest_unchanged(sim, tmp_path):
    out = tmp_path / "log.h5"
    r = label_as_log(sim, out)
    src, _, beams = _table(sim)
    got, attrs, beams_out = _table(out)
    assert r["frames"] == 12 and beams_out == beams
    with open_dataset(sim) as ds:  # the log labeler run by hand, sequence by sequence
        scans = [np.asarray(xy, dtype=np.float64) for _, b in ds.iter_scans(batch=64) for xy in b]
        origin = np.asarray(ds.sensors["mount_poses"])[0, :2]
    for s in (0, 1):
        rows = np.flatnonzero(src["sequence"] == s)
        want = label_signals(
            [scans[k] for k in rows],
            src["pose"][rows],
            src["odom"][rows],
            src["t"][rows],
            RealLabelConfig(),
            origin,
        )
        for k, v in want.items():
            np.testing.assert_array_equal(got[k][rows], v, err_msg=k)
    with open_dataset(out) as ds:
        np.testing.assert_array_equal(got["label"], default_rule().apply(ds.signals))
    assert r["failure"] == int(np.sum(got["label"] == -1))
    assert r["changed"] == int(np.sum(got["label"] != src["label"]))
    for c in ("pose", "odom", "t", "sequence", "beam_offset"):
        np.testing.assert_array_equal(got[c], src[c])
    assert attrs[LABEL_SOURCE_ATTR] == LABEL_SOURCE and "map_distance" in attrs["real_label_config"]
    assert np.isnan(got["ambiguity"][0]) and np.isnan(got["ambiguity"][6])  # each sequence starts anew
    _, src_attrs, _ = _table(sim)
    assert LABEL_SOURCE_ATTR not in src_attrs  # the source is not touched


def test_the_command_refuses_an_existing_output_and_a_missing_dataset(sim, tmp_path, capsys):
    out = tmp_path / "log.h5"
    assert main(["label-as-log", str(sim), "--out", str(out), "--quiet"]) == 0
    assert f"{out}: 12 frames labeled as a real log" in capsys.readouterr().out
    assert main(["label-as-log", str(sim), "--out", str(out), "--quiet"]) == 2
    assert "exists; --force replaces it" in capsys.readouterr().err
    assert main(["label-as-log", str(tmp_path / "none.h5"), "--out", str(tmp_path / "x.h5")]) == 2
    assert "no such dataset file" in capsys.readouterr().err
    assert main(["label-as-log", str(sim), "--out", str(sim), "--force"]) == 2
    assert f"--out {sim}: is the input {sim} itself" in capsys.readouterr().err
    assert not list(tmp_path.glob(".*tmp*"))


@pytest.mark.slow
def test_predict_takes_the_single_scanner_default_model_for_a_one_scanner_dataset(sim, tmp_path, capsys):
    from detector.learn.data import expand_columns
    from detector.learn.predict import (
        DEFAULT_MODEL,
        DEFAULT_RECIPE,
        DEFAULT_SCANNER_MODEL,
        DEFAULT_SCANNER_RECIPE,
        default_model_path,
        resolve_model,
    )

    assert default_model_path(sim) == DEFAULT_SCANNER_MODEL and default_model_path() == DEFAULT_MODEL
    model = resolve_model(None, dataset=sim)
    recipe = DEFAULT_SCANNER_RECIPE
    assert model.method == recipe["method"] and model.columns == tuple(expand_columns(recipe["columns"]))
    assert model.trained_on["recipe"] == DEFAULT_SCANNER_RECIPE
    assert resolve_model(None).method == DEFAULT_RECIPE["method"]  # the car rig's default
    out = tmp_path / "p.csv"
    assert main(["predict", str(sim), "--out", str(out), "--quiet"]) == 0
    assert f"12 frames decided by {recipe['method']}" in capsys.readouterr().out


def test_describe_stores_the_registration_and_physics_descriptors_and_predict_reuses_them(
    sim, tmp_path, monkeypatch
):
    import shutil

    import detector.learn.data as data
    from detector.describe import describe_dataset
    from detector.descriptors import DESCRIPTOR_NAMES
    from detector.learn.predict import predict_dataset, resolve_model
    from detector.physics import PHYSICS_NAMES
    from detector.registration import REGISTRATION_NAMES
    from detector.scanshape import SCANSHAPE_NAMES

    path = tmp_path / "one-scanner.h5"
    shutil.copy(sim, path)
    model = resolve_model(None, dataset=path)  # the single-scanner default model reads them
    before = predict_dataset(path, model)
    describe_dataset(path)  # one scanner: registration, physics and scan-shape stored by default
    with open_dataset(path) as ds:
        names = DESCRIPTOR_NAMES + REGISTRATION_NAMES + PHYSICS_NAMES + SCANSHAPE_NAMES
        assert tuple(ds.descriptors.names) == names
        stored = data.stored_registration(ds)
        np.testing.assert_array_equal(stored, data.dataset_registration(ds))
        np.testing.assert_array_equal(data.stored_physics(ds), data.dataset_physics(ds, stored=False))
        np.testing.assert_array_equal(data.stored_scanshape(ds), data.dataset_scanshape(ds, stored=False))

    def no_registration(*args, **kwargs):
        raise AssertionError("registered the scans again")

    def no_physics(*args, **kwargs):
        raise AssertionError("computed the physics descriptors again")

    monkeypatch.setattr(data, "dataset_registration", no_registration)
    monkeypatch.setattr("detector.physics.PhysicsDescriptors.transform", no_physics)
    monkeypatch.setattr("detector.scanshape.scanshape_descriptors", no_registration)
    after = predict_dataset(path, model)
    np.testing.assert_array_equal(after.decision, before.decision)
    np.testing.assert_array_equal(after.score, before.score)
    monkeypatch.undo()
    assert main(["describe", str(path), "--no-registration", "--no-scanshape", "--quiet"]) == 0
    with open_dataset(path) as ds:
        assert tuple(ds.descriptors.names) == DESCRIPTOR_NAMES + PHYSICS_NAMES
        assert data.stored_registration(ds) is None and data.stored_physics(ds) is not None
        assert data.stored_scanshape(ds) is None
    args = ["describe", str(path), "--no-registration", "--no-physics", "--no-scanshape", "--quiet"]
    assert main(args) == 0
    with open_dataset(path) as ds:
        assert tuple(ds.descriptors.names) == DESCRIPTOR_NAMES and data.stored_physics(ds) is None
