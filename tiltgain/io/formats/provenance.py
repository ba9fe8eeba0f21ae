"""Provenance: what made an output — the tool's version and the digest of the vehicle file.

Every output carries it: the first keys of a JSON document, a comment line of a data CSV, the
sidecar ``schedule.meta.json`` of ``schedule.csv``, macros of the C header, the history entry
of a calibration file and the text chunks of a PNG. The digest is that of the vehicle file
(:meth:`~tiltgain.config.Config.digest`, the same whichever command reads the file); the values
a command overrides are recorded beside it, written by the one formatter
:func:`overrides_text` (and read back by
:func:`tiltgain.io.formats.table_values.parse_overrides`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import numbers
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import PurePath
from typing import Any

from ... import __version__
from ...config import Config
from ...errors import ConfigError

__all__ = ["provenance_line", "overrides_text", "document", "chain_names", "png_metadata",
           "table_sha256", "TableSettings", "settings_text", "parse_settings",
           "default_c_prefix", "C_PREFIX_PATTERN", "csv_sidecar", "TABLE_FORMATS",
           "NAN_ROWS", "setting_problem", "check_settings"]

TABLE_FORMATS = ("csv", "h", "json", "c", "dcm", "cdfx", "a2l", "mat")
"""Table formats ``tiltgain sweep --format`` can pick (:data:`tiltgain.io.formats.tables.
FORMATS`)."""

NAN_ROWS = ("highest", "lowest")
"""``--nan-row``: the row the C lookups return for a speed that is NaN."""

C_PREFIX_PATTERN = r"[A-Za-z][A-Za-z0-9_]{0,14}_"
"""A ``--c-prefix``/``--cal-prefix``: a letter, then letters, digits or ``_``, ending in ``_``,
at most 16 characters, so that every C identifier it makes (the longest suffix is 14
characters) stays within the 31 significant characters C99 guarantees for external names
(MISRA C:2012 rule 5.1) and never starts with ``_`` (reserved identifiers)."""


def default_c_prefix(source: str) -> str:
    """The default C prefix of a vehicle file: its file name without ``.yaml``, lower case,
    every other character than a letter or digit as ``_`` (``clever-paper.yaml`` ->
    ``clever_paper_``), a leading ``t`` when it does not start with a letter, shortened to
    :data:`C_PREFIX_PATTERN`'s 16 characters."""
    stem = PurePath(source).name
    for suffix in (".yaml", ".yml"):
        stem = stem.removesuffix(suffix)
    stem = re.sub(r"[^a-z0-9]+", "_", stem.lower()).strip("_")
    if not stem or not stem[0].isalpha():
        stem = "t" + stem
    return stem[:15].rstrip("_") + "_"


@dataclass(frozen=True)
class TableSettings:
    """How a look-up table was written, beyond its vehicle file and overrides: the settings
    ``tiltgain check`` needs to write the same files again.

    Every table file records them (:func:`settings_text`; ``settings`` in the JSON files) and
    ``check`` reads them back (:func:`parse_settings`). Each field is one option of
    ``tiltgain sweep`` (its ``option`` metadata); adding a setting is one field.
    """

    formats: tuple[str, ...] = field(default=("csv", "h", "json"),
                                     metadata={"option": "--format"})
    check_step_kmh: float = field(default=1.0, metadata={"option": "--check-step"})
    refine: bool = field(default=False, metadata={"option": "--refine"})
    max_rows: int = field(default=64, metadata={"option": "--max-rows"})
    nan_row: str = field(default="highest", metadata={"option": "--nan-row"})
    c_prefix: str = field(default="tiltgain_", metadata={"option": "--c-prefix"})
    cal_prefix: str = field(default="tiltgain_", metadata={"option": "--cal-prefix"})
    robust_study_sha256: str | None = field(default=None, metadata={"option": "--robust"})

    def to_dict(self) -> dict[str, Any]:
        """``{field: value}`` as the JSON files record it (formats as a list)."""
        return {f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v
                for f in dataclasses.fields(self)}

    @property
    def design(self) -> tuple[float, bool, int, str | None]:
        """The settings that change the schedule itself (not only how it is written)."""
        return (self.check_step_kmh, self.refine, self.max_rows, self.robust_study_sha256)


