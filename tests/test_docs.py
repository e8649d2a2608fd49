"""The docs match the code: generated parts are current, every YAML example loads, links resolve, and
every command's help describes its positionals and shows its defaults."""

from __future__ import annotations

import argparse
import importlib.util
import re
from pathlib import Path

import pytest
import yaml

from tests.common import ROOT

DOCS = ROOT / "docs"
_spec = importlib.util.spec_from_file_location("docs_generate", DOCS / "generate.py")
generate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(generate)

PAGES = sorted(DOCS.glob("*.md"))
YAML_BLOCK = re.compile(r"```yaml\n(.*?)```", re.S)


def _examples():
    for page in PAGES:
        for i, m in enumerate(YAML_BLOCK.finditer(page.read_text(encoding="utf-8"))):
            yield pytest.param(page.name, m.group(1), id=f"{page.stem}-{i}")


def _scene_for(page: str, file: str) -> str:
    """The scene a spec example's ``scene: FILE`` means: the scene example of the same page named after
    the file, else the scene file reference's worked example."""
    for block in YAML_BLOCK.findall((DOCS / page).read_text(encoding="utf-8")):
        doc = yaml.safe_load(block)
        if isinstance(doc, dict) and doc.get("name") == Path(file).stem and "static" in doc:
            return block
    return YAML_BLOCK.search((DOCS / "scene-file.md").read_text(encoding="utf-8")).group(1)


@pytest.mark.parametrize("page", [p.name for p in PAGES])
def test_generated_parts_match_the_code(page):
    text = (DOCS / page).read_text(encoding="utf-8")
    new = generate.regenerate(text)  # each part made once (the presets table loads every preset), in order
    stale = [
        m.group("name")
        for m, fresh in zip(generate.MARK.finditer(text), generate.MARK.finditer(new), strict=True)
        if m.group("body") != fresh.group("body")
    ]
    assert not stale, (
        f"docs/{page}: the generated part(s) {', '.join(stale)} no longer match the code: "
        f"run python docs/generate.py and commit the page"
    )
    assert new == text


def test_every_reference_page_has_its_generated_parts():
    found = {m.group("name") for p in PAGES for m in generate.MARK.finditer(p.read_text(encoding="utf-8"))}
    assert found == set(generate.PARTS)
    # and they are filled in (not an empty pair of markers)
    kinds = (DOCS / "scene-file.md").read_text(encoding="utf-8")
    from scenes.kinds import KINDS

    assert all(f"| `{k}` |" in kinds for k in KINDS)


def test_a_code_key_without_words_is_an_error(monkeypatch):
    from simulator import spec

    monkeypatch.setattr(spec, "_SEQ_KEYS", (*spec._SEQ_KEYS, "new_key"))
    with pytest.raises(generate.DocsError, match="no description of sequence key 'new_key'"):
        generate.spec_tables()


@pytest.mark.parametrize("page, text", list(_examples()))
def test_yaml_example_loads(page, text, tmp_path):
    doc = yaml.safe_load(text)
    assert isinstance(doc, dict) and doc, page
    if "sequences" in doc:  # a dataset spec
        from simulator.spec import load_spec

        for seq in doc["sequences"]:
            if str(seq["scene"]).endswith((".yaml", ".yml")):
                target = tmp_path / seq["scene"]
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(_scene_for(page, seq["scene"]))
        path = tmp_path / "spec.yaml"
        path.write_text(text)
        spec = load_spec(path)
        assert len(spec.sequences) == len(doc["sequences"])
    elif "static" in doc or "trajectory" in doc:  # a scene file
        from scenes import load_scene
        from simulator import Simulator

        path = tmp_path / "scene.yaml"
        path.write_text(text)
        scene = load_scene(path)
        assert scene.name == doc["name"]
        Simulator(scene).check_route(0, scene.trajectory.frames)
    else:  # a label rule, alone or under label_rule:
        from simulator.labels import LabelRule

        rule = doc.get("label_rule", doc)
        assert (
            LabelRule.from_dict(rule, page).to_dict().items()
            >= {k: v if isinstance(v, str) else float(v) for k, v in rule.items()}.items()
        )


def test_links_between_pages_resolve():
    for page in [*PAGES, ROOT / "README.md"]:
        for target in re.findall(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            if "://" in target:
                continue
            assert (page.parent / target).resolve().is_file(), f"{page.name} links to missing {target}"


def test_readme_links_to_the_docs_and_not_to_design_notes():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "docs/README.md" in text
    assert "DESIGN.md" not in text and "../shared" not in text


def _subcommands():
    from slamfd.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: a.help for a in sub._choices_actions}, sub.choices


def test_every_command_and_positional_has_a_description_and_defaults_are_shown():
    helps, choices = _subcommands()
    missing = []
    for name, p in choices.items():
        if not helps.get(name):
            missing.append(f"slamfd {name}: no one-line help")
        formatter = p._get_formatter()
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            where = f"slamfd {name} {'/'.join(a.option_strings) or a.metavar or a.dest}"
            if not a.help:
                missing.append(f"{where}: no description")
            elif a.option_strings and a.nargs != 0 and a.default is not None and a.default is not False:
                text = formatter._get_help_string(a) % {"default": a.default}
                if "default" not in text.lower():
                    missing.append(f"{where}: the default {a.default!r} is not shown")
    assert not missing, "\n".join(missing)


def test_progress_switch_has_one_name():
    _, choices = _subcommands()
    for name, p in choices.items():
        opts = {s for a in p._actions for s in a.option_strings}
        assert not ({"--no-progress", "--progress"} & opts) or "--quiet" in opts, name


def test_readme_command_table_lists_every_command_and_its_options():
    _, choices = _subcommands()
    rows = dict(re.findall(r"^\| `slamfd ([a-z0-9-]+)([^`]*)` \|", (ROOT / "README.md").read_text(), re.M))
    assert set(rows) == set(choices), "README command table: commands missing or unknown"
    for name, usage in rows.items():
        listed = set(re.findall(r"--[a-z][a-z0-9-]*", usage))
        longs = [[s for s in a.option_strings if s.startswith("--")][:1] for a in choices[name]._actions]
        options = {s for names in longs for s in names}
        assert listed == options - {"--help", "--quiet"}, f"README row of slamfd {name}"
