"""MATLAB/Simulink export (issue 19 item 3): schedule.mat and bode.mat.

Read back with scipy.io.loadmat as a MATLAB user's script would, and, where GNU Octave is
installed (``.ci/run`` installs ``octave``), loaded by Octave, whose values must be the table's.
The state-space matrices are checked against the model's own frequency responses (the
transfer-function evaluation of :mod:`tiltgain.linear.vehicle_system`), an independent path.
"""

from __future__ import annotations

import csv
import io
import json
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from typer.testing import CliRunner

from tiltgain.cli.app import app
from tiltgain.io.formats.matlab import HEADER_TEXT, read_mat, schedule_mat
from tiltgain.linear.state_space import closed_loop, plant, realise

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"


def run(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    return result


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("mat") / "out"
    result = run("sweep", CLEVER, "--out", out, "--no-plots", "-q", "--format", "csv,json,mat",
                 "--speeds", "10,25,30,47.5,120")
    assert result.exit_code == 0, result.output
    return out


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_schedule_mat_has_the_layout_of_a_simulink_lookup_table(swept):
    raw = scipy.io.loadmat(swept / "schedule.mat")      # numpy's structs, as MATLAB has them
    rows = _csv(swept / "schedule.csv")
    speeds = [float(r["speed_kmh"]) for r in rows]
    for gain in ("K_dtheta", "K_delta_d", "K_theta_d"):
        lut = raw[gain][0, 0]
        assert set(lut.dtype.names) >= {"Table", "Breakpoints", "BreakpointsSpecification"}
        table, bp = lut["Table"][0, 0], lut["Breakpoints"][0, 0]
        assert table["Value"].shape == (1, len(rows)) == bp["Value"].shape
        assert table["Value"][0].tolist() == [float(r[gain]) for r in rows]
        assert bp["Value"][0].tolist() == speeds
        assert np.all(np.diff(bp["Value"][0]) > 0)            # Simulink's rule: increasing
        assert str(bp["Unit"][0]) == "km/h" and str(bp["FieldName"][0]) == "speed_kmh"
        assert str(table["FieldName"][0]) == gain
        assert str(lut["BreakpointsSpecification"][0]) == "Explicit values"
    doc = json.loads((swept / "schedule.json").read_text())
    m = read_mat((swept / "schedule.mat").read_bytes())
    assert m["schedule"]["status"] == [r["status"] for r in rows]
    assert m["schedule"]["status_code"].tolist() == [float(r["status_code"]) for r in rows]
    for column in rows[0]:
        if column not in ("status",):
            assert m["schedule"][column].tolist() == [float(r[column]) for r in rows], column
    prov = m["provenance"]
    for key in ("config_sha256", "version", "vehicle", "settings"):
        assert prov[key] == doc[key], key
    assert prov["overrides"] == "sweep.speeds=10,25,30,47.5,120"
    assert "--format csv,json,mat" in prov["settings"]


def test_the_bytes_are_the_same_whatever_the_time(schedule, monkeypatch):
    first = schedule_mat(schedule)
    monkeypatch.setattr(time, "asctime", lambda *a: "Sat Jan  1 00:00:00 2000")
    assert schedule_mat(schedule) == first
    assert first[:116].decode("ascii").rstrip() == HEADER_TEXT
    assert first[124:128] == b"\x00\x01IM"           # MAT 5, little-endian


def test_two_runs_write_byte_identical_files(swept, tmp_path):
    out = tmp_path / "again"
    result = run("sweep", CLEVER, "--out", out, "--no-plots", "-q", "--format", "csv,json,mat",
                 "--speeds", "10,25,30,47.5,120")
    assert result.exit_code == 0, result.output
    assert (out / "schedule.mat").read_bytes() == (swept / "schedule.mat").read_bytes()


def _edit(path, change):
    doc = scipy.io.loadmat(path, simplify_cells=True)
    doc = {k: v for k, v in doc.items() if not k.startswith("__")}
    change(doc)
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, doc, long_field_names=True, oned_as="row")
    path.write_bytes(buffer.getvalue())


