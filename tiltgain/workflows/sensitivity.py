"""Elasticities of the scheduled gain (the gain the table holds) to every vehicle parameter,
written out.

:func:`write_sensitivity` is what ``tiltgain sensitivity`` runs: the elasticities from the
exact solver (:func:`tiltgain.design.sensitivity.sensitivity`), then sensitivity.csv,
sensitivity.json and a heat-map published together.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..config import Config, Override
from ..design.sensitivity import Sensitivity
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from .arguments import check_count
from .progress import ProgressCallback

__all__ = ["SensitivityRun", "write_sensitivity", "consistent_keys"]

PLOT_ROWS = 25
"""Fewest parameters the heat-map shows (more when the caller asks for more)."""


@dataclass(frozen=True)
class SensitivityRun:
    """What :func:`write_sensitivity` did: the configuration, the elasticities, the output
    folder, the names of the files written, and the parameters left out because a
    perturbed vehicle is not a vehicle (:func:`consistent_keys`)."""

    config: Config
    sensitivity: Sensitivity
    out: Path
    written: tuple[str, ...]
    left_out: tuple[str, ...] = ()


def write_sensitivity(config: str | Path, out: str | Path, *,
                      overrides: Sequence[Override] = (), plots: bool = True,
                      top: int = 15, progress: ProgressCallback | None = None
                      ) -> SensitivityRun:
    """Elasticity of Kδθ to every numeric parameter at every speed, into ``out``.

    Parameters
    ----------
    config : str or Path
        The vehicle file.
    out : str or Path
        The output folder (checked first, replaced as a whole).
    overrides : sequence of Override
    plots : bool
        Write sensitivity.png (a heat-map) too.
    top : int
        Parameters the heat-map shows at least (it shows at least :data:`PLOT_ROWS`): a whole
        number >= 1, as ``--top``.
    progress : callable, optional
        Called as ``progress(1, 2, "elasticities ...")`` before the one batch of perturbed
        vehicles, ``progress(2, 2, "drawing sensitivity.png")`` before the plot.
    """
    from ..design.sensitivity import sensitivity
    from ..io.reports.sensitivity_tables import sensitivity_outputs

    top = check_count(top, "top", 1)
    cfg = load_config(config, overrides)
    out = check_out(out, reads=cfg.files("CONFIG"))
    keys, left_out, failed = consistent_keys(cfg)
    if progress is not None:
        progress(1, 2 if plots else 1, f"elasticities of {len(keys)} parameters at "
                 f"{len(cfg.sweep.speeds_ms)} speeds ({4 * len(keys) + 1} vehicles)")
    sens = sensitivity(cfg, keys=keys)
    names = []
    with staged_output(out) as stage:
        for name, text in sensitivity_outputs(sens, left_out=failed):
            write_text(stage / name, text)
            names.append(name)
        if plots:
            from ..plots import save, sensitivity_figure

            if progress is not None:
                progress(2, 2, "drawing sensitivity.png")
            save(sensitivity_figure(sens, top=max(top, PLOT_ROWS)), stage / "sensitivity.png")
            names.append("sensitivity.png")
    return SensitivityRun(cfg, sens, out, tuple(names), left_out)


def consistent_keys(config: Config) -> tuple[tuple[str, ...], tuple[str, ...], dict[str, str]]:
    """The parameters whose perturbed vehicles are all vehicles, notes on the others, and
    the others with the name of the check their perturbed vehicle fails (what
    sensitivity.json and its sidecar record as ``left_out``).

    Each elasticity is computed from the vehicle with one value changed by the relative
    steps of :data:`~tiltgain.design.sensitivity.STEPS` (p·(1 ± h)). A perturbed vehicle that
    the vehicle file would refuse is not a vehicle, so that parameter gets no elasticity: it is
    left out of the tables, and a note says why: the perturbed value is outside the key's
    range (``validate``'s :class:`~tiltgain.params.Bound`: a value at the end of its range,
    such as ``suspension.K_s: 1e7 N/m``; recorded as ``range``), or the vehicle fails a
    cross-check (:mod:`tiltgain.vehicle_checks`: a file with a + b at the edge of L, m_c just
    below m; recorded by the check's name).

    Returns
    -------
    (keys, notes, left_out)
    """
    from ..design.sensitivity import STEPS
    from ..linear.param_set import numeric_keys
    from ..params import SECTIONS
    from ..vehicle_checks import CROSS_CHECKS, KEYS, failed_check, vehicle_values

    values = vehicle_values(config.vehicle)
    fields = {f"{section}.{f.name}": f.metadata for section, cls in SECTIONS.items()
              for f in dataclasses.fields(cls)}
    keep, notes, failed = [], [], {}
    for key in numeric_keys():
        bad = None
        value = vehicle_values(config.vehicle, (key,))[key]
        bound, unit = fields[key]["bound"], fields[key].get("unit", "")
        outside = [(sign * h, value * (1.0 + sign * h)) for h in STEPS for sign in (1.0, -1.0)
                   if not bound.contains(value * (1.0 + sign * h))]
        if outside:
            step, moved_value = outside[0]
            failed[key] = "range"
            notes.append(f"{key}: left out: the vehicle with {key} x (1 "
                         f"{'+' if step > 0 else '-'} {abs(step):g}) has {key} = "
                         f"{moved_value:.6g} {unit}, outside its range {bound.text} {unit}"
                         .rstrip() + ", so it is not a vehicle and there is no elasticity")
            continue
        if key in KEYS:
            for h in STEPS:
                for sign in (1.0, -1.0):
                    moved = {**values, key: values[key] * (1.0 + sign * h)}
                    i = int(failed_check(moved))
                    if i >= 0 and bad is None:
                        bad = (sign * h, CROSS_CHECKS[i])
        if bad is None:
            keep.append(key)
        else:
            step, check = bad
            failed[key] = check.name
            notes.append(f"{key}: left out: the vehicle with {key} x (1 {'+' if step > 0 else '-'}"
                         f" {abs(step):g}) fails the vehicle check {check.name} ({check.key}), "
                         "so it is not a vehicle and there is no elasticity")
    return tuple(keep), tuple(notes), failed
