"""Fuzzing every input surface: random and mutated scene YAML, dataset specs, label rules and CARMEN lines,
HDF5 dataset files truncated or with flipped bytes, shard directories with a missing or corrupt manifest.

Every input must give one clear error (a :class:`slamfd.core.errors.SlamfdError` on one line) or a correct
result
(a scene that simulates, a spec and a rule that round-trip through their YAML, a log whose scans are finite,
a dataset whose every array, attribute and table equals the original). Anything else is a failure: a
traceback (any other exception), or a dataset that opens and reads but differs from what was written ("looks
valid but is not").

The size here keeps CI quick (``SLAMFD_FUZZ_EXAMPLES``, default 25 a surface). The campaign runs the same
tests larger: ``python benchmarks/fuzz.py`` sets ``SLAMFD_FUZZ_EXAMPLES``, ``SLAMFD_FUZZ_LOG`` (one JSON line
an input: surface and outcome) and ``SLAMFD_FUZZ_RECORD_ONLY`` (count every outcome instead of stopping at the
first failure), and reports the figures.
"""

from __future__ import annotations

import copy
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scenes import make_scene
from scenes.yamlio import load_scene, scene_to_dict
from simulator import simulate
from simulator.factory import generate
from simulator.labels import LabelRule
from simulator.spec import load_spec, parse_rule
from slamfd.core.dataset import BEAM_COLUMNS, MANIFEST, merge_parts, open_dataset
from slamfd.core.errors import SlamfdError

EXAMPLES = int(os.environ.get("SLAMFD_FUZZ_EXAMPLES", "25"))
LOG = os.environ.get("SLAMFD_FUZZ_LOG")
RECORD_ONLY = bool(os.environ.get("SLAMFD_FUZZ_RECORD_ONLY"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    database=None,
    derandomize=not RECORD_ONLY,
    suppress_health_check=list(HealthCheck),
)


def _record(surface: str, outcome: str, detail: str = "") -> None:
    """Log one input's outcome (campaign); fail the test unless it is a clear error or a correct result."""
    if LOG:
        with open(LOG, "a") as fh:
            fh.write(json.dumps({"surface": surface, "outcome": outcome, "detail": detail[:300]}) + "\n")
    if not RECORD_ONLY:
        assert outcome in ("error", "correct"), f"{surface}: {outcome}: {detail}"


def _run(surface: str, action, check) -> None:
    """Run ``action()``; a one-line SlamfdError is a handled error; else ``check(result)`` says whether the
    result is correct (True), or names what is wrong (a string: data lost)."""
    try:
        result = action()
    except SlamfdError as err:
        text = str(err)
        ok = text and "\n" not in text.strip() and "Traceback" not in text
        _record(surface, "error" if ok else "unclear-error", text)
        return
    except (Exception, RecursionError) as err:  # a traceback for the user
        _record(surface, "crash", f"{type(err).__name__}: {err}")
        return
    try:
        verdict = check(result)
    except SlamfdError as err:  # an error surfacing only while the result is used is still one line
        _record(surface, "error" if "\n" not in str(err).strip() else "unclear-error", str(err))
        return
    except Exception as err:
        _record(surface, "crash", f"while using the result: {type(err).__name__}: {err}")
        return
    _record(surface, "correct" if verdict is True else "lost", "" if verdict is True else str(verdict))


# ------------------------------------------------------------------------------------- mutations

NASTY = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.sampled_from([0, -1, 1, 2**63, -(2**63)]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1e300]),
    st.text(max_size=12),
    st.sampled_from(["", "nan", "inf", "-1", "tunnel", "wall", "x" * 200]),
    st.lists(st.floats(-1e3, 1e3), max_size=4),
    st.lists(st.lists(st.floats(-50, 50), max_size=3), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(-5, 5), max_size=2),
)


def _paths(doc, prefix=()):
    """Every path (tuple of keys / indices) into a nested dict/list document."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, (*prefix, i))


@st.composite
def mutated(draw, base):
    """A copy of document ``base`` with 1 to 3 mutations: a value replaced by a nasty one, a key or item
    deleted, an unknown key added, a number scaled or its sign flipped."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(["replace", "delete", "add", "scale"]))
        if not path:
            if op == "replace":
                doc = draw(NASTY)
            continue
        parent = doc
        try:
            for key in path[:-1]:
                parent = parent[key]
            last = path[-1]
            value = parent[last]
        except (KeyError, IndexError, TypeError):
            continue
        if op == "replace":
            parent[last] = draw(NASTY)
        elif op == "delete":
            del parent[last]
        elif op == "add" and isinstance(value, dict):
            key = draw(st.sampled_from(["extra", "frames", "radius", "type", "points", "speed"]))
            value[key] = draw(NASTY)
        elif op == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
            parent[last] = value * draw(st.sampled_from([-1, 0, 1e-9, 1e9, 1.5]))
    return doc


