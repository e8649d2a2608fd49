"""The registry: names, errors that list the valid choices, YAML paths, labels, and ``slamfd scenes``."""

from __future__ import annotations

import numpy as np
import pytest

from scenes import FAMILIES, SceneError, load_scene, make_scene, section_at, semantic_label
from scenes.registry import UNLABELED, list_scenes
from slamfd import cli
from tests.common import ROOT

CONTRACT = (
    "roadside",
    "converging-roadsides",
    "parallel-walls",
    "tunnel",
    "concentric-arcs",
    "repetitive-poles",
    "vegetation",
    "mobile-objects",
    "urban",
    "corridor",
    "office",
    "hall",
    "warehouse-aisles",
    "random-world",
    "plaisir-like",
    "amsterdam-like",
    "kitti01-like",
)


def test_the_registry_holds_exactly_the_contract_names():
    assert tuple(FAMILIES) == CONTRACT
    assert [n for n, f in FAMILIES.items() if f.circuit] == ["plaisir-like", "amsterdam-like", "kitti01-like"]
    for f in FAMILIES.values():
        assert f.description and "\n" not in f.description
        assert f.spec.names[:2] == ("frames", "speed")


def test_an_unknown_family_lists_the_valid_ones():
    with pytest.raises(SceneError) as exc:
        make_scene("tunel")
    assert str(exc.value) == (
        "unknown scene family 'tunel'; valid families: "
        + ", ".join(CONTRACT)
        + "; or give a scene .yaml file"
    )


def test_an_unknown_parameter_lists_the_valid_ones():
    with pytest.raises(SceneError) as exc:
        make_scene("tunnel", widht=3.0)
    assert str(exc.value) == (
        "tunnel: unknown parameter 'widht'; valid parameters: frames, speed, left, right, reflectivity"
    )


@pytest.mark.parametrize(
    "params,message",
    [
        ({"left": -1.0}, "tunnel: params.left: must be > 0, but was -1.0"),
        ({"left": "wide"}, "tunnel: params.left: must be a number, but was 'wide'"),
        ({"frames": 0}, "tunnel: params.frames: must be >= 1, but was 0"),
        ({"frames": 2.5}, "tunnel: params.frames: must be an integer, but was 2.5"),
        ({"reflectivity": float("nan")}, "tunnel: params.reflectivity: must be a finite number, but was nan"),
    ],
)
def test_a_bad_parameter_value_is_named(params, message):
    with pytest.raises(SceneError) as exc:
        make_scene("tunnel", **params)
    assert str(exc.value) == message


def test_bool_and_choice_parameters_are_checked():
    with pytest.raises(SceneError, match=r"^roadside: params.boulder: must be true or false, but was 1$"):
        make_scene("roadside", boulder=1)
    with pytest.raises(SceneError, match=r"^roadside: params.side: must be one of left, right, but was 'up'"):
        make_scene("roadside", side="up")


def test_a_yaml_path_is_loaded():
    path = ROOT / "scenes" / "data" / "my-corridor.yaml"
    for name in (path, str(path)):
        scene = make_scene(name)
        assert scene.name == "my-corridor" and len(scene.static) == 3
    with pytest.raises(SceneError, match="a scene file takes no parameters"):
        make_scene(str(path), frames=3)
    with pytest.raises(SceneError, match=r"missing\.yaml: no such scene file"):
        make_scene("missing.yaml")


def test_seeds_may_be_generators_and_seed_sequences():
    a = make_scene("parallel-walls", seed=np.random.default_rng(11))
    b = make_scene("parallel-walls", seed=11)
    c = make_scene("parallel-walls", seed=np.random.SeedSequence(11))
    assert a.params == b.params == c.params


def test_semantic_labels_of_scenes_without_a_family_and_of_circuits():
    assert semantic_label(load_scene(ROOT / "scenes" / "data" / "my-corridor.yaml")) == UNLABELED
    scene = make_scene("kitti01-like", seed=0, frames=200)
    with pytest.raises(SceneError, match="pass the time t"):
        semantic_label(scene)
    first = scene.params["sections"][0]
    assert semantic_label(scene, 0.0) == first["label"] == FAMILIES[first["family"]].label(first["params"])
    assert section_at(scene, 0.0) == first["family"]
    assert section_at(make_scene("tunnel"), 3.0) == "tunnel"


def test_list_scenes_gives_every_parameter_with_its_range():
    entries = {e["name"]: e for e in list_scenes()}
    assert tuple(entries) == CONTRACT
    params = {name: text for name, text, _ in entries["repetitive-poles"]["params"]}
    assert params["spacing"] == "spacing=logU(1, 25) m"
    assert params["rows"] == "rows=1..2"
    assert {name: text for name, text, _ in entries["roadside"]["params"]}["boulder"] == "boulder=False"


def test_slamfd_scenes_lists_all_twelve(capsys):
    assert cli.main(["scenes"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    for name in CONTRACT:
        (line,) = [ln for ln in lines if ln.startswith(f"  {name} ")]
        assert FAMILIES[name].description in line
    assert "spacing=logU(1, 25) m" in out and "boulder=False" in out
    assert out.index("Scene families:") < out.index("Circuits:") < out.index("kitti01-like")


def test_slamfd_scenes_name_shows_one_line_per_parameter(capsys):
    assert cli.main(["scenes", "tunnel"]) == 0
    out = capsys.readouterr().out
    assert "plaisir-like" not in out and "tunnel" in out
    assert [ln.split()[0] for ln in out.splitlines()[3:]] == [
        "frames=100",
        "speed=10.0",
        "left=U(2.5,",
        "right=U(2.5,",
        "reflectivity=U(0.3,",
    ]


def test_slamfd_scenes_unknown_name_is_one_line_error(capsys):
    assert cli.main(["scenes", "tunel"]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert err.startswith("slamfd scenes: error: unknown scene family 'tunel'; valid families: roadside")
    assert err.count("\n") == 1
