"""tiltgain study (issue 11): the same rows in-process, on local cores, on Dask; resume."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tiltgain.cli import app
from tiltgain.config import Override
from tiltgain.design.batch import batch_sweep
from tiltgain.design.sampling import sample
from tiltgain.design.sweep import sweep
from tiltgain.io.inputs.study_file import load_study
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.workflows.study_executor import chunk_key, run_study

# On the paper's servo (eq 57): these tests hold the batched core to the scalar sweep bit for
# bit and to structural facts of eq 57 (Kq, Kxv only as a product; g only in the tilt demand).
# On the coupled servo the core agrees to a few ulps only (tests/test_batch.py).
CLEVER = Path(__file__).resolve().parent / "golden" / "clever-eq57.yaml"


@pytest.fixture(scope="module")
def clever():
    return load_config(CLEVER)


@pytest.fixture
def study_file(tmp_path):
    # sigma_r from 1 mm: its range is 0 or [0.001, 5] m, and a study may not sample between
    path = tmp_path / "study.yaml"
    path.write_text(f"name: small\nvehicle: {CLEVER}\nmethod: sobol\nsamples: 40\nseed: 7\n"
                    "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
                    "  hydraulics.K_xv: {normal: [0.8 1/rad, 0.05 1/rad]}\n"
                    "  lateral.sigma_r: {uniform: [0.001 m, 0.6 m]}\n", encoding="utf-8")
    return path


def same(a, b):
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y), f.name
        else:
            assert x == y, f.name


@pytest.mark.slow
def test_rows_equal_each_vehicle_swept_alone(study_file):
    spec = load_study(study_file)
    s = sample(spec)
    result, _ = run_study(spec, s, jobs=1, chunk_size=16)
    for i in (0, 17, 39):
        from tiltgain.linear.param_set import ParamSet

        one = batch_sweep(spec.base, ParamSet.from_values(
            spec.base.vehicle, {k: [s.values[i, j]] for j, k in enumerate(s.keys)}))
        assert np.array_equal(result.K_dtheta[i], one.K_dtheta[0])
        assert list(result.status[i]) == list(one.status_text()[0])


@pytest.mark.slow
def test_rows_equal_the_scalar_sweep_of_that_vehicle(study_file):
    # Statuses by sweep.infeasible (held rows), the load-transfer ratio against the paper's
    # DTC: the same as `tiltgain sweep` of the vehicle with the sampled values set.
    spec = load_study(study_file)
    s = sample(spec)
    result, _ = run_study(spec, s, jobs=1, chunk_size=16)
    assert (result.status[[0, 39]] == "held").any()
    for i in (0, 39):
        cfg = load_config(spec.base.source, [Override(k, repr(float(s.values[i, j])))
                                             for j, k in enumerate(s.keys)])
        sc = sweep(cfg, check_step_kmh=0)
        assert list(result.status[i]) == [r.status for r in sc.rows]
        assert np.allclose(result.K_dtheta[i], sc.column("K_dtheta"), rtol=0, atol=1e-9)
        ratio = np.array([r.load_transfer_ratio for r in sc.rows])
        assert np.allclose(result.dfz_ratio[i], ratio, rtol=1e-9)


@pytest.mark.slow
def test_local_processes_and_chunk_sizes_give_identical_rows(study_file):
    spec = load_study(study_file)
    s = sample(spec)
    serial, _ = run_study(spec, s, jobs=1, chunk_size=40)
    parallel, _ = run_study(spec, s, jobs=2, chunk_size=7)
    same(serial, parallel)


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_rows(study_file):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_study(study_file)
    s = sample(spec)
    local, _ = run_study(spec, s, jobs=1, chunk_size=10)
    # A real TCP scheduler address, as --scheduler tcp://HOST:PORT gives it.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None, protocol="tcp://") as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        remote, _ = run_study(spec, s, scheduler=cluster.scheduler_address, chunk_size=10)
    same(local, remote)


@pytest.mark.slow
def test_resume_runs_only_the_missing_chunks(study_file, tmp_path):
    spec = load_study(study_file)
    s = sample(spec)
    cache = tmp_path / "cache"
    first, found = run_study(spec, s, jobs=1, chunk_size=10, cache=cache)
    assert found == 0
    files = sorted(cache.glob("*.chunk"))
    keys = [chunk_key(spec.digest(), dataclasses.replace(
        s, values=s.values[a:a + 10], variant=s.variant[a:a + 10], labels=s.labels[a:a + 10],
        start=a)) for a in range(0, 40, 10)]
    assert [f.stem for f in files] == sorted(keys)
    (cache / f"{keys[1]}.chunk").unlink()  # as if interrupted before this chunk finished
    (cache / f"{keys[2]}.chunk").write_bytes(b"truncated")  # a damaged chunk is run again
    calls = []
    again, found = run_study(spec, s, jobs=1, chunk_size=10, cache=cache,
                             progress=lambda done, total, what: calls.append(done))
    assert found == 2
    assert calls == [2, 3, 4]           # the two found first, then the two run again
    same(first, again)


@pytest.mark.slow
def test_command_on_dask_equals_the_local_command(study_file, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    runner = CliRunner()
    local, remote = tmp_path / "local", tmp_path / "remote"
    assert runner.invoke(app, ["study", str(study_file), "--out", str(local), "-q",
                               "--no-plots"]).exit_code == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None, protocol="tcp://") as cluster:
        result = runner.invoke(app, ["study", str(study_file), "--out", str(remote), "-q",
                                     "--no-plots", "--scheduler", cluster.scheduler_address])
    assert result.exit_code == 0, result.output
    assert (remote / "study.csv").read_text() == (local / "study.csv").read_text()


@pytest.mark.slow
def test_unreachable_scheduler_is_bad_input(study_file, tmp_path):
    pytest.importorskip("dask.distributed")
    result = CliRunner().invoke(app, ["study", str(study_file), "--out", str(tmp_path / "o"),
                                      "--scheduler", "tcp://127.0.0.1:9", "-q"])
    assert result.exit_code == 2
    assert "cannot connect" in result.output


@pytest.mark.slow
def test_command_writes_csv_json_png_and_reruns_byte_identical(study_file, tmp_path):
    out = tmp_path / "out"
    runner = CliRunner()
    result = runner.invoke(app, ["study", str(study_file), "--out", str(out), "--jobs", "1"])
    assert result.exit_code == 0, result.output
    csv = (out / "study.csv").read_text()
    lines = csv.splitlines()
    assert len(lines) == 1 + 40            # one header row, no comment line
    assert lines[0].startswith("vehicle,variant,digest,vehicle_check,vehicle_check_code,"
                               "all_ok,status_010kmh")
    cells = {c for line in lines[1:] for c in line.split(",")}
    assert not {"nan", "inf", "-inf"} & cells
    doc = json.loads((out / "study.json").read_text())
    assert doc["vehicles"] == 40 and len(doc["rows"]) == 40
    assert doc["columns"] == lines[0].split(",")
    meta = json.loads((out / "study.meta.json").read_text())
    import hashlib

    assert meta["table_sha256"] == hashlib.sha256(csv.encode()).hexdigest()
    assert (out / "study.png").exists()
    again = tmp_path / "again"
    runner.invoke(app, ["study", str(study_file), "--out", str(again), "--jobs", "2",
                        "--chunk-size", "9", "-q"])
    assert (again / "study.csv").read_text() == csv
    assert (again / "study.json").read_text() == (out / "study.json").read_text()


def test_variants_are_a_sampled_dimension(tmp_path):
    heavy = tmp_path / "heavy.yaml"
    heavy.write_text(f"extends: {CLEVER}\nname: heavy CLEVER\nlateral:\n  m: 440 kg\n",
                     encoding="utf-8")
    study = tmp_path / "study.yaml"
    study.write_text(f"name: v\nvehicle: {CLEVER}\nmethod: grid\ngrid_points: 2\n"
                     f"variants: [{CLEVER}, {heavy}]\n"
                     "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n",
                     encoding="utf-8")
    spec = load_study(study)
    s = sample(spec)
    assert s.size == 4 and sorted(set(s.labels)) == ["clever-eq57", "heavy"]
    result, _ = run_study(spec, s, jobs=1)
    # Vehicles that differ only in the variant differ in their gains.
    a = [i for i in range(4) if s.labels[i] == "clever-eq57" and s.values[i, 0] == 0.1][0]
    b = [i for i in range(4) if s.labels[i] == "heavy" and s.values[i, 0] == 0.1][0]
    assert not np.array_equal(result.K_dtheta[a], result.K_dtheta[b])


def test_progress_counts_every_chunk_and_the_ones_found(study_file, tmp_path):
    spec = dataclasses.replace(load_study(study_file), samples=20)
    s = sample(spec)
    calls: list[tuple[int, int, str]] = []
    run_study(spec, s, jobs=1, chunk_size=8, cache=tmp_path / "c",
              progress=lambda *a: calls.append(a))
    assert calls == [(1, 3, "chunks"), (2, 3, "chunks"), (3, 3, "chunks")]
    calls.clear()
    run_study(spec, s, jobs=1, chunk_size=8, cache=tmp_path / "c",
              progress=lambda *a: calls.append(a))
    assert calls == [(3, 3, "chunks")]          # every chunk found finished, none run


@pytest.mark.parametrize("vehicle", [CLEVER, CLEVER.parents[1].parent / "configs" / "clever.yaml"],
                         ids=["eq57", "coupled"])
@pytest.mark.slow
def test_nonlinear_checks_equal_a_direct_simulation(tmp_path, vehicle):
    """Under the coupled servo the compensated law's Kδd moves with Kδθ: the check of the
    vehicle's own schedule runs the Kδd its table holds, as `simulate` runs it."""
    from tiltgain.design.study import METRICS
    from tiltgain.io.inputs.manoeuvre_file import load_manoeuvre
    from tiltgain.linear.controller import controller_gains
    from tiltgain.nonlinear.metrics import manoeuvre_metrics
    from tiltgain.nonlinear.runs import ControllerSetting, run_manoeuvre
    from tiltgain.units import kmh_to_ms

    man = Path(__file__).resolve().parents[1] / "configs" / "manoeuvres" / "step-ayd.yaml"
    study = tmp_path / "study.yaml"
    study.write_text(f"name: c\nvehicle: {vehicle}\nmethod: random\nsamples: 2\nseed: 4\n"
                     "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
                     f"checks:\n  - {{manoeuvre: {man}, speed: 30 km/h}}\n"
                     f"  - {{manoeuvre: {man}, speed: 40 km/h, gain: 0.3 rad/rad}}\n",
                     encoding="utf-8")
    spec = load_study(study)
    s = sample(spec)
    cache = tmp_path / "cache"
    result, _ = run_study(spec, s, jobs=1, cache=cache)
    assert result.checks == ("step_ayd_30kmh", "step_ayd_40kmh_k0p3")
    assert result.metrics.shape == (2, 2, len(METRICS))
    manoeuvre = load_manoeuvre(man)
    for i in range(2):
        cfg = dataclasses.replace(spec.base, vehicle=dataclasses.replace(
            spec.base.vehicle, lateral=dataclasses.replace(spec.base.vehicle.lateral,
                                                           sigma_f=float(s.values[i, 0]))))
        # Check 2, fixed gain: the simulate command's own path.
        run = run_manoeuvre(cfg, manoeuvre, kmh_to_ms(40),
                            [ControllerSetting("k", controller_gains(cfg.vehicle,
                                                                     kmh_to_ms(40), 0.3))])[0]
        m = manoeuvre_metrics(run, manoeuvre)
        assert result.metrics[i, 1, 0] == pytest.approx(m.peak_ay, rel=1e-12)
        assert result.metrics[i, 1, 1] == pytest.approx(m.min_inner_wheel_load, rel=1e-12)
        # Check 1, the schedule: at 30 km/h, a breakpoint, the vehicle's own swept gain.
        k30 = float(result.K_dtheta[i, 2])
        run = run_manoeuvre(cfg, manoeuvre, kmh_to_ms(30),
                            [ControllerSetting("k", controller_gains(cfg.vehicle,
                                                                     kmh_to_ms(30), k30))])[0]
        assert result.metrics[i, 0, 0] == pytest.approx(manoeuvre_metrics(run, manoeuvre)
                                                        .peak_ay, rel=1e-9)
    again, found = run_study(spec, s, jobs=1, cache=cache)
    assert found == 1
    assert np.array_equal(again.metrics, result.metrics)
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["study", str(study), "--out", str(out), "--jobs", "1"])
    assert r.exit_code == 0, r.output
    header = (out / "study.csv").read_text().splitlines()[0].split(",")
    assert header[-len(METRICS) * 2:][:2] == ["peak_ay_step_ayd_30kmh",
                                              "min_inner_load_step_ayd_30kmh"]
    assert (out / "checks.png").exists()


