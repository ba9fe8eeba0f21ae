"""``tiltgain check``: the committed tables agree; a tampered, stale or broken copy does not."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app
from tiltgain.design.drift import Tolerance, compare_tables, tolerance_for
from tiltgain.io.formats.calibration_values import extract_numbers
from tiltgain.io.formats.table_readers import extract, extract_files
from tiltgain.io.formats.table_values import parse_overrides
from tiltgain.io.formats.tables import FORMATS
from tiltgain.io.inputs.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


TABLES = ROOT / "tables"
N_FORMATS = len(FORMATS)       # the committed tables hold every format (scripts/tables.sh)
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
@pytest.mark.slow
def test_committed_tables_agree(config):
    result = check(config, "--against", TABLES / config.stem)
    assert result.exit_code == 0, result.output
    for name in ("schedule.csv", "schedule.h", "schedule.json", "schedule_cal.c",
                 "schedule.dcm", "schedule.cdfx", "schedule.a2l"):
        assert f"{name}: ok (identical, byte for byte)" in result.output, name


def test_every_bundled_vehicle_file_has_committed_tables():
    assert sorted(p.name for p in TABLES.iterdir() if p.is_dir()) == sorted(p.stem
                                                                           for p in BUNDLED)


def column(path, name):
    """A column of a committed schedule.csv, read independently of tiltgain: {speed: value}."""
    import csv as csv_module

    with open(path, encoding="utf-8", newline="") as fh:
        return {r["speed_kmh"]: r[name] for r in csv_module.DictReader(fh)}


def next_float32(text):
    """The float32 one ULP above the C literal ``text`` (``0.429538f``), as a 9-digit literal."""
    import numpy as np

    value = np.float32(float(text.rstrip("f")))
    return f"{float(np.nextafter(value, np.float32(1.0))):.9g}f"


# One edit of a value per committed file: (file, old, new). In the C files one float ULP; in
# the text formats the last printed digit.
VALUE_EDITS = [
    ("schedule.csv", "\n30.0,8.33333,0.429538,", "\n30.0,8.33333,0.429539,"),
    ("schedule.meta.json", '"worst_excess_db": 13.7195', '"worst_excess_db": 13.7196'),
    ("schedule.json", '"K_dtheta": 0.275392', '"K_dtheta": 0.275393'),
    ("schedule.h", "0.275392f", next_float32("0.275392f")),
    ("schedule_cal.c", "0.275392f", next_float32("0.275392f")),
    ("schedule_cal.h", "#define CLEVER_ALL_OK 0", "#define CLEVER_ALL_OK 1"),
    ("schedule.dcm", "0.275392", "0.275393"),
    ("schedule.cdfx", "<V>0.275392</V>", "<V>0.275393</V>"),
    ("schedule.a2l", "clever_CM_RAD_PER_RAD 0.0 1.0", "clever_CM_RAD_PER_RAD 0.0 1.00001"),
]


@pytest.mark.parametrize("name, old, new", VALUE_EDITS, ids=[e[0] for e in VALUE_EDITS])
@pytest.mark.slow
def test_one_ulp_or_last_digit_edit_of_any_value_fails_naming_line_and_values(copy, name, old,
                                                                               new):
    path = copy / name
    edit(path, old, new)
    text = path.read_text(encoding="utf-8")
    line = text[:text.index(new.lstrip("\n"))].count("\n") + 1
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1, result.output
    report = next(t for t in result.output.splitlines() if f"{path}:{line}:" in t)
    a = old.strip().split(",")[2] if name == "schedule.csv" else old.split()[-1]
    b = new.strip().split(",")[2] if name == "schedule.csv" else new.split()[-1]
    a, b = (x.removeprefix("<V>").removesuffix("</V>") for x in (a, b))
    assert f"committed {b}, new {a}" in report       # the edited value, the value written again
    if name == "schedule.csv":
        assert "at speed_kmh 30.0: K_dtheta: committed 0.429539, new 0.429538" in report
    assert f"1 of {N_FORMATS} tables fail" in result.output


CODE_EDITS = [
    ("schedule.h", "result = a + ((b - a) * weight);", "result = a;"),
    ("schedule.h", "if ((bits & CLEVER_F32_FRACTION_) != 0U) {",
     "if ((bits & CLEVER_F32_FRACTION_) == 0U) {"),
    ("schedule_cal.c", "return i;", "return 0;"),
    ("schedule.a2l", "FNC_VALUES 1 FLOAT32_IEEE", "FNC_VALUES 1 FLOAT64_IEEE"),
    ("schedule.a2l", "FNC_VALUES 1 UBYTE", "FNC_VALUES 1 SBYTE"),
    ("schedule.a2l", "FNC_VALUES 1 FLOAT32_IEEE COLUMN_DIR", "FNC_VALUES 1 FLOAT32_IEEE ROW_DIR"),
    ("schedule.a2l", 'SYMBOL_LINK "clever_k_dtheta" 0', 'SYMBOL_LINK "clever_k_delta_d" 0'),
    ("schedule.a2l", "      READ_ONLY\n", ""),
    ("schedule.cdfx", "<CATEGORY>CURVE</CATEGORY>", "<CATEGORY>VAL_BLK</CATEGORY>"),
    ("schedule.dcm", "  FUNKTION clever_schedule\n", ""),
]


@pytest.mark.parametrize("name, old, new", CODE_EDITS,
                         ids=[f"{e[0]}-{i}" for i, e in enumerate(CODE_EDITS)])
@pytest.mark.slow
def test_any_change_of_generated_code_or_layout_fails(copy, name, old, new):
    edit(copy / name, old, new)
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1, result.output
    assert f"{copy / name}:" in result.output
    assert "DIFFERS" in result.output


@pytest.mark.slow
def test_committed_tables_pass_byte_for_byte_on_a_rerun(copy, tmp_path):
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 0, result.output
    assert "compared byte for byte" in result.output
    assert result.output.count("ok (identical, byte for byte)") == N_FORMATS
    # and the files are what sweep writes with the settings they record
    out = tmp_path / "again"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--out", str(out), "--no-plots",
                                      "-q", "--format", ",".join(FORMATS)])
    assert result.exit_code == 0, result.output
    for path in copy.iterdir():
        assert (out / path.name).read_bytes() == path.read_bytes(), path.name


def test_line_endings_and_a_missing_file_fail(copy):
    path = copy / "schedule.json"
    path.write_bytes(path.read_bytes().replace(b"\n", b"\r\n"))
    (copy / "schedule_cal.h").unlink()
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    assert "schedule_cal.h is missing" in result.output
    assert "schedule.json: DIFFERS" in result.output


def test_a_recorded_format_whose_file_is_gone_fails(copy):
    (copy / "schedule.h").unlink()
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    assert ("schedule.h is missing: the table was written with --format "
            + ",".join(FORMATS)) in result.output


@pytest.mark.parametrize("option, value, recorded", [("--nan-row", "lowest", "highest"),
                                                     ("--cal-prefix", "ecu_", "clever_"),
                                                     ("--c-prefix", "other_", "clever_"),
                                                     ("--check-step", "0.5", "1"),
                                                     ("--refine", None, "")])
@pytest.mark.slow
def test_other_settings_than_recorded_make_the_table_stale(copy, option, value, recorded):
    result = check(CLEVER, "--against", copy, option, *([value] if value else []))
    assert result.exit_code == 1, result.output
    assert "STALE" in result.output
    assert "the settings differ: made with" in result.output
    assert option in result.output


@pytest.mark.slow
def test_refined_table_is_checked_and_updated_refined(tmp_path):
    out = tmp_path / "refined"
    options = ["--criterion", "monotone", "--speeds", "30,120", "--actuator", "first-order"]
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), *options, "--refine", "--out",
                                      str(out), "--no-plots", "-q"])
    assert result.exit_code == 0, result.output
    meta = (out / "schedule.meta.json").read_text(encoding="utf-8")
    assert "--refine" in meta and '"refined_rows_kmh": [\n      109.0' in meta
    rows = len((out / "schedule.csv").read_text().splitlines()) - 1
    assert rows > 2
    assert check(CLEVER, "--against", out, *options).exit_code == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    edit(out / "schedule.csv", "\n120.0,", "\n120.0,1")   # any damage
    (out / "schedule.h").unlink()
    result = check(CLEVER, "--against", out, *options, "--update")
    assert result.exit_code == 0, result.output
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after["schedule.csv"] == before["schedule.csv"]      # refined again, not 2 rows
    assert "schedule.h" not in after                             # only the formats present


@pytest.mark.slow
def test_tolerance_compares_values_and_says_so(copy, tmp_path):
    edit(copy / "schedule.csv", "\n30.0,8.33333,0.429538,", "\n30.0,8.33333,0.42955,")
    edit(copy / "schedule.h", "result = a + ((b - a) * weight);", "result = a;")
    exact = check(CLEVER, "--against", copy)
    assert exact.exit_code == 1
    report = tmp_path / "report.md"
    result = check(CLEVER, "--against", copy, "--tolerance", "--report", report)
    assert result.exit_code == 0, result.output
    assert "compared with tolerances (--tolerance)" in result.output
    assert "ok within tolerance" in result.output
    assert "1 line differ in other text than the values" in result.output
    assert "--tolerance" in report.read_text(encoding="utf-8")


@pytest.mark.slow
def test_tolerance_lists_the_value_beyond_it_with_row_and_column(copy, tmp_path):
    csv = copy / "schedule.csv"
    k = column(csv, "K_dtheta")
    scale = max(abs(float(v)) for v in k.values())
    edit(csv, "\n30.0,8.33333,0.429538,", "\n30.0,8.33333,0.4305,")
    scale = max(scale, 0.4305)
    report = tmp_path / "report.md"
    result = check(CLEVER, "--against", copy, "--tolerance", "--report", report)
    assert result.exit_code == 1, result.output
    assert "schedule.csv: DRIFT: 1 value beyond tolerance" in result.output
    row = next(t for t in result.output.splitlines() if "K_dtheta" in t and "0.4305" in t)
    fields = row.split()
    assert fields[:4] == ["30.0", "K_dtheta", "0.4305", "0.429538"]
    assert float(fields[4]) == pytest.approx(0.429538 - 0.4305, abs=1e-9)
    assert float(fields[5]) == pytest.approx(1e-4 * scale + 1e-4 * 0.4305, rel=1e-2)
    md = report.read_text(encoding="utf-8")
    assert "| 30.0 | `K_dtheta` | 0.4305 | 0.429538 |" in md
    assert f"❌ 1 of {N_FORMATS} tables fail" in md
    # --rtol/--atol replace the defaults and imply --tolerance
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


def test_tolerance_names_drift_in_every_format(copy):
    import json

    speeds = list(column(copy / "schedule.csv", "K_dtheta"))
    i30 = speeds.index("30.0")
    edit_header_array(copy / "schedule.h", "clever_k_dtheta", i30, "0.45f")
    doc = json.loads((copy / "schedule.json").read_text(encoding="utf-8"))
    doc["rows"][i30]["status"] = "least-rise"
    (copy / "schedule.json").write_text(json.dumps(doc), encoding="utf-8")  # another layout
    for name, old, new in [("schedule.dcm", "0.429538   0.275392", "0.4305   0.275392"),
                           ("schedule.cdfx", "<V>0.275392</V>", "<V>0.2766</V>")]:
        edit(copy / name, old, new)
    result = check(CLEVER, "--against", copy, "--tolerance")
    assert result.exit_code == 1
    h_row = next(t for t in result.output.splitlines() if "0.45" in t)
    assert h_row.split()[:4] == ["30.0", "K_dtheta", "0.45", "0.429538"]
    assert re.search(r"30.0\s+status\s+least-rise\s+ok", result.output)
    assert re.search(r"30.0\s+K_dtheta\s+0.4305\s+0.429538", result.output)   # the DCM
    assert re.search(r"40.0\s+K_dtheta\s+0.2766\s+0.275392", result.output)   # the CDFX
    assert "schedule.csv: ok within tolerance" in result.output


def test_missing_row_is_a_difference(copy):
    csv = copy / "schedule.csv"
    lines = [t for t in csv.read_text().splitlines() if not t.startswith("120.0,")]
    csv.write_text("\n".join(lines) + "\n")
    result = check(CLEVER, "--against", copy / "schedule.csv")
    assert result.exit_code == 1
    assert re.search(r"schedule.csv:13: only in the new file: '120.0,", result.output)
    result = check(CLEVER, "--against", copy / "schedule.csv", "--tolerance")
    assert re.search(r"120.0\s+\(row\)\s+\(missing\)\s+present", result.output)


@pytest.mark.slow
def test_table_of_another_vehicle_file_is_stale(copy):
    variant = ROOT / "configs" / "variants" / "rear-tyres.yaml"
    result = check(variant, "--against", copy)
    assert result.exit_code == 1
    old, new = load_config(CLEVER).digest(), load_config(variant).digest()
    assert "STALE" in result.output
    assert (f"the vehicle file differs: made from config sha256 {old} with overrides none, "
            f"but this check gives config sha256 {new} with overrides none") in result.output


@pytest.mark.slow
def test_other_overrides_make_the_table_stale(copy):
    digest = load_config(CLEVER).digest()
    result = check(CLEVER, "--against", copy, "--set", "lateral.sigma_r=0.3")
    assert result.exit_code == 1
    for name in ("schedule.csv", "schedule.h", "schedule.json", "schedule_cal.c",
                 "schedule.dcm", "schedule.cdfx", "schedule.a2l"):
        assert f"{name}: STALE" in result.output, name
    assert (f"the overrides differ: made from config sha256 {digest} with overrides none, but "
            f"this check gives config sha256 {digest} with overrides lateral.sigma_r=0.3") \
        in result.output


@pytest.mark.slow
def test_tables_made_with_overrides(tmp_path):
    made = tmp_path / "made"
    assert check(CLEVER, "--against", made, "--update", "--set", "lateral.sigma_r=0.3",
                 "--speeds", "30,60").exit_code == 0
    result = check(CLEVER, "--against", made, "--set", "lateral.sigma_r=0.3",
                   "--speeds", "30,60")
    assert result.exit_code == 0, result.output
    # the same values written another way: not stale, noted, but the overrides recorded in
    # the files differ, so an exact check fails on those lines; --tolerance passes
    result = check(CLEVER, "--against", made, "--set", "lateral.sigma_r=0.3 m",
                   "--speeds", "30:60:30", "--tolerance")
    assert result.exit_code == 0, result.output
    assert "checked with lateral.sigma_r=0.3 m, sweep.speeds=30:60:30: the same values" \
        in result.output
    result = check(CLEVER, "--against", made, "--speeds", "30,60")
    assert result.exit_code == 1
    assert "with overrides lateral.sigma_r=0.3, sweep.speeds=30,60, but this check gives " \
        "config sha256" in result.output
    assert result.output.count("STALE") == 3


@pytest.mark.slow
def test_another_tool_version_fails_exactly_and_passes_with_tolerance(copy):
    for name in ("schedule.json", "schedule.meta.json"):
        edit(copy / name, '"version": "0.1.0"', '"version": "0.0.9"')
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    result = check(CLEVER, "--against", copy, "--tolerance")
    assert result.exit_code == 0, result.output
    assert result.output.count("written by tiltgain 0.0.9") == 2


def test_csv_provenance_is_read_from_its_sidecar(copy):
    meta = copy / "schedule.meta.json"
    other = "f" * 64
    edit(meta, load_config(CLEVER).digest(), other)
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1
    assert "schedule.csv: STALE" in result.output
    assert f"made from config sha256 {other}" in result.output
    assert "schedule.h: ok" in result.output


@pytest.mark.slow
def test_sidecar_values_are_checked(copy):
    edit(copy / "schedule.meta.json", '"held": 2', '"held": 3')
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1 and "committed 3, new 2" in result.output
    result = check(CLEVER, "--against", copy, "--tolerance")
    assert result.exit_code == 1
    assert re.search(r"\(table\)\s+statuses\.held\s+3\s+2", result.output)


@pytest.mark.slow
def test_missing_sidecar_fails_exactly_and_update_writes_it(copy):
    (copy / "schedule.meta.json").unlink()
    result = check(CLEVER, "--against", copy / "schedule.csv")
    assert result.exit_code == 1
    assert "schedule.meta.json is missing" in result.output
    result = check(CLEVER, "--against", copy / "schedule.csv", "--tolerance")
    assert result.exit_code == 0, result.output
    assert "names no config digest" in result.output
    # --update writes every file of the format, the sidecar too (with the settings of a
    # table that records none: this version's defaults, --format csv)
    assert check(CLEVER, "--against", copy / "schedule.csv", "--update", "-q").exit_code == 0
    assert '"settings": "--format csv ' in (copy / "schedule.meta.json").read_text()
    assert check(CLEVER, "--against", copy / "schedule.csv").exit_code == 0


def test_sidecar_given_stands_for_its_csv(copy):
    result = check(CLEVER, "--against", copy / "schedule.meta.json")
    assert result.exit_code == 0, result.output
    assert "schedule.csv: ok" in result.output and "schedule.h" not in result.output


@pytest.mark.slow
def test_old_csv_with_a_comment_line_gives_its_provenance(copy):
    digest = load_config(CLEVER).digest()
    (copy / "schedule.meta.json").unlink()
    csv = copy / "schedule.csv"
    csv.write_text(f"# tiltgain 0.0.9; config sha256 {digest}; CLEVER\n" + csv.read_text(),
                   encoding="utf-8")
    result = check(CLEVER, "--against", csv, "--tolerance")
    assert result.exit_code == 0, result.output
    assert "written by tiltgain 0.0.9" in result.output
    result = check(CLEVER, "--against", csv, "--set", "lateral.sigma_r=0.3", "--tolerance")
    assert result.exit_code == 1 and "the overrides differ" in result.output


def test_undecided_rows_are_exit_1(copy):
    result = check(CLEVER, "--against", copy, "--infeasible", "fail")
    assert result.exit_code == 1
    assert "no gain that meets the criterion" in result.output


@pytest.mark.slow
def test_update_rewrites_the_committed_files(copy, tmp_path):
    edit(copy / "schedule.csv", "\n30.0,8.33333,0.429538,", "\n30.0,8.33333,0.4305,")
    edit(copy / "schedule.meta.json", '"held": 2', '"held": 3')
    (copy / "schedule.json").unlink()
    result = check(CLEVER, "--against", copy, "--update")
    assert result.exit_code == 0, result.output
    for name in ("schedule.csv", "schedule.meta.json", "schedule.h"):
        assert (copy / name).read_bytes() == (TABLES / "clever" / name).read_bytes()
    assert not (copy / "schedule.json").exists()
    fresh = tmp_path / "new" / "tables"
    assert check(CLEVER, "--against", fresh, "--update", "-q").exit_code == 0
    assert sorted(p.name for p in fresh.glob("[!.]*")) == ["schedule.csv", "schedule.h",
                                                       "schedule.json", "schedule.meta.json"]
    assert check(CLEVER, "--against", fresh).exit_code == 0


def sweep_all_formats(out, *options):
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--out", str(out), "--no-plots",
                                      "-q", "--format", "csv,h,json,c,dcm,cdfx,a2l,mat",
                                      *options])
    assert result.exit_code == 0, result.output
    return out


MALFORMED = [
    ("schedule.json", '"K_dtheta": 0.275392', '"K_dtheta": ' + "1" * 4400, "schedule.json:"),
    ("schedule.json", '"K_dtheta": 0.275392', '"K_dtheta": 1e999', "out of range"),
    ("schedule.json", '"K_dtheta": 0.275392', '"K_dtheta": NaN', "not a number"),
    ("schedule.h", "#define CLEVER_STATUS_HELD 1U",
     "#define CLEVER_STATUS_HELD 1.5.5", "CLEVER_STATUS_HELD"),
    ("schedule.h", "0.275392f", "0.275_392f", "clever_k_dtheta"),
    ("schedule.h", "0.275392f", "nanf", "clever_k_dtheta"),
    ("schedule.csv", "\n30.0,8.33333,0.429538,", "\n30.0,8.33333,0.429_538,", "K_dtheta"),
    ("schedule.csv", "\n30.0,8.33333,0.429538,", "\n30.0,8.33333,inf,", "K_dtheta"),
    ("schedule.csv", "\n30.0,8.33333,0.429538,", "\n30.0,8.33333,-nan,", "K_dtheta"),
    ("schedule.dcm", "0.275392", "0x1p3", "not a number"),
    ("schedule.cdfx", "<V>0.275392</V>", "<V>1" + "0" * 50 + "</V>", "characters"),
    ("schedule.a2l", "clever_CM_RAD_PER_RAD 0.0 1.0", "clever_CM_RAD_PER_RAD 0.0 1_0",
     "not a number"),
    ("schedule.meta.json", '"settings": "--format', '"settings": "--frobnicate', "settings"),
]


@pytest.mark.parametrize("name, old, new, message", MALFORMED,
                         ids=[f"{m[0]}-{i}" for i, m in enumerate(MALFORMED)])
@pytest.mark.slow
def test_malformed_committed_table_is_exit_2_naming_file_line_and_column(copy, name, old, new,
                                                                         message):
    path = copy / name
    edit(path, old, new)
    text = path.read_text(encoding="utf-8")
    offset = text.index(new.strip("\n").split(",")[-2] if name == "schedule.csv" else new)
    line = text.count("\n", 0, offset) + 1
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 2, result.output
    lines = [t for t in result.output.splitlines() if t.strip()]
    assert len(lines) == 1, result.output                        # one line, no traceback
    assert f"{path}:{line}:" in lines[0], lines[0]
    assert message in lines[0]
    assert str(CLEVER) not in lines[0]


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
    from tiltgain.io.formats.provenance import TableSettings
    from tiltgain.io.formats.tables import FORMAT_FILES

    out = sweep_all_formats(tmp_path / "all", "--set", "lateral.sigma_r=0.3 m", "--nan-row",
                            "lowest", "--c-prefix", "cl_", "--cal-prefix", "ecu_")
    values = {fmt: extract_files(fmt, {n: (out / n).read_bytes() if n.endswith(".mat")
                                       else (out / n).read_text() for n in names}, fmt)
              for fmt, names in FORMAT_FILES.items()}
    digest = load_config(CLEVER).digest()
    k = column(out / "schedule.csv", "K_dtheta")
    status = column(out / "schedule.csv", "status")
    assert status["10.0"] == "held" and status["30.0"] == "ok"
    settings = TableSettings(formats=("csv", "h", "json", "c", "dcm", "cdfx", "a2l", "mat"),
                             nan_row="lowest", c_prefix="cl_", cal_prefix="ecu_")
    for fmt, v in values.items():
        assert v.digest == digest, fmt
        assert v.version == "0.1.0", fmt
        assert v.overrides == {"lateral.sigma_r": "0.3 m"}, fmt
        assert v.settings == settings, fmt
        if fmt == "a2l":   # the A2L describes the tables; its numbers are limits and sizes
            continue
        for speed in ("10.0", "30.0", "120.0"):
            assert v.rows[speed]["K_dtheta"] == pytest.approx(float(k[speed]), rel=1e-6), fmt
        if fmt in ("csv", "c", "dcm", "cdfx", "json", "mat"):
            assert v.rows["10.0"]["status_code"] == 1 and v.rows["30.0"]["status_code"] == 0, fmt
        if fmt in ("csv", "h", "json", "c", "mat"):
            assert v.rows["10.0"]["status"] == "held" and v.rows["30.0"]["status"] == "ok", fmt


def test_overrides_text_round_trip():
    from tiltgain.io.formats.provenance import overrides_text

    text = "lateral.sigma_r=0.3 m, sweep.band=0.01, 2, sweep.speeds=10,20"
    values = {"lateral.sigma_r": "0.3 m", "sweep.band": "0.01, 2", "sweep.speeds": "10,20"}
    assert parse_overrides(text) == values
    assert overrides_text(dict(reversed(values.items()))) == text     # sorted by key
    assert parse_overrides(overrides_text({})) == {} and overrides_text({}) == "none"
    assert overrides_text(None) == "(not recorded)"


def test_fallback_extractor_compares_every_number():
    a = "/* tiltgain 0.1.0; config sha256 " + "0" * 64 + " */\nK = 0.3918 1.5e-3 -2 0x10\n"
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
    for option in ("--against", "--tolerance", "--rtol", "--atol", "--report", "--update",
                   "--set", "--refine", "--nan-row", "--c-prefix", "--cal-prefix"):
        assert option in check_help


def test_config_digest_is_preferred_to_other_digests():
    digest = "a" * 64
    text = f"# tiltgain 0.2.0; file sha256 {'b' * 64}; config sha256 {digest}\nspeed_kmh,x\n1,2\n"
    assert extract("csv", text, "x").digest == digest
    assert extract("csv", text, "x").version == "0.2.0"


@pytest.mark.slow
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


@pytest.mark.slow
def test_the_csv_hash_in_the_sidecar_is_what_simulate_checks(copy):
    # the sidecar's table_sha256 (checked by simulate --schedule) is part of the sidecar: an
    # exact check fails on it like on any byte; with --tolerance it is not a value
    import json

    doc = json.loads((copy / "schedule.meta.json").read_text())
    assert "table_sha256" in doc
    doc["table_sha256"] = "0" * 64
    (copy / "schedule.meta.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    assert check(CLEVER, "--against", copy).exit_code == 1
    assert check(CLEVER, "--against", copy, "--tolerance").exit_code == 0


def test_line_differences_name_the_line_and_both_values():
    from tiltgain.io.formats.table_differences import line_differences

    a = "speed_kmh,K\n10.0,0.5\n20.0,0.25\n"
    b = "speed_kmh,K\n10.0,0.5\n20.0,0.26\n30.0,0.1\n"
    d = line_differences(a, b, "t.csv")
    assert [(x.line, x.values, x.where, x.columns) for x in d[:1]] == [
        (3, (("0.25", "0.26"),), "speed_kmh 20.0", ("K",))]
    assert d[1].committed is None and d[1].new == "30.0,0.1"
    assert line_differences("x = 1.5f;", "x = 1.50000012f;")[0].values == \
        (("1.5f", "1.50000012f"),)
    assert line_differences("a\n", "a\r\n")          # a line ending is a difference


# Settings lines, renamed files and line ends: edits that reproduce themselves when a table is
# written again with its own recorded settings, and readers that must not be fooled.
@pytest.mark.parametrize("name", ["schedule.h", "schedule.json", "schedule.dcm",
                                  "schedule.cdfx", "schedule.meta.json"])
@pytest.mark.parametrize("old, new", [("--max-rows 64", "--max-rows 65"),
                                      ("--check-step 1 ", "--check-step 2 ")])
@pytest.mark.slow
def test_an_edited_settings_line_of_one_table_fails(copy, name, old, new):
    """A folder is one sweep's tables: each is written again with the first table's settings,
    so a settings line edited in any one of them differs (exact by default)."""
    edit(copy / name, old, new)
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1, result.output
    assert "DIFFERS" in result.output and name in result.output


@pytest.mark.parametrize("old, new, option", [
    ("--nan-row highest", "--nan-row highesu", "--nan-row"),
    ("--format csv,h,json", "--format bogus,h", "--format"),
    ("--max-rows 64", "--max-rows 1", "--max-rows"),
    ("--check-step 1 ", "--check-step 0.01 ", "--check-step"),
])
def test_a_recorded_setting_no_sweep_accepts_is_exit_2_naming_file_and_line(copy, old, new,
                                                                             option):
    edit(copy / "schedule.h", old, new)
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 2, result.output
    lines = [t for t in result.output.splitlines() if t.strip()]
    assert len(lines) == 1 and f"{copy / 'schedule.h'}:2:" in lines[0], lines
    assert option in lines[0]


def test_a_table_file_by_another_name_is_the_one_checked_and_updated(copy, tmp_path):
    """check --against clever_gains.h reads that file (not schedule.h beside it), fails on an
    edit of it and --update rewrites it."""
    renamed = tmp_path / "clever_gains.h"
    renamed.write_bytes((copy / "schedule.h").read_bytes())
    assert check(CLEVER, "--against", renamed).exit_code == 0
    edit(renamed, "0.429538f", "0.999999f")
    shutil.copy(copy / "schedule.h", tmp_path / "schedule.h")   # an intact one beside it
    result = check(CLEVER, "--against", renamed)
    assert result.exit_code == 1, result.output
    assert str(renamed) in result.output
    assert check(CLEVER, "--against", renamed, "--update").exit_code == 0
    assert renamed.read_bytes() == (copy / "schedule.h").read_bytes()
    assert check(CLEVER, "--against", copy / ".tiltgain-manifest.json").exit_code == 2


@pytest.mark.parametrize("name", ["schedule.h", "schedule_cal.h", "schedule_cal.c",
                                  "schedule.dcm", "schedule.a2l"])
def test_crlf_line_ends_in_a_text_table_fail_as_a_difference(copy, name):
    """CRLF (a checkout with core.autocrlf) is read, and fails as the file's own difference."""
    path = copy / name
    path.write_bytes(path.read_bytes().replace(b"\n", b"\r\n"))
    result = check(CLEVER, "--against", copy)
    assert result.exit_code == 1, result.output
    main = copy / "schedule_cal.c" if name == "schedule_cal.h" else path   # the pair's table
    assert f"{main}: DIFFERS" in result.output
    assert f"{path}:1: committed '(CRLF line ends" in result.output


