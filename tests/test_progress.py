"""Progress of long commands on a terminal (issue 19 item 4), and the bounded Bode plots.

Each command runs as a user runs it, its standard error a pseudo-terminal: progress lines
(``[step/total] what``) appear there, and never under ``CI`` or ``-q``, nor when standard
error is not a terminal. One helper shows them all (``tiltgain.cli.progress``).
"""

from __future__ import annotations

import os
import pty
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app
from tiltgain.workflows.sweep import DEFAULT_BODE_PLOTS, bode_rows

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
EQ57 = ROOT / "tests" / "golden" / "clever-eq57.yaml"
"""The bundled file on eq 57 (sweep --robust needs the first-order servo)."""
TILTGAIN = [sys.executable, "-m", "tiltgain"]


def _on_terminal(args, env_extra=None):
    """Run tiltgain with stderr on a pseudo-terminal; (exit code, what the terminal got)."""
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env.update(env_extra or {})
    leader, follower = pty.openpty()
    proc = subprocess.Popen([*TILTGAIN, *map(str, args)], stdout=subprocess.DEVNULL,
                            stderr=follower, stdin=subprocess.DEVNULL, env=env)
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    os.close(leader)
    return proc.wait(timeout=300), b"".join(chunks).decode("utf-8", "replace")


COMMANDS = {
    "sweep": ["sweep", CLEVER, "--speeds", "10:120:10", "--no-plots"],
    "sensitivity": ["sensitivity", CLEVER, "--speeds", "30,60", "--no-plots"],
    "simulate": ["simulate", CLEVER, ROOT / "configs" / "manoeuvres" / "step-ayd.yaml",
                 "--speed", "30", "--gain", "0", "--gain", "0.4", "--no-plots"],
    "compare": ["compare", CLEVER, ROOT / "configs" / "variants" / "heavier-driver.yaml",
                "--no-plots", "--speeds", "30,60"],
}
EXPECTED = {"sweep": "[1/1] designing the schedule at 12 speeds",
            "sensitivity": "[1/1] elasticities of",
            "simulate": "[2/2] simulating",
            "compare": "sweeping heavier-driver"}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_long_command_shows_progress_on_a_terminal_only(tmp_path, name):
    args = [*COMMANDS[name], "--out", tmp_path / "out"]
    code, seen = _on_terminal(args)
    assert code == 0, seen
    assert EXPECTED[name] in seen, seen
    code, seen = _on_terminal(args, {"CI": "true"})
    assert code == 0 and "[1/" not in seen, seen
    code, seen = _on_terminal([*args, "-q"])
    assert code == 0 and "[1/" not in seen, seen


def test_no_progress_when_stderr_is_not_a_terminal(tmp_path):
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--out", str(tmp_path / "o"),
                                      "--no-plots", "--speeds", "30,60"])
    assert result.exit_code == 0 and "[1/" not in result.output


def test_robust_sweep_reports_each_speed(tmp_path):
    from tiltgain.workflows.sweep import write_sweep

    study = tmp_path / "study.yaml"
    study.write_text(f"name: t\nvehicle: {EQ57}\nmethod: lhs\nsamples: 8\nseed: 2\n"
                     "parameters:\n  lateral.m: {uniform: [380 kg, 430 kg]}\n",
                     encoding="utf-8")
    seen = []
    write_sweep(EQ57, tmp_path / "out", plots=False, robust_study=study,
                progress=lambda i, n, what: seen.append((i, n, what)))
    speeds = [what for _, _, what in seen if what.startswith("robust schedule")]
    assert len(speeds) == 12 and speeds[0].startswith("robust schedule: 10 km/h, ")
    assert [i for i, _, w in seen if w.startswith("robust")] == list(range(1, 13))


def test_bode_rows_are_spread_over_the_table_with_both_ends():
    assert bode_rows(111, 13) == [0, 9, 18, 28, 37, 46, 55, 64, 73, 82, 92, 101, 110]
    assert bode_rows(12, 13) == list(range(12)) and bode_rows(5, None) == list(range(5))
    assert bode_rows(5, 0) == [] and bode_rows(5, 1) == [0] and bode_rows(5, 2) == [0, 4]
    for n in range(1, 60):
        for most in range(1, 20):
            rows = bode_rows(n, most)
            assert len(rows) == min(n, most) and rows == sorted(set(rows))
            assert rows[0] == 0 and (most == 1 or rows[-1] == n - 1)


@pytest.mark.slow
def test_sweep_draws_a_bounded_number_of_bode_plots_and_says_so(tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--out", str(out), "--speeds",
                                      "10:120:5"])
    assert result.exit_code == 0, result.output
    plots = sorted(p.name for p in out.glob("bode_*kmh.png"))
    assert len(plots) == DEFAULT_BODE_PLOTS
    assert plots[0] == "bode_010kmh.png" and plots[-1] == "bode_120kmh.png"
    assert f"Bode plots for {DEFAULT_BODE_PLOTS} of 23 speeds" in result.output
    assert "--bode all" in result.output
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--out", str(out), "--speeds",
                                      "10:120:5", "--bode", "all"])
    assert result.exit_code == 0, result.output
    assert len(list(out.glob("bode_*kmh.png"))) == 23 and "Bode plots for" not in result.output
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--out", str(out), "--bode", "x"])
    assert result.exit_code == 2 and "--bode" in result.output


def test_bode_0_draws_none_and_says_nothing_of_bode_plots(tmp_path):
    """--bode 0 asks for no Bode plot: none is drawn and no 'Bode plots for 0 of N' line;
    --bode 1 still says which speed it drew. A digit of another script is not a count."""
    runner = CliRunner()
    for count, said in (("0", False), ("1", True)):
        out = tmp_path / count
        result = runner.invoke(app, ["sweep", str(CLEVER), "--out", str(out), "--speeds",
                                     "30,60", "--bode", count])
        assert result.exit_code == 0, result.output
        assert len(list(out.glob("bode_*kmh.png"))) == int(count)
        assert ("Bode plots for" in result.output) == said, result.output
        assert "none km/h" not in result.output
    result = runner.invoke(app, ["sweep", str(CLEVER), "--out", str(tmp_path / "x"),
                                 "--bode", "١"])
    assert result.exit_code == 2 and "--bode" in result.output
