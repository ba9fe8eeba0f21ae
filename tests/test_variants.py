"""Variant files (``extends:``), the bundled variants and ``tiltgain show``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tiltgain.config import Override
from tiltgain.errors import ConfigError
from tiltgain.io.inputs.extends import read_vehicle_file
from tiltgain.io.inputs.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


VARIANTS = sorted((ROOT / "configs" / "variants").glob("*.yaml"))


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def base(tmp_path):
    """A copy of clever.yaml in tmp_path/base/clever.yaml."""
    return write(tmp_path / "base" / "clever.yaml", CLEVER.read_text(encoding="utf-8"))


def test_variant_changes_only_what_it_gives(base, tmp_path, clever):
    v = write(tmp_path / "v" / "a.yaml",
              "extends: ../base/clever.yaml\nlateral:\n  sigma_r: 0.3 m\n")
    cfg = load_config(v)
    assert cfg.vehicle.lateral.sigma_r == 0.3
    assert cfg.vehicle.lateral.sigma_f == clever.vehicle.lateral.sigma_f
    assert cfg.vehicle.cabin == clever.vehicle.cabin
    assert cfg.name == clever.name  # no name given: the base's
    # the value given plainly is no longer assumed; the base's other assumptions stay
    assert "lateral.sigma_r" not in cfg.assumptions
    assert "lateral.sigma_f" in cfg.assumptions
    assert cfg.chain == (str(v), str(base))
    assert cfg.origins["lateral.sigma_r"] == str(v)
    assert cfg.origins["lateral.a"] == str(base)
    # the digest is that of the vehicle file's values, chain merged: the same as a standalone
    # file with the same content, whatever the chain
    import yaml

    data = yaml.safe_load(CLEVER.read_text(encoding="utf-8"))
    data["lateral"]["sigma_r"] = "0.3 m"
    standalone = write(tmp_path / "standalone.yaml", yaml.safe_dump(data, sort_keys=False))
    assert cfg.digest() == load_config(standalone).digest()
    # the base with the same value given by --set uses the same values (resolved digest), but
    # its digest is the base file's, the override recorded beside it
    same = load_config(CLEVER, [Override("lateral.sigma_r", "0.3 m")])
    assert cfg.resolved_digest() == same.resolved_digest() == cfg.digest()
    assert same.digest() == clever.digest() != cfg.digest()
    assert same.overrides == {"lateral.sigma_r": "0.3 m"} and cfg.overrides == {}


def test_variant_that_changes_nothing_has_the_base_digest(base, tmp_path, clever):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\n")
    assert load_config(v).digest() == clever.digest()


def test_chain_of_three(base, tmp_path):
    mid = write(tmp_path / "mid" / "mid.yaml",
                "extends: ../base/clever.yaml\nname: mid\nlateral:\n  sigma_r: 0.3 m\n"
                "cabin:\n  m_c: 260 kg\n")
    top = write(tmp_path / "top.yaml", "extends: mid/mid.yaml\nname: top\ncabin:\n  m_c: 270 kg\n")
    cfg = load_config(top)
    assert cfg.name == "top"
    assert cfg.vehicle.lateral.sigma_r == 0.3
    assert cfg.vehicle.cabin.m_c == 270
    assert cfg.chain == (str(top), str(mid), str(base))
    assert cfg.origins["cabin.m_c"] == str(top)
    assert cfg.origins["lateral.sigma_r"] == str(mid)
    assert cfg.origins["cabin.h_c"] == str(base)
    assert cfg.origins["name"] == str(top)


def test_error_in_a_base_value_names_the_base_file_and_line(tmp_path, edited_file):
    bad = edited_file(("m_c: 250 kg", "m_c: -250 kg"), name="clever.yaml")
    v = write(tmp_path / "v.yaml", "extends: clever.yaml\nlateral:\n  sigma_r: 0.3 m\n")
    with pytest.raises(ConfigError) as err:
        load_config(v)
    line = next(i for i, t in enumerate(bad.read_text().splitlines(), 1) if "m_c:" in t)
    assert err.value.source == f"{bad}:{line}"
    assert err.value.key == "cabin.m_c"


def test_error_in_a_variant_value_names_the_variant_and_line(base, tmp_path):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\n\nlateral:\n  sigma_r: -1 m\n")
    with pytest.raises(ConfigError) as err:
        load_config(v)
    assert err.value.source == f"{v}:4"
    assert err.value.key == "lateral.sigma_r"


def test_cycle_is_refused_naming_file_line_and_chain(tmp_path):
    a = tmp_path / "a.yaml"
    b = tmp_path / "sub" / "b.yaml"
    write(a, "# a\nextends: sub/b.yaml\n")
    write(b, "extends: ../a.yaml\n")
    with pytest.raises(ConfigError) as err:
        load_config(a)
    assert err.value.source == f"{b}:1"
    assert err.value.key == "extends"
    assert f"cycle: {a} -> {b} -> {a}" in str(err.value)


def test_file_extending_itself_is_a_cycle(tmp_path):
    a = write(tmp_path / "a.yaml", "extends: a.yaml\n")
    with pytest.raises(ConfigError, match="cycle"):
        load_config(a)


def test_missing_base_is_refused(tmp_path):
    v = write(tmp_path / "v.yaml", "name: x\nextends: nowhere.yaml\n")
    with pytest.raises(ConfigError) as err:
        load_config(v)
    assert err.value.source == f"{v}:2"
    assert "does not exist" in str(err.value)
    assert f"chain: {v} -> {tmp_path / 'nowhere.yaml'}" in str(err.value)


def test_key_the_base_does_not_have_is_refused(base, tmp_path):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\nlateral:\n  sigma_x: 1 m\n")
    with pytest.raises(ConfigError) as err:
        load_config(v)
    assert err.value.source == f"{v}:3"
    assert err.value.key == "lateral.sigma_x"
    assert f"chain: {v} -> {base}" in str(err.value)


def test_section_the_base_does_not_have_is_refused(base, tmp_path):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\ntrailer:\n  m: 1 kg\n")
    with pytest.raises(ConfigError) as err:
        load_config(v)
    assert err.value.source == f"{v}:2"
    assert "no such section" in str(err.value)


@pytest.mark.parametrize("text", ["extends: 3\n", "extends: ''\n", "extends: [a, b]\n"])
def test_bad_extends_value(tmp_path, text):
    v = write(tmp_path / "v.yaml", text)
    with pytest.raises(ConfigError, match="extends"):
        load_config(v)


def test_override_of_unknown_key_on_a_variant(base, tmp_path):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\n")
    with pytest.raises(ConfigError) as err:
        load_config(v, [Override("lateral.nope", "1")])
    assert err.value.key == "lateral.nope"
    assert err.value.source == "--set"


def test_override_on_a_variant_wins_and_is_recorded(base, tmp_path):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\nlateral:\n  sigma_r: 0.3 m\n")
    cfg = load_config(v, [Override("lateral.sigma_r", "0.5")])
    assert cfg.vehicle.lateral.sigma_r == 0.5
    assert cfg.origins["lateral.sigma_r"] == "--set"


def test_resolved_file_remembers_lines(base, tmp_path):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\n\ncabin:\n  m_c: 260 kg\n")
    resolved = read_vehicle_file(v)
    assert resolved.where("cabin.m_c") == (str(v), 4)
    file, line = resolved.where("cabin.h_c")
    assert file == str(base)
    assert "h_c:" in base.read_text().splitlines()[line - 1]


# --------------------------------------------------------------------------------------------
# The bundled variants.


def test_bundled_variants_exist_and_validate():
    names = {p.stem for p in VARIANTS}
    assert {"heavier-driver", "rear-tyres", "softer-rear-suspension", "slower-valve",
            "neutral-rear-steer"} <= names
    base = load_config(CLEVER)
    for path in VARIANTS:
        cfg = load_config(path)
        assert cfg.chain[-1] == str(ROOT / "configs" / "clever.yaml")
        changed = [k for k, f in cfg.origins.items() if f == str(path) and k != "name"]
        assert changed, path
        # every value a variant changes is marked as an assumption (none is in Table 1)
        assert all(k in cfg.assumptions for k in changed), path
        assert cfg.digest() != base.digest()
        text = path.read_text(encoding="utf-8")
        assert "What changes" in text and "Why try it" in text


def test_neutral_rear_steer_makes_the_understeer_gradient_zero():
    from tiltgain.linear.lateral_dynamics import understeer_gradient

    cfg = load_config(ROOT / "configs" / "variants" / "neutral-rear-steer.yaml")
    lat, ctl, g = cfg.vehicle.lateral, cfg.vehicle.controller, cfg.vehicle.model.g
    total = understeer_gradient(lat) + (lat.K_delta_r - lat.C_theta_f / lat.C_alpha_f) * (
        ctl.K_theta / g)
    assert abs(total) < 5.1e-7  # Kdr printed to 5 decimals: |dKdr| <= 5e-6, times Ktheta/g
    # independent check through the whole linear model: the kinematic law of eq 6 then gives
    # ay = ayd in the steady state at every speed (to the rounding of Kdr: the gradient left
    # is `total`; the tilt follows the demand, theta = Ktheta ayd/g, so
    # ay/ayd = (L/V^2 - (Kdr - Ctf/Caf) Ktheta/g) / (L/V^2 + Kus))
    import numpy as np

    from tiltgain.linear.closed_loop import vehicle_response

    # the closed form is the paper's rigid servo (eq 57): under coupled the valve's Kc droops
    # the tilt in a steady turn (docs/tilt-loop.md)
    kin = load_config(ROOT / "configs" / "variants" / "neutral-rear-steer.yaml",
                      [Override("controller.steer_demand", "kinematic"),
                       Override("hydraulics.actuator", "first-order")])
    for kmh in (10, 57, 120):
        r = vehicle_response(kin.vehicle, kmh / 3.6, np.array([0.1]))
        kinematic = lat.L / (kmh / 3.6) ** 2
        tilt = (lat.K_delta_r - lat.C_theta_f / lat.C_alpha_f) * ctl.K_theta / g
        expected = (kinematic - tilt) / (kinematic + understeer_gradient(lat))
        assert r.ay_steady == pytest.approx(expected, rel=1e-9)
        assert r.ay_steady == pytest.approx(1.0, abs=3e-4)


def test_json_output_records_the_chain(tmp_path):
    from tiltgain.design.sweep import sweep
    from tiltgain.io.formats.schedule_files import schedule_json

    path = ROOT / "configs" / "variants" / "rear-tyres.yaml"
    cfg = load_config(path, [Override("sweep.speeds", "30 km/h")])
    doc = json.loads(schedule_json(sweep(cfg)))
    assert doc["chain"] == ["rear-tyres.yaml", "../clever.yaml"]
    assert doc["config_sha256"] == cfg.digest()


# --------------------------------------------------------------------------------------------
# tiltgain show


def _show(*args):
    from typer.testing import CliRunner

    from tiltgain.cli.app import app

    return CliRunner().invoke(app, ["show", *[str(a) for a in args]])


def test_show_gives_every_value_with_its_origin(base, tmp_path):
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\nname: v\n\ncabin:\n"
              "  m_c: {value: 260 kg, assumed: a guess}\n")
    result = _show(v, "--set", "lateral.sigma_r=0.3")
    assert result.exit_code == 0, result.output
    lines = {line.split(":")[0].strip(): line for line in result.output.splitlines()
             if not line.startswith("#")}
    assert f"# chain: {v} -> {base}" in result.output
    assert lines["m_c"].endswith(f"# {v}:5; assumed")
    assert "260 kg" in lines["m_c"]
    assert lines["sigma_r"].endswith("# --set")
    assert "0.3 m" in lines["sigma_r"]
    h_line = next(i for i, t in enumerate(base.read_text().splitlines(), 1)
                  if t.strip().startswith("h_c:"))
    assert lines["h_c"].endswith(f"# {base}:{h_line}")               # Table 1: not assumed
    assert lines["sigma_f"].endswith("; assumed")                      # from the base, assumed
    assert lines["name"].endswith(f"# {v}:2")
    cfg = load_config(v, [Override("lateral.sigma_r", "0.3")])
    for key in cfg.assumptions:
        assert lines[key.split(".")[1]].endswith("; assumed"), key


def test_show_output_is_a_vehicle_file_with_the_same_digest(tmp_path):
    path = ROOT / "configs" / "variants" / "heavier-driver.yaml"
    result = _show(path, "--speeds", "10:30:10")
    assert result.exit_code == 0, result.output
    flat = write(tmp_path / "flat.yaml", result.output)
    original = load_config(path, [Override("sweep.speeds", "10:30:10")])
    again = load_config(flat)
    # the output holds the values used (the overrides baked in): read back, its digest is the
    # run's resolved digest, and every value is the same
    assert again.resolved() == original.resolved()
    assert again.digest() == again.resolved_digest() == original.resolved_digest()
    assert again.overrides == {}
    assert again.assumptions == original.assumptions
    # the header names the vehicle file's digest with the overrides, and the resolved digest
    assert f"config sha256 {original.digest()}" in result.output
    assert "overrides sweep.speeds=10:30:10" in result.output
    assert f"resolved sha256 {original.resolved_digest()}" in result.output


@pytest.mark.parametrize("name", ["clever", "heavier-driver", "rear-tyres", "slower-valve",
                                  "softer-rear-suspension", "neutral-rear-steer"])
@pytest.mark.slow
def test_show_output_without_overrides_has_the_file_digest(tmp_path, name):
    path = ROOT / "configs" / (f"{name}.yaml" if name == "clever" else f"variants/{name}.yaml")
    result = _show(path)
    assert result.exit_code == 0, result.output
    again = load_config(write(tmp_path / "flat.yaml", result.output))
    original = load_config(path)
    assert again.digest() == original.digest()
    assert again.resolved() == original.resolved()
    assert "resolved sha256" not in result.output


def test_show_writes_overridden_values_exactly(tmp_path):
    # %g would print 0.123457 and 0.0123457: the re-read values and digest would differ
    result = _show(CLEVER, "--set", "lateral.sigma_r=0.123456789",
                   "--set", "sweep.band=0.0123456789,2", "--speeds", "10,33.3333333333,50")
    assert result.exit_code == 0, result.output
    again = load_config(write(tmp_path / "flat.yaml", result.output))
    original = load_config(CLEVER, [Override("lateral.sigma_r", "0.123456789"),
                                    Override("sweep.band", "0.0123456789,2"),
                                    Override("sweep.speeds", "10,33.3333333333,50")])
    assert again.vehicle.lateral.sigma_r == 0.123456789
    assert again.sweep.band[0] == 0.0123456789
    assert again.resolved() == original.resolved()
    assert again.digest() == original.resolved_digest()


def test_show_bad_file_is_exit_2(tmp_path):
    v = write(tmp_path / "v.yaml", "extends: missing.yaml\n")
    result = _show(v)
    assert result.exit_code == 2


def _line_of(path: Path, start: str) -> int:
    return next(n for n, line in enumerate(path.read_text().splitlines(), 1)
                if line.startswith(start))


def test_a_cross_check_a_variant_breaks_names_the_variants_line(base, tmp_path, cli):
    """lateral.a set in the variant, L and b in the base: the error is at the variant's line
    of a, and says where L and b were set."""
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\nname: v\n\nlateral:\n  a: 1.7 m\n")
    with pytest.raises(ConfigError) as info:
        load_config(v)
    assert info.value.source == f"{v}:5" and info.value.key == "lateral.a"
    assert f"lateral.L at {base}:{_line_of(base, '  L: ')}" in info.value.problem
    assert f"lateral.b at {base}:{_line_of(base, '  b: ')}" in info.value.problem
    assert "must equal a + b = 2.54 m" in info.value.problem
    result = cli("validate", v)
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.startswith("tiltgain:")]
    assert len(lines) == 1 and lines[0].startswith(f"tiltgain: error: {v}:5: lateral.a: ")


def test_a_cross_check_of_two_files_names_both_lines(base, tmp_path):
    """The reported key set in the variant: its line, and the base's line of the other."""
    v = write(tmp_path / "v.yaml", "extends: base/clever.yaml\ncabin:\n  m_c: 500 kg\n")
    with pytest.raises(ConfigError) as info:
        load_config(v)
    assert info.value.source == f"{v}:3" and info.value.key == "cabin.m_c"
    assert info.value.problem.endswith(f"(lateral.m at {base}:{_line_of(base, '  m: ')})")


