"""The committed look-up tables ``tiltgain check`` compares: which files, and their texts.

:func:`committed_files` finds the table formats present in a folder (or names the format of
one file); :func:`read_committed` reads the files of one format. Their values are read out of
the texts by :mod:`tiltgain.io.formats.table_readers`.
"""

from __future__ import annotations

from pathlib import Path

from ...errors import ConfigError
from ..formats.table_readers import format_of
from ..formats.tables import DEFAULT_FORMATS, FILE_NAMES, FORMAT_FILES

__all__ = ["committed_files", "read_committed", "MAX_TABLE_BYTES"]

MAX_TABLE_BYTES = 8 * 1024 * 1024
"""The largest committed table file ``check`` reads."""


def committed_files(against: Path, update: bool) -> list[tuple[str, Path]]:
    """The (format, main file) of each committed table to check (or, with update, to write).

    A folder: every format whose main file (FILE_NAMES) is in it; with ``update``, a new or
    empty folder gets the formats ``tiltgain sweep`` writes by default. A file: its format
    (a companion such as schedule.meta.json stands for its format's main file; a main file by
    another name, such as clever_gains.h, is read as that format's main file).

    Raises
    ------
    ConfigError
        Naming ``--against``, when it is no table, does not exist or holds none.
    """
    if against.is_file():
        fmt = format_of(against)
        if fmt is None:
            raise ConfigError(f"--against {against}", "", "is not a table tiltgain writes "
                              f"({', '.join(FILE_NAMES.values())})")
        if against.name in FORMAT_FILES[fmt]:   # a file of the format, by its own name
            return [(fmt, against.with_name(FILE_NAMES[fmt]))]
        return [(fmt, against)]                  # a main file by another name: that one
    if against.is_dir():
        found = [(fmt, against / name) for fmt, name in FILE_NAMES.items()
                 if (against / name).is_file()]
        if found:
            return found
    elif against.exists() or not update:
        raise ConfigError(f"--against {against}", "", "no such file or directory")
    if update:
        return [(fmt, against / FILE_NAMES[fmt]) for fmt in DEFAULT_FORMATS]
    raise ConfigError(f"--against {against}", "", "holds no table ("
                      f"{', '.join(FILE_NAMES.values())}); write them with --update")


def read_committed(fmt: str, main: Path) -> tuple[dict[str, str | bytes], tuple[str, ...]]:
    """The texts of the committed files of one format beside ``main`` (a MAT-file's bytes),
    and the names missing.

    The main file must be readable (else ConfigError); a missing companion (schedule.meta.json,
    schedule_cal.h) is only reported.
    """
    texts: dict[str, str | bytes] = {}
    missing = []
    for name in FORMAT_FILES[fmt]:
        path = main if name == FILE_NAMES[fmt] else main.with_name(name)
        if name != FILE_NAMES[fmt] and not path.is_file():
            missing.append(name)
            continue
        try:
            if path.stat().st_size > MAX_TABLE_BYTES:
                raise ConfigError(str(path), "", f"is {path.stat().st_size} bytes; a committed "
                                  f"table has at most {MAX_TABLE_BYTES}")
            # bytes as they are (no newline translation): check compares them exactly
            data = path.read_bytes()
            texts[name] = data if name.endswith(".mat") else data.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(str(path), "", f"cannot be read ({exc})") from None
    return texts, tuple(missing)
