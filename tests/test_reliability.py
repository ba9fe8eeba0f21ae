"""Reliability (issue 7): bad input is a clean error, output folders are whole, runs are bounded.

Each test names the hostile input it tries; "clean" means exit 2 (or 3 for a model failure)
with one line naming the file, key or option, or exit 0 with finite outputs.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.errors import ConfigError, ModelError, OutputError, SolverError
from tiltgain.io.formats.text import number
from tiltgain.io.inputs.manoeuvre_file import load_manoeuvre
from tiltgain.io.inputs.schedule_file import (
    check_digest,
    meta_path,
    read_schedule_csv,
    table_digest,
)
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.io.inputs.yaml_reader import MAX_BYTES, read_yaml, shorten
from tiltgain.io.staging import MANIFEST, check_out, publish, staged_output
from tiltgain.io.staging.output_folder import read_manifest

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"

MANOEUVRES = ROOT / "configs" / "manoeuvres"



def one_line_error(result, code=2):
    """The one error line of a failed command (asserting the exit code and no traceback)."""
    assert result.exit_code == code, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("tiltgain:")]
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output
    return lines[0]


# --------------------------------------------------------------------------------------------
# Output folders: whole or absent.


def _fill(folder: Path, manifest: bool = True, **files: str) -> None:
    """A folder holding ``files``; with ``manifest``, recorded as tiltgain's output."""
    from tiltgain.io.staging.output_folder import write_manifest

    folder.mkdir()
    for name, text in files.items():
        (folder / name).write_text(text)
    if manifest:
        write_manifest(folder, files)


def test_publish_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "out"
    _fill(out, **{"schedule.csv": "old", "bode_030kmh.png": "old plot of another run"})
    with staged_output(out) as stage:
        (stage / "schedule.csv").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "schedule.csv"]
    assert (out / "schedule.csv").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert set(read_manifest(out)) == {"schedule.csv"}


@pytest.mark.parametrize("exchange", [True, False])
def test_a_failed_rename_rolls_back_to_the_old_folder(tmp_path, monkeypatch, exchange):
    out = tmp_path / "out"
    _fill(out, **{"schedule.csv": "old"})
    if not exchange:
        monkeypatch.setattr(publish, "exchange", lambda a, b: False)
    real_rename = os.rename

    def failing(src, dst):
        if ".partial-" in str(src) and Path(dst) == out:
            raise OSError(28, "No space left on device")
        return real_rename(src, dst)

    monkeypatch.setattr(publish.os, "rename", failing)
    if exchange:
        monkeypatch.setattr(publish, "exchange", lambda a, b: (_ for _ in ()).throw(
            OSError(28, "No space left on device")))
    with pytest.raises(OutputError, match="cannot be replaced"):
        with staged_output(out) as stage:
            (stage / "schedule.csv").write_text("new")
    assert (out / "schedule.csv").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_stale_staging_folders_are_removed_and_a_left_aside_folder_restored(tmp_path):
    dead = 2 ** 22 + 12345          # above any pid_max default: no such process
    out = tmp_path / "out"
    stale = tmp_path / f".out.partial-{dead}-abc123"
    stale.mkdir()
    (stale / ".tiltgain-staging").write_text(stale.name)          # the mark of a staging folder
    unmarked = tmp_path / f".out.partial-{dead}-abc456"           # not made by tiltgain: kept
    unmarked.mkdir()
    (unmarked / "mine.txt").write_text("a file of the user's")
    _fill(tmp_path / f".out.old-{dead}-def456", **{"schedule.csv": "old"})
    (tmp_path / ".other.partial-1-abc").mkdir()          # another folder's: kept
    with pytest.raises(RuntimeError):
        with staged_output(out):
            raise RuntimeError("the run failed")
    assert (out / "schedule.csv").read_text() == "old"          # killed between the two renames
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.partial-1-abc", unmarked.name,
                                                          "out"]


