"""Tables and plots: formats, the C header, determinism, all-or-nothing output, golden files."""

from __future__ import annotations

import csv
import io
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.sweep import COLUMNS, sweep
from tiltgain.io.staging import staged_output
from tiltgain.io.tables import schedule_csv, schedule_header, schedule_json
from tiltgain.io.vehicle_file import load_config

from .conftest import CLEVER

GOLDEN = Path(__file__).parent / "golden"


@pytest.fixture(scope="module")
def schedule():
    return sweep(load_config(CLEVER))


def read_csv(text: str) -> tuple[str, list[dict]]:
    lines = text.splitlines()
    assert lines[0].startswith("# tiltgain ")
    return lines[0], list(csv.DictReader(io.StringIO("\n".join(lines[1:]))))


def test_csv_has_the_columns_units_doc_and_comment(schedule):
    comment, rows = read_csv(schedule_csv(schedule))
    assert f"config sha256 {schedule.config.digest()}" in comment
    required = ["speed_kmh", "speed_ms", "K_dtheta", "K_delta_d", "K_theta_d", "status",
                "ay_peak_rise_db", "ay_peak_freq_hz", "dfz_peak_dtc", "dfz_peak",
                "dfz_peak_freq_hz"]
    assert list(rows[0]) == list(COLUMNS)
    assert set(required) <= set(rows[0])
    assert [float(r["speed_kmh"]) for r in rows] == list(range(10, 121, 10))
    assert {r["status"] for r in rows} <= {"ok", "infeasible"}
    doc = (Path(__file__).parents[1] / "docs" / "outputs.md").read_text(encoding="utf-8")
    for column in COLUMNS:
        assert f"`{column}`" in doc, f"docs/outputs.md does not describe {column}"


def test_json_matches_csv_and_carries_the_parameters(schedule):
    doc = json.loads(schedule_json(schedule))
    _, rows = read_csv(schedule_csv(schedule))
    assert len(doc["rows"]) == len(rows)
    for j, c in zip(doc["rows"], rows, strict=True):
        assert j["status"] == c["status"]
        for key in COLUMNS:
            if key != "status":
                assert j[key] == pytest.approx(float(c[key]), rel=1e-12)
    assert doc["parameters"]["lateral"]["a"] == {"value": 1.56, "unit": "m"}
    assert doc["parameters"]["sweep"]["criterion"]["value"] == "no-rise"
    assert "lateral.sigma_f" in doc["assumptions"]
    assert doc["config_sha256"] == schedule.config.digest()


def test_same_inputs_give_byte_identical_tables(schedule):
    again = sweep(load_config(CLEVER))
    for writer in (schedule_csv, schedule_header, schedule_json):
        assert writer(again) == writer(schedule)


C_PROGRAM = r"""
#include <stdio.h>
#include "schedule.h"
#include "schedule.h"   /* the include guard must make this harmless */
int main(void)
{
    float v;
    while (scanf("%f", &v) == 1) {
        printf("%.9g %.9g %.9g\n", (double)tiltgain_k_dtheta_at(v),
               (double)tiltgain_k_delta_d_at(v), (double)tiltgain_k_theta_d_at(v));
    }
    return TILTGAIN_N > 0 ? 0 : 1;
}
"""

GCC = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]


@pytest.fixture(scope="module")
def gcc():
    path = shutil.which("gcc")
    if path is None:
        pytest.skip("gcc is not installed")
    return path


def test_c_header_compiles_and_interpolates_like_python(schedule, tmp_path, gcc):
    (tmp_path / "schedule.h").write_text(schedule_header(schedule), encoding="utf-8")
    (tmp_path / "main.c").write_text(C_PROGRAM, encoding="utf-8")
    # A unit that includes the header and uses nothing must compile warning-free too.
    (tmp_path / "unused.c").write_text('#include "schedule.h"\nint unused_unit;\n',
                                       encoding="utf-8")
    subprocess.run([*GCC, "-c", "unused.c", "-o", "unused.o"], cwd=tmp_path, check=True)
    subprocess.run([*GCC, "main.c", "-o", "main"], cwd=tmp_path, check=True)
    speeds = [0.0, 5.0, 10.0, 15.0, 33.3, 60.0, 119.9, 120.0, 200.0, float("nan")]
    proc = subprocess.run([str(tmp_path / "main")], input=" ".join(map(str, speeds)),
                          capture_output=True, text=True, check=True)
    got = np.array([[float(x) for x in line.split()] for line in proc.stdout.splitlines()])
    table = {name: np.array([float(np.float32(float(getattr(r, attr)))) for r in schedule.rows])
             for name, attr in (("v", "speed_kmh"), ("k", "K_dtheta"), ("d", "K_delta_d"),
                                ("t", "K_theta_d"))}
    for i, v in enumerate(speeds):
        vv = table["v"][0] if v != v else v            # NaN gives the first row
        for j, key in enumerate("kdt"):
            expected = np.interp(vv, table["v"], table[key])
            assert got[i, j] == pytest.approx(expected, rel=1e-5), (v, key)


def test_header_matches_the_csv_values(schedule):
    text = schedule_header(schedule)
    _, rows = read_csv(schedule_csv(schedule))
    line = next(t for t in text.splitlines() if "tiltgain_k_dtheta[TILTGAIN_N]" in t)
    values = [float(x.strip().rstrip("f")) for x in line.split("{")[1].split("}")[0].split(",")]
    assert values == [float(r["K_dtheta"]) for r in rows]
    assert "#define TILTGAIN_ALL_OK 0" in text   # 10 and 20 km/h are infeasible


def test_staged_output_publishes_all_or_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError):
        with staged_output(out) as stage:
            (stage / "a.csv").write_text("half")
            raise RuntimeError("writer failed")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []        # no staging directory left behind
    with staged_output(out) as stage:
        (stage / "a.csv").write_text("one")
    assert (out / "a.csv").read_text() == "one"
    (out / "old.txt").write_text("a file of an earlier run")
    with pytest.raises(RuntimeError):
        with staged_output(out) as stage:
            (stage / "a.csv").write_text("two")
            raise RuntimeError
    assert (out / "a.csv").read_text() == "one"
    with staged_output(out) as stage:
        (stage / "a.csv").write_text("three")
    assert (out / "a.csv").read_text() == "three"
    assert not (out / "old.txt").exists()        # every file of a folder is from one run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("law", ["compensated", "kinematic"])
def test_golden_schedule(law):
    """Regenerate with the commands in tests/golden/README.md after a deliberate change."""
    golden = (GOLDEN / law / "schedule.csv").read_text(encoding="utf-8")
    cfg = load_config(CLEVER, [Override("controller.steer_demand", law, "--steer-demand")])
    comment, rows = read_csv(schedule_csv(sweep(cfg)))
    g_comment, g_rows = read_csv(golden)
    assert comment.split("; ", 2)[1] == g_comment.split("; ", 2)[1], \
        "the vehicle file changed: regenerate the golden files (tests/golden/README.md)"
    assert len(rows) == len(g_rows)
    for row, g_row in zip(rows, g_rows, strict=True):
        assert row["status"] == g_row["status"]
        for key in COLUMNS:
            if key != "status":
                assert float(row[key]) == pytest.approx(float(g_row[key]), rel=2e-5, abs=2e-6), \
                    (row["speed_kmh"], key)
