"""Manoeuvre files: the bundled ones load with the values of the brief, signals match their
closed forms, and every bad file is refused with file, line, dotted key and reason."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from tiltgain.errors import ConfigError
from tiltgain.io.inputs.manoeuvre_file import load_manoeuvre, parse_manoeuvre
from tiltgain.linear.controller import lateral_acceleration_demand
from tiltgain.nonlinear.manoeuvre import ChirpSignal, PiecewiseSignal, SineSignal, StepSignal

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = ROOT / "configs" / "manoeuvres"

# file -> (input, duration [s], signal)
EXPECTED = {
    "step-ayd.yaml": ("a_yd", 4.0, StepSignal(4.0, 0.5, 0.0)),
    "ramp-step-ayd.yaml": ("a_yd", 4.0, StepSignal(4.0, 0.5, 0.3)),
    "step-steering.yaml": ("steering_wheel", 4.0, StepSignal(1.5, 0.5, 0.1)),
    "sine-ayd.yaml": ("a_yd", 4.5, SineSignal(3.0, 1.0, 0.5)),
    "chirp-steering.yaml": ("steering_wheel", 10.0, ChirpSignal(0.785398, 0.1, 2.0, 0.0, 10.0)),
    "figure-of-eight.yaml": ("a_yd", 8.0, PiecewiseSignal((
        (0.0, 0.0), (0.5, 0.0), (1.0, -3.5), (3.5, -3.5), (4.5, 3.5), (7.0, 3.5), (7.5, 0.0)))),
    "severe-step.yaml": ("a_yd", 4.0, StepSignal(8.0, 0.5, 0.2)),
}


def bundled(name: str):
    return load_manoeuvre(BUNDLED / name)


def test_the_bundled_files_are_exactly_the_expected_ones():
    assert sorted(p.name for p in BUNDLED.glob("*.yaml")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_bundled_file_loads_with_its_values(name):
    m = bundled(name)
    input_name, duration, signal = EXPECTED[name]
    assert m.input == input_name
    assert m.unit == {"a_yd": "m/s^2", "steering_wheel": "rad"}[input_name]
    assert m.duration == pytest.approx(duration, rel=0, abs=1e-12)
    assert m.signal == signal            # parsed numbers are exact: "0.3 s" -> 0.3
    assert m.name and m.description
    assert m.source == str(BUNDLED / name)
    t = np.linspace(0, m.duration, 2001)
    assert np.all(np.isfinite(m.value(t)))
    assert all(0 < b < m.duration for b in m.breakpoints())


def test_steering_wheel_manoeuvres_ask_for_what_the_paper_and_their_files_state(clever):
    """Section 5's chirp of ±45° at the steering wheel is 3.8° at the road wheel; the
    steering-wheel step asks for about 3.7 m/s² at 30 km/h through eq 5, ayd = δw·Rw·V²/L
    (worked here with Table 1's L), as its file says."""
    v = clever.vehicle
    chirp = bundled("chirp-steering.yaml").signal
    assert math.degrees(chirp.amplitude) == pytest.approx(45.0, abs=1e-4)
    assert math.degrees(chirp.amplitude * v.controller.R_w) == pytest.approx(3.8, abs=0.05)
    step = bundled("step-steering.yaml")
    speed = 30 / 3.6
    a_yd = float(lateral_acceleration_demand(step.signal.amplitude, speed, v))
    assert a_yd == pytest.approx(1.5 * v.controller.R_w * speed**2 / 2.4, rel=1e-12)
    assert a_yd == pytest.approx(3.7, abs=0.05)


def test_bundled_files_are_documented():
    doc = (ROOT / "docs" / "manoeuvres.md").read_text(encoding="utf-8")
    for name in EXPECTED:
        assert f"`{name}`" in doc, name


# --------------------------------------------------------------------------------------------
# Signal values against the closed forms.


def test_ideal_step_is_zero_before_and_the_amplitude_from_its_start():
    m = bundled("step-ayd.yaml")
    t = np.array([0.0, 0.25, 0.4999, 0.5, 0.5001, 2.0, 4.0])
    expected = np.array([0, 0, 0, 4, 4, 4, 4], dtype=float)
    np.testing.assert_allclose(m.value(t), expected, rtol=0, atol=1e-12)
    assert m.value_at(0.5) == pytest.approx(4.0, rel=0, abs=1e-12)
    assert m.value(1.0).shape == ()


def test_ramp_step_is_linear_over_its_rise():
    m = bundled("ramp-step-ayd.yaml")       # 4 m/s^2, start 0.5 s, rise 0.3 s
    t = np.array([0.0, 0.5, 0.575, 0.65, 0.8, 0.95, 4.0])
    expected = np.array([0.0, 0.0, 1.0, 2.0, 4.0, 4.0, 4.0])
    np.testing.assert_allclose(m.value(t), expected, rtol=0, atol=1e-12)


def test_piecewise_interpolates_between_points_and_holds_the_last():
    m = bundled("figure-of-eight.yaml")
    t = np.array([0.2, 0.5, 0.75, 1.0, 2.0, 3.75, 4.0, 4.25, 6.0, 7.25, 7.5, 7.9, 8.0])
    expected = np.array([0, 0, -1.75, -3.5, -3.5, -1.75, 0, 1.75, 3.5, 1.75, 0, 0, 0])
    np.testing.assert_allclose(m.value(t), expected, rtol=0, atol=1e-12)


def test_piecewise_from_time_zero_may_start_off_zero_and_is_zero_before():
    m = parse_manoeuvre(_data("piecewise", points=[["0 s", "2 m/s^2"], ["1 s", "4 m/s^2"]]),
                        "mem")
    np.testing.assert_allclose(m.value([-0.1, 0.0, 0.5, 1.0, 3.0]), [0, 2, 3, 4, 4],
                               rtol=0, atol=1e-12)


def test_sine_starts_at_its_start():
    m = bundled("sine-ayd.yaml")             # 3 m/s^2, 1 Hz, from 0.5 s
    t = np.array([0.0, 0.4999, 0.5, 0.5 + 1 / 12, 0.75, 1.0, 1.25, 3.5 + 1 / 12, 3.0 + 1 / 12])
    expected = np.array([0.0, 0.0, 0.0, 1.5, 3.0, 0.0, -3.0, 1.5, -1.5])
    np.testing.assert_allclose(m.value(t), expected, rtol=0, atol=1e-12)


def _zero_crossings(m, t0: float, t1: float) -> np.ndarray:
    """Zero crossings of m.value in (t0, t1), bracketed on a fine grid and refined by brentq."""
    t = np.linspace(t0, t1, 200001)
    y = m.value(t)
    idx = np.nonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)[0]
    return np.array([brentq(m.value_at, t[i], t[i + 1], xtol=1e-13) for i in idx])


