"""Real-to-sim: a scene file built from a real CARMEN log's scans placed at its corrected poses.

The steps (:func:`scene_from_log`):

1. **Accumulate.** Every return of every scan, moved into the world frame by its scan's corrected pose
   (returns beyond ``max_range`` metres left out: the pose's yaw error grows with range).
2. **Thin.** An occupancy grid of ``cell`` metres: a cell is kept when at least ``min_scans`` different
   scans hit it, and stands for the mean of its returns. A person walking by hits a cell in one or two scans
   and is dropped; a person who stands, a parked trolley or a glass pane seen from one side stay.
3. **Surfaces.** The kept cells are split into connected surfaces
   (:func:`slamfd.core.clustering.cluster_points`, every point with the window ``link``).
4. **Blobs as circles.** A surface whose points all lie within ``blob_diameter`` of each other becomes a
   ``circle`` (kind ``pole``): the least-squares circle through its points (scipy's ``least_squares`` on the
   geometric distances), or, for a blob seen from one side whose fit is not plausible, its centroid and half
   its extent.
5. **Walls as polylines.** Every larger surface is ordered into chains: the longest path of its minimum
   spanning tree (scipy's ``minimum_spanning_tree`` over the pairs within ``link``), simplified by
   Douglas-Peucker (shapely's ``simplify``, ``tolerance`` metres); the points within ``cover`` of that chain
   are explained, and the branches of the tree that are left give the next chains, down to
   ``min_wall_length`` metres. A chain whose ends meet (a closed room) is closed.
6. **Scene.** The polylines (kind ``wall``) and circles, a sensor block matching the log's scanner (one
   scanner at the log's mount, its first and last beam, its step and maximum range (at least the SICK's
   80 m); the SICK LMS-style
   noise of :data:`scenes.profiles.PROFILES` ``sick-lms`` and the ``indoor-robot`` platform) and, unless
   left out, the log's path as a ``waypoints`` trajectory, all validated by
   :func:`scenes.yamlio.scene_from_dict` (the checks ``load_scene`` makes).

What the conversion loses: the corrected poses are a SLAM's estimate, so every wall is blurred by their
error (by a few centimetres, more where the SLAM was wrong, and doubled walls where it was badly wrong);
people who stood, furniture and glass become walls (the scans cannot tell them apart); surfaces seen by
fewer than ``min_scans`` scans and thin structures (chair legs) vanish; reflectivities, volumes and
mobile objects are not recovered.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from slamfd.core.errors import InputError

from .carmen import read_log

__all__ = ["LogScene", "SceneFromLogConfig", "scene_from_log", "scene_from_scans"]


@dataclass(frozen=True)
class SceneFromLogConfig:
    """Settings of :func:`scene_from_log`. Lengths in metres, speeds in m/s.

    Parameters
    ----------
    cell : float, default 0.1
        Side of the occupancy grid's cells.
    min_scans : int, default 3
        A cell is kept when at least this many different scans hit it.
    max_range : float, default 20
        Returns farther from the laser are left out.
    link : float, default 0.3
        Two kept cells closer than this belong to one surface (also the spanning tree's longest edge).
    blob_diameter : float, default 0.8
        A surface no wider than this becomes a circle.
    min_blob_points : int, default 3
        ... if it has at least this many cells (smaller ones are dropped as noise).
    tolerance : float, default 0.08
        Douglas-Peucker tolerance of the wall polylines.
    cover : float, default 0.25
        Points within this distance of a chain are explained by it.
    min_wall_length : float, default 0.5
        Chains shorter than this (along the path) are dropped.
    speed : float, default 0.5
        Speed of the trajectory along the log's path.
    rate : float, default 5
        Scan rate of the sensor block, Hz (the classic logs' SICK over a serial line).
    """

    cell: float = 0.1
    min_scans: int = 3
    max_range: float = 20.0
    link: float = 0.3
    blob_diameter: float = 0.8
    min_blob_points: int = 3
    tolerance: float = 0.08
    cover: float = 0.25
    min_wall_length: float = 0.5
    speed: float = 0.5
    rate: float = 5.0

    def check(self) -> None:
        """Raise :class:`InputError` (one line) for a setting out of its range."""
        for name in ("cell", "max_range", "link", "blob_diameter", "tolerance", "cover", "speed", "rate"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"scene-from-log: {name} must be a finite number > 0, but was {value}")
        for name in ("min_scans", "min_blob_points"):
            if int(getattr(self, name)) < 1:
                raise InputError(f"scene-from-log: {name} must be >= 1, but was {getattr(self, name)}")
        if not self.min_wall_length >= 0:
            raise InputError(f"scene-from-log: min_wall_length must be >= 0, but was {self.min_wall_length}")


@dataclass(frozen=True)
class LogScene:
    """What :func:`scene_from_log` built.

    Attributes
    ----------
    data : the scene as a YAML mapping (what ``dump`` writes; ``scene_from_dict`` accepts it).
    scene : the validated :class:`scenes.model.Scene`.
    scans, returns, cells : scans and world-frame returns used, occupancy cells kept.
    seconds : time the conversion took.
    """

    data: dict
    scene: object
    scans: int
    returns: int
    cells: int
    seconds: float

    @property
    def polylines(self) -> int:
        """Number of wall polylines."""
        return sum(1 for o in self.data["static"] if o["type"] == "polyline")

    @property
    def circles(self) -> int:
        """Number of circles."""
        return sum(1 for o in self.data["static"] if o["type"] == "circle")

    @property
    def wall_length(self) -> float:
        """Total length of the polylines, metres."""
        total = 0.0
        for o in self.data["static"]:
            if o["type"] == "polyline":
                p = np.asarray(o["points"])
                total += float(np.hypot(*np.diff(p, axis=0).T).sum())
        return total

    def dump(self, path) -> None:
        """Write the scene file: :func:`scenes.yamlio.scene_to_dict` of the validated scene, without a
        trajectory when none was asked for (``load_scene`` reads it back to equal arrays)."""
        from pathlib import Path

        import yaml

        from scenes.yamlio import scene_to_dict

        data = scene_to_dict(self.scene)
        if "trajectory" not in self.data:
            del data["trajectory"]
        text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)
        Path(path).write_text(text, encoding="utf-8")


# ------------------------------------------------------------------------------------------- the grid


def occupancy(points, scan_index, cell: float, min_scans: int) -> np.ndarray:
    """The kept cells of an occupancy grid, each as the mean of its returns.

    Parameters
    ----------
    points : (N, 2) world-frame returns, metres.
    scan_index : (N,) int, the scan of each return.
    cell : grid side, metres.
    min_scans : a cell is kept when at least this many different scans hit it.

    Returns
    -------
    (M, 2) float64, the mean return of every kept cell, in the order of the cells' keys.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros((0, 2))
    ij = np.floor(points / cell).astype(np.int64)
    ij -= ij.min(axis=0)
    key = ij[:, 0] * (int(ij[:, 1].max()) + 1) + ij[:, 1]
    cells, inverse = np.unique(key, return_inverse=True)
    # distinct scans per cell: unique (cell, scan) pairs
    pair = np.unique(inverse.astype(np.int64) * (int(np.max(scan_index)) + 1) + np.asarray(scan_index))
    scans_per_cell = np.bincount(pair // (int(np.max(scan_index)) + 1), minlength=len(cells))
    count = np.bincount(inverse, minlength=len(cells))
    mean = np.column_stack(
        [np.bincount(inverse, points[:, d], minlength=len(cells)) / count for d in range(2)]
    )
    return mean[scans_per_cell >= min_scans]


# ------------------------------------------------------------------------------------------- surfaces


def fit_circle(xy, max_radius: float) -> tuple[np.ndarray, float]:
    """The circle through the points ``xy`` (K, 2): centre (2,) and radius, metres.

    The geometric least-squares fit (``scipy.optimize.least_squares`` on the distances to the rim, from the
    algebraic Kasa fit); where it is not plausible (radius above ``max_radius``, centre farther than
    ``max_radius`` from the centroid, fewer than 3 points) the centroid and half the extent instead.
    """
    from scipy.optimize import least_squares

    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    c0 = xy.mean(axis=0)
    half_extent = 0.5 * float(np.max(np.hypot(*(xy[:, None] - xy[None]).reshape(-1, 2).T))) if len(xy) else 0
    fallback = (c0, max(half_extent, 0.05))
    if len(xy) < 3:
        return fallback
    A = np.column_stack([2 * xy, np.ones(len(xy))])
    b = (xy**2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    start = sol[:2]
    r0 = math.sqrt(max(sol[2] + start @ start, 1e-6))
    res = least_squares(lambda p: np.hypot(*(xy - p[:2]).T) - p[2], np.r_[start, r0])
    centre, radius = res.x[:2], abs(float(res.x[2]))
    if not (
        np.all(np.isfinite(res.x)) and 0 < radius <= max_radius and np.hypot(*(centre - c0)) <= max_radius
    ):
        return fallback
    return centre, radius


def _diameter(xy: np.ndarray) -> float:
    """The largest distance between two of the points ``xy`` (K, 2), metres (inf for a wide set)."""
    from scipy.spatial.distance import pdist

    if len(xy) < 2:
        return 0.0
    if len(xy) > 2000 or float(np.max(np.ptp(xy, axis=0))) > 10.0:
        return math.inf
    return float(pdist(xy).max())


def _tree(xy: np.ndarray, link: float):
    """The minimum spanning forest (a symmetric sparse matrix) of the pairs of ``xy`` within ``link``."""
    from scipy.sparse.csgraph import minimum_spanning_tree
    from scipy.spatial import cKDTree

    pairs = cKDTree(xy).sparse_distance_matrix(cKDTree(xy), link, output_type="coo_matrix")
    pairs.data = np.maximum(pairs.data, 1e-9)  # coincident points stay linked
    mst = minimum_spanning_tree(pairs.tocsr())
    return (mst + mst.T).tocsr()


def _longest_path(tree, nodes: np.ndarray) -> tuple[np.ndarray, float]:
    """The longest path (node indices, in order) of the tree spanning ``nodes`` and its length."""
    from scipy.sparse.csgraph import dijkstra

    sub = tree[nodes][:, nodes]
    d0 = dijkstra(sub, directed=False, indices=0)
    u = int(np.argmax(np.where(np.isfinite(d0), d0, -1)))
    du, pred = dijkstra(sub, directed=False, indices=u, return_predecessors=True)
    v = int(np.argmax(np.where(np.isfinite(du), du, -1)))
    path = [v]
    while path[-1] != u:
        path.append(int(pred[path[-1]]))
    return nodes[np.array(path[::-1])], float(du[v])


def chains(xy, config: SceneFromLogConfig) -> list[np.ndarray]:
    """The wall polylines of one surface ``xy`` (K, 2): each (M, 2), M >= 2, simplified (module docstring,
    step 5)."""
    import shapely
    from scipy.sparse.csgraph import connected_components

    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    tree = _tree(xy, config.link)
    alive = np.ones(len(xy), dtype=bool)
    points = shapely.points(xy)
    out: list[np.ndarray] = []
    todo = [np.arange(len(xy))]
    while todo:
        nodes = todo.pop()
        if len(nodes) < 2:
            continue
        path, length = _longest_path(tree, nodes)
        if length < config.min_wall_length:
            continue
        line = shapely.LineString(xy[path]).simplify(config.tolerance, preserve_topology=False)
        pts = np.asarray(line.coords)
        if np.hypot(*(pts[0] - pts[-1])) <= config.link and len(pts) >= 3:
            pts = np.vstack([pts, pts[:1]])  # a closed room
        keep = np.r_[True, np.hypot(*np.diff(pts, axis=0).T) > 1e-9]
        pts = pts[keep]
        if len(pts) >= 2:
            out.append(pts)
        near = shapely.distance(points[nodes], shapely.LineString(pts) if len(pts) >= 2 else line)
        alive[nodes[near <= config.cover]] = False
        alive[path] = False
        rest = nodes[alive[nodes]]
        if len(rest) < 2:
            continue
        sub = tree[rest][:, rest]
        n, labels = connected_components(sub, directed=False)
        todo.extend(rest[labels == k] for k in range(n))
    return out


# ------------------------------------------------------------------------------------------- the scene


def _sensor_block(scan, max_range: float, config: SceneFromLogConfig) -> dict:
    """The sensor block of the log's scanner: its mount, beams and range, SICK-style noise, robot prior."""
    from scenes.profiles import PLATFORMS, PROFILES

    sick = PROFILES["sick-lms"]
    n = max(int(scan.readings), 2)
    first = math.degrees(scan.start_angle)
    last = math.degrees(scan.start_angle + (n - 1) * scan.resolution)
    block = {
        "mounts": [[float(scan.mount[0]), float(scan.mount[1]), round(math.degrees(scan.mount[2]), 9)]],
        "fov_left": round(max(first, last), 9),
        "fov_right": round(min(first, last), 9),
        "resolution": round(math.degrees(scan.resolution), 9),
        "rate": float(config.rate),
        "max_range": float(max_range),
    }
    for key in ("min_range", "range_at_10", "range_noise", "quantization", "dropout", "max_echoes"):
        block[key] = sick[key]
    block.update(PLATFORMS["indoor-robot"])
    return block


def _route(poses: np.ndarray) -> np.ndarray | None:
    """The log's path as waypoints (K, 2): positions with steps of under a centimetre merged."""
    keep = [0]
    for k in range(1, len(poses)):
        if math.hypot(*(poses[k, :2] - poses[keep[-1], :2])) > 0.01:
            keep.append(k)
    pts = poses[keep, :2]
    return pts if len(pts) >= 2 else None


def scene_from_scans(
    scans, poses, sensor: dict, name: str, config: SceneFromLogConfig | None = None, trajectory: bool = True
) -> LogScene:
    """A validated scene from scans placed at their poses (module docstring).

    Parameters
    ----------
    scans : list of F arrays (N_k, 2), metres, each scan's returns in its robot frame.
    poses : array (F, 3), the corrected robot poses x, y, yaw (m, rad), world frame.
    sensor : the scene's ``sensor:`` block.
    name : the scene's name.
    config : :class:`SceneFromLogConfig`.
    trajectory : give the path of ``poses`` as a ``waypoints`` trajectory (else none: a user sets one).

    Raises
    ------
    InputError
        When the scans hold no surface at all.
    SceneError
        If the scene does not pass the scene format's validation (a bug: it is built to pass).
    """
    from scenes.yamlio import scene_from_dict
    from slamfd.core.clustering import cluster_points
    from slamfd.core.poses import transform

    t0 = time.perf_counter()
    cfg = config or SceneFromLogConfig()
    cfg.check()
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    world, index = [], []
    for k, (xy, pose) in enumerate(zip(scans, poses, strict=True)):
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        xy = xy[np.hypot(xy[:, 0], xy[:, 1]) <= cfg.max_range]
        world.append(transform(pose, xy))
        index.append(np.full(len(xy), k))
    world = np.concatenate(world) if world else np.zeros((0, 2))
    index = np.concatenate(index) if index else np.zeros(0, dtype=np.int64)
    cells = occupancy(world, index, cfg.cell, int(cfg.min_scans))
    if len(cells) == 0:
        raise InputError(
            f"{name}: no cell of {cfg.cell:g} m is hit by {cfg.min_scans} scans: nothing to build a scene of"
        )
    labels, n_surfaces = cluster_points(cells, np.full(len(cells), cfg.link), 0)
    static: list[dict] = []
    circles: list[dict] = []
    for s in range(n_surfaces):
        pts = cells[labels == s]
        if _diameter(pts) <= cfg.blob_diameter:
            if len(pts) >= cfg.min_blob_points:
                centre, radius = fit_circle(pts, cfg.blob_diameter / 2)
                circles.append(
                    {
                        "type": "circle",
                        "center": [float(v) for v in centre],
                        "radius": float(radius),
                        "kind": "pole",
                    }
                )
            continue
        for chain in chains(pts, cfg):
            static.append({"type": "polyline", "points": chain.tolist(), "kind": "wall"})
    data: dict = {"name": name, "static": static + circles, "sensor": sensor}
    route = _route(poses) if trajectory else None
    if route is not None:
        length = float(np.hypot(*np.diff(route, axis=0).T).sum())
        frames = int(math.floor(length / (cfg.speed / cfg.rate) + 1e-9)) + 1
        data["trajectory"] = {
            "type": "waypoints",
            "points": route.tolist(),
            "speed": float(cfg.speed),
            "frames": frames,
            "smoothing": 0.5,
        }
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no trajectory is asked for: the default line is the user's to set
        scene = scene_from_dict(data, name)
    return LogScene(data, scene, len(poses), len(world), len(cells), time.perf_counter() - t0)


def scene_from_log(
    path,
    config: SceneFromLogConfig | None = None,
    *,
    record: str | None = None,
    fov: float = math.pi,
    max_range: float | None = None,
    trajectory: bool = True,
    skip_bad_lines: bool = False,
) -> LogScene:
    """A scene built from the scans of the CARMEN log at ``path`` placed at its corrected poses.

    Parameters
    ----------
    path : the log (plain, ``.gz`` or a one-file ``.zip``).
    config : :class:`SceneFromLogConfig`.
    record, fov, max_range, skip_bad_lines : as :func:`realdata.carmen.read_log` (``fov`` radians).
    trajectory : the log's path as the scene's trajectory (else none).

    Returns
    -------
    :class:`LogScene`.

    Raises
    ------
    DatasetError, InputError
        For a log :func:`~realdata.carmen.read_log` refuses, or one whose scans hold no surface.
    """
    from scenes.profiles import PROFILES

    from .importer import log_name

    t0 = time.perf_counter()
    cfg = config or SceneFromLogConfig()
    cfg.check()
    clog = read_log(path, record=record, fov=fov, max_range=max_range, skip_bad_lines=skip_bad_lines)
    scans = [s.xy for s in clog.scans]
    poses = np.array([s.pose for s in clog.scans], dtype=np.float64)
    if len(poses) > 1 and np.ptp(poses, axis=0).max() == 0.0:
        raise InputError(
            f"{path}: its {len(poses)} scans all lie at the pose {poses[0].tolist()}: scene-from-log places "
            f"each scan at its corrected pose, so it needs a log whose laser records carry them (a "
            f"corrected log)"
        )
    ref = max(clog.scans, key=lambda s: s.readings)
    rmax = ref.max_range if math.isfinite(ref.max_range) else 80.0
    # an old log's maximum range is its largest reading: its no-return code where a beam had none (81.83 m
    # in the Intel log), but the farthest wall where every beam returned; the SICK reads to 80 m
    sensor = _sensor_block(ref, min(max(rmax, PROFILES["sick-lms"]["max_range"]), 200.0), cfg)
    built = scene_from_scans(scans, poses, sensor, log_name(path), cfg, trajectory=trajectory)
    return LogScene(
        built.data, built.scene, built.scans, built.returns, built.cells, time.perf_counter() - t0
    )
