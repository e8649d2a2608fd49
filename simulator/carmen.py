"""Reader of real 2D laser logs in the CARMEN format: moved to :mod:`realdata.carmen`, re-exported here so
that ``from simulator.carmen import read_carmen`` keeps working."""

from realdata.carmen import CarmenScan, read_carmen

__all__ = ["CarmenScan", "read_carmen"]
