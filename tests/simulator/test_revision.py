"""Dataset revisions (DATASET_REVISION), the integrity checks (digest, chunk checksums), spec frame counts."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest
import yaml

import simulator.factory as factory
from simulator.factory import STATE_FILE, generate
from simulator.labels import LabelRule
from simulator.spec import load_spec
from slamfd.core.dataset import (
    DATASET_REVISION,
    DIGEST_ATTR,
    MANIFEST,
    REVISION_ATTR,
    open_dataset,
    relabel,
)
from slamfd.core.errors import DatasetError, SpecError

SPEC = {
    "name": "rev",
    "sequences": [
        {"scene": "parallel-walls", "frames": 3, "seed": 3},
        {"scene": "urban", "frames": 2, "split": "test"},
    ],
}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    root = tmp_path_factory.mktemp("rev")
    generate(SPEC, root / "one.h5", shard_frames=2, progress=False, signals="geometry")
    generate(SPEC, root / "dir", shard_frames=2, progress=False, signals="geometry")
    return root


def _copy(src, dst):
    dst.write_bytes(src.read_bytes())
    return dst


def test_every_file_and_manifest_carries_the_revision(made):
    with h5py.File(made / "one.h5") as f:
        assert int(f.attrs[REVISION_ATTR]) == DATASET_REVISION
    doc = json.loads((made / "dir" / MANIFEST).read_text())
    assert doc[REVISION_ATTR] == DATASET_REVISION
    for part in doc["parts"]:
        with h5py.File(made / "dir" / part["file"]) as f:
            assert int(f.attrs[REVISION_ATTR]) == DATASET_REVISION
    for path in (made / "one.h5", made / "dir"):
        with open_dataset(path) as ds:
            assert ds.attrs[REVISION_ATTR] == DATASET_REVISION


def _strip(path, revision=None):
    """Rewrite a file's revision by hand (None: remove it, as in files written before it existed)."""
    with h5py.File(path, "r+") as f:
        del f.attrs[DIGEST_ATTR]
        if revision is None:
            del f.attrs[REVISION_ATTR]
        else:
            f.attrs[REVISION_ATTR] = revision


def test_a_file_without_revision_is_read_as_revision_0_with_the_same_arrays(made, tmp_path):
    old = _copy(made / "one.h5", tmp_path / "old.h5")
    _strip(old)
    with open_dataset(old) as ds, open_dataset(made / "one.h5") as new:
        assert ds.attrs[REVISION_ATTR] == 0
        assert ds.frames["label"].tobytes() == new.frames["label"].tobytes()
        assert ds.frame(3)["xy"].tobytes() == new.frame(3)["xy"].tobytes()


def test_a_newer_revision_is_refused_naming_both(made, tmp_path):
    newer = _copy(made / "one.h5", tmp_path / "newer.h5")
    _strip(newer, DATASET_REVISION + 1)
    with pytest.raises(
        DatasetError,
        match=f"revision {DATASET_REVISION + 1}, newer than this slamfd reads "
        f"\\(revision {DATASET_REVISION}\\)",
    ):
        open_dataset(newer)
    d = tmp_path / "dir"
    d.mkdir()
    doc = json.loads((made / "dir" / MANIFEST).read_text())
    doc.pop(DIGEST_ATTR)
    doc[REVISION_ATTR] = DATASET_REVISION + 3
    (d / MANIFEST).write_text(json.dumps(doc))
    with pytest.raises(DatasetError, match=f"revision {DATASET_REVISION + 3}, newer"):
        open_dataset(d)


def test_resume_refuses_a_generation_started_by_another_revision(tmp_path, monkeypatch):
    out = tmp_path / "part"
    generate(SPEC, out, shard_frames=2, progress=False, signals="geometry")
    state = out / STATE_FILE
    doc = json.loads(state.read_text())
    (out / MANIFEST).unlink()  # as if interrupted
    state.write_text(json.dumps({**doc, "revision": DATASET_REVISION - 1}))
    old = DATASET_REVISION - 1
    with pytest.raises(
        DatasetError,
        match=f"made by dataset revision {old}, and this slamfd makes revision {DATASET_REVISION}",
    ):
        generate(SPEC, out, resume=True, progress=False, signals="geometry")
    state.write_text(json.dumps(doc))
    monkeypatch.setattr(factory, "DATASET_REVISION", DATASET_REVISION + 1)  # the lead's bump
    with pytest.raises(
        DatasetError,
        match=f"made by dataset revision {DATASET_REVISION}, and this slamfd "
        f"makes revision {DATASET_REVISION + 1}",
    ):
        generate(SPEC, out, resume=True, progress=False, signals="geometry")


