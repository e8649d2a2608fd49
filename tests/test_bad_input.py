"""Bad inputs a new user tried (issue 19): each gets one clear line, or a correct result; none a traceback, a
hang, unbounded memory or a silent absurd result."""

from __future__ import annotations

import time

import numpy as np
import pytest
import yaml

from simulator.spec import MAX_FRAMES, load_spec
from slamfd import cli
from slamfd.core import yamlload
from slamfd.core.cliargs import SEED_LIMIT
from slamfd.core.errors import SceneError, SpecError, key_error
from tests.common import cli_error, cli_usage_error

SPEC = {"name": "tiny", "sequences": [{"scene": "tunnel", "frames": 2, "seed": 1}]}


_error = cli_error
_usage_error = cli_usage_error


# ------------------------------------------------------------------------------------------------ seeds


@pytest.mark.parametrize(
    "argv",
    [
        ["generate", "fd", "--out", "x.h5"],
        ["render", "tunnel", "--out", "x.png"],
        ["experiment", "1"],
        ["quickstart"],
    ],
)
@pytest.mark.parametrize("seed", [str(2**70), str(SEED_LIMIT), "-1"])
def test_every_command_refuses_a_seed_outside_the_range_alike(argv, seed, capsys):
    line = _usage_error(capsys, [*argv, "--seed", seed])
    assert line.endswith(f"argument --seed: must be an integer from 0 to 2**63 - 1, but was {seed}"), line


def test_a_spec_seed_has_the_same_range(tmp_path):
    for where in ("top", "sequence"):
        for bad in (SEED_LIMIT, 2**70, -1, 1.5, True):
            doc = yaml.safe_load(yaml.safe_dump(SPEC))
            (doc if where == "top" else doc["sequences"][0])["seed"] = bad
            with pytest.raises(SpecError, match=r"seed: must be an integer from 0 to 2\*\*63 - 1, but was"):
                load_spec(doc)
    doc = dict(SPEC, seed=SEED_LIMIT - 1)
    assert load_spec(doc).seed == SEED_LIMIT - 1
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(dict(SPEC, seed=2**70)))
    with pytest.raises(SpecError, match="must be an integer from 0 to 2"):
        load_spec(str(path))


def test_the_largest_seed_makes_a_dataset(tmp_path):
    from simulator.factory import generate
    from slamfd.core.dataset import open_dataset

    generate(SPEC, tmp_path / "a.h5", seed=SEED_LIMIT - 1, progress=False)
    with open_dataset(tmp_path / "a.h5") as ds:
        assert int(ds.attrs["seed"]) == SEED_LIMIT - 1


# ------------------------------------------------------------------------------------------ huge counts


@pytest.mark.parametrize("scale", [1.0, 1e9])
def test_a_huge_frame_count_is_refused_before_any_allocation(scale):
    frames = 10**12 if scale == 1.0 else 10
    doc = {"sequences": [{"scene": "tunnel", "frames": frames}]}
    start = time.process_time()
    with pytest.raises(SpecError) as err:
        load_spec(doc, scale=scale)
    total = int(round(frames * scale))
    # 138 B a frame row, 441 beams x 5 sensors x 44 B a return
    estimate = total * (138 + 441 * 5 * 44)
    assert str(err.value) == (
        f"<spec>: {total} frames would take about {estimate:.2g} bytes (138 B a frame and 44 B a return); "
        f"slamfd generates at most {MAX_FRAMES} frames a dataset"
    )
    assert time.process_time() - start < 5  # no 4e9-shard plan was made on the way
    assert load_spec({"sequences": [{"scene": "tunnel", "frames": MAX_FRAMES}]}).total_frames == MAX_FRAMES


# ------------------------------------------------------------------------------------------------- YAML


