"""The HDF5 dataset writer and reader: layout, batches, errors, descriptors, relabel and info."""

from __future__ import annotations

import hashlib
import json
import re

import h5py
import numpy as np
import pytest

import slamfd.core.dataset as dataset_module
from simulator.labels import LabelRule
from slamfd.cli import main as cli_main
from slamfd.core.dataset import (
    BEAM_COLUMNS,
    FRAME_COLUMNS,
    MANIFEST,
    OPEN_PARTS,
    SCHEMA,
    DatasetWriter,
    dataset_info,
    merge_parts,
    open_dataset,
    relabel,
    write_manifest,
)
from slamfd.core.errors import DatasetError


def _random_frames(rng, n, seq=0, k0=0):
    counts = rng.integers(0, 30, n)
    counts[0] = 7  # at least one non-empty frame
    frames = {
        "t": (k0 + np.arange(n)) * 0.08,
        "sequence": np.full(n, seq),
        "index": k0 + np.arange(n),
        "pose": rng.normal(size=(n, 3)),
        "odom": rng.normal(size=(n, 3)),
        "label": rng.choice([-1, 1], n),
        "crb_sigma_xy": rng.exponential(0.05, n),
        "crb_sigma_yaw": rng.exponential(0.005, n),
        "ambiguity": rng.random(n),
        "match_error": rng.exponential(0.1, (n, 2)),
        "family": np.array([b"tunnel", b"urban"])[rng.integers(0, 2, n)],
        "semantic": rng.choice([-1, 0, 1], n),
    }
    frames["ambiguity"][0] = np.nan  # the first frame of a sequence has no map
    nb = int(counts.sum())
    beams = {c: rng.normal(size=(nb, *shape)) * 10 for c, (_, shape) in BEAM_COLUMNS.items()}
    for c in ("sensor", "echo", "object", "kind"):
        beams[c] = rng.integers(0, 5, nb)
    return frames, beams, counts


SEQS = [
    {
        "name": "a",
        "family": "tunnel",
        "split": "train",
        "scene": "tunnel",
        "seed": 1,
        "frames": 40,
        "params": "{}\n",
        "sensor": "{exact: true}\n",
        "scene_yaml": "",
    },
    {
        "name": "b",
        "family": "urban",
        "split": "test",
        "scene": "urban",
        "seed": 2,
        "frames": 25,
        "params": "{x: 1}\n",
        "sensor": "{}\n",
        "scene_yaml": "name: b\n",
    },
]
ATTRS = {"seed": 7, "spec": "name: t\n", "label_rule": LabelRule().to_yaml()}


@pytest.fixture()
def parts(tmp_path):
    """A shard directory of three parts (sequence 0 in two shards, sequence 1 in one) and the raw arrays."""
    rng = np.random.default_rng(0)
    d = tmp_path / "ds"
    (d / "shards").mkdir(parents=True)
    raw, entries = [], []
    for i, (seq, k0, n) in enumerate([(0, 0, 30), (0, 30, 10), (1, 0, 25)]):
        fr, bm, cnt = _random_frames(rng, n, seq, k0)
        raw.append((fr, bm, cnt))
        name = f"shards/p{i}.h5"
        with DatasetWriter(d / name, ATTRS, [SEQS[seq]]) as w:
            w.append(fr, bm, cnt)
        entries.append(
            {"file": name, "sequence": seq, "start": k0, "stop": k0 + n, "frames": n, "beams": int(cnt.sum())}
        )
    write_manifest(d, ATTRS, SEQS, entries)
    return d, raw


def _cat(raw, group, col):
    i = 0 if group == "frames" else 1
    return np.concatenate([r[i][col] for r in raw])


