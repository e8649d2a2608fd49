"""The packages import one way: every import, at the top of a file or inside a function, points to the
importing module's own layer or below, in the order that ``docs/architecture.md`` states.

A new back-import fails here, so the order stays as written. There is no list of exceptions.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The layers, lowest first. ``slamfd`` (its ``__init__``, ``__main__`` and ``cli``) is the top.
LAYERS = ("slamfd.core", "scenes", "slam", "simulator", "realdata", "detector", "slamfd")
PACKAGES = ("slamfd", "scenes", "slam", "simulator", "realdata", "detector")


def layer_of(module: str) -> int | None:
    """The layer index of a dotted module name, or None for a module outside the project."""
    best = None
    for i, name in enumerate(LAYERS):
        if module == name or module.startswith(name + "."):
            if best is None or len(name) > len(LAYERS[best]):
                best = i
    return best


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path) -> list[tuple[int, str]]:
    """``(line, absolute module)`` of every import in a file, relative ones resolved."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.append((node.lineno, target))
            # ``from pkg import module`` imports that module too
            for alias in node.names:
                found.append((node.lineno, f"{target}.{alias.name}"))
    return found


def library_files() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


@functools.cache
def library_imports() -> dict[Path, list[tuple[int, str]]]:
    """:func:`imports_of` of every library file, parsed once for the tests of this module that read them."""
    return {path: imports_of(path) for path in library_files()}


def test_layer_order_is_the_one_the_docs_state():
    text = (ROOT / "docs" / "architecture.md").read_text()
    line = next(ln for ln in text.splitlines() if "slamfd.core" in ln and "->" in ln)
    stated = tuple(s.strip(" `") for s in line.split("->"))
    assert stated == LAYERS[:-1] + ("slamfd.cli",)


def test_every_module_is_in_a_layer():
    for path in library_files():
        assert layer_of(module_name(path)) is not None, path


def test_imports_point_down_the_layers():
    back = []
    for path, imports in library_imports().items():
        own = layer_of(module_name(path))
        for line, target in imports:
            theirs = layer_of(target)
            if theirs is not None and theirs > own:
                back.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
    assert back == []


def test_library_code_never_imports_a_command_module():
    bad = []
    for path, imports in library_imports().items():
        if re.search(r"(^|_)commands$", path.stem) or module_name(path) in ("slamfd.cli", "slamfd.__main__"):
            continue
        for line, target in imports:
            last = target.rpartition(".")[2]
            if re.search(r"(^|_)commands$", last) or target == "slamfd.cli":
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
    assert bad == []


def test_the_core_imports_no_other_package():
    core = ROOT / "slamfd" / "core"
    for path, imports in library_imports().items():
        if not path.is_relative_to(core):
            continue
        for line, target in imports:
            top = target.split(".")[0]
            assert top not in PACKAGES or target.startswith("slamfd.core"), f"{path}:{line} {target}"


@pytest.mark.parametrize(
    "source, module, found",
    [
        ("from . import match\n", "slam/gicp.py", "slam.match"),
        ("from ..descriptors import X\n", "detector/learn/data.py", "detector.descriptors"),
        ("def f():\n    import detector.rules\n", "simulator/render.py", "detector.rules"),
    ],
)
def test_imports_of_resolves_relative_and_nested_imports(tmp_path, monkeypatch, source, module, found):
    path = tmp_path / module
    path.parent.mkdir(parents=True)
    path.write_text(source)
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    assert found in [t for _, t in imports_of(path)]
