"""The default model's recipe at a reduced size reproduces the shipped decisions.

The recipe is retrained from the stored descriptors of its datasets at the scale 0.03
(:mod:`tests.detector.recipe_data`: 1,416 frames, about 190 CPU-s to generate and describe); the first test
generates and describes one short sequence of every scene of them again, which must give the stored rows,
so that a change of the simulator, the labels or the descriptors cannot leave the stored file behind.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from detector.learn import load_learning_set, load_model
from detector.learn.data import expand_columns, spec_hash
from detector.learn.predict import DEFAULT_MODEL, DEFAULT_RECIPE, train_default_model
from detector.rules import FAILURE, FAVORABLE
from tests.detector import recipe_data

REMAKE = "remake it: python -m tests.detector.recipe_data DATA_DIR"


@pytest.fixture(scope="module")
def stored():
    return recipe_data.load()


@pytest.mark.slow
def test_the_stored_descriptors_are_those_of_the_recipes_datasets_today(tmp_path, stored):
    from simulator.factory import generate
    from simulator.spec import load_spec
    from slamfd.core.dataset import DATASET_REVISION

    sets, presets, _, revision, scale = stored
    assert revision == DATASET_REVISION, f"{recipe_data.STORED.name} holds revision {revision}; {REMAKE}"
    assert [p for p, _ in recipe_data.recipe_datasets(scale)] == presets
    for ls, (preset, size) in zip(sets, recipe_data.recipe_datasets(scale), strict=True):
        spec = load_spec(preset, seed=DEFAULT_RECIPE["seed"], scale=size)
        # the dataset the recipe generates today is made from the stored one's spec
        assert ls.spec_hash == spec_hash(spec.to_yaml()), f"the preset {preset} changed; {REMAKE}"
        assert ls.path == f"{preset}-x{size:g}.h5"
        shortest = {}
        for s in spec.sequences:  # one sequence of every scene, the shortest
            if s.scene not in shortest or s.frames < shortest[s.scene].frames:
                shortest[s.scene] = s
        sample = dataclasses.replace(spec, sequences=list(shortest.values()))
        # the geometry signals: the stored labels read nothing else (another reading would fail to apply),
        # and the columns never read the backends' aberrance
        generate(sample, tmp_path / f"{preset}.h5", progress=False, signals="geometry")
        again = load_learning_set(tmp_path / f"{preset}.h5", physics=True, registration=True, scanshape=True)
        assert again.columns == ls.columns, REMAKE
        for name in shortest.values():
            mine = again.sequence_names[again.groups] == name.name
            theirs = ls.sequence_names[ls.groups] == name.name
            assert mine.sum() == theirs.sum() == name.frames
            np.testing.assert_array_equal(again.y[mine], ls.y[theirs], err_msg=f"{name.name}; {REMAKE}")
            np.testing.assert_allclose(
                again.X[mine], ls.X[theirs], rtol=1e-9, atol=1e-12, err_msg=f"{name.name}; {REMAKE}"
            )


@pytest.mark.slow
def test_the_recipe_retrained_from_them_reproduces_the_shipped_decisions(tmp_path, stored, tiny_dataset):
    sets, _, rig, _, scale = stored
    retrained = train_default_model(
        tmp_path / "data", tmp_path / "m.skops", scale=scale, progress=False, learning_sets=sets, rig=rig
    )
    assert not (tmp_path / "data").exists()  # nothing generated
    assert retrained.trained_on["recipe"] == {**DEFAULT_RECIPE, "scale": scale}
    # every preset of the mix at the recipe's share of the reduced scale
    assert retrained.trained_on["path"] == "mixed-x0.03.h5+random-road-x0.3.h5"
    shipped = load_model(DEFAULT_MODEL)
    # the shipped model's columns, learner, hyper-parameters, rule, threshold and rig
    assert retrained.columns == shipped.columns == tuple(expand_columns(DEFAULT_RECIPE["columns"]))
    assert retrained.params == shipped.params
    assert repr(retrained.estimator) == repr(shipped.estimator)
    assert retrained.trained_on["rig"] == shipped.trained_on["rig"]

    # decisions on frames the recipe never trained on: the environments of the test splits (318 frames of
    # every family of the mix), and 96 frames of four families that are not in the mix
    held = np.vstack([ls.select(shipped.columns).X[ls.split == "test"] for ls in sets])
    tiny = load_learning_set(tiny_dataset, columns=DEFAULT_RECIPE["columns"]).X
    for X in (held, tiny):
        assert np.mean(retrained.predict(X) == shipped.predict(X)) >= 0.9
    # the file written is the model returned
    np.testing.assert_array_equal(load_model(tmp_path / "m.skops").predict(held), retrained.predict(held))

    # the rule: a frame whose odometry gap exceeds k fails, whatever the learner says; at k it does not
    gate = DEFAULT_RECIPE["gate"]
    g = list(shipped.columns).index(gate["column"])
    assert (held[:, g] > gate["k"]).any() and not (held[:, g] > gate["k"]).all()
    over, at = held.copy(), held.copy()
    over[:, g], at[:, g] = 1.01 * gate["k"], gate["k"]
    for model in (retrained, shipped):
        assert np.all(model.predict(over) == FAILURE)
        assert np.any(model.predict(at) == FAVORABLE)
