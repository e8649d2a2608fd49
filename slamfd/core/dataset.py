"""Labeled HDF5 datasets: the writer and the reader of the layout of docs/dataset-layout.md.

A dataset is either one HDF5 file, or a directory of shard files with a ``manifest.json`` that the
reader opens as one dataset. Both have the same logical content:

- root attributes ``schema`` (``"slamfd-dataset/1"``), ``slamfd_version``, ``seed``, ``spec`` (the YAML
  that made it) and ``label_rule`` (YAML);
- ``/frames``, one row a frame: ``t`` (s), ``sequence`` (index into ``/sequences``), ``index`` (frame
  index within its sequence), ``pose`` and ``odom`` (F, 3) world frame, ``label`` (int8, +1 favorable,
  -1 failure), the label signals ``crb_sigma_xy`` (m), ``crb_sigma_yaw`` (rad), ``ambiguity``,
  ``match_error`` (F, 2: metres, radians; the reader also gives its columns as ``match_translation`` and
  ``match_rotation``), ``family`` (the scene family of the frame, a circuit's section family, a scene
  file's name; stored as bytes, read as str), ``semantic`` (int8, the family's Figure 1 label, +1 / -1,
  0 for none: for comparison with the objective ``label``) and ``beam_offset`` (F + 1: the returns of frame k
  are rows ``beam_offset[k]:beam_offset[k+1]`` of ``/beams``);
- ``/beams``, flat, one row a return: ``xy`` (float32, vehicle frame at the scan's reference time, m),
  ``range`` (m), ``angle`` (rad, sensor frame), ``sensor``, ``echo``, ``stamp`` (s), ground truth
  ``object`` and ``kind`` (:mod:`scenes.kinds` codes), the true surface ``normal`` (vehicle frame) and
  ``incidence`` angle (rad); ground truth is for labels and evaluation only;
- ``/sequences``, one row a sequence: ``name``, ``family``, ``split`` (``train``, ``test`` or empty),
  ``scene`` (the spec's scene entry), ``seed``, ``frames``, ``params`` (the YAML of the scene's
  parameters as used), ``sensor`` (the YAML of the scene's ``sensor:`` block) and ``scene_yaml`` (for a
  sequence made from a scene file, the whole scene as YAML, so the dataset outlives the file; empty for a
  family, which rebuilds from its seed and parameters);
- ``/sensors``: attributes of the rig (mount poses, settings) of the first sequence; each sequence's own
  settings are its ``sensor`` column;
- optional ``/descriptors/values`` (F, 20) with attributes ``names`` and ``config``, written by
  :meth:`Dataset.write_descriptors`.

In a shard directory every shard file holds frames and beams of one frame range of one sequence (and a
one-row ``/sequences`` with that sequence's provenance); ``manifest.json`` holds the root attributes,
the sequence table and the ordered list of shards; descriptors go to ``descriptors.h5`` beside it.

Arrays are chunked and compressed with the shuffle filter and lzf by default: measured on this
project's scans (``benchmarks/factory.py``), lzf writes in 0.82 ms/frame and reads in 0.10 ms/frame for
20.9 kB/frame, gzip level 2 in 1.17 and 0.23 ms/frame for 15.7 kB/frame. lzf ships with h5py; for
readers outside Python without the lzf plugin, generate with ``compression="gzip"``.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import NamedTuple

import h5py
import numpy as np
import yaml

from slamfd.core.errors import DatasetError, InputError, plural

from . import yamlload

SCHEMA = "slamfd-dataset/1"
MANIFEST = "manifest.json"

#: The dataset revision this slamfd writes: root attribute ``dataset_revision`` of every dataset file
#: and manifest.
#:
#: The schema (``SCHEMA``) says how a dataset is laid out; the revision says which arrays the same spec
#: and seed give. **Bump it by one in the commit that makes the same spec and seed give different
#: arrays**: another simulation, noise draw, trajectory or scene family, another label signal (for
#: example the ambiguity signal's local map), another default label rule, or another column value.
#: A bump means:
#:
#: - ``slamfd generate --resume`` refuses to continue (or to call finished) a dataset made by another
#:   revision, so one dataset never mixes frames of two revisions;
#: - readers read every revision from :data:`OLDEST_READABLE_REVISION` up to this one (the layout is the
#:   same, only the values differ) and refuse a newer one with a message that names both revisions;
#: - a dataset cached under the same spec (the data folder of ``slamfd quickstart`` and ``experiment``) is
#:   refused with both revisions named, so that it is generated again rather than reused.
#:
#: Revisions: 0, datasets written before the attribute existed (read as 0 when it is missing);
#: 1, the first recorded revision (the arrays of the factory of slamfd 0.1.0 as of this attribute);
#: 2, the local map of the ambiguity and match signals spread over 3.2 m of travel
#: (:mod:`simulator.localmap`): the labels of frames slower than 0.8 m a frame change;
#: 3, the prior and backend-aberrance signals;
#: 4, speed-independent geometry signals (docs/labels.md, "Speed"): the ambiguity leaves out grazing
#: returns (incidence > 75 degrees) and refines its best far candidate to 4 mm, the match signal is the
#: better of small-gicp's estimates with 2 m and 1 m voxels, and the random indoor world draws its sensor
#: noise and dropouts within the ranges fitted to real logs.
DATASET_REVISION = 4
#: The oldest revision readers still open. Raise it only when a change makes older files unreadable.
OLDEST_READABLE_REVISION = 0
REVISION_ATTR = "dataset_revision"
#: Root attribute of a dataset file (and key of a manifest): the SHA-256 of its metadata (see
#: :func:`content_digest`); the arrays carry HDF5's fletcher32 checksum per chunk. Together they make a
#: file with flipped bytes fail to open or to read, never read as other values.
DIGEST_ATTR = "digest"
#: HDF5 file format of written files: 1.10 (object headers, chunk indexes and the superblock checksummed).
LIBVER = ("v110", "latest")
#: Errors h5py raises on a damaged file (besides OSError): all mean "corrupt", never a bug of the caller.
_H5_DAMAGE = (OSError, RuntimeError, KeyError, ValueError, TypeError, IndexError, AttributeError)
DESCRIPTORS_FILE = "descriptors.h5"

#: Per-frame columns: name -> (dtype, trailing shape). ``beam_offset`` (F + 1) is handled apart.
FRAME_COLUMNS: dict[str, tuple[np.dtype, tuple[int, ...]]] = {
    "t": (np.dtype("f8"), ()),
    "sequence": (np.dtype("i4"), ()),
    "index": (np.dtype("i4"), ()),
    "pose": (np.dtype("f8"), (3,)),
    "odom": (np.dtype("f8"), (3,)),
    "label": (np.dtype("i1"), ()),
    "crb_sigma_xy": (np.dtype("f8"), ()),
    "crb_sigma_yaw": (np.dtype("f8"), ()),
    "ambiguity": (np.dtype("f8"), ()),
    "match_error": (np.dtype("f8"), (2,)),
    "family": (np.dtype("S32"), ()),
    "semantic": (np.dtype("i1"), ()),
}
#: Per-return columns of ``/beams``: name -> (dtype, trailing shape).
BEAM_COLUMNS: dict[str, tuple[np.dtype, tuple[int, ...]]] = {
    "xy": (np.dtype("f4"), (2,)),
    "range": (np.dtype("f4"), ()),
    "angle": (np.dtype("f4"), ()),
    "sensor": (np.dtype("i1"), ()),
    "echo": (np.dtype("i1"), ()),
    "stamp": (np.dtype("f8"), ()),
    "object": (np.dtype("i4"), ()),
    "kind": (np.dtype("i2"), ()),
    "normal": (np.dtype("f4"), (2,)),
    "incidence": (np.dtype("f4"), ()),
}
#: The label signals, in the order :func:`signals_of` returns them.
SIGNALS = ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error")
#: Optional label-signal columns of ``/frames`` (revision 3; a dataset holds them when its generation
#: computed them, see docs/labels.md): the odometry-prior reading of ``crb`` and ``ambiguity``.
PRIOR_SIGNALS = ("crb_prior_sigma_xy", "crb_prior_sigma_yaw", "ambiguity_prior")
#: Prefix of the optional backend-aberrance columns: ``aberrance_<backend>`` (F, 4) float64, the backend's
#: displacement error of the frame (translation m, rotation rad) and of the two frames before it to it.
ABERRANCE_PREFIX = "aberrance_"
SEQUENCE_STR_COLUMNS = ("name", "family", "split", "scene", "params", "sensor", "scene_yaml")
SEQUENCE_INT_COLUMNS = ("seed", "frames")
ROOT_ATTRS = ("schema", "slamfd_version", "seed", "spec", "label_rule")

FRAME_CHUNK = 4096
#: Shards whose dataset objects (and chunk caches, about 1 MB a column) the reader keeps at a time.
OPEN_PARTS = 2
BEAM_CHUNK = 65536
DEFAULT_COMPRESSION = "lzf"


def slamfd_version() -> str:
    """The installed slamfd version, or ``"unknown"`` in an uninstalled source tree."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("slamfd")
    except PackageNotFoundError:
        return "unknown"


