"""Progress display: ``generate`` and ``describe`` draw their bar the same way, on a terminal only."""

from __future__ import annotations

import io
import sys

import pytest

from simulator.factory import generate
from slamfd.core.progress import progress_bar

SPEC = {"name": "bar", "sequences": [{"scene": "parallel-walls", "frames": 3, "seed": 3}]}


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_no_bar_into_a_pipe_or_a_file_nor_when_switched_off(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert progress_bar(10, "x") is None
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert progress_bar(10, "x", enabled=False) is None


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
    out = tmp_path / "d.h5"
    generate(SPEC, out, progress=True)
    drew_generate = "generate" in stream.getvalue()
    describe_dataset(out, progress=True)
    drew_describe = "describe" in stream.getvalue()
    assert drew_generate == drew_describe == terminal
