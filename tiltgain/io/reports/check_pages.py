"""The result of ``tiltgain check`` as a page (:mod:`.page`): :func:`check_page`, rendered as
Markdown for a pull request or ``$GITHUB_STEP_SUMMARY`` (:func:`check_markdown`) or as one
self-contained HTML page (:func:`check_html`); and what ``check --update --report`` writes
(:func:`update_markdown`). The text the terminal shows is :mod:`.check_report`'s.
"""

from __future__ import annotations

from collections.abc import Sequence

from ... import __version__
from ..formats.provenance import settings_text
from ..report_head import markdown_heading, report_title
from .check_report import (
    _UPDATE,
    FileCheck,
    _changed_values,
    _difference_lines,
    _mode_line,
    _stale_text,
    _status,
    _v,
    headline,
)
from .page import (
    Cell,
    Page,
    Section,
    Table,
    code,
    literal,
    markdown_cell,
    markdown_text,
    page_html,
    page_markdown,
)

__all__ = ["check_page", "check_markdown", "check_html", "update_markdown"]


def check_page(config: str, against: str, checks: Sequence[FileCheck],
               update: str | None = None) -> Page:
    """The check as a report page (:mod:`.page`): the verdict, what changed and the command
    that updates, what changed per speed, then per table its result, the settings it was
    written again with, and every difference."""
    bad = [c for c in checks if not c.ok]
    verdict = ("all tables agree" if not bad else f"{len(bad)} of {len(checks)} tables fail")
    first = headline(config, checks, update)
    summary = Section("summary", "Result", [
        f"tiltgain {__version__}; {literal(_mode_line(checks))}.",
        *(_code_command(line.strip()) for line in first)],
        tables=[Table("tables", (("file", "file"), ("result", "result")),
                      [[Cell(code(c.path), c.path), Cell(_status(c),
                                                          css="" if c.ok else "fail")]
                       for c in checks])])
    sections = [summary]
    changed = next((v for v in (_changed_values(c) for c in bad) if v), [])
    if changed:
        sections.append(Section("changed", "What changed, per speed", [
            "The values of the committed table and of the table written again, per speed "
            "and column."], tables=[Table(
                "changed", (("speed_kmh", "speed [km/h]"), ("column", "column"),
                            ("committed", "committed"), ("new", "new")),
                [[Cell(s, _maybe_number(s)), Cell(code(col), col),
                  Cell(a, _maybe_number(a)), Cell(b, _maybe_number(b))]
                 for s, col, a, b in changed],
                frozenset({"speed_kmh", "committed", "new"}))]))
    for i, c in enumerate(checks):
        if c.ok and not c.notes():
            continue
        paragraphs = []
        if c.settings is not None:
            paragraphs.append(f"Written again with {code(settings_text(c.settings))}.")
        if c.stale:
            paragraphs.append(f"Stale: {literal(_stale_text(c))}.")
        tables = []
        shown = _difference_lines(c) if not c.tolerance else []
        if shown:
            tables.append(Table(f"differences-{i}", (("where", "where"),
                                                     ("difference", "difference")),
                                [[Cell(code(w), w), Cell(literal(t))] for w, t in shown]))
        if c.drift is not None and c.drift.drifts:
            rows = []
            for d in c.drift.drifts:
                diff = "" if d.difference is None else f"{d.difference:.4g}"
                tol = "" if d.tolerance is None else f"{d.tolerance:.3g}"
                rows.append([Cell(d.row, _maybe_number(d.row)), Cell(code(d.column), d.column),
                             Cell(_v(d.committed), _maybe_number(d.committed)),
                             Cell(_v(d.new), _maybe_number(d.new)),
                             Cell(diff, d.difference), Cell(tol, d.tolerance)])
            tables.append(Table(f"drift-{i}", (
                ("speed_kmh", "speed [km/h]"), ("column", "column"),
                ("committed", "committed"), ("new", "new"), ("difference", "difference"),
                ("tolerance", "tolerance")), rows,
                frozenset({"speed_kmh", "committed", "new", "difference", "tolerance"})))
        items = [literal(x) for x in (*c.failures(), *c.notes())]
        sections.append(Section(f"table-{i}", f"{c.path}", paragraphs, items, tables))
    return Page(report_title(f"check: {code(config)} against {code(against)}"), verdict, not bad,
                sections)


def _code_command(line: str) -> str:
    """A headline line for the page: the update command as code."""
    if line.startswith(_UPDATE):
        return f"Update the committed tables with: {code(line[len(_UPDATE):])}"
    return literal(line)


def _maybe_number(x: object) -> float | None:
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return x
    try:
        return float(str(x))
    except ValueError:
        return None


def check_markdown(config: str, against: str, checks: Sequence[FileCheck],
                   update: str | None = None) -> str:
    """The check as Markdown (:func:`check_page`), for a pull request or a CI summary."""
    return page_markdown(check_page(config, against, checks, update))


def check_html(config: str, against: str, checks: Sequence[FileCheck],
               update: str | None = None) -> str:
    """The check as one self-contained HTML page (:func:`check_page`)."""
    return page_html(check_page(config, against, checks, update))


def update_markdown(config: str, against: str, updated: Sequence[str]) -> str:
    """What ``tiltgain check --update --report FILE`` writes: the files rewritten."""
    title = report_title(f"check --update: {code(config)} into {code(against)}")
    lines = [markdown_heading(markdown_text(title)), "",
             f"🔄 {len(updated)} files written again (tiltgain {__version__}); review "
             "`git diff` before committing them.", "", "| file |", "|---|"]
    lines += [f"| {markdown_cell(code(name))} |" for name in updated]
    return "\n".join(lines) + "\n"
