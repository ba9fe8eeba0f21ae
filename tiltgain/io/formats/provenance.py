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

import hashlib
import os
from collections.abc import Mapping
from pathlib import PurePath
from typing import Any

from ... import __version__
from ...config import Config

__all__ = ["provenance_line", "overrides_text", "document", "chain_names", "png_metadata",
           "table_sha256"]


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


def table_sha256(text: str) -> str:
    """SHA-256 of a table's text as written (UTF-8, Unix newlines), as the sidecar records
    it in ``table_sha256`` (read back by
    :func:`tiltgain.io.inputs.schedule_file.check_digest`)."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
