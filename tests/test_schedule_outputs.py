"""Issue 9: rows that are decisions, plain CSV, one digest per vehicle file, calibration
formats (DCM, CDFX, A2L) and the check between breakpoints."""

from __future__ import annotations

import csv
import io
import json
import re
import struct
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.between import interpolated_rise
from tiltgain.design.brute_force import closed_loop_ay, criterion_excess_db
from tiltgain.design.sweep import frequency_grid, sweep
from tiltgain.io.formats.schedule_files import schedule_csv, schedule_json, schedule_meta_json
from tiltgain.io.inputs.schedule_file import read_schedule_csv
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.closed_loop import vehicle_response
from tiltgain.linear.controller import GainTable, controller_gains

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"





@pytest.fixture(scope="module")
def uneven():
    """Breakpoints that are not evenly spaced (as --refine or a hand-picked list gives)."""
    return sweep(load_config(CLEVER, [Override("sweep.speeds", "10, 25, 30, 47.5, 80, 118")]))


# ---------------------------------------------------------------------------------------------
# 1. Every row is a decision.

def test_default_holds_the_low_speed_rows_at_the_gain_at_v_star(schedule, golden):
    rows = {r.speed_kmh: r for r in schedule.rows}
    k_max = schedule.config.sweep.k_max
    star = schedule.boundary
    assert star is not None and star.infeasible_side == "below"
    assert star.speed_kmh == golden["clever_v_star_kmh"].approx()
    assert star.gain == golden["clever_k_star"].approx()
    assert rows[10].status == rows[20].status == "held"
    assert rows[10].K_dtheta == rows[20].K_dtheta == star.gain   # not the 30 km/h gain
    assert rows[30].status == "ok"
    assert all(r.K_dtheta < k_max * (1 - 1e-6) for r in schedule.rows)      # no k_max row
    # The remaining excess is that of the held gain, computed independently (python-control).
    cfg = schedule.config
    for kmh in (10, 20):
        excess = python_control_excess(cfg, rows[kmh].speed_ms, rows[kmh].K_dtheta,
                                       schedule.freq_hz)
        assert rows[kmh].criterion_excess_db == pytest.approx(excess, abs=1e-5)
        assert rows[kmh].criterion_excess_db == golden[f"clever_excess_{kmh}kmh_db"].approx()
        assert excess > 0.1
    assert any("10 km/h: held" in text and "V* =" in text for text in schedule.reports)


def python_control_excess(cfg, speed, gain, freq):
    """The criterion's excess [dB] at ``gain`` from python-control (independent of the core)."""
    h, steady = closed_loop_ay(cfg, speed, gain, freq)
    return criterion_excess_db(cfg.sweep.criterion, h, steady, cfg.sweep.tol)


def test_no_k_max_row_in_any_table(schedule, golden):
    k30, k_star = golden["clever_k_dtheta_30kmh"], golden["clever_k_star"]
    doc = json.loads(schedule_json(schedule))
    assert {r["status"] for r in doc["rows"]} == {"ok", "held"}
    assert max(r["K_dtheta"] for r in doc["rows"]) == k_star.approx()     # below k_max = 1
    csv_rows = list(csv.DictReader(io.StringIO(schedule_csv(schedule))))
    assert [r["status"] for r in csv_rows[:3]] == ["held", "held", "ok"]
    assert csv_rows[0]["K_dtheta"] == csv_rows[1]["K_dtheta"] == f"{k_star.value:.6g}"
    assert csv_rows[2]["K_dtheta"] == f"{k30.value:.6g}"
    # Independent: python-control's closed loop meets the criterion at the golden gain and
    # misses it 1e-4 below, so it is the minimum gain to 1e-4.
    v30 = 30 / 3.6
    assert python_control_excess(schedule.config, v30, k30.value, schedule.freq_hz) <= 1e-5
    assert python_control_excess(schedule.config, v30, k30.value - 1e-4, schedule.freq_hz) > 0


def test_least_rise_is_todays_gain_and_says_so(golden):
    sched = sweep(load_config(CLEVER, [Override("sweep.infeasible", "least-rise")]))
    rows = {r.speed_kmh: r for r in sched.rows}
    k20 = golden["clever_least_rise_20kmh"]
    assert rows[10].status == "least-rise" and rows[10].K_dtheta == pytest.approx(1.0)
    assert rows[20].status == "least-rise" and rows[20].K_dtheta == k20.approx()
    assert rows[30].status == "ok"
    # Independent: python-control finds no smaller worst rise 2e-3 either side.
    at = [python_control_excess(sched.config, rows[20].speed_ms, k, sched.freq_hz)
          for k in (k20.value - 2e-3, k20.value, k20.value + 2e-3)]
    assert at[1] <= min(at[0], at[2]) + 1e-9


