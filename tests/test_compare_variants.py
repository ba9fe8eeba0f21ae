"""``tiltgain compare``: checked against sweeps of each file computed separately."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app
from tiltgain.config import Override
from tiltgain.design.sweep import sweep
from tiltgain.design.variants import compare_schedules, parameter_changes, percent_change
from tiltgain.io.inputs.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


TYRES = ROOT / "configs" / "variants" / "rear-tyres.yaml"
SOFT = ROOT / "configs" / "variants" / "softer-rear-suspension.yaml"
SPEEDS = "20,30,90"


def _sweeps():
    speeds = [Override("sweep.speeds", SPEEDS)]
    return [sweep(load_config(p, speeds)) for p in (CLEVER, TYRES, SOFT)]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp") / "cmp"
    result = CliRunner().invoke(app, ["compare", str(CLEVER), str(TYRES), str(SOFT), "--out",
                                      str(out), "--speeds", SPEEDS])
    assert result.exit_code == 0, result.output
    return out, result.output


@pytest.mark.slow
def test_writes_markdown_csv_json_and_plots(run):
    out, output = run
    names = sorted(p.name for p in out.glob("[!.]*"))
    assert names == ["compare.csv", "compare.json", "compare.md", "compare.meta.json",
                     "compare_dfz.png", "compare_k_dtheta.png"]
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = (out / "compare.md").read_text(encoding="utf-8")
    assert md in output  # the same table on the terminal
    assert "[1/3]" not in output  # no progress when not on a terminal


def test_parameters_are_only_those_that_differ(run):
    out, _ = run
    doc = json.loads((out / "compare.json").read_text(encoding="utf-8"))
    keys = [p["key"] for p in doc["parameters"]]
    assert keys == ["lateral.C_alpha_r", "suspension.C_s", "suspension.K_s"]
    car = doc["parameters"][0]
    assert car["base"] == 15700
    assert car["variants"]["rear-tyres"] == {"value": 20000,
                                             "change_pct": pytest.approx(27.3885, rel=1e-5)}
    assert car["variants"]["softer-rear-suspension"]["change_pct"] == 0
    md = (out / "compare.md").read_text(encoding="utf-8")
    assert "| `lateral.C_alpha_r` | N/rad | 15700 | 20000 (+27.4%) | = |" in md
    assert "lateral.a`" not in md


def test_speed_table_matches_separate_sweeps(run):
    out, _ = run
    base, tyres, soft = _sweeps()
    doc = json.loads((out / "compare.json").read_text(encoding="utf-8"))
    labels = ["clever", "rear-tyres", "softer-rear-suspension"]
    assert [f["label"] for f in doc["files"]] == labels
    assert [f["config_sha256"] for f in doc["files"]] == [s.config.digest()
                                                          for s in (base, tyres, soft)]
    assert [s["speed_kmh"] for s in doc["speeds"]] == [20, 30, 90]
    for i, speed in enumerate(doc["speeds"]):
        rows = [s.rows[i] for s in (base, tyres, soft)]
        for label, row in zip(labels, rows, strict=True):
            entry = speed["files"][label]
            assert entry["K_dtheta"] == pytest.approx(row.K_dtheta, rel=1e-5)
            assert entry["status"] == row.status
            assert entry["dfz_peak"] == pytest.approx(row.dfz_peak, rel=1e-5)
            assert entry["ay_peak_rise_db"] == pytest.approx(row.ay_peak_rise_db, rel=1e-5,
                                                             abs=1e-6)
            assert entry["d_K_dtheta"] == pytest.approx(row.K_dtheta - rows[0].K_dtheta,
                                                        rel=1e-5, abs=1e-9)
            assert entry["d_dfz_peak"] == pytest.approx(row.dfz_peak - rows[0].dfz_peak,
                                                        rel=1e-5, abs=1e-9)
        # the worst, ranked here independently: infeasible, then load transfer, then ay rise
        ranked = sorted(zip(labels, rows, strict=True),
                        key=lambda lr: (lr[1].status != "ok", lr[1].dfz_peak,
                                        lr[1].ay_peak_rise_db))
        assert speed["worst"] == ranked[-1][0]
    # 30 km/h: the stiffer rear tyres need more gain and transfer the most load
    at30 = doc["speeds"][1]["files"]
    assert at30["rear-tyres"]["d_K_dtheta"] > 0
    assert doc["speeds"][1]["worst"] == "rear-tyres"


def test_csv_has_a_row_per_speed_and_file(run):
    out, _ = run
    text = (out / "compare.csv").read_text(encoding="utf-8")
    assert text.startswith("speed_kmh,label,")
    meta = json.loads((out / "compare.meta.json").read_text(encoding="utf-8"))
    assert meta["table"] == "compare.csv" and meta["columns"]["K_dtheta"] == "rad/rad"
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == 3 * 3
    assert {r["label"] for r in rows} == {"clever", "rear-tyres", "softer-rear-suspension"}
    assert sum(r["worst"] == "yes" for r in rows) == 3
    assert all(r["d_K_dtheta"] == "0.0" for r in rows if r["label"] == "clever")
    for r in rows:
        for value in r.values():
            assert value.lower() not in ("nan", "inf", "-inf")


def test_outputs_are_byte_identical_on_a_rerun(run, tmp_path):
    out, _ = run
    again = tmp_path / "again"
    result = CliRunner().invoke(app, ["compare", str(CLEVER), str(TYRES), str(SOFT), "--out",
                                      str(again), "--speeds", SPEEDS, "--no-plots", "-q"])
    assert result.exit_code == 0
    assert result.output == ""
    for name in ("compare.md", "compare.csv", "compare.json"):
        assert (again / name).read_bytes() == (out / name).read_bytes()


def test_identical_files_differ_in_nothing(clever):
    assert parameter_changes(clever, [clever]) == ()
    base = sweep(load_config(CLEVER, [Override("sweep.speeds", "30")]))
    c = compare_schedules(base, [base], ["a", "b"])
    assert c.speeds[0].files[1].d_K_dtheta == 0
    assert c.speeds[0].worst == 0  # ties go to the first file


def test_percent_change():
    assert percent_change(200, 250) == 25
    assert percent_change(-2, -1) == 50
    assert percent_change(0, 1) is None
    assert percent_change("a", "b") is None


def test_bad_variant_is_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: nowhere.yaml\n", encoding="utf-8")
    result = CliRunner().invoke(app, ["compare", str(CLEVER), str(bad), "--out",
                                      str(tmp_path / "o")])
    assert result.exit_code == 2
    assert not (tmp_path / "o").exists()


def test_progress_only_on_a_terminal_without_ci(monkeypatch, capsys):
    from tiltgain.cli import progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(progress.sys, "stderr", Tty())
    monkeypatch.delenv("CI", raising=False)
    assert progress.progress_wanted()
    with progress.Progress() as p:
        p(1, 2, "sweeping a")
    assert "[1/2] sweeping a" in progress.sys.stderr.getvalue()
    assert progress.sys.stderr.getvalue().endswith("\r")      # the line is cleared at the end
    monkeypatch.setenv("CI", "true")
    assert not progress.progress_wanted()
    monkeypatch.setattr(progress.sys, "stderr", io.StringIO())
    monkeypatch.delenv("CI")
    assert not progress.progress_wanted()


def test_files_with_different_speeds():
    from tiltgain.io.reports.variants_report import variants_csv, variants_json, variants_markdown

    base = sweep(load_config(CLEVER, [Override("sweep.speeds", "30,60")]))
    other = sweep(load_config(TYRES, [Override("sweep.speeds", "60,90")]))
    c = compare_schedules(base, [other], ["clever", "rear-tyres"])
    assert [s.speed_kmh for s in c.speeds] == [30, 60, 90]
    assert c.speeds[0].files[1] is None and c.speeds[0].worst == 0
    assert c.speeds[2].files[0] is None and c.speeds[2].worst == 1
    assert c.speeds[2].files[1].d_K_dtheta is None
    assert c.speeds[1].files[1].d_K_dtheta == pytest.approx(
        other.rows[0].K_dtheta - base.rows[1].K_dtheta)
    assert any(p.key == "sweep.speeds" for p in c.parameters)
    md = variants_markdown(c)
    assert "| 90 | – |" in md
    doc = json.loads(variants_json(c))
    assert list(doc["speeds"][2]["files"]) == ["rear-tyres"]
    assert doc["speeds"][2]["files"]["rear-tyres"]["d_K_dtheta"] is None
    assert len(variants_csv(c).splitlines()) == 1 + 4


def test_a_variant_whose_model_fails_is_named(tmp_path):
    """Exit 3, one line that starts with the failing variant's file (of several given)."""
    root = Path(__file__).resolve().parents[1]
    soft = tmp_path / "soft.yaml"
    soft.write_text(f"extends: {root / 'configs' / 'clever.yaml'}\n"
                    "suspension: {K_s: 100 N/m}\n", encoding="utf-8")
    result = CliRunner().invoke(app, ["compare", str(root / "configs" / "clever.yaml"),
                                      str(soft), "--out", str(tmp_path / "c")])
    assert result.exit_code == 3, result.output
    assert result.output.count("\n") == 1 and f"error: {soft}: " in result.output, result.output
    assert not (tmp_path / "c").exists()