def setting_problem(name: str, value: Any) -> str | None:
    """What is wrong with ``value`` for the :class:`TableSettings` field ``name``, or None:
    the one set of rules for the options of ``tiltgain sweep`` and for the settings a table
    records (read back by ``check``)."""
    if name == "formats":
        unknown = [f for f in value if f not in TABLE_FORMATS]
        if unknown or not value or len(set(value)) != len(value):
            return (f"must be distinct formats of {', '.join(TABLE_FORMATS)}, got "
                    f"{','.join(value)[:60]!r}")
    elif name == "check_step_kmh":
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return f"must be 0 (no check) or 0.05-1000 km/h, got {str(value)[:40]!r}"
        if not (value == 0 or 0.05 <= float(value) <= 1000):
            return f"must be 0 (no check) or 0.05-1000 km/h, got {value:g}"
    elif name == "max_rows":
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            return f"must be a whole number between 2 and 10000, got {str(value)[:40]!r}"
        if not 2 <= int(value) <= 10000:
            return f"must be between 2 and 10000, got {value}"
    elif name == "nan_row":
        if value not in NAN_ROWS:
            return f"must be highest or lowest, got {str(value)[:40]!r}"
    elif name == "c_prefix":
        if not isinstance(value, str) or not re.fullmatch(C_PREFIX_PATTERN, value):
            return ("must be a C identifier prefix: a letter, then letters, digits or '_', "
                    f"ending in '_', at most 16 characters (e.g. clever_), got {str(value)[:40]!r}")
    elif name == "cal_prefix":
        if not isinstance(value, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,40}", value):
            return ("must be the start of an identifier: a letter, then letters, digits or "
                    f"'_', at most 41 characters, got {str(value)[:40]!r}")
    return None


def check_settings(**values: Any) -> None:
    """Raise ConfigError naming the option of the first setting (a field of
    :class:`TableSettings`: ``max_rows=64``) whose value is not allowed
    (:func:`setting_problem`); None: not given. What ``tiltgain sweep`` and ``check`` and
    :func:`tiltgain.write_sweep` check their settings with."""
    import math

    options = {f.name: f.metadata["option"] for f in dataclasses.fields(TableSettings)}
    for name, value in values.items():
        if value is None:
            continue
        problem = (f"must be a finite number, got {value:g}"
                   if isinstance(value, float) and not math.isfinite(value)
                   else setting_problem(name, value))
        if problem:
            raise ConfigError(options[name], "", problem)


