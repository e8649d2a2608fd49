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
)
KIND_CODE: dict[str, int] = {name: code for code, name in enumerate(KINDS)}

STATIC_KINDS = frozenset(KINDS[1:9]) | {"clutter", "door"}
VOLUME_KINDS = frozenset({"vegetation", "dust"})
MOBILE_KINDS = frozenset({"car", "truck", "pedestrian", "cyclist", "person"})


def kind_code(name: str) -> int:
    """Return the integer code of kind ``name``; raise :class:`SceneError` (a ``ValueError``) listing the
    valid kinds."""
    try:
        return KIND_CODE[name]
    except KeyError:
        raise SceneError(f"unknown kind {name!r}; valid kinds: {', '.join(KINDS[1:])}") from None
