"""The workflows (tiltgain.workflows): the jobs of the command line as plain functions.

The command line only parses options, calls one workflow and reports, so the same call from
Python writes the same bytes; the workflows read each input once and raise the error family's
member that names what is at fault.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import tiltgain
from tiltgain.errors import ConfigError, EnvironmentSetupError, InputError, OutputError

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
VARIANT = ROOT / "configs" / "variants" / "heavier-driver.yaml"


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_python_api_writes_the_bytes_of_the_command_line(cli, tmp_path):
    args = ["--speeds", "20,30,60", "--format", "csv,h,json,dcm", "--no-plots"]
    assert cli("sweep", CLEVER, *args, "--out", tmp_path / "cli").exit_code == 0
    run = tiltgain.write_sweep(CLEVER, tmp_path / "api", formats=("csv", "h", "json", "dcm"),
                               plots=False,
                               overrides=[tiltgain.Override("sweep.speeds", "20,30,60",
                                                            "--speeds")])
    assert run.written == ("schedule.csv", "schedule.meta.json", "schedule.h",
                           "schedule.json", "schedule.dcm")
    assert _files(tmp_path / "api") == _files(tmp_path / "cli")
    assert [r.status for r in run.schedule.rows] == ["held", "ok", "ok"]


def test_an_undecided_schedule_writes_nothing(tmp_path):
    run = tiltgain.write_sweep(CLEVER, tmp_path / "out", plots=False,
                               overrides=[tiltgain.Override("sweep.infeasible", "fail")])
    assert run.schedule.undecided and run.written == ()
    assert not (tmp_path / "out").exists()


def test_check_reads_the_vehicle_file_once(tmp_path, monkeypatch):
    from tiltgain.io.inputs import extends

    made = tmp_path / "made"
    given = [tiltgain.Override("lateral.sigma_r", "0.3", "--set"),
             tiltgain.Override("sweep.speeds", "30,60", "--speeds")]
    assert tiltgain.check_tables(CLEVER, made, overrides=given, update=True).ok
    reads: list[Path] = []
    real = extends.read_yaml
    monkeypatch.setattr(extends, "read_yaml", lambda path: reads.append(path) or real(path))
    # the same values written another way: every format compares its recorded overrides
    # with this check's, and none is stale (with tolerances: the files record the overrides
    # as they were written, so their bytes differ)
    result = tiltgain.check_tables(CLEVER, made, tolerance=True, overrides=[
        tiltgain.Override("lateral.sigma_r", "0.3 m", "--set"),
        tiltgain.Override("sweep.speeds", "30:60:30", "--speeds")])
    assert result.ok and len(result.checks) == 3
    assert all(c.equivalent_overrides for c in result.checks)
    assert reads == [CLEVER]


def test_check_of_the_committed_tables_from_python():
    result = tiltgain.check_tables(CLEVER, ROOT / "tables" / "clever")
    assert result.ok, [c.path for c in result.failed]
    assert [fmt for fmt, _ in result.files] == ["csv", "h", "json", "c", "dcm", "cdfx", "a2l",
                                                   "mat"]


def test_output_problems_are_output_errors_exit_2(cli, tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="exists and is not a folder"):
        tiltgain.write_sweep(CLEVER, tmp_path / "file", plots=False)
    assert issubclass(OutputError, InputError) and not issubclass(OutputError, ConfigError)
    # --report into a path under a file: one line naming --report, exit 2
    result = cli("check", CLEVER, "--against", ROOT / "tables" / "clever", "--report",
                 tmp_path / "file" / "report.md")
    assert result.exit_code == 2, result.output
    assert f"tiltgain: error: --report {tmp_path / 'file' / 'report.md'}: cannot be " \
           "written" in result.output
    with pytest.raises(OutputError, match="cannot be written"):
        tiltgain.check_tables(CLEVER, tmp_path / "file" / "tables", update=True)


def test_a_bad_environment_variable_is_an_environment_error_exit_2(cli, tmp_path,
                                                                   monkeypatch):
    from tiltgain.cli.options import time_limit

    monkeypatch.setenv("TILTGAIN_TIME_LIMIT", "soon")
    with pytest.raises(EnvironmentSetupError, match="TILTGAIN_TIME_LIMIT: must be a number"):
        time_limit()
    result = cli("simulate", CLEVER, ROOT / "configs" / "manoeuvres" / "step-ayd.yaml",
                 "--speed", 30, "--gain", 0.4, "--out", tmp_path / "o")
    assert result.exit_code == 2
    assert "tiltgain: error: TILTGAIN_TIME_LIMIT: must be a number of seconds > 0, got " \
           "'soon'" in result.output
    assert not (tmp_path / "o").exists()


def test_compare_checks_its_output_folder_before_sweeping(tmp_path, monkeypatch):
    from tiltgain.design import sweep as sweep_module

    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.docx").write_text("mine")
    monkeypatch.setattr(sweep_module, "sweep", lambda *a, **k: pytest.fail("swept"))
    with pytest.raises(OutputError, match="notes.docx"):
        tiltgain.write_comparison(CLEVER, [VARIANT], tmp_path / "out", plots=False)


def test_compare_and_compare_models_write_different_file_names():
    from tiltgain.io.reports import model_comparison, variants_report

    assert not set(model_comparison.FILE_NAMES.values()) & set(
        variants_report.FILE_NAMES.values())


def test_the_python_api_names_every_workflow():
    for name in ("validate_vehicle", "show_vehicle", "write_sweep", "write_bode",
                 "write_simulation", "write_model_comparison", "write_comparison",
                 "check_tables", "write_sensitivity", "write_study", "run_study"):
        assert callable(getattr(tiltgain, name)), name
        assert name in dir(tiltgain)


@pytest.mark.parametrize("speed", [0.0, -8.0, float("nan")])
def test_the_api_refuses_a_speed_the_model_cannot_hold(speed, tmp_path):
    """run_manoeuvre, compare_models and write_simulation take a forward speed > 0 [m/s]:
    anything else is a ConfigError naming it (not a ZeroDivisionError, not a run at -8 m/s)."""
    from tiltgain import compare_models, load_config, load_manoeuvre
    from tiltgain.errors import ConfigError
    from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre
    from tiltgain.workflows.simulate import write_simulation

    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / "configs" / "clever.yaml")
    man = load_manoeuvre(root / "configs" / "manoeuvres" / "step-ayd.yaml")
    with pytest.raises(ConfigError, match="speed"):
        run_manoeuvre(cfg, man, speed, controller_settings(cfg, 8.0, [0.4]))
    with pytest.raises(ConfigError, match="speed"):
        compare_models(cfg, speed)
    with pytest.raises(ConfigError, match="speed"):
        write_simulation(root / "configs" / "clever.yaml",
                         root / "configs" / "manoeuvres" / "step-ayd.yaml", speed,
                         tmp_path / "o", gains=[0.4], plots=False)
    assert not (tmp_path / "o").exists()


def test_write_sweep_checks_its_settings_as_the_command_line_does(tmp_path):
    from tiltgain import write_sweep
    from tiltgain.errors import ConfigError

    clever = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"
    for kwargs, option in (({"formats": ("xls",)}, "--format"),
                           ({"nan_row": "middle"}, "--nan-row"),
                           ({"check_step_kmh": float("nan")}, "--check-step"),
                           ({"max_rows": 0, "refine": True}, "--max-rows")):
        with pytest.raises(ConfigError, match=option):
            write_sweep(clever, tmp_path / "o", plots=False, **kwargs)
    assert not (tmp_path / "o").exists()


def test_the_api_checks_gains_formats_and_study_sizes(tmp_path):
    """What the command line refuses, the functions refuse too: a negative gain
    (write_simulation, write_bode, naming their parameter ``gains``), an unknown Bode format,
    zero jobs or a negative chunk size (naming the option); nothing is written."""
    from tiltgain.workflows.bode import write_bode
    from tiltgain.workflows.simulate import write_simulation
    from tiltgain.workflows.study import write_study

    step = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"
    calls = [(lambda: write_simulation(CLEVER, step, 8.0, tmp_path / "o", gains=[-1.0],
                                       plots=False), "^gains: "),
             (lambda: write_bode(CLEVER, 8.0, tmp_path / "o", gains=[-1.0], plots=False),
              "^gains: "),
             (lambda: write_bode(CLEVER, 8.0, tmp_path / "o", formats=("xls",), plots=False),
              "--format"),
             (lambda: write_study(ROOT / "configs" / "studies" / "clever-spread.yaml",
                                  tmp_path / "o", jobs=0), "--jobs"),
             (lambda: write_study(ROOT / "configs" / "studies" / "clever-spread.yaml",
                                  tmp_path / "o", chunk_size=-1), "--chunk-size")]
    for call, option in calls:
        with pytest.raises(ConfigError, match=option):
            call()
    assert not (tmp_path / "o").exists()


def test_gains_may_be_an_array(tmp_path):
    """The gains of write_simulation and write_bode may be a numpy array (or empty with a
    schedule), as before their check."""
    import numpy as np

    from tiltgain.workflows.bode import write_bode
    from tiltgain.workflows.simulate import write_simulation

    step = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"
    run = write_simulation(CLEVER, step, 8.0, tmp_path / "s", gains=np.array([0.0, 0.4]),
                           plots=False)
    assert len(run.runs) == 2
    bode = write_bode(CLEVER, 8.0, tmp_path / "b", gains=np.array([0.0, 0.4]), plots=False)
    assert bode.gains == (0.0, 0.4)


def test_a_plain_string_of_formats_is_one_format(tmp_path):
    """formats="csv" is the csv table (as formats=("csv",)), not the formats 'c', 's', 'v'."""
    one = tiltgain.write_sweep(CLEVER, tmp_path / "one", formats="csv", plots=False)
    seq = tiltgain.write_sweep(CLEVER, tmp_path / "seq", formats=("csv",), plots=False)
    assert one.written == seq.written == ("schedule.csv", "schedule.meta.json")
    assert (tmp_path / "one" / "schedule.csv").read_bytes() == \
        (tmp_path / "seq" / "schedule.csv").read_bytes()
    bode = tiltgain.write_bode(CLEVER, 8.0, tmp_path / "bode", formats="csv", plots=False)
    assert "bode.csv" in bode.written


@pytest.mark.parametrize("given", [[("lateral.m", "410")], ["lateral.m=410"], "lateral.m=410",
                                   {"lateral.m": "410"}, 410])
def test_overrides_that_are_not_override_objects_are_a_config_error(tmp_path, given):
    with pytest.raises(ConfigError, match=r"^overrides: "):
        tiltgain.load_config(CLEVER, overrides=given)
    with pytest.raises(ConfigError, match=r"^overrides: "):
        tiltgain.write_sweep(CLEVER, tmp_path / "o", overrides=given, plots=False)
    assert not (tmp_path / "o").exists()
    assert tiltgain.load_config(CLEVER, overrides=None).overrides == {}
