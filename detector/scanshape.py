"""Scan-shape descriptors: three readings of the measured scans and the odometry that the per-axis physics
and registration columns miss.

They read the scan, the previous scan of its sequence and the odometry increment between them (what a SLAM
has before it matches), never the truth:

=====================  =================================================================================
``shape_odom_gap``     the disagreement of the registration with the odometry increment, in units of the
                       odometry's expected error for the step (:func:`odometry_gap`): about 1 in a
                       static world, tens when the world moved (traffic that the registration follows)
``shape_crb_worst``    log10 of the Cramér-Rao standard deviation (m) of the worst direction of the full
                       3 x 3 Fisher information of the scan, yaw counted as metres at a lever of
                       :data:`ROTATION_LEVER` (:func:`worst_direction_crb`): a rotation about a centre
                       off the sensor (a roundabout's island, concentric arcs) is a free direction that
                       neither the translational nor the yaw bound reads alone
``shape_ambiguity``    the best secondary minimum of the scan's truncated point-to-point residual against
                       itself over the offsets of the motion-prior window that lie well outside the
                       odometry's uncertainty (:func:`self_ambiguity`, at the scale of
                       :func:`ambiguity_settings`): 0 when a shift (a pole row's pitch, a corridor's
                       length) fits the scan as well as the truth, 1 when every such offset leaves the
                       scan's points unmatched
=====================  =================================================================================

The first frame of a sequence has no previous scan: its ``shape_odom_gap`` is 0 (nothing to disagree
with), and so is the gap of a frame after one too sparse to register onto. A scan with too few points gets
``shape_crb_worst`` at the cap (3, i.e. 1000 m) and ``shape_ambiguity`` 0 (nothing rules a shift out); a
scan that small-gicp cannot register gets ``shape_odom_gap`` :data:`GAP_CAP`.
"""

from __future__ import annotations

import math

import numpy as np

from slamfd.core.errors import InputError

#: Column names of the scan-shape descriptors, in order (their one home).
SCANSHAPE_NAMES: tuple[str, ...] = ("shape_odom_gap", "shape_crb_worst", "shape_ambiguity")
#: The lever (m) at which a yaw counts as a translation in :func:`worst_direction_crb`: 1 mrad is 1 cm.
ROTATION_LEVER = 10.0
#: Floors (m, rad) of the odometry's expected error: the registration's own precision on a static scan.
GAP_FLOOR = (0.01, 0.001)
#: ``shape_odom_gap`` of a registration that cannot be run (too few points).
GAP_CAP = 1000.0
#: An offset of :func:`self_ambiguity` is "far from the identity" beyond this translation (m): that of the
#: ``ambiguity`` label signal (:data:`simulator.labels.AMBIGUITY_FAR`), at most; a narrower window gets
#: half its radius (:func:`ambiguity_settings`).
AMBIGUITY_FAR = 0.5
#: Lattice pitch, residual cap and thinning cell (m) of :func:`self_ambiguity` at the far distance
#: :data:`AMBIGUITY_FAR`; they shrink with a shorter far distance (:func:`ambiguity_settings`).
AMBIGUITY_STEP, AMBIGUITY_CAP, AMBIGUITY_VOXEL = 0.25, 0.3, 0.2
#: The motion-prior window of :func:`ambiguity_settings` covers this multiple of the odometry's step, as
#: the real label's window does (:meth:`realdata.labels.RealLabelConfig.window`).
WINDOW_TRAVEL = 1.25
#: A shrunk residual cap of :func:`ambiguity_settings` is at least this many range-noise deviations: a
#: point of a noisy copy of a surface lies about 1.4 of them from its nearest neighbour, which a cap of a
#: few centimetres would count as unmatched (a corridor as unique as a room).
NOISE_CAP = 4.0
_TINY = 1e-12


# --------------------------------------------------------------------------------------- odometry gap


def expected_odometry_error(
    increment, odom_noise: float, odom_yaw_noise: float, odom_turn_noise: float = 0.0
):
    """The odometry's expected error ``(sigma_t m, sigma_yaw rad)`` for one step ``increment`` (3,): a share
    ``odom_noise`` of the distance travelled, ``odom_yaw_noise`` rad per metre and ``odom_turn_noise`` rad
    per radian turned (the platform model of :data:`scenes.profiles.PLATFORMS`), each with the floor
    :data:`GAP_FLOOR`."""
    d = math.hypot(float(increment[0]), float(increment[1]))
    turn = abs(float(increment[2]))
    return (
        GAP_FLOOR[0] + odom_noise * d,
        GAP_FLOOR[1] + odom_yaw_noise * d + odom_turn_noise * turn,
    )