@pytest.mark.slow
def test_unstable_vehicles_have_empty_cells_and_are_left_out_of_the_statistics(tmp_path):
    # adversarial report 9: unstable vehicles were written and summarised as gain 0.
    # σr above 2.348 m makes the lateral dynamics unstable at 10 km/h (and more above).
    path = tmp_path / "uns.yaml"
    path.write_text(f"name: uns\nvehicle: {CLEVER}\nmethod: sobol\nsamples: 16\nseed: 3\n"
                    "parameters:\n  lateral.sigma_r: {uniform: [0.3 m, 5 m]}\n",
                    encoding="utf-8")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["study", str(path), "--out", str(out), "--jobs", "1"])
    assert result.exit_code == 0, result.output
    lines = (out / "study.csv").read_text().splitlines()
    cols = lines[0].split(",")
    rows = [dict(zip(cols, line.split(","), strict=True)) for line in lines[1:]]
    unstable = [r for r in rows if r["status_010kmh"] == "unstable"]
    stable = [r for r in rows if r["status_010kmh"] != "unstable"]
    assert unstable and stable
    for r in unstable:
        assert r["K_dtheta_010kmh"] == r["excess_db_010kmh"] == r["dfz_ratio_010kmh"] == ""
        assert r["all_ok"] == "no"
    for r in stable:
        assert r["K_dtheta_010kmh"] != "" and r["dfz_ratio_010kmh"] != ""
    gains = sorted(float(r["K_dtheta_010kmh"]) for r in stable)
    doc = json.loads((out / "study.json").read_text())
    summary = doc["statistics"]["speeds"]["010kmh"]
    assert summary["counts"]["unstable"] == len(unstable)
    assert summary["K_dtheta_min"] == pytest.approx(gains[0], rel=1e-5)
    assert summary["K_dtheta_max"] == pytest.approx(gains[-1], rel=1e-5)
    assert summary["K_dtheta_median"] == pytest.approx(float(np.median(gains)), rel=1e-5)
    k = doc["columns"].index("K_dtheta_010kmh")
    s = doc["columns"].index("status_010kmh")
    assert all(row[k] is None for row in doc["rows"] if row[s] == "unstable")
    printed = next(x for x in result.output.splitlines() if x.split()[:1] == ["10"])
    assert f"({len(unstable)} unstable left out)" in printed
    assert printed.split()[2:5] == [f"{gains[0]:.4f}", f"{np.median(gains):.4f}",
                                    f"{gains[-1]:.4f}"]
    assert "vehicles are unstable at some speed" in result.output
    assert (out / "study.png").exists()