def _bomb(levels: int = 9) -> str:
    lines = ["a0: &a0 [1, 2, 3, 4, 5, 6, 7, 8, 9]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_is_refused_at_once(tmp_path):
    with pytest.raises(yamlload.YAMLLimitError, match="more than 2000000 values with its aliases expanded"):
        yamlload.load(_bomb())
    with pytest.raises(yamlload.YAMLLimitError, match="an alias that contains itself"):
        yamlload.load("a: &x [1, *x]\n")
    spec = tmp_path / "bomb.yaml"
    spec.write_text(_bomb() + "sequences:\n  - {scene: roadside, frames: 2, params: {left: *a8}}\n")
    with pytest.raises(SpecError, match="not valid YAML: the YAML document holds more than"):
        load_spec(str(spec))
    scene = tmp_path / "bomb-scene.yaml"
    scene.write_text(_bomb() + "name: x\nstatic: *a8\n")
    from scenes.yamlio import load_scene

    with pytest.raises(SceneError, match="malformed YAML: the YAML document holds more than"):
        load_scene(scene)
    # below the limit: the same anchors, read once each
    assert yamlload.load(_bomb(3))["a2"][8][8] == [1, 2, 3, 4, 5, 6, 7, 8, 9]


def test_an_error_quotes_at_most_80_characters_of_a_value(tmp_path):
    nine = [list(range(9))] * 9
    line = str(key_error("a.yaml", "params.left", nine, "must be a number"))
    assert line.startswith("a.yaml: params.left: must be a number, but was [[0, 1, 2, 3, 4, 5, ...], ")
    assert len(line) <= len("a.yaml: params.left: must be a number, but was ") + 80
    spec = tmp_path / "s.yaml"
    anchors = [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 6)]
    left = "\n".join(f"        - {a}" for a in ["&a0 [1, 2, 3, 4, 5, 6, 7, 8, 9]", *anchors])
    spec.write_text(f"sequences:\n  - scene: roadside\n    frames: 2\n    params:\n      left:\n{left}\n")
    start = time.process_time()
    with pytest.raises(SpecError) as err:
        load_spec(str(spec))
    assert time.process_time() - start < 5
    assert "sequences[0].params.left: " in str(err.value)
    assert len(str(err.value).rsplit(", but was ", 1)[1]) <= 80, str(err.value)


@pytest.mark.parametrize("text, value", [("1e-1", 0.1), ("1e308", 1e308), ("1.0e308", 1e308), ("2E-2", 0.02)])
def test_exponent_floats_without_a_dot_are_numbers_everywhere(text, value, tmp_path):
    from detector.config import DetectorConfig
    from simulator.spec import read_rule_file
    from slamfd.core.labelrule import LabelRule

    assert yamlload.load(f"x: {text}") == {"x": value}
    rule = tmp_path / "r.yaml"
    rule.write_text(f"match_translation: {text}\n")
    assert read_rule_file(rule) == {"match_translation": value}
    assert LabelRule.from_yaml(f"ambiguity: {text}\n").ambiguity == value
    spec = tmp_path / "s.yaml"
    spec.write_text(f"sequences:\n  - {{scene: tunnel, frames: 2}}\nlabel_rule: {{crb_sigma_xy: {text}}}\n")
    assert load_spec(str(spec)).label_rule == {"crb_sigma_xy": value}
    if value < 10:
        assert DetectorConfig.from_yaml(f"detector: {{sigma: {text}}}").sigma == value
    assert yamlload.load("x: '1e-1'") == {"x": "1e-1"}  # a quoted one stays a string


# ------------------------------------------------------------------------------------------------ beams