def odometry_gap(solution, increment, odom_noise: float, odom_yaw_noise: float, odom_turn_noise: float = 0.0):
    """The disagreement of a registration's ``solution`` (3,) with the odometry ``increment`` (3,) (both the
    scan's pose in the previous scan's frame, m and rad), in expected errors
    (:func:`expected_odometry_error`): ``max(|dt| / sigma_t, |dyaw| / sigma_yaw)``."""
    from slam.match import wrap

    st, sy = expected_odometry_error(increment, odom_noise, odom_yaw_noise, odom_turn_noise)
    s = np.asarray(solution, dtype=np.float64)
    o = np.asarray(increment, dtype=np.float64)
    dt = math.hypot(s[0] - o[0], s[1] - o[1])
    dy = abs(float(wrap(s[2] - o[2])))
    return max(dt / st, dy / sy)


# ------------------------------------------------------------------------------------ worst direction


def scan_information(xy, origin=(0.0, 0.0), sigma_r: float = 0.03) -> np.ndarray:
    """The full Fisher information (3, 3) of a scan about the pose (x m, y m, yaw rad), from normals
    estimated on the scan and debiased for their error, as :func:`slamfd.core.observability.estimated_crb`
    builds it (zeros when no normal can be estimated).

    Parameters
    ----------
    xy : array (N, 2), metres, the vehicle frame.
    origin : (2,), the sensor centre in that frame, for the incidence angles.
    sigma_r : range noise, metres.
    """
    from slamfd.core.observability import (
        MAX_INCIDENCE_DEG,
        NormalConfig,
        estimate_normals,
        fisher_information,
    )

    cfg = NormalConfig(sigma_r=sigma_r)
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    normal, beta, var = estimate_normals(xy, origin, cfg)
    ok = np.isfinite(beta)
    if not ok.any():
        return np.zeros((3, 3))
    p, n, var = xy[ok], normal[ok], var[ok]
    info = fisher_information(p, n, beta[ok], sigma_r=sigma_r)
    t = np.c_[-n[:, 1], n[:, 0]]
    w = 1.0 / (sigma_r**2 * np.cos(np.minimum(beta[ok], np.deg2rad(MAX_INCIDENCE_DEG))) ** 2)
    K = np.c_[t, p[:, 0] * t[:, 1] - p[:, 1] * t[:, 0]]
    return info - (K * (w * var)[:, None]).T @ K


def worst_direction_crb(info, lever: float = ROTATION_LEVER) -> tuple[float, np.ndarray]:
    """The standard deviation (m) of the worst-determined direction of a Fisher information ``info`` (3, 3)
    (x, y in metres, yaw in radians) and that direction (3,), unit in (x m, y m, ``lever`` * yaw m).

    The information is rescaled so that a yaw counts as its arc at ``lever`` metres; the direction is the
    eigenvector of the smallest eigenvalue, and the deviation ``1 / sqrt`` of it with the weak prior of
    :func:`slamfd.core.observability.bound_of` (at most :data:`slamfd.core.observability.SIGMA_CAP`).
    A rotation about a centre ``c`` is the direction ``(c_y, -c_x, 1)`` in (x, y, yaw).
    """
    from slamfd.core.observability import bound_of

    S = np.diag([1.0, 1.0, 1.0 / lever])
    scaled = S @ np.asarray(info, dtype=np.float64) @ S
    cov = bound_of(scaled)
    lam, vec = np.linalg.eigh(cov)
    return math.sqrt(max(float(lam[-1]), 0.0)), vec[:, -1]


# ----------------------------------------------------------------------------------------- ambiguity


def _thin(xy: np.ndarray, voxel: float) -> np.ndarray:
    cells = np.floor(xy / voxel).astype(np.int64)
    _, first = np.unique(cells, axis=0, return_index=True)
    return xy[np.sort(first)]


