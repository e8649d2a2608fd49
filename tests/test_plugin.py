"""The pytest kit (:mod:`simulator.testing`): a small user project in a temporary directory runs it through
its ``pytest11`` entry point; and the assertion helpers against right and wrong detectors and matchers."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from importlib.metadata import entry_points

import numpy as np
import pytest

from simulator.scenarios import CASES, make_case, scene_case
from simulator.testing import assert_detector, assert_matcher_degenerate, assert_matcher_recovers
from slam.match import register

#: The cases of the user project: the four geometric failures and four favorable cases.
USER_CASES = (
    "roadside roadside-boulder converging-roadsides parallel-walls tunnel concentric-arcs poles-wide urban"
)

USER_TEST = """
import os

import numpy as np

from detector import RuleClassifier, SceneDescriptors
from simulator.testing import assert_detector

MODE = os.environ["KIT_DETECTOR"]


def my_detector(scans):
    if MODE == "always-favorable":
        return np.ones(len(scans), dtype=int)
    return RuleClassifier().predict(SceneDescriptors().transform(scans))


def test_my_detector(figure1_case, slamfd_settings):
    assert len(figure1_case) == slamfd_settings.frames == 6
    assert_detector(my_detector, figure1_case, share=slamfd_settings.share)


def test_my_scene_files(scene_file_case):
    assert len(scene_file_case) == 6
    assert np.mean(scene_file_case.labels == scene_file_case.expected) >= 0.8
    assert scene_file_case.expected == (-1 if scene_file_case.name == "my-tunnel" else 1)
"""

TUNNEL_YAML = """\
name: my-tunnel
static:
  - {type: polyline, points: [[-300, 3.5], [300, 3.5]], kind: wall}
  - {type: polyline, points: [[-300, -3.5], [300, -3.5]], kind: wall}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 50}
"""
BLOCKS_YAML = (
    """\
name: my-street
static:
"""
    + "".join(
        f"  - {{type: polygon, points: [[{x}, 6], [{x + 15}, 6], [{x + 15}, 20], [{x}, 20]], "
        f"kind: building}}\n  - {{type: polygon, points: [[{x + 5}, -20], [{x + 19}, -20], "
        f"[{x + 19}, -7], [{x + 5}, -7]], kind: building}}\n"
        for x in (-30, -8, 14, 36)
    )
    + """\
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 50}
"""
)


@pytest.fixture(scope="module")
def user_project(tmp_path_factory):
    root = tmp_path_factory.mktemp("user-project")
    (root / "pytest.ini").write_text(
        textwrap.dedent(f"""\
        [pytest]
        slamfd_frames = 6
        slamfd_cases = {USER_CASES}
        slamfd_scenes = my_scenes/my-tunnel.yaml:-1 my_scenes/my-street.yaml
        """)
    )
    (root / "my_scenes").mkdir()  # a root folder scenes/ would shadow slamfd's package (editable install)
    (root / "my_scenes" / "my-tunnel.yaml").write_text(TUNNEL_YAML)
    (root / "my_scenes" / "my-street.yaml").write_text(BLOCKS_YAML)
    (root / "test_mine.py").write_text(USER_TEST)
    return root


def run_user(root, detector: str, *args):
    env = {**os.environ, "KIT_DETECTOR": detector}
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", *args]
    return subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=600)


def test_the_plugin_is_registered_as_a_pytest11_entry_point():
    (ep,) = [e for e in entry_points(group="pytest11") if e.name == "slamfd"]
    assert ep.value == "simulator.pytest_plugin"


NOT_THE_KIT = """
import sys


def test_the_kit_is_loaded_but_not_its_cases():
    assert "simulator.pytest_plugin" in sys.modules
    heavy = [m for m in ("numba", "numpy", "simulator.scenarios", "scenes.model") if m in sys.modules]
    assert heavy == []
