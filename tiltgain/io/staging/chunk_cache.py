"""The finished chunks of a study, kept outside its output folder so that a rerun resumes.

A study keeps every finished chunk in a cache folder: by default ``.OUT.tiltgain-cache`` next
to its ``--out`` folder (:func:`default_cache`), or the folder ``--cache`` names. So the output
folder stays whole or absent even when a study is killed, and the cache outlives a successful
run: a rerun of an unchanged study finds every chunk and only writes the tables. Delete the
folder to recompute (it holds a ``CACHEDIR.TAG``, so backup tools skip it).

Each chunk is one file ``<key>.chunk``, written under a temporary name and renamed into
place (a file that exists is complete): a line naming the format, a JSON header (its key, its
shape and the SHA-256 of its content), then the arrays. :meth:`ChunkCache.load` reads a file
only if it is a regular file of the expected size, and uses it only if it names the key it
is filed under (a swapped file is refused), has the shape asked for and content matching its
digest; anything else is reported as damaged, and the study runs that chunk again. The
meaning of the values (statuses, gains in range) is checked by the study that reads them.

A study holds an exclusive lock (``fcntl.flock``) on the cache while it runs: a second study
on the same cache exits at once (exit 2) naming the process that holds it. The lock belongs to
the study's process alone: a child it forks (a local worker, the plot child) closes its copy
of the lock's descriptor at once, so a child left running after its parent was killed never
keeps a rerun out.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
import uuid
from pathlib import Path
from typing import Any

import numpy as np

from ...design.study import ChunkResult
from ...errors import OutputError
from .output_folder import sibling_name
from .publish import write_problem

__all__ = ["ChunkCache", "default_cache", "CACHE_FORMAT", "CACHEDIR_TAG"]

_HELD: set[int] = set()
"""Descriptors of the locks this process holds (closed in every child it forks)."""


def _close_in_child() -> None:
    # an flock belongs to the open file description, shared by a forked child's copy of the
    # descriptor: the child closes its copy, so the lock ends with the study's process
    for fd in list(_HELD):
        try:
            os.close(fd)
        except OSError:
            pass
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_in_child)

CACHE_FORMAT = "tiltgain-chunk 3"
"""The first line of every chunk file (the version of the layout below it)."""
CACHEDIR_TAG = ("Signature: 8a477f597d28d172789f06886806bc55\n"
                "# This folder is tiltgain's cache of finished study chunks "
                "(https://bford.info/cachedir/).\n"
                "# Delete it to make the studies that used it compute every chunk again.\n")
"""The ``CACHEDIR.TAG`` of a cache folder: marks it as a cache (backup tools skip it) and as
tiltgain's (an existing folder without it is not used as a cache)."""
_HEADER_MAX = 2000
_PARTIAL = re.compile(r"^\.[0-9a-f]{16}-(?P<pid>\d+)-[0-9a-f]{12}\.partial$")


def default_cache(out_dir: Path) -> Path:
    """The cache folder of a study writing ``out_dir``: ``.<name>.tiltgain-cache`` next to
    it."""
    return out_dir.parent / sibling_name(out_dir, "tiltgain-cache")


def _arrays(n: int, speeds: int, checks: int) -> list[tuple[str, str, tuple[int, ...]]]:
    layout: list[tuple[str, str, tuple[int, ...]]] = [
        ("K_dtheta", "<f8", (n, speeds)), ("status", "|i1", (n, speeds)),
        ("excess_db", "<f8", (n, speeds)), ("dfz_ratio", "<f8", (n, speeds))]
    if checks:
        layout.append(("metrics", "<f8", (n, checks, 5)))
    return layout


def _size(layout: list[tuple[str, str, tuple[int, ...]]]) -> int:
    return sum(np.dtype(d).itemsize * int(np.prod(shape)) for _, d, shape in layout)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


