"""The result of ``tiltgain check`` as terminal text and as Markdown (``--report FILE``)."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from ... import __version__
from ...design.drift import TABLE_ROW, TableDrift
from ..formats.provenance import TableSettings, overrides_text
from ..formats.table_differences import LineDifference
from ..formats.table_values import TableValues, feasible_from_values
from ..formats.text import number
from .speed_lists import count as _count
from .speed_lists import grid_text as _grid_text
from .speed_lists import speed_order as _speed_order

__all__ = ["FileCheck", "check_text", "headline", "MAX_LINES_SHOWN"]

_UPDATE = "update the committed tables with: "
"""How the headline's last line starts (the page shows the command after it as code)."""

MAX_LINES_SHOWN = 20
"""Differing lines listed per file (the count of the others is given)."""


@dataclass(frozen=True)
class FileCheck:
    """One committed table checked against the same table written again.

    Attributes
    ----------
    path : str
        The committed file (the format's main file).
    committed : TableValues
        What it holds.
    drift : TableDrift or None
        With ``tolerance``: the values that moved beyond their tolerance; None otherwise.
    digest : str
        Digest of the vehicle file checked against (before overrides, as the tables record
        it).
    overrides : dict
        The command-line overrides of this check (``{key: value}``).
    equivalent_overrides : bool
        The table's overrides differ from this check's in text but resolve to the same values
        (``0.3`` and ``0.3 m``): not stale.
    missing : tuple of str
        Files of the format not found beside the main one (e.g. schedule.meta.json).
    differences : dict
        ``{file: (LineDifference, ...)}``: the lines that differ from the file written again
        (without ``tolerance``: every byte; with it: the text around the values).
    settings_differ : tuple of (option, recorded, given)
        Settings given to the check that the table was not written with.
    tolerance : bool
        Values were compared with tolerances (``--tolerance``).
    absent_formats : tuple of str
        Main files of formats the table says it was written with that are not in the folder.
    settings : TableSettings or None
        The settings the table was written again with.
    new : TableValues or None
        What the table written again holds (for naming what changed: V*, held gains).
    """

    path: str
    committed: TableValues
    drift: TableDrift | None
    digest: str
    overrides: dict[str, str] = field(default_factory=dict)
    equivalent_overrides: bool = False
    missing: tuple[str, ...] = ()
    differences: Mapping[str, tuple[LineDifference, ...]] = field(default_factory=dict)
    settings_differ: tuple[tuple[str, str, str], ...] = ()
    tolerance: bool = False
    absent_formats: tuple[str, ...] = ()
    settings: TableSettings | None = None
    new: TableValues | None = None

    @property
    def stale_digest(self) -> bool:
        """True when the table says it was made from another vehicle file."""
        return self.committed.digest is not None and self.committed.digest != self.digest

    @property
    def stale_overrides(self) -> bool:
        """True when the table says it was made with other command-line overrides."""
        return (self.committed.overrides is not None
                and self.committed.overrides != self.overrides
                and not self.equivalent_overrides)

    @property
    def stale_settings(self) -> bool:
        """True when the check was given settings the table was not written with."""
        return bool(self.settings_differ)

    @property
    def stale(self) -> bool:
        """True when the table was made from other inputs: another vehicle file, other
        overrides or other settings."""
        return self.stale_digest or self.stale_overrides or self.stale_settings

    @property
    def differs(self) -> bool:
        """True when a file is not what the writers give again (byte for byte without
        ``tolerance``), or a file of the format or of a recorded format is missing."""
        if self.tolerance:
            return False
        return bool(self.differences) or bool(self.missing) or bool(self.absent_formats)

    @property
    def ok(self) -> bool:
        """True when the table is not stale, no file differs and (with ``tolerance``) no
        value moved beyond its tolerance."""
        drift_ok = self.drift is None or self.drift.ok
        return drift_ok and not self.stale and not self.differs

    def notes(self) -> list[str]:
        """Remarks that are not failures: another tool version, a changed layout."""
        out = []
        if self.committed.version and self.committed.version != __version__:
            out.append(f"written by tiltgain {self.committed.version}, checked with "
                       f"{__version__}" + (" (a new version alone is not a failure with "
                                           "--tolerance)" if self.tolerance else ""))
        if self.tolerance:
            for name in self.missing:
                out.append(f"{name} is missing (this format writes it; --update writes it)")
            lines = sum(len(v) for v in self.differences.values())
            if lines:
                out.append(f"{lines} line{'s' if lines != 1 else ''} differ in other text than "
                           "the values (generated code, comments or layout): a check without "
                           "--tolerance fails on them")
        if self.committed.digest is None:
            out.append("names no config digest: cannot tell whether it is stale")
        elif self.committed.overrides is None:
            out.append("names no overrides: stale is judged by the config digest alone")
        if self.committed.settings is None:
            out.append("records no settings (an earlier version): written again with this "
                       "version's defaults and the options given")
        if self.equivalent_overrides:
            out.append(f"made with overrides {overrides_text(self.committed.overrides)}, "
                       f"checked with {overrides_text(self.overrides)}: the same values")
        if self.drift is not None and self.drift.only_committed:
            out.append("not compared, only in the committed table: "
                       + ", ".join(self.drift.only_committed))
        if self.drift is not None and self.drift.only_new:
            out.append("not compared, only in the new table: " + ", ".join(self.drift.only_new))
        return out

    def _moved(self, row: str, column: str, committed: object, new: object) -> bool:
        """Whether a value changed: exactly, or with ``tolerance`` beyond its tolerance."""
        if self.drift is None:
            return committed != new
        return any(d.row == row and d.column.rsplit(".", 1)[-1].lower() == column.lower()
                   for d in self.drift.drifts)

    def grid_change(self) -> tuple[list[str], list[str]]:
        """``(added, removed)``: the speeds [km/h, as the tables print them] of the table
        written again that the committed one has no row at, and the reverse (the breakpoints
        changed); both empty when the grids are the same or a side has no rows."""
        if self.new is None:
            return [], []
        old = [k for k in self.committed.rows if k != TABLE_ROW]
        new = [k for k in self.new.rows if k != TABLE_ROW]
        if not old or not new:
            return [], []
        return _speed_order(set(new) - set(old)), _speed_order(set(old) - set(new))

    def boundary_changes(self) -> list[str]:
        """What changed of the feasibility boundary V* (and its gain K*) and of the held
        gains, committed → new: exact by default, beyond tolerance with ``tolerance``."""
        if self.new is None:
            return []
        out = []
        (v_old, k_old), (v_new, k_new) = (feasible_from_values(self.committed),
                                          feasible_from_values(self.new))
        if v_old is None and v_new is not None and self.missing:
            out.append(f"V* is not in the committed table's files present: "
                       f"{', '.join(self.missing)} {'is' if len(self.missing) == 1 else 'are'} "
                       f"missing; the new table has V* = {_kmh(v_new)}")
        elif v_old is None and v_new is not None:
            out.append(f"V* is not recorded in the committed table (written before tiltgain "
                       f"recorded the feasibility boundary); the new table has V* = "
                       f"{_kmh(v_new)}")
        elif v_old is not None and (self._moved(TABLE_ROW, "feasible_from_kmh", v_old, v_new)
                                    or (isinstance(v_old, str) != isinstance(v_new, str))):
            out.append(f"V* (the feasibility boundary) changed: {_kmh(v_old)} → "
                       f"{_kmh(v_new)} (K* {_v(k_old)} → {_v(k_new)})")
        elif v_old is not None and self._moved(TABLE_ROW, "feasible_from_K_dtheta", k_old,
                                               k_new):
            out.append(f"K* (the gain at V* = {_kmh(v_new)}) changed: {_v(k_old)} → "
                       f"{_v(k_new)}")
        held = []
        for key, row in self.committed.rows.items():
            other = self.new.rows.get(key)
            if key == TABLE_ROW or other is None or not (_held(row) or _held(other)):
                continue
            a, b = row.get("K_dtheta"), other.get("K_dtheta")
            if a is not None and self._moved(key, "K_dtheta", a, b):
                held.append(f"{key} km/h {_v(a)} → {_v(b)}")
        if held:
            out.append("held gains changed (rows that no gain meets the criterion at, held at "
                       "the feasibility boundary's gain): " + ", ".join(held))
        return out

    def failures(self) -> list[str]:
        """The reasons it fails besides stale and the listed differences."""
        added, removed = self.grid_change()
        out = [_grid_text(added, removed)] if added or removed else []
        out += self.boundary_changes() if (self.stale or self.differs or not self.ok) else []
        if not self.tolerance:
            for name in self.missing:
                out.append(f"{name} is missing (this format writes it; --update writes it)")
        for name in self.absent_formats:
            out.append(f"{name} is missing: the table was written with --format "
                       f"{','.join(self.committed.settings.formats)} (--update rewrites the "
                       "formats present only: write the folder again with tiltgain sweep "
                       "--format ..., or remove the other formats' files)"
                       if self.committed.settings else f"{name} is missing")
        return out


