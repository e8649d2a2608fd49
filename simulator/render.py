"""Draw a scene, the rig, the trajectory and one frame's returns to a PNG (matplotlib, no GUI)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenes.errors import SceneError
from scenes.kinds import KINDS
from scenes.model import Box, Circle, Polygon, Scene

from .simulate import Frame, Simulator

#: Matplotlib colour of every kind, by name.
KIND_COLORS = {
    "none": "0.5",
    "wall": "tab:blue",
    "building": "tab:purple",
    "pole": "tab:orange",
    "boulder": "tab:brown",
    "parked-car": "tab:cyan",
    "guardrail": "tab:gray",
    "curb": "tab:olive",
    "tree": "darkgreen",
    "vegetation": "tab:green",
    "dust": "goldenrod",
    "car": "tab:red",
    "truck": "darkred",
    "pedestrian": "magenta",
    "cyclist": "deeppink",
}


def to_world(pose, xy):
    """Vehicle-frame points (N, 2) to the world frame of ``pose`` (x, y, yaw)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return xy @ np.array([[c, s], [-s, c]]) + np.asarray(pose[:2])


def render_frame(scene: Scene, seed: int = 0, frame: int = 0) -> tuple[Simulator, Frame]:
    """The simulator of ``scene`` and its frame ``frame`` for ``seed``."""
    n = scene.trajectory.frames
    if not 0 <= frame < n:
        raise SceneError(f"{scene.name}: frame {frame} is outside the trajectory's {n} frames (0 to {n - 1})")
    sim = Simulator(scene)
    f = next(sim.frames(seed=seed, start=frame, frames=1))
    return sim, f


def render_png(
    scene: Scene,
    out,
    seed: int = 0,
    frame: int = 0,
    overlay=None,
    extent: float | None = None,
    title: str | None = None,
):
    """Draw ``scene`` and frame ``frame`` of ``simulate(scene, seed)`` into the PNG file ``out``.

    Drawn: the static geometry coloured by kind, the volumes (filled), the mobile objects at the frame's
    time, the trajectory, the rig (sensor positions and fields of view) and the returns in the world frame,
    coloured by kind.

    Parameters
    ----------
    scene : the scene.
    out : path of the PNG file to write.
    seed, frame : which frame to render.
    overlay : optional callable ``overlay(ax, frame, to_world)`` drawing more on the axes, where
        ``to_world`` maps (N, 2) vehicle-frame points to world coordinates (used by ``--detector``).
    extent : half width of the view around the vehicle, metres; default: fit the returns (at most 120 m).
    title : optional first line of the title (for example the detector's decision), above the frame line.

    Returns
    -------
    Frame
        the rendered frame.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    sim, f = render_frame(scene, seed, frame)
    pose = f.pose
    fig, ax = plt.subplots(figsize=(10, 10))
    # static geometry
    lines = {}
    for obj in scene.static:
        if isinstance(obj, Circle):
            ax.add_patch(CirclePatch(obj.center, obj.radius, fc="none", ec=KIND_COLORS[obj.kind], lw=1.0))
        else:
            pts = obj.points if not isinstance(obj, Polygon) else np.vstack([obj.points, obj.points[:1]])
            lines.setdefault(obj.kind, []).append(pts)
    for kind, segs in lines.items():
        ax.add_collection(LineCollection(segs, colors=KIND_COLORS[kind], linewidths=1.2, alpha=0.8))
    for vol in scene.volumes:
        ax.add_patch(PolygonPatch(vol.points, closed=True, fc=KIND_COLORS[vol.kind], alpha=0.25, ec="none"))
    for m in scene.mobile:
        active = getattr(m, "active_at", None)
        if active is not None and not bool(active(f.t)):
            continue
        color = KIND_COLORS[m.kind]
        if isinstance(m, Box):
            ax.add_patch(PolygonPatch(m.corners_at(f.t), closed=True, fc="none", ec=color, lw=1.2))
        else:
            ax.add_patch(CirclePatch(m.center_at(f.t), m.radius, fc="none", ec=color, lw=1.2))
    # trajectory
    n_traj = max(2, scene.trajectory.frames)
    traj = np.array([sim.pose(k * sim.period) for k in np.linspace(0, n_traj - 1, min(n_traj, 400))])
    ax.plot(traj[:, 0], traj[:, 1], "--", color="0.3", lw=0.8, label="trajectory")
    # rig: sensors and their fields of view
    fan = sim.angles
    for j, m in enumerate(sim.rig.mounts):
        o = to_world(pose, m[:2])[0]
        a = pose[2] + m[2] + np.array([fan[0], fan[-1]])
        ax.plot([o[0], o[0] + 3 * np.cos(a[0])], [o[1], o[1] + 3 * np.sin(a[0])], color="0.6", lw=0.6)
        ax.plot([o[0], o[0] + 3 * np.cos(a[1])], [o[1], o[1] + 3 * np.sin(a[1])], color="0.6", lw=0.6)
        ax.plot(*o, "k^" if j == 0 else "k.", ms=5)
    body = to_world(pose, [[3.7, 0.9], [-0.9, 0.9], [-0.9, -0.9], [3.7, -0.9]])
    ax.add_patch(PolygonPatch(body, closed=True, fc="0.85", ec="k", lw=0.8, zorder=2))
    # returns, coloured by kind
    w = to_world(pose, f.xy)
    for code in np.unique(f.kind):
        m = f.kind == code
        name = KINDS[code]
        ax.scatter(w[m, 0], w[m, 1], s=3, color=KIND_COLORS[name], label=f"{name} ({m.sum()})", zorder=3)
    if overlay is not None:
        overlay(ax, f, lambda p: to_world(pose, p))
    if extent is None:
        extent = 120.0
        if f.n:
            extent = float(min(120.0, max(20.0, np.abs(w - pose[:2]).max() + 5.0)))
    ax.set_xlim(pose[0] - extent, pose[0] + extent)
    ax.set_ylim(pose[1] - extent, pose[1] + extent)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, world)")
    ax.set_ylabel("y (m, world)")
    head = f"{scene.name}: frame {f.index}, t = {f.t:.2f} s, {f.n} returns (seed {seed})"
    ax.set_title(head if not title else f"{title}\n{head}")
    ax.legend(loc="upper right", fontsize=7, markerscale=3)
    ax.grid(alpha=0.2)
    out = Path(out)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return f
