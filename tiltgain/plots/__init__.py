"""Figures: drawing only, every function takes data computed elsewhere.

One module per kind of figure: :mod:`.schedule` (the sweep's schedule and Bode diagrams),
:mod:`.nonlinear` (manoeuvres and the model comparison), :mod:`.studies` (variants,
sensitivity, studies); :mod:`._canvas` holds the canvas and the PNG writers, :mod:`.worker`
the child process that draws while the parent computes. matplotlib is imported only when a
figure is drawn (importing this package costs nothing), through its object API with the Agg
canvas; no pyplot, no global state.
"""

from __future__ import annotations

from ._canvas import PngWriter, save
from .nonlinear import chirp_figure, fit_figure, simulation_figure, tilt_fit_figure
from .schedule import bode_figure, bode_figures, save_bode_series, schedule_figure
from .studies import (
    checks_figure,
    sensitivity_figure,
    study_figure,
    variants_dfz_figure,
    variants_gain_figure,
)

__all__ = ["PngWriter", "save", "schedule_figure", "bode_figure", "bode_figures",
           "save_bode_series", "simulation_figure", "chirp_figure", "tilt_fit_figure",
           "fit_figure", "variants_gain_figure", "variants_dfz_figure", "sensitivity_figure",
           "study_figure", "checks_figure"]
