"""The numbers a variant's header comments quote are what the tool computes (issue 19 item 6).

``configs/variants/slower-valve.yaml`` said τ 0.421 s and Kδθ(30) 0.274 while its Kq was 0.6
times Table 1's, not the base's, and the tool gave 0.811 s and 0.2098 (and ``compare`` showed
Kq at −68.8 %). Each quoted number is read out of the header here and computed again, at the
digits the header gives.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tiltgain.design.sweep import sweep
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.tilt_actuator import tilt_time_constant

VARIANTS = Path(__file__).resolve().parents[1] / "configs" / "variants"
BASE = VARIANTS.parent / "clever.yaml"


def _header(path: Path) -> str:
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("# "))
    return " ".join(lines)


def _digits(text: str) -> int:
    """Significant digits of a number as written (``0.274`` -> 3)."""
    mantissa = text.lower().split("e")[0]
    return len(mantissa.replace(".", "").replace("-", "").lstrip("0"))


def _same(quoted: str, value: float) -> None:
    assert float(f"{value:.{_digits(quoted)}g}") == float(quoted), (quoted, value)


@pytest.fixture(scope="module")
def slower():
    path = VARIANTS / "slower-valve.yaml"
    return _header(path), load_config(path), load_config(BASE)


def test_slower_valve_tau_is_the_tools(slower):
    header, variant, base = slower
    before, after = re.search(r"from (\d\.\d+) s to (\d\.\d+) s \(tilt_time_constant\)",
                              header).groups()
    _same(before, tilt_time_constant(base.vehicle.hydraulics))
    _same(after, tilt_time_constant(variant.vehicle.hydraulics))


def test_slower_valve_values_are_the_stated_fraction_of_the_base(slower):
    header, variant, base = slower
    factor = float(re.search(r"all (\d\.\d+) times", header).group(1))
    for key in ("K_q", "C_e", "K_c"):
        ratio = getattr(variant.vehicle.hydraulics, key) / getattr(base.vehicle.hydraulics, key)
        assert ratio == pytest.approx(factor, rel=2e-3), key
        before, after = (t.rstrip(".,") for t in re.search(
            rf"{key.replace('_', '')} ([-+\d.e]+) -> ([-+\d.e]+)", header).groups())
        _same(before, getattr(base.vehicle.hydraulics, key))
        _same(after, getattr(variant.vehicle.hydraulics, key))


def test_slower_valve_gain_at_30_kmh_and_20_kmh_feasible(slower):
    header, variant, base = slower
    before, after = re.search(r"(\d\.\d+) -> (\d\.\d+) at 30 km/h", header).groups()
    at30 = {}
    for name, cfg in (("base", base), ("variant", variant)):
        row = next(r for r in sweep(cfg, check_step_kmh=0).rows if r.speed_kmh == 30)
        at30[name] = row.K_dtheta
    _same(before, at30["base"])
    _same(after, at30["variant"])
    if "20 km/h becomes feasible" in header:
        rows = {r.speed_kmh: r.status for r in sweep(variant, check_step_kmh=0).rows}
        assert rows[20.0] == "ok"
        rows = {r.speed_kmh: r.status for r in sweep(base, check_step_kmh=0).rows}
        assert rows[20.0] != "ok"
