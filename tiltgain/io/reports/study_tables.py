"""The results table of ``tiltgain study``: study.csv and study.json.

One row per sampled vehicle: its parameters, then per speed the gain, status, excess over the
criterion and load-transfer ratio, then the metrics of each non-linear check. Both files are
written from the same typed cells (:func:`study_rows`): the CSV prints each number with 6
significant digits, the JSON holds the same numbers at the same digits. Same conventions as
every table: a provenance comment line (CSV) or provenance keys (JSON), no NaN or inf (a cell
without a value is empty, or null).
"""

from __future__ import annotations

import json
from collections.abc import Iterator

import numpy as np

from ...config import Config
from ...design.study import METRICS, StudyResult
from ...units import ms_to_kmh
from ..formats.provenance import document, provenance_line
from ..formats.text import json_text, number, rounded
from .columns import param_unit, speed_label

__all__ = ["FILE_NAMES", "Cell", "study_columns", "study_rows", "study_csv", "study_json",
           "study_summary"]

FILE_NAMES = ("study.csv", "study.json")

Cell = int | float | str | None
"""One cell of the study table: the vehicle's number, a text (variant, digest, status,
yes/no), a number, or None where an unstable vehicle has no value."""


def study_columns(result: StudyResult) -> list[str]:
    """The columns of the study table, in order."""
    speeds = [speed_label(v) for v in result.speeds]
    return ["vehicle", "variant", "digest", *result.keys,
            *(f"K_dtheta_{s}" for s in speeds), *(f"status_{s}" for s in speeds),
            *(f"excess_db_{s}" for s in speeds), *(f"dfz_ratio_{s}" for s in speeds),
            "all_ok", *(f"{m}_{c}" for c in result.checks for m in METRICS)]


def _row(result: StudyResult, i: int) -> list[Cell]:
    statuses = [str(s) for s in result.status[i]]
    # an unstable row has no gain, excess or ratio: no value (its status says unstable)
    unstable = [s == "unstable" for s in statuses]

    def cells(values: np.ndarray) -> list[Cell]:
        return [None if u else float(x) for x, u in zip(values, unstable, strict=True)]

    out: list[Cell] = [i, str(result.variants[i]), result.digests[i][:16]]
    out += [float(x) for x in result.values[i]]
    out += cells(result.K_dtheta[i])
    out += statuses
    out += cells(result.excess_db[i])
    out += cells(result.dfz_ratio[i])
    out.append("yes" if all(s == "ok" for s in statuses) else "no")
    if result.checks and result.metrics is not None:
        out += [float(x) for x in result.metrics[i].reshape(-1)]
    return out


def study_rows(result: StudyResult) -> Iterator[list[Cell]]:
    """The cells of each vehicle's row, in the order of :func:`study_columns`."""
    for i in range(len(result.digests)):
        yield _row(result, i)


def _csv_cell(cell: Cell) -> str:
    if cell is None:
        return ""
    if isinstance(cell, float):
        return number(cell)
    return str(cell)


def _json_cell(cell: Cell) -> Cell:
    return rounded(cell) if isinstance(cell, float) else cell


def study_csv(result: StudyResult, config: Config) -> str:
    """One row per vehicle: its sampled parameters [SI], then per speed gain, status, excess
    over the criterion [dB] and peak load transfer over that of DTC [1] (empty where the
    status is ``unstable``: the linear model of that vehicle cannot be used at that speed)."""
    head = provenance_line(config, f"study {result.name!r} sha256 {result.digest}",
                           f"{len(result.digests)} vehicles, method {result.method}",
                           f"criterion {config.sweep.criterion}")
    lines = [f"# {head}", ",".join(study_columns(result))]
    lines += [",".join(_csv_cell(c) for c in row) for row in study_rows(result)]
    return "\n".join(lines) + "\n"


def study_json(result: StudyResult, config: Config) -> str:
    """The same table as ``study.csv``: the study's description, then ``columns`` and one
    list of values per vehicle in ``rows`` (one line each)."""
    doc = {**document(config), "study": result.name, "study_sha256": result.digest,
           "method": result.method, "vehicles": len(result.digests),
           "speeds_kmh": [round(ms_to_kmh(v), 9) for v in result.speeds],
           "parameter_units": {k: param_unit(k) for k in result.keys},
           "summary": study_summary(result), "columns": study_columns(result)}
    head = json_text(doc).rstrip()
    assert head.endswith("}")
    rows = [json.dumps([_json_cell(c) for c in row], ensure_ascii=False, allow_nan=False)
            for row in study_rows(result)]
    body = ",\n    ".join(rows)
    return head[:-1].rstrip() + ',\n  "rows": [\n    ' + body + "\n  ]\n}\n"


def study_summary(result: StudyResult) -> dict[str, dict[str, float | int | None]]:
    """Per speed: share of ok rows and the gain's min, 5 %, 50 %, 95 % percentiles, max.

    Vehicles whose row is ``unstable`` have no gain: they are left out of the percentiles and
    counted in ``unstable`` (present only when some are); the percentiles are ``null`` when
    every vehicle is unstable at that speed.
    """
    out: dict[str, dict[str, float | int | None]] = {}
    for j, v in enumerate(result.speeds):
        ok = np.array([s == "ok" for s in result.status[:, j]])
        stable = np.array([s != "unstable" for s in result.status[:, j]], dtype=bool)
        k = result.K_dtheta[:, j][stable] if stable.size else result.K_dtheta[:, j]
        q: list[float | None] = ([float(x) for x in np.percentile(k, [0, 5, 50, 95, 100])]
                                 if k.size else [None] * 5 if stable.size else [0.0] * 5)
        row: dict[str, float | int | None] = {"ok_fraction": float(np.mean(ok)) if ok.size else 0.0,
                               "K_dtheta_min": q[0], "K_dtheta_p05": q[1],
                               "K_dtheta_median": q[2], "K_dtheta_p95": q[3],
                               "K_dtheta_max": q[4]}
        if int((~stable).sum()):
            row["unstable"] = int((~stable).sum())
        out[speed_label(v)] = row
    return out
