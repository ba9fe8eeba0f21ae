"""One reader per table format (:data:`EXTRACTORS`: csv, h, json, c (the schedule_cal.h/.c pair
read as one text), dcm, cdfx, a2l; the MAT-file by its bytes), and :func:`extract_files`, which
reads the files of one format together: schedule.csv's provenance and table-level values come
from its sidecar schedule.meta.json, the C pair's macros from schedule_cal.h
(:data:`~tiltgain.io.formats.tables.FORMAT_FILES`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

from ...design.drift import TABLE_ROW
from ...errors import ConfigError
from .calibration_values import (
    _extract_a2l,
    extract_cdfx,
    extract_dcm,
    extract_header,
    extract_mat,
    extract_numbers,
)
from .table_values import Extractor, TableValues, extract_csv, extract_json, extract_meta
from .tables import FILE_NAMES, FORMAT_FILES

__all__ = ["EXTRACTORS", "extract", "extract_files", "format_of"]

EXTRACTORS: dict[str, Extractor] = {"csv": extract_csv, "h": extract_header,
                                    "json": extract_json, "c": extract_header,
                                    "dcm": extract_dcm, "cdfx": extract_cdfx,
                                    "a2l": _extract_a2l}
"""Format name (as in :data:`tiltgain.io.formats.tables.FILE_NAMES`) -> its extractor."""


def extract(fmt: str, text: str, source: str) -> TableValues:
    """The values of a table file of format ``fmt`` (fallback: :func:`extract_numbers`)."""
    extractor = EXTRACTORS.get(fmt)
    if extractor is None:
        return extract_numbers(text, source, fmt)
    return replace(extractor(text, source), format=fmt)


def _in_pair(exc: ConfigError, source: str, header_lines: int) -> ConfigError:
    """``exc`` raised on the C pair read as one text (schedule_cal.h, then schedule_cal.c as
    ``source``), naming the file and line it is in."""
    match = re.fullmatch(re.escape(source) + r":(\d+)(:\d+)?", exc.source)
    if match is None:
        return exc
    line, column = int(match.group(1)), match.group(2) or ""
    where = (f"{Path(source).with_name('schedule_cal.h')}:{line}{column}" if line <= header_lines
             else f"{source}:{line - header_lines}{column}")
    return ConfigError(where, exc.key, exc.problem)


def extract_files(fmt: str, files: Mapping[str, str | bytes], source: str) -> TableValues:
    """The values of the files of one format, ``{file name: text}`` (FORMAT_FILES[fmt]; the
    MAT-file's bytes).

    The main file (:data:`~tiltgain.io.formats.tables.FILE_NAMES`) must be there; the others are
    read when present: schedule.meta.json gives schedule.csv its provenance and the values
    of the whole table; schedule_cal.h is read before schedule_cal.c (its macros and row
    comments).
    """
    main = FILE_NAMES[fmt]
    data = files[main]
    if isinstance(data, bytes):
        if fmt != "mat":
            raise ConfigError(source, "", f"is binary; a {fmt} table is text")
        return extract_mat(data, source)
    # Values are read line by line whatever the line ends (CRLF from a checkout with
    # core.autocrlf); the bytes themselves are compared elsewhere.
    text = data.replace("\r\n", "\n")
    if fmt == "c" and isinstance(header := files.get("schedule_cal.h"), str):
        header = header.replace("\r\n", "\n")
        try:
            return extract(fmt, header + "\n" + text, source)
        except ConfigError as exc:
            raise _in_pair(exc, source, header.count("\n") + 1) from None
    values = extract(fmt, text, source)
    if fmt == "csv" and isinstance(sidecar := files.get("schedule.meta.json"), str):
        meta_source = str(Path(source).with_name("schedule.meta.json")) \
            if source.endswith(main) else f"{source} sidecar"
        meta = extract_meta(sidecar, meta_source)
        rows = dict(values.rows)
        if meta.rows:
            rows[TABLE_ROW] = {**rows.get(TABLE_ROW, {}), **meta.rows[TABLE_ROW]}
        values = replace(values, digest=meta.digest, version=meta.version,
                         overrides=meta.overrides, rows=rows, settings=meta.settings)
    return values


def format_of(path: str | Path) -> str | None:
    """The table format of a file: by its name in FORMAT_FILES (schedule.meta.json is csv's,
    schedule_cal.h is c's), else by its extension."""
    name = Path(path).name
    for fmt, names in FORMAT_FILES.items():
        if name in names:
            return fmt
    suffix = Path(path).suffix.lstrip(".").lower()
    return suffix if suffix in FILE_NAMES else None
