"""`tiltgain simulate` and `tiltgain compare-models` through the command line."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from tiltgain.io.reports.simulation_files import TIMESERIES_COLUMNS

MANOEUVRES = Path(__file__).resolve().parents[1] / "configs" / "manoeuvres"



@pytest.fixture(scope="module")
def schedule_csv(clever_path, cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    assert cli("sweep", clever_path, "--out", out, "--format", "csv", "--no-plots", "-q"
               ).exit_code == 0
    return out / "schedule.csv"


@pytest.mark.slow
def test_simulate_writes_timeseries_metrics_and_plot(clever_path, cli, tmp_path, schedule_csv,
                                                     golden):
    out = tmp_path / "sim"
    result = cli("simulate", clever_path, MANOEUVRES / "ramp-step-ayd.yaml", "--speed", 30,
                 "--schedule", schedule_csv, "--gain", 0, "--out", out)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.glob("[!.]*")) == ["metrics.json", "simulation.png",
                                                      "timeseries.csv", "timeseries.meta.json"]
    meta = json.loads((out / "timeseries.meta.json").read_text())
    assert meta["columns"] == dict(TIMESERIES_COLUMNS) and meta["runs"] == 2
    doc = json.loads((out / "metrics.json").read_text())
    labels = [r["label"] for r in doc["runs"]]
    k30 = golden["clever_k_dtheta_30kmh"].value
    assert labels == [f"schedule: K_dtheta = {k30:.4f}", "K_dtheta = 0"]
    assert doc["runs"][0]["k_dtheta"] == pytest.approx(k30, rel=1e-5)
    assert set(doc["units"]) == set(doc["runs"][0])
    text = (out / "timeseries.csv").read_text()
    assert not text.startswith("#")
    rows = list(csv.DictReader(io.StringIO(text)))
    assert list(rows[0]) == list(TIMESERIES_COLUMNS)
    assert {r["run"] for r in rows} == {"1", "2"}
    per_run = {k: sum(r["run"] == k for r in rows) for k in ("1", "2")}
    assert per_run["1"] == 4 * 200 + 1             # 4 s at 200 Hz
    # Kδθ = 0 under the compensated law rolls over on this 4 m/s² ramp-step: its rows stop there.
    assert per_run["2"] == 4 * 200 + 1 or doc["runs"][1]["rolled_over"]
    assert f"schedule: K_dtheta = {k30:.4f}" in result.output


def test_simulate_is_deterministic(clever_path, cli, tmp_path):
    for name in ("a", "b"):
        assert cli("simulate", clever_path, MANOEUVRES / "sine-ayd.yaml", "--speed", 50,
                   "--gain", 0.2, "--out", tmp_path / name, "--no-plots", "-q"
                   ).exit_code == 0
    for name in ("timeseries.csv", "metrics.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_simulate_strict_and_scale(clever_path, cli, tmp_path):
    severe = cli("simulate", clever_path, MANOEUVRES / "severe-step.yaml", "--speed", 30,
                 "--gain", 0, "--out", tmp_path / "s", "--no-plots", "--strict")
    assert severe.exit_code == 1
    assert "a rear wheel lifted" in severe.output
    gentle = cli("simulate", clever_path, MANOEUVRES / "severe-step.yaml", "--speed", 30,
                 "--gain", 0.4, "--scale", 0.1, "--out", tmp_path / "g", "--no-plots",
                 "--strict")
    assert gentle.exit_code == 0, gentle.output
    doc = json.loads((tmp_path / "g" / "metrics.json").read_text())
    assert doc["manoeuvre"]["name"].endswith("(x0.1)")


@pytest.mark.parametrize("args, words", [
    ([], "give the gains"),
    (["--gain", "-1"], "--gain: must be 0 or in [0.001, 100]"),
    (["--gain", "0", "--scale", "0"], "--scale"),
    (["--gain", "0", "--schedule", "missing.csv"], "missing.csv"),
])
def test_simulate_bad_input_exits_2(clever_path, cli, tmp_path, args, words):
    out = tmp_path / "never"
    result = cli("simulate", clever_path, MANOEUVRES / "step-ayd.yaml", "--speed", 30, *args,
                 "--out", out)
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output
    assert not out.exists()


def test_simulate_bad_manoeuvre_file_exits_2(clever_path, cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((MANOEUVRES / "step-ayd.yaml").read_text().replace("duration: 4 s",
                                                                       "duration: -4 s"))
    result = cli("simulate", clever_path, bad, "--speed", 30, "--gain", 0, "--out", tmp_path / "o")
    assert result.exit_code == 2
    assert str(bad) in result.output and "duration" in result.output


@pytest.mark.slow
def test_compare_models_writes_the_fits(clever_path, cli, tmp_path):
    out = tmp_path / "cmp"
    result = cli("compare-models", clever_path, "--out", out, "--length", 5)
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in out.glob("[!.]*"))
    assert names == ["chirp_combined.png", "chirp_steer.png", "chirp_tilt.png", "chirps.csv",
                     "chirps.meta.json", "fit.json", "fit_ay.png", "fit_dfz.png",
                     "tilt_fit.png"]
    doc = json.loads((out / "fit.json").read_text())
    assert set(doc["nrms"]) == {"steer", "tilt", "combined"}
    # under a steer input the tilt moves only on the coupled servo (the cabin's moment on
    # the piston): compared there, nothing to compare on the cascade servos
    assert doc["nrms"]["steer"]["theta"] is not None   # the bundled file's servo is coupled
    for case in doc["nrms"].values():
        assert 0 <= case["a_y"] < 2 and 0 <= case["dF_z"] < 2
    fit = doc["tilt_fit"]
    # One tilt loop (docs/tilt-loop.md): at ±10° the loaded valve is within 15% of eq 57's tau.
    assert fit["tau_best_s"] == pytest.approx(fit["tau_eq57_s"], rel=0.15)
    assert fit["nrms_best"] <= fit["nrms_eq57"]
