"""``tiltgain check``: the committed tables agree; a tampered, stale or broken copy does not."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app
from tiltgain.design.drift import Tolerance, compare_tables, tolerance_for
from tiltgain.io.table_values import extract, extract_numbers
from tiltgain.io.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


TABLES = ROOT / "tables"
BUNDLED = [CLEVER, *sorted((ROOT / "configs" / "variants").glob("*.yaml"))]


def check(*args):
    return CliRunner().invoke(app, ["check", *[str(a) for a in args]])


@pytest.fixture
def copy(tmp_path):
    """A copy of tables/clever to tamper with."""
    dest = tmp_path / "clever"
    shutil.copytree(TABLES / "clever", dest)
    return dest


def edit(path, old, new, count=1):
    text = path.read_text(encoding="utf-8")
    assert old in text, f"test setup: {old!r} not in {path}"
    path.write_text(text.replace(old, new, count), encoding="utf-8")


@pytest.mark.parametrize("config", BUNDLED, ids=lambda p: p.stem)
def test_committed_tables_agree(config):
    result = check(config, "--against", TABLES / config.stem)
    assert result.exit_code == 0, result.output
    for name in ("schedule.csv", "schedule.h", "schedule.json"):
        assert re.search(rf"{name}: ok \(\d+ rows, \d+ values within tolerance\)",
                         result.output), name


def test_every_bundled_vehicle_file_has_committed_tables():
    assert sorted(p.name for p in TABLES.iterdir() if p.is_dir()) == sorted(p.stem
                                                                           for p in BUNDLED)


def test_value_beyond_tolerance_is_drift_with_the_row_listed(copy, tmp_path):
    csv = copy / "schedule.csv"
    line = next(t for t in csv.read_text().splitlines() if t.startswith("30,"))
    old = line.split(",")[2]
    assert old == "0.391807"
    edit(csv, "\n30,8.33333,0.391807,", "\n30,8.33333,0.3925,")
    report = tmp_path / "report.md"
    result = check(CLEVER, "--against", copy, "--report", report)
    assert result.exit_code == 1, result.output
    assert "schedule.csv: DRIFT: 1 value beyond tolerance" in result.output
    row = next(t for t in result.output.splitlines() if "K_dtheta" in t and "0.3925" in t)
    fields = row.split()
    assert fields[:4] == ["30", "K_dtheta", "0.3925", "0.391807"]
    assert float(fields[4]) == pytest.approx(0.391807 - 0.3925, abs=1e-9)
    # tolerance of K_dtheta: 1e-4 of the column's largest value (1.0) + 1e-4 of 0.3925
    assert float(fields[5]) == pytest.approx(1e-4 * 1.0 + 1e-4 * 0.3925, rel=1e-2)
    assert "schedule.h: ok" in result.output and "schedule.json: ok" in result.output
    md = report.read_text(encoding="utf-8")
    assert "| 30 | `K_dtheta` | 0.3925 | 0.391807 |" in md
    assert "❌ 1 of 3 tables fail" in md


def test_value_within_tolerance_passes(copy):
    edit(copy / "schedule.csv", "\n30,8.33333,0.391807,", "\n30,8.33333,0.39182,")
    edit(copy / "schedule.h", "0.391807f", "0.39179f")
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 0, result.output


def test_tolerance_options_replace_the_defaults(copy):
    edit(copy / "schedule.csv", "\n30,8.33333,0.391807,", "\n30,8.33333,0.3925,")
    assert check(CLEVER, "--against", copy, "--rtol", "0.01").exit_code == 0
    assert check(CLEVER, "--against", copy, "--rtol", "0", "--atol", "0").exit_code == 1
    assert check(CLEVER, "--against", copy, "--rtol", "-1").exit_code == 2


def test_drift_in_the_header_and_json(copy):
    edit(copy / "schedule.h", "0.391807f", "0.45f")
    edit(copy / "schedule.json", '"status": "ok"', '"status": "infeasible"')
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    h_row = next(t for t in result.output.splitlines() if "0.45" in t)
    assert h_row.split()[:4] == ["30", "K_dtheta", "0.45", "0.391807"]
    assert re.search(r"30\s+status\s+infeasible\s+ok", result.output)


def test_missing_row_is_drift(copy):
    csv = copy / "schedule.csv"
    lines = [t for t in csv.read_text().splitlines() if not t.startswith("120,")]
    csv.write_text("\n".join(lines) + "\n")
    result = check(CLEVER, "--against", copy / "schedule.csv")
    assert result.exit_code == 1
    assert re.search(r"120\s+\(row\)\s+\(missing\)\s+present", result.output)


def test_table_of_another_vehicle_file_is_stale(copy):
    variant = ROOT / "configs" / "variants" / "rear-tyres.yaml"
    result = check(variant, "--against", copy)
    assert result.exit_code == 1
    old, new = load_config(CLEVER).digest(), load_config(variant).digest()
    assert "STALE" in result.output
    assert f"made from config sha256 {old}, but the vehicle file now gives {new}" \
        in result.output


def test_override_changes_the_digest_so_the_table_is_stale(copy):
    result = check(CLEVER, "--against", copy, "--set", "lateral.sigma_r=0.3")
    assert result.exit_code == 1
    assert "STALE" in result.output


def test_new_tool_version_alone_does_not_fail(copy):
    for name in ("schedule.csv", "schedule.h"):
        edit(copy / name, "tiltgain 0.1.0;", "tiltgain 0.0.9;")
    edit(copy / "schedule.json", '"version": "0.1.0"', '"version": "0.0.9"')
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 0, result.output
    assert "written by tiltgain 0.0.9" in result.output


def test_update_rewrites_the_committed_files(copy, tmp_path):
    edit(copy / "schedule.csv", "\n30,8.33333,0.391807,", "\n30,8.33333,0.3925,")
    (copy / "schedule.json").unlink()
    result = check(CLEVER, "--against", copy, "--update")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in copy.iterdir()) == ["schedule.csv", "schedule.h"]
    for name in ("schedule.csv", "schedule.h"):
        assert (copy / name).read_bytes() == (TABLES / "clever" / name).read_bytes()
    fresh = tmp_path / "new" / "tables"
    assert check(CLEVER, "--against", fresh, "--update", "-q").exit_code == 0
    assert sorted(p.name for p in fresh.iterdir()) == ["schedule.csv", "schedule.h",
                                                       "schedule.json"]
    assert check(CLEVER, "--against", fresh).exit_code == 0


@pytest.mark.parametrize("setup, message", [
    ("missing", "no such file or directory"),
    ("empty", "holds no table"),
    ("nocolumn", "no speed_kmh column"),
    ("badjson", "not valid JSON"),
    ("other", "is not a table tiltgain writes"),
])
def test_bad_input_is_exit_2(tmp_path, copy, setup, message):
    target = {"missing": tmp_path / "nowhere", "empty": tmp_path / "empty",
              "nocolumn": copy, "badjson": copy, "other": copy / "notes.txt"}[setup]
    if setup == "empty":
        target.mkdir()
    if setup == "nocolumn":
        edit(copy / "schedule.csv", "speed_kmh,", "speed,")
    if setup == "badjson":
        (copy / "schedule.json").write_text("{", encoding="utf-8")
    if setup == "other":
        target.write_text("x", encoding="utf-8")
    result = check(CLEVER, "--against", target)
    assert result.exit_code == 2, result.output
    assert message in result.output


# --------------------------------------------------------------------------------------------
# The pieces.


def test_absolute_tolerance_scales_with_the_column():
    committed = {"1": {"a": 100.0, "b": 1e-3}, "2": {"a": 0.0, "b": 0.0}}
    moved = {"1": {"a": 100.0, "b": 1e-3}, "2": {"a": 0.009, "b": 0.0}}
    # column a: scale 100, default atol 1e-4 -> 0.01 allowed even where a = 0
    assert compare_tables(committed, moved).ok
    moved["2"]["b"] = 1e-6  # column b: scale 1e-3 -> 1e-7 allowed
    drift = compare_tables(committed, moved)
    assert [(d.row, d.column) for d in drift.drifts] == [("2", "b")]
    assert drift.drifts[0].tolerance == pytest.approx(1e-4 * 1e-3)


def test_default_tolerances_per_column():
    assert tolerance_for("K_dtheta") == Tolerance(1e-4, 1e-4, 1e-3)
    assert tolerance_for("ay_peak_rise_db").floor == 1.0
    assert tolerance_for("dfz_peak_freq_hz").rtol == 0.05
    assert tolerance_for("something_new").rtol == 1e-4
    assert tolerance_for("K_dtheta", rtol=0.5).atol == 1e-4


def test_columns_on_one_side_only_are_noted_not_failed():
    drift = compare_tables({"1": {"a": 1.0, "old": 2.0}}, {"1": {"a": 1.0, "new": 3.0}})
    assert drift.ok
    assert drift.only_committed == ("old",) and drift.only_new == ("new",)


def test_extractors_agree_between_formats():
    values = {fmt: extract(fmt, (TABLES / "clever" / f"schedule.{fmt}").read_text(), fmt)
              for fmt in ("csv", "h", "json")}
    digest = load_config(CLEVER).digest()
    for v in values.values():
        assert v.digest == digest
        assert v.version == "0.1.0"
        assert v.rows["30"]["K_dtheta"] == pytest.approx(0.391807, rel=1e-6)
        assert v.rows["30"]["status"] == "ok"
        assert v.rows["10"]["status"] == "infeasible"


def test_fallback_extractor_compares_every_number():
    a = "# tiltgain 0.1.0; config sha256 " + "0" * 64 + "\nK = 0.3918 1.5e-3 -2\n"
    b = a.replace("1.5e-3", "1.6e-3")
    va, vb = extract_numbers(a, "a", "dcm"), extract_numbers(b, "b", "dcm")
    assert va.digest == "0" * 64
    drift = compare_tables(va.rows, vb.rows)
    assert [d.column for d in drift.drifts] == ["number 2"]


def test_help_of_the_new_commands():
    main = CliRunner().invoke(app, ["--help"]).output
    for command in ("show", "compare", "check"):
        assert command in main
        result = CliRunner().invoke(app, [command, "--help"])
        assert result.exit_code == 0
    check_help = CliRunner().invoke(app, ["check", "--help"]).output
    for option in ("--against", "--rtol", "--atol", "--report", "--update", "--set"):
        assert option in check_help


def test_config_digest_is_preferred_to_other_digests():
    digest = "a" * 64
    text = f"# tiltgain 0.2.0; file sha256 {'b' * 64}; config sha256 {digest}\nspeed_kmh,x\n1,2\n"
    assert extract("csv", text, "x").digest == digest
    assert extract("csv", text, "x").version == "0.2.0"


def test_unknown_option_is_bad_input_exit_2():
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "tiltgain", "check", str(CLEVER), "--bogus"],
                          capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert "No such option: --bogus" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "check", str(CLEVER)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "--against" in proc.stderr
