"""Reading a look-up table written by ``tiltgain sweep`` (schedule.csv) into a GainTable.

The non-linear model then reads the gains a controller would read
(:class:`~tiltgain.linear.controller.GainTable`): Kδθ, Kδd and Kθd interpolated linearly in
speed and clamped at the ends, exactly as the C header's ``tiltgain_*_at`` do.

schedule.csv is plain CSV (a header line, then rows); its provenance is in the sidecar
``schedule.meta.json`` beside it (its ``summary`` line becomes the table's provenance). Files of
earlier versions, whose first line is a ``#`` comment holding the provenance, are read too.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..linear.controller import GainTable
from ..units import kmh_to_ms

__all__ = ["read_schedule_csv", "meta_path"]

_NEEDED = ("speed_kmh", "K_dtheta", "K_delta_d", "K_theta_d", "status")


def read_schedule_csv(path: str | Path) -> GainTable:
    """Read ``schedule.csv``.

    Raises
    ------
    ConfigError
        If the file is missing, lacks a needed column, or holds a bad number.
    """
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(source, "", f"cannot be read ({exc.strerror or exc})") from None
    lines = text.splitlines()
    comment = lines[0][1:].strip() if lines and lines[0].startswith("#") else ""
    if not comment:
        comment = _sidecar_summary(Path(path))
    body = [line for line in lines if not line.startswith("#")]
    rows = list(csv.DictReader(io.StringIO("\n".join(body))))
    if not rows:
        raise ConfigError(source, "", "has no rows (expected a schedule.csv from tiltgain sweep)")
    missing = [c for c in _NEEDED if c not in rows[0]]
    if missing:
        raise ConfigError(source, missing[0], "column missing (expected a schedule.csv from "
                          "tiltgain sweep)")
    columns = {}
    for name in _NEEDED[:-1]:
        try:
            columns[name] = np.array([float(r[name]) for r in rows])
        except (TypeError, ValueError):
            raise ConfigError(source, name, "holds a value that is not a number") from None
        if not np.all(np.isfinite(columns[name])):
            raise ConfigError(source, name, "holds a non-finite value")
    if np.any(np.diff(columns["speed_kmh"]) <= 0):
        raise ConfigError(source, "speed_kmh", "speeds must be strictly increasing")
    return GainTable(speeds=kmh_to_ms(columns["speed_kmh"]), K_dtheta=columns["K_dtheta"],
                     K_delta_d=columns["K_delta_d"], K_theta_d=columns["K_theta_d"],
                     status=tuple(r["status"] for r in rows), source=source,
                     provenance=comment)


def meta_path(path: str | Path) -> Path:
    """The sidecar of a schedule CSV: ``schedule.csv`` -> ``schedule.meta.json``."""
    p = Path(path)
    return p.with_name(p.stem + ".meta.json")


def _sidecar_summary(path: Path) -> str:
    """The provenance line from the sidecar, or ``""`` when there is none."""
    meta = meta_path(path)
    try:
        doc = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return ""
    summary = doc.get("summary") if isinstance(doc, dict) else None
    return summary if isinstance(summary, str) else ""
