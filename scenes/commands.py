"""``slamfd scenes``: list the scene families and circuits, with their parameters."""

from __future__ import annotations

from slamfd.core.errors import SceneError


def register(subparsers) -> None:
    """Add the ``scenes`` subcommand to the ``slamfd`` parser."""
    p = subparsers.add_parser(
        "scenes",
        help="list the scene families and circuits, with their parameters",
        description="List every scene family and circuit with its description, Figure 1 label and "
        "parameters (default, or the range it is drawn from). Give a NAME for one entry with a line "
        "per parameter.",
    )
    p.add_argument("name", nargs="?", help="show only this family or circuit, one line per parameter")
    p.set_defaults(func=_run)


def format_listing(entries: list[dict], detailed: bool = False, width: int = 110) -> str:
    """Text of :func:`scenes.registry.list_scenes` entries, families first, then circuits."""
    lines = []
    for title, circuit in (("Scene families", False), ("Circuits", True)):
        group = [e for e in entries if e["circuit"] == circuit]
        if not group:
            continue
        lines.append(f"{title}:")
        for e in group:
            lines.append(f"  {e['name']:<22} {e['description']}")
            lines.append(f"  {'':<22} label: {e['label']}")
            if detailed:
                for _, text, help_ in e["params"]:
                    lines.append(f"      {text:<34} {help_}")
            else:
                lines += _wrap([text for _, text, _ in e["params"]], " " * 25 + "params: ", width)
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def _wrap(items: list[str], lead: str, width: int) -> list[str]:
    """``items`` joined by ", " after ``lead``, wrapped between items (never inside one)."""
    lines, cur = [], lead
    for k, item in enumerate(items):
        piece = item + ("," if k < len(items) - 1 else "")
        if len(cur) + len(piece) + 1 > width and cur.strip() and cur != lead:
            lines.append(cur.rstrip())
            cur = " " * len(lead)
        cur += piece + " "
    lines.append(cur.rstrip())
    return lines


def _run(args) -> int:
    from .registry import FAMILIES, list_scenes

    entries = list_scenes()
    if args.name:
        if args.name not in FAMILIES:
            raise SceneError(f"unknown scene family {args.name!r}; valid families: {', '.join(FAMILIES)}")
        entries = [e for e in entries if e["name"] == args.name]
    print(format_listing(entries, detailed=bool(args.name)), end="")
    return 0
