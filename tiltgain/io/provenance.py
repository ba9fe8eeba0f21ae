"""Provenance: what made an output — the tool's version and the digest of the vehicle file.

Every output file carries it: a comment line of a table, the first keys of a JSON document.
"""

from __future__ import annotations

import os
from pathlib import PurePath
from typing import Any

from .. import __version__
from ..config import Config

__all__ = ["provenance_line", "document", "chain_names"]


def provenance_line(config: Config, *details: str) -> str:
    """``tiltgain <version>; config sha256 <digest>; <vehicle>; <details>...`` on one line."""
    name = " ".join(config.name.split())
    return "; ".join((f"tiltgain {__version__}", f"config sha256 {config.digest()}", name,
                      *details))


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
    """The first keys of every JSON output: tool, version, config_sha256, vehicle, chain."""
    return {"tool": "tiltgain", "version": __version__, "config_sha256": config.digest(),
            "vehicle": config.name, "chain": chain_names(config)}
