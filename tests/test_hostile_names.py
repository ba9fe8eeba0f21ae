"""A vehicle name cannot change generated code or break a file (issue 16 item 2).

The name reaches every output's provenance. The vehicle file refuses what cannot be written
safely (control characters, line breaks, invisible format characters, more than 200
characters); every writer escapes the rest for its format (C comments and strings, A2L, XML,
DCM, JSON). Both are tested: names through the vehicle file, and names no file can hold given
straight to the writers, which must still produce the same code and valid files.
"""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app
from tiltgain.io.formats.provenance import TableSettings
from tiltgain.io.formats.tables import FORMATS, outputs

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"

PRINTABLE = ["*/ int injected = 1; /*", 'quote " and \' and `tick`', "back\\slash at end\\",
             "Ünïcødé 車 🚲 naïve", "??= ??/ trigraphs ??)", "--> ]]> </P> &amp; <x>",
             '"/begin CHARACTERISTIC x" /end', "END\nFUNKTIONEN".replace("\n", " ")]
UNPRINTABLE = ["line\nbreak #define X 1", "tab\there", "nul\x00", "escape \x1b[31m",
               "bidi \u202eevil", "line sep \u2028", "A" * 10_000]


def vehicle_file(tmp_path: Path, name: str) -> Path:
    text = CLEVER.read_text(encoding="utf-8")
    path = tmp_path / "hostile.yaml"
    path.write_text(text.replace("name: CLEVER (Berote, Darling & Plummer 2011, Table 1)",
                                 f"name: {json.dumps(name, ensure_ascii=False)}", 1),
                    encoding="utf-8")
    return path


@pytest.mark.parametrize("name", [n for n in UNPRINTABLE if "\u2028" not in n],
                         ids=lambda n: repr(n[:12]))
def test_the_vehicle_file_refuses_an_unprintable_or_long_name(tmp_path, name):
    result = CliRunner().invoke(app, ["validate", str(vehicle_file(tmp_path, name))])
    assert result.exit_code == 2, result.output
    lines = [t for t in result.output.splitlines() if t.strip()]
    assert len(lines) == 1 and "name" in lines[0] and "printable text" in lines[0]


def _code(text: str) -> str:
    """C text without comments and string literals: what a compiler turns into code."""
    text = re.sub(r"/\*.*?\*/", "/**/", text, flags=re.S)
    return re.sub(r'"(?:[^"\\\n]|\\.)*"', '""', text)


@pytest.fixture(scope="module")
def benign(schedule):
    s = TableSettings(formats=FORMATS, c_prefix="clever_", cal_prefix="clever_")
    return {name: text for fmt in FORMATS for name, text in outputs(schedule, fmt, s)}


@pytest.mark.parametrize("name", PRINTABLE + UNPRINTABLE, ids=lambda n: repr(n[:12]))
@pytest.mark.slow
def test_no_name_changes_generated_code_or_breaks_a_file(schedule, benign, tmp_path, name):
    hostile = dataclasses.replace(schedule, config=dataclasses.replace(schedule.config,
                                                                       name=name))
    s = TableSettings(formats=FORMATS, c_prefix="clever_", cal_prefix="clever_")
    files = {n: t for fmt in FORMATS for n, t in outputs(hostile, fmt, s)}
    for n in ("schedule.h", "schedule_cal.h", "schedule_cal.c", "schedule.a2l"):
        text = files[n]
        assert text.isascii(), n
        assert _code(text) == _code(benign[n]), n          # the code is the same
        assert len(text.splitlines()) == len(benign[n].splitlines()), n
        assert "injected = 1" not in _code(text)
    for n in ("schedule.dcm",):
        assert len(files[n].splitlines()) == len(benign[n].splitlines())
        assert all(line.startswith("*") for line in files[n].splitlines()[:4])
    root = ET.fromstring(files["schedule.cdfx"])                 # well-formed XML
    assert root.tag == "MSRSW"
    remark = root.find(".//CS-ENTRY/REMARK/P").text
    assert "config sha256" in remark
    for n in ("schedule.json", "schedule.meta.json"):
        assert json.loads(files[n])["vehicle"] == name             # JSON keeps it exactly
    from tiltgain.io.formats.matlab import read_mat

    if name in PRINTABLE:       # MAT char arrays cannot hold NUL (a space when read back)
        assert read_mat(files["schedule.mat"])["provenance"]["vehicle"] == name
    cc = shutil.which("gcc")
    if cc is None:   # reported, not dropped: the files were checked, the code not compiled
        pytest.skip("gcc is not installed (apt-get install gcc): the generated C was checked "
                    "but not compiled")
    if cc:
        for n, text in files.items():
            if isinstance(text, str):
                (tmp_path / n).write_text(text, encoding="utf-8")
        main = tmp_path / "main.c"
        main.write_text('#include "schedule.h"\nint main(void)\n{\n'
                        "    return clever_k_dtheta_at(30.0f) > 0.0f ? 0 : 1;\n}\n")
        for src in (main, tmp_path / "schedule_cal.c"):
            proc = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic",
                                   "-Wcomment", "-Wtrigraphs", "-trigraphs", "-c", str(src),
                                   "-o", str(tmp_path / "x.o")], capture_output=True,
                                  text=True, cwd=tmp_path)
            assert proc.returncode == 0, proc.stderr
            symbols = subprocess.run(["nm", str(tmp_path / "x.o")], capture_output=True,
                                     text=True).stdout
            assert "injected" not in symbols


