"""Property: any dataset goes through a bag and back unchanged, whatever its rig, beam grids, echoes, times
(stepping back, several sequences) and stamps (on the beam grid's times or not)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from realdata.rosbag import export_bag, import_bag  # noqa: E402
from simulator.labels import default_rule  # noqa: E402
from slamfd.core.dataset import BEAM_COLUMNS, DatasetWriter, dumps_yaml, open_dataset  # noqa: E402


def make_dataset(
    path: Path,
    seed: int,
    sensors: int,
    frames: int,
    jitter: bool,
    clockwise: bool,
    two_sequences: bool,
    max_echoes: int,
):
    """A dataset of random returns on random beam grids (not a simulated rig's settings)."""
    rng = np.random.default_rng(seed)
    grids = []
    for _ in range(sensors):
        n = int(rng.integers(3, 40))
        amin, inc = rng.uniform(-3.0, 0.0), rng.uniform(0.002, 0.05)
        angles = (amin + inc * np.arange(n)).astype(np.float32)
        dt = rng.uniform(1e-5, 1e-3) * (-1 if clockwise else 1)
        offsets = dt * np.arange(n) - (dt * (n - 1) if clockwise else 0.0)  # >= 0, acquisition order
        grids.append((angles, offsets))
    seq = np.zeros(frames, np.int32)
    if two_sequences and frames > 1:
        seq[frames // 2 :] = 1
    t = np.zeros(frames)
    for s in np.unique(seq):
        m = seq == s
        t[m] = np.cumsum(rng.uniform(-0.02, 0.2, m.sum()))  # a step back now and then
    cols = {c: [] for c in BEAM_COLUMNS}
    counts = []
    for k in range(frames):
        n_k = 0
        for si, (angles, offsets) in enumerate(grids):
            beams = np.flatnonzero(rng.uniform(size=len(angles)) < 0.7)
            beams = beams[np.argsort(offsets[beams], kind="stable")]  # scan order: acquisition time
            for b in beams:
                ne = int(rng.integers(1, max_echoes + 1))
                r = np.sort(rng.uniform(0.5, 60.0, ne)).astype(np.float32)
                stamp = t[k] + offsets[b] + (rng.uniform(-1e-9, 1e-9) if jitter else 0.0)
                cols["range"] += list(r)
                cols["angle"] += [angles[b]] * ne
                cols["sensor"] += [si] * ne
                cols["echo"] += list(range(ne))
                cols["stamp"] += [stamp] * ne
                n_k += ne
        counts.append(n_k)
    B = sum(counts)
    beams = {
        "range": np.array(cols["range"], np.float32),
        "angle": np.array(cols["angle"], np.float32),
        "sensor": np.array(cols["sensor"], np.int8),
        "echo": np.array(cols["echo"], np.int8),
        "stamp": np.array(cols["stamp"], np.float64),
        "object": np.full(B, -1, np.int32),
        "kind": np.zeros(B, np.int16),
        "normal": np.full((B, 2), np.nan, np.float32),
        "incidence": np.full(B, np.nan, np.float32),
    }
    mounts = np.c_[rng.uniform(-2, 2, (sensors, 2)), rng.uniform(-np.pi, np.pi, sensors)]
    a, s = beams["angle"].astype(np.float64), beams["sensor"]
    c, sn = np.cos(mounts[s, 2] + a), np.sin(mounts[s, 2] + a)
    beams["xy"] = np.c_[mounts[s, 0] + beams["range"] * c, mounts[s, 1] + beams["range"] * sn]
    signals = {
        "crb_sigma_xy": rng.exponential(0.05, frames),
        "crb_sigma_yaw": rng.exponential(0.01, frames),
        "ambiguity": np.where(rng.uniform(size=frames) < 0.3, np.nan, rng.uniform(0, 2, frames)),
        "match_error": rng.exponential(0.1, (frames, 2)),
    }
    frames_cols = {
        "t": t,
        "sequence": seq,
        "index": np.arange(frames, dtype=np.int32),
        "pose": np.c_[rng.normal(0, 50, (frames, 2)), rng.uniform(-np.pi, np.pi, frames)],
        "odom": np.c_[rng.normal(0, 50, (frames, 2)), rng.uniform(-np.pi, np.pi, frames)],
        "label": default_rule().apply(signals).astype(np.int8),
        **signals,
        "family": np.array([b"test-family"] * frames, dtype="S32"),
        "semantic": rng.choice(np.array([-1, 0, 1], np.int8), frames),
    }
    names = [f"laser {i}" for i in range(sensors)]
    sequences = [
        {
            "name": f"s{i}",
            "family": "test",
            "split": "test",
            "scene": "-",
            "seed": i,
            "frames": 1,
            "params": "",
            "sensor": "",
            "scene_yaml": "",
        }
        for i in range(2)
    ]
    attrs = {"seed": seed, "spec": dumps_yaml({"name": "prop"}), "label_rule": default_rule().to_yaml()}
    rig = {"mount_poses": mounts, "names": names, "settings": dumps_yaml({"source": "property test"})}
    with DatasetWriter(path, attrs, sequences, rig) as w:
        w.append(frames_cols, beams, np.array(counts))
    return path


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31),
    sensors=st.integers(1, 3),
    frames=st.integers(1, 6),
    jitter=st.booleans(),
    clockwise=st.booleans(),
    two_sequences=st.booleans(),
    max_echoes=st.integers(1, 3),
    storage=st.sampled_from(["mcap", "sqlite3"]),
)
def test_any_dataset_round_trips_through_a_bag(
    seed, sensors, frames, jitter, clockwise, two_sequences, max_echoes, storage
):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ds_path = make_dataset(
            tmp / "d.h5", seed, sensors, frames, jitter, clockwise, two_sequences, max_echoes
        )
        res = export_bag(ds_path, tmp / "bag", storage=storage)
        with open_dataset(ds_path) as ds:
            multi = int(ds.frames["beam_offset"][-1]) > 0 and any(
                int(e.max(initial=0)) > 0 for _, b in ds.iter_scans(64, "echo") for e in b
            )
        topics = [t.replace("/scan/", "/echoes/") for t in res["topics"]] if multi else res["topics"]
        out = import_bag(tmp / "bag", tmp / "back.h5", scans=topics)
        with open_dataset(ds_path) as a, open_dataset(out) as b:
            for c in (
                "t",
                "sequence",
                "index",
                "pose",
                "odom",
                "label",
                "crb_sigma_xy",
                "crb_sigma_yaw",
                "ambiguity",
                "match_error",
                "family",
                "semantic",
                "beam_offset",
            ):
                x, y = a.frames[c], b.frames[c]
                assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), c
            for k in range(len(a)):
                fa, fb = a.frame(k), b.frame(k)
                for c in ("range", "angle", "sensor", "echo", "stamp"):
                    assert np.array_equal(fa[c], fb[c]), (k, c)
                np.testing.assert_allclose(fb["xy"], fa["xy"], atol=1e-4)
            assert b.sensors["names"] == a.sensors["names"]
