"""Feasibility boundaries in speed: where some gain in 0..k_max starts (or stops) meeting the
criterion, and the gain there.

At a speed V the criterion can be met when some Kδθ in [0, k_max] meets it and the
steady-state ay/ayd is positive (the row would be ``ok``). For the bundled vehicle this holds
from about 20.4 km/h up: below, the steer path's rise towards 2 Hz is more than any steering
gain can remove (docs/model.md). The **feasibility boundary** V* is the lowest speed where it
holds, and K* the gain there; rows below V* are held at K* under ``sweep.infeasible = hold``
(docs/vehicle-file.md gives the reasons for this choice).

Found without any dependence on the table's speeds: on the lattice of every
:data:`LATTICE_KMH` km/h (1, 2, 3, ... km/h), the lattice points from the nearest ok row
towards the infeasible side are evaluated until one is infeasible; that lattice step is then
cut :data:`PASSES` times into :data:`SECTIONS` parts, each cut one batched evaluation of the
exact optimiser at every interior point. The bracket and every speed evaluated depend only on
the vehicle and the criterion, so V* and K* are the same, bit for bit, for every table that
has an ok row on the feasible side; V* is the feasible end of the final bracket, within
:data:`TOLERANCE_KMH` of the true boundary (if feasibility changes once in that lattice step).
K* is the least-rise (minimax) gain at V*: where the admissible gains shrink to one point at
the boundary, the gain at its centre, which moves continuously with V.

The same search gives an upper boundary where the criterion stops being met at higher speed
(the kinematic law's steady state turns against the demand near 57 km/h), and both ends of any
infeasible stretch between ok rows. Nothing here does I/O.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import Config
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray
from ..linear.response import demand, open_loop
from ..linear.vehicle_system import model_blocks
from ..params import SPEED_RANGE_KMH
from ..units import kmh_to_ms
from .intervals import batch_minimum_gain
from .monotone import monotone_gain
from .rowsolve import OK, Rows, optimise_rows
from .schedule import frequency_grid, level_db

__all__ = ["LATTICE_KMH", "SECTIONS", "PASSES", "TOLERANCE_KMH", "Boundary", "feasible_at",
           "find_boundaries"]

LATTICE_KMH = 1.0
"""Spacing of the fixed speed lattice the search starts from [km/h] (an assumption: a
feasible or infeasible stretch narrower than this between two ok rows can be missed)."""

SECTIONS = 64
"""Parts each bracket is cut into per pass (one batched evaluation of SECTIONS − 1 speeds)."""

PASSES = 2
"""Cuts of the lattice step."""

TOLERANCE_KMH = LATTICE_KMH / SECTIONS ** PASSES
"""Width of the final bracket [km/h]: V* is within it of the true boundary (2.4e-4 km/h)."""

_MINIMAX_DB = -200.0
"""A level below any row's minimax, so that the least-rise search finds the minimax of a row
that meets the criterion (K* at V*)."""


@dataclass(frozen=True)
class Boundary:
    """One feasibility boundary of one vehicle.

    Attributes
    ----------
    speed_kmh : float
        The feasible end of the final bracket [km/h] (V* for the lowest lower boundary).
    other_kmh : float
        The infeasible end [km/h], :data:`TOLERANCE_KMH` away.
    gain : float
        The least-rise (minimax) Kδθ at ``speed_kmh`` [rad/rad] (K*): the gain held on the
        infeasible side.
    excess_db : float
        The criterion's worst excess over tol at ``gain`` [dB] (<= 0: it meets the criterion).
    infeasible_side : str
        ``"below"``: no gain meets the criterion just below (a lower boundary, V*);
        ``"above"``: just above.
    """

    speed_kmh: float
    other_kmh: float
    gain: float
    excess_db: float
    infeasible_side: str

    @property
    def speed_ms(self) -> float:
        """``speed_kmh`` [m/s]."""
        return float(kmh_to_ms(self.speed_kmh))

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON outputs (speeds [km/h], gain [rad/rad], excess [dB])."""
        return {"speed_kmh": self.speed_kmh, "infeasible_side": self.infeasible_side,
                "K_dtheta": self.gain, "criterion_excess_db": self.excess_db,
                "tolerance_kmh": TOLERANCE_KMH, "lattice_kmh": LATTICE_KMH}


