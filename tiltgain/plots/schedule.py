"""Figures of the sweep: the schedule (paper figure 32) and Bode diagrams (figures 20-23).

Drawing only: every function takes data computed elsewhere (:mod:`tiltgain.design`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..units import ms_to_kmh
from ._canvas import PngWriter, new_figure, own_writer, padded, wrapped

if TYPE_CHECKING:
    from ..design.bode import BodeData
    from ..design.sweep import Schedule

__all__ = ["schedule_figure", "bode_figure", "bode_figures", "save_bode_series",
           "submit_sweep_figures", "servo_text", "SERVO_MODELS"]


def _gain_label(data: BodeData, k: int) -> str:
    return data.labels[k] if data.labels else f"Kδθ = {data.gains[k]:.3g}"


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
    status = np.array([r.status for r in schedule.rows])
    law = c.vehicle.controller.steer_demand
    title = wrapped(f"{c.name}\n{c.sweep.criterion} criterion, {law} steer demand, "
                    f"{servo_text(c.vehicle.hydraulics.actuator)}, "
                    f"{c.sweep.band[0]:g}-{c.sweep.band[1]:g} Hz", 6.4 * 0.95, 9)
    styles = {"ok": ("o", "C0", None, "ok: meets the criterion"),
              "held": ("s", "C4", "white", "held: the gain K* at the feasibility boundary V*"),
              "least-rise": ("v", "C3", "white", "least-rise: least worst rise"),
              "infeasible": ("x", "C3", None, "infeasible: undecided")}
    shown = [name for name in styles if np.any(status == name)]
    # Every legend above its axes, outside the data; the title above the first legend.
    height, row = 6.0, 8 * 1.45 / 72.0
    title_h = (title.count("\n") + 1) * 9 * 1.3 / 72.0 + 0.1
    legend_k, legend_f = -(-len(shown) // 2) * row + 0.1, row + 0.1
    top, bottom, gap = title_h + legend_k, 0.55, legend_f + 0.12
    axes_h = (height - top - bottom - gap) / 2
    fig = new_figure(6.4, height, left=0.12, right=0.97, bottom=bottom / height,
                     top=1.0 - top / height, hspace=gap / axes_h)
    ax_k, ax_f = fig.subplots(2, 1, sharex=True)
    ax_k.plot(v, k, color="C0", lw=1.5)
    for name in shown:
        marker, color, face, label = styles[name]
        pick = status == name
        ax_k.plot(v[pick], k[pick], marker, color=color, mfc=face or color, label=label)
    ax_k.set_ylabel("steering gain Kδθ [rad/rad]")
    ax_k.set_title(title, fontsize=9, pad=legend_k * 72.0 + 2)
    ax_k.grid(True, alpha=0.3)
    ax_k.set_ylim(0, 1.08 * float(np.max(k)) if np.max(k) > 0 else 1.0)
    _legend_above(ax_k)
    ax_f.plot(v, schedule.column("dfz_peak_dtc"), "s-", color="C1",
              label="DTC: δf = Rw·δw (kinematic law), Kδθ = 0")
    ax_f.plot(v, schedule.column("dfz_peak"), "o-", color="C0",
              label=f"SDTC: {law} law, scheduled Kδθ")
    ax_f.set_xlabel("speed [km/h]")
    ax_f.set_ylabel("peak |ΔFz/ayd| [N/(m/s²)]")
    ax_f.set_ylim(bottom=0)
    ax_f.grid(True, alpha=0.3)
    _legend_above(ax_f)
    return fig


def _legend_above(ax: Any) -> Any:
    """The axes' legend in two columns just above it, outside the data."""
    return ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.01, 1.0, 0.1),
                     mode="expand", ncol=2, borderaxespad=0.0, frameon=False)


SERVO_MODELS = {"first-order": "first-order tilt servo (eq 57)",
                "second-order": "second-order tilt servo (eq 56, cabin inertia on the piston)",
                "coupled": "coupled tilt servo (eqs 54-55, piston load of eq 33)",
                "full": "unloaded hydraulic tilt servo (eq 56, piston alone)"}
"""How a title names each tilt servo model (``hydraulics.actuator``)."""


def servo_text(actuator: str) -> str:
    """The tilt servo model as a title names it (:data:`SERVO_MODELS`, else
    ``"<actuator> tilt servo"``)."""
    return SERVO_MODELS.get(actuator, f"{actuator} tilt servo")


_LEGEND_FONT = 7
_BODE_SIZE = (9.0, 6.0)


