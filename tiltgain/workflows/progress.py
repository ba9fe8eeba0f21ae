"""How a long workflow reports its progress: a callback, so that no workflow prints."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["ProgressCallback"]

ProgressCallback = Callable[[int, int, str], None]
"""Called as the work goes on with ``(step, total, what)``: step ``step`` of ``total`` is
done or under way, and ``what`` says what it is (``"sweeping heavier-driver"``,
``"chunks"``). The command line shows it on a terminal (:class:`tiltgain.cli.progress.Progress`);
the Python API passes nothing, or its own."""
