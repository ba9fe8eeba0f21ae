"""Drift between a committed look-up table and a fresh one: values compared with tolerances.

A value passes when ``|new − committed| <= atol·scale + rtol·|committed|``, where ``scale`` is
the largest magnitude of the committed column (at least the column's ``floor``): the absolute
tolerance scales with the column's magnitude, as OpenFAST's regression tests scale theirs to
the baseline channel. Text values (the status) must be equal. The default tolerance of each
column is in :data:`DEFAULT_TOLERANCES` and docs/ci.md. Pure: no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

__all__ = ["Tolerance", "DEFAULT_TOLERANCES", "tolerance_for", "Drift", "TableDrift",
           "compare_tables", "TABLE_ROW"]

TABLE_ROW = "(table)"
"""Row key of values that belong to the whole table (e.g. the header's TILTGAIN_ALL_OK)."""


@dataclass(frozen=True)
class Tolerance:
    """How far a column may move.

    Attributes
    ----------
    rtol : float
        Relative tolerance [1], of the committed value.
    atol : float
        Absolute tolerance [1], as a fraction of the column's scale.
    floor : float
        Smallest scale of the column [its unit]: keeps a column of zeros (e.g. a rise of 0 dB
        at every row) from having no absolute tolerance at all.
    """

    rtol: float
    atol: float
    floor: float = 0.0

    def allowed(self, committed: float, scale: float) -> float:
        """The largest difference allowed for ``committed`` in a column of ``scale``."""
        return self.atol * max(scale, self.floor) + self.rtol * abs(committed)


_GAINS = Tolerance(rtol=1e-4, atol=1e-4, floor=1e-3)
_LEVELS = Tolerance(rtol=1e-3, atol=1e-3, floor=1.0)
_FREQUENCIES = Tolerance(rtol=0.05, atol=0.0)
_DEFAULT = Tolerance(rtol=1e-4, atol=1e-4, floor=1e-9)

DEFAULT_TOLERANCES: dict[str, Tolerance] = {
    "speed_kmh": Tolerance(rtol=1e-6, atol=0.0),
    "speed_ms": Tolerance(rtol=1e-5, atol=0.0),
    "K_dtheta": _GAINS,
    "K_delta_d": _GAINS,
    "K_theta_d": _GAINS,
    "ay_steady_state": _GAINS,
    "dfz_peak_dtc": _DEFAULT,
    "dfz_peak": _DEFAULT,
    "feasible_from_kmh": Tolerance(rtol=1e-4, atol=0.0),
    "feasible_from_k_dtheta": _GAINS,
}
"""Default tolerance of the table's columns. Columns not listed: names ending in ``_db`` take
rtol 1e-3, atol 1e-3 of max(scale, 1 dB); in ``_hz`` rtol 0.05 (two steps of the 100 per decade
frequency grid: a peak's frequency moves by grid steps); any other rtol 1e-4, atol 1e-4. A
value of the whole table is looked up by its last dotted part, case aside
(``feasibility_boundary.feasible_from_kmh``, the header's ``FEASIBLE_FROM_KMH``): the
feasibility boundary V* within rtol 1e-4 (2.8e-3 km/h at V* = 27.9 km/h, 11 steps of its bisection),
K* as a gain."""


def tolerance_for(column: str, rtol: float | None = None,
                  atol: float | None = None) -> Tolerance:
    """The tolerance of ``column``: its default, with ``rtol``/``atol`` replaced if given."""
    last = column.rsplit(".", 1)[-1].lower()
    if column in DEFAULT_TOLERANCES:
        tol = DEFAULT_TOLERANCES[column]
    elif last in DEFAULT_TOLERANCES:
        tol = DEFAULT_TOLERANCES[last]
    elif column.endswith("_db"):
        tol = _LEVELS
    elif column.endswith("_hz"):
        tol = _FREQUENCIES
    else:
        tol = _DEFAULT
    if rtol is not None:
        tol = replace(tol, rtol=rtol)
    if atol is not None:
        tol = replace(tol, atol=atol)
    return tol


@dataclass(frozen=True)
class Drift:
    """One value that moved beyond its tolerance (or a row that appeared or went).

    Attributes
    ----------
    row : str
        The row's key (the speed [km/h] as the table prints it, or ``"(table)"``).
    column : str
    committed, new : float or str or None
        The values (None: the row or value is missing on that side).
    difference : float or None
        ``new − committed`` for numbers.
    tolerance : float or None
        The largest difference allowed.
    """

    row: str
    column: str
    committed: float | str | None
    new: float | str | None
    difference: float | None
    tolerance: float | None


@dataclass(frozen=True)
class TableDrift:
    """The comparison of a committed table with a fresh one.

    Attributes
    ----------
    drifts : tuple of Drift
        Every value beyond tolerance, every row only on one side, in row order.
    compared : int
        Number of values compared.
    rows : int
        Number of rows compared.
    only_committed, only_new : tuple of str
        Columns present on one side only (a change of the table's layout, not a failure).
    """

    drifts: tuple[Drift, ...]
    compared: int
    rows: int
    only_committed: tuple[str, ...]
    only_new: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """True when nothing moved beyond tolerance."""
        return not self.drifts


Rows = Mapping[str, Mapping[str, "float | str"]]


def _is_number(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def compare_tables(committed: Rows, new: Rows, rtol: float | None = None,
                   atol: float | None = None) -> TableDrift:
    """Compare two tables, each ``{row key: {column: value}}``.

    Parameters
    ----------
    committed, new : mapping
        The committed table and the fresh one, as the same extractor read them.
    rtol, atol : float, optional
        Replace every column's default relative / absolute tolerance.

    Returns
    -------
    TableDrift
    """
    # values of the whole table on one side only are a change of layout, like a new column
    if TABLE_ROW in committed and TABLE_ROW not in new:
        new = {**new, TABLE_ROW: {}}
    if TABLE_ROW in new and TABLE_ROW not in committed:
        committed = {**committed, TABLE_ROW: {}}
    columns_c = {c for r in committed.values() for c in r}
    columns_n = {c for r in new.values() for c in r}
    common = columns_c & columns_n
    scale: dict[str, float] = {}
    for column in common:
        values = [abs(float(r[column])) for r in committed.values()
                  if _is_number(r.get(column)) and math.isfinite(float(r[column]))]
        scale[column] = max(values, default=0.0)
    drifts: list[Drift] = []
    compared = 0
    keys = list(committed) + [k for k in new if k not in committed]
    for key in keys:
        if key not in new or key not in committed:
            drifts.append(Drift(key, "(row)", "present" if key in committed else None,
                                "present" if key in new else None, None, None))
            continue
        a, b = committed[key], new[key]
        for column in [c for c in a if c in common] + sorted(c for c in b
                                                              if c in common and c not in a):
            x, y = a.get(column), b.get(column)
            compared += 1
            if (isinstance(x, (int, float)) and isinstance(y, (int, float))
                    and _is_number(x) and _is_number(y)):
                fx, fy = float(x), float(y)
                tol = tolerance_for(column, rtol, atol).allowed(fx, scale[column])
                diff = fy - fx
                bad = not (math.isfinite(diff) and abs(diff) <= tol)
                if bad and not (fx == fy or (math.isnan(fx) and math.isnan(fy))):
                    drifts.append(Drift(key, column, x, y, diff, tol))
            elif x != y:
                drifts.append(Drift(key, column, x, y, None, None))
    rows = sum(1 for k in committed if k in new and committed[k] and new[k])
    return TableDrift(drifts=tuple(drifts), compared=compared, rows=rows,
                      only_committed=tuple(sorted(columns_c - columns_n)),
                      only_new=tuple(sorted(columns_n - columns_c)))
