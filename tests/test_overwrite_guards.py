"""What a run reads is never what it replaces: an --out folder holding the run's own inputs,
and a report written over a table, a vehicle file or any file that is not an earlier report,
are refused with exit 2 before anything is written (the files keep their bytes)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from tiltgain.errors import OutputError
from tiltgain.io.staging import check_out, check_report_target
from tiltgain.io.staging.output_folder import write_manifest

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
STEP = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"


def _error_line(result) -> str:
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("tiltgain:")]
    assert len(lines) == 1 and "Traceback" not in result.output, result.output
    return lines[0]


def _bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """A sweep's output folder (csv, h, json), written once."""
    from typer.testing import CliRunner

    from tiltgain.cli import app

    out = tmp_path_factory.mktemp("t") / "tables"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--no-plots", "-q", "--format",
                                      "csv,h,json", "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_an_out_folder_holding_the_schedule_it_reads_is_refused(cli, tables, tmp_path):
    out = tmp_path / "victim"
    shutil.copytree(tables, out)
    before = _bytes(out)
    line = _error_line(cli("simulate", CLEVER, STEP, "--speed", "30", "--schedule",
                           out / "schedule.csv", "--out", out, "--no-plots"))
    assert "--out" in line and "--schedule" in line
    assert _bytes(out) == before


@pytest.mark.parametrize("linked", [False, True])
def test_check_out_refuses_a_folder_holding_a_file_the_run_reads(tmp_path, linked):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "vehicle.yaml").write_text(CLEVER.read_text())
    write_manifest(folder, ["vehicle.yaml"])          # recorded: the folder could be replaced
    read = folder / "vehicle.yaml"
    if linked:                                         # named through a link from elsewhere
        (tmp_path / "link.yaml").symlink_to(read)
        read = tmp_path / "link.yaml"
    with pytest.raises(OutputError, match="CONFIG"):
        check_out(folder, reads=(("CONFIG", read),))
    assert check_out(folder, reads=(("CONFIG", CLEVER), ("--schedule", None))) == folder


@pytest.mark.parametrize("option,name", [("--markdown", "schedule.csv"),
                                         ("--html", "schedule.json"),
                                         ("--markdown", ".tiltgain-manifest.json")])
def test_a_report_over_a_table_is_refused(cli, tables, tmp_path, option, name):
    folder = tmp_path / "r"
    shutil.copytree(tables, folder)
    before = _bytes(folder)
    line = _error_line(cli("report", folder, option, folder / name))
    assert option in line and name in line
    assert _bytes(folder) == before
    assert cli("check", CLEVER, "--against", folder).exit_code == 0


def test_a_report_over_a_vehicle_file_or_a_folder_is_refused(cli, tables, tmp_path):
    victim = tmp_path / "victim.yaml"
    shutil.copy(CLEVER, victim)
    assert "--markdown" in _error_line(cli("report", tables, "--markdown", victim))
    assert "--html" in _error_line(cli("report", tables, "--html", tmp_path))
    assert victim.read_bytes() == CLEVER.read_bytes()
    line = _error_line(cli("check", CLEVER, "--against", tables, "--report", victim))
    assert "--report" in line and victim.read_bytes() == CLEVER.read_bytes()
    same = tmp_path / "both.html"
    assert "same file" in _error_line(cli("report", tables, "--html", same, "--markdown", same))
    assert not same.exists()


def test_an_earlier_report_is_replaced(cli, tables, tmp_path):
    md, html = tmp_path / "r.md", tmp_path / "r.html"
    for _ in range(2):                              # the second run replaces the first's
        result = cli("report", tables, "--html", html, "--markdown", md)
        assert result.exit_code == 0, result.output
    assert md.read_text().startswith("### tiltgain ") and "<title>tiltgain " in html.read_text()
    for name in ("c.md", "c.html"):
        for _ in range(2):
            result = cli("check", CLEVER, "--against", tables, "--report", tmp_path / name)
            assert result.exit_code == 0, result.output
    assert check_report_target(tmp_path / "absent.md", "--report") == tmp_path / "absent.md"