@pytest.mark.parametrize("d, seed", [(1, 0), (6, 11), (7, 3), (13, 12345)])
def test_the_sobol_points_are_scipys_bit_for_bit_at_any_position(d, seed):
    import warnings

    from scipy.stats import qmc

    from tiltgain.design.sampling import ScrambledSobol

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # "balance properties" of 3000 points
        ref = qmc.Sobol(d=d, scramble=True, seed=seed).random(3000)
    ours = ScrambledSobol(d, seed)
    assert np.array_equal(ours.points(0, 3000), ref)
    assert np.array_equal(ours.points(1234, 2222), ref[1234:2222])


@pytest.mark.parametrize("method", ["sobol", "lhs", "random", "grid"])
def test_a_study_drawn_in_slices_is_the_whole_draw_and_the_earlier_samples(study_file, method):
    """Sampler slices give the bits of one draw, which are those of scipy's qmc engines and
    numpy's generator as the samples were drawn before (chunks of earlier runs stay valid)."""
    import warnings

    from scipy.stats import qmc

    from tiltgain.design.sampling import Sampler

    spec = dataclasses.replace(load_study(study_file), method=method, samples=1001,
                               grid_points=4)
    whole = sample(spec)
    sampler = Sampler(spec)
    parts = [sampler.take(a, a + 97) for a in range(0, spec.size, 97)]
    assert np.array_equal(np.concatenate([p.values for p in parts]), whole.values)
    assert tuple(d for p in parts for d in p.digests) == whole.digests
    if method == "grid":
        assert whole.size == 4 ** 3
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        unit = {"sobol": lambda: qmc.Sobol(d=3, scramble=True, seed=7).random(1001),
                "lhs": lambda: qmc.LatinHypercube(d=3, seed=7).random(1001),
                "random": lambda: np.random.default_rng(7).random((1001, 3))}[method]()
    dists = list(spec.parameters.values())
    expected = np.stack([dist.from_unit(unit[:, i]) for i, dist in enumerate(dists)], axis=1)
    assert np.array_equal(whole.values, expected)


