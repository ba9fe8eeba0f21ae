"""Bode data at one speed written out: bode.csv and bode.png (the paper's figures 20-23), and
on request bode.mat, the linear model at that speed as state-space matrices."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..config import Config, Override
from ..design.bode import BodeData
from ..errors import ConfigError
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from ..units import ms_to_kmh
from .arguments import check_gains, check_speed

__all__ = ["BodeRun", "write_bode", "BODE_FORMATS"]

BODE_FORMATS = ("csv", "mat")
"""What ``tiltgain bode --format`` can pick: ``csv`` (bode.csv and bode.meta.json, the
default) and ``mat`` (bode.mat: :func:`tiltgain.io.reports.bode_table.bode_mat`)."""


@dataclass(frozen=True)
class BodeRun:
    """What :func:`write_bode` did: the configuration used, the data, the gains drawn
    [rad/rad], the output folder, the names of the files written, and notes on the default
    gain when the schedule's row at the speed is not ``ok``
    (:func:`tiltgain.design.bode.default_gain_note`)."""

    config: Config
    data: BodeData
    gains: tuple[float, ...]
    out: Path
    written: tuple[str, ...]
    notes: tuple[str, ...] = ()


def write_bode(config: str | Path, speed: float, out: str | Path, *,
               overrides: Sequence[Override] = (), gains: Sequence[float] | None = None,
               plots: bool = True, formats: Sequence[str] = ("csv",)) -> BodeRun:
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
        Steering gains Kδθ [rad/rad]; by default 0 and the schedule's gain at ``speed``, the
        gain a table of the same file holds there under its ``sweep.infeasible`` (K* on a
        held row; :func:`tiltgain.design.bode.scheduled_row`).
    plots : bool
        Write bode.png too.
    formats : sequence of str, or str
        :data:`BODE_FORMATS` to write; a plain string is one format (``"mat"``).
    """
    from ..design.bode import bode_data, default_gain_note, scheduled_row
    from ..io.reports.bode_table import bode_outputs

    speed = check_speed(speed, "speed")
    given_gains = check_gains(gains, "gains")
    formats = (formats,) if isinstance(formats, str) else tuple(formats)  # "csv": one format
    unknown = [f for f in formats if f not in BODE_FORMATS]
    if unknown or not formats:
        raise ConfigError("--format", "", f"must be some of {', '.join(BODE_FORMATS)}, got "
                          f"{','.join(map(str, formats))[:60]!r}")
    cfg = load_config(config, overrides)
    out = check_out(out, reads=cfg.files("CONFIG"))
    notes: tuple[str, ...] = ()
    chosen = given_gains
    if not chosen:
        row, reports = scheduled_row(cfg, speed)
        chosen = (0.0, row.K_dtheta)
        note = default_gain_note(row, reports)
        notes = () if note is None else (note,)
    data = bode_data(cfg, speed, list(chosen), _written_grid(cfg, overrides))
    files: list[tuple[str, str | bytes]] = []
    if "csv" in formats:
        files += bode_outputs(cfg, data)
    if "mat" in formats:
        files.append(("bode.mat", _state_space_file(cfg, data)))
    with staged_output(out) as stage:
        names = []
        for name, text in files:
            write_text(stage / name, text)
            names.append(name)
        if plots:
            from ..io.formats.provenance import png_metadata
            from ..plots import bode_figure, save
            from ..plots.schedule import servo_text

            kmh = ms_to_kmh(speed)
            law = cfg.vehicle.controller.steer_demand
            save(bode_figure(data, f"{cfg.name}: {kmh:g} km/h, {law} steer demand, "
                                   f"{servo_text(cfg.vehicle.hydraulics.actuator)} (shaded: "
                                   "criterion band)"),
                 stage / "bode.png", png_metadata(cfg, f"bode {kmh:g} km/h"))
            names.append("bode.png")
    return BodeRun(cfg, data, chosen, out, tuple(names), notes)


def _written_grid(cfg: Config, overrides: Sequence[Override]) -> npt.NDArray[np.float64]:
    """The Bode grid over ``sweep.plot_band``, each frequency distinct as bode.csv writes it
    (6 significant digits: a table keyed by frequency and gain has no duplicate key).

    Raises
    ------
    ConfigError
        Naming where the plot band was given (``--freq-range``, ``--set``, or the vehicle file)
        when two frequencies of the grid are one in the table.
    """
    from ..design.schedule import frequency_grid
    from ..io.formats.text import float_column

    s = cfg.sweep
    freq = frequency_grid(s.plot_band, s.points_per_decade)
    written = float_column(freq, "freq_hz")
    for a, b, text_a, text_b in zip(freq, freq[1:], written, written[1:], strict=False):
        if text_a == text_b:
            origin = next((o.origin for o in reversed(overrides) if o.key == "sweep.plot_band"),
                          cfg.source)
            lo, hi = s.plot_band
            raise ConfigError(origin, "sweep.plot_band", f"{lo:.12g}-{hi:.12g} Hz is too narrow: "
                              f"its frequencies {a:.12g} and {b:.12g} Hz are both {text_a} Hz "
                              "in bode.csv (6 significant digits); give a wider range")
    return freq


def _state_space_file(cfg: Config, data: BodeData) -> bytes:
    """bode.mat: the plant and the closed loop of every gain of ``data`` as state space."""
    from ..io.reports.bode_table import bode_mat
    from ..linear import state_space
    from ..linear.controller import controller_gains

    v = cfg.vehicle
    loops = []
    for gain in data.gains:
        gains = controller_gains(v, data.speed, gain)
        loops.append((state_space.closed_loop(v, data.speed, gains), gains))
    return bode_mat(cfg, data, state_space.plant(v, data.speed), loops)
