"""Read a study file (YAML) into a :class:`~tiltgain.design.sampling.StudySpec`.

::

    name: CLEVER, spread of the assumed values
    vehicle: ../clever.yaml            # base vehicle file, relative to this file
    method: sobol                      # grid | random | lhs | sobol
    samples: 10000                     # random methods
    seed: 11
    grid_points: 3                     # grid: levels per parameter
    parameters:
      lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}
      hydraulics.K_xv: {normal: [0.8 1/rad, 0.05 1/rad]}   # mean, standard deviation
    variants: [heavy.yaml, light.yaml]  # optional: whole vehicle files replacing the base
    checks:                            # optional: non-linear manoeuvres every vehicle runs
      - {manoeuvre: ../manoeuvres/step-ayd.yaml, speed: 30 km/h}            # its schedule
      - {manoeuvre: ../manoeuvres/severe-step.yaml, speed: 30 km/h, gain: 0.4 rad/rad}

Every value carries its parameter's unit, exactly as in the vehicle file. ``tiltgain sweep
CONFIG --robust STUDY.yaml`` (and ``check --robust``) uses CONFIG as the base vehicle, with its
overrides; a study that names a ``vehicle`` must name CONFIG's own file (the same file, however
the path is written), else it is an error naming the study file and ``vehicle``.
Every problem is a one-line ConfigError naming the file, line, key and problem.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path
from typing import Any

from ...argument_rules import STEERING_GAIN
from ...config import Config
from ...design.sampling import METHODS, Check, Distribution, StudySpec
from ...errors import ConfigError
from ...params import SECTIONS, SPEED_RANGE_KMH
from ...units import kmh_to_ms
from ..formats.text import csv_label
from .quantities import format_value, parse_quantity
from .vehicle_file import load_config
from .yaml_reader import read_yaml, referenced_file, shorten, where_in

__all__ = ["load_study", "study_files", "MAX_VEHICLES"]

MAX_VEHICLES = 10_000_000
KEYS = ("name", "vehicle", "method", "samples", "seed", "grid_points", "parameters", "variants",
        "checks")


def _field(key: str) -> dataclasses.Field[Any] | None:
    section, _, name = key.partition(".")
    if section not in SECTIONS or section == "sweep":
        return None
    for f in dataclasses.fields(SECTIONS[section]):
        if f.name == name and f.metadata.get("kind") in ("quantity", "number"):
            return f
    return None


def _int(data: Any, key: str, source: str, default: int, low: int, high: int) -> int:
    raw = data.get(key, default)
    if isinstance(raw, bool) or not isinstance(raw, int) or not low <= raw <= high:
        raise ConfigError(where_in(source, data, key), key,
                          f"must be a whole number from {low} to {high}, got {shorten(raw)}")
    return raw


def _distribution(key: str, raw: Any, where: str, method: str, points: int) -> Distribution:
    """The distribution of ``parameters.KEY``; every value its samples can take must be one
    the vehicle file accepts (``validate``'s range of the key): both ends of its support, and
    the values between them (a grid: its levels), so none falls in a range's hole."""
    f = _field(key)
    if f is None:
        raise ConfigError(where, f"parameters.{key}", "not a numeric vehicle parameter "
                          "(write section.key, e.g. lateral.sigma_f)")
    usage = "expected {uniform: [lo, hi]} or {normal: [mean, sd]}, each with the unit"
    if not isinstance(raw, dict) or len(raw) != 1:
        raise ConfigError(where, f"parameters.{key}", f"{usage}, got {shorten(raw)}")
    kind, pair = next(iter(raw.items()))
    if kind not in ("uniform", "normal") or not isinstance(pair, list) or len(pair) != 2:
        raise ConfigError(where, f"parameters.{key}", f"{usage}, got {shorten(raw)}")
    unit = f.metadata.get("unit", "")
    values = []
    for item in pair:
        if f.metadata["kind"] == "number":
            x, problem = parse_quantity(item, "", True)
        else:
            x, problem = parse_quantity(item, unit, False)
        if problem or x is None:
            raise ConfigError(where, f"parameters.{key}", problem or "expected a number")
        values.append(float(x))
    d = Distribution(kind, values[0], values[1])
    if kind == "uniform" and not values[0] < values[1]:
        raise ConfigError(where, f"parameters.{key}", "uniform needs lo < hi, got "
                          f"{format_value(values[0])} and {format_value(values[1])}")
    if kind == "normal" and not values[1] > 0:
        raise ConfigError(where, f"parameters.{key}", "normal needs a standard deviation > 0")
    bound = f.metadata["bound"]
    for end in d.support():
        problem = bound.violation(end, unit)
        if problem:
            raise ConfigError(where, f"parameters.{key}",
                              f"samples would reach {format_value(end)} {unit}".rstrip()
                              + f", but the value {problem}")
    if method == "grid":
        for i, level in enumerate(d.levels(points).tolist()):
            problem = bound.violation(level, unit)
            if problem:
                raise ConfigError(where, f"parameters.{key}", f"grid level {i + 1} of "
                                  f"{points} would be {format_value(level)} {unit}".rstrip()
                                  + f", but the value {problem}")
    elif not bound.spans(*d.support()):
        lo, hi = d.support()
        raise ConfigError(where, f"parameters.{key}", f"samples would take every value from "
                          f"{format_value(lo)} to {format_value(hi)} {unit}, but the value "
                          f"must be {bound.text} {unit}, nothing between (start the "
                          "distribution inside the range; 0 can be a grid level or a variant)")
    return d


def load_study(path: str | Path, base: Config | None = None) -> StudySpec:
    """Read and check a study file.

    Parameters
    ----------
    path : str or Path
    base : Config, optional
        The base vehicle (``sweep CONFIG --robust``); default: the file's ``vehicle`` key.
        Where both are given, ``vehicle`` must name the file ``base`` was read from.

    Returns
    -------
    StudySpec

    Raises
    ------
    ConfigError
    """
    source = str(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(source, "", "must be a mapping (name:, parameters:, ...)")
    for key in data:
        if key not in KEYS:
            raise ConfigError(where_in(source, data, key), key,
                              f"unknown key (expected: {', '.join(KEYS)})")
    here = Path(path).parent
    name = data.get("name", Path(path).stem)
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(where_in(source, data, "name"), "name", "must be a non-empty text")
    if base is None:
        if "vehicle" not in data:
            raise ConfigError(source, "vehicle", "missing (the base vehicle file, relative to "
                              "the study file)")
        base = load_config(referenced_file(where_in(source, data, "vehicle"), "vehicle",
                                           data["vehicle"], here))
    elif "vehicle" in data:
        _same_vehicle(where_in(source, data, "vehicle"), data["vehicle"], here, base)
    method = data.get("method", "sobol")
    if method not in METHODS:
        raise ConfigError(where_in(source, data, "method"), "method",
                          f"must be one of {', '.join(METHODS)}; got {shorten(method)}")
    samples = _int(data, "samples", source, 1000, 1, MAX_VEHICLES)
    seed = _int(data, "seed", source, 0, 0, 2 ** 32 - 1)
    points = _int(data, "grid_points", source, 3, 1, 1000)
    params_raw = data.get("parameters", {}) or {}
    if not isinstance(params_raw, dict):
        raise ConfigError(where_in(source, data, "parameters"), "parameters",
                          "must be a mapping of section.key: {uniform|normal: [a, b]}")
    parameters = {key: _distribution(key, raw, where_in(source, params_raw, key), method,
                                     points) for key, raw in params_raw.items()}
    variants_raw = data.get("variants", []) or []
    if not isinstance(variants_raw, list) or not all(isinstance(v, str) for v in variants_raw):
        raise ConfigError(where_in(source, data, "variants"), "variants",
                          "must be a list of vehicle file names")
    variants = []
    for v in variants_raw:
        cfg = load_config(referenced_file(where_in(source, data, "variants"), "variants", v,
                                          here))
        for what, a, b in (("actuator", cfg.vehicle.hydraulics.actuator,
                            base.vehicle.hydraulics.actuator),
                           ("steer demand law", cfg.vehicle.controller.steer_demand,
                            base.vehicle.controller.steer_demand)):
            if a != b:
                raise ConfigError(where_in(source, data, "variants"), "variants",
                                  f"{v}: its {what} '{a}' differs from the base vehicle's "
                                  f"'{b}'; one study runs one model")
        if cfg.sweep != base.sweep:   # every vehicle of a study is swept with the base's
            differ = [f.name for f in dataclasses.fields(cfg.sweep)
                      if getattr(cfg.sweep, f.name) != getattr(base.sweep, f.name)]
            raise ConfigError(where_in(source, data, "variants"), "variants",
                              f"{v}: its sweep settings differ from the base vehicle's "
                              f"({', '.join('sweep.' + d for d in differ[:4])}); a study "
                              "sweeps every vehicle with the base's: move them there")
        variants.append((csv_label(Path(v).stem), cfg))
    stems = [name for name, _ in variants]
    if len(set(stems)) < len(stems):   # one stem twice: label by the names given
        variants = [(name if stems.count(name) == 1
                     else csv_label(str(v)), cfg)
                    for (name, cfg), v in zip(variants, variants_raw, strict=True)]
    checks = _checks(data, source, here)
    _check_runs(checks, [("the base vehicle", base), *variants], where_in(source, data, "checks"))
    if not parameters and not variants:
        raise ConfigError(source, "parameters", "the study varies nothing: give parameters "
                          "or variants")
    n = (points ** len(parameters)) * max(len(variants), 1) if method == "grid" else samples
    if n > MAX_VEHICLES:
        raise ConfigError(where_in(source, data, "grid_points"), "grid_points",
                          f"the grid has {n} vehicles; at most {MAX_VEHICLES} are allowed")
    return StudySpec(name=" ".join(name.split()), base=base, parameters=parameters,
                     variants=tuple(variants), method=method, samples=samples, seed=seed,
                     grid_points=points, checks=checks, source=source)


def study_files(spec: StudySpec, label: str = "STUDY.yaml") -> tuple[tuple[str, str], ...]:
    """Every file a study read, each with what names it: the study file (``label``), its
    base vehicle file with the ``extends:`` chain (:meth:`~tiltgain.config.Config.files`),
    each variant's, and each check's manoeuvre file. What a command that writes an output
    folder must not replace (:func:`tiltgain.io.staging.check_out`)."""
    files = [(label, spec.source), *spec.base.files(f"{label}'s vehicle")]
    for _, cfg in spec.variants:
        files += cfg.files(f"{label}'s variant")
    files += [(f"{label}'s manoeuvre", c.manoeuvre.source) for c in spec.checks]
    return tuple(files)


def _same_vehicle(where: str, text: Any, here: Path, base: Config) -> None:
    """A study's ``vehicle`` beside a base given on the command line must name its file."""
    named = referenced_file(where, "vehicle", text, here)
    try:
        same = os.path.samefile(named, base.source)
    except (OSError, ValueError):
        same = False
    if not same:
        raise ConfigError(where, "vehicle", f"names {os.path.abspath(named)}, but the base "
                          f"vehicle given is {os.path.abspath(base.source)}: a study is run on "
                          "the vehicle it names (remove vehicle: to run it on any vehicle file)")


def _check_runs(checks: tuple[Check, ...], vehicles: list[tuple[str, Config]], where: str,
                ) -> None:
    """Each check's manoeuvre must fit every vehicle's integrator settings, as ``simulate``
    requires (:func:`~tiltgain.nonlinear.limits.check_run`: samples, steps, and 8 samples a
    period of its fastest frequency), before any vehicle is swept."""
    from ...nonlinear.limits import check_run

    for n, c in enumerate(checks):
        man = c.manoeuvre
        for label, cfg in vehicles:
            try:
                check_run(cfg.vehicle.nonlinear, man.duration, man.max_frequency(), man.source)
            except ConfigError as exc:
                raise ConfigError(where, f"checks[{n}]", f"{exc} (with {label}'s nonlinear "
                                  "settings)") from None


def _checks(data: Any, source: str, here: Path) -> tuple[Check, ...]:
    """The ``checks`` list: manoeuvre file, speed [km/h] and gain (default: the schedule)."""
    from .manoeuvre_file import load_manoeuvre

    raw = data.get("checks", []) or []
    where = where_in(source, data, "checks")
    usage = "expected a list of {manoeuvre: FILE, speed: 30 km/h, gain: 0.4 rad/rad|schedule}"
    if not isinstance(raw, list):
        raise ConfigError(where, "checks", usage)
    out = []
    for n, item in enumerate(raw):
        key = f"checks[{n}]"
        if not isinstance(item, dict) or "manoeuvre" not in item or "speed" not in item or \
                set(item) - {"manoeuvre", "speed", "gain"}:
            raise ConfigError(where, key, f"{usage}, got {shorten(item)}")
        man = load_manoeuvre(referenced_file(where, f"{key}.manoeuvre", item["manoeuvre"],
                                             here))
        kmh, problem = parse_quantity(item["speed"], "km/h", False)
        lo, hi = SPEED_RANGE_KMH
        if not problem and kmh is not None and not lo <= kmh <= hi:
            problem = f"must be in [{lo:g}, {hi:g}] km/h, got {format_value(kmh)} km/h"
        if problem or kmh is None:
            raise ConfigError(where, f"{key}.speed", problem or "expected a speed in km/h")
        gain = item.get("gain", "schedule")
        k: float | None = None
        if gain != "schedule":
            k, problem = parse_quantity(gain, "rad/rad", False)
            if not problem and k is not None and not STEERING_GAIN.contains(k):
                # the rule of --gain (tiltgain.argument_rules.steering_gain)
                problem = (f"must be {STEERING_GAIN.text} rad/rad (the range of sweep.k_max), "
                           f"got {format_value(k)} rad/rad")
            if problem or k is None:
                raise ConfigError(where, f"{key}.gain", problem or "expected a gain in rad/rad "
                                  "or 'schedule'")
        # letters, digits and _ only: the label ends the check's column names, which every
        # CSV reader keeps as written (numpy.genfromtxt drops - and .)
        stem = re.sub(r"[^A-Za-z0-9_]", "_", Path(item["manoeuvre"]).stem)[:40]
        label = f"{stem}_{kmh:g}kmh".replace(".", "p")
        if k is not None:
            label += f"_k{k:g}".replace(".", "p")     # k >= 0.001: no exponent
        out.append(Check(label=label, manoeuvre=man, speed=kmh_to_ms(kmh), gain=k))
    first: dict[str, int] = {}
    for n, c in enumerate(out):
        if c.label not in first:
            first[c.label] = n
            continue
        m = first[c.label]
        if out[m].key()[1:] == c.key()[1:]:
            problem = f"checks[{m}] and checks[{n}] are the same check twice"
        else:
            problem = (f"checks[{m}] and checks[{n}] would both be the columns of "
                       f"'{c.label}' (the manoeuvre file's name with every character "
                       "but letters, digits and _ written _, the speed and the gain to 6 "
                       "digits): rename one manoeuvre file, or make the speeds or gains "
                       "differ there")
        raise ConfigError(where, "checks", problem)
    return tuple(out)
