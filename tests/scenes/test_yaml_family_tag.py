"""The ``family:`` / ``params:`` provenance of a scene file is checked, not trusted."""

import numpy as np
import pytest

from scenes import make_scene
from scenes.registry import FAMILIES, semantic_label
from scenes.yamlio import dump_scene, load_scene, scene_from_dict
from slamfd.core.errors import SceneError

WALL = [{"type": "polyline", "points": [[-50, 4], [50, 4]]}]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_every_family_scene_round_trips_with_its_tag(tmp_path, name):
    scene = make_scene(name, seed=3, frames=20)
    path = tmp_path / "s.yaml"
    dump_scene(scene, path)
    back = load_scene(path)
    assert back.family == name and set(back.params) == set(scene.params)
    if not FAMILIES[name].circuit:
        assert semantic_label(back) == semantic_label(scene)
    np.testing.assert_array_equal(back.compile().seg, scene.compile().seg)


def test_unknown_family_is_refused():
    with pytest.raises(SceneError, match=r"s\.yaml: family: must be one of roadside, .*but was 'tunel'"):
        scene_from_dict({"family": "tunel", "static": WALL}, "s.yaml")


def test_unknown_family_parameter_is_refused():
    msg = r"s\.yaml: params\.widht: is not a parameter of tunnel \(valid: frames, left, .*but was 3"
    with pytest.raises(SceneError, match=msg):
        scene_from_dict({"family": "tunnel", "params": {"widht": 3}, "static": WALL}, "s.yaml")


def test_family_tag_without_geometry_is_refused():
    with pytest.raises(SceneError, match=r"s\.yaml: family: tags a scene with no static"):
        scene_from_dict({"family": "tunnel"}, "s.yaml")


def test_untagged_scene_needs_no_family():
    scene = scene_from_dict({"static": WALL}, "s.yaml")
    assert scene.family is None and semantic_label(scene) == 0
