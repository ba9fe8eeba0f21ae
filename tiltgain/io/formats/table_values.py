"""Reading committed look-up tables back for ``tiltgain check``: provenance, values, differences.

``tiltgain check`` (:func:`tiltgain.workflows.check.check_tables`) writes each committed
format's files again with the settings the table records and compares them **byte for byte**
(:func:`line_differences` names the line and both values of every difference). With
``--tolerance`` it compares values instead: the committed files and the fresh texts are read by
the same extractor, so both sides hold the same columns at the same digits. Either way each
committed file is read here first: its provenance (digest, version, overrides, settings) says
whether the table is stale and how to write it again.

Each format has one extractor in :data:`EXTRACTORS`: csv, h, json, c (the schedule_cal.h/.c
pair read as one text), dcm, cdfx and a2l (every number in order: the A2L's values are limits
and sizes). A format may write several files (:data:`~tiltgain.io.formats.tables.FORMAT_FILES`);
:func:`extract_files` reads them together: schedule.csv's provenance and table-level values
come from its sidecar schedule.meta.json, the C pair's macros from schedule_cal.h.

Every reader is strict, because a committed file is input: a number must be a plain decimal
literal (``1_000``, ``0x1p3``, ``1.5.5`` are refused) of at most :data:`MAX_NUMBER_CHARS`
characters and finite, a macro's value a C literal, a JSON number bounded the same way; a bad
one is a ConfigError (exit 2) naming ``file:line:column``, never an internal error.

Every extractor returns a :class:`TableValues`: the digest of the vehicle file the table was
made from, the command-line overrides and the settings it was made with, the tool version, and
``{row: {column: value}}`` with rows keyed by speed [km/h] as the table prints it, plus a
``"(table)"`` row for values of the whole table.
"""

from __future__ import annotations

import csv
import difflib
import html
import io
import json
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ...design.drift import TABLE_ROW
from ...design.feasibility import FEASIBILITY_STATES
from ...design.sweep import COLUMNS
from ...errors import ConfigError
from .matlab import mat_lines, read_mat
from .provenance import TableSettings, parse_settings, settings_from_options
from .tables import FILE_NAMES, FORMAT_FILES
from .text import float_text

__all__ = ["TableValues", "EXTRACTORS", "extract", "extract_files", "format_of",
           "extract_csv", "extract_meta", "extract_header", "extract_json", "extract_dcm",
           "extract_cdfx", "extract_numbers", "extract_mat", "parse_overrides", "parse_number",
           "MAX_NUMBER_CHARS", "LineDifference", "line_differences", "masked_text",
           "file_differences", "feasible_from_values"]

MAX_NUMBER_CHARS = 40
"""The longest number a committed table may hold (tiltgain writes at most 16 characters)."""

_CONFIG_DIGEST = re.compile(r"config[ _]sha256\W{0,4}([0-9a-f]{64})")
_DIGEST = re.compile(r"sha256\W{0,4}([0-9a-f]{64})")
_VERSION = re.compile(r"tiltgain[\s\"':,]+(?:version[\s\"':]+)?v?(\d+\.\d+[\w.+-]*)")
_DECIMAL = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")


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
    overrides : dict or None
        The command-line overrides it was made with (``{}``: none), None if it does not say.
    settings : TableSettings or None
        The settings it was written with (formats, prefixes, NaN row, refine, ...), None if
        it does not say (a table of an earlier version).
    """

    format: str
    digest: str | None
    version: str | None
    rows: dict[str, dict[str, float | str]] = field(default_factory=dict)
    overrides: dict[str, str] | None = None
    settings: TableSettings | None = None


Extractor = Callable[[str, str], TableValues]


def _position(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def _at(source: str, text: str, offset: int) -> str:
    line, col = _position(text, offset)
    return f"{source}:{line}:{col}"


def parse_number(token: str, where: str, what: str = "") -> float:
    """A number of a committed table: a plain decimal literal (sign, digits, point, exponent;
    no ``_``, no hexadecimal, no ``inf``/``nan``) of at most :data:`MAX_NUMBER_CHARS`
    characters, finite as a double.

    Raises
    ------
    ConfigError
        Naming ``where`` (``file:line:column``) and ``what``.
    """
    shown = token if len(token) <= 24 else token[:21] + "..."
    if len(token) > MAX_NUMBER_CHARS:
        raise ConfigError(where, what, f"a number of {len(token)} characters ({shown}); a "
                          f"table's numbers have at most {MAX_NUMBER_CHARS}")
    if not _DECIMAL.fullmatch(token):
        raise ConfigError(where, what, f"{shown!r} is not a number (a decimal literal such "
                          "as 0.391807 or 1e-05)")
    value = float(token)
    if not math.isfinite(value):
        raise ConfigError(where, what, f"{shown} is out of range (not a finite number); "
                          "tiltgain never writes one")
    return value


_OVERRIDE_SPLIT = re.compile(r",\s+(?=[A-Za-z_]\w*\.\w+=)")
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


def _c_unescape(body: str) -> str:
    """The text of a C string literal's body as :func:`~.text.c_string` writes it."""
    raw = bytearray()
    i = 0
    while i < len(body):
        ch = body[i]
        if ch == "\\" and i + 1 < len(body):
            octal = re.match(r"[0-7]{1,3}", body[i + 1:])
            if octal:
                raw.append(int(octal.group(0), 8) & 0xFF)
                i += 1 + len(octal.group(0))
                continue
            raw += body[i + 1].encode("utf-8")
            i += 2
            continue
        raw += ch.encode("utf-8")
        i += 1
    return raw.decode("utf-8", errors="replace")