def _held(row: Mapping[str, float | str]) -> bool:
    """Whether a table row is held (its status text, or its status code 1)."""
    return row.get("status") == "held" or row.get("status_code") == 1.0


def _kmh(x: float | str | None) -> str:
    """V* as a message names it: ``27.9148 km/h``, or its state where there is none."""
    if isinstance(x, float):
        return f"{number(x)} km/h"
    return "none" if x is None else f"none ({x})"


def _v(x: float | str | None) -> str:
    if x is None:
        return "(missing)"
    return number(x) if isinstance(x, float) else str(x)


def _status(check: FileCheck) -> str:
    parts = []
    if check.stale:
        parts.append("STALE")
    if check.differs:
        lines = sum(len(v) for v in check.differences.values())
        files = len(check.differences)
        bits = ([f"{_count(lines, 'line')} in {_count(files, 'file')}"] if lines else [])
        bits += [f"{n} missing" for n in (len(check.missing) + len(check.absent_formats),) if n]
        parts.append("DIFFERS: " + ", ".join(bits))
    if check.drift is not None and not check.drift.ok:
        parts.append(f"DRIFT: {_count(len(check.drift.drifts), 'value')} beyond tolerance")
    if not parts:
        if check.tolerance and check.drift is not None:
            return (f"ok within tolerance ({check.drift.rows} rows, {check.drift.compared} "
                    "values)")
        return "ok (identical, byte for byte)"
    return "; ".join(parts)