def test_a_cross_check_through_a_chain_names_the_file_that_set_last(base, tmp_path):
    """mid sets a and b, top sets L: the error is at top's L and names mid's lines."""
    mid = write(tmp_path / "mid" / "mid.yaml",
                "extends: ../base/clever.yaml\nlateral:\n  a: 1.7 m\n  b: 0.84 m\n")
    top = write(tmp_path / "top.yaml", "extends: mid/mid.yaml\nlateral:\n  L: 2.4 m\n")
    with pytest.raises(ConfigError) as info:
        load_config(top)
    assert info.value.source == f"{top}:3" and info.value.key == "lateral.L"
    assert info.value.problem.endswith(f"(lateral.a at {mid}:3, lateral.b at {mid}:4)")
    with pytest.raises(ConfigError) as info:      # the option is set last of all
        load_config(top, [Override("lateral.b", "0.9")])
    assert info.value.source == "--set" and info.value.key == "lateral.b"
    assert f"lateral.L at {top}:3" in info.value.problem


def test_a_cross_check_within_one_file_names_its_key(base):
    text = base.read_text().replace("  L: 2.4 m", "  L: 3.0 m")
    base.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(base)
    assert info.value.source == f"{base}:{_line_of(base, '  L: ')}"
    assert info.value.key == "lateral.L" and " at " not in info.value.problem


def test_each_cross_check_reads_the_keys_it_names():
    """A check's ``reads`` are the keys its test reads (and its reported key among them)."""
    from tiltgain.vehicle_checks import CROSS_CHECKS, KEYS, vehicle_values

    values = vehicle_values(load_config(CLEVER).vehicle)

    class Recording(dict):
        def __getitem__(self, key):
            seen.add(key)
            return super().__getitem__(key)

    for check in CROSS_CHECKS:
        seen: set[str] = set()
        check.fails(Recording(values))
        check.problem(Recording(values))
        assert seen == set(check.reads) and check.reads[0] == check.key, check.name
    assert set(KEYS) == {k for c in CROSS_CHECKS for k in c.reads}