_OVERRIDES_MACRO = re.compile(r'^#define\s+\w*OVERRIDES\s+"((?:[^"\\]|\\.)*)"', re.M)


def _line_overrides(text: str) -> dict[str, str] | None:
    """The overrides a text table records: its ``<P>OVERRIDES`` macro, an ``overrides:``
    comment line, or the ``overrides ...`` item of its provenance line (absent there: none)."""
    macro = _OVERRIDES_MACRO.search(text)
    if macro:
        return parse_overrides(_c_unescape(macro.group(1)))
    line = _OVERRIDES_LINE.search(text)
    if line:
        return parse_overrides(html.unescape(line.group(1)))
    for candidate in text.splitlines():
        if _CONFIG_DIGEST.search(candidate):
            for item in html.unescape(candidate).split("; "):
                if item.startswith("overrides "):
                    return parse_overrides(item.removeprefix("overrides ").rstrip(". "))
            return {}
    return None


def _text_settings(text: str, source: str) -> TableSettings | None:
    try:
        return parse_settings(text)
    except ValueError as exc:
        offset = text.find("settings: --")
        raise ConfigError(_at(source, text, max(offset, 0)), "settings", str(exc)) from None


def _provenance(text: str) -> tuple[str | None, str | None]:
    digest = _CONFIG_DIGEST.search(text) or _DIGEST.search(text)
    version = _VERSION.search(text)
    return (digest.group(1) if digest else None, version.group(1) if version else None)


def _json_overrides(doc: Mapping[str, object]) -> dict[str, str] | None:
    value = doc.get("overrides")
    if isinstance(value, dict):
        return {str(k): str(v) for k, v in value.items()}
    return None


def _json_settings(doc: Mapping[str, object], text: str, source: str
                   ) -> TableSettings | None:
    value = doc.get("settings")
    if value is None:
        return None
    where = _at(source, text, max(text.find('"settings"'), 0))
    if not isinstance(value, str):
        raise ConfigError(where, "settings", "must be the options text tiltgain writes")
    try:
        return settings_from_options(value.split())
    except ValueError as exc:
        raise ConfigError(where, "settings", str(exc)) from None


def _row_key(value: float | str) -> str:
    return float_text(value) if isinstance(value, float) else str(value)


def _float_like(cell: str) -> bool:
    """True when Python would read the text as a float (``inf``, ``nan``, ``1_0``)."""
    try:
        float(cell)
    except ValueError:
        return False
    return True


