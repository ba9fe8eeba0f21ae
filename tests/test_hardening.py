"""Hostile inputs to the newest commands (report, linearise, tables, --format mat): every
case refused with one line (exit 2) or done with finite, inert output; never a traceback."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


def cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def _one_line_refusal(result, *words):
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert result.output.count("\n") == 1, result.output
    for w in words:
        assert w in result.output, result.output


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("hardening") / "sweep"
    result = cli("sweep", CLEVER, "--speeds", "20,40", "--out", out, "--no-plots")
    assert result.exit_code == 0, result.output
    return out


def _edited(swept: Path, tmp_path: Path, edit) -> Path:
    folder = tmp_path / "edited"
    shutil.copytree(swept, folder)
    doc = json.loads((folder / "schedule.json").read_text(encoding="utf-8"))
    edit(doc)
    (folder / "schedule.json").write_text(json.dumps(doc), encoding="utf-8")
    return folder


@pytest.mark.parametrize("edit", [
    lambda d: d["rows"].__setitem__(0, {}),                        # a row without fields
    lambda d: d["rows"].__setitem__(0, 1.5),                       # a row that is a number
    lambda d: d["parameters"].__setitem__("lateral", []),          # a section that is a list
    lambda d: d["parameters"]["lateral"]["m"].__setitem__("unit", 7),   # a unit not text
    lambda d: d["assumptions"].__setitem__("sweep.k_max", 1.0),    # a reason not text
    lambda d: d.__setitem__("chain", [[]]),
    lambda d: d["between_breakpoints"]["failing_stretches"][0].pop("from_kmh"),
], ids=["row-empty", "row-number", "section-list", "unit-int", "reason-float", "chain",
        "stretch-key"])
def test_report_of_a_hand_edited_schedule_json_is_refused_in_one_line(swept, tmp_path, edit):
    folder = _edited(swept, tmp_path, edit)
    result = cli("report", folder)
    _one_line_refusal(result, "schedule.json", "is not as tiltgain writes it")
    assert not (folder / "report.html").exists() and not (folder / "report.md").exists()


def test_report_markdown_cannot_open_html(swept, tmp_path):
    """A vehicle name with a tag or comment: the HTML escapes it, and report.md (for a pull
    request or $GITHUB_STEP_SUMMARY) shows it as text instead of hiding the rest."""
    name = "<!-- x --><img src=x onerror=alert(1)></script><script>alert(2)</script>"
    folder = _edited(swept, tmp_path, lambda d: d.__setitem__("vehicle", name))
    result = cli("report", folder)
    assert result.exit_code == 0, result.output
    md = (folder / "report.md").read_text(encoding="utf-8")
    page = (folder / "report.html").read_text(encoding="utf-8")
    for text in (md, page):
        assert "<!--" not in text and "<img" not in text and "<script>alert" not in text


def _mat_cases(data: bytes) -> list[bytes]:
    """Truncations and byte changes of a MAT-file, among them the one-byte edit (a
    dimension 9 -> 8 at byte 2237 of the two-speed schedule.mat) that crashed scipy's reader
    with a segmentation fault."""
    import random

    rng = random.Random(3)
    cases = [data[:k] for k in range(0, len(data), 61)]
    for _ in range(400):
        b = bytearray(data)
        i = rng.randrange(128, len(b))
        b[i] = rng.choice([0, 255, b[i] ^ 1, b[i] ^ 0x80, (b[i] - 1) % 256])
        cases.append(bytes(b))
    return cases


@pytest.mark.slow
def test_read_back_of_a_damaged_mat_file_is_refused_not_a_crash(tmp_path):
    """Run in a child process: a segmentation fault must fail the test, not end pytest."""
    import subprocess
    import sys

    out = tmp_path / "mat"
    result = cli("sweep", CLEVER, "--speeds", "20:60:20", "--out", out, "--no-plots",
                 "--format", "mat")
    assert result.exit_code == 0, result.output
    script = f"""
import sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from pathlib import Path
from test_hardening import _mat_cases
from tiltgain.errors import ConfigError
from tiltgain.io.formats.calibration_values import extract_mat
data = Path({str(out / "schedule.mat")!r}).read_bytes()
extract_mat(data, "schedule.mat")
refused = 0
for case in _mat_cases(data):
    try:
        extract_mat(case, "schedule.mat")
    except ConfigError as exc:
        assert "\\n" not in str(exc), str(exc)
        refused += 1
