"""Output folders that are whole or absent: write into a staging folder, publish it by renaming.

A command checks its ``--out`` folder with :func:`check_out` before it computes anything, then
writes every file into a fresh staging folder next to it (:func:`staged_output`) and, when all
files are written, publishes the staging folder as a whole:

1. the staging folder and the previous output folder are swapped in one atomic step
   (Linux ``renameat2(RENAME_EXCHANGE)``); where that is not available, the previous folder
   is renamed to ``.OUT.old-<pid>-<random>``, the staging folder to ``OUT``, and on failure the
   previous folder is renamed back;
2. the previous folder, now under the hidden name, is removed.

So a reader sees the previous complete folder or the new complete one, never a mix, and no
file of an earlier run survives in the new folder. A run killed part-way leaves hidden
``.OUT.partial-<pid>-*`` or ``.OUT.old-<pid>-*`` folders; the next run that writes to ``OUT``
removes those of processes that no longer run, and puts a previous folder back in place if a
kill fell between the two renames of the fallback. ``docs/outputs.md`` ("Reliability")
describes this for users.

``TILTGAIN_NO_EXCHANGE=1`` forces the two-rename fallback (for tests);
:data:`PAUSE_ENV` pauses inside the publish step (for the tests that kill a run there).

An existing ``--out`` folder is replaced only if it looks like an output folder: no
subfolders but those tiltgain makes (:data:`OUTPUT_FOLDERS`), and only files tiltgain writes
(:data:`OUTPUT_SUFFIXES` and :data:`OUTPUT_NAMES`). Anything else is refused (exit 2), so that
``--out ~`` cannot delete a home folder, and a README.md or notes.txt of the user's is never
removed with an old output.
"""

from __future__ import annotations

import errno
import fnmatch
import os
import re
import shutil
import signal
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import ConfigError

__all__ = ["OUTPUT_SUFFIXES", "OUTPUT_NAMES", "OUTPUT_FOLDERS", "check_out", "staged_output",
           "write_text", "replace_file", "PAUSE_ENV"]

OUTPUT_SUFFIXES = (".csv", ".json", ".h", ".c", ".png", ".txt", ".md", ".dcm", ".cdfx",
                   ".a2l")
"""Suffixes of the files an output folder may hold for tiltgain to replace it."""

OUTPUT_NAMES = ("schedule.*", "schedule_cal.*", "bode.*", "bode_*kmh.png", "timeseries.csv",
                "metrics.json", "simulation.png", "compare.*", "compare_*.png", "fit.json",
                "fit_*.png", "chirp_*.png", "tilt_fit.png", "robust.*", "sensitivity.*",
                "study.*", "checks.png")
"""Names (glob patterns) of the files tiltgain writes; an output folder holds nothing else."""

OUTPUT_FOLDERS = (".tiltgain-chunks",)
"""Subfolders tiltgain itself makes in an output folder (the finished chunks of a study)."""

PAUSE_ENV = "TILTGAIN_TEST_PUBLISH_PAUSE"
"""Test hook: ``<where>:<seconds>`` sleeps inside the publish step (``where`` is ``before``:
staging complete, nothing renamed yet; or ``between``: the previous folder moved aside, the new
one not yet in, which only the fallback path has). Used by the tests that kill a run there."""

_STALE = re.compile(r"^\.(?P<name>.+)\.(?P<kind>partial|old)-(?P<pid>\d+)-[0-9a-f]+$")
_SHOW = 120


def _origin(out_dir: Path) -> str:
    text = str(out_dir)
    if len(text) > _SHOW:
        text = text[:_SHOW] + "..."
    return f"--out {text}"


def _fail(out_dir: Path, problem: str) -> ConfigError:
    return ConfigError(_origin(out_dir), "", problem)


def check_out(out_dir: str | Path) -> Path:
    """Check an output folder before anything is computed; returns the folder to write.

    The folder may be absent (its nearest existing parent must be a writable folder) or an
    existing output folder (see the module docstring). A symbolic link to a folder is
    followed; a dangling link, a file, the current folder or one of its parents is refused.

    Raises
    ------
    ConfigError
        Naming ``--out`` and the problem (exit 2).
    """
    out_dir = Path(out_dir)
    if "\x00" in str(out_dir) or not str(out_dir).strip():
        raise _fail(out_dir, "is not a usable folder name")
    try:
        if out_dir.is_symlink():
            if not out_dir.exists():
                raise _fail(out_dir, f"is a symbolic link to {os.readlink(out_dir)}, which "
                                     "does not exist")
            out_dir = Path(os.path.realpath(out_dir))
        if out_dir.exists() and not out_dir.is_dir():
            raise _fail(out_dir, "exists and is not a folder")
        absolute = Path(os.path.abspath(out_dir))
        cwd = Path(os.getcwd())
        if absolute == cwd or absolute in cwd.parents or absolute.parent == absolute:
            raise _fail(out_dir, "is the current folder or one of its parents; name a "
                                 "folder for the results, e.g. --out results")
        parent = absolute.parent
        while not parent.exists():
            if parent.is_symlink():
                raise _fail(out_dir, f"{parent} is a dangling symbolic link")
            parent = parent.parent
        if not parent.is_dir():
            raise _fail(out_dir, f"{parent} is not a folder")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise _fail(out_dir, f"cannot write in {parent} (permission denied)")
        if out_dir.is_dir():
            _check_replaceable(out_dir)
    except OSError as exc:
        raise _fail(out_dir, f"cannot be used ({exc.strerror or exc})") from None
    return out_dir