def test_an_error_in_the_c_pair_names_the_file_and_line_it_is_in():
    from tiltgain.errors import ConfigError
    from tiltgain.io.formats.table_readers import _in_pair

    src = "t/schedule_cal.c"
    header_lines = 60
    in_h = _in_pair(ConfigError(f"{src}:56:34", "X", "bad"), src, header_lines)
    in_c = _in_pair(ConfigError(f"{src}:75:3", "X", "bad"), src, header_lines)
    assert (in_h.source, in_c.source) == ("t/schedule_cal.h:56:34", f"{src}:15:3")


def test_mat_provenance_change_is_named_as_provenance_not_a_speed(tmp_path):
    """A MAT-file whose provenance differs (the ``extends:`` path recorded in its chain) is
    summed up as a provenance change naming the entry; no speed is claimed."""
    (tmp_path / "other").mkdir()
    (tmp_path / "variants").mkdir()
    shutil.copy(CLEVER, tmp_path / "other" / "clever.yaml")
    variant = tmp_path / "variants" / "heavier-driver.yaml"
    text = (ROOT / "configs" / "variants" / "heavier-driver.yaml").read_text(encoding="utf-8")
    variant.write_text(text.replace("extends: ../clever.yaml", "extends: ../other/clever.yaml"),
                       encoding="utf-8")
    result = check(variant, "--against", TABLES / "heavier-driver" / "schedule.mat")
    assert result.exit_code == 1, result.output
    lines = result.stdout.splitlines()
    assert lines[1] == "  provenance changed: chain{2}", lines[:3]
    assert "km/h" not in "\n".join(lines[:lines.index("details:")])
    assert "at provenance.chain{2}: value: committed \"../clever.yaml\", new " \
           "\"../other/clever.yaml\"" in result.stdout


