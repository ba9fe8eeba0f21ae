"""Read and validate a vehicle file (YAML) into typed parameters.

A vehicle file has a ``name`` and one section per dataclass in :data:`tiltgain.params.SECTIONS`.
Every key is required and no other key is allowed. A physical value is written as a number and
its unit, ``a: 1.56 m``; the unit must be exactly the one the parameter declares (no
conversions, so a value in the wrong unit cannot slip through). A value that is not measured
but assumed is written as a mapping that says why::

    sigma_f: {value: 0.2 m, assumed: "typical motorcycle tyre, 0.1-0.25 m"}

Every problem raises :class:`~tiltgain.errors.ConfigError` naming the file (and line), the
dotted key and what is wrong. This module is the only place that reads vehicle files; the
models never see YAML.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .params import SECTIONS, SweepSettings, VehicleParams

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?\.?(?:nan|inf(?:inity)?)"
_QUANTITY = re.compile(rf"^\s*({_NUMBER})(?![\d.])\s*(.*?)\s*$", re.IGNORECASE)


@dataclass(frozen=True)
class Override:
    """A value given on the command line in place of the file's.

    Parameters
    ----------
    key : str
        Dotted key, e.g. ``"lateral.sigma_f"``.
    value : str
        The value as typed; a quantity without a unit takes the key's unit.
    origin : str
        Where it came from, for error messages (``"--set"``, ``"--band"``, ...).
    """

    key: str
    value: Any
    origin: str = "--set"


@dataclass(frozen=True)
class Config:
    """A validated vehicle file.

    Attributes
    ----------
    source : str
        Path of the file as given.
    name : str
        The vehicle's name from the file.
    vehicle : VehicleParams
        Model parameters [SI].
    sweep : SweepSettings
        What the sweep computes.
    assumptions : dict
        Dotted key -> the reason the file gives for an assumed value.
    notes : tuple of str
        Remarks about the values that are not errors (e.g. m differs from mc + mr).
    overrides : dict
        Dotted key -> value for every value taken from the command line.
    """

    source: str
    name: str
    vehicle: VehicleParams
    sweep: SweepSettings
    assumptions: dict[str, str]
    notes: tuple[str, ...]
    overrides: dict[str, str]

    def resolved(self) -> dict[str, dict[str, Any]]:
        """All values as plain data: ``{section: {key: value}}`` [SI; speeds km/h]."""
        out: dict[str, dict[str, Any]] = {}
        objs = dict(dataclasses.asdict(self.vehicle))
        objs["sweep"] = dataclasses.asdict(self.sweep)
        for section in SECTIONS:
            out[section] = {k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in objs[section].items()}
        return out

    def units(self) -> dict[str, dict[str, str]]:
        """The unit of every resolved value (``""`` for choices and plain numbers)."""
        return {section: {f.name: f.metadata.get("unit", "")
                          for f in dataclasses.fields(cls)}
                for section, cls in SECTIONS.items()}

    def digest(self) -> str:
        """SHA-256 of the resolved values: equal digests mean equal inputs to the model."""
        text = json.dumps(self.resolved(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


# --------------------------------------------------------------------------------------------
# YAML reading: plain data plus the line of every key, duplicate keys refused.


class _Mapping(dict):
    """A YAML mapping that remembers the line of each key (1-based)."""

    lines: dict[str, int]


def _yaml_loader():
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def construct_mapping(loader, node, deep=False):
        loader.flatten_mapping(node)
        out = _Mapping()
        out.lines = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=deep)
            if not isinstance(key, str):
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is not a name", key_node.start_mark)
            if key in out:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key '{key}'", key_node.start_mark)
            out[key] = loader.construct_object(value_node, deep=True)
            out.lines[key] = key_node.start_mark.line + 1
        return out

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    return Loader


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file into plain data; mappings are :class:`_Mapping` with key lines.

    Raises
    ------
    ConfigError
        If the file cannot be read or is not valid YAML (with the line of the error).
    """
    import yaml

    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(source, "", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(source, "", "is a directory, not a file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(source, "", f"cannot be read ({exc})") from None
    try:
        return yaml.load(text, Loader=_yaml_loader())  # noqa: S506 - SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"{source}{line}", "", f"not valid YAML: {problem}") from None


# --------------------------------------------------------------------------------------------
# Values.


def _fmt(x: float) -> str:
    return f"{x:g}"


def check_bound(check: str, x: float, unit: str = "") -> str | None:
    """What is wrong with ``x`` under ``check`` (``"finite"``, ``"> 0"``, ``">= 0"``,
    ``"<= 0"``, ``"< 1"``, ``"|x| < B"``), or None; ``unit`` is shown after the value."""
    shown = f"{_fmt(x)} {unit}".rstrip()
    if not math.isfinite(x):
        return f"must be a finite number, got {shown}"
    for op, ok in (("> 0", x > 0), (">= 0", x >= 0), ("<= 0", x <= 0), ("< 1", x < 1)):
        if check == op and not ok:
            return f"must be {op}, got {shown}"
    if check.startswith("|x| < "):
        bound = float(check[6:])
        if not abs(x) < bound:
            return f"must satisfy |x| < {_fmt(bound)}, got {shown}"
    return None


def _parse_number(text: Any) -> float | None:
    if isinstance(text, bool):
        return None
    if isinstance(text, (int, float)):
        return float(text)
    if isinstance(text, str):
        try:
            return float(text.strip())
        except ValueError:
            return None
    return None


def _normalise_unit(unit: str) -> str:
    return unit.replace(" ", "").replace("·", "*")


def parse_quantity(raw: Any, unit: str, bare_ok: bool = False,
                   ) -> tuple[float | None, str | None]:
    """Parse ``"<number> <unit>"`` with exactly the given unit.

    Parameters
    ----------
    raw : any
        The YAML value.
    unit : str
        The unit the value must carry (spaces ignored).
    bare_ok : bool
        Accept a number without unit (command-line values).

    Returns
    -------
    value : float or None
    problem : str or None
        What is wrong, for a :class:`ConfigError`; None when the value is good.
    """
    example = f"e.g. '1.5 {unit}'"
    if isinstance(raw, bool) or raw is None or isinstance(raw, (list, dict)):
        return None, f"expected a number with unit '{unit}' ({example}), got {raw!r}"
    if isinstance(raw, (int, float)):
        if bare_ok:
            return float(raw), None
        return None, f"has no unit: write it as '{raw} {unit}'"
    m = _QUANTITY.match(str(raw))
    if m is None:
        return None, f"expected a number with unit '{unit}' ({example}), got {raw!r}"
    number, got_unit = float(m.group(1).replace(".", "", 1) if "n" in m.group(1).lower()
                             else m.group(1)), m.group(2)
    if not math.isfinite(number):
        return None, f"must be a finite number, got {raw!r}"
    if not got_unit:
        if bare_ok:
            return number, None
        return None, f"has no unit: write it as '{m.group(1)} {unit}'"
    if _normalise_unit(got_unit) != _normalise_unit(unit):
        return None, f"unit must be '{unit}', got '{got_unit}' (values are not converted)"
    return number, None


def _parse_speeds(raw: Any, bare_ok: bool) -> tuple[tuple[float, ...] | None, str | None]:
    usage = "expected 'start:stop:step km/h' (e.g. '10:120:10 km/h') or 'v1, v2, ... km/h'"
    if not isinstance(raw, (str, int, float)) or isinstance(raw, bool):
        return None, f"{usage}, got {raw!r}"
    text = str(raw).strip()
    if text.endswith("km/h"):
        text = text[: -len("km/h")].strip()
    elif not bare_ok:
        return None, f"needs its unit: {usage}"
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3:
                return None, f"{usage}, got {raw!r}"
            start, stop, step = parts
            if not all(math.isfinite(p) for p in parts) or step <= 0 or stop < start:
                return None, f"needs start <= stop and step > 0, got {raw!r}"
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 10000:
                return None, f"gives {n} speeds; at most 10000 are allowed"
            speeds = tuple(round(start + i * step, 9) for i in range(n))
        else:
            speeds = tuple(float(p) for p in text.replace(",", " ").split())
    except ValueError:
        return None, f"{usage}, got {raw!r}"
    if not speeds:
        return None, "needs at least one speed"
    if not all(math.isfinite(v) and v > 0 for v in speeds):
        return None, f"speeds must be finite and > 0 km/h, got {raw!r}"
    if any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
        return None, f"speeds must be strictly increasing, got {raw!r}"
    return speeds, None


def _parse_band(raw: Any, bare_ok: bool) -> tuple[tuple[float, float] | None, str | None]:
    usage = "expected two frequencies, e.g. [0.01 Hz, 2 Hz]"
    if isinstance(raw, str):
        raw = raw.replace(",", " ").replace("Hz", " Hz ").split()
        raw = [p for p in raw if p != "Hz"]
        bare_ok = True
    if not isinstance(raw, (list, tuple)) or len(raw) != 2:
        return None, f"{usage}, got {raw!r}"
    values = []
    for item in raw:
        x, problem = parse_quantity(item, "Hz", bare_ok)
        if problem:
            return None, problem
        values.append(x)
    lo, hi = values
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        return None, f"needs 0 < fmin < fmax, got {_fmt(lo)} and {_fmt(hi)} Hz"
    return (lo, hi), None


def _parse_value(field: dataclasses.Field, raw: Any, bare_ok: bool) -> tuple[Any, str | None]:
    """Parse one value according to the field's metadata; returns (value, problem)."""
    meta = field.metadata
    kind = meta["kind"]
    if kind == "quantity":
        x, problem = parse_quantity(raw, meta["unit"], bare_ok)
        if problem:
            return None, problem
        problem = check_bound(meta["check"], x)
        return x, problem
    if kind == "number":
        x = _parse_number(raw)
        if x is None:
            return None, f"expected a plain number, got {raw!r}"
        return x, check_bound(meta["check"], x)
    if kind == "integer":
        if isinstance(raw, str) and re.fullmatch(r"\s*\d+\s*", raw):
            raw = int(raw)
        if isinstance(raw, bool) or not isinstance(raw, int):
            return None, f"expected a whole number, got {raw!r}"
        if not meta["min"] <= raw <= meta["max"]:
            return None, f"must be between {meta['min']} and {meta['max']}, got {raw}"
        return raw, None
    if kind == "choice":
        options = meta["options"]
        if raw not in options:
            return None, f"must be one of {', '.join(options)}; got {raw!r}"
        return raw, None
    if kind == "speeds":
        return _parse_speeds(raw, bare_ok)
    if kind == "band":
        return _parse_band(raw, bare_ok)
    raise AssertionError(f"unknown field kind {kind}")  # pragma: no cover - schema bug


# --------------------------------------------------------------------------------------------
# The file.


def where_in(source: str, data: Any, key: str) -> str:
    """``source:line`` of ``key`` in a mapping read by :func:`read_yaml` (or just source)."""
    lines = getattr(data, "lines", None)
    if lines and key in lines:
        return f"{source}:{lines[key]}"
    return source


def _split_assumed(raw: Any, where: str, dotted: str) -> tuple[Any, str | None]:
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


def parse_config(data: Any, source: str, overrides: Iterable[Override] = ()) -> Config:
    """Validate plain data (as read from a vehicle file) and build a :class:`Config`.

    Parameters
    ----------
    data : mapping
        The file's content.
    source : str
        Name of the file, used in error messages.
    overrides : iterable of Override
        Values that replace the file's (command-line options and ``--set``).

    Raises
    ------
    ConfigError
        On the first problem found, naming file, key and problem.
    """
    if not isinstance(data, dict):
        raise ConfigError(source, "", "must be a mapping of sections (lateral:, cabin:, ...), "
                          f"got {type(data).__name__}")
    overrides = list(overrides)
    by_key: dict[str, Override] = {}
    known = {f"{s}.{f.name}" for s, cls in SECTIONS.items() for f in dataclasses.fields(cls)}
    for ov in overrides:
        if ov.key not in known:
            section = ov.key.split(".")[0]
            hint = ""
            if section in SECTIONS:
                names = ", ".join(f.name for f in dataclasses.fields(SECTIONS[section]))
                hint = f" (keys of '{section}': {names})"
            elif "." not in ov.key:
                hint = " (write section.key, e.g. lateral.sigma_f)"
            raise ConfigError(ov.origin, ov.key, f"no such parameter{hint}")
        by_key[ov.key] = ov

    expected = ["name", *SECTIONS]
    for key in data:
        if key not in expected:
            raise ConfigError(where_in(source, data, key), key,
                              f"unknown section (expected: {', '.join(expected)})")
    for key in expected:
        if key not in data:
            raise ConfigError(source, key, "missing" + (" section" if key != "name" else ""))
    name = data["name"]
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(where_in(source, data, "name"), "name", "must be a non-empty text")

    assumptions: dict[str, str] = {}
    applied: dict[str, str] = {}
    built: dict[str, Any] = {}
    for section, cls in SECTIONS.items():
        body = data[section]
        swhere = where_in(source, data, section)
        if not isinstance(body, dict):
            raise ConfigError(swhere, section, f"must be a mapping of keys, got {body!r}")
        names = [f.name for f in dataclasses.fields(cls)]
        for key in body:
            if key not in names:
                raise ConfigError(where_in(source, body, key), f"{section}.{key}",
                                  f"unknown key (keys of '{section}': {', '.join(names)})")
        values = {}
        for f in dataclasses.fields(cls):
            dotted = f"{section}.{f.name}"
            if f.name not in body:
                raise ConfigError(swhere, dotted, _missing_text(f))
            where = where_in(source, body, f.name)
            raw, reason = _split_assumed(body[f.name], where, dotted)
            if isinstance(reason, ConfigError):
                raise reason
            bare_ok = False
            if reason is not None and dotted not in by_key:
                assumptions[dotted] = reason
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
    notes = _cross_checks(vehicle, built["sweep"], source, data, by_key)
    return Config(source=source, name=name.strip(), vehicle=vehicle, sweep=built["sweep"],
                  assumptions=assumptions, notes=tuple(notes), overrides=applied)


def _missing_text(f: dataclasses.Field) -> str:
    meta = f.metadata
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    symbol = f"{meta['symbol']}, " if meta.get("symbol") else ""
    return f"missing ({symbol}{meta['doc']}{unit})"


def _cross_checks(vehicle: VehicleParams, sweep: SweepSettings, source: str, data: Any,
                  by_key: Mapping[str, Override]) -> list[str]:
    """Checks that involve more than one value; returns notes that are not errors."""

    def fail(dotted: str, problem: str) -> None:
        section, key = dotted.split(".")
        where = by_key[dotted].origin if dotted in by_key else where_in(source, data.get(section,
                                                                                       {}), key)
        raise ConfigError(where, dotted, problem)

    lat, cab, hyd = vehicle.lateral, vehicle.cabin, vehicle.hydraulics
    if abs(lat.a + lat.b - lat.L) > 1e-3 * lat.L:
        fail("lateral.L", f"must equal a + b = {_fmt(lat.a + lat.b)} m, got {_fmt(lat.L)} m")
    if cab.a_c >= lat.L:
        fail("cabin.a_c", f"must be less than the wheelbase L = {_fmt(lat.L)} m, "
                          f"got {_fmt(cab.a_c)} m")
    if cab.a_theta >= lat.L:
        fail("cabin.a_theta", f"must be less than the wheelbase L = {_fmt(lat.L)} m, "
                              f"got {_fmt(cab.a_theta)} m")
    if cab.m_c >= lat.m:
        fail("cabin.m_c", f"must be less than the total mass m = {_fmt(lat.m)} kg, "
                          f"got {_fmt(cab.m_c)} kg")
    zero_load_gain = hyd.C_e * math.sqrt(hyd.P_s)
    if hyd.K_q > zero_load_gain * (1 + 1e-9):
        fail("hydraulics.K_q", f"cannot exceed the zero-load flow gain C_e·√P_s = "
                               f"{zero_load_gain:.4g} m^3/s, got {hyd.K_q:.4g} m^3/s")
    notes = []
    parts = cab.m_c + cab.m_r
    if abs(parts - lat.m) > 0.1 * lat.m:
        fail("lateral.m", f"differs from m_c + m_r = {_fmt(parts)} kg by more than 10%")
    if abs(parts - lat.m) > 1e-6 * lat.m:
        notes.append(f"lateral.m = {_fmt(lat.m)} kg differs from cabin.m_c + cabin.m_r = "
                     f"{_fmt(parts)} kg ({100 * (parts - lat.m) / lat.m:+.1f}%); the linear "
                     "model uses m as given")
    return notes


def load_config(path: str | Path, overrides: Iterable[Override] = ()) -> Config:
    """Read and validate a vehicle file.

    Parameters
    ----------
    path : str or Path
        The YAML vehicle file.
    overrides : iterable of Override, optional
        Values replacing the file's, e.g. ``[Override("lateral.sigma_f", "0.3")]``.

    Returns
    -------
    Config

    Raises
    ------
    ConfigError
        Naming the file, line, dotted key and problem.
    """
    return parse_config(read_yaml(path), str(path), overrides)


def parse_set_option(text: str) -> Override:
    """Parse one ``--set section.key=value`` option."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError("--set", text, "expected section.key=value, e.g. lateral.sigma_f=0.3")
    return Override(key.strip(), value.strip(), "--set")