def _check_replaceable(out_dir: Path) -> None:
    """Refuse to replace a folder that holds what tiltgain does not write."""
    for item in sorted(out_dir.iterdir()):
        if item.is_dir() and not item.is_symlink() and item.name in OUTPUT_FOLDERS:
            continue
        if item.is_dir() and not item.is_symlink():
            raise _fail(out_dir, f"holds a folder '{item.name[:60]}', so it is not a tiltgain "
                                 "output folder; it would be replaced as a whole: choose "
                                 "another --out or empty it")
        if item.suffix.lower() not in OUTPUT_SUFFIXES or not any(
                fnmatch.fnmatchcase(item.name, pattern) for pattern in OUTPUT_NAMES):
            raise _fail(out_dir, f"holds '{item.name[:60]}', which tiltgain does not write; "
                                 "the folder would be replaced as a whole: choose another "
                                 "--out or remove that file")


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


def _clean_stale(out_dir: Path) -> None:
    """Remove staging folders of killed runs; put back a previous folder a kill left aside."""
    parent = out_dir.parent
    try:
        entries = sorted(parent.iterdir())
    except OSError:
        return
    olds = []
    for item in entries:
        m = _STALE.match(item.name)
        if m is None or m.group("name") != out_dir.name or _alive(int(m.group("pid"))):
            continue
        if m.group("kind") == "old":
            olds.append(item)
        else:
            shutil.rmtree(item, ignore_errors=True)
    for item in olds:
        if not out_dir.exists():
            try:
                os.rename(item, out_dir)     # the new folder never came in: keep the old one
                continue
            except OSError:
                pass
        shutil.rmtree(item, ignore_errors=True)


def _hidden(out_dir: Path, kind: str) -> Path:
    return out_dir.parent / f".{out_dir.name}.{kind}-{os.getpid()}-{uuid.uuid4().hex[:12]}"


def _pause(where: str) -> None:
    spec = os.environ.get(PAUSE_ENV, "")
    at, _, seconds = spec.partition(":")
    if at == where:
        time.sleep(float(seconds or 0))


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2); False when the system cannot."""
    if os.environ.get("TILTGAIN_NO_EXCHANGE"):
        return False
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


def _publish(stage: Path, out_dir: Path) -> None:
    """Put the complete ``stage`` in place of ``out_dir`` (see the module docstring)."""
    _pause("before")
    if not out_dir.exists():
        os.rename(stage, out_dir)
        return
    old = _hidden(out_dir, "old")
    if _exchange(stage, out_dir):
        os.rename(stage, old)            # stage now holds the previous folder
    else:
        os.rename(out_dir, old)
        try:
            _pause("between")
            os.rename(stage, out_dir)
        except BaseException:
            os.rename(old, out_dir)
            raise
    shutil.rmtree(old, ignore_errors=True)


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


@contextmanager
def staged_output(out_dir: str | Path) -> Iterator[Path]:
    """Write into a staging folder; publish it as ``out_dir`` only if all went well.

    Yields a fresh folder next to ``out_dir``. When the block ends normally the folder
    replaces ``out_dir`` as a whole (see the module docstring); on any exception, or an
    interrupt before the publish step, it is removed and ``out_dir`` is left as it was.
    Interrupts (SIGINT, SIGTERM) are held back during the publish step itself and acted on
    once the new folder is in.

    Raises
    ------
    ConfigError
        If ``out_dir`` cannot be used (:func:`check_out`) or written.
    """
    out_dir = check_out(out_dir)
    _clean_stale(out_dir)
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        stage = _hidden(out_dir, "partial")
        stage.mkdir()
    except OSError as exc:
        raise _fail(out_dir, f"cannot create ({exc.strerror or exc})") from None
    try:
        yield stage
        with _signals_held():
            check_out(out_dir)           # still usable after the computation
            try:
                _publish(stage, out_dir)
            except OSError as exc:
                raise _fail(out_dir, f"cannot be replaced ({exc.strerror or exc})") from None
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def write_text(path: Path, text: str) -> None:
    """Write text as UTF-8 with Unix newlines."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def replace_file(path: str | Path, text: str) -> None:
    """Replace one file's text atomically (write a sibling, then rename it over the file)."""
    import tempfile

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
