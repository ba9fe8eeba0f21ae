"""``tiltgain check``: the committed tables agree; a tampered, stale or broken copy does not."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app
from tiltgain.design.drift import Tolerance, compare_tables, tolerance_for
from tiltgain.io.formats.table_values import (
    extract,
    extract_files,
    extract_numbers,
    parse_overrides,
)
from tiltgain.io.inputs.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


TABLES = ROOT / "tables"
BUNDLED = [CLEVER, ROOT / "configs" / "clever-paper.yaml",
           *sorted((ROOT / "configs" / "variants").glob("*.yaml"))]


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


def column(path, name):
    """A column of a committed schedule.csv, read independently of tiltgain: {speed: value}."""
    import csv as csv_module

    with open(path, encoding="utf-8", newline="") as fh:
        return {r["speed_kmh"]: r[name] for r in csv_module.DictReader(fh)}


def test_value_beyond_tolerance_is_drift_with_the_row_listed(copy, tmp_path):
    csv = copy / "schedule.csv"
    k = column(csv, "K_dtheta")
    assert k["30"] == "0.391807"
    scale = max(abs(float(v)) for v in k.values())   # the column's largest committed value
    edit(csv, "\n30,8.33333,0.391807,", "\n30,8.33333,0.3925,")
    scale = max(scale, 0.3925)
    report = tmp_path / "report.md"
    result = check(CLEVER, "--against", copy, "--report", report)
    assert result.exit_code == 1, result.output
    assert "schedule.csv: DRIFT: 1 value beyond tolerance" in result.output
    row = next(t for t in result.output.splitlines() if "K_dtheta" in t and "0.3925" in t)
    fields = row.split()
    assert fields[:4] == ["30", "K_dtheta", "0.3925", "0.391807"]
    assert float(fields[4]) == pytest.approx(0.391807 - 0.3925, abs=1e-9)
    # tolerance of K_dtheta: 1e-4 of the column's largest committed value + 1e-4 of 0.3925
    assert float(fields[5]) == pytest.approx(1e-4 * scale + 1e-4 * 0.3925, rel=1e-2)
    assert abs(float(fields[4])) > float(fields[5])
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


def edit_header_array(path, array, index, value):
    """Replace element ``index`` of the C array ``array`` in a header."""
    text = path.read_text(encoding="utf-8")
    match = re.search(rf"({array}\[[^\]]*\]\s*=\s*\{{)([^}}]*)\}}", text)
    assert match, f"test setup: no array {array} in {path}"
    items = [x.strip() for x in match.group(2).split(",")]
    items[index] = value
    path.write_text(text[:match.start(2)] + ", ".join(items) + text[match.end(2):],
                    encoding="utf-8")


def test_drift_in_the_header_and_json(copy):
    import json

    speeds = list(column(copy / "schedule.csv", "K_dtheta"))
    i30 = speeds.index("30")
    edit_header_array(copy / "schedule.h", "tiltgain_k_dtheta", i30, "0.45f")
    doc = json.loads((copy / "schedule.json").read_text(encoding="utf-8"))
    assert doc["rows"][i30]["speed_kmh"] == 30 and doc["rows"][i30]["status"] == "ok"
    doc["rows"][i30]["status"] = "least-rise"
    (copy / "schedule.json").write_text(json.dumps(doc), encoding="utf-8")  # another layout
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    h_row = next(t for t in result.output.splitlines() if "0.45" in t)
    assert h_row.split()[:4] == ["30", "K_dtheta", "0.45", "0.391807"]
    assert re.search(r"30\s+status\s+least-rise\s+ok", result.output)
    assert "schedule.csv: ok" in result.output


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
    assert (f"the vehicle file differs: made from config sha256 {old} with overrides none, "
            f"but this check gives config sha256 {new} with overrides none") in result.output


def test_other_overrides_make_the_table_stale(copy):
    # the digest is the vehicle file's (the same); the overrides beside it differ
    digest = load_config(CLEVER).digest()
    result = check(CLEVER, "--against", copy, "--set", "lateral.sigma_r=0.3")
    assert result.exit_code == 1
    for name in ("schedule.csv", "schedule.h", "schedule.json"):
        assert f"{name}: STALE" in result.output, name
    assert (f"the overrides differ: made from config sha256 {digest} with overrides none, but "
            f"this check gives config sha256 {digest} with overrides lateral.sigma_r=0.3") \
        in result.output


def test_tables_made_with_overrides(tmp_path):
    made = tmp_path / "made"
    assert check(CLEVER, "--against", made, "--update", "--set", "lateral.sigma_r=0.3",
                 "--speeds", "30,60").exit_code == 0
    # the same options: ok
    result = check(CLEVER, "--against", made, "--set", "lateral.sigma_r=0.3",
                   "--speeds", "30,60")
    assert result.exit_code == 0, result.output
    # the same values written another way: not stale, noted
    result = check(CLEVER, "--against", made, "--set", "lateral.sigma_r=0.3 m",
                   "--speeds", "30:60:30")
    assert result.exit_code == 0, result.output
    assert "checked with lateral.sigma_r=0.3 m, sweep.speeds=30:60:30: the same values" \
        in result.output
    # without them: stale, both override sets named (the values differ too)
    result = check(CLEVER, "--against", made, "--speeds", "30,60")
    assert result.exit_code == 1
    assert "with overrides lateral.sigma_r=0.3, sweep.speeds=30,60, but this check gives " \
        "config sha256" in result.output
    assert result.output.count("STALE") == 3


def test_new_tool_version_alone_does_not_fail(copy):
    edit(copy / "schedule.h", "tiltgain 0.1.0;", "tiltgain 0.0.9;")
    edit(copy / "schedule.h", 'TILTGAIN_VERSION "0.1.0"', 'TILTGAIN_VERSION "0.0.9"')
    for name in ("schedule.json", "schedule.meta.json"):
        edit(copy / name, '"version": "0.1.0"', '"version": "0.0.9"')
    edit(copy / "schedule.meta.json", "tiltgain 0.1.0;", "tiltgain 0.0.9;")
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 0, result.output
    assert result.output.count("written by tiltgain 0.0.9") == 3


def test_csv_provenance_is_read_from_its_sidecar(copy):
    meta = copy / "schedule.meta.json"
    other = "f" * 64
    edit(meta, load_config(CLEVER).digest(), other)
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    assert "schedule.csv: STALE" in result.output
    assert f"made from config sha256 {other}" in result.output
    assert "schedule.h: ok" in result.output


def test_sidecar_values_are_checked(copy):
    edit(copy / "schedule.meta.json", '"held": 2', '"held": 3')
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    assert re.search(r"\(table\)\s+statuses\.held\s+3\s+2", result.output)


def test_missing_sidecar_is_noted_not_failed(copy):
    (copy / "schedule.meta.json").unlink()
    result = check(CLEVER, "--against", copy / "schedule.csv")
    assert result.exit_code == 0, result.output
    assert "schedule.meta.json is missing" in result.output
    assert "names no config digest" in result.output
    # --update writes every file of the format, the sidecar too
    assert check(CLEVER, "--against", copy / "schedule.csv", "--update", "-q").exit_code == 0
    assert (copy / "schedule.meta.json").read_bytes() == \
        (TABLES / "clever" / "schedule.meta.json").read_bytes()


def test_sidecar_given_stands_for_its_csv(copy):
    result = check(CLEVER, "--against", copy / "schedule.meta.json")
    assert result.exit_code == 0, result.output
    assert "schedule.csv: ok" in result.output and "schedule.h" not in result.output


def test_old_csv_with_a_comment_line_gives_its_provenance(copy):
    digest = load_config(CLEVER).digest()
    (copy / "schedule.meta.json").unlink()
    csv = copy / "schedule.csv"
    csv.write_text(f"# tiltgain 0.0.9; config sha256 {digest}; CLEVER\n" + csv.read_text(),
                   encoding="utf-8")
    result = check(CLEVER, "--against", csv)
    assert result.exit_code == 0, result.output
    assert "written by tiltgain 0.0.9" in result.output
    result = check(CLEVER, "--against", csv, "--set", "lateral.sigma_r=0.3")
    assert result.exit_code == 1 and "the overrides differ" in result.output


def test_undecided_rows_are_exit_1(copy):
    result = check(CLEVER, "--against", copy, "--infeasible", "fail")
    assert result.exit_code == 1
    assert "no gain that meets the criterion" in result.output


def test_update_rewrites_the_committed_files(copy, tmp_path):
    edit(copy / "schedule.csv", "\n30,8.33333,0.391807,", "\n30,8.33333,0.3925,")
    edit(copy / "schedule.meta.json", '"held": 2', '"held": 3')
    (copy / "schedule.json").unlink()
    result = check(CLEVER, "--against", copy, "--update")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in copy.glob("[!.]*")) == ["schedule.csv", "schedule.h",
                                                      "schedule.meta.json"]
    for name in ("schedule.csv", "schedule.meta.json", "schedule.h"):
        assert (copy / name).read_bytes() == (TABLES / "clever" / name).read_bytes()
    fresh = tmp_path / "new" / "tables"
    assert check(CLEVER, "--against", fresh, "--update", "-q").exit_code == 0
    assert sorted(p.name for p in fresh.glob("[!.]*")) == ["schedule.csv", "schedule.h",
                                                       "schedule.json", "schedule.meta.json"]
    assert check(CLEVER, "--against", fresh).exit_code == 0


def sweep_all_formats(out, *options):
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--out", str(out), "--no-plots",
                                      "-q", "--format", "csv,h,json,c,dcm,cdfx,a2l",
                                      *options])
    assert result.exit_code == 0, result.output
    return out


def test_every_format_is_checked_and_updated(tmp_path):
    out = sweep_all_formats(tmp_path / "all")
    result = check(CLEVER, "--against", out)
    assert result.exit_code == 0, result.output
    for name in ("schedule.csv", "schedule.h", "schedule.json", "schedule_cal.c",
                 "schedule.dcm", "schedule.cdfx", "schedule.a2l"):
        assert re.search(rf"{name}: ok \(\d+ rows", result.output), name
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    for p in out.iterdir():
        p.write_text(p.read_text().replace("0.391807", "0.3925"), encoding="utf-8")
    result = check(CLEVER, "--against", out)
    assert result.exit_code == 1
    assert "6 of 7 tables fail" in result.output   # the A2L fragment holds no values
    assert "schedule.a2l: ok" in result.output
    assert check(CLEVER, "--against", out, "--update", "-q").exit_code == 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize("name, old, new", [
    ("schedule_cal.c", "0.391807f", "0.3925f"),
    ("schedule.dcm", "0.391807", "0.3925"),
    ("schedule.cdfx", "<V>0.391807</V>", "<V>0.3925</V>"),
])
def test_drift_in_the_calibration_formats_names_the_row(tmp_path, name, old, new):
    out = sweep_all_formats(tmp_path / "all", "--format", "csv," + {
        "schedule_cal.c": "c", "schedule.dcm": "dcm", "schedule.cdfx": "cdfx"}[name])
    text = (out / name).read_text(encoding="utf-8")
    first = text.index(old)
    # the third 0.391807 of the K_dtheta curve is the 30 km/h row (10 and 20 are held)
    third = text.index(old, text.index(old, first + 1) + 1)
    (out / name).write_text(text[:third] + new + text[third + len(old):], encoding="utf-8")
    result = check(CLEVER, "--against", out / name)
    assert result.exit_code == 1
    row = next(t for t in result.output.splitlines() if "0.3925" in t)
    assert row.split()[:4] == ["30", "K_dtheta", "0.3925", "0.391807"]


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


def test_extractors_agree_between_formats(tmp_path):
    from tiltgain.io.formats.tables import FORMAT_FILES

    out = sweep_all_formats(tmp_path / "all", "--set", "lateral.sigma_r=0.3 m")
    values = {fmt: extract_files(fmt, {n: (out / n).read_text() for n in names}, fmt)
              for fmt, names in FORMAT_FILES.items()}
    digest = load_config(CLEVER).digest()
    k = column(out / "schedule.csv", "K_dtheta")
    status = column(out / "schedule.csv", "status")
    assert status["10"] == "held" and status["30"] == "ok"
    for fmt, v in values.items():
        assert v.digest == digest, fmt
        assert v.version == "0.1.0", fmt
        assert v.overrides == {"lateral.sigma_r": "0.3 m"}, fmt
        if fmt == "a2l":   # the A2L fragment describes the tables; it holds no values
            continue
        for speed in ("10", "30", "120"):
            assert v.rows[speed]["K_dtheta"] == pytest.approx(float(k[speed]), rel=1e-6), fmt
        if fmt in ("c", "dcm", "cdfx"):
            assert v.rows["10"]["status_code"] == 1 and v.rows["30"]["status_code"] == 0, fmt
        if fmt in ("csv", "h", "json", "c"):
            assert v.rows["10"]["status"] == "held" and v.rows["30"]["status"] == "ok", fmt


def test_overrides_text_round_trip():
    from tiltgain.io.formats.provenance import overrides_text

    text = "lateral.sigma_r=0.3 m, sweep.band=0.01, 2, sweep.speeds=10,20"
    values = {"lateral.sigma_r": "0.3 m", "sweep.band": "0.01, 2", "sweep.speeds": "10,20"}
    assert parse_overrides(text) == values
    assert overrides_text(dict(reversed(values.items()))) == text     # sorted by key
    assert parse_overrides(overrides_text({})) == {} and overrides_text({}) == "none"
    assert overrides_text(None) == "(not recorded)"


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


@pytest.mark.parametrize("name, value", [("schedule.csv", "nan"), ("schedule.csv", "inf"),
                                         ("schedule.csv", "-inf"), ("schedule.json", "NaN"),
                                         ("schedule.h", "nan")])
def test_non_finite_committed_value_is_exit_2_naming_the_table(copy, name, value):
    # adversarial report 4: a NaN/inf in a committed table was exit 3 blaming the vehicle file
    path = copy / name
    text = path.read_text(encoding="utf-8")
    if name == "schedule.csv":
        lines = text.splitlines(keepends=True)
        lines[3] = lines[3].replace("0.391807", value, 1)  # the 30 km/h row's K_dtheta
        path.write_text("".join(lines), encoding="utf-8")
    elif name == "schedule.json":
        import json

        doc = json.loads(text)
        doc["rows"][2]["K_dtheta"] = float("nan")
        path.write_text(json.dumps(doc), encoding="utf-8")
    else:
        edit_header_array(path, "tiltgain_k_dtheta", 2, value)
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 2, result.output
    assert str(path) in result.output
    assert "K_dtheta" in result.output and "non-finite" in result.output
    assert "30 km/h" in result.output
    assert str(CLEVER) not in result.output


def test_the_csv_hash_in_the_sidecar_is_not_drift_by_itself(copy):
    # the sidecar's table_sha256 (checked by simulate --schedule) is not compared by check:
    # a CSV whose values moved within tolerance has another hash but has not drifted
    import json

    assert "table_sha256" in json.loads((copy / "schedule.meta.json").read_text())
    edit(copy / "schedule.csv", "0.268245", "0.268246")
    assert check(CLEVER, "--against", copy).exit_code == 0
    doc = json.loads((copy / "schedule.meta.json").read_text())
    doc["table_sha256"] = "0" * 64
    (copy / "schedule.meta.json").write_text(json.dumps(doc), encoding="utf-8")
    assert check(CLEVER, "--against", copy).exit_code == 0
    del doc["table_sha256"]  # a sidecar of an earlier version
    (copy / "schedule.meta.json").write_text(json.dumps(doc), encoding="utf-8")
    assert check(CLEVER, "--against", copy).exit_code == 0