print(refused)
"""
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, (run.returncode, run.stderr[-2000:])
    assert int(run.stdout) > 0


def test_tables_refuses_an_empty_glob_and_a_summary_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tables").mkdir()
    _one_line_refusal(cli("tables", "--vehicles", ""), "--vehicles", "not a glob pattern")
    (tmp_path / "v.yaml").write_text(f"extends: {CLEVER}\n", encoding="utf-8")
    (tmp_path / "tables" / "v").mkdir()
    _one_line_refusal(cli("tables", "--summary", tmp_path), "--summary", "is a folder")


def test_an_interrupt_while_the_command_line_is_imported_is_one_line(monkeypatch, capsys):
    """Ctrl-C during the import of typer and the commands (the first few tenths of a second
    of every command): exit 130 with one line, not a KeyboardInterrupt traceback."""
    import builtins
    import importlib

    import tiltgain.cli as cli_package

    real_import = builtins.__import__

    def interrupted(name, globals=None, locals=None, fromlist=(), level=0):
        if level == 1 and name == "app" and fromlist and "run" in fromlist:
            raise KeyboardInterrupt
        return real_import(name, globals, locals, fromlist, level)

    monkeypatch.setattr(builtins, "__import__", interrupted)
    try:
        with pytest.raises(SystemExit) as stop:
            importlib.reload(cli_package)
    finally:
        monkeypatch.undo()
        importlib.reload(cli_package)
    assert stop.value.code == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted" in err
    assert type(cli_package.app).__name__ == "Typer"


@pytest.mark.parametrize("speeds", ["30,30.00001", "100,100.0001", "33.33331,33.33332",
                                    "99.999,99.9991"])   # the last: alike in m/s
def test_speeds_the_tables_would_write_alike_are_refused(tmp_path, speeds):
    """Breakpoints 6 significant digits cannot tell apart would be one speed twice in every
    table (and a zero spacing in the C header): exit 2, naming the key."""
    result = cli("sweep", CLEVER, "--speeds", speeds, "--out", tmp_path / "o", "--no-plots")
    _one_line_refusal(result, "sweep.speeds", "6 significant digits")
    assert not (tmp_path / "o").exists()


def test_refine_adds_no_breakpoint_the_tables_write_as_a_given_one(tmp_path):
    """--refine puts a breakpoint at V* (27.9148 km/h as written) unless a given speed is
    written the same: the table's speeds stay distinct as written, the C header builds."""
    out = tmp_path / "o"
    result = cli("sweep", CLEVER, "--refine", "--speeds", "27.91479,60,120", "--out", out,
                 "--no-plots", "--format", "csv,h", "-q")
    assert result.exit_code in (0, 1), result.output
    speeds = [line.split(",")[0] for line in
              (out / "schedule.csv").read_text(encoding="utf-8").splitlines()[1:]]
    assert speeds[0] == "27.9148" and len(set(speeds)) == len(speeds), speeds


@pytest.mark.parametrize("command", ["bode", "linearise"])
def test_a_gain_that_makes_the_coupled_steering_loop_unstable_is_a_model_failure(tmp_path,
                                                                                 command):
    """Kδθ = 100 is in the option's range, but the steering loop through the coupled servo has
    a pole at +9.4 ± 52.6j 1/s there (the check the sweep makes): exit 3, one line naming
    the loop; no response of an unstable loop is written."""
    result = cli(command, CLEVER, "--speed", "30", "--gain", "100", "--no-plots", "--out",
                 tmp_path / "o")
    assert result.exit_code == 3, result.output
    assert result.output.count("\n") == 1 and "steering loop" in result.output
    assert not (tmp_path / "o").exists()


def test_a_held_row_that_meets_the_ratio_bound_says_so(tmp_path):
    """below-demand on eq 57: the rows above the upper boundary are held at K* where their
    steady state, not the ratio bound, rules them out; the note says that (not a negative
    excess)."""
    result = cli("sweep", ROOT / "configs" / "clever-paper.yaml", "--criterion",
                 "below-demand", "--speeds", "30,60", "--no-plots", "--out", tmp_path / "o")
    assert result.exit_code == 0, result.output
    held = [line for line in result.output.splitlines() if "60 km/h: held" in line]
    assert held and "dB to spare" in held[0] and "exceeded at 60 km/h by -" not in held[0]


def test_bode_is_quiet_with_q(tmp_path):
    result = cli("bode", CLEVER, "--speed", "30", "--no-plots", "-q", "--out", tmp_path / "b")
    assert result.exit_code == 0 and result.output == "", result.output
    assert (tmp_path / "b" / "bode.csv").is_file()
