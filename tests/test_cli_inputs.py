"""Command-line inputs that crashed or showed a Python type (issue 11): one line naming the problem."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from detector.config import DetectorConfig
from simulator.factory import generate
from slamfd import cli
from slamfd.core.dataset import open_dataset
from slamfd.core.errors import InputError
from tests.common import cli_error, cli_usage_error

SPEC = {
    "name": "tiny",
    "sequences": [
        {"scene": "tunnel", "frames": 3, "seed": 1, "split": "train"},
        {"scene": "roadside", "frames": 3, "seed": 2, "split": "test"},
    ],
}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    (d / "spec.yaml").write_text(yaml.safe_dump(SPEC))
    generate(d / "spec.yaml", d / "tiny.h5", progress=False)
    return d / "tiny.h5"


_error = cli_error
_usage_error = cli_usage_error


def test_describe_batch_zero_is_a_usage_error(tiny, capsys):
    line = _usage_error(capsys, ["describe", str(tiny), "--batch", "0"])
    assert line.endswith("argument --batch: must be >= 1, but was 0")


def test_describe_config_errors_name_the_file_and_suggest_the_key(tiny, tmp_path, capsys):
    bad = tmp_path / "det.yaml"
    bad.write_text("detector: {tau_1: 0.1}\n")
    line = _error(capsys, ["describe", str(tiny), "--config", str(bad)])
    assert line.startswith(f"slamfd describe: error: {bad}: tau_1: unknown key (did you mean 'tau1'?")
    bad.write_text("sigma: -1\n")
    assert f"{bad}: sigma: must be > 0" in _error(capsys, ["describe", str(tiny), "--config", str(bad)])
    with pytest.raises(InputError, match=r"^detector config: tau3: unknown key \(did you mean 'tau2'\? "):
        DetectorConfig.from_dict({"tau3": 1})
    with pytest.raises(InputError, match="^x.yaml: not valid YAML"):
        DetectorConfig.from_yaml("a: [1", "x.yaml")


def test_describe_ends_with_the_rules_summary(tiny, capsys):
    assert cli.main(["describe", str(tiny), "--batch", "2"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    from detector.rules import apply_rules

    with open_dataset(tiny) as ds:
        decided = apply_rules(ds.descriptors.values)
        labels = ds.frames["label"]
    flagged, agree = int(np.sum(decided == -1)), int(np.sum(decided == labels))
    assert out[-1].startswith(f"rules: {flagged} of 6 frames flagged as failures")
    assert f"agree with the stored labels on {agree} " in out[-1]


def _fake_command(monkeypatch, func) -> None:
    import argparse

    monkeypatch.setattr(
        argparse.ArgumentParser,
        "parse_args",
        lambda self, argv=None, f=func: argparse.Namespace(command="x", func=f),
    )


def test_input_and_os_errors_show_no_python_type(capsys, monkeypatch):
    def bad_input(args):
        raise InputError("--thing must be >= 1, but was 0")

    def missing(args):
        open("/nonexistent-folder/x.csv", "w")

    for func, want in (
        (bad_input, "slamfd x: error: --thing must be >= 1, but was 0"),
        (missing, "slamfd x: error: /nonexistent-folder/x.csv: No such file or directory"),
    ):
        _fake_command(monkeypatch, func)
        assert _error(capsys, ["x"]) == want


@pytest.mark.parametrize("module", ["evo.core", "kiss_icp", "rosbags", "dask.distributed"])
def test_a_missing_extra_is_an_install_hint(capsys, monkeypatch, module):
    import importlib

    def needs(args):
        modules = __import__("sys").modules
        # the package and the module both: an earlier test may have imported the module already
        monkeypatch.setitem(modules, module.partition(".")[0], None)
        monkeypatch.setitem(modules, module, None)
        importlib.import_module(module)

    _fake_command(monkeypatch, needs)
    package, extra = cli.EXTRAS[module.partition(".")[0]]
    assert _error(capsys, ["x"]) == (
        f"slamfd x: error: this needs the optional package {package}, which is not installed: "
        f"pip install 'slamfd[{extra}]'"
    )


def test_the_extras_are_the_ones_pyproject_declares():
    import re
    from importlib.metadata import requires

    declared = set()  # (package, extra) of the installed metadata: "evo>=1.25; extra == 'slam'"
    for req in requires("slamfd"):
        m = re.match(r"([A-Za-z0-9_.\-\[\]]+).*extra == ['\"]([a-z]+)['\"]", req)
        if m:
            declared.add((m.group(1), m.group(2)))
    for package, extra in cli.EXTRAS.values():
        assert (package, extra) in declared, (package, extra, sorted(declared))


@pytest.mark.parametrize(
    "error", [ValueError("bad bug"), KeyError("k"), ModuleNotFoundError("no", name="nope")]
)
def test_a_bug_shows_its_traceback(capsys, monkeypatch, error):
    def buggy(args):
        raise error

    _fake_command(monkeypatch, buggy)
    assert cli.main(["x"]) == cli.EXIT_BUG
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):") and f"{type(error).__name__}" in err
    assert err.strip().splitlines()[-1].startswith("slamfd x: internal error (a bug in slamfd")


def test_ctrl_c_while_loading_is_one_line(capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    assert cli.main(["scenes"]) == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err == "slamfd: interrupted\n"


def test_render_a_dataset_frame_with_label_signals_and_decision(tiny, tmp_path, capsys):
    from simulator.render import dataset_frame_title, render_dataset_png

    title, rec = dataset_frame_title(tiny, 4)
    with open_dataset(tiny) as ds:
        np.testing.assert_array_equal(rec["xy"], ds.frame(4)["xy"].astype(np.float64))
        assert rec["label"] == ds.frames["label"][4] and rec["sequence"] == "roadside"
        assert rec["signals"]["match_translation"] == ds.frames["match_error"][4, 0]
    assert "frame 4 (sequence roadside, family roadside, frame 1," in title
    assert f"label {rec['label']:+d}" in title
    out = tmp_path / "f.png"
    from detector.overlay import draw

    rec = render_dataset_png(tiny, -1, out, overlay=draw)
    assert out.read_bytes()[:4] == b"\x89PNG"
    from detector import RuleClassifier, SceneDescriptors

    want = RuleClassifier().predict(SceneDescriptors().transform([rec["xy"]]))[0]
    assert rec["decision"] == want
    assert cli.main(["render", str(tiny), "--frame", "2", "--out", str(out)]) == 0
    assert "frame 2 (tunnel)" in capsys.readouterr().out
    line = _error(capsys, ["render", str(tiny), "--frame", "6", "--out", str(out)])
    assert line.endswith("frame 6 is outside the dataset's 6 frames (0 to 5)")
    line = _error(capsys, ["render", str(tiny), "--seed", "3", "--out", str(out)])  # it was ignored
    assert line == (
        f"slamfd render: error: --seed 3: {tiny} is a dataset, whose frames are stored; --seed draws a "
        "scene: drop it"
    )
    line = _error(capsys, ["render", "tunnel", "--out", str(tmp_path / "no" / "f.png")])
    assert (
        line == f"slamfd render: error: --out {tmp_path / 'no' / 'f.png'}: the folder {tmp_path / 'no'} "
        "does not exist"
    )


def test_the_entry_point_loads_the_packages_inside_main():
    # the console script imports slamfd.cli before calling main(): anything heavy imported there would
    # print a traceback on Ctrl-C; it must all load inside main(), under its KeyboardInterrupt handler
    import subprocess
    import sys

    code = (
        "import sys, slamfd.cli; "
        "print(sorted(m for m in ('scenes', 'simulator', 'numpy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.slow
def test_predict_takes_a_split_suffix_and_names_the_default_model(tiny, tmp_path, capsys):
    out = tmp_path / "p.csv"
    assert cli.main(["predict", f"{tiny}:test", "--out", str(out), "--quiet"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{out}: 3 frames of the test split decided by forest (default-model.skops, the ")
    assert "default model for a dataset seen by several scanners" in line
    rows = out.read_text().splitlines()
    with open_dataset(tiny) as ds:
        test_frames = [k for k, s in enumerate(ds.frames["split"]) if s == "test"]
    assert rows[0] == "frame,decision,score" and [int(r.split(",")[0]) for r in rows[1:]] == test_frames
    everything = tmp_path / "all.csv"
    assert cli.main(["predict", "rules", str(tiny), "--out", str(everything), "--quiet"]) == 0
    assert capsys.readouterr().out.startswith(f"{everything}: 6 frames decided by rules; ")
    assert len(everything.read_text().splitlines()) == 7


def test_predict_of_two_datasets_is_refused_in_one_line(tiny, tmp_path, capsys):
    line = _error(capsys, ["predict", str(tiny), str(tiny), "--out", str(tmp_path / "two.csv")])
    assert line == (
        f"slamfd predict: error: {tiny} is a dataset, not a model file: predict decides one dataset "
        "(slamfd predict [MODEL] DATASET --out FILE.csv); run it once for each dataset, each with its own "
        "--out"
    )
    assert not (tmp_path / "two.csv").exists()


def test_evaluate_shows_its_steps_with_the_time_so_far(tiny, tmp_path, capsys):
    import re

    argv = ["evaluate", "--train", f"{tiny}:train", "--test", f"{tiny}:test", "--methods", "rules"]
    assert cli.main([*argv, "--out", str(tmp_path / "ev")]) == 0
    steps = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("evaluate: ")]
    want = [f"loading {tiny}:train", f"loading {tiny}:test", "rules (1/1)"]
    want.append("writing the tables and figures")
    assert [re.sub(r", \d+ s$", "", ln[len("evaluate: ") :]) for ln in steps] == want, steps
    assert all(re.search(r", \d+ s$", ln) for ln in steps)
    assert cli.main([*argv, "--out", str(tmp_path / "quiet"), "--quiet"]) == 0
    assert "evaluate: " not in capsys.readouterr().err


def test_a_warning_of_a_scene_file_that_sequences_share_is_one_line(tmp_path, capsys):
    # a ring curb rounded to 1 cm (a zigzag warning) read by the spec's check and by the scene build of
    # each of two sequences, with library imports in between: one warning line all the same
    a = np.linspace(0.0, 2.0 * np.pi, 720)
    curb = np.round(np.c_[21.0 * np.cos(a), 21.0 * np.sin(a)], 2).tolist()
    scene = {
        "static": [{"type": "polyline", "kind": "curb", "points": curb}],
        "trajectory": {"type": "line", "start": [0.0, -16.5, 0.0], "speed": 1.0, "frames": 3},
    }
    (tmp_path / "ring.yaml").write_text(yaml.safe_dump(scene))
    spec = {
        "name": "ring",
        "sequences": [{"scene": str(tmp_path / "ring.yaml"), "frames": 2, "seed": s} for s in (1, 2)],
    }
    (tmp_path / "spec.yaml").write_text(yaml.safe_dump(spec))
    args = ["generate", str(tmp_path / "spec.yaml"), "--out", str(tmp_path / "ring.h5"), "--quiet"]
    assert cli.main([*args, "--signals", "geometry"]) == 0
    err = capsys.readouterr().err.splitlines()
    warned = [line for line in err if "zigzag" in line]
    assert len(warned) == 1 and warned[0].startswith(
        f"slamfd: warning: {tmp_path / 'ring.yaml'}: static[0].points"
    )
    # the next command shows it again: once a command, not once a process
    assert cli.main(["render", str(tmp_path / "ring.yaml"), "--out", str(tmp_path / "ring.png")]) == 0
    assert sum("zigzag" in line for line in capsys.readouterr().err.splitlines()) == 1


@pytest.mark.parametrize(
    "argv",
    [
        ["scene-from-log", "{log}", "--out", "{log}", "--force"],
        ["fit-noise", "{log}", "--out", "{log}"],
        ["import-carmen", "{log}", "--out", "{log}", "--force"],
    ],
)
def test_an_out_that_is_the_input_is_refused_before_any_work(tmp_path, capsys, argv):
    log = tmp_path / "robot.log"
    text = "FLASER 3 1.0 1.0 1.0 0 0 0 0 0 0 1.0 robot 1.0\n"  # never read: refused before
    log.write_text(text)
    line = cli_error(capsys, [a.format(log=log) for a in argv])
    assert line.endswith(f"--out {log}: is the input {log} itself; write to another file")
    assert log.read_text() == text