def _stale_text(check: FileCheck) -> str:
    bits = []
    if check.stale_digest or check.stale_overrides:
        what = " and ".join(w for w, bad in (("the vehicle file", check.stale_digest),
                                             ("the overrides", check.stale_overrides)) if bad)
        bits.append(f"{what} differ{'s' if what == 'the vehicle file' else ''}: made from "
                    f"config sha256 {check.committed.digest} with overrides "
                    f"{overrides_text(check.committed.overrides)}, but this check gives config "
                    f"sha256 {check.digest} with overrides {overrides_text(check.overrides)}")
    if check.stale_settings:
        bits.append("the settings differ: made with " + ", ".join(
            f"{o} {r}" for o, r, _ in check.settings_differ) + ", but this check gives "
            + ", ".join(f"{o} {g}" for o, _, g in check.settings_differ))
    return "; ".join(bits) + ": regenerate it (tiltgain check ... --update, with the same options)"


def _clip(text: str, n: int = 100) -> str:
    return text if len(text) <= n else text[:n - 3] + "..."


def _difference_text(d: LineDifference) -> str:
    if d.committed is None:
        return f"only in the new file: {_clip(d.new or '')!r}"
    if d.new is None:
        return f"only in the committed file: {_clip(d.committed)!r}"
    if d.columns:
        shown = [f"{c}: committed {a}, new {b}" for c, (a, b) in zip(d.columns, d.values,
                                                                      strict=True)]
        more = f" (and {len(shown) - 3} more columns)" if len(shown) > 3 else ""
        return f"at {d.where}: " + "; ".join(shown[:3]) + more
    pairs = [(a, b) for a, b in d.values if a or b]
    if pairs and len(pairs) <= 4 and all(len(a) <= 40 and len(b) <= 40 for a, b in pairs):
        return "; ".join(f"committed {a or '(nothing)'}, new {b or '(nothing)'}"
                         for a, b in pairs)
    return f"committed {_clip(d.committed)!r}, new {_clip(d.new)!r}"


