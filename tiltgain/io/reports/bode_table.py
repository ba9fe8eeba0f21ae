"""The Bode data of ``tiltgain bode`` as bode.csv, and the names of the sweep's Bode plots."""

from __future__ import annotations

from ...config import Config
from ...design.bode import BodeData
from ...units import ms_to_kmh
from ..formats.provenance import provenance_line
from ..formats.text import number

__all__ = ["BODE_COLUMNS", "bode_csv", "bode_plot_name"]

BODE_COLUMNS = ("freq_hz", "gain", "ay_mag_db", "ay_phase_deg", "dfz_mag_db", "dfz_phase_deg")
"""Columns of bode.csv (units: Hz, rad/rad, dB, degrees, dB re 1 N/(m/s²), degrees)."""


def bode_csv(config: Config, data: BodeData) -> str:
    """Bode data as CSV: a provenance comment line, then :data:`BODE_COLUMNS`, one block of
    rows per gain."""
    header = provenance_line(config, f"{ms_to_kmh(data.speed):g} km/h",
                             f"steer demand {config.vehicle.controller.steer_demand}")
    lines = [f"# {header}", ",".join(BODE_COLUMNS)]
    ay_db, ay_ph = data.magnitude_db(data.ay), data.phase_deg(data.ay)
    dfz_db, dfz_ph = data.magnitude_db(data.dfz), data.phase_deg(data.dfz)
    for k, gain in enumerate(data.gains):
        for i, f in enumerate(data.freq_hz):
            lines.append(",".join(number(x) for x in (f, gain, ay_db[k, i], ay_ph[k, i],
                                                       dfz_db[k, i], dfz_ph[k, i])))
    return "\n".join(lines) + "\n"


def bode_plot_name(speed: float) -> str:
    """File name of the sweep's Bode plot at ``speed`` [m/s], e.g. ``bode_030kmh.png``."""
    text = f"{round(ms_to_kmh(speed), 9):g}".replace(".", "p")
    return f"bode_{text.zfill(3)}kmh.png"
