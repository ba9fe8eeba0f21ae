"""Elasticities of the scheduled gain to every vehicle parameter, written out.

:func:`write_sensitivity` is what ``tiltgain sensitivity`` runs: the elasticities from the
exact solver (:func:`tiltgain.design.sensitivity.sensitivity`), then sensitivity.csv,
sensitivity.json and a heat-map published together.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..config import Config, Override
from ..design.sensitivity import Sensitivity
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from .progress import ProgressCallback

__all__ = ["SensitivityRun", "write_sensitivity"]

PLOT_ROWS = 25
"""Fewest parameters the heat-map shows (more when the caller asks for more)."""


@dataclass(frozen=True)
class SensitivityRun:
    """What :func:`write_sensitivity` did: the configuration, the elasticities, the output
    folder and the names of the files written."""

    config: Config
    sensitivity: Sensitivity
    out: Path
    written: tuple[str, ...]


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
        Parameters the heat-map shows at least (it shows at least :data:`PLOT_ROWS`).
    progress : callable, optional
        Called as ``progress(1, 2, "elasticities ...")`` before the one batch of perturbed
        vehicles, ``progress(2, 2, "drawing sensitivity.png")`` before the plot.
    """
    from ..design.sensitivity import sensitivity
    from ..io.reports.sensitivity_tables import sensitivity_outputs

    out = check_out(out)
    cfg = load_config(config, overrides)
    if progress is not None:
        from ..linear.param_set import numeric_keys

        progress(1, 2 if plots else 1, f"elasticities of {len(numeric_keys())} parameters at "
                 f"{len(cfg.sweep.speeds_ms)} speeds ({4 * len(numeric_keys()) + 1} vehicles)")
    sens = sensitivity(cfg)
    names = []
    with staged_output(out) as stage:
        for name, text in sensitivity_outputs(sens):
            write_text(stage / name, text)
            names.append(name)
        if plots:
            from ..plots import save, sensitivity_figure

            if progress is not None:
                progress(2, 2, "drawing sensitivity.png")
            save(sensitivity_figure(sens, top=max(top, PLOT_ROWS)), stage / "sensitivity.png")
            names.append("sensitivity.png")
    return SensitivityRun(cfg, sens, out, tuple(names))