def test_chirp_zero_crossings_follow_the_quadratic_phase():
    m = bundled("chirp-steering.yaml")       # 0.1 -> 2 Hz over 10 s from 0 s
    f0, f1, length = 0.1, 2.0, 10.0
    crossings = _zero_crossings(m, 1e-6, 10.0 - 1e-6)
    # phase f0*tau + (f1 - f0)*tau^2/(2*length) = k/2 at the k-th crossing
    a = (f1 - f0) / (2 * length)
    total_half_cycles = 2 * (f0 * length + a * length**2)          # 21 at tau = length
    k = np.arange(1, math.ceil(total_half_cycles))
    expected = (-f0 + np.sqrt(f0**2 + 2 * a * k)) / (2 * a)
    assert len(crossings) == len(expected)
    np.testing.assert_allclose(crossings, expected, rtol=0, atol=1e-9)


def test_chirp_instantaneous_frequency_from_successive_zero_crossings():
    m = bundled("chirp-steering.yaml")
    crossings = _zero_crossings(m, 1e-6, 10.0 - 1e-6)
    # half a cycle between crossings; for a linear chirp the mean frequency over the interval
    # is exactly the instantaneous frequency at its midpoint
    mid = (crossings[1:] + crossings[:-1]) / 2
    measured = 1 / (2 * np.diff(crossings))
    expected = 0.1 + (2.0 - 0.1) * mid / 10.0
    np.testing.assert_allclose(measured, expected, rtol=1e-7, atol=0)
    np.testing.assert_allclose(m.signal.frequency_at(mid), expected, rtol=1e-12, atol=0)


