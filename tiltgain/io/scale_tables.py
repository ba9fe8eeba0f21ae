"""Table writers of the studies at scale: sensitivity, robust schedule, study results.

Same conventions as :mod:`.tables`: 6 significant digits, deterministic text, a provenance
comment line (CSV) or provenance keys (JSON), no NaN or inf anywhere.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..config import Config
from ..params import SECTIONS
from ..units import ms_to_kmh
from .provenance import document, provenance_line
from .tables import json_text, number

__all__ = ["speed_label", "param_unit", "sensitivity_csv", "sensitivity_json", "robust_csv",
           "robust_json", "study_csv", "study_json"]


def speed_label(speed: float) -> str:
    """Column suffix of a speed [m/s]: ``030kmh`` (``12p5kmh`` for 12.5 km/h)."""
    return f"{round(ms_to_kmh(speed), 9):g}".replace(".", "p").zfill(3) + "kmh"


def param_unit(key: str) -> str:
    """Unit of a dotted vehicle parameter as the file spells it (``""`` if plain)."""
    section, name = key.split(".")
    for f in dataclasses.fields(SECTIONS[section]):
        if f.name == name:
            return str(f.metadata.get("unit", ""))
    return ""


def _symbol(key: str) -> str:
    section, name = key.split(".")
    for f in dataclasses.fields(SECTIONS[section]):
        if f.name == name:
            return str(f.metadata.get("symbol", ""))
    return ""


# --------------------------------------------------------------------------------------------
# sensitivity


def _unstable(sens: Any) -> np.ndarray:
    """Where a perturbed vehicle is unstable (no elasticity), shape (P, S)."""
    unstable = getattr(sens, "unstable", None)
    return np.zeros(sens.elasticity.shape, dtype=bool) if unstable is None else unstable


def sensitivity_csv(sens: Any) -> str:
    """One row per parameter (sorted by influence), elasticity [%/%] at each speed.

    Columns: ``parameter, symbol, unit, value, assumed, influence, e_<speed>..., disagree``;
    ``disagree`` lists the speeds [km/h] where the two step sizes disagree (``;``-separated).
    A cell is empty where a perturbed vehicle's linear model is unstable (no derivative).
    """
    c = sens.config
    head = provenance_line(c, f"elasticity of K_dtheta [%/%], central differences at relative "
                              f"steps {number(sens.steps[0])} (reported) and "
                              f"{number(sens.steps[1])} (check)",
                           f"criterion {c.sweep.criterion}")
    cols = ["parameter", "symbol", "unit", "value", "assumed", "influence",
            *(f"e_{speed_label(v)}" for v in sens.speeds), "disagree"]
    lines = [f"# {head}", ",".join(cols)]
    unstable = _unstable(sens)
    for p, key in enumerate(sens.keys):
        bad = ";".join(f"{ms_to_kmh(v):g}" for v, ok, u in zip(sens.speeds, sens.agree[p],
                                                               unstable[p], strict=True)
                       if not ok and not u)
        lines.append(",".join([key, _symbol(key), param_unit(key), number(sens.values[p]),
                               "yes" if sens.assumed[p] else "no", number(sens.influence[p]),
                               *("" if u else number(x)
                                 for x, u in zip(sens.elasticity[p], unstable[p], strict=True)),
                               bad]))
    return "\n".join(lines) + "\n"


def _cells(values: Any, unstable: Any) -> list[float | None]:
    return [None if u else float(x) for x, u in zip(values, unstable, strict=True)]


def sensitivity_json(sens: Any) -> str:
    """Everything of :class:`~tiltgain.design.sensitivity.Sensitivity`, with both steps;
    ``null`` (and the speed in the parameter's ``unstable_kmh``) where a perturbed vehicle
    is unstable."""
    unstable = _unstable(sens)
    doc = {**document(sens.config),
           "quantity": "elasticity of K_dtheta: percent change of the gain per percent change "
                       "of the parameter",
           "steps": list(sens.steps),
           "speeds_kmh": [round(ms_to_kmh(v), 9) for v in sens.speeds],
           "K_dtheta": [float(x) for x in sens.gain],
           "status": list(sens.status),
           "parameters": [{"key": k, "symbol": _symbol(k), "unit": param_unit(k),
                           "value": float(sens.values[p]), "assumed": bool(sens.assumed[p]),
                           "influence": float(sens.influence[p]),
                           "elasticity": _cells(sens.elasticity[p], unstable[p]),
                           "elasticity_check": _cells(sens.elasticity_check[p], unstable[p]),
                           "agree": [bool(x) for x in sens.agree[p]],
                           **({"unstable_kmh": [round(ms_to_kmh(v), 9) for v, u in
                                                zip(sens.speeds, unstable[p], strict=True)
                                                if u]} if unstable[p].any() else {})}
                          for p, k in enumerate(sens.keys)]}
    return json_text(doc)


# --------------------------------------------------------------------------------------------
# robust schedule


def robust_csv(robust: Any) -> str:
    """Per speed: the common gain, its status and the vehicle that limits it, and what the
    table holds there (the ``sweep.infeasible`` policy's gain and status)."""
    c = robust.schedule.config
    head = provenance_line(c, f"robust schedule over {robust.n_vehicles} vehicles of study "
                              f"sha256 {robust.study_digest}",
                           f"criterion {c.sweep.criterion}, tol {number(c.sweep.tol)} dB")
    cols = ["speed_kmh", "K_dtheta", "status", "limiting_vehicle", "limiting_label",
            "criterion_excess_db", "nominal_K_dtheta", "table_K_dtheta", "table_status"]
    lines = [f"# {head}", ",".join(cols)]
    for r in robust.rows:
        lines.append(",".join([number(r.speed_kmh), number(r.gain), r.status,
                               str(r.limiting_vehicle), r.limiting_label,
                               number(r.excess_db), number(r.nominal_gain),
                               number(r.table_gain), r.table_status]))
    return "\n".join(lines) + "\n"


def robust_json(robust: Any) -> str:
    """The robust rows and the study's vehicles' labels."""
    doc = {**document(robust.schedule.config), "study_sha256": robust.study_digest,
           "vehicles": robust.n_vehicles,
           "demand_gains": "the nominal vehicle's, applied to every sampled vehicle",
           "rows": [{"speed_kmh": r.speed_kmh, "K_dtheta": r.gain, "status": r.status,
                     "limiting_vehicle": r.limiting_vehicle,
                     "limiting_label": r.limiting_label, "criterion_excess_db": r.excess_db,
                     "nominal_K_dtheta": r.nominal_gain, "table_K_dtheta": r.table_gain,
                     "table_status": r.table_status} for r in robust.rows]}
    return json_text(doc)


# --------------------------------------------------------------------------------------------
# study results


def _study_columns(result: Any) -> list[str]:
    speeds = [speed_label(v) for v in result.speeds]
    from ..design.study import METRICS

    return ["vehicle", "variant", "digest", *result.keys,
            *(f"K_dtheta_{s}" for s in speeds), *(f"status_{s}" for s in speeds),
            *(f"excess_db_{s}" for s in speeds), *(f"dfz_ratio_{s}" for s in speeds),
            "all_ok", *(f"{m}_{c}" for c in result.checks for m in METRICS)]


def _study_row(result: Any, i: int) -> list[str]:
    out = [str(i), result.variants[i], result.digests[i][:16]]
    out += [number(x) for x in result.values[i]]
    # an unstable row has no gain, excess or ratio: empty cells (its status says unstable)
    unstable = [s == "unstable" for s in result.status[i]]

    def cells(values: Any) -> list[str]:
        return ["" if u else number(x) for x, u in zip(values, unstable, strict=True)]

    out += cells(result.K_dtheta[i])
    out += list(result.status[i])
    out += cells(result.excess_db[i])
    out += cells(result.dfz_ratio[i])
    out.append("yes" if all(s == "ok" for s in result.status[i]) else "no")
    if result.checks and result.metrics is not None:
        out += [number(x) for x in result.metrics[i].reshape(-1)]
    return out


def study_csv(result: Any, config: Config) -> str:
    """One row per vehicle: its sampled parameters [SI], then per speed gain, status, excess
    over the criterion [dB] and peak load transfer over that of DTC [1] (empty where the
    status is ``unstable``: the linear model of that vehicle cannot be used at that speed)."""
    head = provenance_line(config, f"study {result.name!r} sha256 {result.digest}",
                           f"{len(result.digests)} vehicles, method {result.method}",
                           f"criterion {config.sweep.criterion}")
    lines = [f"# {head}", ",".join(_study_columns(result))]
    lines += [",".join(_study_row(result, i)) for i in range(len(result.digests))]
    return "\n".join(lines) + "\n"


def study_json(result: Any, config: Config) -> str:
    """The same table as ``study.csv``: the study's description, then ``columns`` and one
    list of values per vehicle in ``rows`` (one line each)."""
    import json

    cols = _study_columns(result)
    text_cols = {"variant", "digest", "all_ok"}

    def cell(k: str, v: str) -> Any:
        if v == "" and not k.startswith("status_"):
            return None  # an unstable row's gain, excess and ratio
        if k == "vehicle":
            return int(v)
        if k in text_cols or k.startswith("status_"):
            return v
        return float(v)

    doc = {**document(config), "study": result.name, "study_sha256": result.digest,
           "method": result.method, "vehicles": len(result.digests),
           "speeds_kmh": [round(ms_to_kmh(v), 9) for v in result.speeds],
           "parameter_units": {k: param_unit(k) for k in result.keys},
           "summary": study_summary(result), "columns": cols}
    head = json_text(doc).rstrip()
    assert head.endswith("}")
    rows = [json.dumps([cell(k, v) for k, v in zip(cols, _study_row(result, i), strict=True)],
                       ensure_ascii=False, allow_nan=False)
            for i in range(len(result.digests))]
    body = ",\n    ".join(rows)
    return head[:-1].rstrip() + ',\n  "rows": [\n    ' + body + "\n  ]\n}\n"


def study_summary(result: Any) -> dict[str, Any]:
    """Per speed: share of ok rows and the gain's min, 5 %, 50 %, 95 % percentiles, max.

    Vehicles whose row is ``unstable`` have no gain: they are left out of the percentiles and
    counted in ``unstable`` (present only when some are); the percentiles are ``null`` when
    every vehicle is unstable at that speed.
    """
    out = {}
    for j, v in enumerate(result.speeds):
        ok = np.array([s == "ok" for s in result.status[:, j]])
        stable = np.array([s != "unstable" for s in result.status[:, j]], dtype=bool)
        k = result.K_dtheta[:, j][stable] if stable.size else result.K_dtheta[:, j]
        q: list[float | None] = ([float(x) for x in np.percentile(k, [0, 5, 50, 95, 100])]
                                 if k.size else [None] * 5 if stable.size else [0.0] * 5)
        row: dict[str, Any] = {"ok_fraction": float(np.mean(ok)) if ok.size else 0.0,
                               "K_dtheta_min": q[0], "K_dtheta_p05": q[1],
                               "K_dtheta_median": q[2], "K_dtheta_p95": q[3],
                               "K_dtheta_max": q[4]}
        if int((~stable).sum()):
            row["unstable"] = int((~stable).sum())
        out[speed_label(v)] = row
    return out
