"""Fixtures of the decision tests: one tiny labeled dataset made by the factory, shared by the modules."""

from __future__ import annotations

import pytest

#: Two environments (one train, one test) of two failure and two favorable families, 12 frames each.
TINY_SPEC = {
    "name": "tiny",
    "seed": 5,
    "sequences": [
        {"scene": fam, "frames": 12, "split": split, "name": f"{fam}-{i}", **({"params": p} if p else {})}
        for fam, p in (
            ("tunnel", None),
            ("urban", None),
            ("parallel-walls", None),
            ("converging-roadsides", None),
        )
        for i, split in enumerate(("train", "test"))
    ],
}


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """Path of a described 96-frame dataset with a train and a test split (environments disjoint), built
    once for the xdist workers (about 5 s of CPU each; the tests only read it)."""
    from detector.describe import describe_dataset
    from simulator.factory import generate
    from tests.common import built_once

    def build(folder):
        generate(TINY_SPEC, folder / "tiny.h5", progress=False)
        describe_dataset(folder / "tiny.h5")

    return built_once(tmp_path_factory, "tiny", build) / "tiny.h5"
