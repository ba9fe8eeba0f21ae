"""The Python API applies the rules of the command line inside its typed functions, raising
ConfigError (the documented family) that names the argument: steering gains (one rule,
:func:`tiltgain.argument_rules.steering_gain`, that ``--gain`` shares), the workflows'
arguments (:mod:`tiltgain.workflows.arguments`, shared with the options), one speed as a
number or an array of one, frequency grids."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import tiltgain as t
from tiltgain.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
STEP = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"
RULE = "must be 0 or in [0.001, 100] rad/rad, got "
BAD_GAINS = [(math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf"), (-1.0, "-1"),
             (1e-4, "0.0001"), (101.0, "101"), ("0.4", "'0.4'"), (True, "'True'"),
             (None, "'None'")]


@pytest.mark.parametrize(("k", "shown"), BAD_GAINS)
def test_every_model_entry_point_refuses_a_gain_the_cli_refuses(clever, k, shown):
    """closed_loop, controller_gains and controller_settings refuse what ``--gain`` refuses,
    with its words, naming their own argument (before: NaN or -inf systems, a NaN label)."""
    v = clever.vehicle
    for call, name in ((lambda: t.closed_loop(v, 8.0, k), "K_dtheta"),
                       (lambda: t.controller_gains(v, 8.0, k), "K_dtheta"),
                       (lambda: t.controller_settings(clever, 8.0, gains=[0.4, k]), "gains")):
        with pytest.raises(ConfigError) as info:
            call()
        assert str(info.value) == f"{name}: {RULE}{shown}"


def test_gains_at_the_ends_of_the_rule_are_taken(clever):
    """0 (direct tilt control) and the ends 0.001 and 100 are gains; a numpy scalar or an
    array of one is one gain, as a number is."""
    v = clever.vehicle
    for k in (0, 0.0, 0.001, 100, np.float64(0.4), np.array([0.4]), np.array(0.4)):
        assert t.controller_gains(v, 8.0, k).K_dtheta == float(np.asarray(k).reshape(-1)[0])
    assert t.closed_loop(v, 8.0, np.float32(0.4)) is not None


def test_gains_as_one_number_an_array_or_a_string(clever):
    """``gains`` of controller_settings: one number is one gain, an array its elements; a
    string is one value (never its characters), and not a number."""
    labels = [s.label for s in t.controller_settings(clever, 8.0, gains=0.4)]
    assert labels == ["K_dtheta = 0.4"]
    labels = [s.label for s in t.controller_settings(clever, 8.0, gains=np.array([[0, 0.4]]))]
    assert labels == ["K_dtheta = 0", "K_dtheta = 0.4"]
    with pytest.raises(ConfigError, match=r"^gains: must be 0 or in \[0.001, 100\] rad/rad, "
                                          r"got '0.4'$"):
        t.controller_settings(clever, 8.0, gains="0.4")


def test_run_manoeuvre_checks_the_settings_it_is_given(clever):
    """A setting built by hand with a NaN or negative gain is refused naming the setting
    (before: a SolverError blaming the vehicle file)."""
    from tiltgain.linear.controller import ControllerGains
    from tiltgain.nonlinear.runs import ControllerSetting

    man = t.load_manoeuvre(STEP)
    good = t.controller_settings(clever, 8.0, gains=[0.4])[0].gains
    for gains, message in (
            (ControllerGains(good.K_delta_d, good.K_theta_d, math.nan),
             f"settings[1].K_dtheta: {RULE}nan"),
            (ControllerGains(good.K_delta_d, good.K_theta_d, -0.5),
             f"settings[1].K_dtheta: {RULE}-0.5"),
            (ControllerGains(math.inf, good.K_theta_d, 0.4),
             "settings[1].K_delta_d: must be a finite number, got inf")):
        settings = [ControllerSetting("ok", good), ControllerSetting("bad", gains)]
        with pytest.raises(ConfigError) as info:
            t.run_manoeuvre(clever, man, 8.0, settings)
        assert str(info.value) == message


@pytest.mark.parametrize(("gains", "shown"), [([math.nan], "nan"), ([0.4, -1.0], "-1"),
                                              ("0.4", "'0.4'"), ([0.4, "x"], "'x'")])
def test_workflows_refuse_bad_gains_naming_gains(tmp_path, gains, shown):
    """write_simulation and write_bode refuse a bad gain naming ``gains`` before anything is
    read or written; a plain string is one value, not split into characters (before: a
    ValueError "could not convert string to float: '.'")."""
    for call in (lambda: t.write_simulation(CLEVER, STEP, 8.0, tmp_path / "o", gains=gains,
                                            plots=False),
                 lambda: t.write_bode(CLEVER, 8.0, tmp_path / "o", gains=gains, plots=False)):
        with pytest.raises(ConfigError) as info:
            call()
        assert str(info.value) == f"gains: {RULE}{shown}"
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", ["simulate", "bode"])
@pytest.mark.parametrize(("value", "shown"), [("nan", "nan"), ("inf", "inf"), ("-1", "-1")])
def test_the_cli_keeps_its_option_name(cli, tmp_path, command, value, shown):
    """The command line applies the same rule naming ``--gain`` (exit 2, one line)."""
    args = [command, CLEVER] + ([STEP] if command == "simulate" else []) + [
        "--speed", "30", "--gain", value, "--out", tmp_path / "o", "--no-plots"]
    result = cli(*args)
    assert result.exit_code == 2
    assert result.output.strip().splitlines()[-1] == f"tiltgain: error: --gain: {RULE}{shown}"


def _simulate(tmp_path, **kwargs):
    kwargs = {"gains": [0.4], "plots": False, **kwargs}
    return lambda: t.write_simulation(CLEVER, STEP, kwargs.pop("speed", 8.0), tmp_path / "o",
                                      **kwargs)


def _compare(tmp_path, **kwargs):
    return lambda: t.write_model_comparison(CLEVER, kwargs.pop("speed", 8.0), tmp_path / "o",
                                            plots=False, **kwargs)


@pytest.mark.parametrize(("make", "kwargs", "message"), [
    (_simulate, {"gains": ()},
     "gains: give the gains: schedule=PATH and/or gains=[K, ...]"),
    (_simulate, {"scale": 0}, "scale: must be in [0.01, 100] or [-100, -0.01], got 0"),
    (_simulate, {"scale": math.nan}, "scale: must be in [0.01, 100] or [-100, -0.01], got nan"),
    (_simulate, {"time_limit": -1}, "time_limit: must be a number of seconds > 0, got -1"),
    (_simulate, {"time_limit": 0}, "time_limit: must be a number of seconds > 0, got 0"),
    (_simulate, {"speed": 500 / 3.6},
     "speed: must be in [0.277778, 111.111] m/s ([1, 400] km/h), got 138.889 m/s"),
    (_compare, {"f0": 0}, "f0: must be in [0.001, 50] Hz, got 0 Hz"),
    (_compare, {"f1": 60}, "f1: must be in [0.001, 50] Hz, got 60 Hz"),
    (_compare, {"length": 1e4}, "length: must be in [0.01, 600] s, got 10000 s"),
    (_compare, {"scale": 0}, "scale: must be in [0.01, 10], got 0"),
    (_compare, {"time_limit": -1}, "time_limit: must be a number of seconds > 0, got -1"),
    (_compare, {"speed": 0.1},
     "speed: must be in [0.277778, 111.111] m/s ([1, 400] km/h), got 0.1 m/s"),
])
def test_workflows_apply_the_rules_of_the_cli(tmp_path, make, kwargs, message):
    """write_simulation and write_model_comparison refuse what simulate and compare-models
    refuse, naming their parameter, before anything is read or written (before: a header-only
    metrics file for no gains, f0 = 0 accepted, a SolverError 'took longer than -1 s', a
    ValueError for scale 0)."""
    with pytest.raises(ConfigError) as info:
        make(tmp_path, **kwargs)()
    assert str(info.value) == message
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("speed", [500 / 3.6, 0.2, math.nan, "30"])
def test_write_bode_refuses_a_speed_outside_the_range(tmp_path, speed):
    """write_bode takes the speeds ``bode --speed`` takes (SPEED_RANGE_KMH), in m/s."""
    with pytest.raises(ConfigError, match=r"^speed: must be in \[0.277778, 111.111\] m/s "):
        t.write_bode(CLEVER, speed, tmp_path / "o", gains=[0.4], plots=False)
    assert not (tmp_path / "o").exists()


def test_the_ends_of_the_speed_range_are_taken_by_the_cli_and_the_api():
    """1 and 400 km/h pass both spellings of the rule (the CLI's km/h converted to m/s stays
    inside the m/s range)."""
    from tiltgain.workflows.arguments import check_speed

    for kmh in (1.0, 400.0, 399.99999999999994, 1.0000000000000002):
        assert check_speed(t.kmh_to_ms(kmh), "speed") == check_speed(kmh, "--speed", kmh=True)


@pytest.mark.parametrize(("args", "line"), [
    (["simulate", CLEVER, STEP, "--speed", "30"],
     "--gain: give the gains: --schedule schedule.csv and/or --gain K"),
    (["simulate", CLEVER, STEP, "--speed", "30", "--gain", "0", "--scale", "0"],
     "--scale: must be in [0.01, 100] or [-100, -0.01], got 0"),
    (["compare-models", CLEVER, "--speed", "30", "--f0", "0"],
     "--f0: must be in [0.001, 50] Hz, got 0 Hz"),
    (["compare-models", CLEVER, "--speed", "30", "--scale", "20"],
     "--scale: must be in [0.01, 10], got 20"),
    (["bode", CLEVER, "--speed", "500"], "--speed: must be in [1, 400] km/h, got 500"),
])
def test_the_cli_keeps_its_messages(cli, tmp_path, args, line):
    """The command line's messages name its options, exit 2, as before the rules moved."""
    result = cli(*args, "--out", tmp_path / "o", "--no-plots")
    assert result.exit_code == 2
    assert result.output.strip().splitlines()[-1] == f"tiltgain: error: {line}"