def test_chirp_phase_derivative_is_the_instantaneous_frequency():
    sig = bundled("chirp-steering.yaml").signal
    tau = np.array([0.5, 2.0, 5.0, 9.5])
    h = 1e-5
    numerical = (sig.phase(tau + h) - sig.phase(tau - h)) / (2 * h)
    np.testing.assert_allclose(numerical, 0.1 + 1.9 * tau / 10, rtol=1e-8, atol=0)


def test_chirp_is_zero_outside_its_sweep():
    m = parse_manoeuvre(_data("chirp", start="1 s", length="5 s", duration="8 s"), "mem")
    sig = m.signal
    assert m.value(0.999) == pytest.approx(0.0, abs=1e-15)
    assert m.value(6.001) == pytest.approx(0.0, abs=1e-15)
    assert m.value(7.5) == pytest.approx(0.0, abs=1e-15)
    tau = 3.3
    phase = sig.f0 * tau + (sig.f1 - sig.f0) * tau**2 / (2 * sig.length)
    assert m.value(1 + tau) == pytest.approx(sig.amplitude * math.sin(2 * math.pi * phase),
                                             rel=0, abs=1e-12)
    assert math.isnan(sig.frequency_at(7.0))


# --------------------------------------------------------------------------------------------
# Breakpoints, scaling, final value.


@pytest.mark.parametrize("name, expected", [
    ("step-ayd.yaml", (0.5,)),
    ("ramp-step-ayd.yaml", (0.5, 0.8)),
    ("step-steering.yaml", (0.5, 0.6)),
    ("sine-ayd.yaml", (0.5,)),
    ("chirp-steering.yaml", ()),             # starts at 0 and ends at the duration
    ("figure-of-eight.yaml", (0.5, 1.0, 3.5, 4.5, 7.0, 7.5)),
    ("severe-step.yaml", (0.5, 0.7)),
])
def test_breakpoints_of_the_bundled_files(name, expected):
    got = bundled(name).breakpoints()
    assert len(got) == len(expected)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_breakpoints_keep_only_times_inside_the_run_and_sort_them():
    chirp = parse_manoeuvre(_data("chirp", start="1 s", length="5 s", duration="8 s"), "mem")
    assert chirp.breakpoints() == pytest.approx((1.0, 6.0), rel=0, abs=1e-12)
    long_chirp = parse_manoeuvre(_data("chirp", start="1 s", length="9 s", duration="8 s"), "m")
    assert long_chirp.breakpoints() == pytest.approx((1.0,), rel=0, abs=1e-12)
    step0 = parse_manoeuvre(_data("step", start="0 s", rise="0.3 s"), "mem")
    assert step0.breakpoints() == pytest.approx((0.3,), rel=0, abs=1e-12)
    beyond = parse_manoeuvre(_data("piecewise", points=[
        ["0 s", "0 m/s^2"], ["2 s", "1 m/s^2"], ["9 s", "5 m/s^2"]], duration="4 s"), "mem")
    assert beyond.breakpoints() == pytest.approx((2.0,), rel=0, abs=1e-12)


def test_scaled_multiplies_amplitudes_and_says_so():
    m = bundled("step-ayd.yaml")
    big = m.scaled(1.5)
    assert big.name == f"{m.name} (x1.5)"
    assert big.signal.amplitude == pytest.approx(6.0, rel=1e-15)
    assert big.final_value() == pytest.approx(6.0, rel=1e-15)
    assert m.signal.amplitude == 4.0                                 # original unchanged
    assert big.breakpoints() == m.breakpoints()
    t = np.linspace(0, 4, 401)
    np.testing.assert_allclose(big.value(t), 1.5 * m.value(t), rtol=1e-15, atol=0)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_negative_scale_flips_every_signal(name):
    m = bundled(name)
    t = np.linspace(0, m.duration, 1001)
    flipped = m.scaled(-1)
    assert flipped.name.endswith("(x-1)")
    np.testing.assert_allclose(flipped.value(t), -m.value(t), rtol=0, atol=1e-15)


