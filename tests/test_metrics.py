"""Metrics of a run, checked on synthetic trajectories whose answers are known in closed form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tiltgain.linear.controller import ControllerGains
from tiltgain.nonlinear.manoeuvre import Manoeuvre, PiecewiseSignal, SineSignal, StepSignal
from tiltgain.nonlinear.metrics import (
    Metrics,
    manoeuvre_metrics,
    sample_weights,
    settling_time,
    window_mean,
)
from tiltgain.nonlinear.trajectory import Trajectory

DT = 1e-3
T = np.linspace(0.0, 4.0, 4001)              # 1 ms samples over a 4 s run


def trajectory(t: np.ndarray, **series: np.ndarray) -> Trajectory:
    """A trajectory on ``t``: zeros, rear loads of 1200 N, replaced by ``series``."""
    n = len(t)
    arrays = {name: np.zeros(n) for name in Trajectory.series_names()}
    for name in ("F_z_front", "F_z_left", "F_z_right", "F_z_left_free", "F_z_right_free"):
        arrays[name] = np.full(n, 1200.0)
    arrays["t"] = np.asarray(t, dtype=float)
    arrays.update(series)
    return Trajectory(label="synthetic", gains=ControllerGains(0.05, 0.1, 0.4),
                      speed=30 / 3.6, supply_pressure=160e5, rolled_over_at=None, **arrays)


def manoeuvre(signal, duration: float = 4.0) -> Manoeuvre:
    return Manoeuvre(name="test", description="", input="a_yd", duration=duration,
                     signal=signal, source="test")


STEP = manoeuvre(StepSignal(4.0, 0.5, 0.0))


def first_order(t, amplitude=4.0, start=0.5, tc=0.05):
    tau = np.clip(t - start, 0.0, None)
    return amplitude * (1 - np.exp(-tau / tc))


def bump(t, height, centre, width):
    """Raised-cosine pulse of the given height, zero outside centre ± width/2."""
    x = 2 * np.pi * (t - centre) / width
    return np.where(np.abs(t - centre) <= width / 2, height * (1 + np.cos(x)) / 2, 0.0)


# --------------------------------------------------------------------------------------------
# Lateral acceleration: peak, final value, overshoot, settling.


def test_first_order_step_response_settles_in_t_ln20_without_overshoot():
    tc = 0.2
    a_y = first_order(T, tc=tc)
    m = manoeuvre_metrics(trajectory(T, a_y=a_y), STEP)
    # e^(-3.5/0.2) = 2.5e-8: the end of the run is at the final value
    assert m.final_ay == pytest.approx(4.0, rel=0, abs=1e-6)
    assert m.peak_ay == pytest.approx(4.0, rel=0, abs=1e-6)
    # a_y still creeps up by ~3e-7 m/s^2 over the final window, hence the 1e-4 % tolerance
    assert m.ay_overshoot_pct == pytest.approx(0.0, rel=0, abs=1e-4)
    # within 5% when e^(-tau/tc) = 0.05; linear interpolation on 1 ms samples is accurate to
    # much better than the sample spacing
    assert m.settling_time_s == pytest.approx(tc * math.log(20), rel=0, abs=1e-5)


def test_overshoot_and_settling_of_a_step_response_with_a_known_bump():
    # first-order rise (tc 50 ms, settled to 1e-9 by the bump) plus a 1 m/s^2 raised-cosine
    # bump centred 1.0 s after the step, 0.6 s wide: overshoot 25%, and a_y last leaves the
    # 5% band where the bump falls through 0.2 m/s^2
    a_y = first_order(T) + bump(T, 1.0, 1.5, 0.6)
    m = manoeuvre_metrics(trajectory(T, a_y=a_y), STEP)
    assert m.final_ay == pytest.approx(4.0, rel=0, abs=1e-9)
    assert m.peak_ay == pytest.approx(5.0, rel=0, abs=1e-6)
    assert m.ay_overshoot_pct == pytest.approx(25.0, rel=0, abs=1e-4)
    exit_after_step = 1.0 + math.acos(2 * 0.2 - 1) * 0.6 / (2 * math.pi)    # 1.2114 s
    assert m.settling_time_s == pytest.approx(exit_after_step, rel=0, abs=1e-5)


def test_settling_is_counted_from_the_end_of_the_ramp():
    ramp = manoeuvre(StepSignal(4.0, 0.5, 0.3))
    a_y = first_order(T, start=0.8, tc=0.1)            # starts when the ramp has ended
    m = manoeuvre_metrics(trajectory(T, a_y=a_y), ramp)
    assert m.settling_time_s == pytest.approx(0.1 * math.log(20), rel=0, abs=1e-5)


def test_overshoot_of_a_left_turn_is_measured_downwards():
    left = STEP.scaled(-1)
    a_y = -(first_order(T) + bump(T, 0.6, 1.5, 0.6))       # -4 with a dip to -4.6
    a_y = a_y + bump(T, 0.5, 0.3, 0.2)                      # a positive blip before the step
    m = manoeuvre_metrics(trajectory(T, a_y=a_y), left)
    assert m.final_ay == pytest.approx(-4.0, rel=0, abs=1e-9)
    assert m.peak_ay == pytest.approx(4.6, rel=0, abs=1e-6)
    # the positive blip is a_y*sign(final) = -0.5, so it does not count as overshoot
    assert m.ay_overshoot_pct == pytest.approx(15.0, rel=0, abs=1e-4)


def test_a_large_excursion_of_the_wrong_sign_is_not_overshoot():
    # a -5 m/s^2 dip (like counter-steer, figure 27) before a right-turn step that overshoots
    # by 0.4 m/s^2: overshoot 10%, though the peak |a_y| is 5 m/s^2
    a_y = first_order(T) + bump(T, 0.4, 1.5, 0.6) - bump(T, 5.0, 0.3, 0.2)
    m = manoeuvre_metrics(trajectory(T, a_y=a_y), STEP)
    assert m.peak_ay == pytest.approx(5.0, rel=0, abs=1e-9)
    assert m.ay_overshoot_pct == pytest.approx(10.0, rel=0, abs=1e-4)


def test_final_ay_is_the_time_average_over_the_last_quarter_second():
    # a_y = t over the run: mean over [3.75, 4] is 3.875, also on an uneven grid
    m = manoeuvre_metrics(trajectory(T, a_y=T.copy()), STEP)
    assert m.final_ay == pytest.approx(3.875, rel=0, abs=1e-12)
    uneven = np.concatenate((np.linspace(0, 3.7, 50), [3.8, 3.81, 3.9, 3.97, 4.0]))
    m = manoeuvre_metrics(trajectory(uneven, a_y=uneven.copy()), STEP)
    assert m.final_ay == pytest.approx(3.875, rel=0, abs=1e-12)


def test_settling_is_none_if_outside_the_band_at_the_end_and_zero_if_never_out():
    assert settling_time(T, np.full(T.size, 4.0), 4.0, 0.5) == pytest.approx(0.0, abs=0)
    y = np.full(T.size, 4.0)
    y[-1] = 4.5
    assert settling_time(T, y, 4.0, 0.5) is None
    assert settling_time(T, y, 4.0, 4.5) is None             # no sample after t_from
    # outside only before t_from: still 0
    y = np.where(T < 0.5, 0.0, 4.0)
    assert settling_time(T, y, 4.0, 0.5) == pytest.approx(0.0, abs=0)


def test_metrics_of_ay_do_not_apply_without_a_non_zero_final_demand():
    a_y = 3 * np.sin(2 * np.pi * T)
    for signal in (SineSignal(3.0, 1.0, 0.0),
                   PiecewiseSignal(((0.0, 0.0), (1.0, 3.0), (2.0, 0.0))),     # ends on 0
                   StepSignal(4.0, 3.5, 1.0)):                                # still ramping
        m = manoeuvre_metrics(trajectory(T, a_y=a_y), manoeuvre(signal))
        assert m.final_ay is None and m.ay_overshoot_pct is None
        assert m.settling_time_s is None
        assert m.peak_ay == pytest.approx(3.0, rel=0, abs=1e-6)


# --------------------------------------------------------------------------------------------
# Wheel loads, load transfer, lift.


def test_wheel_lift_for_a_known_time_and_the_inner_wheel():
    # the right wheel's free load dips linearly from 1200 N to -1200 N at 2 s and back: below
    # zero for |t - 2| < 0.5, i.e. 1.0 s; the left wheel takes the load
    tri = np.clip(1 - np.abs(T - 2.0), 0.0, None)
    right_free = 1200 - 2400 * tri
    left = 1200 + 2400 * tri
    right = np.maximum(right_free, 0.0)
    dfz = (left - right) / 2
    m = manoeuvre_metrics(trajectory(T, F_z_left=left, F_z_left_free=left, F_z_right=right,
                                     F_z_right_free=right_free, dF_z=dfz), STEP)
    assert m.wheel_lifted is True
    # the free load is exactly 0 (not lifted) at the samples 1.5 s and 2.5 s, so the lifted
    # samples are 1.501..2.499 s: by the trapezoid (midpoint) rule 999 samples of 1 ms, i.e.
    # half a spacing short at each edge
    assert m.lift_time_s == pytest.approx(1.0 - DT, rel=0, abs=1e-9)
    assert m.min_inner_wheel_load == pytest.approx(0.0, rel=0, abs=0)
    assert m.inner_wheel == "right"
    assert m.peak_dfz == pytest.approx(1800.0, rel=0, abs=1e-9)     # (3600 - 0)/2 at 2 s


def test_lift_time_counts_either_wheel_once():
    left_free = np.where((T > 1.0) & (T < 1.5), -100.0, 1200.0)
    right_free = np.where((T > 1.2) & (T < 2.0), -100.0, 1200.0)
    m = manoeuvre_metrics(trajectory(T, F_z_left_free=left_free,
                                     F_z_right_free=right_free), STEP)
    # lifted at the samples strictly inside (1.0, 2.0) s: 999 samples of 1 ms
    assert m.lift_time_s == pytest.approx(1.0 - DT, rel=0, abs=1e-9)


def test_no_lift_and_left_inner_wheel():
    left = 1200 - 500 * np.sin(np.pi * T / 4)                         # down to 700 N at 2 s
    right = 1200 + 500 * np.sin(np.pi * T / 4)
    m = manoeuvre_metrics(trajectory(T, F_z_left=left, F_z_left_free=left, F_z_right=right,
                                     F_z_right_free=right, dF_z=(left - right) / 2), STEP)
    assert m.wheel_lifted is False
    assert m.lift_time_s == pytest.approx(0.0, abs=0)
    assert m.min_inner_wheel_load == pytest.approx(700.0, rel=0, abs=1e-9)
    assert m.inner_wheel == "left"
    assert m.peak_dfz == pytest.approx(500.0, rel=0, abs=1e-9)


# --------------------------------------------------------------------------------------------
# Counter-steer and actuator energy.


def test_counter_steer_for_exactly_0_2_s():
    delta_d = np.where(T >= 0.5, 0.05, 0.0)
    delta_f = delta_d.copy()
    delta_f[(T > 1.0) & (T < 1.2)] = -0.01                       # against the demand
    # a sign change while the demand is tiny (below 1% of its peak) does not count
    delta_d[(T > 2.5) & (T < 2.8)] = 1e-4
    delta_f[(T > 2.5) & (T < 2.8)] = -0.01
    m = manoeuvre_metrics(trajectory(T, delta_d=delta_d, delta_f=delta_f), STEP)
    # the samples strictly inside (1.0, 1.2) s: 199 of 1 ms (half a spacing short per edge);
    # counting the tiny-demand interval too would add 0.3 s
    assert m.counter_steer_s == pytest.approx(0.2 - DT, rel=0, abs=1e-9)


def test_counter_steer_on_uneven_samples_is_timed_to_half_a_spacing_per_edge():
    rng = np.random.default_rng(1)
    t = np.sort(np.concatenate(([0.0, 4.0], rng.uniform(0, 4, 3000))))
    delta_d = np.full(t.size, -0.05)                             # a left turn
    delta_f = np.where((t > 1.0) & (t < 1.2), 0.02, -0.05)
    m = manoeuvre_metrics(trajectory(t, delta_d=delta_d, delta_f=delta_f), STEP)
    spacing = np.diff(t)
    edges = (spacing[np.searchsorted(t, 1.0) - 1] + spacing[np.searchsorted(t, 1.2) - 1]) / 2
    assert m.counter_steer_s == pytest.approx(0.2, rel=0, abs=edges)


def test_no_counter_steer_without_steer_demand():
    m = manoeuvre_metrics(trajectory(T, delta_f=np.full(T.size, 0.01)), STEP)
    assert m.counter_steer_s == pytest.approx(0.0, abs=0)


def test_actuator_energy_counts_only_power_into_the_cabin():
    # 500 W for 2 s in, then 800 W for 1 s back out (dissipated in the valve, not recovered)
    power = np.where((T >= 0.5) & (T <= 2.5), 500.0, 0.0)
    power = np.where((T >= 3.0) & (T <= 4.0), -800.0, power)
    m = manoeuvre_metrics(trajectory(T, power=power), STEP)
    # the trapezoid adds half a sample of 500 W at each edge: 0.5 J
    assert m.actuator_energy_kj == pytest.approx(1.0, rel=0, abs=1e-3)


def test_supply_energy_counts_the_flow_drawn_at_supply_pressure():
    # 2e-5 m³/s drawn for 1 s at 160 bar: 320 J; flow back towards the supply does not count
    flow = np.where((T >= 1.0) & (T <= 2.0), 2e-5, 0.0)
    flow = np.where((T >= 3.0) & (T <= 3.5), -1e-5, flow)
    m = manoeuvre_metrics(trajectory(T, Q_s=flow), STEP)
    assert m.supply_energy_kj == pytest.approx(0.32, rel=0, abs=1e-3)


def test_actuator_energy_is_exact_for_linear_power_on_uneven_samples():
    t = np.array([0.0, 0.1, 0.15, 0.7, 1.3, 1.31, 2.0])
    m = manoeuvre_metrics(trajectory(t, power=1000.0 * t), STEP)
    assert m.actuator_energy_kj == pytest.approx(2.0, rel=1e-12, abs=0)   # ∫0..2 1000 t dt


# --------------------------------------------------------------------------------------------
# Plumbing.


def test_to_dict_is_json_ready_with_none_where_a_metric_does_not_apply():
    m = manoeuvre_metrics(trajectory(T, a_y=np.sin(T)), manoeuvre(SineSignal(1.0, 1.0, 0.0)))
    d = m.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert list(d) == list(Metrics.units())
    assert d["label"] == "synthetic" and d["k_dtheta"] == pytest.approx(0.4, abs=0)
    assert d["final_ay"] is None and d["settling_time_s"] is None
    assert d["wheel_lifted"] is False and type(d["peak_ay"]) is float
    assert Metrics.units()["actuator_energy_kj"] == "kJ"
    assert Metrics.units()["peak_ay"] == "m/s^2"


def test_sample_weights_and_window_mean():
    t = np.array([0.0, 1.0, 3.0, 4.0])
    np.testing.assert_allclose(sample_weights(t), [0.5, 1.5, 1.5, 0.5], rtol=0, atol=1e-15)
    # y = t^2 on [3.5, 4] by the trapezoid through the interpolated start value 12.5
    y = t**2
    assert window_mean(t, y, 0.5) == pytest.approx((12.5 + 16) / 2, rel=1e-15)
    # the whole run: trapezoids (0 + 1)/2*1 + (1 + 9)/2*2 + (9 + 16)/2*1 = 23, over 4 s
    assert window_mean(t, y, 10.0) == pytest.approx(23 / 4, rel=1e-15)


@pytest.mark.parametrize("change, words", [
    ({"t": np.array([0.0])}, "at least two samples"),
    ({"a_y": np.zeros(3)}, "a_y has shape"),
    ({"power": np.full(T.size, np.nan)}, "power is not finite"),
    ({"t": T[::-1].copy()}, "strictly increasing"),
])
def test_unusable_trajectory_is_refused(change, words):
    t = change.pop("t", T)
    with pytest.raises(ValueError, match=words):
        manoeuvre_metrics(trajectory(t, **change), STEP)


def test_every_metric_is_documented():
    from pathlib import Path

    doc = (Path(__file__).parents[1] / "docs" / "manoeuvres.md").read_text(encoding="utf-8")
    for name in Metrics.units():
        assert f"`{name}`" in doc, name
