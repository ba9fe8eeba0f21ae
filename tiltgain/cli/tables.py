"""``tiltgain tables``: the committed tables of many vehicle files, checked or updated at once
(what the GitHub Action and the pre-commit hook run)."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated, Optional

import typer

from .exit_codes import ExitCode
from .options import PATH, QuietOpt

HELP = ("Check (or with --update rewrite) the committed tables of many vehicle files at "
        "once: each vehicle file against TABLES/<name>/, <name> being its file name without "
        ".yaml, as `tiltgain check VEHICLE --against TABLES/<name>` does (byte for byte by "
        "default).\n\nThe vehicle files are those --vehicles matches, or every YAML file "
        "below the current folder whose name has a folder in TABLES. Given FILES (changed "
        "files, as pre-commit passes them), only the vehicle files they touch are checked: "
        "the file itself, a file of its extends: chain, its tables folder or a file in it; "
        "other files are ignored. A path that no longer exists is a removal: of a tables "
        "folder (or a file in it), which fails its vehicle file, or of a vehicle file whose "
        "tables folder stays, which fails that folder. Without FILES, every folder of TABLES "
        "whose vehicle file is gone (no YAML file of its name) fails.\n\nOn a failure the "
        "first lines say "
        "what changed and the command that updates; --summary FILE appends the result as "
        "Markdown (e.g. $GITHUB_STEP_SUMMARY).\n\nExit codes: 0 every table agrees (or "
        "--update rewrote them); 1 a table is stale, differs or is missing, or its vehicle "
        "file is gone; 2 bad input; 3 model failure.")

FilesArg = Annotated[Optional[list[Path]], typer.Argument(
    metavar="[FILES]...", help="Changed files: check only the vehicle files they touch.",
    show_default=False, click_type=PATH)]
TablesOpt = Annotated[Path, typer.Option(
    "--tables", metavar="DIR", help="The folder of the committed tables, one subfolder per "
                                    "vehicle file.", click_type=PATH)]
VehiclesOpt = Annotated[Optional[list[str]], typer.Option(
    "--vehicles", metavar="GLOB", help="Glob pattern of the vehicle files, e.g. "
    "'vehicles/**/*.yaml'; repeatable [default: every YAML file with a folder in TABLES].",
    show_default=False)]
UpdateOpt = Annotated[bool, typer.Option(
    "--update", help="Rewrite the tables instead of checking them (a missing folder is "
                     "created with sweep's default formats).")]
ToleranceOpt = Annotated[bool, typer.Option(
    "--tolerance", help="Compare values with each column's tolerance (docs/ci.md) instead of "
                        "byte for byte.")]
SummaryOpt = Annotated[Optional[Path], typer.Option(
    "--summary", metavar="FILE", help="Append the result as Markdown to FILE (e.g. "
    "\"$GITHUB_STEP_SUMMARY\"): a new or empty file, an earlier summary or report of "
    "tiltgain, or the GitHub job summary; never a file the run reads or checks.",
    show_default=False,
    click_type=PATH)]


def command(files: FilesArg = None, tables: TablesOpt = Path("tables"),
            vehicles: VehiclesOpt = None, update: UpdateOpt = False,
            tolerance: ToleranceOpt = False, summary: SummaryOpt = None,
            quiet: QuietOpt = False) -> None:
    """Check or update the committed tables of many vehicle files."""
    from ..errors import ConfigError, OutputError
    from ..io.reports.check_report import check_text
    from ..io.reports.tables_report import VehicleResult, tables_markdown
    from ..io.staging import check_report_target
    from ..workflows.tables import check_all, files_read, unknown_paths, vehicles_to_check

    if not vehicles and not tables.is_dir():
        raise ConfigError(f"--tables {tables}", "", "no such folder (give --vehicles to "
                                                    "write new tables with --update)")
    pairs = vehicles_to_check(tables, vehicles or (), files or None)
    if summary is not None:                          # found before the checks, not after
        check_report_target(summary, "--summary", append=True, reads=files_read(pairs))
    if not files and not pairs:
        raise ConfigError(f"--tables {tables}", "", "holds the tables of no YAML file below "
                                                    "the current folder (name them with "
                                                    "--vehicles)")
    if files and not quiet:
        for path in unknown_paths(tables, files, pairs):
            typer.echo(f"note: {path}: no such file or folder, and no vehicle file or tables "
                       f"folder in {tables} of that name: ignored", err=True)
    run = check_all(pairs, update=update, tolerance=tolerance)
    for e in run.entries:
        if e.vehicle_gone:
            typer.echo(f"{e.tables}: FAILS: {e.problem}")
        elif e.problem:
            typer.echo(f"{e.tables}: FAILS: {e.problem} (for {e.vehicle}; write them with: "
                       f"tiltgain check {e.vehicle} --against {e.tables} --update)")
        elif e.result is not None and update:
            if not quiet:
                typer.echo(f"{e.tables}: updated {len(e.result.updated)} files from "
                           f"{e.vehicle}")
        elif e.result is not None and e.result.undecided:
            typer.echo(f"{e.tables}: FAILS: the sweep of {e.vehicle} leaves rows undecided; "
                       "there is no table to compare")
        elif e.result is not None and not e.result.ok:
            update_line = shlex.join(["tiltgain", "check", str(e.vehicle), "--against",
                                      str(e.tables), "--update"])
            typer.echo(check_text(str(e.vehicle), e.result.checks, update_line), nl=False)
        elif not quiet:
            typer.echo(f"{e.tables}: ok ({e.vehicle})")
    update_all = shlex.join(["tiltgain", "tables", "--tables", str(tables),
                             *(a for v in vehicles or () for a in ("--vehicles", v)),
                             "--update"])
    if summary is not None:
        results = [VehicleResult(str(e.vehicle), str(e.tables),
                                 e.result.checks if e.result is not None else (),
                                 e.problem or ("the sweep leaves rows undecided"
                                               if e.result is not None and e.result.undecided
                                               else ""),
                                 len(e.result.updated) if e.result is not None else 0)
                   for e in run.entries]
        try:
            with open(summary, "a", encoding="utf-8", newline="\n") as fh:
                fh.write(tables_markdown(results, update, update_all))
        except OSError as exc:
            raise OutputError(f"--summary {summary}", f"cannot be written ({exc.strerror})") \
                from None
    if not pairs and not quiet:
        typer.echo(f"tiltgain tables: no vehicle file to check (tables in {tables})")
    if run.failed:
        gone = sum(e.vehicle_gone for e in run.failed)
        advice = [f"update them all with: {update_all}"] if len(run.failed) > gone else []
        if gone:
            advice.append("1 tables folder has no vehicle file: remove it, or restore the "
                          "file" if gone == 1 else
                          f"{gone} tables folders have no vehicle file: remove them, or "
                          "restore the files")
        if gone == len(run.entries) and not files:
            advice.append("no vehicle file below the current folder has tables there: run it "
                          "in the repository's folder, or name them with --vehicles")
        typer.echo(f"tiltgain tables: {len(run.failed)} of {len(run.entries)} vehicle files "
                   f"fail; {'; '.join(advice)}", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
