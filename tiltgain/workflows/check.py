"""Committed look-up tables checked against a fresh design: ``tiltgain check``.

:func:`check_tables` reads the vehicle file once, designs the schedule (the sweep, or the
robust one over a study), renders each committed format's files once and then either
rewrites the committed files with them (``update``) or compares them value by value: the
committed files and the fresh texts are read by the same extractor
(:mod:`tiltgain.io.formats.table_values`), so both sides hold the same columns at the same
digits, and each column's tolerance applies (:func:`tiltgain.design.drift.compare_tables`).
A table made from another vehicle file, or with other overrides, is stale; overrides written
differently that resolve to the same values (``0.3`` and ``0.3 m``) are not.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..config import Config, Override
from ..design.sweep import Schedule
from ..errors import ConfigError, OutputError
from ..io.inputs.extends import ResolvedFile, read_vehicle_file
from ..io.inputs.vehicle_file import config_from_file
from ..io.reports.check_report import FileCheck

__all__ = ["TableCheck", "check_tables"]


@dataclass(frozen=True)
class TableCheck:
    """What :func:`check_tables` found (or, with ``update``, wrote).

    Attributes
    ----------
    config : Config
        The vehicle file with this check's overrides.
    schedule : Schedule
        The fresh schedule.
    files : tuple of (str, Path)
        The (format, main file) of each committed table.
    checks : tuple of FileCheck
        One per committed table (empty with ``update`` or when rows are undecided).
    updated : tuple of Path
        The files rewritten with ``update``.
    """

    config: Config
    schedule: Schedule
    files: tuple[tuple[str, Path], ...]
    checks: tuple[FileCheck, ...] = ()
    updated: tuple[Path, ...] = ()

    @property
    def undecided(self) -> bool:
        """True when the sweep leaves rows undecided: there is no table to compare."""
        return bool(self.schedule.undecided)

    @property
    def failed(self) -> tuple[FileCheck, ...]:
        """The tables that are stale or drifted."""
        return tuple(c for c in self.checks if not c.ok)

    @property
    def ok(self) -> bool:
        """True when every table agrees (or was rewritten) and no row is undecided."""
        return not self.undecided and not self.failed


@dataclass
class _SameValues:
    """Whether the table's recorded overrides give the values of this check (cached: every
    format of a folder records the same overrides, and the file is read only once)."""

    resolved: ResolvedFile
    source: str
    digest: str
    known: dict[tuple[tuple[str, str], ...], bool] = field(default_factory=dict)

    def __call__(self, overrides: Mapping[str, str]) -> bool:
        key = tuple(sorted(overrides.items()))
        if key not in self.known:
            try:
                other = config_from_file(self.resolved, self.source,
                                         [Override(k, v, "the table's overrides")
                                          for k, v in overrides.items()])
                self.known[key] = other.resolved_digest() == self.digest
            except ConfigError:
                self.known[key] = False
        return self.known[key]


def check_tables(config: str | Path, against: str | Path, *,
                 overrides: Sequence[Override] = (), rtol: float | None = None,
                 atol: float | None = None, update: bool = False,
                 report: str | Path | None = None, cal_prefix: str = "tiltgain_",
                 nan_row: str = "highest",
                 robust_study: str | Path | None = None) -> TableCheck:
    """Check (or with ``update`` rewrite) the committed tables in ``against``.

    Parameters
    ----------
    config : str or Path
        The vehicle file the tables were made from.
    against : str or Path
        A folder of committed tables (every format present is checked) or one table file.
    overrides : sequence of Override
        The design options the tables were made with.
    rtol, atol : float, optional
        Tolerances replacing every column's defaults (:func:`tiltgain.design.drift.tolerance_for`).
    update : bool
        Rewrite every file of every format present (csv, h and json into an empty or new
        folder), each on its own, instead of checking.
    report : str or Path, optional
        Also write the result as Markdown there.
    cal_prefix, nan_row
        As given to ``tiltgain sweep`` for the calibration and C files.
    robust_study : str or Path, optional
        The tables are a robust schedule over this study's vehicles (``sweep --robust``).

    Raises
    ------
    ConfigError, OutputError, ModelError
    """
    from ..design.drift import compare_tables
    from ..io.formats.table_values import extract_files
    from ..io.formats.tables import outputs
    from ..io.inputs.committed_tables import committed_files, read_committed
    from ..io.staging import replace_file
    from .sweep import design_schedule

    against = Path(against)
    resolved = read_vehicle_file(config)
    cfg = config_from_file(resolved, str(config), overrides)
    files = tuple(committed_files(against, update))
    schedule, rb = design_schedule(cfg, robust_study)
    if schedule.undecided:
        return TableCheck(cfg, schedule, files)
    fresh = {fmt: outputs(schedule, fmt, cal_prefix, nan_row) for fmt, _ in files}
    if update:
        # Each file is replaced on its own (write a sibling, rename it over the file): other
        # files in the folder, and the formats not asked for, are left alone.
        folder = files[0][1].parent
        texts = [(name, text) for fmt, _ in files for name, text in fresh[fmt]]
        if rb is not None:
            from ..io.reports.robust_tables import robust_outputs

            texts += robust_outputs(rb)
        for name, text in texts:
            replace_file(folder / name, text)
        return TableCheck(cfg, schedule, files,
                          updated=tuple(folder / name for name, _ in texts))
    same_values = _SameValues(resolved, str(config), cfg.resolved_digest())
    checks = []
    for fmt, path in files:
        texts_of, missing = read_committed(fmt, path)
        committed = extract_files(fmt, texts_of, str(path))
        new = extract_files(fmt, dict(fresh[fmt]), f"new {fmt} table")
        equivalent = (committed.overrides is not None and committed.overrides != cfg.overrides
                      and same_values(committed.overrides))
        # the digest as the format's writer records it now (the same place as the committed)
        checks.append(FileCheck(str(path), committed,
                                compare_tables(committed.rows, new.rows, rtol, atol),
                                new.digest or cfg.digest(), dict(cfg.overrides),
                                equivalent, missing))
    result = TableCheck(cfg, schedule, files, tuple(checks))
    if report is not None:
        _write_report(Path(report), str(config), str(against), result)
    return result


def _write_report(report: Path, config: str, against: str, result: TableCheck) -> None:
    from ..io.reports.check_report import check_markdown
    from ..io.staging import write_text

    try:
        report.parent.mkdir(parents=True, exist_ok=True)
        write_text(report, check_markdown(config, against, result.checks))
    except OSError as exc:
        raise OutputError(f"--report {report}", f"cannot be written ({exc.strerror})") \
            from None
