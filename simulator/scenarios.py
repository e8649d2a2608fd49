"""The Figure 1 cases of the paper as scenes with the geometry each case needs, and their simulated frames.

Every case is a straight or circular drive of :data:`FRAMES` frames at 10 m/s (20 m of road) with the
default sensor rig and odometry noise. Each builder returns ``(scene, expected label)``; :data:`CASES`
holds them by name, :data:`REASON` names the label signal that makes each failure case fail, and
:func:`make_case` simulates a case into a :class:`ScenarioCase` (frames, true poses, odometry, the
objective label signals and the expected label). :func:`scene_case` does the same for any scene, a
user's scene file included. These are the reference geometries the default label rule is calibrated on;
the pytest kit (:mod:`simulator.testing`) serves them as fixtures.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from scenes.model import Box, Circle, LineTrajectory, Polygon, Polyline, Scene, Volume, WaypointTrajectory
from slamfd.core.errors import InputError

FRAMES = 25
SPEED = 10.0


def _line(frames=FRAMES):
    return LineTrajectory(np.array([0.0, 0.0, 0.0]), SPEED, frames)


def roadside():
    """Fig. 1a without the boulder: one straight roadside 5 m to the left."""
    return Scene("roadside", static=(Polyline([[-150, 5], [250, 5]], kind="curb"),), trajectory=_line()), -1


def roadside_boulder():
    """Fig. 1a: the same roadside with a salient boulder (an octagon of radius 1.2 m) 5.5 m to the right,
    beside the stretch driven."""
    a = np.arange(8) * np.pi / 4 + 0.2
    boulder = Polygon(np.c_[10.0 + 1.2 * np.cos(a), -5.5 + 1.2 * np.sin(a)], kind="boulder")
    return Scene(
        "roadside-boulder", static=(Polyline([[-150, 5], [250, 5]], kind="curb"), boulder), trajectory=_line()
    ), 1


def converging():
    """Fig. 1b: two roadsides that close in at 15 degrees."""
    slope = np.tan(np.deg2rad(15.0))
    right = [[-60, -3 - slope * 120], [60, -3]]
    return Scene(
        "converging",
        static=(Polyline([[-150, 5], [250, 5]], kind="curb"), Polyline(right, kind="curb")),
        trajectory=_line(),
    ), 1


def parallel_walls():
    """Fig. 1c: two parallel roadsides."""
    return Scene(
        "parallel-walls",
        static=(Polyline([[-150, 5], [250, 5]], kind="wall"), Polyline([[-150, -4], [250, -4]], kind="wall")),
        trajectory=_line(),
    ), -1


def tunnel():
    """A straight tunnel: close smooth walls on both sides, beyond the sensor range both ways."""
    return Scene(
        "tunnel",
        static=(
            Polyline([[-300, 3.5], [300, 3.5]], kind="wall"),
            Polyline([[-300, -3.5], [300, -3.5]], kind="wall"),
        ),
        trajectory=_line(),
    ), -1


def _arc(center, radius, a0, a1, n):
    a = np.linspace(a0, a1, n)
    return np.c_[center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)]


def concentric_arcs():
    """A roundabout driven around: the island (radius 15) and the outer edge (radius 23), the vehicle
    on the circle of radius 19 between them, counter-clockwise."""
    c = (0.0, 0.0)
    island = Polyline(_arc(c, 15.0, 0, 2 * np.pi, 721), kind="curb")
    outer = Polyline(_arc(c, 23.0, 0, 2 * np.pi, 721), kind="wall")
    route = _arc(c, 19.0, -np.pi / 2, 1.5 * np.pi, 361)
    traj = WaypointTrajectory(route, SPEED, FRAMES)
    return Scene("concentric-arcs", static=(island, outer), trajectory=traj), -1


def _pole_rows(spacing, y=4.0, x0=-60.0, x1=120.0):
    xs = np.arange(x0, x1, spacing)
    return tuple(Circle(np.array([x, s]), 0.15, kind="pole") for x in xs for s in (-y, y))


def poles(spacing: float):
    """Identical poles every ``spacing`` metres on both sides (Fig. 1e with a chosen spacing)."""
    return Scene(f"poles-{spacing:g}", static=_pole_rows(spacing), trajectory=_line())


def poles_close():
    """Fig. 1e: identical poles every 2 m on both sides, closer than the 2.9 m prior window."""
    return Scene("poles-close", static=_pole_rows(2.0), trajectory=_line()), -1


def poles_wide():
    """Fig. 1e, favorable: the same poles every 12 m, far wider than the window."""
    return Scene("poles-wide", static=_pole_rows(12.0), trajectory=_line()), 1


def vegetation():
    """Fig. 1f: hedges on both sides and nothing solid."""
    vols = (
        Volume("vegetation", np.array([[-80, 4], [120, 4], [120, 7], [-80, 7]]), density=2.0),
        Volume("vegetation", np.array([[-80, -7], [120, -7], [120, -4], [-80, -4]]), density=2.0),
    )
    return Scene("vegetation", volumes=vols, trajectory=_line()), -1


def dense_traffic():
    """Fig. 1d: a dense column of cars and trucks around the vehicle, nothing static in range."""
    rng = np.random.default_rng(7)
    mobile = []
    for lane, y in enumerate((-7.0, -3.5, 3.5, 7.0)):
        for x in np.arange(-40.0, 80.0, 9.0):
            truck = rng.uniform() < 0.3
            size = (12.0, 2.5) if truck else (4.5, 1.8)
            v = SPEED + rng.uniform(-3, 3) if lane < 2 else -SPEED
            mobile.append(
                Box(
                    np.array(size),
                    np.array([x + rng.uniform(-1, 1), y, 0.0 if v > 0 else np.pi]),
                    np.array([v, 0.0]),
                    kind="truck" if truck else "car",
                )
            )
    return Scene("dense-traffic", mobile=tuple(mobile), trajectory=_line()), -1


def urban():
    """Building corners along a street: salient."""
    blocks = []
    for x in (-30.0, -8.0, 14.0, 36.0):
        blocks.append(Polygon([[x, 6], [x + 15, 6], [x + 15, 20], [x, 20]], kind="building"))
        blocks.append(Polygon([[x + 5, -20], [x + 19, -20], [x + 19, -7], [x + 5, -7]], kind="building"))
    return Scene("urban", static=tuple(blocks), trajectory=_line()), 1


CASES = {
    "roadside": roadside,
    "roadside-boulder": roadside_boulder,
    "converging-roadsides": converging,
    "parallel-walls": parallel_walls,
    "tunnel": tunnel,
    "concentric-arcs": concentric_arcs,
    "poles-close": poles_close,
    "poles-wide": poles_wide,
    "vegetation": vegetation,
    "dense-traffic": dense_traffic,
    "urban": urban,
}


#: The label signal group (:meth:`slamfd.core.labelrule.LabelRule.failures`) that makes each failure
#: case fail.
REASON = {
    "roadside": "crb",
    "parallel-walls": "crb",
    "tunnel": "crb",
    "concentric-arcs": "crb",
    "poles-close": "ambiguity",
    "vegetation": "crb",
    "dense-traffic": "crb",
}
#: The cases whose static geometry leaves one translation unobservable: the road axis.
DEGENERATE = ("roadside", "parallel-walls", "tunnel")


@dataclass(frozen=True, eq=False)
class ScenarioCase:
    """A simulated scenario: its frames, the truth about them and the label expected of a detector.

    Attributes
    ----------
    name : str, the case name (a key of :data:`CASES`, or the scene's name).
    scene : :class:`scenes.model.Scene`.
    expected : int, +1 (favorable for SLAM) or -1 (failure): the case's label.
    reason : str or None, the signal group expected to fail (``crb``, ``ambiguity``, ``match``).
    seed : int, the simulation seed.
    frames : tuple of :class:`simulator.simulate.Frame`, frames ``0 .. F-1``.
    signals : dict of the per-frame objective label signals from ground truth: ``crb_sigma_xy`` (F,) m,
        ``crb_sigma_yaw`` (F,) rad, ``ambiguity`` (F,), ``match_error`` (F, 2) m and rad, ``label`` (F,)
        int8 (see :func:`simulator.labels.labeled_frames`).
    """

    name: str
    scene: object
    expected: int
    reason: str | None
    seed: int
    frames: tuple
    signals: dict

    def __len__(self) -> int:
        return len(self.frames)

    @property
    def scans(self) -> list[np.ndarray]:
        """The F scans, (N, 2) float64 metres, vehicle frame, as the sensors report them."""
        return [f.xy for f in self.frames]

    @property
    def poses(self) -> np.ndarray:
        """(F, 3) true poses x, y, yaw, world frame."""
        return np.array([f.pose for f in self.frames], dtype=np.float64).reshape(-1, 3)

    @property
    def odom(self) -> np.ndarray:
        """(F, 3) odometry poses, world frame."""
        return np.array([f.odom for f in self.frames], dtype=np.float64).reshape(-1, 3)

    @property
    def t(self) -> np.ndarray:
        """(F,) frame times, seconds."""
        return np.array([f.t for f in self.frames], dtype=np.float64)

    @property
    def labels(self) -> np.ndarray:
        """(F,) the objective per-frame labels (+1 / -1) from ground truth."""
        return self.signals["label"]

    def __repr__(self) -> str:
        return (
            f"ScenarioCase({self.name!r}, expected={self.expected:+d}, frames={len(self)}, seed={self.seed})"
        )


def _simulate(name: str, scene, expected: int, reason, frames: int, seed: int, rule) -> ScenarioCase:
    from simulator.labels import labeled_frames

    out = list(labeled_frames(scene, seed, 0, frames, rule=rule))
    keys = ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error", "label")
    signals = {k: np.array([s[k] for _, s in out]) for k in keys}
    return ScenarioCase(name, scene, int(expected), reason, int(seed), tuple(f for f, _ in out), signals)


def _check_size(frames: int, seed: int) -> None:
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1:
        raise InputError(f"frames must be an integer >= 1, but was {frames!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, but was {seed!r}")


def make_case(name: str, frames: int = FRAMES, seed: int = 0, rule=None) -> ScenarioCase:
    """Simulate Figure 1 case ``name`` for ``frames`` frames with ``seed``, labeled by ``rule``.

    Parameters
    ----------
    name : a key of :data:`CASES`.
    frames : int >= 1, default :data:`FRAMES` (25).
    seed : int >= 0, the simulation seed (the same seed gives identical frames).
    rule : :class:`slamfd.core.labelrule.LabelRule`, default the default rule. Cases with the default rule are
        cached, so fixtures of many tests share one simulation.

    Raises
    ------
    KeyError naming the valid cases, for an unknown name; ValueError for a bad size or seed.
    """
    if name not in CASES:
        raise KeyError(f"no Figure 1 case {name!r}; the cases are: {', '.join(CASES)}")
    _check_size(frames, seed)
    if rule is None:
        return _cached_case(name, int(frames), int(seed))
    scene, expected = CASES[name]()
    return _simulate(name, scene, expected, REASON.get(name), int(frames), int(seed), rule)


@lru_cache(maxsize=64)
def _cached_case(name: str, frames: int, seed: int) -> ScenarioCase:
    scene, expected = CASES[name]()
    return _simulate(name, scene, expected, REASON.get(name), frames, seed, None)


def scene_case(
    scene,
    expected: int | None = None,
    frames: int | None = None,
    seed: int = 0,
    rule=None,
    name: str | None = None,
) -> ScenarioCase:
    """Simulate any scene (a :class:`scenes.model.Scene`, a scene YAML file, or a family name) as a case.

    Parameters
    ----------
    scene : Scene, str or Path; a path is read with :func:`scenes.load_scene`, a family name built with
        :func:`scenes.make_scene` and ``seed``.
    expected : +1 or -1, the label the case must get; default: the majority of its objective per-frame
        labels (ground truth), failure on a tie.
    frames : int, default the scene trajectory's own frame count.
    seed : int >= 0, the simulation seed.
    rule : the label rule, default the default rule.
    name : the case name, default the scene's name.
    """
    from scenes import load_scene, make_scene

    if isinstance(scene, (str, Path)):
        text = str(scene)
        if text.endswith((".yaml", ".yml")) or Path(text).is_file():
            scene = load_scene(text)
        else:
            scene = make_scene(text, seed=seed)
    if frames is None:
        frames = int(scene.trajectory.frames)
    _check_size(frames, seed)
    if expected is not None and expected not in (1, -1):
        raise InputError(f"expected must be +1 or -1, but was {expected!r}")
    case = _simulate(name or scene.name, scene, expected or 0, None, int(frames), int(seed), rule)
    from simulator.labels import default_rule

    labels = case.signals["label"]
    if expected is None:
        expected = 1 if np.sum(labels == 1) > np.sum(labels == -1) else -1
    reason = None
    if expected == -1:
        fails = (rule or default_rule()).failures(case.signals)
        reason = max(fails, key=lambda k: int(np.sum(fails[k])))
    return ScenarioCase(case.name, scene, int(expected), reason, case.seed, case.frames, case.signals)
