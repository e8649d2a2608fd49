"""The interface every SLAM backend implements: frames in, poses out, with an optional gate.

A backend is a 2D LiDAR odometry. It is fed one frame at a time with

- the scan: returns (N, 2), metres, in the vehicle frame at the scan's reference time;
- the wheel-odometry increment: the odometry pose of this frame in the odometry pose of the previous
  one, (3,) = (dx, dy, dyaw), metres and radians;
- ``use_scan``: False on a frame that the failure detector flags. The backend then does not run its scan
  matcher: the pose follows the wheel odometry and the map is not updated (*detector-gated odometry*).

and it answers with its estimate of the vehicle pose (3,) in the world frame. :func:`run_odometry` drives
a backend over a whole sequence and times each frame.

Backends are registered by name in :data:`BACKENDS` (``kiss-icp``, ``small-gicp``); each has a typed
config dataclass whose fields are documented and written beside the results (:meth:`Backend.describe`).
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass, fields

import numpy as np

from slamfd.core.errors import InputError
from slamfd.core.poses import compose, relative


@dataclass(frozen=True)
class Trajectory:
    """The output of one odometry run.

    Attributes
    ----------
    poses : (F, 3) float64, the estimated vehicle pose (x, y, yaw) of every frame, world frame.
    seconds : (F,) float64, the wall time the backend spent on each frame.
    used_scan : (F,) bool, whether the scan matcher updated the pose on that frame (False where gated;
        the first frame of a run only starts the map and counts as used).
    diagnostics : (F, len(DIAGNOSTIC_NAMES)) float64, the backend's own record of each frame's
        registration (:data:`DIAGNOSTIC_NAMES`; NaN where it registered nothing: frame 0, a gated frame,
        an empty scan or map, or a backend that keeps no record), or None.
    """

    poses: np.ndarray
    seconds: np.ndarray
    used_scan: np.ndarray
    diagnostics: np.ndarray | None = None


#: The per-frame record a backend keeps of its registration (:attr:`Backend.diagnostics`), in order:
#:
#: - ``residual``: the backend's own cost per inlier correspondence at the solution: the squared distance,
#:   m^2, for KISS-ICP's point-to-point ICP; the squared Mahalanobis distance (unitless) for small-gicp;
#: - ``inliers``: the share of the scan's (downsampled) points with a correspondence at the solution;
#: - ``hessian_xy``: smallest eigenvalue of the translational block of the backend's Gauss-Newton
#:   Hessian at the solution, per inlier (1 for a point-to-point ICP such as KISS-ICP's);
#: - ``hessian_yaw``: the yaw entry of that Hessian per inlier, m^2;
#: - ``odom_translation``, ``odom_rotation``: how far the solution lies from the odometry's prediction,
#:   metres and radians (the disagreement with odometry).
DIAGNOSTIC_NAMES: tuple[str, ...] = (
    "residual",
    "inliers",
    "hessian_xy",
    "hessian_yaw",
    "odom_translation",
    "odom_rotation",
)


def no_diagnostics() -> np.ndarray:
    """The record (len(DIAGNOSTIC_NAMES),) of a frame where nothing was registered: all NaN."""
    return np.full(len(DIAGNOSTIC_NAMES), np.nan)


def diagnostics_record(residual, inliers, hessian_xyyaw, guess, pose) -> np.ndarray:
    """A frame's record (len(DIAGNOSTIC_NAMES),) from the registration's outcome.

    Parameters
    ----------
    residual : float, mean squared inlier residual (m^2).
    inliers : float, share of the scan's points with a correspondence.
    hessian_xyyaw : (3, 3) Hessian per inlier in the order (x, y, yaw).
    guess, pose : (3,) the odometry's predicted and the estimated world pose.
    """
    from slamfd.core.poses import wrap

    H = np.asarray(hessian_xyyaw, dtype=np.float64).reshape(3, 3)
    lam = float(np.linalg.eigvalsh(H[:2, :2])[0]) if np.all(np.isfinite(H)) else np.nan
    d = relative(np.asarray(guess, dtype=np.float64), np.asarray(pose, dtype=np.float64))
    return np.array(
        [float(residual), float(inliers), lam, float(H[2, 2]), float(np.hypot(d[0], d[1])), abs(wrap(d[2]))]
    )


class Backend(ABC):
    """A 2D LiDAR odometry: :meth:`start`, then :meth:`step` once per frame.

    Subclasses set :attr:`name` and take one frozen config dataclass, stored as :attr:`config`.
    """

    name: str = ""
    #: The frozen config dataclass the backend takes.
    config_type: type = object

    def __init__(self, config):
        self.config = config
        self.diagnostics = no_diagnostics()
        #: Whether :meth:`step` computes :attr:`diagnostics` (False: it stays NaN, and a frame costs less;
        #: the poses are the same).
        self.record_diagnostics = True

    #: diagnostics : (len(DIAGNOSTIC_NAMES),) float64, the record of the last :meth:`step`'s registration
    #: (:data:`DIAGNOSTIC_NAMES`); all NaN where it registered nothing. A backend that keeps no record
    #: leaves it NaN.

    def prepare(self, xy):
        """The backend's preprocessing of a scan ``xy`` (N, 2), a tuple that :meth:`start` and :meth:`step`
        take as ``prepared=`` in place of preprocessing ``xy`` again: a scan fed to several runs of one
        config is preprocessed once. It depends on the config and ``xy`` alone (no run state). The
        default, None, means the backend has no separate preprocessing."""
        return None

    @abstractmethod
    def start(self, pose, xy, prepared=None) -> None:
        """Begin a run at the world ``pose`` (3,) with the first scan ``xy`` (N, 2): the first map.
        ``prepared``: :meth:`prepare` of ``xy`` (of this config), when already made."""

    @abstractmethod
    def step(self, xy, odom_delta, use_scan: bool = True, prepared=None) -> np.ndarray:
        """Take the next scan ``xy`` (N, 2) and the odometry increment ``odom_delta`` (3,); return the
        estimated world pose (3,). With ``use_scan`` False the pose is the previous one composed with
        ``odom_delta`` and the map is left as it is. ``prepared``: :meth:`prepare` of ``xy``, when
        already made."""

    def describe(self) -> dict:
        """The backend's name and its config as plain data (written beside the results)."""
        return {"backend": self.name, **asdict(self.config)}


