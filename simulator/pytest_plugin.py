"""slamfd's pytest plugin: the hooks and fixtures of the scenario kit (:mod:`simulator.testing` has the
assertions). It is the ``pytest11`` entry point ``slamfd`` (``pytest -p no:slamfd`` turns it off).

It loads lazily: this module imports only pytest and the standard library, and the cases
(:mod:`simulator.scenarios`, with numpy and the simulator) are imported when a test asks for a kit fixture or
the kit's case options are set. A pytest run in an environment where slamfd is installed therefore imports
no numba unless one of its tests uses the kit. See :mod:`simulator.testing` for the fixtures and settings.
"""

from __future__ import annotations

import glob
from dataclasses import dataclass
from pathlib import Path

import pytest

from slamfd.core.cliargs import seed as seed_type
from slamfd.core.cliargs import seed_problem

#: Frames per case (:data:`simulator.scenarios.FRAMES`, repeated here so that the plugin loads no numpy).
DEFAULT_FRAMES = 25
#: Share of frames a detector must get right (:data:`simulator.testing.DEFAULT_SHARE`).
DEFAULT_SHARE = 0.8


def _scenarios():
    """:mod:`simulator.scenarios`, imported on first use (it loads numpy and the simulator)."""
    from simulator import scenarios

    return scenarios


# ------------------------------------------------------------------------------------------ pytest hooks


@dataclass(frozen=True)
class KitSettings:
    """The kit's settings: frames per case, simulation seed, share of frames a detector must get right."""

    frames: int = DEFAULT_FRAMES
    seed: int = 0
    share: float = DEFAULT_SHARE


def pytest_addoption(parser) -> None:
    """Add the kit's ``--slamfd-*`` options to pytest."""
    group = parser.getgroup("slamfd", "slamfd scenario kit")
    group.addoption(
        "--slamfd-frames", type=int, default=None, help=f"frames per scenario case (default {DEFAULT_FRAMES})"
    )
    group.addoption(
        "--slamfd-seed", type=seed_type, default=None, help="simulation seed of the cases (default 0)"
    )
    group.addoption(
        "--slamfd-share",
        type=float,
        default=None,
        help="share of frames a detector must get right (default 0.8)",
    )
    group.addoption("--slamfd-cases", default=None, help="comma-separated Figure 1 cases to run")
    parser.addini("slamfd_frames", "frames per scenario case", default=str(DEFAULT_FRAMES))
    parser.addini("slamfd_seed", "simulation seed of the scenario cases", default="0")
    parser.addini("slamfd_share", "share of frames a detector must get right", default=str(DEFAULT_SHARE))
    parser.addini("slamfd_cases", "Figure 1 cases figure1_case runs (default: all)", type="args", default=[])
    parser.addini(
        "slamfd_scenes",
        "scene files scene_file_case runs (PATH or PATH:+1 / PATH:-1)",
        type="args",
        default=[],
    )


def pytest_configure(config) -> None:
    """Register the ``slamfd_cases`` marker and check the kit's settings."""
    config.addinivalue_line(
        "markers",
        "slamfd_cases(*names): the Figure 1 cases figure1_case and degenerate_case run for this test",
    )
    # bad settings are a usage error at start-up, before any test runs (the case names only when given:
    # checking them loads the cases)
    settings_of(config)
    _scene_entries(config)  # a missing scene file too (found at collection, it printed a traceback)
    named = _named_cases(config)
    if named:
        _check_names(named)


def settings_of(config) -> KitSettings:
    """The :class:`KitSettings` of a pytest config (command line first, then the ini file)."""

    def pick(opt, ini, kind):
        value = config.getoption(opt)
        raw = value if value is not None else config.getini(ini)
        try:
            return kind(raw)
        except (TypeError, ValueError):
            raise pytest.UsageError(f"{ini} must be a {kind.__name__}, but was {raw!r}") from None

    s = KitSettings(
        pick("slamfd_frames", "slamfd_frames", int),
        pick("slamfd_seed", "slamfd_seed", int),
        pick("slamfd_share", "slamfd_share", float),
    )
    if s.frames < 1 or seed_problem(s.seed) or not 0 < s.share <= 1:
        raise pytest.UsageError(
            f"slamfd kit: frames must be >= 1, seed from 0 to 2**63 - 1 and share in (0, 1], but were "
            f"{s.frames}, {s.seed} and {s.share}"
        )
    return s


def _named_cases(config) -> list[str]:
    """The cases ``--slamfd-cases`` or the ini value ``slamfd_cases`` name (empty: none named)."""
    option = config.getoption("slamfd_cases")
    if option:
        return [n.strip() for n in option.split(",") if n.strip()]
    return list(config.getini("slamfd_cases"))


