"""`tiltgain tables CHANGED...` on paths that no longer exist: the removal each one is.

docs/ci.md: a tables folder a change removed (named itself, or by a file that was in it)
fails its vehicle file, "no committed tables"; a vehicle file a change removed while its
tables folder stays fails that folder; a path that names no vehicle file and no tables folder
is ignored like any other file of the commit, with a note naming it. Without changed files
(the check of the whole repository), every tables folder whose vehicle file is gone fails.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli import app
from tiltgain.workflows.tables import check_all, orphaned_tables, unknown_paths, vehicles_to_check

ROOT = Path(__file__).resolve().parents[1]
TILTGAIN = Path(sys.executable).with_name("tiltgain")


@pytest.fixture
def repo(tmp_path, monkeypatch) -> Path:
    """vehicles/clever.yaml and vehicles/variants/rear-tyres.yaml (extends ../clever.yaml)
    with tables folders tables/clever and tables/rear-tyres (their content is not read
    here); the current folder."""
    (tmp_path / "vehicles" / "variants").mkdir(parents=True)
    shutil.copy(ROOT / "configs" / "clever.yaml", tmp_path / "vehicles" / "clever.yaml")
    shutil.copy(ROOT / "configs" / "variants" / "rear-tyres.yaml",
                tmp_path / "vehicles" / "variants" / "rear-tyres.yaml")
    for name in ("clever", "rear-tyres"):
        (tmp_path / "tables" / name).mkdir(parents=True)
        (tmp_path / "tables" / name / "schedule.csv").write_text("x\n")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _names(pairs) -> list[tuple[str, str]]:
    return [(str(v), str(f)) for v, f in pairs]


@pytest.mark.parametrize("given", ["tables/rear-tyres", "tables/rear-tyres/",
                                   "tables/rear-tyres/schedule.csv"])
def test_a_removed_tables_folder_named_itself_or_by_a_file_selects_its_vehicle(repo, given):
    shutil.rmtree(repo / "tables" / "rear-tyres")
    pairs = vehicles_to_check("tables", (), [given])
    assert _names(pairs) == [("vehicles/variants/rear-tyres.yaml", "tables/rear-tyres")]
    run = check_all(pairs)
    assert [e.problem for e in run.failed] == ["no committed tables in tables/rear-tyres"]
    assert unknown_paths("tables", [given], pairs) == []


def test_a_tables_folder_named_itself_selects_its_vehicle(repo):
    assert _names(vehicles_to_check("tables", (), ["tables/clever"])) == [
        ("vehicles/clever.yaml", "tables/clever")]
    assert _names(vehicles_to_check("tables", ("vehicles/**/*.yaml",), ["tables/clever"])) == [
        ("vehicles/clever.yaml", "tables/clever")]


def test_a_removed_vehicle_file_whose_tables_stay_fails_the_folder(repo):
    (repo / "vehicles" / "variants" / "rear-tyres.yaml").unlink()
    given = "vehicles/variants/rear-tyres.yaml"
    for patterns in ((), ("vehicles/**/*.yaml",)):
        pairs = vehicles_to_check("tables", patterns, [given])
        assert _names(pairs) == [(given, "tables/rear-tyres")]
        for update in (False, True):              # nothing to write them from
            (entry,) = check_all(pairs, update=update).failed
            assert entry.vehicle_gone and "no longer exists, but its tables do" in entry.problem
        assert unknown_paths("tables", [given], pairs) == []


def test_a_vehicle_file_moved_is_checked_where_it_now_is(repo):
    old = repo / "vehicles" / "variants" / "rear-tyres.yaml"
    (repo / "vehicles" / "other").mkdir()
    old.rename(repo / "vehicles" / "other" / "rear-tyres.yaml")
    pairs = vehicles_to_check("tables", (), ["vehicles/variants/rear-tyres.yaml"])
    assert _names(pairs) == [("vehicles/other/rear-tyres.yaml", "tables/rear-tyres")]


@pytest.mark.parametrize("given", ["tables/rear-tyre", "vehicles/typo.yaml", "no/such/path"])
def test_a_path_that_names_nothing_is_ignored_and_named(repo, given):
    pairs = vehicles_to_check("tables", (), [given])
    assert pairs == []
    assert unknown_paths("tables", [given], pairs) == [given]
    result = CliRunner().invoke(app, ["tables", given])
    assert result.exit_code == 0, result.output
    assert f"note: {given}: no such file or folder" in result.output


def test_the_whole_removal_of_a_vehicle_checks_nothing_and_passes(repo):
    """Its file and its folder: nothing is left to check, and that is not an error."""
    (repo / "vehicles" / "variants" / "rear-tyres.yaml").unlink()
    shutil.rmtree(repo / "tables" / "rear-tyres")
    given = ["vehicles/variants/rear-tyres.yaml", "tables/rear-tyres/schedule.csv"]
    assert vehicles_to_check("tables", (), given) == []
    result = CliRunner().invoke(app, ["tables", *given])
    assert result.exit_code == 0, result.output


def test_the_command_line_fails_a_removed_folder_and_an_orphaned_one(repo):
    shutil.rmtree(repo / "tables" / "rear-tyres")
    result = CliRunner().invoke(app, ["tables", "tables/rear-tyres"])
    assert result.exit_code == 1, result.output
    assert result.output.startswith("tables/rear-tyres: FAILS: no committed tables in "
                                    "tables/rear-tyres (for vehicles/variants/rear-tyres.yaml")
    (repo / "vehicles" / "clever.yaml").rename(repo / "clever.yaml.bak")
    summary = repo / "summary.md"
    result = CliRunner().invoke(app, ["tables", "vehicles/clever.yaml", "--update",
                                      "--summary", str(summary)])
    assert result.exit_code == 1, result.output
    assert result.output.startswith("tables/clever: FAILS: the vehicle file "
                                    "vehicles/clever.yaml no longer exists")
    assert "update them all" not in result.output       # --update cannot mend it
    assert "❌ 1 of 1 vehicle files fail" in summary.read_text(encoding="utf-8")


def _committed_tables(tmp_path: Path):
    """A scratch git repository (tests.test_action._scratch) with its tables written by
    `tiltgain tables --update` and committed: (the repository, the git command, a runner of
    `tiltgain tables ARGS` in it)."""
    from tests.test_action import _scratch

    repo = _scratch(tmp_path)
    env = {**os.environ, "CI": "1"}
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@example.invalid", "-C", str(repo)]

    def tables(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(TILTGAIN), "tables", *args], cwd=repo, env=env,
                              capture_output=True, text=True)

    assert tables("--vehicles", "vehicles/**/*.yaml", "--update").returncode == 0
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-qm", "tables"], check=True)
    return repo, git, tables


@pytest.mark.slow
def test_removals_committed_in_git(tmp_path):
    """In a git repository with committed tables: `git rm -r` of a tables folder, then of a
    vehicle file, each passed as `git diff --name-only` gives the paths and as the folder
    itself."""
    repo, git, tables = _committed_tables(tmp_path)
    subprocess.run([*git, "rm", "-rq", "tables/rear-tyres"], check=True)
    assert not (repo / "tables" / "rear-tyres").exists()
    changed = subprocess.run([*git, "diff", "--cached", "--name-only"], check=True,
                             capture_output=True, text=True).stdout.split()
    assert changed and all(c.startswith("tables/rear-tyres/") for c in changed)
    for given in (changed, ["tables/rear-tyres"]):
        run = tables(*given)
        assert run.returncode == 1, run.stdout + run.stderr
        assert run.stdout.startswith("tables/rear-tyres: FAILS: no committed tables"), run.stdout
    subprocess.run([*git, "reset", "-q", "--hard"], check=True)
    subprocess.run([*git, "rm", "-q", "vehicles/variants/rear-tyres.yaml"], check=True)
    run = tables("vehicles/variants/rear-tyres.yaml")
    assert run.returncode == 1, run.stdout + run.stderr
    assert "the vehicle file vehicles/variants/rear-tyres.yaml no longer exists" in run.stdout


# --------------------------------------------------------------------------------------------
# Without changed files: every tables folder whose vehicle file is gone fails.

@pytest.mark.parametrize("patterns", [(), ("vehicles/**/*.yaml",)])
def test_every_tables_folder_without_its_vehicle_file_is_checked_and_fails(repo, patterns):
    (repo / "vehicles" / "variants" / "rear-tyres.yaml").unlink()
    pairs = vehicles_to_check("tables", patterns)
    assert _names(pairs) == [("vehicles/clever.yaml", "tables/clever"),
                             ("rear-tyres.yaml", "tables/rear-tyres")]
    for update in (False, True):                  # nothing to write them from
        run = check_all(pairs[1:], update=update)
        (entry,) = run.failed
        assert entry.vehicle_gone and entry.tables == Path("tables/rear-tyres")
        assert entry.problem == ("the vehicle file rear-tyres.yaml no longer exists, but its "
                                 "tables do (no vehicle file is named rear-tyres.yaml; remove "
                                 "tables/rear-tyres, or restore the file)")


def test_a_change_that_touches_an_orphaned_folder_fails_it(repo):
    (repo / "vehicles" / "variants" / "rear-tyres.yaml").unlink()
    touched = vehicles_to_check("tables", (), ["tables/rear-tyres/schedule.csv"])
    assert _names(touched) == [("rear-tyres.yaml", "tables/rear-tyres")]
    assert vehicles_to_check("tables", (), ["tables/clever/schedule.csv"]) == [
        (Path("vehicles/clever.yaml"), Path("tables/clever"))]
    # the removed file named too: one entry, under the name the change gives
    given = ["vehicles/variants/rear-tyres.yaml", "tables/rear-tyres/schedule.csv"]
    assert _names(vehicles_to_check("tables", (), given)) == [
        ("vehicles/variants/rear-tyres.yaml", "tables/rear-tyres")]


def test_only_folders_of_tables_without_any_vehicle_file_are_orphaned(repo):
    (repo / "tables" / "figures").mkdir()                  # no table file in it
    (repo / "tables" / "figures" / "plot.png").write_bytes(b"png")
    (repo / "tables" / ".cache").mkdir()
    (repo / "tables" / ".cache" / "schedule.csv").write_text("x\n")
    (repo / "tables" / "README.md").write_text("the tables\n")
    assert orphaned_tables("tables", list(repo.rglob("*.yaml"))) == []
    (repo / "vehicles" / "clever.yaml").rename(repo / "vehicles" / "clever.yaml.bak")
    assert orphaned_tables("tables", list(repo.rglob("*.yaml"))) == [Path("tables/clever")]
    # a vehicle file outside the patterns is no orphan: its folder is just not asked for
    (repo / "vehicles" / "clever.yaml.bak").rename(repo / "clever.yaml")
    assert _names(vehicles_to_check("tables", ("vehicles/**/*.yaml",))) == [
        ("vehicles/variants/rear-tyres.yaml", "tables/rear-tyres")]


@pytest.mark.slow
def test_a_vehicle_file_removed_or_renamed_in_git_fails_its_tables(tmp_path):
    """The whole repository checked (no FILES, as CI runs it), in a git repository with
    committed tables: `git rm` of a vehicle file, then `git mv` to another name."""
    repo, git, tables = _committed_tables(tmp_path)
    assert tables().returncode == 0
    subprocess.run([*git, "rm", "-q", "vehicles/variants/rear-tyres.yaml"], check=True)
    failure = ("tables/rear-tyres: FAILS: the vehicle file rear-tyres.yaml no longer exists, "
               "but its tables do (no vehicle file is named rear-tyres.yaml; remove "
               "tables/rear-tyres, or restore the file)")
    for args in ((), ("--vehicles", "vehicles/**/*.yaml"), ("--update",)):
        run = tables(*args)
        assert run.returncode == 1, run.stdout + run.stderr
        assert failure in run.stdout.splitlines(), run.stdout
        assert "tables/clever: " in run.stdout and "1 of 2 vehicle files fail" in run.stderr
    subprocess.run([*git, "reset", "-q", "--hard"], check=True)
    subprocess.run([*git, "mv", "vehicles/variants/rear-tyres.yaml",
                    "vehicles/variants/rear-tyres-v2.yaml"], check=True)
    run = tables("--vehicles", "vehicles/**/*.yaml")
    assert run.returncode == 1, run.stdout + run.stderr
    lines = run.stdout.splitlines()
    assert failure in lines
    assert any(line.startswith("tables/rear-tyres-v2: FAILS: no committed tables")
               for line in lines)
    run = tables()                  # without --vehicles the new name has no folder: not asked
    assert run.returncode == 1 and failure in run.stdout.splitlines(), run.stdout
    # the folder removed too: nothing is left of the old name, and that passes
    subprocess.run([*git, "rm", "-rq", "tables/rear-tyres"], check=True)
    run = tables()
    assert run.returncode == 0, run.stdout + run.stderr


def test_a_tables_folder_of_only_orphans_says_where_to_run(repo):
    for vehicle in ("variants/rear-tyres.yaml", "clever.yaml"):
        (repo / "vehicles" / vehicle).unlink()
    result = CliRunner().invoke(app, ["tables"])
    assert result.exit_code == 1, result.output
    assert result.output.startswith("tables/clever: FAILS: the vehicle file clever.yaml no "
                                    "longer exists")
    assert ("2 of 2 vehicle files fail; 2 tables folders have no vehicle file: remove them, or "
            "restore the files; no vehicle file below the current folder has tables there: run "
            "it in the repository's folder, or name them with --vehicles") in result.output
