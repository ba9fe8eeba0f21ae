"""All-or-nothing output folders: write into a staging folder, publish it when complete."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import ConfigError

__all__ = ["staged_output", "write_text", "replace_file"]


@contextmanager
def staged_output(out_dir: str | Path) -> Iterator[Path]:
    """Write into a staging directory; publish it into ``out_dir`` only if all went well.

    Yields a fresh directory next to ``out_dir``. On success its files move into ``out_dir``
    (the whole directory is renamed when ``out_dir`` does not exist yet, else each file is
    replaced with an atomic rename); on any exception the staging directory is removed and
    ``out_dir`` is left as it was.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(f"--out {out_dir}", "", "exists and is not a directory")
    parent = out_dir.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=parent))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(stage, 0o777 & ~umask)  # mkdtemp makes it private; the result should not be
    except OSError as exc:
        raise ConfigError(f"--out {out_dir}", "", f"cannot create ({exc.strerror})") from None
    try:
        yield stage
        try:
            os.rename(stage, out_dir)
        except OSError:
            for item in sorted(stage.iterdir()):
                os.replace(item, out_dir / item.name)
            stage.rmdir()
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def write_text(path: Path, text: str) -> None:
    """Write text as UTF-8 with Unix newlines."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def replace_file(path: str | Path, text: str) -> None:
    """Replace one file's text atomically (write a sibling, then rename it over the file)."""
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
        raise ConfigError(str(path), "", f"cannot be written ({exc.strerror})") from None
