"""The files ``sweep --robust`` writes beside the usual tables: robust.csv and robust.json.

Per speed: the one gain that meets the criterion for every vehicle of the study, its status,
the vehicle that limits it, and what the look-up table holds there.
"""

from __future__ import annotations

from ...design.robust import Robust
from ..formats.provenance import csv_sidecar, document, provenance_line
from ..formats.text import float_text, json_text, number

__all__ = ["FILE_NAMES", "ROBUST_COLUMNS", "robust_csv", "robust_meta_json", "robust_json",
           "robust_outputs"]

FILE_NAMES = ("robust.csv", "robust.meta.json", "robust.json")

ROBUST_COLUMNS: dict[str, str] = {
    "speed_kmh": "km/h", "K_dtheta": "rad/rad", "status": "", "limiting_vehicle": "",
    "limiting_label": "", "criterion_excess_db": "dB", "nominal_K_dtheta": "rad/rad",
    "table_K_dtheta": "rad/rad", "table_status": ""}
"""Columns of robust.csv and their units (``limiting_vehicle``: the study's vehicle number,
an integer)."""


def robust_csv(robust: Robust) -> str:
    """Per speed: the common gain, its status and the vehicle that limits it, and what the
    table holds there (the ``sweep.infeasible`` policy's gain and status); plain CSV, its
    provenance in robust.meta.json."""
    lines = [",".join(ROBUST_COLUMNS)]
    for r in robust.rows:
        lines.append(",".join([float_text(r.speed_kmh), float_text(r.gain), r.status,
                               str(r.limiting_vehicle), r.limiting_label,
                               float_text(r.excess_db, "criterion_excess_db"),
                               float_text(r.nominal_gain), float_text(r.table_gain),
                               r.table_status]))
    return "\n".join(lines) + "\n"


def _left_out(robust: Robust) -> dict[str, dict[str, int]]:
    """``samples_left_out``: the sampled vehicles that fail a cross-check, per check (the key
    only when there are any)."""
    return {"samples_left_out": dict(robust.left_out)} if robust.left_out else {}


def _left_out_text(robust: Robust) -> str:
    n = sum(k for _, k in robust.left_out)
    return (f" ({n} sampled vehicles left out: they fail a cross-check of the vehicle file)"
            if n else "")


def robust_meta_json(robust: Robust) -> str:
    """robust.meta.json, the sidecar of robust.csv: what made it and the units."""
    c = robust.schedule.config
    summary = provenance_line(c, f"robust schedule over {robust.n_vehicles} vehicles of study "
                                 f"sha256 {robust.study_digest}{_left_out_text(robust)}",
                              f"criterion {c.sweep.criterion}, tol {number(c.sweep.tol)} dB")
    doc = csv_sidecar(c, FILE_NAMES[0], robust_csv(robust), ROBUST_COLUMNS, summary=summary,
                      study_sha256=robust.study_digest, vehicles=robust.n_vehicles,
                      **_left_out(robust))
    return json_text(doc)


def robust_json(robust: Robust) -> str:
    """The robust rows and the study's vehicles' labels."""
    doc = {**document(robust.schedule.config), "study_sha256": robust.study_digest,
           "vehicles": robust.n_vehicles, **_left_out(robust),
           "demand_gains": "the nominal vehicle's, applied to every sampled vehicle",
           "rows": [{"speed_kmh": r.speed_kmh, "K_dtheta": r.gain, "status": r.status,
                     "limiting_vehicle": r.limiting_vehicle,
                     "limiting_label": r.limiting_label, "criterion_excess_db": r.excess_db,
                     "nominal_K_dtheta": r.nominal_gain, "table_K_dtheta": r.table_gain,
                     "table_status": r.table_status} for r in robust.rows]}
    return json_text(doc)


def robust_outputs(robust: Robust) -> list[tuple[str, str]]:
    """``[(file name, text), ...]`` of robust.csv, its sidecar and robust.json."""
    return [(FILE_NAMES[0], robust_csv(robust)), (FILE_NAMES[1], robust_meta_json(robust)),
            (FILE_NAMES[2], robust_json(robust))]