def _legend_rows(n: int) -> tuple[int, int]:
    """(columns, rows) of the Bode legend below the axes for ``n`` lines."""
    cols = min(n, 3)
    return cols, -(-n // cols)


def _bode_margins(n_lines: int, title_lines: int) -> dict[str, float]:
    """Margins of a Bode figure: room below the axes for the legend (outside the data) and
    above them for the title's lines."""
    width, height = _BODE_SIZE
    _, rows = _legend_rows(max(n_lines, 1))
    bottom = (0.55 + rows * _LEGEND_FONT * 1.5 / 72.0) / height
    top = 1.0 - (0.12 + title_lines * 10 * 1.3 / 72.0) / height
    return {"bottom": bottom, "top": top}


def _legend_below(fig: Any, handles: Sequence[Any], labels: Sequence[str]) -> Any:
    """The figure's legend in the bottom margin, under the axes: it covers no curve."""
    cols, _ = _legend_rows(len(labels))
    return fig.legend(handles=list(handles), labels=list(labels), loc="lower center",
                      bbox_to_anchor=(0.5, 0.005), ncol=cols, fontsize=_LEGEND_FONT,
                      frameon=False)


def _bode_axes(n_lines: int = 2, title_lines: int = 1):
    from matplotlib.ticker import FuncFormatter, NullLocator

    fig = new_figure(*_BODE_SIZE, left=0.08, right=0.98, wspace=0.25, hspace=0.1,
                     **_bode_margins(n_lines, title_lines))
    axes = fig.subplots(2, 2, sharex=True)
    labels = (("|ay/ayd| [dB]", "phase of ay/ayd [deg]"),
              ("|ΔFz/ayd| [dB re 1 N/(m/s²)]", "phase of ΔFz/ayd [deg]"))
    for col, (mag_label, phase_label) in enumerate(labels):
        axes[0, col].set_ylabel(mag_label)
        axes[1, col].set_ylabel(phase_label)
        axes[1, col].set_xlabel("frequency [Hz]")
        for ax in axes[:, col]:
            ax.set_xscale("log")
            # Plain numbers (0.01, 0.1, 1, 10) instead of mathtext powers of ten: the same
            # information, and far cheaper to draw for a dozen figures.
            ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
            # No minor ticks: the decade grid lines and labels carry the scale, and the
            # ~100 minor tick artists of four log axes were most of the drawing time.
            ax.xaxis.set_minor_locator(NullLocator())
            ax.grid(True, which="major", alpha=0.3)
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
            for k in range(len(data.gains)):
                ax.plot(f, values[k], color=f"C{k}", label=_gain_label(data, k))
            ax.relim()
            ax.autoscale_view()
    for legend in list(fig.legends):
        legend.remove()
    _legend_below(fig, axes[0, 0].lines, [_gain_label(data, k) for k in range(len(data.gains))])
    fig.suptitle(_bode_title(data, title), fontsize=10)


def _bode_title(data: BodeData, title: str) -> str:
    return wrapped(title or f"{ms_to_kmh(data.speed):g} km/h (shaded: criterion band)",
                   _BODE_SIZE[0] * 0.95, 10)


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
    fig, axes = _bode_axes(len(data.gains), _bode_title(data, title).count("\n") + 1)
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
            fig, axes = _bode_axes(len(data.gains), _bode_title(data, title).count("\n") + 1)
        _draw_bode(fig, axes, data, title)
        yield fig


def save_bode_series(items: Iterable[tuple[BodeData, str]],
                     targets: Iterable[tuple[str | Path, dict[str, str] | None] | None],
                     subtitle: str = "", png: PngWriter | None = None) -> None:
    """Write one Bode PNG per ``(data, title)`` with one set of axes drawn once.

    Every figure of the series has the same axis limits (the range of all speeds, so that the
    figures compare at a glance) and so the same frame, ticks, labels, grid and shaded band.
    These are rendered once; for each speed only the lines, the legend and the title are drawn
    over a copy of that background, and the canvas is written as an opaque RGB PNG (the
    figures have no transparency; byte-identical reruns). Drawing the axes and their ticks is
    what costs time in matplotlib, a dozen times over for a sweep (``bode_figures`` redraws
    everything for each figure). Text is costly too: what the figures share, ``subtitle``, is
    drawn once with the background, under each figure's own (short) title. Each PNG is encoded
    on a :class:`~tiltgain.plots._canvas.PngWriter` thread while the next figure is drawn.

    Parameters
    ----------
    items : sequence of (BodeData, str)
        All on the same frequency grid, band and number of gains.
    targets : sequence of (path, metadata) or None
        Where to write each figure and its PNG text chunks (see :func:`save`); None leaves
        that figure out (another process draws it: the limits are those of all items, so
        the figures are the same as drawn in one).
    subtitle : str, optional
        A second line of title, the same on every figure.
    png : PngWriter, optional
        The writer to encode on (its caller closes it); a new one by default.
    """
    items = list(items)
    targets = list(targets)
    if not items:
        return
    first = items[0][0]
    if any(d.freq_hz.shape != first.freq_hz.shape or not np.array_equal(d.freq_hz, first.freq_hz)
           or d.band != first.band or len(d.gains) != len(first.gains) for d, _ in items):
        with own_writer(png) as writer:
            chosen = [(item, target) for item, target in zip(items, targets, strict=True)
                      if target is not None]
            for fig, (_, (path, meta)) in zip(bode_figures([c[0] for c in chosen]), chosen,
                                             strict=True):
                sub = _subtitle(fig, subtitle)
                writer.save(fig, path, meta)
                if sub is not None:
                    sub.remove()
        return
    subtitle = wrapped(subtitle, _BODE_SIZE[0] * 0.95, 8) if subtitle else ""
    fig, axes = _bode_axes(len(first.gains), 1 + (subtitle.count("\n") + 1 if subtitle else 0))
    f = first.freq_hz
    values = [[(d.magnitude_db(h), d.phase_deg(h)) for h in (d.ay, d.dfz)] for d, _ in items]
    lines = {}
    for col in range(2):
        for row in range(2):
            ax = axes[row, col]
            ax.axvspan(*first.band, color="0.92", zorder=0)
            stack = np.concatenate([np.ravel(v[col][row]) for v in values])
            stack = stack[np.isfinite(stack)]
            lo, hi = (float(np.min(stack)), float(np.max(stack))) if stack.size else (0.0, 1.0)
            lines[row, col] = [ax.plot(f, values[0][col][row][k], color=f"C{k}",
                                       animated=True)[0] for k in range(len(first.gains))]
            ax.relim()
            ax.autoscale_view(scaley=False)
            ax.set_ylim(*padded(lo, hi))
    # Under the axes, outside every curve of every speed. The legend is part of the
    # background, sized for the longest label of each line; labels that differ between
    # speeds are left unpainted there and drawn per speed.
    labels = [[_gain_label(d, k) for k in range(len(first.gains))] for d, _ in items]
    widest = [max((lab[k] for lab in labels), key=len) for k in range(len(first.gains))]
    legend = _legend_below(fig, lines[0, 0], widest)
    texts = legend.get_texts()
    varying = [k for k in range(len(widest)) if len({lab[k] for lab in labels}) > 1]
    for k in varying:
        texts[k].set_alpha(0.0)
    text = fig.suptitle("", fontsize=10)
    text.set_animated(True)
    _subtitle(fig, subtitle)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    for k in varying:
        texts[k].set_alpha(None)
    with own_writer(png) as writer:
        for (data, title), v, lab, target in zip(items, values, labels, targets, strict=True):
            if target is None:
                continue
            _draw_speed(fig, axes, lines, texts, varying, text, background, data, title, v,
                        lab)
            writer.write(canvas, *target)


def _subtitle(fig: Any, text: str) -> Any:
    """``text`` under the figure's one-line title (in the top margin), or None if empty."""
    if not text:
        return None
    y = 1.0 - (0.12 + 10 * 1.3 / 72.0) / fig.get_figheight()
    return fig.text(0.5, y, text, ha="center", va="top", fontsize=8)


def _draw_speed(fig: Any, axes: Any, lines: dict[tuple[int, int], list[Any]], texts: list[Any],
                varying: list[int], text: Any, background: Any, data: BodeData, title: str,
                v: Any, lab: list[str]) -> None:
    """One speed's lines, varying legend labels and title over the series' background."""
    fig.canvas.restore_region(background)
    for (row, col), group in lines.items():
        for k, line in enumerate(group):
            line.set_ydata(v[col][row][k])
            axes[row, col].draw_artist(line)
    for k in varying:
        texts[k].set_text(lab[k])
        fig.draw_artist(texts[k])
    text.set_text(title or f"{ms_to_kmh(data.speed):g} km/h (shaded: criterion band)")
    fig.draw_artist(text)


def submit_sweep_figures(plotter: Any, schedule: Schedule,
                         schedule_target: tuple[str | Path, dict[str, str] | None],
                         items: Sequence[tuple[BodeData, str]],
                         targets: Sequence[tuple[str | Path, dict[str, str] | None] | None],
                         subtitle: str = "") -> None:
    """Have a :class:`~tiltgain.plots.worker.PlotWorker` draw the sweep's figures: the schedule
    (:func:`schedule_figure`) and the Bode series (:func:`save_bode_series`).

    With two processes the first draws the schedule, the second the whole series: the
    series' background (its axes, ticks and legend, drawn once) costs about as much as the
    schedule figure, so a process that drew the schedule and part of the series would draw
    that background a second time, for nothing. The series is sent first: its data fill the
    pipe, and the second process starts on them while the first draws the schedule. The
    schedule goes without its check between breakpoints and its feasibility boundaries,
    which the figure does not show: a drawing process unpickles what it is sent, and their
    classes would have it import the optimiser's modules.
    """
    import dataclasses

    from ._canvas import save_figures

    series = (save_bode_series, list(items), list(targets), subtitle)
    if plotter.processes > 1:
        plotter.submit(*series, process=1)
    shown = dataclasses.replace(schedule, check=None, boundaries=())
    plotter.submit(save_figures, [(schedule_figure, (shown,), *schedule_target)], process=0)
    if plotter.processes == 1:
        plotter.submit(*series, process=0)
