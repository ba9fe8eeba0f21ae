"""Read and validate a vehicle file (YAML) into typed parameters.

A vehicle file has a ``name`` and one section per dataclass in :data:`tiltgain.params.SECTIONS`.
Every key is required and no other key is allowed. A physical value is written as a number and
its unit, ``a: 1.56 m``; the unit must be exactly the one the parameter declares (no
conversions, so a value in the wrong unit cannot slip through). A value that is not measured
but assumed is written as a mapping that says why::

    sigma_f: {value: 0.2 m, assumed: "typical motorcycle tyre, 0.1-0.25 m"}

A *variant* says ``extends: base.yaml`` (a path relative to the variant) and gives only the
values it changes, section by section::

    extends: ../clever.yaml
    name: CLEVER with a heavier driver
    cabin:
      m_c: 330 kg

:mod:`.extends` merges the chain of files (:func:`~.extends.read_vehicle_file`); this module
checks the merged values. The :class:`Config` records the chain and the origin of every value;
its digest is of the resolved values, so a variant that changes nothing has the digest of its
base. A file read once can be validated with several sets of overrides
(:func:`config_from_file`), as ``tiltgain check`` does for a table's recorded overrides.

Every problem raises :class:`~tiltgain.errors.ConfigError` naming the file (and line), the
dotted key and what is wrong. This module and :mod:`.extends` are the only places that read
vehicle files; the models never see YAML.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ...argument_rules import band_problem
from ...config import Config, Override, values_digest
from ...errors import ConfigError
from ...params import (
    MAX_FREQUENCIES,
    MAX_SPEEDS,
    SECTIONS,
    SPEED_RANGE_KMH,
    SweepSettings,
    VehicleParams,
)
from ...units import kmh_to_ms
from ...vehicle_checks import first_problem, vehicle_values
from ..formats.text import float_text
from .extends import ResolvedFile, read_vehicle_file
from .free_text import printable_text
from .quantities import format_value, parse_number, parse_quantity
from .value_origins import ValueOrigins
from .yaml_reader import key_text, shorten, where_in

__all__ = ["load_config", "config_from_file", "parse_config", "parse_set_option"]


def _parse_speeds(raw: Any, bare_ok: bool) -> tuple[tuple[float, ...] | None, str | None]:
    usage = "expected 'start:stop:step km/h' (e.g. '10:120:10 km/h') or 'v1, v2, ... km/h'"
    if not isinstance(raw, (str, int, float)) or isinstance(raw, bool):
        return None, f"{usage}, got {shorten(raw)}"
    text = str(raw).strip()
    if text.endswith("km/h"):
        text = text[: -len("km/h")].strip()
    elif not bare_ok:
        return None, f"needs its unit: {usage}"
    if not text:
        return None, "needs at least one speed"
    sep = ":" if ":" in text else ","   # one separator; every item between two is a number
    numbers = [parse_number(p) if p.strip() else None for p in text.split(sep)]
    if any(x is None for x in numbers):   # an empty item, two numbers without a comma, ...
        return None, f"{usage}, got {shorten(raw)}"
    parts = [float(x) for x in numbers if x is not None]
    if sep == ":":
        if len(parts) != 3:
            return None, f"{usage}, got {shorten(raw)}"
        start, stop, step = parts
        if not all(math.isfinite(p) for p in parts) or step <= 0 or stop < start:
            return None, f"needs start <= stop and step > 0, got {shorten(raw)}"
        count = (stop - start) / step
        if not count < MAX_SPEEDS:
            return None, (f"gives {format_value(count + 1)} speeds; at most {MAX_SPEEDS} "
                          "are allowed")
        n = int(math.floor(count + 1e-9)) + 1
        speeds = tuple(round(start + i * step, 9) for i in range(n))
    else:
        if len(parts) > MAX_SPEEDS:
            return None, f"gives {len(parts)} speeds; at most {MAX_SPEEDS} are allowed"
        speeds = tuple(parts)
    if not speeds:
        return None, "needs at least one speed"
    lo, hi = SPEED_RANGE_KMH
    if not all(math.isfinite(v) and lo <= v <= hi for v in speeds):
        bad = next(v for v in speeds if not (math.isfinite(v) and lo <= v <= hi))
        return None, (f"speeds must be in [{lo:g}, {hi:g}] km/h, got {format_value(bad)} km/h")
    if any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
        return None, f"speeds must be strictly increasing, got {shorten(raw)}"
    for unit in ("km/h", "m/s"):   # both columns, as every table writes them
        written = [float_text(v if unit == "km/h" else kmh_to_ms(v)) for v in speeds]
        for a, b, text_a, text_b in zip(speeds, speeds[1:], written, written[1:],
                                        strict=False):
            if not float(text_a) < float(text_b):
                return None, (f"speeds {a:.12g} and {b:.12g} km/h are both {text_a} {unit} "
                              "in the tables (6 significant digits): make them differ more, "
                              "or give one")
    return speeds, None


def _parse_band(raw: Any, bare_ok: bool) -> tuple[tuple[float, float] | None, str | None]:
    usage = "expected two frequencies, e.g. [0.01 Hz, 2 Hz]"
    if isinstance(raw, str):
        raw = raw.strip().strip("[]").replace(",", " ").replace("Hz", " Hz ").split()
        raw = [p for p in raw if p != "Hz"]
        bare_ok = True
    if not isinstance(raw, (list, tuple)) or len(raw) != 2:
        return None, f"{usage}, got {shorten(raw)}"
    values: list[float] = []
    for item in raw:
        x, problem = parse_quantity(item, "Hz", bare_ok)
        if problem:
            return None, problem
        assert x is not None  # parse_quantity gives a value or a problem
        values.append(x)
    lo, hi = values
    problem = band_problem(lo, hi)
    return (None, problem) if problem else ((lo, hi), None)


def _parse_value(field: dataclasses.Field[Any], raw: Any, bare_ok: bool) -> tuple[Any, str | None]:
    """Parse one value according to the field's metadata; returns (value, problem)."""
    meta = field.metadata
    kind = meta["kind"]
    if kind == "quantity":
        x, problem = parse_quantity(raw, meta["unit"], bare_ok)
        if problem:
            return None, problem
        return x, meta["bound"].violation(x, meta["unit"])
    if kind == "number":
        x = parse_number(raw)
        if x is None:
            return None, f"expected a plain number, got {shorten(raw)}"
        return x, meta["bound"].violation(x)
    if kind == "integer":
        if isinstance(raw, str) and re.fullmatch(r"\s*[0-9]{1,12}\s*", raw):
            raw = int(raw)
        if isinstance(raw, bool) or not isinstance(raw, int):
            return None, f"expected a whole number, got {shorten(raw)}"
        if not meta["min"] <= raw <= meta["max"]:
            return None, f"must be between {meta['min']} and {meta['max']}, got {raw}"
        return raw, None
    if kind == "choice":
        options = meta["options"]
        if raw not in options:
            return None, f"must be one of {', '.join(options)}; got {shorten(raw)}"
        return raw, None
    if kind == "speeds":
        return _parse_speeds(raw, bare_ok)
    if kind == "band":
        return _parse_band(raw, bare_ok)
    raise AssertionError(f"unknown field kind {kind}")  # pragma: no cover - schema bug


