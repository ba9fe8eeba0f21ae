"""The ``--out`` folder: checked before anything is computed, replaced only if it is tiltgain's.

An existing ``--out`` folder is replaced only if it looks like an output folder: no
subfolders but those tiltgain makes (:data:`OUTPUT_FOLDERS`), and only files tiltgain writes
(:data:`OUTPUT_SUFFIXES` and :data:`OUTPUT_NAMES`). Anything else is refused (exit 2), so that
``--out ~`` cannot delete a home folder, and a README.md or notes.txt of the user's is never
removed with an old output. This module holds that rule and nothing else; :mod:`.publish`
applies it before and after a run.
"""

from __future__ import annotations

import fnmatch
import os
from pathlib import Path

from ...errors import OutputError

__all__ = ["OUTPUT_SUFFIXES", "OUTPUT_NAMES", "OUTPUT_FOLDERS", "check_out", "out_error"]

OUTPUT_SUFFIXES = (".csv", ".json", ".h", ".c", ".png", ".txt", ".md", ".dcm", ".cdfx",
                   ".a2l", ".mat")
"""Suffixes of the files an output folder may hold for tiltgain to replace it."""

OUTPUT_NAMES = ("schedule.*", "schedule_cal.*", "bode.*", "bode_*kmh.png", "timeseries.*",
                "metrics.json", "simulation.png", "compare.*", "compare_*.png", "chirps.*",
                "fit.json", "fit_*.png", "chirp_*.png", "tilt_fit.png", "robust.*",
                "sensitivity.*", "study.*", "checks.png")
"""Names (glob patterns) of the files tiltgain writes; an output folder holds nothing else.
(``compare.*`` also covers the ``compare.csv`` that ``compare-models`` wrote before its table
was named ``chirps.csv``.)"""

OUTPUT_FOLDERS = (".tiltgain-chunks",)
"""Subfolders tiltgain itself makes in an output folder (the finished chunks of a study)."""

_SHOW = 120


def out_error(out_dir: Path, problem: str) -> OutputError:
    """The error naming ``--out`` (shortened to 120 characters) and ``problem``."""
    text = str(out_dir)
    if len(text) > _SHOW:
        text = text[:_SHOW] + "..."
    return OutputError(f"--out {text}", problem)


def check_out(out_dir: str | Path) -> Path:
    """Check an output folder before anything is computed; returns the folder to write.

    The folder may be absent (its nearest existing parent must be a writable folder) or an
    existing output folder (see the module docstring). A symbolic link to a folder is
    followed; a dangling link, a file, the current folder or one of its parents is refused.

    Raises
    ------
    OutputError
        Naming ``--out`` and the problem (exit 2).
    """
    out_dir = Path(out_dir)
    if "\x00" in str(out_dir) or not str(out_dir).strip():
        raise out_error(out_dir, "is not a usable folder name")
    try:
        if out_dir.is_symlink():
            if not out_dir.exists():
                raise out_error(out_dir, f"is a symbolic link to {os.readlink(out_dir)}, "
                                         "which does not exist")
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
            _check_replaceable(out_dir)
    except OSError as exc:
        raise out_error(out_dir, f"cannot be used ({exc.strerror or exc})") from None
    return out_dir


def _check_replaceable(out_dir: Path) -> None:
    """Refuse to replace a folder that holds what tiltgain does not write."""
    for item in sorted(out_dir.iterdir()):
        if item.is_dir() and not item.is_symlink() and item.name in OUTPUT_FOLDERS:
            continue
        if item.is_dir() and not item.is_symlink():
            raise out_error(out_dir, f"holds a folder '{item.name[:60]}', so it is not a "
                                     "tiltgain output folder; it would be replaced as a "
                                     "whole: choose another --out or empty it")
        if item.suffix.lower() not in OUTPUT_SUFFIXES or not any(
                fnmatch.fnmatchcase(item.name, pattern) for pattern in OUTPUT_NAMES):
            raise out_error(out_dir, f"holds '{item.name[:60]}', which tiltgain does not "
                                     "write; the folder would be replaced as a whole: choose "
                                     "another --out or remove that file")