def test_scaled_piecewise_keeps_times():
    m = bundled("figure-of-eight.yaml").scaled(2)
    assert [p[0] for p in m.signal.points] == [0.0, 0.5, 1.0, 3.5, 4.5, 7.0, 7.5]
    assert [p[1] for p in m.signal.points] == [0.0, 0.0, -7.0, -7.0, 7.0, 7.0, 0.0]


@pytest.mark.parametrize("factor", [0.0, math.inf, math.nan])
def test_scale_factor_must_be_finite_and_non_zero(factor):
    with pytest.raises(ValueError, match="finite and non-zero"):
        bundled("step-ayd.yaml").scaled(factor)


@pytest.mark.parametrize("name, final, settled", [
    ("step-ayd.yaml", 4.0, 0.5),
    ("ramp-step-ayd.yaml", 4.0, 0.8),
    ("step-steering.yaml", 1.5, 0.6),
    ("severe-step.yaml", 8.0, 0.7),
    ("figure-of-eight.yaml", 0.0, 7.5),
    ("sine-ayd.yaml", None, None),
    ("chirp-steering.yaml", None, None),
])
def test_final_value_and_settled_from(name, final, settled):
    m = bundled(name)
    if final is None:
        assert m.final_value() is None and m.settled_from() is None
    else:
        assert m.final_value() == pytest.approx(final, rel=0, abs=1e-12)
        assert m.settled_from() == pytest.approx(settled, rel=0, abs=1e-12)


def test_settled_from_is_the_start_of_the_last_level():
    m = parse_manoeuvre(_data("piecewise", points=[
        ["0 s", "0 m/s^2"], ["1 s", "3 m/s^2"], ["2 s", "3 m/s^2"], ["4 s", "3 m/s^2"]]), "mem")
    assert m.final_value() == pytest.approx(3.0, rel=0, abs=1e-12)
    assert m.settled_from() == pytest.approx(1.0, rel=0, abs=1e-12)


def test_no_final_value_while_the_demand_still_moves_at_the_end():
    ramp = parse_manoeuvre(_data("step", start="3 s", rise="1 s", duration="4 s"), "mem")
    assert ramp.final_value() is None and ramp.settled_from() is None
    profile = parse_manoeuvre(_data("piecewise", points=[
        ["0 s", "0 m/s^2"], ["2 s", "1 m/s^2"], ["9 s", "5 m/s^2"]], duration="4 s"), "mem")
    assert profile.final_value() is None and profile.settled_from() is None


def test_to_dict_is_plain_data():
    import json

    d = bundled("figure-of-eight.yaml").to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["input"] == "a_yd" and d["unit"] == "m/s^2" and d["duration_s"] == 8.0
    assert d["signal"]["type"] == "piecewise" and d["signal"]["points"][2] == [1.0, -3.5]


# --------------------------------------------------------------------------------------------
# Bad files.

BASE = {
    "step": "name: test step\ndescription: a step\ninput: a_yd\nduration: 4 s\nsignal:\n"
            "  type: step\n  amplitude: 4 m/s^2\n  start: 0.5 s\n  rise: 0.2 s\n",
    "steer": "name: test steer\ndescription: a step\ninput: steering_wheel\nduration: 4 s\n"
             "signal:\n  type: step\n  amplitude: 1.5 rad\n  start: 0.5 s\n  rise: 0.1 s\n",
    "sine": "name: test sine\ndescription: ''\ninput: a_yd\nduration: 4 s\nsignal:\n"
            "  type: sine\n  amplitude: 3 m/s^2\n  frequency: 1 Hz\n  start: 0.5 s\n",
    "chirp": "name: test chirp\ndescription: a chirp\ninput: steering_wheel\nduration: 10 s\n"
             "signal:\n  type: chirp\n  amplitude: 0.5 rad\n  f0: 0.1 Hz\n  f1: 2 Hz\n"
             "  start: 0 s\n  length: 10 s\n",
    "piecewise": "name: test profile\ndescription: a profile\ninput: a_yd\nduration: 8 s\n"
                 "signal:\n  type: piecewise\n  points:\n    - [0 s, 0 m/s^2]\n"
                 "    - [1 s, 3 m/s^2]\n    - [2 s, 3 m/s^2]\n    - [3 s, 0 m/s^2]\n",
}