# --------------------------------------------------------------------------------------------
# The file.


def _split_assumed(raw: Any, where: str, dotted: str,
                   ) -> tuple[Any, str | ConfigError | None]:
    """Unwrap ``{value: ..., assumed: "..."}``; plain values pass through."""
    if not isinstance(raw, dict):
        return raw, None
    extra = sorted(set(raw) - {"value", "assumed"})
    if extra or "value" not in raw:
        wanted = "a value, or a mapping {value: ..., assumed: \"why\"}"
        if extra:
            return None, ConfigError(where, dotted, f"unknown key '{extra[0]}' ({wanted})")
        return None, ConfigError(where, dotted, f"mapping without 'value' ({wanted})")
    reason = raw.get("assumed")
    if not isinstance(reason, str) or not reason.strip():
        return None, ConfigError(where, dotted, "'assumed' must say why the value was chosen")
    return raw["value"], reason.strip()


def parse_config(data: Any, source: str, overrides: Iterable[Override] = (),
                 chain: tuple[str, ...] = ()) -> Config:
    """Validate plain data (as read from a vehicle file) and build a :class:`Config`.

    Parameters
    ----------
    data : mapping
        The file's content.
    source : str
        Name of the file, used in error messages.
    overrides : iterable of Override
        Values that replace the file's (command-line options and ``--set``); anything else
        (a ``"key=value"`` text, a ``(key, value)`` pair) is a ConfigError naming
        ``overrides``: write ``Override("lateral.m", "410")``.
    chain : tuple of str, optional
        The files ``data`` was merged from, the file given first
        (:attr:`~.extends.ResolvedFile.chain`): the Config's :attr:`~Config.chain`, and the
        order in which a cross-check's error names the files its values came from.

    Raises
    ------
    ConfigError
        On the first problem found, naming file, key and problem.
    """
    if not isinstance(data, dict):
        raise ConfigError(source, "", "must be a mapping of sections (lateral:, cabin:, ...), "
                          f"got {type(data).__name__}")
    overrides = _override_list(overrides)
    by_key: dict[str, Override] = {}
    known = {f"{s}.{f.name}" for s, cls in SECTIONS.items() for f in dataclasses.fields(cls)}
    for ov in overrides:
        if ov.key not in known:
            section = ov.key.split(".")[0]
            hint = ""
            if section in SECTIONS:
                keys = ", ".join(f.name for f in dataclasses.fields(SECTIONS[section]))
                hint = f" (keys of '{section}': {keys})"
            elif "." not in ov.key:
                hint = " (write section.key, e.g. lateral.sigma_f)"
            raise ConfigError(ov.origin, ov.key, f"no such parameter{hint}")
        by_key[ov.key] = ov

    expected = ["name", *SECTIONS]
    for key in data:
        if key not in expected:
            raise ConfigError(where_in(source, data, key), key_text(key),
                              f"unknown section (expected: {', '.join(expected)})")
    for key in expected:
        if key not in data:
            raise ConfigError(source, key, "missing" + (" section" if key != "name" else ""))
    name = data["name"]
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(where_in(source, data, "name"), "name", "must be a non-empty text")
    printable_text(name, where_in(source, data, "name"), "name")

    assumptions: dict[str, str] = {}
    applied: dict[str, str] = {}
    built: dict[str, Any] = {}
    own: dict[str, dict[str, Any]] = {}     # the file's values before overrides, for the digest
    for section, cls in SECTIONS.items():
        body = data[section]
        swhere = where_in(source, data, section)
        if not isinstance(body, dict):
            raise ConfigError(swhere, section, f"must be a mapping of keys, got {shorten(body)}")
        names = [f.name for f in dataclasses.fields(cls)]
        for key in body:
            if key not in names:
                raise ConfigError(where_in(source, body, key), f"{section}.{key_text(key)}",
                                  f"unknown key (keys of '{section}': {', '.join(names)})")
        values = {}
        own[section] = {}
        for f in dataclasses.fields(cls):
            dotted = f"{section}.{f.name}"
            if f.name in body:
                where = where_in(source, body, f.name)
                raw, reason = _split_assumed(body[f.name], where, dotted)
                if isinstance(reason, ConfigError):
                    raise reason
            elif "default" in f.metadata:     # a key newer than the file: its documented
                where = swhere                # default, as if the file set it, assumed
                raw, reason = f.metadata["default"], f.metadata["default_reason"]
            else:
                raise ConfigError(swhere, dotted, _missing_text(f))
            bare_ok = False
            if reason is not None and dotted not in by_key:
                assumptions[dotted] = reason
            file_value, file_problem = _parse_value(f, raw, False)
            # A file value an override replaces may itself be unparsable; hash its text then.
            own[section][f.name] = repr(raw) if file_problem else file_value
            if dotted in by_key:
                ov = by_key[dotted]
                raw, where, bare_ok = ov.value, ov.origin, True
                applied[dotted] = str(ov.value)
            value, problem = _parse_value(f, raw, bare_ok)
            if problem:
                raise ConfigError(where, dotted, problem)
            values[f.name] = value
        built[section] = cls(**values)

    vehicle = VehicleParams(**{s: built[s] for s in SECTIONS if s != "sweep"})
    notes = _cross_checks(vehicle, built["sweep"], ValueOrigins(source, data, by_key, chain))
    return Config(source=source, name=name.strip(), vehicle=vehicle, sweep=built["sweep"],
                  assumptions=assumptions, notes=tuple(notes), overrides=applied,
                  chain=chain, file_digest=values_digest(own))