def test_the_fast_cell_writer_writes_what_float_text_writes():
    """study_tables.float_cells (one % per row) against the formatter of every data file,
    cell by cell: whole numbers, near-whole ones, negative zero, values below the 1e-6 dB
    resolution, ties, huge and tiny values, missing cells."""
    from tiltgain.io.formats.text import float_text
    from tiltgain.io.reports.study_tables import float_cells

    rng = np.random.default_rng(3)
    n, m = 2000, 8
    x = rng.standard_normal((n, m)) * 10.0 ** rng.integers(-12, 9, (n, m))
    x[rng.random((n, m)) < 0.2] = 0.0
    x[rng.random((n, m)) < 0.05] = -0.0
    pick = rng.random((n, m)) < 0.1
    x[pick] = np.round(x[pick])
    pick = rng.random((n, m)) < 0.05
    x[pick] = np.round(x[pick]) + 1e-7
    pick = rng.random((n, m)) < 0.05
    x[pick] = rng.choice([1e-10, -1e-10, -4e-7, 5e-7, 4.9999995e-7, 999999.5, 1e6, 2.5e-6,
                          5e-324, -1.7e308], pick.sum())
    names = ["a", "b_db", "excess_db_030kmh", "c", "d", "e_db", "K_dtheta", "z"]
    missing = rng.random((n, m)) < 0.05
    for empty in ("", "null"):
        rows = float_cells(x, missing, names, empty)
        for i in range(n):
            want = [empty if missing[i, j] else float_text(x[i, j], names[j]) for j in range(m)]
            assert rows[i].split(",") == want, i