@pytest.mark.slow
def test_check_covers_the_mat_file(swept, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(swept, copy)
    result = run("check", CLEVER, "--against", copy, "--speeds", "10,25,30,47.5,120")
    assert result.exit_code == 0, result.output
    assert "schedule.mat: ok (identical, byte for byte)" in result.output

    def edit(doc):
        doc["K_dtheta"]["Table"]["Value"][2] += 0.0007
    _edit(copy / "schedule.mat", edit)
    result = run("check", CLEVER, "--against", copy / "schedule.mat", "--speeds",
                 "10,25,30,47.5,120")
    assert result.exit_code == 1, result.output
    assert "K_dtheta.Table.Value(3)" in result.output
    result = run("check", CLEVER, "--against", copy / "schedule.mat", "--speeds",
                 "10,25,30,47.5,120", "--tolerance")
    assert result.exit_code == 1, result.output
    assert "K_dtheta.Table.Value" in result.output and "DRIFT" in result.output
    result = run("check", CLEVER, "--against", copy, "--speeds", "10,25,30,47.5,120",
                 "--update")
    assert result.exit_code == 0, result.output
    assert (copy / "schedule.mat").read_bytes() == (swept / "schedule.mat").read_bytes()


def test_a_file_that_is_no_mat_file_is_bad_input(swept, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(swept, copy)
    (copy / "schedule.mat").write_bytes(b"not a MAT-file at all" * 10)
    result = run("check", CLEVER, "--against", copy / "schedule.mat", "--speeds",
                 "10,25,30,47.5,120")
    assert result.exit_code == 2, result.output
    assert "schedule.mat" in result.output and "MAT-file" in result.output


def test_realise_is_the_textbook_canonical_form():
    A, B, C, D = realise([2.0, 3.0], [1.0, 4.0, 5.0])          # (2s + 3)/(s² + 4s + 5)
    assert A.tolist() == [[-4.0, -5.0], [1.0, 0.0]] and B.tolist() == [[1.0], [0.0]]
    assert C.tolist() == [[2.0, 3.0]] and D.tolist() == [[0.0]]
    A, B, C, D = realise([1.0, 0.0], [2.0, 4.0])                # s/(2s + 4) = 0.5 − 1/(s + 2)
    assert A.tolist() == [[-2.0]] and C.tolist() == [[-1.0]] and D.tolist() == [[0.5]]
    with pytest.raises(ValueError, match="improper"):
        realise([1.0, 0.0, 0.0], [1.0, 1.0])


@pytest.mark.parametrize("actuator", ["first-order", "full"])
@pytest.mark.parametrize("speed_kmh", [10.0, 30.0, 120.0])
def test_state_space_has_the_frequency_response_of_the_model(speed_kmh, actuator):
    from tiltgain.config import Override
    from tiltgain.design.bode import bode_data
    from tiltgain.io.inputs.vehicle_file import load_config
    from tiltgain.linear.controller import controller_gains
    from tiltgain.linear.vehicle_system import plant_response, vehicle_blocks

    cfg = load_config(CLEVER, [Override("hydraulics.actuator", actuator, "test")])
    v, speed = cfg.vehicle, speed_kmh / 3.6
    f = np.logspace(-2, 1.5, 25)
    p = plant(v, speed)
    assert p.inputs == ("delta_f", "theta_d") and p.outputs == ("a_y", "dF_z")
    assert len(p.states) == p.A.shape[0] and p.states[0] == "tilt_servo.x1"
    ref = plant_response(vehicle_blocks(v, speed), f)              # (F, 2, 2)
    np.testing.assert_allclose(p.at(2 * np.pi * f).transpose(2, 0, 1), ref, rtol=1e-9)
    for gain in (0.0, 0.39):
        cl = closed_loop(v, speed, controller_gains(v, speed, gain))
        data = bode_data(cfg, speed, [gain], f)
        h = cl.at(2 * np.pi * f)
        np.testing.assert_allclose(h[0, 0], data.ay[0], rtol=1e-9)
        np.testing.assert_allclose(h[1, 0], data.dfz[0], rtol=1e-9)
        assert np.all(np.linalg.eigvals(cl.A).real < 0)          # the closed loop is stable


def test_bode_mat_round_trips_and_is_the_model(tmp_path):
    out = tmp_path / "bode"
    result = run("bode", CLEVER, "--speed", 47.5, "--gain", 0, "--gain", 0.25, "--format",
                 "csv,mat", "--out", out, "--no-plots")
    assert result.exit_code == 0, result.output
    m = read_mat((out / "bode.mat").read_bytes())
    assert set(m) == {"plant", "closed_loop_1", "closed_loop_2", "provenance"}
    with open(out / "bode.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["gain"]) == 0.25]
    loop = m["closed_loop_2"]
    assert loop["K_dtheta"] == 0.25 and loop["InputName"] == "a_yd"
    assert loop["OutputName"] == ["a_y", "dF_z"] and loop["OutputUnit"] == ["m/s^2", "N"]
    assert len(loop["StateName"]) == loop["A"].shape[0] == loop["A"].shape[1]
    raw = scipy.io.loadmat(out / "bode.mat")["closed_loop_2"][0, 0]     # matrices as MATLAB
    A, B, C, D = (raw[k] for k in "ABCD")
    assert B.shape == (A.shape[0], 1) and C.shape == (2, A.shape[0]) and D.shape == (2, 1)
    for r in rows[::10]:
        s = 2j * np.pi * float(r["freq_hz"])
        h = C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D
        # bode.csv holds 6 digits of the frequency and of the level: 1e-4 dB
        assert 20 * np.log10(abs(h[0, 0])) == pytest.approx(float(r["ay_mag_db"]), abs=1e-4)
        assert 20 * np.log10(abs(h[1, 0])) == pytest.approx(float(r["dfz_mag_db"]), abs=1e-4)
    again = tmp_path / "again"
    run("bode", CLEVER, "--speed", 47.5, "--gain", 0, "--gain", 0.25, "--format", "mat",
        "--out", again, "--no-plots")
    assert (again / "bode.mat").read_bytes() == (out / "bode.mat").read_bytes()
    assert not (again / "bode.csv").exists()


OCTAVE = shutil.which("octave-cli") or shutil.which("octave")


@pytest.mark.skipif(OCTAVE is None, reason="GNU Octave is not installed (apt-get install "
                    "octave; .ci/run installs it)")
@pytest.mark.slow
def test_octave_loads_both_files_with_the_values(swept, tmp_path):
    out = tmp_path / "bode"
    assert run("bode", CLEVER, "--speed", 30, "--format", "mat", "--out", out,
               "--no-plots").exit_code == 0
    script = (
        f"s = load('{swept / 'schedule.mat'}');"
        "printf('%.17g\\n', s.K_dtheta.Table.Value);"
        "printf('%.17g\\n', interp1(s.K_dtheta.Breakpoints.Value, s.K_dtheta.Table.Value, 35));"
        "printf('%s\\n', s.schedule.status{:});"
        "printf('%s\\n', s.provenance.config_sha256);"
        f"b = load('{out / 'bode.mat'}');"
        "printf('%d\\n', size(b.closed_loop_2.A, 1));"
        "printf('%s\\n', b.closed_loop_2.StateName{1});"
        "printf('%.17g\\n', b.closed_loop_2.A(1, 1));")
    proc = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--norc", "--eval", script],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.split()
    m = read_mat((swept / "schedule.mat").read_bytes())
    k = m["K_dtheta"]["Table"]["Value"].tolist()
    n = len(k)
    assert [float(x) for x in lines[:n]] == k
    assert float(lines[n]) == pytest.approx(np.interp(35, m["schedule"]["speed_kmh"], k),
                                            rel=1e-15)
    assert lines[n + 1:2 * n + 1] == m["schedule"]["status"]
    assert lines[2 * n + 1] == m["provenance"]["config_sha256"]
    b = read_mat((out / "bode.mat").read_bytes())
    assert int(lines[2 * n + 2]) == b["closed_loop_2"]["A"].shape[0]
    assert lines[2 * n + 3] == "tilt_servo.x1"
    assert float(lines[2 * n + 4]) == b["closed_loop_2"]["A"][0, 0]


# --------------------------------------------------------------------------------------------
# A table of one speed (docs/outputs.md, "A table of one speed"): no MAT-file, since interp1
# and Simulink's look-ups need two breakpoints; the other formats keep it.

def test_a_one_speed_table_is_refused_for_mat_before_anything_is_written(tmp_path):
    out = tmp_path / "out"
    result = run("sweep", CLEVER, "--out", out, "--no-plots", "-q", "--format", "csv,h,mat",
                 "--speeds", "40")
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tiltgain: error: --format: mat: ")
    assert "at least 2 speeds" in lines[0] and "40 km/h" in lines[0] and "--speeds" in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []
    # the same speed without mat: every other format writes its one row
    result = run("sweep", CLEVER, "--out", out, "--no-plots", "-q", "--format",
                 "csv,h,json,c,dcm,cdfx,a2l", "--speeds", "40")
    assert result.exit_code == 0, result.output
    assert [r["speed_kmh"] for r in _csv(out / "schedule.csv")] == ["40.0"]


def test_schedule_mat_refuses_a_one_row_schedule():
    from tiltgain.config import Override
    from tiltgain.design.sweep import sweep
    from tiltgain.io.inputs.vehicle_file import load_config

    one = sweep(load_config(CLEVER, [Override("sweep.speeds", "60")]), check_step_kmh=0)
    with pytest.raises(ValueError, match="at least 2 speeds"):
        schedule_mat(one)


def test_check_refuses_a_committed_one_speed_mat_file(swept, tmp_path):
    """A schedule.mat of one speed (as an earlier version wrote) is bad input to check."""
    folder = tmp_path / "committed"
    assert run("sweep", CLEVER, "--out", folder, "--no-plots", "-q", "--format", "csv",
               "--speeds", "40").exit_code == 0
    shutil.copy(swept / "schedule.mat", folder / "schedule.mat")
    result = run("check", CLEVER, "--against", folder, "--speeds", "40")
    assert result.exit_code == 2, result.output
    assert "schedule.mat: mat: a MAT-file look-up needs at least 2 speeds" in result.output


@pytest.mark.skipif(OCTAVE is None, reason="GNU Octave is not installed (apt-get install "
                    "octave; .ci/run installs it)")
@pytest.mark.slow
def test_octave_interpolates_the_smallest_mat_table(tmp_path):
    """Two speeds, the fewest a MAT-file holds: Octave's interp1 takes them."""
    out = tmp_path / "two"
    assert run("sweep", CLEVER, "--out", out, "--no-plots", "-q", "--format", "mat",
               "--speeds", "40,60").exit_code == 0
    script = (f"s = load('{out / 'schedule.mat'}');"
              "printf('%.17g\\n', interp1(s.K_dtheta.Breakpoints.Value, "
              "s.K_dtheta.Table.Value, [40 50 60]));")
    proc = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--norc", "--eval", script],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    m = read_mat((out / "schedule.mat").read_bytes())
    k = m["K_dtheta"]["Table"]["Value"].tolist()
    assert m["K_dtheta"]["Breakpoints"]["Value"].tolist() == [40.0, 60.0]
    assert [float(x) for x in proc.stdout.split()] == pytest.approx(
        [k[0], (k[0] + k[1]) / 2, k[1]], rel=1e-15)
