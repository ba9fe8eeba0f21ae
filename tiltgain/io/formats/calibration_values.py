"""Reading committed calibration tables back: the C header (and the schedule_cal.h/.c pair),
DCM, CDFX, A2L and MAT readers of ``tiltgain check``.

Each returns a :class:`~.table_values.TableValues`, read as strictly as the text formats
(:mod:`.table_values`): every number a plain decimal (or C) literal, bounded and finite; a bad
one is a ConfigError naming ``file:line:column``. The A2L is read as every number in order (its
values are limits and sizes).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from ...design.drift import TABLE_ROW
from ...design.sweep import COLUMNS
from ...errors import ConfigError
from .matlab import read_mat
from .provenance import settings_from_options
from .table_values import (
    MAX_NUMBER_CHARS,
    TableValues,
    _at,
    _boundary_from_text,
    _line_overrides,
    _provenance,
    _row_key,
    _text_settings,
    parse_number,
    parse_overrides,
)

__all__ = ["extract_header", "extract_dcm", "extract_cdfx", "extract_numbers", "extract_mat"]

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
