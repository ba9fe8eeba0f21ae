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
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ...errors import ConfigError
from ...params import SECTIONS
from .yaml_reader import read_yaml, where_in

__all__ = ["ResolvedFile", "read_vehicle_file"]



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


def _chain_text(chain: Iterable[str]) -> str:
    return " -> ".join(chain)


def read_vehicle_file(path: str | Path) -> ResolvedFile:
    """Read a vehicle file and merge the files it ``extends:`` into one mapping.

    Raises
    ------
    ConfigError
        On a cycle, a missing base, a key or section the base does not have, or a bad
        ``extends`` value, naming the file, line and chain.
    """
    return _resolve(Path(path), (), ())


def _resolve(path: Path, below: tuple[str, ...], real: tuple[Path, ...]) -> ResolvedFile:
    source = str(path)
    data = read_yaml(path)
    chain = (*below, source)
    if not isinstance(data, dict) or "extends" not in data:
        if not isinstance(data, dict):
            return ResolvedFile(data, chain)
        merged = _merged(data, source)
        for key, value in merged.items():
            if isinstance(value, dict):
                merged[key] = _merged(value, source)
        return ResolvedFile(merged, chain)
    where = where_in(source, data, "extends")
    text = data["extends"]
    if not isinstance(text, str) or not text.strip():
        raise ConfigError(where, "extends", "must name the base vehicle file, relative to this "
                          f"one (e.g. extends: ../clever.yaml), got {text!r}")
    base = Path(os.path.normpath(path.parent / text.strip()))
    here = (*real, path.resolve())
    if base.resolve() in here:
        raise ConfigError(where, "extends", "makes a cycle: "
                          f"{_chain_text((*chain, str(base)))}")
    if not base.is_file():
        what = "is a directory" if base.is_dir() else "does not exist"
        raise ConfigError(where, "extends", f"the base {base} {what} "
                          f"(chain: {_chain_text((*chain, str(base)))})")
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
            raise ConfigError(where, key, f"the base has no such section (chain: {chain}); a "
                              "variant can only change what its base gives")
        if key == "name" or not isinstance(merged[key], dict):
            merged[key] = value
            merged.lines[key] = getattr(data, "lines", {}).get(key, 0)
            merged.files[key] = source
            continue
        if not isinstance(value, dict):
            raise ConfigError(where, key, "must be a mapping of the keys the variant changes, "
                              f"got {value!r}")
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
