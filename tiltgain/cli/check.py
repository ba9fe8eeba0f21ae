"""``tiltgain check``: recompute a look-up table and compare it with the committed one."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from ..errors import ConfigError
from .exit_codes import ExitCode
from .options import (
    DESIGN,
    ConfigArg,
    QuietOpt,
    check_calibration_options,
    design_schedule,
    load,
    undecided_text,
    with_overrides,
)

HELP = ("Recompute the look-up table of a vehicle file in memory and compare it with committed "
        "outputs: every table format present in DIR (schedule.csv with its sidecar "
        "schedule.meta.json, schedule.h, schedule.json, schedule_cal.c/.h, schedule.dcm, "
        "schedule.cdfx, schedule.a2l), or one FILE. A value passes when |new - committed| <= "
        "atol*scale + rtol*|committed|, scale being the column's largest committed magnitude; "
        "each column has its default tolerances (docs/ci.md). A table is stale when it was "
        "made from another vehicle file (its config sha256) or with other command-line "
        "overrides than this check's (--set, --speeds, ...): both digests and both sets of "
        "overrides are shown. A table written by another tiltgain version is not a failure by "
        "itself. Give the same design options as when the table was made.\n\nExit codes: 0 "
        "the tables agree (or --update rewrote them); 1 drift or stale (each speed and column "
        "that moved is listed), or the sweep leaves rows undecided; 2 bad input; 3 model "
        "failure. Tables written by `sweep --robust STUDY.yaml` are checked with the same "
        "--robust STUDY.yaml.")


def _tolerance(value: Optional[float], flag: str) -> Optional[float]:
    if value is not None and not (math.isfinite(value) and value >= 0):
        raise ConfigError(flag, "", f"must be a finite number >= 0, got {value:g}")
    return value


def committed_files(against: Path, update: bool) -> list[tuple[str, Path]]:
    """The (format, main file) of each committed table to check (or, with update, to write).

    A folder: every format whose main file (FILE_NAMES) is in it; with ``update``, a new or
    empty folder gets the formats ``tiltgain sweep`` writes by default. A file: its format
    (a companion such as schedule.meta.json stands for its format's main file).
    """
    from ..io.table_values import format_of
    from ..io.tables import DEFAULT_FORMATS, FILE_NAMES

    if against.is_file():
        fmt = format_of(against)
        if fmt is None:
            raise ConfigError(f"--against {against}", "", "is not a table tiltgain writes "
                              f"({', '.join(FILE_NAMES.values())})")
        return [(fmt, against.with_name(FILE_NAMES[fmt]))]
    if against.is_dir():
        found = [(fmt, against / name) for fmt, name in FILE_NAMES.items()
                 if (against / name).is_file()]
        if found:
            return found
    elif against.exists() or not update:
        raise ConfigError(f"--against {against}", "", "no such file or directory")
    if update:
        return [(fmt, against / FILE_NAMES[fmt]) for fmt in DEFAULT_FORMATS]
    raise ConfigError(f"--against {against}", "", "holds no table ("
                      f"{', '.join(FILE_NAMES.values())}); write them with --update")


def read_committed(fmt: str, main: Path) -> tuple[dict[str, str], tuple[str, ...]]:
    """The texts of the committed files of one format beside ``main``, and the names missing.

    The main file must be readable (else ConfigError); a missing companion (schedule.meta.json,
    schedule_cal.h) is only reported.
    """
    from ..io.tables import FILE_NAMES, FORMAT_FILES

    texts: dict[str, str] = {}
    missing = []
    for name in FORMAT_FILES[fmt]:
        path = main.with_name(name)
        if name != FILE_NAMES[fmt] and not path.is_file():
            missing.append(name)
            continue
        try:
            texts[name] = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(str(path), "", f"cannot be read ({exc})") from None
    return texts, tuple(missing)


def same_values(config: Path, overrides: dict[str, str], digest: str) -> bool:
    """True when the vehicle file with ``overrides`` (as a table records them) resolves to the
    values whose :meth:`~tiltgain.config.Config.resolved_digest` is ``digest``.

    Two override sets written differently (``0.3`` and ``0.3 m``) or one setting a value to
    the file's own make the same table; a key this tiltgain does not know makes a different
    one.
    """
    from ..config import Override
    from ..io.vehicle_file import load_config

    try:
        other = load_config(config, [Override(k, v, "the table's overrides")
                                     for k, v in overrides.items()])
    except ConfigError:
        return False
    return other.resolved_digest() == digest


@with_overrides(*DESIGN)
def command(
    config: ConfigArg,
    against: Annotated[Path, typer.Option(
        "--against", metavar="DIR|FILE", help="The committed table(s): a folder holding "
        "tiltgain's table files (every format present is checked), or one such file.",
        show_default=False)],
    rtol: Annotated[Optional[float], typer.Option(
        "--rtol", metavar="R", help="Relative tolerance for every numeric column, replacing "
                                    "each column's default (docs/ci.md).")] = None,
    atol: Annotated[Optional[float], typer.Option(
        "--atol", metavar="A", help="Absolute tolerance as a fraction of each column's "
                                    "largest committed magnitude, replacing the defaults.")] = None,
    report: Annotated[Optional[Path], typer.Option(
        "--report", metavar="FILE", help="Also write the result as Markdown (for a pull "
                                         "request or a CI summary).")] = None,
    update: Annotated[bool, typer.Option(
        "--update", help="Rewrite the committed files with the new tables instead of "
                         "checking them: every file of every format present (schedule.csv "
                         "with schedule.meta.json, ...); csv, h and json into an empty or new "
                         "folder.")] = False,
    cal_prefix: Annotated[str, typer.Option(
        "--cal-prefix", metavar="PREFIX",
        help="Prefix of the names in schedule.dcm, .cdfx and .a2l (as given to sweep).")
    ] = "tiltgain_",
    nan_row: Annotated[str, typer.Option(
        "--nan-row", metavar="highest|lowest",
        help="Row of a NaN speed in the C outputs (as given to sweep).")] = "highest",
    robust: Annotated[Optional[Path], typer.Option(
        "--robust", metavar="STUDY.yaml",
        help="The tables were written by `sweep --robust STUDY.yaml`: recompute the robust "
             "schedule over the study's vehicles (with --update, robust.csv and robust.json "
             "are rewritten too).", show_default=False)] = None,
    quiet: QuietOpt = False,
    overrides: Any = None,
) -> None:
    """Compare committed tables with a fresh sweep."""
    rtol = _tolerance(rtol, "--rtol")
    atol = _tolerance(atol, "--atol")
    check_calibration_options(cal_prefix, nan_row)
    cfg = load(config, overrides)
    files = committed_files(against, update)
    from ..design.drift import compare_tables
    from ..io.check_report import FileCheck, check_markdown, check_text
    from ..io.staging import replace_file, write_text
    from ..io.table_values import extract_files
    from ..io.tables import outputs

    schedule, rb = design_schedule(cfg, robust)
    if schedule.undecided:
        typer.echo(f"tiltgain: check: {undecided_text(schedule)}; there is no table to "
                   "compare", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
    fresh = {fmt: outputs(schedule, fmt, cal_prefix, nan_row) for fmt, _ in files}
    if update:
        # Each file is replaced on its own (write a sibling, rename it over the file): other
        # files in the folder, and the formats not asked for, are left alone.
        folder = files[0][1].parent
        outputs_to_write = [(name, text) for fmt, _ in files for name, text in fresh[fmt]]
        if rb is not None:
            from ..io.scale_tables import robust_csv, robust_json

            outputs_to_write += [("robust.csv", robust_csv(rb)), ("robust.json", robust_json(rb))]
        written = []
        for name, text in outputs_to_write:
            replace_file(folder / name, text)
            written.append(str(folder / name))
        if not quiet:
            typer.echo(f"updated {', '.join(written)} from {config}")
        return
    checks = []
    resolved = cfg.resolved_digest()
    for fmt, path in files:
        texts, missing = read_committed(fmt, path)
        committed = extract_files(fmt, texts, str(path))
        new = extract_files(fmt, dict(fresh[fmt]), f"new {fmt} table")
        equivalent = (committed.overrides is not None and committed.overrides != cfg.overrides
                      and same_values(config, committed.overrides, resolved))
        # the digest as the format's writer records it now (the same place as the committed)
        checks.append(FileCheck(str(path), committed,
                                compare_tables(committed.rows, new.rows, rtol, atol),
                                new.digest or cfg.digest(), dict(cfg.overrides),
                                equivalent, missing))
    if report is not None:
        try:
            report.parent.mkdir(parents=True, exist_ok=True)
            write_text(report, check_markdown(str(config), str(against), checks))
        except OSError as exc:
            raise ConfigError(f"--report {report}", "", f"cannot be written ({exc.strerror})") \
                from None
    failed = [c for c in checks if not c.ok]
    if not quiet or failed:
        typer.echo(check_text(str(config), checks), nl=False)
    if failed:
        stale = sum(c.stale for c in failed)
        typer.echo(f"tiltgain: check: {len(failed)} of {len(checks)} tables fail ({stale} "
                   "stale); see above", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