def test_mat_value_change_names_the_speeds(tmp_path):
    """A MAT-file's changed values are summed up by the speeds of their rows, as a CSV's."""
    edited = tmp_path / "clever.yaml"
    edited.write_text(CLEVER.read_text(encoding="utf-8").replace("m: 408 kg", "m: 409 kg"),
                      encoding="utf-8")
    result = check(edited, "--against", TABLES / "clever" / "schedule.mat")
    assert result.exit_code == 1, result.output
    lines = result.stdout.splitlines()
    changed = next(line for line in lines if line.startswith("  values changed at "))
    assert changed.startswith("  values changed at 12 speeds (10.0-120.0 km/h): "), changed
    assert "K_dtheta.Table.Value" in changed and "(" not in changed.split(": ", 1)[1]
    assert not any(line.startswith("  provenance changed: ") for line in lines)  # stale


def test_a_changed_speed_grid_is_named_and_rows_compared_at_one_speed(tmp_path):
    """Another speed grid: the headline says the breakpoints changed, with the speeds added
    and removed; the details compare rows of the same speed only (never 30 with 40 because
    both are the first row), the others are only in one table."""
    table = tmp_path / "t"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--speeds", "30,60,90",
                                      "--no-plots", "-q", "--format", "csv", "--out",
                                      str(table)])
    assert result.exit_code == 0, result.output
    result = check(CLEVER, "--against", table, "--speeds", "40,70,100")
    assert result.exit_code == 1
    head = result.output.split("details:")[0]
    assert "the breakpoints changed: 3 speeds added (40.0, 70.0, 100.0 km/h); 3 speeds " \
        "removed (30.0, 60.0, 90.0 km/h)" in head, head
    assert "values changed" not in head                     # no speed in common
    assert "at speed_kmh" not in result.output
    csv_lines = [line for line in result.output.splitlines()
                 if re.match(r"\s+\S+schedule\.csv:\d+: ", line)]
    assert len(csv_lines) == 6 and all("only in the" in line for line in csv_lines)
    result = check(CLEVER, "--against", table, "--speeds", "30,60,75")
    assert result.exit_code == 1
    head = result.output.split("details:")[0]
    assert "the breakpoints changed: 1 speed added (75.0 km/h); 1 speed removed (90.0 km/h)" \
        in head, head
    rows = [line.split(": ", 1)[1] for line in result.output.splitlines()
            if re.match(r"\s+\S+schedule\.csv:\d+: ", line)]
    assert [r.split(",")[0] for r in rows] == ["only in the committed file: '90.0",
                                               "only in the new file: '75.0"], rows


def test_a_c_file_without_its_header_names_the_missing_header(tmp_path):
    """schedule_cal.c alone: V* lives in schedule_cal.h, which is missing; the check says so
    (naming the file), not that the table was written before tiltgain recorded V*."""
    table = tmp_path / "t"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--speeds", "20,30,60",
                                      "--no-plots", "-q", "--format", "c", "--out",
                                      str(table)])
    assert result.exit_code == 0, result.output
    (table / "schedule_cal.h").unlink()
    result = check(CLEVER, "--against", table, "--speeds", "20,30,60")
    assert result.exit_code == 1, result.output
    assert "V* is not in the committed table's files present: schedule_cal.h is missing; " \
        "the new table has V* = " in result.output, result.output
    assert "written before tiltgain recorded" not in result.output
