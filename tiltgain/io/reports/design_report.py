"""The design report: what a command wrote, as one page (:mod:`.page`) for a reviewer.

Each builder reads the documents a workflow wrote and returns a :class:`~.page.Page`; it
computes nothing (every number shown is one the documents hold, formatted):

* :func:`sweep_page`: a sweep's output folder (schedule.json, its sidecar schedule.meta.json,
  robust.json of a robust schedule, schedule.png and the Bode plots): the schedule with the
  status of every row, the check between breakpoints and its failing stretches, the
  feasibility boundary V*, the load transfer of DTC against SDTC, the Bode plots, the vehicle's
  parameters and the provenance (tool version, digests, settings);
* :func:`.compare_report.compare_page`: a ``compare`` folder (compare.json and its two
  plots): the files with the sweep settings of every one, the parameters that differ, and per
  speed the gain, the load transfer and the ay rise of every file against the base.
  compare.md is its Markdown;
* :func:`check_page`: the result of ``check`` (one :class:`~.check_report.FileCheck` per
  committed table): what changed, the command that updates, then per table the settings it
  was written again with and every difference. ``check --report`` writes its Markdown or HTML.

:func:`report_texts` renders a page as the two files: ``report.html`` (self-contained) and
``report.md`` (for ``$GITHUB_STEP_SUMMARY``).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from ... import __version__
from ...units import kmh_to_ms
from ..formats.text import number
from ..report_head import report_title
from .bode_table import bode_plot_name
from .page import Cell, Image, Page, Section, Table, code, literal, page_html, page_markdown

__all__ = ["REPORT_NAMES", "sweep_page", "study_page", "report_texts",
           "SCHEDULE_COLUMNS", "LOAD_TRANSFER_COLUMNS", "STRETCH_COLUMNS", "STUDY_COLUMNS"]

REPORT_NAMES = {"html": "report.html", "md": "report.md"}
"""The files of a report in an output folder."""

SCHEDULE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("speed_kmh", "speed [km/h]"), ("K_dtheta", "Kδθ [rad/rad]"),
    ("K_delta_d", "Kδd [rad/(m/s²)]"), ("K_theta_d", "Kθd [rad/(m/s²)]"),
    ("status", "status"), ("criterion_excess_db", "criterion excess [dB]"),
    ("ay_peak_rise_db", "ay rise [dB]"), ("ay_peak_freq_hz", "at [Hz]"),
    ("ay_steady_state", "steady-state ay/ayd"))
"""The schedule table of the sweep report: (schedule.json key, heading)."""

LOAD_TRANSFER_COLUMNS: tuple[tuple[str, str], ...] = (
    ("speed_kmh", "speed [km/h]"), ("status", "status"),
    ("dfz_peak_dtc", "DTC peak |ΔFz/ayd| [N/(m/s²)]"), ("dfz_peak_freq_dtc_hz", "at [Hz]"),
    ("dfz_peak", "SDTC peak |ΔFz/ayd| [N/(m/s²)]"), ("dfz_peak_freq_hz", "at [Hz]"),
    ("ay_peak_rise_dtc_db", "DTC ay rise [dB]"), ("ay_peak_rise_db", "SDTC ay rise [dB]"))
"""The load-transfer table (DTC against SDTC at the scheduled gain)."""

STRETCH_COLUMNS: tuple[tuple[str, str], ...] = (
    ("from_kmh", "from [km/h]"), ("to_kmh", "to [km/h]"),
    ("worst_speed_kmh", "worst at [km/h]"), ("worst_excess_db", "worst excess [dB]"),
    ("worst_steady_state", "worst ay/ayd"), ("cause", "cause"))
"""The failing stretches of the check between breakpoints (``worst_steady_state``: for the
steady-state cause, whose ``worst_excess_db`` is empty)."""


def _text(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return number(value)
    if isinstance(value, (list, tuple)):
        return ", ".join(_text(v) for v in value)
    if isinstance(value, dict):
        return ", ".join(f"{literal(str(k))}={_text(v)}" for k, v in value.items()) or "none"
    return literal(str(value))            # shown as it is, whatever backticks it holds


def _cell(value: Any) -> Cell:
    """A cell showing a JSON value; numbers carry it exactly."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Cell(_text(value), value)
    return Cell(_text(value))