def self_ambiguity(
    xy,
    window: float = 2.89,
    far: float = AMBIGUITY_FAR,
    step: float = AMBIGUITY_STEP,
    yaws_deg=(-1.0, 0.0, 1.0),
    kappa: float = 0.0,
    cap: float = AMBIGUITY_CAP,
    voxel: float = AMBIGUITY_VOXEL,
    max_points: int = 200,
) -> tuple[float, np.ndarray]:
    """How well the scan matches itself away from the identity, within the motion-prior window.

    The scan, thinned to one point per ``voxel`` cell, is moved by every offset of a lattice of pitch
    ``step`` inside the disc of radius ``window`` and by every yaw of ``yaws_deg`` (plus ``kappa`` times
    the offset, so that sliding along a curve of curvature ``kappa`` is an offset too), and each placement
    is scored by the truncated point-to-point residual ``mean(min(d, cap)^2) / cap^2`` of up to
    ``max_points`` of its points against the whole thinned scan (every placement at once; the nearest
    neighbours from the clustering's cell grid, :func:`slamfd.core.clustering.nearest_in_cells`, as a
    cKDTree gives them). A
    placement counts when it is a local minimum of the residual over its lattice neighbours (in x, y and
    yaw; a point on the flank of the identity's own basin is not) and its translation exceeds ``far``.

    Parameters
    ----------
    xy : array (N, 2), metres, the vehicle frame.
    window : float, metres, radius of the motion-prior window (the car's 2.89 m by default:
        ``simulator.labels.PRIOR_WINDOW``).
    far, step, cap, voxel : float, metres.
    yaws_deg : the yaws tried at every offset, degrees.
    kappa : float, 1/m, curvature of the motion (the odometry increment's yaw over its distance).
    max_points : int, points scored per placement (an even stride through the thinned scan).

    Returns
    -------
    residual : float in [0, 1], the best far local minimum (1 when there is none).
    offset : array (3,), its (x m, y m, yaw rad); NaN when there is none.
    """
    from scipy.ndimage import minimum_filter

    from slamfd.core.clustering import cell_grid, nearest_in_cells

    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    xy = xy[np.isfinite(xy).all(axis=1)]
    if len(xy) < 3:
        return 0.0, np.full(3, np.nan)
    pts = _thin(xy, voxel)
    sub = pts[:: max(1, int(math.ceil(len(pts) / max_points)))]
    grid = cell_grid(pts, cap)
    m = int(math.ceil(window / step))
    g = np.arange(-m, m + 1) * step
    ox, oy = np.meshgrid(g, g, indexing="ij")
    ox, oy = ox.ravel(), oy.ravel()
    r = np.hypot(ox, oy)
    inside = r <= window + 1e-9
    yaws = np.deg2rad(np.asarray(yaws_deg, dtype=np.float64))
    cube = np.full((len(yaws), len(ox)), np.inf)
    for a, yaw0 in enumerate(yaws):
        yaw = yaw0 + kappa * ox[inside]
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        px = ox[inside, None] + c * sub[None, :, 0] - s * sub[None, :, 1]
        py = oy[inside, None] + s * sub[None, :, 0] + c * sub[None, :, 1]
        d = nearest_in_cells(px.ravel(), py.ravel(), *grid)
        d = np.minimum(d, cap).reshape(px.shape)
        cube[a, inside] = np.mean(d * d, axis=1) / cap**2
    cube = cube.reshape(len(yaws), 2 * m + 1, 2 * m + 1)
    local = cube <= minimum_filter(cube, size=3, mode="constant", cval=np.inf)
    is_far = (r > far).reshape(2 * m + 1, 2 * m + 1)[None, :, :] & local & np.isfinite(cube)
    if not is_far.any():
        return 1.0, np.full(3, np.nan)
    flat = np.where(is_far, cube, np.inf)
    a, i, j = np.unravel_index(int(np.argmin(flat)), flat.shape)
    x, y = g[i], g[j]
    return float(flat[a, i, j]), np.array([x, y, yaws[a] + kappa * x])


def ambiguity_settings(window: float, travel: float = 0.0, sigma_r: float = 0.0) -> dict:
    """The window, far distance and lengths (m) of :func:`self_ambiguity` for one frame, as keyword
    arguments.

    The column asks whether the scan fits itself as well at a displacement well outside the odometry's
    uncertainty as at zero, within the region a matcher seeded by the odometry can reach:

    - the window is the platform's motion-prior ``window`` widened to :data:`WINDOW_TRAVEL` times the
      odometry's step ``travel`` (a logged robot's scans are often a metre apart, ten of its 0.12 m
      windows), at most the car prior :data:`simulator.labels.PRIOR_WINDOW`; a platform window at least as
      wide (the car's) is kept as it is;
    - far is half the window, at most :data:`AMBIGUITY_FAR`. For the ``indoor-robot`` odometry (1 cm +
      5 % of the step, :data:`scenes.profiles.PLATFORMS`) half the window, at least 0.06 m and 0.625
      times the step, is three expected errors or more at every step up to 3 m. A far distance beyond
      the window (0.5 m in a 0.12 m window) left no offset to test and the column constant 1;
    - with far below :data:`AMBIGUITY_FAR` (a window under 1 m), the residual cap and the thinning cell
      shrink by ``far /`` :data:`AMBIGUITY_FAR` from :data:`AMBIGUITY_CAP` and :data:`AMBIGUITY_VOXEL`,
      and the lattice pitch is ``far / 4`` (a 0.25 m lattice has no offset inside a 0.12 m disc but the
      identity; at ``far / 2`` the offsets beyond far would fill only the window's outer ring). The cap
      stays at least :data:`NOISE_CAP` times the range noise ``sigma_r`` (m).

    With the car's window (2.89 m) every value is the fixed default of :func:`self_ambiguity`, whatever
    the step: the car's column is unchanged.
    """
    from simulator.labels import PRIOR_WINDOW

    w = float(window)
    if w < PRIOR_WINDOW:
        w = min(max(w, WINDOW_TRAVEL * float(travel)), PRIOR_WINDOW)
    far = min(AMBIGUITY_FAR, 0.5 * w)
    if far == AMBIGUITY_FAR:
        return {"window": w, "far": far}  # the defaults, as they were
    s = far / AMBIGUITY_FAR
    return {
        "window": w,
        "far": far,
        "step": 0.25 * far,
        "cap": max(AMBIGUITY_CAP * s, NOISE_CAP * float(sigma_r)),
        "voxel": AMBIGUITY_VOXEL * s,
    }