def test_fail_exits_1_and_writes_nothing(cli, tmp_path):
    out = tmp_path / "never"
    result = cli("sweep", CLEVER, "--out", out, "--infeasible", "fail", "--no-plots")
    assert result.exit_code == 1, result.output
    assert "no table written" in result.output and "infeasible" in result.output
    assert not out.exists()
    fine = cli("sweep", CLEVER, "--out", out, "--infeasible", "fail", "--no-plots",
                  "--speeds", "30:120:30", "-q")
    assert fine.exit_code == 0, fine.output


def test_hold_with_nothing_to_hold_fails_too(cli, tmp_path):
    """The kinematic law on the coupled servo meets the criterion at no speed from 5 to
    400 km/h (docs/model.md): there is no gain to hold (a grid that is merely all below V*
    holds at K*: tests/test_boundary.py)."""
    result = cli("sweep", CLEVER, "--out", tmp_path / "o", "--speeds", "10,20",
                 "--steer-demand", "kinematic", "--no-plots")
    assert result.exit_code == 1
    assert "no speed meets the criterion" in result.output
    assert not (tmp_path / "o").exists()


def test_terminal_table_shows_status_and_the_check(cli, tmp_path, golden):
    result = cli("sweep", CLEVER, "--out", tmp_path / "o", "--no-plots")
    assert result.exit_code == 0, result.output
    k_star, excess = golden["clever_k_star"].value, golden["clever_excess_10kmh_db"].value
    assert re.search(rf"\n\s+10\s+{k_star:.4f}\s+held\s+{excess:.2f}".rstrip("0") + r"\d*",
                     result.output) or re.search(
        rf"\n\s+10\s+{k_star:.4f}\s+held\s+{excess - 5e-4:.3f}", result.output)
    assert "between breakpoints (every 1 km/h)" in result.output


# ---------------------------------------------------------------------------------------------
# 4. Tables any reader loads with its defaults.

def test_schedule_reader_takes_provenance_from_the_sidecar_or_old_comment(schedule, tmp_path):
    new = tmp_path / "new" / "schedule.csv"
    new.parent.mkdir()
    new.write_text(schedule_csv(schedule), encoding="utf-8")
    (new.parent / "schedule.meta.json").write_text(schedule_meta_json(schedule),
                                                  encoding="utf-8")
    table = read_schedule_csv(new)
    assert schedule.config.digest() in table.provenance
    assert table.status[:3] == ("held", "held", "ok")
    old = tmp_path / "old.csv"
    old.write_text("# tiltgain 0.1.0; config sha256 abc; old\n" + schedule_csv(schedule),
                   encoding="utf-8")
    again = read_schedule_csv(old)
    assert again.provenance.startswith("tiltgain 0.1.0; config sha256 abc")
    np.testing.assert_array_equal(again.K_dtheta, table.K_dtheta)
    bare = tmp_path / "bare.csv"
    bare.write_text(schedule_csv(schedule), encoding="utf-8")
    assert read_schedule_csv(bare).provenance == ""


# ---------------------------------------------------------------------------------------------
# 5. One digest per vehicle file.

def _png_text(path: Path) -> dict[str, str]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    out, pos = {}, 8
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"tEXt":
            key, _, value = body.partition(b"\0")
            out[key.decode("latin-1")] = value.decode("latin-1")
        pos += 12 + length
    return out


@pytest.mark.slow  # a sweep and a bode with plots: about 2.5 s
def test_sweep_and_bode_write_the_same_digest(cli, tmp_path):
    assert cli("sweep", CLEVER, "--out", tmp_path / "s", "-q", "--speeds", "30,60"
                  ).exit_code == 0
    assert cli("bode", CLEVER, "--speed", 30, "--out", tmp_path / "b").exit_code == 0
    digest = load_config(CLEVER).digest()
    doc = json.loads((tmp_path / "s" / "schedule.json").read_text())
    meta = json.loads((tmp_path / "s" / "schedule.meta.json").read_text())
    assert doc["config_sha256"] == meta["config_sha256"] == digest
    assert doc["overrides"] == {"sweep.speeds": "30,60"}
    bode_meta = json.loads((tmp_path / "b" / "bode.meta.json").read_text())
    assert bode_meta["config_sha256"] == digest
    assert f"config sha256 {digest};" in bode_meta["summary"]
    assert "overrides" not in bode_meta["summary"]   # --speed is the speed, not an override
    assert f'#define CLEVER_CONFIG_SHA256 "{digest}"' in (tmp_path / "s" / "schedule.h"
                                                         ).read_text()
    # PNGs carry it in their text chunks, and stay byte-identical between runs.
    for png in [tmp_path / "b" / "bode.png", tmp_path / "s" / "schedule.png",
                tmp_path / "s" / "bode_030kmh.png"]:
        text = _png_text(png)
        assert text["Source"] == f"config sha256 {digest}", png
        assert text["Software"].startswith("tiltgain ")
    assert cli("sweep", CLEVER, "--out", tmp_path / "s2", "-q", "--speeds", "30,60"
                  ).exit_code == 0
    for name in ("schedule.png", "bode_060kmh.png", "schedule.csv", "schedule.meta.json"):
        assert (tmp_path / "s" / name).read_bytes() == (tmp_path / "s2" / name).read_bytes()


