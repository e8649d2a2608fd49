"""The scene registry: every family and circuit by name, ``make_scene``, semantic labels and sections.

:data:`FAMILIES` is the one explicit table of scene names (the nine families of Figure 1, four indoor
families for robots and the three circuits): ``make_scene(name, seed, **params)`` builds one,
``semantic_label(scene)`` gives the label the paper's Figure 1 attaches to it (+1 favorable, -1 failure),
and ``section_at(scene, t)`` the family a circuit is in at time ``t``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamfd.core.errors import SceneError

from . import circuits, families, randomworld
from .families import FRAME_DT, ParamSpec
from .model import Scene
from .yamlio import load_scene

#: Fastest the vehicle may go, m/s (130 km/h): the motion-prior window of the ``ambiguity`` label signal
#: (docs/labels.md) is a disc of radius ``V_MAX * FRAME_DT`` around the previous pose. This is its one home:
#: ``simulator.labels`` imports it.
V_MAX = 130.0 / 3.6
#: Converging roadsides at a smaller angle than this (degrees) are as good as parallel.
MIN_CONVERGING_ANGLE = 3.0
#: The label of a scene without one (a hand-written YAML scene).
UNLABELED = 0


def _always(label: int) -> Callable[[dict], int]:
    return lambda params: label


def _roadside_label(params: dict) -> int:
    return 1 if params.get("boulder", False) else -1


def _converging_label(params: dict) -> int:
    return 1 if params.get("angle", 10.0) >= MIN_CONVERGING_ANGLE else -1


def pole_window(speed: float = 10.0, v_max: float = V_MAX, dt: float = FRAME_DT) -> float:
    """Spacing (m) up to which identical poles are ambiguous: ``(v_max + speed) * dt``.

    The scan at t can be matched anywhere within ``v_max * dt`` of the pose at t - 1, and the vehicle has
    moved ``speed * dt`` since: a row of poles that repeats within that reach matches as well one pole
    off (3.69 m at 10 m/s).
    """
    return (v_max + speed) * dt


def _poles_label(params: dict) -> int:
    return -1 if params.get("spacing", 0.0) <= pole_window(params.get("speed", 10.0)) else 1


def _corridor_label(params: dict) -> int:
    # flush doors are only a change of remission; recessed ones show jambs that fix the position, unless
    # the doors repeat within the motion-prior reach (then a shift by one pitch fits as well: the poles)
    recessed = params.get("doors", False) and params.get("door_depth", 0.0) > 0
    within = params.get("door_spacing", 0.0) <= pole_window(params.get("speed", 1.0))
    return 1 if recessed and not within else -1


def _hall_label(params: dict) -> int:
    return 1 if families.indoor.hall_reach(params) <= families.ROBOT_SCANNER_RANGE else -1


def _warehouse_label(params: dict) -> int:
    return -1 if params.get("spacing", 0.0) <= pole_window(params.get("speed", 1.0)) else 1


@dataclass(frozen=True)
class Family:
    """One registry entry.

    Attributes
    ----------
    name : the contract name.
    build : ``build(rng, **params) -> Scene``.
    spec : its parameters (names, defaults and ranges).
    description : one line.
    label : ``label(params) -> +1 | -1``, the Figure 1 semantic label of a scene built with ``params``.
    label_text : how the label is decided, for listings.
    circuit : True for a long circuit (per-section labels in ``scene.params["sections"]``).
    recorded : keys its scenes record in ``scene.params`` beyond ``spec`` (derived values, sections).
    """

    name: str
    build: Callable[..., Scene]
    spec: ParamSpec
    description: str
    label: Callable[[dict], int]
    label_text: str
    circuit: bool = False
    recorded: tuple[str, ...] = ()

    @property
    def param_keys(self) -> frozenset:
        """Every key a scene of this family may carry in ``scene.params``."""
        return frozenset(self.spec.names) | frozenset(self.recorded)


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family(
            "roadside",
            families.roadside,
            families.ROADSIDE,
            "one roadside, the other side open (Fig. 1a); boulder=true adds salient boulders",
            _roadside_label,
            "-1; +1 with boulder",
        ),
        Family(
            "converging-roadsides",
            families.converging_roadsides,
            families.CONVERGING,
            "two roadsides at an angle (Fig. 1b): together they fix the position",
            _converging_label,
            f"+1 (-1 if angle < {MIN_CONVERGING_ANGLE:g} deg)",
        ),
        Family(
            "parallel-walls",
            families.parallel_walls,
            families.PARALLEL,
            "two parallel roadsides (Fig. 1c): nothing fixes the position along the road",
            _always(-1),
            "-1",
        ),
        Family(
            "tunnel",
            families.tunnel,
            families.TUNNEL,
            "a long tunnel: two close walls without openings",
            _always(-1),
            "-1",
        ),
        Family(
            "concentric-arcs",
            families.concentric_arcs,
            families.ARCS,
            "roundabout or curved tunnel, driven around at a constant radius",
            _always(-1),
            "-1",
            recorded=("drive_radius",),
        ),
        Family(
            "repetitive-poles",
            families.repetitive_poles,
            families.POLES,
            "identical poles at a regular spacing, nothing else salient (Fig. 1e)",
            _poles_label,
            "-1 if spacing <= (v_max + speed) dt (3.69 m at 10 m/s), else +1",
        ),
        Family(
            "vegetation",
            families.vegetation,
            families.VEGETATION,
            "hedges, bushes and optionally a dusty road, nothing solid (Fig. 1f)",
            _always(-1),
            "-1",
        ),
        Family(
            "mobile-objects",
            families.mobile_objects,
            families.MOBILE,
            "dense traffic on an open highway, nothing static in range by default (Fig. 1d)",
            _always(-1),
            "-1",
        ),
        Family(
            "urban",
            families.urban,
            families.URBAN,
            "city blocks, junctions, car parks, trees and parked cars: salient",
            _always(1),
            "+1",
        ),
        Family(
            "corridor",
            families.corridor,
            families.CORRIDOR,
            "indoor: a long corridor, two parallel walls, maybe flush doors at a regular pitch",
            _corridor_label,
            "-1; +1 with recessed doors (door_depth > 0) beyond the prior reach",
        ),
        Family(
            "office",
            families.office,
            families.OFFICE,
            "indoor: a corridor lined with side rooms, doorways, corners and furniture",
            _always(1),
            "+1",
        ),
        Family(
            "hall",
            families.hall,
            families.HALL,
            "indoor: a big open hall, maybe a grid of pillars; mostly nothing in a robot scanner's reach",
            _hall_label,
            f"-1 if nothing static within {families.ROBOT_SCANNER_RANGE:g} m of the route, else +1",
        ),
        Family(
            "warehouse-aisles",
            families.warehouse_aisles,
            families.WAREHOUSE,
            "indoor: an aisle between racks, uprights at a regular pitch before the back panels",
            _warehouse_label,
            "-1 if spacing <= (v_max + speed) dt (2.97 m at 1 m/s), else +1",
        ),
        Family(
            "random-world",
            randomworld.random_world,
            randomworld.RANDOM_WORLD,
            "domain randomization: a road or indoor world composed of every family's primitives, its route, "
            "sensor, odometry and local map drawn per sequence",
            _always(UNLABELED),
            "none (0): the objective labels only",
            recorded=(
                "primitives",
                "features",
                "stretches",
                "lanes",
                "floor_area",
                "route_clearance",
                "building_attempts",
            ),
        ),
        Family(
            "plaisir-like",
            circuits.plaisir_like,
            circuits.PLAISIR,
            "car park, roundabouts, dusty roads, rural roads with one roadside, some traffic (~14 km)",
            _always(UNLABELED),
            "per section",
            circuit=True,
            recorded=("lanes", "sections"),
        ),
        Family(
            "amsterdam-like",
            circuits.amsterdam_like,
            circuits.AMSTERDAM,
            "highways with traffic, exits and guardrails",
            _always(UNLABELED),
            "per section",
            circuit=True,
            recorded=("sections",),
        ),
        Family(
            "kitti01-like",
            circuits.kitti01_like,
            circuits.KITTI01,
            "a highway with exits and traffic, about 1100 frames (KITTI odometry 01)",
            _always(UNLABELED),
            "per section",
            circuit=True,
            recorded=("sections",),
        ),
    )
}


def _unknown(name: str) -> SceneError:
    return SceneError(
        f"unknown scene family {name!r}; valid families: {', '.join(FAMILIES)}; or give a scene .yaml file"
    )


def make_scene(name, seed=0, **params) -> Scene:
    """Build the scene ``name`` with ``seed``: a family or circuit name, or the path of a scene YAML file.

    Parameters
    ----------
    name : a key of :data:`FAMILIES`, or a path (``str`` or ``Path``) to a ``.yaml`` / ``.yml`` file.
    seed : int, :class:`numpy.random.SeedSequence` or :class:`numpy.random.Generator`; the same seed gives
        the same scene, array for array.
    **params : family parameters; those not given are drawn from the seed.

    Raises
    ------
    SceneError
        For an unknown name or parameter (listing the valid ones), a bad parameter value, or a bad file.
    """
    if isinstance(name, Path) or str(name).lower().endswith((".yaml", ".yml")):
        if params:
            raise SceneError(f"{name}: a scene file takes no parameters, but got {', '.join(params)}")
        return load_scene(name)
    family = FAMILIES.get(name)
    if family is None and isinstance(name, str) and ("/" in name or Path(name).exists()):
        if Path(name).is_dir():
            raise SceneError(f"{name}: is a directory, not a scene file")
        if Path(name).exists():
            raise SceneError(f"{name}: is not a scene file (a scene file ends in .yaml or .yml)")
        raise SceneError(f"{name}: no such scene file or family")
    if family is None:
        raise _unknown(name)
    return family.build(np.random.default_rng(seed), **params)


def semantic_label(scene: Scene, t: float | None = None) -> int:
    """The Figure 1 label of ``scene``: +1 favorable, -1 failure, :data:`UNLABELED` (0) if it has none.

    For a circuit, the label of the section the vehicle is in at time ``t`` (seconds), which is then
    required; a circuit's sections carry their family's label in ``scene.params["sections"]``.
    """
    sections = scene.params.get("sections")
    if sections:
        if t is None:
            raise SceneError(f"{scene.name}: a circuit has one label per section; pass the time t")
        return int(_section(scene, t)["label"])
    family = FAMILIES.get(scene.family or "")
    return family.label(scene.params) if family is not None else UNLABELED


def _section(scene: Scene, t: float) -> dict:
    sections = scene.params["sections"]
    s = scene.trajectory.speed * t
    starts = [sec["start"] for sec in sections]
    return sections[max(0, int(np.searchsorted(starts, s, side="right")) - 1)]


def section_at(scene: Scene, t: float) -> str | None:
    """The family the vehicle drives through at time ``t`` (seconds).

    For a circuit the family of its section at ``t`` (sections are arc-length intervals
    ``[start, end)`` of the route in ``scene.params["sections"]``); otherwise ``scene.family``.
    """
    if scene.params.get("sections"):
        return _section(scene, t)["family"]
    return scene.family


def list_scenes() -> list[dict]:
    """Every registry entry as plain data: name, circuit flag, description, label and parameters."""
    return [
        {
            "name": f.name,
            "circuit": f.circuit,
            "description": f.description,
            "label": f.label_text,
            "params": [(p.name, p.describe(), p.help) for p in f.spec.params],
        }
        for f in FAMILIES.values()
    ]
