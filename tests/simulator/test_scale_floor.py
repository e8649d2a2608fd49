"""A --scale small enough to hit the floor of one frame a sequence is said, with the floor (issue 19)."""

from __future__ import annotations

import warnings

import pytest

from simulator.spec import MIN_SEQUENCE_FRAMES, load_spec
from slamfd.cli import main
from slamfd.core.errors import SlamfdWarning

SPEC = {
    "name": "floor",
    "sequences": [
        {"scene": "tunnel", "frames": 40, "seed": 1},
        {"scene": "roadside", "frames": 400, "seed": 2},
    ],
}


def test_a_scale_below_the_floor_warns_naming_it():
    with pytest.warns(SlamfdWarning) as caught:
        spec = load_spec(SPEC, scale=0.01)  # 0.4 -> 1 frame (the floor), 4 frames
    assert [s.frames for s in spec.sequences] == [MIN_SEQUENCE_FRAMES, 4] and MIN_SEQUENCE_FRAMES == 1
    (w,) = caught
    assert str(w.message) == (
        "scale 0.01: 1 of 2 sequences would get fewer than 1 frame; each keeps the floor of 1 frame a "
        "sequence, so the dataset has 5 frames, not 4.4: a smaller scale gives no smaller dataset"
    )


def test_a_scale_above_the_floor_says_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert [s.frames for s in load_spec(SPEC, scale=0.05).sequences] == [2, 20]
        assert [s.frames for s in load_spec(SPEC, scale=1.0).sequences] == [40, 400]


@pytest.mark.slow
def test_the_command_line_shows_it_as_one_warning_line(tmp_path, capsys):
    import yaml

    (tmp_path / "floor.yaml").write_text(yaml.safe_dump(SPEC))
    out = tmp_path / "f.h5"
    assert (
        main(["generate", str(tmp_path / "floor.yaml"), "--scale", "0.01", "--out", str(out), "--quiet"]) == 0
    )
    err = capsys.readouterr().err.splitlines()
    assert [line for line in err if line.startswith("slamfd: warning: scale ")] == [
        "slamfd: warning: scale 0.01: 1 of 2 sequences would get fewer than 1 frame; each keeps the floor of "
        "1 frame a sequence, so the dataset has 5 frames, not 4.4: a smaller scale gives no smaller dataset"
    ]
