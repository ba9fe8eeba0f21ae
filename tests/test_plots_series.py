"""The Bode series of ``tiltgain sweep`` (drawn once, lines redrawn per speed)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tiltgain import load_config
from tiltgain.design.bode import bode_data, with_dtc

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"


@pytest.fixture(scope="module")
def items():
    cfg = load_config(CLEVER)
    return [(with_dtc(cfg, bode_data(cfg, v, (0.0, 0.3))), f"{v:g} m/s") for v in (5.0, 20.0)]


@pytest.mark.slow
def test_series_pngs_are_opaque_carry_their_text_and_rerun_identically(items, tmp_path):
    from PIL import Image

    from tiltgain.plots import save_bode_series

    for run in ("a", "b"):
        (tmp_path / run).mkdir()
        save_bode_series(items, [(tmp_path / run / f"{k}.png", {"Source": f"speed {k}"})
                                 for k in range(len(items))])
    for k in range(len(items)):
        a, b = (tmp_path / run / f"{k}.png" for run in ("a", "b"))
        assert a.read_bytes() == b.read_bytes()
        with Image.open(a) as im:
            assert im.mode == "RGB" and im.size == (990, 660)
            assert im.text == {"Source": f"speed {k}"}
    # Different speeds draw different lines over the same background.
    assert (tmp_path / "a" / "0.png").read_bytes() != (tmp_path / "a" / "1.png").read_bytes()


@pytest.mark.slow
def test_series_of_unlike_figures_falls_back_to_full_redraws(items, tmp_path):
    from tiltgain.plots import save_bode_series

    cfg = load_config(CLEVER)
    odd = (bode_data(cfg, 10.0, (0.0,)), "one gain")
    save_bode_series([items[0], odd], [(tmp_path / "x.png", None), (tmp_path / "y.png", None)])
    assert (tmp_path / "x.png").stat().st_size > 0 and (tmp_path / "y.png").stat().st_size > 0