def _data(kind: str, duration: str = "4 s", **signal) -> dict:
    """Plain data of a manoeuvre with defaults for every key of the type."""
    defaults = {
        "step": {"amplitude": "4 m/s^2", "start": "0.5 s", "rise": "0 s"},
        "sine": {"amplitude": "3 m/s^2", "frequency": "1 Hz", "start": "0.5 s"},
        "chirp": {"amplitude": "1 m/s^2", "f0": "0.1 Hz", "f1": "2 Hz", "start": "0 s",
                  "length": "4 s"},
        "piecewise": {"points": [["0 s", "0 m/s^2"], ["1 s", "1 m/s^2"]]},
    }[kind]
    return {"name": f"test {kind}", "description": "", "input": "a_yd", "duration": duration,
            "signal": {"type": kind, **defaults, **signal}}


BAD_FILES = [
    # (base, (old, new), dotted key, words in the message)
    ("step", ("  rise: 0.2 s\n", ""), "signal.rise", "missing"),
    ("step", ("duration: 4 s\n", ""), "duration", "missing"),
    ("step", ("description: a step\n", ""), "description", "missing"),
    ("step", ("  rise: 0.2 s\n", "  rise: 0.2 s\n  foo: 1 s\n"), "signal.foo", "unknown key"),
    ("step", ("duration: 4 s\n", "duration: 4 s\nspeed: 30 km/h\n"), "speed", "unknown key"),
    ("sine", ("  start: 0.5 s\n", "  start: 0.5 s\n  rise: 0 s\n"), "signal.rise",
     "unknown key"),
    ("steer", ("1.5 rad", "86 deg"), "signal.amplitude", "unit must be 'rad', got 'deg'"),
    ("steer", ("1.5 rad", "1.5 m/s^2"), "signal.amplitude", "unit must be 'rad'"),
    ("step", ("4 m/s^2", "0.4 g"), "signal.amplitude", "unit must be 'm/s^2'"),
    ("step", ("4 m/s^2", "4"), "signal.amplitude", "has no unit"),
    ("step", ("start: 0.5 s", "start: 500 ms"), "signal.start", "unit must be 's'"),
    ("sine", ("1 Hz", "6.28 rad/s"), "signal.frequency", "unit must be 'Hz'"),
    ("step", ("4 m/s^2", ".nan m/s^2"), "signal.amplitude", "finite"),
    ("step", ("duration: 4 s", "duration: inf s"), "duration", "finite"),
    ("step", ("duration: 4 s", "duration: -4 s"), "duration", "in [0.01, 600] s"),
    ("step", ("duration: 4 s", "duration: 0 s"), "duration", "in [0.01, 600] s"),
    ("step", ("start: 0.5 s", "start: 4 s"), "signal.start", "before the end of the run"),
    ("sine", ("start: 0.5 s", "start: 5 s"), "signal.start", "before the end of the run"),
    ("step", ("start: 0.5 s", "start: -0.5 s"), "signal.start", "0 or in [0.001, 600] s"),
    ("step", ("rise: 0.2 s", "rise: -0.2 s"), "signal.rise", "0 or in [0.001, 600] s"),
    ("chirp", ("f0: 0.1 Hz", "f0: 0 Hz"), "signal.f0", "in [0.001, 50] Hz"),
    ("chirp", ("f0: 0.1 Hz", "f0: -0.1 Hz"), "signal.f0", "in [0.001, 50] Hz"),
    ("chirp", ("f1: 2 Hz", "f1: 0 Hz"), "signal.f1", "in [0.001, 50] Hz"),
    ("chirp", ("length: 10 s", "length: 0 s"), "signal.length", "in [0.01, 600] s"),
    ("chirp", ("  length: 10 s\n", ""), "signal.length", "missing"),
    ("sine", ("frequency: 1 Hz", "frequency: 0 Hz"), "signal.frequency", "in [0.001, 50] Hz"),
    ("piecewise", ("[2 s, 3 m/s^2]", "[0.5 s, 3 m/s^2]"), "signal.points[2]",
     "increase by at least 1 ms"),
    ("piecewise", ("[2 s, 3 m/s^2]", "[1 s, 3 m/s^2]"), "signal.points[2]",
     "after the previous point's (1 s)"),
    ("piecewise", ("[0 s, 0 m/s^2]", "[-1 s, 0 m/s^2]"), "signal.points[0]",
     "time must be 0 or in [0.001, 600] s"),
    ("piecewise", ("[0 s, 0 m/s^2]", "[0.5 s, 2 m/s^2]"), "signal.points[0]", "must start at 0"),
    ("piecewise", ("[0 s, 0 m/s^2]", "[9 s, 0 m/s^2]"), "signal.points[0]",
     "before the end of the run"),
    ("piecewise", ("[1 s, 3 m/s^2]", "[1 s]"), "signal.points[1]", "[time, value] pair"),
    ("piecewise", ("[1 s, 3 m/s^2]", "[1 ms, 3 m/s^2]"), "signal.points[1]",
     "time unit must be 's'"),
    ("piecewise", ("[1 s, 3 m/s^2]", "[1 s, 3 rad]"), "signal.points[1]",
     "value unit must be 'm/s^2'"),
    ("piecewise", ("[1 s, 3 m/s^2]", "[1 s, .inf m/s^2]"), "signal.points[1]", "finite"),
    ("piecewise", ("    - [1 s, 3 m/s^2]\n    - [2 s, 3 m/s^2]\n    - [3 s, 0 m/s^2]\n", ""),
     "signal.points", "at least two"),
    ("step", ("type: step", "type: square"), "signal.type", "must be one of step, piecewise"),
    ("step", ("  type: step\n", ""), "signal.type", "missing"),
    ("step", ("input: a_yd", "input: throttle"), "input", "must be one of a_yd"),
    ("step", ("name: test step", "name: ''"), "name", "non-empty text"),
    ("step", ("description: a step", "description: [1, 2]"), "description", "must be a text"),
    ("step", ("signal:\n  type: step\n  amplitude: 4 m/s^2\n  start: 0.5 s\n  rise: 0.2 s\n",
              "signal: step\n"), "signal", "must be a mapping"),
]