ONE_SPEED = "must be one forward speed [m/s] (a number or an array of one), got an array of "


def _one_speed_calls(cfg, speed):
    v, f = cfg.vehicle, np.logspace(-1, 1, 5)
    man = t.load_manoeuvre(STEP)
    return {"plant": lambda: t.plant(v, speed),
            "closed_loop": lambda: t.closed_loop(v, speed, 0.4),
            "vehicle_response": lambda: t.vehicle_response(v, speed, f),
            "vehicle_blocks": lambda: t.vehicle_blocks(v, speed),
            "controller_gains": lambda: t.controller_gains(v, speed, 0.4),
            "controller_settings": lambda: t.controller_settings(cfg, speed, gains=[0.4]),
            "run_manoeuvre": lambda: t.run_manoeuvre(cfg, man, speed, []),
            "bode_data": lambda: t.bode_data(cfg, speed, [0.4], freq_hz=f)}


@pytest.mark.parametrize("speed", [np.array([8.0]), [8.0], np.array([[8.0]])])
def test_a_speed_may_be_an_array_of_one(clever, speed):
    """Every function documented for one speed takes an array of one as that speed and gives
    what the number gives (before: a TypeError from python-control or numpy)."""
    one, number = _one_speed_calls(clever, speed), _one_speed_calls(clever, 8.0)
    f = np.logspace(-1, 1, 5)
    assert np.array_equal(t.vehicle_response(clever.vehicle, speed, f).ay(0.4),
                          t.vehicle_response(clever.vehicle, 8.0, f).ay(0.4))
    assert one["controller_gains"]() == number["controller_gains"]()
    assert np.array_equal(np.asarray(one["bode_data"]().ay), np.asarray(number["bode_data"]().ay))
    for name in ("plant", "closed_loop", "vehicle_blocks", "controller_settings",
                 "run_manoeuvre"):
        one[name]()


