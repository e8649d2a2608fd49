"""simulate() inputs (issue 11): a family name or a path, and no frames past the end of a route."""

from __future__ import annotations

import numpy as np
import pytest

from scenes import make_scene, scene_from_dict
from simulator import Simulator, simulate
from simulator.render import render_frame
from slamfd.core.errors import SceneError

ROUTE = {
    "static": [{"type": "polyline", "points": [[-50, 4], [50, 4]]}],
    "trajectory": {"type": "waypoints", "points": [[0, 0], [8, 0]], "speed": 10.0, "frames": 11},
}


def test_simulate_takes_a_family_name_or_a_path(tmp_path):
    by_name = next(simulate("tunnel", seed=3, frames=1))
    by_scene = next(simulate(make_scene("tunnel", seed=3), seed=3, frames=1))
    np.testing.assert_array_equal(by_name.xy, by_scene.xy)
    path = tmp_path / "route.yaml"
    import yaml

    path.write_text(yaml.safe_dump(ROUTE))
    assert len(list(simulate(path, frames=2))) == 2
    assert len(list(simulate(str(path), frames=2))) == 2
    with pytest.raises(TypeError, match="takes a Scene, a family name or a scene file path, not int"):
        simulate(12)
    with pytest.raises(SceneError, match="unknown"):
        simulate("tunel")


def test_frames_past_the_end_of_a_route_are_refused_by_simulate_and_render_alike():
    scene = scene_from_dict(ROUTE, "route.yaml")
    # 8 m at 10 m/s, 12.5 Hz: 0.8 m a frame, frames 0 .. 10 on the route
    assert Simulator(scene).route_frames == 11
    assert len(list(simulate(scene, frames=11))) == 11
    with pytest.raises(
        SceneError,
        match=r"route\.yaml: frame 11 is past the end of the waypoint route "
        r"\(8\.0 m .* frames 0 to 10\)",
    ):
        simulate(scene, frames=12)
    with pytest.raises(SceneError, match="past the end"):
        simulate(scene, start=20, frames=1)
    with pytest.raises(SceneError, match="outside the trajectory's 11 frames"):
        render_frame(scene, frame=11)
    # a line has no end
    line = make_scene("tunnel", seed=0, frames=2)
    assert Simulator(line).route_frames is None
    assert len(list(simulate(line, frames=5))) == 5