def test_an_out_that_is_a_loop_of_links_says_so(cli, tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    line = _error_line(cli("sweep", CLEVER, "--no-plots", "--out", tmp_path / "a"))
    assert "--out" in line and "loop" in line


def test_validate_lists_each_assumption_on_one_line_and_names_a_bad_character(cli, tmp_path):
    vehicle = tmp_path / "v.yaml"
    vehicle.write_text(f"extends: {CLEVER}\nlateral:\n  sigma_r:\n    value: 0.45 m\n"
                       "    assumed: |\n      two\n      lines\n", encoding="utf-8")
    result = cli("validate", vehicle)
    assert result.exit_code == 0, result.output
    assert "  assumed lateral.sigma_r: two lines" in result.output.splitlines()
    vehicle.write_text(f'extends: {CLEVER}\nname: "a\\tb"\n', encoding="utf-8")
    line = _error_line(cli("validate", vehicle))
    assert "name" in line and "U+0009" in line


def test_a_report_is_recognised_by_the_mark_its_writers_put_there(cli, tables, tmp_path,
                                                                   monkeypatch):
    """The writers and the recogniser share one definition of a report's first line
    (tiltgain.io.report_head): with another title start, the reports written with it replace
    each other, and a file that begins the old way is no longer taken for a report."""
    from tiltgain.io import report_head

    monkeypatch.setattr(report_head, "TITLE_START", "tiltgain-renamed ")
    md, html = tmp_path / "r.md", tmp_path / "r.html"
    for _ in range(2):                              # the second run replaces the first's
        result = cli("report", tables, "--html", html, "--markdown", md)
        assert result.exit_code == 0, result.output
    assert md.read_text().startswith("### tiltgain-renamed sweep: ")
    assert "<title>tiltgain-renamed sweep: " in html.read_text()
    update = tmp_path / "u.md"
    copy = tmp_path / "copy"
    shutil.copytree(tables, copy)
    result = cli("check", CLEVER, "--against", copy, "--update", "--report", update)
    assert result.exit_code == 0, result.output
    assert update.read_text().startswith("### tiltgain-renamed check --update: ")
    for name in ("c.md", "c.html", "u.md"):
        for _ in range(2):
            result = cli("check", CLEVER, "--against", tables, "--report", tmp_path / name)
            assert result.exit_code == 0, result.output
    old = tmp_path / "old.md"
    old.write_text("### tiltgain check: `x` against `y`\n")
    line = _error_line(cli("check", CLEVER, "--against", tables, "--report", old))
    assert "--report" in line and "not a report tiltgain wrote" in line
    assert old.read_text() == "### tiltgain check: `x` against `y`\n"


@pytest.fixture
def held(tmp_path):
    """An output folder tiltgain may replace (its record names every file) that holds the
    base vehicle file, ``held/base.yaml``, and a manoeuvre, ``held/step.yaml``."""
    folder = tmp_path / "held"
    folder.mkdir()
    shutil.copy(CLEVER, folder / "base.yaml")
    shutil.copy(STEP, folder / "step.yaml")
    write_manifest(folder, ["base.yaml", "step.yaml"])
    return folder


def _variant(path: Path, base: Path) -> Path:
    """A variant of ``base`` (through a symbolic link to it when ``path`` is a link's name
    ending in -link.yaml, the chain's links followed)."""
    if path.name.endswith("-link.yaml"):
        (path.parent / "via-link").symlink_to(base.parent)
        base = path.parent / "via-link" / base.name
    path.write_text(f"extends: {base}\nname: variant\nlateral:\n  sigma_r: 0.3 m\n")
    return path


@pytest.mark.parametrize("name", ["variant.yaml", "variant-link.yaml"])
@pytest.mark.parametrize("command", [
    ("sweep", "{v}", "--no-plots"), ("bode", "{v}", "--speed", "30", "--no-plots"),
    ("linearise", "{v}", "--speed", "30", "--no-plots"),
    ("compare-models", "{v}", "--no-plots"),
    ("simulate", "{v}", str(STEP), "--speed", "30", "--gain", "0.4", "--no-plots"),
    ("sensitivity", "{v}", "--no-plots"),
    ("compare", str(CLEVER), "{v}", "--no-plots"),
    ("compare", "{v}", str(CLEVER), "--no-plots"),
], ids=["sweep", "bode", "linearise", "compare-models", "simulate", "sensitivity",
        "compare-variant", "compare-base"])
def test_an_out_holding_the_base_a_variant_extends_is_refused(cli, held, tmp_path, command,
                                                              name):
    """Every command that reads a vehicle file refuses an --out that holds a file of its
    ``extends:`` chain (and keeps it), as it refuses one holding the file named."""
    v = _variant(tmp_path / name, held / "base.yaml")
    before = _bytes(held)
    line = _error_line(cli(*(a.format(v=v) for a in command), "--out", held))
    assert f"--out {held}" in line and "base.yaml" in line and "which this run reads" in line
    assert _bytes(held) == before


def _study(path: Path, body: str) -> Path:
    path.write_text("name: s\nmethod: random\nsamples: 2\nseed: 1\n" + body)
    return path


@pytest.mark.parametrize("what", ["vehicle", "vehicle-base", "variant", "manoeuvre"])
def test_an_out_holding_a_file_a_study_reads_is_refused(cli, held, tmp_path, what):
    """``study`` and ``sweep --robust`` refuse an --out holding any file the study reads:
    its vehicle file and that file's bases, a variant, a check's manoeuvre."""
    v = _variant(tmp_path / "variant.yaml", held / "base.yaml")
    spread = "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
    body = {"vehicle": f"vehicle: {held / 'base.yaml'}\n{spread}",
            "vehicle-base": f"vehicle: {v}\n{spread}",
            "variant": f"vehicle: {CLEVER}\nvariants: [{v}]\n",
            "manoeuvre": f"vehicle: {CLEVER}\n{spread}checks:\n"
                         f"  - {{manoeuvre: {held / 'step.yaml'}, speed: 30 km/h}}\n"}[what]
    study = _study(tmp_path / "study.yaml", body)
    before = _bytes(held)
    line = _error_line(cli("study", study, "--no-plots", "--no-cache", "--out", held))
    assert f"--out {held}" in line and str(held) in line.split("holds ", 1)[1]
    assert "which this run reads" in line and "STUDY.yaml's " in line
    config = v if what == "vehicle-base" else held / "base.yaml" if what == "vehicle" else CLEVER
    line = _error_line(cli("sweep", config, "--robust", study, "--no-plots", "--out", held))
    assert f"--out {held}" in line and "which this run reads" in line
    assert _bytes(held) == before


def test_the_api_refuses_an_out_holding_a_base(held, tmp_path):
    """The same rule through the API (write_sweep), and a Config knows its files."""
    from tiltgain.io.inputs.vehicle_file import load_config
    from tiltgain.workflows.sweep import write_sweep

    v = _variant(tmp_path / "variant.yaml", held / "base.yaml")
    assert load_config(v).files() == (("CONFIG", str(v)),
                                       ("CONFIG's base", str(held / "base.yaml")))
    with pytest.raises(OutputError, match=r"holds CONFIG's base .*base\.yaml, which this run "
                                          "reads"):
        write_sweep(v, held, plots=False)
    assert (held / "base.yaml").read_bytes() == CLEVER.read_bytes()


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def test_a_tables_summary_never_goes_into_what_the_run_reads(cli, tmp_path, monkeypatch):
    """``tables --summary`` appends only to a new or empty file, an earlier summary or the
    GitHub job summary: a vehicle file, a file of its extends: chain, a committed table (or
    any file in its folder) and a file of the user's are refused, exit 2, their bytes kept."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    shutil.copy(CLEVER, tmp_path / "base.yaml")
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.yaml").write_text("extends: ../base.yaml\nname: A\nsweep:\n  speeds: "
                                           "30,60 km/h\n", encoding="utf-8")
    args = ("tables", "--vehicles", "a/*.yaml")
    assert cli(*args, "--update", "-q").exit_code == 0
    notes = tmp_path / "notes.md"
    notes.write_text("my notes\n", encoding="utf-8")
    for target, problem in (("a/x.yaml", "reads or checks"), ("base.yaml", "reads or checks"),
                            ("tables/x/schedule.csv", "reads or checks"),
                            ("tables/x/summary.md", "reads or checks"),
                            ("notes.md", "not a report")):
        before = _tree(tmp_path)
        line = _error_line(cli(*args, "--summary", target))
        assert line.startswith(f"tiltgain: error: --summary {target}: ") and problem in line
        assert _tree(tmp_path) == before
    empty, summary = tmp_path / "empty.md", tmp_path / "summary.md"
    empty.touch()
    for target in (summary, summary, empty, Path(os.devnull)):   # twice: runs append
        result = cli(*args, "--summary", target, "-q")
        assert result.exit_code == 0, result.output
    assert summary.read_text(encoding="utf-8").count("### tiltgain tables\n") == 2
    assert empty.read_text(encoding="utf-8").startswith("### tiltgain tables\n")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(notes))     # the job summary: appended to
    result = cli(*args, "--summary", notes, "-q")
    assert result.exit_code == 0, result.output
    assert notes.read_text(encoding="utf-8").startswith("my notes\n### tiltgain tables\n")
