"""SLAM with and without the failure detector: the paper's experiment 3 (Table IV, Figure 3) and
detector-gated odometry.

Two real 2D LiDAR odometries behind one interface (:class:`slam.backend.Backend`: frames in, poses out):
``kiss-icp`` (KISS-ICP on the returns at z = 0) and ``small-gicp`` (a small-gicp VGICP scan-to-map
odometry). :func:`detector.experiments.slameval.slam_eval` runs them on a dataset with and without the
detector.
"""

from slamfd.core.lazy import lazy_exports

#: The backends' names, in :data:`BACKENDS` order (light: the ``slamfd slam-eval`` command line offers them
#: without importing the backends).
BACKEND_NAMES = ("kiss-icp", "small-gicp")

__all__ = [
    "BACKENDS",
    "BACKEND_NAMES",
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

#: The public names are imported on first use (:mod:`slamfd.core.lazy`): ``import slam.match`` (the
#: simulator's reference matcher) loads neither KISS-ICP nor the metrics.
lazy_exports(
    __name__,
    {
        "BACKENDS": ".registry",
        **dict.fromkeys(("Backend", "Trajectory", "dead_reckoning", "run_odometry"), ".backend"),
        **dict.fromkeys(("displacement_errors", "displacements", "read_tum", "write_tum"), ".displacement"),
        **dict.fromkeys(("SmallGicpBackend", "SmallGicpConfig", "pair_registration"), ".gicp"),
        **dict.fromkeys(("KissIcpBackend", "KissIcpConfig"), ".kiss"),
        **dict.fromkeys(
            ("TABLE4_COLUMNS", "TOLERANCES_CM", "ape_rmse", "keep_rule", "kept_curve", "precision_recall"),
            ".metrics",
        ),
        "table4": ".metrics",
    },
)