def extract_csv(text: str, source: str) -> TableValues:
    """schedule.csv: a header, one row per speed (``speed_kmh``).

    Plain CSV holds no provenance (that is in the sidecar, :func:`extract_meta`); a file of
    an earlier version with ``#`` comment lines gives it from them. A field that starts like
    a number (a digit, a sign or a point) must be one (:func:`parse_number`).
    """
    comments = "\n".join(line for line in text.splitlines() if line.startswith("#"))
    digest, version = _provenance(comments)
    overrides = _line_overrides(comments) if comments else None
    lines = text.splitlines()
    numbers = [i + 1 for i, line in enumerate(lines) if line and not line.startswith("#")]
    body = [lines[i - 1] for i in numbers]
    reader = csv.reader(io.StringIO("\n".join(body)))
    header = next(reader, None)
    if not header or "speed_kmh" not in header:
        raise ConfigError(source, "", "not a tiltgain table: no speed_kmh column")
    rows: dict[str, dict[str, float | str]] = {}
    for k, record in enumerate(reader, start=1):
        line = numbers[k] if k < len(numbers) else numbers[-1]
        values: dict[str, float | str] = {}
        col = 1
        for name, cell in zip(header, record, strict=False):
            if cell[:1].isdigit() or cell[:1] in "+-." or _float_like(cell):
                values[name] = parse_number(cell, f"{source}:{line}:{col}", name)
            else:
                values[name] = cell.strip()
            col += len(cell) + 1
        if "speed_kmh" not in values:
            raise ConfigError(f"{source}:{line}", "speed_kmh", "missing")
        rows[_row_key(values["speed_kmh"])] = values
    return TableValues("csv", digest, version, rows, overrides)


_JSON_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|-?\d[0-9.eE+-]*|-?\.\d[0-9.eE+-]*|NaN|-?Infinity')


def _load_json(text: str, source: str) -> dict[str, Any]:
    """A JSON object whose every number is bounded (:func:`parse_number`), no NaN/Infinity."""
    for match in _JSON_TOKEN.finditer(text):
        token = match.group(0)
        if token.startswith('"'):
            continue
        parse_number(token, _at(source, text, match.start()))
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{source}:{exc.lineno}:{exc.colno}", "", f"not valid JSON: {exc.msg}"
                          ) from None
    except (ValueError, RecursionError) as exc:
        raise ConfigError(source, "", f"not valid JSON: {str(exc)[:120]}") from None
    if not isinstance(doc, dict):
        raise ConfigError(source, "", "not a tiltgain file: not a JSON object")
    return doc


def _table_level(doc: Mapping[str, object]) -> dict[str, float | str]:
    """Values of the whole table in a JSON document (schedule.json or its CSV's sidecar):
    every number, text or bool at the top level and in ``between_breakpoints`` (as
    ``between_breakpoints.<key>``), and the status counts; the provenance keys aside."""
    skip = {"tool", "version", "config_sha256", "vehicle", "resolved_sha256", "vehicle_sha256",
            "table", "table_sha256", "summary", "settings", "rows"}
    out: dict[str, float | str] = {}

    def take(prefix: str, body: Mapping[str, object]) -> None:
        for key, value in body.items():
            if key in skip and not prefix:
                continue
            if isinstance(value, bool):
                out[prefix + key] = str(value)
            elif isinstance(value, (int, float)):
                out[prefix + key] = float(value)
            elif isinstance(value, str):
                out[prefix + key] = value

    take("", doc)
    boundary = doc.get("feasibility_boundary")
    if isinstance(boundary, dict):
        take("feasibility_boundary.", {k: "none" if v is None else v
                                       for k, v in boundary.items()})
    between = doc.get("between_breakpoints")
    if isinstance(between, dict):
        take("between_breakpoints.", between)
    statuses = doc.get("statuses")
    if isinstance(statuses, dict):
        take("statuses.", dict(sorted(statuses.items())))
    return out


_BOUNDARY_LINE = re.compile(r"feasibility boundary: V\* (?:= ([^\s,]+) km/h, K\* = ([^\s,(]+)|"
                            r"(none \(some|none \(no|not searched))")
_BOUNDARY_STATES = {"none (some": "met-at-lowest-speed", "none (no": "not-met",
                    "not searched": "not-searched"}


def _boundary_from_text(text: str, source: str) -> dict[str, float | str]:
    """V* and K* from the feasibility boundary's comment line
    (:meth:`~tiltgain.design.feasibility.FeasibleFrom.text`) of a DCM, CDFX or A2L:
    ``{"feasible_from_kmh": V*, "feasible_from_K_dtheta": K*}``, or V* as the state where
    there is none; empty when the file has no such line (an earlier version)."""
    match = _BOUNDARY_LINE.search(text)
    if match is None:
        return {}
    if match.group(3):
        return {"feasible_from_kmh": _BOUNDARY_STATES[match.group(3)]}
    return {"feasible_from_kmh": parse_number(match.group(1), _at(source, text, match.start(1)),
                                              "V*"),
            "feasible_from_K_dtheta": parse_number(match.group(2),
                                                   _at(source, text, match.start(2)), "K*")}