@pytest.mark.parametrize("setup, words", [
    (lambda p: p.write_text("x"), "exists and is not a folder"),
    (lambda p: p.symlink_to(p.parent / "nowhere"), "does not exist"),
    (lambda p: _fill(p, manifest=False, **{"notes.docx": "x"}), "no record that tiltgain"),
    (lambda p: _fill(p, manifest=False, **{"schedule.csv": "x"}), "no record that tiltgain"),
    (lambda p: (_fill(p, **{"schedule.csv": "x"}), (p / "schedule.txt").write_text("mine")),
     "which tiltgain did not write there"),
    (lambda p: (_fill(p, **{"schedule.csv": "x"}), (p / ".tiltgain-chunks").mkdir()),
     "holds a folder"),
])
def test_unusable_out_is_refused_before_anything_is_computed(cli, tmp_path, setup, words):
    out = tmp_path / "out"
    setup(out)
    with pytest.raises(OutputError, match=words):
        check_out(out)
    line = one_line_error(cli("sweep", CLEVER, "--out", out, "--no-plots"))
    assert f"--out {out}" in line and words in line


def test_out_may_not_be_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in (".", ".."):
        with pytest.raises(OutputError, match="current folder"):
            check_out(name)


def test_a_symlink_to_a_folder_is_followed(tmp_path):
    target = tmp_path / "real"
    _fill(target, **{"schedule.csv": "old"})
    link = tmp_path / "link"
    link.symlink_to(target)
    with staged_output(link) as stage:
        (stage / "schedule.csv").write_text("new")
    assert link.is_symlink() and (target / "schedule.csv").read_text() == "new"


_PAUSED_SWEEP = """
import os, sys, time
from tiltgain.io.staging import publish

where, seconds, exchange = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1"
if not exchange:
    publish.exchange = lambda a, b: False
if where == "before":                     # staging complete, nothing renamed yet
    real_publish = publish.publish

    def paused(stage, out_dir):
        time.sleep(seconds)
        real_publish(stage, out_dir)

    publish.publish = paused
else:                                     # "between": the old folder moved aside, new not in
    real_rename = os.rename

    def paused_rename(src, dst):
        real_rename(src, dst)
        if ".old-" in os.fspath(dst):
            time.sleep(seconds)

    publish.os.rename = paused_rename
from tiltgain.cli import run

sys.argv = ["tiltgain", *sys.argv[4:]]
run()
"""
"""A sweep whose publish step pauses, for the tests that kill it there: the hooks are
patched in from outside (staging has none of its own)."""


def _sweep_args(out: Path, speeds: str) -> list[str]:
    return ["sweep", str(CLEVER), "--speeds", speeds, "--no-plots", "--format", "csv",
            "--points-per-decade", "10", "--out", str(out)]


def _sweep_cmd(out: Path, speeds: str) -> list[str]:
    return [sys.executable, "-m", "tiltgain", *_sweep_args(out, speeds)]


def _speeds_in(out: Path) -> list[str]:
    lines = (out / "schedule.csv").read_text().splitlines()   # a header line, then rows
    return [f"{float(line.split(',')[0]):g}" for line in lines[1:]]


