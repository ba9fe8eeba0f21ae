"""Figures: the schedule (paper figure 32) and Bode diagrams (figures 20-23).

Drawing only: every function takes data computed elsewhere. matplotlib is imported here and
nowhere else, through its object API (no pyplot, no global state), with the Agg canvas.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .bode import BodeData
from .schedule import Schedule

_DPI = 110


def _figure(width: float, height: float, **margins):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    # Fixed margins rather than a layout engine: constrained layout costs more than the
    # drawing itself, and these figures have a fixed arrangement.
    fig = Figure(figsize=(width, height), dpi=_DPI)
    fig.subplots_adjust(**margins)
    FigureCanvasAgg(fig)
    return fig


def _gain_label(k: float) -> str:
    return "Kδθ = 0 (DTC)" if k == 0 else f"Kδθ = {k:.3g}"


def schedule_figure(schedule: Schedule):
    """Kδθ against speed (figure 32) above the peak load transfer of DTC and of the schedule.

    Parameters
    ----------
    schedule : Schedule

    Returns
    -------
    matplotlib.figure.Figure
    """
    c = schedule.config
    v = schedule.column("speed_kmh")
    k = schedule.column("K_dtheta")
    ok = np.array([r.status == "ok" for r in schedule.rows])
    fig = _figure(6.4, 6.0, left=0.12, right=0.97, bottom=0.09, top=0.9, hspace=0.12)
    ax_k, ax_f = fig.subplots(2, 1, sharex=True)
    ax_k.plot(v, k, color="C0", lw=1.5)
    ax_k.plot(v[ok], k[ok], "o", color="C0", label="meets the criterion")
    if np.any(~ok):
        ax_k.plot(v[~ok], k[~ok], "o", mfc="white", color="C3",
                  label="infeasible: least worst rise")
    ax_k.set_ylabel("steering gain Kδθ [rad/rad]")
    ax_k.set_title(f"{c.name}\n{c.sweep.criterion} criterion, "
                   f"{c.vehicle.controller.steer_demand} steer demand, "
                   f"{c.sweep.band[0]:g}-{c.sweep.band[1]:g} Hz", fontsize=9)
    ax_k.grid(True, alpha=0.3)
    ax_k.legend(fontsize=8)
    ax_f.plot(v, schedule.column("dfz_peak_dtc"), "s-", color="C1", label="DTC (Kδθ = 0)")
    ax_f.plot(v, schedule.column("dfz_peak"), "o-", color="C0", label="scheduled Kδθ")
    ax_f.set_xlabel("speed [km/h]")
    ax_f.set_ylabel("peak |ΔFz/ayd| [N/(m/s²)]")
    ax_f.set_ylim(bottom=0)
    ax_f.grid(True, alpha=0.3)
    ax_f.legend(fontsize=8)
    return fig


def _bode_axes():
    fig = _figure(9.0, 6.0, left=0.08, right=0.98, bottom=0.09, top=0.92, wspace=0.25,
                  hspace=0.1)
    axes = fig.subplots(2, 2, sharex=True)
    labels = (("|ay/ayd| [dB]", "phase of ay/ayd [deg]"),
              ("|ΔFz/ayd| [dB re 1 N/(m/s²)]", "phase of ΔFz/ayd [deg]"))
    for col, (mag_label, phase_label) in enumerate(labels):
        axes[0, col].set_ylabel(mag_label)
        axes[1, col].set_ylabel(phase_label)
        axes[1, col].set_xlabel("frequency [Hz]")
        for ax in axes[:, col]:
            ax.set_xscale("log")
            ax.grid(True, which="both", alpha=0.3)
    return fig, axes


def _draw_bode(fig, axes, data: BodeData, title: str) -> None:
    f = data.freq_hz
    for col, h in enumerate((data.ay, data.dfz)):
        mag, phase = data.magnitude_db(h), data.phase_deg(h)
        for row, values in enumerate((mag, phase)):
            ax = axes[row, col]
            for line in list(ax.lines):
                line.remove()
            for patch in list(ax.patches):
                patch.remove()
            ax.axvspan(*data.band, color="0.92", zorder=0)
            for k, gain in enumerate(data.gains):
                ax.plot(f, values[k], color=f"C{k}", label=_gain_label(gain))
            ax.relim()
            ax.autoscale_view()
    axes[0, 0].legend(fontsize=8, loc="best")
    fig.suptitle(title or f"{data.speed_kmh:g} km/h (shaded: criterion band)", fontsize=10)


def bode_figure(data: BodeData, title: str = ""):
    """Magnitude and phase of ay/ayd and ΔFz/ayd, one line per gain (figures 20-23).

    Parameters
    ----------
    data : BodeData
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = _bode_axes()
    _draw_bode(fig, axes, data, title)
    return fig


def bode_figures(items):
    """Yield a Bode figure for each ``(data, title)``, redrawing one figure in place.

    Faster than :func:`bode_figure` for many speeds (the axes and ticks are built once);
    save or copy each figure before asking for the next.

    Parameters
    ----------
    items : iterable of (BodeData, str)

    Yields
    ------
    matplotlib.figure.Figure
    """
    fig = axes = None
    for data, title in items:
        if fig is None:
            fig, axes = _bode_axes()
        _draw_bode(fig, axes, data, title)
        yield fig


def save(fig, path: str | Path) -> None:
    """Write a figure as PNG."""
    fig.savefig(path, format="png", metadata={"Software": None})
