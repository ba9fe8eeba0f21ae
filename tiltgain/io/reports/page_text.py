"""The text of a report page (:mod:`.page`): plain text with code spans, as CommonMark
writes them, and how it becomes Markdown.

A page's text is plain text in which a run of backticks opens a code span that the next run
of the same length closes (:func:`spans`). A builder puts a name in as code with
:func:`code` (fenced by more backticks than the name holds) or as text with :func:`literal`
(its own backticks made code spans, so that none pairs with another); either shows the name
exactly, in HTML (:func:`.page.page_html`) and in Markdown (:func:`markdown_text`,
:func:`markdown_cell`: the text's Markdown-significant characters escaped).
"""

from __future__ import annotations

import re

__all__ = ["code", "literal", "spans", "plain_text", "markdown_text", "markdown_cell",
           "markdown_heading_text"]


def code(text: str) -> str:
    """``text`` as a code span of a page's text (shown as typed, in code type): fenced by one
    backtick more than its longest run of backticks, with a space inside each fence where it
    starts or ends with a backtick or with a space (CommonMark's rule, so that the fence and
    the text cannot run together); ``""`` for no text."""
    if not text:
        return ""
    runs = [len(r) for r in _BACKTICKS.findall(text)]
    fence = "`" * (max(runs, default=0) + 1)
    pad = " " if (text[0] == "`" or text[-1] == "`"
                  or (text[0] == " " and text[-1] == " " and text.strip(" "))) else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def literal(text: str) -> str:
    """``text`` as a page's text that shows exactly it: every run of backticks in it made a
    code span of its own (:func:`code`), so that none opens a code span with another."""
    return _BACKTICKS.sub(lambda m: code(m.group(0)), text)


_BACKTICKS = re.compile("`+")


def spans(text: str) -> list[tuple[bool, str]]:
    """A page's text as ``(is_code, text)`` pieces, by CommonMark's rule for code spans: a
    run of backticks opens one that the next run of the same length closes (line ends become
    spaces, and one space is stripped from each end where both have one and it is not all
    spaces); a run that nothing closes is text."""
    out: list[tuple[bool, str]] = []
    plain, pos = [], 0
    while True:
        m = _BACKTICKS.search(text, pos)
        if m is None:
            plain.append(text[pos:])
            break
        close = next((c for c in _BACKTICKS.finditer(text, m.end())
                      if len(c.group(0)) == len(m.group(0))), None)
        if close is None:
            plain.append(text[pos:m.end()])
            pos = m.end()
            continue
        plain.append(text[pos:m.start()])
        if "".join(plain):
            out.append((False, "".join(plain)))
        plain = []
        inner = text[m.end():close.start()].replace("\r\n", " ").replace("\n", " ")
        if len(inner) > 1 and inner[0] == " " and inner[-1] == " " and inner.strip(" "):
            inner = inner[1:-1]
        out.append((True, inner))
        pos = close.end()
    if "".join(plain):
        out.append((False, "".join(plain)))
    return out


def plain_text(text: str) -> str:
    """What a page's text shows, without its code spans' fences (the HTML ``<title>``)."""
    return "".join(piece for _, piece in spans(text))


_MD_ALWAYS = re.compile(r"([\\`*~$])")
"""Characters escaped wherever they are in Markdown text: the backslash, a backtick that opens
no code span, emphasis ``*``, GitHub's strike-through ``~`` and math ``$``."""
_MD_LINK = re.compile(r"\](?=[(\[])")
"""The ``]`` of a link or an image (``[a](b)``, ``[a][b]``): escaped, it closes none (a
``[a]`` alone is a link only to a definition, and none can start a line: :data:`_MD_BLOCK`)."""
_MD_ENTITY = re.compile(r"&(?=[A-Za-z0-9#])")
_MD_UNDERSCORE = re.compile(r"(?<![^\W_])_|_(?![^\W_])")
"""An ``_`` that is not between two letters or digits (only such a one can open or close
emphasis)."""
_MD_BLOCK = re.compile(r"^([#>+=\[-]|\d+(?=[.)]))")
"""What makes a line a heading, a quote, a list item, a rule, a link definition or a task
list's box where it starts it."""


def _md_text(text: str) -> str:
    """Plain text for Markdown, shown exactly as it is: Markdown's significant characters
    backslash-escaped, ``<`` as ``&lt;`` (no HTML tag or comment opens), ``&`` of what could
    read as an entity as ``\\&``."""
    text = _MD_ALWAYS.sub(r"\\\1", text)
    text = _MD_LINK.sub(r"\\]", text)
    text = _MD_UNDERSCORE.sub(r"\\_", text)
    text = _MD_ENTITY.sub(r"\\&", text)
    return text.replace("<", "&lt;")


def _md(text: str, block: bool = False) -> str:
    """A page's text for Markdown, inert and on one line: its code spans fenced as
    :func:`code` does, the rest escaped (:func:`_md_text`). ``block``: the text starts a
    line (a paragraph, a list item), so a leading ``#``, ``>``, ``-``, ``+``, ``=`` or
    ``1.`` is escaped too."""
    text = " ".join(text.splitlines()) if "\n" in text or "\r" in text else text
    out = "".join(code(p) if is_code else _md_text(p) for is_code, p in spans(text))
    if block:
        out = _MD_BLOCK.sub(lambda m: m.group(0) + "\\" if m.group(0)[0].isdigit()
                            else "\\" + m.group(0), out, count=1)
    return out


def _md_heading(text: str) -> str:
    """Plain text (a section's title) as a heading's content: no closing ``#`` sequence."""
    out = _md(literal(text))
    return out[:-1] + "\\#" if out.endswith("#") else out


def _md_cell(text: str) -> str:
    """A page's text as a table cell (``|`` escaped, also inside code spans: GFM splits the
    row first)."""
    return _md(text).replace("|", "\\|")


def markdown_text(text: str, block: bool = False) -> str:
    """A page's text (its code spans and plain text) as inert Markdown on one line;
    ``block``: the text starts a line (a paragraph, a list item)."""
    return _md(text, block)


def markdown_heading_text(text: str) -> str:
    """Plain text (a section's title) as a Markdown heading's content."""
    return _md_heading(text)


def markdown_cell(text: str) -> str:
    """A page's text as the content of a Markdown table's cell."""
    return _md_cell(text)
