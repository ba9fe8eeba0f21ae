"""tiltgain: gain scheduling of the combined steer-tilt controller (SDTC) of a tilting vehicle.

Implements the linear model and frequency-domain tuning of Berote, Darling & Plummer (2011),
"Development of a Tilt Control Method for a Narrow Track Three Wheeled Vehicle".

The public API is imported lazily so that ``tiltgain --help`` stays fast::

    from tiltgain import load_config, sweep
    schedule = sweep(load_config("configs/clever.yaml"))
"""

from __future__ import annotations

__version__ = "0.1.0"

_API = {
    "load_config": "tiltgain.config",
    "parse_config": "tiltgain.config",
    "Override": "tiltgain.config",
    "Config": "tiltgain.config",
    "sweep": "tiltgain.schedule",
    "Schedule": "tiltgain.schedule",
    "ScheduleRow": "tiltgain.schedule",
    "frequency_grid": "tiltgain.schedule",
    "vehicle_response": "tiltgain.vehicle_system",
    "VehicleResponse": "tiltgain.vehicle_system",
    "vehicle_blocks": "tiltgain.vehicle_system",
    "plant": "tiltgain.vehicle_system",
    "closed_loop": "tiltgain.vehicle_system",
    "demand_gains": "tiltgain.controller",
    "bode_data": "tiltgain.bode",
    "load_manoeuvre": "tiltgain.manoeuvre",
    "controller_settings": "tiltgain.simulation",
    "run_manoeuvre": "tiltgain.simulation",
    "manoeuvre_metrics": "tiltgain.metrics",
    "compare_models": "tiltgain.compare_models",
    "read_schedule_csv": "tiltgain.schedule_table",
    "TiltgainError": "tiltgain.errors",
    "ConfigError": "tiltgain.errors",
    "ModelError": "tiltgain.errors",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name in _API:
        import importlib

        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'tiltgain' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
