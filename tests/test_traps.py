"""The small traps of issue 19 item 6, each as a user meets it."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
EQ57 = ROOT / "tests" / "golden" / "clever-eq57.yaml"
"""The bundled file on eq 57 (sweep --robust needs the first-order servo)."""


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_the_readmes_study_example_with_checks_loads(tmp_path):
    from tiltgain.io.inputs.study_file import load_study

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("#### Study files"):]
    block = re.search(r"```yaml\n(.*?)```", section, flags=re.S).group(1)
    assert "checks:" in block
    text = "\n".join(line for line in block.splitlines() if line.strip() != "...")
    studies = tmp_path / "configs" / "studies"      # the example's relative paths hold there
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    path = studies / "example.yaml"
    path.write_text(text.replace("samples: 10000", "samples: 4"), encoding="utf-8")
    spec = load_study(path)
    assert [c.label for c in spec.checks] == ["step_ayd_30kmh", "severe_step_30kmh_k0p4"]
    assert spec.checks[0].gain is None and spec.checks[1].gain == 0.4


def test_checking_a_robust_table_without_robust_says_so(tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text(f"name: t\nvehicle: {EQ57}\nmethod: lhs\nsamples: 4\nseed: 2\n"
                     "parameters:\n  lateral.m: {uniform: [380 kg, 430 kg]}\n",
                     encoding="utf-8")
    out = tmp_path / "robust"
    assert run("sweep", EQ57, "--robust", study, "--out", out, "--no-plots", "-q",
               "--speeds", "30,60").exit_code == 0
    result = run("check", EQ57, "--against", out, "--speeds", "30,60")
    assert result.exit_code == 1
    assert "is a robust schedule" in result.output and "--robust" in result.output
    result = run("check", EQ57, "--against", out, "--speeds", "30,60", "--robust", study)
    assert result.exit_code == 0, result.output
    assert "robust schedule" not in result.output


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_works_before_and_after_the_command_name(tmp_path, where):
    missing = tmp_path / "nowhere.yaml"
    args = ["--debug", "validate", missing] if where == "before" else \
        ["validate", missing, "--debug"]
    result = run(*args)
    assert result.exit_code == 2
    assert "Traceback (most recent call last)" in result.output
    plain = run("validate", missing)
    assert plain.exit_code == 2 and "Traceback" not in plain.output


def test_check_update_honours_report(tmp_path):
    out = tmp_path / "tables"
    report = tmp_path / "sub" / "report.md"
    result = run("check", CLEVER, "--against", out, "--update", "--report", report,
                 "--speeds", "30,60")
    assert result.exit_code == 0, result.output
    text = report.read_text(encoding="utf-8")
    for name in ("schedule.csv", "schedule.meta.json", "schedule.h", "schedule.json"):
        assert str(out / name) in text
        assert (out / name).is_file()


def _git_ignored(paths: list[str]) -> set[str]:
    git = shutil.which("git")
    if git is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout (or git is not installed): .gitignore cannot be "
                    "asked")
    proc = subprocess.run([git, "check-ignore", "--no-index", *paths], cwd=ROOT,
                          capture_output=True, text=True)
    return set(proc.stdout.split())


def test_the_readmes_and_the_defaults_output_folders_are_git_ignored():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    folders = set(re.findall(r"--out ([A-Za-z0-9_.-]+)", readme)) - {"DIR"}
    for command in app.registered_commands:
        for param in command.callback.__defaults__ or ():
            if isinstance(param, Path) and param.name.startswith("tiltgain-"):
                folders.add(param.name)
    assert {"cmp", "sens", "study", "tiltgain-out"} <= folders
    probes = [f"{name}/schedule.csv" for name in sorted(folders)]
    assert set(probes) <= _git_ignored(probes), sorted(set(probes) - _git_ignored(probes))
    kept = ["tables/clever/schedule.csv", "configs/studies/clever-spread.yaml"]
    assert not _git_ignored(kept)