@st.composite
def text_mutated(draw, text: str):
    """``text`` truncated, or with a few characters replaced, inserted or deleted."""
    op = draw(st.sampled_from(["truncate", "edit"]))
    if op == "truncate":
        return text[: draw(st.integers(0, len(text)))]
    chars = list(text)
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, max(0, len(chars) - 1)))
        c = draw(st.sampled_from(list(":-[]{},'\"#&*!|>% \n\t0123456789.eE") + ["\x00", "é"]))
        kind = draw(st.sampled_from(["replace", "insert", "delete"]))
        if kind == "replace" and chars:
            chars[i] = c
        elif kind == "insert":
            chars.insert(i, c)
        elif chars:
            del chars[i]
    return "".join(chars)


# ------------------------------------------------------------------------------------- scene YAML


def _small(doc: dict, keep: int = 12) -> dict:
    """A family scene cut to its first few objects of each list (PyYAML parses thousands slowly)."""
    return {k: (v[:keep] if isinstance(v, list) else v) for k, v in doc.items()}


SCENE_BASES = [
    _small(scene_to_dict(make_scene(f, seed=1)))
    for f in ("urban", "repetitive-poles", "vegetation", "mobile-objects")
]
SCENE_BASES.append(
    yaml.safe_load("""
name: my-corridor
static:
  - {type: polyline, points: [[-100, 4], [300, 4]], reflectivity: 0.5, kind: wall}
  - {type: circle, center: [40, -3], radius: 0.15, kind: pole}
  - {type: polygon, points: [[20, -6], [24, -6], [24, -9], [20, -9]], kind: building}
volumes:
  - {type: vegetation, points: [[0, 6], [50, 6], [50, 9], [0, 9]], density: 3.0}
mobile:
  - {type: box, size: [4.5, 1.8], pose: [30, 1.5, 0.0], velocity: [12.0, 0.0]}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 50}
sensor: {range_noise: 0.04, dropout: 0.01}
""")
)


def _scene_check(scene):
    """A loaded scene must simulate a frame with finite returns and round-trip through its YAML form."""
    f = next(iter(simulate(scene, seed=0, frames=1)))
    if not (f.xy.ndim == 2 and f.xy.shape[1] == 2 and np.all(np.isfinite(f.xy))):
        return f"frame 0 has non-finite or misshapen returns {f.xy.shape}"
    again = scene_to_dict(scene)
    return True if again == scene_to_dict(_load_text(yaml.safe_dump(again))) else "YAML round trip differs"


def _load_text(text: str, directory: Path | None = None):
    directory = directory or Path(os.environ.get("PYTEST_TMP", "/tmp"))
    path = directory / f"fuzz-scene-{os.getpid()}.yaml"
    path.write_text(text)
    return load_scene(path)


@FUZZ
@given(data=st.data())
def test_scene_yaml(data, tmp_path_factory):
    base = data.draw(st.sampled_from(SCENE_BASES))
    if data.draw(st.booleans()):
        text = yaml.safe_dump(data.draw(mutated(base)), sort_keys=False)
    else:
        text = data.draw(text_mutated(yaml.safe_dump(base, sort_keys=False)))
    tmp = tmp_path_factory.getbasetemp()
    _run("scene-yaml", lambda: _load_text(text, tmp), _scene_check)


# ------------------------------------------------------------------------------------- specs, rules

SPEC_BASE = {
    "name": "fuzz",
    "seed": 2,
    "sequences": [
        {"scene": "tunnel", "frames": 5, "seed": 1, "split": "train"},
        {"scene": "roadside", "frames": 3, "params": {"boulder": True}, "split": "test"},
        # a platform, but the rig of the others: a dataset holds one rig (a sensor: sick-lms here made the
        # base itself invalid, so the campaign saw only errors on this surface)
        {"scene": "repetitive-poles", "frames": 2, "platform": "indoor-robot"},
    ],
    "label_rule": {"match_translation": 0.15, "match_rotation_deg": 1.0},
}


