"""The files of ``tiltgain simulate``: timeseries.csv and metrics.json."""

from __future__ import annotations

from collections.abc import Sequence

from ...config import Config
from ...linear.controller import GainTable
from ...nonlinear.manoeuvre import Manoeuvre
from ...nonlinear.metrics import Metrics
from ...nonlinear.trajectory import Trajectory
from ...units import ms_to_kmh
from ..formats.provenance import csv_sidecar, document, provenance_line
from ..formats.text import float_column, float_text, json_text

__all__ = ["TIMESERIES_COLUMNS", "timeseries_csv", "timeseries_meta_json", "metrics_json",
           "simulation_outputs"]

TIMESERIES_COLUMNS: dict[str, str] = {
    "run": "", "K_dtheta": "rad/rad", "time": "s", "delta_w": "rad", "a_yd": "m/s^2",
    "delta_d": "rad", "delta_f": "rad", "theta_d": "rad", "theta": "rad", "phi": "rad",
    "a_y": "m/s^2", "F_z_front": "N", "F_z_left": "N", "F_z_right": "N", "dF_z": "N",
    "x_v": "1", "dP_L": "Pa", "power": "W",
}
"""Columns of timeseries.csv and their units (``run`` numbers the runs from 1)."""


def timeseries_csv(config: Config, manoeuvre: Manoeuvre, speed: float,
                   runs: Sequence[Trajectory]) -> str:
    """Time histories of several runs at ``speed`` [m/s], one block of rows per run, as plain
    CSV: one header line, ``run`` an integer (1, 2, ...), every other number in float form.
    Its provenance and units are in timeseries.meta.json (:func:`timeseries_meta_json`)."""
    lines = [",".join(TIMESERIES_COLUMNS)]
    names = list(TIMESERIES_COLUMNS)[2:]
    series = ["t" if name == "time" else name for name in names]
    for i, run in enumerate(runs, start=1):
        columns = [float_column(getattr(run, s), n) for s, n in zip(series, names,
                                                                     strict=True)]
        prefix = f"{i},{float_text(run.gains.K_dtheta)},"
        lines.extend(prefix + ",".join(row) for row in zip(*columns, strict=True))
    return "\n".join(lines) + "\n"


def timeseries_meta_json(config: Config, manoeuvre: Manoeuvre, speed: float,
                         runs: Sequence[Trajectory], csv_text: str) -> str:
    """timeseries.meta.json, the sidecar of timeseries.csv: what made it, the units and the
    SHA-256 of ``csv_text``, the :func:`timeseries_csv` of the same runs."""
    law = config.vehicle.controller.steer_demand
    summary = provenance_line(config, f"manoeuvre {manoeuvre.name}",
                              f"{ms_to_kmh(speed):g} km/h", f"steer demand {law}")
    doc = csv_sidecar(config, "timeseries.csv", csv_text, TIMESERIES_COLUMNS, summary=summary,
                      manoeuvre=manoeuvre.name,
                      speed_kmh=ms_to_kmh(speed), steer_demand=law, runs=len(runs))
    return json_text(doc)


def simulation_outputs(config: Config, manoeuvre: Manoeuvre, speed: float,
                       runs: Sequence[Trajectory], table: GainTable | None,
                       metrics: Sequence[Metrics]) -> list[tuple[str, str]]:
    """``[(file name, text), ...]``: timeseries.csv, its sidecar and metrics.json."""
    csv_text = timeseries_csv(config, manoeuvre, speed, runs)
    return [("timeseries.csv", csv_text),
            ("timeseries.meta.json",
             timeseries_meta_json(config, manoeuvre, speed, runs, csv_text)),
            ("metrics.json", metrics_json(config, manoeuvre, speed, table, metrics))]


def metrics_json(config: Config, manoeuvre: Manoeuvre, speed: float, table: GainTable | None,
                 metrics: Sequence[Metrics]) -> str:
    """metrics.json of ``tiltgain simulate``: the manoeuvre, the schedule used, each run's metrics.

    Parameters
    ----------
    config : Config
    manoeuvre : Manoeuvre
    speed : float
        Forward speed [m/s].
    table : GainTable or None
        The schedule the runs read their gains from, if any: recorded by its file's name and
        the SHA-256 of its text (as the vehicle file is by its chain and digest), never its
        path, with its provenance.
    metrics : list of Metrics
    """
    doc = {**document(config), "manoeuvre": manoeuvre.to_dict(), "speed_kmh": ms_to_kmh(speed),
           "steer_demand": config.vehicle.controller.steer_demand,
           "schedule": None if table is None else _schedule_record(table),
           "units": Metrics.units(), "runs": [m.to_dict() for m in metrics]}
    return json_text(doc)


def _schedule_record(table: GainTable) -> dict[str, str]:
    """What metrics.json records of the schedule used: its file's name (not the path as
    typed, which depends on the working folder and shows the machine's folders), the SHA-256
    of its text and its provenance."""
    from pathlib import PurePath

    return {"file": PurePath(table.source).name, "sha256": table.sha256,
            "comment": table.provenance}