# ---------------------------------------------------------------------------------------------
# 3. Calibration formats (read by their validators in test_calibration_formats.py).

@pytest.mark.slow
def test_sweep_writes_the_calibration_formats(cli, tmp_path):
    out = tmp_path / "cal"
    result = cli("sweep", CLEVER, "--out", out, "--format", "c,dcm,cdfx,a2l", "--no-plots",
                    "--cal-prefix", "SDTC_", "-q")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.glob("[!.]*")) == ["schedule.a2l", "schedule.cdfx",
                                                     "schedule.dcm", "schedule_cal.c",
                                                     "schedule_cal.h"]
    assert "GRUPPENKENNLINIE SDTC_k_dtheta 12" in (out / "schedule.dcm").read_text()
    # the C symbols take the C prefix, by default from the vehicle file's name
    assert "clever_k_dtheta_at(" in (out / "schedule_cal.h").read_text()
    assert 'SYMBOL_LINK "clever_k_dtheta" 0' in (out / "schedule.a2l").read_text()
    for option, value in (("--cal-prefix", "9x"), ("--c-prefix", "_x_"), ("--c-prefix", "x"),
                          ("--c-prefix", "a" * 17 + "_")):
        bad = cli("sweep", CLEVER, "--out", tmp_path / "x", option, value)
        assert bad.exit_code == 2 and option in bad.output, (option, value)


# ---------------------------------------------------------------------------------------------
# 6. Between breakpoints.

def test_interpolated_rise_agrees_with_the_sweeps_response():
    """With a table holding the law's gains at a speed, the check's closed loop (built from
    the plant with the table's Kδd, Kθd) equals vehicle_response there, at any speed."""
    cfg = load_config(CLEVER)
    s = cfg.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    for speed in (9.0, 13.7, 30.1):
        g = controller_gains(cfg.vehicle, speed, 0.2)  # the law's Kδd at that gain
        table = GainTable(speeds=np.array([speed - 1, speed + 1]),
                          K_dtheta=np.array([0.2, 0.2]), K_delta_d=np.full(2, g.K_delta_d),
                          K_theta_d=np.full(2, g.K_theta_d), status=("ok", "ok"))
        rise, steady = interpolated_rise(cfg, table, speed, freq)
        r = vehicle_response(cfg.vehicle, speed, freq)
        assert steady == pytest.approx(r.steady(0.2)[0], rel=1e-12)
        assert rise == pytest.approx(criterion_excess_db(s.criterion, r.ay(0.2), r.steady(0.2)[0],
                                                         0.0), abs=1e-9)


def test_check_runs_by_default_and_is_in_the_json(schedule, tmp_path, golden):
    check = schedule.check
    assert check is not None and check.step_kmh == 1.0
    assert len(check.speeds_kmh) == 111
    doc = json.loads(schedule_json(schedule))["between_breakpoints"]
    assert doc["worst_speed_kmh"] == 10.0                     # the held row
    excess = golden["clever_excess_10kmh_db"]
    assert doc["worst_excess_db"] == excess.approx()
    # Independent: python-control at 10 km/h with the held gain (K*) as the table writes it.
    held = golden["clever_k_star"].value
    assert python_control_excess(schedule.config, 10 / 3.6, held, schedule.freq_hz) == \
        pytest.approx(excess.value, abs=excess.tolerance)
    assert doc["passes"] is True
    assert doc["worst_excess_between_ok_rows_db"] <= 1e-3
    # At the breakpoints the check reproduces the rows' own excess.
    for row in schedule.rows:
        k = int(np.argmin(np.abs(check.speeds_kmh - row.speed_kmh)))
        assert check.rise_db[k] == pytest.approx(row.criterion_excess_db, abs=1e-4)


@pytest.mark.slow
def test_refine_adds_breakpoints_until_the_interpolation_passes(cli, tmp_path):
    cfg = load_config(CLEVER, [Override("sweep.criterion", "monotone"),
                               Override("sweep.speeds", "30,120"),
                               Override("hydraulics.actuator", "first-order")])
    coarse = sweep(cfg)
    assert not coarse.check.passes
    refined = sweep(cfg, refine=True, max_rows=20)
    assert refined.check.passes and 2 < len(refined.rows) <= 20
    speeds = [r.speed_kmh for r in refined.rows]
    assert speeds == sorted(speeds) and set(refined.check.added_kmh) <= set(speeds)
    assert all(r.status == "ok" for r in refined.rows)
    bounded = sweep(cfg, refine=True, max_rows=3)
    assert len(bounded.rows) == 3 and not bounded.check.passes
    result = cli("sweep", CLEVER, "--out", tmp_path / "r", "--no-plots", "--criterion",
                    "monotone", "--speeds", "30,120", "--refine", "--max-rows", "20",
                    "--format", "json,h,dcm", "--actuator", "first-order")
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "r" / "schedule.json").read_text())
    assert doc["between_breakpoints"]["passes"] is True
    assert len(doc["rows"]) == len(refined.rows)
    assert "--refine added" in result.output
