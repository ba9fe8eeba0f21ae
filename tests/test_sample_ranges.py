"""Study samples and sensitivity perturbations meet each key's range, as ``validate`` does.

docs/scale.md: every sampled vehicle is checked as ``validate`` checks a file. The study file
refuses (exit 2) a distribution whose values would leave the key's range
(:class:`tiltgain.params.Bound`, the rule ``validate`` applies): its ends, and for the random
methods every value between them (``lateral.sigma_f`` must be 0 or in [0.001, 5] m: a uniform
from 0 to 1 mm lies in the hole), for a grid its levels. ``sensitivity`` leaves out a parameter
whose perturbed value leaves its range, with a note, as it does one that fails a cross-check.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tiltgain.design.sampling import Distribution, sample
from tiltgain.io.inputs.study_file import load_study
from tiltgain.params import between

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


def _study(tmp_path: Path, method: str, distribution: str, extra: str = "") -> Path:
    path = tmp_path / f"{method}.yaml"
    path.write_text(f"name: t\nvehicle: {CLEVER}\nmethod: {method}\n{extra}seed: 1\n"
                    f"parameters:\n  lateral.sigma_f: {distribution}\n", encoding="utf-8")
    return path


HOLE = ("parameters.lateral.sigma_f: samples would take every value from 0 to 0.001 m, but "
        "the value must be 0 or in [0.001, 5] m, nothing between (start the distribution "
        "inside the range; 0 can be a grid level or a variant)")


@pytest.mark.parametrize("method", ["random", "lhs", "sobol"])
def test_a_distribution_across_a_hole_of_the_range_is_refused(cli, tmp_path, method):
    study = _study(tmp_path, method, "{uniform: [0 m, 0.001 m]}", "samples: 200\n")
    result = cli("study", study, "--out", tmp_path / "out", "--no-cache", "--jobs", "1", "-q")
    assert result.exit_code == 2, result.output
    assert result.output == f"tiltgain: error: {study}:7: {HOLE}\n"
    assert not (tmp_path / "out").exists()
    result = cli("sweep", CLEVER, "--robust", study, "--out", tmp_path / "r", "--no-plots", "-q")
    assert result.exit_code == 2, result.output
    assert result.output == f"tiltgain: error: {study}:7: {HOLE}\n"


def test_a_grid_level_in_the_hole_is_refused_and_levels_outside_it_are_not(cli, tmp_path):
    study = _study(tmp_path, "grid", "{uniform: [0 m, 0.001 m]}", "grid_points: 3\n")
    result = cli("study", study, "--out", tmp_path / "out", "--no-cache", "--jobs", "1", "-q")
    assert result.exit_code == 2, result.output
    assert result.output == (f"tiltgain: error: {study}:7: parameters.lateral.sigma_f: grid "
                             "level 2 of 3 would be 0.0005 m, but the value must be 0 or in "
                             "[0.001, 5] m, got 0.0005 m\n")
    study.write_text(study.read_text(encoding="utf-8").replace("grid_points: 3",
                                                               "grid_points: 2"))
    spec = load_study(study)
    assert sample(spec).values[:, 0].tolist() == [0.0, 0.001]


def test_a_distribution_inside_the_range_is_sampled_inside_it(tmp_path):
    spec = load_study(_study(tmp_path, "random", "{uniform: [0.001 m, 0.25 m]}",
                             "samples: 5000\n"))
    values = sample(spec).values[:, 0]
    bound = between(0.001, 5, zero=True)
    assert all(bound.contains(x) for x in values.tolist())
    # the ends of a support are never passed, not even by a rounding of the inverse CDF
    d = Distribution("normal", 0.2, 0.01)
    x = d.from_unit(np.array([0.0, 1.0 - 2 ** -53]))
    lo, hi = d.support()
    assert lo <= x.min() and x.max() <= hi


def test_sensitivity_leaves_out_a_perturbation_outside_the_range(cli, tmp_path):
    out = tmp_path / "sens"
    result = cli("sensitivity", CLEVER, "--set", "suspension.K_s=1e7", "--out", out,
                 "--no-plots")
    assert result.exit_code == 0, result.output
    assert ("note: suspension.K_s: left out: the vehicle with suspension.K_s x (1 + 0.001) has "
            "suspension.K_s = 1.001e+07 N/m, outside its range in [100, 1e7] N/m, so it is not "
            "a vehicle and there is no elasticity") in result.output.splitlines()
    doc = json.loads((out / "sensitivity.json").read_text(encoding="utf-8"))
    assert doc["left_out"]["suspension.K_s"] == "range"
    assert "suspension.K_s" not in (out / "sensitivity.csv").read_text(encoding="utf-8")
