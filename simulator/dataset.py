"""The dataset format, re-exported: its home is :mod:`slamfd.core.dataset` (``from simulator.dataset import
open_dataset`` keeps working)."""

from slamfd.core import dataset as _impl
from slamfd.core.dataset import *  # noqa: F403


def __getattr__(name: str):
    return getattr(_impl, name)
