"""Non-ASCII text in the MAT-files tiltgain writes (schedule.mat, bode.mat) is read whole.

Text that is not ASCII is written as UTF-16 (miUTF16, the dimensions in UTF-16 code units),
the way MATLAB holds its characters (tiltgain/io/formats/mat_chars.py); savemat's UTF-8 with
the dimensions in characters was cut short by GNU Octave, which takes them as bytes. Checked
with the consumers: GNU Octave (skipped where it is not installed), scipy.io.loadmat, and
tiltgain's own reader (check). ASCII text keeps savemat's bytes.
"""

from __future__ import annotations

import io
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from tiltgain.io.formats.matlab import HEADER_TEXT, mat_bytes, read_mat

ROOT = Path(__file__).resolve().parents[1]
OCTAVE = shutil.which("octave-cli") or shutil.which("octave")
BMP = "Fahrzeug ä ß 漢字 end"
BEYOND = "Fahrzeug ä ß 漢字 🚲 𠮷 end"        # two characters outside the BMP


def _vehicle(folder: Path, name: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "Fahrzeug-ä.yaml"
    path.write_text(f"extends: {ROOT / 'configs' / 'clever.yaml'}\nname: \"{name}\"\n",
                    encoding="utf-8")
    return path


def _mat_files(cli, tmp_path: Path, name: str) -> tuple[Path, Path]:
    vehicle = _vehicle(tmp_path / "vehicles", name)
    sweep, bode = tmp_path / "sweep", tmp_path / "bode"
    result = cli("sweep", vehicle, "--speeds", "30,60", "--format", "mat", "--out", sweep,
                 "--no-plots", "-q")
    assert result.exit_code == 0, result.output
    result = cli("bode", vehicle, "--speed", "40", "--format", "mat", "--out", bode,
                 "--no-plots", "-q")
    assert result.exit_code == 0, result.output
    return sweep / "schedule.mat", bode / "bode.mat"


@pytest.mark.skipif(OCTAVE is None, reason="GNU Octave is not installed (apt-get install "
                    "octave; .ci/run installs it)")
@pytest.mark.parametrize("name", [BMP, BEYOND], ids=["bmp", "beyond-bmp"])
def test_octave_reads_non_ascii_text_whole(cli, tmp_path, name):
    schedule, bode = _mat_files(cli, tmp_path, name)
    script = (f"s = load('{schedule}'); b = load('{bode}');"
              "printf('%s\\n', s.provenance.vehicle, s.provenance.summary, "
              "s.provenance.chain{1}, b.provenance.vehicle, b.provenance.summary);")
    proc = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--norc", "--eval", script],
                          capture_output=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    s, b = read_mat(schedule.read_bytes()), read_mat(bode.read_bytes())
    assert s["provenance"]["vehicle"] == name == b["provenance"]["vehicle"]
    assert proc.stdout.decode("utf-8").splitlines() == [
        name, s["provenance"]["summary"], "Fahrzeug-ä.yaml", name, b["provenance"]["summary"]]
    assert name in s["provenance"]["summary"] and name in b["provenance"]["summary"]


def test_scipy_reads_text_of_the_basic_plane_whole_and_check_reads_every_text(cli, tmp_path):
    schedule, bode = _mat_files(cli, tmp_path / "bmp", BMP)
    for path in (schedule, bode):
        doc = scipy.io.loadmat(path, simplify_cells=True)
        assert doc["provenance"]["vehicle"] == BMP
        assert BMP in doc["provenance"]["summary"]
    # beyond the BMP scipy.io.loadmat cannot (docs/outputs.md); tiltgain's reader and check can
    schedule, _ = _mat_files(cli, tmp_path / "beyond", BEYOND)
    assert read_mat(schedule.read_bytes())["provenance"]["vehicle"] == BEYOND
    vehicle = tmp_path / "beyond" / "vehicles" / "Fahrzeug-ä.yaml"
    result = cli("check", vehicle, "--against", schedule.parent, "--speeds", "30,60")
    assert result.exit_code == 0, result.output


def test_ascii_text_keeps_the_bytes_savemat_writes():
    variables = {"a": "plain ASCII text", "s": {"b": "x", "c": np.array([["ok", "y"]],
                                                                         dtype=object)},
                 "x": 1.5}
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, variables, format="5", long_field_names=True,
                     do_compression=False, oned_as="row")
    plain = HEADER_TEXT.encode("ascii").ljust(116, b" ") + buffer.getvalue()[116:]
    assert mat_bytes(variables) == plain
    text = mat_bytes({**variables, "n": {"m": np.array([[BEYOND, "ok"]], dtype=object)}})
    assert read_mat(text)["n"]["m"] == [BEYOND, "ok"]
    assert read_mat(text)["s"] == {"b": "x", "c": ["ok", "y"]}
