"""The result of ``tiltgain check`` as terminal text and as Markdown (``--report FILE``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from ... import __version__
from ...design.drift import TableDrift
from ..formats.provenance import overrides_text
from ..formats.table_values import TableValues
from ..formats.text import number

__all__ = ["FileCheck", "check_text", "check_markdown"]


@dataclass(frozen=True)
class FileCheck:
    """One committed table file checked against a fresh one.

    Attributes
    ----------
    path : str
        The committed file.
    committed : TableValues
        What it holds.
    drift : TableDrift
        The values that moved.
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
    """

    path: str
    committed: TableValues
    drift: TableDrift
    digest: str
    overrides: dict[str, str] = field(default_factory=dict)
    equivalent_overrides: bool = False
    missing: tuple[str, ...] = ()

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
    def stale(self) -> bool:
        """True when the table was made from other inputs: another vehicle file or other
        overrides."""
        return self.stale_digest or self.stale_overrides

    @property
    def ok(self) -> bool:
        """True when the table is neither stale nor moved beyond tolerance."""
        return self.drift.ok and not self.stale

    def notes(self) -> list[str]:
        """Remarks that are not failures: another tool version, a changed layout."""
        out = []
        if self.committed.version and self.committed.version != __version__:
            out.append(f"written by tiltgain {self.committed.version}, checked with "
                       f"{__version__} (a new version alone is not a failure)")
        for name in self.missing:
            out.append(f"{name} is missing (this format writes it; --update writes it)")
        if self.committed.digest is None:
            out.append("names no config digest: cannot tell whether it is stale")
        elif self.committed.overrides is None:
            out.append("names no overrides: stale is judged by the config digest alone")
        if self.equivalent_overrides:
            out.append(f"made with overrides {overrides_text(self.committed.overrides)}, "
                       f"checked with {overrides_text(self.overrides)}: the same values")
        if self.drift.only_committed:
            out.append("not compared, only in the committed table: "
                       + ", ".join(self.drift.only_committed))
        if self.drift.only_new:
            out.append("not compared, only in the new table: " + ", ".join(self.drift.only_new))
        return out


def _v(x: float | str | None) -> str:
    if x is None:
        return "(missing)"
    return number(x) if isinstance(x, float) else str(x)


def _status(check: FileCheck) -> str:
    parts = []
    if check.stale:
        parts.append("STALE")
    if not check.drift.ok:
        n = len(check.drift.drifts)
        parts.append(f"DRIFT: {n} value{'s' if n != 1 else ''} beyond tolerance")
    if not parts:
        return (f"ok ({check.drift.rows} rows, {check.drift.compared} values within "
                "tolerance)")
    return "; ".join(parts)


def _stale_text(check: FileCheck) -> str:
    what = " and ".join(w for w, bad in (("the vehicle file", check.stale_digest),
                                         ("the overrides", check.stale_overrides)) if bad)
    return (f"{what} differ{'s' if what == 'the vehicle file' else ''}: made from config "
            f"sha256 {check.committed.digest} with overrides "
            f"{overrides_text(check.committed.overrides)}, but this check gives config sha256 "
            f"{check.digest} with overrides {overrides_text(check.overrides)}: regenerate it "
            "(tiltgain check ... --update, with the same options)")


def check_text(config: str, checks: Sequence[FileCheck]) -> str:
    """What ``tiltgain check`` prints: one line per file, the drifted values, the notes."""
    lines = []
    for c in checks:
        lines.append(f"{c.path}: {_status(c)}")
        if c.stale:
            lines.append(f"  stale: {_stale_text(c)}")
        if c.drift.drifts:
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
                 + f" ({len(checks)} file{'s' if len(checks) != 1 else ''})")
    return "\n".join(lines) + "\n"


def check_markdown(config: str, against: str, checks: Sequence[FileCheck]) -> str:
    """The same as Markdown, for a pull request or a CI summary."""
    bad = [c for c in checks if not c.ok]
    verdict = "✅ all tables agree" if not bad else f"❌ {len(bad)} of {len(checks)} tables fail"
    lines = [f"### tiltgain check: `{config}` against `{against}`", "",
             f"{verdict} (tiltgain {__version__}).", "",
             "| file | result |", "|---|---|"]
    for c in checks:
        lines.append(f"| `{c.path}` | {_status(c)} |")
    lines.append("")
    for c in checks:
        if c.ok and not c.notes():
            continue
        lines.append(f"#### `{c.path}`")
        lines.append("")
        if c.stale:
            lines.append(f"Stale: {_stale_text(c)}.")
            lines.append("")
        if c.drift.drifts:
            lines.append("| speed [km/h] | column | committed | new | difference | tolerance |")
            lines.append("|---:|---|---:|---:|---:|---:|")
            for d in c.drift.drifts:
                diff = "" if d.difference is None else f"{d.difference:.4g}"
                tol = "" if d.tolerance is None else f"{d.tolerance:.3g}"
                lines.append(f"| {d.row} | `{d.column}` | {_v(d.committed)} | {_v(d.new)} | "
                             f"{diff} | {tol} |")
            lines.append("")
        for note in c.notes():
            lines.append(f"- {note}")
        if c.notes():
            lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"