"""


@pytest.mark.slow
def test_a_project_that_does_not_use_the_kit_loads_no_numba(tmp_path):
    # the plugin loads in every pytest run where slamfd is installed: it must stay light until used
    (tmp_path / "test_other.py").write_text(NOT_THE_KIT)
    res = run_user(tmp_path, "unused")
    assert res.returncode == 0 and "1 passed" in res.stdout, res.stdout + res.stderr


def test_the_plugin_defaults_are_the_cases_defaults():
    from simulator import pytest_plugin, scenarios, testing

    assert pytest_plugin.DEFAULT_FRAMES == scenarios.FRAMES
    assert testing.DEFAULT_SHARE == pytest_plugin.DEFAULT_SHARE == pytest_plugin.KitSettings().share


@pytest.mark.slow
def test_user_project_passes_for_a_correct_detector(user_project):
    res = run_user(user_project, "paper-rules")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "10 passed" in res.stdout


@pytest.mark.slow
def test_user_project_fails_for_an_always_favorable_detector(user_project):
    res = run_user(user_project, "always-favorable")
    assert res.returncode == 1, res.stdout + res.stderr
    assert "4 failed, 6 passed" in res.stdout
    for case in ("roadside", "parallel-walls", "tunnel", "concentric-arcs"):
        assert f"FAILED test_mine.py::test_my_detector[{case}]" in res.stdout
        assert f"flags as failures 0% of the 6 frames of {case}" in res.stdout


@pytest.mark.slow
def test_user_project_without_the_plugin_has_no_fixtures(user_project):
    res = run_user(user_project, "paper-rules", "-p", "no:slamfd")
    assert res.returncode != 0
    assert "fixture 'figure1_case' not found" in res.stdout


@pytest.mark.slow
def test_user_project_bad_settings_are_one_usage_error(user_project):
    res = run_user(user_project, "paper-rules", "--slamfd-cases", "tunel")
    assert res.returncode == 4  # pytest's usage error
    assert "no Figure 1 case 'tunel'; the cases are: roadside" in res.stderr
    res = run_user(user_project, "paper-rules", "-o", "slamfd_scenes=my_scenes/streets/*.yaml")
    assert res.returncode == 4 and "Traceback" not in res.stdout + res.stderr
    assert (
        res.stderr.strip()
        .splitlines()[-1]
        .endswith(f"slamfd_scenes: no scene file 'my_scenes/streets/*.yaml' (relative to {user_project})")
    ), res.stderr


# -------------------------------------------------------------------------------------- helpers, in process


def test_case_holds_frames_truth_and_expected_label():
    case = make_case("tunnel", frames=4, seed=3)
    assert case.expected == -1 and case.reason == "crb" and len(case) == 4
    assert case.poses.shape == case.odom.shape == (4, 3)
    np.testing.assert_allclose(case.poses[:, 0], 10.0 * case.t)  # 10 m/s along x
    assert np.all(case.poses[:, 1:] == 0)
    assert not np.array_equal(case.odom, case.poses)  # odometry has noise
    again = make_case("tunnel", frames=4, seed=3)
    assert again is case  # cached
    other = make_case("tunnel", frames=4, seed=4)
    assert not np.array_equal(other.scans[1], case.scans[1])
    for a, b in zip(scene_case(case.scene, frames=4, seed=3).scans, case.scans, strict=True):
        assert np.array_equal(a, b)  # same scene and seed, same frames
    with pytest.raises(KeyError, match="no Figure 1 case 'tunel'; the cases are: roadside"):
        make_case("tunel")
    with pytest.raises(ValueError, match="frames must be an integer >= 1, but was 0"):
        make_case("tunnel", frames=0)


def test_scene_case_expected_label_from_ground_truth():
    scene, _ = CASES["urban"]()
    case = scene_case(scene, frames=4)
    assert case.expected == 1 and case.reason is None
    scene, _ = CASES["poles-close"]()
    case = scene_case(scene, frames=4)
    assert case.expected == -1 and case.reason == "ambiguity"


def test_assert_detector_checks_the_share_and_the_decisions():
    case = make_case("tunnel", frames=5)
    flags_three = lambda scans: np.array([-1, -1, -1, 1, 1])  # noqa: E731
    assert_detector(flags_three, case, share=0.6)
    with pytest.raises(AssertionError, match=r"flags as failures 60% of the 5 frames of tunnel .*asks 80%"):
        assert_detector(flags_three, case, share=0.8)
    with pytest.raises(AssertionError, match="gave 2 decisions for the 5 frames of tunnel"):
        assert_detector(lambda scans: [1, 1], case)
    with pytest.raises(AssertionError, match=r"gave 0.0 for a frame of tunnel: decisions are \+1"):
        assert_detector(lambda scans: np.zeros(5), case)
    with pytest.raises(ValueError, match="share must be in"):
        assert_detector(flags_three, case, share=0)

    class Frames:  # an object with predict, fed the Frame objects
        def predict(self, frames):
            return np.where([f.range.size > 0 for f in frames], -1, 1)

    assert np.all(assert_detector(Frames(), case, inputs="frames") == -1)
    favorable = make_case("urban", frames=5)
    with pytest.raises(AssertionError, match="passes as favorable 0% of the 5 frames of urban"):
        assert_detector(Frames(), favorable, inputs="frames")


def test_matcher_assertions_catch_wrong_matchers():
    tunnel = make_case("tunnel", frames=4)
    assert_matcher_degenerate(register, tunnel)
    with pytest.raises(AssertionError, match="does not converge across the road axis of tunnel"):
        assert_matcher_degenerate(lambda s, t, guess: guess, tunnel)  # never moves
    truth = {}
    for k in range(1, len(tunnel)):
        from slam.match import relative

        truth[k] = relative(tunnel.poses[k - 1], tunnel.poses[k])
    oracle_steps = iter(range(1, len(tunnel)))
    oracle = lambda s, t, guess: truth[next(oracle_steps)]  # noqa: E731 - knows the truth
    with pytest.raises(AssertionError, match="recovers the offset along the unobservable road axis"):
        assert_matcher_degenerate(oracle, tunnel)
    urban = make_case("urban", frames=4)
    assert_matcher_recovers(register, urban)
    with pytest.raises(AssertionError, match="does not recover a 0.5 m offset on urban"):
        assert_matcher_recovers(lambda s, t, guess: guess, urban)
    with pytest.raises(AssertionError, match=r"shape \(2,\), not \(3,\)"):
        assert_matcher_recovers(lambda s, t, guess: guess[:2], urban)
