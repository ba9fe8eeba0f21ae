"""The feasibility boundary V*/K* written as data in every format, the 'none' states, compare,
and `tiltgain check` naming a moved V* or changed held gains (issue 20, the writer side).

Every format is read back by the consumer's own reader where there is one: json.loads, the C
macros by a compiled program (gcc), the CDFX's special data by ElementTree, the DCM and A2L
comment lines by text; each must give the V* and K* of the schedule (Schedule.feasible_from,
from the bisection of design/boundary.py), the same on 10, 5, 2 and 1 km/h grids.
"""

from __future__ import annotations

import dataclasses
import io
import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from tiltgain.config import Override
from tiltgain.design.feasibility import FEASIBILITY_STATES, TOLERANCE_KMH, Boundary, feasible_from
from tiltgain.design.sweep import sweep
from tiltgain.io.formats.provenance import TableSettings
from tiltgain.io.formats.tables import FORMATS, outputs
from tiltgain.io.inputs.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
ALL = TableSettings(formats=FORMATS, c_prefix="veh_", cal_prefix="veh_")


def _files(schedule, settings=ALL) -> dict[str, str | bytes]:
    return {name: text for fmt in FORMATS for name, text in outputs(schedule, fmt, settings)}


def _c_values(folder: Path, header: str, prefix: str) -> dict[str, str]:
    """The feasibility macros as a compiled C program prints them (gcc, warnings as errors)."""
    cc = shutil.which("gcc")
    if cc is None:
        pytest.skip("gcc is not installed")
    P = prefix.upper()
    (folder / "main.c").write_text(f"""#include <stdio.h>
#include "{header}"
int main(void)
{{
    printf("state %u\\n", (unsigned){P}FEASIBLE_FROM_STATE);
    printf("tol %.9g\\n", (double){P}FEASIBLE_FROM_TOL_KMH);
#if {P}FEASIBLE_FROM_STATE == {P}FEASIBLE_FROM_FOUND
    printf("v %.9g\\nk %.9g\\n", (double){P}FEASIBLE_FROM_KMH, (double){P}FEASIBLE_FROM_K_DTHETA);
#endif
    return 0;
}}
""")
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wundef",
                    "-o", str(folder / "main"), str(folder / "main.c")], check=True,
                   capture_output=True, text=True)
    out = subprocess.run([str(folder / "main")], check=True, capture_output=True, text=True)
    return dict(line.split(" ", 1) for line in out.stdout.splitlines())


def _recorded(files: dict[str, str | bytes]) -> dict[str, tuple[object, object]]:
    """(V*, K*) as each file records it, read by the consumer's reader."""
    out: dict[str, tuple[object, object]] = {}
    for name in ("schedule.json", "schedule.meta.json"):
        b = json.loads(files[name])["feasibility_boundary"]
        out[name] = (b["feasible_from_kmh"], b["feasible_from_K_dtheta"])
    sd = {e.get("GID"): e.text for e in ET.fromstring(files["schedule.cdfx"]).iter("SD")}
    out["schedule.cdfx"] = (float(sd["feasible_from_kmh"]) if "feasible_from_kmh" in sd else None,
                            float(sd["feasible_from_K_dtheta"])
                            if "feasible_from_K_dtheta" in sd else None)
    fb = scipy.io.loadmat(io.BytesIO(files["schedule.mat"]), simplify_cells=True)[
        "provenance"]["feasibility_boundary"]
    out["schedule.mat"] = (fb.get("feasible_from_kmh"), fb.get("feasible_from_K_dtheta"))
    for name in ("schedule.dcm", "schedule.a2l"):
        m = re.search(r"feasibility boundary: V\* = (\S+) km/h, K\* = ([^\s(]+)", files[name])
        out[name] = (float(m.group(1)), float(m.group(2))) if m else (None, None)
    return out


@pytest.fixture(scope="module")
def grids():
    return {step: sweep(load_config(CLEVER, [Override("sweep.speeds", f"10:120:{step}")]))
            for step in (10, 5, 2, 1)}


@pytest.mark.slow
def test_every_format_records_the_same_v_star_and_k_star_on_every_grid(grids, tmp_path):
    star = grids[10].feasible_from
    assert star.state == "found"
    assert 27.9 < star.speed_kmh < 28.0 and abs(star.speed_kmh / TOLERANCE_KMH % 1) == 0
    for step, s in grids.items():
        f = s.feasible_from
        assert (f.state, f.speed_kmh, f.gain) == (star.state, star.speed_kmh, star.gain), step
        files = _files(s)
        for name, (v, k) in _recorded(files).items():
            assert v == pytest.approx(star.speed_kmh, abs=5e-4), (step, name)
            assert k == pytest.approx(star.gain, rel=1e-6), (step, name)
        folder = tmp_path / str(step)
        folder.mkdir()
        for name, text in files.items():
            if isinstance(text, bytes):
                (folder / name).write_bytes(text)
            else:
                (folder / name).write_text(text)
        for header in ("schedule.h", "schedule_cal.h"):
            c = _c_values(folder, header, "veh_")
            assert int(c["state"]) == FEASIBILITY_STATES.index("found")
            assert float(c["v"]) == pytest.approx(star.speed_kmh, abs=5e-4)
            assert float(c["k"]) == pytest.approx(star.gain, rel=1e-6)
            assert float(c["tol"]) == pytest.approx(TOLERANCE_KMH, rel=1e-5)   # 6 digits
        # the terminal's line is the same text
        assert json.loads(files["schedule.json"])["feasibility_boundary"]["text"] == f.text()


