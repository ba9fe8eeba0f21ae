"""Writers of ``tiltgain compare``: compare.md, compare.csv and compare.json.

``compare.md`` is ready to paste into a pull request (GitHub-flavoured Markdown tables): the
parameters that differ, then at each speed the steering gain Kδθ, the peak load transfer
|ΔFz/ayd| and the rise of |ay/ayd| of every file with its difference from the base, and the
worst file. ``compare.csv`` has one row per speed and file; ``compare.json`` holds everything.
Numbers in the CSV and JSON have 6 significant digits (as the tables); nothing that varies
between runs is written.
"""

from __future__ import annotations

from collections.abc import Callable

from ... import __version__
from ...design.variants import FileAtSpeed, VariantComparison
from ..formats.provenance import chain_names, table_sha256
from ..formats.text import float_text, json_text, number

__all__ = ["FILE_NAMES", "variants_markdown", "variants_csv", "variants_meta_json",
           "variants_json", "VARIANT_COLUMNS"]

FILE_NAMES = {"md": "compare.md", "csv": "compare.csv", "meta": "compare.meta.json",
              "json": "compare.json"}

VARIANT_COLUMNS: dict[str, str] = {
    "speed_kmh": "km/h", "label": "", "K_dtheta": "rad/rad", "d_K_dtheta": "rad/rad",
    "status": "", "dfz_peak": "N/(m/s^2)", "d_dfz_peak": "N/(m/s^2)",
    "d_dfz_peak_pct": "%", "ay_peak_rise_db": "dB", "d_ay_peak_rise_db": "dB", "worst": "",
}
"""Columns of compare.csv and their units (``d_``: minus the base's value at that speed)."""


def _value(value: object) -> str:
    if isinstance(value, (list, tuple)):
        return ", ".join(_value(v) for v in value)
    if isinstance(value, float):
        return number(value)
    return str(value)


def _signed(x: float | None, digits: int) -> str:
    if x is None:
        return "–"
    text = f"{x:+.{digits}f}"
    return "0" if float(text) == 0 else text


def _pct(x: float | None) -> str:
    return "" if x is None else f" ({x:+.1f}%)"


def _fixed(x: float, digits: int) -> str:
    """``x`` with ``digits`` decimals, never ``-0.00``."""
    return f"{round(x, digits) + 0.0:.{digits}f}"


def _files_line(c: VariantComparison) -> list[str]:
    out = []
    for i, (label, s) in enumerate(zip(c.labels, c.schedules, strict=True)):
        cfg = s.config
        role = "base" if i == 0 else "variant"
        chain = " → ".join(f"`{n}`" for n in chain_names(cfg))
        out.append(f"- {role} **{label}**: {cfg.name} ({chain}; config sha256 "
                   f"`{cfg.digest()[:12]}`)")
    return out


def _cell(entry: FileAtSpeed | None, value: str, diff: str, is_base: bool) -> str:
    if entry is None:
        return "–"
    mark = "" if entry.status == "ok" else " ✗"
    return f"{value}{mark}" if is_base else f"{value}{mark} ({diff})"


def variants_markdown(c: VariantComparison) -> str:
    """compare.md: the parameters that differ and the per-speed tables, as Markdown."""
    labels = c.labels
    base = c.schedules[0].config
    lines = [f"### tiltgain compare: {labels[0]} against {', '.join(labels[1:])}", "",
             *_files_line(c), "",
             f"Sweep: {base.sweep.criterion} criterion, {base.vehicle.controller.steer_demand} "
             f"steer demand, {base.sweep.band[0]:g}-{base.sweep.band[1]:g} Hz (tiltgain "
             f"{__version__}).", ""]
    lines.append("#### Parameters that differ")
    lines.append("")
    if c.parameters:
        lines.append("| key | unit | " + " | ".join(labels) + " |")
        lines.append("|---|---|" + "---:|" * len(labels))
        for p in c.parameters:
            cells = [_value(p.base)]
            for value, pct in zip(p.values, p.changes_pct(), strict=True):
                cells.append("=" if value == p.base else f"{_value(value)}{_pct(pct)}")
            lines.append(f"| `{p.key}` | {p.unit} | " + " | ".join(cells) + " |")
    else:
        lines.append("None: the files resolve to the same values.")
    lines.append("")

    def table(title: str, unit: str, attr: str, digits: int,
              diff_of: Callable[[FileAtSpeed], str], worst: bool) -> None:
        lines.append(f"#### {title} [{unit}]")
        lines.append("")
        head = "| speed [km/h] | " + " | ".join(labels) + (" | worst |" if worst else " |")
        lines.append(head)
        lines.append("|---:|" + "---:|" * len(labels) + ("---|" if worst else ""))
        for s in c.speeds:
            cells = []
            for i, e in enumerate(s.files):
                value = "" if e is None else _fixed(getattr(e, attr), digits)
                cells.append(_cell(e, value, "" if e is None else diff_of(e), i == 0))
            tail = f" | {labels[s.worst]} |" if worst else " |"
            lines.append(f"| {s.speed_kmh:g} | " + " | ".join(cells) + tail)
        lines.append("")

    table("Steering gain Kδθ", "rad/rad", "K_dtheta", 4,
          lambda e: _signed(e.d_K_dtheta, 4), worst=True)
    table("Peak load transfer |ΔFz/ayd| at the scheduled gain", "N/(m/s²)", "dfz_peak", 1,
          lambda e: _signed(e.d_dfz_peak, 1) + _pct(e.d_dfz_peak_pct).replace(" (", ", ")
          .rstrip(")"), worst=True)
    table("Peak rise of |ay/ayd| at the scheduled gain", "dB", "ay_peak_rise_db", 2,
          lambda e: _signed(e.d_ay_peak_rise_db, 2), worst=False)
    counts = ", ".join(f"{k} {n}" for k, n in c.worst_counts().items() if n)
    lines.append("✗: the row does not meet the criterion (no gain up to k_max does; the value "
                 "is the gain the sweep.infeasible policy chose). In brackets: difference from "
                 "the base at that speed. Worst: a row that misses the criterion first, then the "
                 "largest peak |ΔFz/ayd|, then the "
                 f"largest ay rise. Speeds at which each file is the worst: {counts}.")
    return "\n".join(lines) + "\n"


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
              "config_sha256": s.config.digest()}
             for label, s in zip(c.labels, c.schedules, strict=True)]
    doc = {"tool": "tiltgain", "version": __version__, "base": c.labels[0], "files": files,
           "table": FILE_NAMES["csv"], "table_sha256": table_sha256(variants_csv(c)),
           "columns": VARIANT_COLUMNS}
    return json_text(doc)


def variants_json(c: VariantComparison) -> str:
    """compare.json: the files, the parameters that differ and every speed of every file."""
    files = [{"label": label, "vehicle": s.config.name, "chain": chain_names(s.config),
              "config_sha256": s.config.digest()}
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