# ------------------------------------------------------------------------------------------- frames


def scanshape_descriptors(
    scans,
    odom,
    sequence=None,
    origin=(0.0, 0.0),
    sigma_r: float = 0.03,
    platform: dict | None = None,
    window: float | None = None,
    progress=None,
) -> np.ndarray:
    """The scan-shape descriptors (F, 3) of F scans in order (columns :data:`SCANSHAPE_NAMES`).

    Parameters
    ----------
    scans : F arrays (N_k, 2), metres, each scan in its vehicle frame.
    odom : array (F, 3), the odometry poses: the increment of scan k is ``relative(odom[k-1], odom[k])``.
    sequence : array (F,), the sequence of every frame (a scan is never registered onto another sequence's);
        default one sequence.
    origin : (2,), the sensor centre in the vehicle frame (the vehicle origin for a rig of several).
    sigma_r : range noise, metres, of the Fisher information.
    platform : the odometry model, keys ``odom_noise``, ``odom_yaw_noise``, ``odom_turn_noise`` and
        ``max_speed`` (:data:`scenes.profiles.PLATFORMS`; default the ``car``).
    window : radius (m) of the platform's motion-prior window of ``shape_ambiguity``; default its
        ``max_speed`` over the 12.5 Hz scan period (2.89 m for the car, 0.12 m for the indoor robot),
        widened per frame to the odometry's step (:func:`ambiguity_settings`).
    progress : optional callable told after each frame.
    """
    from scenes.profiles import PLATFORMS
    from slam.match import planar, prepare, relative

    from .registration import _align

    plat = dict(PLATFORMS["car"] if platform is None else platform)
    noise = (
        float(plat.get("odom_noise", 0.01)),
        float(plat.get("odom_yaw_noise", 0.001)),
        float(plat.get("odom_turn_noise", 0.0)),
    )
    if window is None:
        from scenes.families import FRAME_DT

        window = float(plat.get("max_speed", 130.0 / 3.6)) * FRAME_DT
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    F = len(scans)
    if len(odom) != F:
        raise InputError(f"{F} scans need {F} odometry poses, but there were {len(odom)}")
    seq = np.zeros(F, dtype=np.int64) if sequence is None else np.asarray(sequence).reshape(F)
    out = np.empty((F, len(SCANSHAPE_NAMES)))
    prev = None
    for k in range(F):
        xy = np.asarray(scans[k], dtype=np.float64).reshape(-1, 2)
        cloud = prepare(xy, downsampling=0.1)
        first = k == 0 or seq[k] != seq[k - 1]
        inc = np.zeros(3) if first else relative(odom[k - 1], odom[k])
        if first or (cloud is not None and prev is None):  # nothing before it to disagree with
            gap = 0.0
        elif cloud is None:  # this scan cannot be registered
            gap = GAP_CAP
        else:
            sol = planar(_align(cloud, prev, inc).T_target_source)
            gap = min(odometry_gap(sol, inc, *noise), GAP_CAP)
        prev = cloud
        sigma, _ = worst_direction_crb(scan_information(xy, origin, sigma_r)) if len(xy) >= 3 else (1e3, None)
        travel = math.hypot(inc[0], inc[1])
        kappa = float(inc[2]) / travel if travel > 1e-3 else 0.0
        amb, _ = self_ambiguity(xy, kappa=kappa, **ambiguity_settings(window, travel, sigma_r))
        out[k] = (gap, math.log10(max(sigma, _TINY)), amb)
        if progress is not None:
            progress(k)
    return out
