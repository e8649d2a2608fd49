"""The descriptors of the default recipe's datasets at a reduced scale, stored for
``test_default_recipe.py``: the recipe is retrained from them instead of generating and describing
1,416 frames in every run (about 190 CPU-s).

Remake the file after a change that moves a descriptor or a label of those datasets (the test says so)::

    python -m tests.detector.recipe_data /tmp/recipe-data

It generates the recipe's presets at :data:`SCALE` into that folder (reused when they are there), computes
every descriptor column of every frame and writes :data:`STORED`.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

#: The recipe's scale of the stored datasets (mixed at 0.03 and random-road at 0.3).
SCALE = 0.03
#: The stored descriptors (every column of every frame of each dataset, both splits).
STORED = Path(__file__).with_name("data") / f"default-recipe-x{SCALE:g}.npz"
_TEXT = ("name", "path", "spec_hash", "config_yaml")


def recipe_datasets(scale: float = SCALE) -> list[tuple[str, float]]:
    """``(preset, size)`` of every dataset of :data:`detector.learn.predict.DEFAULT_RECIPE` at ``scale``."""
    from detector.learn.predict import DEFAULT_RECIPE, _preset_entry

    out = []
    for entry in DEFAULT_RECIPE["presets"]:
        preset, factor = _preset_entry(entry)
        out.append((preset, round(scale * factor, 9)))
    return out


def build(data_dir, out=STORED, scale: float = SCALE) -> Path:
    """Generate and describe the recipe's datasets at ``scale`` in ``data_dir`` and store every descriptor
    column of them in ``out`` (``.npz``); returns ``out``."""
    from detector.experiments.paper import ensure_dataset
    from detector.learn import load_learning_set
    from detector.learn.predict import DEFAULT_RECIPE, _common_rig
    from slamfd.core.dataset import DATASET_REVISION

    arrays: dict[str, np.ndarray] = {}
    paths = []
    for i, (preset, size) in enumerate(recipe_datasets(scale)):
        path = ensure_dataset(preset, data_dir, size, DEFAULT_RECIPE["seed"], progress=False)
        ls = load_learning_set(path, physics=True, registration=True, scanshape=True)
        ls = replace(ls, path=path.name)  # not this machine's folder
        arrays.update(
            {
                f"{i}_X": ls.X,
                f"{i}_y": ls.y,
                f"{i}_groups": ls.groups,
                f"{i}_columns": np.array(ls.columns, dtype=str),
                f"{i}_sequence_names": np.array(ls.sequence_names, dtype=str),
                f"{i}_family": np.array(ls.family, dtype=str),
                f"{i}_split": np.array(ls.split, dtype=str),
                f"{i}_preset": np.array(preset),
                **{f"{i}_{k}": np.array(getattr(ls, k)) for k in _TEXT},
            }
        )
        paths.append(path)
    arrays["rig"] = np.array(json.dumps(_common_rig(paths)))
    arrays["revision"] = np.array(DATASET_REVISION)
    arrays["scale"] = np.array(scale)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out, **arrays)
    return out


def load(path=STORED):
    """The stored sets: ``(learning sets, one per dataset in the recipe's order, presets, rig dict, dataset
    revision, scale)``."""
    from detector.learn.data import LearningSet

    sets, presets = [], []
    with np.load(path, allow_pickle=False) as z:
        i = 0
        while f"{i}_X" in z:
            sets.append(
                LearningSet(
                    X=z[f"{i}_X"],
                    y=z[f"{i}_y"].astype(np.int64),
                    columns=tuple(str(c) for c in z[f"{i}_columns"]),
                    groups=z[f"{i}_groups"].astype(np.int64),
                    sequence_names=z[f"{i}_sequence_names"].astype(object),
                    family=z[f"{i}_family"].astype(object),
                    split=z[f"{i}_split"].astype(object),
                    **{k: str(z[f"{i}_{k}"]) for k in _TEXT},
                )
            )
            presets.append(str(z[f"{i}_preset"]))
            i += 1
        return sets, presets, json.loads(str(z["rig"])), int(z["revision"]), float(z["scale"])


if __name__ == "__main__":
    print(build(sys.argv[1] if len(sys.argv) > 1 else "recipe-data"))
