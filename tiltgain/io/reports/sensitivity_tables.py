"""The files of ``tiltgain sensitivity``: sensitivity.csv and sensitivity.json.

Same conventions as every table: 6 significant digits, the CSV plain (one header line, numbers
in float form) with its provenance in the sidecar sensitivity.meta.json, provenance keys in the
JSON, no NaN or inf anywhere (a cell without a value is empty, or null).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ...design.sensitivity import Sensitivity
from ...units import ms_to_kmh
from ..formats.provenance import csv_sidecar, document, provenance_line
from ..formats.text import float_text, json_text, number
from .columns import param_symbol, param_unit, speed_label

__all__ = ["sensitivity_csv", "sensitivity_meta_json", "sensitivity_json",
           "sensitivity_outputs"]


def _unstable(sens: Sensitivity) -> np.ndarray:
    """Where a perturbed vehicle is unstable (no elasticity), shape (P, S)."""
    if sens.unstable is None:
        return np.zeros(sens.elasticity.shape, dtype=bool)
    return sens.unstable


def sensitivity_csv(sens: Sensitivity) -> str:
    """One row per parameter (sorted by influence), elasticity [%/%] at each speed.

    Columns: ``parameter, symbol, unit, value, assumed, influence, e_<speed>..., disagree``;
    ``disagree`` lists the speeds where the two step sizes disagree as text (``020kmh;030kmh``,
    as the column names), ``none`` where they agree at every speed, so that the column is
    text in every file (never all empty, which readers take for numbers).
    A cell is empty where a perturbed vehicle's linear model is unstable (no derivative).
    """
    lines = [",".join(_columns(sens))]
    unstable = _unstable(sens)
    for p, key in enumerate(sens.keys):
        bad = ";".join(speed_label(v) for v, ok, u in zip(sens.speeds, sens.agree[p],
                                                          unstable[p], strict=True)
                       if not ok and not u)
        lines.append(",".join([key, param_symbol(key), param_unit(key),
                               float_text(sens.values[p]), "yes" if sens.assumed[p] else "no",
                               float_text(sens.influence[p]),
                               *("" if u else float_text(x)
                                 for x, u in zip(sens.elasticity[p], unstable[p], strict=True)),
                               bad or "none"]))
    return "\n".join(lines) + "\n"


def _columns(sens: Sensitivity) -> list[str]:
    return ["parameter", "symbol", "unit", "value", "assumed", "influence",
            *(f"e_{speed_label(v)}" for v in sens.speeds), "disagree"]


def _left_out(left_out: Mapping[str, str]) -> dict[str, dict[str, str]]:
    """``left_out``: the parameters whose perturbed vehicle fails a cross-check of the
    vehicle file, with the check's name (the key only when there are any)."""
    return {"left_out": dict(sorted(left_out.items()))} if left_out else {}


def sensitivity_meta_json(sens: Sensitivity, left_out: Mapping[str, str] | None = None) -> str:
    """sensitivity.meta.json, the sidecar of sensitivity.csv: what made it and the units;
    ``left_out`` as :func:`sensitivity_outputs` takes it."""
    c = sens.config
    left_out = left_out or {}
    left = (f"; {len(left_out)} parameters left out (their perturbed vehicle fails a "
            "cross-check of the vehicle file)" if left_out else "")
    summary = provenance_line(c, f"elasticity of K_dtheta [%/%], central differences at "
                                 f"relative steps {number(sens.steps[0])} (reported) and "
                                 f"{number(sens.steps[1])} (check){left}",
                              f"criterion {c.sweep.criterion}")
    units = {k: ("%/%" if k.startswith("e_") else "") for k in _columns(sens)}
    units["value"] = "SI, the unit column"
    doc = csv_sidecar(c, "sensitivity.csv", sensitivity_csv(sens), units, summary=summary,
                      steps=list(sens.steps), **_left_out(left_out))
    return json_text(doc)


def sensitivity_outputs(sens: Sensitivity, left_out: Mapping[str, str] | None = None,
                        ) -> list[tuple[str, str]]:
    """``[(file name, text), ...]``: sensitivity.csv, its sidecar and sensitivity.json.

    ``left_out`` maps a parameter left out of the tables (its perturbed vehicle is not a
    vehicle) to the name of the cross-check it fails; both JSON files record it."""
    return [("sensitivity.csv", sensitivity_csv(sens)),
            ("sensitivity.meta.json", sensitivity_meta_json(sens, left_out)),
            ("sensitivity.json", sensitivity_json(sens, left_out))]


def _cells(values: np.ndarray, unstable: np.ndarray) -> list[float | None]:
    return [None if u else float(x) for x, u in zip(values, unstable, strict=True)]


def sensitivity_json(sens: Sensitivity, left_out: Mapping[str, str] | None = None) -> str:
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
           "status": list(sens.status), **_left_out(left_out or {}),
           "parameters": [{"key": k, "symbol": param_symbol(k), "unit": param_unit(k),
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