def _configured_cases(config) -> list[str]:
    return _named_cases(config) or list(_scenarios().CASES)


def _chosen_cases(metafunc) -> list[str]:
    marker = metafunc.definition.get_closest_marker("slamfd_cases")
    names = list(marker.args) if marker is not None else _configured_cases(metafunc.config)
    return _check_names(names)


def _check_names(names: list[str]) -> list[str]:
    cases = _scenarios().CASES
    unknown = [n for n in names if n not in cases]
    if unknown:
        raise pytest.UsageError(
            f"slamfd kit: no Figure 1 case {unknown[0]!r}; the cases are: {', '.join(cases)}"
        )
    return names


def _scene_entries(config) -> list[tuple[str, int | None]]:
    base = Path(config.inipath).parent if config.inipath else Path(config.rootpath)
    out = []
    for entry in config.getini("slamfd_scenes"):
        path, expected = entry, None
        head, sep, tail = entry.rpartition(":")
        if sep and tail in ("+1", "1", "-1"):
            path, expected = head, int(tail)
        matches = sorted(glob.glob(str(base / path))) or [str(base / path)]
        for m in matches:
            if not Path(m).is_file():
                raise pytest.UsageError(f"slamfd_scenes: no scene file {path!r} (relative to {base})")
            out.append((m, expected))
    return out


def pytest_generate_tests(metafunc) -> None:
    """Parametrize ``figure1_case`` and ``degenerate_case`` with the chosen case names."""
    if "figure1_case" in metafunc.fixturenames:
        names = _chosen_cases(metafunc)
        metafunc.parametrize("figure1_case", names, indirect=True, ids=names)
    if "degenerate_case" in metafunc.fixturenames:
        degenerate = _scenarios().DEGENERATE
        names = [n for n in _chosen_cases(metafunc) if n in degenerate] or list(degenerate)
        metafunc.parametrize("degenerate_case", names, indirect=True, ids=names)
    if "scene_file_case" in metafunc.fixturenames:
        entries = _scene_entries(metafunc.config)
        ids = [Path(p).stem for p, _ in entries]
        metafunc.parametrize("scene_file_case", entries, indirect=True, ids=ids)


# ------------------------------------------------------------------------------------------ fixtures


@pytest.fixture(scope="session")
def slamfd_settings(pytestconfig) -> KitSettings:
    """The kit's :class:`KitSettings` (frames, seed, share)."""
    return settings_of(pytestconfig)


@pytest.fixture(scope="session")
def slamfd_case(slamfd_settings):
    """Factory ``slamfd_case(name, frames=None, seed=None, rule=None)``: a Figure 1 case as a
    :class:`simulator.scenarios.ScenarioCase` (defaults: the kit's frames and seed)."""

    def make(name: str, frames: int | None = None, seed: int | None = None, rule=None):
        return _scenarios().make_case(
            name, frames or slamfd_settings.frames, slamfd_settings.seed if seed is None else seed, rule=rule
        )

    return make


@pytest.fixture(scope="session")
def slamfd_scene(slamfd_settings):
    """Factory ``slamfd_scene(scene_or_path, expected=None, frames=None, seed=None, rule=None)``: any scene,
    a scene file or a family name as a :class:`simulator.scenarios.ScenarioCase` (see
    :func:`simulator.scenarios.scene_case`; defaults: the kit's frames and seed)."""
    cache: dict = {}

    def make(
        scene,
        expected: int | None = None,
        frames: int | None = None,
        seed: int | None = None,
        rule=None,
        name: str | None = None,
    ):
        frames = frames or slamfd_settings.frames
        seed = slamfd_settings.seed if seed is None else seed
        key = (
            (str(scene), expected, frames, seed, name)
            if isinstance(scene, (str, Path)) and rule is None
            else None
        )
        if key is not None and key in cache:
            return cache[key]
        case = _scenarios().scene_case(
            scene, expected=expected, frames=frames, seed=seed, rule=rule, name=name
        )
        if key is not None:
            cache[key] = case
        return case

    return make


@pytest.fixture
def figure1_case(request, slamfd_case):
    """Each Figure 1 case in turn (see the module docstring for choosing them)."""
    return slamfd_case(request.param)


@pytest.fixture
def degenerate_case(request, slamfd_case):
    """Each case whose static geometry leaves the road axis unobservable, in turn."""
    return slamfd_case(request.param)


@pytest.fixture
def scene_file_case(request, slamfd_scene):
    """Each scene file of the ini value ``slamfd_scenes``, in turn."""
    path, expected = request.param
    return slamfd_scene(path, expected=expected)
