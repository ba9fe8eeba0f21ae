"""How a report tiltgain wrote begins, and how an existing file is recognised as one.

A report (``report --html``/``--markdown``, ``check --report``, ``sweep --report``, ...)
replaces only an earlier report (:func:`tiltgain.io.staging.check_report_target`). What
marks one is defined here once, and both sides use it: the writers
(:mod:`tiltgain.io.reports`) build every report's title with :func:`report_title`, its
Markdown first line with :func:`markdown_heading` and its HTML head with
:data:`HTML_START` and :func:`html_title`; the recogniser :func:`is_report` looks for exactly
what they build. A change of the first line is a change here, so it cannot break the
recognition of the reports written after it.

This module sits beside io's sub-packages, not in one, because both ``reports`` (which
writes) and ``staging`` (which knows no format and may not import ``reports``) use it. It
reads no file.
"""

from __future__ import annotations

__all__ = ["TITLE_START", "MARKDOWN_LEVEL", "HTML_START", "HEAD_BYTES", "report_title",
           "is_report_title", "markdown_heading", "html_title", "is_report"]

TITLE_START = "tiltgain "
"""How every report's title begins (``tiltgain sweep: CLEVER``)."""
MARKDOWN_LEVEL = 3
"""The heading level of a Markdown report's first line (``### tiltgain ...``): a report is
often put into a page that has its own ``#`` and ``##`` (``$GITHUB_STEP_SUMMARY``)."""
HTML_START = "<!DOCTYPE html>"
"""The first line of an HTML report."""
HEAD_BYTES = 2048
"""Bytes of an existing file :func:`is_report` reads (an HTML report's ``<title>`` comes
within its first 400)."""
_TITLE_TAG = "<title>"


def report_title(subject: str) -> str:
    """A report's title: ``tiltgain <subject>`` (``report_title("sweep: CLEVER")``)."""
    return TITLE_START + subject


def is_report_title(title: str) -> bool:
    """Whether ``title`` is a report's title (starts with :data:`TITLE_START`)."""
    return title.startswith(TITLE_START)


def markdown_heading(title: str, level: int = MARKDOWN_LEVEL) -> str:
    """A Markdown heading line, ``### <title>`` at the report level (no newline)."""
    return "#" * level + " " + title


def html_title(title_html: str) -> str:
    """The ``<title>`` element of an HTML report, of a title already escaped for HTML."""
    return f"{_TITLE_TAG}{title_html}</title>"


def is_report(head: bytes) -> bool:
    """Whether a file that begins with ``head`` (its first :data:`HEAD_BYTES` bytes) is a
    report tiltgain wrote: Markdown whose first line is a report-level heading of a title
    that starts with :data:`TITLE_START`, or an HTML page that starts with
    :data:`HTML_START` and whose ``<title>`` starts so."""
    if head.startswith(markdown_heading(TITLE_START).encode("utf-8")):
        return True
    return (head.startswith(HTML_START.encode("utf-8"))
            and (_TITLE_TAG + TITLE_START).encode("utf-8") in head[:HEAD_BYTES])
