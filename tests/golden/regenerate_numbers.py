"""Recompute tests/golden/numbers.json: the numbers the tests pin, from the bundled vehicle file.

Run from the repository root after a deliberate change of the model, the optimiser or
configs/clever.yaml, then review the diff (and any docs that quote the numbers)::

    python tests/golden/regenerate_numbers.py

Each entry records the command whose output holds the number, the value as that output writes
it (6 significant digits), the tolerance the tests allow, and the independent check that stands
beside it in the tests.
"""

from __future__ import annotations

import json
from pathlib import Path

from tiltgain import ModelError, Override, load_config, sweep, vehicle_blocks

ROOT = Path(__file__).resolve().parents[2]
CLEVER = ROOT / "configs" / "clever.yaml"
OUT = Path(__file__).with_name("numbers.json")


def written(x: float) -> float:
    return float(f"{x:.6g}")


def sigma_r_limit(kmh: float = 10.0) -> float:
    """The rear relaxation length [m] above which the lateral dynamics is unstable at ``kmh``."""
    lo, hi = 0.4, 5.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        cfg = load_config(CLEVER, [Override("lateral.sigma_r", repr(mid))])
        try:
            vehicle_blocks(cfg.vehicle, kmh / 3.6)
            lo = mid
        except ModelError:
            hi = mid
    return lo


def main() -> None:
    schedule = sweep(load_config(CLEVER))
    rows = {r.speed_kmh: r for r in schedule.rows}
    star = schedule.boundary
    assert star is not None
    least = {r.speed_kmh: r for r in sweep(load_config(
        CLEVER, [Override("sweep.infeasible", "least-rise")])).rows}
    sweep_cmd = "tiltgain sweep configs/clever.yaml"
    numbers = {
        "clever_k_dtheta_30kmh": {
            "value": written(rows[30].K_dtheta), "tolerance": 5e-7,
            "source": f"{sweep_cmd}: schedule.csv, K_dtheta [rad/rad] at 30 km/h",
            "independent check": "python-control closed loop: the criterion holds there and "
                                 "fails 1e-4 below (tests/test_schedule_outputs.py)"},
        "clever_v_star_kmh": {
            "value": written(star.speed_kmh), "tolerance": 3e-4,
            "source": f"{sweep_cmd}: the feasibility boundary V* [km/h] (Schedule.boundary), "
                      "the same on every grid",
            "independent check": "plain bisection on speed with python-control and the exact "
                                 "solver's definition (design/brute_force.py "
                                 "boundary_by_bisection; tests/test_boundary.py)"},
        "clever_k_star": {
            "value": written(star.gain), "tolerance": 1e-5,
            "source": f"{sweep_cmd}: K* [rad/rad], the least-rise gain at V*, held at 10 and "
                      "20 km/h",
            "independent check": "as clever_v_star_kmh"},
        "clever_excess_10kmh_db": {
            "value": written(rows[10].criterion_excess_db), "tolerance": 1e-4,
            "source": f"{sweep_cmd}: criterion_excess_db [dB] of the 10 km/h row, held at K*, "
                      "the check's worst speed",
            "independent check": "python-control closed loop at the held gain, criterion from "
                                 "its definition (tests/test_schedule_outputs.py)"},
        "clever_excess_20kmh_db": {
            "value": written(rows[20].criterion_excess_db), "tolerance": 1e-4,
            "source": f"{sweep_cmd}: criterion_excess_db [dB] of the held 20 km/h row",
            "independent check": "as clever_excess_10kmh_db"},
        "clever_least_rise_20kmh": {
            "value": written(least[20].K_dtheta), "tolerance": 1e-5,
            "source": f"{sweep_cmd} --infeasible least-rise: K_dtheta at 20 km/h (a flat "
                      "minimax: different arithmetic moves it by ~1e-7)",
            "independent check": "python-control: no gain 2e-3 either side has a smaller "
                                 "worst rise (tests/test_schedule_outputs.py)"},
        "clever_sigma_r_limit_10kmh_m": {
            "value": written(sigma_r_limit()), "tolerance": 1e-4,
            "source": "bisection of lateral.sigma_r [m] on vehicle_blocks at 10 km/h: above it "
                      "the lateral dynamics is unstable",
            "independent check": "eigenvalues of eqs 11-18 written out by hand "
                                 "(tests/test_sensitivity.py)"},
    }
    OUT.write_text(json.dumps(numbers, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