def _difference_lines(check: FileCheck) -> list[tuple[str, str]]:
    """``(file:line, text)`` of the differences shown, with a count of the rest."""
    out = []
    for path, lines in check.differences.items():
        for d in lines[:MAX_LINES_SHOWN]:
            out.append((f"{path}:{d.line}", _difference_text(d)))
        if len(lines) > MAX_LINES_SHOWN:
            out.append((path, f"... and {len(lines) - MAX_LINES_SHOWN} more lines"))
    return out


def _mode_line(checks: Sequence[FileCheck]) -> str:
    if any(c.tolerance for c in checks):
        return ("compared with tolerances (--tolerance): each value within its column's "
                "tolerance passes (docs/ci.md); this is not a byte-for-byte check")
    return "compared byte for byte with the files written again with the recorded settings"


def _short(digest: str | None) -> str:
    return "(none)" if digest is None else digest[:12]


_ROW_AT = "speed_kmh "
"""How a difference names the table row it is in (:attr:`LineDifference.where`)."""
_PROVENANCE = "provenance."
_ENTRY_INDEX = re.compile(r"[({]\d+[)}]$")
"""The row number of a MAT-file entry (``schedule.K_dtheta(3)``), left out of the column."""


def _changed_values(check: FileCheck) -> list[tuple[str, str, str, str]]:
    """``(speed, column, committed, new)`` of every value that changed in a table's rows:
    the drifts with ``tolerance``, else the differing cells of the CSV's rows (other formats
    name no column)."""
    if check.drift is not None:
        return [(d.row, d.column, _v(d.committed), _v(d.new)) for d in check.drift.drifts]
    out = []
    for lines in check.differences.values():
        for d in lines:
            if d.columns and d.where.startswith(_ROW_AT):
                speed = d.where[len(_ROW_AT):]
                out += [(speed, _ENTRY_INDEX.sub("", c), a, b)
                        for c, (a, b) in zip(d.columns, d.values, strict=True)]
    return out


def _changed_provenance(check: FileCheck) -> list[str]:
    """The provenance entries that changed in a table (a MAT-file names them:
    ``chain{2}``), in order."""
    return list(dict.fromkeys(d.where[len(_PROVENANCE):] for lines in
                              check.differences.values() for d in lines
                              if d.where.startswith(_PROVENANCE)))


