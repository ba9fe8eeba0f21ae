"""The committed tables of many vehicle files checked (or updated) at once: ``tiltgain tables``,
the GitHub Action (``action.yml``) and the pre-commit hook (``.pre-commit-hooks.yaml``).

A repository holds vehicle files and, for each, its committed tables in ``TABLES/<name>/``
(``<name>`` the vehicle file's name without ``.yaml``). :func:`vehicles_to_check` picks the
vehicle files: the ones the patterns match (or, without patterns, every YAML file of the
repository whose name has a folder in TABLES), and, when changed files are given (a commit's
files, as pre-commit passes them), only those a change touches: the vehicle file itself, a file
of its ``extends:`` chain, or a file of its tables folder. :func:`check_all` runs
:func:`tiltgain.workflows.check.check_tables` on each.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from .check import TableCheck

__all__ = ["VehicleTables", "TablesRun", "vehicles_to_check", "check_all"]

_SKIP = {".git", ".venv", "node_modules", ".tox", "__pycache__"}


@dataclass(frozen=True)
class VehicleTables:
    """One vehicle file and its tables folder, with what ``check`` found (or wrote)."""

    vehicle: Path
    tables: Path
    result: TableCheck | None = None
    problem: str = ""
    """Why it was not checked (no tables folder), a failure."""

    @property
    def ok(self) -> bool:
        return not self.problem and self.result is not None and self.result.ok


@dataclass(frozen=True)
class TablesRun:
    """What :func:`check_all` did, one entry per vehicle file."""

    entries: tuple[VehicleTables, ...]
    update: bool

    @property
    def failed(self) -> tuple[VehicleTables, ...]:
        return tuple(e for e in self.entries if not e.ok)


def _yaml_files(root: Path, patterns: Sequence[str]) -> list[Path]:
    if patterns:
        found: dict[Path, None] = {}
        for pattern in patterns:
            try:
                matches = sorted(root.glob(pattern)) if not Path(pattern).is_absolute() \
                    else [Path(pattern)] if Path(pattern).is_file() else []
            except ValueError as exc:        # '' or another pattern pathlib refuses
                raise ConfigError(f"--vehicles {pattern!r}", "",
                                  f"is not a glob pattern ({exc})") from None
            if not matches:
                raise ConfigError(f"--vehicles {pattern}", "", "matches no file")
            for m in matches:
                if m.is_file():
                    found[m] = None
        return list(found)
    return sorted(p for p in root.rglob("*.yaml")
                  if not any(part in _SKIP for part in p.relative_to(root).parts))


def _chain(vehicle: Path) -> set[Path]:
    from ..io.inputs.extends import read_vehicle_file

    try:
        resolved = read_vehicle_file(vehicle)
    except ConfigError:
        return {vehicle.resolve()}
    return {Path(p).resolve() for p in resolved.chain} | {vehicle.resolve()}


def vehicles_to_check(tables: str | Path, patterns: Sequence[str] = (),
                      changed: Sequence[str | Path] | None = None,
                      root: str | Path = ".") -> list[tuple[Path, Path]]:
    """The ``(vehicle file, tables folder)`` pairs to check.

    Parameters
    ----------
    tables : str or Path
        The folder of the committed tables, one subfolder per vehicle file.
    patterns : sequence of str
        Glob patterns of the vehicle files, relative to ``root`` (``vehicles/**/*.yaml``);
        none: every YAML file under ``root`` whose name has a folder in ``tables`` (or a
        folder a changed file lies in: a removed folder fails).
    changed : sequence, optional
        Changed files: only the vehicle files they touch are checked (themselves, a file of
        their ``extends:`` chain, a file of their tables folder). None: all of them.
    root : str or Path
        The repository's folder.

    Raises
    ------
    ConfigError
        A pattern that matches nothing; two vehicle files of one name.
    """
    root, tables = Path(root), Path(tables)
    candidates = _yaml_files(root, patterns)
    tables_abs = tables.resolve() if tables.exists() else (root / tables).resolve()
    if not patterns:
        # a vehicle whose tables folder a change touches is checked even if the change
        # removed the folder (it then fails: no committed tables)
        named = {t.relative_to(tables_abs).parts[0] for t in
                 (Path(c).resolve() for c in changed or ()) if tables_abs in t.parents}
        candidates = [p for p in candidates if ((tables / p.stem).is_dir() or p.stem in named)
                      and tables_abs not in p.resolve().parents]
    by_name: dict[str, Path] = {}
    for p in candidates:
        if p.stem in by_name:
            raise ConfigError(str(p), "", f"has the name of {by_name[p.stem]}: both would have "
                                          f"their tables in {tables / p.stem}")
        by_name[p.stem] = p
    pairs = [(p, tables / p.stem) for p in candidates]
    if changed is None:
        return pairs
    touched = {Path(c).resolve() for c in changed}
    out = []
    for vehicle, folder in pairs:
        folder_abs = folder.resolve()
        if _chain(vehicle) & touched or any(folder_abs in t.parents for t in touched):
            out.append((vehicle, folder))
    return out


def check_all(pairs: Sequence[tuple[Path, Path]], *, update: bool = False,
              tolerance: bool = False) -> TablesRun:
    """Check (or with ``update`` rewrite) the tables of each ``(vehicle file, folder)``.

    A missing folder fails a check (named); ``update`` creates it with the default formats.
    Errors of one vehicle file (exit 2 or 3 alone) stop the run: they are the user's to fix.
    """
    import shlex

    from .check import check_tables

    entries = []
    for vehicle, folder in pairs:
        if not update and not folder.is_dir():
            entries.append(VehicleTables(vehicle, folder, problem=f"no committed tables in "
                                                                  f"{folder}"))
            continue
        command = shlex.join(["tiltgain", "check", str(vehicle), "--against", str(folder),
                              "--update"])
        result = check_tables(vehicle, folder, tolerance=tolerance, update=update,
                              update_command=command)
        entries.append(VehicleTables(vehicle, folder, result))
    return TablesRun(tuple(entries), update)
