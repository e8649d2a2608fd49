"""Draw a scene, the rig, the trajectory and one frame's returns to a PNG (matplotlib, no GUI)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenes.kinds import KINDS
from scenes.model import Box, Circle, Polygon, Scene
from slamfd.core.errors import SceneError

from .simulate import Frame, Simulator

#: Matplotlib colour of every kind, by name. Every colour here and in the detector overlay's class colours
#: (``detector.overlay.CLASS_COLORS``) is at least 20 CIE76 units from every other, so that every legend
#: entry of ``slamfd render --detector`` can be told apart.
KIND_COLORS = {
    "none": "0.8",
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
    "person": "darkorchid",
    "clutter": "burlywood",
    "door": "navy",
    "glass": "deepskyblue",  # glass panes: drawn as a thick translucent band under a thin line
    "glass-through": "teal",
    "glass-phantom": "red",
}


def body_outline(mounts) -> np.ndarray:
    """The platform's body drawn by :func:`render_png`, (4, 2) corners in the vehicle frame (m): the box
    around the vehicle origin and the sensor mounts (3,) ``mounts`` (S, 3), 0.05 m wider each side and at
    least 0.5 m by 0.5 m. The five-Lux car rig gives its 4.6 m x 1.8 m car; one scanner on a robot, a
    0.5 m robot, not a car in a corridor."""
    pts = np.vstack([np.zeros((1, 2)), np.asarray(mounts, dtype=np.float64).reshape(-1, 3)[:, :2]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    lo[1], hi[1] = lo[1] - 0.05, hi[1] + 0.05
    mid, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 0.25)
    (x0, y0), (x1, y1) = mid - half, mid + half
    return np.array([[x1, y1], [x0, y1], [x0, y0], [x1, y0]])


def _legend(ax) -> None:
    """The legend of what was drawn with a label (none for an empty frame, rather than a warning)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=7, markerscale=3)


def to_world(pose, xy):
    """Vehicle-frame points (N, 2) to the world frame of ``pose`` (x, y, yaw)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return xy @ np.array([[c, s], [-s, c]]) + np.asarray(pose[:2])


def render_frame(scene: Scene, seed: int = 0, frame: int = 0) -> tuple[Simulator, Frame]:
    """The simulator of ``scene`` and its frame ``frame`` for ``seed``."""
    n = scene.trajectory.frames
    if -n <= frame < 0:  # from the end, as for a dataset's frames
        frame += n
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
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    sim, f = render_frame(scene, seed, frame)
    pose = f.pose
    fig = Figure(figsize=(10, 10))
    ax = fig.subplots()
    # static geometry
    lines = {}
    for obj in scene.static:
        if isinstance(obj, Circle):
            ax.add_patch(CirclePatch(obj.center, obj.radius, fc="none", ec=KIND_COLORS[obj.kind], lw=1.0))
        else:
            pts = obj.points if not isinstance(obj, Polygon) else np.vstack([obj.points, obj.points[:1]])
            lines.setdefault(obj.kind, []).append(pts)
    for kind, segs in lines.items():
        if kind == "glass":  # a pane: a wide translucent band, so that it stands out from the walls
            band = LineCollection(
                segs, colors=KIND_COLORS[kind], linewidths=5.0, alpha=0.35, label="glass pane"
            )
            ax.add_collection(band)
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
    body = to_world(pose, body_outline(sim.rig.mounts))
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
    _legend(ax)
    ax.grid(alpha=0.2)
    out = Path(out)
    _save_png(fig, out)
    return f


def is_dataset_path(path) -> bool:
    """Whether ``path`` names a dataset (an HDF5 file or a shard directory with ``manifest.json``) rather
    than a scene file or a family name."""
    p = Path(path)
    if p.is_dir():
        return (p / "manifest.json").exists() or p.with_name(p.name + ".parts").is_dir()
    if p.suffix.lower() in (".h5", ".hdf5"):
        return True
    if p.is_file():
        import h5py

        return bool(h5py.is_hdf5(p))
    return False


def dataset_frame_title(path, k: int) -> tuple[str, dict]:
    """The two title lines of frame ``k`` of a dataset (where it comes from; its label and signals), and
    the frame's record ``{"xy", "kind", "sensor", "pose", "label", "signals", "failing", "mounts"}``."""
    from slamfd.core.dataset import open_dataset

    from .labels import LabelRule

    with open_dataset(path) as ds:
        n = len(ds)
        if not -n <= k < n:
            from slamfd.core.errors import DatasetError

            raise DatasetError(f"{path}: frame {k} is outside the dataset's {n} frames (0 to {n - 1})")
        k = k % n
        beams = ds.frame(k, ("xy", "kind", "sensor"))
        seq = ds.sequences[int(ds.frames["sequence"][k])]
        # each signal of frame k: a float, or an array for the (F, 4) aberrance/<backend> columns
        signals = {
            name: float(v[k]) if np.ndim(v) == 1 else np.asarray(v[k], dtype=np.float64)
            for name, v in ds.signals.items()
        }
        rule = LabelRule.from_yaml(ds.attrs.get("label_rule", "") or "{}", f"{path}: label_rule")
        failing = [g for g, bad in rule.failures(signals).items() if bool(bad)]
        label = int(ds.frames["label"][k])
        record = {
            "xy": beams["xy"].astype(np.float64),
            "kind": beams["kind"],
            "sensor": beams["sensor"],
            "pose": ds.frames["pose"][k],
            "label": label,
            "signals": signals,
            "failing": failing,
            "mounts": np.asarray(ds.sensors.get("mount_poses", np.zeros((1, 3))), dtype=np.float64),
            "index": int(ds.frames["index"][k]),
            "t": float(ds.frames["t"][k]),
            "family": str(ds.frames["family"][k]),
            "sequence": seq["name"],
        }
    head = (
        f"{Path(path).name}: frame {k} (sequence {record['sequence']}, family {record['family']}, "
        f"frame {record['index']}, t = {record['t']:.2f} s), {len(record['xy'])} returns"
    )
    from .labels import SIGMA_CAP

    s = signals
    cap = " (the cap: unobservable)" if s["crb_sigma_xy"] >= SIGMA_CAP * 0.999 else ""
    sig = (
        f"label {label:+d} ({'failure: ' + ', '.join(failing) if label < 0 else 'favorable'}); "
        f"crb_sigma_xy {s['crb_sigma_xy']:.3g} m{cap}, "
        f"crb_sigma_yaw {np.degrees(s['crb_sigma_yaw']):.3g} deg, "
        f"ambiguity {s['ambiguity']:.3g}, match {s['match_translation']:.3g} m / "
        f"{np.degrees(s['match_rotation']):.3g} deg"
    )
    return f"{head}\n{sig}", record


