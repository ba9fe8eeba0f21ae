"""The look-up table as plain CSV (with its sidecar schedule.meta.json) and as JSON.

Also what every table format shares: the one-line :func:`summary_line` of the settings that
made it, and :func:`check_decided`, which refuses a schedule with undecided rows. The C forms
are in :mod:`.c_header`, the calibration formats in :mod:`.calibration`; :mod:`.tables` puts
every format together.
"""

from __future__ import annotations

from typing import Any

from ...design.sweep import COLUMN_UNITS, COLUMNS, DTC_DESCRIPTION, DTC_LAW, STATUS_CODES, Schedule
from .provenance import TableSettings, csv_sidecar, document, provenance_line, settings_text
from .text import float_text, json_text, number

__all__ = ["summary_line", "check_decided", "schedule_csv", "schedule_meta_json",
           "schedule_json", "CSV_COLUMNS", "CSV_UNITS"]

CSV_COLUMNS: tuple[str, ...] = (*COLUMNS[:COLUMNS.index("status") + 1], "status_code",
                                *COLUMNS[COLUMNS.index("status") + 1:])
"""Columns of schedule.csv: the table's columns with ``status_code`` (the numeric status of
the C and calibration files: 0 ok, 1 held, 2 least-rise) after ``status``."""

CSV_UNITS: dict[str, str] = {k: COLUMN_UNITS.get(k, "") for k in CSV_COLUMNS}
"""Unit of every column of schedule.csv."""


def summary_line(schedule: Schedule) -> str:
    """One line naming the tool, the inputs' digest and the settings."""
    c = schedule.config
    s = c.sweep
    return provenance_line(
        c, f"steer demand {c.vehicle.controller.steer_demand}",
        f"tilt servo {c.vehicle.hydraulics.actuator}",
        f"criterion {s.criterion}, tol {number(s.tol)} dB, band {number(s.band[0])}-"
        f"{number(s.band[1])} Hz, {len(schedule.freq_hz)} frequencies",
        f"dtc columns: steer demand {DTC_LAW}, K_dtheta 0")


def check_decided(schedule: Schedule) -> None:
    """Refuse a schedule with undecided (infeasible) rows: no table may carry them.

    Raises
    ------
    ValueError
        If some row's status is ``infeasible`` (the command exits 1 before writing).
    """
    bad = schedule.undecided
    if bad:
        speeds = ", ".join(f"{r.speed_kmh:g}" for r in bad)
        raise ValueError(f"rows at {speeds} km/h are undecided (status infeasible); "
                         "no table is written for them")


def _csv_cell(row, column: str) -> str:
    if column == "status":
        return str(row.status)
    if column == "status_code":
        return str(STATUS_CODES[row.status])
    return float_text(getattr(row, column), column)


def schedule_csv(schedule: Schedule) -> str:
    """The table as plain CSV: a header line of column names (:data:`CSV_COLUMNS`), one row
    per speed.

    No comment line, so any CSV reader loads it with its defaults
    (``np.genfromtxt(f, delimiter=",", names=True, dtype=None)``, ``csv.DictReader``,
    ``pandas.read_csv``, ``polars.read_csv``); every number in float form, so a column has
    the same type in every table; the status as text and as ``status_code``. Its provenance
    is in the sidecar ``schedule.meta.json`` (:func:`schedule_meta_json`).
    """
    check_decided(schedule)
    lines = [",".join(CSV_COLUMNS)]
    lines += [",".join(_csv_cell(row, k) for k in CSV_COLUMNS) for row in schedule.rows]
    return "\n".join(lines) + "\n"


def _check_doc(schedule: Schedule) -> dict[str, Any] | None:
    return None if schedule.check is None else schedule.check.to_dict()


def schedule_meta_json(schedule: Schedule, settings: TableSettings | None = None) -> str:
    """``schedule.meta.json``, the sidecar of schedule.csv: what made it and its columns.

    ``table_sha256`` is the SHA-256 of the exact schedule.csv text it describes
    (:func:`schedule_csv`), so that a CSV copied from another table or edited beside a right
    sidecar is refused by ``simulate --schedule``. ``settings`` are the options that wrote it
    (:func:`~.provenance.settings_text`), read back by ``tiltgain check``.
    """
    c = schedule.config
    s = settings or TableSettings()
    doc = csv_sidecar(c, "schedule.csv", schedule_csv(schedule), CSV_UNITS,
                      vehicle_sha256=c.vehicle_digest(), summary=summary_line(schedule),
                      settings=settings_text(s), tilt_servo=c.vehicle.hydraulics.actuator,
                      infeasible_policy=c.sweep.infeasible,
                      all_ok=schedule.all_ok, rows=len(schedule.rows),
                      statuses={r.status: sum(x.status == r.status for x in schedule.rows)
                                for r in schedule.rows},
                      feasibility_boundary=schedule.feasible_from.to_dict(),
                      between_breakpoints=_check_doc(schedule))
    return json_text(doc)


def schedule_json(schedule: Schedule, settings: TableSettings | None = None) -> str:
    """The table with the resolved parameters, settings, assumptions and reports, as JSON."""
    check_decided(schedule)
    c = schedule.config
    units = c.units()
    parameters = {section: {key: {"value": value, "unit": units[section][key]}
                            for key, value in body.items()}
                  for section, body in c.resolved().items()}
    doc = {
        **document(c),
        "resolved_sha256": c.resolved_digest(),
        "settings": settings_text(settings or TableSettings()),
        "parameters": parameters,
        "assumptions": c.assumptions,
        "notes": list(c.notes),
        "reports": list(schedule.reports),
        "frequencies": len(schedule.freq_hz),
        "steer_demand": c.vehicle.controller.steer_demand,
        "tilt_servo": c.vehicle.hydraulics.actuator,
        "dtc": {"steer_demand": DTC_LAW, "K_dtheta": 0.0, "meaning": DTC_DESCRIPTION},
        "all_ok": schedule.all_ok,
        "infeasible_policy": c.sweep.infeasible,
        "feasibility_boundary": schedule.feasible_from.to_dict(),
        "between_breakpoints": _check_doc(schedule),
        "columns": CSV_UNITS,
        "rows": [{**{k: getattr(row, k) for k in COLUMNS},
                  "status_code": STATUS_CODES[row.status]} for row in schedule.rows],
    }
    return json_text(doc)