@pytest.fixture
def bad_file(tmp_path):
    def make(base: str, old: str, new: str) -> Path:
        text = BASE[base]
        assert old in text, f"test setup: {old!r} not in the {base} base"
        path = tmp_path / f"{base}.yaml"
        path.write_text(text.replace(old, new, 1), encoding="utf-8")
        return path

    return make


def test_the_bases_of_the_bad_files_are_good(tmp_path):
    for base, text in BASE.items():
        path = tmp_path / f"{base}.yaml"
        path.write_text(text, encoding="utf-8")
        assert load_manoeuvre(path).signal.type == {"steer": "step"}.get(base, base)


@pytest.mark.parametrize("base, replacement, key, words", BAD_FILES,
                         ids=[f"{c[2]}:{c[3]}" for c in BAD_FILES])
def test_bad_file_names_file_line_key_and_problem(bad_file, base, replacement, key, words):
    path = bad_file(base, *replacement)
    with pytest.raises(ConfigError) as info:
        load_manoeuvre(path)
    message = str(info.value)
    assert message.startswith(f"{path}:") or message.startswith(f"{path} "), message
    assert f": {key}: " in message, message
    assert words in message, message
    assert "\n" not in message
    assert info.value.key == key


@pytest.mark.parametrize("base, old, new, key, line_of", [
    ("step", "4 m/s^2", "4 mm", "signal.amplitude", "  amplitude:"),
    ("step", "duration: 4 s", "duration: -4 s", "duration", "duration:"),
    ("step", "type: step", "type: ramp", "signal.type", "  type:"),
    ("step", "  rise: 0.2 s\n", "  rise: 0.2 s\n  extra: 1\n", "signal.extra", "  extra:"),
    ("step", "  rise: 0.2 s\n", "", "signal.rise", "signal:"),        # missing: its section
    ("piecewise", "[2 s, 3 m/s^2]", "[0.5 s, 3 m/s^2]", "signal.points[2]", "  points:"),
])
def test_line_number_points_at_the_key(bad_file, base, old, new, key, line_of):
    path = bad_file(base, old, new)
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1)
                if text.startswith(line_of))
    with pytest.raises(ConfigError) as info:
        load_manoeuvre(path)
    assert str(info.value).startswith(f"{path}:{line}: {key}: "), str(info.value)


