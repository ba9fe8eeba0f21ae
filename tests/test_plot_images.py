"""Plots a reviewer accepts (issue 19 item 5): no legend covers a curve, every title fits, the
servo model and the steer law are named; and image regression on the bundled files.

The geometric checks draw the figures and measure them: every line's points (densified along
each segment) against every legend's box, every title and text against the figure and the axes.
The regression compares each command's PNG with a committed baseline by
``matplotlib.testing.compare.compare_images`` at :data:`TOLERANCE` (RMS over 0-255 pixel
values); regenerate the baselines with ``python tests/golden/regenerate_images.py`` after a
deliberate change, and look at them before committing.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from tiltgain.design.bode import bode_data
from tiltgain.design.sweep import sweep
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.plots import bode_figure, schedule_figure

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
BASELINES = Path(__file__).with_name("golden") / "images"
TOLERANCE = 3.0
"""RMS difference allowed from a baseline [0-255 pixel values]: antialiasing of another
FreeType passes, a moved legend or a changed curve does not."""

_spec = importlib.util.spec_from_file_location("regenerate_images",
                                               BASELINES.parent / "regenerate_images.py")
regenerate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(regenerate)


def _points(line) -> np.ndarray:
    """A line's points in display coordinates, 20 per segment (markers are the points)."""
    xy = np.asarray(line.get_xydata(), dtype=float)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) > 1 and line.get_linestyle() not in ("None", "", " "):
        t = np.linspace(0.0, 1.0, 20, endpoint=False)
        xy = np.vstack([a + (b - a) * t[:, None] for a, b in zip(xy[:-1], xy[1:],
                                                                   strict=True)] + [xy[-1:]])
    return line.get_transform().transform(xy)


def covered_curves(fig) -> list[str]:
    """Lines with a visible point inside some legend's box (empty: no curve is covered)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    boxes = [legend.get_window_extent(renderer) for legend in legends]
    out = []
    for ax in fig.axes:
        frame = ax.get_window_extent(renderer)
        for line in ax.lines:
            pts = _points(line)
            pts = pts[(pts[:, 0] >= frame.x0) & (pts[:, 0] <= frame.x1)
                      & (pts[:, 1] >= frame.y0) & (pts[:, 1] <= frame.y1)]
            for box in boxes:
                inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0)
                          & (pts[:, 1] < box.y1))
                if np.any(inside):
                    out.append(str(line.get_label()))
    return out


def text_problems(fig) -> list[str]:
    """Titles and texts that leave the figure or overlap an axes' data area or a legend."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    texts = [t for t in [fig._suptitle, *fig.texts] if t is not None and t.get_text()]
    texts += [ax.title for ax in fig.axes if ax.get_title()]
    frames = [ax.get_window_extent(renderer) for ax in fig.axes]
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    boxes = [legend.get_window_extent(renderer) for legend in legends]
    out = []
    for t in texts:
        b = t.get_window_extent(renderer)
        if b.x0 < page.x0 or b.x1 > page.x1 or b.y0 < page.y0 or b.y1 > page.y1:
            out.append(f"clipped: {t.get_text()!r}")
        if any(b.overlaps(f) for f in frames + boxes):
            out.append(f"overlaps: {t.get_text()!r}")
    return out


@pytest.fixture(scope="module")
def paper():
    return sweep(load_config(CONFIGS / "clever-paper.yaml"))


@pytest.mark.parametrize("which", ["clever", "paper"])
@pytest.mark.slow
def test_schedule_figure_legends_cover_no_curve_and_titles_fit(schedule, paper, which):
    sched = schedule if which == "clever" else paper
    fig = schedule_figure(sched)
    assert covered_curves(fig) == []
    assert text_problems(fig) == []
    title = fig.axes[0].get_title().replace("\n", " ")
    assert sched.config.vehicle.controller.steer_demand + " steer demand" in title
    actuator = sched.config.vehicle.hydraulics.actuator
    servo = {"first-order": "eq 57", "coupled": "eqs 54-55"}[actuator]
    assert "tilt servo" in title and servo in title


@pytest.mark.parametrize("gains", [(0.0, 0.2, 0.4), (0.0, 0.39), (0.0, 0.1, 0.2, 0.3, 0.4)])
@pytest.mark.slow
def test_bode_figure_legend_is_outside_the_data(clever, gains):
    data = bode_data(clever, 30 / 3.6, list(gains))
    long = ("CLEVER (Berote, Darling & Plummer 2011, Table 1): 30 km/h, compensated steer "
            "demand, first-order tilt servo (eq 57) (shaded: criterion band)")
    fig = bode_figure(data, long)
    assert covered_curves(fig) == []
    assert text_problems(fig) == []
    assert len(fig.legends) == 1 and len(fig.legends[0].get_texts()) == len(gains)


def test_an_axes_legend_over_a_curve_is_found():
    """The check itself: a legend placed over the data is reported."""
    from tiltgain.plots._canvas import new_figure

    fig = new_figure(4, 3)
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1], label="diagonal")
    ax.legend(loc="center")
    assert covered_curves(fig) == ["diagonal"]


@pytest.mark.slow
@pytest.mark.parametrize("baseline", sorted(regenerate.IMAGES))
def test_images_match_the_baselines(tmp_path, baseline):
    from matplotlib.testing.compare import compare_images

    args, name = regenerate.IMAGES[baseline]
    actual = regenerate.render(args, name, tmp_path / "out")
    expected = BASELINES / baseline
    assert expected.is_file(), f"no baseline {expected}: python tests/golden/regenerate_images.py"
    problem = compare_images(str(expected), str(actual), tol=TOLERANCE)
    assert problem is None, problem


@pytest.fixture(scope="module")
def variants(schedule):
    from tiltgain.design.variants import compare_schedules

    files = sorted((CONFIGS / "variants").glob("*.yaml"))
    return compare_schedules(schedule, [sweep(load_config(f)) for f in files],
                             ["clever", *(f.stem for f in files)])


@pytest.mark.parametrize("which", ["gain", "dfz"])
@pytest.mark.slow
def test_compare_overlays_keep_their_legend_off_the_curves(variants, which):
    from tiltgain.plots import variants_dfz_figure, variants_gain_figure

    fig = (variants_gain_figure if which == "gain" else variants_dfz_figure)(variants)
    assert covered_curves(fig) == []
    assert text_problems(fig) == []
    assert len(fig.legends[0].get_texts()) == len(variants.labels)


@pytest.mark.slow
def test_simulation_figure_keeps_its_legend_off_the_curves(clever):
    from tiltgain.io.inputs.manoeuvre_file import load_manoeuvre
    from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre
    from tiltgain.plots import simulation_figure

    man = load_manoeuvre(CONFIGS / "manoeuvres" / "step-ayd.yaml")
    runs = run_manoeuvre(clever, man, 30 / 3.6, controller_settings(clever, 30 / 3.6,
                                                                    [0.0, 0.2, 0.4], None))
    fig = simulation_figure(runs, "CLEVER (Berote, Darling & Plummer 2011, Table 1)\n"
                                  "step-ayd, 30 km/h; --gain runs: compensated steer demand")
    assert covered_curves(fig) == []
    assert text_problems(fig) == []