def _missing_text(f: dataclasses.Field[Any]) -> str:
    meta = f.metadata
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    symbol = f"{meta['symbol']}, " if meta.get("symbol") else ""
    return f"missing ({symbol}{meta['doc']}{unit})"


def _cross_checks(vehicle: VehicleParams, sweep: SweepSettings, origins: ValueOrigins,
                  ) -> list[str]:
    """Checks that involve more than one value: the vehicle's cross-checks
    (:mod:`tiltgain.vehicle_checks`, the same that every sampled vehicle of a study meets)
    and the sweep's grid size; returns notes that are not errors. A failure names where the
    values it reads were set (:meth:`~.value_origins.ValueOrigins.error`)."""
    lat, cab, hyd = vehicle.lateral, vehicle.cabin, vehicle.hydraulics
    failed = first_problem(vehicle_values(vehicle))
    if failed is not None:
        check, problem = failed
        raise origins.error(check.reads, problem)
    for key in ("band", "plot_band"):
        lo, hi = getattr(sweep, key)
        n = math.log10(hi / lo) * sweep.points_per_decade
        if n > MAX_FREQUENCIES:
            raise origins.error(("sweep.points_per_decade", f"sweep.{key}"),
                                f"gives {format_value(math.ceil(n))} frequencies over "
                                f"sweep.{key} ({format_value(lo)}-{format_value(hi)} Hz); at "
                                f"most {MAX_FREQUENCIES} are allowed")
    notes = []
    from ...nonlinear.hydraulics import null_flow_gain

    null_gain = null_flow_gain(hyd, vehicle.nonlinear.orifice_transition)
    if abs(hyd.K_q / null_gain - 1.0) > 0.05:
        notes.append(f"hydraulics.K_q = {hyd.K_q:.4g} m^3/s is not the valve's flow gain at "
                     f"rest, C_e·√(P_s/2) = {null_gain:.4g} m^3/s: the non-linear model's "
                     f"small-signal tilt loop is {null_gain / hyd.K_q:.2f}x as fast as the "
                     "linear design's tau (docs/tilt-loop.md)")
    parts = cab.m_c + cab.m_r
    if abs(parts - lat.m) > 1e-6 * lat.m:
        notes.append(f"lateral.m = {format_value(lat.m)} kg differs from cabin.m_c + "
                     f"cabin.m_r = {format_value(parts)} kg "
                     f"({100 * (parts - lat.m) / lat.m:+.1f}%); the linear model uses m as given")
    return notes


