"""The design report of an output folder: ``tiltgain report``, ``sweep --report``,
``compare --report`` and ``study --report``.

:func:`folder_page` reads what ``sweep`` or ``compare`` wrote into a folder
(or ``study``; :func:`tiltgain.io.inputs.output_folder.read_output_folder`) and builds its
page
(:mod:`tiltgain.io.reports.design_report`); :func:`write_report` renders it as report.html
(self-contained) and report.md (for ``$GITHUB_STEP_SUMMARY``). ``sweep --report`` and
``compare --report`` call :func:`report_files` on their staging folder, so the report is
published with the rest of the folder, made from the very files published with it. Nothing
here computes a result.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from ..io.inputs.output_folder import read_output_folder
from ..io.reports.compare_report import compare_page
from ..io.reports.design_report import REPORT_NAMES, report_texts, study_page, sweep_page
from ..io.reports.page import Page, page_html, page_markdown

__all__ = ["ReportRun", "folder_page", "report_files", "write_report"]


@dataclass(frozen=True)
class ReportRun:
    """What :func:`write_report` did: the page and the files written (None: not asked)."""

    page: Page
    html: Path | None
    markdown: Path | None
    kind: str


def _page(folder: Path, texts: Mapping[str, str] | None) -> tuple[Page, str]:
    read = read_output_folder(folder, texts)
    docs = read.documents
    try:
        if read.kind == "sweep":
            page = sweep_page(docs["schedule.json"], docs.get("schedule.meta.json"),
                              read.images, docs.get("robust.json"), read.files)
        elif read.kind == "compare":
            page = compare_page(docs["compare.json"], read.images, read.files)
        else:
            page = study_page(docs["study.json"], read.images, read.files)
    except (KeyError, IndexError, TypeError, AttributeError, ValueError) as exc:
        # The documents are tiltgain's ("tool": "tiltgain") but not as it writes them: a
        # field missing or of the wrong type (a hand-edited or damaged file).
        names = " or ".join(str(folder / n) for n in read.files if n.endswith(".json"))
        raise ConfigError(names or str(folder), "",
                          "is not as tiltgain writes it (hand-edited or damaged?): "
                          f"{_what(exc)}") from exc
    return page, read.kind


def _what(exc: Exception) -> str:
    if isinstance(exc, KeyError):
        return f"no field {exc.args[0]!r}" if exc.args else "a field is missing"
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def folder_page(folder: str | Path, texts: Mapping[str, str] | None = None) -> Page:
    """The report page of a ``sweep`` or ``compare`` output folder.

    Parameters
    ----------
    folder : str or Path
    texts : mapping, optional
        Documents not in the folder, by name (:func:`read_output_folder`).

    Raises
    ------
    ConfigError
        Not such a folder, or a document that is not tiltgain's.
    """
    return _page(Path(folder), texts)[0]


def report_files(folder: Path, texts: Mapping[str, str] | None = None
                 ) -> list[tuple[str, str]]:
    """``[(report.html, text), (report.md, text)]`` of ``folder`` (a staging folder)."""
    return report_texts(folder_page(folder, texts))


def write_report(folder: str | Path, html: str | Path | None = None,
                 markdown: str | Path | None = None) -> ReportRun:
    """Write the report of an output folder.

    Parameters
    ----------
    folder : str or Path
        The output folder of ``sweep`` or ``compare``.
    html, markdown : str or Path, optional
        Where to write report.html and report.md; by default both into ``folder``. Each
        file is replaced atomically (the folder's other files are left alone); an existing
        file is replaced only if it is an earlier report
        (:func:`~tiltgain.io.staging.check_report_target`).

    Raises
    ------
    ConfigError, OutputError
    """
    from ..io.staging import check_report_target, replace_file

    folder = Path(folder)
    html_path = Path(html) if html is not None else folder / REPORT_NAMES["html"]
    md_path = Path(markdown) if markdown is not None else folder / REPORT_NAMES["md"]
    check_report_target(html_path, "--html")
    check_report_target(md_path, "--markdown")
    if os.path.realpath(html_path) == os.path.realpath(md_path):
        raise ConfigError("--html and --markdown", "", f"name the same file, {html_path}")
    page, kind = _page(folder, None)
    replace_file(html_path, page_html(page))
    replace_file(md_path, page_markdown(page))
    return ReportRun(page, html_path, md_path, kind)
