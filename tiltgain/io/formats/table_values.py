"""Reading committed look-up tables back for ``tiltgain check``: what a table file holds.

``tiltgain check`` (:func:`tiltgain.workflows.check.check_tables`) writes each committed
format's files again with the settings the table records and compares them **byte for byte**
(:mod:`.table_differences` names the line and both values of every difference). With
``--tolerance`` it compares values instead: the committed files and the fresh texts are read by
the same extractor (:mod:`.table_readers`), so both sides hold the same columns at the same
digits. Either way each committed file is read first: its provenance (digest, version,
overrides, settings) says whether the table is stale and how to write it again.

This module holds what every reader shares: :class:`TableValues` (the digest of the vehicle
file the table was made from, the command-line overrides and the settings it was made with,
the tool version, and ``{row: {column: value}}`` with rows keyed by speed [km/h] as the table
prints it, plus a ``"(table)"`` row for values of the whole table), the strict number and
provenance parsers, and the readers of the text formats (csv, its sidecar, json). The C header,
DCM, CDFX, A2L and MAT readers are in :mod:`.calibration_values`.

Every reader is strict, because a committed file is input: a number must be a plain decimal
literal (``1_000``, ``0x1p3``, ``1.5.5`` are refused) of at most :data:`MAX_NUMBER_CHARS`
characters and finite, a macro's value a C literal, a JSON number bounded the same way; a bad
one is a ConfigError (exit 2) naming ``file:line:column``, never an internal error.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ...design.drift import TABLE_ROW
from ...design.feasibility import FEASIBILITY_STATES
from ...errors import ConfigError
from .provenance import TableSettings, parse_settings, settings_from_options
from .text import float_text

__all__ = ["TableValues", "Extractor", "MAX_NUMBER_CHARS", "parse_number", "parse_overrides",
           "load_json", "extract_csv", "extract_meta", "extract_json", "feasible_from_values"]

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


class _BadNumber(ValueError):
    """A JSON number :func:`parse_number` refuses (found by the decoder, located after)."""


def _json_number(token: str) -> float | int:
    if len(token) > MAX_NUMBER_CHARS:     # before int(): 5000 digits are no table's number
        raise _BadNumber(token)
    if token.lstrip("-").isdigit():
        return int(token)
    value = float(token)
    if not math.isfinite(value):
        raise _BadNumber(token)
    return value


def _json_constant(token: str) -> float:
    raise _BadNumber(token)


def load_json(text: str, source: str) -> dict[str, Any]:
    """A JSON object as tiltgain writes one, read strictly: the one reader of every JSON
    file tiltgain reads back (committed tables, a sweep's sidecar, the documents of an
    output folder).

    Every number must be one :func:`parse_number` accepts (at most :data:`MAX_NUMBER_CHARS`
    characters, finite: no ``NaN``, ``Infinity`` or ``1e999``); the text must be valid JSON
    (nesting too deep for the decoder included) and an object.

    Raises
    ------
    ConfigError
        Naming ``source`` (``file:line:column`` where the fault is located).
    """
    try:
        doc = json.loads(text, parse_float=_json_number, parse_int=_json_number,
                         parse_constant=_json_constant)
    except _BadNumber as exc:
        for match in _JSON_TOKEN.finditer(text):    # where it is: only on this path
            token = match.group(0)
            if token.startswith('"'):
                continue
            try:
                parse_number(token, source)
            except ConfigError:
                parse_number(token, _at(source, text, match.start()))
        raise ConfigError(source, "", f"not valid JSON: the number {str(exc)[:24]} is not one "
                          "a table holds") from None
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
    doc = load_json(text, source)
    if "config_sha256" not in doc:
        raise ConfigError(source, "config_sha256", "missing: not the sidecar of a tiltgain "
                          "schedule.csv")
    digest, version = doc.get("config_sha256"), doc.get("version")
    table = _table_level(doc)
    return TableValues("csv", digest if isinstance(digest, str) else None,
                       version if isinstance(version, str) else None,
                       {TABLE_ROW: table} if table else {}, _json_overrides(doc),
                       _json_settings(doc, text, source))


def extract_json(text: str, source: str) -> TableValues:
    """schedule.json: its ``rows`` (keyed by ``speed_kmh``) and the values of the whole
    table (:func:`_table_level`)."""
    doc = load_json(text, source)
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
