"""``tiltgain linearise`` as files and a terminal table: linearise.json, linearise.csv."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ...config import Config
from ...nonlinear.linearise import RESPONSES, LinearisedComparison, pair_error
from ...units import ms_to_kmh
from ..formats.provenance import csv_sidecar, document, provenance_line
from ..formats.text import float_text, json_text, number

__all__ = ["LINEARISE_COLUMNS", "SHOWN_HZ", "pole_rows", "linearise_table", "linearise_csv",
           "linearise_json", "linearise_outputs"]

LINEARISE_COLUMNS: dict[str, str] = {
    "speed_kmh": "km/h", "freq_hz": "Hz", "response": "", "model": "", "mag_db": "dB",
    "phase_deg": "deg"}
"""Columns of linearise.csv and their units (``mag_db`` of ΔFz/ayd is dB re 1 N/(m/s²))."""

SHOWN_HZ = (0.1, 0.5, 1.0, 2.0, 5.0)
"""Frequencies of the terminal table [Hz] (the nearest grid points)."""

_MODELS = ("linearised", "design", "at-rest")
"""The ``model`` column: the linearised non-linear model, the design model, the linear model
with the non-linear model's gains at rest."""


def pole_rows(c: LinearisedComparison) -> list[dict[str, float | None]]:
    """The linearisation's poles: value [1/s], natural frequency [Hz] and damping ratio
    (None for a pole at the origin), one pole of each complex pair."""
    out = []
    for p in c.linearisation.system.poles():
        if p.imag < 0:
            continue
        wn = abs(p)
        out.append({"real": float(p.real) + 0.0, "imag": float(p.imag) + 0.0,
                    "freq_hz": wn / (2 * math.pi),
                    "damping": None if wn < 1e-9 else float(-p.real / wn)})
    return out


def _pick(c: LinearisedComparison) -> list[int]:
    return [int(np.argmin(np.abs(np.log(c.freq_hz / f)))) for f in SHOWN_HZ
            if c.freq_hz[0] <= f <= c.freq_hz[-1]]


def _db(x: complex) -> float:
    return 20.0 * math.log10(abs(x)) if abs(x) > 0 else -math.inf


def _deg(x: complex) -> float:
    return math.degrees(math.atan2(x.imag, x.real))


def linearise_table(config: Config, runs: Sequence[LinearisedComparison]) -> str:
    """The terminal table: per speed the step check, the poles, and the three responses at
    :data:`SHOWN_HZ` for the linearisation and the design model, with their largest
    relative difference over the grid."""
    lines = [f"{config.name}: the non-linear model linearised at rest (central differences) "
             f"against the design model (hydraulics.actuator {runs[0].actuator})"]
    for c in runs:
        lin = c.linearisation
        g = c.gains
        lines.append(f"\n{ms_to_kmh(c.linearisation.speed):g} km/h: step {lin.step:g} "
                     f"(relative), change at twice the step {lin.step_check:.1e}; linear "
                     f"model at rest vs linearisation: {c.plant_error:.1e} (largest relative "
                     f"difference, 6 plant pairs); gains Kδθ {number(g.K_dtheta)}, Kδd "
                     f"{number(g.K_delta_d)}, Kθd {number(g.K_theta_d)}")
        poles = ", ".join(
            f"{p['real']:.3f}" if not p["imag"] else
            f"{p['real']:.3f}±{p['imag']:.3f}j ({p['freq_hz']:.2f} Hz, ζ {p['damping']:.2f})"
            for p in pole_rows(c))
        lines.append(f"  poles [1/s]: {poles}")
        err = pair_error(c.design, c.non_linear)
        lines.append(f"  {'response':<15} {'f [Hz]':>7}  {'linearised':>18}  "
                     f"{'design':>18}")
        for r, name in enumerate(RESPONSES):
            for i in _pick(c):
                a, b = complex(c.non_linear[i, r]), complex(c.design[i, r])
                lines.append(f"  {name:<15} {c.freq_hz[i]:>7.3g}  {_db(a):>7.2f} dB "
                             f"{_deg(a):>7.1f}°  {_db(b):>7.2f} dB {_deg(b):>7.1f}°")
            lines.append(f"  {'':<15} {'':>7}  largest difference over the grid "
                         f"{err[r]:.3f} of the largest |{name}|")
    return "\n".join(lines)


def linearise_csv(runs: Sequence[LinearisedComparison]) -> str:
    """Magnitude and phase of every response of every model on the grid, one row each."""
    lines = [",".join(LINEARISE_COLUMNS)]
    for c in runs:
        kmh = ms_to_kmh(c.linearisation.speed)
        for model, values in zip(_MODELS, (c.non_linear, c.design, c.at_rest), strict=True):
            for r, name in enumerate(RESPONSES):
                for i, f in enumerate(c.freq_hz):
                    x = complex(values[i, r])
                    lines.append(",".join([float_text(kmh, "speed_kmh"),
                                           float_text(f, "freq_hz"), name, model,
                                           float_text(_db(x), "mag_db"),
                                           float_text(_deg(x), "phase_deg")]))
    return "\n".join(lines) + "\n"


def linearise_json(config: Config, runs: Sequence[LinearisedComparison]) -> str:
    """Poles, state-space matrices, step check and the pairs' largest differences per speed."""
    speeds = []
    for c in runs:
        ss = c.linearisation.system
        speeds.append({
            "speed_kmh": ms_to_kmh(c.linearisation.speed),
            "step": c.linearisation.step, "step_check": c.linearisation.step_check,
            "poles": pole_rows(c),
            "gains": {"K_dtheta": c.gains.K_dtheta, "K_delta_d": c.gains.K_delta_d,
                      "K_theta_d": c.gains.K_theta_d},
            "plant_error_at_rest": c.plant_error,
            "design_error": dict(zip(RESPONSES, pair_error(c.design, c.non_linear).tolist(),
                                     strict=True)),
            "at_rest_error": dict(zip(RESPONSES, pair_error(c.at_rest, c.non_linear).tolist(),
                                      strict=True)),
            "state_space": {"A": ss.A.tolist(), "B": ss.B.tolist(), "C": ss.C.tolist(),
                            "D": ss.D.tolist()}})
    summary = provenance_line(config, f"hydraulics.actuator {runs[0].actuator}",
                              "linearised at rest by central differences")
    doc = {**document(config), "summary": summary,
           "actuator": runs[0].actuator,
           "states": ["v", "r", "alpha_f", "alpha_r", "theta", "theta_rate", "P1", "P2", "phi",
                      "phi_rate", "heave", "heave_rate"],
           "inputs": ["delta_f", "theta_d"], "outputs": ["a_y", "dF_z", "theta"],
           "responses": list(RESPONSES), "speeds": speeds}
    return json_text(doc)


def linearise_outputs(config: Config, runs: Sequence[LinearisedComparison],
                      ) -> list[tuple[str, str]]:
    """(file name, text) of linearise.json, linearise.csv and its sidecar."""
    csv_text = linearise_csv(runs)
    meta = csv_sidecar(config, "linearise.csv", csv_text, LINEARISE_COLUMNS,
                       summary=provenance_line(config, "linearise"))
    return [("linearise.json", linearise_json(config, runs)), ("linearise.csv", csv_text),
            ("linearise.meta.json", json_text(meta))]