def headline(config: str, checks: Sequence[FileCheck], update: str | None = None
             ) -> list[str]:
    """The first lines of a failed check: what changed (the inputs, then the values) and the
    command that updates the tables; empty when every table agrees."""
    bad = [c for c in checks if not c.ok]
    if not bad:
        return []
    lines = []
    n = f"{len(bad)} of {_count(len(checks), 'table')}"
    digest = [c for c in bad if c.stale_digest]
    if digest:
        pairs = sorted({(_short(c.committed.digest), _short(c.digest)) for c in digest})
        lines.append(f"check {config}: {len(digest)} of {_count(len(checks), 'table')} "
                     "stale: the vehicle file changed: made from config sha256 "
                     + ", ".join(f"{a}..., now {b}..." for a, b in pairs))
    over = [c for c in bad if c.stale_overrides]
    if over:
        c = over[0]
        lines.append(f"check {config}: {len(over)} of {_count(len(checks), 'table')} stale: "
                     f"the overrides changed: made with {overrides_text(c.committed.overrides)}"
                     f", now {overrides_text(c.overrides)}")
    sett = [c for c in bad if c.stale_settings]
    if sett:
        c = sett[0]
        lines.append(f"check {config}: {len(sett)} of {_count(len(checks), 'table')} stale: "
                     "the settings changed: made with "
                     + ", ".join(f"{o} {r}" for o, r, _ in c.settings_differ) + ", now "
                     + ", ".join(f"{o} {g}" for o, _, g in c.settings_differ))
    other = [c for c in bad if not c.stale]
    if not lines:
        lines.append(f"check {config}: {n} fail: {_status(bad[0])}"
                     + (f" ({bad[0].path})" if len(checks) > 1 else ""))
    elif other:
        lines.append(f"  and {len(other)} not stale fail{'s' if len(other) == 1 else ''}: "
                     f"{_status(other[0])}")
    grid = next(((a, r) for a, r in (c.grid_change() for c in bad) if a or r), None)
    if grid is not None:
        lines.append(f"  {_grid_text(*grid)}")
    changed = next((v for v in (_changed_values(c) for c in bad) if v), [])
    if changed:
        speeds = list(dict.fromkeys(s for s, _, _, _ in changed))
        columns = list(dict.fromkeys(col for _, col, _, _ in changed))
        shown = ", ".join(columns[:4]) + (f" and {len(columns) - 4} more" if len(columns) > 4
                                          else "")
        where = speeds[0] if len(speeds) == 1 else f"{speeds[0]}-{speeds[-1]}"
        lines.append(f"  values changed at {_count(len(speeds), 'speed')} ({where} km/h): "
                     f"{shown}")
    # a stale table's provenance changes with its inputs (said above); another's is news
    entries = next((v for v in (_changed_provenance(c) for c in other) if v), [])
    if entries:
        lines.append("  provenance changed: " + ", ".join(entries[:4])
                     + (f" and {len(entries) - 4} more" if len(entries) > 4 else ""))
    lines.append(f"  {_UPDATE}"
                 + (update or "tiltgain check CONFIG --against DIR --update (with the same "
                              "options)"))
    return lines


def check_text(config: str, checks: Sequence[FileCheck], update: str | None = None) -> str:
    """What ``tiltgain check`` prints: when it fails, first what changed and the command that
    updates (:func:`headline`); then one line per table, the differences, the notes."""
    first = headline(config, checks, update)
    lines = [*first, "details:"] if first else []
    lines.append(f"check {config}: {_mode_line(checks)}")
    for c in checks:
        lines.append(f"{c.path}: {_status(c)}")
        if c.stale:
            lines.append(f"  stale: {_stale_text(c)}")
        for failure in c.failures():
            lines.append(f"  {failure}")
        if not c.tolerance:
            for where, text in _difference_lines(c):
                lines.append(f"  {where}: {text}")
        if c.drift is not None and c.drift.drifts:
            lines.append(f"  {'speed [km/h]':>12}  {'column':<22} {'committed':>12} "
                         f"{'new':>12} {'difference':>12} {'tolerance':>10}")
            for d in c.drift.drifts:
                diff = "" if d.difference is None else f"{d.difference:.4g}"
                tol = "" if d.tolerance is None else f"{d.tolerance:.3g}"
                lines.append(f"  {d.row:>12}  {d.column:<22} {_v(d.committed):>12} "
                             f"{_v(d.new):>12} {diff:>12} {tol:>10}")
        for note in c.notes():
            lines.append(f"  note: {note}")
    bad = [c for c in checks if not c.ok]
    lines.append(f"check {config}: " + ("ok" if not bad else
                                         f"{len(bad)} of {len(checks)} tables fail")
                 + f" ({_count(len(checks), 'table')}"
                 + (", with tolerances" if any(c.tolerance for c in checks) else "") + ")")
    return "\n".join(lines) + "\n"
