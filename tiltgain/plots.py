"""Figures: the schedule (paper figure 32) and Bode diagrams (figures 20-23).

Drawing only: every function takes data computed elsewhere. matplotlib is imported here and
nowhere else, through its object API (no pyplot, no global state), with the Agg canvas.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .design.bode import BodeData
from .design.sweep import Schedule
from .units import ms_to_kmh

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
    fig = _figure(6.4, 6.0, left=0.12, right=0.97, bottom=0.09, top=0.9, hspace=0.12)
    ax_k, ax_f = fig.subplots(2, 1, sharex=True)
    ax_k.plot(v, k, color="C0", lw=1.5)
    styles = {"ok": ("o", "C0", None, "ok: meets the criterion"),
              "held": ("s", "C4", "white", "held: gain of the nearest speed that meets it"),
              "least-rise": ("v", "C3", "white", "least-rise: least worst rise"),
              "infeasible": ("x", "C3", None, "infeasible: undecided")}
    for name, (marker, color, face, label) in styles.items():
        pick = status == name
        if np.any(pick):
            ax_k.plot(v[pick], k[pick], marker, color=color, mfc=face or color, label=label)
    ax_k.set_ylabel("steering gain Kδθ [rad/rad]")
    ax_k.set_title(f"{c.name}\n{c.sweep.criterion} criterion, "
                   f"{c.vehicle.controller.steer_demand} steer demand, "
                   f"{c.sweep.band[0]:g}-{c.sweep.band[1]:g} Hz", fontsize=9)
    ax_k.grid(True, alpha=0.3)
    ax_k.legend(fontsize=8)
    ax_f.plot(v, schedule.column("dfz_peak_dtc"), "s-", color="C1",
              label="DTC: δf = Rw·δw (kinematic law), Kδθ = 0")
    ax_f.plot(v, schedule.column("dfz_peak"), "o-", color="C0",
              label=f"SDTC: {c.vehicle.controller.steer_demand} law, scheduled Kδθ")
    ax_f.set_xlabel("speed [km/h]")
    ax_f.set_ylabel("peak |ΔFz/ayd| [N/(m/s²)]")
    ax_f.set_ylim(bottom=0)
    ax_f.grid(True, alpha=0.3)
    ax_f.legend(fontsize=8)
    return fig


def _bode_axes():
    from matplotlib.ticker import FuncFormatter, NullLocator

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
    axes[0, 0].legend(fontsize=8, loc="best")
    fig.suptitle(title or f"{ms_to_kmh(data.speed):g} km/h (shaded: criterion band)",
                 fontsize=10)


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


def _padded(lo: float, hi: float) -> tuple[float, float]:
    """Limits with matplotlib's default 5 % margins (``axes.ymargin``)."""
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(lo), 1.0) * 0.05
    return lo - pad, hi + pad


