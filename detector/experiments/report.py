"""A report as markdown and as one self-contained HTML page, built from the same blocks.

A :class:`Report` is a title and a list of :class:`Section`; a section holds paragraphs (``str``),
:class:`Table` and :class:`Figure` blocks. :meth:`Report.write` writes the two twins:

- ``<stem>.md``: tables as markdown, figures as image links relative to the report's folder;
- ``<stem>.html``: one page that needs nothing else. Every figure is inlined as a base64 ``data:`` URI,
  tables are HTML tables, the style is an inline ``<style>`` block; no script, no external stylesheet,
  font or image. Links to other files of the folder (a CSV) stay relative links.

Paragraph text takes a small markup, rendered in both: ```code```, ``**bold**`` and ``[text](target)``.
Numbers in tables are formatted once (:func:`cell`), so the markdown and the HTML show the same digits.
"""

from __future__ import annotations

import base64
import html
import math
import mimetypes
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif;
       max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .15em; margin-top: 2em; }
h3 { margin-top: 1.5em; }
code { background: #f2f2f2; padding: 0 .25em; border-radius: 3px; font-size: 92%; }
table { border-collapse: collapse; margin: .6em 0 1.2em; font-size: 92%; }
th, td { border: 1px solid #ccc; padding: .25em .6em; }
th { background: #eef2f7; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tbody tr:nth-child(even) { background: #fafafa; }
figure { margin: 1em 0 1.6em; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; display: block; }
figcaption { font-size: 90%; color: #555; margin-top: .3em; }
.grid { display: flex; flex-wrap: wrap; gap: 1em; }
.grid figure { flex: 1 1 480px; max-width: 520px; margin: 0; }
.note { font-size: 90%; color: #555; }
"""


def cell(value, spec: str = ".2f") -> str:
    """A table cell as text: floats with ``spec`` (NaN as ``n/a``), anything else with ``str``."""
    if isinstance(value, float):
        return "n/a" if math.isnan(value) else format(value, spec)
    return str(value)


@dataclass(frozen=True)
class Table:
    """A table block.

    Attributes
    ----------
    title : heading above the table.
    header : column names.
    rows : rows of cells (numbers or text).
    formats : column index -> format spec of its floats (default ``.2f``).
    markdown : the markdown of this table when it differs from the plain rendering of ``header`` and
        ``rows`` (for example the paper's two-row layout of Table III); the HTML always renders the rows.
    files : names of files of the report folder that hold the same table (CSV, markdown), linked below it.
    note : a line of explanation under the title.
    """

    title: str
    header: list
    rows: list
    formats: dict = field(default_factory=dict)
    markdown: str | None = None
    files: tuple = ()
    note: str = ""

    def text(self, i: int, value) -> str:
        """Cell ``value`` of column ``i`` as text, in the column's format (default ``.2f``)."""
        return cell(value, self.formats.get(i, ".2f"))


@dataclass(frozen=True)
class Figure:
    """An image file (PNG) and its caption."""

    path: Path
    caption: str = ""


@dataclass(frozen=True)
class Grid:
    """Figures side by side (in HTML; one after the other in markdown)."""

    figures: tuple


@dataclass
class Section:
    """A heading and its blocks: ``str`` paragraphs, :class:`Table`, :class:`Figure` or :class:`Grid`."""

    title: str
    blocks: list = field(default_factory=list)


@dataclass
class Report:
    """A titled list of sections, rendered as markdown (:meth:`markdown`) or HTML (:meth:`html`)."""

    title: str
    sections: list = field(default_factory=list)

    def add(self, title: str, *blocks) -> Section:
        """Append a section titled ``title`` holding ``blocks``; return it."""
        section = Section(title, list(blocks))
        self.sections.append(section)
        return section

    def figures(self) -> list[Figure]:
        """Every figure of the report, in order."""
        out = []
        for s in self.sections:
            for b in s.blocks:
                if isinstance(b, Figure):
                    out.append(b)
                elif isinstance(b, Grid):
                    out.extend(b.figures)
        return out

    # ---------------------------------------------------------------------------------------- markdown

    def markdown(self, base=None) -> str:
        """The report as markdown; figure paths are relative to ``base`` (default: as given)."""
        lines = [f"# {self.title}", ""]
        for s in self.sections:
            lines += [f"## {s.title}", ""]
            for b in s.blocks:
                lines += _md_block(b, base)
        return "\n".join(lines).rstrip() + "\n"

    # -------------------------------------------------------------------------------------------- html

    def html(self) -> str:
        """The report as one self-contained HTML page (figures inlined as data URIs)."""
        parts = [
            "<!DOCTYPE html>",
            '<html lang="en">',
            "<head>",
            '<meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>{html.escape(self.title)}</title>",
            f"<style>{_STYLE}</style>",
            "</head>",
            "<body>",
            f"<h1>{html.escape(self.title)}</h1>",
        ]
        for s in self.sections:
            parts.append(f'<section id="{_anchor(s.title)}">')
            parts.append(f"<h2>{html.escape(s.title)}</h2>")
            for b in s.blocks:
                parts.append(_html_block(b))
            parts.append("</section>")
        parts += ["</body>", "</html>"]
        return "\n".join(parts) + "\n"

    def write(self, out, stem: str = "report") -> tuple[Path, Path]:
        """Write ``<stem>.md`` and ``<stem>.html`` into the folder ``out``; returns their paths."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        md_path, html_path = out / f"{stem}.md", out / f"{stem}.html"
        md_path.write_text(self.markdown(base=out), encoding="utf-8")
        html_path.write_text(self.html(), encoding="utf-8")
        return md_path, html_path


# ------------------------------------------------------------------------------------------- rendering


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "section"


def _relative(path: Path, base) -> str:
    if base is None:
        return Path(path).as_posix()
    return Path(os.path.relpath(Path(path).resolve(), Path(base).resolve())).as_posix()


_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*(.+?)\*\*")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")


def inline_html(text: str) -> str:
    """The small paragraph markup (```code```, ``**bold**``, ``[text](target)``) as escaped HTML."""
    out, pos = [], 0
    for m in _CODE.finditer(text):
        out.append(_rich(text[pos : m.start()]))
        out.append(f"<code>{html.escape(m.group(1))}</code>")
        pos = m.end()
    out.append(_rich(text[pos:]))
    return "".join(out)


def plain(text: str) -> str:
    """The paragraph markup removed: the text alone (for an image's ``alt``)."""
    return _LINK.sub(r"\1", _BOLD.sub(r"\1", _CODE.sub(r"\1", text)))


def _rich(text: str) -> str:
    s = html.escape(text, quote=False)
    s = _BOLD.sub(r"<strong>\1</strong>", s)
    return _LINK.sub(lambda m: f'<a href="{html.escape(m.group(2))}">{m.group(1)}</a>', s)


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown_of(table: Table) -> str:
    """The markdown of ``table``: its own ``markdown`` if set, else the header and the formatted rows."""
    if table.markdown is not None:
        return table.markdown
    lines = [
        "| " + " | ".join(_md_cell(str(h)) for h in table.header) + " |",
        "|" + "---|" * len(table.header),
    ]
    for r in table.rows:
        lines.append("| " + " | ".join(_md_cell(table.text(i, v)) for i, v in enumerate(r)) + " |")
    return "\n".join(lines)


def _md_block(b, base) -> list[str]:
    if isinstance(b, str):
        return [b, ""]
    if isinstance(b, Table):
        lines = [f"### {b.title}", ""]
        if b.note:
            lines += [b.note, ""]
        lines += [markdown_of(b), ""]
        if b.files:
            lines += ["Files: " + ", ".join(f"[{f}]({f})" for f in b.files), ""]
        return lines
    if isinstance(b, Figure):
        alt = re.sub(r"[\[\]]", "", plain(b.caption))
        link = f"![{_md_cell(alt)}]({_relative(b.path, base)})"
        return [link, "", f"*{b.caption}*", ""] if b.caption else [link, ""]
    if isinstance(b, Grid):
        return [line for f in b.figures for line in _md_block(f, base)]
    raise TypeError(f"not a report block: {type(b).__name__}")


def data_uri(path) -> str:
    """The file at ``path`` as a base64 ``data:`` URI (its media type from its suffix)."""
    path = Path(path)
    mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _html_table(t: Table) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in t.header)
    body = []
    for r in t.rows:
        cells = []
        for i, v in enumerate(r):
            cls = ' class="num"' if _is_number(v) else ""
            cells.append(f"<td{cls}>{html.escape(t.text(i, v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    parts = [f"<h3>{html.escape(t.title)}</h3>"]
    if t.note:
        parts.append(f'<p class="note">{inline_html(t.note)}</p>')
    parts.append(
        f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n" + "\n".join(body) + "\n</tbody>\n</table>"
    )
    if t.files:
        links = ", ".join(f'<a href="{html.escape(f)}">{html.escape(f)}</a>' for f in t.files)
        parts.append(f'<p class="note">Files: {links}</p>')
    return "\n".join(parts)


def _html_figure(f: Figure) -> str:
    alt = html.escape(plain(f.caption) or Path(f.path).name)
    cap = f"<figcaption>{inline_html(f.caption)}</figcaption>" if f.caption else ""
    return f'<figure><img src="{data_uri(f.path)}" alt="{alt}">{cap}</figure>'


def _html_block(b) -> str:
    if isinstance(b, str):
        return f"<p>{inline_html(b)}</p>"
    if isinstance(b, Table):
        return _html_table(b)
    if isinstance(b, Figure):
        return _html_figure(b)
    if isinstance(b, Grid):
        return '<div class="grid">' + "".join(_html_figure(f) for f in b.figures) + "</div>"
    raise TypeError(f"not a report block: {type(b).__name__}")
