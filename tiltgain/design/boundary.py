"""Feasibility boundaries in speed: where some gain in 0..k_max starts (or stops) meeting the
criterion, and the gain there.

At a speed V the criterion can be met when some Kδθ in [0, k_max] meets it and the
steady-state ay/ayd is positive (the row would be ``ok``). For the bundled vehicle this holds
from V* = 27.915 km/h up (20.956 km/h on eq 57, ``--actuator first-order``): below, the steer
path's rise towards 2 Hz is more than any steering gain can remove (docs/model.md). The
**feasibility boundary** V* is the lowest speed where it holds, and K* the gain there; rows
below V* are held at K* under ``sweep.infeasible = hold`` (docs/model.md gives the reasons for
this choice).

Found by bisection on speed with the exact optimiser, on a fixed lattice: every speed tried
is a multiple of :data:`TOLERANCE_KMH` (2⁻¹² km/h), the search starts from an ok row and a
neighbouring row that is not ok (or, below the table, the lowest speed of the tool's range)
and narrows the bracket to one lattice step. Each pass tries several speeds of every bracket
in one batched evaluation (:data:`CELLS_PER_PASS`: sections for one vehicle, plain
bisection for many). Where feasibility changes once between the two rows the final lattice
step is the one where it changes, whatever the rows, the passes or the other vehicles
evaluated with it: V* and K* are the same, bit for bit, on every speed grid. V* is the feasible
end of that step, within :data:`TOLERANCE_KMH` of the true boundary. K* is the least-rise
(minimax) gain at V*: where the admissible gains shrink to one point at the boundary, the gain
at its centre, which moves continuously with V; where they reach K = 0 (the worst ratio rises
from it), 0 exactly (:func:`~.intervals.centre_gain`).

The same search gives an upper boundary where the criterion stops being met at higher speed
(the kinematic law's steady state turns against the demand near 57 km/h), and both ends of any
infeasible stretch between ok rows. Nothing here does I/O.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..config import Config
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray
from ..linear.response import open_loop
from ..linear.vehicle_system import model_blocks
from ..params import SPEED_RANGE_KMH
from ..units import kmh_to_ms
from .coupled_bounds import CoupledBounds
from .feasibility import TOLERANCE_KMH, Boundary
from .intervals import (
    batch_minimum_gain,
    centre_gain,
    interval_range,
    least_rise_gains,
    level_free,
    ratio,
)
from .monotone import monotone_gain
from .optimiser import IntArray, minimum_gain
from .rowsolve import Rows, binding_rows, feasible_rows
from .schedule import frequency_grid, level_db

__all__ = ["ANCHOR_STEP_KMH", "CELLS_PER_PASS", "SPEEDS_PER_BRACKET", "feasible_at",
           "find_boundaries"]

ANCHOR_STEP_KMH = 5.0
"""Where no row of a vehicle's table is ok, its boundaries are searched from the ok speeds of
this lattice (5, 10, ... km/h over :data:`~tiltgain.params.SPEED_RANGE_KMH`, the same for
every table): the nearest on either side of each row. A stretch of feasible speeds narrower
than this between two of them can be missed (an assumption of this tool)."""

CELLS_PER_PASS = 4096
"""Speeds × frequencies tried per pass over all brackets (at least one speed per bracket, at
most :data:`SPEEDS_PER_BRACKET`): 17 speeds of one bracket on the whole default grid of 232
frequencies, bisection for many vehicles."""

SPEEDS_PER_BRACKET = 127
"""At most this many speeds of one bracket per pass (7 bits of V*): on the few frequencies
that decide a bracket the cost of a pass is then still mostly its fixed part."""

_ANCHOR_CELLS = 2 ** 20
"""Speeds × frequencies of the anchor lattice tried in one evaluation (vehicles at a time)."""

_MINIMAX_DB = -200.0
"""A level below any row's minimax, so that the least-rise search finds the minimax of a row
that meets the criterion (K* at V*)."""


def feasible_at(config: Config, params: ParamSet, speeds_kmh: FloatArray,
                freq_hz: FloatArray | None = None) -> BoolArray:
    """Whether each row would be ``ok``: vehicle ``i`` of ``params`` at ``speeds_kmh[i, j]``.

    Parameters
    ----------
    speeds_kmh : ndarray
        Shape (N, M) [km/h], one row of speeds per vehicle of ``params``.
    freq_hz : ndarray, optional
        The criterion grid (default :func:`~.schedule.frequency_grid` of the sweep's
        settings; on part of it the answer is necessary, not sufficient).
    """
    s = config.sweep
    freq = frequency_grid(s.band, s.points_per_decade) if freq_hz is None else freq_hz
    return feasible_rows(config, _rows(params, speeds_kmh, freq)).reshape(np.shape(speeds_kmh))


def _rows(params: ParamSet, speeds_kmh: FloatArray, freq: FloatArray) -> Rows:
    """The criterion's rows of vehicle ``i`` at ``speeds_kmh[i, j]`` with the law's own demand
    gains, on ``freq`` [Hz]."""
    v = np.asarray(kmh_to_ms(speeds_kmh), dtype=float)
    ol = open_loop(model_blocks(params, v), freq, with_dfz=False)
    with np.errstate(all="ignore"):
        cl = ol.law_loop(params, params.base.controller.steer_demand, with_dfz=False)
    return Rows.of(cl, ol.stable)


def find_boundaries(config: Config, params: ParamSet, rows_kmh: Sequence[float],
                    ok: BoolArray, between: BoolArray | None = None,
                    below_table: bool = False) -> list[tuple[Boundary, ...]]:
    """The feasibility boundaries of each vehicle next to its table rows.

    Parameters
    ----------
    config : Config
    params : ParamSet
        N vehicles.
    rows_kmh : sequence of float
        The table's speeds [km/h], increasing, shape (S,).
    ok : ndarray of bool
        Shape (N, S): which rows meet the criterion.
    between : ndarray of bool, optional
        Shape (N,): the vehicles to search (default all).
    below_table : bool
        Also look for V* below the lowest row when that row is ok (down to the lowest speed
        of the tool's range, :data:`~tiltgain.params.SPEED_RANGE_KMH`).

    A searched vehicle none of whose rows is ok is searched from the ok speeds of the
    :data:`ANCHOR_STEP_KMH` lattice nearest to its rows instead (:func:`_anchored`), so that
    its boundaries are those of a table that had such a row.

    Returns
    -------
    list of tuple of Boundary
        Per vehicle, its boundaries in increasing speed: one between every ok row and a
        neighbouring row that is not ok, and with ``below_table`` V* below an ok lowest row
        (unless the vehicle is ok down there).

    Notes
    -----
    For a reference criterion the passes after the first try the speeds on the frequencies
    that decided every infeasible speed met so far (:func:`~.intervals.binding_bounds`):
    a speed infeasible there is infeasible on the whole grid, so only the feasible end of each
    final bracket is checked on the whole grid (with K*, in one pass); where it fails there,
    its deciding frequencies join the others and the search goes on from it. The brackets, and
    so V* and K*, are those of the search on the whole grid.
    """
    v = np.asarray(rows_kmh, dtype=float)
    N = params.size
    todo = np.ones(N, dtype=bool) if between is None else np.asarray(between, dtype=bool)
    found: list[tuple[int, int, int, bool]] = []   # vehicle, bad, good, bad end untested
    for i in np.flatnonzero(todo):
        row_ok = ok[i]
        for j in np.flatnonzero(row_ok):
            if j > 0 and not row_ok[j - 1]:             # infeasible just below this ok row
                found.append((int(i), _step(v[j - 1], math.floor), _step(v[j], math.ceil),
                              False))
            if j + 1 < v.size and not row_ok[j + 1]:     # infeasible just above
                found.append((int(i), _step(v[j + 1], math.ceil), _step(v[j], math.floor),
                              False))
        if below_table and v.size and row_ok[0] and v[0] > SPEED_RANGE_KMH[0]:
            found.append((int(i), _step(SPEED_RANGE_KMH[0], math.ceil),
                          _step(v[0], math.ceil), True))
    lonely = np.flatnonzero(todo & ~np.any(ok, axis=1)) if v.size else np.zeros(0, np.intp)
    if lonely.size:
        found.extend(_anchored(config, params, v, lonely))
    out: list[list[Boundary]] = [[] for _ in range(N)]
    if found:
        vehicle = np.array([f[0] for f in found])
        search = _Searches(config, params if np.array_equal(vehicle, np.arange(N))
                           else params.take(vehicle),
                           *(np.array(c) for c in zip(*found, strict=True)))
        for k, b in search.run():
            if b not in out[vehicle[k]]:
                out[vehicle[k]].append(b)
    return [tuple(sorted(b, key=lambda x: x.speed_kmh)) for b in out]


def _anchored(config: Config, params: ParamSet, rows_kmh: FloatArray, lonely: IntArray,
              ) -> list[tuple[int, int, int, bool]]:
    """Brackets for vehicles ``lonely``, none of whose rows (``rows_kmh`` [km/h]) is ok: from
    each row to the nearest ok speed of the :data:`ANCHOR_STEP_KMH` lattice above it and
    below it with no other row between (none where there is no such speed)."""
    lo, hi = SPEED_RANGE_KMH
    anchors = ANCHOR_STEP_KMH * np.arange(math.ceil(lo / ANCHOR_STEP_KMH),
                                          math.floor(hi / ANCHOR_STEP_KMH) + 1)
    s = config.sweep
    width = anchors.size * frequency_grid(s.band, s.points_per_decade).size
    per_pass = max(1, _ANCHOR_CELLS // width)
    found: list[tuple[int, int, int, bool]] = []
    for start in range(0, lonely.size, per_pass):
        idx = lonely[start:start + per_pass]
        ok = feasible_at(config, params.take(idx),
                         np.broadcast_to(anchors, (idx.size, anchors.size)).copy())
        for i, row_ok in zip(idx.tolist(), ok, strict=True):
            good = anchors[row_ok]
            for j, row in enumerate(rows_kmh):
                top = rows_kmh[j + 1] if j + 1 < rows_kmh.size else math.inf
                bottom = rows_kmh[j - 1] if j > 0 else -math.inf
                above = good[(good > row) & (good < top)]
                below = good[(good < row) & (good > bottom)]
                if above.size:
                    found.append((i, _step(row, math.floor), _step(above[0], math.ceil), False))
                if below.size:
                    found.append((i, _step(row, math.ceil), _step(below[-1], math.floor), False))
    return found


def _step(kmh: float, rounding: Any) -> int:
    """A speed [km/h] as lattice steps, rounded outwards from the bracket."""
    return int(rounding(kmh / TOLERANCE_KMH))


class _Searches:
    """The brackets of one boundary search, one per row of ``params`` (its vehicles, one
    row per bracket), in lattice steps: not ok at ``bad`` (still to be tested where
    ``test``: the end of the tool's speed range), ok at ``good`` on the columns of the
    criterion grid tried so far, and on the whole grid at ``sure``."""

    def __init__(self, config: Config, params: ParamSet, _vehicle: IntArray, bad: IntArray,
                 good: IntArray, test: BoolArray):
        s = config.sweep
        self.config, self.params = config, params
        self.freq = frequency_grid(s.band, s.points_per_decade)
        self.bad, self.good = bad.astype(np.int64), good.astype(np.int64)
        self.sure = self.good.copy()
        self.test = test.astype(bool)
        self.up = self.good > self.bad                 # infeasible below: a lower boundary
        self.dropped = np.zeros(bad.size, dtype=bool)  # feasible down to the range's end
        self.finished = np.zeros(bad.size, dtype=bool)  # its boundary found
        # the deciding columns are learnt for the reference criteria (not monotone)
        reference = s.criterion in ("no-rise", "below-demand")
        self.columns: set[int] | None = set() if reference else None
        self._subset: tuple[bytes, ParamSet] = (b"", params)

    @property
    def live(self) -> BoolArray:
        return np.asarray(((np.abs(self.good - self.bad) > 1) | self.test) & ~self.dropped)

    def run(self) -> list[tuple[int, Boundary]]:
        """Narrow, verify and narrow again until every bracket is one lattice step."""
        first, out = True, list[tuple[int, Boundary]]()
        while True:
            while np.any(self.live):
                self._narrow(first)
                first = False
            idx = np.flatnonzero(~self.finished & ~self.dropped)
            rows, k = self._verify()
            if k.size:
                out.extend(zip(idx[k].tolist(), _boundaries(self.config, rows, k, idx[k], self),
                               strict=True))
            if not np.any(self.live):
                return out

    def _narrow(self, first: bool) -> None:
        """One pass: speeds inside every open bracket (and, the first time, its bad end) in
        one batched evaluation, on the whole grid the first time (or for ``monotone``)."""
        live = self.live
        whole = first or not self.columns   # monotone, or no deciding column learnt yet
        width = self.freq.size if whole or self.columns is None else max(1, len(self.columns))
        inner = min(SPEEDS_PER_BRACKET,
                    max(1, CELLS_PER_PASS // (width * int(np.count_nonzero(live)))))
        gap = np.abs(self.good - self.bad)
        sign = np.where(self.up, 1, -1)
        step = gap[:, None] * np.arange(1, inner + 1) // (inner + 1)
        if first:
            step = np.concatenate([np.zeros((gap.size, 1), dtype=np.int64), step], axis=1)
        points = np.where(live[:, None], self.bad[:, None] + sign[:, None] * step,
                          self.good[:, None])
        ok = np.ones(points.shape, dtype=bool)
        ok[live] = self._feasible(np.flatnonzero(live), points[live], whole)
        # distances from the feasible end: the nearest infeasible point is the new bad end
        dist = np.abs(self.good[:, None] - points)
        bad_d = np.min(np.where(ok, np.iinfo(np.int64).max, dist), axis=1)
        none = bad_d == np.iinfo(np.int64).max
        self.dropped |= live & self.test & none
        bad_d = np.where(none, gap, bad_d)
        good_d = np.max(np.where(ok & (dist < bad_d[:, None]), dist, 0), axis=1)
        move = live & ~self.dropped
        new_good = self.good - sign * good_d
        if whole:
            self.sure = np.where(move & (good_d > 0), new_good, self.sure)
        self.bad = np.where(move, self.good - sign * bad_d, self.bad)
        self.good = np.where(move, new_good, self.good)
        self.test &= ~move

    def _vehicles(self, idx: IntArray) -> ParamSet:
        """The rows ``idx`` of the searched vehicles (the last subset kept: its blocks that do
        not depend on speed are made once)."""
        if idx.size == self.params.size:
            return self.params
        key = idx.tobytes()
        if self._subset[0] != key:
            self._subset = (key, self.params.take(idx))
        return self._subset[1]

    def _feasible(self, idx: IntArray, points: IntArray, whole: bool) -> BoolArray:
        """Feasibility at the lattice points of brackets ``idx`` (one row each), on the whole
        grid (its deciding columns kept for later passes) or on those columns."""
        cols = None if whole or not self.columns else np.array(sorted(self.columns),
                                                                dtype=np.intp)
        freq = self.freq if cols is None else self.freq[cols]
        speeds = np.asarray(points * TOLERANCE_KMH, dtype=float)
        ok, binding = binding_rows(self.config, _rows(self._vehicles(idx), speeds, freq))
        if cols is None:
            self._learn(binding, ok)
        return ok.reshape(points.shape)

    def _learn(self, binding: IntArray, ok: BoolArray) -> None:
        """Keep the columns that decided the speeds found infeasible on the whole grid."""
        if self.columns is not None:
            self.columns.update(np.unique(binding[~ok]).tolist())
            self.columns.discard(-1)

    def _verify(self) -> tuple[Rows, IntArray]:
        """Every closed bracket's feasible end on the whole grid: the rows there (one per
        bracket verified) and the brackets whose end holds (or is the sure one); the others
        open again from it."""
        idx = np.flatnonzero(~self.finished & ~self.dropped)
        speeds = np.asarray(self.good[idx, None] * TOLERANCE_KMH, dtype=float)
        rows = _rows(self._vehicles(idx), speeds, self.freq)
        ok, binding = binding_rows(self.config, rows)
        self._learn(binding, ok)
        fails = ~ok & (self.good[idx] != self.sure[idx])
        again = idx[fails]
        self.bad[again], self.good[again] = self.good[again], self.sure[again]
        self.finished[idx[~fails]] = True
        return rows, np.flatnonzero(~fails)


def _minimax(config: Config, rows: Rows, idx: IntArray) -> tuple[FloatArray, FloatArray]:
    """The least-rise gain and its worst ratio [dB] of the rows ``idx``, which meet a
    reference criterion: searched from their admissible gains at the tolerance down, the
    middle of the admissible gains at the least level."""
    s = config.sweep
    if rows.c is not None:
        return _coupled_minimax(config, rows, idx)
    a, b = rows.a[idx], rows.b[idx]
    ref = rows.reference(s.criterion, idx)
    alpha, beta, na2 = level_free(a, b)
    level = 10.0 ** (s.tol / 20.0)
    lo, hi = interval_range(alpha, beta, na2, ref ** 2, np.full(idx.size, level), s.k_max)
    gains = np.zeros(idx.size)
    m, rest = np.flatnonzero(lo <= hi), np.flatnonzero(~(lo <= hi))
    if m.size:
        gains[m] = least_rise_gains(a[m], b[m], ref[m], alpha[m], beta[m], na2[m],
                                    10.0 ** (_MINIMAX_DB / 20.0), s.k_max,
                                    known=(level, lo[m], hi[m]), centre=True)
    if rest.size:  # an end kept because it is the ok row itself (not on the lattice)
        gains[rest] = batch_minimum_gain(a[rest], b[rest], ref[rest], _MINIMAX_DB,
                                         s.k_max)[0]
    worst = np.max(ratio(a, b, ref, gains), axis=1)
    with np.errstate(divide="ignore"):
        return gains, 20.0 * np.log10(worst)


def _coupled_minimax(config: Config, rows: Rows, idx: IntArray,
                     ) -> tuple[FloatArray, FloatArray]:
    """:func:`_minimax` under the coupled servo: every row bisected on the level at once
    (:meth:`~.coupled_bounds.CoupledBounds.least_levels`: the bisection of
    :func:`~.optimiser.bisect_levels` on the columns that decide, checked on the whole grid; the
    same levels as on the whole grid), the gain
    the middle of the admissible gains at the least level; rows the interval form does not
    cover (some α <= 0) by the single-row bisection (:func:`~.optimiser.minimum_gain`)."""
    s = config.sweep
    level = 10.0 ** (s.tol / 20.0)
    form = CoupledBounds(rows, idx, s.criterion)
    lo, hi, single, binding = form.at(level, s.k_max)
    ok = (lo <= hi) & ~single
    low = np.full(idx.size, 10.0 ** (_MINIMAX_DB / 20.0))
    top = form.least_levels(low, np.where(ok, level, np.inf), s.k_max, binding)
    g_lo, g_hi, _, _ = form.at(np.where(ok, top, level), s.k_max)
    gains = centre_gain(g_lo, g_hi)
    worst = np.zeros(idx.size)
    if ok.any():
        worst[ok] = rows.worst(s.criterion, idx[ok], gains[ok])[0]
    for j in np.flatnonzero(~ok):
        m = minimum_gain(rows.bounds(s.criterion, int(idx[j])), _MINIMAX_DB, s.k_max)
        gains[j], worst[j] = m.gain, m.rise_db
    return gains, worst


def _boundaries(config: Config, rows: Rows, idx: IntArray, brackets: IntArray,
                search: _Searches) -> list[Boundary]:
    """The boundaries of the ``brackets`` of ``search`` (the rows ``idx`` of ``rows``, at
    their feasible ends): K* there."""
    s = config.sweep
    if s.criterion == "monotone":
        found = [monotone_gain(rows.a[k], rows.b[k], _MINIMAX_DB, s.k_max,
                               e=rows.fraction(k)) for k in idx]
        gains = np.array([m.gain for m in found])
        worst = np.array([m.rise_db for m in found])
    else:
        gains, worst = _minimax(config, rows, idx)
    return [Boundary(speed_kmh=float(search.good[k]) * TOLERANCE_KMH,
                     other_kmh=float(search.bad[k]) * TOLERANCE_KMH,
                     gain=float(gains[j]), excess_db=level_db(float(worst[j]) - s.tol),
                     infeasible_side="below" if search.up[k] else "above")
            for j, k in enumerate(brackets)]
