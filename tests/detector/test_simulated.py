"""The detector against ground truth on simulated five-sensor Lux frames.

Measured with the default config on :func:`corridor` (seed 0, 20 frames; simulator of 13 Dec 2026 21:30 UTC):
purity 0.998; completeness 0.681 (0.732 within 20 m: walls are cut by the shadows of the poles, the tree, the
car and the hedge; far grazing stretches break up where their spacing outgrows eq. 1's window); walls to
line-segments 115/140 (0.82: most misses are far wall stretches merged with the poles 1.5 m in front of them,
where the window exceeds 1.5 m); poles to circle-arcs 36/39 (0.92); vegetation to noisy/non-qualified 20/20.
The floors sit below these.
"""

from __future__ import annotations

import numpy as np
import pytest

from scenes import make_scene
from scenes.kinds import KIND_CODE
from scenes.model import Circle, LineTrajectory, Polygon, Polyline, Scene, Volume
from simulator import simulate

from .simeval import evaluate


def corridor() -> Scene:
    """Two walls, a row of poles, a tree, a parked car and a hedge in front of the right wall."""
    hedge = np.array([[-30.0, -6.5], [0.0, -6.5], [0.0, -5.0], [-30.0, -5.0]])
    poles = tuple(Circle(np.array([x, 4.5]), 0.15, kind="pole") for x in (10.0, 22.0, 34.0, 46.0))
    return Scene(
        name="detector-corridor",
        static=(
            Polyline(np.array([[-100.0, 6.0], [300.0, 6.0]]), kind="wall"),
            Polyline(np.array([[-100.0, -8.0], [300.0, -8.0]]), kind="wall"),
            Circle(np.array([15.0, -5.0]), 0.3, kind="tree"),
            Polygon(np.array([[5.0, -5.5], [9.5, -5.5], [9.5, -3.7], [5.0, -3.7]]), kind="parked-car"),
        )
        + poles,
        volumes=(Volume("vegetation", hedge, density=3.0),),
        trajectory=LineTrajectory(np.zeros(3), speed=10.0, frames=20),
    )


@pytest.fixture(scope="module")
def corridor_frames():
    return list(simulate(corridor(), seed=0))


def test_clusters_are_pure_and_complete(corridor_frames):
    r = evaluate(corridor_frames)
    assert r["purity"] >= 0.95
    assert r["completeness"] >= 0.6


def test_classes_agree_with_object_kinds(corridor_frames):
    agree = evaluate(corridor_frames)["agreement"]
    ok, total = agree[KIND_CODE["wall"]]
    assert total >= 20 and ok / total >= 0.75  # walls -> line-segments
    ok, total = agree[KIND_CODE["pole"]]
    assert total >= 20 and ok / total >= 0.80  # poles -> circle-arcs
    ok, total = agree[KIND_CODE["vegetation"]]
    assert total >= 10 and ok / total >= 0.90  # vegetation -> noisy or non-qualified


def _family_frames(name, frames=20):
    return list(simulate(make_scene(name, seed=0), seed=0, frames=frames))


# measured (seed 0, 20 frames): urban purity 0.953 completeness 0.966; parallel-walls walls 43/43 lines;
# repetitive-poles poles 106/109 circle-arcs; vegetation 231/348 noisy or non-qualified (0.66: the rest are
# mostly small fragments of a dense hedge's front face, median 6 points, that pass as line-segments)
def test_urban_clusters_are_pure_and_complete():
    r = evaluate(_family_frames("urban"))
    assert r["purity"] >= 0.9 and r["completeness"] >= 0.9


@pytest.mark.parametrize(
    ("family", "kind", "floor"),
    [("parallel-walls", "wall", 0.95), ("repetitive-poles", "pole", 0.9), ("vegetation", "vegetation", 0.55)],
)
def test_family_classes_agree_with_kinds(family, kind, floor):
    ok, total = evaluate(_family_frames(family))["agreement"][KIND_CODE[kind]]
    assert total >= 20 and ok / total >= floor
