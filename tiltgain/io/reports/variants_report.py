"""Writers of ``tiltgain compare``: compare.md, compare.csv and compare.json.

``compare.md`` is ready to paste into a pull request (GitHub-flavoured Markdown tables): the
Markdown of the comparison's report page (:func:`.design_report.compare_page`, built from
compare.json): the files with the sweep settings of each, the parameters that differ, then at
each speed the steering gain Kδθ, the peak load transfer |ΔFz/ayd| (with the file of most load
transfer) and the rise of |ay/ayd| of every file with its difference from the base; per file its
feasibility boundary V* and K* and every stretch where its interpolated schedule fails the
criterion between breakpoints (also in compare.json, per file: ``feasibility_boundary`` and
``between_breakpoints.failing_stretches``).
``compare.csv`` has one row per speed and file; ``compare.json`` holds everything.
Numbers in the CSV and JSON have 6 significant digits (as the tables); nothing that varies
between runs is written.
"""

from __future__ import annotations

from typing import Any

from ... import __version__
from ...config import Config
from ...design.variants import VariantComparison
from ..formats.provenance import chain_names, table_sha256
from ..formats.text import float_text, json_text

__all__ = ["FILE_NAMES", "variants_markdown", "sweep_settings", "variants_csv",
           "variants_meta_json", "variants_json", "VARIANT_COLUMNS"]

FILE_NAMES = {"md": "compare.md", "csv": "compare.csv", "meta": "compare.meta.json",
              "json": "compare.json"}

VARIANT_COLUMNS: dict[str, str] = {
    "speed_kmh": "km/h", "label": "", "K_dtheta": "rad/rad", "d_K_dtheta": "rad/rad",
    "status": "", "dfz_peak": "N/(m/s^2)", "d_dfz_peak": "N/(m/s^2)",
    "d_dfz_peak_pct": "%", "ay_peak_rise_db": "dB", "d_ay_peak_rise_db": "dB", "worst": "",
}
"""Columns of compare.csv and their units (``d_``: minus the base's value at that speed)."""


def variants_markdown(c: VariantComparison) -> str:
    """compare.md: the Markdown of the comparison's report page
    (:func:`tiltgain.io.reports.design_report.compare_page` of compare.json)."""
    import json

    from .compare_report import compare_page
    from .page import page_markdown

    return page_markdown(compare_page(json.loads(variants_json(c))))


def sweep_settings(cfg: Config) -> dict[str, Any]:
    """The settings a file was swept with, as compare.json records them per file."""
    s = cfg.sweep
    return {"criterion": s.criterion, "tol_db": s.tol,
            "steer_demand": cfg.vehicle.controller.steer_demand,
            "actuator": cfg.vehicle.hydraulics.actuator, "band_hz": list(s.band),
            "points_per_decade": s.points_per_decade, "k_max": s.k_max,
            "infeasible": s.infeasible, "speeds_kmh": list(s.speeds)}


def variants_csv(c: VariantComparison) -> str:
    """compare.csv: one row per speed and file (``d_`` columns: minus the base's value); plain
    CSV (one header line, numbers in float form, empty where there is no base value), its
    provenance in compare.meta.json."""
    lines = [",".join(VARIANT_COLUMNS)]

    def num(x: float | None, name: str = "") -> str:
        return "" if x is None else float_text(x, name)

    for s in c.speeds:
        for i, e in enumerate(s.files):
            if e is None:
                continue
            lines.append(",".join([
                float_text(s.speed_kmh), c.labels[i], float_text(e.K_dtheta),
                num(e.d_K_dtheta), e.status, float_text(e.dfz_peak), num(e.d_dfz_peak),
                num(e.d_dfz_peak_pct), float_text(e.ay_peak_rise_db, "ay_peak_rise_db"),
                num(e.d_ay_peak_rise_db, "d_ay_peak_rise_db"), "yes" if i == s.worst else "no"]))
    return "\n".join(lines) + "\n"


def variants_meta_json(c: VariantComparison) -> str:
    """compare.meta.json, the sidecar of compare.csv: the files compared and the units."""
    files = [{"label": label, "vehicle": s.config.name, "chain": chain_names(s.config),
              "config_sha256": s.config.digest(), "sweep": sweep_settings(s.config)}
             for label, s in zip(c.labels, c.schedules, strict=True)]
    doc = {"tool": "tiltgain", "version": __version__, "base": c.labels[0], "files": files,
           "table": FILE_NAMES["csv"], "table_sha256": table_sha256(variants_csv(c)),
           "columns": VARIANT_COLUMNS}
    return json_text(doc)


def variants_json(c: VariantComparison) -> str:
    """compare.json: the files, the parameters that differ and every speed of every file."""
    files = [{"label": label, "vehicle": s.config.name, "chain": chain_names(s.config),
              "config_sha256": s.config.digest(), "sweep": sweep_settings(s.config),
              "feasibility_boundary": s.feasible_from.to_dict(),
              "between_breakpoints": None if s.check is None else {
                  "step_kmh": s.check.step_kmh,
                  "failing_stretches": [x.to_dict() for x in s.check.stretches]}}
             for label, s in zip(c.labels, c.schedules, strict=True)]
    parameters = [{"key": p.key, "unit": p.unit, "base": p.base,
                   "variants": {label: {"value": v, "change_pct": pct}
                                for label, v, pct in zip(c.labels[1:], p.values,
                                                         p.changes_pct(), strict=True)}}
                  for p in c.parameters]
    speeds = []
    for s in c.speeds:
        entries = {}
        for label, e in zip(c.labels, s.files, strict=True):
            if e is None:
                continue
            entries[label] = {"K_dtheta": e.K_dtheta, "d_K_dtheta": e.d_K_dtheta,
                              "status": e.status, "dfz_peak": e.dfz_peak,
                              "d_dfz_peak": e.d_dfz_peak, "d_dfz_peak_pct": e.d_dfz_peak_pct,
                              "ay_peak_rise_db": e.ay_peak_rise_db,
                              "d_ay_peak_rise_db": e.d_ay_peak_rise_db}
        speeds.append({"speed_kmh": s.speed_kmh, "worst": c.labels[s.worst], "files": entries})
    doc = {"tool": "tiltgain", "version": __version__, "base": c.labels[0], "files": files,
           "columns": VARIANT_COLUMNS, "parameters": parameters, "speeds": speeds,
           "worst_counts": c.worst_counts()}
    return json_text(doc)
