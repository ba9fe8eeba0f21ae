"""Reading the values back out of a committed look-up table, one extractor per format.

``tiltgain check`` (:func:`tiltgain.workflows.check.check_tables`) renders the fresh files of
each format present with :func:`tiltgain.io.formats.tables.outputs` and reads the committed
files and the fresh texts with the same extractor, so that both sides are read alike
(the same columns, the same 6 significant digits) and compared value by value whatever the
layout. Each format has one extractor in :data:`EXTRACTORS`: csv, h, json, c (the
schedule_cal.h/.c pair read as one text), dcm and cdfx. A format without one (a2l, whose
fragment holds no values of its own) falls back to :func:`extract_numbers`, which compares
every number of the file in order.

A format may write several files (:data:`~tiltgain.io.formats.tables.FORMAT_FILES`);
:func:`extract_files` reads them together: schedule.csv's provenance and table-level values
come from its sidecar schedule.meta.json, the C pair's macros from schedule_cal.h.

Every extractor returns a :class:`TableValues`: the digest of the vehicle file the table was
made from, the command-line overrides it was made with (both from its provenance), the tool
version, and ``{row: {column: value}}`` with rows keyed by speed [km/h] as the table prints
it, plus a ``"(table)"`` row for values of the whole table.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ...design.drift import TABLE_ROW
from ...design.sweep import COLUMNS
from ...errors import ConfigError
from .tables import FILE_NAMES, FORMAT_FILES
from .text import number

__all__ = ["TableValues", "EXTRACTORS", "extract", "extract_files", "format_of",
           "extract_csv", "extract_meta", "extract_header", "extract_json", "extract_dcm",
           "extract_cdfx", "extract_numbers", "parse_overrides"]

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
    overrides: dict[str, str] | None = None
    """The command-line overrides it was made with (``{}``: none), None if it does not say."""


Extractor = Callable[[str, str], TableValues]

_OVERRIDE_SPLIT = re.compile(r",\s+(?=[A-Za-z_]\w*\.\w+=)")
_OVERRIDES_MACRO = re.compile(r'^#define\s+TILTGAIN_OVERRIDES\s+"((?:[^"\\]|\\.)*)"', re.M)
_OVERRIDES_LINE = re.compile(r"^\W{0,3}overrides:\s*(.*?)\s*(?:\*/|-->)?\s*$", re.M)


def parse_overrides(text: str) -> dict[str, str]:
    """``key=value, key=value`` (or ``none``) as
    :func:`~tiltgain.io.formats.provenance.overrides_text` writes it -> ``{key: value}``."""
    text = text.strip()
    if not text or text == "none":
        return {}
    out = {}
    for item in _OVERRIDE_SPLIT.split(text):
        key, _, value = item.partition("=")
        out[key.strip()] = value.strip()
    return out


def _line_overrides(text: str) -> dict[str, str] | None:
    """The overrides a text table records: its TILTGAIN_OVERRIDES macro, an ``overrides:``
    comment line, or the ``overrides ...`` item of its provenance line (absent there: none)."""
    macro = _OVERRIDES_MACRO.search(text)
    if macro:
        return parse_overrides(re.sub(r"\\(.)", r"\1", macro.group(1)))
    line = _OVERRIDES_LINE.search(text)
    if line:
        return parse_overrides(line.group(1))
    for candidate in text.splitlines():
        if _CONFIG_DIGEST.search(candidate):
            for item in html.unescape(candidate).split("; "):
                if item.startswith("overrides "):
                    return parse_overrides(item.removeprefix("overrides ").rstrip(". "))
            return {}
    return None


def _provenance(text: str) -> tuple[str | None, str | None]:
    digest = _CONFIG_DIGEST.search(text) or _DIGEST.search(text)
    version = _VERSION.search(text)
    return (digest.group(1) if digest else None, version.group(1) if version else None)


def _json_overrides(doc: Mapping[str, object]) -> dict[str, str] | None:
    value = doc.get("overrides")
    if isinstance(value, dict):
        return {str(k): str(v) for k, v in value.items()}
    return None


def _value(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text.strip()


def _row_key(value: float | str) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)  # refused by _check_finite, which names the file and column
    return number(value) if isinstance(value, float) else str(value)


def _check_finite(values: TableValues, source: str) -> TableValues:
    """Refuse a table holding NaN or inf: tiltgain never writes one, so the file was edited
    (or is not tiltgain's); exit 2 naming the file, the row and the column."""
    for key, row in values.rows.items():
        for column, value in row.items():
            if isinstance(value, float) and not math.isfinite(value):
                where = "" if key == TABLE_ROW or key.startswith("(") else f"row {key} km/h: "
                raise ConfigError(source, column, f"{where}holds a non-finite value "
                                  f"({value}); tiltgain never writes one")
    return values


def extract_csv(text: str, source: str) -> TableValues:
    """schedule.csv: a header, one row per speed (``speed_kmh``).

    Plain CSV holds no provenance (that is in the sidecar, :func:`extract_meta`); a file of
    an earlier version with ``#`` comment lines gives it from them.
    """
    comments = "\n".join(line for line in text.splitlines() if line.startswith("#"))
    digest, version = _provenance(comments)
    overrides = _line_overrides(comments) if comments else None
    body = [line for line in text.splitlines() if line and not line.startswith("#")]
    reader = csv.DictReader(io.StringIO("\n".join(body)))
    if not reader.fieldnames or "speed_kmh" not in reader.fieldnames:
        raise ConfigError(source, "", "not a tiltgain table: no speed_kmh column")
    rows: dict[str, dict[str, float | str]] = {}
    for record in reader:
        values = {k: _value(v or "") for k, v in record.items() if k is not None}
        rows[_row_key(values["speed_kmh"])] = values
    return TableValues("csv", digest, version, rows, overrides)


def _load_json(text: str, source: str) -> dict[str, Any]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{source}:{exc.lineno}", "", f"not valid JSON: {exc.msg}") from None
    if not isinstance(doc, dict):
        raise ConfigError(source, "", "not a tiltgain file: not a JSON object")
    return doc


def _table_level(doc: Mapping[str, object]) -> dict[str, float | str]:
    """Values of the whole table in a JSON document (schedule.json or its CSV's sidecar)."""
    out: dict[str, float | str] = {}
    for key in ("all_ok", "frequencies", "infeasible_policy"):
        value = doc.get(key)
        if isinstance(value, (int, float)):
            out[key] = float(value)
        elif isinstance(value, str):
            out[key] = value
    between = doc.get("between_breakpoints")
    if isinstance(between, dict) and isinstance(between.get("passes"), bool):
        out["between_breakpoints.passes"] = str(between["passes"])
    statuses = doc.get("statuses")
    if isinstance(statuses, dict):
        out.update({f"statuses.{k}": float(v) for k, v in sorted(statuses.items())
                    if isinstance(v, (int, float))})
    return out


def extract_meta(text: str, source: str) -> TableValues:
    """schedule.meta.json, the sidecar of schedule.csv: its provenance (digest, version,
    overrides) and the values of the whole table (all_ok, the policy, the status counts,
    whether the check between breakpoints passes) as the ``"(table)"`` row."""
    doc = _load_json(text, source)
    if "config_sha256" not in doc:
        raise ConfigError(source, "config_sha256", "missing: not the sidecar of a tiltgain "
                          "schedule.csv")
    digest, version = doc.get("config_sha256"), doc.get("version")
    table = _table_level(doc)
    return TableValues("csv", digest if isinstance(digest, str) else None,
                       version if isinstance(version, str) else None,
                       {TABLE_ROW: table} if table else {}, _json_overrides(doc))


_ARRAY = re.compile(r"(?:static\s+const|TILTGAIN_CAL_QUALIFIER)\s+(?:unsigned\s+)?\w+\s+(\w+)"
                    r"\s*\[[^\]]*\]\s*=\s*\{([^}]*)\}", re.S)
_DEFINE = re.compile(r"^#define\s+(\w+)\s+(-?[\d.eE+-]+)\s*$", re.M)
_STATUS = re.compile(r"^\s*\*\s+(-?[\d.eE+-]+)\s+km/h\s+K_dtheta\s+\S+\s+(\S+)\s*$", re.M)
_C_NAMES = {name.lower(): name for name in COLUMNS}


def extract_header(text: str, source: str) -> TableValues:
    """schedule.h: the ``static const`` arrays, the ``#define``s and the row comments.

    Also the calibration pair (format ``c``): schedule_cal.h followed by schedule_cal.c, whose
    arrays are ``TILTGAIN_CAL_QUALIFIER`` ones. An array ``tiltgain_k_dtheta`` is the column
    ``K_dtheta`` (the table's column of that name, case aside); ``tiltgain_status`` is
    ``status_code``; arrays of other names keep their name. Rows are keyed by the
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
        column = "status_code" if column == "status" else _C_NAMES.get(column.lower(), column)
        arrays[column] = values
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
    return TableValues("h", digest, version, rows, _line_overrides(text))


def extract_json(text: str, source: str) -> TableValues:
    """schedule.json: its ``rows`` (keyed by ``speed_kmh``) and the top-level ``all_ok``."""
    doc = _load_json(text, source)
    if not isinstance(doc.get("rows"), list):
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
    table = _table_level(doc)
    if table:
        rows[TABLE_ROW] = table
    digest = doc.get("config_sha256")
    version = doc.get("version")
    return TableValues("json", digest if isinstance(digest, str) else None,
                       version if isinstance(version, str) else None, rows,
                       _json_overrides(doc))


def _curve_rows(axis: list[float], curves: Mapping[str, list[float]], prefix: str,
                source: str) -> dict[str, dict[str, float | str]]:
    """Curves over the speed axis -> ``{speed: {column: value}}`` (names without prefix)."""
    rows: dict[str, dict[str, float | str]] = {_row_key(v): {"speed_kmh": v} for v in axis}
    keys = list(rows)
    for name, values in curves.items():
        column = name.removeprefix(prefix)
        column = "status_code" if column == "status" else _C_NAMES.get(column.lower(), column)
        if len(values) != len(axis):
            raise ConfigError(source, name, f"has {len(values)} values for {len(axis)} speeds")
        for key, value in zip(keys, values, strict=True):
            rows[key][column] = value
    return rows


_DCM_BLOCK = re.compile(r"^(STUETZSTELLENVERTEILUNG|GRUPPENKENNLINIE|KENNLINIE)\s+(\S+)[^\n]*\n"
                        r"(.*?)^END\s*$", re.M | re.S)


def extract_dcm(text: str, source: str) -> TableValues:
    """schedule.dcm (DCM 2.0): the speed axis (``STUETZSTELLENVERTEILUNG ..speed_kmh``) and
    each curve's ``WERT`` values, a curve ``<prefix>k_dtheta`` being the column K_dtheta."""
    digest, version = _provenance(text)
    axis: list[float] | None = None
    prefix = ""
    curves: dict[str, list[float]] = {}
    for kind, name, body in _DCM_BLOCK.findall(text):
        numbers: dict[str, list[float]] = {"ST/X": [], "WERT": []}
        for line in body.splitlines():
            head, _, rest = line.strip().partition(" ")
            if head in numbers:
                try:
                    numbers[head] += [float(x) for x in rest.split()]
                except ValueError:
                    raise ConfigError(source, name, "holds a value that is not a number") \
                        from None
        if kind == "STUETZSTELLENVERTEILUNG":
            if name.endswith("speed_kmh"):
                axis, prefix = numbers["ST/X"], name.removesuffix("speed_kmh")
        else:
            curves[name] = numbers["WERT"]
    if axis is None:
        raise ConfigError(source, "", "not a tiltgain DCM: no ...speed_kmh axis")
    return TableValues("dcm", digest, version, _curve_rows(axis, curves, prefix, source),
                       _line_overrides(text))


def extract_cdfx(text: str, source: str) -> TableValues:
    """schedule.cdfx (CDF 2.0): the ``COM_AXIS`` instance ``..speed_kmh`` and each ``CURVE``
    instance's physical values."""
    import xml.etree.ElementTree as ET

    digest, version = _provenance(text)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ConfigError(source, "", f"not valid XML: {exc}") from None
    axis: list[float] | None = None
    prefix = ""
    curves: dict[str, list[float]] = {}
    for inst in root.iter("SW-INSTANCE"):
        name = (inst.findtext("SHORT-NAME") or "").strip()
        category = (inst.findtext("CATEGORY") or "").strip()
        cont = inst.find("SW-VALUE-CONT/SW-VALUES-PHYS")
        try:
            values = [float((v.text or "").strip()) for v in cont.iter("V")] \
                if cont is not None else []
        except ValueError:
            raise ConfigError(source, name, "holds a value that is not a number") from None
        if category == "COM_AXIS" and name.endswith("speed_kmh"):
            axis, prefix = values, name.removesuffix("speed_kmh")
        elif category == "CURVE":
            curves[name] = values
    if axis is None:
        raise ConfigError(source, "", "not a tiltgain CDFX: no ...speed_kmh COM_AXIS")
    return TableValues("cdfx", digest, version, _curve_rows(axis, curves, prefix, source),
                       _line_overrides(text))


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
        if "sha256" in line or "tiltgain " in line or "overrides" in line:
            continue
        for match in _NUMBER.finditer(line):
            count += 1
            values[f"number {count}"] = float(match.group(0))
    return TableValues(fmt, digest, version, {"(all numbers)": values}, _line_overrides(text))


EXTRACTORS: dict[str, Extractor] = {"csv": extract_csv, "h": extract_header,
                                    "json": extract_json, "c": extract_header,
                                    "dcm": extract_dcm, "cdfx": extract_cdfx}
"""Format name (as in :data:`tiltgain.io.formats.tables.FILE_NAMES`) -> its extractor."""


def extract(fmt: str, text: str, source: str) -> TableValues:
    """The values of a table file of format ``fmt`` (fallback: :func:`extract_numbers`)."""
    extractor = EXTRACTORS.get(fmt)
    if extractor is None:
        return _check_finite(extract_numbers(text, source, fmt), source)
    return _check_finite(extractor(text, source), source)


def extract_files(fmt: str, files: Mapping[str, str], source: str) -> TableValues:
    """The values of the files of one format, ``{file name: text}`` (FORMAT_FILES[fmt]).

    The main file (:data:`~tiltgain.io.formats.tables.FILE_NAMES`) must be there; the others are
    read when present: schedule.meta.json gives schedule.csv its provenance and the values
    of the whole table; schedule_cal.h is read before schedule_cal.c (its macros and row
    comments).
    """
    main = FILE_NAMES[fmt]
    text = files[main]
    if fmt == "c" and "schedule_cal.h" in files:
        text = files["schedule_cal.h"] + "\n" + text
    values = extract(fmt, text, source)
    if fmt == "csv" and "schedule.meta.json" in files:
        meta_source = str(Path(source).with_name("schedule.meta.json")) \
            if source.endswith(main) else f"{source} sidecar"
        meta = _check_finite(extract_meta(files["schedule.meta.json"], meta_source),
                             meta_source)
        rows = dict(values.rows)
        if meta.rows:
            rows[TABLE_ROW] = {**rows.get(TABLE_ROW, {}), **meta.rows[TABLE_ROW]}
        values = replace(values, digest=meta.digest, version=meta.version,
                         overrides=meta.overrides, rows=rows)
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
