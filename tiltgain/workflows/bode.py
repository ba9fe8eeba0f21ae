"""Bode data at one speed written out: bode.csv and bode.png (the paper's figures 20-23)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..config import Config, Override
from ..design.bode import BodeData
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from ..units import ms_to_kmh

__all__ = ["BodeRun", "write_bode"]


@dataclass(frozen=True)
class BodeRun:
    """What :func:`write_bode` did: the configuration used, the data, the gains drawn
    [rad/rad], the output folder and the names of the files written."""

    config: Config
    data: BodeData
    gains: tuple[float, ...]
    out: Path
    written: tuple[str, ...]


def write_bode(config: str | Path, speed: float, out: str | Path, *,
               overrides: Sequence[Override] = (), gains: Sequence[float] | None = None,
               plots: bool = True) -> BodeRun:
    """Bode data of ay/ayd and ΔFz/ayd at ``speed`` [m/s] for ``gains``, into ``out``.

    Parameters
    ----------
    config : str or Path
        The vehicle file.
    speed : float
        Forward speed [m/s].
    out : str or Path
        The output folder (checked first, replaced as a whole).
    overrides : sequence of Override
    gains : sequence of float, optional
        Steering gains Kδθ [rad/rad]; by default 0 and the optimiser's gain at ``speed``
        (:func:`tiltgain.design.bode.default_gains`).
    plots : bool
        Write bode.png too.
    """
    from ..design.bode import bode_data, default_gains
    from ..io.reports.bode_table import bode_outputs

    out = check_out(out)
    cfg = load_config(config, overrides)
    chosen = tuple(gains) if gains else tuple(default_gains(cfg, speed))
    data = bode_data(cfg, speed, list(chosen))
    with staged_output(out) as stage:
        names = []
        for name, text in bode_outputs(cfg, data):
            write_text(stage / name, text)
            names.append(name)
        if plots:
            from ..io.formats.provenance import png_metadata
            from ..plots import bode_figure, save

            kmh = ms_to_kmh(speed)
            law = cfg.vehicle.controller.steer_demand
            save(bode_figure(data, f"{cfg.name}: {kmh:g} km/h, {law} steer demand "
                                   "(shaded: criterion band)"),
                 stage / "bode.png", png_metadata(cfg, f"bode {kmh:g} km/h"))
            names.append("bode.png")
    return BodeRun(cfg, data, chosen, out, tuple(names))
