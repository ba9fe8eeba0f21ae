"""Table writers: the look-up table (CSV, C header, JSON) and the data files of every command.

Each writer takes domain results and returns the text of one file; :mod:`.staging` puts the
files into an output folder. The layout of every file is here and only here.

Numbers are written with 6 significant digits, the same in every format, so that the outputs
of one run agree with each other and the same inputs give byte-identical files. Nothing that
varies between runs (time, paths, user) is written.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np

from ..config import Config
from ..design.sweep import COLUMN_UNITS, COLUMNS, DTC_DESCRIPTION, DTC_LAW, Schedule
from ..errors import ModelError
from ..units import ms_to_kmh
from .provenance import document, provenance_line

__all__ = ["FORMATS", "FILE_NAMES", "FORMAT_FILES", "WRITERS", "outputs", "number", "json_text",
           "summary_line", "check_decided", "c_float", "bode_plot_name", "schedule_csv",
           "schedule_meta_json", "schedule_header", "schedule_json", "bode_csv", "DEFAULT_FORMATS",
           "timeseries_csv", "compare_csv", "metrics_json", "fit_json", "TIMESERIES_COLUMNS",
           "COMPARE_COLUMNS", "table_sha256"]

FORMATS = ("csv", "h", "json", "c", "dcm", "cdfx", "a2l")
"""Table formats ``tiltgain sweep --format`` can pick."""

DEFAULT_FORMATS = ("csv", "h", "json")
"""What ``tiltgain sweep`` writes without ``--format``."""

FILE_NAMES = {"csv": "schedule.csv", "h": "schedule.h", "json": "schedule.json",
              "c": "schedule_cal.c", "dcm": "schedule.dcm", "cdfx": "schedule.cdfx",
              "a2l": "schedule.a2l"}
"""The main file of each format (``csv`` also writes schedule.meta.json, ``c`` also
schedule_cal.h)."""

FORMAT_FILES: dict[str, tuple[str, ...]] = {
    "csv": ("schedule.csv", "schedule.meta.json"), "h": ("schedule.h",),
    "json": ("schedule.json",), "c": ("schedule_cal.h", "schedule_cal.c"),
    "dcm": ("schedule.dcm",), "cdfx": ("schedule.cdfx",), "a2l": ("schedule.a2l",)}
"""Every file each format writes, in the order :func:`outputs` returns them (the main file,
:data:`FILE_NAMES`, is one of them)."""


def bode_plot_name(speed: float) -> str:
    """File name of the sweep's Bode plot at ``speed`` [m/s], e.g. ``bode_030kmh.png``."""
    text = f"{round(ms_to_kmh(speed), 9):g}".replace(".", "p")
    return f"bode_{text.zfill(3)}kmh.png"


def number(x: float) -> str:
    """A float as the tables print it: 6 significant digits, no negative zero.

    Raises
    ------
    ModelError
        If ``x`` is not finite: the last line of defence, so that no NaN or inf ever reaches
        a table, a CSV or a C header (the models check their results before this).
    """
    x = float(x)
    if not math.isfinite(x):
        raise ModelError(f"a non-finite number ({x}) was about to be written to an output "
                         "file; nothing was written")
    text = f"{x:.6g}"
    return "0" if float(text) == 0 else text