def render_dataset_png(path, k: int, out, overlay=None, extent: float | None = None) -> dict:
    """Draw frame ``k`` of a stored dataset (simulated or imported) into the PNG file ``out``.

    Drawn, in the vehicle frame (the dataset stores the returns, not the scene): the returns coloured by
    their ground-truth kind, the sensor mounts, and in the title the frame's label, which signal group
    fails the stored rule, and the label signals. With ``overlay`` (``slamfd render --detector``), the
    detector's clusters and fits are drawn and the paper's rules' decision on this scan is added to the
    title.

    Parameters
    ----------
    path : dataset file or shard directory.
    k : frame number in the dataset (negative counts from the end).
    out : PNG file to write.
    overlay : optional ``overlay(ax, frame, to_world)`` returning a
        result with an optional ``decision`` (+1/-1), as :class:`detector.descriptors.SceneAnalysis` has.
    extent : half width of the view, metres; default: fit the returns (at most 120 m).

    Returns
    -------
    dict
        The frame's record (see :func:`dataset_frame_title`), with ``decision`` (+1/-1 or None).
    """
    from types import SimpleNamespace

    from matplotlib.figure import Figure

    title, rec = dataset_frame_title(path, k)
    xy, kind = rec["xy"], rec["kind"]
    fig = Figure(figsize=(10, 10))
    ax = fig.subplots()
    for code in np.unique(kind):
        m = kind == code
        name = KINDS[code] if 0 <= code < len(KINDS) else "none"
        ax.scatter(
            xy[m, 0], xy[m, 1], s=3, color=KIND_COLORS.get(name, "0.5"), label=f"{name} ({m.sum()})", zorder=3
        )
    for j, m in enumerate(rec["mounts"].reshape(-1, 3)):
        ax.plot(m[0], m[1], "k^" if j == 0 else "k.", ms=6, zorder=5)
    rec["decision"] = None
    if overlay is not None:
        analysis = overlay(ax, SimpleNamespace(xy=xy), None)
        decision = getattr(analysis, "decision", None)
        if decision is not None:
            rec["decision"] = int(decision)
            word = "favorable" if rec["decision"] > 0 else "failure"
            agree = "agrees with" if rec["decision"] == rec["label"] else "disagrees with"
            title += f"\nrules: {rec['decision']:+d} ({word}), {agree} the label"
    if extent is None:
        extent = float(min(120.0, max(20.0, np.abs(xy).max() + 5.0))) if len(xy) else 120.0
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, vehicle frame)")
    ax.set_ylabel("y (m, vehicle frame)")
    ax.set_title(title, fontsize=9)
    _legend(ax)
    ax.grid(alpha=0.2)
    _save_png(fig, out)
    return rec


def _save_png(fig, out) -> None:
    """Write ``fig`` as a PNG to exactly ``out`` (matplotlib would add ``.png`` to a name without one)."""
    fig.savefig(Path(out), dpi=110, bbox_inches="tight", format="png")
