"""Figure 1 scenario tests: the default label rule gives each case of the paper's Figure 1 its expected label.

The cases come from slamfd's pytest kit (:mod:`simulator.testing`, the ``slamfd`` plugin): ``figure1_case``
runs once per case of :data:`simulator.scenarios.CASES`, and ``slamfd_case`` builds one by name. A case's
label is asserted on the majority of its frames: at least :data:`MAJORITY` (80 %) of the
:data:`simulator.scenarios.FRAMES` (25) frames of a sequence get the expected label, the first frame (whose
map comes from the pre-roll) included. For the failure cases the signal that fails is asserted too, so a
rule that is right for the wrong reason fails the test.
"""

from __future__ import annotations

import numpy as np
import pytest

from simulator import scenarios, simulate
from simulator.labels import LabelRule, crb_covariance, default_rule, labeled_frames, static_mask
from simulator.scenarios import CASES, FRAMES, REASON

#: Fraction of a sequence's frames that must carry the case's expected label.
MAJORITY = 0.8


def test_figure1_case_gets_expected_label(figure1_case):
    case = figure1_case
    assert [f.index for f in case.frames] == list(range(FRAMES))
    share = np.mean(case.labels == case.expected)
    assert share >= MAJORITY, f"{case.name}: {share:.0%} of frames labeled {case.expected:+d}"
    if case.name in REASON:
        assert case.reason == REASON[case.name]
        failing = default_rule().failures(case.signals)[REASON[case.name]]
        assert np.mean(failing) >= MAJORITY, f"{case.name}: {case.reason} fails on {np.mean(failing):.0%}"


def test_expectations_cover_the_issue_table():
    expected = {name: make()[1] for name, make in CASES.items()}
    assert expected == {
        "roadside": -1,
        "roadside-boulder": 1,
        "converging-roadsides": 1,
        "parallel-walls": -1,
        "tunnel": -1,
        "concentric-arcs": -1,
        "poles-close": -1,
        "poles-wide": 1,
        "vegetation": -1,
        "dense-traffic": -1,
        "urban": 1,
    }
    assert set(REASON) == {name for name, e in expected.items() if e == -1}


def test_corridor_crb_axis_sigma_huge_across_small():
    scene, _ = scenarios.tunnel()
    frame = next(iter(simulate(scene, seed=0, frames=1, start=3)))
    m = static_mask(frame.kind)
    assert m.sum() > 500
    cov = crb_covariance(frame.xy[m], frame.normal[m], frame.incidence[m])
    # the vehicle drives along x: the axis of the tunnel
    assert np.sqrt(cov[0, 0]) > 100.0
    assert np.sqrt(cov[1, 1]) < 0.01


def test_poles_within_window_flag_ambiguity_wider_do_not(slamfd_case):
    threshold = default_rule().ambiguity
    close = slamfd_case("poles-close").signals["ambiguity"][1:]
    wide = slamfd_case("poles-wide").signals["ambiguity"][1:]
    assert np.median(close) > threshold
    assert np.mean(close > threshold) >= MAJORITY
    assert np.all(wide < threshold)
    assert np.median(wide) < 0.5 * threshold


@pytest.mark.parametrize(("spacing", "ambiguous"), [(3.1, True), (4.5, False)])
def test_pole_spacing_against_window_around_previous_pose(spacing, ambiguous):
    # at 10 m/s the truth is 0.8 m ahead of the previous pose, so a pole pitch s behind it is reachable
    # when s - 0.8 <= 2.89 m: 3.1 m is ambiguous although it exceeds the window radius, 4.5 m is not
    scene = scenarios.poles(spacing)
    amb = np.array([s["ambiguity"] for _, s in labeled_frames(scene, 0, 1, FRAMES)])
    flagged = amb > default_rule().ambiguity
    if ambiguous:
        assert np.mean(flagged) >= MAJORITY
    else:
        assert not flagged.any()


def test_rule_is_what_decides(slamfd_case):
    # the same signals with the ambiguity threshold raised out of reach make the close poles favorable
    lenient = LabelRule(ambiguity=1e9)
    case = slamfd_case("poles-close", rule=lenient)
    assert np.all(case.labels == lenient.apply(case.signals))
    assert np.mean(case.labels == 1) >= MAJORITY
    assert np.array_equal(case.signals["ambiguity"], slamfd_case("poles-close").signals["ambiguity"])