def _spec_check(spec):
    from simulator.factory import _default_scene_maker, family_params

    again = load_spec(yaml.safe_load(spec.to_yaml()))
    if again.to_yaml() != spec.to_yaml():
        return "the spec's YAML does not give the same spec"
    maker = _default_scene_maker()
    for seq in spec.sequences:  # what a worker does first: a bad parameter must be an error, not a crash
        maker(seq.scene, seed=seq.seed, **family_params(seq))
    return True


@FUZZ
@given(doc=mutated(SPEC_BASE))
def test_dataset_spec(doc):
    _run("dataset-spec", lambda: load_spec(doc), _spec_check)


def test_the_spec_base_is_valid():
    """The mutations start from a valid spec (else every input is an error and nothing is checked)."""
    assert _spec_check(load_spec(SPEC_BASE)) is True


@FUZZ
@given(text=text_mutated(yaml.safe_dump(SPEC_BASE, sort_keys=False)))
def test_dataset_spec_text(text, tmp_path_factory):
    path = tmp_path_factory.getbasetemp() / f"fuzz-spec-{os.getpid()}.yaml"
    path.write_text(text)
    _run("dataset-spec", lambda: load_spec(str(path)), _spec_check)


RULE_BASE = {
    "crb_sigma_xy": 0.05,
    "crb_sigma_yaw_deg": 0.33,
    "ambiguity": 0.9,
    "match_translation": 0.15,
    "match_rotation_deg": 1.0,
}
SIGNALS = {
    "crb_sigma_xy": np.array([0.0, 0.1, np.nan, 1000.0]),
    "crb_sigma_yaw": np.array([0, 0.01, 0, 1.0]),
    "ambiguity": np.array([0, 1, 0.5, np.nan]),
    "match_translation": np.array([0, 0.2, 0.1, 0]),
    "match_rotation": np.array([0, 0, 0.1, 0]),
}


def _rule_check(rule):
    again = LabelRule.from_yaml(rule.to_yaml())
    if again != rule:
        return "the rule's YAML does not give the same rule"
    labels = np.asarray(rule.apply(SIGNALS))
    return True if labels.shape == (4,) and set(labels.tolist()) <= {-1, 1} else f"labels {labels}"


@FUZZ
@given(doc=mutated(RULE_BASE))
def test_label_rule(doc):
    _run("label-rule", lambda: parse_rule(doc, "<fuzz rule>"), _rule_check)


# ------------------------------------------------------------------------------------- CARMEN lines

CARMEN_LINES = [
    "PARAM robot_frontlaser_offset 0.5 nohost 0",
    "FLASER 4 1.0 2.0 0.0 5.0 1.0 2.0 1.5707963267948966 9.0 8.0 0.25 10.5 host 10.6",
    "ODOM 1.0 2.0 0.1 0.0 0.0 0.0 10.7 host 10.7",
    "ROBOTLASER1 0 -1.0 2.0 0.5 10.0 0.01 0 5 1.0 2.0 10.0 11.0 3.0 2 0.5 0.6 "
    "1.2 0.0 0.0 1.0 0.0 0.0 0.1 0.2 0.3 0.4 0.5 100.25 host 0.5",
    "FLASER 3 1.0 1.5 2.5 1.1 2.1 0.0 1.0 2.0 0.0 0.3 11.5 host 11.6",
]
TOKENS = st.sampled_from(
    [
        "nan",
        "inf",
        "-inf",
        "-1",
        "0",
        "1e400",
        "",
        "abc",
        "99999999",
        "3.5",
        "-0",
        "FLASER",
        "ODOM",
        "\x00",
        "1e-320",
    ]
)


@st.composite
def carmen_log(draw):
    lines = [draw(st.sampled_from(CARMEN_LINES)) for _ in range(draw(st.integers(1, 5)))]
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(lines) - 1))
        toks = lines[i].split(" ")
        op = draw(st.sampled_from(["replace", "delete", "insert", "truncate", "text"]))
        j = draw(st.integers(0, len(toks) - 1))
        if op == "replace":
            toks[j] = draw(TOKENS)
        elif op == "delete" and len(toks) > 1:
            del toks[j]
        elif op == "insert":
            toks.insert(j, draw(TOKENS))
        elif op == "truncate":
            toks = toks[:j]
        lines[i] = " ".join(toks) if op != "text" else draw(text_mutated(lines[i]))
    return "\n".join(lines) + "\n"


def _carmen_check(clog):
    for s in clog.scans:
        if not (s.xy.ndim == 2 and s.xy.shape[1] == 2 and np.all(np.isfinite(s.xy))):
            return f"scan at line {s.line} has non-finite points"
        if not (np.all(np.isfinite(s.pose)) and len(s.range) == len(s.xy)):
            return f"scan at line {s.line} has a non-finite pose or mismatched columns"
    return True