def test_chunks_with_margins_are_found_again(tmp_path):
    """Rows at the edges of the excess (below-demand on eq 57: ok rows at K = 0, held rows
    whose steady state turns, written at tol + 0.001 dB: rows.row_excess_db) are valid cached
    chunks: an unchanged rerun finds every chunk and runs none."""
    root = Path(__file__).resolve().parents[1]
    vehicle = tmp_path / "bd.yaml"
    vehicle.write_text(f"extends: {root / 'configs' / 'clever-paper.yaml'}\nname: bd\n"
                       "sweep:\n  criterion: below-demand\n", encoding="utf-8")
    study = tmp_path / "study.yaml"
    study.write_text(f"name: bd study\nvehicle: {vehicle}\nmethod: random\nsamples: 4\n"
                     "seed: 3\nparameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n",
                     encoding="utf-8")
    spec = load_study(study)
    s = sample(spec)
    first, found = run_study(spec, s, jobs=1, cache=tmp_path / "cache")
    assert found == 0 and np.any(first.excess_db == 0.001)
    again, found = run_study(spec, s, jobs=1, cache=tmp_path / "cache")
    assert found == 1
    same(first, again)


def _study_with_step_checks(tmp_path, method: str, parameter: str, checks: list[str]) -> Path:
    """A study file of the bundled vehicle, one sampled parameter and step-ayd checks."""
    root = Path(__file__).resolve().parents[1]
    step = root / "configs" / "manoeuvres" / "step-ayd.yaml"
    study = tmp_path / "study.yaml"
    study.write_text(f"name: checks\nvehicle: {root / 'configs' / 'clever.yaml'}\n{method}"
                     f"parameters:\n  {parameter}\nchecks:\n"
                     + "".join(f"  - {{manoeuvre: {step}, {c}}}\n" for c in checks),
                     encoding="utf-8")
    return study