def test_the_beams_of_a_sensor_and_of_a_frame_are_bounded(tmp_path, capsys):
    from scenes.sensor import MAX_BEAMS_PER_SENSOR, MAX_RETURNS_PER_FRAME, LuxConfig

    scene = tmp_path / "fine.yaml"
    base = (
        "name: x\nstatic:\n  - {type: polyline, points: [[-100, 4], [300, 4]]}\n"
        "trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 5}\n"
    )
    scene.write_text(base + "sensor: {resolution: 0.000001}\n")
    line = _error(capsys, ["render", str(scene), "--out", str(tmp_path / "x.png")])
    assert line == (
        f"slamfd render: error: {scene}: sensor.resolution: gives 1.1e+08 beams a sweep over 110 degrees; "
        f"at most {MAX_BEAMS_PER_SENSOR} beams a sensor (a resolution >= 0.0055 degrees), but was 1e-06"
    )
    assert not (tmp_path / "x.png").exists()
    # the finest allowed: 20000 beams over 110 degrees
    cfg = LuxConfig.from_dict({"resolution": 110 / (MAX_BEAMS_PER_SENSOR - 1)})
    assert cfg.beam_count() == len(cfg.beam_angles()) == MAX_BEAMS_PER_SENSOR
    mounts = ", ".join(f"[0, 0, {i}]" for i in range(60))
    scene.write_text(
        base + f"sensor: {{resolution: 0.02, fov_left: 180, fov_right: -180, mounts: [{mounts}]}}\n"
    )
    line = _error(capsys, ["render", str(scene), "--out", str(tmp_path / "x.png")])
    assert line == (
        f"slamfd render: error: {scene}: sensor: 18001 beams x 60 sensors x 3 echoes give up to 3240180 "
        f"returns a frame; at most {MAX_RETURNS_PER_FRAME} returns a frame, but was '60 sensors'"
    )
    from scenes import make_scene
    from simulator.simulate import Simulator

    with pytest.raises(SceneError, match="at most 1000000 returns a frame"):
        Simulator(make_scene("tunnel", seed=1), config=LuxConfig(resolution=1e-9))


# ------------------------------------------------------------------------------------- misleading lines


def test_a_directory_or_another_file_is_not_a_scene_or_spec_file(tmp_path, capsys):
    outdir = tmp_path / "x.png"
    for name, want in (
        ("/etc", "/etc: is a directory, not a scene file"),
        ("/etc/passwd", "/etc/passwd: is not a scene file (a scene file ends in .yaml or .yml)"),
    ):
        assert _error(capsys, ["render", name, "--out", str(outdir)]) == f"slamfd render: error: {want}"
    spec = tmp_path / "s.yaml"
    spec.write_text("sequences:\n  - {scene: /etc, frames: 2}\n")
    with pytest.raises(SpecError, match=r"sequences\[0\].scene: is a directory \(/etc\), not a scene file"):
        load_spec(str(spec))
    spec.write_text("sequences:\n  - {scene: /etc/passwd, frames: 2}\n")
    with pytest.raises(SpecError, match=r"scene: is not a scene file \(/etc/passwd: a scene file ends in"):
        load_spec(str(spec))
    line = _error(capsys, ["generate", str(tmp_path), "--out", str(tmp_path / "a.h5")])
    assert line == f"slamfd generate: error: {tmp_path}: is a directory, not a spec file"


# ------------------------------------------------------------------------------ manifests point outside


@pytest.fixture(scope="module")
def two_dirs(tmp_path_factory):
    """A shard directory ``a`` and its copy ``b`` (same shards, so a manifest of ``a`` may name ``b``'s)."""
    import shutil

    from simulator.factory import generate

    root = tmp_path_factory.mktemp("two")
    generate(SPEC, root / "a", shard_frames=1, progress=False, signals="geometry")
    shutil.copytree(root / "a", root / "b")
    return root


def _point_first_part_at(directory, name) -> None:
    import json

    from slamfd.core.dataset import DIGEST_ATTR, MANIFEST, _manifest_digest

    doc = json.loads((directory / MANIFEST).read_text())
    doc["parts"][0]["file"] = name
    doc[DIGEST_ATTR] = _manifest_digest(doc)  # anyone can: the digest detects damage, not tampering
    (directory / MANIFEST).write_text(json.dumps(doc))


