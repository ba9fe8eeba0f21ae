"""``tiltgain linearise``: the non-linear model linearised at rest beside the design model,
at one or more speeds, written out (linearise.json, linearise.csv, linearise_<V>kmh.png)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..config import Config, Override
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from ..nonlinear.linearise import DEFAULT_STEP, LinearisedComparison
from ..units import ms_to_kmh
from .arguments import check_gains

__all__ = ["LinearisationRun", "LINEARISE_BAND_HZ", "linearise_runs", "write_linearisation"]

LINEARISE_BAND_HZ = (0.01, 10.0)
"""Frequencies of the comparison [Hz] (the paper's figures 20-23 span 0.01-10 Hz)."""


@dataclass(frozen=True)
class LinearisationRun:
    """What :func:`write_linearisation` did; ``notes`` on the default gains of the speeds
    where the schedule's row is not ``ok`` (:func:`tiltgain.design.bode.default_gain_note`)."""

    config: Config
    runs: tuple[LinearisedComparison, ...]
    out: Path
    written: tuple[str, ...]
    notes: tuple[str, ...] = ()


def linearise_runs(cfg: Config, speeds: Sequence[float], points_per_decade: int = 50,
                   step: float = DEFAULT_STEP, gain: float | None = None,
                   notes: list[str] | None = None) -> tuple[LinearisedComparison, ...]:
    """The comparison at each speed [m/s]: SDTC gains of the design model's law, Kδθ the
    schedule's gain at that speed, the one a table of the same file holds there (K* on a held
    row; :func:`tiltgain.design.bode.scheduled_row`), or ``gain``. Notes on the default
    gains of rows that are not ``ok`` are appended to ``notes``."""
    from ..design.bode import default_gain_note, scheduled_row
    from ..design.schedule import frequency_grid
    from ..linear.controller import controller_gains
    from ..linear.vehicle_system import check_steering_loop, model_blocks
    from ..nonlinear.linearise import compare_linearisation

    freq = frequency_grid(LINEARISE_BAND_HZ, points_per_decade)
    out = []
    for v in speeds:
        if gain is None:
            row, reports = scheduled_row(cfg, v)
            k = row.K_dtheta
            note = default_gain_note(row, reports)
            if note is not None and notes is not None:
                notes.append(note)
        else:
            k = float(gain)
        check_steering_loop(model_blocks(cfg.vehicle, [float(v)]), [k],
                            "give a smaller --gain")
        out.append(compare_linearisation(cfg.vehicle, v, freq,
                                         controller_gains(cfg.vehicle, v, k), step))
    return tuple(out)


def write_linearisation(config: str | Path, speeds: Sequence[float], out: str | Path, *,
                        overrides: Sequence[Override] = (), plots: bool = True,
                        step: float = DEFAULT_STEP, gain: float | None = None,
                        ) -> LinearisationRun:
    """Linearise at ``speeds`` [m/s] and write the outputs into ``out`` (replaced whole)."""
    from ..io.reports.linearisation import linearise_outputs

    check_gains(None if gain is None else [gain], "gain")
    cfg = load_config(config, overrides)
    out = check_out(out, reads=cfg.files("CONFIG"))
    notes: list[str] = []
    runs = linearise_runs(cfg, speeds, step=step, gain=gain, notes=notes)
    with staged_output(out) as stage:
        names = []
        for name, text in linearise_outputs(cfg, runs):
            write_text(stage / name, text)
            names.append(name)
        if plots:
            from ..io.formats.provenance import png_metadata
            from ..plots import linearise_figure, save

            for c in runs:
                kmh = ms_to_kmh(c.linearisation.speed)
                name = f"linearise_{kmh:g}kmh.png"
                save(linearise_figure(c, f"{cfg.name}: {kmh:g} km/h, non-linear model "
                                         f"linearised against the design model "
                                         f"({c.actuator}); Kδθ {c.gains.K_dtheta:.4g}"),
                     stage / name, png_metadata(cfg, f"linearise {kmh:g} km/h"))
                names.append(name)
    return LinearisationRun(cfg, runs, out, tuple(names), tuple(notes))