def load_config(path: str | Path, overrides: Iterable[Override] = ()) -> Config:
    """Read and validate a vehicle file.

    Parameters
    ----------
    path : str or Path
        The YAML vehicle file.
    overrides : iterable of Override, optional
        Values replacing the file's, e.g. ``[Override("lateral.sigma_f", "0.3")]``; anything
        but Override objects is a ConfigError naming ``overrides``.

    Returns
    -------
    Config

    Raises
    ------
    ConfigError
        Naming the file, line, dotted key and problem.
    """
    return config_from_file(read_vehicle_file(path), str(path), overrides)


def config_from_file(resolved: ResolvedFile, source: str,
                     overrides: Iterable[Override] = ()) -> Config:
    """Validate a vehicle file already read (:func:`~.extends.read_vehicle_file`).

    The same as :func:`load_config` without reading the file again: ``tiltgain check`` reads
    the vehicle file once and validates it with its own overrides and with those a table
    records.

    Parameters
    ----------
    resolved : ResolvedFile
        The file with its ``extends:`` chain merged.
    source : str
        The file as named on the command line, for messages.
    overrides : iterable of Override, optional

    Raises
    ------
    ConfigError
        Naming the file, line, dotted key and problem.
    """
    overrides = _override_list(overrides)
    config = parse_config(resolved.data, source, overrides, resolved.chain)
    origins = resolved.origins()
    for ov in overrides:
        origins[ov.key] = ov.origin
    return dataclasses.replace(config, origins=origins)


def _override_list(overrides: Any) -> list[Override]:
    """``overrides`` of the API as a list of :class:`Override`, or a ConfigError naming it."""
    usage = "expected a list of tiltgain.Override, e.g. [Override('lateral.m', '410')]"
    if overrides is None:
        return []
    if isinstance(overrides, (str, bytes, dict)) or not isinstance(overrides, Iterable):
        raise ConfigError("overrides", "", f"{usage}, got {shorten(overrides)}")
    out = list(overrides)
    for n, ov in enumerate(out):
        if not isinstance(ov, Override):
            raise ConfigError("overrides", f"[{n}]", f"{usage}, got {shorten(ov)}")
    return out


def parse_set_option(text: str) -> Override:
    """Parse one ``--set section.key=value`` option."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError("--set", text, "expected section.key=value, e.g. lateral.sigma_f=0.3")
    return Override(key.strip(), value.strip(), "--set")