@pytest.mark.parametrize("how", ["dotdot", "absolute", "symlink"])
def test_a_manifest_cannot_make_a_command_read_or_write_outside_the_dataset(two_dirs, how, tmp_path, capsys):
    import hashlib
    import json
    import shutil

    from slamfd.core.dataset import MANIFEST, open_dataset, relabel
    from slamfd.core.errors import DatasetError

    a = tmp_path / "a"
    shutil.copytree(two_dirs / "a", a)
    first = json.loads((a / MANIFEST).read_text())["parts"][0]["file"]
    other = two_dirs / "b" / first
    before = hashlib.sha256(other.read_bytes()).hexdigest()
    if how == "dotdot":
        (tmp_path / "b").symlink_to(two_dirs / "b")
        name = f"../b/{first}"
    elif how == "absolute":
        name = str(other)
    else:
        (a / "link.h5").symlink_to(other)
        name = "link.h5"
    _point_first_part_at(a, name)
    with pytest.raises(DatasetError, match=f"the shard file '{name}' "):
        open_dataset(a)
    rule = tmp_path / "rule.yaml"
    rule.write_text("match_translation: 0.01\n")
    if how == "symlink":
        why = (
            f"leads outside the dataset directory (to {other.resolve()}); refused (slamfd "
            f"--allow-external-shards reads shards kept elsewhere on purpose)"
        )
    else:
        why = "is not a plain name inside the dataset directory (absolute, '..' or empty); refused"
    for argv in (["info", str(a)], ["relabel", str(a), "--rule", str(rule)]):
        line = _error(capsys, argv)
        assert line == f"slamfd {argv[0]}: error: {a / MANIFEST}: the shard file '{name}' {why}"
    assert hashlib.sha256(other.read_bytes()).hexdigest() == before  # nothing was written there
    if how != "symlink":  # absolute and '..' names are refused whatever the flag says
        with pytest.raises(DatasetError, match="is not a plain name inside the dataset directory"):
            open_dataset(a, allow_external_shards=True)
        assert cli.main(["--allow-external-shards", "info", str(a)]) == cli.EXIT_ERROR
        return
    # a symlink out on purpose: allowed with the flag, in the API and on the command line
    with open_dataset(a, allow_external_shards=True) as ds:
        assert len(ds) == 2
    assert cli.main(["--allow-external-shards", "info", str(a)]) == 0
    assert relabel(a, {"match_translation": 0.01}, allow_external_shards=True)["total"] == 2
    assert hashlib.sha256(other.read_bytes()).hexdigest() != before  # written through the link, as asked
    with pytest.raises(DatasetError, match="leads outside the dataset directory"):  # the flag did not stick
        open_dataset(a)


def test_a_symlink_inside_the_directory_is_fine(two_dirs, tmp_path):
    import json
    import shutil

    from slamfd.core.dataset import MANIFEST, open_dataset

    a = tmp_path / "a"
    shutil.copytree(two_dirs / "a", a)
    first = json.loads((a / MANIFEST).read_text())["parts"][0]["file"]
    (a / "sub").mkdir()
    (a / first).rename(a / "sub" / "moved.h5")
    (a / first).symlink_to(a / "sub" / "moved.h5")
    with open_dataset(a) as ds, open_dataset(two_dirs / "a") as want:
        np.testing.assert_array_equal(ds.frames["pose"], want.frames["pose"])


def test_relabel_says_a_read_only_file_is_read_only(two_dirs, tmp_path, capsys, monkeypatch):
    import os

    from simulator.factory import generate

    path = tmp_path / "d.h5"
    generate(SPEC, path, progress=False, signals="geometry")
    rule = tmp_path / "rule.yaml"
    rule.write_text("match_translation: 0.01\n")
    real = os.access
    # root may write any file: the check is what an ordinary user's read-only file gets
    monkeypatch.setattr(os, "access", lambda p, m: real(p, m) and not (str(p) == str(path) and m == os.W_OK))
    line = _error(capsys, ["relabel", str(path), "--rule", str(rule)])
    assert line == f"slamfd relabel: error: {path}: is read-only; this command changes the dataset in place"


# ------------------------------------------------------------------------------------- physical bounds

UTM_SCENE = """name: utm
static:
  - {{type: polyline, points: [[{x0}, {y4}], [{x300}, {y4}]]}}
  - {{type: circle, center: [{x40}, {ym3}], radius: 0.15}}
trajectory: {{type: line, start: [{x0}, {y0}, 0], speed: {speed}, frames: 5}}
"""


def _utm(x: float, y: float, speed: float = 10.0) -> str:
    return UTM_SCENE.format(x0=x, x300=x + 300, x40=x + 40, y0=y, y4=y + 4, ym3=y - 3, speed=speed)


