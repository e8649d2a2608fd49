"""The project's own scan matcher and the paper's rules, held to the scenario kit (:mod:`simulator.testing`).

The reference matcher of the ``match`` label signal (small-gicp, :func:`slam.match.register`) must fail
along the road axis of the degenerate cases and recover offsets on salient ones. The paper's inference
rules (:class:`detector.RuleClassifier` on the 20 descriptors) must decide the geometric Figure 1 cases: on
the other three (close poles: ambiguity; vegetation and dense traffic) their decisions are measured in
docs/testing-kit.md, not asserted.
"""

from __future__ import annotations

import numpy as np
import pytest

from detector import RuleClassifier, SceneDescriptors
from simulator.testing import assert_detector, assert_matcher_degenerate, assert_matcher_recovers
from slam.match import register

#: The cases the paper's rules decide right (measured on 25 frames, seed 0).
RULES_CASES = (
    "roadside",
    "roadside-boulder",
    "converging-roadsides",
    "parallel-walls",
    "tunnel",
    "concentric-arcs",
    "poles-wide",
    "urban",
)


def paper_rules(scans):
    return RuleClassifier().predict(SceneDescriptors().transform(scans))


def test_reference_matcher_fails_along_the_road_axis(degenerate_case):
    along, across = assert_matcher_degenerate(register, degenerate_case)
    assert np.median(along) > 0.25 and np.median(across) < 0.05


@pytest.mark.parametrize("name", ["urban", "converging-roadsides"])
def test_reference_matcher_recovers_on_salient_cases(slamfd_case, name):
    along, across = assert_matcher_recovers(register, slamfd_case(name))
    assert np.all(along < 0.05) and np.all(across < 0.05)


@pytest.mark.slamfd_cases(*RULES_CASES)
def test_paper_rules_decide_the_geometric_cases(figure1_case, slamfd_settings):
    decisions = assert_detector(paper_rules, figure1_case, share=slamfd_settings.share)
    assert decisions.shape == (len(figure1_case),)