def _option_value(value: Any) -> str | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, tuple):
        return ",".join(value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def settings_text(settings: TableSettings) -> str:
    """The settings as the options of ``tiltgain sweep`` that give them, on one line:
    ``--format csv,h,json --check-step 1 --max-rows 64 --nan-row highest --c-prefix clever_
    --cal-prefix clever_`` (``--refine`` when set; ``--robust sha256:<study digest>``)."""
    parts = []
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if value is None or value is False:
            continue
        text = _option_value(value)
        if f.name == "robust_study_sha256":
            text = f"sha256:{value}"
        parts.append(f.metadata["option"] if text is None else f"{f.metadata['option']} {text}")
    return " ".join(parts)


_SETTINGS_LINE = re.compile(r"^[^\n]*?\bsettings: (--[^\n]*?)\s*(?:\*/|-->)?\s*$", re.M)


def parse_settings(text: str) -> TableSettings | None:
    """The settings a table file records: its ``settings: --format ...`` line (written by
    :func:`settings_text`), or None when it has none (a table of an earlier version).

    Raises
    ------
    ValueError
        When the line is there but does not parse (an unknown option, a bad value).
    """
    match = _SETTINGS_LINE.search(text)
    if match is None:
        return None
    return settings_from_options(match.group(1).split())


def settings_from_options(tokens: list[str]) -> TableSettings:
    """:class:`TableSettings` from the tokens of :func:`settings_text` (ValueError if bad)."""
    by_option = {f.metadata["option"]: f for f in dataclasses.fields(TableSettings)}
    values: dict[str, Any] = {f.name: False for f in by_option.values() if f.type == "bool"}
    i = 0
    while i < len(tokens):
        f = by_option.get(tokens[i])
        if f is None:
            raise ValueError(f"unknown setting {tokens[i]!r}")
        if f.type == "bool":
            values[f.name] = True
            i += 1
            continue
        if i + 1 >= len(tokens):
            raise ValueError(f"{tokens[i]} has no value")
        raw = tokens[i + 1]
        i += 2
        if f.name == "formats":
            values[f.name] = tuple(raw.split(","))
        elif f.name == "robust_study_sha256":
            if not re.fullmatch(r"sha256:[0-9a-f]{64}", raw):
                raise ValueError(f"--robust must be sha256:<64 hex digits>, got {raw!r}")
            values[f.name] = raw.removeprefix("sha256:")
        elif f.type == "int":
            if not re.fullmatch(r"[0-9]{1,6}", raw):
                raise ValueError(f"{f.metadata['option']} must be an integer, got {raw!r}")
            values[f.name] = int(raw)
        elif f.type == "float":
            if not re.fullmatch(r"[0-9]{1,6}(?:\.[0-9]{1,9})?", raw):
                raise ValueError(f"{f.metadata['option']} must be a number, got {raw!r}")
            values[f.name] = float(raw)
        else:
            if not re.fullmatch(r"[A-Za-z0-9_]{1,41}", raw):
                raise ValueError(f"{f.metadata['option']}: bad value {raw!r}")
            values[f.name] = raw
    for name, value in values.items():
        problem = setting_problem(name, value)
        if problem:
            option = next(f.metadata["option"] for f in by_option.values() if f.name == name)
            raise ValueError(f"{option} {problem}")
    return TableSettings(**values)


def overrides_text(overrides: Mapping[str, str] | None) -> str:
    """Command-line overrides as every output writes them: ``key=value, key=value`` sorted by
    key, ``none`` when there are none, and ``(not recorded)`` for None (a table that does not
    say)."""
    if overrides is None:
        return "(not recorded)"
    if not overrides:
        return "none"
    return ", ".join(f"{k}={v}" for k, v in sorted(overrides.items()))


def provenance_line(config: Config, *details: str) -> str:
    """``tiltgain <version>; config sha256 <digest>; <vehicle>; <details>...`` on one line.

    When the command overrode values of the file, ``overrides <key=value, ...>`` follows the
    vehicle's name.
    """
    name = " ".join(config.name.split())
    extra = (f"overrides {overrides_text(config.overrides)}",) if config.overrides else ()
    return "; ".join((f"tiltgain {__version__}", f"config sha256 {config.digest()}", name,
                      *extra, *details))


def chain_names(config: Config) -> list[str]:
    """The ``extends:`` chain of the vehicle file, independent of the working directory.

    The file's own name first, then each base relative to the file's folder, e.g.
    ``["heavier-driver.yaml", "../clever.yaml"]``.
    """
    chain = config.chain or (config.source,)
    first = PurePath(chain[0])
    out = [first.name]
    for path in chain[1:]:
        out.append(PurePath(os.path.relpath(path, first.parent or ".")).as_posix())
    return out


def document(config: Config) -> dict[str, Any]:
    """The first keys of every JSON output: tool, version, config_sha256, vehicle, chain,
    overrides."""
    return {"tool": "tiltgain", "version": __version__, "config_sha256": config.digest(),
            "vehicle": config.name, "chain": chain_names(config),
            "overrides": dict(sorted(config.overrides.items()))}


def png_metadata(config: Config, title: str = "") -> dict[str, str]:
    """PNG text chunks naming the tool, its version and the vehicle file's digest.

    Nothing that varies between runs is included (no time, no matplotlib version), so PNGs
    stay byte-identical for equal inputs.
    """
    meta = {"Software": f"tiltgain {__version__}",
            "Source": f"config sha256 {config.digest()}",
            "Comment": provenance_line(config)}
    if title:
        meta["Title"] = title
    return meta


def csv_sidecar(config: Config, table: str, text: str, columns: Mapping[str, str],
                **extra: Any) -> dict[str, Any]:
    """The sidecar ``<name>.meta.json`` of a data CSV, as a document: the provenance keys
    (:func:`document`), the table's name and SHA-256 (:func:`table_sha256`), ``extra`` and the
    unit of every column. Every CSV tiltgain writes has one header line and nothing else; what
    made it is here."""
    return {**document(config), "table": table, "table_sha256": table_sha256(text), **extra,
            "columns": dict(columns)}


def table_sha256(text: str) -> str:
    """SHA-256 of a table's text as written (UTF-8, Unix newlines), as the sidecar records
    it in ``table_sha256`` (read back by
    :func:`tiltgain.io.inputs.schedule_file.check_digest`)."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