def _numeric(rows: Iterable[Mapping[str, Any]], keys: Iterable[str]) -> frozenset[str]:
    rows = list(rows)
    return frozenset(k for k in keys
                     if any(isinstance(r.get(k), (int, float))
                            and not isinstance(r.get(k), bool) for r in rows))


_TEXT_KEYS = frozenset({"status", "cause", "limiting_label", "table_status"})
"""The columns of the report's record tables that hold text; every other one a number."""


def _check_types(id_: str, keys: Sequence[str], rows: Sequence[Mapping[str, Any]],
                 nullable: bool) -> None:
    """Refuse a record whose value is not of its column's type, as tiltgain writes it: text in
    the :data:`_TEXT_KEYS` columns, a number in the others (``null`` too where ``nullable``;
    a key that is absent, as in a document of an earlier version, is shown as ``–``).

    Raises
    ------
    TypeError
        Naming the table, the row and the key (the report turns it into exit 2 naming the
        document).
    """
    for i, row in enumerate(rows):
        if not isinstance(row, Mapping):
            raise TypeError(f"{id_}: row {i + 1} is {type(row).__name__}, not a record")
        for k in keys:
            if k not in row or (row[k] is None and nullable):
                continue
            v = row[k]
            ok = isinstance(v, str) if k in _TEXT_KEYS else \
                isinstance(v, (int, float)) and not isinstance(v, bool)
            if not ok:
                shown = json.dumps(v, ensure_ascii=True)
                shown = shown if len(shown) <= 40 else shown[:37] + "..."
                raise TypeError(f"the {id_} table, row {i + 1}: {k} is {shown}, not "
                                f"{'text' if k in _TEXT_KEYS else 'a number'}")


def _record_table(id_: str, columns: Sequence[tuple[str, str]],
                  rows: Sequence[Mapping[str, Any]], caption: str = "",
                  status_key: str | None = "status", *, typed: bool = True,
                  nullable: bool = True) -> Table:
    """A table of JSON records, one row each, one column per ``(key, heading)``; with
    ``typed``, each value checked against its column's type (:func:`_check_types`)."""
    keys = [k for k, _ in columns]
    if typed:
        _check_types(id_, keys, rows, nullable)
    css = [f"status-{r.get(status_key)}" if status_key and r.get(status_key) else ""
           for r in rows]
    return Table(id_, columns, [[_cell(r.get(k)) for k in keys] for r in rows],
                 _numeric(rows, keys), caption, css)


def _pairs_table(id_: str, pairs: Sequence[tuple[str, Any]], caption: str = "") -> Table:
    """A two-column table: what, value."""
    rows = [[Cell(what), value if isinstance(value, Cell) else _cell(value)]
            for what, value in pairs]
    return Table(id_, (("item", "item"), ("value", "value")), rows, frozenset(), caption)


def _span(lo: Any, hi: Any) -> str:
    """``10-20 km/h``, or ``21 km/h`` for a stretch of one speed."""
    return f"{_text(lo)} km/h" if lo == hi else f"{_text(lo)}-{_text(hi)} km/h"


def _code(value: Any) -> str:
    return code(str(value)) if value not in (None, "") else "–"


def _code_cell(value: Any) -> Cell:
    """A pair table's value shown as code (a digest, the settings)."""
    return Cell(_code(value))


# ---------------------------------------------------------------------------------------------
# sweep


def _stretch_text(x: Mapping[str, Any]) -> str:
    """A failing stretch of schedule.json/compare.json (``failing_stretches``) in words."""
    a, b = x.get("from_kmh"), x.get("to_kmh")
    where = f"{_text(a)} km/h" if a == b else f"{_text(a)}-{_text(b)} km/h"
    if x.get("worst_steady_state") is not None:
        return (f"{where}: {x.get('cause', '')}, worst ay/ayd {_text(x['worst_steady_state'])} "
                f"at {_text(x.get('worst_speed_kmh'))} km/h")
    if x.get("worst_excess_db") is None:
        return f"{where}: {x.get('cause', '')}"
    return (f"{where}: {x.get('cause', '')}, worst {_text(x['worst_excess_db'])} dB at "
            f"{_text(x.get('worst_speed_kmh'))} km/h")


