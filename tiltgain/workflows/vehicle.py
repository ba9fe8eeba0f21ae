"""A vehicle file checked (``tiltgain validate``) and shown resolved (``tiltgain show``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..config import Config, Override
from ..io.inputs.extends import read_vehicle_file
from ..io.inputs.vehicle_file import config_from_file, load_config

__all__ = ["validate_vehicle", "show_vehicle"]


def validate_vehicle(config: str | Path, overrides: Sequence[Override] = ()) -> Config:
    """The vehicle file validated, and its linear model built at every speed of the sweep.

    Raises
    ------
    ConfigError
        A bad file, key or value.
    ModelError
        The linear model is unstable at a speed.
    """
    from ..linear.vehicle_system import vehicle_blocks

    cfg = load_config(config, overrides)
    for speed in cfg.sweep.speeds_ms:
        vehicle_blocks(cfg.vehicle, speed)
    return cfg


def show_vehicle(config: str | Path, overrides: Sequence[Override] = ()) -> str:
    """The resolved vehicle file as text: every value with the file and line (or option) it
    came from; itself a valid vehicle file with the same digest
    (:func:`tiltgain.io.inputs.resolved_file.resolved_vehicle_text`). The file is read once."""
    from ..io.inputs.resolved_file import resolved_vehicle_text

    resolved = read_vehicle_file(config)
    cfg = config_from_file(resolved, str(config), overrides)
    return resolved_vehicle_text(resolved, cfg)
