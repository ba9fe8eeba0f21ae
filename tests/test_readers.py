"""Every CSV tiltgain writes, read with the readers' defaults: csv, numpy, pandas, polars.

Each has one header row and no comment line (its provenance is in ``<name>.meta.json``),
numbers in float form (so a column has one type in every file and tables concatenate), the
status as text beside a numeric code. The README's reader examples run here as written.
pandas and polars are in the test extra; where one is not installed its part is skipped with
the reason.
"""

from __future__ import annotations

import csv
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
MANOEUVRES = ROOT / "configs" / "manoeuvres"


def run(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    return result


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """One folder per command, on small settings: {csv name: path}."""
    base = tmp_path_factory.mktemp("readers")
    run("sweep", CLEVER, "--out", base / "sweep", "--no-plots", "-q")
    run("sweep", CLEVER, "--out", base / "sweep2", "--no-plots", "-q", "--speeds",
        "30,45,60", "--infeasible", "least-rise")
    run("bode", CLEVER, "--speed", 30, "--gain", 0, "--gain", 0.4, "--out", base / "bode",
        "--no-plots")
    run("simulate", CLEVER, MANOEUVRES / "step-ayd.yaml", "--speed", 30, "--gain", 0,
        "--gain", 0.4, "--out", base / "sim", "--no-plots", "-q")
    run("sensitivity", CLEVER, "--out", base / "sens", "--no-plots", "-q", "--speeds", "30,60")
    run("compare", CLEVER, ROOT / "configs" / "variants" / "rear-tyres.yaml", "--out",
        base / "cmp", "--no-plots", "-q", "--speeds", "30,60")
    study = base / "study.yaml"
    eq57 = ROOT / "tests" / "golden" / "clever-eq57.yaml"   # the quicker robust schedule
    study.write_text(f"name: t\nvehicle: {eq57}\nmethod: lhs\nsamples: 4\nseed: 1\n"
                     "parameters:\n  lateral.sigma_f: {uniform: [0.15 m, 0.25 m]}\n",
                     encoding="utf-8")
    run("sweep", eq57, "--robust", study, "--out", base / "robust", "--no-plots", "-q",
        "--speeds", "30,60")
    # a study with dotted parameter keys and a check whose manoeuvre has a - in its name
    sampled = base / "sampled.yaml"
    sampled.write_text(f"name: t\nvehicle: {CLEVER}\nmethod: grid\ngrid_points: 2\n"
                       "parameters:\n  lateral.m: {uniform: [400 kg, 410 kg]}\n"
                       "  hydraulics.K_xv: {uniform: [0.3 1/rad, 0.5 1/rad]}\n"
                       f"checks:\n  - {{manoeuvre: {MANOEUVRES / 'step-ayd.yaml'}, "
                       "speed: 30 km/h}\n", encoding="utf-8")
    run("study", sampled, "--out", base / "study", "--no-plots", "-q", "--jobs", "1",
        "--no-cache")
    run("compare-models", CLEVER, "--out", base / "cm", "--no-plots", "-q")
    run("linearise", CLEVER, "--speed", 30, "--out", base / "lin", "--no-plots", "-q")
    return {"schedule": base / "sweep" / "schedule.csv",
            "schedule2": base / "sweep2" / "schedule.csv",
            "bode": base / "bode" / "bode.csv", "timeseries": base / "sim" / "timeseries.csv",
            "sensitivity": base / "sens" / "sensitivity.csv",
            "compare": base / "cmp" / "compare.csv", "robust": base / "robust" / "robust.csv",
            "study": base / "study" / "study.csv", "chirps": base / "cm" / "chirps.csv",
            "linearise": base / "lin" / "linearise.csv"}


CSVS = ["schedule", "bode", "timeseries", "sensitivity", "compare", "robust", "study",
        "chirps", "linearise"]
TEXT_COLUMNS = {"status", "label", "worst", "parameter", "symbol", "unit", "assumed",
                "disagree", "limiting_label", "table_status", "variant", "digest",
                "vehicle_check", "all_ok", "case", "response", "model"}
INTEGER_COLUMNS = {"status_code", "run", "limiting_vehicle", "vehicle", "vehicle_check_code"}


def _text_or_integer(column):
    """study.csv's per-speed status columns: status_<speed>kmh text, status_code_<speed>kmh
    whole numbers."""
    if column in TEXT_COLUMNS:
        return "text"
    if column in INTEGER_COLUMNS or column.startswith("status_code_"):
        return "integer"
    return "text" if column.startswith("status_") else None


@pytest.mark.parametrize("name", CSVS)
@pytest.mark.slow
def test_one_header_row_no_comment_and_a_sidecar(outputs, name):
    path = outputs[name]
    text = path.read_text(encoding="utf-8")
    assert not any(line.startswith("#") for line in text.splitlines())
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert rows and None not in rows[0]
    meta = json.loads(path.with_name(path.stem + ".meta.json").read_text(encoding="utf-8"))
    assert meta["table"] == path.name
    assert list(meta["columns"]) == list(rows[0])
    assert meta["config_sha256"] if "config_sha256" in meta else meta["files"]
    import hashlib

    assert meta["table_sha256"] == hashlib.sha256(text.encode("utf-8")).hexdigest()
    # every number is in float form, except the integer counters
    for column in rows[0]:
        for r in rows:
            cell = r[column]
            if cell == "" or _text_or_integer(column) == "text":
                continue
            if _text_or_integer(column) == "integer":
                assert re.fullmatch(r"\d+", cell), (column, cell)
            else:
                assert re.fullmatch(r"-?\d+\.\d*(e[-+]\d+)?|-?\d(\.\d+)?e[-+]\d+", cell), \
                    (column, cell)


@pytest.mark.parametrize("name", CSVS)
def test_numpy_genfromtxt_with_names(outputs, name):
    data = np.genfromtxt(outputs[name], delimiter=",", names=True, dtype=None,
                         encoding="utf-8")
    with outputs[name].open(newline="", encoding="utf-8") as f:
        header = next(csv.reader(f))
    assert list(data.dtype.names) == header
    for column in header:
        kind = data.dtype[column].kind
        if _text_or_integer(column) == "text":
            continue
        assert kind in "fiub" or (kind == "U" and _text_or_integer(column) is None
                                  and name == "compare"), (column, kind)
    if name == "schedule":
        assert data["status"][:3].tolist() == ["held", "held", "ok"]
        assert data["status_code"][:3].tolist() == [1, 1, 0]
        assert data.dtype["K_dtheta"].kind == "f" and data.dtype["speed_kmh"].kind == "f"
    # the default (dtype=float) reads every number, the text columns as NaN
    plain = np.genfromtxt(outputs[name], delimiter=",", names=True)
    assert np.isfinite(plain[header[-1] if name == "schedule" else header[0]]).all() or \
        name in ("compare", "sensitivity", "robust", "chirps")


@pytest.mark.parametrize("name", CSVS)
@pytest.mark.slow
def test_pandas_reads_floats(outputs, name):
    pandas = pytest.importorskip("pandas", reason="pandas is not installed "
                                 "(pip install '.[test]')")
    frame = pandas.read_csv(outputs[name])
    with outputs[name].open(newline="", encoding="utf-8") as f:
        assert list(frame.columns) == next(csv.reader(f))     # every name as written
    for column in frame.columns:
        if _text_or_integer(column) is not None:
            continue
        assert frame[column].dtype.kind == "f", (name, column, frame[column].dtype)


@pytest.mark.slow
def test_the_disagree_column_is_text_when_every_speed_agrees(tmp_path):
    """sensitivity.csv's ``disagree`` is text in every file: ``none`` where the two steps
    agree at every speed (a column of empty cells is read as numbers)."""
    pandas = pytest.importorskip("pandas", reason="pandas is not installed "
                                 "(pip install '.[test]')")
    run("sensitivity", CLEVER, "--out", tmp_path / "s", "--no-plots", "-q", "--speeds", "30")
    frame = pandas.read_csv(tmp_path / "s" / "sensitivity.csv")
    assert frame["disagree"].dtype.kind == "O" and frame["disagree"].notna().all()


@pytest.mark.slow
def test_polars_concatenates_tables_of_different_vehicles_and_grids(outputs):
    polars = pytest.importorskip("polars", reason="polars is not installed "
                                 "(pip install '.[test]')")
    # issue 16 item 9: criterion_excess_db was Int64 in one table and Float64 in another
    frames = [polars.read_csv(outputs[k]) for k in ("schedule", "schedule2")]
    frames.append(polars.read_csv(ROOT / "tables" / "neutral-rear-steer" / "schedule.csv"))
    both = polars.concat(frames)
    assert both.height == sum(f.height for f in frames)
    assert both.schema["criterion_excess_db"] == polars.Float64
    assert both.schema["status"] == polars.String and both.schema["status_code"] == polars.Int64
    for name in CSVS:
        frame = polars.read_csv(outputs[name])
        for column, dtype in frame.schema.items():
            if _text_or_integer(column) is None:
                assert dtype == polars.Float64, (name, column, dtype)


def _readme_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    part = text.split("Any reader loads it with its defaults")[1].split("- `schedule.h`")[0]
    return [re.sub(r"^  ", "", b, flags=re.M) for b in re.findall(r"```python\n(.*?)```",
                                                                  part, flags=re.S)]


@pytest.mark.slow
def test_the_readme_reader_examples_run(outputs, tmp_path, monkeypatch):
    blocks = _readme_blocks()
    assert len(blocks) == 3
    (tmp_path / "out").mkdir()
    (tmp_path / "out-all").mkdir()
    for folder in ("out", "out-all"):
        for f in outputs["schedule"].parent.iterdir():
            (tmp_path / folder / f.name).write_bytes(f.read_bytes())
    monkeypatch.chdir(tmp_path)
    ran = []
    for block in blocks:
        module = re.search(r"^import (pandas|polars)", block, flags=re.M)
        if module:
            try:
                __import__(module.group(1))
            except ImportError:
                continue
        namespace: dict = {}
        exec(compile(block, "README.md", "exec"), namespace)
        ran.append(namespace)
    assert float(ran[0]["k_30"][0]) == pytest.approx(0.429538)   # golden clever_k_dtheta_30kmh
    assert ran[0]["rows"][2]["status"] == "ok"
    assert os.getcwd() == str(tmp_path)


def test_compare_labels_of_hostile_file_names_read_alike_in_every_reader(tmp_path):
    """compare.csv labels files by name: a comma, a quote, ``#``, white space or a control or
    bidi character in a name is written ``_`` (as study.csv's variants), so that the csv
    module, pandas and numpy.genfromtxt (which knows no quotes and ends a line at ``#``)
    read the same 11 columns and the labels of compare.json; two names alike after that keep
    labels of their own."""
    pandas = pytest.importorskip("pandas", reason="pandas is not installed "
                                 "(pip install '.[test]')")
    base = tmp_path / "base.yaml"
    base.write_text(f"extends: {CLEVER}\nsweep:\n  speeds: 30,60 km/h\n", encoding="utf-8")
    names = ["my vehicle,2.yaml", 'a"b.yaml', '"q.yaml', "h#1.yaml", "t\tab.yaml",
             "new\nline.yaml", "r\u202eev.yaml", "my vehicle 2.yaml"]
    for name in names:
        (tmp_path / name).write_text("extends: base.yaml\n", encoding="utf-8")
    out = tmp_path / "cmp"
    run("compare", base, *(tmp_path / n for n in names), "--out", out, "--no-plots", "-q")
    labels = [f["label"] for f in json.loads((out / "compare.json").read_text("utf-8"))["files"]]
    assert len(set(labels)) == len(labels) == 1 + len(names)
    assert labels[2:5] == ["a_b", "_q", "h_1"] and labels[1].endswith("my_vehicle_2.yaml")
    path = out / "compare.csv"
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert {len(r) for r in rows} == {11}
    per_speed = labels * 2
    assert [r[1] for r in rows[1:]] == per_speed
    frame = pandas.read_csv(path)
    assert frame.shape == (len(per_speed), 11) and frame["label"].tolist() == per_speed
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert len(data.dtype.names) == 11 and data["label"].tolist() == per_speed