def feasible_from_values(values: TableValues) -> tuple[float | str | None, float | str | None]:
    """(V*, K*) as a table records them: numbers where V* was found, the state
    (:data:`~tiltgain.design.feasibility.FEASIBILITY_STATES`) as both where there is none, None
    where the table records nothing (a table of an earlier version)."""
    table = values.rows.get(TABLE_ROW, {})
    found: dict[str, float | str] = {}
    for key, value in table.items():
        found.setdefault(key.rsplit(".", 1)[-1].lower(), value)
    speed, gain = found.get("feasible_from_kmh"), found.get("feasible_from_k_dtheta")
    state = found.get("feasible_from_state", found.get("state",
                                                       found.get("feasibility_state")))
    if isinstance(state, float) and state.is_integer() and 0 <= state < len(FEASIBILITY_STATES):
        state = FEASIBILITY_STATES[int(state)]
    if speed is None and isinstance(state, str):
        return state, state
    if isinstance(speed, str):
        return speed, speed
    return speed, gain


def extract_meta(text: str, source: str) -> TableValues:
    """schedule.meta.json, the sidecar of schedule.csv: its provenance (digest, version,
    overrides, settings) and the values of the whole table as the ``"(table)"`` row."""
    doc = _load_json(text, source)
    if "config_sha256" not in doc:
        raise ConfigError(source, "config_sha256", "missing: not the sidecar of a tiltgain "
                          "schedule.csv")
    digest, version = doc.get("config_sha256"), doc.get("version")
    table = _table_level(doc)
    return TableValues("csv", digest if isinstance(digest, str) else None,
                       version if isinstance(version, str) else None,
                       {TABLE_ROW: table} if table else {}, _json_overrides(doc),
                       _json_settings(doc, text, source))


_ARRAY = re.compile(r"^(?:static\s+const|const|\w+CAL_SECTION\s+\w+CAL_QUALIFIER)\s+"
                    r"(?:unsigned\s+)?\w+\s+(\w+)\s*\[[^\]]*\]\s*=\s*\{([^}]*)\}", re.M | re.S)
_DEFINE = re.compile(r"^[ \t]*#[ \t]*define[ \t]+(\w+)[ \t]+([^\n]*?)[ \t]*$", re.M)
_C_INTEGER = re.compile(r"(?:0[xX][0-9a-fA-F]{1,16}|[0-9]{1,20})[uU]?[lL]{0,2}")
_C_CAST = re.compile(r"\(\(\w+\)([^()]*)\)")
_C_ITEM = re.compile(r"[^,\s][^,]*")
_STATUS = re.compile(r"^\s*\*\s+(\S+)\s+km/h\s+K_dtheta\s+\S+\s+(\S+)\s*$", re.M)
_C_NAMES = {name.lower(): name for name in COLUMNS}


def _c_number(token: str, where: str, what: str) -> float:
    """A C literal as the C files write it: a float with ``f``, an integer with ``U``/``UL``,
    hexadecimal ``0x..UL``; anything else that starts like a number is refused."""
    body = token
    cast = _C_CAST.fullmatch(body)
    if cast:
        body = cast.group(1)
    if _C_INTEGER.fullmatch(body) and len(body) <= MAX_NUMBER_CHARS:
        return float(int(body.rstrip("uUlL"), 0))
    return parse_number(body[:-1] if body[-1:] in "fF" else body, where, what)


def _looks_numeric(value: str) -> bool:
    return bool(value) and (value[0].isdigit() or value[0] == "." or value.startswith("((")
                            or (value[0] in "+-" and value[1:2].isdigit()))


