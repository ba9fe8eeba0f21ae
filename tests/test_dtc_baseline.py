"""DTC is the paper's DTC: mechanical steering δf = Rw·δw (eq 6, kinematic law), Kδθ = 0.

And the two models share one tilt loop (docs/tilt-loop.md).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.bode import bode_data, line_label, with_dtc
from tiltgain.design.sweep import DTC_LAW, sweep
from tiltgain.io.formats.schedule_files import schedule_json, schedule_meta_json
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.closed_loop import vehicle_response
from tiltgain.linear.controller import demand_gains, lateral_acceleration_demand
from tiltgain.linear.tilt_actuator import tilt_time_constant
from tiltgain.nonlinear.compare import compare_models
from tiltgain.nonlinear.hydraulics import null_flow_gain

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"

PAPER = CLEVER.parent / "clever-paper.yaml"
DTC_COLUMNS = ("ay_peak_rise_dtc_db", "ay_peak_freq_dtc_hz", "dfz_peak_dtc",
               "dfz_peak_freq_dtc_hz")
V30 = 30 / 3.6


def test_kinematic_law_is_mechanical_steering(clever):
    """Eq 5 then eq 6: δd = L·ayd/V² = Rw·δw at every speed."""
    v = clever.vehicle
    for speed in (2.0, 8.3, 33.3):
        delta_w = 0.3
        ayd = float(lateral_acceleration_demand(delta_w, speed, v))
        delta_d = demand_gains(v, speed, DTC_LAW).K_delta_d * ayd
        assert delta_d == pytest.approx(v.controller.R_w * delta_w, rel=1e-12)


@pytest.mark.slow
def test_dtc_columns_do_not_depend_on_the_schedules_law(clever, variant):
    # the same vehicle and servo (the DTC columns are the file's servo under the paper's law)
    kinematic = variant(**{"controller.steer_demand": "kinematic"})
    compensated, paper_law = sweep(clever), sweep(kinematic)
    for a, b in zip(compensated.rows, paper_law.rows, strict=True):
        for key in DTC_COLUMNS:
            assert getattr(a, key) == getattr(b, key), (a.speed_kmh, key)


@pytest.mark.slow
def test_dtc_columns_equal_the_bode_of_the_kinematic_law_at_gain_0(clever):
    """`tiltgain sweep` reports what `tiltgain bode --gain 0 --steer-demand kinematic` shows."""
    row = next(r for r in sweep(clever).rows if r.speed_kmh == 30)
    kin = load_config(CLEVER, [Override("controller.steer_demand", "kinematic")])
    schedule = sweep(kin)
    freq = schedule.freq_hz
    data = bode_data(kin, V30, (0.0,), freq)
    dfz = np.abs(data.dfz[0])
    assert row.dfz_peak_dtc == pytest.approx(float(dfz.max()), rel=1e-12)
    assert row.dfz_peak_freq_dtc_hz == pytest.approx(float(freq[np.argmax(dfz)]), rel=1e-12)
    # DTC is Kδθ = 0: the steady state there (on the coupled servo a row's steady state is at
    # its own gain)
    steady = vehicle_response(kin.vehicle, V30, freq).ay_steady
    mag = data.magnitude_db(data.ay[0])
    assert row.ay_peak_rise_dtc_db == pytest.approx(
        float(mag.max()) - 20 * math.log10(abs(steady)), abs=1e-6)
    assert row.ay_peak_freq_dtc_hz == pytest.approx(float(freq[np.argmax(mag)]), rel=1e-12)


def test_outputs_name_the_laws(clever):
    schedule = sweep(clever)
    comment = json.loads(schedule_meta_json(schedule))["summary"]
    assert "steer demand compensated" in comment
    assert "dtc columns: steer demand kinematic, K_dtheta 0" in comment
    doc = json.loads(schedule_json(schedule))
    assert doc["steer_demand"] == "compensated"
    assert doc["dtc"]["steer_demand"] == "kinematic" and doc["dtc"]["K_dtheta"] == 0


def test_bode_lines_name_what_they_are(clever):
    assert line_label(0.0, "kinematic").startswith("DTC")
    assert "no tilt-error feedback" in line_label(0.0, "compensated")
    assert "DTC" not in line_label(0.0, "compensated")
    data = with_dtc(clever, bode_data(clever, V30, (0.0, 0.39)))
    assert data.labels[0].startswith("DTC") and len(data.gains) == 3
    assert "no tilt-error feedback" in data.labels[1]


# --------------------------------------------------------------------------------------------
# One tilt loop in both models.


@pytest.mark.parametrize("path, tau", [(CLEVER, 0.2537), (PAPER, 0.23)])
def test_linear_flow_gain_is_the_valves_at_rest(path, tau):
    """Kq is the valve's at rest in both files; τ is the default's 0.254 s and the paper
    preset's calibrated 0.23 s (docs/scripts/calibrate_preset.py, docs/presets.md)."""
    cfg = load_config(path)
    h = cfg.vehicle.hydraulics
    assert h.K_q == pytest.approx(null_flow_gain(h, cfg.vehicle.nonlinear.orifice_transition),
                                  rel=1e-3)
    assert tilt_time_constant(h) == pytest.approx(tau, rel=1e-3)
    assert not any("K_q" in note for note in cfg.notes)


def test_a_flow_gain_off_the_valves_is_noted():
    cfg = load_config(CLEVER, [Override("hydraulics.K_q", "5.505e-4")])
    assert any("hydraulics.K_q" in note and "1.93x" in note for note in cfg.notes)


@pytest.mark.slow
def test_small_signal_tilt_lag_of_the_valve_is_eq_57s():
    """±1° tilt chirp, loaded actuator: the best first-order lag is eq 57's τ within 5 %;
    with the linear model's unloaded actuator within 1 %."""
    cfg = load_config(CLEVER)
    fit = compare_models(cfg, V30, tilt_amplitude=math.radians(1.0), length=10.0).tilt_fit
    assert fit.tau_best == pytest.approx(fit.tau_eq57, rel=0.05)
    unloaded = load_config(CLEVER, [Override("nonlinear.actuator_load", "none")])
    fit = compare_models(unloaded, V30).tilt_fit
    assert fit.tau_best == pytest.approx(fit.tau_eq57, rel=0.01)