def test_directory_reads_as_the_concatenation_of_its_shards(parts):
    d, raw = parts
    with open_dataset(d) as ds:
        assert len(ds) == 65
        for col, (dtype, _) in FRAME_COLUMNS.items():
            expect = _cat(raw, "frames", col).astype(dtype)
            if dtype.kind == "S":  # string columns come back as str
                expect = np.char.decode(expect)
                assert ds.frames[col].dtype.kind == "U"
            np.testing.assert_array_equal(ds.frames[col], expect, err_msg=col)
        counts = np.concatenate([r[2] for r in raw])
        np.testing.assert_array_equal(ds.frames["beam_offset"], np.concatenate([[0], np.cumsum(counts)]))
        xy = _cat(raw, "beams", "xy").astype(np.float32)
        off = ds.frames["beam_offset"]
        for k in (0, 29, 30, 39, 40, 64, -1):
            kk = k % 65
            got = ds.frame(k)
            assert set(got) == set(BEAM_COLUMNS)
            np.testing.assert_array_equal(got["xy"], xy[off[kk] : off[kk + 1]])
            assert got["xy"].dtype == np.float32
        assert ds.sequences == SEQS
        assert ds.attrs["seed"] == 7 and ds.attrs["schema"] == SCHEMA
        assert list(ds.split_of_frames()) == ["train"] * 40 + ["test"] * 25
        with pytest.raises(IndexError):
            ds.frame(65)


@pytest.mark.parametrize("batch", [1, 7, 30, 64, 512])
def test_iter_scans_batches_equal_the_full_read(parts, batch):
    d, _ = parts
    with open_dataset(d) as ds:
        full = [ds.frame(k)["xy"] for k in range(len(ds))]
        got, starts = [], []
        for start, scans in ds.iter_scans(batch=batch):
            starts.append(start)
            assert len(scans) == batch or start + len(scans) == len(ds)
            got.extend(scans)
    assert starts == list(range(0, 65, batch))
    assert sum(bool(p._dsets) for p in ds._parts) <= OPEN_PARTS  # bounded chunk caches
    assert len(got) == len(full)
    for a, b in zip(got, full, strict=True):
        np.testing.assert_array_equal(a, b)


def test_whole_chunk_writer_gives_the_same_bytes_however_the_rows_are_appended(tmp_path, monkeypatch):
    # 5,000 frames and some 72,000 returns: a frame chunk (4,096) and a return chunk (65,536) complete
    rng = np.random.default_rng(3)
    frames, beams, counts = _random_frames(rng, 5000)
    frames["aberrance_kiss-icp"] = rng.normal(size=(5000, 4))  # an optional column
    ends = np.r_[0, np.cumsum(counts)]
    writes = []  # (array, first row, rows) of every write to the file
    append = dataset_module._append
    monkeypatch.setattr(
        dataset_module, "_append", lambda d, a: (writes.append((d.name, d.shape[0], len(a))), append(d, a))
    )

    def write(path, cuts, whole=True):
        writes.clear()
        with DatasetWriter(path, ATTRS, SEQS, compression="lzf", whole_chunks=whole) as w:
            for a, b in zip(cuts[:-1], cuts[1:], strict=True):
                part = {c: v[a:b] for c, v in frames.items()}
                w.append(part, {c: v[ends[a] : ends[b]] for c, v in beams.items()}, counts[a:b])
        return path.read_bytes(), list(writes)

    one, order = write(tmp_path / "one.h5", [0, 5000])
    # the same writes in the same order, not only the same bytes: a cut after frame 4,094 completes the
    # first beam_offset chunk (the leading 0 and 4,095 ends) one append before the other frame columns'
    for cuts in ([0, 1, 999, 4095, 4096, 4200, 5000], list(range(0, 5001, 250))):
        assert write(tmp_path / "many.h5", cuts) == (one, order)
    write(tmp_path / "plain.h5", [0, 1, 999, 4095, 4096, 4200, 5000], whole=False)
    with open_dataset(tmp_path / "one.h5") as a, open_dataset(tmp_path / "plain.h5") as b:
        for col in ("pose", "aberrance_kiss-icp", "beam_offset"):
            np.testing.assert_array_equal(a.frames[col], b.frames[col])
        np.testing.assert_array_equal(a.frames["pose"], frames["pose"])
        for k in (0, 4095, 4096, 4999):
            want = beams["xy"][ends[k] : ends[k + 1]].astype(np.float32)  # stored as float32
            np.testing.assert_array_equal(a.frame(k)["xy"], want)
            np.testing.assert_array_equal(a.frame(k)["xy"], b.frame(k)["xy"])