def _boundary_section(doc: Mapping[str, Any]) -> Section:
    """V* and K* from schedule.json's ``feasibility_boundary`` (its one-line text, then its
    values, then every boundary found)."""
    fb = doc.get("feasibility_boundary")
    if not isinstance(fb, Mapping):
        return Section("boundary", "Feasibility boundary V*",
                       ["schedule.json records no feasibility boundary (a table of an earlier "
                        "version)."])
    scalars = [(k, v) for k, v in fb.items() if k != "text" and not isinstance(v, (Mapping, list))]
    tables = [_pairs_table("boundary", scalars, "`feasibility_boundary` in schedule.json")]
    records = [v for v in fb.get("boundaries", ()) if isinstance(v, Mapping)]
    if records:
        cols = list(dict.fromkeys(k for r in records for k in r))
        tables.append(_record_table("boundary-boundaries", [(c, c) for c in cols], records,
                                    "every boundary found", None, typed=False))
    return Section("boundary", "Feasibility boundary V*", [str(fb.get("text", ""))],
                   tables=tables)


def _between_sections(doc: Mapping[str, Any]) -> list[Section]:
    bb = doc.get("between_breakpoints")
    if not isinstance(bb, Mapping):
        return [Section("between", "Between breakpoints",
                        ["The schedule was not checked between breakpoints (--check-step 0)."])]
    verdict = ("passes between the rows that meet the criterion" if bb.get("passes")
               else "FAILS between rows that meet the criterion")
    paragraphs = [f"The schedule, interpolated as the controller does, checked every "
                  f"{_text(bb.get('step_kmh'))} km/h ({_text(bb.get('speeds_checked'))} "
                  f"speeds): it {verdict}; worst excess {_text(bb.get('worst_excess_db'))} dB "
                  f"at {_text(bb.get('worst_speed_kmh'))} km/h."]
    passing = bb.get("passing_kmh") or []
    items = [f"passes {_span(a, b)}" for a, b in passing]
    scalars = [(k, v) for k, v in bb.items() if not isinstance(v, (Mapping, list))]
    refined = bb.get("refined_rows_kmh") or []
    scalars.append(("refined_rows_kmh", refined if refined else "none"))
    tables = []
    stretches = bb.get("failing_stretches") or []
    if stretches:
        tables.append(_record_table("failing-stretches", STRETCH_COLUMNS, stretches,
                                    "Failing stretches", None))
    else:
        paragraphs.append("No stretch fails.")
    return [Section("between", "Between breakpoints", paragraphs, items, tables),
            Section("between-details", "Between breakpoints: every figure", tables=[
                _pairs_table("between-summary", scalars,
                             "`between_breakpoints` in schedule.json")], markdown=False)]


def _provenance_pairs(doc: Mapping[str, Any], meta: Mapping[str, Any] | None,
                      files: Sequence[str]) -> list[tuple[str, Any]]:
    pairs: list[tuple[str, Any]] = [
        ("tool", f"{doc.get('tool')} {doc.get('version')}"),
        ("vehicle", doc.get("vehicle")),
        ("extends chain", " → ".join(doc.get("chain", ()))),
        ("config sha256 (the vehicle file, before overrides)",
         _code_cell(doc.get("config_sha256"))),
        ("resolved sha256 (with the overrides)", _code_cell(doc.get("resolved_sha256"))),
        ("overrides", doc.get("overrides") or "none"),
        ("settings", _code_cell(doc.get("settings"))),
        ("steer demand", doc.get("steer_demand")),
        ("rows that miss the criterion (sweep.infeasible)", doc.get("infeasible_policy")),
        ("frequencies", doc.get("frequencies")),
    ]
    if meta:
        pairs += [("design", meta.get("summary")),
                  ("schedule.csv sha256", _code_cell(meta.get("table_sha256"))),
                  ("vehicle file bytes sha256", _code_cell(meta.get("vehicle_sha256")))]
    pngs = [f for f in files if f.endswith(".png")]
    pairs.append(("read from", ", ".join([f for f in files if not f.endswith(".png")]
                                         + ([f"{len(pngs)} PNGs"] if pngs else []))))
    pairs.append(("report written by", f"tiltgain {__version__}"))
    return pairs


def _parameter_rows(doc: Mapping[str, Any]) -> tuple[list[list[Cell]], list[str]]:
    assumed = doc.get("assumptions", {})
    rows, css = [], []
    for section, values in doc.get("parameters", {}).items():
        for name, entry in values.items():
            key = f"{section}.{name}"
            value = entry.get("value") if isinstance(entry, Mapping) else entry
            unit = entry.get("unit", "") if isinstance(entry, Mapping) else ""
            reason = assumed.get(key, "")
            rows.append([Cell(code(key), key), _cell(value), Cell(literal(unit)),
                         Cell("assumed: " + literal(reason) if reason else "")])
            css.append("assumed" if reason else "")
    return rows, css


