"""Writing one file: UTF-8 text with Unix newlines (or bytes as they are: a MAT-file), and an
atomic replace of a single file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ...errors import OutputError

__all__ = ["write_text", "replace_file"]


def write_text(path: Path, text: str | bytes) -> None:
    """Write text as UTF-8 with Unix newlines; bytes (a binary file) as they are."""
    if isinstance(text, bytes):
        with open(path, "wb") as fb:
            fb.write(text)
        return
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def replace_file(path: str | Path, text: str | bytes) -> None:
    """Replace one file's text (or bytes) atomically (write a sibling, then rename it over
    the file).

    Raises
    ------
    OutputError
        Naming the file, when it cannot be written.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.partial-", dir=path.parent)
        os.close(fd)
        write_text(Path(tmp), text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(str(path), f"cannot be written ({exc.strerror})") from None
