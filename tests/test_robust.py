"""Robust schedules (issue 11): the exact common gain of many vehicles, and the study file."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tiltgain.cli import app
from tiltgain.design.batch import batch_sweep
from tiltgain.design.robust import robust_schedule, vehicle_groups
from tiltgain.design.sampling import Distribution, StudySpec, sample
from tiltgain.design.sweep import frequency_grid
from tiltgain.errors import ConfigError
from tiltgain.io.inputs.study_file import load_study
from tiltgain.linear.closed_loop import closed_loop_response
from tiltgain.linear.controller import demand_gains
from tiltgain.linear.param_set import ParamSet

_BUNDLED = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"
# These tests run the bundled file on eq 57, where the closed loop is affine in Kδθ (the coupled
# servo's robust schedules are tests/test_robust_coupled.py's).
CLEVER = Path(__file__).resolve().parent / "golden" / "clever-eq57.yaml"


@pytest.fixture(scope="module")
def clever():
    from tiltgain.io.inputs.vehicle_file import load_config

    return load_config(CLEVER)


@pytest.fixture(scope="module")
def spec(clever):
    return StudySpec(name="t", base=clever, method="random", samples=12, seed=5,
                     parameters={"lateral.sigma_f": Distribution("uniform", 0.1, 0.25),
                                 "hydraulics.K_xv": Distribution("normal", 0.8, 0.05)})


@pytest.fixture(scope="module")
def robust(clever, spec):
    return robust_schedule(clever, spec)


def all_vehicles(clever, spec):
    s = sample(spec)
    values = {k: np.concatenate([[getattr(getattr(clever.vehicle, k.split(".")[0]),
                                          k.split(".")[1])], s.values[:, j]])
              for j, k in enumerate(s.keys)}
    return ParamSet.from_values(clever.vehicle, values)


def nominal_demand(clever):
    g = [demand_gains(clever.vehicle, v) for v in clever.sweep.speeds_ms]
    return np.array([x.K_delta_d for x in g]), np.array([x.K_theta_d for x in g])


def test_common_gain_is_the_largest_of_the_vehicles_own_gains(clever, spec, robust):
    # For no-rise every admissible set is an interval: where they overlap, the smallest
    # common gain is the largest of the smallest gains, set by the limiting vehicle.
    own = batch_sweep(clever, all_vehicles(clever, spec), demand_gains=nominal_demand(clever))
    for j, row in enumerate(robust.rows):
        if row.status != "ok":
            continue
        assert row.gain == pytest.approx(np.max(own.K_dtheta[:, j]), abs=1e-12)
        assert own.K_dtheta[row.limiting_vehicle, j] == pytest.approx(row.gain, abs=1e-12)
        assert row.gain >= row.nominal_gain - 1e-12


def worst_ratio(clever, spec, speed_index, gains):
    freq = frequency_grid(clever.sweep.band, clever.sweep.points_per_decade)
    kdd, ktd = nominal_demand(clever)
    j = speed_index
    r = closed_loop_response(all_vehicles(clever, spec), [clever.sweep.speeds_ms[j]], freq,
                       demand_gains=(kdd[j:j + 1], ktd[j:j + 1]), with_dfz=False)
    h = r.ay_dtc[:, 0, None, :] + np.asarray(gains)[None, :, None] * r.ay_per_gain[:, 0, None, :]
    return np.max(np.abs(h) / np.abs(r.ay_steady[:, 0])[:, None, None], axis=(0, 2))


def test_certificate_every_vehicle_meets_it_and_a_smaller_gain_fails(clever, spec, robust):
    for j, row in enumerate(robust.rows):
        if row.status != "ok" or row.gain < 1e-5:
            continue
        at, below = worst_ratio(clever, spec, j, [row.gain, row.gain - 1e-6])
        assert at <= 1 + 1e-9
        assert below > 1


@pytest.mark.slow
def test_without_a_common_gain_the_worst_excess_is_minimised(clever, spec, robust):
    j = 1  # 20 km/h: infeasible for the nominal vehicle already
    row = robust.rows[j]
    assert row.status == "infeasible"
    scan = worst_ratio(clever, spec, j, np.linspace(0, clever.sweep.k_max, 2001))
    assert row.excess_db <= 20 * np.log10(scan.min()) + 1e-6
    assert any("no gain" in r and "20 km/h" in r for r in robust.schedule.reports)


def test_groups_cover_every_sample_once(spec):
    s = sample(spec)
    pos = np.sort(np.concatenate([p for p, _ in vehicle_groups(spec, s)]))
    assert np.array_equal(pos, np.arange(s.size))


def write_study(tmp_path, body: str):
    path = tmp_path / "study.yaml"
    path.write_text(f"name: t\nvehicle: {CLEVER}\n" + body, encoding="utf-8")
    return path


def test_study_file_sampling_methods(tmp_path):
    body = ("samples: 64\nseed: 1\nparameters:\n"
            "  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
            "  lateral.m: {normal: [408 kg, 5 kg]}\n")
    for method in ("random", "lhs", "sobol"):
        spec = load_study(write_study(tmp_path, f"method: {method}\n{body}"))
        s = sample(spec)
        assert s.values.shape == (64, 2)
        assert np.all((s.values[:, 0] >= 0.1) & (s.values[:, 0] <= 0.25))
        assert np.all(np.abs(s.values[:, 1] - 408) <= 15 + 1e-9)  # truncated at 3 sd
        assert np.array_equal(sample(spec).values, s.values)  # seeded: the same again
        assert len(set(s.digests)) == 64
    lhs = sample(load_study(write_study(tmp_path, f"method: lhs\n{body}")))
    # Latin hypercube: exactly one sample in each of the 64 strata of every parameter.
    strata = np.floor((lhs.values[:, 0] - 0.1) / 0.15 * 64).astype(int)
    assert sorted(strata) == list(range(64))
    grid = sample(load_study(write_study(tmp_path, "method: grid\ngrid_points: 3\n" + body)))
    assert grid.size == 9
    assert sorted(set(np.round(grid.values[:, 0], 12))) == [0.1, 0.175, 0.25]


@pytest.mark.parametrize("body, problem", [
    ("parameters:\n  lateral.sigma_f: {uniform: [0.1, 0.25 m]}\n", "has no unit"),
    ("parameters:\n  lateral.sigma_f: {uniform: [0.3 m, 0.25 m]}\n", "lo < hi"),
    ("parameters:\n  lateral.m: {normal: [408 kg, 200 kg]}\n", "samples would reach"),
    ("parameters:\n  lateral.nope: {uniform: [1 m, 2 m]}\n", "not a numeric vehicle parameter"),
    ("method: magic\nparameters:\n  lateral.m: {uniform: [400 kg, 410 kg]}\n", "method"),
    ("colour: red\n", "unknown key"),
    ("", "varies nothing"),
])
def test_study_file_errors_name_the_key(tmp_path, body, problem):
    with pytest.raises(ConfigError, match=problem):
        load_study(write_study(tmp_path, body))


def test_sweep_robust_writes_the_usual_tables_and_robust_csv(tmp_path):
    study = write_study(tmp_path, "method: lhs\nsamples: 8\nseed: 2\nparameters:\n"
                                  "  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--robust", str(study), "--out",
                                      str(out), "--no-plots"])
    assert result.exit_code == 0, result.output
    assert {"schedule.csv", "schedule.h", "schedule.json", "robust.csv", "robust.json"} <= {
        p.name for p in out.iterdir()}
    robust = list(csv.DictReader((out / "robust.csv").read_text().splitlines()))
    assert (out / "robust.meta.json").is_file()
    assert len(robust) == 12
    schedule = list(csv.DictReader((out / "schedule.csv").read_text().splitlines()))
    # The table holds the policy's decision (hold: the common gain at the robust V*) ...
    assert [r["K_dtheta"] for r in schedule] == [r["table_K_dtheta"] for r in robust]
    assert [r["status"] for r in schedule] == [r["table_status"] for r in robust]
    # ... robust.csv keeps the truth of each speed: no common gain where held.
    held = [r for r in robust if r["table_status"] == "held"]
    assert held and all(r["status"] == "infeasible" for r in held)
    assert all(r["status"] == "ok" and r["K_dtheta"] == r["table_K_dtheta"]
               for r in robust if r["table_status"] == "ok")
    # all held below one robust V*: one gain, larger than every ok row's (K falls with speed)
    assert len({r["table_K_dtheta"] for r in held}) == 1
    assert all(float(held[0]["table_K_dtheta"]) > float(r["K_dtheta"])
               for r in robust if r["status"] == "ok")
    again = tmp_path / "again"
    CliRunner().invoke(app, ["sweep", str(CLEVER), "--robust", str(study), "--out", str(again),
                             "--no-plots", "-q"])
    for name in ("robust.csv", "robust.json", "schedule.csv", "schedule.h", "schedule.json"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


@pytest.mark.slow
def test_check_works_on_robust_tables(tmp_path):
    study = write_study(tmp_path, "method: lhs\nsamples: 6\nseed: 2\nparameters:\n"
                                  "  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n")
    out = tmp_path / "out"
    runner = CliRunner()
    result = runner.invoke(app, ["sweep", str(CLEVER), "--robust", str(study), "--out",
                                 str(out), "--no-plots", "-q"])
    assert result.exit_code == 0, result.output
    ok = runner.invoke(app, ["check", str(CLEVER), "--against", str(out), "--robust",
                             str(study), "-q"])
    assert ok.exit_code == 0, ok.output
    # Without --robust the fresh table is the nominal vehicle's own: the gains drift.
    plain = runner.invoke(app, ["check", str(CLEVER), "--against", str(out), "-q"])
    assert plain.exit_code == 1
    assert "--robust" in plain.output.strip().splitlines()[-1]   # not a nominal update line
    # ... and --update without --robust does not turn the folder into a nominal one
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    refused = runner.invoke(app, ["check", str(CLEVER), "--against", str(out), "--update"])
    assert refused.exit_code == 2 and "robust.csv" in refused.output, refused.output
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # --update rewrites the robust files too, byte-identical to sweep's.
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    (out / "robust.csv").write_text("stale\n")
    up = runner.invoke(app, ["check", str(CLEVER), "--against", str(out), "--robust",
                             str(study), "--update", "-q"])
    assert up.exit_code == 0, up.output
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_sweep_robust_fail_policy_writes_nothing_and_exits_1(tmp_path):
    study = write_study(tmp_path, "method: lhs\nsamples: 4\nseed: 2\nparameters:\n"
                                  "  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--robust", str(study), "--out",
                                      str(out), "--no-plots", "--infeasible", "fail"])
    assert result.exit_code == 1, result.output
    assert not out.exists() or not any(out.iterdir())


def test_robust_held_excess_is_the_worst_vehicle_at_the_held_gain(clever, spec):
    from tiltgain.design.robust import robust_schedule

    rb = robust_schedule(clever, spec)
    held = [(r, t) for r, t in zip(rb.rows, rb.schedule.rows, strict=True)
            if r.table_status == "held"]
    assert held
    for r, t in held:
        assert t.status == "held" and t.K_dtheta == r.table_gain
        # No common gain there: the worst vehicle at the held gain exceeds the criterion by
        # at least as much as at the least worst common gain.
        assert t.criterion_excess_db >= r.excess_db - 1e-9


@pytest.mark.parametrize("tol", [0.0, 0.3, -2.0])
def test_monotone_common_gain_equals_all_pairs_of_all_vehicles(clever, spec, tol):
    from tiltgain.design.optimiser import Bounds, minimum_gain
    from tiltgain.design.robust import common_monotone_gain

    freq = np.logspace(-2, 0.3, 30)
    kdd, ktd = nominal_demand(clever)
    p = all_vehicles(clever, spec).take(np.arange(5))
    for j in (1, 2, 5):
        r = closed_loop_response(p, [clever.sweep.speeds_ms[j]], freq,
                           demand_gains=(kdd[j:j + 1], ktd[j:j + 1]), with_dfz=False)
        a, b = r.ay_dtc[:, 0], r.ay_per_gain[:, 0]
        ii, jj = np.triu_indices(freq.size, k=1)
        vv = np.repeat(np.arange(p.size), ii.size)
        full = minimum_gain(Bounds(a[vv, np.tile(jj, p.size)], b[vv, np.tile(jj, p.size)],
                                   a[vv, np.tile(ii, p.size)], b[vv, np.tile(ii, p.size)],
                                   np.arange(vv.size)), tol, 1.0)
        gain, feasible, rise, row = common_monotone_gain(a, b, tol, 1.0)
        assert feasible == full.feasible
        assert gain == pytest.approx(full.gain, abs=1e-9)
        assert rise == pytest.approx(full.rise_db, abs=1e-9)
        assert row == vv[full.rise_index]


@pytest.mark.slow
def test_robust_monotone_runs(clever, spec):
    cfg = dataclasses.replace(clever, sweep=dataclasses.replace(clever.sweep,
                                                                criterion="monotone"))
    rb = robust_schedule(cfg, spec)
    assert all(r.gain >= r.nominal_gain - 1e-9 for r in rb.rows if r.status == "ok")


@pytest.mark.parametrize("tol", [0.0, 0.5])
def test_blockwise_common_gain_equals_the_solver_on_all_bounds_at_once(clever, spec, tol):
    from tiltgain.design.intervals import batch_minimum_gain
    from tiltgain.design.robust import common_gain

    freq = frequency_grid(clever.sweep.band, 40)
    kdd, ktd = nominal_demand(clever)
    for j in (0, 1, 2, 6):
        r = closed_loop_response(all_vehicles(clever, spec), [clever.sweep.speeds_ms[j]], freq,
                           demand_gains=(kdd[j:j + 1], ktd[j:j + 1]), with_dfz=False)
        scale = 1.0 / np.abs(r.ay_steady[:, 0])[:, None]
        a, b = r.ay_dtc[:, 0] * scale, r.ay_per_gain[:, 0] * scale
        g, f, rise, index = batch_minimum_gain(a.reshape(1, -1), b.reshape(1, -1), np.ones(1),
                                               tol, 1.0)
        for rows in (1, 4, 100):
            gain, feasible, rise_b, row = common_gain(a, b, tol, 1.0, rows=rows)
            assert gain == g[0] and feasible == f[0]
            assert rise_b == pytest.approx(rise[0], abs=1e-12)
            assert row == index[0] // freq.size


def test_sweep_robust_refuses_refine_in_one_line(tmp_path):
    """--refine adds breakpoints to one vehicle's schedule; a robust one is decided at the
    table's speeds only: refused (exit 2) rather than ignored and recorded."""
    study = tmp_path / "s.yaml"
    study.write_text(f"name: s\nvehicle: {CLEVER}\nmethod: random\nsamples: 2\nseed: 1\n"
                     "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["sweep", str(CLEVER), "--robust", str(study), "--refine",
                                      "--out", str(out), "--no-plots"])
    assert result.exit_code == 2, result.output
    assert "--refine" in result.output and "--robust" in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()


