"""Canonical fixtures shared by the test modules."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CARMEN = ROOT.parent / "shared" / "data" / "carmen"
