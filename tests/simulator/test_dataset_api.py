"""The dataset API a user meets (issue 11): str columns, one signal vocabulary, len, Descriptors, relabel
merges, info --by/--json, and the generate / relabel inputs that were silently accepted."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import yaml

from simulator.factory import generate
from simulator.labels import LabelRule, default_rule
from simulator.spec import load_spec
from slamfd import cli
from slamfd.core.dataset import (
    BEAM_COLUMNS,
    FRAME_COLUMNS,
    SIGNAL_UNITS,
    Descriptors,
    dataset_info,
    format_info,
    merge_parts,
    open_dataset,
    relabel,
    signals_of,
)
from slamfd.core.errors import SpecError

ROOM = """name: my-room
static:
  - {type: polygon, points: [[-6, -4], [9, -4], [9, 5], [-6, 5]], kind: wall}
  - {type: circle, center: [4, 2], radius: 0.3, kind: pole}
trajectory: {type: line, start: [0, 0, 0], speed: 1.0, frames: 3}
"""


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    d = tmp_path_factory.mktemp("api")
    (d / "room.yaml").write_text(ROOM)
    spec = {
        "name": "api",
        "sequences": [
            {"scene": "tunnel", "frames": 3, "seed": 1, "split": "train"},
            {"scene": "room.yaml", "frames": 3, "seed": 2, "split": "test"},
            {"scene": "tunnel", "frames": 2, "seed": 3, "split": "test"},
        ],
    }
    (d / "spec.yaml").write_text(yaml.safe_dump(spec))
    generate(d / "spec.yaml", d / "api-dir", progress=False, shard_frames=2)
    merge_parts(d / "api-dir", d / "api.h5")  # the one file generate writes (its bytes, at any shard plan)
    return d


@pytest.mark.parametrize("name", ["api.h5", "api-dir"])
def test_string_columns_are_str_and_len_is_frames(data, name):
    with open_dataset(data / name) as ds:
        assert len(ds.frames) == len(ds) == 8
        fam = ds.frames["family"]
        assert fam.dtype.kind == "U"
        assert int(np.sum(fam == "tunnel")) == 5  # bytes would match nothing
        assert ds.frames["split"].tolist() == ["train"] * 3 + ["test"] * 5
        for col in ds.frames:
            assert ds.frames[col].dtype.kind not in "SO", col
        assert set(FRAME_COLUMNS) <= set(ds.frames) and "match_translation" in ds.frames
        assert all(
            isinstance(v, str) for row in ds.sequences for k, v in row.items() if k not in ("seed", "frames")
        )


def test_a_scene_file_sequence_has_one_family_in_sequences_and_frames(data):
    with open_dataset(data / "api.h5") as ds:
        fam = ds.frames["family"]
        seq = ds.frames["sequence"]
        for i, row in enumerate(ds.sequences):
            assert set(fam[seq == i].tolist()) == {row["family"]}
        assert ds.sequences[1]["family"] == "my-room"
    import h5py

    with h5py.File(data / "api.h5", "r") as f:  # written so, not only read so
        assert f["sequences/family"][1].decode() == "my-room"


def test_a_dataset_written_with_a_blank_scene_file_family_reads_its_frames_family(tmp_path):
    from slamfd.core.dataset import DatasetWriter

    n = 3
    frames = {c: np.zeros((n, *shape), dtype=dt) for c, (dt, shape) in FRAME_COLUMNS.items()}
    frames["family"] = np.array([b"room"] * n)
    frames["label"] = np.ones(n)
    beams = {c: np.zeros((0, *shape), dtype=dt) for c, (dt, shape) in BEAM_COLUMNS.items()}
    row = {"name": "room", "family": "", "split": "", "scene": "/x/room.yaml", "seed": 0, "frames": n}
    with DatasetWriter(tmp_path / "old.h5", {"seed": 0, "spec": "", "label_rule": ""}, [row]) as w:
        w.append(frames, beams, np.zeros(n, int))
    with open_dataset(tmp_path / "old.h5") as ds:
        assert ds.sequences[0]["family"] == "room" == ds.frames["family"][0]


def test_one_name_per_signal(data):
    with open_dataset(data / "api.h5") as ds:
        sig = ds.signals
        assert (
            list(sig)[:5]
            == list(SIGNAL_UNITS)
            == ["crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_translation", "match_rotation"]
        )
        # then the optional ones the generation computed (all by default): the prior reading and each
        # backend's aberrance (F, 4)
        assert list(sig)[5:] == [
            "aberrance/kiss-icp",
            "aberrance/small-gicp",
            "ambiguity_prior",
            "crb_prior_sigma_xy",
            "crb_prior_sigma_yaw",
        ]
        merr = ds.frames["match_error"]
        np.testing.assert_array_equal(sig["match_translation"], merr[:, 0])
        np.testing.assert_array_equal(ds.frames["match_rotation"], merr[:, 1])
        stored = {k: ds.frames[k] for k in ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error")}
        assert list(signals_of(stored)) == list(sig)[:5]
        rule = default_rule()
        # the rule gives the same labels from the named signals and from the stored (F, 2) column
        np.testing.assert_array_equal(rule.apply(sig), rule.apply(stored))
        np.testing.assert_array_equal(rule.apply(sig), ds.frames["label"])
    info = dataset_info(data / "api.h5")
    assert list(info["signals"])[:5] == list(SIGNAL_UNITS)
    assert "aberrance/kiss-icp translation" in info["signals"] and "ambiguity_prior" in info["signals"]
    assert info["signals"]["match_rotation"]["unit"] == "rad"


def test_descriptors_are_a_named_object(data, tmp_path):
    path = tmp_path / "d.h5"
    shutil.copy(data / "api.h5", path)
    with open_dataset(path) as ds:
        assert ds.descriptors is None
    assert dataset_info(path)["descriptors"] is None
    values = np.arange(8 * 3, dtype=float).reshape(8, 3)
    with open_dataset(path, mode="a") as ds:
        ds.write_descriptors(values, ["a", "b", "c"], "detector: {c: 1}\n")
        desc = ds.descriptors
    assert isinstance(desc, Descriptors)
    np.testing.assert_array_equal(desc.values, values)
    assert desc.names == ["a", "b", "c"] and desc.config == "detector: {c: 1}\n"
    info = dataset_info(path)
    assert info["descriptors"] == {"names": ["a", "b", "c"], "config": "detector: {c: 1}\n"}
    assert "descriptors: stored, 3 columns (a ... c)" in format_info(info)


def test_relabel_merges_a_partial_rule_onto_the_stored_one(data, tmp_path, capsys):
    path = tmp_path / "r.h5"
    shutil.copy(data / "api.h5", path)
    rule_file = tmp_path / "r.yaml"
    rule_file.write_text("match_translation: 0.001\n")
    assert cli.main(["relabel", str(path), "--rule", str(rule_file)]) == 0
    rule_file.write_text("label_rule: {ambiguity: 5.0}\n")
    assert cli.main(["relabel", str(path), "--rule", str(rule_file)]) == 0
    capsys.readouterr()
    want = LabelRule(match_translation=0.001, ambiguity=5.0)  # the first change kept, not reset
    with open_dataset(path) as ds:
        assert LabelRule.from_yaml(ds.attrs["label_rule"]) == want
        np.testing.assert_array_equal(ds.frames["label"], want.apply(ds.signals))
    # a full LabelRule is used as it is
    counts = relabel(path, default_rule())
    assert counts["rule"] == default_rule().to_dict()
    rule_file.write_text("# nothing\n")
    code = cli.main(["relabel", str(path), "--rule", str(rule_file)])
    assert code == cli.EXIT_ERROR
    assert "empty label rule: give at least one threshold" in capsys.readouterr().err
    rule_file.write_text("match_rotation: 1.0\n")
    assert cli.main(["relabel", str(path), "--rule", str(rule_file)]) == cli.EXIT_ERROR
    assert "did you mean 'match_rotation_deg'?" in capsys.readouterr().err


def test_info_by_family_and_json(data, capsys):
    path = data / "api.h5"
    assert cli.main(["info", str(path), "--by", "family"]) == 0
    out = capsys.readouterr().out
    assert "tunnel (2 seq.)" in out and "my-room (1 seq.)" in out
    assert "label rule: crb_sigma_xy 0.05, crb_sigma_yaw_deg 0.33, ambiguity 0.9" in out
    assert "descriptors: not stored" in out
    assert cli.main(["info", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    with open_dataset(path) as ds:
        labels = ds.frames["label"]
    assert doc["frames"] == 8 and doc["all"]["failure"] == int(np.sum(labels == -1))
    assert doc["families"]["tunnel"]["total"] == 5
    assert doc["label_rule"] == default_rule().to_dict()
    assert [s["name"] for s in doc["sequences"]] == ["tunnel", "my-room", "tunnel"]


def test_spec_refuses_duplicate_names_and_suggests_keys(tmp_path):
    doc = {
        "sequences": [
            {"scene": "tunnel", "frames": 2, "name": "a"},
            {"scene": "roadside", "frames": 2, "name": "a"},
        ]
    }
    with pytest.raises(SpecError, match=r"sequences\[1\]\.name: the name of sequences\[0\] already"):
        load_spec(doc)
    twice = {"sequences": [{"scene": "tunnel", "frames": 2}, {"scene": "tunnel", "frames": 2}]}
    assert len(load_spec(twice).sequences) == 2  # unnamed sequences may share their scene
    with pytest.raises(SpecError, match=r"sequences\[0\]\.frame: unknown key \(did you mean 'frames'\?"):
        load_spec({"sequences": [{"scene": "tunnel", "frame": 2}]})
    with pytest.raises(SpecError, match=r"label_rul: unknown key \(did you mean 'label_rule'\?"):
        load_spec({"sequences": [{"scene": "tunnel", "frames": 2}], "label_rul": {}})
    with pytest.raises(SpecError, match=r"^'mixd' is neither a spec file nor a preset; did you mean 'mixed'"):
        load_spec("mixd")
    with pytest.raises(SpecError, match=r"unknown scene family \(did you mean 'tunnel'\?"):
        load_spec({"sequences": [{"scene": "tunel", "frames": 2}]})
    with pytest.raises(SpecError, match=r"^scale: must be > 0 \(the frame-count factor, --scale\), but"):
        load_spec({"sequences": [{"scene": "tunnel", "frames": 2}]}, scale=0)


def test_generate_refuses_resume_of_nothing_and_missing_folders(data, tmp_path, capsys):
    spec = str(data / "spec.yaml")
    out = tmp_path / "x.h5"
    assert cli.main(["generate", spec, "--out", str(out), "--resume", "--quiet"]) == cli.EXIT_ERROR
    assert "--resume: nothing to resume at" in capsys.readouterr().err
    assert not out.exists()
    deep = tmp_path / "a" / "b" / "x.h5"
    assert cli.main(["generate", spec, "--out", str(deep), "--quiet"]) == cli.EXIT_ERROR
    assert f"the folder {deep.parent} does not exist" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()
    for argv, want in (
        (["--workers", "0"], "argument --workers: must be >= 1, but was 0"),
        (["--scale", "0"], "argument --scale: must be a number > 0, but was 0"),
    ):
        with pytest.raises(SystemExit):
            cli.main(["generate", spec, "--out", str(out), *argv])
        assert capsys.readouterr().err.strip().endswith(want)


def test_spec_refuses_more_frames_than_a_scene_files_route_holds(tmp_path):
    (tmp_path / "route.yaml").write_text(
        "static:\n  - {type: polyline, points: [[-50, 4], [50, 4]]}\n"
        "trajectory: {type: waypoints, points: [[0, 0], [8, 0]], speed: 10.0, frames: 5}\n"
    )
    spec = tmp_path / "s.yaml"
    # 8 m at 10 m/s: 11 frames at 12.5 Hz, 21 at 25 Hz
    spec.write_text("sequences:\n  - {scene: route.yaml, frames: 11}\n")
    assert load_spec(spec).sequences[0].frames == 11
    spec.write_text("sequences:\n  - {scene: route.yaml, frames: 12}\n")
    want = (
        r"s\.yaml: sequences\[0\]\.frames: the route of route\.yaml \(8\.0 m at 10 m/s, one frame every "
        r"0\.08 s\) holds only 11 frames, but was 12"
    )
    with pytest.raises(SpecError, match=want):
        load_spec(spec)
    spec.write_text("sequences:\n  - {scene: route.yaml, frames: 21, sensor: {rate: 25}}\n")
    assert load_spec(spec).sequences[0].frames == 21
