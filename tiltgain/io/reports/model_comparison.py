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
from ..formats.provenance import document, provenance_line
from ..formats.text import json_text, number

__all__ = ["FILE_NAMES", "CHIRP_COLUMNS", "chirps_csv", "fit_json"]

FILE_NAMES = {"csv": "chirps.csv", "json": "fit.json"}
"""The data files ``tiltgain compare-models`` writes (its plots are named by the command)."""

CHIRP_COLUMNS = ("case", "t", "delta_f", "theta_d", "a_y_linear", "a_y_nonlinear",
                 "dF_z_linear", "dF_z_nonlinear", "theta_linear", "theta_nonlinear")
"""Columns of chirps.csv (units: s, rad, rad, m/s², m/s², N, N, rad, rad)."""


def chirps_csv(config: Config, comparison: ModelComparison) -> str:
    """Linear and non-linear responses of each chirp, one block per chirp, as CSV."""
    c = comparison
    header = provenance_line(config, f"{ms_to_kmh(c.speed):g} km/h",
                             f"chirps {c.f0:g}-{c.f1:g} Hz over {c.length:g} s")
    lines = [f"# {header}", ",".join(CHIRP_COLUMNS)]
    for case in c.cases:
        lin, nl = case.linear, case.nonlinear
        for row in zip(lin.t, case.delta_f, case.theta_d, lin.a_y, nl.a_y, lin.dF_z, nl.dF_z,
                       lin.theta, nl.theta, strict=True):
            lines.append(case.name + "," + ",".join(number(x) for x in row))
    return "\n".join(lines) + "\n"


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