def _states(config):
    """A schedule of each 'none' state: met at the lowest speed searched (a table whose rows
    all meet a 20 dB tolerance, with no boundary below it), not met (k_max 0.05, least-rise),
    and not searched (as a robust schedule is)."""
    tol = sweep(load_config(CLEVER, [Override("sweep.tol", "20"),
                                     Override("sweep.speeds", "10:120:10")]))
    assert all(r.status == "ok" for r in tol.rows)
    return {"met-at-lowest-speed": dataclasses.replace(tol, boundaries=()),
            "not-met": sweep(load_config(CLEVER, [Override("sweep.k_max", "0.05"),
                                                  Override("sweep.infeasible", "least-rise")])),
            "not-searched": dataclasses.replace(config, boundaries_searched=False)}


@pytest.mark.parametrize("state", ["met-at-lowest-speed", "not-met", "not-searched"])
@pytest.mark.slow
def test_the_none_states_are_written_without_a_number(grids, state, tmp_path):
    s = _states(grids[10])[state]
    f = s.feasible_from
    assert f.state == state and f.speed_kmh is None and f.gain is None
    files = _files(s, dataclasses.replace(ALL, c_prefix="x_", cal_prefix="x_"))
    for name in ("schedule.json", "schedule.meta.json"):
        b = json.loads(files[name])["feasibility_boundary"]
        assert b["state"] == state
        assert b["feasible_from_kmh"] is None and b["feasible_from_K_dtheta"] is None
    for name, (v, k) in _recorded(files).items():
        assert v is None and k is None, name
    for name in ("schedule.dcm", "schedule.a2l", "schedule.cdfx", "schedule.h"):
        assert "V* none" in files[name] or "V* not searched" in files[name]
        lines = [x for x in files[name].splitlines() if "feasib" in x.lower()]
        assert lines and not any(re.search(r"\b(nan|inf)\b", x, re.I) for x in lines), name
    for name in files:
        data = files[name]
        if isinstance(data, bytes):
            (tmp_path / name).write_bytes(data)
        else:
            (tmp_path / name).write_text(data)
    c = _c_values(tmp_path, "schedule.h", "x_")
    assert int(c["state"]) == FEASIBILITY_STATES.index(state) and "v" not in c
    assert "#define X_FEASIBLE_FROM_KMH" not in files["schedule.h"]


def test_feasible_from_states_from_rows_and_boundaries(grids):
    config = grids[10].config
    b = Boundary(speed_kmh=25.0, other_kmh=25.0 - TOLERANCE_KMH, gain=0.5, excess_db=0.0,
                 infeasible_side="below")
    up = Boundary(speed_kmh=55.0, other_kmh=55.0 + TOLERANCE_KMH, gain=0.2, excess_db=0.0,
                  infeasible_side="above")
    rows = [10.0, 30.0, 60.0]
    assert feasible_from(config, rows, [False, True, False], [b, up]).state == "found"
    assert feasible_from(config, rows, [False, True, False], [b, up]).others == (up,)
    assert feasible_from(config, rows, [False, False, False], []).state == "not-met"
    # ok at the lowest row and no boundary below it: met at the lowest speed searched
    f = feasible_from(config, rows, [True, False, True], [up, b])
    assert (f.state, f.lowest_kmh) == ("met-at-lowest-speed", 1.0)
    assert feasible_from(config, rows, [True, True, True], [], searched=False).state \
        == "not-searched"


def test_compare_lists_v_star_and_the_failing_stretches_per_file(cli, tmp_path):
    variant = ROOT / "configs" / "variants" / "slower-valve.yaml"
    result = cli("compare", CLEVER, variant, "--out", tmp_path / "c", "--no-plots")
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "c" / "compare.json").read_text())
    base = sweep(load_config(CLEVER))
    for entry in doc["files"]:
        b = entry["feasibility_boundary"]
        assert b["state"] == "found" and b["feasible_from_kmh"] > 10
        assert entry["between_breakpoints"]["failing_stretches"]
    first = doc["files"][0]
    assert first["feasibility_boundary"]["feasible_from_kmh"] == pytest.approx(
        base.feasible_from.speed_kmh, abs=5e-4)
    assert [x["from_kmh"] for x in first["between_breakpoints"]["failing_stretches"]] == \
        [x.from_kmh for x in base.check.stretches]
    md = (tmp_path / "c" / "compare.md").read_text()
    f = base.feasible_from
    first_stretch = base.check.stretches[0]
    assert re.search(rf"^\| clever \| {re.escape(f'{f.speed_kmh:.6g}')} \| "
                     rf"{re.escape(f'{f.gain:.6g}')} \| {first_stretch.from_kmh:g}-"
                     rf"{first_stretch.to_kmh:g} km/h: no gain meets", md, re.M)