def extract_header(text: str, source: str) -> TableValues:
    """schedule.h: the arrays, the numeric ``#define``s and the row comments.

    Also the calibration pair (format ``c``): schedule_cal.h followed by schedule_cal.c. An
    array ``<prefix>k_dtheta`` is the column ``K_dtheta`` (the table's column of that name,
    case aside); ``<prefix>status`` is ``status_code``; arrays of other names keep their name
    after the prefix. Rows are keyed by the ``<prefix>speed_kmh`` array; the status comes from
    the comment listing the rows. A ``#define`` whose value starts like a number must be a C
    literal (``#define P_STATUS_HELD 1.5.5`` is refused, naming the line and column).
    """
    digest, version = _provenance(text)
    settings = _text_settings(text, source)
    arrays: dict[str, list[float]] = {}
    prefix = None
    for match in _ARRAY.finditer(text):
        name, body = match.group(1), match.group(2)
        if prefix is None and name.endswith("speed_kmh"):
            prefix = name.removesuffix("speed_kmh")
        values = []
        start = match.start(2)
        for item in _C_ITEM.finditer(body):
            token = item.group(0).strip()
            values.append(_c_number(token, _at(source, text, start + item.start()), name))
        arrays[name] = values
    if prefix is None:
        raise ConfigError(source, "", "not a tiltgain header: no ..speed_kmh array")
    columns: dict[str, list[float]] = {}
    for name, values in arrays.items():
        column = name.removeprefix(prefix)
        column = "status_code" if column == "status" else _C_NAMES.get(column.lower(), column)
        columns[column] = values
    speeds = columns["speed_kmh"]
    rows: dict[str, dict[str, float | str]] = {_row_key(v): {} for v in speeds}
    keys = list(rows)
    for column, values in columns.items():
        if len(values) != len(speeds):
            raise ConfigError(source, column, f"has {len(values)} values for {len(speeds)} "
                              "speeds")
        for key, value in zip(keys, values, strict=True):
            rows[key][column] = value
    for match in _STATUS.finditer(text):
        speed = parse_number(match.group(1), _at(source, text, match.start(1)), "row comment")
        key = _row_key(speed)
        if key in rows:
            rows[key]["status"] = match.group(2)
    table: dict[str, float | str] = {}
    macro_prefix = prefix.upper()
    for match in _DEFINE.finditer(text):
        name, literal = match.group(1), match.group(2)
        if _looks_numeric(literal):
            number = _c_number(literal, _at(source, text, match.start(2)), name)
            table[name.removeprefix(macro_prefix)] = number
    if table:
        rows[TABLE_ROW] = table
    return TableValues("h", digest, version, rows, _line_overrides(text), settings)


def extract_json(text: str, source: str) -> TableValues:
    """schedule.json: its ``rows`` (keyed by ``speed_kmh``) and the values of the whole
    table (:func:`_table_level`)."""
    doc = _load_json(text, source)
    if not isinstance(doc.get("rows"), list):
        raise ConfigError(source, "rows", "not a tiltgain table: no list of rows")
    rows: dict[str, dict[str, float | str]] = {}
    for i, record in enumerate(doc["rows"]):
        if not isinstance(record, dict) or not isinstance(record.get("speed_kmh"),
                                                          (int, float)):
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
                       _json_overrides(doc), _json_settings(doc, text, source))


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
_DCM_VALUES = re.compile(r"^[ \t]*(ST/X|WERT)[ \t]+([^\n]*)$", re.M)


def extract_dcm(text: str, source: str) -> TableValues:
    """schedule.dcm (DCM 2.0): the speed axis (``STUETZSTELLENVERTEILUNG ..speed_kmh``) and
    each curve's ``WERT`` values, a curve ``<prefix>k_dtheta`` being the column K_dtheta."""
    digest, version = _provenance(text)
    axis: list[float] | None = None
    prefix = ""
    curves: dict[str, list[float]] = {}
    for block in _DCM_BLOCK.finditer(text):
        kind, name = block.group(1), block.group(2)
        numbers: dict[str, list[float]] = {"ST/X": [], "WERT": []}
        base = block.start(3)
        for line in _DCM_VALUES.finditer(block.group(3)):
            for token in re.finditer(r"\S+", line.group(2)):
                where = _at(source, text, base + line.start(2) + token.start())
                numbers[line.group(1)].append(parse_number(token.group(0), where, name))
        if kind == "STUETZSTELLENVERTEILUNG":
            if name.endswith("speed_kmh"):
                axis, prefix = numbers["ST/X"], name.removesuffix("speed_kmh")
        else:
            curves[name] = numbers["WERT"]
    if axis is None:
        raise ConfigError(source, "", "not a tiltgain DCM: no ...speed_kmh axis")
    rows = _curve_rows(axis, curves, prefix, source)
    boundary = _boundary_from_text(text, source)
    if boundary:
        rows[TABLE_ROW] = boundary
    return TableValues("dcm", digest, version, rows, _line_overrides(text),
                       _text_settings(text, source))


