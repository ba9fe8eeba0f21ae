"""Figures of comparisons and studies: variant overlays (``tiltgain compare``), the
sensitivity heat-map, a study's gain bands and its non-linear checks.

Drawing only: every function takes the results :mod:`tiltgain.design` computed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..units import ms_to_kmh
from ._canvas import new_figure

if TYPE_CHECKING:
    from ..design.sensitivity import Sensitivity
    from ..design.study import StudyResult
    from ..design.variants import VariantComparison

__all__ = ["variants_gain_figure", "variants_dfz_figure", "sensitivity_figure", "study_figure",
           "checks_figure"]


def _variants_overlay(comparison: VariantComparison, attr: str, ylabel: str, title: str) -> Any:
    """One line per file against speed; hollow markers where a row is infeasible."""
    cols = min(len(comparison.labels), 3)
    rows = -(-len(comparison.labels) // cols)
    height = 4.6 + rows * 0.17
    fig = new_figure(7.0, height, left=0.1, right=0.97, bottom=(0.55 + rows * 0.17) / height,
                     top=1.0 - 0.46 / height)
    ax = fig.subplots()
    for i, label in enumerate(comparison.labels):
        points = [(s.speed_kmh, getattr(f, attr), f.status == "ok")
                  for s in comparison.speeds if (f := s.files[i]) is not None]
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
    lines = [line for line in ax.lines if not line.get_label().startswith("_")]
    fig.legend(handles=lines, labels=[line.get_label() for line in lines], loc="lower center",
               bbox_to_anchor=(0.5, 0.005), ncol=cols, fontsize=7, frameon=False)
    return fig


def variants_gain_figure(comparison: VariantComparison) -> Any:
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


def variants_dfz_figure(comparison: VariantComparison) -> Any:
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


def sensitivity_figure(sens: Sensitivity, top: int = 25) -> Any:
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
    fig = new_figure(8.0, 1.6 + 0.26 * rows, left=0.27, right=0.9, bottom=0.6 / (1.6 + 0.26 * rows),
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


def study_figure(result: StudyResult, title: str = "") -> Any:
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
    fig = new_figure(6.4, 6.0, left=0.12, right=0.97, bottom=0.09, top=0.9, hspace=0.12)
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


def checks_figure(result: StudyResult, title: str = "") -> Any:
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
    assert result.metrics is not None, "a study without checks has no checks figure"
    n = max(len(result.checks), 1)
    fig = new_figure(8.0, 1.2 + 2.2 * n, left=0.09, right=0.97, bottom=0.5 / (1.2 + 2.2 * n),
                     top=1.0 - 0.6 / (1.2 + 2.2 * n), hspace=0.6, wspace=0.25)
    axes = np.atleast_2d(fig.subplots(n, 2, squeeze=False))
    for c, label in enumerate(result.checks):
        m = result.metrics[:, c]
        ran = m[:, 3] >= 0
        lifted = f"{100 * float(np.mean(m[ran, 3])):.0f}%" if ran.any() else "-"
        rolled = f"{100 * float(np.mean(m[ran, 4])):.0f}%" if ran.any() else "-"
        axes[c, 0].hist(m[ran, 0], bins=30, color="C0")
        axes[c, 0].set_xlabel("peak |ay| [m/s²]")
        axes[c, 1].hist(m[ran, 1], bins=30, color="C1")
        axes[c, 1].set_xlabel("smallest rear wheel load [N]")
        axes[c, 0].set_ylabel("vehicles")
        axes[c, 0].set_title(f"{label}: {lifted} lift a wheel, {rolled} roll over"
                             + ("" if ran.all() else f" ({int((~ran).sum())} runs failed)"),
                             fontsize=9, loc="left")
        for ax in axes[c]:
            ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"{result.name}: non-linear checks", fontsize=10)
    return fig
