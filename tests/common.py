"""Canonical fixtures shared by the test modules."""

from __future__ import annotations

from pathlib import Path

import pytest

from slamfd import cli

ROOT = Path(__file__).resolve().parents[1]
CARMEN = ROOT.parent / "shared" / "data" / "carmen"


def cli_error(capsys, argv) -> str:
    """Run ``slamfd argv``; assert exit 2 and one stderr line without a traceback; return that line."""
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def cli_usage_error(capsys, argv) -> str:
    """Run ``slamfd argv``; assert argparse's exit 2; return the last stderr line (the error)."""
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    return capsys.readouterr().err.strip().splitlines()[-1]
