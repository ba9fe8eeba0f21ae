"""The ``--out`` folder: checked before anything is computed, replaced only if tiltgain wrote it.

Which folders tiltgain may replace is decided by record, not by pattern: every run writes a
manifest, :data:`MANIFEST` (``.tiltgain-manifest.json``), into the folder it publishes, naming
exactly the files it wrote there (with their size and SHA-256). A later run replaces an
existing folder only if it is empty, or if every entry in it is a plain file named in that
manifest (or the manifest itself). Anything else (a file the manifest does not name, a
subfolder, a symbolic link, a folder without a manifest or with one that cannot be read) is
refused with exit 2 naming the entry, so ``--out ~`` cannot delete a home folder, and a
``README.md``, ``notes.txt`` or ``schedule.txt`` of the user's is never removed with an old
output, whatever its name.

The same record decides what is removed when a folder is replaced (:func:`remove_recorded`):
the files its manifest names, and nothing else.

This module holds that rule and the names of the hidden folders next to ``--out``
(:func:`sibling_name`); :mod:`.publish` applies the rule before and after a run.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ...errors import OutputError

__all__ = ["MANIFEST", "check_out", "out_error", "read_manifest", "write_manifest",
           "remove_recorded", "sibling_name", "file_sha256"]

MANIFEST = ".tiltgain-manifest.json"
"""The record of what a run wrote into an output folder (hidden, so that it stays out of the
way of the outputs; a copy of the outputs without it is not replaced by a later run)."""
_FORMAT = "tiltgain-manifest 1"
_MAX_MANIFEST = 4_000_000
"""Largest manifest read [bytes] (a folder of a thousand files needs about 150 kB)."""
_SHOW = 120
_NAME_ROOM = 160
"""Longest ``--out`` name [bytes] kept verbatim in a hidden sibling's name: a longer one is
cut and ends in a digest of the whole, so a sibling name fits in 255 bytes for every legal
folder name."""


def out_error(out_dir: Path, problem: str) -> OutputError:
    """The error naming ``--out`` (shortened to 120 characters) and ``problem``."""
    text = str(out_dir)
    if len(text) > _SHOW:
        text = text[:_SHOW] + "..."
    return OutputError(f"--out {text}", problem)


def sibling_name(out_dir: Path, kind: str) -> str:
    """The name of a hidden folder or file next to ``out_dir``: ``.<name>.<kind>``.

    A name longer than 160 bytes is cut at a character boundary and given the first 16 hex
    digits of its SHA-256, ``.<first bytes>~<digest>.<kind>``, so the result fits the 255
    bytes a file name may have, whatever the folder's (legal) name.
    """
    name = out_dir.name
    raw = os.fsencode(name)
    if len(raw) > _NAME_ROOM:
        cut = os.fsdecode(raw[:96].decode("utf-8", errors="ignore").encode())
        name = f"{cut}~{hashlib.sha256(raw).hexdigest()[:16]}"
    return f".{name}.{kind}"


def file_sha256(path: Path) -> tuple[int, str]:
    """(size [bytes], SHA-256 hex) of a file, read in blocks."""
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        while True:
            block = fh.read(1 << 20)
            if not block:
                break
            size += len(block)
            h.update(block)
    return size, h.hexdigest()


def write_manifest(folder: Path, names: Iterable[str]) -> None:
    """Record the files ``names`` of ``folder`` (each a plain file there) in its manifest."""
    files: dict[str, Any] = {}
    for name in sorted(set(names)):
        size, digest = file_sha256(folder / name)
        files[name] = {"bytes": size, "sha256": digest}
    text = json.dumps({"format": _FORMAT, "files": files}, indent=1, sort_keys=True) + "\n"
    with open(folder / MANIFEST, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def read_manifest(folder: Path) -> dict[str, Any] | None:
    """The files a folder's manifest records (name -> {bytes, sha256}); None when it has no
    manifest or one that is not a tiltgain manifest (too large, not JSON, another format)."""
    path = folder / MANIFEST
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_size > _MAX_MANIFEST:
            return None
        with os.fdopen(fd, "rb", closefd=False) as fh:
            raw = fh.read(_MAX_MANIFEST + 1)
    except OSError:
        return None
    finally:
        os.close(fd)
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != _FORMAT or \
            not isinstance(doc.get("files"), dict):
        return None
    return doc["files"]


def remove_recorded(folder: Path) -> bool:
    """Remove the files ``folder``'s manifest records, the manifest, then the folder if that
    left it empty; anything else stays. True when the folder is gone."""
    recorded = read_manifest(folder) or {}
    for name in recorded:
        if not isinstance(name, str) or "/" in name or name in ("", ".", ".."):
            continue
        path = folder / name
        try:
            if stat.S_ISREG(os.lstat(path).st_mode):
                os.unlink(path)
        except OSError:
            pass
    try:
        os.unlink(folder / MANIFEST)
    except OSError:
        pass
    try:
        os.rmdir(folder)
    except OSError:
        return False
    return True


def check_out(out_dir: str | Path,
              reads: Iterable[tuple[str, str | Path | None]] = ()) -> Path:
    """Check an output folder before anything is computed; returns the folder to write.

    The folder may be absent (its nearest existing parent must be a writable folder), empty,
    or an output folder tiltgain wrote (see the module docstring). A symbolic link to a
    folder is followed; a dangling link, a file, the current folder or one of its parents is
    refused, and so is a folder that holds a file the run reads (``reads``): replacing the
    folder would remove it.

    Parameters
    ----------
    out_dir : str or Path
        The ``--out`` folder.
    reads : iterable of (str, path or None)
        Every file the run reads, each with the option or argument that names it (e.g.
        ``("--schedule", path)``); None entries are skipped. A vehicle file is given with
        the bases of its ``extends:`` chain (:meth:`tiltgain.config.Config.files`), a study
        file with the files it names
        (:func:`tiltgain.io.inputs.study_file.study_files`), so the workflows check
        ``out`` once their inputs are read.

    Raises
    ------
    OutputError
        Naming ``--out`` and the problem (exit 2).
    """
    out_dir = Path(out_dir)
    if "\x00" in str(out_dir) or not str(out_dir).strip():
        raise out_error(out_dir, "is not a usable folder name")
    try:
        if len(os.fsencode(out_dir.name)) > 255:
            raise out_error(out_dir, "has a name longer than 255 bytes, which no file system "
                                     "takes")
        if out_dir.is_symlink():
            try:
                os.stat(out_dir)
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    raise out_error(out_dir, "is a symbolic link that leads back to itself "
                                             "(a loop of links)") from None
                raise out_error(out_dir, f"is a symbolic link to {os.readlink(out_dir)}, "
                                         "which does not exist") from None
            out_dir = Path(os.path.realpath(out_dir))
        if out_dir.exists() and not out_dir.is_dir():
            raise out_error(out_dir, "exists and is not a folder")
        absolute = Path(os.path.abspath(out_dir))
        cwd = Path(os.getcwd())
        if absolute == cwd or absolute in cwd.parents or absolute.parent == absolute:
            raise out_error(out_dir, "is the current folder or one of its parents; name a "
                                     "folder for the results, e.g. --out results")
        parent = absolute.parent
        while not parent.exists():
            if parent.is_symlink():
                raise out_error(out_dir, f"{parent} is a dangling symbolic link")
            parent = parent.parent
        if not parent.is_dir():
            raise out_error(out_dir, f"{parent} is not a folder")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise out_error(out_dir, f"cannot write in {parent} (permission denied)")
        if out_dir.is_dir():
            problem = _reads_problem(out_dir, reads) or replace_problem(out_dir)
            if problem:
                raise out_error(out_dir, problem)
    except OSError as exc:
        raise out_error(out_dir, f"cannot be used ({exc.strerror or exc})") from None
    return out_dir


def _reads_problem(folder: Path, reads: Iterable[tuple[str, str | Path | None]],
                   ) -> str | None:
    """Which of the files the run reads ``folder`` holds (at any depth, links followed), if
    any: replacing the folder would remove it."""
    inside = os.path.realpath(folder)
    for label, path in reads:
        if path is None:
            continue
        real = os.path.realpath(path)
        if os.path.commonpath([inside, real]) == inside:
            return (f"holds {label} {str(path)[:_SHOW]}, which this run reads, and would be "
                    "replaced as a whole: choose another --out, or move that file out of it")
    return None


def replace_problem(folder: Path) -> str | None:
    """Why ``folder`` may not be replaced as a whole, or None when it may (empty, or every
    entry a plain file its manifest records)."""
    with os.scandir(folder) as it:
        entries = sorted((e for e in it), key=lambda e: e.name)
    if not entries:
        return None
    recorded = read_manifest(folder)
    advice = "it would be replaced as a whole: choose another --out, or remove "
    if recorded is None:
        names = [e.name for e in entries if e.name != MANIFEST]
        first = names[0][:60] if names else MANIFEST
        return (f"holds '{first}' but no record that tiltgain wrote it ({MANIFEST} is "
                "missing or unreadable), so it is not taken for an output folder; "
                f"{advice}what you keep in it")
    for entry in entries:
        if entry.name == MANIFEST:
            continue
        if entry.is_symlink() or entry.is_dir(follow_symlinks=False):
            what = "a symbolic link" if entry.is_symlink() else "a folder"
            return f"holds {what} '{entry.name[:60]}' that tiltgain did not write; {advice}it"
        if entry.name not in recorded:
            return (f"holds '{entry.name[:60]}', which tiltgain did not write there (it is "
                    f"not in {MANIFEST}); {advice}that file")
    return None
