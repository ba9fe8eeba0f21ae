"""The Markdown of ``tiltgain tables`` (``--summary``, the GitHub Action's job summary): one
line per vehicle file, then each failing check's page (:func:`.check_pages.check_page`)."""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from dataclasses import dataclass

from ..report_head import markdown_heading, report_title
from .check_pages import check_page
from .check_report import FileCheck, headline
from .page import code, literal, markdown_cell, markdown_text, page_markdown

__all__ = ["VehicleResult", "tables_markdown"]


@dataclass(frozen=True)
class VehicleResult:
    """One vehicle file's check as the summary shows it."""

    vehicle: str
    tables: str
    checks: Sequence[FileCheck] = ()
    problem: str = ""
    updated: int = 0

    @property
    def ok(self) -> bool:
        return not self.problem and all(c.ok for c in self.checks)


def _update(r: VehicleResult) -> str:
    return shlex.join(["tiltgain", "check", r.vehicle, "--against", r.tables, "--update"])


def tables_markdown(results: Sequence[VehicleResult], update: bool, update_all: str) -> str:
    """The summary: a verdict, a table of the vehicle files, the command that updates them
    all, then the check of each failing file (what changed first)."""
    bad = [r for r in results if not r.ok]
    if update and bad:              # a tables folder whose vehicle file is gone
        verdict = (f"❌ {len(bad)} of {len(results)} vehicle files fail; the tables of the "
                   "others are updated")
    elif update:
        verdict = f"✅ updated the tables of {len(results)} vehicle files"
    elif not results:
        verdict = "✅ no vehicle file to check"
    elif not bad:
        verdict = f"✅ the tables of {len(results)} vehicle files agree"
    else:
        verdict = f"❌ {len(bad)} of {len(results)} vehicle files fail"
    lines = [markdown_heading(report_title("tables")), "", verdict, ""]
    if results:
        lines += ["| vehicle file | tables | result |", "|---|---|---|"]
        for r in results:
            if r.problem:
                what = f"❌ {r.problem}"
            elif update:
                what = f"updated {r.updated} files"
            elif r.ok:
                what = "✅ ok"
            else:
                first = headline(r.vehicle, r.checks, _update(r))
                what = "❌ " + (first[0].split(": ", 1)[1] if first else "fails")
            lines.append(f"| {markdown_cell(code(r.vehicle))} | {markdown_cell(code(r.tables))} "
                         f"| {markdown_cell(literal(what))} |")
        lines.append("")
    if bad and not update:
        lines += [f"Update them all with {markdown_text(code(update_all))}, or one with "
                  "`tiltgain check VEHICLE --against TABLES/NAME --update`; review and commit "
                  "the tables.", ""]
        for r in bad:
            if r.checks:
                lines.append(page_markdown(check_page(r.vehicle, r.tables, r.checks,
                                                      _update(r)), level=4))
    return "\n".join(lines).rstrip("\n") + "\n\n"
