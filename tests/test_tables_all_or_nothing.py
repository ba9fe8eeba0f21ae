"""`tiltgain tables --update` is all or nothing for a bad vehicle file and a model failure.

Exit 2 (bad input) and exit 3 (a model failure) mean nothing was written: every vehicle file is
validated before any table is designed, and every vehicle's tables are computed before any
is written (docs/ci.md, "By hand").
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tiltgain.errors import ModelError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def two_vehicles(tmp_path, monkeypatch, cli) -> Path:
    """a/x.yaml (name X) and c/y.yaml (name Y), each extending clever.yaml on two speeds,
    with their tables written once; the current folder."""
    monkeypatch.chdir(tmp_path)
    for folder, name, speeds in (("a", "x", "30,60"), ("c", "y", "30,70")):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / f"{name}.yaml").write_text(
            f"extends: {ROOT / 'configs' / 'clever.yaml'}\nname: {name.upper()}\n"
            f"sweep:\n  speeds: {speeds} km/h\n", encoding="utf-8")
    result = cli("tables", "--vehicles", "a/*.yaml", "--vehicles", "c/*.yaml", "--update", "-q")
    assert result.exit_code == 0, result.output
    return tmp_path


def _tables(repo: Path) -> dict[str, bytes]:
    return {str(p.relative_to(repo)): p.read_bytes()
            for p in sorted((repo / "tables").rglob("*")) if p.is_file()}


def test_a_bad_vehicle_file_after_a_changed_one_writes_nothing(two_vehicles, cli):
    before = _tables(two_vehicles)
    x = two_vehicles / "a" / "x.yaml"
    x.write_text(x.read_text(encoding="utf-8").replace("30,60", "30,65"), encoding="utf-8")
    with open(two_vehicles / "c" / "y.yaml", "a", encoding="utf-8") as fh:
        fh.write("lateral:\n  m: -5 kg\n")
    result = cli("tables", "--vehicles", "a/*.yaml", "--vehicles", "c/*.yaml", "--update")
    assert result.exit_code == 2, result.output
    assert result.output == ("tiltgain: error: c/y.yaml:6: lateral.m: must be in [10, 1e4] "
                             "kg, got -5 kg\n")
    assert _tables(two_vehicles) == before


def test_a_model_failure_of_a_later_vehicle_writes_nothing(two_vehicles, cli, monkeypatch):
    import tiltgain.workflows.sweep as sweep_workflow

    before = _tables(two_vehicles)
    for name in ("x", "y"):                  # both changed: both would be rewritten
        path = two_vehicles / ("a" if name == "x" else "c") / f"{name}.yaml"
        path.write_text(path.read_text(encoding="utf-8").replace("30,", "35,"),
                        encoding="utf-8")
    design = sweep_workflow.design_schedule

    def failing(config, *args, **kwargs):
        if config.name == "Y":
            raise ModelError("Y: the model fails at 35 km/h")
        return design(config, *args, **kwargs)

    monkeypatch.setattr(sweep_workflow, "design_schedule", failing)
    result = cli("tables", "--vehicles", "a/*.yaml", "--vehicles", "c/*.yaml", "--update")
    assert result.exit_code == 3, result.output
    assert result.output.splitlines() == ["tiltgain: error: Y: the model fails at 35 km/h"]
    assert _tables(two_vehicles) == before
    monkeypatch.setattr(sweep_workflow, "design_schedule", design)
    result = cli("tables", "--vehicles", "a/*.yaml", "--vehicles", "c/*.yaml", "--update")
    assert result.exit_code == 0, result.output
    assert result.output.splitlines() == ["tables/x: updated 4 files from a/x.yaml",
                                          "tables/y: updated 4 files from c/y.yaml"]
    assert _tables(two_vehicles) != before
