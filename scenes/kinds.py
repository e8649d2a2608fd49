"""The one home of object kinds and their integer codes.

A return's ``kind`` (``frame.kind``) is one of these codes. Code 0 means "no object".
Ground truth only: the detector never sees kinds.
"""

from __future__ import annotations

from slamfd.core.errors import SceneError

#: Every kind, its position is its integer code. Append only: codes are stored in datasets.
KINDS: tuple[str, ...] = (
    "none",
    # static geometry
    "wall",
    "building",
    "pole",
    "boulder",
    "parked-car",
    "guardrail",
    "curb",
    "tree",
    # stochastic volumes
    "vegetation",
    "dust",
    # mobile objects
    "car",
    "truck",
    "pedestrian",
    "cyclist",
    # indoor realism (appended: codes are stored)
    "person",  # mobile: one walking leg of a person (a pair of legs each)
    "clutter",  # static: chair and table legs, boxes, cables
    "door",  # static: a door leaf, closed across its doorway or open into the room
    # glass (appended: codes are stored)
    "glass",  # static: a glass pane (a polyline of the glass material), and a return from the pane itself
    "glass-through",  # a return only: an object seen through a glass pane, at its true place
    "glass-phantom",  # a return only: a mirror phantom, an object seen in a pane, placed behind the pane
)
KIND_CODE: dict[str, int] = {name: code for code, name in enumerate(KINDS)}

STATIC_KINDS = frozenset(KINDS[1:9]) | {"clutter", "door", "glass"}
VOLUME_KINDS = frozenset({"vegetation", "dust"})
MOBILE_KINDS = frozenset({"car", "truck", "pedestrian", "cyclist", "person"})
#: Kinds of returns, never of objects: what a beam that met a glass pane saw beyond it (the return's
#: ``object`` is the object the beam hit after the pane). Neither is static: labels leave them out.
GLASS_RETURN_KINDS = frozenset({"glass-through", "glass-phantom"})


def kind_code(name: str) -> int:
    """Return the integer code of kind ``name``; raise :class:`SceneError` (a ``ValueError``) listing the
    valid kinds."""
    try:
        return KIND_CODE[name]
    except KeyError:
        raise SceneError(f"unknown kind {name!r}; valid kinds: {', '.join(KINDS[1:])}") from None
