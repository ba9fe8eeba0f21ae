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
import re
import stat
from pathlib import Path
from typing import Any

from ...errors import ConfigError

__all__ = ["MAX_BYTES", "MAX_DEPTH", "read_yaml", "read_text_file", "referenced_file",
           "shorten", "key_text", "where_in"]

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


_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]{0,59}")


def key_text(key: Any) -> str:
    """A key as a message names it: the key itself when it looks like a name (letters, digits,
    ``_.-``, at most 60), else only what it is, so that no message quotes the content of a
    file that is not one of tiltgain's (a line of text read as a key)."""
    if isinstance(key, str) and _NAME.fullmatch(key):
        return key
    return "(a key that is not a name)" if isinstance(key, str) else \
        f"(a key of type {type(key).__name__})"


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
                    None, None, "aliases (*name) are not allowed "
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
                    None, None, f"a key of type {type(key).__name__} is not a name",
                    key_node.start_mark)
            if key in out:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key '{key_text(key)}'", key_node.start_mark)
            out[key] = loader.construct_object(value_node, deep=True)
            out.lines[key] = key_node.start_mark.line + 1
        return out

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    return Loader


def read_text_file(path: str | Path, what: str = "file") -> str:
    """The text of a small UTF-8 file, or a one-line :class:`ConfigError`.

    Refuses a missing file, a folder, a pipe or device, a file larger than :data:`MAX_BYTES`,
    a binary file (one holding NUL bytes) and text that is not UTF-8. The file is opened
    without blocking and its type checked on the open descriptor, so a pipe put in its place
    cannot hang the reader; nothing of a refused file's content is quoted.
    """
    source = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise ConfigError(source, "", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(source, "", "is a directory, not a file") from None
    except (OSError, ValueError) as exc:     # ValueError: a NUL in the name
        raise ConfigError(source, "", f"cannot be read ({_os_problem(exc)})") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise ConfigError(source, "", "is a directory, not a file")
        if not stat.S_ISREG(info.st_mode):   # a pipe or a device could block or never end
            raise ConfigError(source, "", "is not a regular file (a pipe or a device)")
        if info.st_size > MAX_BYTES:
            raise ConfigError(source, "", f"is larger than {MAX_BYTES // 1000} kB; a {what} "
                                          "is a few kB of text")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            raw = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ConfigError(source, "", f"cannot be read ({_os_problem(exc)})") from None
    finally:
        os.close(fd)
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


def _os_problem(exc: BaseException) -> str:
    """An operating-system error in words, without the path (the message names it)."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return "its name holds a NUL character" if isinstance(exc, ValueError) else str(exc)[:80]


_QUOTED = re.compile(r"'([^']{2,})'|\"([^\"]{2,})\"")


def _yaml_problem(text: str) -> str:
    """A YAML parser's problem without the file's content: quoted text (a tag, a token the
    parser found) is left out unless it is a name (``duplicate key 'rise'``) or a token
    (``'<scalar>'``); a single character is kept (``found character '\\t'``)."""

    def hide(m: re.Match[str]) -> str:
        inner = m.group(1) or m.group(2) or ""
        if _NAME.fullmatch(inner) or re.fullmatch(r"<[a-z ]+>", inner):
            return m.group(0)
        return "'...'"

    return _escape(_QUOTED.sub(hide, text))[:200]


def referenced_file(where: str, key: str, text: Any, base: Path, chain: str = "",
                    suffixes: tuple[str, ...] = (".yaml", ".yml")) -> Path:
    """A file named inside another (``extends:``, a study's ``vehicle:``, ``variants:``,
    ``checks:``), checked before it is opened; ``chain`` is the ``extends:`` chain so far,
    which messages name with this file at its end.

    The name must be text without control characters, each part at most 255 bytes, relative
    to ``base`` (the folder of the file that names it) or absolute; the file must end in one
    of ``suffixes`` and be a regular file (not a folder, a pipe or a device). Nothing is
    opened here, so nothing of a file that is not one of tiltgain's is ever read or quoted.

    Returns the path as it will be opened; every message names it resolved.

    Raises
    ------
    ConfigError
        At ``where`` (``file:line``), naming ``key``, the resolved path and ``chain``.
    """
    tail = f" (chain: {chain})" if chain else ""
    if not isinstance(text, str) or not text.strip():
        raise ConfigError(where, key, f"must name a {'/'.join(suffixes)} file, relative to "
                          f"this one, got {shorten(text)}{tail}")
    name = text.strip()
    if any(not ch.isprintable() for ch in name):
        raise ConfigError(where, key, f"the file name {shorten(name)} holds a control "
                          f"character{tail}")
    if len(name.encode("utf-8", "surrogatepass")) > 4000 or any(
            len(part.encode("utf-8", "surrogatepass")) > 255 for part in name.split("/")):
        raise ConfigError(where, key, f"the file name {shorten(name)} is longer than a file "
                          f"system allows (255 bytes a part){tail}")
    path = Path(os.path.normpath(base / name))
    shown = os.path.abspath(path)
    tail = f" (chain: {chain} -> {path})" if chain else ""
    if path.suffix.lower() not in suffixes:
        raise ConfigError(where, key, f"{shown} is not a {' or '.join(suffixes)} file, so it "
                          f"is not read{tail}")
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ConfigError(where, key, f"{shown} does not exist{tail}") from None
    except (OSError, ValueError) as exc:
        raise ConfigError(where, key, f"{shown} cannot be used ({_os_problem(exc)}){tail}") \
            from None
    if stat.S_ISDIR(info.st_mode):
        raise ConfigError(where, key, f"{shown} is a directory, not a file{tail}")
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError(where, key, f"{shown} is not a regular file (a pipe or a "
                          f"device){tail}")
    if info.st_size > MAX_BYTES:
        raise ConfigError(where, key, f"{shown} is larger than {MAX_BYTES // 1000} kB{tail}")
    return path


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
                          f"not valid YAML: {_yaml_problem(str(problem))}") from None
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