def _bode_images(rows: Sequence[Mapping[str, Any]], images: Mapping[str, bytes]
                 ) -> list[Image]:
    out = []
    for r in rows:
        name = bode_plot_name(kmh_to_ms(r["speed_kmh"]))
        if name in images:
            out.append(Image(name, images[name], f"{_text(r['speed_kmh'])} km/h "
                                                 f"({r.get('status')}): {name}"))
    return out


def sweep_page(doc: Mapping[str, Any], meta: Mapping[str, Any] | None = None,
               images: Mapping[str, bytes] | None = None,
               robust: Mapping[str, Any] | None = None,
               files: Sequence[str] = ("schedule.json",)) -> Page:
    """The report of a sweep.

    Parameters
    ----------
    doc : mapping
        schedule.json, parsed.
    meta : mapping, optional
        schedule.meta.json, parsed (the schedule.csv sidecar).
    images : mapping, optional
        ``{file name: PNG bytes}``: schedule.png and the ``bode_*kmh.png`` of the folder.
    robust : mapping, optional
        robust.json of a robust schedule.
    files : sequence of str
        The files the report was made from (named in the provenance).
    """
    images = images or {}
    rows = doc.get("rows", [])
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    bb = doc.get("between_breakpoints")
    between_ok = not isinstance(bb, Mapping) or bool(bb.get("passes"))
    stretches = bb.get("failing_stretches", []) if isinstance(bb, Mapping) else []
    status_text = ", ".join(f"{n} {s}" for s, n in counts.items())
    where = ", ".join(_span(st["from_kmh"], st["to_kmh"]) for st in stretches)
    verdict = (f"{len(rows)} rows: {status_text}; between breakpoints: "
               + ("passes between the rows that meet the criterion" if between_ok
                  else "FAILS between rows that meet the criterion")
               + (f"; fails {where}" if stretches else "; no stretch fails"))
    schedule_images = [Image("schedule.png", images["schedule.png"],
                             "Kδθ against speed (schedule.png)")] \
        if "schedule.png" in images else []
    sections = [
        Section("schedule", "Schedule",
                [f"The steering gain Kδθ per speed, the {doc.get('steer_demand')} steer "
                 f"demand's gains Kδd and Kθd, and whether each row meets the criterion: "
                 f"`ok`, or decided by sweep.infeasible = {doc.get('infeasible_policy')} "
                 "(`held`, `least-rise`). Click a heading to sort."],
                tables=[_record_table("schedule", SCHEDULE_COLUMNS, rows, nullable=False)],
                images=schedule_images),
        _boundary_section(doc),
    ]
    sections += _between_sections(doc)
    dtc = doc.get("dtc", {})
    sections.append(Section(
        "load-transfer", "Load transfer: DTC against SDTC",
        [f"Peak lateral load transfer per unit demand |ΔFz/ayd| and the rise of |ay/ayd|: "
         f"{dtc.get('meaning', 'DTC')}; SDTC: {doc.get('steer_demand')} steer demand with the "
         "scheduled Kδθ."],
        tables=[_record_table("load-transfer", LOAD_TRANSFER_COLUMNS, rows,
                              nullable=False)]))
    if robust is not None:
        cols = (("speed_kmh", "speed [km/h]"), ("K_dtheta", "robust Kδθ [rad/rad]"),
                ("nominal_K_dtheta", "nominal Kδθ [rad/rad]"), ("status", "status"),
                ("criterion_excess_db", "excess [dB]"),
                ("limiting_vehicle", "limiting vehicle"), ("limiting_label", "its values"),
                ("table_K_dtheta", "table Kδθ [rad/rad]"), ("table_status", "table status"))
        sections.append(Section(
            "robust", "Robust schedule",
            [f"One gain per speed for {_text(robust.get('vehicles'))} vehicles (study sha256 "
             f"{_code(robust.get('study_sha256'))}), with the vehicle that limits it."],
            tables=[_record_table("robust", cols, robust.get("rows", []))]))
    bode = _bode_images(rows, images)
    sections.append(Section(
        "bode", "Bode plots",
        [f"|ay/ayd| and |ΔFz/ayd| of DTC and of the scheduled gain at {len(bode)} speeds."
         if bode else "No Bode plots in the folder (sweep --no-plots)."],
        images=bode))
    notes = list(doc.get("notes", ())) + list(doc.get("reports", ()))
    if notes:
        sections.append(Section("notes", "Notes of the sweep",
                                items=[literal(str(n)) for n in notes], markdown=False))
    param_rows, param_css = _parameter_rows(doc)
    if param_rows:
        sections.append(Section(
            "parameters", "Vehicle parameters",
            ["The resolved values the schedule was designed with (SI units as the file "
             "spells them); values not in the paper's Table 1 are marked assumed, with the "
             "reason."],
            tables=[Table("parameters", (("key", "key"), ("value", "value"),
                                         ("unit", "unit"), ("assumed", "assumed")),
                          param_rows, frozenset({"value"}), "", param_css)],
            markdown=False))
    sections.append(Section("provenance", "Provenance",
                            tables=[_pairs_table("provenance",
                                                 _provenance_pairs(doc, meta, files))]))
    title = report_title(f"sweep: {_text(doc.get('vehicle'))}")
    return Page(title, verdict, bool(doc.get("all_ok")) and between_ok, sections,
                f"Written by tiltgain {__version__}; every figure is read from the folder's "
                "files (Provenance), none computed by the report.")