def test_merged_file_equals_the_directory(parts, tmp_path):
    d, _ = parts
    out = merge_parts(d, tmp_path / "one.h5")
    with open_dataset(d) as a, open_dataset(out) as b:
        assert len(a) == len(b) and a.sequences == b.sequences
        for col in a.frames:
            np.testing.assert_array_equal(a.frames[col], b.frames[col])
        for k in range(len(a)):
            for col in BEAM_COLUMNS:
                np.testing.assert_array_equal(a.frame(k)[col], b.frame(k)[col])
        assert b.attrs["spec"] == ATTRS["spec"] and b.attrs["seed"] == 7
    with h5py.File(out) as f:  # the contract layout, chunked and compressed
        assert f["beams/xy"].dtype == np.float32 and f["frames/label"].dtype == np.int8
        assert f["beams/xy"].compression in ("gzip", "lzf") and f["beams/xy"].chunks is not None
        assert f["frames/beam_offset"].shape == (66,) and f["frames/match_error"].shape == (65, 2)


def test_a_merge_refuses_a_shard_whose_metadata_was_changed_and_leaves_no_file(parts, tmp_path):
    d, _ = parts
    with h5py.File(d / "shards" / "p1.h5", "r+") as f:  # changed after it was sealed
        f["sensors"].attrs["mounts"] = "[[9, 9, 9]]"
    with pytest.raises(DatasetError, match=r"p1\.h5: corrupt dataset file: its metadata does not match"):
        merge_parts(d, tmp_path / "one.h5")
    assert list(tmp_path.glob("one.h5*")) == []


def test_a_merge_checks_the_manifest_against_the_shards_it_read(parts, tmp_path):
    d, _ = parts
    doc = json.loads((d / MANIFEST).read_text())
    entries = [dict(e) for e in doc["parts"]]
    entries[2]["frames"] = 24  # the file holds 25
    write_manifest(d, ATTRS, SEQS, entries)
    with pytest.raises(DatasetError, match=r"p2\.h5: holds 25 frames, but the manifest says 24$"):
        merge_parts(d, tmp_path / "one.h5")
    entries = [dict(e) for e in doc["parts"]]
    entries[0]["file"], entries[1]["file"] = entries[1]["file"], entries[0]["file"]
    write_manifest(d, ATTRS, SEQS, entries)
    with pytest.raises(DatasetError, match=r"p1\.h5: holds 10 frames, but the manifest says 30$"):
        merge_parts(d, tmp_path / "one.h5")
    write_manifest(d, {**ATTRS, "seed": 8}, SEQS, doc["parts"])
    with pytest.raises(DatasetError, match=r"its 'seed' differs from that of p0\.h5"):
        merge_parts(d, tmp_path / "one.h5")
    assert list(tmp_path.glob("one.h5*")) == []


def test_a_sequence_stored_without_family_gets_that_of_its_first_frame_in_both_forms(tmp_path):
    rng = np.random.default_rng(3)
    d = tmp_path / "ds"
    (d / "shards").mkdir(parents=True)
    seqs = [{**SEQS[0], "family": ""}, SEQS[1]]  # as earlier versions stored a scene file's sequence
    entries = []
    for i, (seq, k0, n) in enumerate([(0, 0, 30), (0, 30, 10), (1, 0, 25)]):
        fr, bm, cnt = _random_frames(rng, n, seq, k0)
        fr["family"] = np.full(n, b"corridor" if k0 == 0 else b"other")
        with DatasetWriter(d / f"shards/p{i}.h5", ATTRS, [seqs[seq]]) as w:
            w.append(fr, bm, cnt)
        entry = {"sequence": seq, "start": k0, "stop": k0 + n, "frames": n, "beams": int(cnt.sum())}
        entries.append({"file": f"shards/p{i}.h5", **entry})
    write_manifest(d, ATTRS, seqs, entries)
    one = merge_parts(d, tmp_path / "one.h5")
    with open_dataset(d) as a, open_dataset(one) as b:
        assert [s["family"] for s in a.sequences] == ["corridor", "urban"]
        assert a.sequences == b.sequences


