"""Reading a look-up table written by ``tiltgain sweep`` (schedule.csv) into a GainTable.

The non-linear model then reads the gains a controller would read
(:class:`~tiltgain.linear.controller.GainTable`): Kδθ, Kδd and Kθd interpolated linearly in
speed and clamped at the ends, exactly as the C header's ``tiltgain_*_at`` do.

schedule.csv is plain CSV (a header line, then rows); its provenance is in the sidecar
``schedule.meta.json`` beside it (its ``summary`` line becomes the table's provenance). Files of
earlier versions, whose first line is a ``#`` comment holding the provenance, are read too.

A table is checked on the way in: the file must be small UTF-8 text, every gain finite, the
steering gain Kδθ in the range ``sweep.k_max`` may take (so never negative), speeds strictly
increasing inside the plausible speed range, every status one the sweep writes. Whether it was
made from the vehicle file in use is checked by :func:`check_digest` against the digest in the
table's provenance (:func:`table_digest`).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from ...config import Config
from ...errors import ConfigError
from ...linear.controller import GainTable
from ...params import MAX_SPEEDS, SPEED_RANGE_KMH, SweepSettings
from ...units import kmh_to_ms
from .yaml_reader import read_text_file, shorten

__all__ = ["STATUSES", "read_schedule_csv", "meta_path", "table_digest", "check_digest"]

_NEEDED = ("speed_kmh", "K_dtheta", "K_delta_d", "K_theta_d", "status")
STATUSES = ("ok", "held", "least-rise", "infeasible")
"""The status values a table may hold (``infeasible`` only in tables of older versions)."""
_DIGEST = re.compile(r"config sha256 ([0-9a-f]{64})\b")
_SHA256 = re.compile(r"[0-9a-f]{64}")
_NUMBER = re.compile(r"-?(?:[0-9]{1,30}(?:\.[0-9]{0,30})?|\.[0-9]{1,30})(?:[eE][-+]?[0-9]{1,3})?")
"""A number as tiltgain's tables write one: no ``_`` (Python's float() takes ``1_0`` as 10),
no spaces, no nan or inf, at most 30 digits on either side of the point."""


def table_digest(comment: str) -> str | None:
    """The vehicle file's digest written in a table's provenance line, or None.

    The line (the ``summary`` of ``schedule.meta.json``, or the comment line of an older table)
    is written by :func:`tiltgain.io.formats.provenance.provenance_line` (``tiltgain
    <version>; config sha256 <64 hex digits>; ...``); this is the one place that reads it
    back.
    """
    m = _DIGEST.search(comment)
    return m.group(1) if m else None


def check_digest(table: GainTable, config: Config, config_source: str) -> None:
    """Refuse a table that was not made for the vehicle in use.

    The table's sidecar ``schedule.meta.json`` records ``vehicle_sha256``, the digest of the
    vehicle values its gains were designed for (overrides included, sweep settings left out);
    it must equal :meth:`~tiltgain.config.Config.vehicle_digest` of this run. A table without
    it (an older version's) is matched by the vehicle file's digest in its provenance line.

    Parameters
    ----------
    table : GainTable
        As read by :func:`read_schedule_csv`.
    config : Config
        The vehicle of the run, with its overrides.
    config_source : str
        The vehicle file, for the message.

    First, when there is a sidecar, it must record ``table_sha256`` and the CSV must be the
    one it describes: the SHA-256 of its text must equal it, so a schedule.csv copied from
    another table, or edited, beside a right sidecar is refused, and so is one whose sidecar
    lost the key (or holds something else there). A sidecar that cannot be read is refused
    too. Only a table of an older version, with its provenance in a comment line and no
    sidecar, is matched by the digest of that line alone.

    Raises
    ------
    ConfigError
        Naming both files and both digests; ``--ignore-digest`` is the way out.
    """
    meta = _sidecar(Path(table.source))
    recorded_table = meta.get("table_sha256")
    if meta:
        from ..formats.provenance import table_sha256

        if not isinstance(recorded_table, str) or not _SHA256.fullmatch(recorded_table):
            raise ConfigError(table.source, "", f"its sidecar {meta_path(table.source)} "
                              "records no table_sha256 (64 hex digits), so the CSV cannot be "
                              "matched to it (sweep again, or --ignore-digest to use it "
                              "anyway)")
        actual = table_sha256(read_text_file(table.source, "schedule.csv"))
        if actual != recorded_table:
            raise ConfigError(table.source, "", f"does not match its sidecar "
                              f"{meta_path(table.source)}: the CSV's sha256 {actual[:16]}... "
                              f"differs from the table_sha256 {recorded_table[:16]}... "
                              "recorded there (the CSV was edited or copied from another "
                              "table; sweep again, or --ignore-digest to use it anyway)")
    recorded = meta.get("vehicle_sha256") if isinstance(meta.get("vehicle_sha256"), str) \
        else None
    if recorded is not None:
        expected, what = config.vehicle_digest(), "vehicle sha256"
        found: str | None = recorded
    else:
        expected, what = config.digest(), "config sha256"
        found = table_digest(table.provenance)
    if found is None:
        raise ConfigError(table.source, "", "names no config sha256 (no schedule.meta.json "
                          f"beside it), so it cannot be matched to {config_source} "
                          "(--ignore-digest uses it anyway)")
    if found != expected:
        raise ConfigError(table.source, "", f"was made for another vehicle: its {what} "
                          f"{found[:16]}... differs from {config_source}'s {expected[:16]}... "
                          "with the options given (sweep again for this vehicle, or "
                          "--ignore-digest to use it anyway)")


def read_schedule_csv(path: str | Path) -> GainTable:
    """Read ``schedule.csv``.

    Raises
    ------
    ConfigError
        If the file is missing, binary, not UTF-8, lacks a needed column, holds a bad number,
        a negative or non-finite gain, a speed out of range or an unknown status.
    """
    source = str(path)
    text = read_text_file(path, "schedule.csv")
    lines = text.splitlines()
    comment = lines[0][1:].strip() if lines and lines[0].startswith("#") else ""
    if not comment:
        comment = _sidecar_summary(Path(path))
    body = [line for line in lines if not line.startswith("#")]
    try:
        rows = list(csv.DictReader(io.StringIO("\n".join(body))))
    except csv.Error as exc:
        raise ConfigError(source, "", f"is not a CSV table ({str(exc)[:80]})") from None
    if len(rows) > MAX_SPEEDS:
        raise ConfigError(source, "", f"has {len(rows)} rows; at most {MAX_SPEEDS} speeds are "
                                      "allowed")
    if not rows:
        raise ConfigError(source, "", "has no rows (expected a schedule.csv from tiltgain sweep)")
    missing = [c for c in _NEEDED if c not in rows[0]]
    if missing:
        raise ConfigError(source, missing[0], "column missing (expected a schedule.csv from "
                          "tiltgain sweep)")
    for i, r in enumerate(rows):
        if None in r or any(v is None for v in r.values()):
            more = "more" if None in r else "fewer"
            raise ConfigError(source, "", f"row {i + 1}: has {more} cells than the header")
    numeric = [c for c in rows[0] if isinstance(c, str) and c != "status"]
    for name in numeric:       # every number of the table, read or not, as tiltgain writes
        for i, r in enumerate(rows):
            cell = r[name]
            if not isinstance(cell, str) or not _NUMBER.fullmatch(cell):
                raise ConfigError(source, name, f"row {i + 1}: {shorten(cell)} is not a "
                                  "number as tiltgain writes one (digits, '.', 'e'; no '_', "
                                  "spaces, nan or inf)")
    columns = {}
    for name in _NEEDED[:-1]:
        columns[name] = np.array([float(r[name]) for r in rows])
        if not np.all(np.isfinite(columns[name])):
            raise ConfigError(source, name, "holds a non-finite value")
    if np.any(np.diff(columns["speed_kmh"]) <= 0):
        raise ConfigError(source, "speed_kmh", "speeds must be strictly increasing")
    lo, hi = SPEED_RANGE_KMH
    bad = columns["speed_kmh"][(columns["speed_kmh"] < lo) | (columns["speed_kmh"] > hi)]
    if bad.size:
        raise ConfigError(source, "speed_kmh", f"speeds must be in [{lo:g}, {hi:g}] km/h, got "
                                               f"{bad[0]:.6g}")
    k_max = next(f for f in dataclasses.fields(SweepSettings) if f.name == "k_max")
    bound = k_max.metadata["bound"]
    for i, k in enumerate(columns["K_dtheta"]):
        # a table's gain is anything the optimiser can choose, 0..k_max (a small positive gain
        # below k_max's own lower bound is a valid answer, e.g. 0.000689 at 80 km/h of
        # tables/neutral-rear-steer)
        if not (0 <= k <= bound.high):
            raise ConfigError(source, "K_dtheta", f"row {i + 1}: a steering gain must be in "
                                                  f"[0, {bound.high:g}] rad/rad, got {k:.6g}")
    for i, r in enumerate(rows):
        if r["status"] not in STATUSES:
            raise ConfigError(source, "status", f"row {i + 1}: unknown status "
                                                f"{shorten(r['status'])} (expected one of "
                                                f"{', '.join(STATUSES)})")
    from ..formats.provenance import table_sha256

    return GainTable(speeds=kmh_to_ms(columns["speed_kmh"]), K_dtheta=columns["K_dtheta"],
                     K_delta_d=columns["K_delta_d"], K_theta_d=columns["K_theta_d"],
                     status=tuple(r["status"] for r in rows), source=source,
                     provenance=comment, sha256=table_sha256(text))


def meta_path(path: str | Path) -> Path:
    """The sidecar of a schedule CSV: ``schedule.csv`` -> ``schedule.meta.json``."""
    p = Path(path)
    return p.with_name(p.stem + ".meta.json")


def _sidecar(path: Path) -> dict[str, Any]:
    """The sidecar ``schedule.meta.json`` of a table as a mapping (empty when there is none).

    Raises
    ------
    ConfigError
        When the sidecar exists but is not a JSON mapping (naming it).
    """
    from ..formats.table_values import load_json

    meta = meta_path(path)
    if not os.path.lexists(meta):
        return {}
    text = read_text_file(meta, "schedule.meta.json")
    problem, where = "", str(meta)
    try:
        doc: dict[str, Any] = load_json(text, str(meta))     # the one strict JSON reader
    except ConfigError as exc:
        doc, problem, where = {}, f" ({exc.problem})", exc.source
    if not doc:
        raise ConfigError(where, "", f"is not the JSON sidecar tiltgain writes beside "
                          f"schedule.csv{problem}: sweep again, or --ignore-digest to use the "
                          "table anyway")
    return doc


def _sidecar_summary(path: Path) -> str:
    """The provenance line from the sidecar, or ``""`` when there is none (or it cannot be
    read: :func:`check_digest` says so, unless the digests are ignored)."""
    try:
        summary = _sidecar(path).get("summary")
    except ConfigError:
        return ""
    return summary if isinstance(summary, str) else ""
