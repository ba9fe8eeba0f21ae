"""Loading the vehicle file: every bad input is refused at load time with file, key and reason."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tiltgain.config import Override
from tiltgain.errors import ConfigError, ModelError
from tiltgain.io.inputs.vehicle_file import load_config, parse_config
from tiltgain.linear.vehicle_system import vehicle_blocks


def test_bundled_file_loads_with_si_values(clever):
    lat, cab, hyd = clever.vehicle.lateral, clever.vehicle.cabin, clever.vehicle.hydraulics
    assert lat.C_alpha_f == pytest.approx(13.6e3, rel=0, abs=0)   # Table 1: 13.6 kN/rad
    assert cab.xi == pytest.approx(5 * 3.141592653589793 / 180, rel=1e-6)
    assert hyd.P_s == pytest.approx(160e5, rel=0, abs=0)          # 160 bar
    assert hyd.beta_e == pytest.approx(4500e5, rel=0, abs=0)      # 4500 bar
    assert clever.sweep.speeds == tuple(float(v) for v in range(10, 121, 10))
    assert clever.sweep.band == (0.01, 2.0)


def test_every_value_outside_table_1_is_marked_assumed(clever):
    """The brief: Table 1 lacks σf, σr, Kxv, Kθ, Krφ, Rw (and g); each says why."""
    for key in ("lateral.sigma_f", "lateral.sigma_r", "hydraulics.K_xv", "controller.K_theta",
                "suspension.K_r_phi", "controller.R_w", "model.g"):
        assert len(clever.assumptions[key]) > 20, key


def test_mass_mismatch_of_table_1_is_a_note_not_an_error(clever):
    # Table 1: m = 408 kg but mc + mr = 412 kg.
    assert any("412 kg" in note for note in clever.notes)


def test_digest_is_the_files_and_overrides_are_beside_it(clever, clever_path, edited_file):
    again = load_config(clever_path)
    assert again.digest() == clever.digest()
    # A command-line override does not change the vehicle file's digest; it is recorded.
    changed = load_config(clever_path, [Override("lateral.sigma_f", "0.21")])
    assert changed.digest() == clever.digest()
    assert changed.overrides == {"lateral.sigma_f": "0.21"}
    assert changed.resolved_digest() != clever.resolved_digest()
    # The same value in the file is another file, with another digest...
    edited = load_config(edited_file(("    value: 0.2 m", "    value: 0.21 m")))
    assert edited.digest() != clever.digest()
    assert edited.resolved_digest() == changed.resolved_digest()
    # ... and comments or the file's name do not count.
    same = load_config(edited_file(("# tiltgain vehicle file", "# another comment"),
                                   name="other.yaml"))
    assert same.digest() == clever.digest()


def test_override_takes_the_keys_unit_and_drops_the_assumption(clever_path):
    cfg = load_config(clever_path, [Override("lateral.sigma_f", "0.3")])
    assert cfg.vehicle.lateral.sigma_f == 0.3
    assert "lateral.sigma_f" not in cfg.assumptions
    assert cfg.overrides == {"lateral.sigma_f": "0.3"}
    with_unit = load_config(clever_path, [Override("lateral.sigma_f", "0.3 m")])
    assert with_unit.vehicle.lateral.sigma_f == 0.3


BAD_FILES = [
    # (replacement, key in message, words in message)
    (("  b: 0.84 m ", "  # b removed "), "lateral.b", "missing"),
    (("  L: 2.4 m", "  L: 2.4 m\n  foo: 1 m"), "lateral.foo", "unknown key"),
    (("\nmodel:", "\nextras: 1\nmodel:"), "extras", "unknown section"),
    (("  a: 1.56 m ", "  a: 1.56 mm "), "lateral.a", "unit must be 'm'"),
    (("  a: 1.56 m ", "  a: 1.56 "), "lateral.a", "has no unit"),
    (("  h_c: 0.59 m", "  h_c: .nan m"), "cabin.h_c", "finite"),
    (("  I_z: 235.5 kg*m^2", "  I_z: inf kg*m^2"), "lateral.I_z", "finite"),
    (("  m: 408 kg ", "  m: -408 kg "), "lateral.m", "must be in [10, 1e4] kg, got -408 kg"),
    (("  m_c: 250 kg", "  m_c: 0 kg"), "cabin.m_c", "in [1, 1e4] kg"),
    (("  I_c: 100 kg*m^2", "  I_c: -1 kg*m^2"), "suspension.I_c", "in [0.01, 1e4] kg*m^2"),
    (("  K_s: 21000 N/m", "  K_s: 0 N/m"), "suspension.K_s", "in [100, 1e7] N/m"),
    (("  L: 2.4 m", "  L: 3.0 m"), "lateral.L", "must equal a + b"),
    (("  a_theta: 1.95 m", "  a_theta: 2.5 m"), "cabin.a_theta", "less than the wheelbase"),
    (("  K_c: -3.187e-12 m^3/(s*Pa)", "  K_c: 3.187e-12 m^3/(s*Pa)"), "hydraulics.K_c",
     "in [-1e-10, 0]"),
    (("    value: 1.06e-3 m^3/s", "    value: 5.505e-2 m^3/s"), "hydraulics.K_q", "zero-load flow"),
    (("  xi: 0.0872665 rad", "  xi: 5 rad"), "cabin.xi", "|x| < 0.5"),
    (("  a: 1.56 m ", "  a: [1.56, 2] "), "lateral.a", "expected a number"),
    (("  a: 1.56 m ", "  a: yes "), "lateral.a", "expected a number"),
    (("  steer_demand: compensated", "  steer_demand: magic"), "controller.steer_demand",
     "must be one of"),
    (("  speeds: 10:120:10 km/h", "  speeds: 120:10:10 km/h"), "sweep.speeds", "start <= stop"),
    (("  speeds: 10:120:10 km/h", "  speeds: 10:120:10"), "sweep.speeds", "unit"),
    (("  speeds: 10:120:10 km/h", "  speeds: 30, 20 km/h"), "sweep.speeds", "increasing"),
    (("  band: [0.01 Hz, 2 Hz]", "  band: [2 Hz, 0.01 Hz]"), "sweep.band", "0 < fmin < fmax"),
    (("  band: [0.01 Hz, 2 Hz]", "  band: [0.01 Hz]"), "sweep.band", "two frequencies"),
    (("    value: 100\n", "    value: 2.5\n"), "sweep.points_per_decade", "whole number"),
    (("    value: 0.2 m\n", "    value: 0.2 m\n    why: x\n"), "lateral.sigma_f",
     "unknown key 'why'"),
    (("    assumed: standard gravity to three figures; not in Table 1", "    assumed: ''"),
     "model.g", "must say why"),
    (("name: CLEVER", "nome: CLEVER"), "nome", "unknown section"),
    # subnormal and near-overflow values pass "> 0" and "finite" but not the plausible range
    (("  C_alpha_f: 13600 N/rad", "  C_alpha_f: 5e-324 N/rad"), "lateral.C_alpha_f",
     "must be in [100, 1e6] N/rad, got 4.94066e-324 N/rad"),
    (("  K_delta_r: 0.181 rad/rad", "  K_delta_r: 1.7e308 rad/rad"), "lateral.K_delta_r",
     "in [-2, 2] rad/rad"),
    (("    value: 9.81 m/s^2", "    value: 5e-324 m/s^2"), "model.g", "in [1, 100] m/s^2"),
    (("  speeds: 10:120:10 km/h", "  speeds: 10:1e300:1e-300 km/h"), "sweep.speeds",
     "at most 1000"),
    (("  speeds: 10:120:10 km/h", "  speeds: 10, 1e300 km/h"), "sweep.speeds",
     "in [1, 400] km/h"),
    (("  band: [0.01 Hz, 2 Hz]", "  band: [1e-300 Hz, 1e300 Hz]"), "sweep.band",
     "must lie in [0.0001, 1000] Hz"),
]


@pytest.mark.parametrize("replacement, key, words", BAD_FILES,
                         ids=[case[1] + ":" + case[2] for case in BAD_FILES])
@pytest.mark.slow
def test_bad_value_names_file_line_key_and_problem(edited_file, replacement, key, words):
    path = edited_file(replacement)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    assert f" {key}: " in message or message.endswith(f" {key}") or f": {key}:" in message
    assert words in message, message
    assert "\n" not in message


def test_line_number_points_at_the_key(edited_file):
    path = edited_file(("  m: 408 kg ", "  m: -408 kg "))
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1)
                if text.startswith("  m: -408"))
    with pytest.raises(ConfigError, match=rf"^{path}:{line}: lateral\.m: "):
        load_config(path)


def test_duplicate_key_is_refused(edited_file):
    path = edited_file(("  L: 2.4 m", "  L: 2.4 m\n  L: 2.5 m"))
    with pytest.raises(ConfigError, match="duplicate key 'L'"):
        load_config(path)


def test_yaml_syntax_error_gives_the_line(edited_file):
    path = edited_file(("  L: 2.4 m", "  L: [2.4 m"))
    with pytest.raises(ConfigError, match=rf"^{path}:\d+: not valid YAML"):
        load_config(path)


def test_missing_file_and_non_mapping(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "absent.yaml")
    with pytest.raises(ConfigError, match="must be a mapping of sections"):
        parse_config([1, 2], "list.yaml")


@pytest.mark.parametrize("key, value, words", [
    ("lateral.foo", "1", "no such parameter"),
    ("lateral.a", "-1", "in [0.05, 10] m"),
    ("lateral.a", "1 mm", "unit must be 'm'"),
    ("sweep.criterion", "best", "must be one of"),
])
def test_bad_override_names_the_option(clever_path, key, value, words):
    with pytest.raises(ConfigError) as info:
        load_config(clever_path, [Override(key, value, "--set")])
    assert str(info.value).startswith(f"--set: {key}: ")
    assert words in str(info.value)


def test_unstable_vehicle_is_refused_before_any_sweep(clever_path):
    soft = load_config(clever_path, [Override("suspension.K_s", "100")])
    with pytest.raises(ModelError, match="no net roll stiffness"):
        vehicle_blocks(soft.vehicle, 10 / 3.6)


@pytest.mark.slow
def test_validate_command_exits_2_with_one_line_and_no_traceback(edited_file):
    path = edited_file(("  m: 408 kg ", "  m: -408 kg "))
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "validate", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "lateral.m" in lines[0] and str(path) in lines[0] and "Traceback" not in proc.stderr


def test_every_key_is_documented_and_in_the_bundled_file(clever_path):
    import dataclasses
    from pathlib import Path

    from tiltgain.params import SECTIONS

    doc = (Path(__file__).parents[1] / "docs" / "vehicle-file.md").read_text(encoding="utf-8")
    text = clever_path.read_text(encoding="utf-8")
    for section, cls in SECTIONS.items():
        assert f"\n{section}:" in text
        for f in dataclasses.fields(cls):
            assert f"`{section}.{f.name}`" in doc, f"{section}.{f.name} missing from the docs"


@pytest.mark.parametrize("text", ["[0.02 Hz, 5 Hz]", "0.02, 5", "0.02 Hz 5 Hz"])
def test_a_band_given_with_set_reads_as_the_file_writes_it(clever_path, text):
    """``--set sweep.plot_band=...`` takes the form the file uses, with or without brackets."""
    cfg = load_config(clever_path, [Override("sweep.plot_band", text)])
    assert cfg.sweep.plot_band == (0.02, 5.0)


MALFORMED = [  # (key, value): each is refused, in the file and with --set
    ("sweep.speeds", "10,,20 km/h"), ("sweep.speeds", ",10 km/h"),
    ("sweep.speeds", "10,20,km/h"), ("sweep.speeds", "10 20 km/h"),
    ("sweep.speeds", "10:120:1_0 km/h"), ("sweep.speeds", "١٠, 20 km/h"),
    ("lateral.m", "٤١٠ kg"), ("lateral.m", "４０８ kg"), ("lateral.m", "4_08 kg"),
    ("sweep.points_per_decade", "١٠٠"),
]


@pytest.mark.parametrize(("key", "value"), MALFORMED)
def test_malformed_numbers_and_lists_are_refused_naming_the_key(edited_file, clever_path,
                                                                key, value):
    """A list item left empty, two numbers without a comma, a digit of another script
    (float() takes '٤١٠' as 410) or a '_' in a number: exit 2 naming the key, never a value."""
    section, name = key.split(".")
    old = {"sweep.speeds": "  speeds: 10:120:10 km/h", "lateral.m": "  m: 408 kg ",
           "sweep.points_per_decade": "    value: 100\n"}[key]
    new = (f"    value: {value}\n" if key.endswith("decade")
           else f"  {name}: '{value}' ")
    path = edited_file((old, new))
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value).startswith(str(path)) and f" {key}: " in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_config(clever_path, [Override(key, value, "--set")])
    assert str(info.value).startswith(f"--set: {key}: ")


@pytest.mark.parametrize(("value", "speeds"), [
    ("10, 20 km/h", (10.0, 20.0)), ("10,20km/h", (10.0, 20.0)), ("30", (30.0,)),
    (" 10 : 30 : 10 km/h", (10.0, 20.0, 30.0)), ("1e1, 2.5E1 km/h", (10.0, 25.0))])
def test_well_formed_speed_lists_still_read(clever_path, value, speeds):
    cfg = load_config(clever_path, [Override("sweep.speeds", value, "--set")])
    assert cfg.sweep.speeds == speeds
