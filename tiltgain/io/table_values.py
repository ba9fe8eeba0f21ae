"""Reading the values back out of a committed look-up table, one extractor per format.

``tiltgain check`` renders a fresh table with the writer of each format present
(:data:`tiltgain.io.tables.WRITERS`) and reads both the committed file and the fresh text with
the same extractor, so a table is compared value by value whatever its layout. Each format
registers one extractor in :data:`EXTRACTORS` (``register_extractor``); adding a format (DCM,
CDFX, ...) is one entry. A format without an extractor falls back to :func:`extract_numbers`,
which compares every number of the file in order.

Every extractor returns a :class:`TableValues`: the digest of the vehicle file the table was
made from (from its provenance line), the tool version, and ``{row: {column: value}}`` with
rows keyed by speed [km/h] as the table prints it, plus a ``"(table)"`` row for values of
the whole table.
"""

from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..design.drift import TABLE_ROW
from ..design.sweep import COLUMNS
from ..errors import ConfigError
from .tables import FILE_NAMES, number

__all__ = ["TableValues", "EXTRACTORS", "register_extractor", "extract", "format_of",
           "extract_csv", "extract_header", "extract_json", "extract_numbers"]

_CONFIG_DIGEST = re.compile(r"config[ _]sha256\W{0,4}([0-9a-f]{64})")
_DIGEST = re.compile(r"sha256\W{0,4}([0-9a-f]{64})")
_VERSION = re.compile(r"tiltgain[\s\"':,]+(?:version[\s\"':]+)?v?(\d+\.\d+[\w.+-]*)")


@dataclass(frozen=True)
class TableValues:
    """What a table file holds.

    Attributes
    ----------
    format : str
        The format's name (``"csv"``, ``"h"``, ``"json"``, ...).
    digest : str or None
        SHA-256 of the vehicle file it was made from, if the file says.
    version : str or None
        Version of the tool that wrote it, if the file says.
    rows : dict
        ``{row key: {column: value}}``; numbers as float, the rest as text.
    """

    format: str
    digest: str | None
    version: str | None
    rows: dict[str, dict[str, float | str]] = field(default_factory=dict)


Extractor = Callable[[str, str], TableValues]


def _provenance(text: str) -> tuple[str | None, str | None]:
    digest = _CONFIG_DIGEST.search(text) or _DIGEST.search(text)
    version = _VERSION.search(text)
    return (digest.group(1) if digest else None, version.group(1) if version else None)