# ---------------------------------------------------------------------------------------------
# study


STUDY_COLUMNS: tuple[tuple[str, str], ...] = (
    ("speed_kmh", "speed [km/h]"), ("ok_fraction", "share ok"),
    ("K_dtheta_min", "Kδθ min"), ("K_dtheta_p05", "5 %"), ("K_dtheta_median", "median"),
    ("K_dtheta_p95", "95 %"), ("K_dtheta_max", "max"))
"""The per-speed summary of a study (study.json ``summary``; Kδθ in rad/rad)."""


def study_page(doc: Mapping[str, Any], images: Mapping[str, bytes] | None = None,
               files: Sequence[str] = ("study.json",)) -> Page:
    """The report of ``study``, from study.json's ``statistics`` (and study.png, checks.png)."""
    images = images or {}
    speeds = doc.get("speeds_kmh", [])
    summary = doc.get("statistics", {}).get("speeds", {})
    records = []
    for key, speed in zip(summary, speeds, strict=False):
        records.append({"speed_kmh": speed, **summary[key]})
    table = _record_table("study", STUDY_COLUMNS, records, "Kδθ [rad/rad] over the stable "
                          "vehicles; share ok: the vehicles whose row meets the criterion",
                          None)
    units = doc.get("parameter_units", {})
    params = Table("sampled", (("key", "parameter"), ("unit", "unit")),
                   [[Cell(code(k), k), Cell(literal(u))] for k, u in units.items()])
    plots = [Image(n, images[n], c) for n, c in
             (("study.png", "Kδθ against speed: the spread over the vehicles"),
              ("checks.png", "The non-linear checks"))
             if n in images]
    prov = [("tool", f"{doc.get('tool')} {doc.get('version')}"),
            ("study", doc.get("study")), ("study sha256", _code_cell(doc.get("study_sha256"))),
            ("method", doc.get("method")), ("vehicles sampled", doc.get("vehicles")),
            ("base vehicle", doc.get("vehicle")),
            ("extends chain", " → ".join(doc.get("chain", ()))),
            ("config sha256", _code_cell(doc.get("config_sha256"))),
            ("overrides", doc.get("overrides") or "none"), ("read from", ", ".join(files))]
    lowest = min((r["ok_fraction"] for r in records), default=1.0)
    sections = [
        Section("summary", "Per speed", tables=[table]),
        Section("sampled", "Parameters sampled", tables=[params]),
        *([Section("plots", "Plots", images=plots)] if plots else []),
        Section("provenance", "Provenance", tables=[_pairs_table("provenance", prov)])]
    verdict = (f"{_text(doc.get('vehicles'))} vehicles ({doc.get('method')}) at "
               f"{len(records)} speeds; the share of vehicles whose row meets the criterion "
               f"is {_text(lowest)} at the worst speed")
    return Page(report_title(f"study: {_text(doc.get('study'))}"), verdict, lowest == 1.0, sections,
                f"Written by tiltgain {__version__} from {', '.join(files)}.")


def report_texts(page: Page) -> list[tuple[str, str]]:
    """``[(report.html, text), (report.md, text)]`` of a page."""
    return [(REPORT_NAMES["html"], page_html(page)), (REPORT_NAMES["md"], page_markdown(page))]
