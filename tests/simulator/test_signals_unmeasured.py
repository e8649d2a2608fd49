"""What a simulated frame's label signals are where they cannot all be measured, as docs/labels.md and
docs/dataset-layout.md say (issue 19): frame 0 has a map from the pre-roll, so its signals are finite; an
empty scan has the capped crb, no ambiguity (NaN) and, as its match error, the odometry prior's error."""

from __future__ import annotations

import numpy as np
import pytest

from simulator.factory import generate
from slam.match import pose_error, relative
from slamfd.core.dataset import open_dataset
from slamfd.core.observability import SIGMA_CAP

EMPTY = """\
name: empty-field
static:
  - {type: polyline, points: [[-300, 900], [300, 900]], kind: wall}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 4}
"""


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    d = tmp_path_factory.mktemp("unmeasured")
    (d / "empty.yaml").write_text(EMPTY)
    spec = {
        "name": "unmeasured",
        "sequences": [
            {"scene": str(d / "empty.yaml"), "frames": 4, "seed": 1},
            {"scene": "tunnel", "frames": 4, "seed": 2},
        ],
    }
    generate(spec, d / "u.h5", progress=False, signals="geometry")
    with open_dataset(d / "u.h5") as ds:
        f = ds.frames
        return {
            "returns": [len(ds.frame(k)["xy"]) for k in range(len(ds))],
            **{
                k: np.asarray(f[k])
                for k in ("pose", "odom", "crb_sigma_xy", "ambiguity", "match_error", "label")
            },
        }


def test_frame_zero_has_finite_signals_from_the_preroll(data):
    k = 4  # frame 0 of the tunnel sequence
    assert data["returns"][k] > 1000
    assert np.isfinite(data["crb_sigma_xy"][k]) and np.isfinite(data["ambiguity"][k])
    assert np.all(np.isfinite(data["match_error"][k]))


def test_an_empty_scan_has_the_capped_crb_no_ambiguity_and_the_prior_error(data):
    assert data["returns"][:4] == [0, 0, 0, 0]
    assert np.all(data["crb_sigma_xy"][:4] == SIGMA_CAP) and np.all(np.isnan(data["ambiguity"][:4]))
    assert np.all(data["label"][:4] == -1)  # nothing constrains the pose: a failure
    P, O = data["pose"], data["odom"]
    for k in range(1, 4):  # the matcher, given no return, keeps the odometry prior
        want = pose_error(relative(P[k - 1], P[k]), relative(O[k - 1], O[k]))
        np.testing.assert_allclose(data["match_error"][k], want, rtol=0, atol=1e-12)
