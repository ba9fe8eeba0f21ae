"""Figures of the non-linear model: a manoeuvre's time histories (paper figures 24-31) and
the linear-against-non-linear chirps of section 5 (figures 12, 14-19).

Drawing only: every function takes the runs and comparisons :mod:`tiltgain.nonlinear` made.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ._canvas import legend_above, new_figure

if TYPE_CHECKING:
    from ..nonlinear.compare import ChirpComparison
    from ..nonlinear.linearise import LinearisedComparison
    from ..nonlinear.trajectory import Trajectory

__all__ = ["simulation_figure", "chirp_figure", "tilt_fit_figure", "fit_figure",
           "linearise_figure"]


def simulation_figure(runs: Sequence[Trajectory], title: str = "") -> Any:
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
    ncol = min(len(runs) + 1, 3)
    rows = -(-(len(runs) + 1) // ncol)
    lines = title.count("\n") + 1 if title else 0
    top = 1.0 - (0.24 + lines * 9 * 1.35 / 72.0 + rows * 7 * 1.6 / 72.0 + 0.08) / 9.0
    fig = new_figure(8.0, 9.0, left=0.11, right=0.97, bottom=0.06, top=top, hspace=0.12)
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
    legend_above(axes[0], ncol)
    fig.suptitle(title, fontsize=9)
    return fig


def chirp_figure(case: ChirpComparison) -> Any:
    """Lateral acceleration and load transfer of both models for one chirp (figures 14-19).

    Parameters
    ----------
    case : tiltgain.nonlinear.compare.ChirpComparison
    """
    fig = new_figure(8.0, 5.5, left=0.1, right=0.97, bottom=0.09, top=0.9, hspace=0.12)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, name, label in ((axes[0], "a_y", "lateral acceleration [m/s²]"),
                            (axes[1], "dF_z", "load transfer ΔFz [N]")):
        ax.plot(case.nonlinear.t, getattr(case.nonlinear, name), color="C1", label="non-linear")
        ax.plot(case.linear.t, getattr(case.linear, name), color="C0", label="linear")
        ax.set_ylabel(label)
        ax.set_title(f"normalised RMS error {case.nrms[name]:.3f}", fontsize=8, loc="right",
                     y=1.0)   # fixed: nothing is drawn above the axes, and placing it costs
        ax.grid(True, alpha=0.3)
    legend_above(axes[0], 2, fontsize=8, expand=False)     # left of the error on the right
    axes[1].set_xlabel("time [s]")
    fig.suptitle(f"chirp: {case.title}", fontsize=9)
    return fig


def tilt_fit_figure(case: ChirpComparison, tau: float, fitted_tau: float, fit: np.ndarray,
                    ) -> Any:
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
    fig = new_figure(8.0, 4.4, left=0.1, right=0.97, bottom=0.11, top=1.0 - 0.78 / 4.4)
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
    legend_above(ax, 2)
    fig.suptitle("tilt response to a tilt-demand chirp (figure 12)", fontsize=9)
    return fig


def fit_figure(cases: Sequence[ChirpComparison], output: str, label: str) -> Any:
    """Non-linear against linear output for every chirp, with the normalised RMS error.

    Parameters
    ----------
    cases : sequence of ChirpComparison
    output : str
        ``"a_y"``, ``"dF_z"`` or ``"theta"``.
    label : str
        Axis label with unit.
    """
    fig = new_figure(4.0 * len(cases), 4.2, left=0.07, right=0.98, bottom=0.13, top=0.85,
                     wspace=0.3)
    axes = np.atleast_1d(fig.subplots(1, len(cases)))
    for ax, case in zip(axes, cases, strict=True):
        lin, nl = getattr(case.linear, output), getattr(case.nonlinear, output)
        ax.plot(lin, nl, ".", ms=1.5, color="C1")
        span = max(np.abs(lin).max(), np.abs(nl).max(), 1e-12)
        ax.plot([-span, span], [-span, span], "k-", lw=0.8)
        ax.set_title(f"{case.name}: NRMS {case.nrms[output]:.3f}", fontsize=9, y=1.0)
        ax.set_xlabel(f"linear {label}", fontsize=8)
        ax.set_ylabel(f"non-linear {label}", fontsize=8)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"fit of {label}: points on the diagonal agree", fontsize=9)
    return fig


def linearise_figure(comparison: LinearisedComparison, title: str = "") -> Any:
    """Overlay Bode plot of ay/ayd, ΔFz/ayd and θ/θd: the linearised non-linear model, the
    design model and the linear model at rest (``tiltgain linearise``).

    Parameters
    ----------
    comparison : LinearisedComparison
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..nonlinear.linearise import RESPONSES

    fig = new_figure(11.0, 6.5, left=0.07, right=0.98, bottom=0.08, top=0.91, wspace=0.3,
                     hspace=0.08)
    axes = fig.subplots(2, 3, sharex=True)
    f = comparison.freq_hz
    lines = (("non-linear, linearised", comparison.non_linear, "k", "-", 2.2),
             (f"design ({comparison.actuator})", comparison.design, "C0", "--", 1.4),
             ("linear at rest", comparison.at_rest, "C3", ":", 1.4))
    units = ("|ay/ayd| [dB]", "|ΔFz/ayd| [dB re 1 N/(m/s²)]", "|θ/θd| [dB]")
    for col, name in enumerate(RESPONSES):
        for label, values, color, style, width in lines:
            h = values[:, col]
            axes[0, col].semilogx(f, 20 * np.log10(np.abs(h)), color=color, ls=style, lw=width,
                                  label=label)
            axes[1, col].semilogx(f, np.degrees(np.unwrap(np.angle(h))), color=color, ls=style,
                                  lw=width)
        axes[0, col].set_title(name, fontsize=9)
        axes[0, col].set_ylabel(units[col], fontsize=8)
        axes[1, col].set_ylabel("phase [deg]", fontsize=8)
        axes[1, col].set_xlabel("frequency [Hz]", fontsize=8)
        for ax in axes[:, col]:
            ax.grid(True, which="major", alpha=0.3)
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7, loc="lower left")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