def save_bode_series(items, targets) -> None:
    """Write one Bode PNG per ``(data, title)`` with one set of axes drawn once.

    Every figure of the series has the same axis limits (the range of all speeds, so that the
    figures compare at a glance) and so the same frame, ticks, labels, grid and shaded band.
    These are rendered once; for each speed only the lines, the legend and the title are drawn
    over a copy of that background, and the canvas is written as an opaque RGB PNG (the
    figures have no transparency; byte-identical reruns). Drawing the axes and their ticks is
    what costs time in matplotlib, a dozen times over for a sweep (``bode_figures`` redraws
    everything for each figure).

    Parameters
    ----------
    items : sequence of (BodeData, str)
        All on the same frequency grid, band and number of gains.
    targets : sequence of (path, metadata)
        Where to write each figure and its PNG text chunks (see :func:`save`).
    """
    items = list(items)
    targets = list(targets)
    if not items:
        return
    first = items[0][0]
    if any(d.freq_hz.shape != first.freq_hz.shape or not np.array_equal(d.freq_hz, first.freq_hz)
           or d.band != first.band or len(d.gains) != len(first.gains) for d, _ in items):
        for fig, (path, meta) in zip(bode_figures(items), targets, strict=True):
            save(fig, path, meta)
        return
    fig, axes = _bode_axes()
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
            lo, hi = _padded(lo, hi)
            if (row, col) == (0, 0):
                hi += 0.3 * (hi - lo)  # headroom for the legend, clear of every curve
            ax.set_ylim(lo, hi)
    # In the headroom of the ay magnitude axes, above every curve of every speed. The legend
    # is part of the background, sized for the longest label of each line; labels that
    # differ between speeds are left unpainted there and drawn per speed.
    labels = [[_gain_label(d, k) for k in range(len(first.gains))] for d, _ in items]
    widest = [max((lab[k] for lab in labels), key=len) for k in range(len(first.gains))]
    legend = axes[0, 0].legend(handles=lines[0, 0], labels=widest, fontsize=7, loc="upper left")
    texts = legend.get_texts()
    varying = [k for k in range(len(widest)) if len({lab[k] for lab in labels}) > 1]
    for k in varying:
        texts[k].set_alpha(0.0)
    text = fig.suptitle("", fontsize=10)
    text.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    for k in varying:
        texts[k].set_alpha(None)
    for (data, title), v, lab, (path, metadata) in zip(items, values, labels, targets,
                                                      strict=True):
        canvas.restore_region(background)
        for (row, col), group in lines.items():
            for k, line in enumerate(group):
                line.set_ydata(v[col][row][k])
                axes[row, col].draw_artist(line)
        for k in varying:
            texts[k].set_text(lab[k])
            axes[0, 0].draw_artist(texts[k])
        text.set_text(title or f"{ms_to_kmh(data.speed):g} km/h (shaded: criterion band)")
        fig.draw_artist(text)
        _write_png(canvas, path, metadata)


_PNG_LEVEL = 3
"""zlib level of the series' PNGs: as fast as level 1 here and 2 % larger than level 6."""