@FUZZ
@given(text=carmen_log())
def test_carmen_lines(text, tmp_path_factory):
    from realdata.carmen import read_log

    path = tmp_path_factory.getbasetemp() / f"fuzz-{os.getpid()}.log"
    path.write_text(text)
    _run("carmen", lambda: read_log(path), _carmen_check)


# ------------------------------------------------------------------------------------- datasets

DATA_SPEC = {
    "name": "fuzz-data",
    "sequences": [
        {"scene": "parallel-walls", "frames": 3, "seed": 3},
        {"scene": "urban", "frames": 2, "split": "test"},
    ],
}


def _everything(path) -> dict:
    """Every attribute, table and array of a dataset, read through the public reader."""
    with open_dataset(path) as ds:
        attrs = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in ds.attrs.items()}
        sensors = {k: np.asarray(v).tolist() for k, v in ds.sensors.items()}
        out = {
            "attrs": attrs,
            "sequences": ds.sequences,
            "sensors": sensors,
            "len": len(ds),
            "beams": ds.n_beams,
        }
        for c in ds.frames:
            out[f"frames/{c}"] = np.asarray(ds.frames[c]).copy()
        for c in BEAM_COLUMNS:
            out[f"beams/{c}"] = [s.copy() for _, batch in ds.iter_scans(batch=2, column=c) for s in batch]
        d = ds.descriptors
        out["descriptors"] = None if d is None else (np.asarray(d[0]).copy(), list(d[1]), d[2])
    return out


