"""Robust schedules on the ``coupled`` tilt servo (the bundled file's): every vehicle runs the
table's demand gains, whose Kδd is affine in Kδθ (the nominal vehicle's compensated law), so
each vehicle's closed loop is linear-fractional in Kδθ and its steady state moves with it.

The independent reference is python-control (``tiltgain.design.brute_force.closed_loop_ay``):
each vehicle's own system, built at every scanned gain with the nominal vehicle's
``controller_gains`` at that gain, and the criterion straight from its definition."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.brute_force import closed_loop_ay
from tiltgain.design.robust import robust_schedule
from tiltgain.design.sampling import StudySpec
from tiltgain.design.schedule import frequency_grid
from tiltgain.errors import ConfigError
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.controller import controller_gains

VARIANTS = [(0.10, 0.35), (0.20, 0.50), (0.25, 0.45), (0.14, 0.30)]   # sigma_f [m], K_xv


@pytest.fixture(scope="module")
def nominal(clever_path):
    cfg = load_config(clever_path, [Override("sweep.points_per_decade", "30")])
    assert cfg.vehicle.hydraulics.actuator == "coupled"
    return cfg


@pytest.fixture(scope="module")
def vehicles(clever_path):
    return tuple((f"sf{sf}-kxv{kx}", load_config(clever_path, [
        Override("sweep.points_per_decade", "30"), Override("lateral.sigma_f", f"{sf} m"),
        Override("hydraulics.K_xv", f"{kx} 1/rad")])) for sf, kx in VARIANTS)


def _spec(nominal, vehicles):
    return StudySpec(name="t", base=nominal, parameters={}, variants=vehicles, method="grid")


def _worst_excess_db(nominal, vehicles, speed, gain, criterion):
    """The worst criterion ratio [dB] over the nominal vehicle and the variants at ``gain``,
    each run with the nominal vehicle's gains at ``gain`` (what the table holds)."""
    s = nominal.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    gains = controller_gains(nominal.vehicle, speed, gain)
    worst = -np.inf
    for cfg in [nominal] + [c for _, c in vehicles]:
        h, steady = closed_loop_ay(cfg, speed, gain, freq, gains=gains)
        mag = np.abs(h)
        if criterion == "no-rise":
            ratio = mag.max() / abs(steady)
        elif criterion == "below-demand":
            ratio = mag.max()
        else:
            ratio = max(mag[j] / mag[:j].min() for j in range(1, mag.size))
        worst = max(worst, 20 * np.log10(ratio))
    return worst


@pytest.mark.parametrize("criterion", ["no-rise", "below-demand", "monotone"])
@pytest.mark.slow
def test_coupled_common_gain_against_a_python_control_scan(nominal, vehicles, criterion):
    cfg = dataclasses.replace(nominal, sweep=dataclasses.replace(nominal.sweep,
                                                                 criterion=criterion))
    rb = robust_schedule(cfg, _spec(cfg, vehicles))
    checked = 0
    for row in rb.rows:
        if row.speed_kmh not in (30.0, 60.0, 110.0):
            continue
        speed = row.speed_kmh / 3.6
        at = _worst_excess_db(cfg, vehicles, speed, row.gain, criterion)
        assert row.excess_db == pytest.approx(at, abs=1e-5)
        if row.status == "ok":
            assert at <= 1e-7
            if row.gain > 1e-4:   # the smallest common gain: just below it some vehicle fails
                assert _worst_excess_db(cfg, vehicles, speed, row.gain - 1e-4, criterion) > 0
        else:   # no common gain: the least worst excess, against a scan of the gain
            scan = min(_worst_excess_db(cfg, vehicles, speed, k, criterion)
                       for k in np.linspace(0.0, cfg.sweep.k_max, 41))
            assert at <= scan + 1e-7
        checked += 1
    assert checked == 3


def test_coupled_common_gain_is_at_least_each_vehicles_own(nominal, vehicles):
    """No-rise on the nominal vehicle alone is its own sweep; every variant only adds bounds."""
    from tiltgain.design.sweep import sweep

    rb = robust_schedule(nominal, _spec(nominal, vehicles))
    own = {r.speed_kmh: r for r in sweep(nominal, check_step_kmh=0).rows}
    for row in rb.rows:
        if row.status == "ok":
            assert row.gain >= row.nominal_gain - 1e-12
            assert row.nominal_gain == pytest.approx(own[row.speed_kmh].K_dtheta, abs=1e-9)


def test_a_study_mixing_tilt_servo_models_is_refused(nominal, clever_path):
    eq57 = load_config(clever_path, [Override("hydraulics.actuator", "first-order")])
    with pytest.raises(ConfigError, match="tilt servo"):
        robust_schedule(nominal, StudySpec(name="t", base=nominal, parameters={},
                                           variants=(("eq57", eq57),), method="grid"))


def test_sweep_robust_runs_on_the_bundled_file(cli, clever_path, tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text(f"name: s\nvehicle: {clever_path}\nmethod: random\nsamples: 6\nseed: 3\n"
                     "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n")
    out = tmp_path / "r"
    result = cli("sweep", clever_path, "--robust", study, "--out", out, "--no-plots")
    assert result.exit_code == 0, result.output
    assert "coupled tilt servo" in result.output
    assert (out / "robust.csv").is_file() and (out / "schedule.csv").is_file()


def test_each_vehicles_steering_loop_is_checked_at_the_common_gain(nominal, vehicles):
    """The stability of every vehicle's steering loop at a gain, in vehicle order, against
    the poles of python-control's closed loop of that vehicle (unstable near Kδθ = 10 at
    120 km/h, stable at 0.3)."""
    from tiltgain.design.robust import _stacked
    from tiltgain.design.sampling import sample
    from tiltgain.linear.lti import closed_loop

    spec = _spec(nominal, vehicles)
    speed = 120 / 3.6
    _, loop_stable = _stacked(nominal, spec, sample(spec), speed,
                              frequency_grid(nominal.sweep.band, 10), 2)
    configs = [nominal] + [c for _, c in vehicles]
    for k in (0.3, 10.0):
        got = loop_stable(k)
        assert got.shape == (len(configs),)
        want = [bool(np.all(closed_loop(c.vehicle, speed, k, with_dfz=False).poles().real < 0))
                for c in configs]
        assert got.tolist() == want
    assert not loop_stable(10.0).all() and loop_stable(0.3).all()
