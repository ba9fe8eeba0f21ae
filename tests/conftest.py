"""Shared fixtures: the bundled vehicle file and ways to vary it."""

from __future__ import annotations

from pathlib import Path

import pytest

from tiltgain.config import Override
from tiltgain.io.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


@pytest.fixture(scope="session")
def clever_path() -> Path:
    return CLEVER


@pytest.fixture(scope="session")
def clever():
    """The bundled CLEVER vehicle file, validated."""
    return load_config(CLEVER)


@pytest.fixture(scope="session")
def kinematic():
    """CLEVER with the paper's kinematic steer demand law (eq 6)."""
    return load_config(CLEVER, [Override("controller.steer_demand", "kinematic")])


def variant(**values):
    """CLEVER with some values replaced: variant(**{"lateral.sigma_r": "0"})."""
    return load_config(CLEVER, [Override(k, v) for k, v in values.items()])


@pytest.fixture
def edited_file(tmp_path):
    """Write a copy of clever.yaml with text replacements; returns its path."""

    def make(*replacements: tuple[str, str], name: str = "vehicle.yaml") -> Path:
        text = CLEVER.read_text(encoding="utf-8")
        for old, new in replacements:
            assert old in text, f"test setup: {old!r} not in clever.yaml"
            text = text.replace(old, new, 1)
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return make
