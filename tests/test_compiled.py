"""The compiled non-linear model (numba) against the Python one: the same trajectories, bit for bit.

The compiled path is an independent integrator loop (tiltgain/nonlinear/kernels.py) over the
same model functions; the Python integrator (tiltgain/nonlinear/integrator.py) is the
reference, itself checked step for step against scipy's RK45 in tests/test_integrator.py.
Equality is exact (``numpy.array_equal``), not to a tolerance: both evaluate the same IEEE-754
operations in the same order with the same C library (docs/nonlinear.md).
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tiltgain import load_config, load_manoeuvre
from tiltgain.errors import ConfigError, EnvironmentSetupError, SolverError
from tiltgain.nonlinear import compiled, engine
from tiltgain.nonlinear.commands import open_loop_command, sdtc_command
from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre
from tiltgain.nonlinear.vehicle import simulate
from tiltgain.units import kmh_to_ms

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"
MANOEUVRES = sorted((ROOT / "configs" / "manoeuvres").glob("*.yaml"))

numba = pytest.importorskip("numba", reason="the compiled path needs the fast extra (numba)")

FIELDS = [f.name for f in dataclasses.fields(
    __import__("tiltgain.nonlinear.trajectory", fromlist=["Trajectory"]).Trajectory)]


def assert_engines_agree(cfg, man, kmh: float, gain: float):
    """Run ``man`` at ``kmh`` [km/h] and Kδθ = ``gain`` on both engines; assert the same run
    (:func:`assert_same_runs`) and return the Python one."""
    speed = kmh_to_ms(kmh)
    settings = controller_settings(cfg, speed, [gain])
    python, fast = (run_manoeuvre(cfg, man, speed, settings, engine=e)[0]
                    for e in ("python", "compiled"))
    assert_same_runs(python, fast)
    return python


def assert_same_runs(a, b) -> None:
    """Every field of two trajectories equal, arrays bit for bit."""
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape, name
            assert np.array_equal(x, y), f"{name}: worst difference {np.max(np.abs(x - y))}"
        else:
            assert x == y, name


@pytest.fixture(scope="module")
def cfg():
    return load_config(CONFIG)


@pytest.mark.parametrize("path", MANOEUVRES, ids=lambda p: p.stem)
@pytest.mark.parametrize("kmh, gain", [(30.0, 0.4), (30.0, 0.0), (80.0, 0.2)])
def test_every_bundled_manoeuvre_gives_the_same_run_bit_for_bit(cfg, path, kmh, gain):
    from tiltgain.nonlinear.kernels import EXACT_POW

    man = load_manoeuvre(path)
    if man.signal.type == "chirp" and not EXACT_POW:
        pytest.skip("this C library has no powf64: a chirp's x**2 differs in the last bit")
    assert_engines_agree(cfg, man, kmh, gain)


def test_a_run_that_rolls_over_ends_at_the_same_instant(cfg):
    man = load_manoeuvre(ROOT / "configs" / "manoeuvres" / "severe-step.yaml")
    python = assert_engines_agree(cfg, man, 30.0, 0.0)
    assert python.rolled_over_at is not None      # the case is the event, not a full run


@pytest.mark.parametrize("overrides", [
    {"nonlinear.actuator_load": "none"},
    {"lateral.tyre_lag": "front-only"},
    {"lateral.sigma_f": 0.0, "lateral.sigma_r": 0.0},
    {"nonlinear.rebound_ratio": 3.0, "nonlinear.sample_rate": 1000.0},
    {"nonlinear.actuator_load": "none", "nonlinear.max_step": 0.05},   # stiff: step rejections
    {"suspension.K_s": 1e7, "hydraulics.K_xv": 50.0},
    {"nonlinear.rtol": 1e-2},
])
def test_other_vehicles_and_settings_give_the_same_run(cfg, overrides):
    from tiltgain import Override

    other = load_config(CONFIG, [Override(k, str(v)) for k, v in overrides.items()])
    man = load_manoeuvre(ROOT / "configs" / "manoeuvres" / "sine-ayd.yaml")
    assert_engines_agree(other, man, 50.0, 0.3)


def test_a_piecewise_profile_and_a_steering_wheel_input(cfg):
    from tiltgain.nonlinear.manoeuvre import Manoeuvre, PiecewiseSignal

    base = load_manoeuvre(ROOT / "configs" / "manoeuvres" / "step-steering.yaml")
    points = ((0.2, 0.0), (0.5, 0.04), (0.9, 0.04), (1.3, -0.03), (2.0, 0.0))
    man = dataclasses.replace(base, signal=PiecewiseSignal(points), duration=2.5)
    assert isinstance(man, Manoeuvre) and man.input == "steering_wheel"
    assert_engines_agree(cfg, man, 40.0, 0.5)


def test_the_right_hand_side_is_the_same_function(cfg):
    """One evaluation anywhere in the state space: the compiled call of vehicle_rates and the
    Python one agree exactly (the equations are written once)."""
    from tiltgain.nonlinear.compiled import CompiledEquations
    from tiltgain.nonlinear.vehicle import NonlinearVehicle

    man = load_manoeuvre(ROOT / "configs" / "manoeuvres" / "chirp-steering.yaml")
    speed = kmh_to_ms(60.0)
    gains = controller_settings(cfg, speed, [0.7])[0].gains
    command = sdtc_command(cfg.vehicle, speed, gains, man.signal,
                           man.input == "steering_wheel")
    model = NonlinearVehicle(cfg.vehicle, speed)
    python, fast = model.equations(command), CompiledEquations(model, command)
    rng = np.random.default_rng(7)
    scale = np.array([1, 1, 0.1, 0.1, 0.3, 1, 3e6, 3e6, 0.1, 1, 0.01, 0.1])
    for _ in range(200):
        y = (rng.standard_normal(12) * scale).tolist()
        y[6], y[7] = abs(y[6]), abs(y[7])
        t = float(rng.uniform(0, man.duration))
        assert python(t, y) == fast(t, y)


def test_fsum_of_squares_is_pythons_fsum_exactly():
    from tiltgain.nonlinear.kernels import fsum_squares

    rng = np.random.default_rng(3)
    for n in (1, 2, 5, 12):
        for _ in range(300):
            x = rng.standard_normal(n) * 10.0 ** rng.integers(-200, 150, n)
            assert fsum_squares(x, n) == math.fsum(float(v) * float(v) for v in x)
    x = np.array([1e100, 1.0, 1e-100, 3.0, 1e50])   # widely spread, exactly rounded
    assert fsum_squares(x, 5) == math.fsum(v * v for v in x.tolist())


def test_the_wall_clock_limit_stops_a_compiled_run(cfg):
    man = load_manoeuvre(ROOT / "configs" / "manoeuvres" / "figure-of-eight.yaml")
    speed = kmh_to_ms(30.0)
    settings = controller_settings(cfg, speed, [0.4])
    run_manoeuvre(cfg, man, speed, settings, engine="compiled")     # loaded: the limit is the run's
    with pytest.raises(SolverError, match="longer than 1e-06 s"):
        run_manoeuvre(cfg, man, speed, settings, time_limit=1e-6, engine="compiled")


def test_an_open_loop_command_is_refused_by_the_compiled_engine(cfg):
    speed = kmh_to_ms(30.0)
    command = open_loop_command(lambda t: 0.01, lambda t: 0.0)
    with pytest.raises(ConfigError, match="^engine: compiled runs the SDTC controller"):
        simulate(cfg.vehicle, speed, command, 1.0, engine="compiled")
    with pytest.raises(ConfigError, match="^engine: must be"):
        simulate(cfg.vehicle, speed, command, 1.0, engine="numba")
    gains = controller_settings(cfg, speed, [0.4])[0].gains
    lam = sdtc_command(cfg.vehicle, speed, gains, lambda t: 1.0, False)   # not a signal
    assert lam.signal is None
    with pytest.raises(ConfigError, match="^engine: compiled"):
        simulate(cfg.vehicle, speed, lam, 1.0, engine="compiled")


def test_auto_compiles_long_jobs_only(monkeypatch):
    assert engine.choose_engine("auto", 1) == "python"
    assert engine.choose_engine("auto", engine.COMPILED_FROM_RUNS - 1) == "python"
    assert engine.choose_engine("auto", engine.COMPILED_FROM_RUNS) == "compiled"
    assert engine.choose_engine("python", 10**6) == "python"
    with pytest.raises(ConfigError, match="^--engine: must be one of auto, python, compiled"):
        engine.choose_engine("fast", 1, "--engine")
    monkeypatch.setattr(compiled, "available", lambda: False)
    assert engine.choose_engine("auto", 10**6) == "python"
    with pytest.raises(EnvironmentSetupError, match=r"^--engine compiled needs numba.*\[fast\]"):
        engine.choose_engine("compiled", 1, "--engine")


@pytest.mark.slow
def test_a_study_with_checks_writes_the_same_tables_with_either_engine(tmp_path):
    study = tmp_path / "s.yaml"
    mans = ROOT / "configs" / "manoeuvres"
    study.write_text(f"""name: engines