@pytest.mark.parametrize("speeds", ["10:120:10", "10:120:5", "18:31:1", "30,120", "10:60:25"])
@pytest.mark.parametrize("law", ["compensated", "kinematic"])
@pytest.mark.slow
def test_no_summary_line_says_passes_where_it_fails(speeds, law):
    s = sweep(load_config(CLEVER, [Override("sweep.speeds", speeds),
                                   Override("controller.steer_demand", law)]))
    check = s.check
    for text in (s.reports[-1], check.summary()):
        for part in text.split("; "):
            if not part.startswith("passes ") and " passes " not in part:
                continue
            passes = part.split("passes ", 1)[1].split(" (")[0]
            for lo, hi in re.findall(r"(\d+(?:\.\d+)?)(?:-(\d+(?:\.\d+)?))? km/h", passes):
                inside = (check.speeds_kmh >= float(lo)) & (check.speeds_kmh <= float(hi or lo))
                assert inside.any() and not np.any(check.failing & inside), (text, lo, hi)


# --------------------------------------------------------------------------------------------
# tiltgain check


def _table(cli, tmp_path: Path, *options: str) -> tuple[Path, Path]:
    vehicle = tmp_path / "v.yaml"
    vehicle.write_text(CLEVER.read_text())
    out = tmp_path / "t"
    result = cli("sweep", vehicle, "--out", out, "--format", "csv,h,json,c,dcm,cdfx,a2l",
                 "--no-plots", "-q", *options)
    assert result.exit_code == 0, result.output
    return vehicle, out


@pytest.mark.slow
def test_check_names_v_star_old_and_new_when_the_vehicle_moves_it(cli, tmp_path):
    vehicle, out = _table(cli, tmp_path)
    text = vehicle.read_text()
    assert "    value: 0.4 m\n" in text           # lateral.sigma_r
    vehicle.write_text(text.replace("    value: 0.4 m\n", "    value: 0.42 m\n", 1))
    moved = sweep(load_config(vehicle)).feasible_from
    assert abs(moved.speed_kmh - 27.9148) > 0.1
    for extra in ((), ("--tolerance",)):
        result = cli("check", vehicle, "--against", out, *extra)
        assert result.exit_code == 1
        lines = [x for x in result.output.splitlines() if "V* (the feasibility boundary) changed"
                 in x]
        assert len(lines) == 7, result.output            # one per format
        assert all(f"27.9148 km/h → {moved.speed_kmh:.6g} km/h" in x for x in lines)
        assert "held gains changed" in result.output


@pytest.mark.slow
def test_check_names_a_held_gain_edit_and_a_v_star_edit(cli, tmp_path):
    vehicle, out = _table(cli, tmp_path)
    result = cli("check", vehicle, "--against", out)
    assert result.exit_code == 0, result.output
    csv = (out / "schedule.csv").read_text()
    (out / "schedule.csv").write_text(csv.replace("10.0,2.77778,0.556194,", "10.0,2.77778,0.55619,"
                                                  , 1))
    header = (out / "schedule.h").read_text()
    assert "_FEASIBLE_FROM_KMH 27.9148f" in header
    (out / "schedule.h").write_text(header.replace("_FEASIBLE_FROM_KMH 27.9148f",
                                                   "_FEASIBLE_FROM_KMH 27.9149f"))
    result = cli("check", vehicle, "--against", out)
    assert result.exit_code == 1
    assert "held gains changed (rows that no gain meets the criterion at, held at the " \
           "feasibility boundary's gain): 10.0 km/h 0.55619 → 0.556194" in result.output
    assert "V* (the feasibility boundary) changed: 27.9149 km/h → 27.9148 km/h" in result.output
    # within the documented tolerance of V* (rtol 1e-4) and of a gain, --tolerance passes
    result = cli("check", vehicle, "--against", out, "--tolerance")
    assert result.exit_code == 0, result.output
    (out / "schedule.h").write_text(header.replace("_FEASIBLE_FROM_KMH 27.9148f",
                                                   "_FEASIBLE_FROM_KMH 27.99f"))
    result = cli("check", vehicle, "--against", out, "--tolerance")
    assert result.exit_code == 1
    assert "V* (the feasibility boundary) changed: 27.99 km/h → 27.9148 km/h" in result.output
