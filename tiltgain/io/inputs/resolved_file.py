"""The resolved vehicle file as text: every value with the file (or option) it came from.

What ``tiltgain show`` prints. The text is itself a valid vehicle file (the origins are YAML
comments), so ``tiltgain show variant.yaml > flat.yaml`` gives a file without ``extends:``
whose digest equals the variant's. With command-line overrides the output holds the values
actually used, so its digest is the run's :meth:`~tiltgain.config.Config.resolved_digest`
(the header names both).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ...config import Config
from ...params import SECTIONS
from ..formats.provenance import provenance_line
from .extends import ResolvedFile
from .quantities import format_value

__all__ = ["resolved_vehicle_text"]


def _yaml_value(value: Any) -> str:
    """One value as a YAML flow scalar, list or mapping on one line."""
    import yaml

    def plain(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        return v

    text = str(yaml.safe_dump(plain(value), default_flow_style=True, sort_keys=False,
                              allow_unicode=True, width=10**6)).strip()
    if text.endswith("\n..."):
        text = text[: -len("\n...")]
    elif text.endswith("..."):
        text = text[: -len("...")].strip()
    return text


def _exact(x: float) -> str:
    """A number that reads back to the same float: ``%g`` when that is exact, else repr.

    ``%g`` alone keeps 6 significant digits, so a value given as ``--set key=0.123456789``
    would read back as 0.123457 and the output's digest would differ from the values used.
    """
    text = format_value(x)
    return text if float(text) == float(x) else repr(float(x))


def _option_value(field: dataclasses.Field[Any], value: Any) -> str:
    """A value given on the command line, written back with its unit (exactly)."""
    meta = field.metadata
    kind = meta["kind"]
    if kind == "quantity":
        return f"{_exact(value)} {meta['unit']}"
    if kind == "speeds":
        return f"{', '.join(_exact(v) for v in value)} km/h"
    if kind == "band":
        return f"[{_exact(value[0])} Hz, {_exact(value[1])} Hz]"
    return _yaml_value(value)


def resolved_vehicle_text(resolved: ResolvedFile, config: Config) -> str:
    """The merged vehicle file with the origin of every value as a comment.

    Parameters
    ----------
    resolved : ResolvedFile
        The merged content of the file and its ``extends:`` chain.
    config : Config
        The same file validated (with the command line's overrides).

    Returns
    -------
    str
        YAML: a header naming the chain and digest, then ``key: value  # file:line`` with
        ``; assumed`` for values the files mark as assumptions (not in Table 1) and the
        option's name for values from the command line.
    """
    rows: list[tuple[str, str]] = []

    def where(dotted: str) -> str:
        if dotted in config.overrides:
            return config.origins.get(dotted, "--set")
        file, line = resolved.where(dotted)
        return f"{file}:{line}" if line else file

    rows.append((f"name: {_yaml_value(config.name)}", where("name")))
    resolved_values = config.resolved()
    for section, cls in SECTIONS.items():
        rows.append((f"{section}:", ""))
        body = resolved.data[section]
        for field in dataclasses.fields(cls):
            dotted = f"{section}.{field.name}"
            if dotted in config.overrides:
                text = _option_value(field, resolved_values[section][field.name])
            else:
                text = _yaml_value(body[field.name])
            note = where(dotted)
            if dotted in config.assumptions:
                note += "; assumed"
            rows.append((f"  {field.name}: {text}", note))
    width = min(max(len(r[0]) for r in rows if len(r[0]) <= 48), 48)
    chain = " -> ".join(config.chain or (config.source,))
    n_assumed = len(config.assumptions)
    lines = [f"# {config.name}: resolved vehicle file",
             f"# chain: {chain}",
             f"# {provenance_line(config)}",
             *([f"# resolved sha256 {config.resolved_digest()} (the values below, with the "
                "overrides: the digest of this text read as a vehicle file)"]
               if config.overrides else []),
             f"# each value: the file and line (or the option) it came from; 'assumed' marks the "
             f"{n_assumed} values the files mark as not in Table 1 (with their reasons)"]
    for text, note in rows:
        lines.append(f"{text:<{width}}  # {note}" if note else text)
    return "\n".join(lines) + "\n"
