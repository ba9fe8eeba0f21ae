"""Standard output that a reader closes early (``| head``) or that cannot be written.

The rule (README "Exit codes"): a reader that stops reading drops the rest of the output,
and the run finishes with its own exit code (0, or 1 for a check that fails); a standard
output that cannot be written (``> /dev/full``) is exit 2 with one line naming it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
TABLES = ROOT / "tables" / "clever"


def _run_closed(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run ``python -m tiltgain ARGS`` with a standard output whose reader has gone."""
    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run([sys.executable, "-m", "tiltgain", *args], stdout=write,
                              stderr=subprocess.PIPE, text=True, cwd=cwd, timeout=300)
    finally:
        os.close(write)


def _errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("tiltgain:")]


@pytest.mark.parametrize("args", [
    ["validate", str(CLEVER)],
    ["show", str(CLEVER)],
    ["check", str(CLEVER), "--against", str(TABLES)],
])
def test_a_reader_that_has_gone_leaves_the_run_its_own_exit_code(tmp_path, args):
    proc = _run_closed(args, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert _errors(proc.stderr) == [] and "Traceback" not in proc.stderr


def test_a_failing_check_with_its_reader_gone_still_fails(tmp_path):
    against = tmp_path / "committed"
    shutil.copytree(TABLES, against)
    csv = against / "schedule.csv"
    lines = csv.read_text(encoding="utf-8").splitlines(keepends=True)
    cells = lines[3].split(",")
    cells[2] = f"{float(cells[2]) + 0.01:.4f}"          # drift one gain
    lines[3] = ",".join(cells)
    csv.write_text("".join(lines), encoding="utf-8")
    proc = _run_closed(["check", str(CLEVER), "--against", str(against)], tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_sweep_with_its_reader_gone_publishes_its_folder(tmp_path):
    out = tmp_path / "out"
    proc = _run_closed(["sweep", str(CLEVER), "--speeds", "30,60", "--no-plots", "--out",
                        str(out)], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (out / "schedule.csv").is_file()


def test_head_reads_the_first_line_and_the_run_exits_0(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "tiltgain", "validate", str(CLEVER)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    assert proc.stdout is not None and proc.stderr is not None
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert first.startswith(str(CLEVER).encode()) and _errors(err) == []


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_full_standard_output_is_bad_input_in_one_line(tmp_path):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "tiltgain", "validate", str(CLEVER)],
                              stdout=full, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                              timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert _errors(proc.stderr) == [
        "tiltgain: error: standard output: cannot be written: No space left on device"]


@pytest.mark.parametrize("encoding", ["cp1252", "latin-1"])
@pytest.mark.parametrize("args", [["validate", str(CLEVER)], ["show", str(CLEVER)],
                                  ["sweep", "--help"]])
def test_a_console_that_cannot_hold_a_symbol_gets_its_escape(tmp_path, encoding, args):
    """δ, θ and √ on a cp1252 or latin-1 stream are written as Python escapes; the run is not
    an internal error (exit 3) after its work is done."""
    proc = subprocess.run([sys.executable, "-m", "tiltgain", *args], capture_output=True,
                          cwd=tmp_path, timeout=120,
                          env={**os.environ, "PYTHONIOENCODING": encoding})
    assert proc.returncode == 0, proc.stderr.decode(encoding)
    out = proc.stdout.decode(encoding)
    assert "\\u03b4" in out or "\\u03b8" in out or "\\u221a" in out


def test_a_sweep_on_a_cp1252_console_exits_0_with_its_folder(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "sweep", str(CLEVER), "--speeds",
                           "10,30", "--no-plots", "--out", str(out)], capture_output=True,
                          cwd=tmp_path, timeout=300,
                          env={**os.environ, "PYTHONIOENCODING": "cp1252"})
    assert proc.returncode == 0, proc.stderr.decode("cp1252")
    assert (out / "schedule.csv").is_file() and "Traceback" not in proc.stderr.decode("cp1252")