def test_resume_of_a_finished_dataset_of_another_revision_is_refused(made, tmp_path, monkeypatch):
    out = _copy(made / "one.h5", tmp_path / "one.h5")
    assert (
        generate(SPEC, out, shard_frames=2, resume=True, progress=False, signals="geometry").shards_run == 0
    )
    monkeypatch.setattr(factory, "DATASET_REVISION", DATASET_REVISION + 1)
    with pytest.raises(DatasetError, match="refusing to resume: it was made by dataset revision"):
        generate(SPEC, out, shard_frames=2, resume=True, progress=False, signals="geometry")


def test_relabel_keeps_the_revision_and_a_valid_digest(made, tmp_path):
    out = _copy(made / "one.h5", tmp_path / "one.h5")
    relabel(out, LabelRule(match_translation=0.01))
    with open_dataset(out) as ds:  # the digest was renewed: it opens
        assert ds.attrs[REVISION_ATTR] == DATASET_REVISION
        assert "match_translation: 0.01" in ds.attrs["label_rule"]


def test_metadata_changed_behind_the_digest_is_refused(made, tmp_path):
    out = _copy(made / "one.h5", tmp_path / "one.h5")
    with h5py.File(out, "r+") as f:
        f.attrs["seed"] = 12345
    with pytest.raises(DatasetError, match="does not match its digest"):
        open_dataset(out)
    d = tmp_path / "dir"
    d.mkdir()
    for p in (made / "dir").rglob("*"):
        if p.is_file():
            (d / p.relative_to(made / "dir")).parent.mkdir(parents=True, exist_ok=True)
            _copy(p, d / p.relative_to(made / "dir"))
    doc = json.loads((d / MANIFEST).read_text())
    doc["seed"] = 12345
    (d / MANIFEST).write_text(json.dumps(doc))
    with pytest.raises(DatasetError, match="manifest: its content does not match its digest"):
        open_dataset(d)


def test_a_flipped_byte_in_an_array_chunk_is_an_error_not_another_value(made, tmp_path):
    out = _copy(made / "one.h5", tmp_path / "one.h5")
    with h5py.File(out) as f:
        info = f["beams/range"].id.get_chunk_info(0)
    raw = bytearray(out.read_bytes())
    raw[info.byte_offset + info.size // 2] ^= 0x10
    out.write_bytes(bytes(raw))
    with open_dataset(out) as ds:
        with pytest.raises(DatasetError, match="corrupt data in /beams/range"):
            ds.frame(0, ["range"])
        assert np.all(np.isfinite(ds.frame(0, ["xy"])["xy"]))  # the other columns still read


def test_a_sequence_without_frames(tmp_path):
    with pytest.raises(SpecError, match=r"sequences\[0\]\.frames: is required for a family"):
        load_spec({"name": "x", "sequences": [{"scene": "tunnel"}]})
    scene = tmp_path / "corridor.yaml"
    scene.write_text(
        yaml.safe_dump(
            {
                "name": "corridor",
                "static": [{"type": "polyline", "points": [[-100, 4], [300, 4]], "kind": "wall"}],
                "trajectory": {"type": "line", "start": [0, 0, 0], "speed": 10.0, "frames": 7},
            }
        )
    )
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"name": "x", "sequences": [{"scene": "corridor.yaml"}]}))
    assert load_spec(str(spec)).sequences[0].frames == 7


def test_a_cached_experiment_dataset_of_another_revision_is_not_reused(tmp_path):
    from detector.experiments.paper import ensure_dataset

    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(SPEC))
    path = ensure_dataset(str(spec), tmp_path / "data", progress=False)
    assert ensure_dataset(str(spec), tmp_path / "data", progress=False) == path  # same revision: reused
    old = DATASET_REVISION - 1
    _strip(path, old)
    with pytest.raises(
        DatasetError,
        match=f"made by dataset revision {old}, and this slamfd makes revision {DATASET_REVISION}",
    ):
        ensure_dataset(str(spec), tmp_path / "data", progress=False)