def _kill_at_publish(tmp_path: Path, where: str, sig: int, exchange: bool = True, pause=30):
    """Run a sweep that pauses inside its publish step and send it ``sig`` there."""
    out = tmp_path / "out"
    subprocess.run(_sweep_cmd(out, "30"), check=True, capture_output=True, timeout=120)
    cmd = [sys.executable, "-c", _PAUSED_SWEEP, where, str(pause), "1" if exchange else "0",
           *_sweep_args(out, "30,60")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    marker = ".out.old-" if where == "between" else ".out.partial-"
    while time.monotonic() < deadline:
        staged = [p for p in tmp_path.iterdir() if p.name.startswith(marker)]
        if staged and (where == "between" or (staged[0] / "schedule.csv").exists()):
            break
        time.sleep(0.05)
    else:  # pragma: no cover - the run never reached its publish step
        proc.kill()
        pytest.fail("the sweep never reached its publish step")
    time.sleep(0.3)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return out, proc.returncode, err


@pytest.mark.slow
def test_sigkill_at_the_publish_step_leaves_the_old_folder_whole(tmp_path):
    out, code, _ = _kill_at_publish(tmp_path, "before", signal.SIGKILL)
    assert code == -signal.SIGKILL
    assert _speeds_in(out) == ["30"]                      # the old folder, whole
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "schedule.csv",
                                                     "schedule.meta.json"]
    # the next run removes the killed run's staging folder and publishes its own
    subprocess.run(_sweep_cmd(out, "30,60"), check=True, capture_output=True, timeout=120)
    assert _speeds_in(out) == ["30", "60"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.slow
def test_sigkill_between_the_renames_of_the_fallback_is_recovered(tmp_path):
    out, code, _ = _kill_at_publish(tmp_path, "between", signal.SIGKILL, exchange=False)
    assert code == -signal.SIGKILL
    assert not out.exists()                               # absent, never mixed
    with pytest.raises(RuntimeError):                     # any later run puts it back
        with staged_output(out):
            raise RuntimeError
    assert _speeds_in(out) == ["30"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.slow
def test_sigint_during_the_publish_step_is_held_until_the_folder_is_in(tmp_path):
    out, code, err = _kill_at_publish(tmp_path, "before", signal.SIGINT, pause=2)
    assert code == 130
    assert "interrupted" in err and "Traceback" not in err
    assert _speeds_in(out) == ["30", "60"]               # the new folder, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.slow
def test_a_terminated_run_is_an_interrupt_that_leaves_the_old_folder_and_no_staging(tmp_path):
    """SIGTERM (kill, a CI runner's cancel) ends a run as Ctrl-C does: exit 130, one line, the
    previous folder whole and the staging folder removed (with plots: their children end)."""
    out = tmp_path / "out"
    subprocess.run(_sweep_cmd(out, "30"), check=True, capture_output=True, timeout=120)
    cmd = [sys.executable, "-m", "tiltgain", "sweep", str(CLEVER), "--speeds", "20,40,60",
           "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not any(
            p.name.startswith(".out.partial-") for p in tmp_path.iterdir()):
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:     # it finished first: the new folder, whole
        assert _speeds_in(out) == ["20", "40", "60"]
    else:
        assert proc.returncode == 130, err
        assert "interrupted" in err and "Traceback" not in err
        assert _speeds_in(out) in (["30"], ["20", "40", "60"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# --------------------------------------------------------------------------------------------
# YAML that cannot be turned against the machine.


@pytest.mark.parametrize("text, words", [
    ("a: " + "[" * 500 + "]" * 500 + "\n", "nested more than 20 levels"),
    ("a: &x [1, 2]\nb: [*x, *x, *x]\n", "aliases (*name) are not allowed"),
    ("a: 1\x07\n", "control character \\x07 (U+0007)"),
    ("a: 1" + "0" * 5000 + "\n", "cannot build"),
    ("a: [1, 2\n", "not valid YAML"),
])
def test_hostile_yaml_is_one_short_line(tmp_path, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        read_yaml(path)
    message = str(info.value)
    assert words in message and "\n" not in message and len(message) < 400


@pytest.mark.parametrize("content, words", [
    (b"\x00\x01\x02binary", "binary file"),
    ("name: CLÉVER\n".encode("latin-1"), "not UTF-8"),
    (b"a: " + b"x" * (MAX_BYTES + 10), "larger than"),
])
def test_binary_foreign_and_huge_files_are_refused(tmp_path, content, words):
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    with pytest.raises(ConfigError, match=words):
        read_yaml(path)


def test_a_pipe_or_a_device_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    for path in (fifo, Path("/dev/zero"), tmp_path):
        with pytest.raises(ConfigError, match="not a regular file|is a directory"):
            read_yaml(path)


@pytest.mark.slow
def test_a_huge_value_is_shortened_in_the_message(edited_file):
    path = edited_file(("  a: 1.56 m", "  a: " + "x" * 500_000))
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert "lateral.a" in str(info.value) and len(str(info.value)) < 400


def test_shorten_is_bounded_on_big_structures():
    big = [[list(range(1000))] * 1000] * 1000    # 1e9 elements by reference
    text = shorten(big)
    assert len(text) <= 60 and text.startswith("[[[0, 1, 2")
    assert shorten("a\nb\x1b") == "'a\\nb\\x1b'"


# --------------------------------------------------------------------------------------------
# Plausible ranges and bounded work.


@pytest.mark.parametrize("key, value, words", [
    ("lateral.C_alpha_f", "5e-324", "must be in [100, 1e6] N/rad"),
    ("model.g", "5e-324", "must be in [1, 100] m/s^2"),
    ("lateral.K_delta_r", "1.7e308", "must be in [-2, 2] rad/rad"),
    ("sweep.tol", "41785", "must be in [0, 20] dB"),
    ("nonlinear.sample_rate", "1e9", "must be in [10, 1e4] Hz"),
    ("nonlinear.max_step", "1e-9", "must be in [1e-4, 1] s"),
    ("sweep.band", "1e-300 1e300", "must lie in [0.0001, 1000] Hz"),
    ("sweep.speeds", "1:400:0.0001", "at most 1000"),
])
def test_values_outside_their_plausible_range_are_refused(key, value, words):
    with pytest.raises(ConfigError) as info:
        load_config(CLEVER, [Override(key, value, "--set")])
    assert str(info.value).startswith(f"--set: {key}: ") and words in str(info.value)


def test_every_parameter_has_a_finite_range_and_the_docs_state_it():
    import dataclasses

    from tiltgain.params import SECTIONS

    doc = (ROOT / "docs" / "vehicle-file.md").read_text(encoding="utf-8")
    for section, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            bound = f.metadata.get("bound")
            if bound is None:
                continue
            assert math.isfinite(bound.low) and math.isfinite(bound.high), f.name
            row = next(line for line in doc.splitlines()
                       if line.startswith(f"| `{section}.{f.name}` |"))
            assert bound.text.replace("|", "\\|") in row, (f.name, bound.text, row)


@pytest.mark.parametrize("edit, words", [
    (("duration: 4 s", "duration: 1e9 s"), "duration: must be in [0.01, 600] s"),
    (("duration: 4 s", "duration: 1e-9 s"), "duration: must be in [0.01, 600] s"),
    (("amplitude: 4 m/s^2", "amplitude: 1e300 m/s^2"), "must be in [-50, 50] m/s^2"),
])
def test_manoeuvre_values_outside_their_range_are_refused(tmp_path, edit, words):
    path = tmp_path / "m.yaml"
    path.write_text((MANOEUVRES / "step-ayd.yaml").read_text().replace(*edit))
    with pytest.raises(ConfigError, match=re.escape(words)):
        load_manoeuvre(path)


def test_run_size_and_frequency_are_checked_against_the_vehicle(cli, tmp_path):
    from tiltgain.nonlinear.limits import MAX_SAMPLES, check_run

    cfg = load_config(CLEVER, [Override("nonlinear.sample_rate", "10000")])
    with pytest.raises(ConfigError, match=f"at most {MAX_SAMPLES}"):
        check_run(cfg.vehicle.nonlinear, 600.0, source="m.yaml")
    fast = load_config(CLEVER)
    with pytest.raises(ConfigError, match="needs nonlinear.sample_rate >= 400 Hz"):
        check_run(fast.vehicle.nonlinear, 4.0, max_frequency=50.0, source="m.yaml")
    path = tmp_path / "sine.yaml"
    path.write_text((MANOEUVRES / "sine-ayd.yaml").read_text().replace(
        "frequency: 1 Hz", "frequency: 40 Hz"))
    line = one_line_error(cli("simulate", CLEVER, path, "--speed", 30, "--gain", 0.4,
                                 "--out", tmp_path / "o"))
    assert str(path) in line and "nonlinear.sample_rate" in line
    assert not (tmp_path / "o").exists()


def test_the_wall_clock_guard_stops_an_integration_with_a_named_error(clever):
    from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre

    man = load_manoeuvre(MANOEUVRES / "step-ayd.yaml")
    settings = controller_settings(clever, 30 / 3.6, [0.4])
    with pytest.raises(SolverError) as info:
        run_manoeuvre(clever, man, 30 / 3.6, settings, time_limit=1e-6)
    message = str(info.value)
    for words in (str(CLEVER), "step-ayd.yaml", "30 km/h", "K_dtheta = 0.4", "wall clock",
                  "nonlinear.max_step"):
        assert words in message, message


def test_time_limit_option_reaches_the_integrator(cli, tmp_path, monkeypatch):
    monkeypatch.setenv("TILTGAIN_TIME_LIMIT", "1e-6")
    line = one_line_error(cli("simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed",
                                 30, "--gain", 0.4, "--out", tmp_path / "o"), code=3)
    assert "wall clock" in line and "30 km/h" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args, words", [
    (["bode", CLEVER, "--speed", "inf"], "--speed: must be in [1, 400] km/h, got inf"),
    (["bode", CLEVER, "--speed", "30", "--gain", "inf"], "--gain: must be 0 or in"),
    (["bode", CLEVER, "--speed", "30", "--freq-range", "1e-300", "1e300"], "--freq-range"),
    (["sweep", CLEVER, "--band", "1e-300", "1e300"], "--band: sweep.band: must lie in"),
    (["compare-models", CLEVER, "--f1", "1e6"], "--f1: must be in [0.001, 50] Hz"),
    (["compare-models", CLEVER, "--length", "1e9"], "--length: must be in [0.01, 600] s"),
    (["compare-models", CLEVER, "--speed", "inf"], "--speed: must be in [1, 400] km/h"),
    (["simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed", "30", "--gain", "0.4",
      "--scale", "1e6"], "--scale"),
    (["simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed", "30", "--gain", "0.4",
      "--scale", "20"], "--scale: takes the peak demand"),
    (["bode", CLEVER, "--speed", "30", *["--gain", "0.1"] * 21], "at most 20 gains"),
    (["sweep", CLEVER, "--speed", "30"], "No such option: --speed"),
    (["bode", CLEVER, "--speed", "abc"], "Invalid value for '--speed'"),
])
def test_bad_options_are_one_line_exit_2_naming_the_option(cli, tmp_path, args, words):
    line = one_line_error(cli(*args, "--out", tmp_path / "o"))
    assert words in line, line
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------------------------
# Schedules checked on the way in.


SCHEDULE_SETTINGS = ["--set", "sweep.speeds=30,60", "--set", "sweep.points_per_decade=20"]
"""The sweep settings of the small schedule below: simulate needs them too, for the digest."""


@pytest.fixture(scope="module")
def small_schedule(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("sched") / "out"
    result = cli("sweep", CLEVER, *SCHEDULE_SETTINGS, "--no-plots", "--format", "csv",
                    "--out", out, "-q")
    assert result.exit_code == 0, result.output
    return out / "schedule.csv"


def _edited_schedule(tmp_path, schedule, edit):
    lines = schedule.read_text().splitlines()
    path = tmp_path / "schedule.csv"
    path.write_text("\n".join(edit(lines)) + "\n")
    shutil.copy(meta_path(schedule), meta_path(path))
    return path


def _set_cell(lines, row, column, value):
    names = lines[0].split(",")
    cells = lines[1 + row].split(",")
    cells[names.index(column)] = value
    lines[1 + row] = ",".join(cells)
    return lines


@pytest.mark.parametrize("edit, words", [
    (lambda ls: _set_cell(ls, 0, "K_dtheta", "-0.4"), "K_dtheta: row 1: a steering gain must"),
    (lambda ls: _set_cell(ls, 0, "K_dtheta", "inf"), "is not a number as tiltgain writes"),
    (lambda ls: _set_cell(ls, 0, "K_dtheta", "1_0"), "is not a number as tiltgain writes"),
    (lambda ls: _set_cell(ls, 0, "K_delta_d", " 0.3"), "is not a number as tiltgain writes"),
    (lambda ls: _set_cell(ls, 0, "speed_kmh", "3" * 400), "is not a number as tiltgain"),
    (lambda ls: _set_cell(ls, 1, "status", "great"), "unknown status 'great'"),
    (lambda ls: _set_cell(ls, 1, "speed_kmh", "1e300"), "speed_kmh"),
    # columns the reader does not use are read as strictly (issue 17: 1_0 was taken as 10)
    (lambda ls: _set_cell(ls, 0, "speed_ms", "1_0"), "speed_ms: row 1: '1_0' is not a number"),
    (lambda ls: _set_cell(ls, 1, "dfz_peak", "nan"), "dfz_peak: row 2: 'nan' is not a number"),
    (lambda ls: [*ls[:2], ls[2] + ",7"], "row 2: has more cells than the header"),
    (lambda ls: [*ls[:2], ls[2].rsplit(",", 1)[0]], "row 2: has fewer cells than the header"),
])
def test_bad_schedules_are_refused(tmp_path, small_schedule, edit, words):
    path = _edited_schedule(tmp_path, small_schedule, edit)
    with pytest.raises(ConfigError, match=re.escape(words)):
        read_schedule_csv(path)


@pytest.mark.slow
def test_a_schedule_of_another_vehicle_file_is_refused_unless_asked(cli, tmp_path, small_schedule):
    settings = [Override("sweep.speeds", "30,60"), Override("sweep.points_per_decade", "20")]
    cfg = load_config(CLEVER, settings)
    table = read_schedule_csv(small_schedule)
    assert table_digest(table.provenance) == cfg.digest()
    check_digest(table, cfg, str(CLEVER))
    check_digest(table, load_config(CLEVER), str(CLEVER))   # sweep settings do not matter
    other = load_config(CLEVER, [*settings, Override("lateral.sigma_f", "0.3")])
    with pytest.raises(ConfigError) as info:
        check_digest(table, other, str(CLEVER))
    message = str(info.value)
    assert str(small_schedule) in message and str(CLEVER) in message
    assert cfg.vehicle_digest()[:16] in message and other.vehicle_digest()[:16] in message
    args = ["simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed", 30, "--schedule",
            small_schedule, *SCHEDULE_SETTINGS, "--out", tmp_path / "o", "--no-plots"]
    assert cli(*args).exit_code == 0
    args += ["--set", "lateral.sigma_f=0.3"]
    assert "--ignore-digest" in one_line_error(cli(*args))
    assert cli(*args, "--ignore-digest").exit_code == 0


@pytest.mark.parametrize("tamper", ["other-vehicle", "row-deleted", "speed-changed"])
def test_a_csv_that_does_not_match_its_sidecar_is_refused_unless_asked(cli, tmp_path, tamper):
    # adversarial report 3: another vehicle's schedule.csv beside the right sidecar (or an
    # edited one) was used silently; the sidecar now records the CSV's sha256
    table = tmp_path / "mix"
    shutil.copytree(ROOT / "tables" / "clever", table)
    csv_path = table / "schedule.csv"
    if tamper == "other-vehicle":
        shutil.copy(ROOT / "tables" / "neutral-rear-steer" / "schedule.csv", csv_path)
    else:
        lines = csv_path.read_text(encoding="utf-8").splitlines(keepends=True)
        assert lines[3].startswith("30.0,")
        if tamper == "row-deleted":
            del lines[3]
        else:
            lines[3] = "35.0," + lines[3][5:]
        csv_path.write_text("".join(lines), encoding="utf-8")
    args = ["simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed", 30, "--schedule",
            csv_path, "--out", tmp_path / "o", "--no-plots"]
    line = one_line_error(cli(*args))
    assert str(csv_path) in line and str(meta_path(csv_path)) in line
    assert "table_sha256" in line and "--ignore-digest" in line
    assert not (tmp_path / "o").exists()
    assert cli(*args, "--ignore-digest").exit_code == 0


def test_the_sidecar_records_the_sha256_of_its_csv_and_must_hold_it(cli, tmp_path):
    import hashlib
    import json

    table = tmp_path / "clever"
    shutil.copytree(ROOT / "tables" / "clever", table)
    doc = json.loads((table / "schedule.meta.json").read_text(encoding="utf-8"))
    assert doc["table_sha256"] == hashlib.sha256((table / "schedule.csv").read_bytes()
                                                 ).hexdigest()
    cfg = load_config(CLEVER)
    check_digest(read_schedule_csv(table / "schedule.csv"), cfg, str(CLEVER))
    # the key is required: deleted, or not 64 hex digits, the table is refused (issue 17)
    lines = (table / "schedule.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    (table / "schedule.csv").write_text("".join(lines[:3] + lines[4:]), encoding="utf-8")
    for bad in (None, 12345, "", "x" * 64, doc["table_sha256"].upper()):
        edited = {k: v for k, v in doc.items() if k != "table_sha256"}
        if bad is not None:
            edited["table_sha256"] = bad
        (table / "schedule.meta.json").write_text(json.dumps(edited), encoding="utf-8")
        with pytest.raises(ConfigError, match="records no table_sha256"):
            check_digest(read_schedule_csv(table / "schedule.csv"), cfg, str(CLEVER))
    for broken in ("", "[]", "{", "1" * 5000):     # a sidecar that is not one
        (table / "schedule.meta.json").write_text(broken, encoding="utf-8")
        with pytest.raises(ConfigError, match="is not the JSON sidecar"):
            check_digest(read_schedule_csv(table / "schedule.csv"), cfg, str(CLEVER))


def test_a_binary_schedule_is_exit_2(cli, tmp_path):
    path = tmp_path / "schedule.csv"
    path.write_bytes(bytes(range(256)))
    line = one_line_error(cli("simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed",
                                 30, "--schedule", path, "--out", tmp_path / "o"))
    assert "binary file" in line


def test_a_speed_outside_the_schedule_is_said(cli, tmp_path, small_schedule):
    result = cli("simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed", 90,
                    "--schedule", small_schedule, *SCHEDULE_SETTINGS, "--out", tmp_path / "o",
                    "--no-plots")
    assert result.exit_code == 0, result.output
    assert "outside the schedule's speeds (30-60 km/h)" in result.output


# --------------------------------------------------------------------------------------------
# No non-finite number in a table; roll-over in compare-models.


def test_writers_refuse_non_finite_numbers():
    for x in (math.nan, math.inf, -math.inf):
        with pytest.raises(ModelError, match="non-finite"):
            number(x)


def test_a_block_with_a_non_finite_response_names_block_and_speed(clever):
    import dataclasses

    from tiltgain.linear.closed_loop import vehicle_response

    # bypass the file's ranges, as a library caller could
    lat = dataclasses.replace(clever.vehicle.lateral, C_alpha_f=5e-324)
    v = dataclasses.replace(clever.vehicle, lateral=lat)
    with pytest.raises(ModelError) as info:
        vehicle_response(v, 10 / 3.6, np.logspace(-2, 0, 20))
    assert "10 km/h" in str(info.value) and "lateral" in str(info.value)


@pytest.mark.slow
def test_compare_models_survives_roll_over(cli, clever, tmp_path):
    from tiltgain.nonlinear.compare import compare_models

    c = compare_models(clever, 60 / 3.6, length=4.0)
    assert c.rolled_over                                    # the chirps roll CLEVER over
    for case in c.cases:
        n = len(case.nonlinear.t)
        assert len(case.linear.t) == len(case.delta_f) == len(case.theta_d) == n
        if case.rolled_over_at is not None:
            assert case.nonlinear.t[-1] <= case.rolled_over_at + 1e-9
    result = cli("compare-models", CLEVER, "--speed", 60, "--length", 4, "--no-plots",
                    "--out", tmp_path / "o")
    assert result.exit_code == 0, result.output
    assert "rolls over at" in result.output
    fit = (tmp_path / "o" / "fit.json").read_text()
    assert '"rolled_over_s"' in fit and "NaN" not in fit and "Infinity" not in fit


HOSTILE = ["nan", "inf", "-inf", "1e300", "5e-324", "-1", "abc", ""]
OPTION_CASES = [
    ("sweep", [CLEVER, "--no-plots", "--speeds", "30"], "--tol-db"),
    ("sweep", [CLEVER, "--no-plots", "--speeds", "30"], "--k-max"),
    ("sweep", [CLEVER, "--no-plots", "--speeds", "30"], "--points-per-decade"),
    ("sweep", [CLEVER, "--no-plots"], "--speeds"),
    ("bode", [CLEVER, "--no-plots"], "--speed"),
    ("bode", [CLEVER, "--no-plots", "--speed", "30"], "--gain"),
    ("simulate", [CLEVER, MANOEUVRES / "step-ayd.yaml", "--no-plots", "--gain", "0.4"],
     "--speed"),
    ("simulate", [CLEVER, MANOEUVRES / "step-ayd.yaml", "--no-plots", "--speed", "30"],
     "--gain"),
    ("compare-models", [CLEVER, "--no-plots"], "--f0"),
    ("compare-models", [CLEVER, "--no-plots"], "--f1"),
    ("compare-models", [CLEVER, "--no-plots"], "--length"),
    ("compare-models", [CLEVER, "--no-plots"], "--scale"),
]


@pytest.mark.parametrize("command, args, option", OPTION_CASES,
                         ids=[f"{c}{o}" for c, _, o in OPTION_CASES])
@pytest.mark.slow
def test_hostile_option_values_are_one_line_exit_2(cli, tmp_path, command, args, option):
    """Non-finite, huge, subnormal, negative and non-numeric values of every numeric option:
    refused in one line naming the option, or (``--tol-db 5e-324`` is a valid tolerance)
    accepted, and then the writers have checked every number."""
    for i, value in enumerate(HOSTILE):
        out = tmp_path / f"o{i}"
        result = cli(command, *args, option, value, "--out", out)
        if result.exit_code == 0:
            assert (command, option, value) in ACCEPTED, value
            continue
        line = one_line_error(result)
        assert option in line, (value, line)
        assert not out.exists()


ACCEPTED = {("sweep", "--tol-db", "5e-324")}
"""The only hostile values above that are valid."""


@pytest.mark.parametrize("name", ["README.md", "notes.txt", "data.csv", "img.png"])
def test_a_users_file_in_out_is_never_replaced(cli, tmp_path, name):
    """A file tiltgain does not write, even with an output's suffix, keeps --out from being
    replaced (exit 2, the file named, the folder untouched)."""
    out = tmp_path / "out"
    out.mkdir()
    (out / name).write_text("mine\n")
    result = cli("sweep", CLEVER, "--out", out, "--no-plots", "--speeds", "30")
    assert result.exit_code == 2, result.output
    assert name in result.output and "--out" in result.output
    assert sorted(p.name for p in out.iterdir()) == [name]


def test_check_update_of_one_file_leaves_the_others(cli, tmp_path):
    """``check --against FILE --update`` rewrites that file (and its sidecar) only."""
    dest = tmp_path / "clever"
    shutil.copytree(ROOT / "tables" / "clever", dest)
    (dest / "README.md").write_text("notes\n")
    before = sorted(p.name for p in dest.iterdir())
    result = cli("check", CLEVER, "--against", dest / "schedule.h", "--update")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in dest.iterdir()) == before
    assert (dest / "README.md").read_text() == "notes\n"


def test_a_damaged_sidecar_is_exit_2_naming_it(cli, tmp_path):
    """simulate --schedule reads the sidecar with the one strict JSON reader (that of check
    --against): nesting too deep, a number not finite or of 5000 digits is exit 2 naming
    schedule.meta.json (with the line and column of a number), never an internal error."""
    table = tmp_path / "t"
    assert cli("sweep", CLEVER, "--speeds", "30,60", "--no-plots", "-q", "--format", "csv",
               "--out", table).exit_code == 0
    meta = table / "schedule.meta.json"
    good = meta.read_text(encoding="utf-8")
    at = good.index('"rows": 2')
    line, column = good.count("\n", 0, at) + 1, at - good.rfind("\n", 0, at) + len('"rows": ')
    for broken, where in (("[" * 100000 + "]" * 100000, f"{meta}: "),
                          (good.replace('"rows": 2', '"rows": 1e999'), f"{meta}:{line}:{column}:"),
                          (good.replace('"rows": 2', '"rows": ' + "2" * 5000),
                           f"{meta}:{line}:{column}:")):
        meta.write_text(broken, encoding="utf-8")
        error = one_line_error(cli("simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed",
                                   30, "--schedule", table / "schedule.csv", "--out",
                                   tmp_path / "o", "--no-plots", "-q"))
        assert error.startswith(f"tiltgain: error: {where}") and "is not the JSON sidecar" \
            in error, error