def test_utm_coordinates_load_and_simulate_as_at_the_origin(tmp_path):
    from scenes.yamlio import load_scene
    from simulator import simulate

    (tmp_path / "o.yaml").write_text(_utm(0.0, 0.0))
    (tmp_path / "u.yaml").write_text(_utm(500000.0, 5000000.0))
    at_origin = next(iter(simulate(load_scene(tmp_path / "o.yaml"), seed=3, frames=1)))
    at_utm = next(iter(simulate(load_scene(tmp_path / "u.yaml"), seed=3, frames=1)))
    assert at_utm.n == at_origin.n > 0
    np.testing.assert_allclose(at_utm.xy, at_origin.xy, atol=1e-3)


@pytest.mark.parametrize(
    "text, where, problem",
    [
        (_utm(0.0, 0.0, speed=1e300), "trajectory.speed", "must be <= 150.0, but was 1e+300"),
        (
            _utm(0.0, 1e300),
            "static[0].points[0][1]",
            "must be within +-1e+07 (slamfd's bound), but was 1e+300",
        ),
        (
            _utm(-1e300, 0.0),
            "static[0].points[0][0]",
            "must be within +-1e+07 (slamfd's bound), but was -1e+300",
        ),
        (
            _utm(0.0, 0.0) + "mobile:\n  - {type: disc, radius: 0.3, center: [5, 1], velocity: [1e300, 0]}\n",
            "mobile[0].velocity",
            "must be a speed of at most 150 m/s, but was [1e+300, 0]",
        ),
        (_utm(0.0, 0.0) + "sensor: {max_speed: 1e300}\n", "sensor.max_speed", "must be <= 150 m/s"),
    ],
)
def test_absurd_speeds_and_coordinates_are_refused(text, where, problem, tmp_path):
    from scenes.yamlio import load_scene

    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(SceneError) as err:
        load_scene(tmp_path / "s.yaml")
    assert str(err.value).startswith(f"{tmp_path / 's.yaml'}: {where}: {problem}"), str(err.value)


def test_family_parameters_have_the_same_bounds():
    from scenes import make_scene

    for family in ("roadside", "corridor", "plaisir-like"):
        with pytest.raises(SceneError, match=r"params.speed: must be <= 150, but was 1e\+300"):
            make_scene(family, seed=1, speed=1e300)
    with pytest.raises(SceneError, match=r"params.offset: must be within \+-1e\+07"):
        make_scene("roadside", seed=1, offset=1e300)
    assert make_scene("roadside", seed=1, speed=149.0).trajectory.speed == 149.0


def test_carmen_timestamps_and_poses_are_bounded(tmp_path):
    from realdata.carmen import read_log
    from slamfd.core.errors import DatasetError

    line = "FLASER 3 1.0 1.5 2.5 {x} {y} 0.0 {x} {y} 0.0 {t} host 11.6\n"
    bad = {"t": (1, 2, "1e300"), "x": ("1e300", 2, 5.0), "y": (1, "-1e300", 5.0)}
    for _what, (x, y, t) in bad.items():
        (tmp_path / "a.log").write_text(line.format(x=x, y=y, t=t))
        with pytest.raises(
            DatasetError, match=r"a.log:1: malformed FLASER line \(the (timestamp|coordinate)"
        ):
            read_log(tmp_path / "a.log")
    (tmp_path / "a.log").write_text("ODOM 1.0 1e300 0.1 0.0 0.0 0.0 10.7 host 10.7\n")
    with pytest.raises(DatasetError, match="beyond slamfd's bound of"):
        read_log(tmp_path / "a.log")
    # UTM poses and Unix time are real data
    (tmp_path / "a.log").write_text(line.format(x=500000.5, y=5000000.25, t=1765000000.5))
    scan = read_log(tmp_path / "a.log").scans[0]
    assert scan.t == 1765000000.5 and scan.pose[0] == 500000.5


