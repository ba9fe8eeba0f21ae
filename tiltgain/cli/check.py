"""``tiltgain check``: recompute a look-up table and compare it with the committed one."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from ..errors import ConfigError
from .exit_codes import ExitCode
from .options import DESIGN, ConfigArg, QuietOpt, load, with_overrides

HELP = ("Recompute the look-up table of a vehicle file in memory and compare it with committed "
        "outputs: every table format present in DIR (schedule.csv, schedule.h, schedule.json, "
        "and any other format tiltgain writes), or one FILE. A value passes when |new - "
        "committed| <= atol*scale + rtol*|committed|, scale being the column's largest "
        "committed magnitude; each column has its default tolerances (docs/ci.md). A table "
        "made from another vehicle file is stale (both digests are shown). A table written by "
        "another tiltgain version is not a failure by itself. Give the same design options "
        "(--set, --steer-demand, ...) as when the table was made.\n\nExit codes: 0 the tables "
        "agree (or --update rewrote them); 1 drift or stale, each speed and column that moved "
        "is listed; 2 bad input; 3 model failure.")


def _tolerance(value: Optional[float], flag: str) -> Optional[float]:
    if value is not None and not (math.isfinite(value) and value >= 0):
        raise ConfigError(flag, "", f"must be a finite number >= 0, got {value:g}")
    return value


def committed_files(against: Path, update: bool) -> list[tuple[str, Path]]:
    """The (format, path) of each committed table to check (or, with update, to write)."""
    from ..io.table_values import format_of
    from ..io.tables import FILE_NAMES, FORMATS

    if against.is_file():
        fmt = format_of(against)
        if fmt is None:
            raise ConfigError(f"--against {against}", "", "is not a table tiltgain writes "
                              f"({', '.join(FILE_NAMES.values())})")
        return [(fmt, against)]
    if against.is_dir():
        found = [(fmt, against / name) for fmt, name in FILE_NAMES.items()
                 if (against / name).is_file()]
        if found:
            return found
    elif against.exists() or not update:
        raise ConfigError(f"--against {against}", "", "no such file or directory")
    if update:
        return [(fmt, against / FILE_NAMES[fmt]) for fmt in FORMATS]
    raise ConfigError(f"--against {against}", "", "holds no table ("
                      f"{', '.join(FILE_NAMES.values())}); write them with --update")


@with_overrides(*DESIGN)
def command(
    config: ConfigArg,
    against: Annotated[Path, typer.Option(
        "--against", metavar="DIR|FILE", help="The committed table(s): a folder holding "
        "schedule.csv/.h/.json (every one present is checked), or one such file.",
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
                         "checking them (every format present; all of them into an empty "
                         "or new folder).")] = False,
    quiet: QuietOpt = False,
    overrides: Any = None,
) -> None:
    """Compare committed tables with a fresh sweep."""
    rtol = _tolerance(rtol, "--rtol")
    atol = _tolerance(atol, "--atol")
    cfg = load(config, overrides)
    files = committed_files(against, update)
    from ..design.drift import compare_tables
    from ..design.sweep import sweep
    from ..io.check_report import FileCheck, check_markdown, check_text
    from ..io.staging import replace_file, write_text
    from ..io.table_values import extract
    from ..io.tables import WRITERS

    for fmt, path in files:
        if fmt not in WRITERS:
            raise ConfigError(str(path), "", f"this tiltgain cannot write the '{fmt}' format")
    schedule = sweep(cfg)
    if update:
        for fmt, path in files:
            replace_file(path, WRITERS[fmt](schedule))
        if not quiet:
            typer.echo(f"updated {', '.join(str(p) for _, p in files)} from {config}")
        return
    checks = []
    digest = cfg.digest()
    for fmt, path in files:
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(str(path), "", f"cannot be read ({exc})") from None
        committed = extract(fmt, text, str(path))
        fresh = extract(fmt, WRITERS[fmt](schedule), f"new {fmt} table")
        # the digest as the format's writer records it now (the same place as the committed)
        checks.append(FileCheck(str(path), committed,
                                compare_tables(committed.rows, fresh.rows, rtol, atol),
                                fresh.digest or digest))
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
