"""Issue 20: the feasibility boundary V* and K*, a hold that does not depend on the speed grid,
--refine at V*, and a check between breakpoints that names every stretch that fails."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.brute_force import boundary_by_bisection
from tiltgain.design.feasibility import TOLERANCE_KMH
from tiltgain.design.stretches import CAUSES
from tiltgain.design.sweep import sweep
from tiltgain.io.formats.schedule_files import schedule_json
from tiltgain.io.inputs.vehicle_file import load_config

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"


@pytest.fixture(scope="module")
def grids():
    """The default file swept on 10, 5, 2 and 1 km/h grids."""
    return {step: sweep(load_config(CLEVER, [Override("sweep.speeds", f"10:120:{step}")]))
            for step in (10, 5, 2, 1)}


def test_held_gains_and_v_star_do_not_depend_on_the_grid(grids):
    stars = {step: s.boundary for step, s in grids.items()}
    assert all(b is not None for b in stars.values())
    ref = stars[10]
    for step, s in grids.items():
        held = [r.K_dtheta for r in s.rows if r.status == "held"]
        assert held and all(k == pytest.approx(ref.gain, abs=1e-6) for k in held), step
        assert stars[step].speed_kmh == pytest.approx(ref.speed_kmh, abs=1e-9), step
        # below V* every row is held, from V* up every row is ok
        for r in s.rows:
            assert (r.status == "held") == (r.speed_kmh < ref.speed_kmh), (step, r.speed_kmh)
    # The rows from V* up are unchanged: every speed two grids share has the same row.
    for step in (5, 2, 1):
        rows = {r.speed_kmh: r for r in grids[step].rows}
        for r in grids[10].rows:
            if r.speed_kmh > ref.speed_kmh:
                # equal to the last bits but for the coupled servo's division by 1 + K·C
                # (a few ulps: dfz_peak measured at 1 ulp)
                other = dataclasses.asdict(rows[r.speed_kmh])
                for key, value in dataclasses.asdict(r).items():
                    assert other[key] == (value if isinstance(value, str) else
                                          pytest.approx(value, rel=1e-13)), (step, key)


@pytest.mark.parametrize("speeds", ["10,20", "10", "12.5,15"])
def test_a_grid_with_no_ok_row_holds_at_the_same_v_star_and_k_star(grids, speeds):
    """Below V* only: V* is searched from the nearest speed of the anchor lattice that meets
    the criterion, and is the one a grid with an ok row gives, bit for bit."""
    ref = grids[10]
    s = sweep(load_config(CLEVER, [Override("sweep.speeds", speeds)]))
    assert [r.status for r in s.rows] == ["held"] * len(s.rows)
    assert all(r.K_dtheta == ref.boundary.gain for r in s.rows)
    assert s.boundary is not None and s.boundary.speed_kmh == ref.boundary.speed_kmh
    assert s.feasible_from.state == "found"
    assert s.feasible_from.speed_kmh == ref.feasible_from.speed_kmh
    assert s.feasible_from.gain == ref.feasible_from.gain


def test_a_grid_above_the_upper_boundary_holds_at_its_gain():
    """Above the boundary where the criterion stops being met (about 314 km/h on the bundled
    file): the same boundary as a grid with an ok row below it, and no V* claimed."""
    alone = sweep(load_config(CLEVER, [Override("sweep.speeds", "400")]))
    paired = sweep(load_config(CLEVER, [Override("sweep.speeds", "300,400")]))
    assert [r.status for r in paired.rows] == ["ok", "held"]
    assert alone.rows[0].status == "held"
    assert alone.rows[0].K_dtheta == paired.rows[1].K_dtheta
    upper = [b for b in paired.feasible_from.boundaries if b.infeasible_side == "above"]
    assert [b.speed_kmh for b in alone.feasible_from.boundaries] == [upper[0].speed_kmh]
    assert alone.feasible_from.state == "not-met"


def test_the_batched_sweep_holds_a_vehicle_with_no_ok_row_as_sweep_does():
    from tiltgain.design.batch import batch_sweep
    from tiltgain.design.schedule import STATUSES
    from tiltgain.linear.param_set import ParamSet

    cfg = load_config(CLEVER, [Override("sweep.speeds", "10,20")])
    one = sweep(cfg)
    both = batch_sweep(cfg, ParamSet.single(cfg.vehicle))
    assert [STATUSES[int(c)] for c in np.ravel(both.status)] == [r.status for r in one.rows]
    assert np.ravel(both.K_dtheta).tolist() == [r.K_dtheta for r in one.rows]


@pytest.mark.slow
def test_v_star_and_k_star_equal_a_plain_bisection_with_python_control(grids, golden):
    star = grids[10].boundary
    speed, gain = boundary_by_bisection(grids[10].config, 30.0, 20.0)
    assert star.speed_kmh == pytest.approx(speed, abs=TOLERANCE_KMH + 1e-5)
    assert star.gain == pytest.approx(gain, abs=1e-5)
    assert star.speed_kmh == golden["clever_v_star_kmh"].approx()
    assert star.gain == golden["clever_k_star"].approx()
    assert 27 < star.speed_kmh < 28 and TOLERANCE_KMH == 2.0 ** -12
    assert (star.speed_kmh / TOLERANCE_KMH).is_integer()   # on the lattice, so grid-free
    assert star.excess_db <= 0.0                   # K* meets the criterion at V*
    doc = star.to_dict()
    assert doc["speed_kmh"] == star.speed_kmh and doc["K_dtheta"] == star.gain
    assert doc["infeasible_side"] == "below" and doc["tolerance_kmh"] == TOLERANCE_KMH


def test_a_table_that_starts_above_v_star_still_finds_it(grids):
    s = sweep(load_config(CLEVER, [Override("sweep.speeds", "30:120:10")]))
    assert all(r.status == "ok" for r in s.rows)
    assert s.boundary == grids[10].boundary


@pytest.mark.slow
def test_the_kinematic_law_has_an_upper_boundary_too():
    s = sweep(load_config(CLEVER, [Override("controller.steer_demand", "kinematic"),
                                   Override("hydraulics.actuator", "first-order")]))
    lower, upper = s.boundaries
    assert lower.infeasible_side == "below" and upper.infeasible_side == "above"
    assert lower.speed_kmh < 30 and 50 < upper.speed_kmh < 57.4   # ay/ayd(0) = 0 at 57.4
    for r in s.rows:
        if r.speed_kmh < lower.speed_kmh:
            assert r.status == "held" and r.K_dtheta == lower.gain
        elif r.speed_kmh > upper.speed_kmh:
            assert r.status == "held" and r.K_dtheta == upper.gain
        else:
            assert r.status == "ok"
    speed, gain = boundary_by_bisection(s.config, 50.0, 60.0)
    assert upper.speed_kmh == pytest.approx(speed, abs=TOLERANCE_KMH + 1e-5)
    assert upper.gain == pytest.approx(gain, abs=1e-5)


def test_refine_puts_a_breakpoint_at_v_star(grids):
    star = grids[10].boundary
    s = sweep(grids[10].config, refine=True, max_rows=20)
    at = [r for r in s.rows if abs(r.speed_kmh - star.speed_kmh) < 1e-3]
    assert len(at) == 1 and at[0].status == "ok" and at[0].speed_kmh >= star.speed_kmh
    assert at[0].speed_kmh in s.check.added_kmh
    assert at[0].K_dtheta == pytest.approx(star.gain, abs=0.05)
    assert s.boundary == star                      # the new row does not move V*


def test_the_check_names_every_stretch_that_fails(grids):
    s = grids[10]
    check = s.check
    stretches = check.stretches
    assert [x.cause for x in stretches] == [CAUSES[0], CAUSES[1]]
    low, mid = stretches
    assert (low.from_kmh, low.to_kmh, low.worst_kmh) == (10.0, 25.0, 10.0)
    assert (mid.from_kmh, mid.to_kmh) == (26.0, 29.0)   # 26-29: below the minimum gain
    # Every failing speed is in a stretch, every stretch speed fails.
    covered = np.zeros(len(check.speeds_kmh), dtype=bool)
    for x in stretches:
        covered |= (check.speeds_kmh >= x.from_kmh) & (check.speeds_kmh <= x.to_kmh)
    np.testing.assert_array_equal(covered, check.failing)
    doc = json.loads(schedule_json(s))["between_breakpoints"]
    assert [x["cause"] for x in doc["failing_stretches"]] == [CAUSES[0], CAUSES[1]]
    assert doc["passing_kmh"] == [[30.0, 120.0]]
    note = s.reports[-1]
    assert "fails 10-25 km/h (no gain meets the criterion" in note
    assert "26-29 km/h (below the minimum gain" in note


@pytest.mark.parametrize("overrides", [
    [], [Override("controller.steer_demand", "kinematic"),
         Override("hydraulics.actuator", "first-order")],
    [Override("sweep.criterion", "monotone"), Override("hydraulics.actuator", "first-order")]])
def test_no_summary_says_passes_over_a_speed_that_fails(overrides):
    s = sweep(load_config(CLEVER, overrides))
    check = s.check
    for text in (s.reports[-1], check.summary()):
        passes = text.split("passes ", 1)[1].split(";")[0].split(" (")[0] if "passes " in text \
            else ""
        for lo, hi in re.findall(r"(\d+(?:\.\d+)?)(?:-(\d+(?:\.\d+)?))? km/h", passes):
            inside = (check.speeds_kmh >= float(lo)) & (check.speeds_kmh <= float(hi or lo))
            assert not np.any(check.failing & inside), (text, lo, hi)


def test_terminal_summary_names_where_it_fails(cli, tmp_path):
    result = cli("sweep", CLEVER, "--out", tmp_path / "o", "--no-plots")
    assert result.exit_code == 0, result.output
    assert re.search(r"between breakpoints \(every 1 km/h\): worst excess [\d.]+ dB at 10 km/h; "
                     r"fails 10-29 km/h; passes 30-120 km/h", result.output)
    assert re.search(r"^feasibility boundary: V\* = 27\.9\d* km/h, K\* = 0\.\d+ ", result.output,
                     re.M)


def test_the_help_of_infeasible_says_what_hold_holds(grids):
    """A single vehicle's held rows carry K* at V*, not the gain of the nearest table speed
    that meets the criterion (the robust rule): each command's --help says its own rule."""
    import typer.main

    from tiltgain.cli import app

    s = grids[10]
    nearest_ok = next(r.K_dtheta for r in s.rows if r.status == "ok")
    assert all(r.K_dtheta == pytest.approx(s.boundary.gain, abs=1e-9)
               and r.K_dtheta != pytest.approx(nearest_ok, abs=1e-6)
               for r in s.rows if r.status == "held")
    group = typer.main.get_command(app)
    for name in ("sweep", "check", "show", "compare"):
        command = group.commands[name]  # type: ignore[attr-defined]
        text = " ".join(next(p.help for p in command.params if p.name == "infeasible").split())
        single, _, robust = text.partition("--robust")
        assert "feasibility boundary V*" in single and "nearest" not in single.replace(
            "V* nearest the row", ""), (name, text)
        takes_robust = any(p.name == "robust" for p in command.params)
        assert bool(robust) == takes_robust, name
        assert not robust or "common gain of the nearest" in robust, name