def test_import_carmen_refuses_a_max_range_that_leaves_no_return(tmp_path, capsys):
    log = tmp_path / "r.log"
    log.write_text(
        "".join(f"FLASER 3 1.0 1.5 2.5 {k * 0.1} 0 0 {k * 0.1} 0 0 {10 + k * 0.1} host 0\n" for k in range(4))
    )
    out = tmp_path / "r.h5"
    line = _error(
        capsys, ["import-carmen", str(log), "--out", str(out), "--no-labels", "--max-range", "0.01"]
    )
    assert line == (
        f"slamfd import-carmen: error: {log}: every one of the 4 scans has 0 returns within max_range 0.01 m "
        "(--max-range); give the scanner's maximum range, or leave it out to take the log's"
    )
    assert not out.exists()
    assert cli.main(["import-carmen", str(log), "--out", str(out), "--no-labels"]) == 0


# -------------------------------------------------------------------------------------------- cosmetic


def test_counts_a_sequence_in_the_singular(tmp_path, capsys):
    from simulator.factory import generate

    generate(SPEC, tmp_path / "one.h5", progress=False, signals="geometry")
    assert cli.main(["info", str(tmp_path / "one.h5")]) == 0
    assert ": 2 frames, " in capsys.readouterr().out.splitlines()[0]
    from slamfd.core.dataset import dataset_info, format_info

    first = format_info(dataset_info(tmp_path / "one.h5")).splitlines()[0]
    assert first.endswith(", 1 sequence, seed 0"), first


def test_split_choices_name_none_not_an_empty_string(capsys):
    for command in ("import-carmen", "import-bag"):
        line = _usage_error(capsys, [command, "x", "--out", "y.h5", "--split", "nope"])
        assert line.endswith("(choose from 'train', 'test', 'none')"), line
        assert "''" not in line


def test_a_temporary_file_name_never_reaches_the_user():
    err = IsADirectoryError(21, "Is a directory", "/d/.emptydir.tmp-14120", None, "/d/emptydir")
    assert cli._os_message(err) == "/d/emptydir: Is a directory"
    err = FileExistsError(17, "File exists", "/d/a", None, "/d/b")
    assert cli._os_message(err) == "/d/a -> /d/b: File exists"


def test_label_as_log_refuses_a_directory_as_out(tmp_path, capsys):
    from simulator.factory import generate

    generate(SPEC, tmp_path / "d.h5", progress=False, signals="geometry")
    (tmp_path / "emptydir").mkdir()
    line = _error(
        capsys, ["label-as-log", str(tmp_path / "d.h5"), "--out", str(tmp_path / "emptydir"), "--force"]
    )
    assert line.endswith(f"--out {tmp_path / 'emptydir'}: is a folder, and this command writes a file there")
    from realdata.aslog import label_as_log
    from slamfd.core.errors import InputError

    with pytest.raises(InputError, match="emptydir: is a directory; label-as-log writes one dataset file"):
        label_as_log(tmp_path / "d.h5", tmp_path / "emptydir", force=True)


def test_a_terminal_bar_counts_in_whole_frames(monkeypatch):
    import io

    from slamfd.core import progress

    stream = io.StringIO()
    monkeypatch.setattr(progress, "_is_terminal", lambda s: True)
    monkeypatch.setattr(progress.sys, "stderr", stream)
    bar = progress.progress_bar(372, "generate", True)
    bar.update(23)
    bar.refresh()
    bar.close()
    assert "23/372" in stream.getvalue() and "23.0/372" not in stream.getvalue()


# ------------------------------------------------------------------------------------- predict, NaN


@pytest.fixture(scope="module")
def two_rigs(tmp_path_factory):
    """A car-rig dataset (five Lux) and an indoor one seen by one SICK scanner, both described."""
    from simulator.factory import generate

    root = tmp_path_factory.mktemp("rigs")
    car = {
        "name": "car",
        "sequences": [
            {"scene": "tunnel", "frames": 4, "seed": 1, "split": "train"},
            {"scene": "urban", "frames": 4, "seed": 2, "split": "train"},
        ],
    }
    robot = {
        "name": "robot",
        "sequences": [{"scene": "corridor", "frames": 3, "seed": 3, "sensor": "sick-lms"}],
    }
    generate(car, root / "car.h5", progress=False, signals="geometry")
    generate(robot, root / "robot.h5", progress=False, signals="geometry")
    return root


