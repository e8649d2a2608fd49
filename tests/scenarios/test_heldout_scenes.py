"""The held-out car scenes of ``benchmarks/heldout_scenes/`` (read by ``benchmarks/heldout_car.py``).

The scenes are held out from every training and tuning run; these tests only check that they are what
the benchmark says: valid scene files of the five-Lux car, one a Figure 1 reading, whose objective labels
give that reading. No detector is run here.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "benchmarks" / "heldout_scenes"


def _benchmark():
    spec = importlib.util.spec_from_file_location("heldout_car", ROOT / "benchmarks" / "heldout_car.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_heldout_scene_file_has_a_reading_and_loads_on_the_car_rig():
    from scenes import load_scene

    expected = _benchmark().EXPECTED
    assert sorted(expected) == sorted(p.stem for p in SCENES.glob("*.yaml"))
    assert len(expected) >= 10 and set(expected.values()) == {-1, 1}
    for stem in expected:
        scene = load_scene(SCENES / f"{stem}.yaml")
        assert scene.name == f"heldout-{stem}"
        assert scene.trajectory.frames == 40
        assert not scene.sensor  # the default five-Lux rig


def test_the_spec_holds_one_test_sequence_a_scene_in_order(tmp_path):
    import yaml

    mod = _benchmark()
    spec = yaml.safe_load(mod.spec_text(seed=3, frames=5))
    assert spec["seed"] == 3
    assert [s["name"] for s in spec["sequences"]] == list(mod.EXPECTED)
    assert {s["split"] for s in spec["sequences"]} == {"test"}
    assert {s["frames"] for s in spec["sequences"]} == {5}


def test_the_report_counts_agreement_per_scene_and_overall():
    mod = _benchmark()
    n = len(mod.EXPECTED)
    seq = np.repeat(np.arange(n), 2)  # two frames a scene
    exp = np.repeat(np.array(list(mod.EXPECTED.values())), 2)
    label = exp.copy()
    decision = exp.copy()
    decision[0] = -decision[0]  # the first scene's first frame decided wrong
    rows = mod.report(seq, label, decision)
    first = next(iter(mod.EXPECTED))
    assert rows[first]["model"] == 0.5 and rows[first]["labels"] == 1.0
    assert rows["overall"]["model"] == pytest.approx(1 - 1 / (2 * n)) and rows["overall"]["frames"] == 2 * n


@pytest.mark.slow
@pytest.mark.parametrize("stem", sorted(p.stem for p in SCENES.glob("*.yaml")))
def test_the_objective_labels_give_the_scenes_figure1_reading(stem):
    from simulator.scenarios import scene_case

    expected = _benchmark().EXPECTED[stem]
    case = scene_case(SCENES / f"{stem}.yaml", expected=expected, frames=12, seed=0)
    assert np.mean(case.labels == expected) >= 0.9, f"{stem}: labels {case.labels.tolist()}"
