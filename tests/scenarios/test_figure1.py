"""Figure 1 scenario tests: the default label rule gives each case of the paper's Figure 1 its expected label.

A case's label is asserted on the majority of its frames: at least :data:`MAJORITY` (80 %) of the
:data:`figure1.FRAMES` (25) frames of a sequence get the expected label, the first frame (whose map
comes from the pre-roll) included. For the failure cases the signal that fails is asserted too, so a
rule that is right for the wrong reason fails the test.
"""

from __future__ import annotations

import numpy as np
import pytest

from simulator import simulate
from simulator.labels import LabelRule, crb_covariance, default_rule, labeled_frames, static_mask

from . import figure1
from .figure1 import CASES, FRAMES

#: Fraction of a sequence's frames that must carry the case's expected label.
MAJORITY = 0.8

#: The signal that makes each failure case fail (on at least MAJORITY of its frames).
REASON = {
    "roadside": "crb",
    "parallel-walls": "crb",
    "tunnel": "crb",
    "concentric-arcs": "crb",
    "poles-close": "ambiguity",
    "vegetation": "crb",
    "dense-traffic": "crb",
}


def _run(case: str, seed: int = 0, rule: LabelRule | None = None):
    scene, expected = CASES[case]()
    out = list(labeled_frames(scene, seed, 0, FRAMES, rule=rule))
    assert [f.index for f, _ in out] == list(range(FRAMES))
    return out, expected


def _stack(out):
    keys = ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error", "label")
    return {k: np.array([s[k] for _, s in out]) for k in keys}


@pytest.mark.parametrize("case", list(CASES))
def test_figure1_case_gets_expected_label(case):
    out, expected = _run(case)
    sig = _stack(out)
    share = np.mean(sig["label"] == expected)
    assert share >= MAJORITY, f"{case}: {share:.0%} of frames labeled {expected:+d}"
    if case in REASON:
        failing = default_rule().failures(sig)[REASON[case]]
        assert np.mean(failing) >= MAJORITY, f"{case}: {REASON[case]} fails on {np.mean(failing):.0%}"


def test_expectations_cover_the_issue_table():
    expected = {name: make()[1] for name, make in CASES.items()}
    assert expected == {
        "roadside": -1, "roadside-boulder": 1, "converging-roadsides": 1, "parallel-walls": -1,
        "tunnel": -1, "concentric-arcs": -1, "poles-close": -1, "poles-wide": 1, "vegetation": -1,
        "dense-traffic": -1, "urban": 1,
    }


def test_corridor_crb_axis_sigma_huge_across_small():
    scene, _ = figure1.tunnel()
    frame = next(iter(simulate(scene, seed=0, frames=1, start=3)))
    m = static_mask(frame.kind)
    assert m.sum() > 500
    cov = crb_covariance(frame.xy[m], frame.normal[m], frame.incidence[m])
    # the vehicle drives along x: the axis of the tunnel
    assert np.sqrt(cov[0, 0]) > 100.0
    assert np.sqrt(cov[1, 1]) < 0.01


def test_poles_within_window_flag_ambiguity_wider_do_not():
    threshold = default_rule().ambiguity
    close = _stack(_run("poles-close")[0])["ambiguity"][1:]
    wide = _stack(_run("poles-wide")[0])["ambiguity"][1:]
    assert np.median(close) > threshold
    assert np.mean(close > threshold) >= MAJORITY
    assert np.all(wide < threshold)
    assert np.median(wide) < 0.5 * threshold


@pytest.mark.parametrize(("spacing", "ambiguous"), [(3.1, True), (4.5, False)])
def test_pole_spacing_against_window_around_previous_pose(spacing, ambiguous):
    # at 10 m/s the truth is 0.8 m ahead of the previous pose, so a pole pitch s behind it is reachable
    # when s - 0.8 <= 2.89 m: 3.1 m is ambiguous although it exceeds the window radius, 4.5 m is not
    scene = figure1.poles(spacing)
    amb = np.array([s["ambiguity"] for _, s in labeled_frames(scene, 0, 1, FRAMES)])
    flagged = amb > default_rule().ambiguity
    if ambiguous:
        assert np.mean(flagged) >= MAJORITY
    else:
        assert not flagged.any()


def test_rule_is_what_decides():
    # the same signals with the ambiguity threshold raised out of reach make the close poles favorable
    lenient = LabelRule(ambiguity=1e9)
    out, _ = _run("poles-close", rule=lenient)
    sig = _stack(out)
    assert np.all(sig["label"] == lenient.apply(sig))
    assert np.mean(sig["label"] == 1) >= MAJORITY
