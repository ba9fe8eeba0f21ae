"""The report page of ``compare`` (:func:`compare_page`): a ``compare`` folder (compare.json and
its two plots) as one page: the files with the sweep settings of every one, the parameters that
differ, per speed the gain, the load transfer and the ay rise of every file against the base,
and per file the feasibility boundary V* and the stretches that fail between breakpoints.
compare.md is its Markdown. It computes nothing (every number is one compare.json holds).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ... import __version__
from ..report_head import report_title
from .design_report import _stretch_text, _text
from .page import Cell, Image, Page, Section, Table, code, literal

__all__ = ["compare_page"]


def _signed(x: float | None, digits: int) -> str:
    if x is None:
        return "–"
    text = f"{x:+.{digits}f}"
    return "0" if float(text) == 0 else text


def _fixed(x: float, digits: int) -> str:
    """``x`` with ``digits`` decimals, never ``-0.00``."""
    return f"{round(x, digits) + 0.0:.{digits}f}"


def _pct(x: float | None) -> str:
    return "" if x is None else f" ({x:+.1f}%)"


def _settings_text(s: Mapping[str, Any] | None) -> str:
    if not s:
        return "(not recorded)"
    band = s.get("band_hz", ())
    return (f"{s.get('criterion')} criterion, tol {_text(s.get('tol_db'))} dB, "
            f"{s.get('steer_demand')} steer demand, {s.get('actuator')} actuator, "
            f"{_text(band[0]) if band else '?'}-{_text(band[1]) if band else '?'} Hz, "
            f"k_max {_text(s.get('k_max'))}, infeasible {s.get('infeasible')}, speeds "
            f"{_text(s.get('speeds_kmh'))} km/h")


def compare_page(doc: Mapping[str, Any], images: Mapping[str, bytes] | None = None,
                 files: Sequence[str] = ("compare.json",)) -> Page:
    """The report of ``compare``, from compare.json (and its plots); compare.md is its
    Markdown."""
    images = images or {}
    labels = [f["label"] for f in doc["files"]]
    base = labels[0]
    file_rows = []
    settings = [f.get("sweep") for f in doc["files"]]
    for i, f in enumerate(doc["files"]):
        chain = " → ".join(code(n) for n in f.get("chain", ()))
        file_rows.append([Cell("base" if i == 0 else "variant"), Cell(literal(f["label"])),
                          Cell(literal(f.get("vehicle", ""))), Cell(chain),
                          Cell(code(f["config_sha256"][:12]), f["config_sha256"]),
                          Cell(_settings_text(f.get("sweep")) if i == 0
                               or f.get("sweep") != settings[0] else "as the base")])
    same = all(s == settings[0] for s in settings)
    paragraphs = [("Every file was swept with the same settings: "
                   + _settings_text(settings[0]) + "." if same else
                   "The files were swept with different settings (each row gives its own): "
                   "their gains differ by these too.")
                  + f" tiltgain {doc.get('version')}."]
    sections = [Section("files", "Files compared", paragraphs, tables=[Table(
        "files", (("role", "role"), ("label", "label"), ("vehicle", "vehicle"),
                  ("chain", "extends chain"), ("config_sha256", "config sha256"),
                  ("sweep", "sweep settings")), file_rows)])]

    params = doc.get("parameters", [])
    if params:
        rows = []
        for p in params:
            cells = [Cell(code(p["key"]), p["key"]), Cell(p.get("unit", "")),
                     _value_cell(p["base"], None, False)]
            for label in labels[1:]:
                v = p["variants"][label]
                cells.append(_value_cell(v["value"], v["change_pct"], v["value"] == p["base"]))
            rows.append(cells)
        table = Table("parameters", (("key", "key"), ("unit", "unit"),
                                     *((label, label) for label in labels)), rows,
                      frozenset(labels))
        sections.append(Section("parameters", "Parameters that differ", tables=[table]))
    else:
        sections.append(Section("parameters", "Parameters that differ",
                                ["None: the files resolve to the same values."]))

    def per_speed(id_: str, title: str, attr: str, digits: int,
                  diff: Callable[[Mapping[str, Any]], str], worst: str | None) -> Section:
        cols = [("speed_kmh", "speed [km/h]"), *((label, label) for label in labels)]
        if worst:
            cols.append(("worst", worst))
        rows = []
        for s in doc["speeds"]:
            cells = [Cell(_text(s["speed_kmh"]), s["speed_kmh"])]
            for i, label in enumerate(labels):
                e = s["files"].get(label)
                if e is None:
                    cells.append(Cell("–"))
                    continue
                mark = "" if e["status"] == "ok" else " ✗"
                value = _fixed(e[attr], digits)
                text = f"{value}{mark}" if i == 0 else f"{value}{mark} ({diff(e)})"
                cells.append(Cell(text, e[attr], "" if e["status"] == "ok" else "bad"))
            if worst:
                cells.append(Cell(literal(s["worst"])))
            rows.append(cells)
        numeric = frozenset(["speed_kmh", *labels])
        return Section(id_, title, tables=[Table(id_, cols, rows, numeric)])

    sections.append(per_speed("gain", "Steering gain Kδθ [rad/rad]", "K_dtheta", 4,
                              lambda e: _signed(e["d_K_dtheta"], 4), None))
    sections.append(per_speed(
        "load-transfer", "Peak load transfer |ΔFz/ayd| at the scheduled gain [N/(m/s²)]",
        "dfz_peak", 1, lambda e: _signed(e["d_dfz_peak"], 1)
        + _pct(e["d_dfz_peak_pct"]).replace(" (", ", ").rstrip(")"),
        "worst (load transfer)"))
    sections.append(per_speed("ay-rise", "Peak rise of |ay/ayd| at the scheduled gain [dB]",
                              "ay_peak_rise_db", 2,
                              lambda e: _signed(e["d_ay_peak_rise_db"], 2), None))
    counts = ", ".join(f"{literal(k)} {n}" for k, n in doc.get("worst_counts", {}).items() if n)
    sections.append(Section("legend", "How to read the tables", [
        "✗: the row does not meet the criterion (no gain up to k_max does; the value is the "
        "gain the sweep.infeasible policy chose). In brackets: difference from the base "
        f"({literal(base)}) at that speed. Worst (load transfer): a row that misses the criterion "
        "first, then the largest peak |ΔFz/ayd|, then the largest ay rise; speeds at which "
        f"each file is the worst: {counts}."]))
    boundary_rows = []
    for f in doc["files"]:
        fb = f.get("feasibility_boundary") or {}
        bb = f.get("between_breakpoints") or {}
        stretches = bb.get("failing_stretches")
        fails = ("not checked" if stretches is None else
                 "; ".join(_stretch_text(x) for x in stretches) or "none")
        v, k = fb.get("feasible_from_kmh"), fb.get("feasible_from_K_dtheta")
        boundary_rows.append([
            Cell(literal(f["label"])),
            Cell(_text(v), v) if isinstance(v, (int, float))
            else Cell(f"none ({fb.get('state', '–')})"),
            Cell(_text(k), k) if isinstance(k, (int, float)) else Cell("–"),
            Cell(fails)])
    sections.append(Section("boundaries", "Feasibility boundary and the check between "
                            "breakpoints", tables=[Table("boundaries", (
                                ("label", "file"), ("v_star", "V* [km/h]"),
                                ("k_star", "K* [rad/rad]"),
                                ("failing", "fails between breakpoints")), boundary_rows,
                                frozenset({"v_star", "k_star"}))]))
    plots = [Image(n, images[n], c) for n, c in
             (("compare_k_dtheta.png", "Kδθ against speed, one line per file"),
              ("compare_dfz.png", "Peak |ΔFz/ayd| against speed, one line per file"))
             if n in images]
    if plots:
        sections.append(Section("plots", "Plots", images=plots))
    title = report_title(f"compare: {literal(base)} against "
                         f"{', '.join(literal(label) for label in labels[1:])}")
    missing = sum(1 for s in doc["speeds"] for e in s["files"].values() if e["status"] != "ok")
    verdict = (f"{len(labels)} files at {len(doc['speeds'])} speeds; "
               + (f"{missing} rows miss the criterion (✗)" if missing
                  else "every row meets the criterion"))
    return Page(title, verdict, missing == 0, sections,
                f"Written by tiltgain {__version__} from {', '.join(files)}.")


def _value_cell(value: Any, pct: float | None, same: bool) -> Cell:
    if same:
        return Cell("=", value if isinstance(value, (int, float)) else None)
    text = _text(value) + _pct(pct)
    return Cell(text, value if isinstance(value, (int, float)) and not isinstance(value, bool)
                else None)
