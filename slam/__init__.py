"""SLAM with and without the failure detector: the paper's experiment 3 (Table IV, Figure 3) and
detector-gated odometry.

Two real 2D LiDAR odometries behind one interface (:class:`slam.backend.Backend`: frames in, poses out):
``kiss-icp`` (KISS-ICP on the returns at z = 0) and ``small-gicp`` (a small-gicp VGICP scan-to-map
odometry). :func:`detector.experiments.slameval.slam_eval` runs them on a dataset with and without the
detector.
"""

from .backend import Backend, Trajectory, dead_reckoning, run_odometry
from .displacement import displacement_errors, displacements, read_tum, write_tum
from .gicp import SmallGicpBackend, SmallGicpConfig, pair_registration
from .kiss import KissIcpBackend, KissIcpConfig
from .metrics import TABLE4_COLUMNS, TOLERANCES_CM, ape_rmse, keep_rule, kept_curve, precision_recall, table4

#: Backends by name (an explicit registry): name -> class taking its config (default config if none).
BACKENDS = {"kiss-icp": KissIcpBackend, "small-gicp": SmallGicpBackend}

__all__ = [
    "BACKENDS",
    "Backend",
    "KissIcpBackend",
    "KissIcpConfig",
    "SmallGicpBackend",
    "SmallGicpConfig",
    "TABLE4_COLUMNS",
    "TOLERANCES_CM",
    "Trajectory",
    "ape_rmse",
    "dead_reckoning",
    "displacement_errors",
    "displacements",
    "keep_rule",
    "kept_curve",
    "pair_registration",
    "precision_recall",
    "read_tum",
    "run_odometry",
    "table4",
    "write_tum",
]
