"""The files of ``tiltgain compare-models``: chirps.csv and fit.json.

``chirps.csv`` holds the linear and the non-linear response to each chirp (the data of the
chirp_*.png plots); ``fit.json`` the normalised RMS errors and the first-order fit of the
tilt response. (The CSV is not named ``compare.csv``: that is ``tiltgain compare``'s table of
variants, of another layout.)
"""

from __future__ import annotations

import math

from ...config import Config
from ...nonlinear.compare import ModelComparison
from ...units import ms_to_kmh
from ..formats.provenance import csv_sidecar, document, provenance_line
from ..formats.text import float_column, json_text

__all__ = ["FILE_NAMES", "CHIRP_COLUMNS", "chirps_csv", "chirps_meta_json", "fit_json",
           "comparison_outputs"]

FILE_NAMES = {"csv": "chirps.csv", "meta": "chirps.meta.json", "json": "fit.json"}
"""The data files ``tiltgain compare-models`` writes (its plots are named by the command)."""

CHIRP_COLUMNS: dict[str, str] = {
    "case": "", "t": "s", "delta_f": "rad", "theta_d": "rad", "a_y_linear": "m/s^2",
    "a_y_nonlinear": "m/s^2", "dF_z_linear": "N", "dF_z_nonlinear": "N", "theta_linear": "rad",
    "theta_nonlinear": "rad"}
"""Columns of chirps.csv and their units."""


def chirps_csv(config: Config, comparison: ModelComparison) -> str:
    """Linear and non-linear responses of each chirp, one block per chirp, as plain CSV (one
    header line, numbers in float form; the provenance is in chirps.meta.json)."""
    c = comparison
    lines = [",".join(CHIRP_COLUMNS)]
    names = list(CHIRP_COLUMNS)[1:]
    for case in c.cases:
        lin, nl = case.linear, case.nonlinear
        columns = [float_column(x, n) for x, n in zip(
            (lin.t, case.delta_f, case.theta_d, lin.a_y, nl.a_y, lin.dF_z, nl.dF_z, lin.theta,
             nl.theta), names, strict=True)]
        prefix = case.name + ","
        lines.extend(prefix + ",".join(row) for row in zip(*columns, strict=True))
    return "\n".join(lines) + "\n"


def chirps_meta_json(config: Config, comparison: ModelComparison, csv_text: str) -> str:
    """chirps.meta.json, the sidecar of chirps.csv: what made it, the units and the SHA-256 of
    ``csv_text``, the :func:`chirps_csv` of the same comparison."""
    c = comparison
    summary = provenance_line(config, f"{ms_to_kmh(c.speed):g} km/h",
                              f"chirps {c.f0:g}-{c.f1:g} Hz over {c.length:g} s")
    doc = csv_sidecar(config, FILE_NAMES["csv"], csv_text, CHIRP_COLUMNS,
                      summary=summary, speed_kmh=ms_to_kmh(c.speed), sweep_hz=[c.f0, c.f1],
                      length_s=c.length)
    return json_text(doc)


def comparison_outputs(config: Config, comparison: ModelComparison) -> list[tuple[str, str]]:
    """``[(file name, text), ...]``: chirps.csv, its sidecar and fit.json."""
    csv_text = chirps_csv(config, comparison)
    return [(FILE_NAMES["csv"], csv_text),
            (FILE_NAMES["meta"], chirps_meta_json(config, comparison, csv_text)),
            (FILE_NAMES["json"], fit_json(config, comparison))]


def fit_json(config: Config, comparison: ModelComparison) -> str:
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
