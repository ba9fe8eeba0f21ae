"""The Bode data of ``tiltgain bode`` as bode.csv, and the names of the sweep's Bode plots."""

from __future__ import annotations

from ...config import Config
from ...design.bode import BodeData
from ...units import ms_to_kmh
from ..formats.provenance import csv_sidecar, provenance_line
from ..formats.text import float_text, json_text

__all__ = ["BODE_COLUMNS", "bode_csv", "bode_meta_json", "bode_outputs", "bode_plot_name"]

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
    for k, gain in enumerate(data.gains):
        for i, f in enumerate(data.freq_hz):
            lines.append(",".join(float_text(x, name) for x, name in zip(
                (f, gain, ay_db[k, i], ay_ph[k, i], dfz_db[k, i], dfz_ph[k, i]), BODE_COLUMNS,
                strict=True)))
    return "\n".join(lines) + "\n"


def bode_meta_json(config: Config, data: BodeData) -> str:
    """bode.meta.json, the sidecar of bode.csv: what made it, the speed, the steer demand law
    and the unit of every column."""
    law = config.vehicle.controller.steer_demand
    summary = provenance_line(config, f"{ms_to_kmh(data.speed):g} km/h", f"steer demand {law}")
    doc = csv_sidecar(config, "bode.csv", bode_csv(config, data), BODE_COLUMNS,
                      summary=summary, speed_kmh=ms_to_kmh(data.speed), steer_demand=law,
                      gains=[float(g) for g in data.gains])
    return json_text(doc)


def bode_outputs(config: Config, data: BodeData) -> list[tuple[str, str]]:
    """``[(file name, text), ...]``: bode.csv and its sidecar bode.meta.json."""
    return [("bode.csv", bode_csv(config, data)), ("bode.meta.json", bode_meta_json(config, data))]


def bode_plot_name(speed: float) -> str:
    """File name of the sweep's Bode plot at ``speed`` [m/s], e.g. ``bode_030kmh.png``."""
    text = f"{round(ms_to_kmh(speed), 9):g}".replace(".", "p")
    return f"bode_{text.zfill(3)}kmh.png"
