"""The command line, through typer's CliRunner and (for process-level behaviour) subprocesses."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys

import pytest


def test_help_lists_the_commands(cli):
    result = cli("--help")
    assert result.exit_code == 0
    for command in ("sweep", "validate", "bode", "simulate", "compare-models"):
        assert command in result.output
    sweep_help = cli("sweep", "--help").output
    for option in ("--out", "--format", "--no-plots", "--strict", "--steer-demand",
                   "--criterion", "--band", "--speeds", "--tol-db", "--set", "[Hz]", "[km/h]"):
        assert option in sweep_help, option


def test_help_does_not_import_heavy_packages():
    code = ("import sys, tiltgain.cli; heavy = [m for m in ('numpy', 'scipy', 'control', "
            "'matplotlib', 'yaml') if m in sys.modules]; print(','.join(heavy))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert proc.stdout.strip() == ""


@pytest.mark.slow  # draws 13 plots: about 2.5 s
def test_sweep_writes_every_output(clever_path, cli, tmp_path):
    out = tmp_path / "run"
    result = cli("sweep", clever_path, "--out", out)
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in out.glob("[!.]*"))
    assert names[:3] == ["bode_010kmh.png", "bode_020kmh.png", "bode_030kmh.png"]
    assert {"schedule.csv", "schedule.h", "schedule.json", "schedule.png"} <= set(names)
    assert len([n for n in names if n.startswith("bode_")]) == 12
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "K_dtheta" in result.output and "wrote" in result.output
    assert "10 km/h: no steering gain" in result.output          # the infeasible rows, in words


def test_sweep_format_and_no_plots_and_options(clever_path, cli, tmp_path):
    out = tmp_path / "tables"
    result = cli("sweep", clever_path, "--out", out, "--format", "csv", "--no-plots",
                 "--speeds", "30,60", "--band", "0.01", "1.5", "--tol-db", "0.1",
                 "--criterion", "below-demand", "--set", "lateral.sigma_r=0.35")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.glob("[!.]*")) == ["schedule.csv", "schedule.meta.json"]
    meta = json.loads((out / "schedule.meta.json").read_text())
    assert "criterion below-demand, tol 0.1 dB, band 0.01-1.5 Hz" in meta["summary"]
    assert meta["overrides"]["lateral.sigma_r"] == "0.35"
    rows = list(csv.DictReader(io.StringIO((out / "schedule.csv").read_text())))
    assert [r["speed_kmh"] for r in rows] == ["30.0", "60.0"]


def test_reruns_are_byte_identical(clever_path, cli, tmp_path):
    for name in ("a", "b"):
        assert cli("sweep", clever_path, "--out", tmp_path / name, "--no-plots", "-q"
                   ).exit_code == 0
    for table in ("schedule.csv", "schedule.h", "schedule.json"):
        assert (tmp_path / "a" / table).read_bytes() == (tmp_path / "b" / table).read_bytes()


def test_strict_exits_1_when_a_row_is_not_ok(clever_path, cli, tmp_path):
    result = cli("sweep", clever_path, "--out", tmp_path / "s", "--no-plots", "--strict",
                    "--steer-demand", "kinematic", "--actuator", "first-order")
    assert result.exit_code == 1
    assert "turns against the demand" in result.output
    assert (tmp_path / "s" / "schedule.csv").exists()      # the (held) table is still written
    fine = cli("sweep", clever_path, "--out", tmp_path / "t", "--no-plots", "--strict",
                  "--speeds", "30:120:10")
    assert fine.exit_code == 0, fine.output


@pytest.mark.parametrize("args, words", [
    (["--format", "xlsx"], "unknown format 'xlsx'"),
    (["--speeds", "10:5:1"], "start <= stop"),
    (["--band", "2", "1"], "0 < fmin < fmax"),
    (["--steer-demand", "magic"], "must be one of"),
    (["--set", "lateral.nope=1"], "no such parameter"),
    (["--set", "novalue"], "expected section.key=value"),
    (["--tol-db", "-1"], "must be in [0, 20] dB"),
])
def test_bad_options_exit_2_without_output(clever_path, cli, tmp_path, args, words):
    out = tmp_path / "never"
    result = cli("sweep", clever_path, "--out", out, *args)
    assert result.exit_code == 2, result.output
    assert words in result.output
    assert "Traceback" not in result.output
    assert not out.exists()


def test_bad_file_exits_2(clever_path, cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(clever_path.read_text().replace("  T: 0.84 m", "  T: -0.84 m"))
    result = cli("sweep", bad, "--out", tmp_path / "o")
    assert result.exit_code == 2
    assert f"{bad}:" in result.output and "cabin.T: must be in [0.1, 5] m" in result.output
    assert not (tmp_path / "o").exists()


def test_validate_reports_assumptions(clever_path, cli):
    result = cli("validate", clever_path)
    assert result.exit_code == 0, result.output
    assert ": ok (" in result.output
    assert "assumed lateral.sigma_f" in result.output
    assert "412 kg" in result.output


@pytest.mark.slow
def test_bode_writes_csv_and_png(clever_path, cli, tmp_path):
    out = tmp_path / "bode"
    result = cli("bode", clever_path, "--speed", 30, "--gain", 0, "--gain", 0.2, "--gain", 0.4,
                 "--out", out)
    assert result.exit_code == 0, result.output
    assert (out / "bode.png").read_bytes()[:4] == b"\x89PNG"
    lines = (out / "bode.csv").read_text().splitlines()
    assert lines[0] == "freq_hz,gain,ay_mag_db,ay_phase_deg,dfz_mag_db,dfz_phase_deg"
    meta = json.loads((out / "bode.meta.json").read_text())
    assert meta["table"] == "bode.csv" and meta["columns"]["ay_mag_db"] == "dB"
    assert meta["speed_kmh"] == 30.0 and meta["gains"] == [0.0, 0.2, 0.4]
    rows = list(csv.DictReader(io.StringIO("\n".join(lines))))
    assert sorted({float(r["gain"]) for r in rows}) == [0.0, 0.2, 0.4]
    freqs = sorted({float(r["freq_hz"]) for r in rows})
    assert freqs[0] == pytest.approx(0.01) and freqs[-1] == pytest.approx(10.0)


def test_bode_defaults_to_dtc_and_the_optimal_gain(clever_path, cli, tmp_path):
    result = cli("bode", clever_path, "--speed", 30, "--out", tmp_path / "b", "--no-plots")
    assert result.exit_code == 0, result.output
    assert "gains 0, 0.4295" in result.output   # the coupled servo's gain at 30 km/h


def test_bode_records_only_the_overrides_that_were_given(clever_path, cli, tmp_path):
    """The speed is recorded as the speed (``speed_kmh``), not as a ``sweep.speeds``
    override the user never gave."""
    result = cli("bode", clever_path, "--speed", 30, "--out", tmp_path / "b", "--no-plots")
    assert result.exit_code == 0, result.output
    meta = json.loads((tmp_path / "b" / "bode.meta.json").read_text())
    assert meta["overrides"] == {} and meta["speed_kmh"] == 30.0
    assert "overrides" not in meta["summary"]
    result = cli("bode", clever_path, "--speed", 30, "--gain", 0.2, "--tol-db", 0.5,
                 "--out", tmp_path / "c", "--no-plots")
    assert result.exit_code == 0, result.output
    meta = json.loads((tmp_path / "c" / "bode.meta.json").read_text())
    assert list(meta["overrides"]) == ["sweep.tol"]


def test_bode_rejects_negative_gain_and_speed(clever_path, cli, tmp_path):
    assert cli("bode", clever_path, "--speed", -3, "--out", tmp_path / "b").exit_code == 2
    assert cli("bode", clever_path, "--speed", 30, "--gain", -1, "--out", tmp_path / "b"
               ).exit_code == 2
    assert not (tmp_path / "b").exists()


# tiltgain/cli/tables.py is another branch's at the time of writing: its path options take
# cli.options.PATH when that branch merges (then drop it from this set).
_PATHS_ELSEWHERE: set[str] = set()


def test_an_empty_path_is_refused_naming_the_option(clever_path, cli, tmp_path):
    """'' is the current folder to the system: every path option and argument of every
    command refuses it (exit 2, one line naming it) before anything is read or written."""
    import typer.main
    from typer.models import TyperPath

    from tiltgain.cli import app

    group = typer.main.get_command(app)
    seen = 0
    for name, command in group.commands.items():  # type: ignore[attr-defined]
        if name in _PATHS_ELSEWHERE:
            continue
        for param in command.params:
            if isinstance(param.type, TyperPath):
                seen += 1
                ctx = command.make_context(name, ["--help"], resilient_parsing=True)
                with pytest.raises(Exception) as info:
                    param.type.convert("", param, ctx)
                assert "is empty" in str(info.value), (name, param.name)
                assert param.type.convert("x.yaml", param, ctx) is not None
    assert seen >= 16
    sweep = cli("sweep", clever_path, "--speeds", "30", "--no-plots", "--out", tmp_path / "s")
    assert sweep.exit_code == 0, sweep.output
    for args, option in ((["report", tmp_path / "s", "--markdown", ""], "--markdown"),
                         (["report", tmp_path / "s", "--html", ""], "--html"),
                         (["sweep", clever_path, "--out", ""], "--out"),
                         (["check", clever_path, "--against", tmp_path / "s", "--report", ""],
                          "--report")):
        result = cli(*args)
        assert result.exit_code == 2, (args, result.output)
        line = result.output.strip()
        assert len(line.splitlines()) == 1 and option in line and "empty" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]
    assert not (tmp_path / "s" / "report.md").exists()
