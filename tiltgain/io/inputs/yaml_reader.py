"""YAML reading for every file tiltgain reads: plain data plus the line of every key.

Duplicate keys are refused, keys must be names, and every problem is a one-line
:class:`~tiltgain.errors.ConfigError` naming the file and line.

The reader cannot be turned against the machine: a file larger than :data:`MAX_BYTES`, nested
deeper than :data:`MAX_DEPTH`, or using aliases (``*name``, which can multiply a small file
into billions of elements) is refused before it is built; a binary file or one that is not
UTF-8 is refused; and no message shows more than a shortened value (:func:`shorten`) with
control characters escaped, so every message is one short line.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

from ...errors import ConfigError

__all__ = ["MAX_BYTES", "MAX_DEPTH", "read_yaml", "read_text_file", "shorten", "where_in"]

MAX_BYTES = 1_000_000
"""Largest file read [bytes]; the bundled vehicle file is under 10 kB."""
MAX_DEPTH = 20
"""Deepest nesting of mappings and lists; the bundled files need 4."""
_SHOW = 60


def _escape(text: str) -> str:
    """Control characters as escapes (``\\x07``), so a message stays one line."""
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
                   for ch in text)


def shorten(value: Any, limit: int = _SHOW) -> str:
    """A value as a message shows it: like ``repr`` but at most ``limit`` characters.

    Never builds the representation of a whole large structure (its cost is bounded by
    ``limit``), and escapes control characters.
    """
    budget = [limit + 1]

    def walk(x: Any, depth: int) -> str:
        if budget[0] <= 0:
            return ""
        if isinstance(x, str):
            text = repr(x[: budget[0] + 2])
        elif isinstance(x, dict):
            parts = []
            for k, v in list(x.items())[: budget[0]]:
                if budget[0] <= 0 or depth > 8:
                    break
                parts.append(f"{walk(k, depth + 1)}: {walk(v, depth + 1)}")
            text = "{" + ", ".join(parts) + "}"
        elif isinstance(x, (list, tuple)):
            parts = []
            for v in list(x[: budget[0]]):
                if budget[0] <= 0 or depth > 8:
                    break
                parts.append(walk(v, depth + 1))
            text = "[" + ", ".join(parts) + "]"
        elif isinstance(x, int) and not isinstance(x, bool) and x.bit_length() > 200:
            text = f"<a {x.bit_length()}-bit integer>"
        else:
            text = repr(x)[: budget[0] + 2]
        budget[0] -= len(text)
        return text

    text = _escape(walk(value, 0))
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _Mapping(dict[str, Any]):
    """A YAML mapping that remembers the line of each key (1-based)."""

    lines: dict[str, int]


def _yaml_loader() -> Any:
    import yaml

    class Loader(yaml.SafeLoader):
        _depth = 0

        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                raise yaml.composer.ComposerError(
                    None, None, f"aliases (*{_escape(str(event.anchor))[:40]}) are not allowed "
                    "in tiltgain files; write the value out", event.start_mark)
            self._depth += 1
            try:
                if self._depth > MAX_DEPTH:
                    raise yaml.composer.ComposerError(
                        None, None, f"nested more than {MAX_DEPTH} levels deep",
                        self.peek_event().start_mark)
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1

    def construct_mapping(loader: Any, node: Any, deep: bool = False) -> _Mapping:
        loader.flatten_mapping(node)
        out = _Mapping()
        out.lines = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=deep)
            if not isinstance(key, str):
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {shorten(key)} is not a name", key_node.start_mark)
            if key in out:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {shorten(key)}", key_node.start_mark)
            out[key] = loader.construct_object(value_node, deep=True)
            out.lines[key] = key_node.start_mark.line + 1
        return out

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    return Loader


def read_text_file(path: str | Path, what: str = "file") -> str:
    """The text of a small UTF-8 file, or a one-line :class:`ConfigError`.

    Refuses a missing file, a folder, a pipe or device, a file larger than :data:`MAX_BYTES`,
    a binary file (one holding NUL bytes) and text that is not UTF-8.
    """
    source = str(path)
    try:
        info = os.stat(path)
        if stat.S_ISDIR(info.st_mode):
            raise IsADirectoryError
        if not stat.S_ISREG(info.st_mode):   # a pipe or a device could block or never end
            raise ConfigError(source, "", "is not a regular file (a pipe or a device)")
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(source, "", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(source, "", "is a directory, not a file") from None
    except OSError as exc:
        raise ConfigError(source, "", f"cannot be read ({exc.strerror or exc})") from None
    if len(raw) > MAX_BYTES:
        raise ConfigError(source, "", f"is larger than {MAX_BYTES // 1000} kB; a {what} is "
                                      "a few kB of text")
    if b"\x00" in raw:
        raise ConfigError(source, "", f"is a binary file, not a {what} (it holds NUL bytes)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ConfigError(f"{source}:{line}", "", f"is not UTF-8 text (byte 0x"
                          f"{raw[exc.start]:02x} at offset {exc.start})") from None
    return text.removeprefix("\ufeff")


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file into plain data; mappings are :class:`_Mapping` with key lines.

    Raises
    ------
    ConfigError
        If the file cannot be read, is too large, binary or not UTF-8, is not valid YAML,
        nests too deep or uses aliases (with the line of the error).
    """
    import yaml

    source = str(path)
    text = read_text_file(path, "YAML file")
    try:
        return yaml.load(text, Loader=_yaml_loader())  # noqa: S506 - SafeLoader subclass
    except yaml.reader.ReaderError as exc:
        number = text[: exc.position].count("\n") + 1
        char = exc.character if isinstance(exc.character, str) else chr(exc.character)
        raise ConfigError(f"{source}:{number}", "", f"not valid YAML: control character "
                          f"{_escape(char)} (U+{ord(char):04X}) is not allowed") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"{source}{line}", "",
                          f"not valid YAML: {_escape(str(problem))[:200]}") from None
    except RecursionError:  # pragma: no cover - MAX_DEPTH stops it first
        raise ConfigError(source, "", f"nested more than {MAX_DEPTH} levels deep") from None
    except (ValueError, OverflowError, TypeError) as exc:
        # e.g. an integer of more than 4300 digits, a timestamp out of range
        raise ConfigError(source, "", f"holds a value YAML cannot build "
                                      f"({_escape(str(exc))[:120]})") from None


def where_in(source: str, data: Any, key: str) -> str:
    """``source:line`` of ``key`` in a mapping read by :func:`read_yaml` (or just source).

    A mapping merged from several files (``extends:``) also remembers the file of each key
    (its ``files``); that file then replaces ``source``.
    """
    files = getattr(data, "files", None)
    if files and key in files:
        source = files[key]
    lines = getattr(data, "lines", None)
    if lines and key in lines:
        return f"{source}:{lines[key]}"
    return source