_XML_V = re.compile(r"<V>([^<]*)</V>")


def extract_cdfx(text: str, source: str) -> TableValues:
    """schedule.cdfx (CDF 2.0): the ``COM_AXIS`` instance ``..speed_kmh`` and each ``CURVE``
    instance's physical values."""
    import xml.etree.ElementTree as ET

    digest, version = _provenance(text)
    for match in _XML_V.finditer(text):
        parse_number(match.group(1).strip(), _at(source, text, match.start(1)), "V")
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
        values = [float((v.text or "").strip()) for v in cont.iter("V")] \
            if cont is not None else []
        if category == "COM_AXIS" and name.endswith("speed_kmh"):
            axis, prefix = values, name.removesuffix("speed_kmh")
        elif category == "CURVE":
            curves[name] = values
    if axis is None:
        raise ConfigError(source, "", "not a tiltgain CDFX: no ...speed_kmh COM_AXIS")
    special = {sd.get("GID"): (sd.text or "").strip() for sd in root.iter("SD")}
    overrides = (parse_overrides(special["overrides"]) if "overrides" in special
                 else _line_overrides(text))
    settings = None
    if "settings" in special:
        try:
            settings = settings_from_options(special["settings"].split())
        except ValueError as exc:
            raise ConfigError(_at(source, text, text.find('GID="settings"')), "settings",
                              str(exc)) from None
    rows = _curve_rows(axis, curves, prefix, source)
    boundary: dict[str, float | str] = {}
    for gid in ("feasibility_state", "feasible_from_kmh", "feasible_from_K_dtheta",
                "feasible_from_tolerance_kmh"):
        if gid in special:
            where = _at(source, text, text.find(f'GID="{gid}"'))
            boundary[gid] = (special[gid] if gid == "feasibility_state"
                             else parse_number(special[gid], where, gid))
    if boundary:
        rows[TABLE_ROW] = boundary
    return TableValues("cdfx", digest, version, rows, overrides, settings)


_A2L_TOKEN = re.compile(r'/\*.*?\*/|"(?:[^"\\]|\\.)*"|[^\s"/;,=()\[\]{}]+|\S', re.S)


def extract_numbers(text: str, source: str, fmt: str = "?") -> TableValues:
    """Any text (the A2L): every number, in order, outside comments and strings.

    The values are keyed by their place (``"number 17"``) in one row; it compares the table
    but cannot name speeds and columns. A word that starts with a digit must be a number
    (decimal, or hexadecimal ``0x..`` as A2L addresses are).
    """
    digest, version = _provenance(text)
    values: dict[str, float | str] = {}
    count = 0
    skip = [(m.start(), m.end()) for m in re.finditer(r"^[^\n]*(?:sha256|tiltgain |overrides|"
                                                      r"settings: )[^\n]*$", text, re.M)]
    for match in _A2L_TOKEN.finditer(text):
        token = match.group(0)
        if token.startswith(("/*", '"')) or not (token[0].isdigit() or token[0] in "+-."):
            continue
        if any(a <= match.start() < b for a, b in skip):
            continue
        if token in ("+", "-", "."):
            continue
        count += 1
        where = _at(source, text, match.start())
        if re.fullmatch(r"0[xX][0-9a-fA-F]{1,16}", token):
            values[f"number {count}"] = float(int(token, 16))
        else:
            values[f"number {count}"] = parse_number(token, where)
    rows: dict[str, dict[str, float | str]] = {"(all numbers)": values}
    boundary = _boundary_from_text(text, source)
    if boundary:
        rows[TABLE_ROW] = boundary
    return TableValues(fmt, digest, version, rows, _line_overrides(text),
                       _text_settings(text, source))