def summary_line(schedule: Schedule) -> str:
    """One line naming the tool, the inputs' digest and the settings."""
    c = schedule.config
    s = c.sweep
    return provenance_line(
        c, f"steer demand {c.vehicle.controller.steer_demand}",
        f"actuator {c.vehicle.model.actuator}",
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


def schedule_csv(schedule: Schedule) -> str:
    """The table as plain CSV: a header line of column names, one row per speed.

    No comment line, so any CSV reader loads it with its defaults
    (``np.genfromtxt(f, delimiter=",", names=True)``, ``csv.DictReader``,
    ``pandas.read_csv``). Its provenance is in the sidecar ``schedule.meta.json``
    (:func:`schedule_meta_json`).
    """
    check_decided(schedule)
    lines = [",".join(COLUMNS)]
    for row in schedule.rows:
        lines.append(",".join(row.status if k == "status" else number(getattr(row, k))
                              for k in COLUMNS))
    return "\n".join(lines) + "\n"


def _check_doc(schedule: Schedule) -> dict[str, Any] | None:
    return None if schedule.check is None else schedule.check.to_dict()


def table_sha256(text: str) -> str:
    """SHA-256 of a table's text as written (UTF-8, Unix newlines), as the sidecar records
    it in ``table_sha256`` (read back by :func:`tiltgain.io.schedule_file.check_digest`)."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def schedule_meta_json(schedule: Schedule) -> str:
    """``schedule.meta.json``, the sidecar of schedule.csv: what made it and its columns.

    ``table_sha256`` is the SHA-256 of the exact schedule.csv text it describes
    (:func:`schedule_csv`), so that a CSV copied from another table or edited beside a right
    sidecar is refused by ``simulate --schedule``.
    """
    c = schedule.config
    doc = {**document(c), "vehicle_sha256": c.vehicle_digest(), "table": FILE_NAMES["csv"],
           "table_sha256": table_sha256(schedule_csv(schedule)),
           "summary": summary_line(schedule),
           "infeasible_policy": c.sweep.infeasible, "all_ok": schedule.all_ok,
           "rows": len(schedule.rows),
           "statuses": {r.status: sum(x.status == r.status for x in schedule.rows)
                        for r in schedule.rows},
           "between_breakpoints": _check_doc(schedule), "columns": COLUMN_UNITS}
    return json_text(doc)


def c_float(x: float) -> str:
    """A float as a C literal with the tables' 6 significant digits: ``0.391807f``."""
    text = number(x)
    if not any(ch in text for ch in ".e"):
        text += ".0"
    return text + "f"


def schedule_header(schedule: Schedule, guard: str = "TILTGAIN_SCHEDULE_H") -> str:
    """The table as one C99/C++11 header (see :mod:`.c_header`)."""
    from .c_header import header_only

    return header_only(schedule, guard)


def schedule_json(schedule: Schedule) -> str:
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
        "parameters": parameters,
        "assumptions": c.assumptions,
        "notes": list(c.notes),
        "reports": list(schedule.reports),
        "frequencies": len(schedule.freq_hz),
        "steer_demand": c.vehicle.controller.steer_demand,
        "dtc": {"steer_demand": DTC_LAW, "K_dtheta": 0.0, "meaning": DTC_DESCRIPTION},
        "all_ok": schedule.all_ok,
        "infeasible_policy": c.sweep.infeasible,
        "between_breakpoints": _check_doc(schedule),
        "columns": COLUMN_UNITS,
        "rows": [{k: getattr(row, k) for k in COLUMNS} for row in schedule.rows],
    }
    return json_text(doc)


WRITERS = {"csv": schedule_csv, "h": schedule_header, "json": schedule_json}
"""The single-file writers of the original three formats."""


def outputs(schedule: Schedule, fmt: str, prefix: str = "tiltgain_",
            nan_row: str = "highest") -> list[tuple[str, str]]:
    """The files of one format: ``[(file name, text), ...]``.

    Parameters
    ----------
    schedule : Schedule
    fmt : str
        One of :data:`FORMATS`.
    prefix : str
        Prefix of the names in the calibration files (dcm, cdfx, a2l).
    nan_row : {"highest", "lowest"}
        Default row of a NaN speed in the C outputs (h, c).
    """
    from . import c_header, calibration

    if fmt == "csv":
        return [("schedule.csv", schedule_csv(schedule)),
                ("schedule.meta.json", schedule_meta_json(schedule))]
    if fmt == "h":
        return [(FILE_NAMES[fmt], c_header.header_only(schedule, nan_row=nan_row))]
    if fmt in WRITERS:
        return [(FILE_NAMES[fmt], WRITERS[fmt](schedule))]
    if fmt == "c":
        header, source = c_header.calibration_pair(schedule, nan_row=nan_row)
        return [(c_header.CAL_FILE_NAMES[0], header), (c_header.CAL_FILE_NAMES[1], source)]
    writer = {"dcm": calibration.schedule_dcm, "cdfx": calibration.schedule_cdfx,
              "a2l": calibration.schedule_a2l}[fmt]
    return [(FILE_NAMES[fmt], writer(schedule, prefix))]


def bode_csv(config: Config, data) -> str:
    """Bode data as CSV: freq_hz, gain, ay_mag_db, ay_phase_deg, dfz_mag_db, dfz_phase_deg."""
    header = provenance_line(config, f"{ms_to_kmh(data.speed):g} km/h",
                             f"steer demand {config.vehicle.controller.steer_demand}")
    lines = [f"# {header}", "freq_hz,gain,ay_mag_db,ay_phase_deg,dfz_mag_db,dfz_phase_deg"]
    ay_db, ay_ph = data.magnitude_db(data.ay), data.phase_deg(data.ay)
    dfz_db, dfz_ph = data.magnitude_db(data.dfz), data.phase_deg(data.dfz)
    for k, gain in enumerate(data.gains):
        for i, f in enumerate(data.freq_hz):
            lines.append(",".join(number(x) for x in (f, gain, ay_db[k, i], ay_ph[k, i],
                                                       dfz_db[k, i], dfz_ph[k, i])))
    return "\n".join(lines) + "\n"


TIMESERIES_COLUMNS: dict[str, str] = {
    "run": "", "K_dtheta": "rad/rad", "time": "s", "delta_w": "rad", "a_yd": "m/s^2",
    "delta_d": "rad", "delta_f": "rad", "theta_d": "rad", "theta": "rad", "phi": "rad",
    "a_y": "m/s^2", "F_z_front": "N", "F_z_left": "N", "F_z_right": "N", "dF_z": "N",
    "x_v": "1", "dP_L": "Pa", "power": "W",
}
"""Columns of timeseries.csv and their units (``run`` numbers the runs from 1)."""