def test_a_study_s_vehicle_must_be_the_vehicle_it_is_run_on(tmp_path):
    """A study's ``vehicle:`` is its base vehicle file: with ``--robust`` beside another
    CONFIG, or naming a missing file, the run is refused (exit 2, naming the study file and
    the key), for ``sweep`` and ``check`` alike; the same file, however written, is that file."""
    from tiltgain.io.inputs.vehicle_file import load_config

    other = tmp_path / "other.yaml"
    other.write_text(CLEVER.read_text(encoding="utf-8"), encoding="utf-8")
    body = ("method: random\nsamples: 2\nseed: 1\n"
            "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n")
    runner = CliRunner()
    good = tmp_path / "good.yaml"
    good.write_text(f"name: s\n{body}", encoding="utf-8")
    tables = tmp_path / "tables"
    made = runner.invoke(app, ["sweep", str(CLEVER), "--robust", str(good), "--out",
                               str(tables), "--no-plots", "-q"])
    assert made.exit_code == 0, made.output
    for named in (other, tmp_path / "missing.yaml"):
        study = tmp_path / "s.yaml"
        study.write_text(f"name: s\nvehicle: {named.name}\n{body}", encoding="utf-8")
        out = tmp_path / "out"
        for args in (["sweep", str(CLEVER), "--robust", str(study), "--out", str(out),
                      "--no-plots"],
                     ["check", str(CLEVER), "--against", str(tables), "--robust",
                      str(study)]):
            result = runner.invoke(app, args)
            assert result.exit_code == 2, (args, result.output)
            line = result.output.strip()
            assert len(line.splitlines()) == 1 and "s.yaml" in line and "vehicle" in line
            assert str(named) in line
            assert not out.exists()
    base = load_config(CLEVER)
    again = tmp_path / "again.yaml"   # CLEVER itself, by a path through another folder
    again.write_text(f"name: s\nvehicle: {CLEVER.parent / '..' / 'golden' / CLEVER.name}\n"
                     + body, encoding="utf-8")
    assert load_study(again, base=base).base is base
    without = tmp_path / "without.yaml"
    without.write_text("name: s\n" + body, encoding="utf-8")
    assert load_study(without, base=base).base is base