vehicle: {CONFIG}
method: random
samples: 4
seed: 2
parameters:
  lateral.sigma_f: {{uniform: [0.1 m, 0.25 m]}}
checks:
  - {{manoeuvre: {mans / 'step-ayd.yaml'}, speed: 30 km/h}}
  - {{manoeuvre: {mans / 'severe-step.yaml'}, speed: 40 km/h, gain: 0.2 rad/rad}}
""")
    outs = {}
    for e in ("python", "compiled"):
        out = tmp_path / e
        done = subprocess.run([sys.executable, "-m", "tiltgain", "study", str(study), "--out",
                               str(out), "--no-cache", "--jobs", "1", "--no-plots", "-q",
                               "--engine", e], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        outs[e] = out
    for name in ("study.csv", "study.json", "study.meta.json"):
        assert (outs["python"] / name).read_bytes() == (outs["compiled"] / name).read_bytes()


@pytest.mark.slow
def test_simulate_engine_option(tmp_path):
    man = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"
    files = {}
    for e in ("python", "compiled"):
        out = tmp_path / e
        done = subprocess.run([sys.executable, "-m", "tiltgain", "simulate", str(CONFIG),
                               str(man), "--speed", "30", "--gain", "0.4", "--out", str(out),
                               "--no-plots", "-q", "--engine", e],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        files[e] = out
    for name in ("timeseries.csv", "metrics.json"):
        assert (files["python"] / name).read_bytes() == (files["compiled"] / name).read_bytes()
    bad = subprocess.run([sys.executable, "-m", "tiltgain", "simulate", str(CONFIG), str(man),
                          "--speed", "30", "--gain", "0.4", "--out", str(tmp_path / "x"),
                          "--engine", "numba"], capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "tiltgain: error: --engine: must be one of auto, python, compiled, got 'numba'"]
    assert not (tmp_path / "x").exists()


_PATCHED_RUN = """
import sys
from tiltgain.nonlinear import tyres
if sys.argv[3] == "patched":         # an edited tyre law, as a developer's working copy has it
    law = tyres.front_force
    def front_force(alpha, gamma, f_z, tyre):
        c, d4, d6, d7, c_a, c_g = tyre
        return 0.0 if f_z <= 0.0 else 1.1 * c_a * f_z * alpha
    law.__code__ = front_force.__code__