def timeseries_csv(config: Config, manoeuvre, speed: float, runs) -> str:
    """Time histories of several runs, one block of rows per run, as CSV."""
    header = provenance_line(config, f"manoeuvre {manoeuvre.name}",
                             f"{ms_to_kmh(speed):g} km/h",
                             f"steer demand {config.vehicle.controller.steer_demand}")
    lines = [f"# {header}",
             "# " + "; ".join(f"{k} [{u}]" for k, u in TIMESERIES_COLUMNS.items() if u),
             ",".join(TIMESERIES_COLUMNS)]
    series = ["t" if name == "time" else name for name in list(TIMESERIES_COLUMNS)[2:]]
    for i, run in enumerate(runs, start=1):
        columns = [getattr(run, name) for name in series]
        prefix = f"{i},{number(run.gains.K_dtheta)},"
        for row in zip(*columns, strict=True):
            lines.append(prefix + ",".join(number(x) for x in row))
    return "\n".join(lines) + "\n"


def json_text(doc: Any) -> str:
    """Deterministic JSON: numbers at 6 significant digits.

    A value that has no meaning is written as ``None`` (null) by the writer on purpose; a
    non-finite float is refused (:func:`number` raises ModelError), so a NaN produced by
    mistake can never turn into a silent null.
    """

    def clean(value):
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v) for v in value]
        if isinstance(value, float):
            return float(number(value))
        return value

    return json.dumps(clean(doc), indent=2, ensure_ascii=False, allow_nan=False) + "\n"


COMPARE_COLUMNS = ("case", "t", "delta_f", "theta_d", "a_y_linear", "a_y_nonlinear",
                   "dF_z_linear", "dF_z_nonlinear", "theta_linear", "theta_nonlinear")
"""Columns of compare.csv (units: s, rad, rad, m/s², m/s², N, N, rad, rad)."""


def compare_csv(config: Config, comparison) -> str:
    """Linear and non-linear responses of each chirp, one block per chirp, as CSV."""
    c = comparison
    header = provenance_line(config, f"{ms_to_kmh(c.speed):g} km/h",
                             f"chirps {c.f0:g}-{c.f1:g} Hz over {c.length:g} s")
    cases = c.cases
    lines = [f"# {header}", ",".join(COMPARE_COLUMNS)]
    for case in cases:
        lin, nl = case.linear, case.nonlinear
        for row in zip(lin.t, case.delta_f, case.theta_d, lin.a_y, nl.a_y, lin.dF_z, nl.dF_z,
                       lin.theta, nl.theta, strict=True):
            lines.append(case.name + "," + ",".join(number(x) for x in row))
    return "\n".join(lines) + "\n"


def metrics_json(config: Config, manoeuvre, speed: float, table, metrics) -> str:
    """metrics.json of ``tiltgain simulate``: the manoeuvre, the schedule used, each run's metrics.

    Parameters
    ----------
    config : Config
    manoeuvre : Manoeuvre
    speed : float
        Forward speed [m/s].
    table : GainTable or None
        The schedule the runs read their gains from, if any.
    metrics : list of Metrics
    """
    from ..nonlinear.metrics import Metrics

    doc = {**document(config), "manoeuvre": manoeuvre.to_dict(), "speed_kmh": ms_to_kmh(speed),
           "steer_demand": config.vehicle.controller.steer_demand,
           "schedule": None if table is None else {"file": table.source,
                                                   "comment": table.provenance},
           "units": Metrics.units(), "runs": [m.to_dict() for m in metrics]}
    return json_text(doc)


def fit_json(config: Config, comparison) -> str:
    """fit.json of ``tiltgain compare-models``: the normalised RMS errors and the tilt-lag fit."""
    c = comparison
    fit = c.tilt_fit
    doc = {**document(config), "speed_kmh": ms_to_kmh(c.speed), "sweep_hz": [c.f0, c.f1],
           "length_s": c.length,
           "nrms": {case.name: {k: _or_null(x) for k, x in case.nrms.items()}
                    for case in c.cases},
           "rolled_over_s": {case.name: case.rolled_over_at for case in c.cases},
           "cases": {case.name: case.title for case in c.cases},
           "tilt_fit": {"tau_eq57_s": fit.tau_eq57, "tau_best_s": _or_null(fit.tau_best),
                        "nrms_eq57": _or_null(fit.nrms_eq57),
                        "nrms_best": _or_null(fit.nrms_best)}}
    return json_text(doc)


def _or_null(x: float) -> float | None:
    """An error that is NaN because there is nothing to compare with, as null."""
    return None if math.isnan(x) else x
