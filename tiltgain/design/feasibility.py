"""What a feasibility boundary is, and V* as every output writes it.

A feasibility boundary (:class:`Boundary`) is a speed where some gain in 0..k_max starts (or
stops) meeting the criterion; the lowest one is V*, its gain K*. :func:`feasible_from` turns
the boundaries a sweep found (:func:`~.boundary.find_boundaries`) into the one summary
(:class:`FeasibleFrom`) that the terminal report, the JSON files, the C header's macros and the
calibration files' comments take. Nothing here does I/O.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..config import Config
from ..params import SPEED_RANGE_KMH
from ..units import kmh_to_ms

__all__ = ["TOLERANCE_KMH", "Boundary", "FEASIBILITY_STATES", "FeasibleFrom", "feasible_from"]

TOLERANCE_KMH = 2.0 ** -12
"""The lattice every speed tried lies on, and the width of the final bracket [km/h]: V* is
within it of the true boundary (2.4e-4 km/h)."""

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
                "tolerance_kmh": TOLERANCE_KMH}


FEASIBILITY_STATES = ("found", "met-at-lowest-speed", "not-met", "not-searched")
"""How a schedule's V* is known (:attr:`FeasibleFrom.state`; the C header's code is the index):

``found``
    V* lies between the lowest speed searched and the lowest row that meets the criterion
    (below it no gain in 0..k_max does), to :data:`TOLERANCE_KMH`; where no row meets it,
    V* is the lowest boundary searched from the ok speeds of the anchor lattice nearest to
    the rows (:data:`~.boundary.ANCHOR_STEP_KMH`), when that is where the criterion starts
    being met;
``met-at-lowest-speed``
    the criterion can be met at the lowest speed searched (the lowest speed of the tool's
    range, :data:`~tiltgain.params.SPEED_RANGE_KMH`, or the table's lowest row if lower): no
    V* above it (V* <= that speed);
``not-met``
    no row of the table meets the criterion and no V* was found from the anchor lattice
    (no speed of it meets the criterion, or the nearest boundary is one where it stops being
    met);
``not-searched``
    no boundary was searched (a robust schedule over a study's vehicles)."""


@dataclass(frozen=True)
class FeasibleFrom:
    """A schedule's feasibility boundary V* and gain K*, as every output writes them.

    The one summary of V* that the terminal report, schedule.json, schedule.meta.json, the C
    header's macros and the calibration files' comments take (:meth:`text`,
    :meth:`to_dict`); built by :func:`feasible_from`.

    Attributes
    ----------
    state : str
        One of :data:`FEASIBILITY_STATES`.
    speed_kmh, gain : float or None
        V* [km/h] and K* [rad/rad] where ``state`` is ``found``, else None.
    tolerance_kmh : float
        The bisection's final bracket [km/h] (:data:`TOLERANCE_KMH`).
    lowest_kmh, highest_kmh : float
        The lowest speed searched and the table's highest speed [km/h] (JSON
        ``searched_from_kmh``, None where nothing was searched, and ``table_to_kmh``).
    criterion : str
    k_max : float
        The gain range searched is 0..k_max [rad/rad].
    boundaries : tuple of Boundary
        Every boundary found (V* among them), in increasing speed.
    """

    state: str
    speed_kmh: float | None
    gain: float | None
    tolerance_kmh: float
    lowest_kmh: float
    highest_kmh: float
    criterion: str
    k_max: float
    boundaries: tuple[Boundary, ...] = ()

    @property
    def state_code(self) -> int:
        """The index of :attr:`state` in :data:`FEASIBILITY_STATES` (the C header's code)."""
        return FEASIBILITY_STATES.index(self.state)

    @property
    def others(self) -> tuple[Boundary, ...]:
        """The boundaries other than V* (where the criterion stops, or starts again, being
        met at higher speed)."""
        return tuple(b for b in self.boundaries if b.speed_kmh != self.speed_kmh
                     or b.infeasible_side != "below")

    def text(self) -> str:
        """One line, e.g. ``feasibility boundary: V* = 27.9148 km/h, K* = 0.556194 (...)``."""
        gains = f"some K_dtheta in 0..{self.k_max:g}"
        if self.state == "found":
            assert self.speed_kmh is not None and self.gain is not None
            text = (f"feasibility boundary: V* = {self.speed_kmh:.6g} km/h, K* = "
                    f"{self.gain:.6g} ({gains} meets the {self.criterion} criterion just "
                    f"above V*, none just below; bisection on speed to "
                    f"{self.tolerance_kmh:.3g} km/h)")
        elif self.state == "met-at-lowest-speed":
            text = (f"feasibility boundary: V* none ({gains} meets the {self.criterion} "
                    f"criterion at {self.lowest_kmh:g} km/h, the lowest speed searched)")
        elif self.state == "not-met":
            text = (f"feasibility boundary: V* none (no K_dtheta in 0..{self.k_max:g} meets the "
                    f"{self.criterion} criterion at any row of the table, up to "
                    f"{self.highest_kmh:g} km/h)")
        else:
            text = ("feasibility boundary: V* not searched (a robust schedule: the rows are "
                    "decided over the study's vehicles)")
        others = [f"{'up to' if b.infeasible_side == 'above' else 'from'} {b.speed_kmh:.6g} "
                  f"km/h (K_dtheta {b.gain:.6g} there)" for b in self.others]
        if others:
            text += "; it is met " + ", ".join(others)
        return text

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON outputs (None where there is no value)."""
        return {"state": self.state, "feasible_from_kmh": self.speed_kmh,
                "feasible_from_K_dtheta": self.gain, "tolerance_kmh": self.tolerance_kmh,
                "searched_from_kmh": None if self.state == "not-searched" else self.lowest_kmh,
                "table_to_kmh": self.highest_kmh,
                "boundaries": [b.to_dict() for b in self.boundaries], "text": self.text()}


def feasible_from(config: Config, rows_kmh: Sequence[float], ok: Sequence[bool],
                  boundaries: Sequence[Boundary], searched: bool = True) -> FeasibleFrom:
    """V* and K* of a schedule (:class:`FeasibleFrom`).

    Parameters
    ----------
    config : Config
    rows_kmh : sequence of float
        The table's speeds [km/h], increasing.
    ok : sequence of bool
        Which rows meet the criterion.
    boundaries : sequence of Boundary
        What :func:`find_boundaries` found next to those rows (with ``below_table``).
    searched : bool
        False when no boundary was searched (``not-searched``).
    """
    s = config.sweep
    v = [float(x) for x in rows_kmh]
    lowest = min(SPEED_RANGE_KMH[0], v[0]) if v else SPEED_RANGE_KMH[0]
    found = tuple(sorted(boundaries, key=lambda b: b.speed_kmh))
    ok_speeds = [x for x, good in zip(v, ok, strict=True) if good]
    lower = [b for b in found if b.infeasible_side == "below"]
    speed = gain = None
    if not searched:
        state = "not-searched"
    elif not ok_speeds:   # searched from the anchor lattice: V* if the lowest is a lower one
        if found and found[0].infeasible_side == "below":
            state, speed, gain = "found", found[0].speed_kmh, found[0].gain
        else:
            state = "not-met"
    elif lower and lower[0].speed_kmh <= ok_speeds[0] + TOLERANCE_KMH:
        state, speed, gain = "found", lower[0].speed_kmh, lower[0].gain
    else:
        state = "met-at-lowest-speed"
    return FeasibleFrom(state, speed, gain, TOLERANCE_KMH, lowest, v[-1] if v else lowest,
                        s.criterion, s.k_max, found)
