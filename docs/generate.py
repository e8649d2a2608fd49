"""Regenerate the parts of the reference in ``docs/`` that are read from the code.

Each generated part of a docs page sits between two markers::

    <!-- generated: NAME (python docs/generate.py) -->
    ...
    <!-- end generated: NAME -->

and is rewritten by ``python docs/generate.py`` from the code that owns it (the kind codes, the scene
file's tables, the sensor settings and profiles, the family parameters, the spec keys, the presets, the
label rule, the dataset columns and the command line). ``tests/test_docs.py`` checks that every generated
part equals what this script makes, so a change in the code that is not in the docs fails the tests, and
that every YAML example of the docs loads. ``python docs/generate.py --check`` reports stale parts
without writing.

A table that needs words the code does not hold (what a key means) takes them from the dicts below; a
key of the code that is missing from them is an error, so a new key cannot reach the docs undescribed.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
MARK = re.compile(
    r"<!-- generated: (?P<name>[a-z0-9-]+) \(python docs/generate.py\) -->\n(?P<body>.*?)"
    r"<!-- end generated: (?P=name) -->",
    re.S,
)


class DocsError(Exception):
    """The code holds something these docs have no words for."""


def _table(head: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for row in rows:
        out.append("| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ") for c in row) + " |")
    return "\n".join(out) + "\n"


def _fmt(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:g}"
    if isinstance(value, tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _need(words: dict, keys, what: str) -> None:
    missing = [k for k in keys if k not in words]
    if missing:
        raise DocsError(f"docs/generate.py: no description of {what} {', '.join(map(repr, missing))}")


# ------------------------------------------------------------------------------------------- scene file

#: What each key of a scene file's objects means: (type, unit and meaning).
SCENE_KEYS = {
    "type": ("string", "the object type (first column)"),
    "points": ("list of [x, y]", "vertices, metres, world frame"),
    "center": ("[x, y]", "centre, metres, world frame"),
    "radius": ("number > 0", "radius, metres"),
    "reflectivity": ("number in (0, 1]", "remission; sets the reflectivity-limited range of the sensor"),
    "kind": ("kind name", "what the object is (ground truth, see the kinds table)"),
    "glass": (
        "mapping or none",
        "the glass material of a pane (needs `kind: glass`; default material for a pane): `pane_return`, "
        "`pane_angle_deg`, `reflectance`, see [Glass](#glass)",
    ),
    "density": ("number > 0", "extinction coefficient, 1/m: the rate a beam is stopped per metre inside"),
    "size": ("[length, width]", "box size, metres"),
    "pose": ("[x, y, yaw]", "box centre (m) and heading (rad) at t = 0"),
    "velocity": ("[vx, vy]", "constant velocity, m/s, world frame"),
    "yaw_rate": ("number", "turn rate, rad/s"),
    "active": ("[t0, t1]", "seconds during which the object exists (default: always)"),
    "start": ("[x, y, yaw]", "start pose: metres, and yaw in radians within [-2 pi, 2 pi]"),
    "speed": ("number >= 0", "m/s along the trajectory"),
    "frames": ("integer >= 1", "frames of the scene (a spec's `frames` may ask for another count)"),
    "smoothing": ("number > 0", "metres behind and ahead whose chord gives the heading"),
}


def scene_tables() -> str:
    import scenes.model as model
    from scenes import yamlio

    groups = [("static", yamlio._STATIC), ("mobile", yamlio._MOBILE), ("trajectory", yamlio._TRAJECTORY)]
    rows = []
    for group, table in groups:
        for typ, (cls, keys, required) in table.items():
            defaults = {f.name: f for f in dataclasses.fields(cls)}
            for key in keys:
                if key == "type":
                    continue
                _need(SCENE_KEYS, [key], "scene key")
                f = defaults.get(key)
                if key in required:
                    default = "required"
                elif f is not None and f.default is not dataclasses.MISSING:
                    default = _fmt(f.default)
                elif key == "velocity":
                    default = "[0, 0]"
                else:
                    default = "-"
                kind, meaning = SCENE_KEYS[key]
                rows.append([f"`{group}`", f"`{typ}`", f"`{key}`", kind, default, meaning])
    vol = {f.name: f for f in dataclasses.fields(model.Volume)}
    for key in yamlio._VOLUME_KEYS:
        if key == "type":
            continue
        _need(SCENE_KEYS, [key], "scene key")
        default = "required" if key == "points" else _fmt(vol[key].default)
        rows.append(
            [
                "`volumes`",
                "`vegetation`, `dust`",
                f"`{key}`",
                *SCENE_KEYS[key][:1],
                default,
                SCENE_KEYS[key][1],
            ]
        )
    return _table(["list", "type", "key", "value", "default", "meaning"], rows)


def kinds_table() -> str:
    from scenes.kinds import GLASS_RETURN_KINDS, KINDS, MOBILE_KINDS, STATIC_KINDS, VOLUME_KINDS

    defaults = {
        "wall": "default of `polyline`",
        "building": "default of `polygon`",
        "pole": "default of `circle`",
        "car": "default of `box`",
        "pedestrian": "default of `disc`",
        "glass": "a pane: `polyline` only, and its returns from the pane (see [Glass](#glass))",
        "glass-through": "what a beam saw through a pane (its `object` is the object hit)",
        "glass-phantom": "a mirror phantom: what a beam saw in a pane, placed behind it",
    }
    rows = []
    for code, name in enumerate(KINDS):
        where = (
            "static"
            if name in STATIC_KINDS
            else "volumes (its `type`)"
            if name in VOLUME_KINDS
            else "mobile"
            if name in MOBILE_KINDS
            else "(a return only)"
            if name in GLASS_RETURN_KINDS
            else "(no object: code 0)"
        )
        rows.append([code, f"`{name}`", where, defaults.get(name, "")])
    return _table(["code", "kind", "allowed in", "note"], rows)


def _numpydoc_params(doc: str) -> dict[str, str]:
    """``name -> text`` of a numpydoc Parameters section whose entries are ``a, b : text``."""
    out, cur = {}, None
    text = doc.split("Parameters\n", 1)[1]
    for line in text.splitlines()[1:]:
        if not line.strip():
            break
        m = re.match(r"^\s{4}([a-z_0-9, ]+) : (.*)$", line)
        if m:
            cur = [n.strip() for n in m.group(1).split(",")]
            for n in cur:
                out[n] = m.group(2).strip()
        elif cur:
            for n in cur:
                out[n] += " " + line.strip()
    return out


def sensor_table() -> str:
    from scenes.sensor import RIG_KEYS, LuxConfig

    words = _numpydoc_params(LuxConfig.__doc__)
    rows = []
    for f in dataclasses.fields(LuxConfig):
        _need(words, [f.name], "sensor setting")
        rows.append([f"`{f.name}`", _fmt(f.default), words[f.name]])
    _need({"mounts": 1}, RIG_KEYS, "rig key")
    rows.append(
        [
            "`mounts`",
            "the five-Lux rig",
            "list of `[x, y, yaw_deg]`, one a sensor: metres in the vehicle frame, yaw in degrees",
        ]
    )
    return _table(["key", "default", "meaning"], rows)


def profiles_table() -> str:
    from scenes.profiles import PLATFORMS, PROFILES
    from scenes.sensor import LuxConfig

    keys = sorted({k for p in PROFILES.values() for k in p})
    base = {f.name: f.default for f in dataclasses.fields(LuxConfig)}
    rows = []
    for key in keys:
        row = [f"`{key}`"]
        for p in PROFILES.values():
            v = p.get(key, base.get(key, "five Lux" if key == "mounts" else None))
            row.append(_fmt(v) if not isinstance(v, list) else str(v))
        rows.append(row)
    out = _table(["setting", *(f"`{n}`" for n in PROFILES)], rows)
    keys = ("max_speed", "odom_noise", "odom_yaw_noise", "odom_turn_noise")
    prow = [[f"`{n}`", *(_fmt(round(p.get(k, 0.0), 3)) for k in keys)] for n, p in PLATFORMS.items()]
    heads = ["max_speed (m/s)", "odom_noise (per m)", "odom_yaw_noise (rad/m)", "odom_turn_noise (rad/rad)"]
    return out + "\n" + _table(["platform", *heads], prow)


# --------------------------------------------------------------------------------------------- families


def families_tables() -> str:
    from scenes.registry import list_scenes

    out = []
    for title, circuit in (("Families", False), ("Circuits", True)):
        entries = [e for e in list_scenes() if e["circuit"] == circuit]
        out.append(f"### {title}\n\n")
        out.append(
            _table(
                ["name", "what", "Figure 1 label"],
                [[f"[`{e['name']}`](#{e['name']})", e["description"], e["label"]] for e in entries],
            )
        )
        out.append("\n")
    for e in list_scenes():
        rows = []
        for name, text, help_ in e["params"]:
            value = text.split("=", 1)[1] if "=" in text else text
            rows.append([f"`{name}`", f"`{value}`", help_])
        out.append(f"### {e['name']}\n\n{e['description']}. Figure 1 label: {e['label']}.\n\n")
        out.append(_table(["parameter", "default or drawn from", "meaning"], rows) + "\n")
    return "".join(out).rstrip("\n") + "\n"


# ------------------------------------------------------------------------------------------------- spec

SPEC_TOP = {
    "name": "the dataset's name (default: the file name)",
    "description": "free text, stored with the spec",
    "seed": "the dataset seed, an integer from 0 to 2**63 - 1 (default 0; `--seed` overrides it)",
    "sequences": "the list of sequences to simulate (required, at least one)",
    "label_rule": "thresholds of the label rule (see docs/labels.md); keys not given keep the defaults",
    "noise_seed": (
        "an independent draw of the sensor and odometry noise over the same worlds, an integer from 0 to "
        "2**63 - 1 (default: none, the noise the seeds give; `--noise-seed` overrides it)"
    ),
}
SPEC_SEQ = {
    "scene": "a family or circuit name, or a scene `.yaml` file relative to the spec file (required)",
    "frames": "frames to simulate, integer >= 1 (required); a family's route is made this long",
    "seed": (
        "the sequence seed, an integer from 0 to 2**63 - 1; default: derived from the dataset seed and the "
        "position"
    ),
    "params": "family parameters (not for a scene file); those not given are drawn from the seed",
    "split": "`train`, `test` or empty",
    "name": "the sequence's name in `/sequences` (default: the scene's name); unique when given",
    "sensor": "a sensor profile name, `{profile: NAME, ...settings}`, or sensor settings",
    "platform": "a platform name, `{profile: NAME, ...}`, or `max_speed`, `odom_noise`, `odom_yaw_noise`",
}


def spec_tables() -> str:
    from simulator import spec

    _need(SPEC_TOP, spec._TOP_KEYS, "spec key")
    _need(SPEC_SEQ, spec._SEQ_KEYS, "sequence key")
    top = _table(["key", "meaning"], [[f"`{k}`", SPEC_TOP[k]] for k in spec._TOP_KEYS])
    seq = _table(["key", "meaning"], [[f"`{k}`", SPEC_SEQ[k]] for k in spec._SEQ_KEYS])
    return f"Top-level keys:\n\n{top}\nKeys of each entry of `sequences`:\n\n{seq}"


def presets_table() -> str:
    import yaml

    from simulator.spec import PRESET_DIR, load_spec, presets

    rows = []
    for name in presets():
        s = load_spec(name)
        splits = {}
        for q in s.sequences:
            splits[q.split or "-"] = splits.get(q.split or "-", 0) + q.frames
        doc = yaml.safe_load((PRESET_DIR / f"{name}.yaml").read_text())
        rows.append(
            [
                f"`{name}`",
                f"{s.total_frames:,}",
                len(s.sequences),
                ", ".join(f"{k} {v:,}" for k, v in splits.items()),
                doc.get("description", ""),
            ]
        )
    return _table(["preset", "frames", "sequences", "frames per split", "what"], rows)


# ----------------------------------------------------------------------------------------------- labels

RULE_WORDS = {
    "crb_sigma_xy": ("m", "`crb_sigma_xy`", "worst translational Cramér-Rao sigma"),
    "crb_sigma_yaw_deg": ("deg", "`crb_sigma_yaw` (rad)", "yaw Cramér-Rao sigma"),
    "ambiguity": ("", "`ambiguity`", "how well a far displacement fits the local map, `exp(-E / 10)`"),
    "match_translation": ("m", "`match_translation`", "small-gicp translation error"),
    "match_rotation_deg": ("deg", "`match_rotation` (rad)", "small-gicp rotation error"),
}


def rule_table() -> str:
    from simulator.labels import default_rule

    rule = default_rule().to_dict()
    _need(RULE_WORDS, rule, "label rule key")
    rows = [
        [f"`{k}`", _fmt(v), RULE_WORDS[k][0], RULE_WORDS[k][1], RULE_WORDS[k][2]] for k, v in rule.items()
    ]
    return _table(["rule key", "default", "unit", "signal it bounds", "meaning"], rows)


# ---------------------------------------------------------------------------------------------- dataset

FRAME_WORDS = {
    "t": ("s", "reference time of the frame, `index / rate`"),
    "sequence": ("", "index into `/sequences`"),
    "index": ("", "frame number within its sequence"),
    "pose": ("m, m, rad", "true vehicle pose x, y, yaw, world frame (real logs: the corrected pose)"),
    "odom": ("m, m, rad", "odometry pose x, y, yaw, world frame"),
    "label": ("", "+1 favorable, -1 failure (from the signals and the stored rule)"),
    "crb_sigma_xy": ("m", "worst translational Cramér-Rao sigma; 1000 (the cap) means unobservable"),
    "crb_sigma_yaw": ("rad", "yaw Cramér-Rao sigma; 1000 (the cap) means unobservable"),
    "ambiguity": (
        "",
        "`exp(-E / 10)`; above 1 when a far displacement fits better than the truth; NaN: no map, or no "
        "static return",
    ),
    "match_error": (
        "m, rad",
        "small-gicp translation and rotation error; NaN: no map (a real log's first frame); an empty scan: "
        "the odometry prior's error",
    ),
    "family": ("", "the scene family of the frame (a circuit's section family, a scene file's name)"),
    "semantic": ("", "the family's Figure 1 label, +1 / -1, 0 for none"),
}
BEAM_WORDS = {
    "xy": (
        "m",
        "return in the vehicle frame at the frame's time, as the sensor reports it (motion-distorted)",
    ),
    "range": ("m", "measured range"),
    "angle": ("rad", "beam angle in its sensor's frame"),
    "sensor": ("", "index of the sensor in the rig (`/sensors`)"),
    "echo": ("", "0 = first (nearest) echo of the beam"),
    "stamp": ("s", "absolute time of the beam"),
    "object": ("", "ground-truth object id"),
    "kind": ("", "ground-truth kind code (docs/scene-file.md#kinds)"),
    "normal": ("", "true unit surface normal, vehicle frame; NaN for volumes and real logs"),
    "incidence": ("rad", "angle between the beam and the normal; NaN for volumes and real logs"),
}
SEQUENCE_WORDS = {
    "name": "the spec's `name`, else the scene's name",
    "family": "the scene's family (a scene file: its name; a real log: `real`)",
    "split": "`train`, `test` or empty",
    "scene": "the spec's scene entry (family name or absolute path of the scene file)",
    "params": "YAML of the family parameters as used",
    "sensor": "YAML of the sequence's `sensor:` block",
    "scene_yaml": "the whole scene as YAML, for a sequence made from a scene file (empty for a family)",
    "seed": "the sequence seed",
    "frames": "frames of the sequence",
}


def _dtype(dt) -> str:
    return {
        "f8": "float64",
        "f4": "float32",
        "i4": "int32",
        "i2": "int16",
        "i1": "int8",
        "S32": "bytes[32] (read as str)",
    }.get(dt.str.lstrip("<>|="), str(dt))


def dataset_tables() -> str:
    from simulator import dataset as d

    _need(FRAME_WORDS, d.FRAME_COLUMNS, "frame column")
    _need(BEAM_WORDS, d.BEAM_COLUMNS, "beam column")
    _need(SEQUENCE_WORDS, [*d.SEQUENCE_STR_COLUMNS, *d.SEQUENCE_INT_COLUMNS], "sequence column")
    frames = [
        [
            f"`{c}`",
            _dtype(dt),
            "(F, " + ", ".join(map(str, shape)) + ")" if shape else "(F,)",
            *FRAME_WORDS[c],
        ]
        for c, (dt, shape) in d.FRAME_COLUMNS.items()
    ]
    frames.append(
        [
            "`beam_offset`",
            "int64",
            "(F + 1,)",
            "",
            "returns of frame k are rows `beam_offset[k]:beam_offset[k+1]` of `/beams`",
        ]
    )
    beams = [
        [f"`{c}`", _dtype(dt), "(N, " + ", ".join(map(str, shape)) + ")" if shape else "(N,)", *BEAM_WORDS[c]]
        for c, (dt, shape) in d.BEAM_COLUMNS.items()
    ]
    seqs = [[f"`{c}`", "str", SEQUENCE_WORDS[c]] for c in d.SEQUENCE_STR_COLUMNS]
    seqs += [[f"`{c}`", "int64", SEQUENCE_WORDS[c]] for c in d.SEQUENCE_INT_COLUMNS]
    derived = [
        [f"`{c}`", f"column {i} of `{base}`", d.SIGNAL_UNITS[c]] for c, (base, i) in d.DERIVED_COLUMNS.items()
    ]
    split = ["`split`", "`/sequences/split` of each frame", ""]
    head = ["column", "dtype", "shape", "unit", "meaning"]
    return (
        f"`/frames`, one row a frame (F frames):\n\n{_table(head, frames)}\n"
        f"`/beams`, one row a return (N returns in all):\n\n{_table(head, beams)}\n"
        f"`/sequences`, one row a sequence:\n\n{_table(['column', 'dtype', 'meaning'], seqs)}\n"
        f"Columns the reader derives (`ds.frames[...]`, not stored):\n\n"
        f"{_table(['column', 'from', 'unit'], derived + [split])}"
    )


# -------------------------------------------------------------------------------------------------- CLI


def usage_line(name: str, p: argparse.ArgumentParser) -> str:
    """``slamfd NAME POSITIONALS OPTIONS``, built from the parser's arguments (argparse's own usage text
    differs between Python versions)."""
    parts, positionals = [], []
    for a in p._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        if not a.option_strings:
            meta = a.metavar or a.dest
            if isinstance(meta, tuple):
                meta = " ".join(meta)
            if a.choices and not a.metavar:
                meta = "{" + ",".join(map(str, a.choices)) + "}"
            positionals.append(f"[{meta}]" if a.nargs in ("?", "*") else meta)
            continue
        opt = next((o for o in a.option_strings if o.startswith("--")), a.option_strings[0])
        if a.nargs == 0:
            text = opt
        elif a.choices:
            text = f"{opt} {{{','.join(map(str, a.choices))}}}"
        else:
            text = f"{opt} {a.metavar or a.dest.upper()}"
        parts.append(text if a.required else f"[{text}]")
    return " ".join(["slamfd", name, *positionals, *parts])


def cli_reference() -> str:
    from slamfd.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {a.dest: a.help for a in sub._choices_actions}
    out = [
        _table(
            ["command", "what it does"], [[f"[`{n}`](#slamfd-{n})", helps.get(n, "")] for n in sub.choices]
        ),
        "\n",
    ]
    for name, p in sub.choices.items():
        out.append(f"### slamfd {name}\n\n")
        out.append(f"```text\n{usage_line(name, p)}\n```\n\n")
        if p.description:
            out.append(" ".join(p.description.split()) + "\n\n")
        rows = []
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            names = ", ".join(f"`{s}`" for s in a.option_strings) or f"`{a.metavar or a.dest}`"
            value = ""
            if a.option_strings and a.nargs != 0:
                value = (
                    f"`{a.metavar or a.dest.upper()}`"
                    if not a.choices
                    else "`" + "|".join(map(str, a.choices)) + "`"
                )
            default = ""
            if (
                a.option_strings
                and a.nargs != 0
                and a.default is not None
                and a.default is not False
                and a.default != argparse.SUPPRESS
            ):
                default = f"`{a.default}`"
            req = "required" if a.required or not a.option_strings and a.nargs is None else ""
            helptext = (a.help or "").replace("%(default)s", str(a.default))
            rows.append([names, value, default or req, helptext])
        out.append(_table(["argument", "value", "default", "meaning"], rows) + "\n")
    return "".join(out).rstrip("\n") + "\n"


# --------------------------------------------------------------------------------------------- driving

PARTS = {
    "scene-keys": scene_tables,
    "kinds": kinds_table,
    "sensor-keys": sensor_table,
    "profiles": profiles_table,
    "families": families_tables,
    "spec-keys": spec_tables,
    "presets": presets_table,
    "label-rule": rule_table,
    "dataset-columns": dataset_tables,
    "cli": cli_reference,
}


def regenerate(text: str) -> str:
    """``text`` with every generated part rewritten from the code."""

    def sub(m):
        name = m.group("name")
        if name not in PARTS:
            raise DocsError(f"unknown generated part {name!r} (known: {', '.join(PARTS)})")
        return (
            f"<!-- generated: {name} (python docs/generate.py) -->\n{PARTS[name]()}"
            f"<!-- end generated: {name} -->"
        )

    return MARK.sub(sub, text)


def pages() -> list[Path]:
    """The docs pages (markdown files of ``docs/``)."""
    return sorted(DOCS.glob("*.md"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only report stale pages; exit 1 if any")
    args = ap.parse_args(argv)
    stale = []
    for page in pages():
        text = page.read_text(encoding="utf-8")
        new = regenerate(text)
        if new != text:
            stale.append(page.name)
            if not args.check:
                page.write_text(new, encoding="utf-8")
    verb = "stale" if args.check else "rewritten"
    print(f"{verb}: {', '.join(stale)}" if stale else "docs up to date")
    return 1 if stale and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