def _one_line_error(capsys, argv):
    code = cli_main(argv)
    err = capsys.readouterr().err
    return code, err


def test_missing_foreign_truncated_and_incomplete_give_one_line(parts, tmp_path, capsys):
    d, _ = parts
    one = merge_parts(d, tmp_path / "one.h5")
    trunc = tmp_path / "trunc.h5"
    trunc.write_bytes(one.read_bytes()[: one.stat().st_size // 2])
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = [1, 2]
    text = tmp_path / "text.h5"
    text.write_text("not hdf5")
    other_schema = tmp_path / "schema.h5"
    with h5py.File(other_schema, "w") as f:
        f.attrs["schema"] = "something-else/3"
    unfinished = tmp_path / "unfinished"
    unfinished.mkdir()
    cases = {
        tmp_path / "nope.h5": "no such dataset",
        trunc: "truncated",
        foreign: "not a slamfd dataset",
        text: "not a readable HDF5 file",
        other_schema: "unsupported schema",
        unfinished: "not a finished dataset directory",
    }
    for path, problem in cases.items():
        with pytest.raises(DatasetError) as info:
            open_dataset(path)
        msg = str(info.value)
        assert str(path) in msg and problem in msg and "\n" not in msg, msg
        code, err = _one_line_error(capsys, ["info", str(path)])
        assert code == 2 and err.count("\n") == 1 and problem in err, err


def test_missing_shard_of_a_directory_is_named(parts):
    d, _ = parts
    (d / "shards" / "p1.h5").unlink()
    with pytest.raises(DatasetError, match="p1.h5: no such dataset file"):
        open_dataset(d)


def test_descriptors_round_trip_file_and_directory(parts, tmp_path):
    d, _ = parts
    one = merge_parts(d, tmp_path / "one.h5")
    values = np.random.default_rng(1).normal(size=(65, 20))
    names = [f"d{i}" for i in range(1, 21)]
    for path in (d, one):
        with open_dataset(path) as ds:
            assert ds.descriptors is None
            with pytest.raises(DatasetError, match="read-only"):
                ds.write_descriptors(values, names, "c: 1\n")
        with open_dataset(path, mode="a") as ds:
            with pytest.raises(ValueError, match=r"shape \(65, 20\)"):
                ds.write_descriptors(values[:3], names, "c: 1\n")
            ds.write_descriptors(values, names, "c: 1\n")
            ds.write_descriptors(values * 2, names, "c: 2\n")  # rewriting replaces
        with open_dataset(path) as ds:
            got, got_names, cfg = ds.descriptors
            np.testing.assert_array_equal(got, values * 2)
            assert got_names == names and cfg == "c: 2\n"


def _reference_digest(f: h5py.File) -> str:
    """The metadata digest as documented, from h5py's high-level objects (visititems over the groups):
    the stored digest of every file written before must keep verifying."""

    def plain(v):
        v = dataset_module._attr(v)
        return v.tolist() if isinstance(v, np.ndarray) else v

    arrays = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and name.split("/")[0] in ("frames", "beams", "descriptors"):
            arrays[name] = [list(obj.shape), obj.dtype.str]

    f.visititems(visit)
    seqs = f["sequences"]
    doc = {
        "attrs": {k: plain(v) for k, v in f.attrs.items() if k != dataset_module.DIGEST_ATTR},
        **{g: {k: plain(v) for k, v in f[g].attrs.items()} for g in ("sensors", "descriptors") if g in f},
        "sequences": {c: [plain(v) for v in seqs[c][()]] for c in seqs.keys()},
        "arrays": arrays,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def test_the_stored_digest_is_the_documented_metadata_hash(parts, tmp_path):
    d, _ = parts
    one = merge_parts(d, tmp_path / "one.h5")
    with open_dataset(one, mode="a") as ds:
        ds.write_descriptors(np.ones((65, 3)), ["a", "b", "c"], "c: 1\n")
    for path in (one, *sorted((d / "shards").glob("*.h5"))):
        with h5py.File(path) as f:
            stored = f.attrs[dataset_module.DIGEST_ATTR].decode()
            assert stored == dataset_module.content_digest(f) == _reference_digest(f)


def test_relabel_round_trip(parts):
    d, raw = parts
    sig = {
        "crb_sigma_xy": _cat(raw, "frames", "crb_sigma_xy"),
        "crb_sigma_yaw": _cat(raw, "frames", "crb_sigma_yaw"),
        "ambiguity": _cat(raw, "frames", "ambiguity"),
        "match_error": _cat(raw, "frames", "match_error"),
    }
    strict = LabelRule(crb_sigma_xy=0.01, match_translation=0.05)
    lax = LabelRule(
        crb_sigma_xy=1e9, crb_sigma_yaw_deg=1e9, ambiguity=1e9, match_translation=1e9, match_rotation_deg=1e9
    )
    expect = np.where(
        (sig["crb_sigma_xy"] > 0.01)
        | (sig["crb_sigma_yaw"] > np.radians(0.33))
        | (sig["ambiguity"] > 0.9)
        | (sig["match_error"][:, 0] > 0.05)
        | (sig["match_error"][:, 1] > np.radians(1.0)),
        -1,
        1,
    )
    counts = relabel(d, strict)
    with open_dataset(d) as ds:
        np.testing.assert_array_equal(ds.frames["label"], expect)
        assert ds.attrs["label_rule"] == strict.to_yaml()
        assert LabelRule.from_dict(ds.label_rule) == strict
    assert counts["failure"] == int(np.sum(expect == -1)) and counts["total"] == 65
    assert json.loads((d / MANIFEST).read_text())["label_rule"] == strict.to_yaml()
    with h5py.File(d / "shards" / "p2.h5") as f:
        assert f.attrs["label_rule"] == strict.to_yaml()
    assert relabel(d, lax)["favorable"] == 65
    assert relabel(d, strict)["changed"] == int(np.sum(expect == -1))  # back again: the same labels
    with open_dataset(d) as ds:
        np.testing.assert_array_equal(ds.frames["label"], expect)


def test_relabel_through_the_cli(parts, tmp_path, capsys):
    d, _ = parts
    rule = tmp_path / "rule.yaml"
    rule.write_text("crb_sigma_xy: 0.0\n")  # every frame with a positive crb sigma fails
    assert cli_main(["relabel", str(d), "--rule", str(rule)]) == 0
    with open_dataset(d) as ds:
        assert np.all(ds.frames["label"] == -1)
    rule.write_text("crb_sigma_xy: -1\n")
    code = cli_main(["relabel", str(d), "--rule", str(rule)])
    err = capsys.readouterr().err
    assert code == 2 and "crb_sigma_xy" in err and err.count("\n") == 1


def test_info_counts_equal_numpy_counts(parts, capsys):
    d, raw = parts
    labels = _cat(raw, "frames", "label")
    fam = _cat(raw, "frames", "family")
    info = dataset_info(d)
    assert info["all"] == {
        "failure": int(np.sum(labels == -1)),
        "favorable": int(np.sum(labels == 1)),
        "total": 65,
    }
    assert info["splits"]["train"]["total"] == 40 and info["splits"]["test"]["total"] == 25
    assert info["splits"]["test"]["failure"] == int(np.sum(labels[40:] == -1))
    for f in (b"tunnel", b"urban"):
        assert info["families"][f.decode()]["failure"] == int(np.sum(labels[fam == f] == -1))
    assert [s["total"] for s in info["sequences"]] == [40, 25]
    amb = _cat(raw, "frames", "ambiguity")
    assert info["signals"]["ambiguity"]["nan"] == int(np.isnan(amb).sum()) == 3  # frame 0 of each part
    assert info["signals"]["ambiguity"]["q"][0.5] == pytest.approx(np.nanmedian(amb))
    rule = LabelRule()
    assert info["failing"]["match"] == int(
        np.sum(
            rule.failures(
                {
                    k: _cat(raw, "frames", k)
                    for k in ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error")
                }
            )["match"]
        )
    )
    assert cli_main(["info", str(d)]) == 0
    out = capsys.readouterr().out
    a = info["all"]
    assert re.search(rf"^all\s+{a['failure']}\s+{a['favorable']}\s+65$", out, re.M), out
