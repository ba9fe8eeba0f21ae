"""YAML reading for every file tiltgain reads: plain data plus the line of every key.

Duplicate keys are refused, keys must be names, and every problem is a one-line
:class:`~tiltgain.errors.ConfigError` naming the file and line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import ConfigError

__all__ = ["read_yaml", "where_in"]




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
