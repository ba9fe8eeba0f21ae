"""One reading of the environment variables that switch something on or off."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tiltgain.switches import switched_on

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"


@pytest.mark.parametrize("value, on", [("", False), ("0", False), ("false", False),
                                       (" No ", False), ("OFF", False), ("1", True),
                                       ("true", True), ("yes", True)])
def test_values(monkeypatch, value, on):
    monkeypatch.setenv("TILTGAIN_X", value)
    assert switched_on("TILTGAIN_X") is on
    assert switched_on("TILTGAIN_X", default=True) is on


def test_unset_is_the_default(monkeypatch):
    monkeypatch.delenv("TILTGAIN_X", raising=False)
    assert switched_on("TILTGAIN_X") is False and switched_on("TILTGAIN_X", True) is True


@pytest.mark.parametrize("value, traceback", [("false", False), ("no", False), ("1", True)])
def test_tiltgain_debug_reads_false_as_off(tmp_path, value, traceback):
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "validate", str(tmp_path / "x.yaml")],
                          capture_output=True, text=True, timeout=60,
                          env={"PATH": "/usr/bin:/bin", "TILTGAIN_DEBUG": value})
    assert proc.returncode == 2
    assert ("Traceback" in proc.stderr) is traceback, proc.stderr