def config_from_dict(config_type, values, where: str = "config"):
    """A backend config from plain data (``values``, a mapping of field names to values); an unknown
    field is an error that lists the valid ones."""
    if values is None:
        return config_type()
    if not isinstance(values, dict):
        raise InputError(f"{where}: should be a mapping of {config_type.__name__} fields, but was {values!r}")
    names = [f.name for f in fields(config_type)]
    unknown = [k for k in values if k not in names]
    if unknown:
        raise InputError(
            f"{where}: unknown field {unknown[0]!r}; {config_type.__name__} fields: {', '.join(names)}"
        )
    try:
        return config_type(**values)
    except InputError as err:
        raise InputError(f"{where}: {err}") from None


def odometry_increments(odom) -> np.ndarray:
    """Wheel-odometry increments (F, 3): row k is odometry pose k in odometry pose k - 1; row 0 is zero."""
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    out = np.zeros_like(odom)
    for k in range(1, len(odom)):
        out[k] = relative(odom[k - 1], odom[k])
    return out


def run_odometry(backend: Backend, scans, odom, start, gate=None, diagnostics: bool = True) -> Trajectory:
    """Run ``backend`` over one sequence.

    Parameters
    ----------
    backend : a :class:`Backend` (it is restarted).
    scans : list of F arrays (N_k, 2), metres, vehicle frame.
    odom : (F, 3) wheel-odometry poses, world frame (only their increments are used).
    start : (3,) the world pose of frame 0 (the run is anchored there).
    gate : optional (F,) bool, True on the frames whose scan must not be used (flagged frames).
    diagnostics : bool, default True; False skips the backend's per-frame record (the trajectory's
        ``diagnostics`` is then None; the poses are the same, in less time).

    Returns
    -------
    :class:`Trajectory` with F poses.
    """
    F = len(scans)
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    if len(odom) != F:
        raise InputError(f"run_odometry: {F} scans but {len(odom)} odometry poses")
    gate = np.zeros(F, dtype=bool) if gate is None else np.asarray(gate, dtype=bool)
    if gate.shape != (F,):
        raise InputError(
            f"run_odometry: the gate must have one entry a frame ({F}), but has shape {gate.shape}"
        )
    inc = odometry_increments(odom)
    poses = np.zeros((F, 3))
    seconds = np.zeros(F)
    diag = np.full((F, len(DIAGNOSTIC_NAMES)), np.nan)
    if F == 0:
        return Trajectory(poses, seconds, np.zeros(0, dtype=bool), diag)
    backend.record_diagnostics = bool(diagnostics)
    t0 = time.perf_counter()
    backend.start(np.asarray(start, dtype=np.float64), scans[0])
    seconds[0] = time.perf_counter() - t0
    poses[0] = start
    for k in range(1, F):
        t0 = time.perf_counter()
        backend.diagnostics = no_diagnostics()
        poses[k] = backend.step(scans[k], inc[k], use_scan=not gate[k])
        seconds[k] = time.perf_counter() - t0
        diag[k] = backend.diagnostics
    used = ~gate
    used[0] = True
    return Trajectory(poses, seconds, used, diag if diagnostics else None)


def dead_reckoning(odom, start) -> np.ndarray:
    """The wheel-odometry trajectory (F, 3) re-anchored at ``start`` (3,): what a fully gated run gives."""
    inc = odometry_increments(odom)
    out = np.zeros_like(inc)
    if len(inc):
        out[0] = start
    for k in range(1, len(inc)):
        out[k] = compose(out[k - 1], inc[k])
    return out


def check_config(config) -> None:
    """Validate a backend config: a field whose metadata has ``min`` must be a finite number at least that
    (strictly above it when the metadata also says ``strict``); the error names the field and the value."""
    for f in fields(config):
        v = getattr(config, f.name)
        low = f.metadata.get("min")
        if low is None:
            continue
        strict = f.metadata.get("strict", False)
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
        if not ok or v < low or (strict and v == low):
            sign = ">" if strict else ">="
            raise InputError(f"{type(config).__name__}.{f.name} should be {sign} {low}, but was {v!r}")
