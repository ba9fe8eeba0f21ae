"""Variants: a vehicle file that ``extends:`` another, merged into one mapping.

A *variant* says ``extends: base.yaml`` (a path relative to the variant) and gives only the
values it changes, section by section; the base may itself extend another file (a chain).
:func:`read_vehicle_file` merges the chain before any value is checked, and the merged mapping
remembers the file and line of every value, so that an error names the file that set the
value. A cycle, a missing base, or a key the base does not have is an error naming the
variant's file, line and the chain. :mod:`.vehicle_file` then validates the merged mapping.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ...errors import ConfigError
from ...params import SECTIONS
from .yaml_reader import key_text, read_yaml, referenced_file, shorten, where_in

__all__ = ["ResolvedFile", "read_vehicle_file", "MAX_CHAIN"]



class _Merged(dict[str, Any]):
    """A mapping merged from several files: the line and the file of each key."""

    lines: dict[str, int]
    files: dict[str, str]


def _merged(data: Mapping[str, Any], source: str) -> _Merged:
    out = _Merged(data)
    out.lines = dict(getattr(data, "lines", {}) or {})
    out.files = dict(getattr(data, "files", {}) or {})
    for key in out:
        out.files.setdefault(key, source)
    return out


@dataclasses.dataclass(frozen=True)
class ResolvedFile:
    """A vehicle file with its ``extends:`` chain merged.

    Attributes
    ----------
    data : mapping
        The merged content (``extends`` removed), as :func:`parse_config` takes it; each
        mapping remembers the file and line of every key.
    chain : tuple of str
        The file given, then its base, then the base's base, ... (paths as opened).
    """

    data: Any
    chain: tuple[str, ...]

    def where(self, dotted: str) -> tuple[str, int | None]:
        """(file, line) that set ``dotted`` (``"name"`` or ``"section.key"``)."""
        section, _, key = dotted.partition(".")
        body = self.data
        if key:
            body = self.data.get(section, {})
        else:
            key = section
        files = getattr(body, "files", {}) or {}
        lines = getattr(body, "lines", {}) or {}
        return files.get(key, self.chain[0]), lines.get(key)

    def origins(self) -> dict[str, str]:
        """Dotted key -> the file of the chain that set it."""
        out: dict[str, str] = {}
        if not isinstance(self.data, dict):
            return out
        for key, value in self.data.items():
            if isinstance(value, dict) and key in SECTIONS:
                for sub in value:
                    out[f"{key}.{sub}"] = self.where(f"{key}.{sub}")[0]
            else:
                out[key] = self.where(key)[0]
        return out


MAX_CHAIN = 16
"""Most files in one ``extends:`` chain (the file given and its bases); the bundled variants
use two."""


def _chain_text(chain: Iterable[str]) -> str:
    chain = list(chain)
    if len(chain) > 6:
        chain = [*chain[:3], f"... {len(chain) - 5} more ...", *chain[-2:]]
    return " -> ".join(chain)


def read_vehicle_file(path: str | Path) -> ResolvedFile:
    """Read a vehicle file and merge the files it ``extends:`` into one mapping.

    A base is opened only when its name passes
    :func:`~.yaml_reader.referenced_file` (a ``.yaml``/``.yml`` regular file of at most 1 MB),
    and used only when its top level is a mapping with tiltgain's keys; no message quotes
    the content of a file that is not a vehicle file. Absolute and ``../`` names are allowed
    (variants extend shared files); messages name the resolved path and the chain.

    Raises
    ------
    ConfigError
        On a cycle, a missing or unusable base, a chain longer than :data:`MAX_CHAIN`, a key
        or section the base does not have, or a bad ``extends`` value, naming the file, line
        and chain.
    """
    return _resolve(Path(path), (), ())


def _not_vehicle_file(data: Any) -> str | None:
    """Why ``data`` (a file's content) is not a vehicle file, without quoting it; None if it
    may be one."""
    if data is None:
        return "is empty, not a tiltgain vehicle file"
    if not isinstance(data, dict):
        what = {"str": "text", "list": "a list"}.get(type(data).__name__,
                                                     f"a {type(data).__name__}")
        return (f"is not a tiltgain vehicle file: its top level is {what}, not a mapping of "
                "name:, extends: and sections (lateral:, cabin:, ...)")
    known = {"name", "extends", *SECTIONS}
    if data and not any(key in known for key in data):
        return (f"is not a tiltgain vehicle file: none of its {len(data)} top-level keys is "
                "name:, extends: or a section (lateral:, cabin:, ...)")
    return None


def _resolve(path: Path, below: tuple[str, ...], real: tuple[Path, ...]) -> ResolvedFile:
    source = str(path)
    chain = (*below, source)
    tail = f" (chain: {_chain_text(chain)})" if below else ""
    try:
        data = read_yaml(path)
    except ConfigError as exc:
        if not below:
            raise
        raise ConfigError(exc.source, exc.key, f"{exc.problem}{tail}") from None
    problem = _not_vehicle_file(data)
    if problem:
        raise ConfigError(source, "", f"{problem}{tail}")
    if "extends" not in data:
        merged = _merged(data, source)
        for key, value in merged.items():
            if isinstance(value, dict):
                merged[key] = _merged(value, source)
        return ResolvedFile(merged, chain)
    where = where_in(source, data, "extends")
    if len(chain) >= MAX_CHAIN:
        raise ConfigError(where, "extends", f"the chain is longer than {MAX_CHAIN} files "
                          f"(chain: {_chain_text(chain)} -> ...)")
    text = data["extends"]
    base = referenced_file(where, "extends", text, path.parent, _chain_text(chain))
    here = (*real, path.resolve())
    resolved = base.resolve()
    if resolved in here:
        raise ConfigError(where, "extends", "makes a cycle: "
                          f"{_chain_text((*chain, str(base)))}")
    parent = _resolve(base, chain, here)
    return ResolvedFile(_overlay(parent, data, source), parent.chain)


def _overlay(base: ResolvedFile, data: Mapping[str, Any], source: str) -> _Merged:
    """The base's content with the variant's values put in; refuses what the base lacks."""
    chain = _chain_text(base.chain)
    merged = _merged(base.data, "")
    for key, value in data.items():
        if key == "extends":
            continue
        where = where_in(source, data, key)
        if key not in merged:
            if key == "name":
                merged[key] = value
                merged.lines[key] = getattr(data, "lines", {}).get(key, 0)
                merged.files[key] = source
                continue
            raise ConfigError(where, key_text(key), f"the base has no such section (chain: "
                              f"{chain}); a "
                              "variant can only change what its base gives")
        if key == "name" or not isinstance(merged[key], dict):
            merged[key] = value
            merged.lines[key] = getattr(data, "lines", {}).get(key, 0)
            merged.files[key] = source
            continue
        if not isinstance(value, dict):
            raise ConfigError(where, key, "must be a mapping of the keys the variant changes, "
                              f"got {shorten(value)}")
        body = _merged(merged[key], "")
        for sub, raw in value.items():
            if sub not in body:
                raise ConfigError(where_in(source, value, sub), f"{key}.{sub}",
                                  f"the base has no such key (chain: {chain}); a variant can "
                                  "only change values its base gives")
            body[sub] = raw
            body.lines[sub] = getattr(value, "lines", {}).get(sub, 0)
            body.files[sub] = source
        merged[key] = body
    return merged
