"""The geometry reading of one scene does not move with the platform's speed (issue 16, docs/labels.md
"Speed"): a warehouse aisle is labeled alike at 1 and 12 m/s, by the five-Lux rig and by a 180 degree scanner,
where its rack pitch is within the motion-prior window at both speeds (a failure) and beyond its reach at both
(favorable)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from scenes import make_scene
from scenes.profiles import PROFILES
from simulator.labels import AMBIGUITY_MAX_INCIDENCE, ambiguity, labeled_frames
from slamfd.core.errors import InputError

#: Seeds of the aisles (none of them was used to choose the incidence cut, the refinement or the voxel).
SEEDS = (40, 41)
FRAMES = 12
SICK = {**PROFILES["sick-lms"], "max_range": 30.0, "rate": 12.5}


def failure_share(rig: str, speed: float, spacing: float) -> float:
    labels = []
    for seed in SEEDS:
        scene = make_scene("warehouse-aisles", seed=seed, speed=speed, spacing=spacing, frames=FRAMES)
        if rig == "sick":
            scene = dataclasses.replace(scene, sensor=SICK)
        labels += [int(s["label"]) for _, s in labeled_frames(scene, 0, 0, FRAMES)]
    return float(np.mean(np.asarray(labels) == -1))


@pytest.mark.parametrize(
    ("rig", "spacing", "expected"),
    # the 180 degree scanner's wide aisle is left out: its evidence is a few cells at any speed (ambiguity
    # 0.4-1.0 about the 0.9 threshold; 8 % against 21 % failures at these seeds), docs/labels.md "Speed"
    [("lux", 2.2, -1), ("sick", 2.2, -1), ("lux", 4.5, 1)],
)
def test_one_aisle_reads_alike_at_1_and_12_mps(rig, spacing, expected):
    # 2.2 m: within the 2.89 m window at both speeds; 4.5 m: beyond the reach at 12 m/s too (3.85 m).
    # before revision 4 (Lux, seeds 0-3): 21 % against 100 % failures with a 1.9 m pitch, 0 % against 42 %
    # at 4.5 m
    slow, fast = failure_share(rig, 1.0, spacing), failure_share(rig, 12.0, spacing)
    assert abs(slow - fast) <= 0.10, (slow, fast)
    share = (slow + fast) / 2 if expected == -1 else 1 - (slow + fast) / 2
    assert share >= 0.9, (slow, fast)


def test_grazing_returns_are_left_out_of_the_ambiguity():
    # a scan of poles every 2 m along y = 3 (frame t = t-1): only its grazing returns (beyond the cut) are
    # ambiguous by construction; with their incidence given they are not scored, and nothing is left
    x = np.arange(-20.0, 20.5, 2.0)
    scan = np.c_[x, np.full_like(x, 3.0)]
    beta = np.arctan2(np.abs(x), 3.0)  # the incidence on a wall y = 3
    grazing = beta > math.radians(AMBIGUITY_MAX_INCIDENCE)
    assert grazing.any() and not grazing.all()
    full = ambiguity(scan, scan, np.zeros(3))
    assert full > 0.9  # a shift by one pole fits: ambiguous
    cut = ambiguity(scan, scan, np.zeros(3), incidence=np.where(grazing, beta, np.nan))
    assert math.isfinite(cut) and cut > 0.9  # the unknown (NaN) ones are kept: the same reading
    assert math.isnan(ambiguity(scan[grazing], scan, np.zeros(3), incidence=beta[grazing]))
    with pytest.raises(InputError, match="one angle per return"):
        ambiguity(scan, scan, np.zeros(3), incidence=beta[:-1])