@pytest.mark.parametrize(("key", "spread", "block"), [
    ("suspension.K_s", "[100 N/m, 200 N/m]", "roll stiffness"),
    ("lateral.C_alpha_r", "[100 N/rad, 200 N/rad]", "lateral dynamics")])
def test_unstable_sampled_vehicles_are_a_model_failure(tmp_path, key, spread, block):
    """Sampled vehicles whose linear model is unstable leave their speeds undecided: that is
    exit 3 naming the unstable model (as a sweep of such a vehicle), not exit 1 'no gain'."""
    study = tmp_path / "s.yaml"
    study.write_text(f"name: s\nmethod: random\nsamples: 3\nseed: 1\n"
                     f"parameters:\n  {key}: {{uniform: {spread}}}\n", encoding="utf-8")
    out = tmp_path / "out"
    runner = CliRunner()
    robust = runner.invoke(app, ["sweep", str(CLEVER), "--robust", str(study), "--out",
                                 str(out), "--no-plots", "-q"])
    single = runner.invoke(app, ["sweep", str(CLEVER), "--set", f"{key}=150", "--out",
                                 str(out), "--no-plots", "-q"])
    assert single.exit_code == 3 and block in single.output, single.output
    assert robust.exit_code == 3, robust.output
    line = robust.output.strip()
    assert len(line.splitlines()) == 1 and "unstable" in line and block in line
    assert "s.yaml" in line and key in line
    assert not out.exists()