def _compression_kwargs(compression: str | None) -> dict:
    """Filters of every written array: the compression, and a fletcher32 checksum of every chunk."""
    if compression is None:
        return {"fletcher32": True}
    if compression == "gzip":
        return {"compression": "gzip", "compression_opts": 2, "shuffle": True, "fletcher32": True}
    if compression == "lzf":
        return {"compression": "lzf", "shuffle": True, "fletcher32": True}
    raise InputError(f"compression must be 'gzip', 'lzf' or None, but was {compression!r}")


# ------------------------------------------------------------------------------------------------ writer


class DatasetWriter:
    """Write one dataset file atomically: into ``<path>.tmp-<pid>``, renamed to ``path`` on :meth:`close`.

    A writer killed before :meth:`close` leaves only the temporary file, never a partial ``path``.

    Parameters
    ----------
    path : the final file path.
    attrs : root attributes (``seed``, ``spec``, ``label_rule``, and any extra); ``schema`` and
        ``slamfd_version`` are added.
    sequences : list of dicts with the keys of :data:`SEQUENCE_STR_COLUMNS` and
        :data:`SEQUENCE_INT_COLUMNS`; None: ``/sequences`` and ``/sensors`` are written later by
        :meth:`write_tables` (a merge that starts before the last shard is made).
    sensors : dict of rig attributes (arrays or scalars or strings) for ``/sensors``.
    compression : ``"gzip"``, ``"lzf"`` or None.
    size_hint : optional (frames, returns) the file will hold, so that a small file (a shard) gets
        chunks no larger than its arrays.
    memory : build the file in memory and write it to disk in one piece on :meth:`close` (the same
        bytes). For files that fit in memory (shards): a full disk is then one plain ``OSError`` of that
        write, never a failure inside HDF5's own buffered writes (which h5py reports only as it frees
        its objects, and which can crash the process).
    whole_chunks : hold appended rows back until they fill whole chunks of their array (the rest is
        written by :meth:`close`), so that the file's bytes depend on the rows alone, never on how they
        were cut into appends (a merge: the same bytes whatever the shard plan), and no compressed chunk
        is read back and compressed again by a later append. Holds less than one chunk of each array.
    """

    def __init__(
        self,
        path,
        attrs: Mapping,
        sequences: list[dict],
        sensors: Mapping | None = None,
        compression: str | None = DEFAULT_COMPRESSION,
        size_hint: tuple[int, int] | None = None,
        memory: bool = False,
        whole_chunks: bool = False,
    ):
        self.path = Path(path)
        self._held: dict[str, list] | None = {} if whole_chunks else None  # rows not yet written
        self._written: dict[str, int] = {}  # with whole_chunks: rows of each array in the file
        self._dsets: dict[str, h5py.Dataset] = {}  # with whole_chunks: the arrays, kept open
        self._tmp = self.path.with_name(f"{self.path.name}.tmp-{os.getpid()}")
        self._kw = _compression_kwargs(compression)
        self._memory = bool(memory)
        if self._memory:
            self._f = h5py.File(self._tmp, "w", driver="core", backing_store=False, libver=LIBVER)
        else:
            self._f = h5py.File(self._tmp, "w", libver=LIBVER)
        f = self._f
        f.attrs["schema"] = SCHEMA
        f.attrs["slamfd_version"] = slamfd_version()
        f.attrs[REVISION_ATTR] = DATASET_REVISION  # a merge keeps the revision of its parts (in attrs)
        for key, value in attrs.items():
            f.attrs[key] = value
        if sequences is not None:
            self.write_tables(sequences, sensors)
        fchunk, bchunk = FRAME_CHUNK, BEAM_CHUNK
        if size_hint is not None:
            fchunk = max(1, min(FRAME_CHUNK, int(size_hint[0]) + 1))
            bchunk = max(1, min(BEAM_CHUNK, int(size_hint[1])))
        fr = f.create_group("frames")
        for name, (dtype, shape) in FRAME_COLUMNS.items():
            fr.create_dataset(
                name,
                shape=(0, *shape),
                maxshape=(None, *shape),
                dtype=dtype,
                chunks=(fchunk, *shape),
                **self._kw,
            )
        fr.create_dataset(
            "beam_offset", data=np.zeros(1, np.int64), maxshape=(None,), chunks=(fchunk,), **self._kw
        )
        bm = f.create_group("beams")
        for name, (dtype, shape) in BEAM_COLUMNS.items():
            bm.create_dataset(
                name,
                shape=(0, *shape),
                maxshape=(None, *shape),
                dtype=dtype,
                chunks=(bchunk, *shape),
                **self._kw,
            )
        self.frames = 0
        self.beams = 0
        self._fchunk = fchunk

    def write_tables(
        self, sequences: list[dict], sensors: Mapping | None = None, attrs: Mapping | None = None
    ) -> None:
        """Write ``/sequences``, ``/sensors`` and more root attributes (of a writer made with
        ``sequences=None``)."""
        f = self._f
        _write_sequences(f.create_group("sequences"), sequences)
        sens = f.create_group("sensors")
        for key, value in (sensors or {}).items():
            sens.attrs[key] = value
        for key, value in (attrs or {}).items():
            f.attrs[key] = value

    def append(
        self, frames: Mapping[str, np.ndarray], beams: Mapping[str, np.ndarray], counts: np.ndarray
    ) -> None:
        """Append frames and their returns.

        Parameters
        ----------
        frames : dict of the :data:`FRAME_COLUMNS` arrays, each of length n, and any optional float
            column (:data:`PRIOR_SIGNALS`, ``aberrance_*``): created, float64, by the first append, which
            every later append must then give too.
        beams : dict of the :data:`BEAM_COLUMNS` arrays, each of length ``counts.sum()``.
        counts : (n,) int, number of returns of each frame.
        """
        f = self._f
        counts = np.asarray(counts, dtype=np.int64)
        n, nb = len(counts), int(counts.sum())
        rows = []  # (dataset, rows) in column order
        for name, (dtype, shape) in FRAME_COLUMNS.items():
            arr = np.asarray(frames[name]).astype(dtype, copy=False).reshape(n, *shape)
            rows.append((f["frames"][name], arr))
        extra = sorted(set(frames) - set(FRAME_COLUMNS))
        have = sorted(set(f["frames"]) - set(FRAME_COLUMNS) - {"beam_offset"})
        if self.frames and extra != have:
            raise DatasetError(f"{self.path}: appended optional columns {extra}, but the file holds {have}")
        for name in extra:
            arr = np.asarray(frames[name], dtype=np.float64)
            if arr.shape[:1] != (n,):
                raise InputError(f"frame column {name}: {n} frames, but its shape was {arr.shape}")
            if name not in f["frames"]:
                shape = arr.shape[1:]
                f["frames"].create_dataset(
                    name,
                    shape=(0, *shape),
                    maxshape=(None, *shape),
                    dtype=np.float64,
                    chunks=(self._fchunk, *shape),
                    **self._kw,
                )
            rows.append((f["frames"][name], arr))
        ends = self.beams + np.cumsum(counts)  # the returns' end row of each frame
        rows.append((f["frames/beam_offset"], ends))
        for name, (dtype, shape) in BEAM_COLUMNS.items():
            arr = np.asarray(beams[name]).astype(dtype, copy=False).reshape(nb, *shape)
            rows.append((f["beams"][name], arr))
        if self._held is None:
            for dset, arr in rows:
                _append(dset, arr)
        else:
            self._hold(rows, len(FRAME_COLUMNS) + len(extra) + 1, ends)
        self.frames += n
        self.beams += nb

    def _hold(self, rows: list, frame_columns: int, ends: np.ndarray) -> None:
        """``whole_chunks``: keep ``rows`` (the first ``frame_columns`` of them per frame, the last of these
        ``beam_offset``, the others per return) and write every chunk they complete, one chunk a write, in
        the order of the frame that completes it (ties in column order), so that the writes are the same
        whatever the appends."""
        writes = []
        for col, (dset, arr) in enumerate(rows):
            # one handle a dataset for the writer's life: HDF5 flushes (and places in the file) a
            # dataset's cached chunks when its last handle closes, which would tie the bytes to the appends
            dset = self._dsets.setdefault(dset.name, dset)
            held = self._held.setdefault(dset.name, [])
            held.append(np.array(arr))  # a copy: the caller may reuse its arrays
            done = self._written.get(dset.name, dset.shape[0])
            total = done + sum(len(a) for a in held)
            chunk = dset.chunks[0]
            for last in range((done // chunk + 1) * chunk - 1, total, chunk):  # each completed chunk
                # the frame that completes it: that row itself, the frame a beam_offset row ends (row r
                # after the leading 0 ends frame r - 1, given with it), or the frame holding that return
                if col >= frame_columns:
                    frame = self.frames + int(np.searchsorted(ends, last, "right"))
                else:
                    frame = last - 1 if col == frame_columns - 1 else last
                writes.append((frame, col, dset, last + 1))
            self._written[dset.name] = done  # rows in the file so far (updated below)
        for _frame, _col, dset, stop in sorted(writes, key=lambda w: w[:2]):
            held = self._held[dset.name]
            data = np.concatenate(held) if len(held) > 1 else held[0]
            size = stop - self._written[dset.name]
            _append(dset, data[:size])
            dset.id.flush()  # compress and place the chunk now, not all of them at close
            self._written[dset.name] = stop
            held[:] = [data[size:]] if len(data) > size else []

    def _flush_held(self) -> None:
        """Write the rows ``whole_chunks`` held back (in the order their arrays were first given)."""
        for name, held in (self._held or {}).items():
            if held:
                _append(self._dsets[name], np.concatenate(held))
        self._held = None
        self._dsets.clear()

    def close(self) -> Path:
        """Flush, close and atomically move the file to its final path; return that path."""
        self._flush_held()
        seal(self._f)
        if self._memory:
            self._f.flush()
            image = self._f.id.get_file_image()
            self._f.close()
            try:
                with open(self._tmp, "wb") as fh:
                    fh.write(image)
            except BaseException:
                self._tmp.unlink(missing_ok=True)
                raise
        else:
            self._f.close()
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Close and delete the temporary file."""
        try:
            self._f.close()
        finally:
            self._tmp.unlink(missing_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()


def _append(dset: h5py.Dataset, arr: np.ndarray) -> None:
    if len(arr) == 0:
        return
    n = dset.shape[0]
    dset.resize(n + len(arr), axis=0)
    dset[n:] = arr


def _write_sequences(group: h5py.Group, sequences: list[dict]) -> None:
    str_dt = h5py.string_dtype()
    for col in SEQUENCE_STR_COLUMNS:
        group.create_dataset(
            col, data=np.array([str(s.get(col, "")) for s in sequences], dtype=object), dtype=str_dt
        )
    for col in SEQUENCE_INT_COLUMNS:
        group.create_dataset(col, data=np.array([int(s.get(col, 0)) for s in sequences], dtype=np.int64))


def _read_sequences(group: h5py.Group) -> list[dict]:
    cols = {
        c: [v.decode() if isinstance(v, bytes) else str(v) for v in _whole(group.id, c)]
        for c in SEQUENCE_STR_COLUMNS
    }
    cols.update({c: [int(v) for v in _whole(group.id, c)] for c in SEQUENCE_INT_COLUMNS})
    n = len(cols["name"])
    return [{c: cols[c][i] for c in cols} for i in range(n)]


def write_manifest(directory, attrs: Mapping, sequences: list[dict], parts: list[dict]) -> Path:
    """Write ``manifest.json`` of a shard directory atomically; return its path.

    Parameters
    ----------
    attrs : the root attributes (``seed``, ``spec``, ``label_rule``); ``schema``, the version and
        ``dataset_revision`` (:data:`DATASET_REVISION` unless ``attrs`` holds one) are added.
    sequences : the full sequence table, list of dicts.
    parts : ordered list of dicts ``{file, sequence, start, stop, frames, beams}``; ``file`` relative to
        ``directory``.
    """
    directory = Path(directory)
    doc = {
        "schema": SCHEMA,
        "slamfd_version": slamfd_version(),
        REVISION_ATTR: DATASET_REVISION,
        **_jsonable(attrs),
        "frames": int(sum(p["frames"] for p in parts)),
        "beams": int(sum(p["beams"] for p in parts)),
        "sequences": sequences,
        "parts": parts,
    }
    doc.pop(DIGEST_ATTR, None)
    doc[DIGEST_ATTR] = _manifest_digest(doc)
    path = directory / MANIFEST
    tmp = directory / f".{MANIFEST}.tmp-{os.getpid()}"
    tmp.write_text(json.dumps(doc, indent=1))
    os.replace(tmp, path)
    return path


def _manifest_digest(doc: Mapping) -> str:
    """SHA-256 (hex) of a manifest's content, every key but the digest itself."""
    body = {k: v for k, v in doc.items() if k != DIGEST_ATTR}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def content_digest(f: h5py.File) -> str:
    """SHA-256 (hex) of the metadata of an open dataset file: its root attributes (but the digest), the
    ``/sensors`` attributes, the ``/sequences`` table, the descriptors' names and config, and the shape
    and type of every array (the array values are covered by their fletcher32 chunk checksums)."""

    def plain(v):
        v = _attr(v)
        return v.tolist() if isinstance(v, np.ndarray) else v

    doc: dict = {"attrs": {k: plain(v) for k, v in f.attrs.items() if k != DIGEST_ATTR}}
    for name in ("sensors", "descriptors"):
        if name in f:
            doc[name] = {k: plain(v) for k, v in f[name].attrs.items()}
    if "sequences" in f:
        doc["sequences"] = {c: [plain(v) for v in _read(d)] for c, d in _members(f, "sequences")}
    doc["arrays"] = {
        f"{g}/{n}": [list(d.shape), d.dtype.str]
        for g in ("frames", "beams", "descriptors")
        if g in f
        for n, d in _members(f, g)
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def _members(f: h5py.File, group: str):
    """``(name, h5py.h5d.DatasetID)`` of every dataset of ``group``, in name order, opened by h5py's
    low-level API: half the cost of the ``Dataset`` objects of ``f[group].items()`` when only the shapes and
    types are read (every open of a dataset verifies its digest, each shard's included)."""
    gid = f[group].id
    for name in gid:
        yield name.decode(), h5py.h5d.open(gid, name)


def _member_names(f: h5py.File, group: str) -> frozenset:
    """The names of the members of ``group`` of ``f`` (empty when it is missing or not a group)."""
    if not isinstance(f.get(group), h5py.Group):
        return frozenset()
    return frozenset(name.decode() for name in f[group].id)


def _read(dsid: h5py.h5d.DatasetID) -> np.ndarray:
    """The whole array of an open low-level dataset: what ``h5py.Dataset(dsid)[()]`` gives (variable-length
    strings as ``bytes``), at half its cost for the small arrays of a shard's tables."""
    arr = np.empty(dsid.shape, dtype=dsid.dtype)
    if arr.size:
        dsid.read(h5py.h5s.ALL, h5py.h5s.ALL, arr)
    return arr


def _whole(gid, name: str) -> np.ndarray:
    """The whole dataset ``name`` of the group whose low-level id is ``gid`` (:func:`_read`)."""
    return _read(h5py.h5d.open(gid, name.encode()))


def _shape(gid, name: str) -> tuple:
    """The shape of the dataset ``name`` of the group whose low-level id is ``gid``."""
    return h5py.h5d.open(gid, name.encode()).shape


def seal(f: h5py.File) -> None:
    """Store the :func:`content_digest` of an open, writable dataset file (after any change of it)."""
    f.attrs[DIGEST_ATTR] = np.bytes_(content_digest(f))


def _jsonable(attrs: Mapping) -> dict:
    out = {}
    for key, value in attrs.items():
        if isinstance(value, np.generic):
            value = value.item()
        out[key] = value
    return out


def merge_parts(directory, out, compression: str | None = DEFAULT_COMPRESSION) -> Path:
    """Merge a finished shard directory into one dataset file ``out`` (streamed one shard at a time)."""
    directory = Path(directory)
    doc, manifest = _read_manifest(directory)
    merger = PartMerger(out, compression)
    try:
        for entry in doc["parts"]:
            merger.add(_shard_path(directory, entry["file"], manifest, EXTERNAL_SHARDS["allowed"]))
        return merger.close(directory)
    except BaseException:
        merger.abort()
        raise


class _Facts(NamedTuple):
    """What a manifest is checked against, of one shard file (:func:`_agree`): its name, root attributes
    and sequence row (None in a file without ``/sequences``)."""

    name: str
    attrs: dict
    row: dict | None


def _facts(path: Path, f: h5py.File) -> _Facts:
    row = _read_sequences(f["sequences"])[0] if "sequences" in f else None
    return _Facts(path.name, {k: f.attrs[k] for k in _AGREED_ATTRS if k in f.attrs}, row)


class PartMerger:
    """Merge shard files into one dataset file ``out``, one at a time and in dataset order; the tables and
    root attributes come last, from the finished shard directory. So a merge can run while the last shards
    are still being made, and it gives the bytes of :func:`merge_parts` of the finished directory.

    Each shard is checked as it is read (its columns, and its metadata against its digest); :meth:`close`
    checks the directory's manifest against what was read, so that no shard file is opened twice.
    The file is written as ``<out>.tmp-<pid>`` and renamed to ``out`` by :meth:`close`.
    """

    def __init__(self, out, compression: str | None = DEFAULT_COMPRESSION):
        self.writer = DatasetWriter(out, {}, None, compression=compression, whole_chunks=True)
        self.parts = 0
        self._facts: list[_Facts] = []
        self._frames: list[int] = []
        self._sensors: dict | None = None
        self._first_family: dict[int, str] = {}  # /frames/sequence value: the family of its first frame

    def add(self, path) -> None:
        """Append the frames and returns of the shard file ``path`` (the next one in dataset order)."""
        path = Path(path)
        part = _Part(path, "r", 0, 0, whole=False)
        try:
            part.verify()
            f = part.file
            try:
                self._facts.append(_facts(path, f))
                if self._sensors is None:
                    self._sensors = {k: _attr(v) for k, v in f["sensors"].attrs.items()}
                gid = f["frames"].id
                frames = {c: _whole(gid, c) for c in sorted(_member_names(f, "frames") - {"beam_offset"})}
                beams = {c: _whole(f["beams"].id, c) for c in BEAM_COLUMNS}
            except _H5_DAMAGE as err:
                raise DatasetError(f"{path}: corrupt dataset file: {_first_line(err)}") from None
        finally:
            part.file.close()
        # the family of the first frame of each sequence (in dataset order) that the frames hold
        values, first = np.unique(frames["sequence"], return_index=True)
        families = _as_str(frames["family"][first])
        for value, family in zip(values.tolist(), families.tolist(), strict=True):
            self._first_family.setdefault(value, family)
        self.writer.append(frames, beams, np.diff(part.offset))
        self._frames.append(part.frames)
        self.parts += 1

    def close(self, directory) -> Path:
        """Write the tables and attributes of the finished shard directory ``directory`` (its manifest,
        checked against the shards read), and move the file into place; return its path."""
        directory = Path(directory)
        doc, manifest = _read_manifest(directory)
        if self.parts != len(doc["parts"]):
            raise DatasetError(f"{directory}: merged {self.parts} of its {len(doc['parts'])} shard files")
        for entry, facts, frames in zip(doc["parts"], self._facts, self._frames, strict=True):
            if Path(entry["file"]).name != facts.name:
                raise DatasetError(
                    f"{manifest}: corrupt manifest: it names {entry['file']} where {facts.name} was merged"
                )
            if frames != entry["frames"]:
                raise DatasetError(
                    f"{directory / entry['file']}: holds {frames} frames, but the manifest "
                    f"says {entry['frames']}"
                )
        _agree(doc, self._facts, manifest)
        attrs, sequences = _manifest_tables(doc, manifest)
        seen = self._first_family
        _check_tables(directory, attrs, len(sequences), (min(seen), max(seen)) if seen else (0, -1))
        sequences = _with_families(sequences, self._first_family)
        attrs = {k: attrs[k] for k in attrs if k not in ("schema", "slamfd_version", DIGEST_ATTR)}
        self.writer.write_tables(sequences, self._sensors or {}, attrs)
        return self.writer.close()

    def abort(self) -> None:
        """Drop the temporary file."""
        self.writer.abort()


# ------------------------------------------------------------------------------------------------ reader


class _Part:
    """One HDF5 file of a dataset, and where its frames and returns start in the whole."""

    def __init__(self, path: Path, mode: str, frame0: int, beam0: int, whole: bool):
        self.path = path
        if mode != "r" and path.is_file() and not os.access(path, os.W_OK):
            raise DatasetError(f"{path}: is read-only; this command changes the dataset in place")
        if mode != "r" and path.is_file() and not h5py.is_hdf5(path):
            # h5py's "r+" turns an empty file into a fresh HDF5 file: never write before the file is ours
            raise DatasetError(f"{path}: not a readable HDF5 file (truncated or foreign)")
        try:
            self.file = h5py.File(path, mode)
        except FileNotFoundError:
            raise DatasetError(f"{path}: no such dataset file") from None
        except OSError as err:
            raise DatasetError(
                f"{path}: not a readable HDF5 file (truncated or foreign): {_first_line(err)}"
            ) from None
        try:
            self._check(path, whole)
        except DatasetError:
            self.file.close()
            raise
        except _H5_DAMAGE as err:  # h5py trips over damaged metadata
            self.file.close()
            raise DatasetError(f"{path}: corrupt dataset file: {_first_line(err)}") from None
        self._dsets: dict[str, h5py.Dataset] = {}
        self.frame0 = frame0
        self.beam0 = beam0

    def _check(self, path: Path, whole: bool) -> None:
        f = self.file
        schema = f.attrs.get("schema")
        if schema is None:
            raise DatasetError(f"{path}: not a slamfd dataset (no 'schema' attribute)")
        if _text(schema) != SCHEMA:
            raise DatasetError(f"{path}: unsupported schema {_text(schema)!r} (expected {SCHEMA!r})")
        dataset_revision(f.attrs, path)
        required = [f"frames/{c}" for c in FRAME_COLUMNS] + ["frames/beam_offset"]
        required += [f"beams/{c}" for c in BEAM_COLUMNS]
        if whole:
            required += [f"sequences/{c}" for c in SEQUENCE_STR_COLUMNS]
        # h5py's low-level API for the names and shapes: a fifth of the cost of its Group and Dataset
        # objects, and every open of a dataset (each shard of a directory) pays it
        names = {g: _member_names(f, g) for g in ("frames", "beams", "sequences")}
        missing = [r for r in required if r.partition("/")[2] not in names[r.partition("/")[0]]]
        if missing:
            raise DatasetError(f"{path}: truncated or incomplete dataset: missing /{missing[0]}")
        try:
            self.offset = f["frames/beam_offset"][()]
            frames, beams = f["frames"].id, f["beams"].id
            n, nb = len(self.offset) - 1, _shape(beams, "xy")[0]
            bad = [c for c in FRAME_COLUMNS if _shape(frames, c)[0] != n]
            bad += [c for c in BEAM_COLUMNS if _shape(beams, c)[0] != nb]
        except OSError as err:
            raise DatasetError(f"{path}: truncated or corrupt dataset: {_first_line(err)}") from None
        if (
            bad
            or self.offset.ndim != 1
            or len(self.offset) < 1
            or self.offset[-1] != nb
            or (len(self.offset) and (self.offset[0] != 0 or np.any(np.diff(self.offset) < 0)))
        ):
            raise DatasetError(
                f"{path}: inconsistent dataset: column lengths disagree ({', '.join(bad) or 'beam_offset'})"
            )
        self.frames = n
        self.beams = nb

    def verify(self) -> None:
        """Check the file's metadata against its stored digest (files written before it have none)."""
        try:
            stored = self.file.attrs.get(DIGEST_ATTR)
            same = stored is None or _text(stored) == content_digest(self.file)
        except _H5_DAMAGE as err:
            raise DatasetError(f"{self.path}: corrupt dataset file: {_first_line(err)}") from None
        if not same:
            raise DatasetError(f"{self.path}: corrupt dataset file: its metadata does not match its digest")

    def release(self) -> None:
        """Drop the cached dataset objects (and with them their chunk caches)."""
        self._dsets.clear()

    def read(self, group: str, col: str, sl=slice(None)):
        try:
            key = f"{group}/{col}"
            dset = self._dsets.get(key)
            if dset is None:  # keep the dataset object: its chunk cache lives with it
                dset = self._dsets[key] = self.file[key]
            return dset[sl]
        except _H5_DAMAGE as err:
            raise DatasetError(f"{self.path}: corrupt data in /{group}/{col}: {_first_line(err)}") from None


def _check_manifest(doc, manifest: Path) -> None:
    """Refuse a manifest that is not one: wrong schema, a digest that does not match, or malformed tables."""
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        schema = doc.get("schema") if isinstance(doc, dict) else None
        raise DatasetError(f"{manifest}: unsupported schema {schema!r} (expected {SCHEMA!r})")
    if DIGEST_ATTR in doc and doc[DIGEST_ATTR] != _manifest_digest(doc):
        raise DatasetError(f"{manifest}: corrupt manifest: its content does not match its digest")
    seqs, parts = doc.get("sequences"), doc.get("parts")
    if not isinstance(seqs, list) or not all(isinstance(r, dict) for r in seqs):
        raise DatasetError(f"{manifest}: corrupt manifest: 'sequences' must be a list of mappings")
    if not isinstance(parts, list) or not all(
        isinstance(e, dict) and isinstance(e.get("file"), str) and isinstance(e.get("frames"), int)
        for e in parts
    ):
        raise DatasetError(
            f"{manifest}: corrupt manifest: 'parts' must be a list of mappings with a 'file' "
            f"and a 'frames' count"
        )


#: Manifests of this revision and later always carry their digest (older ones may not).
DIGEST_SINCE = 2


def _read_manifest(directory: Path) -> tuple[dict, Path]:
    """The checked manifest of the shard directory ``directory``, and its path."""
    manifest = directory / MANIFEST
    if not manifest.exists():
        raise DatasetError(
            f"{directory}: not a finished dataset directory (no {MANIFEST}; "
            f"an interrupted generation completes with slamfd generate --resume)"
        )
    try:
        doc = json.loads(manifest.read_text())
    except ValueError as err:
        raise DatasetError(f"{manifest}: not valid JSON: {err}") from None
    _check_manifest(doc, manifest)
    return doc, manifest


def _manifest_tables(doc: dict, manifest: Path) -> tuple[dict, list[dict]]:
    """The root attributes and the sequence table (every string column present) of a manifest."""
    attrs = {k: doc[k] for k in ROOT_ATTRS if k in doc}
    attrs[REVISION_ATTR] = dataset_revision(doc, manifest)
    blank = dict.fromkeys(SEQUENCE_STR_COLUMNS, "")
    return attrs, [{**blank, **row} for row in doc["sequences"]]


def _check_tables(path: Path, attrs: Mapping, sequences: int, sequence_range: tuple) -> None:
    """Refuse a dataset whose root attributes or sequence indices (least and greatest of
    ``/frames/sequence``; greatest < least when there are no frames) do not hold together."""
    missing = [k for k in ROOT_ATTRS if k not in attrs]
    if missing:
        raise DatasetError(f"{path}: incomplete dataset: no {missing[0]!r} root attribute")
    lo, hi = (int(v) for v in sequence_range)
    if hi >= lo and (lo < 0 or hi >= sequences):
        raise DatasetError(
            f"{path}: inconsistent dataset: /frames/sequence holds {lo if lo < 0 else hi}, but there "
            f"are {plural(sequences, 'sequence')}"
        )


def _with_families(sequences: list[dict], first: Mapping[int, str]) -> list[dict]:
    """A sequence made from a scene file was stored with family ``''`` by earlier versions while its
    frames carry the scene's name: give such a sequence the family ``first[i]`` of its first frame, so
    that ``/sequences`` and ``/frames`` agree in datasets of every version."""
    return [
        {**row, "family": first[i]} if not row["family"] and i in first else row
        for i, row in enumerate(sequences)
    ]


#: The root attributes of a shard file that :func:`_agree` compares with the manifest.
_AGREED_ATTRS = ("seed", "spec", "label_rule", REVISION_ATTR, "shard_sequence", "shard_start", "shard_stop")


def _agree(doc: dict, parts: list[_Facts], manifest: Path) -> None:
    """Check a manifest against its shard files (whose metadata their own digests protect): the root
    attributes, each sequence row, and the parts in dataset order, each sequence's frames covered once."""
    bad = f"{manifest}: corrupt manifest"
    if DIGEST_ATTR not in doc and dataset_revision(doc) >= DIGEST_SINCE:
        raise DatasetError(f"{bad}: it has no digest")
    following: dict[int, int] = {}
    last_seq = -1
    for entry, part in zip(doc["parts"], parts, strict=True):
        a = part.attrs
        for key in ("seed", "spec", "label_rule", REVISION_ATTR):
            if key in a and _attr(a[key]) != doc.get(key, 0 if key == REVISION_ATTR else None):
                raise DatasetError(f"{bad}: its {key!r} differs from that of {part.name}")
        if not all(k in a for k in ("shard_sequence", "shard_start", "shard_stop")):
            continue  # a shard of an older factory
        seq, start, stop = int(a["shard_sequence"]), int(a["shard_start"]), int(a["shard_stop"])
        if (entry.get("sequence"), entry.get("start"), entry.get("stop")) != (seq, start, stop):
            raise DatasetError(f"{bad}: its entry of {part.name} names other frames than the file holds")
        if seq < last_seq or following.get(seq, 0) != start or not 0 <= seq < len(doc["sequences"]):
            raise DatasetError(f"{bad}: the parts are not in dataset order ({part.name})")
        row = part.row
        mine = doc["sequences"][seq]
        if (
            row is not None
            and any(str(mine.get(c, "")) != str(row[c]) for c in SEQUENCE_STR_COLUMNS)
            or (row is not None and any(mine.get(c) != row[c] for c in SEQUENCE_INT_COLUMNS))
        ):
            raise DatasetError(f"{bad}: its sequence {seq} differs from that of {part.name}")
        following[seq], last_seq = stop, seq
    for seq, stop in following.items():
        frames = doc["sequences"][seq].get("frames")
        if isinstance(frames, int) and stop != frames:
            raise DatasetError(f"{bad}: sequence {seq} has {frames} frames, but its parts end at {stop}")


def dataset_revision(attrs: Mapping, where=None) -> int:
    """The dataset revision of root attributes ``attrs`` (0 when they have none, written before it existed).

    Raises
    ------
    DatasetError
        When ``where`` is given and the revision is not one this slamfd reads: newer than
        :data:`DATASET_REVISION`, older than :data:`OLDEST_READABLE_REVISION`, or not an integer.
    """
    value = attrs.get(REVISION_ATTR, 0)
    try:
        revision = int(value)
        if revision != float(value):
            raise ValueError(value)
    except (TypeError, ValueError):
        raise DatasetError(
            f"{where}: bad {REVISION_ATTR} attribute {value!r} (an integer was expected)"
        ) from None
    if where is not None and revision > DATASET_REVISION:
        raise DatasetError(
            f"{where}: written with dataset revision {revision}, newer than this slamfd reads "
            f"(revision {DATASET_REVISION}); upgrade slamfd to read it"
        )
    if where is not None and revision < OLDEST_READABLE_REVISION:
        raise DatasetError(
            f"{where}: written with dataset revision {revision}, older than this slamfd reads "
            f"(revisions {OLDEST_READABLE_REVISION} to {DATASET_REVISION}); generate it again"
        )
    return revision


def _first_line(err: Exception) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


#: Per-frame columns the reader derives from stored ones: name -> (stored column, its index in the last axis).
#: They give every label signal its own name, the one the label rule, ``slamfd info`` and the docs use.
DERIVED_COLUMNS: dict[str, tuple[str, int]] = {
    "match_translation": ("match_error", 0),
    "match_rotation": ("match_error", 1),
}
#: The label signals by name, as :attr:`Dataset.signals` returns them: name -> unit.
SIGNAL_UNITS = {
    "crb_sigma_xy": "m",
    "crb_sigma_yaw": "rad",
    "ambiguity": "",
    "match_translation": "m",
    "match_rotation": "rad",
}


class Descriptors(NamedTuple):
    """The descriptors stored in a dataset by :meth:`Dataset.write_descriptors` (``slamfd describe``).

    Attributes
    ----------
    values : ndarray of shape (F, D), float64, one row a frame (D = 20 for the paper's ``d1`` ... ``d20``).
    names : list of D column names.
    config : the YAML text of the detector configuration that computed them.
    """

    values: np.ndarray
    names: list
    config: str


def _as_str(arr: np.ndarray) -> np.ndarray:
    """A fixed-width bytes column as ``str`` (numpy ``U``), so ``frames["family"] == "tunnel"`` works."""
    if arr.dtype.kind == "S":
        return np.char.decode(arr, "utf-8")
    if arr.dtype.kind == "O":
        return np.array([_text(v) for v in arr], dtype=str)
    return arr


class FrameTable:
    """``ds.frames``: the per-frame table. ``ds.frames[col]`` is a whole column as an array (concatenated
    over shards, cached); ``len(ds.frames) == len(ds)``, the number of frames (rows).

    Iterating gives the column names (as a pandas table does): the stored :data:`FRAME_COLUMNS`,
    ``beam_offset`` (F + 1), any extra stored column, and the derived ``match_translation`` (m) and
    ``match_rotation`` (rad), the two columns of ``match_error``, plus ``split`` (str, the split of each
    frame's sequence). String columns come back as ``str`` arrays, never bytes.
    """

    def __init__(self, ds: Dataset):
        self._ds = ds
        self._cache: dict[str, np.ndarray] = {}

    @property
    def columns(self) -> list[str]:
        """The column names, stored first, then derived."""
        parts = self._ds._parts
        extra = []
        if parts:
            common = set.intersection(*(set(p.file["frames"].keys()) for p in parts))
            extra = sorted(common - set(FRAME_COLUMNS) - {"beam_offset"})
        return [*FRAME_COLUMNS, "beam_offset", *extra, *DERIVED_COLUMNS, "split"]

    def __getitem__(self, col: str) -> np.ndarray:
        if col not in self._cache:
            parts = self._ds._parts
            if col == "beam_offset":
                arr = np.concatenate([[0]] + [p.beam0 + p.offset[1:] for p in parts]).astype(np.int64)
            elif col in DERIVED_COLUMNS:
                base, i = DERIVED_COLUMNS[col]
                arr = self[base][:, i]
            elif col == "split":
                return self._ds.split_of_frames()
            elif col in FRAME_COLUMNS or (parts and all(col in p.file["frames"] for p in parts)):
                arr = np.concatenate([p.read("frames", col) for p in parts]) if parts else np.zeros(0)
                arr = _as_str(arr)
            else:
                raise KeyError(f"no frame column {col!r}; columns: {', '.join(self)}")
            self._cache[col] = arr
        return self._cache[col]

    def __contains__(self, col) -> bool:
        return col in self.columns

    def __iter__(self):
        return iter(self.columns)

    def keys(self) -> list[str]:
        """The column names (as :attr:`columns`)."""
        return self.columns

    def __len__(self) -> int:
        return len(self._ds)

    def __repr__(self) -> str:
        return f"FrameTable({len(self)} frames; columns: {', '.join(self.columns)})"

    def _invalidate(self, col: str) -> None:
        self._cache.pop(col, None)


#: The former private name of :class:`FrameTable`.
_FrameTable = FrameTable


class Dataset:
    """An open dataset (one file or a shard directory), read lazily.

    Use :func:`open_dataset`. ``len(ds)`` frames. Attributes: ``ds.frames`` the per-frame table
    (:class:`FrameTable`: ``ds.frames[col]`` a whole column, str for string columns,
    ``len(ds.frames) == len(ds)``); ``ds.signals`` the label signals by name; ``ds.sequences`` the
    sequence table (list of dicts); ``ds.descriptors`` the stored :class:`Descriptors` or None;
    ``ds.attrs`` the root attributes; ``ds.label_rule`` the stored rule; ``ds.sensors`` the rig. Methods,
    as they take arguments: ``ds.frame(k)`` the returns of frame k; ``ds.iter_scans(batch)`` batches of
    scans. docs/dataset-layout.md describes every column.
    """

    def __init__(self, path, mode: str = "r", allow_external_shards: bool | None = None):
        if allow_external_shards is None:
            allow_external_shards = EXTERNAL_SHARDS["allowed"]
        if mode not in ("r", "a"):
            raise InputError(f"mode must be 'r' or 'a', but was {mode!r}")
        self.path = Path(path)
        self.mode = mode
        h5mode = "r" if mode == "r" else "r+"
        self._parts: list[_Part] = []
        self._desc_path: Path
        if self.path.is_dir():
            doc, manifest = _read_manifest(self.path)
            self.attrs, self.sequences = _manifest_tables(doc, manifest)
            f0 = b0 = 0
            try:
                for entry in doc["parts"]:
                    name = _shard_path(self.path, entry["file"], manifest, allow_external_shards)
                    part = _Part(name, h5mode, f0, b0, whole=False)
                    if part.frames != entry["frames"]:
                        raise DatasetError(
                            f"{part.path}: holds {part.frames} frames, but the manifest "
                            f"says {entry['frames']}"
                        )
                    self._parts.append(part)
                    f0, b0 = f0 + part.frames, b0 + part.beams
                _agree(doc, [_facts(p.path, p.file) for p in self._parts], manifest)
            except BaseException:
                self.close()
                raise
            self._desc_path = _shard_path(self.path, DESCRIPTORS_FILE, manifest, allow_external_shards)
        elif self.path.exists():
            part = _Part(self.path, h5mode, 0, 0, whole=True)
            self._parts.append(part)
            f = part.file
            try:
                self.attrs = {k: _attr(f.attrs[k]) for k in f.attrs}
                self.sequences = _read_sequences(f["sequences"])
            except _H5_DAMAGE as err:
                part.file.close()
                raise DatasetError(f"{self.path}: corrupt dataset file: {_first_line(err)}") from None
            self.attrs.setdefault(REVISION_ATTR, 0)
            self._desc_path = self.path
        elif self.path.with_name(self.path.name + ".parts").is_dir():
            raise DatasetError(
                f"{self.path}: not finished: its generation was interrupted (the shards made "
                f"so far are in {self.path.name}.parts); complete it with slamfd generate "
                f"--resume"
            )
        else:
            raise DatasetError(f"{self.path}: no such dataset")
        self._frame0 = np.array([p.frame0 for p in self._parts] + [sum(p.frames for p in self._parts)])
        self._recent: list[_Part] = []
        self.frames = FrameTable(self)
        try:
            seq = self.frames["sequence"]
            _check_tables(
                self.path, self.attrs, len(self.sequences), (seq.min(), seq.max()) if len(seq) else (0, -1)
            )
            for part in self._parts:  # last, so that a file changed by hand gets the more precise message
                part.verify()
        except BaseException:
            self.close()
            raise
        self._fill_families()

    def _fill_families(self) -> None:
        """Give a sequence stored with family ``''`` the family of its first frame
        (:func:`_with_families`)."""
        blank = [i for i, row in enumerate(self.sequences) if not row["family"]]
        if not blank or not len(self):
            return
        seq, fam = self.frames["sequence"], self.frames["family"]
        first = {int(i): str(fam[k]) for i, k in zip(*np.unique(seq, return_index=True), strict=True)}
        self.sequences = _with_families(self.sequences, first)

    # ------------------------------------------------------------------------------------ basics
    def __len__(self) -> int:
        return int(self._frame0[-1])

    @property
    def n_beams(self) -> int:
        """Total number of returns in ``/beams``."""
        return sum(p.beams for p in self._parts)

    @property
    def sensors(self) -> dict:
        """The ``/sensors`` attributes of the rig (from the first file)."""
        if not self._parts:
            return {}
        return {k: _attr(v) for k, v in self._parts[0].file["sensors"].attrs.items()}

    @property
    def label_rule(self) -> dict:
        """The stored label rule, parsed from its YAML."""
        return yamlload.load(self.attrs.get("label_rule", "") or "{}") or {}

    def split_of_frames(self) -> np.ndarray:
        """(F,) str array, the split (``train``, ``test`` or empty) of every frame's sequence."""
        splits = np.array([s["split"] for s in self.sequences] or [""], dtype=str)
        return splits[self.frames["sequence"]] if len(self) else np.zeros(0, dtype=str)

    @property
    def signals(self) -> dict[str, np.ndarray]:
        """The label signals by name, each (F,) float64: ``crb_sigma_xy`` (m), ``crb_sigma_yaw`` (rad),
        ``ambiguity``, ``match_translation`` (m) and ``match_rotation`` (rad) (:data:`SIGNAL_UNITS`).
        This is the dict :meth:`slamfd.core.labelrule.LabelRule.apply` takes; the two match signals are stored
        together as the ``match_error`` (F, 2) column.

        Where the dataset holds them, the optional signals come too: :data:`PRIOR_SIGNALS` (F,) and
        ``aberrance/<backend>`` (F, 4) for every ``aberrance_<backend>`` column."""
        out = {k: self.frames[k] for k in SIGNAL_UNITS}
        for col in self.frames.columns:
            if col in PRIOR_SIGNALS:
                out[col] = self.frames[col]
            elif col.startswith(ABERRANCE_PREFIX):
                out["aberrance/" + col[len(ABERRANCE_PREFIX) :]] = self.frames[col]
        return out

    # ------------------------------------------------------------------------------------ beams
    def _touch(self, part: _Part) -> _Part:
        """Mark ``part`` as in use; parts beyond the last :data:`OPEN_PARTS` drop their chunk caches, so
        memory does not grow with the number of shards."""
        recent = self._recent
        if recent and recent[-1] is part:
            return part
        if part in recent:
            recent.remove(part)
        recent.append(part)
        while len(recent) > OPEN_PARTS:
            recent.pop(0).release()
        return part

    def _locate(self, k: int) -> tuple[_Part, int]:
        n = len(self)
        if not -n <= k < n:
            raise IndexError(f"frame {k} out of range for a dataset of {n} frames")
        k = k % n
        i = int(np.searchsorted(self._frame0, k, side="right") - 1)
        return self._touch(self._parts[i]), k - self._parts[i].frame0

    def frame(self, k: int, columns=None) -> dict[str, np.ndarray]:
        """The returns of frame ``k``: a dict of the :data:`BEAM_COLUMNS` arrays (or of ``columns``)."""
        part, j = self._locate(int(k))
        sl = slice(int(part.offset[j]), int(part.offset[j + 1]))
        return {c: part.read("beams", c, sl) for c in (columns or BEAM_COLUMNS)}

    def iter_scans(self, batch: int = 512, column: str = "xy") -> Iterator[tuple[int, list[np.ndarray]]]:
        """Yield ``(start_index, scans)`` for consecutive batches of ``batch`` frames.

        ``scans`` is a list of arrays, one a frame, of the beam ``column`` (default ``xy``, (N, 2)
        float32, vehicle frame). Only one batch of returns is in memory at a time; batches run across
        shard boundaries, so every batch but the last has exactly ``batch`` frames.
        """
        if batch < 1:
            raise InputError(f"batch must be >= 1, but was {batch}")
        pending: list[np.ndarray] = []
        start = 0
        for part in self._parts:
            self._touch(part)
            j = 0
            while j < part.frames:
                take = min(batch - len(pending), part.frames - j)
                lo, hi = int(part.offset[j]), int(part.offset[j + take])
                block = part.read("beams", column, slice(lo, hi))
                cuts = part.offset[j + 1 : j + take] - lo
                pending.extend(np.split(block, cuts))
                j += take
                if len(pending) == batch:
                    yield start, pending
                    start += batch
                    pending = []
        if pending:
            yield start, pending

    # ------------------------------------------------------------------------------------ writing
    def _require_append(self) -> None:
        if self.mode != "a":
            raise DatasetError(f"{self.path}: opened read-only; open it with mode='a' to write")

    def write_labels(self, labels: np.ndarray, rule_yaml: str) -> None:
        """Replace ``/frames/label`` by ``labels`` ((F,) int8, +1/-1) and the ``label_rule`` attribute."""
        self._require_append()
        labels = np.asarray(labels, dtype=np.int8)
        if labels.shape != (len(self),):
            raise InputError(f"labels must have shape ({len(self)},), but had shape {labels.shape}")
        for part in self._parts:
            part.file["frames/label"][...] = labels[part.frame0 : part.frame0 + part.frames]
            part.file.attrs["label_rule"] = rule_yaml
            if DIGEST_ATTR in part.file.attrs:
                seal(part.file)
            part.file.flush()
        self.attrs["label_rule"] = rule_yaml
        if self.path.is_dir():
            doc = json.loads((self.path / MANIFEST).read_text())
            write_manifest(
                self.path,
                {
                    "seed": doc["seed"],
                    "spec": doc["spec"],
                    "label_rule": rule_yaml,
                    REVISION_ATTR: dataset_revision(doc),
                },
                doc["sequences"],
                doc["parts"],
            )
        self.frames._invalidate("label")

    def write_signals(
        self, signals: Mapping, labels: np.ndarray, rule_yaml: str, attrs: Mapping | None = None
    ) -> None:
        """Replace the stored label signals (:data:`SIGNALS`: ``crb_sigma_xy`` (F,), ``crb_sigma_yaw``
        (F,), ``ambiguity`` (F,), ``match_error`` (F, 2)), the labels and the ``label_rule`` attribute, and
        set the root attributes ``attrs`` (for example where the signals come from)."""
        self._require_append()
        if self.path.is_dir():
            raise DatasetError(
                f"{self.path}: new label signals are written into one .h5 file; merge the "
                f"shard directory first"
            )
        F = len(self)
        arrays = {}
        for k in SIGNALS:
            shape = (F, 2) if k == "match_error" else (F,)
            arrays[k] = np.asarray(signals[k], dtype=np.float64)
            if arrays[k].shape != shape:
                raise InputError(f"signal {k} must have shape {shape}, but had shape {arrays[k].shape}")
        labels = np.asarray(labels, dtype=np.int8)
        if labels.shape != (F,):
            raise InputError(f"labels must have shape ({F},), but had shape {labels.shape}")
        for part in self._parts:
            rows = slice(part.frame0, part.frame0 + part.frames)
            for k, v in arrays.items():
                part.file[f"frames/{k}"][...] = v[rows]
            part.file["frames/label"][...] = labels[rows]
            part.file.attrs["label_rule"] = rule_yaml
            for key, value in (attrs or {}).items():
                part.file.attrs[key] = value
            if DIGEST_ATTR in part.file.attrs:
                seal(part.file)
            part.file.flush()
        self.attrs["label_rule"] = rule_yaml
        self.attrs.update(dict(attrs or {}))
        for k in (*SIGNALS, *SIGNAL_UNITS, "label"):
            self.frames._invalidate(k)

    def write_descriptors(self, values: np.ndarray, names, config_yaml: str) -> None:
        """Store the detector's descriptors: ``/descriptors/values`` (F, D) with ``names`` and ``config``.

        Parameters
        ----------
        values : array of shape (F, D) (D = 20 for the paper's descriptors), one row a frame.
        names : sequence of D column names (``d1`` ... ``d20``).
        config_yaml : the YAML of the configuration that computed them.
        """
        self._require_append()
        values = np.asarray(values, dtype=np.float64)
        names = [str(n) for n in names]
        if values.ndim != 2 or values.shape[0] != len(self) or values.shape[1] != len(names):
            raise InputError(
                f"descriptors must have shape ({len(self)}, {len(names)}), but had shape {values.shape}"
            )
        if self.path.is_dir():
            tmp = self._desc_path.with_name(f".{DESCRIPTORS_FILE}.tmp-{os.getpid()}")
            with h5py.File(tmp, "w") as f:
                f.attrs["schema"] = SCHEMA
                _put_descriptors(f, values, names, config_yaml)
            os.replace(tmp, self._desc_path)
        else:
            f = self._parts[0].file
            if "descriptors" in f:
                del f["descriptors"]
            _put_descriptors(f, values, names, config_yaml)
            if DIGEST_ATTR in f.attrs:
                seal(f)
            f.flush()

    @property
    def descriptors(self) -> Descriptors | None:
        """The :class:`Descriptors` (``values`` (F, D), ``names``, ``config``) stored by
        :meth:`write_descriptors`, or None when ``slamfd describe`` has not run."""
        if self.path.is_dir():
            if not self._desc_path.exists():
                return None
            with h5py.File(self._desc_path, "r") as f:
                return _get_descriptors(f)
        return _get_descriptors(self._parts[0].file)

    # ------------------------------------------------------------------------------------ closing
    def close(self) -> None:
        """Close every file of the dataset."""
        for part in self._parts:
            part.file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self) -> str:
        return f"Dataset({str(self.path)!r}, frames={len(self)}, sequences={len(self.sequences)})"


def _put_descriptors(f: h5py.File, values: np.ndarray, names: list[str], config_yaml: str) -> None:
    g = f.create_group("descriptors")
    g.create_dataset(
        "values",
        data=values,
        chunks=(min(FRAME_CHUNK, max(1, len(values))), values.shape[1]),
        **_compression_kwargs(DEFAULT_COMPRESSION),
    )
    g.attrs["names"] = np.array(names, dtype=h5py.string_dtype())
    g.attrs["config"] = config_yaml


def _get_descriptors(f: h5py.File):
    if "descriptors" not in f:
        return None
    g = f["descriptors"]
    return Descriptors(g["values"][()], [_text(n) for n in g.attrs["names"]], _text(g.attrs["config"]))


def _attr(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray) and value.dtype.kind in "OSU":
        return [_attr(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def open_dataset(path, mode: str = "r", allow_external_shards: bool | None = None) -> Dataset:
    """Open a dataset file or shard directory.

    Parameters
    ----------
    path : an HDF5 file or a directory with ``manifest.json``.
    mode : ``"r"`` (read) or ``"a"`` (also write labels and descriptors).
    allow_external_shards : read (and, with ``"a"``, write) shard files that a directory's manifest names
        through a symlink leading out of the directory. A name that is absolute or holds ``..`` is refused
        whatever this says. None (default): ``EXTERNAL_SHARDS["allowed"]``, False unless the command line
        was given ``slamfd --allow-external-shards``.

    Raises
    ------
    DatasetError
        One line naming the file and the problem, when it is missing, truncated, foreign or incomplete.
    """
    return Dataset(path, mode, allow_external_shards)


#: The process-wide default of ``allow_external_shards`` (``slamfd --allow-external-shards`` sets it).
EXTERNAL_SHARDS = {"allowed": False}


def _shard_path(directory: Path, name: str, manifest: Path, allow_external: bool) -> Path:
    """The file a manifest's ``name`` means inside ``directory``; a :class:`DatasetError` when it is
    absolute, holds ``..``, or resolves (through a symlink) outside the directory and that is not allowed.

    The manifest's digest detects damage, not tampering (anyone can recompute it): a manifest must never
    make a command read or write a file outside the dataset it was given."""
    rel = Path(name)
    if rel.is_absolute() or ".." in rel.parts or not rel.parts:
        raise DatasetError(
            f"{manifest}: the shard file {name!r} is not a plain name inside the dataset directory "
            f"(absolute, '..' or empty); refused"
        )
    path = directory / rel
    if not allow_external:
        inside, real = directory.resolve(), path.resolve()
        if real != inside and inside not in real.parents:
            raise DatasetError(
                f"{manifest}: the shard file {name!r} leads outside the dataset directory (to {real}); "
                f"refused (slamfd --allow-external-shards reads shards kept elsewhere on purpose)"
            )
    return path


def signals_of(frames: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The label-signal columns of ``frames`` (stored columns, with ``match_error`` (F, 2)) as the dict
    :meth:`LabelRule.apply` takes, by name (:data:`SIGNAL_UNITS`)."""
    out = {k: np.asarray(frames[k]) for k in SIGNALS if k != "match_error"}
    merr = np.asarray(frames["match_error"])
    out["match_translation"], out["match_rotation"] = merr[..., 0], merr[..., 1]
    return out


def dumps_yaml(obj) -> str:
    """YAML text of plain data, keys in insertion order (the form stored in ``spec`` and ``label_rule``)."""
    return yaml.safe_dump(_plain(obj), sort_keys=False, default_flow_style=None)


def _plain(obj):
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


# ------------------------------------------------------------------------------------------ info, relabel

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def _counts(labels: np.ndarray) -> dict:
    fail, fav = int(np.sum(labels == -1)), int(np.sum(labels == 1))
    return {"failure": fail, "favorable": fav, "total": int(len(labels))}


def dataset_info(path) -> dict:
    """Table I-style counts and the label-signal distribution of a dataset.

    Returns
    -------
    dict with ``path``, ``frames``, ``beams``, ``seed``, ``label_rule`` (the stored rule as a mapping;
    ``label_rule_yaml`` its YAML), ``descriptors`` (None, or ``{"names", "config"}`` of the stored
    descriptors), ``all`` (counts), ``splits`` (split -> counts, only splits that occur, empty split
    named ``-``), ``families`` (per-frame family -> counts), ``sequences`` (list of rows with ``name``,
    ``family``, ``split`` and the counts), ``signals`` (signal name of :data:`SIGNAL_UNITS` ->
    ``{"unit", "q": {quantile: value}, "nan": count}``) and ``failing`` (signal group ``crb``,
    ``ambiguity``, ``match`` -> frames it fails under the stored rule). Counts are
    ``{"failure", "favorable", "total"}``. Every value is plain JSON data.
    """
    from .labelrule import LabelRule, readings_of

    with open_dataset(path) as ds:
        labels = ds.frames["label"]
        seq = ds.frames["sequence"]
        fam = ds.frames["family"]
        split = ds.frames["split"]
        sig = ds.signals
        rule_yaml = ds.attrs.get("label_rule", "") or ""
        rule = LabelRule.from_yaml(rule_yaml or "{}", f"{path}: label_rule")
        desc = ds.descriptors
        seed = ds.attrs.get("seed")
        info = {
            "path": str(ds.path),
            "frames": len(ds),
            "beams": ds.n_beams,
            "seed": int(seed) if seed is not None else None,
            "label_rule": rule.to_dict(),
            "label_rule_yaml": rule_yaml,
            "descriptors": None if desc is None else {"names": list(desc.names), "config": desc.config},
            "all": _counts(labels),
        }
        info["splits"] = {
            (s or "-"): _counts(labels[split == s]) for s in ("train", "test", "") if np.any(split == s)
        }
        info["families"] = {f: _counts(labels[fam == f]) for f in sorted(set(fam.tolist()))}
        info["sequences"] = [
            {"name": row["name"], "family": row["family"], "split": row["split"], **_counts(labels[seq == i])}
            for i, row in enumerate(ds.sequences)
        ]
        info["signals"] = {}
        for name, unit, v in _signal_rows(sig):
            ok = v[np.isfinite(v)]
            q = np.quantile(ok, QUANTILES) if len(ok) else np.full(len(QUANTILES), np.nan)
            info["signals"][name] = {
                "unit": unit,
                "q": dict(zip(QUANTILES, q.tolist(), strict=True)),
                "nan": int(len(v) - len(ok)),
            }
        info["failing"] = {k: int(np.sum(v)) for k, v in rule.failures(sig).items()}
        info["rules"] = {
            reading: _counts(rule_with(rule, reading).apply(sig))["failure"] for reading in readings_of(sig)
        }
        info["reading"] = rule.reading
    return info


def rule_with(rule, reading: str):
    """``rule`` (a :class:`slamfd.core.labelrule.LabelRule`) with its thresholds and another reading."""
    from dataclasses import replace

    return replace(rule, reading=reading)


def _signal_rows(sig: Mapping) -> Iterator[tuple[str, str, np.ndarray]]:
    """``(name, unit, values (F,))`` of every label signal in ``sig`` (:attr:`Dataset.signals`): the
    stored five, the prior ones, and per backend the translation and rotation of its own displacement
    error."""
    for name, v in sig.items():
        if name in SIGNAL_UNITS:
            yield name, SIGNAL_UNITS[name], v
        elif name in PRIOR_SIGNALS:
            yield name, SIGNAL_UNITS[name.replace("_prior", "")], v
        elif name.startswith("aberrance/"):
            yield f"{name} translation", "m", v[:, 0]
            yield f"{name} rotation", "rad", v[:, 1]


def info_json(info: dict) -> str:
    """:func:`dataset_info` as JSON text (``slamfd info --json``); NaN quantiles become null."""

    def clean(obj):
        if isinstance(obj, dict):
            return {str(k): clean(v) for k, v in obj.items()}
        if isinstance(obj, list):
            return [clean(v) for v in obj]
        if isinstance(obj, float) and not np.isfinite(obj):
            return None
        return obj

    return json.dumps(clean(info), indent=1)


#: The signal group of each label signal (the keys of :meth:`slamfd.core.labelrule.LabelRule.failures`).
SIGNAL_GROUPS = {
    "crb_sigma_xy": "crb",
    "crb_sigma_yaw": "crb",
    "ambiguity": "ambiguity",
    "match_translation": "match",
    "match_rotation": "match",
}


def format_info(info: dict, by: str = "sequence") -> str:
    """The text ``slamfd info`` prints for :func:`dataset_info`.

    ``by`` chooses the last counts table: ``"sequence"`` (one row a sequence), ``"family"`` (one row a
    sequence family, the sequences of a family summed) or ``"none"``.
    """
    if by not in ("sequence", "family", "none"):
        raise InputError(f"by must be 'sequence', 'family' or 'none', but was {by!r}")

    def table(title: str, rows: list[tuple[str, dict]], extra: list[str] | None = None) -> list[str]:
        w = max([len(title)] + [len(r[0]) for r in rows])
        head = f"{title:<{w}}  {'failure':>9}  {'favorable':>9}  {'total':>9}"
        out = [head, "-" * len(head)]
        for name, c in rows:
            out.append(f"{name:<{w}}  {c['failure']:>9}  {c['favorable']:>9}  {c['total']:>9}")
        return out + (extra or []) + [""]

    lines = [
        f"dataset {info['path']}: {info['frames']} frames, {info['beams']} returns, "
        f"{plural(len(info['sequences']), 'sequence')}, seed {info['seed']}"
    ]
    rule = info["label_rule"]
    lines.append(
        "label rule: "
        + ", ".join(f"{k} {v:g}" if not isinstance(v, str) else f"{k} {v}" for k, v in rule.items())
    )
    if "rules" in info:
        reading = info.get("reading", "geometry")
        named = [
            f"{name}{' (default)' if name == 'geometry' else ''}{' [stored]' if name == reading else ''} {n}"
            for name, n in info["rules"].items()
        ]
        lines.append("named rules, failure frames with these thresholds: " + ", ".join(named))
    desc = info["descriptors"]
    if desc is None:
        lines.append("descriptors: not stored (slamfd describe stores them)")
    else:
        names = desc["names"]
        lines.append(
            f"descriptors: stored, {len(names)} columns ({names[0]} ... {names[-1]})"
            if names
            else "descriptors: stored, no columns"
        )
    lines.append("")
    rows = [(k, v) for k, v in info["splits"].items()] + [("all", info["all"])]
    lines += table("split", rows)
    lines += table("family", list(info["families"].items()))
    if by == "sequence":
        seq_rows = [(f"{i} {s['name']} [{s['split'] or '-'}]", s) for i, s in enumerate(info["sequences"])]
        lines += table("sequence", seq_rows)
    elif by == "family":
        groups: dict[str, dict] = {}
        for s in info["sequences"]:
            g = groups.setdefault(
                s["family"] or s["name"], {"failure": 0, "favorable": 0, "total": 0, "n": 0}
            )
            for c in ("failure", "favorable", "total"):
                g[c] += s[c]
            g["n"] += 1
        lines += table("sequence family", [(f"{k} ({g['n']} seq.)", g) for k, g in groups.items()])
    qs = "  ".join(f"{'q' + format(q * 100, 'g'):>10}" for q in QUANTILES)
    lw = max([22] + [len(f"{n} ({s['unit']})") for n, s in info["signals"].items()])
    head = f"{'label signal':<{lw}}  {qs}  {'NaN':>6}  {'failing':>7}"
    lines += [head, "-" * len(head)]
    reading = info.get("reading", "geometry")
    for name, s in info["signals"].items():
        vals = "  ".join(f"{v:>10.4g}" for v in s["q"].values())
        group = SIGNAL_GROUPS.get(name.replace("_prior", "") if reading == "prior" else name)
        if name.startswith(reading + " "):
            group = "aberrance"
        elif name.startswith("aberrance/") or (reading == "prior") != ("_prior" in name):
            group = None
        failing = info["failing"].get(group, "")
        label = f"{name} ({s['unit']})" if s["unit"] else name
        lines.append(f"{label:<{lw}}  {vals}  {s['nan']:>6}  {failing:>7}")
    lines.append(
        "('failing' counts frames whose signal group (crb, ambiguity, match) exceeds the stored "
        "rule; a crb sigma of 1000 is the cap: unobservable)"
    )
    return "\n".join(lines)


def relabel(path, rule, allow_external_shards: bool | None = None) -> dict:
    """Re-apply a label rule to the stored signals, without re-simulating; the dataset changes in place.

    Parameters
    ----------
    path : dataset file or shard directory.
    rule : a :class:`slamfd.core.labelrule.LabelRule` (used as it is), or a mapping of some thresholds
        (``{"match_translation": 0.3}``): the thresholds it gives replace those of the dataset's stored
        rule, the others keep their stored value.

    Updates ``/frames/label`` and the ``label_rule`` attribute (every shard and the manifest of a
    directory). Returns the counts ``{"failure", "favorable", "total", "changed"}``.
    ``allow_external_shards``: as :func:`open_dataset`'s.
    """
    from .labelrule import LabelRule

    with open_dataset(path, mode="a", allow_external_shards=allow_external_shards) as ds:
        if isinstance(rule, Mapping):
            stored = LabelRule.from_yaml(ds.attrs.get("label_rule", "") or "{}", f"{ds.path}: label_rule")
            rule = LabelRule.from_dict(rule, "label rule", base=stored)
        old = ds.frames["label"].copy()
        labels = np.asarray(rule.apply(ds.signals), dtype=np.int8).reshape(len(ds))
        ds.write_labels(labels, rule.to_yaml())
    return {**_counts(labels), "changed": int(np.sum(labels != old)), "rule": rule.to_dict()}
