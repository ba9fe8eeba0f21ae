"""tiltgain: gain scheduling of the combined steer-tilt controller (SDTC) of a tilting vehicle.

Implements the linear model and frequency-domain tuning of Berote, Darling & Plummer (2011),
"Development of a Tilt Control Method for a Narrow Track Three Wheeled Vehicle".

The public API is imported lazily so that ``tiltgain --help`` stays fast::

    from tiltgain import load_config, sweep
    schedule = sweep(load_config("configs/clever.yaml"))

Besides the model and the optimiser, each job of the command line is one function of
:mod:`tiltgain.workflows` that reads the files, computes and writes an output folder, e.g.
``write_sweep("configs/clever.yaml", "out")`` or ``check_tables("configs/clever.yaml",
"tables/clever").ok``.
"""

from __future__ import annotations

__version__ = "0.1.0"

_API = {
    "load_config": "tiltgain.io.inputs.vehicle_file",
    "parse_config": "tiltgain.io.inputs.vehicle_file",
    "Override": "tiltgain.config",
    "Config": "tiltgain.config",
    "sweep": "tiltgain.design.sweep",
    "Schedule": "tiltgain.design.sweep",
    "ScheduleRow": "tiltgain.design.sweep",
    "frequency_grid": "tiltgain.design.sweep",
    "vehicle_response": "tiltgain.linear.closed_loop",
    "VehicleResponse": "tiltgain.linear.closed_loop",
    "vehicle_blocks": "tiltgain.linear.vehicle_system",
    "plant": "tiltgain.linear.lti",
    "closed_loop": "tiltgain.linear.lti",
    "demand_gains": "tiltgain.linear.controller",
    "controller_gains": "tiltgain.linear.controller",
    "ControllerGains": "tiltgain.linear.controller",
    "GainTable": "tiltgain.linear.controller",
    "bode_data": "tiltgain.design.bode",
    "load_manoeuvre": "tiltgain.io.inputs.manoeuvre_file",
    "load_study": "tiltgain.io.inputs.study_file",
    "controller_settings": "tiltgain.nonlinear.runs",
    "run_manoeuvre": "tiltgain.nonlinear.runs",
    "manoeuvre_metrics": "tiltgain.nonlinear.metrics",
    "compare_models": "tiltgain.nonlinear.compare",
    "read_schedule_csv": "tiltgain.io.inputs.schedule_file",
    "validate_vehicle": "tiltgain.workflows.vehicle",
    "show_vehicle": "tiltgain.workflows.vehicle",
    "write_sweep": "tiltgain.workflows.sweep",
    "write_bode": "tiltgain.workflows.bode",
    "write_simulation": "tiltgain.workflows.simulate",
    "write_model_comparison": "tiltgain.workflows.compare_models",
    "write_comparison": "tiltgain.workflows.compare",
    "check_tables": "tiltgain.workflows.check",
    "write_sensitivity": "tiltgain.workflows.sensitivity",
    "write_study": "tiltgain.workflows.study",
    "run_study": "tiltgain.workflows.study_executor",
    "kmh_to_ms": "tiltgain.units",
    "ms_to_kmh": "tiltgain.units",
    "TiltgainError": "tiltgain.errors",
    "InputError": "tiltgain.errors",
    "ConfigError": "tiltgain.errors",
    "OutputError": "tiltgain.errors",
    "EnvironmentSetupError": "tiltgain.errors",
    "ModelError": "tiltgain.errors",
    "SolverError": "tiltgain.errors",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> object:
    if name in _API:
        import importlib

        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'tiltgain' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
