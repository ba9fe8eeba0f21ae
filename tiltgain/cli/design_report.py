"""``tiltgain report``: one page for a reviewer, from an output folder of ``sweep``,
``compare`` or ``study``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .options import PATH, QuietOpt

HELP = ("Write the design report of an output folder of `tiltgain sweep`, `tiltgain compare` "
        "or `tiltgain study`: report.html, one self-contained page (plots inline, tables "
        "sortable, nothing fetched from the network), and report.md, its Markdown without the"
        " plots (for a pull request or $GITHUB_STEP_SUMMARY).\n\n"
        "For a sweep: the schedule with the status of every row, the check between "
        "breakpoints and its failing stretches, the feasibility boundary V*, the load "
        "transfer of DTC against SDTC, the Bode plots, the vehicle's parameters and the "
        "provenance (tool version, digests, settings). For a comparison: the files with the "
        "sweep settings of each, the parameters that differ and per speed the gain, load "
        "transfer and ay rise of every file. For a study: per speed the share of vehicles "
        "that meet the criterion and the spread of Kδθ. The report is read from the folder's "
        "files (schedule.json, compare.json, study.json, the PNGs); nothing is computed "
        "again. `sweep --report`, `compare --report` and `study --report` write the same two "
        "files into their output folder; `check --report FILE.html` gives the check's page.\n\n"
        "Exit codes: 0 written; 2 not such a folder, or a file that is not tiltgain's.")

FolderArg = Annotated[Path, typer.Argument(
    metavar="DIR", help="An output folder of `tiltgain sweep` (with schedule.json), "
                        "`tiltgain compare` (compare.json) or `tiltgain study` (study.json).",
    show_default=False, click_type=PATH)]
HtmlOpt = Annotated[Optional[Path], typer.Option(
    "--html", metavar="FILE", help="Where to write the HTML page [default: DIR/report.html].",
    show_default=False, click_type=PATH)]
MarkdownOpt = Annotated[Optional[Path], typer.Option(
    "--markdown", metavar="FILE", help="Where to write the Markdown summary, or - for "
                                       "standard output [default: DIR/report.md].",
    show_default=False, click_type=PATH)]


def command(folder: FolderArg, html: HtmlOpt = None, markdown: MarkdownOpt = None,
            quiet: QuietOpt = False) -> None:
    """Write report.html and report.md of an output folder."""
    from ..io.reports.page import page_html, page_markdown
    from ..workflows.report import folder_page, write_report

    if markdown is not None and str(markdown) == "-":
        from ..io.staging import check_report_target, replace_file

        target = check_report_target(html if html is not None else folder / "report.html",
                                     "--html")
        page = folder_page(folder)
        replace_file(target, page_html(page))
        typer.echo(page_markdown(page), nl=False)
        if not quiet:
            typer.echo(f"wrote {target}", err=True)
        return
    run = write_report(folder, html, markdown)
    if not quiet:
        typer.echo(f"wrote {run.html} and {run.markdown} ({run.kind} report)")