def extract_mat(data: bytes, source: str) -> TableValues:
    """schedule.mat (:mod:`.matlab`): the columns of its ``schedule`` struct (rows keyed by
    ``speed_kmh``), its provenance, and the breakpoints and values of the
    ``Simulink.LookupTable``-style structs of the gains as the columns
    ``K_dtheta.Breakpoints.Value``, ``K_dtheta.Table.Value``, ... (so that an edit of either
    copy is found)."""
    try:
        doc = read_mat(data)
    except ValueError as exc:
        raise ConfigError(source, "", str(exc)) from None
    table, prov = doc.get("schedule"), doc.get("provenance")
    if not isinstance(table, dict) or not isinstance(prov, dict) or "speed_kmh" not in table:
        raise ConfigError(source, "", "not a tiltgain MAT-file: no schedule.speed_kmh and "
                          "provenance")

    def column(name: str, value: Any) -> list[float | str]:
        if isinstance(value, list) or isinstance(value, str):
            items = [value] if isinstance(value, str) else value
            return [str(v) for v in items]
        array = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
        if not np.all(np.isfinite(array)):
            raise ConfigError(source, f"schedule.{name}", "holds a number that is not finite")
        return [float(v) for v in array]

    columns = {name: column(name, value) for name, value in table.items()}
    speeds = columns["speed_kmh"]
    rows: dict[str, dict[str, float | str]] = {_row_key(v): {} for v in speeds}
    for name, values in columns.items():
        if len(values) != len(speeds):
            raise ConfigError(source, f"schedule.{name}", f"has {len(values)} values for "
                              f"{len(speeds)} speeds")
        for key, value in zip(rows, values, strict=True):
            rows[key][name] = value
    for name, lookup in doc.items():
        if isinstance(lookup, dict) and "Table" in lookup and "Breakpoints" in lookup:
            for part in ("Breakpoints", "Table"):
                body = lookup[part]
                got = column(name, body.get("Value") if isinstance(body, dict) else [])
                if len(got) != len(speeds):
                    raise ConfigError(source, f"{name}.{part}.Value", f"has {len(got)} "
                                      f"values for {len(speeds)} speeds")
                for key, value in zip(rows, got, strict=True):
                    rows[key][f"{name}.{part}.Value"] = value
    text = {k: v for k, v in prov.items() if isinstance(v, str)}
    settings = None
    if "settings" in text:
        try:
            settings = settings_from_options(text["settings"].split())
        except ValueError as exc:
            raise ConfigError(source, "provenance.settings", str(exc)) from None
    overrides = parse_overrides(text["overrides"]) if "overrides" in text else None
    level: dict[str, float | str] = {k: float(v) for k, v in prov.items()
                                     if isinstance(v, float)}
    for group in ("statuses", "feasibility_boundary"):
        body = prov.get(group)
        if isinstance(body, dict):
            level.update({f"{group}.{k}": v if isinstance(v, str) else float(v)
                          for k, v in sorted(body.items())
                          if isinstance(v, str | float | int) and k != "text"})
    if level:
        rows[TABLE_ROW] = level
    return TableValues("mat", text.get("config_sha256"), text.get("version"), rows, overrides,
                       settings)


def _extract_a2l(text: str, source: str) -> TableValues:
    return extract_numbers(text, source, "a2l")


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
    text = data
    if fmt == "c" and isinstance(header := files.get("schedule_cal.h"), str):
        values = extract(fmt, header + "\n" + text, source)
        return values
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


@dataclass(frozen=True)
class LineDifference:
    """One line where a committed file and the file written again differ.

    Attributes
    ----------
    line : int
        The line number in the committed file (in the new file for a line only there).
    committed, new : str or None
        The two lines (None: the line is only in the other file).
    values : tuple of (str, str)
        The differing words or numbers of the two lines, committed first.
    where : str
        The row where it can be named (``speed_kmh 30.0`` in a CSV), else empty.
    columns : tuple of str
        The column of each of ``values`` where it can be named (a CSV), else empty.
    """

    line: int
    committed: str | None
    new: str | None
    values: tuple[tuple[str, str], ...] = ()
    where: str = ""
    columns: tuple[str, ...] = ()


_WORD = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?[fFuUlL]*|\w+|\s+|.")


def _word_pairs(a: str, b: str) -> tuple[tuple[str, str], ...]:
    wa, wb = _WORD.findall(a), _WORD.findall(b)
    out = []
    for op, i1, i2, j1, j2 in difflib.SequenceMatcher(None, wa, wb, autojunk=False).get_opcodes():
        if op != "equal":
            out.append(("".join(wa[i1:i2]).strip(), "".join(wb[j1:j2]).strip()))
    return tuple(out)


def _csv_difference(header: list[str], n: int, a: str, b: str) -> LineDifference:
    fa, fb = next(csv.reader([a]), []), next(csv.reader([b]), [])
    if len(fa) != len(header) or len(fb) != len(header):
        return LineDifference(n, a, b, _word_pairs(a, b))
    cols = [(h, x, y) for h, x, y in zip(header, fa, fb, strict=True) if x != y]
    row = f"speed_kmh {fa[0]}" if header and header[0] == "speed_kmh" else f"row {fa[0]}"
    return LineDifference(n, a, b, tuple((x, y) for _, x, y in cols), row,
                          tuple(h for h, _, _ in cols))


