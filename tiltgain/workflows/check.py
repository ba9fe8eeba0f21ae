"""Committed look-up tables checked against a fresh design: ``tiltgain check``.

:func:`check_tables` reads the vehicle file once and each committed table's provenance
(:mod:`tiltgain.io.formats.table_values`): the digest of the vehicle file it was made from,
the overrides and the **settings** it was written with (formats, ``--refine``,
``--check-step``, ``--max-rows``, ``--nan-row``, the C and calibration prefixes, the robust
study: a folder's tables are one sweep's, so the settings most of them record stand for all,
and a table recording others differs from what is written again). It designs the schedule again
with those settings (the sweep, refined again if the table was; or the robust schedule over a
study), writes every committed format's files again and then either rewrites the committed
files with them (``update``) or compares them:

* by default **byte for byte**, every file of every format (the CSV's sidecar and the C pair's
  header included), naming the file, the line and both values of every difference: any edit
  of a value (one ULP of a float literal, the last digit), of generated code or of the layout
  fails; a missing file fails;
* with ``tolerance``, value by value: both sides read by the same extractor, each column's
  tolerance (:func:`tiltgain.design.drift.compare_tables`), for tables written by another
  tool version; other text that differs is reported, not failed.

A table made from another vehicle file, with other overrides, or with other settings than
the ones this check is given explicitly, is stale; overrides written differently that resolve
to the same values (``0.3`` and ``0.3 m``) are not.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..config import Config, Override
from ..design.robust import Robust
from ..design.sweep import Schedule
from ..errors import ConfigError, OutputError
from ..io.formats.provenance import TableSettings, default_c_prefix
from ..io.inputs.extends import ResolvedFile, read_vehicle_file
from ..io.inputs.vehicle_file import config_from_file
from ..io.reports.check_report import FileCheck

__all__ = ["TableCheck", "check_tables", "write_pending", "SETTING_OPTIONS"]

SETTING_OPTIONS = ("check_step_kmh", "refine", "max_rows", "nan_row", "c_prefix",
                   "cal_prefix")
"""The settings ``check`` may be given (``--check-step``, ``--refine``, ...); a table
recording other values is stale (with ``update``, it is written with the given ones)."""


@dataclass(frozen=True)
class TableCheck:
    """What :func:`check_tables` found (or, with ``update``, wrote).

    Attributes
    ----------
    config : Config
        The vehicle file with this check's overrides.
    schedule : Schedule
        The fresh schedule (of the first committed table's settings).
    files : tuple of (str, Path)
        The (format, main file) of each committed table.
    checks : tuple of FileCheck
        One per committed table (empty with ``update`` or when rows are undecided).
    updated : tuple of Path
        The files rewritten with ``update``.
    tolerance : bool
        Values were compared with tolerances, not byte for byte.
    pending : tuple of (Path, str or bytes)
        With ``update`` and ``write=False``: the files to write and their texts, not yet
        written (:func:`write_pending` writes them).
    """

    config: Config
    schedule: Schedule
    files: tuple[tuple[str, Path], ...]
    checks: tuple[FileCheck, ...] = ()
    updated: tuple[Path, ...] = ()
    tolerance: bool = False
    pending: tuple[tuple[Path, str | bytes], ...] = field(default=(), repr=False)

    @property
    def undecided(self) -> bool:
        """True when the sweep leaves rows undecided: there is no table to compare."""
        return bool(self.schedule.undecided)

    @property
    def failed(self) -> tuple[FileCheck, ...]:
        """The tables that are stale, differ or drifted."""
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


def _settings_for(recorded: TableSettings | None, given: Mapping[str, Any], present: list[str],
                  config_source: str, study: str | None
                  ) -> tuple[TableSettings, tuple[tuple[str, str, str], ...]]:
    """The settings to write a table with: the recorded ones (or this version's defaults for
    a table that records none), replaced by the given ones; and the given ones that differ
    from the recorded (option, recorded, given)."""
    if recorded is None:
        prefix = default_c_prefix(config_source)
        base = TableSettings(formats=tuple(present), c_prefix=prefix, cal_prefix=prefix)
    else:
        base = recorded
    changed = {k: v for k, v in given.items() if v is not None}
    if "c_prefix" in changed and "cal_prefix" not in changed and recorded is None:
        changed["cal_prefix"] = changed["c_prefix"]
    settings = replace(base, **changed, robust_study_sha256=study)
    differ: list[tuple[str, str, str]] = []
    if recorded is not None:
        import dataclasses

        for f in dataclasses.fields(TableSettings):
            if f.name in changed and getattr(recorded, f.name) != changed[f.name]:
                differ.append((f.metadata["option"], str(getattr(recorded, f.name)),
                               str(changed[f.name])))
        if recorded.robust_study_sha256 != study:
            differ.append(("--robust", f"sha256:{recorded.robust_study_sha256}"
                           if recorded.robust_study_sha256 else "(none)",
                           f"sha256:{study}" if study else "(none)"))
    return settings, tuple(differ)


def check_tables(config: str | Path, against: str | Path, *,
                 overrides: Sequence[Override] = (), tolerance: bool = False,
                 rtol: float | None = None, atol: float | None = None, update: bool = False,
                 report: str | Path | None = None, settings: Mapping[str, Any] | None = None,
                 robust_study: str | Path | None = None,
                 update_command: str | None = None, write: bool = True) -> TableCheck:
    """Check (or with ``update`` rewrite) the committed tables in ``against``.

    Parameters
    ----------
    config : str or Path
        The vehicle file the tables were made from.
    against : str or Path
        A folder of committed tables (every format present is checked) or one table file.
    overrides : sequence of Override
        The design options the tables were made with.
    tolerance : bool
        Compare values with each column's tolerance instead of the files byte for byte
        (for tables written by another tiltgain version); ``rtol``/``atol`` imply it.
    rtol, atol : float, optional
        Tolerances replacing every column's defaults (:func:`tiltgain.design.drift.tolerance_for`):
        each a finite number >= 0, as ``--rtol``/``--atol``.
    update : bool
        Rewrite every file of every format present (csv, h and json into an empty or new
        folder), each on its own, with the recorded settings (replaced by ``settings``),
        instead of checking.
    report : str or Path, optional
        Also write the result there: one self-contained HTML page for a ``.html``/``.htm``
        name, else Markdown (:func:`tiltgain.io.reports.check_pages.check_page`); with
        ``update``, the files rewritten, as Markdown.
    settings : mapping, optional
        Settings given explicitly (:data:`SETTING_OPTIONS`: ``{"nan_row": "lowest", ...}``;
        None values are not given): a table recording others is stale.
    robust_study : str or Path, optional
        The tables are a robust schedule over this study's vehicles (``sweep --robust``).
    update_command : str, optional
        The command line that updates the tables, shown first in the report when it fails.
    write : bool
        With ``update``, False computes every file but writes none: the result's ``pending``
        holds them, for :func:`write_pending` (``tiltgain tables --update`` computes every
        vehicle's tables before it writes any). Not with ``report``.

    Raises
    ------
    ConfigError, OutputError, ModelError
    """
    from ..design.drift import compare_tables
    from ..io.formats.provenance import check_settings
    from ..io.formats.table_differences import file_differences
    from ..io.formats.table_readers import extract_files
    from ..io.formats.tables import FILE_NAMES, FORMAT_FILES, check_rows, outputs
    from ..io.inputs.committed_tables import committed_files, read_committed
    from ..io.staging import check_report_target
    from .arguments import check_tolerance

    rtol, atol = check_tolerance(rtol, "rtol"), check_tolerance(atol, "atol")
    if report is not None:
        if not write:
            raise ConfigError("report", "", "needs write=True (a report of files not written "
                                            "says nothing)")
        check_report_target(report, "--report")
    given = dict(settings or {})
    unknown = set(given) - set(SETTING_OPTIONS)
    if unknown:
        raise ConfigError("settings", "", f"unknown settings {sorted(unknown)} (expected some "
                                          f"of {', '.join(SETTING_OPTIONS)})")
    check_settings(**given)
    tolerance = tolerance or rtol is not None or atol is not None
    against = Path(against)
    if update and robust_study is None and (against / "robust.csv").is_file():
        raise ConfigError("--update", "", f"{against} holds a robust schedule (robust.csv): "
                          "update it with --robust STUDY.yaml, or remove robust.csv and "
                          "robust.json to replace it with this vehicle's own schedule")
    resolved = read_vehicle_file(config)
    cfg = config_from_file(resolved, str(config), overrides)
    files = tuple(committed_files(against, update))
    present = [fmt for fmt, _ in files]
    check_rows(present, cfg.sweep.speeds, str(dict(files).get("mat", "--format")))
    committed: dict[str, tuple[dict[str, str | bytes], tuple[str, ...], Any]] = {}
    for fmt, path in files:
        if update and not path.is_file():
            committed[fmt] = ({}, (), None)
            continue
        texts, missing = read_committed(fmt, path)
        try:
            committed[fmt] = (texts, missing, extract_files(fmt, texts, str(path)))
        except ConfigError:
            if not update:
                raise
            committed[fmt] = (texts, missing, None)   # rewritten with the defaults
    designs: dict[tuple[Any, ...], tuple[Schedule, Robust | None]] = {}
    study_digest: str | None = None
    fresh: dict[str, list[tuple[str, str | bytes]]] = {}
    plan: dict[str, tuple[TableSettings, tuple[tuple[str, str, str], ...], Schedule]] = {}
    # One folder is one sweep, written with one set of settings: every table is written
    # again with the settings most of them record (the first table's on a tie), so that an
    # edit of one table's settings line is that table's difference.
    votes = Counter(v.settings for _, _, v in committed.values()
                    if v is not None and v.settings is not None)
    recorded = max(votes, key=votes.__getitem__) if votes else None
    for fmt, _path in files:
        settings_, differ = _settings_for(recorded, given, present, str(config), study_digest)
        key = (settings_.check_step_kmh, settings_.refine, settings_.max_rows)
        if key not in designs:
            designs[key] = _design(cfg, robust_study, settings_)
        schedule, rb = designs[key]
        if rb is not None and study_digest is None:
            study_digest = rb.study_digest
            settings_, differ = _settings_for(recorded, given, present, str(config),
                                              study_digest)
        if schedule.undecided:
            return TableCheck(cfg, schedule, files, tolerance=tolerance)
        fresh[fmt] = outputs(schedule, fmt, settings_)
        plan[fmt] = (settings_, differ, schedule)
    first_schedule, first_rb = next(iter(designs.values()))
    if update:
        # Each file is replaced on its own (write a sibling, rename it over the file): other
        # files in the folder, and the formats not asked for, are left alone.
        folder = files[0][1].parent
        # a main file by another name (check --against clever_gains.h) is written there
        mains = {FILE_NAMES[fmt]: path for fmt, path in files}
        written = [(mains.get(name, folder / name), text) for fmt, _ in files
                   for name, text in fresh[fmt]]
        if first_rb is not None:
            from ..io.reports.robust_tables import robust_outputs

            written += [(folder / name, text) for name, text in robust_outputs(first_rb)]
        computed = TableCheck(cfg, first_schedule, files, pending=tuple(written))
        if not write:
            return computed
        updated = write_pending(computed)
        if report is not None:
            from ..io.reports.check_pages import update_markdown

            _write_report(Path(report), update_markdown(
                str(config), str(against), [str(p) for p in updated.updated]))
        return updated
    same_values = _SameValues(resolved, str(config), cfg.resolved_digest())
    checks = []
    for fmt, path in files:
        texts_of, missing, values = committed[fmt]
        settings_, differ, _schedule = plan[fmt]
        new_texts = dict(fresh[fmt])
        new = extract_files(fmt, new_texts, f"new {fmt} table")
        equivalent = (values.overrides is not None and values.overrides != cfg.overrides
                      and same_values(values.overrides))
        differences: dict[str, tuple[Any, ...]] = {}
        for name in FORMAT_FILES[fmt]:
            if name in texts_of:
                lines = file_differences(texts_of[name], new_texts[name], name, tolerance)
                if lines:
                    shown = path if name == FILE_NAMES[fmt] else path.with_name(name)
                    differences[str(shown)] = tuple(lines)
        absent: tuple[str, ...] = ()
        if against.is_dir() and values.settings is not None:
            absent = tuple(FILE_NAMES[f] for f in values.settings.formats
                           if f in FILE_NAMES and f not in present)
        drift = compare_tables(values.rows, new.rows, rtol, atol) if tolerance else None
        checks.append(FileCheck(str(path), values, drift, new.digest or cfg.digest(),
                                dict(cfg.overrides), equivalent, missing,
                                differences=differences, settings_differ=differ,
                                tolerance=tolerance, absent_formats=absent,
                                settings=settings_, new=new))
    result = TableCheck(cfg, first_schedule, files, tuple(checks), tolerance=tolerance)
    if report is not None:
        from ..io.reports.check_pages import check_html, check_markdown

        render = check_html if Path(report).suffix.lower() in (".html", ".htm") else check_markdown
        _write_report(Path(report), render(str(config), str(against), result.checks,
                                           update_command))
    return result


def write_pending(result: TableCheck) -> TableCheck:
    """Write the files of ``check_tables(..., update=True, write=False)``.

    Each file is replaced on its own (a sibling written, then renamed over it); the result
    names them in ``updated``.

    Raises
    ------
    OutputError
        Naming the file that cannot be written (the files before it are written).
    """
    from ..io.staging import replace_file

    for target, text in result.pending:
        replace_file(target, text)
    return replace(result, pending=(), updated=tuple(target for target, _ in result.pending))


def _design(config: Config, robust_study: str | Path | None, settings: TableSettings
            ) -> tuple[Schedule, Robust | None]:
    from .sweep import design_schedule

    return design_schedule(config, robust_study, check_step_kmh=settings.check_step_kmh,
                           refine=settings.refine, max_rows=settings.max_rows)


def _write_report(report: Path, text: str) -> None:
    from ..io.staging import write_text

    try:
        report.parent.mkdir(parents=True, exist_ok=True)
        write_text(report, text)
    except OSError as exc:
        raise OutputError(f"--report {report}", f"cannot be written ({exc.strerror})") \
            from None
