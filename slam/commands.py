"""``slamfd slam-eval``: SLAM with and without the failure detector."""

from __future__ import annotations


def register(sub) -> None:
    pass