@pytest.mark.parametrize("name", PRINTABLE, ids=lambda n: repr(n[:12]))
@pytest.mark.slow
def test_a_printable_name_goes_through_sweep_check_and_show(tmp_path, name):
    path = vehicle_file(tmp_path, name)
    out = tmp_path / "out"
    runner = CliRunner()
    result = runner.invoke(app, ["sweep", str(path), "--out", str(out), "--no-plots", "-q",
                                 "--format", ",".join(FORMATS), "--speeds", "30,60"])
    assert result.exit_code == 0, result.output
    assert json.loads((out / "schedule.json").read_text(encoding="utf-8"))["vehicle"] == name
    result = runner.invoke(app, ["check", str(path), "--against", str(out), "--speeds",
                                 "30,60"])
    assert result.exit_code == 0, result.output          # check reads back what it wrote
    shown = runner.invoke(app, ["show", str(path)])
    assert shown.exit_code == 0, shown.output
    again = tmp_path / "shown.yaml"
    again.write_text(shown.output, encoding="utf-8")
    validated = runner.invoke(app, ["validate", str(again)])
    assert validated.exit_code == 0, validated.output     # show's output reads back
    digest = re.search(r"config sha256 ([0-9a-f]{64})", shown.output).group(1)
    from tiltgain.io.inputs.vehicle_file import load_config

    assert load_config(again).digest() == load_config(path).digest() == digest
    assert load_config(again).name == name


def manoeuvre_file(tmp_path: Path, key: str, text: str) -> Path:
    """configs/manoeuvres/step-ayd.yaml with ``key`` (name or description) set to ``text``."""
    lines = (ROOT / "configs" / "manoeuvres" / "step-ayd.yaml").read_text(
        encoding="utf-8").splitlines()
    start = next(i for i, t in enumerate(lines) if t.startswith(f"{key}:"))
    end = next(i for i in range(start + 1, len(lines)) if not lines[i].startswith(" "))
    lines[start:end] = [f"{key}: {json.dumps(text, ensure_ascii=False)}"]
    path = tmp_path / "hostile-manoeuvre.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("key", ["name", "description"])
@pytest.mark.parametrize("text", [n for n in UNPRINTABLE if "\u2028" not in n]
                         + ["zero width\u200bspace", "D" * 2001],
                         ids=lambda n: repr(n[:12]))
def test_the_manoeuvre_file_refuses_an_unprintable_or_long_text(tmp_path, key, text):
    """The vehicle name's rule (one check, tiltgain/io/inputs/free_text.py): exit 2, one line
    naming the file and line, the key and the character with its position (or the length);
    a description may have up to 2000 characters, a name 200."""
    path = manoeuvre_file(tmp_path, key, text)
    out = tmp_path / "sim"
    result = CliRunner().invoke(app, ["simulate", str(CLEVER), str(path), "--speed", "30",
                                      "--gain", "0.3", "--out", str(out), "--no-plots", "-q"])
    breaks = key == "description"          # a description may run over several lines
    bad = next((c for c in text if not (c.isprintable() or (breaks and c == "\n"))), None)
    limit = 200 if key == "name" else 2000
    if bad is not None or len(text) > limit:
        assert result.exit_code == 2, result.output
        line = next(i for i, t in enumerate(path.read_text(encoding="utf-8").splitlines())
                    if t.startswith(f"{key}:")) + 1
        got = (f"{len(text)} characters" if bad is None else
               f"a character that is not printable, U+{ord(bad):04X} ({bad!r}), at position "
               f"{text.index(bad) + 1}")
        banned = ("control characters or invisible format characters" if breaks else
                  "control characters, line breaks or invisible format characters")
        assert result.output == (
            f"tiltgain: error: {path}:{line}: {key}: must be printable text of at most "
            f"{limit} characters (no {banned}), got {got}\n")
        assert not out.exists()
    else:              # a description of up to 2000 characters, over several lines or not
        assert result.exit_code == 0, result.output
        metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
        assert metrics["manoeuvre"]["description"] == text.strip()


def test_a_long_printable_description_is_kept_whole(tmp_path):
    text = "Ideal step, " * 150 + "end."           # 1804 characters
    path = manoeuvre_file(tmp_path, "description", text)
    out = tmp_path / "sim"
    result = CliRunner().invoke(app, ["simulate", str(CLEVER), str(path), "--speed", "30",
                                      "--gain", "0.3", "--out", str(out), "--no-plots", "-q"])
    assert result.exit_code == 0, result.output
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["manoeuvre"]["description"] == text.strip()