def line_differences(committed: str, new: str, name: str = "") -> list[LineDifference]:
    """Every line where ``committed`` and ``new`` differ, in order, with the differing words
    or numbers of each (a CSV's also with their column and row). Line endings count: a file
    with CRLF differs on every line."""
    a, b = committed.split("\n"), new.split("\n")
    header = next(csv.reader([b[0]]), []) if name.endswith(".csv") and b else None
    out: list[LineDifference] = []
    matcher = difflib.SequenceMatcher(None, a, b, autojunk=False)
    for op, i1, i2, j1, j2 in matcher.get_opcodes():
        if op == "equal":
            continue
        pairs = list(zip(range(i1, i2), range(j1, j2), strict=False))
        for i, j in pairs:
            if header is not None and i > 0 and j > 0:
                out.append(_csv_difference(header, i + 1, a[i], b[j]))
            else:
                out.append(LineDifference(i + 1, a[i], b[j], _word_pairs(a[i], b[j])))
        for i in range(i1 + len(pairs), i2):
            out.append(LineDifference(i + 1, a[i], None))
        for j in range(j1 + len(pairs), j2):
            out.append(LineDifference(j + 1, None, b[j]))
    return out


def masked_text(text: str) -> list[str]:
    """The lines of a text with every number replaced by ``#`` and the lines naming the tool
    version, a digest or the overrides left out: what ``check --tolerance`` compares beside
    the values (a change of code or layout)."""
    out = []
    for line in text.splitlines():
        if "sha256" in line or "tiltgain " in line or "overrides" in line or "VERSION" in line:
            continue
        out.append(re.sub(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", "#", line))
    return out


def _named(d: LineDifference) -> LineDifference:
    """A difference of two :func:`~.matlab.mat_lines` lines of one variable, named by it."""
    if d.committed is None or d.new is None:
        return d
    path, _, a = d.committed.partition(" = ")
    other, _, b = d.new.partition(" = ")
    if path != other or not a or not b:
        return d
    return replace(d, values=((a, b),), where=path, columns=("value",))


def file_differences(committed: str | bytes, new: str | bytes, name: str,
                     tolerance: bool = False) -> list[LineDifference]:
    """How a committed file differs from the file written again (empty: it does not).

    Text: every line that differs (:func:`line_differences`); with ``tolerance`` only the
    text beside the numbers (:func:`masked_text`). A MAT-file (bytes) must be the same bytes;
    where it is not, the values that differ are named, one line per value
    (:func:`~.matlab.mat_lines`: ``schedule.K_dtheta(3) = 0.391807``), or the whole file when
    only its bytes differ; with ``tolerance`` only its layout (the names, types and sizes of
    its variables) is compared, the values by their columns' tolerances.
    """
    if isinstance(committed, bytes) or isinstance(new, bytes):
        a = committed if isinstance(committed, bytes) else committed.encode("utf-8")
        b = new if isinstance(new, bytes) else new.encode("utf-8")
        if a == b:
            return []
        try:
            lines_a, lines_b = mat_lines(a), mat_lines(b)
        except ValueError as exc:
            return [LineDifference(1, f"(not a MAT-file: {exc})", "(the MAT-file tiltgain "
                                   "writes)")]
        if tolerance:
            lines_a = [line for line in lines_a if " = " not in line or "(" not in line]
            lines_b = [line for line in lines_b if " = " not in line or "(" not in line]
            lines_a = [line for line in lines_a if not line.startswith(("provenance.",
                                                                        "header"))]
            lines_b = [line for line in lines_b if not line.startswith(("provenance.",
                                                                        "header"))]
        found = [_named(d) for d in line_differences("\n".join(lines_a), "\n".join(lines_b),
                                                     name)]
        if found or tolerance:
            return found
        return [LineDifference(1, f"({len(a)} bytes)", f"({len(b)} bytes: the same values, "
                               "other bytes)")]
    if tolerance:
        if masked_text(committed) == masked_text(new):
            return []
        return line_differences("\n".join(masked_text(committed)),
                                "\n".join(masked_text(new)), name)
    return line_differences(committed, new, name)
