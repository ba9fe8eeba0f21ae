"""Shared fixtures: the bundled vehicle file, ways to vary it, its schedule and the command line.

Tests take these as fixtures; nothing is imported from this module (pytest loads it itself).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

import pytest

from tiltgain.config import Override
from tiltgain.io.inputs.vehicle_file import load_config

_CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"
_GOLDEN_NUMBERS = Path(__file__).resolve().parent / "golden" / "numbers.json"


class Golden(NamedTuple):
    """A number the tool produced, pinned: its value and the tolerance the tests allow."""

    value: float
    tolerance: float

    def approx(self):
        return pytest.approx(self.value, abs=self.tolerance)


@pytest.fixture(scope="session")
def golden():
    """The pinned numbers of tests/golden/numbers.json by name (how each was obtained, how to
    regenerate them: tests/golden/README.md): ``golden["clever_k_dtheta_30kmh"].value``."""
    data = json.loads(_GOLDEN_NUMBERS.read_text(encoding="utf-8"))
    return {name: Golden(float(d["value"]), float(d["tolerance"])) for name, d in data.items()}


@pytest.fixture(scope="session")
def clever_path() -> Path:
    """Path of the bundled CLEVER vehicle file, configs/clever.yaml."""
    return _CLEVER


@pytest.fixture(scope="session")
def clever():
    """The bundled CLEVER vehicle file, validated."""
    return load_config(_CLEVER)


@pytest.fixture(scope="session")
def kinematic():
    """CLEVER with the paper's kinematic steer demand law (eq 6) on the paper's design servo,
    eq 57 (``hydraulics.actuator: first-order``), as configs/clever-paper.yaml pairs them."""
    return load_config(_CLEVER, [Override("controller.steer_demand", "kinematic"),
                                 Override("hydraulics.actuator", "first-order")])


@pytest.fixture(scope="session")
def variant():
    """CLEVER with some values replaced: ``variant(**{"lateral.sigma_r": "0"})``."""

    def make(**values: str):
        return load_config(_CLEVER, [Override(k, v) for k, v in values.items()])

    return make


@pytest.fixture(scope="session")
def schedule(clever):
    """The default sweep of the bundled file (12 speeds, no-rise, compensated demand)."""
    from tiltgain.design.sweep import sweep

    return sweep(clever)


@pytest.fixture(scope="session")
def cli():
    """Run the command line in-process: ``cli("sweep", path, "--out", out)`` returns typer's
    Result (``exit_code``, ``output``); arguments are turned into strings."""
    from typer.testing import CliRunner

    from tiltgain.cli import app

    runner = CliRunner()

    def invoke(*args):
        return runner.invoke(app, [str(a) for a in args])

    return invoke


@pytest.fixture
def edited_file(tmp_path):
    """Write a copy of clever.yaml with text replacements; returns its path."""

    def make(*replacements: tuple[str, str], name: str = "vehicle.yaml") -> Path:
        text = _CLEVER.read_text(encoding="utf-8")
        for old, new in replacements:
            assert old in text, f"test setup: {old!r} not in clever.yaml"
            text = text.replace(old, new, 1)
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return make