def _write_png(canvas, path: str | Path, metadata: dict[str, str] | None) -> None:
    """The canvas as an opaque RGB PNG with text chunks ``metadata`` (deterministic)."""
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo

    width, height = canvas.get_width_height()
    image = Image.frombuffer("RGBA", (width, height), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    info = PngInfo()
    for key, value in (metadata or {}).items():
        info.add_text(key, value)
    dpi = canvas.figure.dpi
    image.convert("RGB").save(path, format="png", pnginfo=info, dpi=(dpi, dpi),
                              compress_level=_PNG_LEVEL)


def save(fig, path: str | Path, metadata: dict[str, str] | None = None) -> None:
    """Write a figure as PNG.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
    metadata : dict, optional
        PNG text chunks (e.g. :func:`tiltgain.io.provenance.png_metadata`: tool, version and
        the vehicle file's digest). matplotlib's own ``Software`` entry (its version) is
        dropped unless given here, so that equal inputs give byte-identical files.
    """
    meta: dict[str, str | None] = {"Software": None}
    meta.update(metadata or {})
    fig.savefig(path, format="png", metadata=meta)


def simulation_figure(runs, title: str = ""):
    """Steer, lateral acceleration, tilt and inner rear-wheel load against time, one line per
    run (the paper's figures 24-31). Demands dashed, lifted spans marked.

    Parameters
    ----------
    runs : sequence of Trajectory
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(8.0, 9.0, left=0.11, right=0.97, bottom=0.06, top=0.94, hspace=0.12)
    axes = fig.subplots(4, 1, sharex=True)
    first = runs[0]
    axes[0].plot(first.t, np.degrees(first.delta_d), "k--", lw=1, label="demand δd")
    axes[1].plot(first.t, first.a_yd, "k--", lw=1, label="demand ayd")
    for k, run in enumerate(runs):
        color = f"C{k}"
        axes[0].plot(run.t, np.degrees(run.delta_f), color=color, label=run.label)
        axes[1].plot(run.t, run.a_y, color=color, label=run.label)
        axes[2].plot(run.t, np.degrees(run.theta_d), "--", color=color, lw=1)
        axes[2].plot(run.t, np.degrees(run.theta), color=color, label=run.label)
        inner = np.minimum(run.F_z_left, run.F_z_right)
        axes[3].plot(run.t, inner, color=color, label=run.label)
        lifted = run.lifted_left | run.lifted_right
        if np.any(lifted):
            axes[3].fill_between(run.t, 0, 1, where=lifted, color=color, alpha=0.15,
                                 transform=axes[3].get_xaxis_transform(), lw=0)
        if run.rolled_over_at is not None:
            for ax in axes:
                ax.axvline(run.rolled_over_at, color=color, ls=":", lw=1.2)
            axes[3].annotate("rolls over", (run.rolled_over_at, 0.9), color=color, fontsize=7,
                             xycoords=("data", "axes fraction"), rotation=90, ha="right")
    labels = ("front wheel steer δf [deg]", "lateral acceleration ay [m/s²]",
              "tilt θ [deg] (demand dashed)", "inner rear wheel load [N] (shaded: lifted)")
    for ax, label in zip(axes, labels, strict=True):
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[3].set_ylim(bottom=0)
    axes[3].set_xlabel("time [s]")
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=9)
    return fig


def chirp_figure(case):
    """Lateral acceleration and load transfer of both models for one chirp (figures 14-19).

    Parameters
    ----------
    case : tiltgain.nonlinear.compare.ChirpComparison
    """
    fig = _figure(8.0, 5.5, left=0.1, right=0.97, bottom=0.09, top=0.9, hspace=0.12)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, name, label in ((axes[0], "a_y", "lateral acceleration [m/s²]"),
                            (axes[1], "dF_z", "load transfer ΔFz [N]")):
        ax.plot(case.nonlinear.t, getattr(case.nonlinear, name), color="C1", label="non-linear")
        ax.plot(case.linear.t, getattr(case.linear, name), color="C0", label="linear")
        ax.set_ylabel(label)
        ax.set_title(f"normalised RMS error {case.nrms[name]:.3f}", fontsize=8, loc="right")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("time [s]")
    fig.suptitle(f"chirp: {case.title}", fontsize=9)
    return fig


def tilt_fit_figure(case, tau: float, fitted_tau: float, fit):
    """Tilt angle of the non-linear hydraulics against first-order lags (figure 12).

    Parameters
    ----------
    case : tiltgain.nonlinear.compare.ChirpComparison
        The tilt-demand chirp.
    tau : float
        The linear model's time constant (eq 57) [s].
    fitted_tau : float
        The best-fitting time constant [s].
    fit : ndarray
        The best-fitting first-order response [rad].
    """
    fig = _figure(8.0, 4.0, left=0.1, right=0.97, bottom=0.12, top=0.88)
    ax = fig.subplots()
    t = case.linear.t
    ax.plot(t, np.degrees(case.theta_d), "k:", lw=1, label="demand θd")
    ax.plot(case.nonlinear.t, np.degrees(case.nonlinear.theta), color="C1",
            label="non-linear hydraulics")
    ax.plot(t, np.degrees(case.linear.theta), color="C0",
            label=f"linear model (τ = {tau:.3f} s, NRMS {case.nrms['theta']:.3f})")
    ax.plot(t, np.degrees(fit), "--", color="C2", label=f"best first-order fit (τ = "
                                                         f"{fitted_tau:.3f} s)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tilt angle θ [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.suptitle("tilt response to a tilt-demand chirp (figure 12)", fontsize=9)
    return fig


def fit_figure(cases, output: str, label: str):
    """Non-linear against linear output for every chirp, with the normalised RMS error.

    Parameters
    ----------
    cases : sequence of ChirpComparison
    output : str
        ``"a_y"``, ``"dF_z"`` or ``"theta"``.
    label : str
        Axis label with unit.
    """
    fig = _figure(4.0 * len(cases), 4.2, left=0.07, right=0.98, bottom=0.13, top=0.85,
                  wspace=0.3)
    axes = np.atleast_1d(fig.subplots(1, len(cases)))
    for ax, case in zip(axes, cases, strict=True):
        lin, nl = getattr(case.linear, output), getattr(case.nonlinear, output)
        ax.plot(lin, nl, ".", ms=1.5, color="C1")
        span = max(np.abs(lin).max(), np.abs(nl).max(), 1e-12)
        ax.plot([-span, span], [-span, span], "k-", lw=0.8)
        ax.set_title(f"{case.name}: NRMS {case.nrms[output]:.3f}", fontsize=9)
        ax.set_xlabel(f"linear {label}", fontsize=8)
        ax.set_ylabel(f"non-linear {label}", fontsize=8)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"fit of {label}: points on the diagonal agree", fontsize=9)
    return fig


def _variants_overlay(comparison, attr: str, ylabel: str, title: str):
    """One line per file against speed; hollow markers where a row is infeasible."""
    fig = _figure(7.0, 4.6, left=0.1, right=0.97, bottom=0.12, top=0.9)
    ax = fig.subplots()
    for i, label in enumerate(comparison.labels):
        points = [(s.speed_kmh, getattr(s.files[i], attr), s.files[i].status == "ok")
                  for s in comparison.speeds if s.files[i] is not None]
        v = np.array([p[0] for p in points])
        y = np.array([p[1] for p in points])
        ok = np.array([p[2] for p in points], dtype=bool)
        color = f"C{i % 10}"
        style = "-" if i == 0 else "--"
        ax.plot(v, y, style, color=color, lw=2.0 if i == 0 else 1.3,
                label=f"{label} (base)" if i == 0 else label)
        ax.plot(v[ok], y[ok], "o", color=color, ms=4)
        ax.plot(v[~ok], y[~ok], "o", color=color, mfc="white", ms=5)
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel(ylabel)
    ax.set_title(title + " (hollow: infeasible)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def variants_gain_figure(comparison):
    """Kδθ against speed, one line per vehicle file (``tiltgain compare``).

    Parameters
    ----------
    comparison : VariantComparison

    Returns
    -------
    matplotlib.figure.Figure
    """
    return _variants_overlay(comparison, "K_dtheta", "steering gain Kδθ [rad/rad]",
                             "scheduled steering gain of each file")


def variants_dfz_figure(comparison):
    """Peak |ΔFz/ayd| at the scheduled gain against speed, one line per vehicle file.

    Parameters
    ----------
    comparison : VariantComparison

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _variants_overlay(comparison, "dfz_peak", "peak |ΔFz/ayd| [N/(m/s²)]",
                            "peak load transfer at the scheduled gain")
    fig.axes[0].set_ylim(bottom=0)
    return fig


def sensitivity_figure(sens, top: int = 25):
    """Heat-map of the elasticity of Kδθ [%/%]: parameters (by influence) against speed.

    Assumed parameters are marked with ``*``; cells where the two step sizes disagree with a
    dot. Parameters whose elasticity is 0 at every speed are left out (counted in the title).

    Parameters
    ----------
    sens : tiltgain.design.sensitivity.Sensitivity
    top : int
        Largest number of parameters shown.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import TwoSlopeNorm

    shown = [p for p in range(len(sens.keys)) if sens.influence[p] > 0][:top]
    hidden = len(sens.keys) - len(shown)
    rows = max(len(shown), 1)
    fig = _figure(8.0, 1.6 + 0.26 * rows, left=0.27, right=0.9, bottom=0.6 / (1.6 + 0.26 * rows),
                  top=1.0 - 0.75 / (1.6 + 0.26 * rows))
    ax = fig.subplots()
    speeds = np.array([ms_to_kmh(v) for v in sens.speeds])
    data = sens.elasticity[shown] if shown else np.zeros((1, speeds.size))
    lim = float(np.max(np.abs(data))) or 1.0
    image = ax.imshow(data, aspect="auto", cmap="RdBu_r",
                      norm=TwoSlopeNorm(vcenter=0.0, vmin=-lim, vmax=lim),
                      interpolation="nearest")
    ax.set_xticks(range(speeds.size), [f"{v:g}" for v in speeds], fontsize=8)
    labels = [("* " if sens.assumed[p] else "") + sens.keys[p] for p in shown]
    ax.set_yticks(range(len(shown)), labels, fontsize=8)
    ax.set_xlabel("speed [km/h]")
    for i, p in enumerate(shown):
        for j in range(speeds.size):
            if not sens.agree[p, j]:
                ax.plot(j, i, ".", color="k", ms=3)
    cbar = fig.colorbar(image, ax=ax, fraction=0.04, pad=0.02)
    cbar.set_label("elasticity of Kδθ [%/%]", fontsize=8)
    ax.set_title(f"{sens.config.name}\nsensitivity of Kδθ (* assumed value; dot: step sizes "
                 f"disagree; {hidden} parameters with no effect not shown)", fontsize=8)
    return fig


def study_figure(result, title: str = ""):
    """Gain bands against speed: median, 5-95 % and min-max of Kδθ over the study's vehicles,
    above the share of vehicles whose row is ok.

    Parameters
    ----------
    result : tiltgain.design.study.StudyResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    v = np.array([ms_to_kmh(s) for s in result.speeds])
    k = result.K_dtheta
    fig = _figure(6.4, 6.0, left=0.12, right=0.97, bottom=0.09, top=0.9, hspace=0.12)
    ax_k, ax_ok = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    if k.size:
        q = np.percentile(k, [0, 5, 50, 95, 100], axis=0)
        ax_k.fill_between(v, q[0], q[4], color="C0", alpha=0.15, label="min-max")
        ax_k.fill_between(v, q[1], q[3], color="C0", alpha=0.35, label="5-95 %")
        ax_k.plot(v, q[2], "o-", color="C0", label="median")
        ok = np.mean(result.status == "ok", axis=0)
        ax_ok.bar(v, 100 * ok, width=0.6 * (v[1] - v[0]) if v.size > 1 else 1.0, color="C2")
    ax_k.set_ylabel("steering gain Kδθ [rad/rad]")
    ax_k.set_title(title or f"{result.name}: {len(result.digests)} vehicles", fontsize=9)
    ax_k.grid(True, alpha=0.3)
    ax_k.legend(fontsize=8)
    ax_ok.set_ylabel("ok [%]")
    ax_ok.set_ylim(0, 100)
    ax_ok.set_xlabel("speed [km/h]")
    ax_ok.grid(True, alpha=0.3)
    return fig


def checks_figure(result, title: str = ""):
    """Distributions of the non-linear checks of a study: one row per check, the peak |ay|
    and the smallest rear wheel load over the vehicles, with the shares that lifted a wheel
    or rolled over.

    Parameters
    ----------
    result : tiltgain.design.study.StudyResult
        With at least one check.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = max(len(result.checks), 1)
    fig = _figure(8.0, 1.2 + 2.2 * n, left=0.09, right=0.97, bottom=0.5 / (1.2 + 2.2 * n),
                  top=1.0 - 0.6 / (1.2 + 2.2 * n), hspace=0.6, wspace=0.25)
    axes = np.atleast_2d(fig.subplots(n, 2, squeeze=False))
    for c, label in enumerate(result.checks):
        m = result.metrics[:, c]
        ran = m[:, 3] >= 0
        lifted = float(np.mean(m[ran, 3])) if ran.any() else 0.0
        rolled = float(np.mean(m[ran, 4])) if ran.any() else 0.0
        axes[c, 0].hist(m[ran, 0], bins=30, color="C0")
        axes[c, 0].set_xlabel("peak |ay| [m/s²]")
        axes[c, 1].hist(m[ran, 1], bins=30, color="C1")
        axes[c, 1].set_xlabel("smallest rear wheel load [N]")
        axes[c, 0].set_ylabel("vehicles")
        axes[c, 0].set_title(f"{label}: {100 * lifted:.0f}% lift a wheel, "
                             f"{100 * rolled:.0f}% roll over", fontsize=9, loc="left")
        for ax in axes[c]:
            ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"{result.name}: non-linear checks", fontsize=10)
    return fig
