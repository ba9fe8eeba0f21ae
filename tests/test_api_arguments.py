"""The Python API applies the rules of the command line inside its typed functions, raising
ConfigError (the documented family) that names the argument: steering gains (one rule,
:func:`tiltgain.argument_rules.steering_gain`, that ``--gain`` shares)."""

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
