"""Canonical numbers: what another machine's last bits cannot change (issue 16 item 4).

Two machines whose floating-point results differ in the last bits of a double must write the
same bytes, or an exact ``tiltgain check`` fails there for the wrong reason (as when
``4.05546e-10`` became ``4.05544e-10`` in a dB field). The writers round every number to a
documented resolution first (``tiltgain.io.formats.text``); here every computed value of a
schedule is perturbed by a few ULP, as another platform's libm or summation order would, and
every file of every format must come out byte for byte the same.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tiltgain.design.sweep import COLUMNS
from tiltgain.io.formats.provenance import TableSettings
from tiltgain.io.formats.tables import FORMATS, outputs
from tiltgain.io.formats.text import c_float, float_text, json_text, rounded

SETTINGS = TableSettings(formats=FORMATS, c_prefix="clever_", cal_prefix="clever_")


def _files(schedule):
    return {name: text for fmt in FORMATS for name, text in outputs(schedule, fmt, SETTINGS)}


def _perturbed(schedule, rng, ulps: int):
    def shake(x: float) -> float:
        steps = int(rng.integers(-ulps, ulps + 1))
        for _ in range(abs(steps)):
            x = float(np.nextafter(x, np.inf if steps > 0 else -np.inf))
        return x

    rows = []
    for row in schedule.rows:
        values = {k: shake(getattr(row, k)) for k in COLUMNS
                  if k not in ("speed_kmh", "status")}
        rows.append(dataclasses.replace(row, **values))
    check = schedule.check
    if check is not None:
        check = dataclasses.replace(check, rise_db=np.array([shake(x) for x in check.rise_db]),
                                    steady_state=np.array([shake(x) for x in
                                                           check.steady_state]))
    return dataclasses.replace(schedule, rows=tuple(rows), check=check)


@pytest.mark.parametrize("seed", range(6))
def test_last_bit_differences_do_not_change_any_byte(schedule, seed):
    base = _files(schedule)
    other = _files(_perturbed(schedule, np.random.default_rng(seed), ulps=4))
    for name, text in base.items():
        assert other[name] == text, name


def test_levels_below_the_resolution_are_zero_and_floats_look_like_floats():
    # the case of the issue: rounding noise in a dB field on two machines
    assert float_text(4.05546e-10, "worst_excess_between_ok_rows_db") == "0.0"
    assert float_text(-4.05544e-10, "criterion_excess_db") == "0.0"
    assert float_text(4.9e-7, "x_db") == "0.0" and float_text(5.1e-7, "x_db") == "1e-06"
    assert rounded(14.87534567, "worst_excess_db") == 14.8753
    assert float_text(4.05546e-10) == "4.05546e-10"          # no resolution without a name
    assert [float_text(x) for x in (10, 0.0, -0.0, 1e-5, 123456789.0)] == \
        ["10.0", "0.0", "0.0", "1e-05", "1.23457e+08"]
    assert [c_float(x) for x in (1.0, 2.0 ** -6, 1e-5)] == ["1.0f", "0.015625f", "1e-05f"]
    assert c_float(0.1, digits=9) == "0.1f"
    assert '"a_db": 0.0' in json_text({"a_db": 3e-10})
    assert '"b": 3e-10' in json_text({"b": 3e-10})
    assert '"c_db": [\n    0.0,\n    1.0\n  ]' in json_text({"c_db": [1e-9, 1.0]})


@pytest.mark.parametrize("name", [None, "ay_mag_db"])
def test_a_column_is_written_as_each_value_alone_and_refuses_a_non_finite_value(name):
    """float_column (the long time series) against the definition of float_text: Python's
    correctly rounded 6 digits of the value after its resolution, in float form."""
    from tiltgain.errors import ModelError
    from tiltgain.io.formats.text import float_column

    def definition(x: float) -> str:
        if name:
            x = round(x, 6)
        x = float(f"{x:.6g}")
        text = f"{0.0 if x == 0 else x:.6g}"
        return text if "." in text or "e" in text else text + ".0"

    rng = np.random.default_rng(3)
    values = np.concatenate([rng.uniform(-1, 1, 4000) * 10.0 ** rng.integers(-12, 12, 4000),
                             np.round(rng.uniform(-1e3, 1e3, 1000), 3),
                             [0.0, -0.0, 9.999995, 4.9e-7, -4.9e-7, 1e22, 5e-324]])
    assert float_column(values, name) == [definition(x) for x in values.tolist()]
    assert float_column(values, name) == [float_text(x, name) for x in values]
    with pytest.raises(ModelError, match="non-finite"):
        float_column(np.array([1.0, np.nan]), name)