def feasible_at(config: Config, params: ParamSet, speeds_kmh: FloatArray) -> BoolArray:
    """Whether each row would be ``ok``: vehicle ``i`` of ``params`` at ``speeds_kmh[i, j]``.

    Parameters
    ----------
    speeds_kmh : ndarray
        Shape (N, M) [km/h], one row of speeds per vehicle of ``params``.
    """
    s = config.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    v = np.asarray(kmh_to_ms(speeds_kmh), dtype=float)
    ol = open_loop(model_blocks(params, v), freq, with_dfz=False)
    law = params.base.controller.steer_demand
    with np.errstate(all="ignore"):
        cl = ol.closed_loop(*demand(params, v, law, ol.lateral_dc), with_dfz=False)
    rows = Rows.of(cl, ol.stable)
    return np.asarray(optimise_rows(config, rows).status == OK).reshape(v.shape)


@dataclass
class _Search:
    """One bracket being cut: vehicle ``vehicle``, lattice step [lo, hi] [km/h], feasible on
    the ``feasible_high`` side."""

    vehicle: int
    lo: float
    hi: float
    feasible_high: bool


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

    Returns
    -------
    list of tuple of Boundary
        Per vehicle, its boundaries in increasing speed: one between every ok row and a
        neighbouring row that is not ok, and with ``below_table`` V* below an ok lowest row.
    """
    v = np.asarray(rows_kmh, dtype=float)
    N = params.size
    todo = np.ones(N, dtype=bool) if between is None else np.asarray(between, dtype=bool)
    scans: list[tuple[int, FloatArray, bool]] = []   # vehicle, lattice points from the ok side
    for i in np.flatnonzero(todo):
        row_ok = ok[i]
        for j in range(v.size):
            if not row_ok[j]:
                continue
            if j > 0 and not row_ok[j - 1]:       # infeasible just below this ok row
                scans.append((int(i), _lattice(v[j], v[j - 1]), True))
            if j + 1 < v.size and not row_ok[j + 1]:  # infeasible just above
                scans.append((int(i), _lattice(v[j], v[j + 1]), False))
        if below_table and v.size and row_ok[0]:
            scans.append((int(i), _lattice(v[0], SPEED_RANGE_KMH[0]), True))
    searches = _brackets(config, params, scans)
    for _ in range(PASSES):
        _cut(config, params, searches)
    found = _boundaries(config, params, searches)
    out: list[list[Boundary]] = [[] for _ in range(N)]
    for vehicle, b in found:
        if b not in out[vehicle]:
            out[vehicle].append(b)
    return [tuple(sorted(b, key=lambda x: x.speed_kmh)) for b in out]


def _lattice(from_kmh: float, to_kmh: float) -> FloatArray:
    """The lattice points from the ok row ``from_kmh`` towards ``to_kmh``, in that order
    [km/h]: starting at the lattice point at or beyond the ok row on its own (feasible) side,
    ending at the one at or beyond ``to_kmh`` (within the tool's speed range)."""
    lo, hi = (math.ceil(SPEED_RANGE_KMH[0] / LATTICE_KMH),
              math.floor(SPEED_RANGE_KMH[1] / LATTICE_KMH))
    if to_kmh < from_kmh:
        start = min(math.ceil(from_kmh / LATTICE_KMH), hi)
        stop = max(math.floor(to_kmh / LATTICE_KMH), lo)
        return np.asarray(np.arange(start, stop - 1, -1) * LATTICE_KMH, dtype=float)
    start = max(math.floor(from_kmh / LATTICE_KMH), lo)
    stop = min(math.ceil(to_kmh / LATTICE_KMH), hi)
    return np.asarray(np.arange(start, stop + 1) * LATTICE_KMH, dtype=float)


def _evaluate(config: Config, params: ParamSet, vehicles: list[int],
              speeds: list[FloatArray]) -> list[BoolArray]:
    """:func:`feasible_at` for several (vehicle, speeds) at once (padded to one length)."""
    if not vehicles:
        return []
    width = max(x.size for x in speeds)
    grid = np.array([np.concatenate([x, np.full(width - x.size, x[-1])]) for x in speeds])
    ok = feasible_at(config, params.take(np.array(vehicles)), grid)
    return [ok[k, :x.size] for k, x in enumerate(speeds)]


def _brackets(config: Config, params: ParamSet,
              scans: list[tuple[int, FloatArray, bool]]) -> list[_Search]:
    """The lattice step of each scan where feasibility changes (the first infeasible point
    from the ok side and the lattice point before it)."""
    scans = [s for s in scans if s[1].size >= 2]
    oks = _evaluate(config, params, [s[0] for s in scans], [s[1] for s in scans])
    out = []
    for (i, points, downward), feasible in zip(scans, oks, strict=True):
        bad = np.flatnonzero(~feasible)
        if not bad.size or bad[0] == 0:
            continue  # feasible all the way (or the ok row's lattice point is not)
        k = int(bad[0])
        a, b = float(points[k]), float(points[k - 1])  # infeasible, feasible
        out.append(_Search(i, min(a, b), max(a, b), feasible_high=downward))
    return out


def _cut(config: Config, params: ParamSet, searches: list[_Search]) -> None:
    """One pass: every bracket cut into SECTIONS parts, all interior speeds in one batch."""
    inner = [np.array([s.lo + (s.hi - s.lo) * k / SECTIONS for k in range(1, SECTIONS)])
             for s in searches]
    oks = _evaluate(config, params, [s.vehicle for s in searches], inner)
    for s, points, feasible in zip(searches, inner, oks, strict=True):
        edges = np.concatenate([[s.lo], points, [s.hi]])
        ok = np.concatenate([[not s.feasible_high], feasible, [s.feasible_high]])
        if s.feasible_high:   # the last infeasible point below the feasible run at the top
            k = int(np.flatnonzero(~ok)[-1])
            s.lo, s.hi = float(edges[k]), float(edges[k + 1])
        else:                 # the first infeasible point above the feasible run at the bottom
            k = int(np.flatnonzero(~ok)[0])
            s.lo, s.hi = float(edges[k - 1]), float(edges[k])


def _boundaries(config: Config, params: ParamSet,
                searches: list[_Search]) -> list[tuple[int, Boundary]]:
    """The minimax gain at the feasible end of every final bracket."""
    if not searches:
        return []
    s = config.sweep
    ends = np.array([[x.hi if x.feasible_high else x.lo] for x in searches])
    sub = params.take(np.array([x.vehicle for x in searches]))
    freq = frequency_grid(s.band, s.points_per_decade)
    v = np.asarray(kmh_to_ms(ends), dtype=float)
    ol = open_loop(model_blocks(sub, v), freq, with_dfz=False)
    with np.errstate(all="ignore"):
        cl = ol.closed_loop(*demand(sub, v, sub.base.controller.steer_demand, ol.lateral_dc),
                            with_dfz=False)
    rows = Rows.of(cl, ol.stable)
    if s.criterion == "monotone":
        found = [monotone_gain(rows.a[k], rows.b[k], _MINIMAX_DB, s.k_max)
                 for k in range(len(searches))]
        gains = np.array([m.gain for m in found])
        worst = np.array([m.rise_db for m in found])
    else:
        gains, _, worst, _ = batch_minimum_gain(rows.a, rows.b, rows.reference(
            s.criterion, np.arange(len(searches))), _MINIMAX_DB, s.k_max)
    out = []
    for k, x in enumerate(searches):
        speed, other = (x.hi, x.lo) if x.feasible_high else (x.lo, x.hi)
        out.append((x.vehicle, Boundary(
            speed_kmh=speed, other_kmh=other, gain=float(gains[k]),
            excess_db=level_db(float(worst[k]) - s.tol),
            infeasible_side="below" if x.feasible_high else "above")))
    return out