def test_duplicate_key_is_refused(bad_file):
    path = bad_file("step", "  rise: 0.2 s\n", "  rise: 0.2 s\n  rise: 0.3 s\n")
    with pytest.raises(ConfigError, match=r"duplicate key 'rise'") as info:
        load_manoeuvre(path)
    assert str(info.value).startswith(str(path))


def test_missing_file_and_not_a_mapping(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_manoeuvre(tmp_path / "absent.yaml")
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=rf"^{path}: must be a mapping with the keys name"):
        load_manoeuvre(path)
    empty = tmp_path / "empty.yaml"
    empty.write_text("", encoding="utf-8")
    with pytest.raises(ConfigError, match=rf"^{empty}: must be a mapping"):
        load_manoeuvre(empty)


def test_missing_key_says_what_it_means_with_the_inputs_unit():
    data = _data("sine")
    del data["signal"]["amplitude"]
    with pytest.raises(ConfigError, match=r"^mem: signal\.amplitude: missing \(peak value of "
                                          r"the sine \[m/s\^2\]\)$"):
        parse_manoeuvre(data, "mem")
    data["input"] = "steering_wheel"
    with pytest.raises(ConfigError, match=r"\[rad\]\)$"):
        parse_manoeuvre(data, "mem")


def test_a_piecewise_profile_at_any_time_is_numpys_interpolation():
    """The scalar profile the integrator calls is checked against numpy.interp."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        times = np.cumsum(rng.uniform(0.01, 1.0, 6)) + rng.choice([0.0, 0.5])
        if rng.uniform() < 0.3:
            times[0] = 0.0
        values = rng.normal(0, 3, 6)
        values[0] = 0.0 if times[0] > 0 else values[0]
        sig = PiecewiseSignal(tuple(zip(times.tolist(), values.tolist(), strict=True)))
        t = np.concatenate([rng.uniform(-0.5, times[-1] + 1.0, 200), times])
        expected = np.where(t < times[0], 0.0, np.interp(t, times, values))
        np.testing.assert_allclose([sig.at(float(x)) for x in t], expected, rtol=1e-15,
                                   atol=1e-15)
        np.testing.assert_array_equal(sig.value(t), [sig.at(float(x)) for x in t])


@pytest.mark.parametrize("previous, time", [(0.008, 0.009), (0.002, 0.003), (0.5, 0.501),
                                            (1.1, 1.101), (0.3, 0.301)])
def test_profile_points_exactly_1_ms_apart_are_taken(previous, time):
    """1 ms as written, whatever the floats: 0.008 + 0.001 > 0.009 in binary."""
    data = {"name": "gap", "description": "", "input": "a_yd", "duration": "2 s",
            "signal": {"type": "piecewise", "points": [["0 s", "0 m/s^2"],
                                                       [f"{previous} s", "0 m/s^2"],
                                                       [f"{time} s", "1 m/s^2"]]}}
    man = parse_manoeuvre(data, "gap.yaml")
    assert [p[0] for p in man.signal.points] == [0.0, previous, time]
