"""The default model's recipe at a reduced size reproduces the shipped decisions (the longest test: a file
of its own, so that ``--dist loadfile`` runs it beside the other files instead of after them)."""

from __future__ import annotations

import numpy as np
import pytest

from detector.learn import load_learning_set, load_model
from detector.learn.predict import DEFAULT_MODEL, DEFAULT_RECIPE


@pytest.mark.slow
def test_the_recipe_at_a_reduced_size_still_reproduces_the_shipped_decisions(tmp_path, tiny_dataset):
    from detector.learn.predict import train_default_model

    retrained = train_default_model(tmp_path / "data", tmp_path / "m.skops", scale=0.03, progress=False)
    assert retrained.trained_on["recipe"] == {**DEFAULT_RECIPE, "scale": 0.03}
    # every preset of the mix at the recipe's share of the reduced scale
    assert retrained.trained_on["path"] == "mixed-x0.03.h5+random-road-x0.3.h5"
    shipped = load_model(DEFAULT_MODEL)
    ls = load_learning_set(tiny_dataset, columns=DEFAULT_RECIPE["columns"])
    agree = np.mean(retrained.predict(ls.X) == shipped.predict(ls.X))
    assert agree >= 0.9  # 96 frames of four families, none of them in the training mix
