"""Figures: drawing only, every function takes data computed elsewhere.

One module per kind of figure: :mod:`.schedule` (the sweep's schedule and Bode diagrams),
:mod:`.nonlinear` (manoeuvres and the model comparison), :mod:`.studies` (variants,
sensitivity, studies); :mod:`._canvas` holds the canvas and the PNG writers, :mod:`.worker`
the child process that draws while the parent computes. matplotlib is imported only when a
figure is drawn, through its object API with the Agg canvas; no pyplot, no global state.
Importing this package imports nothing (not even numpy): each name is loaded from its module
when first asked for, so that :mod:`.worker` can start its child before the parent's imports.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._canvas import PngWriter, save, save_figures
    from .nonlinear import (
        chirp_figure,
        fit_figure,
        linearise_figure,
        simulation_figure,
        tilt_fit_figure,
    )
    from .schedule import (
        bode_figure,
        bode_figures,
        save_bode_series,
        schedule_figure,
        submit_sweep_figures,
    )
    from .studies import (
        checks_figure,
        sensitivity_figure,
        study_figure,
        variants_dfz_figure,
        variants_gain_figure,
    )

_WHERE = {
    "PngWriter": "_canvas", "save": "_canvas", "save_figures": "_canvas",
    "schedule_figure": "schedule", "bode_figure": "schedule", "bode_figures": "schedule",
    "save_bode_series": "schedule", "submit_sweep_figures": "schedule",
    "simulation_figure": "nonlinear", "chirp_figure": "nonlinear",
    "tilt_fit_figure": "nonlinear", "fit_figure": "nonlinear",
    "linearise_figure": "nonlinear",
    "variants_gain_figure": "studies", "variants_dfz_figure": "studies",
    "sensitivity_figure": "studies", "study_figure": "studies", "checks_figure": "studies",
}

__all__ = ["PngWriter", "save", "save_figures", "schedule_figure", "bode_figure", "bode_figures",
           "save_bode_series", "submit_sweep_figures", "simulation_figure", "chirp_figure",
           "tilt_fit_figure", "fit_figure", "linearise_figure", "variants_gain_figure",
           "variants_dfz_figure", "sensitivity_figure", "study_figure", "checks_figure"]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])
