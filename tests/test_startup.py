"""The ``slamfd`` command answers help and argument errors at once: registering the commands, and any
command's ``--help``, load none of the heavy libraries; the lazy package exports still give the public
names (issue 19, start-up; the timings are in ``benchmarks/startup.py``, never asserted here)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from slamfd import cli

#: What no help or argument error may import.
HEAVY = ("numba", "sklearn", "matplotlib", "shapely", "scipy", "h5py", "small_gicp", "kiss_icp", "skops")


def _loaded(code: str) -> list[str]:
    probe = (
        f"{code}\nimport sys\nprint(' '.join(sorted(m for m in {HEAVY + ('numpy',)!r} if m in sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_registering_every_command_loads_nothing_heavy():
    assert _loaded("import slamfd.cli\nslamfd.cli.build_parser()") == []


def _commands() -> list[str]:
    return list(cli.build_parser()._subparsers._group_actions[0].choices)


def test_every_command_help_and_argument_error_loads_nothing_heavy():
    commands = _commands()
    assert {"generate", "predict", "evaluate", "import-carmen", "slam-eval"} <= set(commands)
    code = (
        "import contextlib, io, sys\n"
        "from slamfd.cli import main\n"
        f"for c in {commands!r}:\n"
        "    for argv in ([c, '--help'], [c, '--no-such-option']):\n"
        "        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        "            try:\n"
        "                main(argv)\n"
        "            except SystemExit:\n"
        "                pass\n"
        f"    print(c, *sorted(m for m in {HEAVY + ('numpy',)!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    loaded = {line.split()[0]: line.split()[1:] for line in out.stdout.splitlines()}
    assert loaded == {c: [] for c in commands}


def test_a_help_exits_zero_and_an_argument_error_two(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["predict", "--help"])
    assert exc.value.code == 0 and "usage: slamfd predict" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        cli.main(["predict"])
    assert exc.value.code == 2 and "the following arguments are required" in capsys.readouterr().err


def test_the_version_is_the_installed_one(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out == f"slamfd {version('slamfd')}\n"


@pytest.mark.slow
def test_the_lazy_exports_are_the_public_objects():
    code = (
        "import simulator.simulate, detector.describe\n"  # submodules named like exports, imported first
        "from simulator import simulate, Frame\n"
        "from scenes import make_scene, Box\n"
        "from detector import SceneDescriptors, RuleClassifier, describe\n"
        "import simulator, detector, scenes.registry, detector.descriptors, detector.rules, slam\n"
        "from slam import BACKENDS, BACKEND_NAMES\n"
        "assert simulate is simulator.simulate is sys.modules['simulator.simulate'].simulate\n"
        "assert Frame is sys.modules['simulator.simulate'].Frame\n"
        "assert make_scene is scenes.registry.make_scene\n"
        "assert describe is detector.describe is detector.descriptors.describe\n"
        "assert SceneDescriptors is detector.descriptors.SceneDescriptors\n"
        "assert RuleClassifier is detector.rules.RuleClassifier\n"
        "assert tuple(BACKENDS) == BACKEND_NAMES\n"
        "assert 'make_scene' in dir(scenes) and 'simulate' in dir(simulator)\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", "import sys\n" + code], capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr


def test_an_unknown_export_is_an_attribute_error():
    import scenes

    with pytest.raises(AttributeError, match="module 'scenes' has no attribute 'nope'"):
        scenes.nope  # noqa: B018


def test_the_light_name_modules_agree_with_the_library():
    from detector.experiments import ablate, names, quickstart
    from detector.learn import methods
    from realdata import carmen
    from simulator import dataset_commands, spec

    assert methods.METHODS == ("rules", *methods.LEARNERS) and set(methods.FACTORIES) >= set(methods.METHODS)
    assert ablate.GROUPS is names.GROUPS and quickstart.SEED == names.QUICKSTART_SEED
    assert set(carmen.LASER_OF) == set(carmen.RECORD_TYPES)
    assert carmen.ODOMETRY_MODES == ("auto", *carmen.ODOMETRY_READINGS)
    assert dataset_commands._preset_names() == spec.presets()
