"""The Bode data of ``tiltgain bode`` as bode.csv, and the names of the sweep's Bode plots."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...config import Config
from ...design.bode import BodeData, line_label
from ...linear.controller import ControllerGains
from ...linear.state_space import SIGNAL_UNITS, StateSpace
from ...units import ms_to_kmh
from ..formats.provenance import chain_names, csv_sidecar, overrides_text, provenance_line
from ..formats.text import float_column, json_text

__all__ = ["BODE_COLUMNS", "bode_csv", "bode_meta_json", "bode_outputs", "bode_plot_name",
           "bode_mat"]

BODE_COLUMNS: dict[str, str] = {"freq_hz": "Hz", "gain": "rad/rad", "ay_mag_db": "dB",
                                "ay_phase_deg": "deg", "dfz_mag_db": "dB re 1 N/(m/s^2)",
                                "dfz_phase_deg": "deg"}
"""Columns of bode.csv and their units."""


def bode_csv(config: Config, data: BodeData) -> str:
    """Bode data as plain CSV: one header line of :data:`BODE_COLUMNS`, then one block of
    rows per gain; every number in float form. Its provenance is in bode.meta.json
    (:func:`bode_meta_json`)."""
    lines = [",".join(BODE_COLUMNS)]
    ay_db, ay_ph = data.magnitude_db(data.ay), data.phase_deg(data.ay)
    dfz_db, dfz_ph = data.magnitude_db(data.dfz), data.phase_deg(data.dfz)
    n = len(data.freq_hz)
    for k, gain in enumerate(data.gains):
        columns = [float_column(x, name) for x, name in zip(
            (data.freq_hz, np.full(n, gain), ay_db[k], ay_ph[k], dfz_db[k], dfz_ph[k]),
            BODE_COLUMNS, strict=True)]
        lines.extend(",".join(row) for row in zip(*columns, strict=True))
    return "\n".join(lines) + "\n"


def bode_meta_json(config: Config, data: BodeData, csv_text: str) -> str:
    """bode.meta.json, the sidecar of bode.csv: what made it, the speed, the steer demand law,
    the unit of every column and the SHA-256 of ``csv_text``, the :func:`bode_csv` of the same
    data."""
    law = config.vehicle.controller.steer_demand
    summary = provenance_line(config, f"{ms_to_kmh(data.speed):g} km/h", f"steer demand {law}")
    doc = csv_sidecar(config, "bode.csv", csv_text, BODE_COLUMNS,
                      summary=summary, speed_kmh=ms_to_kmh(data.speed), steer_demand=law,
                      gains=[float(g) for g in data.gains])
    return json_text(doc)


def bode_outputs(config: Config, data: BodeData) -> list[tuple[str, str]]:
    """``[(file name, text), ...]``: bode.csv and its sidecar bode.meta.json."""
    csv_text = bode_csv(config, data)
    return [("bode.csv", csv_text), ("bode.meta.json", bode_meta_json(config, data, csv_text))]


def _system(system: StateSpace, **extra: object) -> dict[str, object]:
    return {"A": system.A, "B": system.B, "C": system.C, "D": system.D,
            "StateName": list(system.states), "InputName": list(system.inputs),
            "OutputName": list(system.outputs),
            "InputUnit": [SIGNAL_UNITS[n] for n in system.inputs],
            "OutputUnit": [SIGNAL_UNITS[n] for n in system.outputs], "TimeUnit": "seconds",
            **extra}


def bode_mat(config: Config, data: BodeData, plant: StateSpace,
             loops: Sequence[tuple[StateSpace, ControllerGains]]) -> bytes:
    """bode.mat: the linear model at the speed of ``data`` as state-space matrices.

    ``plant`` (eq 59: inputs delta_f, theta_d; outputs a_y, dF_z) and ``closed_loop_<k>``,
    one per gain of ``data`` in its order (``loops``: the system and the controller's gains;
    input a_yd; with its ``K_dtheta``, ``K_delta_d``,
    ``K_theta_d`` and ``Label``), each a struct of A, B, C, D, StateName, InputName,
    OutputName, InputUnit, OutputUnit, TimeUnit (``ss(s.plant.A, s.plant.B, s.plant.C,
    s.plant.D, 'StateName', s.plant.StateName, ...)`` in MATLAB); and ``provenance``.
    """
    from ..formats.matlab import state_space_mat

    law = config.vehicle.controller.steer_demand
    systems = {"plant": _system(plant, speed_kmh=ms_to_kmh(data.speed))}
    for k, (gain, (loop, gains)) in enumerate(zip(data.gains, loops, strict=True), start=1):
        systems[f"closed_loop_{k}"] = _system(
            loop, speed_kmh=ms_to_kmh(data.speed), K_dtheta=float(gain),
            K_delta_d=float(gains.K_delta_d), K_theta_d=float(gains.K_theta_d),
            Label=data.labels[k - 1] if data.labels else line_label(gain, law))
    provenance = {"tool": "tiltgain", "summary": provenance_line(
                      config, f"{ms_to_kmh(data.speed):g} km/h", f"steer demand {law}"),
                  "config_sha256": config.digest(), "vehicle": config.name,
                  "chain": chain_names(config), "overrides": overrides_text(config.overrides),
                  "steer_demand": law, "actuator": config.vehicle.hydraulics.actuator,
                  "speed_kmh": ms_to_kmh(data.speed)}
    return state_space_mat(systems, provenance)


def bode_plot_name(speed: float) -> str:
    """File name of the sweep's Bode plot at ``speed`` [m/s], e.g. ``bode_030kmh.png``."""
    text = f"{round(ms_to_kmh(speed), 9):g}".replace(".", "p")
    return f"bode_{text.zfill(3)}kmh.png"
