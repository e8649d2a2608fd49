"""The quickstart's example drawings re-simulate a stored frame: with the dataset's own noise draw."""

from __future__ import annotations

import numpy as np
import pytest

from detector.experiments.quickstart import _scenes_of
from simulator.factory import generate
from simulator.render import render_frame
from slamfd.core.dataset import open_dataset
from tests.common import TINY_SPEC


@pytest.mark.parametrize("noise_seed", [None, 7])
def test_a_redrawn_frame_is_the_stored_frame_for_any_noise_seed(tmp_path, noise_seed):
    spec = dict(TINY_SPEC, noise_seed=noise_seed) if noise_seed is not None else TINY_SPEC
    path = tmp_path / "d.h5"
    generate(spec, path, progress=False, signals="geometry")
    with open_dataset(path) as ds:
        scene_of = _scenes_of(ds)
        index = np.asarray(ds.frames["index"])
        for row in (0, len(ds) - 1):
            i_seq = int(ds.frames["sequence"][row])
            scene, seed = scene_of(i_seq)
            _, frame = render_frame(scene, seed, int(index[row]))
            stored = np.asarray(ds.frame(row)["xy"], dtype=np.float64)
            # the stored beams are float32: the same frame to their precision, another draw is centimetres off
            assert stored.shape == frame.xy.shape
            np.testing.assert_allclose(stored, frame.xy, atol=1e-3)