def _value(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text.strip()


def _row_key(value: float | str) -> str:
    return number(value) if isinstance(value, float) else str(value)


def extract_csv(text: str, source: str) -> TableValues:
    """schedule.csv: ``#`` comment lines, a header, one row per speed (``speed_kmh``)."""
    digest, version = _provenance(text)
    body = [line for line in text.splitlines() if line and not line.startswith("#")]
    reader = csv.DictReader(io.StringIO("\n".join(body)))
    if not reader.fieldnames or "speed_kmh" not in reader.fieldnames:
        raise ConfigError(source, "", "not a tiltgain table: no speed_kmh column")
    rows: dict[str, dict[str, float | str]] = {}
    for record in reader:
        values = {k: _value(v or "") for k, v in record.items() if k is not None}
        rows[_row_key(values["speed_kmh"])] = values
    return TableValues("csv", digest, version, rows)


_ARRAY = re.compile(r"static\s+const\s+\w+\s+(\w+)\s*\[[^\]]*\]\s*=\s*\{([^}]*)\}", re.S)
_DEFINE = re.compile(r"^#define\s+(\w+)\s+(-?[\d.eE+-]+)\s*$", re.M)
_STATUS = re.compile(r"^\s*\*\s+(-?[\d.eE+-]+)\s+km/h\s+K_dtheta\s+\S+\s+(\S+)\s*$", re.M)
_C_NAMES = {name.lower(): name for name in COLUMNS}


def extract_header(text: str, source: str) -> TableValues:
    """schedule.h: the ``static const float`` arrays, the ``#define``s and the row comments.

    An array ``tiltgain_k_dtheta`` is the column ``K_dtheta`` (the table's column of that
    name, case aside); arrays of other names keep their name. Rows are keyed by the
    ``..._speed_kmh`` array; the status comes from the comment listing the rows.
    """
    digest, version = _provenance(text)
    arrays: dict[str, list[float]] = {}
    for name, body in _ARRAY.findall(text):
        items = [item.strip().rstrip("fF") for item in body.split(",") if item.strip()]
        try:
            values = [float(x) for x in items]
        except ValueError:
            raise ConfigError(source, name, "holds a value that is not a number") from None
        column = name.removeprefix("tiltgain_")
        arrays[_C_NAMES.get(column.lower(), column)] = values
    if "speed_kmh" not in arrays:
        raise ConfigError(source, "", "not a tiltgain header: no tiltgain_speed_kmh array")
    speeds = arrays["speed_kmh"]
    rows: dict[str, dict[str, float | str]] = {_row_key(v): {} for v in speeds}
    keys = list(rows)
    for column, values in arrays.items():
        if len(values) != len(speeds):
            raise ConfigError(source, column, f"has {len(values)} values for {len(speeds)} "
                              "speeds")
        for key, value in zip(keys, values, strict=True):
            rows[key][column] = value
    for speed, status in _STATUS.findall(text):
        key = _row_key(float(speed))
        if key in rows:
            rows[key]["status"] = status
    table = {name: float(value) for name, value in _DEFINE.findall(text)}
    if table:
        rows[TABLE_ROW] = dict(table)
    return TableValues("h", digest, version, rows)


def extract_json(text: str, source: str) -> TableValues:
    """schedule.json: its ``rows`` (keyed by ``speed_kmh``) and the top-level ``all_ok``."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{source}:{exc.lineno}", "", f"not valid JSON: {exc.msg}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("rows"), list):
        raise ConfigError(source, "rows", "not a tiltgain table: no list of rows")
    rows: dict[str, dict[str, float | str]] = {}
    for i, record in enumerate(doc["rows"]):
        if not isinstance(record, dict) or "speed_kmh" not in record:
            raise ConfigError(source, f"rows[{i}]", "has no speed_kmh")
        values: dict[str, float | str] = {}
        for k, v in record.items():
            if isinstance(v, bool) or v is None:
                values[k] = str(v)
            elif isinstance(v, (int, float)):
                values[k] = float(v)
            else:
                values[k] = json.dumps(v, sort_keys=True) if not isinstance(v, str) else v
        rows[_row_key(values["speed_kmh"])] = values
    table = {k: float(doc[k]) if isinstance(doc[k], (int, float)) else str(doc[k])
             for k in ("all_ok", "frequencies") if k in doc}
    if table:
        rows[TABLE_ROW] = table
    digest = doc.get("config_sha256")
    version = doc.get("version")
    return TableValues("json", digest if isinstance(digest, str) else None,
                       version if isinstance(version, str) else None, rows)


_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")


def extract_numbers(text: str, source: str, fmt: str = "?") -> TableValues:
    """Any text: every number, in order, outside the lines naming the tool or the digest.

    The fallback for a format without its own extractor: the values are keyed by their place
    (``"number 17"``) in one row; it compares the table but cannot name speeds and columns.
    """
    digest, version = _provenance(text)
    values: dict[str, float | str] = {}
    count = 0
    for line in text.splitlines():
        if "sha256" in line or "tiltgain " in line:
            continue
        for match in _NUMBER.finditer(line):
            count += 1
            values[f"number {count}"] = float(match.group(0))
    return TableValues(fmt, digest, version, {"(all numbers)": values})


EXTRACTORS: dict[str, Extractor] = {"csv": extract_csv, "h": extract_header,
                                    "json": extract_json}
"""Format name (as in :data:`tiltgain.io.tables.FILE_NAMES`) -> its extractor."""


def register_extractor(fmt: str, extractor: Extractor) -> None:
    """Register the extractor of a table format (e.g. ``register_extractor("dcm", ...)``)."""
    EXTRACTORS[fmt] = extractor


def extract(fmt: str, text: str, source: str) -> TableValues:
    """The values of a table file of format ``fmt`` (fallback: :func:`extract_numbers`)."""
    extractor = EXTRACTORS.get(fmt)
    if extractor is None:
        return extract_numbers(text, source, fmt)
    return extractor(text, source)


def format_of(path: str | Path) -> str | None:
    """The table format of a file: by its name in FILE_NAMES, else by its extension."""
    name = Path(path).name
    for fmt, file_name in FILE_NAMES.items():
        if name == file_name:
            return fmt
    suffix = Path(path).suffix.lstrip(".").lower()
    return suffix if suffix in FILE_NAMES else None
