"""The check between breakpoints in words: every speed range where the interpolated schedule
misses the criterion, with its cause and worst excess, and the ranges where it passes.

A **stretch** is a run of consecutive checked speeds that fail for one cause:

``no gain meets the criterion``
    with the interpolated demand gains no Kδθ in 0..k_max would meet it there (below V*,
    say: the held rows and the speeds next to them);
``below the minimum gain``
    some gain would, but the interpolated Kδθ is below the smallest of them;
``outside the gains that meet it``
    the interpolated Kδθ is above the smallest of them but not one of them (for ``no-rise``
    and ``below-demand``: above the largest);
``the steady state turns against the demand``
    the interpolated Kδd makes the steady-state ay/ayd <= 0 (no gain acts in steady state);
``no finite level``
    the criterion's level is not finite (a steady state of 0);
``the steady state is off the demand``
    the criterion holds, but the interpolated Kδd puts the steady-state ay/ayd further from 1
    than ``sweep.steady_state_tol`` (compensated steer demand law only).

Plain data and text; no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..linear.param_set import FloatArray
from ..linear.rational import BoolArray

__all__ = ["CAUSES", "Stretch", "runs", "failing_stretches", "ranges_text"]

CAUSES = ("no gain meets the criterion", "below the minimum gain",
          "outside the gains that meet it", "the steady state turns against the demand",
          "no finite level", "the steady state is off the demand")
"""What makes a checked speed fail (an index into this tuple is a speed's cause code)."""


@dataclass(frozen=True)
class Stretch:
    """A run of checked speeds where the interpolated schedule misses the criterion.

    Attributes
    ----------
    from_kmh, to_kmh : float
        The first and last failing speed of the run [km/h].
    worst_kmh : float
        Where the excess is largest [km/h].
    worst_excess_db : float or None
        The largest excess over the tolerance [dB] (None where not finite, and for the
        steady-state cause, whose speeds meet the criterion).
    cause : str
        One of :data:`CAUSES`.
    worst_steady_state : float or None
        For the steady-state cause: the steady-state ay/ayd furthest from 1 (at
        ``worst_kmh``) [1]; None for the other causes.
    """

    from_kmh: float
    to_kmh: float
    worst_kmh: float
    worst_excess_db: float | None
    cause: str
    worst_steady_state: float | None = None

    def text(self) -> str:
        """e.g. ``21-29 km/h: below the minimum gain, worst 3.1 dB at 25 km/h``."""
        where = (f"{self.from_kmh:g} km/h" if self.from_kmh == self.to_kmh
                 else f"{self.from_kmh:g}-{self.to_kmh:g} km/h")
        if self.worst_steady_state is not None:
            return (f"{where}: {self.cause}, worst ay/ayd {self.worst_steady_state:.3g} at "
                    f"{self.worst_kmh:g} km/h")
        if self.worst_excess_db is None:
            return f"{where}: {self.cause}"
        return (f"{where}: {self.cause}, worst {self.worst_excess_db:.3g} dB at "
                f"{self.worst_kmh:g} km/h")

    def phrase(self) -> str:
        """e.g. ``21-29 km/h (below the minimum gain, worst 3.1 dB at 25 km/h)``."""
        where, _, what = self.text().partition(": ")
        return f"{where} ({what})"

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON outputs (speeds [km/h], excess [dB])."""
        return {"from_kmh": self.from_kmh, "to_kmh": self.to_kmh,
                "worst_speed_kmh": self.worst_kmh, "worst_excess_db": self.worst_excess_db,
                "worst_steady_state": self.worst_steady_state, "cause": self.cause}


def runs(mask: BoolArray) -> list[tuple[int, int]]:
    """(first, last) index of every run of True in ``mask``."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def failing_stretches(speeds_kmh: FloatArray, rise_db: FloatArray, failing: BoolArray,
                      cause: npt.ArrayLike, tol_db: float,
                      steady_state: FloatArray | None = None) -> tuple[Stretch, ...]:
    """The stretches of a check: runs of failing speeds with one cause each.

    Parameters
    ----------
    speeds_kmh, rise_db : ndarray
        The checked speeds [km/h] and their worst ratio [dB].
    failing : ndarray of bool
        Where the criterion fails.
    cause : array_like of int
        An index into :data:`CAUSES` per speed (read where failing).
    tol_db : float
    steady_state : ndarray, optional
        The steady-state ay/ayd at each speed [1], for the stretches of the steady-state
        cause (their worst is the speed furthest from 1).
    """
    code = np.where(failing, np.asarray(cause, dtype=int), -1)
    out = []
    steady_cause = CAUSES.index("the steady state is off the demand")
    for c in range(len(CAUSES)):
        for a, b in runs(code == c):
            if c == steady_cause and steady_state is not None:
                k = a + int(np.argmax(np.abs(steady_state[a:b + 1] - 1.0)))
                out.append(Stretch(float(speeds_kmh[a]), float(speeds_kmh[b]),
                                   float(speeds_kmh[k]), None, CAUSES[c],
                                   float(steady_state[k])))
                continue
            seg = rise_db[a:b + 1]
            finite = np.isfinite(seg)
            if np.any(finite):
                k = a + int(np.argmax(np.where(finite, seg, -np.inf)))
                worst: float | None = float(rise_db[k]) - tol_db
            else:
                k, worst = a, None
            out.append(Stretch(float(speeds_kmh[a]), float(speeds_kmh[b]),
                               float(speeds_kmh[k]), worst, CAUSES[c]))
    return tuple(sorted(out, key=lambda x: x.from_kmh))


def ranges_text(speeds_kmh: FloatArray, mask: BoolArray) -> list[str]:
    """The runs of ``mask`` as ``a-b km/h`` (or ``a km/h``)."""
    out = []
    for a, b in runs(mask):
        lo, hi = float(speeds_kmh[a]), float(speeds_kmh[b])
        out.append(f"{lo:g} km/h" if a == b else f"{lo:g}-{hi:g} km/h")
    return out