@pytest.mark.parametrize("speeds", [(10.0, 20.0, 24.5, 30.0, 40.0), (10.0, 20.0, 22.0, 30.0, 40.0),
                                    (10.0, 15.0, 40.0)])
def test_robust_hold_is_the_common_gain_at_the_robust_boundary_on_any_grid(clever, spec,
                                                                           robust, speeds):
    """``hold`` holds at the robust V* (bisection on the 2^-12 km/h lattice, as one vehicle's
    V*): the same gain whichever other speeds the table has; a common gain exists at V* and
    none one lattice step below it (robust_schedule at those single speeds, the reference)."""
    base = dict(zip((r.speed_kmh for r in robust.rows), robust.rows, strict=True))
    b = robust.boundaries[0]     # V* (the default grid also holds 120 km/h, above 117.4)
    assert b.infeasible_side == "below"
    assert b.speed_kmh - b.other_kmh == 2.0 ** -12
    cfg = dataclasses.replace(clever, sweep=dataclasses.replace(clever.sweep, speeds=speeds))
    rb = robust_schedule(cfg, spec)
    assert rb.boundaries == (b,)
    for r in rb.rows:
        if r.table_status == "held":
            assert r.table_gain == b.gain == base[10.0].table_gain
        elif r.speed_kmh in base:
            assert (r.table_status, r.table_gain) == (base[r.speed_kmh].table_status,
                                                      base[r.speed_kmh].table_gain)


def test_the_robust_boundary_is_where_a_common_gain_starts(clever, spec, robust):
    b = robust.boundaries[0]
    at = {}
    for v in (b.speed_kmh, b.other_kmh):
        cfg = dataclasses.replace(clever, sweep=dataclasses.replace(clever.sweep, speeds=(v,)))
        (row,) = robust_schedule(cfg, spec).rows
        at[v] = row
    assert at[b.speed_kmh].status == "ok" and at[b.speed_kmh].gain == b.gain
    assert at[b.other_kmh].status == "infeasible"
    # the held rows of the default grid lie below it and hold its gain
    held = [r for r in robust.rows if r.table_status == "held" and r.speed_kmh < b.speed_kmh]
    assert len(held) == 3 and all(r.table_gain == b.gain for r in held)
    # above the upper boundary (117.4 km/h) the 120 km/h row holds that boundary's gain
    top = robust.boundaries[-1]
    assert top.infeasible_side == "above" and robust.rows[-1].table_gain == top.gain
