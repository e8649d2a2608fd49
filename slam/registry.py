"""The SLAM backends by name (an explicit registry, :data:`slam.BACKENDS`)."""

from .gicp import SmallGicpBackend
from .kiss import KissIcpBackend

#: Backends by name: name -> class taking its config (default config if none).
BACKENDS = {"kiss-icp": KissIcpBackend, "small-gicp": SmallGicpBackend}
