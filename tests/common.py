"""Canonical fixtures shared by the test modules."""

from __future__ import annotations

import fcntl
import os
import shutil
from pathlib import Path

import pytest

from slamfd import cli

ROOT = Path(__file__).resolve().parents[1]
CARMEN = ROOT.parent / "shared" / "data" / "carmen"

#: A two-sequence spec that generates in seconds (parallel walls, then urban in the test split).
TINY_SPEC = {
    "name": "tiny",
    "sequences": [
        {"scene": "parallel-walls", "frames": 5, "seed": 3},
        {"scene": "urban", "frames": 4, "split": "test"},
    ],
    "label_rule": {"match_translation": 0.15, "match_rotation_deg": 1.0},
}


def dataset_arrays(path, spec: bool = False) -> dict:
    """Every array of a dataset: frame columns, each beam column concatenated over frames, the sequence
    table, and with ``spec`` the stored spec YAML."""
    import numpy as np

    from slamfd.core.dataset import BEAM_COLUMNS, open_dataset

    with open_dataset(path) as ds:
        out = {f"frames/{c}": ds.frames[c].copy() for c in ds.frames}
        for c in BEAM_COLUMNS:
            out[f"beams/{c}"] = np.concatenate([ds.frame(k)[c] for k in range(len(ds))])
        out["sequences"] = ds.sequences
        if spec:
            out["spec"] = str(ds.attrs["spec"])
    return out


def cli_error(capsys, argv) -> str:
    """Run ``slamfd argv``; assert exit 2 and one stderr line without a traceback; return that line."""
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def cli_usage_error(capsys, argv) -> str:
    """Run ``slamfd argv``; assert argparse's exit 2; return the last stderr line (the error)."""
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    return capsys.readouterr().err.strip().splitlines()[-1]


def built_once(tmp_path_factory, name: str, build) -> Path:
    """Run ``build(folder)`` once in a test run and return the folder, shared by every xdist worker.

    The first worker to ask builds it under a file lock while the others wait; a folder whose build
    failed is built again. The tests must only read what is in it (a session fixture gives the same
    folder to every test of a worker anyway). Without xdist it is a folder of this run's temporary root.
    """
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the run's root, above the workers' popen-gw<N> folders
    folder, done = root / name, root / f"{name}.done"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir()
            build(folder)
            done.touch()
    return folder
