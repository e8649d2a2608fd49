"""Figure 1 expectations on the scene families of :mod:`scenes` (the generators the datasets use).

Same majority rule as ``test_figure1.py``: at least 80 % of a 25-frame sequence carries the expected label.
The sequences are simulated and labeled by the kit's ``slamfd_scene`` fixture (:mod:`simulator.testing`).
Each case pins the family parameters that make it the Figure 1 case (for example the spacing of the
poles against the 2.9 m prior window) and leaves the rest to the family's random draw.
"""

from __future__ import annotations

import numpy as np
import pytest

from scenes import make_scene
from scenes.registry import semantic_label

MAJORITY = 0.8
FRAMES = 25

#: case -> (family, parameters, expected label)
FAMILY_CASES = {
    "roadside": ("roadside", {"boulder": False}, -1),
    "roadside-boulder": ("roadside", {"boulder": True, "boulder_spacing": 30.0}, 1),
    "converging-roadsides": ("converging-roadsides", {"angle": 15.0}, 1),
    "parallel-walls": ("parallel-walls", {}, -1),
    "tunnel": ("tunnel", {}, -1),
    "concentric-arcs": ("concentric-arcs", {}, -1),
    "poles-close": ("repetitive-poles", {"spacing": 2.0, "rows": 2, "roadside": False}, -1),
    "poles-wide": ("repetitive-poles", {"spacing": 15.0, "rows": 2, "roadside": False}, 1),
    "vegetation": ("vegetation", {}, -1),
    "dense-traffic": ("mobile-objects", {"static_in_range": False, "traffic": 60.0}, -1),
    "urban": ("urban", {}, 1),
    # indoor families (robot speed 1 m/s); the pillarless hall and close warehouse uprights are left out:
    # with the default Lux rig their objective labels disagree with their Figure 1 readings
    "corridor": ("corridor", {}, -1),
    "corridor-flush-doors": ("corridor", {"doors": True}, -1),
    # recessed doors fix the position along the corridor, unless they repeat within the prior reach
    # (the default pitch of 2.2-2.8 m, inside the car prior's 2.97 m at 1 m/s): a shift by one pitch
    "corridor-recessed-doors": ("corridor", {"doors": True, "door_depth": 0.05, "door_spacing": 3.5}, 1),
    "corridor-recessed-doors-close": (
        "corridor",
        {"doors": True, "door_depth": 0.05, "door_spacing": 2.4},
        -1,
    ),
    "office": ("office", {}, 1),
    "hall-pillars": ("hall", {"pillars": True}, 1),
    "warehouse-wide": ("warehouse-aisles", {"spacing": 3.5}, 1),
}


@pytest.mark.parametrize("case", list(FAMILY_CASES))
def test_family_case_gets_expected_label(case, slamfd_scene):
    family, params, expected = FAMILY_CASES[case]
    scene = make_scene(family, seed=1, **params)
    kit = slamfd_scene(scene, expected=expected, frames=FRAMES, seed=0)
    labels = kit.labels
    assert len(labels) == FRAMES and kit.expected == expected
    share = np.mean(labels == expected)
    assert share >= MAJORITY, f"{case} ({family} {params}): {share:.0%} of frames labeled {expected:+d}"
    # the objective label agrees with the family's semantic (Figure 1) label
    assert semantic_label(scene) == expected