def _same(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A small one-file dataset and a small shard directory, and everything they hold."""
    root = tmp_path_factory.mktemp("fuzz-data")
    shards = root / "shards"
    generate(DATA_SPEC, shards, shard_frames=2, progress=False)
    h5 = merge_parts(shards, root / "data.h5")  # the one file generate writes: the merge of its shards
    return {"h5": (h5, h5.read_bytes(), _everything(h5)), "dir": (shards, _everything(shards))}


def _dataset_check(original):
    return lambda got: True if _same(got, original) else "it opens and reads, but differs from the original"


@FUZZ
@given(data=st.data())
def test_hdf5_file_truncated_or_flipped(made, data, tmp_path_factory):
    path, raw, original = made["h5"]
    buf = bytearray(raw)
    if data.draw(st.booleans()):
        buf = buf[: data.draw(st.integers(0, len(buf) - 1))]
        surface = "hdf5-truncated"
    else:
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(buf) - 1))
            buf[i] ^= data.draw(st.integers(1, 255))
        surface = "hdf5-flipped"
    bad = tmp_path_factory.getbasetemp() / f"fuzz-{os.getpid()}.h5"
    bad.write_bytes(bytes(buf))
    _run(surface, lambda: _everything(bad), _dataset_check(original))


def _manifest_doc(path: Path) -> dict:
    return json.loads((path / MANIFEST).read_text())


@FUZZ
@given(data=st.data())
def test_shard_directory_manifest_missing_or_corrupt(made, data, tmp_path_factory):
    src, original = made["dir"]
    bad = tmp_path_factory.getbasetemp() / f"fuzz-dir-{os.getpid()}"
    shutil.rmtree(bad, ignore_errors=True)
    shutil.copytree(src, bad)
    text = (bad / MANIFEST).read_text()
    op = data.draw(st.sampled_from(["missing", "text", "json"]))
    if op == "missing":
        (bad / MANIFEST).unlink()
    elif op == "text":
        (bad / MANIFEST).write_text(data.draw(text_mutated(text)))
    else:
        (bad / MANIFEST).write_text(json.dumps(data.draw(mutated(_manifest_doc(src)))))
    _run(f"manifest-{op}", lambda: _everything(bad), _dataset_check(original))


# ------------------------------------------------------------------------------------- found by the campaign


@pytest.mark.parametrize(
    "text",
    [
        "name: x\nstatic:\n  - {type: circle, center: [0, 5], radius: 0.2, kind: [1]}\n",
        "name: x\nstatic:\n  - {type: [polyline], points: [[0, 5], [10, 5]]}\n",
        "name: x\ntrajectory: {type: [line], start: [0, 0, 0], speed: 10.0, frames: 5}\n",
        "[a]: 1\n",
    ],
)
def test_scene_yaml_found_by_the_campaign(text, tmp_path):
    """Inputs the 300-a-surface campaign found raising TypeError (a list where a name or a key belongs)."""
    with pytest.raises(SlamfdError) as err:
        _load_text(text, tmp_path)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("change", ["seed", "order", "frames", "sequence"])
def test_a_manifest_without_its_digest_is_checked_against_its_shards(made, change, tmp_path):
    """The campaign's two 'lost' manifests had lost their digest too: the shards' own metadata decides."""
    from slamfd.core.dataset import DIGEST_ATTR, REVISION_ATTR

    src, _ = made["dir"]
    bad = tmp_path / "dir"
    shutil.copytree(src, bad)
    doc = _manifest_doc(src)
    doc.pop(DIGEST_ATTR)
    doc.pop(REVISION_ATTR)  # as an old manifest, which need not have a digest
    if change == "seed":
        doc["seed"] += 1
    elif change == "order":
        doc["parts"][0], doc["parts"][1] = doc["parts"][1], doc["parts"][0]
    elif change == "frames":
        doc["sequences"][0]["frames"] += 1
    else:
        doc["sequences"][1]["name"] = "renamed"
    (bad / MANIFEST).write_text(json.dumps(doc))
    with pytest.raises(SlamfdError, match="corrupt manifest"):
        open_dataset(bad)


# ------------------------------------------------------------------------------------- manifest paths


@FUZZ
@given(data=st.data())
def test_shard_directory_manifest_naming_files_outside(made, data, tmp_path_factory):
    """A manifest edited to name a shard outside the directory (its digest recomputed, as anyone can): the
    reader must refuse it (one line) rather than read another dataset's file. Names that stay inside (``./``,
    a symlink within the directory) read as the original."""
    from slamfd.core.dataset import DIGEST_ATTR, _manifest_digest

    src, original = made["dir"]
    base = tmp_path_factory.getbasetemp() / f"fuzz-out-{os.getpid()}"
    shutil.rmtree(base, ignore_errors=True)
    bad, other = base / "data", base / "other"
    shutil.copytree(src, bad)
    shutil.copytree(src, other)  # same shards: only the path check can tell them apart
    doc = _manifest_doc(src)
    i = data.draw(st.integers(0, len(doc["parts"]) - 1))
    name = doc["parts"][i]["file"]
    kind = data.draw(
        st.sampled_from(["dotdot", "absolute", "symlink-out", "nested-dotdot", "dot", "symlink-in"])
    )
    if kind == "dotdot":
        new = f"../other/{name}"
    elif kind == "nested-dotdot":
        new = f"{Path(name).parent}/../../other/{name}"
    elif kind == "absolute":
        new = str(other / name)
    elif kind == "symlink-out":
        new = "link.h5"
        (bad / new).symlink_to(other / name)
    elif kind == "dot":
        new = f"./{name}"
    else:
        new = "inside-link.h5"
        (bad / new).symlink_to(bad / name)
    doc["parts"][i]["file"] = new
    doc[DIGEST_ATTR] = _manifest_digest(doc)
    (bad / MANIFEST).write_text(json.dumps(doc))
    if kind in ("dot", "symlink-in"):
        check = _dataset_check(original)
    else:
        check = lambda got: "it read a shard file outside the dataset directory"  # noqa: E731
    _run("manifest-path", lambda: _everything(bad), check)


# ------------------------------------------------------------------------------------- YAML aliases


@FUZZ
@given(levels=st.integers(1, 12), width=st.integers(1, 9), where=st.sampled_from(["spec", "scene"]))
def test_yaml_alias_nesting(levels, width, where, tmp_path_factory):
    """Nested anchors (an alias bomb when deep and wide): refused at once as one line when they expand past
    the loader's limit, else read (and then refused or accepted by the schema) like any document."""
    lines = ["x0: &x0 [1, 2, 3]"]
    for i in range(1, levels):
        lines.append(f"x{i}: &x{i} [" + ", ".join([f"*x{i - 1}"] * width) + "]")
    top = f"*x{levels - 1}"
    path = tmp_path_factory.getbasetemp() / f"fuzz-alias-{os.getpid()}.yaml"
    if where == "spec":
        seq = f"{{scene: roadside, frames: 2, params: {{offset: {top}}}}}"
        path.write_text("\n".join(lines) + f"\nsequences:\n  - {seq}\n")
        _run("yaml-alias", lambda: load_spec(str(path)), _spec_check)
    else:
        path.write_text("\n".join(lines) + f"\nname: x\nstatic: {top}\n")
        _run("yaml-alias", lambda: load_scene(path), _scene_check)
