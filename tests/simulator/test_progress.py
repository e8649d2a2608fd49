"""Progress display: ``generate`` and ``describe`` draw their bar the same way on a terminal, and print
plain lines every few seconds anywhere else."""

from __future__ import annotations

import io
import sys

import pytest

from simulator.factory import generate
from slamfd.core.progress import LINE_INTERVAL, LineProgress, progress_bar

SPEC = {"name": "bar", "sequences": [{"scene": "parallel-walls", "frames": 3, "seed": 3}]}


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_lines_into_a_pipe_or_a_file_and_nothing_when_switched_off(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert isinstance(progress_bar(10, "x"), LineProgress)
    assert progress_bar(10, "x", enabled=False) is None
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert progress_bar(10, "x", enabled=False) is None
    assert not isinstance(progress_bar(10, "x"), LineProgress)  # a tqdm bar


class _Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_lines_come_every_interval_and_at_the_end():
    out, clock = io.StringIO(), _Clock()
    p = LineProgress(2000, "generate", out, initial=250, interval=5.0, clock=clock)
    for t, n in ((1.0, 250), (4.9, 250), (5.0, 250), (7.0, 250), (10.5, 250), (12.0, 500)):
        clock.t = 100.0 + t
        p.update(n)
    clock.t = 113.4
    p.close()
    p.close()  # once only
    assert out.getvalue().splitlines() == [
        "generate: 1000/2000 frames (50 %), 5 s",
        "generate: 1500/2000 frames (75 %), 10 s",
        "generate: 2000/2000 frames in 13 s",
    ]
    assert LINE_INTERVAL == 5.0


def test_quick_work_prints_no_line():
    out, clock = io.StringIO(), _Clock()
    p = LineProgress(1, "describe x.h5", out, clock=clock)
    clock.t += 0.5
    p.update(1)
    p.close()
    assert out.getvalue() == ""


def test_a_bar_on_a_terminal_counts_from_its_initial_value(monkeypatch):
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    bar = progress_bar(10, "generate", initial=4)
    bar.update(6)
    bar.close()
    text = term.getvalue()
    assert "generate" in text and "40%" in text and "100%" in text  # unit_scale: 4.00/10.0


@pytest.mark.parametrize("terminal", [False, True])
def test_generate_and_describe_behave_the_same(terminal, tmp_path, monkeypatch):
    from detector.describe import describe_dataset

    stream = _Terminal() if terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    if not terminal:  # every update is a line
        monkeypatch.setattr("slamfd.core.progress.LINE_INTERVAL", 0.0)
    out = tmp_path / "d.h5"
    generate(SPEC, out, progress=True)
    drew_generate = "generate" in stream.getvalue()
    describe_dataset(out, progress=True)
    drew_describe = "describe" in stream.getvalue()
    assert drew_generate and drew_describe
    if not terminal:
        lines = stream.getvalue().splitlines()
        assert "\r" not in stream.getvalue()
        for desc in ("generate", "describe d.h5"):
            mine = [line for line in lines if line.startswith(f"{desc}: ")]
            assert mine[0].startswith(f"{desc}: 3/3 frames (100 %), ") and mine[0].endswith(" s"), lines
            assert mine[-1].startswith(f"{desc}: 3/3 frames in "), lines
