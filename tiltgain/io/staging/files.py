"""Writing one file: UTF-8 text with Unix newlines (or bytes as they are: a MAT-file), and an
atomic replace of a single file."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from ...errors import OutputError
from ..report_head import HEAD_BYTES, is_report
from .output_folder import read_manifest, write_manifest

__all__ = ["write_text", "replace_file", "check_report_target"]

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

    When the file's folder is an output folder (it holds a manifest,
    :data:`~.output_folder.MANIFEST`), the manifest is brought up to date, so that the
    folder stays one tiltgain may replace (``check --update`` of a committed table); a folder
    that was new or empty gets one.

    Raises
    ------
    OutputError
        Naming the file, when it cannot be written.
    """
    path = Path(path)
    try:
        fresh = not path.parent.exists() or not any(path.parent.iterdir())
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:200]}.partial-", dir=path.parent)
        os.close(fd)
        try:
            write_text(Path(tmp), text)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        recorded = {} if fresh else read_manifest(path.parent)
        if recorded is not None:
            kept = [n for n in recorded if isinstance(n, str) and "/" not in n
                    and (path.parent / n).is_file() and not (path.parent / n).is_symlink()]
            write_manifest(path.parent, [*kept, path.name])
    except OSError as exc:
        raise OutputError(str(path), f"cannot be written ({exc.strerror})") from None


def _is_report(path: Path) -> bool:
    """Whether ``path`` holds a report tiltgain wrote (:func:`tiltgain.io.report_head.is_report`
    of its first bytes: what the report writers put there)."""
    with open(path, "rb") as fh:
        return is_report(fh.read(HEAD_BYTES))


def _within(path: Path, reads: Sequence[str | Path]) -> str | None:
    """The file or folder of ``reads`` that ``path`` is, or lies in (None: none)."""
    try:
        target = path.resolve()
    except (OSError, RuntimeError):
        return None
    for read in reads:
        try:
            where = Path(read).resolve()
        except (OSError, RuntimeError):
            continue
        if target == where or where in target.parents:
            return str(read)
    return None


def _appendable(path: Path) -> bool:
    """Whether a report may be appended to ``path`` although it is no earlier report: an empty
    file, the null device, or the job summary file of GitHub Actions (the file
    ``$GITHUB_STEP_SUMMARY`` names, which the step's other commands append to as well)."""
    if path.is_file() and path.stat().st_size == 0:
        return True
    resolved = os.path.realpath(path)
    step_summary = os.environ.get("GITHUB_STEP_SUMMARY", "")
    return resolved == os.path.realpath(os.devnull) or bool(
        step_summary.strip() and resolved == os.path.realpath(step_summary))


def check_report_target(path: str | Path, option: str, *, append: bool = False,
                        reads: Sequence[str | Path] = ()) -> Path:
    """Check where a report (one file: ``report --html``/``--markdown``, ``check --report``,
    ``tables --summary``) is to be written, before anything is computed.

    A report replaces only what tiltgain wrote, like an output folder: the path may be
    absent, or an earlier report (a file that :func:`_is_report` recognises). Anything else,
    a table, a vehicle file or a file of the user's, is refused, and so are a folder and a
    symbolic link.

    Parameters
    ----------
    path : str or Path
    option : str
        The option that names it (``"--report"``), for the message.
    append : bool
        The report is appended to the file (``tables --summary``), not replacing it: an empty
        file, the null device and the job summary file of GitHub Actions (the file
        ``$GITHUB_STEP_SUMMARY`` names) are accepted too.
    reads : sequence of str or Path
        The files and folders the run reads or checks: a path that is one of them, or lies in
        one of the folders, is refused whatever it holds.

    Raises
    ------
    OutputError
        Naming ``option`` and the path (exit 2).
    """
    path = Path(path)
    problem = None
    try:
        read = _within(path, reads) if str(path).strip() and "\x00" not in str(path) else None
        if not str(path).strip() or "\x00" in str(path):
            problem = "is not a usable file name"
        elif path.is_symlink():
            problem = "is a symbolic link; name the file itself"
        elif path.is_dir():
            problem = "is a folder; name a file, e.g. report.md"
        elif read is not None:
            where = "is a file" if Path(read).resolve() == path.resolve() else \
                f"lies in {read[:120]}, a folder"
            problem = (f"{where} this run reads or checks: a report never goes into a vehicle "
                       "file or a table; choose another file")
        elif path.exists() and not (path.is_file() and _is_report(path)) and not (
                append and _appendable(path)):
            problem = ("exists and is not a report tiltgain wrote, so it is not "
                       f"{'appended to' if append else 'replaced'}: choose another file, or "
                       "remove it")
    except OSError as exc:
        problem = f"cannot be read ({exc.strerror or exc})"
    if problem:
        raise OutputError(f"{option} {str(path)[:120]}", problem)
    return path
