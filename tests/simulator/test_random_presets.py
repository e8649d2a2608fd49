"""The random-road and random-indoor presets: what they hold, and a short generation of each."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from scenes.kinds import KIND_CODE
from simulator.factory import generate
from simulator.spec import load_spec, presets
from slamfd.core.dataset import open_dataset


@pytest.mark.parametrize("variant", ["road", "indoor"])
def test_a_random_preset_is_forty_worlds_of_its_variant_apart_from_every_other_preset(variant):
    spec = load_spec(f"random-{variant}")
    assert len(spec.sequences) == 40 and {s.scene for s in spec.sequences} == {"random-world"}
    assert all(s.params == {"variant": variant} for s in spec.sequences)
    assert [s.split for s in spec.sequences] == ["train"] * 32 + ["test"] * 8
    others = {s.seed for name in presets() if name != spec.name for s in load_spec(name).sequences}
    assert not {s.seed for s in spec.sequences} & others
    assert len({s.seed for s in spec.sequences}) == 40


@pytest.mark.parametrize("variant", ["road", "indoor"])
def test_a_random_preset_generates_with_each_worlds_own_sensor_and_primitives(tmp_path, variant):
    spec = load_spec(f"random-{variant}", scale=3 / 60)  # 3 frames a world
    spec = type(spec)(spec.name, spec.seed, spec.sequences[:3], spec.label_rule, spec.source)
    out = tmp_path / "r.h5"
    generate(spec, out, progress=False)
    with open_dataset(out) as ds:
        assert len(ds) == 9
        label = np.asarray(ds.frames["label"])
        assert set(np.unique(label)) <= {-1, 1}
        assert set(np.unique(np.asarray(ds.frames["semantic"]))) == {0}  # objective labels only
        rows = ds.sequences
        sensors = [yaml.safe_load(r["sensor"]) for r in rows]
        params = [yaml.safe_load(r["params"]) for r in rows]
        kinds = np.concatenate([ds.frame(k)["kind"] for k in range(len(ds))])
    for block, p in zip(sensors, params, strict=True):
        assert p["variant"] == variant and p["primitives"]
        assert block["odom_noise"] == p["odom_noise"] and block["range_noise"] == p["range_noise"]
        assert block["rate"] == pytest.approx(p["rate"] / p["subsample"])
    assert len({b["odom_noise"] for b in sensors}) == 3  # drawn per sequence
    assert KIND_CODE["wall"] in kinds or KIND_CODE["pole"] in kinds or KIND_CODE["building"] in kinds
