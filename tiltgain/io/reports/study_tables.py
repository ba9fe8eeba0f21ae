"""The results tables of ``tiltgain study``: study.csv, its sidecar study.meta.json, study.json.

One row per sampled vehicle, in sample order: who it is (index, variant, digest), whether it
is a vehicle (the first cross-check it fails, :mod:`tiltgain.vehicle_checks`), per speed the
status as text and as a code, then the numbers: its sampled parameters, per speed the gain,
the excess over the criterion and the load-transfer ratio, then the metrics of each
non-linear check. A cell without a value (an unstable or inconsistent vehicle's gain) is
empty in the CSV and ``null`` in the JSON.

The CSV has one header row and no comment line (its provenance is in ``study.meta.json``,
with the SHA-256 of the CSV as written, as ``schedule.csv`` has ``schedule.meta.json``);
every number column is written as a float (``1.0``, never ``1``), the codes and the index as
whole numbers. Numbers have 6 significant digits (``%.6g``); a JSON row holds the same text.

:class:`StudyTables` writes the rows chunk by chunk as a study finishes them, so the tables of
a study of millions of vehicles are never held in memory; it keeps only each vehicle's gains
and status codes (and check metrics), which the statistics need (``statistics`` comes last in
study.json, after the rows).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np

from ...design.sampling import INCONSISTENT, STUDY_STATUS, Samples, StudySpec
from ...design.study import METRICS, NOT_RUN, RUN_TIMED_OUT, ChunkResult
from ...units import ms_to_kmh
from ...vehicle_checks import CROSS_CHECKS
from ..formats.provenance import document, provenance_line
from ..formats.text import float_text, json_text, resolution_for
from .columns import param_column, param_unit, speed_label

__all__ = ["FILE_NAMES", "StudyTables", "StudySummary", "SpeedSummary", "CheckSummary",
           "study_columns", "float_cells"]

FILE_NAMES = ("study.csv", "study.meta.json", "study.json")
_CODE = {name: i for i, name in enumerate(STUDY_STATUS)}
_NO_GAIN = (_CODE["unstable"], _CODE[INCONSISTENT])
_CHECK_NAMES = ("ok", *(c.name for c in CROSS_CHECKS))
"""The ``vehicle_check`` column: ``ok`` (code 0) or the cross-check failed (code i + 1)."""


_LIFTED = METRICS.index("wheel_lifted")
"""The metric whose -1 marks a check run that did not finish (:data:`METRICS`)."""

_METRIC_UNITS = {"peak_ay": "m/s^2", "min_inner_load": "N", "peak_dfz": "N",
                 "wheel_lifted": "", "rolled_over": ""}


def study_columns(spec: StudySpec) -> dict[str, str]:
    """The columns of the study tables, in order, and the unit of each (``""``: text, a
    code or a number without a unit)."""
    speeds = [speed_label(v) for v in spec.base.sweep.speeds_ms]
    columns = {name: "" for name in ("vehicle", "variant", "digest", "vehicle_check",
                                     "vehicle_check_code", "all_ok")}
    columns.update({f"status_{s}": "" for s in speeds})
    columns.update({f"status_code_{s}": "" for s in speeds})
    columns.update({param_column(key): param_unit(key) for key in spec.parameters})
    columns.update({f"K_dtheta_{s}": "rad/rad" for s in speeds})
    columns.update({f"excess_db_{s}": "dB" for s in speeds})
    columns.update({f"dfz_ratio_{s}": "1" for s in speeds})
    columns.update({f"{m}_{c.label}": _METRIC_UNITS[m] for c in spec.checks for m in METRICS})
    return columns


_NUMBER, _INTEGRAL, _MISSING = "%.6g", "%.6g.0", "%.0s"


def float_cells(values: np.ndarray, missing: np.ndarray, names: list[str] | None = None,
                empty: str = "") -> list[str]:
    """Each row of ``values`` as the text of its float cells, joined by commas: every cell
    what :func:`tiltgain.io.formats.text.float_text` writes for it (6 significant digits
    after the resolution of its column, in float form, no negative zero), ``empty`` where
    ``missing`` is True (``""`` in the CSV, ``null`` in the JSON).

    The same text as float_text cell by cell (``tests/test_study.py`` compares them), at
    about a tenth of its cost: one ``%`` operation per row, its format picked from the row's
    pattern of whole and missing cells.

    Parameters
    ----------
    values : ndarray
        Finite where not missing, shape (n, m).
    missing : ndarray of bool
        Shape (n, m).
    names : list of str, optional
        The columns' names (those with a resolution, ``*_db``, are rounded to it first).
    empty : str
        The text of a missing cell.
    """
    v = np.where(missing, 0.0, values).astype(float)
    if not np.all(np.isfinite(v)):
        float_text(float(v[~np.isfinite(v)][0]))           # raises ModelError
    for j, name in enumerate(names or []):
        places = resolution_for(name)
        if places is not None:                              # Python's correct rounding
            v[:, j] = [round(x, places) for x in v[:, j].tolist()]
    v = v + 0.0                                             # no negative zero
    whole = (v == np.round(v)) & (np.abs(v) < 1e6)
    # %.6g rounds to 6 digits: a value this close to a whole number may print as one too.
    near = ~whole & ~missing & (np.abs(v) < 1e6) & (np.abs(v - np.round(v)) <= 1e-5 * np.abs(v))
    for i, j in zip(*np.nonzero(near), strict=True):
        whole[i, j] = f"{float(v[i, j]):.6g}".lstrip("-").isdigit()
    kind = np.where(missing, 2, np.where(whole, 1, 0)).astype(np.int8)
    cell = (_NUMBER, _INTEGRAL, empty.replace("%", "%%") + _MISSING)
    formats: dict[bytes, str] = {}
    out = []
    rows = v.tolist()
    for i, pattern in enumerate(kind):
        key = pattern.tobytes()
        fmt = formats.get(key)
        if fmt is None:
            fmt = formats[key] = ",".join(cell[k] for k in pattern.tolist())
        out.append(fmt % tuple(rows[i]))
    return out


@dataclass(frozen=True)
class SpeedSummary:
    """One speed of a study: how many rows have each status, and the spread of the gain over
    the vehicles that have one (every status but ``unstable`` and ``inconsistent``; None when
    none has)."""

    speed: float
    counts: dict[str, int]
    ok_fraction: float
    K_dtheta: tuple[float, float, float, float, float] | None
    """min, 5 %, median, 95 %, max [rad/rad]."""


@dataclass(frozen=True)
class CheckSummary:
    """One non-linear check over the vehicles that ran it: shares that lifted a wheel or
    rolled over, the median peak |ay| [m/s²]; the runs that did not finish (``failed``: the
    model or its solver could not, or, ``timed_out`` of them, the wall-clock limit stopped
    them), and the vehicles whose own schedule has no table to run (``not_run``). The shares
    and the median are None when no run finished (null in the JSON, ``-`` in the terminal): a
    share of no runs is not 0."""

    label: str
    ran: int
    failed: int
    lifted_fraction: float | None
    rolled_fraction: float | None
    peak_ay_median: float | None
    timed_out: int = 0
    not_run: int = 0


@dataclass(frozen=True)
class StudySummary:
    """What a study found, over all its vehicles.

    Attributes
    ----------
    vehicles : int
    inconsistent : dict
        Cross-check name -> vehicles that failed it (and so have no gains).
    unstable : int
        Vehicles unstable at some speed.
    speeds : tuple of SpeedSummary
    checks : tuple of CheckSummary
    """

    vehicles: int
    inconsistent: dict[str, int]
    unstable: int
    speeds: tuple[SpeedSummary, ...]
    checks: tuple[CheckSummary, ...]

    def as_dict(self) -> dict[str, Any]:
        """The summary as study.json and study.meta.json hold it (``statistics``)."""
        out: dict[str, Any] = {"vehicles": self.vehicles,
                               "inconsistent": dict(self.inconsistent),
                               "unstable": self.unstable, "speeds": {}}
        for s in self.speeds:
            q = s.K_dtheta
            row: dict[str, Any] = {"ok_fraction": s.ok_fraction, "counts": dict(s.counts)}
            for name, x in zip(("min", "p05", "median", "p95", "max"),
                               q if q is not None else (None,) * 5, strict=True):
                row[f"K_dtheta_{name}"] = x
            out["speeds"][speed_label(s.speed)] = row
        if self.checks:
            out["checks"] = {c.label: {"ran": c.ran, "failed": c.failed,
                                       "timed_out": c.timed_out, "not_run": c.not_run,
                                       "lifted_fraction": c.lifted_fraction,
                                       "rolled_over_fraction": c.rolled_fraction,
                                       "peak_ay_median": c.peak_ay_median}
                             for c in self.checks}
        return out


class StudyTables:
    """study.csv and study.json written row by row, and study.meta.json at the end.

    Call :meth:`write` with the chunks of a study in sample order, then :meth:`finish`.

    Parameters
    ----------
    spec : StudySpec
    vehicles : int
        Vehicles of the study (every chunk's rows together).
    csv, json_file : text files
        Where study.csv and study.json go.

    Attributes
    ----------
    gains : ndarray
        Kδθ of every vehicle [rad/rad], shape (N, S) (0 where it has none).
    codes : ndarray of int8
        Status code of every vehicle and speed (:data:`~tiltgain.design.sampling.STUDY_STATUS`).
    metrics : ndarray
        Shape (N, checks, len(METRICS)).
    """

    def __init__(self, spec: StudySpec, vehicles: int, csv: TextIO, json_file: TextIO):
        self.spec = spec
        self.vehicles = vehicles
        self.csv, self.json = csv, json_file
        S, C = len(spec.base.sweep.speeds), len(spec.checks)
        self.speeds = np.asarray(spec.base.sweep.speeds_ms, dtype=float)
        self.gains = np.zeros((vehicles, S))
        self.codes = np.zeros((vehicles, S), dtype=np.int8)
        self.failed = np.full(vehicles, -1, dtype=np.int8)
        self.metrics = np.zeros((vehicles, C, len(METRICS)))
        self.units = study_columns(spec)
        self.columns = list(self.units)
        self._first_float = 6 + 2 * S
        self._csv_sha = hashlib.sha256()
        self._rows = 0
        self._names = np.asarray(STUDY_STATUS)
        self._put_csv(",".join(self.columns) + "\n")
        head = json_text({**document(spec.base), **self._description(),
                          "columns": self.columns}).rstrip()
        assert head.endswith("}")
        self.json.write(head[:-1].rstrip() + ',\n  "rows": [')

    def _put_csv(self, text: str) -> None:
        self.csv.write(text)
        self._csv_sha.update(text.encode("utf-8"))

    def _description(self) -> dict[str, Any]:
        spec = self.spec
        return {"study": spec.name, "study_sha256": spec.digest(), "method": spec.method,
                "vehicles": self.vehicles,
                "speeds_kmh": [round(ms_to_kmh(v), 9) for v in self.speeds],
                "parameter_units": {k: param_unit(k) for k in spec.parameters},
                "parameter_columns": {k: param_column(k) for k in spec.parameters},
                "status_codes": {name: i for i, name in enumerate(STUDY_STATUS)},
                "vehicle_check_codes": {name: i for i, name in enumerate(_CHECK_NAMES)},
                "checks": [c.label for c in spec.checks]}

    def write(self, samples: Samples, result: ChunkResult, failed: np.ndarray) -> None:
        """Write the rows of one chunk (the next in sample order).

        Parameters
        ----------
        samples : Samples
            Its vehicles.
        result : ChunkResult
        failed : ndarray of int8
            The cross-check each vehicle fails (-1: none), shape (n,).
        """
        n = samples.size
        a, b = samples.start, samples.start + n
        assert a == self._rows, "chunks must come in sample order"
        self.gains[a:b], self.codes[a:b], self.failed[a:b] = (
            result.K_dtheta, result.status, failed)
        if result.metrics is not None and self.metrics.shape[1]:
            self.metrics[a:b] = result.metrics
        no_gain = np.isin(result.status, _NO_GAIN)
        parts = [samples.values, result.K_dtheta, result.excess_db, result.dfz_ratio]
        missing = [np.zeros(samples.values.shape, dtype=bool), no_gain, no_gain, no_gain]
        if self.metrics.shape[1]:
            m = (result.metrics if result.metrics is not None
                 else np.zeros((n, *self.metrics.shape[1:]))).reshape(n, -1)
            parts.append(m)
            missing.append(self._no_check_value(failed, m))
        values, gaps = np.concatenate(parts, axis=1), np.concatenate(missing, axis=1)
        names = self.columns[self._first_float:]
        csv_floats = float_cells(values, gaps, names)
        has_gap = [bool(x) for x in np.any(gaps, axis=1).tolist()]
        json_floats = (float_cells(values, gaps, names, "null") if any(has_gap)
                       else csv_floats)
        names = self._names[result.status]
        all_ok = ["yes" if x else "no"
                  for x in np.all(result.status == _CODE["ok"], axis=1).tolist()]
        labels = {label: json.dumps(label) for label in set(samples.labels)}
        digests = samples.digests
        S = result.status.shape[1]
        text_fmt = "%d,%s,%s,%s,%d,%s," + ",".join(["%s"] * S + ["%d"] * S)
        json_fmt = '%d,%s,"%s","%s",%d,"%s",' + ",".join(['"%s"'] * S + ["%d"] * S)
        csv_lines, json_lines = [], []
        codes = result.status.tolist()
        name_rows = names.tolist()
        for k in range(n):
            check = int(failed[k]) + 1
            head = (a + k, samples.labels[k], digests[k][:16], _CHECK_NAMES[check], check,
                    all_ok[k])
            cells = (*head, *name_rows[k], *codes[k])
            csv_lines.append(text_fmt % cells + "," + csv_floats[k])
            json_cells = (a + k, labels[samples.labels[k]], *head[2:], *name_rows[k],
                          *codes[k])
            json_lines.append("[" + json_fmt % json_cells + ","
                              + (json_floats[k] if has_gap[k] else csv_floats[k]) + "]")
        self._put_csv("\n".join(csv_lines) + "\n")
        self.json.write(("\n    " if self._rows == 0 else ",\n    ") + ",\n    ".join(json_lines))
        self._rows = b

    def _no_check_value(self, failed: np.ndarray, m: np.ndarray) -> np.ndarray:
        """Which check cells of a chunk have no value: every one of a vehicle that fails a
        cross-check, and every one of a check that did not run to its end (flagged -1 in
        ``wheel_lifted``: the model failed, or the vehicle's own schedule has no table);
        shape of ``m``, (n, checks * len(METRICS))."""
        per_check = m.reshape(m.shape[0], -1, len(METRICS))
        not_run = (failed[:, None] >= 0) | (per_check[:, :, _LIFTED] < 0)
        return np.repeat(not_run, len(METRICS), axis=1)

    def finish(self) -> StudySummary:
        """End study.json (the summary after the rows) and return the summary."""
        assert self._rows == self.vehicles, "every chunk must be written"
        summary = self.summary()
        tail = json_text({"statistics": summary.as_dict()}).rstrip()
        self.json.write("\n  ],\n  " + tail[1:-1].strip() + "\n}\n")
        return summary

    def summary(self) -> StudySummary:
        """The study's summary from the rows written so far (all of them, after the last)."""
        n = self._rows
        codes, gains, failed = self.codes[:n], self.gains[:n], self.failed[:n]
        speeds = []
        for j, v in enumerate(self.speeds):
            col = codes[:, j]
            counts = {name: int(c) for name, c in zip(
                STUDY_STATUS, np.bincount(col.astype(np.intp), minlength=len(STUDY_STATUS)),
                strict=True) if c}
            has = ~np.isin(col, _NO_GAIN)
            k = gains[has, j]
            q = None
            if k.size:
                p = [float(x) for x in np.percentile(k, [0, 5, 50, 95, 100])]
                q = (p[0], p[1], p[2], p[3], p[4])
            speeds.append(SpeedSummary(speed=float(v), counts=counts,
                                       ok_fraction=float(np.mean(col == _CODE["ok"]))
                                       if n else 0.0, K_dtheta=q))
        bad = {CROSS_CHECKS[i].name: int(c) for i, c in
               enumerate(np.bincount(failed[failed >= 0].astype(np.intp),
                                     minlength=len(CROSS_CHECKS))) if c}
        checks = []
        for c, check in enumerate(self.spec.checks):
            m = self.metrics[:n, c]
            ran = (failed < 0) & (m[:, _LIFTED] >= 0)
            rolled = m[failed < 0, _LIFTED + 1]
            not_run = int(np.count_nonzero(rolled == NOT_RUN))
            checks.append(CheckSummary(
                label=check.label, ran=int(ran.sum()),
                failed=int(((failed < 0) & (m[:, _LIFTED] < 0)).sum()) - not_run,
                timed_out=int(np.count_nonzero(rolled == RUN_TIMED_OUT)), not_run=not_run,
                lifted_fraction=float(np.mean(m[ran, 3])) if ran.any() else None,
                rolled_fraction=float(np.mean(m[ran, 4])) if ran.any() else None,
                peak_ay_median=float(np.median(m[ran, 0])) if ran.any() else None))
        unstable = int(np.any(codes == _CODE["unstable"], axis=1).sum())
        return StudySummary(vehicles=n, inconsistent=bad, unstable=unstable,
                            speeds=tuple(speeds), checks=tuple(checks))

    def meta(self, summary: StudySummary) -> str:
        """study.meta.json, the sidecar of study.csv (the layout of every CSV's sidecar): the
        provenance, the SHA-256 of the CSV as written, the one-line ``summary`` of what made
        it, the study's description with the status and check codes, the ``statistics`` and
        the unit of every column."""
        cfg = self.spec.base
        return json_text({**document(cfg), "table": "study.csv",
                          "table_sha256": self._csv_sha.hexdigest(),
                          "summary": provenance_line(
                              cfg, f"study {self.spec.name!r} sha256 {self.spec.digest()}",
                              f"{self.vehicles} vehicles, method {self.spec.method}",
                              f"criterion {cfg.sweep.criterion}"),
                          **self._description(), "statistics": summary.as_dict(),
                          "columns": self.units})
