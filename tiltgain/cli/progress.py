"""Progress of long work on standard error: shown on a terminal, silent otherwise.

The one progress display of the command line: ``sweep`` (designing, drawing; a robust design
per speed), ``sensitivity``, ``compare`` (each file), ``compare-models`` (each chirp),
``simulate`` (each run) and ``study`` (its chunks). Silent when standard error is not a
terminal, the environment variable ``CI`` is set (to anything but ``0``, ``false`` or ``no``)
or the command is given ``-q``, so logs and captured output stay clean.
A :class:`Progress` is the callback the workflows take
(:data:`tiltgain.workflows.progress.ProgressCallback`).
"""

from __future__ import annotations

import sys
from types import TracebackType

from ..switches import switched_on

__all__ = ["Progress", "progress_wanted"]


def progress_wanted() -> bool:
    """True when progress should be shown: stderr is a terminal and CI is not set."""
    if switched_on("CI"):
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


class Progress:
    """``[step/total] what`` on one line of stderr, rewritten in place; cleared at the end.

    Use it as a context manager and pass it as the workflow's ``progress`` callback.

    Parameters
    ----------
    enabled : bool, optional
        Show it; by default :func:`progress_wanted`.
    """

    def __init__(self, enabled: bool | None = None):
        self.enabled = progress_wanted() if enabled is None else enabled
        self._width = 0

    def __call__(self, step: int, total: int, what: str) -> None:
        """Show that step ``step`` of ``total`` is done or under way, and what it is."""
        if not self.enabled:
            return
        text = f"[{step}/{total}] {what}"
        sys.stderr.write("\r" + text.ljust(self._width))
        sys.stderr.flush()
        self._width = max(self._width, len(text))

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self.enabled and self._width:
            sys.stderr.write("\r" + " " * self._width + "\r")
            sys.stderr.flush()
