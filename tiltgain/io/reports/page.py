"""A report as a document, and its two renderings: one self-contained HTML page and Markdown.

The builders of :mod:`.design_report` turn what a command wrote (schedule.json, compare.json,
the PNGs) into a :class:`Page`: sections of paragraphs, lists, tables and images (no HTML id
twice: a table has its id, a section ``section-`` and its id, :func:`html_ids`). Two
renderers draw any page:

* :func:`page_html`: one HTML file that needs nothing else. The plots are inline (``data:``
  URIs of the PNG bytes), the style and the table-sorting script are inline, and a
  Content-Security-Policy forbids every fetch (no network, no CDN). Every table cell that
  holds a number carries it exactly in ``data-value`` (the number as the JSON holds it), which
  the sorting script uses and a test can compare with the JSON;
* :func:`page_markdown`: the same page without the images, in GitHub-flavoured Markdown, for a
  pull request or ``$GITHUB_STEP_SUMMARY``.

Nothing here computes a result: the cells are given.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass, field

from ..report_head import (
    HTML_START,
    MARKDOWN_LEVEL,
    html_title,
    is_report_title,
    markdown_heading,
)
from .page_text import (
    code,
    literal,
    markdown_cell,
    markdown_heading_text,
    markdown_text,
    plain_text,
    spans,
)

__all__ = ["Cell", "Table", "Image", "Section", "Page", "page_html", "page_markdown",
           "SORT_SCRIPT", "SECTION_ID_START", "section_html_id", "html_ids", "code",
           "literal", "spans", "plain_text", "markdown_text", "markdown_cell"]


def _need_text(text: object, what: str) -> None:
    if not isinstance(text, str):
        raise TypeError(f"{what} is {type(text).__name__}, not text")


@dataclass(frozen=True)
class Cell:
    """One table cell.

    Attributes
    ----------
    text : str
        What is shown.
    value : float, int or str, optional
        The datum behind it, as the JSON holds it (``data-value``); None for text.
    css : str
        A class of the cell (``status-held``, ``bad``).
    """

    text: str
    value: float | int | str | None = None
    css: str = ""

    def __post_init__(self) -> None:
        # A page is built from documents read back from a folder: a field of the wrong
        # type (a hand-edited schedule.json) is refused here, not when the page is drawn.
        _need_text(self.text, "a cell")
        _need_text(self.css, "a cell's class")
        if self.value is not None and not isinstance(self.value, (float, int, str)):
            raise TypeError(f"a cell's value is {type(self.value).__name__}, not a number "
                            "or text")


@dataclass(frozen=True)
class Table:
    """A table: ``columns`` are ``(key, heading)``; each row is one Cell per column.

    ``key`` names the JSON field of the column (``data-key`` in the HTML). ``numeric`` columns
    are right-aligned and sorted as numbers. ``row_css`` gives each row a class (its status).
    """

    id: str
    columns: Sequence[tuple[str, str]]
    rows: Sequence[Sequence[Cell]]
    numeric: frozenset[str] = frozenset()
    caption: str = ""
    row_css: Sequence[str] = ()


@dataclass(frozen=True)
class Image:
    """A PNG shown inline: its file name, bytes and caption."""

    name: str
    png: bytes
    caption: str = ""


@dataclass(frozen=True)
class Section:
    """A titled part of a page: paragraphs, an optional list, tables and images, in that
    order."""

    id: str
    title: str
    paragraphs: Sequence[str] = ()
    items: Sequence[str] = ()
    tables: Sequence[Table] = ()
    images: Sequence[Image] = ()
    markdown: bool = True
    """False: left out of the Markdown summary (the HTML has it)."""

    def __post_init__(self) -> None:
        _need_text(self.title, "a section's title")
        for p in (*self.paragraphs, *self.items):
            _need_text(p, "a paragraph or list item")


@dataclass(frozen=True)
class Page:
    """A report: a title, a one-line verdict (``ok`` says whether it is good news) and
    sections.

    The title starts with ``tiltgain `` (build it with
    :func:`tiltgain.io.report_head.report_title`): it is what marks the written page as a
    report that a later one may replace."""

    title: str
    verdict: str
    ok: bool
    sections: Sequence[Section] = field(default_factory=tuple)
    footer: str = ""

    def __post_init__(self) -> None:
        _need_text(self.title, "a page's title")
        if not is_report_title(self.title):
            raise ValueError("a report's title is built with report_title(), got "
                             f"{self.title[:40]!r}")   # a programming error, not an input's
        ids = html_ids(self)
        repeated = sorted({i for i in ids if ids.count(i) > 1})
        if repeated:                                   # a programming error too
            raise ValueError(f"a page's HTML ids must differ, repeated: {repeated}")


SECTION_ID_START = "section-"
"""How the HTML id of a section begins (``section-schedule``): the id of its table
(``schedule``, the data's name) stays the table's, and no id of a page is given twice."""


def section_html_id(section: Section) -> str:
    """The HTML id of a section (the target of the page's contents links)."""
    return SECTION_ID_START + section.id


def html_ids(page: Page) -> list[str]:
    """Every id of the page's HTML, in order: the verdict's, then per section its own
    (:func:`section_html_id`) and its tables'."""
    out = ["verdict"]
    for s in page.sections:
        out.append(section_html_id(s))
        out += [t.id for t in s.tables]
    return out


SORT_SCRIPT = """\
document.querySelectorAll("table.sortable").forEach(function (table) {
  table.querySelectorAll("thead th").forEach(function (th, col) {
    th.tabIndex = 0;
    function sort() {
      var body = table.tBodies[0];
      var up = th.getAttribute("aria-sort") !== "ascending";
      var numeric = th.classList.contains("num");
      table.querySelectorAll("thead th").forEach(function (o) { o.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", up ? "ascending" : "descending");
      var rows = Array.prototype.slice.call(body.rows);
      rows.sort(function (a, b) {
        var x = a.cells[col], y = b.cells[col];
        var u = x.hasAttribute("data-value") ? x.getAttribute("data-value") : x.textContent;
        var v = y.hasAttribute("data-value") ? y.getAttribute("data-value") : y.textContent;
        var c;
        if (numeric) {
          var p = parseFloat(u), q = parseFloat(v);
          c = (isNaN(p) ? Infinity : p) - (isNaN(q) ? Infinity : q);
          if (isNaN(c)) { c = 0; }
        } else {
          c = u < v ? -1 : (u > v ? 1 : 0);
        }
        return up ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    }
    th.addEventListener("click", sort);
    th.addEventListener("keydown", function (e) {
      if (e.key === "Enter" || e.key === " ") { e.preventDefault(); sort(); }
    });
  });
});
"""
"""The page's only script: click (or Enter on) a column heading to sort its table by it,
numerically for number columns (by ``data-value``), again to reverse."""

_STYLE = """\
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;
max-width:76rem;padding:1rem 2rem;color:#1b1b1b;line-height:1.4}
h1{font-size:1.5rem;margin-bottom:.2rem}h2{font-size:1.2rem;margin-top:2rem;
border-bottom:1px solid #ccc}
.verdict{font-weight:600;padding:.4rem .7rem;border-radius:4px;display:inline-block}
.verdict.ok{background:#e5f5e5}.verdict.bad{background:#fbe3e3}
table{border-collapse:collapse;margin:.6rem 0;font-size:.9rem}
caption{text-align:left;font-style:italic;padding:.2rem 0}
th,td{border:1px solid #ccc;padding:.2rem .5rem;vertical-align:top}
th{background:#f2f2f2;cursor:pointer;user-select:none;white-space:nowrap}
th[aria-sort=ascending]::after{content:" \\25B2"}th[aria-sort=descending]::after{content:" \\25BC"}
td.num,th.num{text-align:right;font-variant-numeric:tabular-nums}
tr.status-held td,tr.status-least-rise td,td.bad{background:#fff4d6}
tr.status-infeasible td,td.fail{background:#fbe3e3}
code{font-size:.85em;word-break:break-all}
figure{display:inline-block;margin:.5rem 1rem .5rem 0;vertical-align:top}
figure img{max-width:100%;width:36rem;border:1px solid #ddd}
figcaption{font-size:.85rem;color:#444}
footer{margin-top:2rem;font-size:.8rem;color:#555}
"""

_CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; "
        "script-src 'unsafe-inline'")


def _e(text: str) -> str:
    return html.escape(text, quote=True)


def _inline_code(text: str) -> str:
    """A page's text as HTML: its code spans as <code>, the rest escaped."""
    return "".join(f"<code>{_e(p)}</code>" if is_code else _e(p) for is_code, p in spans(text))


def _table_html(t: Table) -> list[str]:
    out = [f'<table class="sortable" id="{_e(t.id)}">']
    if t.caption:
        out.append(f"<caption>{_inline_code(t.caption)}</caption>")
    heads = []
    for key, heading in t.columns:
        css = ' class="num"' if key in t.numeric else ""
        heads.append(f'<th scope="col" data-key="{_e(key)}"{css}>{_e(heading)}</th>')
    out.append("<thead><tr>" + "".join(heads) + "</tr></thead>")
    out.append("<tbody>")
    for i, row in enumerate(t.rows):
        css = f' class="{_e(t.row_css[i])}"' if i < len(t.row_css) and t.row_css[i] else ""
        cells = []
        for (key, _), cell in zip(t.columns, row, strict=True):
            classes = " ".join(c for c in ("num" if key in t.numeric else "", cell.css) if c)
            attrs = f' class="{classes}"' if classes else ""
            if cell.value is not None:
                attrs += f' data-value="{_e(_datum(cell.value))}"'
            cells.append(f"<td{attrs}>{_inline_code(cell.text)}</td>")
        out.append(f"<tr{css}>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return out


def _datum(value: float | int | str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def page_html(page: Page) -> str:
    """The page as one self-contained HTML document (UTF-8, no external resource)."""
    out = [HTML_START, '<html lang="en">', "<head>", '<meta charset="utf-8">',
           f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           html_title(_e(plain_text(page.title))), f"<style>\n{_STYLE}</style>", "</head>",
           "<body>", f"<h1>{_inline_code(page.title)}</h1>",
           f'<p class="verdict {"ok" if page.ok else "bad"}" id="verdict">'
           f"{_inline_code(page.verdict)}</p>"]
    if len(page.sections) > 1:
        out.append("<nav><ul>" + "".join(f'<li><a href="#{_e(section_html_id(s))}">'
                                         f"{_e(s.title)}</a></li>"
                                         for s in page.sections) + "</ul></nav>")
    for s in page.sections:
        out.append(f'<section id="{_e(section_html_id(s))}">')
        out.append(f"<h2>{_e(s.title)}</h2>")
        out += [f"<p>{_inline_code(p)}</p>" for p in s.paragraphs]
        if s.items:
            out.append("<ul>" + "".join(f"<li>{_inline_code(i)}</li>" for i in s.items)
                       + "</ul>")
        for t in s.tables:
            out += _table_html(t)
        for img in s.images:
            data = base64.b64encode(img.png).decode("ascii")
            caption = img.caption or img.name
            out.append(f'<figure><img src="data:image/png;base64,{data}" '
                       f'alt="{_e(caption)}" data-name="{_e(img.name)}">'
                       f"<figcaption>{_inline_code(caption)}</figcaption></figure>")
        out.append("</section>")
    if page.footer:
        out.append(f"<footer>{_inline_code(page.footer)}</footer>")
    out += [f"<script>\n{SORT_SCRIPT}</script>", "</body>", "</html>"]
    return "\n".join(out) + "\n"


def page_markdown(page: Page, level: int = MARKDOWN_LEVEL) -> str:
    """The page as GitHub-flavoured Markdown, without its images (headings from ``level``)."""
    h = "#" * level
    title = markdown_text(page.title)
    out = [markdown_heading(title[:-1] + "\\#" if title.endswith("#") else title, level), "",
           f"{'✅' if page.ok else '❌'} {markdown_text(page.verdict)}", ""]
    for s in page.sections:
        if not s.markdown:
            continue
        out += [f"{h}# {markdown_heading_text(s.title)}", ""]
        for p in s.paragraphs:
            out += [markdown_text(p, block=True), ""]
        if s.items:
            out += [f"- {markdown_text(i, block=True)}" for i in s.items] + [""]
        for t in s.tables:
            if t.caption:
                out += [f"*{markdown_text(t.caption)}*", ""]
            out.append("| " + " | ".join(markdown_cell(literal(hd)) for _, hd in t.columns) + " |")
            out.append("|" + "".join("---:|" if k in t.numeric else "---|"
                                     for k, _ in t.columns))
            for row in t.rows:
                out.append("| " + " | ".join(markdown_cell(c.text) for c in row) + " |")
            out.append("")
        if s.images:
            out += ["Plots (in the HTML report): " + ", ".join(code(i.name) for i in s.images),
                    ""]
    if page.footer:
        out += [markdown_text(page.footer), ""]
    return "\n".join(out).rstrip("\n") + "\n"
