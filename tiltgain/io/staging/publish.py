"""Output folders that are whole or absent: write into a staging folder, publish it by renaming.

A command checks its ``--out`` folder (:func:`~.output_folder.check_out`) before it computes
anything, then writes every file into a fresh staging folder next to it
(:func:`staged_output`) and, when all files are written, records them in the folder's
manifest (:data:`~.output_folder.MANIFEST`) and publishes the staging folder as a whole:

1. the staging folder and the previous output folder are swapped in one atomic step
   (Linux ``renameat2(RENAME_EXCHANGE)``, :func:`exchange`); where that is not available,
   the previous folder is renamed to ``.OUT.old-<pid>-<random>``, the staging folder to
   ``OUT``, and on failure the previous folder is renamed back;
2. the files of the previous folder, now under the hidden name, are removed: those its
   manifest records, and nothing else (:func:`~.output_folder.remove_recorded`).

So a reader sees the previous complete folder or the new complete one, never a mix, and no
file of an earlier run survives in the new folder. A run killed part-way leaves hidden
``.OUT.partial-<pid>-*`` or ``.OUT.old-<pid>-*`` folders; the next run that writes to ``OUT``
removes those of processes that no longer run (a staging folder as a whole only while it
holds the mark this module puts in every staging folder it makes, otherwise the files its
manifest records), and puts a previous folder back in place if
a kill fell between the two renames of the fallback. The hidden names fit any legal ``OUT``
name (:func:`~.output_folder.sibling_name`).

A write that fails for want of space (a full disk, a quota, a file size limit) or permission
ends as one :class:`~tiltgain.errors.OutputError` naming ``--out`` and the folder written to,
and the previous folder is kept. ``docs/outputs.md`` ("Reliability") describes this for users.
(The tests reach the fallback and the publish step by patching :func:`exchange` and
:func:`publish` from outside.)
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import signal
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from .output_folder import (
    MANIFEST,
    check_out,
    out_error,
    remove_recorded,
    sibling_name,
    write_manifest,
)

__all__ = ["staged_output", "publish", "exchange", "write_problem"]

_STAGING_MARK = ".tiltgain-staging"
"""A file every staging folder holds until it is published: its text is the folder's name."""
_NO_SPACE = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
_NO_PERMISSION = (errno.EACCES, errno.EPERM, errno.EROFS)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # exists but not ours
    return True


def _stale_pattern(out_dir: Path) -> re.Pattern[str]:
    prefix = re.escape(sibling_name(out_dir, ""))   # ".<name>." (or its cut form)
    return re.compile(rf"^{prefix}(?P<kind>partial|old)-(?P<pid>\d+)-[0-9a-f]+$")


def _is_staging(folder: Path) -> bool:
    try:
        with open(folder / _STAGING_MARK, encoding="utf-8") as fh:
            return fh.read(300) == folder.name
    except (OSError, UnicodeDecodeError):
        return False


def _clean_stale(out_dir: Path) -> None:
    """Remove staging folders of killed runs; put back a previous folder a kill left aside."""
    parent = out_dir.parent
    stale = _stale_pattern(out_dir)
    try:
        entries = sorted(parent.iterdir())
    except OSError:
        return
    olds = []
    for item in entries:
        m = stale.match(item.name)
        if m is None or _alive(int(m.group("pid"))) or not item.is_dir() or item.is_symlink():
            continue
        if m.group("kind") == "old":
            olds.append(item)
        elif _is_staging(item):          # killed while writing: every file is its own
            shutil.rmtree(item, ignore_errors=True)
        else:                            # killed while publishing: what its manifest records
            remove_recorded(item)
    for item in olds:
        if not out_dir.exists():
            try:
                os.rename(item, out_dir)     # the new folder never came in: keep the old one
                continue
            except OSError:
                pass
        remove_recorded(item)


def _hidden(out_dir: Path, kind: str) -> Path:
    return out_dir.parent / sibling_name(out_dir, f"{kind}-{os.getpid()}-"
                                                  f"{uuid.uuid4().hex[:12]}")


def exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2); False when the system cannot."""
    try:
        import ctypes
        import ctypes.util

        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def publish(stage: Path, out_dir: Path) -> None:
    """Put the complete ``stage`` in place of ``out_dir`` (see the module docstring)."""
    if not out_dir.exists():
        os.rename(stage, out_dir)
        return
    old = _hidden(out_dir, "old")
    if exchange(stage, out_dir):
        os.rename(stage, old)            # stage now holds the previous folder
    else:
        os.rename(out_dir, old)
        try:
            os.rename(stage, out_dir)
        except BaseException:
            os.rename(old, out_dir)
            raise
    remove_recorded(old)


@contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back until the block ends, then act on them.

    Python runs signal handlers in the main thread only, whichever thread the signal reached,
    so a handler that only records the signal defers it reliably (off the main thread
    nothing can be installed, and the block runs unprotected).
    """
    pending: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    try:
        previous = {sig: signal.signal(sig, lambda signum, frame: pending.append(signum))
                    for sig in held}
    except ValueError:           # not the main thread
        yield
        return
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if signal.SIGTERM in pending:
        os.kill(os.getpid(), signal.SIGTERM)
    if signal.SIGINT in pending:
        raise KeyboardInterrupt


def write_problem(exc: OSError, folder: Path) -> str | None:
    """The words for a write into ``folder`` that failed with ``exc``: no space (a full disk,
    a quota, a file size limit) or no permission; None for any other error."""
    folder = Path(os.path.abspath(folder))   # "into .", for --out keep, says little
    if exc.errno == errno.EFBIG:
        return (f"cannot be written: {exc.strerror or 'file too large'} while writing into "
                f"{folder} (a limit on the size of a file: ulimit -f, or the file system's)")
    if exc.errno in _NO_SPACE:
        return (f"cannot be written: {exc.strerror or 'no space left'} while writing into "
                f"{folder} (free some space there)")
    if exc.errno in _NO_PERMISSION:
        return f"cannot be written: {exc.strerror or 'permission denied'} in {folder}"
    return None


@contextmanager
def staged_output(out_dir: str | Path,
                  stop_writers: Callable[[], None] | None = None) -> Iterator[Path]:
    """Write into a staging folder; publish it as ``out_dir`` only if all went well.

    Yields a fresh folder next to ``out_dir``. When the block ends normally every file in it
    is recorded in its manifest and the folder replaces ``out_dir`` as a whole (see the
    module docstring); on any exception, or an interrupt before the publish step (from the
    moment the staging folder appears), it is removed and ``out_dir`` is left as it was.
    Interrupts (SIGINT, SIGTERM) are held back during the publish step itself and acted on
    once the new folder is in.

    Parameters
    ----------
    out_dir : str or Path
        The output folder.
    stop_writers : callable, optional
        Called, on an exception, before the staging folder is removed: what ends every other
        process or thread that writes into it (drawing children), so that none of them
        writes a file there after it is gone.

    Raises
    ------
    OutputError
        If ``out_dir`` cannot be used (:func:`~.output_folder.check_out`) or written (no
        space or no permission: one line naming the folder; the previous folder is kept).
    """
    out_dir = check_out(out_dir)
    _clean_stale(out_dir)
    stage = _hidden(out_dir, "partial")
    try:                # from before the staging folder exists: an interrupt (or any error)
        try:            # the moment it appears removes it too
            out_dir.parent.mkdir(parents=True, exist_ok=True)
            stage.mkdir()
            with open(stage / _STAGING_MARK, "w", encoding="utf-8") as fh:
                fh.write(stage.name)
        except OSError as exc:
            raise out_error(out_dir, write_problem(exc, out_dir.parent)
                            or f"cannot create ({exc.strerror or exc})") from None
        try:
            yield stage
            names = [p.name for p in stage.iterdir()
                     if p.name not in (_STAGING_MARK, MANIFEST) and p.is_file()
                     and not p.is_symlink()]
            write_manifest(stage, names)
            os.unlink(stage / _STAGING_MARK)
        except OSError as exc:
            problem = write_problem(exc, out_dir.parent)
            if problem is None:
                raise
            raise out_error(out_dir, problem + "; nothing was written, the previous folder "
                                               "is kept") from None
        with _signals_held():
            check_out(out_dir)           # still usable after the computation
            try:
                publish(stage, out_dir)
            except OSError as exc:
                raise out_error(out_dir, f"cannot be replaced ({exc.strerror or exc})") \
                    from None
    except BaseException:
        try:
            if stop_writers is not None:
                stop_writers()
        finally:
            shutil.rmtree(stage, ignore_errors=True)
        raise
