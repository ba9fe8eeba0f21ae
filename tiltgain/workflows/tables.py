"""The committed tables of many vehicle files checked (or updated) at once: ``tiltgain tables``,
the GitHub Action (``action.yml``) and the pre-commit hook (``.pre-commit-hooks.yaml``).

A repository holds vehicle files and, for each, its committed tables in ``TABLES/<name>/``
(``<name>`` the vehicle file's name without ``.yaml``). :func:`vehicles_to_check` picks the
vehicle files: the ones the patterns match (or, without patterns, every YAML file of the
repository whose name has a folder in TABLES), and, when changed files are given (a commit's
files, as pre-commit passes them), only those a change touches: the vehicle file itself, a file
of its ``extends:`` chain, its tables folder or a file in it. :func:`check_all` runs
:func:`tiltgain.workflows.check.check_tables` on each.

A tables folder whose vehicle file is gone fails (:func:`orphaned_tables`): every one when no
changed files are given (CI's check of the whole repository), those a change touches
otherwise. A changed path that no longer exists is the removal it is: a tables folder (or a
file of one) that a change removed fails its vehicle file (no committed tables), and a vehicle
file that a change removed while its tables folder stays fails that folder (its vehicle file
is gone). A
path that exists but touches no vehicle file is another file of the commit and is ignored;
one that does not exist and names no vehicle file or tables folder is ignored too (the
removal of a whole vehicle, its file and its folder, leaves nothing to check), and
:func:`unknown_paths` names it, for a note.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import ConfigError
from .check import TableCheck

__all__ = ["VehicleTables", "TablesRun", "vehicles_to_check", "orphaned_tables",
           "unknown_paths", "check_all", "files_read"]

_SKIP = {".git", ".venv", "node_modules", ".tox", "__pycache__"}


@dataclass(frozen=True)
class VehicleTables:
    """One vehicle file and its tables folder, with what ``check`` found (or wrote)."""

    vehicle: Path
    tables: Path
    result: TableCheck | None = None
    problem: str = ""
    """Why it was not checked (no tables folder, or no vehicle file), a failure."""
    vehicle_gone: bool = False
    """The vehicle file no longer exists but its tables folder does (writing tables cannot
    mend that: remove the folder, or restore the file)."""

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


def files_read(pairs: Sequence[tuple[Path, Path]]) -> list[Path]:
    """What a run over ``pairs`` reads or checks: each vehicle file with its ``extends:``
    chain and each tables folder (``tables --summary`` may name none of them)."""
    return sorted({p for vehicle, folder in pairs for p in (*_chain(vehicle), folder)})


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

    A tables folder whose vehicle file is gone (:func:`orphaned_tables`) is a pair too, with
    ``TABLES/<name>``'s vehicle file ``ROOT/<name>.yaml``, which does not exist
    (:func:`check_all` fails it): every such folder without ``changed``, those a change
    touches with it.

    Raises
    ------
    ConfigError
        A pattern that matches nothing; two vehicle files of one name.
    """
    root, tables = Path(root), Path(tables)
    candidates = _yaml_files(root, patterns)
    tables_abs = _tables_abs(tables, root)
    orphans = [(root / f"{folder.name}.yaml", folder) for folder in
               orphaned_tables(tables, [*candidates, *(_yaml_files(root, ()) if patterns
                                                       else ())])]
    if not patterns:
        # a vehicle whose tables folder a change touches (the folder itself or a file in
        # it) is checked even if the change removed the folder (it then fails: no committed
        # tables)
        named = {name for name in (_tables_name(Path(c).resolve(), tables_abs)
                                   for c in changed or ()) if name}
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
        return pairs + orphans
    touched = {Path(c).resolve() for c in changed}
    out = []
    for vehicle, folder in pairs:
        folder_abs = folder.resolve()
        if _chain(vehicle) & touched or any(t == folder_abs or folder_abs in t.parents
                                            for t in touched):
            out.append((vehicle, folder))
    for given in _removed_vehicle_files(tables, tables_abs, changed):
        pair = (by_name.get(given.stem, given), tables / given.stem)   # moved: its namesake
        if pair not in out:
            out.append(pair)
    folders = {f for _, f in out}
    out += [(v, f) for v, f in orphans if f not in folders
            and any(t == f.resolve() or f.resolve() in t.parents for t in touched)]
    return out