def test_refine_stopped_by_max_rows_says_so_and_writes_no_note(grids, tmp_path):
    """--refine on a 12-row table with --max-rows 12 cannot put a breakpoint at V*: the run
    says so where the notes are printed (not into the tables), and the rows are unrefined."""
    from typer.testing import CliRunner

    from tiltgain.cli import app

    plain = grids[10]
    assert len(plain.rows) == 12 and plain.printed == ()
    stopped = sweep(plain.config, refine=True, max_rows=12)
    assert stopped.rows == plain.rows
    assert len(stopped.printed) == 1 and "--max-rows 12" in stopped.printed[0]
    assert sweep(plain.config, refine=True, max_rows=13).printed == ()
    outs = {}
    runner = CliRunner()
    for name, extra in (("plain", ["--max-rows", "12"]),
                        ("refine", ["--refine", "--max-rows", "12"])):
        outs[name] = tmp_path / name
        result = runner.invoke(app, ["sweep", str(CLEVER), "--no-plots", "--out",
                                     str(outs[name]), *extra])
        assert result.exit_code == 0, result.output
        assert (name == "refine") == ("note: --refine added no breakpoint" in result.output)
    # the tables differ only where they record the settings (refine): the rows are the
    # same, and the note is printed, not written
    data = [json.loads((outs[n] / "schedule.json").read_text(encoding="utf-8"))
            for n in ("plain", "refine")]
    assert data[0]["rows"] == data[1]["rows"] and data[0]["reports"] == data[1]["reports"]
    for f in outs["refine"].iterdir():
        assert b"added no breakpoint" not in f.read_bytes(), f.name