from tiltgain import load_config, load_manoeuvre
from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre
cfg = load_config(sys.argv[1]); man = load_manoeuvre(sys.argv[2])
s = controller_settings(cfg, 8.0, [0.4])
print(*(float(run_manoeuvre(cfg, man, 8.0, s, engine=e)[0].a_y[-1]).hex()
        for e in ("python", "compiled")))
"""


@pytest.mark.slow
def test_a_cache_built_from_other_model_code_is_not_loaded(tmp_path):
    """numba's cache knows only kernels.py's own date and size; the model functions it compiles
    live in other files. The cache's stamp carries a digest of their code
    (kernels.sources_digest), so code compiled from an older tyre law is not loaded for a
    newer one: the compiled run follows the law in force, as the Python run does."""
    env = {**__import__("os").environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    man = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"

    def run(which: str) -> list[str]:
        done = subprocess.run([sys.executable, "-c", _PATCHED_RUN, str(CONFIG), str(man), which],
                              capture_output=True, text=True, env=env, check=True)
        return done.stdout.split()

    plain = run("plain")                 # compiled and saved in the empty cache
    patched = run("patched")             # the same cache, other model code
    assert plain[0] == plain[1] and patched[0] == patched[1]
    assert patched[0] != plain[0]        # the patch matters, and the cache did not hide it