def orphaned_tables(tables: str | Path, vehicles: Sequence[Path]) -> list[Path]:
    """The folders of ``tables`` that hold committed tables (a file
    :data:`~tiltgain.io.formats.tables.FORMAT_FILES` names) but whose name is the name of no
    file of ``vehicles``: their vehicle file was removed or renamed, and nothing checks them.

    Parameters
    ----------
    tables : str or Path
        The folder of the committed tables.
    vehicles : sequence of Path
        The vehicle files known (every YAML file of the repository, and those ``--vehicles``
        matches).
    """
    from ..io.formats.tables import FORMAT_FILES

    tables = Path(tables)
    if not tables.is_dir():
        return []
    names = {p.stem for p in vehicles}
    table_files = {name for files in FORMAT_FILES.values() for name in files}
    return [folder for folder in sorted(tables.iterdir())
            if folder.is_dir() and not folder.name.startswith(".")
            and folder.name not in names
            and any((folder / name).is_file() for name in table_files)]


def unknown_paths(tables: str | Path, changed: Sequence[str | Path],
                  pairs: Sequence[tuple[Path, Path]], root: str | Path = ".") -> list[str]:
    """The changed paths that do not exist and name nothing :func:`vehicles_to_check` found:
    no vehicle file, no tables folder or file in one (a typo, or the removal of a whole
    vehicle: its file and its folder). They are ignored; the command line notes them."""
    tables_abs = _tables_abs(Path(tables), Path(root))
    names = {Path(f).name for _, f in pairs}
    removed = set(_removed_vehicle_files(Path(tables), tables_abs, changed))
    return [str(c) for c in changed if not Path(c).exists() and Path(c) not in removed
            and _tables_name(Path(c).resolve(), tables_abs) not in names]


def _tables_abs(tables: Path, root: Path) -> Path:
    return tables.resolve() if tables.exists() else (root / tables).resolve()


def _tables_name(path: Path, tables_abs: Path) -> str | None:
    """The vehicle name of the tables folder ``path`` is, or lies in (``TABLES/<name>``)."""
    if tables_abs in path.parents:
        return path.relative_to(tables_abs).parts[0]
    return None


def _removed_vehicle_files(tables: Path, tables_abs: Path,
                           changed: Sequence[str | Path]) -> list[Path]:
    """The changed paths that are YAML files no longer there whose name has a tables folder:
    vehicle files a change removed, leaving their tables behind."""
    return [Path(c) for c in changed
            if Path(c).suffix in (".yaml", ".yml") and not Path(c).exists()
            and (tables / Path(c).stem).is_dir()
            and _tables_name(Path(c).resolve(), tables_abs) is None]


def check_all(pairs: Sequence[tuple[Path, Path]], *, update: bool = False,
              tolerance: bool = False) -> TablesRun:
    """Check (or with ``update`` rewrite) the tables of each ``(vehicle file, folder)``.

    A missing folder fails a check (named); ``update`` creates it with the default formats.
    A folder whose vehicle file is gone fails, with ``update`` too (nothing to write it from).
    Errors of one vehicle file (exit 2 or 3 alone) stop the run: they are the user's to fix.
    Every vehicle file is read and validated before any table is computed, and with
    ``update`` every table is computed before any is written: such an error leaves every
    folder as it was.

    Raises
    ------
    ConfigError, ModelError
        Of the first vehicle file at fault; nothing written.
    OutputError
        A file that cannot be written: the files before it are written.
    """
    import shlex

    from ..io.inputs.extends import read_vehicle_file
    from ..io.inputs.vehicle_file import config_from_file
    from .check import check_tables, write_pending

    for vehicle, _folder in pairs:       # every input error before any design
        if vehicle.exists():
            config_from_file(read_vehicle_file(vehicle), str(vehicle))
    entries = []
    for vehicle, folder in pairs:
        if not vehicle.exists() and folder.is_dir():
            entries.append(VehicleTables(
                vehicle, folder, problem=f"the vehicle file {vehicle} no longer exists, but its "
                                         f"tables do (no vehicle file is named {vehicle.name}; "
                                         f"remove {folder}, or restore the file)",
                vehicle_gone=True))
            continue
        if not update and not folder.is_dir():
            entries.append(VehicleTables(vehicle, folder, problem=f"no committed tables in "
                                                                  f"{folder}"))
            continue
        command = shlex.join(["tiltgain", "check", str(vehicle), "--against", str(folder),
                              "--update"])
        result = check_tables(vehicle, folder, tolerance=tolerance, update=update,
                              update_command=command, write=False)
        entries.append(VehicleTables(vehicle, folder, result))
    entries = [replace(e, result=write_pending(e.result)) if e.result is not None else e
               for e in entries]       # all computed: now written
    return TablesRun(tuple(entries), update)