class ChunkCache:
    """The chunk files of studies in ``folder``.

    Use as a context manager (or :meth:`open` and :meth:`close`): opening creates the
    folder, marks it, and takes the lock.

    Parameters
    ----------
    folder : Path
        The cache folder.
    option : str
        How messages name it (``--cache``).
    """

    def __init__(self, folder: Path, option: str = "--cache"):
        self.folder = Path(folder)
        self.option = option
        self._lock: int | None = None

    def _error(self, problem: str) -> OutputError:
        text = str(self.folder)
        return OutputError(f"{self.option} {text[:120]}{'...' if len(text) > 120 else ''}",
                           problem)

    def path(self, key: str) -> Path:
        """The file of the chunk with address ``key``."""
        return self.folder / f"{key}.chunk"

    def __enter__(self) -> ChunkCache:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Create (or adopt) the folder and lock it.

        Raises
        ------
        OutputError
            When the folder cannot be created, exists and holds what is not a tiltgain cache,
            or is locked by another study (naming its process).
        """
        tag = self.folder / "CACHEDIR.TAG"
        try:
            if self.folder.is_symlink() or (self.folder.exists() and not self.folder.is_dir()):
                raise self._error("exists and is not a folder")
            if self.folder.is_dir() and any(self.folder.iterdir()) and not tag.is_file():
                raise self._error("holds files but is not a tiltgain chunk cache (it has no "
                                  "CACHEDIR.TAG); give a new or empty folder")
            self.folder.mkdir(parents=True, exist_ok=True)
            if not tag.is_file():
                with open(tag, "w", encoding="utf-8") as fh:
                    fh.write(CACHEDIR_TAG)
            self._take_lock()
            self._clean_partial()
        except OSError as exc:
            self.close()
            raise self._error(write_problem(exc, self.folder)
                              or f"cannot be used ({exc.strerror or exc})") from None

    def _take_lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no lock
            return
        fd = os.open(self.folder / "lock", os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            try:
                holder = os.pread(fd, 40, 0).decode("ascii", "replace").strip()
            finally:
                os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                who = f"pid {holder}" if holder.isdigit() else "another process"
                raise self._error(f"is in use by another tiltgain study ({who}); wait for it "
                                  "to finish, or give this one another --cache") from None
            raise
        _HELD.add(fd)
        self._lock = fd
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)

    def close(self) -> None:
        """Release the lock (in the process that took it)."""
        fd, self._lock = self._lock, None
        if fd is not None and fd in _HELD:
            _HELD.discard(fd)
            try:
                os.ftruncate(fd, 0)
            except OSError:
                pass
            os.close(fd)      # closing the last descriptor releases the flock

    def _clean_partial(self) -> None:
        """Remove the temporary files of killed studies (their process is gone)."""
        for item in self.folder.iterdir():
            m = _PARTIAL.match(item.name)
            if m and not _alive(int(m.group("pid"))):
                item.unlink(missing_ok=True)

    def has(self, key: str) -> bool:
        """Whether a file is filed under ``key`` (it may still be damaged)."""
        return os.path.lexists(self.path(key))

    def load(self, key: str, vehicles: int, speeds: int, checks: int,
             ) -> tuple[ChunkResult | None, str | None]:
        """The finished chunk ``key`` of ``vehicles`` × ``speeds`` (and ``checks``
        non-linear checks).

        Returns
        -------
        (ChunkResult or None, str or None)
            The chunk and None; or None and None when there is no such file; or None and
            what is wrong with the file filed under ``key`` (then the chunk is run again).
        """
        path = self.path(key)
        layout = _arrays(vehicles, speeds, checks)
        payload = _size(layout)
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
        except FileNotFoundError:
            return None, None
        except OSError as exc:
            return None, f"cannot be opened ({exc.strerror or exc})"
        try:
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode):
                return None, "is not a regular file"
            if not payload < info.st_size <= payload + _HEADER_MAX:
                return None, f"has {info.st_size} bytes, not the {payload} of its arrays and " \
                             "a header"
            with os.fdopen(fd, "rb", closefd=False) as fh:
                raw = fh.read(payload + _HEADER_MAX + 1)
        except OSError as exc:
            return None, f"cannot be read ({exc.strerror or exc})"
        finally:
            os.close(fd)
        return self._parse(raw, key, layout, payload)

    @staticmethod
    def _parse(raw: bytes, key: str, layout: list[tuple[str, str, tuple[int, ...]]],
               payload: int) -> tuple[ChunkResult | None, str | None]:
        import hashlib

        first, _, rest = raw.partition(b"\n")
        if first.decode("ascii", "replace") != CACHE_FORMAT:
            return None, "is not a chunk file of this version"
        line, _, body = rest.partition(b"\n")
        try:
            head = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            return None, "has a damaged header"
        if not isinstance(head, dict):
            return None, "has a damaged header"
        if head.get("key") != key:
            return None, "belongs to another chunk (its key differs from its name)"
        shape = [layout[0][2][0], layout[0][2][1], layout[4][2][1] if len(layout) > 4 else 0]
        if [head.get("vehicles"), head.get("speeds"), head.get("checks")] != shape:
            return None, "holds another shape of chunk"
        if len(body) != payload:
            return None, f"holds {len(body)} bytes of arrays, not {payload}"
        if hashlib.sha256(body).hexdigest() != head.get("sha256"):
            return None, "does not match the digest of its content"
        arrays: dict[str, Any] = {}
        at = 0
        for name, dtype, dims in layout:
            size = np.dtype(dtype).itemsize * int(np.prod(dims))
            arrays[name] = np.frombuffer(body, dtype=dtype, count=int(np.prod(dims)),
                                         offset=at).reshape(dims).astype(
                np.int8 if name == "status" else float)
            at += size
        return ChunkResult(K_dtheta=arrays["K_dtheta"], status=arrays["status"],
                           excess_db=arrays["excess_db"], dfz_ratio=arrays["dfz_ratio"],
                           metrics=arrays.get("metrics")), None

    def save(self, key: str, result: ChunkResult) -> str | None:
        """Keep a finished chunk: written under a temporary name, then renamed into place.

        Returns
        -------
        str or None
            Why it could not be kept (a folder is in its place, which is never removed), or
            None.

        Raises
        ------
        OutputError
            Naming the cache folder, when it cannot be written (a full disk, no permission).
        """
        import hashlib

        n, speeds = result.K_dtheta.shape
        checks = 0 if result.metrics is None else result.metrics.shape[1]
        parts = [np.ascontiguousarray(getattr(result, name), dtype=dtype).tobytes()
                 for name, dtype, _ in _arrays(n, speeds, checks)]
        body = b"".join(parts)
        head = json.dumps({"key": key, "vehicles": n, "speeds": speeds, "checks": checks,
                           "sha256": hashlib.sha256(body).hexdigest()}, sort_keys=True)
        tmp = self.folder / f".{key[:16]}-{os.getpid()}-{uuid.uuid4().hex[:12]}.partial"
        try:
            with open(tmp, "wb") as fh:
                fh.write(f"{CACHE_FORMAT}\n{head}\n".encode())
                fh.write(body)
            os.replace(tmp, self.path(key))
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            if exc.errno in (errno.EISDIR, errno.ENOTEMPTY, errno.EEXIST):
                return "could not be kept in the cache (a folder is in its place)"
            raise self._error(write_problem(exc, self.folder)
                              or f"cannot be written ({exc.strerror or exc})") from None
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return None
