"""Standard output for a run: a reader that stops reading ends the output, not the run.

``tiltgain check ... | head -1`` closes the pipe after one line. A write into it raises
``BrokenPipeError``, which click turns into ``sys.exit(1)``: the code of a stale table, with
no message. Here the run's standard output drops what follows instead (it is pointed at
``os.devnull``, so that nothing fails when Python flushes it at exit), the run goes on, and
its exit code is its own. A standard output that cannot be written for any other reason (a
full disk: ``> /dev/full``) is bad input naming it, exit 2. A character the stream's encoding
cannot hold is written as an escape (:func:`escape_unencodable`).
"""

from __future__ import annotations

import os
from typing import Any

from ..errors import OutputError

__all__ = ["RunOutput", "escape_unencodable"]


def escape_unencodable(*streams: Any) -> Any:
    """Let ``streams`` (standard output and error) write every character: one their encoding
    cannot hold (δ, θ, √ on a cp1252 or latin-1 console or file) is written as a Python
    escape (``\\u03b4``) instead of failing the run after its work is done. Returns what
    puts their previous error handlers back."""
    previous = []
    for stream in streams:
        errors = getattr(stream, "errors", None)
        if errors in (None, "strict") and hasattr(stream, "reconfigure"):
            try:
                stream.reconfigure(errors="backslashreplace")
            except (AttributeError, ValueError, OSError):   # detached, or not reconfigurable
                continue
            previous.append((stream, errors or "strict"))

    def restore() -> None:
        for stream, errors in previous:
            try:
                stream.reconfigure(errors=errors)
            except (AttributeError, ValueError, OSError):
                pass

    return restore


class RunOutput:
    """A stand-in for ``sys.stdout`` (everything but :meth:`write` and :meth:`flush` is the
    wrapped stream's).

    Parameters
    ----------
    stream : text stream
        The standard output it wraps.
    """

    def __init__(self, stream: Any) -> None:
        self._stream = stream
        self.reader_gone = False

    def write(self, text: str) -> int:
        if not self.reader_gone:
            try:
                return int(self._stream.write(text))
            except OSError as exc:
                self._failed(exc)
        return len(text)

    def flush(self) -> None:
        if not self.reader_gone:
            try:
                self._stream.flush()
            except OSError as exc:
                self._failed(exc)

    def _failed(self, exc: OSError) -> None:
        if not isinstance(exc, BrokenPipeError):
            raise OutputError("standard output", f"cannot be written: "
                                                 f"{exc.strerror or exc}") from None
        self.reader_gone = True
        try:        # what is still buffered, and Python's flush at exit, go nowhere
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, self._stream.fileno())
            finally:
                os.close(devnull)
        except (OSError, ValueError, AttributeError):   # not a file (a test's capture)
            pass

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)
