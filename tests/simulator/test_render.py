import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenes.model import Box, Circle, Volume
from simulator.render import render_png, to_world
from slamfd import cli

from .util import scene, wall_x


def _scene():
    return scene(
        [wall_x(15.0), Circle([5.0, 3.0], 0.4)],
        volumes=[Volume("dust", [[3, -3], [6, -3], [6, -1], [3, -1]])],
        mobile=[Box([4.0, 1.8], [8.0, -6.0, 0.5], [1.0, 0.0])],
        start=(1.0, 2.0, 0.4),
        speed=5.0,
    )


def test_render_png_writes_an_image_and_calls_the_overlay(tmp_path):
    seen = {}

    def overlay(ax, frame, tw):
        seen["world"] = tw(frame.xy)
        seen["frame"] = frame

    out = tmp_path / "s.png"
    f = render_png(_scene(), out, seed=2, frame=1, overlay=overlay)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert seen["frame"] is f and f.index == 1
    # the overlay's to_world puts the wall returns back on the wall x = 15 (exact sensor, sweep distortion
    # only along the motion: at 5 m/s at most 0.12 m)
    w = seen["world"][f.kind == 1]
    assert np.all(np.abs(w[:, 0] - 15.0) < 0.15)


def test_to_world():
    p = to_world(np.array([1.0, 2.0, np.pi / 2]), [[1.0, 0.0], [0.0, 1.0]])
    assert np.allclose(p, [[1.0, 3.0], [0.0, 2.0]])


def test_slamfd_render_cli(tmp_path, capsys):
    y = tmp_path / "s.yaml"
    y.write_text(
        "name: corridor\n"
        "static:\n  - {type: polyline, points: [[-100, 4], [300, 4]], kind: wall}\n"
        "trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 5}\n"
    )
    out = tmp_path / "c.png"
    assert cli.main(["render", str(y), "--frame", "2", "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert "corridor, frame 2" in capsys.readouterr().out
    assert cli.main(["render", "no-such-family", "--out", str(out)]) == cli.EXIT_ERROR
    assert "no-such-family" in capsys.readouterr().err
    # a frame past the trajectory is refused, not drawn empty
    assert cli.main(["render", str(y), "--frame", "5", "--out", str(tmp_path / "late.png")]) == cli.EXIT_ERROR
    assert "frame 5 is outside the trajectory's 5 frames (0 to 4)" in capsys.readouterr().err
    assert not (tmp_path / "late.png").exists()
    # negative frames count from the end, as for a dataset: -1 is frame 4, -6 is before the first
    assert cli.main(["render", str(y), "--frame", "-1", "--out", str(out)]) == 0
    assert "corridor, frame 4 (t = 0.32 s)" in capsys.readouterr().out
    assert cli.main(["render", str(y), "--frame", "-6", "--out", str(out)]) == cli.EXIT_ERROR
    assert "frame -6 is outside the trajectory's 5 frames (0 to 4)" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["render", str(y), "--extent", "-5", "--out", str(out)])


LIBRARY = ("slamfd", "scenes", "simulator", "slam", "realdata", "detector")


def test_library_draws_on_figure_objects_without_pyplot_or_a_backend_switch():
    root = Path(__file__).resolve().parents[2]
    offenders = [
        f"{path.relative_to(root)}: {word}"
        for package in LIBRARY
        for path in sorted((root / package).rglob("*.py"))
        for word in ("matplotlib.pyplot", "matplotlib.use(")
        if word in path.read_text()
    ]
    assert offenders == []


@pytest.mark.slow
def test_render_png_leaves_the_backend_and_pyplot_alone(tmp_path):
    # in a fresh interpreter: the caller's backend stays, and pyplot is never imported
    out = tmp_path / "x.png"
    code = (
        "import sys, matplotlib; matplotlib.use('pdf')\n"
        "from tests.simulator.test_render import _scene\n"
        "from simulator.render import render_png\n"
        f"render_png(_scene(), {str(out)!r}, seed=0, frame=0)\n"
        "print(matplotlib.get_backend(), 'matplotlib.pyplot' in sys.modules)\n"
    )
    root = Path(__file__).resolve().parents[2]
    run = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True)
    assert run.stdout.split() == ["pdf", "False"]
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_frame_without_returns_draws_without_a_legend_warning(tmp_path):
    import warnings

    import yaml

    from detector.overlay import draw
    from simulator.factory import generate
    from simulator.render import render_dataset_png

    (tmp_path / "nothing.yaml").write_text(
        "name: nothing\ntrajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 2}\n"
    )
    (tmp_path / "spec.yaml").write_text(
        yaml.safe_dump({"name": "e", "sequences": [{"scene": "nothing.yaml"}]})
    )
    data = generate(tmp_path / "spec.yaml", tmp_path / "e.h5", progress=False, signals="geometry").path
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib's "No artists with labels found to put in legend"
        rec = render_dataset_png(data, 0, tmp_path / "e.png", overlay=draw)
    assert len(rec["xy"]) == 0 and (tmp_path / "e.png").read_bytes()[:4] == b"\x89PNG"
