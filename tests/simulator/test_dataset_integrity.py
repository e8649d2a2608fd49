"""A damaged dataset is refused with one line before anything is read or written, and nothing is changed."""

import shutil

import h5py
import numpy as np
import pytest

from simulator.factory import generate
from slamfd.cli import main as cli_main
from slamfd.core.dataset import open_dataset
from slamfd.core.errors import DatasetError


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "small.h5"
    generate({"name": "s", "sequences": [{"scene": "tunnel", "frames": 3, "seed": 2}]}, out, progress=False)
    return out


def _copy(small, tmp_path):
    path = tmp_path / "copy.h5"
    shutil.copy(small, path)
    return path


def test_empty_file_is_refused_and_left_empty(tmp_path, capsys):
    path = tmp_path / "zero.h5"
    path.write_bytes(b"")
    with pytest.raises(DatasetError, match="not a readable HDF5 file"):
        open_dataset(path, mode="a")
    assert cli_main(["describe", str(path), "--quiet"]) == 2
    assert path.stat().st_size == 0  # h5py's "r+" alone would have made it an HDF5 file
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_out_of_range_sequence_index_is_refused(small, tmp_path, capsys):
    path = _copy(small, tmp_path)
    with h5py.File(path, "r+") as f:
        f["frames/sequence"][...] = 7
    with pytest.raises(DatasetError, match=r"/frames/sequence holds 7, but there are 1 sequence$"):
        open_dataset(path)
    assert cli_main(["info", str(path)]) == 2
    assert "holds 7" in capsys.readouterr().err


def test_missing_label_rule_is_refused(small, tmp_path):
    path = _copy(small, tmp_path)
    with h5py.File(path, "r+") as f:
        del f.attrs["label_rule"]
    with pytest.raises(DatasetError, match="no 'label_rule' root attribute"):
        open_dataset(path)


def test_describe_names_the_frame_with_a_nan_point(small, tmp_path, capsys):
    path = _copy(small, tmp_path)
    with h5py.File(path, "r+") as f:
        k0 = int(f["frames/beam_offset"][2])
        xy = f["beams/xy"]
        row = xy[k0 + 5]
        row[1] = np.nan
        xy[k0 + 5] = row
    assert cli_main(["describe", str(path), "--batch", "2", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"{path}: frame 2: 1 point(s) are NaN" in err
    with open_dataset(path) as ds:
        assert ds.descriptors is None  # nothing half-written


def test_failed_generation_leaves_nothing_behind(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("static:\n  - {type: circle, center: [5, 5], radius: -1}\n")
    spec = tmp_path / "spec.yaml"
    spec.write_text("name: s\nsequences:\n  - {scene: bad.yaml, frames: 2}\n")
    for out in (tmp_path / "d", tmp_path / "one.h5"):
        assert cli_main(["generate", str(spec), "--out", str(out), "--no-progress"]) == 2
        assert "static[0].radius: must be > 0" in capsys.readouterr().err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml", "spec.yaml"]
    # the corrected spec then just runs, without asking for --resume
    bad.write_text(
        "static:\n  - {type: circle, center: [5, 5], radius: 1}\n"
        "trajectory: {type: line, start: [0, 0, 0], speed: 5.0, frames: 2}\n"
    )
    assert cli_main(["generate", str(spec), "--out", str(tmp_path / "d"), "--no-progress"]) == 0
    with open_dataset(tmp_path / "d") as ds:
        assert len(ds) == 2
    with pytest.raises(Exception, match="shard_frames must be >= 1"):
        generate(str(spec), tmp_path / "e", shard_frames=0, progress=False)
    assert not (tmp_path / "e").exists()


def test_each_sequence_keeps_its_scene_and_sensor_settings(tmp_path):
    import yaml

    from scenes.yamlio import scene_from_dict

    doc = {
        "name": "corr",
        "static": [{"type": "polyline", "points": [[-50, 4], [50, 4]]}],
        "trajectory": {"type": "line", "start": [0, 0, 0], "speed": 5.0, "frames": 2},
        "sensor": {"exact": True, "range_noise": 0.02},  # the rig and scan pattern of the tunnel's
    }
    (tmp_path / "corr.yaml").write_text(yaml.safe_dump(doc))
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "name: s\nsequences:\n  - {scene: corr.yaml, frames: 2}\n  - {scene: tunnel, frames: 2}\n"
    )
    generate(str(spec), tmp_path / "d.h5", progress=False)
    (tmp_path / "corr.yaml").unlink()  # the dataset must not need the file any more
    with open_dataset(tmp_path / "d.h5") as ds:
        corr, tunnel = ds.sequences
    assert yaml.safe_load(corr["sensor"]) == {"exact": True, "range_noise": 0.02}
    kept = scene_from_dict(yaml.safe_load(corr["scene_yaml"]), "kept")
    np.testing.assert_array_equal(kept.compile().seg, [[-50, 4, 50, 4]])
    assert kept.sensor == doc["sensor"]
    assert tunnel["scene_yaml"] == "" and yaml.safe_load(tunnel["sensor"]) in ({}, None)


def test_bad_sensor_block_fails_the_spec_and_names_the_file(tmp_path, capsys):
    from scenes.yamlio import load_scene
    from simulator import simulate
    from slamfd.core.errors import SceneError

    scene_file = tmp_path / "corr.yaml"
    scene_file.write_text(
        "static:\n  - {type: polyline, points: [[-50, 4], [50, 4]]}\nsensor: {rangenoise: 0.1}\n"
    )
    with pytest.raises(SceneError, match=rf"{scene_file}: sensor\.rangenoise: unknown key"):
        simulate(load_scene(scene_file))
    spec = tmp_path / "spec.yaml"
    spec.write_text("name: s\nsequences:\n  - {scene: corr.yaml, frames: 2}\n")
    assert cli_main(["generate", str(spec), "--out", str(tmp_path / "d"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{scene_file}: sensor.rangenoise: unknown key" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "d").exists()


def test_interrupted_single_file_points_to_resume(tmp_path):
    (tmp_path / "d.h5.parts").mkdir()
    with pytest.raises(DatasetError, match=r"d\.h5: not finished: .*d\.h5\.parts.*--resume"):
        open_dataset(tmp_path / "d.h5")
    with pytest.raises(DatasetError, match=r"e\.h5: no such dataset"):
        open_dataset(tmp_path / "e.h5")
