"""Progress of long work on standard error: shown on a terminal, silent otherwise.

Silent when standard error is not a TTY or the environment variable ``CI`` is set (and not
``0``/``false``), so logs and captured output stay clean.
"""

from __future__ import annotations

import os
import sys
from types import TracebackType

__all__ = ["Progress", "progress_wanted"]


def progress_wanted() -> bool:
    """True when progress should be shown: stderr is a terminal and CI is not set."""
    if os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no"):
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


class Progress:
    """``[i/n] what`` on one line of stderr, rewritten in place; cleared at the end.

    Parameters
    ----------
    total : int
        Number of steps.
    enabled : bool, optional
        Show it; by default :func:`progress_wanted`.
    """

    def __init__(self, total: int, enabled: bool | None = None):
        self.total = total
        self.enabled = progress_wanted() if enabled is None else enabled
        self._width = 0

    def step(self, index: int, what: str) -> None:
        """Announce step ``index`` (1-based)."""
        if not self.enabled:
            return
        text = f"[{index}/{self.total}] {what}"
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
