"""Tables and plots: formats, the C header, determinism, all-or-nothing output, golden files."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from tiltgain.config import Override
from tiltgain.design.sweep import COLUMNS, sweep
from tiltgain.io.formats.c_header import header_only as schedule_header
from tiltgain.io.formats.schedule_files import schedule_csv, schedule_json, schedule_meta_json
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.io.staging import staged_output

GOLDEN = Path(__file__).parent / "golden"


def read_csv(text: str) -> list[dict]:
    assert not text.startswith("#")
    return list(csv.DictReader(io.StringIO(text)))


def test_csv_has_the_columns_units_doc_and_sidecar(schedule):
    rows = read_csv(schedule_csv(schedule))
    meta = json.loads(schedule_meta_json(schedule))
    assert meta["config_sha256"] == schedule.config.digest()
    assert f"config sha256 {schedule.config.digest()}" in meta["summary"]
    assert meta["table"] == "schedule.csv" and meta["columns"]["K_dtheta"] == "rad/rad"
    required = ["speed_kmh", "speed_ms", "K_dtheta", "K_delta_d", "K_theta_d", "status",
                "ay_peak_rise_db", "ay_peak_freq_hz", "dfz_peak_dtc", "dfz_peak",
                "dfz_peak_freq_hz"]
    assert list(rows[0]) == [*COLUMNS[:6], "status_code", *COLUMNS[6:]]
    assert {r["status_code"] for r in rows} == {"0", "1"}
    assert set(required) <= set(rows[0])
    assert [float(r["speed_kmh"]) for r in rows] == list(range(10, 121, 10))
    assert {r["status"] for r in rows} == {"ok", "held"}
    doc = (Path(__file__).parents[1] / "docs" / "outputs.md").read_text(encoding="utf-8")
    for column in COLUMNS:
        assert f"`{column}`" in doc, f"docs/outputs.md does not describe {column}"


def test_json_matches_csv_and_carries_the_parameters(schedule):
    doc = json.loads(schedule_json(schedule))
    rows = read_csv(schedule_csv(schedule))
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


def test_same_inputs_give_byte_identical_tables(clever_path, schedule):
    again = sweep(load_config(clever_path))
    for writer in (schedule_csv, schedule_header, schedule_json, schedule_meta_json):
        assert writer(again) == writer(schedule)


def test_header_matches_the_csv_values(schedule):
    text = schedule_header(schedule)
    rows = read_csv(schedule_csv(schedule))
    line = next(t for t in text.splitlines() if "tiltgain_k_dtheta[TILTGAIN_N]" in t)
    values = [float(x.strip().rstrip("f")) for x in line.split("{")[1].split("}")[0].split(",")]
    assert values == [float(r["K_dtheta"]) for r in rows]
    assert "#define TILTGAIN_ALL_OK 0" in text   # 10 and 20 km/h are held


def test_staged_output_publishes_all_or_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError):
        with staged_output(out) as stage:
            (stage / "schedule.csv").write_text("half")
            raise RuntimeError("writer failed")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []        # no staging directory left behind
    with staged_output(out) as stage:
        (stage / "schedule.csv").write_text("one")
        (stage / "bode_010kmh.png").write_text("a plot of this run")
    assert (out / "schedule.csv").read_text() == "one"
    with pytest.raises(RuntimeError):
        with staged_output(out) as stage:
            (stage / "schedule.csv").write_text("two")
            raise RuntimeError
    assert (out / "schedule.csv").read_text() == "one"
    with staged_output(out) as stage:
        (stage / "schedule.csv").write_text("three")
    assert (out / "schedule.csv").read_text() == "three"
    assert not (out / "bode_010kmh.png").exists()        # every file of a folder is from one run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("law", ["compensated", "kinematic"])
def test_golden_schedule(clever_path, law):
    """Regenerate with the commands in tests/golden/README.md after a deliberate change."""
    golden = (GOLDEN / law / "schedule.csv").read_text(encoding="utf-8")
    g_meta = json.loads((GOLDEN / law / "schedule.meta.json").read_text(encoding="utf-8"))
    given = [Override("controller.steer_demand", law, "--steer-demand")]
    if law == "kinematic":   # the paper's law on the paper's design servo (eq 57)
        given.append(Override("hydraulics.actuator", "first-order", "--actuator"))
    cfg = load_config(clever_path, given)
    sched = sweep(cfg)
    rows = read_csv(schedule_csv(sched))
    g_rows = read_csv(golden)
    assert cfg.digest() == g_meta["config_sha256"], \
        "the vehicle file changed: regenerate the golden files (tests/golden/README.md)"
    assert g_meta["overrides"] == ({} if law == "compensated"
                                   else {"controller.steer_demand": "kinematic",
                                         "hydraulics.actuator": "first-order"})
    assert len(rows) == len(g_rows)
    for row, g_row in zip(rows, g_rows, strict=True):
        assert row["status"] == g_row["status"]
        for key in COLUMNS:
            if key != "status":
                assert float(row[key]) == pytest.approx(float(g_row[key]), rel=2e-5, abs=2e-6), \
                    (row["speed_kmh"], key)