@pytest.mark.parametrize(("speed", "size"), [(np.array([8.0, 9.0]), 2), ([], 0),
                                             (np.ones((2, 2)), 4)])
def test_a_larger_array_is_refused_naming_the_speed(clever, speed, size):
    """More (or no) speeds than one: a ConfigError naming ``speed``, from each function."""
    for name, call in _one_speed_calls(clever, speed).items():
        with pytest.raises(ConfigError) as info:
            call()
        assert str(info.value) == f"speed: {ONE_SPEED}{size}", name


def test_write_simulation_takes_a_speed_of_one(tmp_path):
    """The workflows take an array of one as a speed too (before: 'only 0-dimensional arrays
    can be converted')."""
    run = t.write_simulation(CLEVER, STEP, np.array([8.0]), tmp_path / "o", gains=[0.4],
                             plots=False)
    assert run.speed == 8.0


@pytest.mark.parametrize(("freq", "got"), [
    (np.array([]), "none"), ([0.1, -1.0], "-1 (frequency 2 of 2)"),
    ([0.0], "0 (frequency 1 of 1)"), ([1.0, math.nan], "nan (frequency 2 of 2)"),
    ([math.inf], "inf (frequency 1 of 1)"), ("1 Hz", "'1 Hz'")])
def test_frequencies_are_refused_naming_freq_hz(clever, freq, got):
    """vehicle_response and bode_data refuse an empty grid, a frequency <= 0 or not finite,
    naming ``freq_hz`` (before: 'need at least one array to stack', negative frequencies
    accepted, a ModelError blaming the lateral values for NaN)."""
    for call in (lambda: t.vehicle_response(clever.vehicle, 8.0, freq),
                 lambda: t.bode_data(clever, 8.0, [0.4], freq_hz=freq)):
        with pytest.raises(ConfigError) as info:
            call()
        assert str(info.value) == ("freq_hz: must be frequencies [Hz], each a finite number "
                                   f"> 0, got {got}")


@pytest.mark.parametrize("gains", [["0.3", "0.3"], ["0.3", "0.30000001"]])
@pytest.mark.parametrize("command", ["simulate", "bode"])
def test_a_gain_given_twice_is_refused_as_linearise_refuses_a_speed(tmp_path, command, gains):
    """Two gains that are one in the outputs (their labels, bode.csv's gain column) would give
    rows no reader can tell apart: each gain once, exit 2 naming --gain."""
    from typer.testing import CliRunner

    from tiltgain.cli import app

    root = Path(__file__).resolve().parents[1]
    args = [command, str(root / "configs" / "clever.yaml")]
    if command == "simulate":
        args.append(str(root / "configs" / "manoeuvres" / "step-ayd.yaml"))
    args += ["--speed", "30", "--out", str(tmp_path / "o"), "--no-plots"]
    for k in gains:
        args += ["--gain", k]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "--gain: " in result.output and "give each gain once" in result.output
    assert not (tmp_path / "o").exists()