def test_a_check_of_the_own_schedule_of_an_unstable_vehicle_is_not_run(tmp_path):
    """A vehicle unstable at its speeds has no table (`sweep` exits 3): a check of its own
    schedule is flagged -1 (not run), one with a given gain still runs."""
    study = _study_with_step_checks(
        tmp_path, "method: grid\ngrid_points: 1\n",
        "hydraulics.K_xv: {uniform: [0.01 1/rad, 0.0100002 1/rad]}",
        ["speed: 35 km/h", "speed: 35 km/h, gain: 0 rad/rad"])
    spec = load_study(study)
    result, _ = run_study(spec, sample(spec), jobs=1)
    status = np.asarray(result.status)
    assert np.all(status == "unstable")               # at every speed
    metrics = np.asarray(result.metrics)
    assert list(metrics[0, 0, 3:]) == [-1.0, -1.0]    # own schedule: not run
    assert list(metrics[0, 1, 3:]) != [-1.0, -1.0] and metrics[0, 1, 0] > 0


def test_a_variant_with_its_own_sweep_settings_is_refused_and_equal_stems_are_told_apart(
        tmp_path):
    """A study sweeps every vehicle with the base's settings: a variant that sets others is
    exit 2 naming them (not silently swept with the base's); two variants of one file name
    are labelled by the names given."""
    for name, extra in (("a", "lateral:\n  C_alpha_r: 20000 N/rad\n"),
                        ("b", "lateral:\n  tyre_lag: front-only\n")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "v.yaml").write_text(f"extends: {CLEVER}\nname: {name}\n{extra}",
                                                encoding="utf-8")
    study = tmp_path / "study.yaml"
    study.write_text(f"name: v\nvehicle: {CLEVER}\nmethod: grid\ngrid_points: 1\n"
                     "variants: [a/v.yaml, b/v.yaml]\n", encoding="utf-8")
    assert sorted(set(sample(load_study(study)).labels)) == ["a/v.yaml", "b/v.yaml"]
    with open(tmp_path / "b" / "v.yaml", "a", encoding="utf-8") as f:
        f.write("sweep:\n  k_max: 0.3 rad/rad\n")
    result = CliRunner().invoke(app, ["study", str(study), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2, result.output
    assert result.output.count("\n") == 1 and "sweep.k_max" in result.output


def _study_cli(study, out, *args, env=None):
    return CliRunner().invoke(app, ["study", str(study), "--out", str(out), "--jobs", "1",
                                    "--no-plots", *args], env=env)


def test_a_time_limit_no_run_meets_is_exit_3_and_leaves_no_chunk_in_the_cache(tmp_path):
    """TILTGAIN_TIME_LIMIT bounds each check's integration as it bounds simulate's: not a
    number is exit 2 before anything runs; a limit no run can meet stops every run of the
    check: exit 3 naming it, nothing written, and no chunk kept, so a rerun without the limit
    on the same cache computes the chunks and writes what a clean run writes (adv9 #2: the
    chunks were kept as results and every rerun repeated "2 runs failed", exit 0)."""
    study = _study_with_step_checks(tmp_path, "method: random\nsamples: 2\nseed: 1\n",
                                    "lateral.sigma_f: {uniform: [0.19 m, 0.21 m]}",
                                    ["speed: 30 km/h"])
    bad = _study_cli(study, tmp_path / "x", "-q", env={"TILTGAIN_TIME_LIMIT": "abc"})
    assert bad.exit_code == 2 and "TILTGAIN_TIME_LIMIT" in bad.output, bad.output
    clean = _study_cli(study, tmp_path / "clean", "--no-cache", "-q")
    assert clean.exit_code == 0, clean.output
    cache = tmp_path / "cache"
    limited = _study_cli(study, tmp_path / "o", "--cache", cache, "-q",
                         env={"TILTGAIN_TIME_LIMIT": "1e-9"})
    assert limited.exit_code == 3, limited.output
    assert limited.output.count("\n") == 1 and "check step_ayd_30kmh" in limited.output
    assert "none of its 2 runs finished" in limited.output and "wall-clock" in limited.output
    assert not (tmp_path / "o").exists()
    assert not list(cache.glob("*.chunk"))
    again = _study_cli(study, tmp_path / "o", "--cache", cache)
    assert again.exit_code == 0, again.output
    assert "found finished" not in again.output and "runs failed" not in again.output
    for name in ("study.csv", "study.json"):
        assert (tmp_path / "o" / name).read_bytes() == (tmp_path / "clean" / name).read_bytes()
    assert len(list(cache.glob("*.chunk"))) == 1       # a clean chunk is kept


def _failing_runs(monkeypatch, error, first_only):
    """run_manoeuvre raising ``error`` (for the first vehicle's sigma_f only, or always)."""
    import tiltgain.nonlinear.runs as runs

    real = runs.run_manoeuvre
    seen = []

    def run(cfg, *args, **kw):
        seen.append(cfg.vehicle.lateral.sigma_f)
        if not first_only or cfg.vehicle.lateral.sigma_f == seen[0]:
            raise error("a failure made by the test")
        return real(cfg, *args, **kw)

    monkeypatch.setattr(runs, "run_manoeuvre", run)


@pytest.mark.parametrize("kind", ["time", "model"])
def test_some_failed_check_runs_are_exit_0_and_only_model_failures_are_kept(
        tmp_path, monkeypatch, kind):
    """One vehicle's run fails, the other's finishes: exit 0, the failure counted (and its
    cells empty). A run stopped at the wall-clock limit is the machine's matter: its chunk is
    not kept (a note says so) and a rerun computes it; one the model cannot finish is the
    vehicle's: kept, and found again."""
    from tiltgain.errors import SolverError, TimeLimitError

    study = _study_with_step_checks(tmp_path, "method: random\nsamples: 2\nseed: 1\n",
                                    "lateral.sigma_f: {uniform: [0.19 m, 0.21 m]}",
                                    ["speed: 30 km/h"])
    cache = tmp_path / "cache"
    with monkeypatch.context() as m:
        _failing_runs(m, TimeLimitError if kind == "time" else SolverError, first_only=True)
        part = _study_cli(study, tmp_path / "o", "--cache", cache)
    assert part.exit_code == 0, part.output
    assert "1 runs failed" in part.output
    doc = json.loads((tmp_path / "o" / "study.json").read_text(encoding="utf-8"))
    stats = doc["statistics"]["checks"]["step_ayd_30kmh"]
    assert (stats["ran"], stats["failed"], stats["timed_out"], stats["not_run"]) == \
        (1, 1, 1 if kind == "time" else 0, 0)
    kept = list(cache.glob("*.chunk"))
    if kind == "time":
        assert not kept and "not kept in the cache" in part.output
        again = _study_cli(study, tmp_path / "o", "--cache", cache)
        assert again.exit_code == 0 and "runs failed" not in again.output, again.output
    else:
        assert len(kept) == 1
        again = _study_cli(study, tmp_path / "o", "--cache", cache)
        assert again.exit_code == 0 and "1 found finished" in again.output, again.output
        assert "1 runs failed" in again.output
        with monkeypatch.context() as m:      # every run fails: no answer, exit 3, kept
            _failing_runs(m, SolverError, first_only=False)
            every = _study_cli(study, tmp_path / "o2", "--cache", tmp_path / "c2")
        assert every.exit_code == 3 and "model or its solver failed" in every.output, \
            every.output
        assert not (tmp_path / "o2").exists() and len(list((tmp_path / "c2").glob("*.chunk")))


def test_a_study_none_of_whose_samples_is_a_vehicle_is_bad_input(tmp_path):
    """Sampling lateral.a without lateral.b can give no vehicle (L = a + b): exit 2 naming
    the study file, the cross-check and the sampled key, nothing written (adv9 #9: exit 0
    with an empty study); the Python API raises the same ConfigError. A study some of whose
    samples are vehicles is a result (exit 0, counted)."""
    from tiltgain import write_study
    from tiltgain.errors import ConfigError

    study = tmp_path / "study.yaml"
    body = (f"name: mix\nvehicle: {Path(__file__).resolve().parents[1] / 'configs'}"
            "/clever.yaml\nmethod: lhs\nsamples: 6\nseed: 3\nparameters:\n"
            "  lateral.a: {uniform: [1.5 m, 1.6 m]}\n")
    study.write_text(body, encoding="utf-8")
    result = _study_cli(study, tmp_path / "o", "--report")
    assert result.exit_code == 2, result.output
    assert result.output.count("\n") == 1 and str(study) in result.output
    assert "L=a+b" in result.output and "lateral.a" in result.output
    assert not (tmp_path / "o").exists()
    with pytest.raises(ConfigError, match="every one of the 6 sampled vehicles"):
        write_study(study, tmp_path / "api", jobs=1, plots=False)
    assert not (tmp_path / "api").exists()
    # one sample on the bundled a (1.5 m of L 2.5 m with b 1.0 m): a vehicle among others
    study.write_text(body.replace("method: lhs\nsamples: 6\nseed: 3", "method: grid\n"
                                  "grid_points: 3").replace("[1.5 m, 1.6 m]", "[1.52 m, 1.6 m]"),
                     encoding="utf-8")
    mixed = _study_cli(study, tmp_path / "o")
    assert mixed.exit_code == 0 and "2 of 3 sampled vehicles fail" in mixed.output, \
        mixed.output


def test_checks_that_would_share_their_columns_are_refused_truthfully(tmp_path):
    """Two manoeuvre files of one name (a/step.yaml, b/step.yaml) at one speed would be the
    same columns: exit 2 saying so (not that they are the same check); the same check twice
    is named as such."""
    root = Path(__file__).resolve().parents[1]
    for name, source in (("a", "step-ayd.yaml"), ("b", "severe-step.yaml")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "step.yaml").write_bytes(
            (root / "configs" / "manoeuvres" / source).read_bytes())
    study = tmp_path / "study.yaml"
    for second, words in (("b/step.yaml", "would both be the columns"),
                          ("a/step.yaml", "the same check twice")):
        study.write_text(f"name: x\nvehicle: {root / 'configs' / 'clever.yaml'}\n"
                         "parameters:\n  lateral.m: {uniform: [400 kg, 410 kg]}\nchecks:\n"
                         "  - {manoeuvre: a/step.yaml, speed: 30 km/h}\n"
                         f"  - {{manoeuvre: {second}, speed: 30 km/h}}\n", encoding="utf-8")
        result = CliRunner().invoke(app, ["study", str(study), "--out", str(tmp_path / "o")])
        assert result.exit_code == 2 and words in result.output, result.output


def test_a_check_must_fit_the_integrator_settings_as_simulate_requires(tmp_path):
    """A check's manoeuvre is held to simulate's rule (8 samples a period of its fastest
    frequency at nonlinear.sample_rate) before any vehicle is swept: exit 2 naming the
    check, not results sampled too coarsely."""
    from tiltgain.errors import ConfigError
    from tiltgain.io.inputs.study_file import load_study

    clever = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"
    (tmp_path / "fast.yaml").write_text(
        "name: fast sine\ndescription: ''\ninput: a_yd\nduration: 1 s\nsignal:\n  type: sine\n"
        "  amplitude: 1 m/s^2\n  frequency: 30 Hz\n  start: 0 s\n", encoding="utf-8")
    study = tmp_path / "s.yaml"
    study.write_text(f"name: f\nvehicle: {clever}\nmethod: random\nsamples: 6\nseed: 3\n"
                     "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
                     "checks:\n  - {manoeuvre: fast.yaml, speed: 30 km/h}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"checks\[0\]: .*fast.yaml: signal: a frequency of "
                                          r"30 Hz needs nonlinear.sample_rate >= 240 Hz"):
        load_study(study)


def test_check_labels_and_parameter_columns_are_letters_digits_and_underscores(tmp_path):
    """Every study.csv column survives numpy.genfromtxt's default deletechars (adv9 #6): a
    manoeuvre file named with - . and a space, a speed and a gain with decimals, and
    dotted parameter keys (``lateral.m`` -> ``lateral__m``, mapped in parameter_columns)."""
    import re

    from tiltgain.io.reports.study_tables import study_columns

    root = Path(__file__).resolve().parents[1]
    man = tmp_path / "lane-change.v2 x.yaml"
    man.write_bytes((root / "configs" / "manoeuvres" / "step-ayd.yaml").read_bytes())
    study = tmp_path / "study.yaml"
    study.write_text(f"name: x\nvehicle: {root / 'configs' / 'clever.yaml'}\n"
                     "parameters:\n  lateral.m: {uniform: [400 kg, 410 kg]}\n"
                     "  front_tyre.C_alpha: {uniform: [10 1/rad, 12 1/rad]}\nchecks:\n"
                     f"  - {{manoeuvre: '{man.name}', speed: 32.5 km/h, gain: 0.0015 rad/rad}}\n",
                     encoding="utf-8")
    spec = load_study(study)
    assert [c.label for c in spec.checks] == ["lane_change_v2_x_32p5kmh_k0p0015"]
    columns = list(study_columns(spec))
    assert "lateral__m" in columns and "front_tyre__C_alpha" in columns
    assert all(re.fullmatch(r"[A-Za-z0-9_]+", c) for c in columns), columns
    assert len(set(columns)) == len(columns)
