"""The user's guide's own scene is a robot's (issue 19, guide step 3): its scene file carries the
indoor-robot platform, and render draws a robot's body for a single scanner, not the car."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import yaml

from scenes.profiles import PLATFORMS
from scenes.rig import Rig
from simulator.render import body_outline

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide.md"


def test_the_guide_scene_file_carries_the_indoor_robot_platform():
    blocks = re.findall(r"```yaml\n(.*?)```", GUIDE.read_text(), re.S)
    scene = next(yaml.safe_load(b) for b in blocks if "name: my-corridor" in b)
    sensor = scene["sensor"]
    assert len(sensor["mounts"]) == 1
    assert {k: sensor[k] for k in PLATFORMS["indoor-robot"]} == PLATFORMS["indoor-robot"]
    spec = next(yaml.safe_load(b) for b in blocks if "name: corridors" in b)
    families = [s for s in spec["sequences"] if not s["scene"].endswith(".yaml")]
    assert families and all(s.get("platform") == "indoor-robot" for s in families)


def test_render_draws_the_car_for_the_car_rig_and_a_robot_for_one_scanner():
    car = body_outline(Rig.from_dict(None).mounts)
    np.testing.assert_allclose(car, [[3.7, 0.9], [-0.9, 0.9], [-0.9, -0.9], [3.7, -0.9]], atol=1e-12)
    robot = body_outline([[0.2, 0.0, 0.0]])
    np.testing.assert_allclose(
        robot, [[0.35, 0.25], [-0.15, 0.25], [-0.15, -0.25], [0.35, -0.25]], atol=1e-12
    )
