"""Provenance: what made an output — the tool's version and the digest of the vehicle file.

Every output file carries it: a comment line of a table, the first keys of a JSON document.
"""

from __future__ import annotations

from typing import Any

from .. import __version__
from ..config import Config

__all__ = ["provenance_line", "document"]


def provenance_line(config: Config, *details: str) -> str:
    """``tiltgain <version>; config sha256 <digest>; <vehicle>; <details>...`` on one line."""
    name = " ".join(config.name.split())
    return "; ".join((f"tiltgain {__version__}", f"config sha256 {config.digest()}", name,
                      *details))


def document(config: Config) -> dict[str, Any]:
    """The first keys of every JSON output: tool, version, config_sha256, vehicle."""
    return {"tool": "tiltgain", "version": __version__, "config_sha256": config.digest(),
            "vehicle": config.name}