@pytest.mark.slow
def test_predict_warns_of_a_model_from_another_rig_and_strict_refuses(two_rigs, tmp_path, capsys):
    car, robot = two_rigs / "car.h5", two_rigs / "robot.h5"
    model = tmp_path / "car.skops"
    # logistic: the rig check does not depend on the method, and a forest takes seconds to train
    assert cli.main(["train", str(car), "--method", "logistic", "--out", str(model), "--quiet"]) == 0
    capsys.readouterr()
    from detector.learn.modelfile import load_model

    assert load_model(model).trained_on["rig"] == {
        "sensors": 5,
        "fov_left": 50.0,
        "fov_right": -60.0,
        "resolution": 0.25,
        "max_range": 200.0,
    }
    out = tmp_path / "p.csv"
    assert cli.main(["predict", str(model), str(robot), "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        "slamfd: warning: the model (logistic, trained on car) was trained on "
        "5 sensors, 110 deg at 0.25 deg, 200 m, but "
    ), err
    assert "is seen by 1 sensor, 180 deg at " in err[0]
    line = _error(capsys, ["predict", str(model), str(robot), "--out", str(out), "--strict"])
    assert line.startswith("slamfd predict: error: refused (--strict): the model (logistic, trained on car)")
    assert cli.main(["predict", str(model), str(car), "--out", str(out), "--strict", "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.mark.slow
def test_nan_descriptors_are_decided_failure_by_every_method_and_counted(two_rigs, tmp_path, capsys):
    from detector import RuleClassifier
    from detector.learn.modelfile import load_model
    from detector.learn.predict import rules_model

    X = np.zeros((3, 20))
    X[:, [4, 10]] = 1  # one smooth-curve element: favorable by the rules
    X[1, 3] = np.nan
    np.testing.assert_array_equal(RuleClassifier().predict(X), [1, -1, 1])
    np.testing.assert_array_equal(rules_model().predict(X), [1, -1, 1])
    assert np.isinf(rules_model().score(X)[1]) and np.isfinite(rules_model().score(X)[[0, 2]]).all()
    with pytest.raises(Exception, match="infinity|inf"):
        RuleClassifier().predict(np.where(np.isnan(X), np.inf, X))
    model = tmp_path / "m.skops"
    assert (
        cli.main(["train", str(two_rigs / "car.h5"), "--method", "forest", "--out", str(model), "--quiet"])
        == 0
    )
    m = load_model(model)
    got = m.predict(X)
    assert got[1] == -1 and m.score(X)[1] == np.inf
    np.testing.assert_array_equal(got[[0, 2]], m.estimator.predict(X[[0, 2]]))


def test_predict_counts_the_nan_frames_in_its_line(two_rigs, tmp_path, capsys, monkeypatch):
    from detector.learn import predict as predict_module
    from detector.learn.predict import Predictions

    real = predict_module.predict_dataset

    def with_nan(*args, **kwargs):
        p = real(*args, **kwargs)
        return Predictions(p.decision, p.score, p.method, p.frames, nan_frames=2)

    monkeypatch.setattr(predict_module, "predict_dataset", with_nan)
    out = tmp_path / "p.csv"
    assert cli.main(["predict", "rules", str(two_rigs / "car.h5"), "--out", str(out), "--quiet"]) == 0
    assert capsys.readouterr().out.strip().endswith(", 2 of them for NaN descriptors")


def test_scene_descriptors_refuse_one_scan_in_place_of_a_list():
    from detector import SceneDescriptors
    from slamfd.core.errors import InputError

    scan = np.c_[np.linspace(-10, 10, 50), np.full(50, 4.0)]
    with pytest.raises(
        InputError,
        match=r"^SceneDescriptors: got one array of shape \(50, 2\); a list of \(N, 2\) "
        r"scans is expected \(a single scan is passed as \[scan\]\)",
    ):
        SceneDescriptors().transform(scan)
    one = SceneDescriptors().transform([scan])
    assert one.shape == (1, 20) and one[0, 6] >= 1  # the wall is a line segment (d7)
    rows = np.full((4, 2), 3.0)  # range rows of 2 beams, on purpose: fit() saw that width first
    assert SceneDescriptors().fit(rows).transform(rows).shape == (4, 20)


def test_render_writes_the_path_it_was_given(tmp_path, capsys):
    out = tmp_path / "noext"
    assert cli.main(["render", "tunnel", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"{out}: tunnel")
    assert out.read_bytes()[:4] == b"\x89PNG" and not (tmp_path / "noext.png").exists()


def test_a_split_that_does_not_exist_names_the_valid_ones(two_rigs, capsys):
    car = two_rigs / "car.h5"
    line = _error(
        capsys, ["evaluate", "--train", f"{car}:validation", "--test", str(car), "--out", "x", "--quiet"]
    )
    assert line.endswith(
        f"{car}:validation: no split 'validation'; a dataset's splits are train and test (PATH:train, "
        "PATH:test), or give PATH alone for every frame"
    )


# ------------------------------------------------------------------------------------- outputs first


@pytest.mark.parametrize(
    "argv, kind",
    [
        (["evaluate", "--train", "{car}", "--test", "{car}", "--quiet"], "dir"),
        (["experiment", "1", "--scale", "0.01"], "dir"),
        (["quickstart", "--scale", "0.01", "--quiet"], "dir"),
        (["train", "{car}", "--method", "forest", "--quiet"], "file"),
        (["predict", "rules", "{car}", "--quiet"], "file"),
        (["render", "tunnel"], "file"),
        (["import-carmen", "{car}"], "file"),
    ],
)
def test_every_command_checks_its_out_before_any_work(argv, kind, two_rigs, tmp_path, capsys, monkeypatch):
    import simulator.factory
    from detector.experiments import evaluate

    def no_work(*args, **kwargs):
        raise AssertionError("work started before --out was checked")

    monkeypatch.setattr(simulator.factory, "generate", no_work)
    monkeypatch.setattr(evaluate, "evaluate", no_work)
    argv = [a.format(car=two_rigs / "car.h5") for a in argv]
    if kind == "dir":
        out = tmp_path / "a-file"
        out.write_text("")
        want = f"--out {out}: is a file, and this command writes a folder there"
    else:
        out = tmp_path / "a-folder"
        out.mkdir()
        want = f"--out {out}: is a folder, and this command writes a file there"
    start = time.process_time()
    assert _error(capsys, [*argv, "--out", str(out)]) == f"slamfd {argv[0]}: error: {want}"
    assert time.process_time() - start < 5


def test_ctrl_c_in_quickstart_exits_130_and_says_how_to_resume(tmp_path, capsys, monkeypatch):
    import signal

    from detector.experiments import quickstart as qs
    from simulator.factory import GenerationInterrupted

    def interrupted(*args, **kwargs):
        raise GenerationInterrupted(
            "interrupted; resume with slamfd generate SPEC --out x --resume", signal.SIGINT
        )

    monkeypatch.setattr(qs, "quickstart", interrupted)
    out = tmp_path / "qs"
    assert cli.main(["quickstart", "--out", str(out), "--quiet"]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"slamfd quickstart: interrupted; the frames made so far are kept in {out}: run the same slamfd "
        "quickstart command again to resume"
    ]


def test_a_bag_with_a_bad_metadata_file_is_one_line(tmp_path, capsys):
    pytest.importorskip("rosbags")
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  version: [\n")
    line = _error(capsys, ["import-bag", str(bag), "--scan", "/scan", "--out", str(tmp_path / "b.h5")])
    assert line.startswith(f"slamfd import-bag: error: {bag}: not a readable ROS bag (") and line.endswith(
        ")"
    )


def test_every_error_reaches_the_user_on_one_line(capsys, monkeypatch):
    import argparse

    from slamfd.core.errors import DatasetError

    def two_lines(args):
        raise DatasetError("first line\n  second line")

    monkeypatch.setattr(
        argparse.ArgumentParser,
        "parse_args",
        lambda self, argv=None: argparse.Namespace(command="x", func=two_lines),
    )
    assert _error(capsys, ["x"]) == "slamfd x: error: first line second line"
