"""What the check between breakpoints found (:class:`BetweenCheck`), and its numerical slacks.

The record :func:`tiltgain.design.between.between_check` returns: the criterion's level and
the steady state at every speed of the dense grid, with the judgements and texts made from
them. No computation of the model here, no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..linear.param_set import FloatArray
from ..linear.rational import BoolArray
from .optimiser import IntArray
from .stretches import Stretch, failing_stretches, ranges_text, runs

__all__ = ["SLACK_DB", "STEADY_SLACK", "BetweenCheck"]

SLACK_DB = 1e-3
"""How far above the tolerance [dB] the interpolated schedule may be and still pass.

Assumption (numerical): the table's values are written with 6 significant digits, so even at
a breakpoint the written gain may sit up to ~1e-6 dB on the wrong side of the exact minimum;
1e-3 dB is far below anything measurable and far above that rounding."""

STEADY_SLACK = 1e-5
"""How far beyond ``sweep.steady_state_tol`` the steady-state ay/ayd may be and still pass.

Assumption (numerical): with Kδd written to 6 significant digits a breakpoint's own steady state
is within ~1e-6 of 1, so a tolerance of 0 still passes the breakpoints themselves."""



@dataclass(frozen=True)
class BetweenCheck:
    """The criterion on a dense speed grid with the interpolated schedule.

    Attributes
    ----------
    step_kmh : float
        Spacing of the grid [km/h].
    speeds_kmh : ndarray
        Speeds checked [km/h], the breakpoints included.
    rise_db : ndarray
        Worst ratio of the criterion at each speed [dB] (non-finite where the steady state
        is 0).
    steady_state : ndarray
        Steady-state ay/ayd at each speed with the interpolated gains [1].
    in_ok_span : ndarray of bool
        True where both neighbouring breakpoints (or the breakpoint itself) have status ok:
        the spans ``refine`` can fix.
    tol_db, slack_db : float
        The criterion's tolerance and the numerical slack [dB]: a speed passes when
        rise_db <= tol_db + slack_db.
    added_kmh : tuple of float
        Breakpoints ``refine`` added [km/h].
    cause : ndarray of int or None
        Why each failing speed fails: an index into :data:`~.stretches.CAUSES` (-1 where it
        passes).
    steady_state_tol : float or None
        The tolerance on |steady_state − 1| (``sweep.steady_state_tol``; None: not judged, the
        kinematic law): a speed fails beyond it + :data:`STEADY_SLACK`.
    """

    step_kmh: float
    speeds_kmh: FloatArray
    rise_db: FloatArray
    steady_state: FloatArray
    in_ok_span: BoolArray
    tol_db: float
    slack_db: float = SLACK_DB
    added_kmh: tuple[float, ...] = ()
    cause: IntArray | None = None
    steady_state_tol: float | None = None

    @property
    def stretches(self) -> tuple[Stretch, ...]:
        """Every run of failing speeds, rows ok or not, with its cause and worst excess."""
        cause = (self.cause if self.cause is not None
                 else np.zeros(len(self.speeds_kmh), dtype=np.intp))
        return failing_stretches(self.speeds_kmh, self.rise_db, self.failing, cause,
                                 self.tol_db, self.steady_state)

    @property
    def steady_off(self) -> BoolArray:
        """Where the steady-state ay/ayd is further from 1 than ``steady_state_tol`` (+
        :data:`STEADY_SLACK`); all False when it is not judged."""
        if self.steady_state_tol is None:
            return np.zeros(len(self.speeds_kmh), dtype=bool)
        with np.errstate(invalid="ignore"):
            return np.asarray(~(np.abs(self.steady_state - 1.0)
                                <= self.steady_state_tol + STEADY_SLACK))

    def worst_steady_state(self, mask: BoolArray | None = None,
                           ) -> tuple[float | None, float | None]:
        """(speed [km/h], steady-state ay/ayd) furthest from 1 where ``mask`` (default: the
        spans between ok rows); (None, None) where there is no speed."""
        m = self.in_ok_span if mask is None else np.asarray(mask, dtype=bool)
        off = np.where(m & np.isfinite(self.steady_state),
                       np.abs(self.steady_state - 1.0), -np.inf)
        if not np.any(np.isfinite(off)):
            return None, None
        k = int(np.argmax(off))
        return float(self.speeds_kmh[k]), float(self.steady_state[k])

    def steady_text(self) -> str:
        """The steady-state judgement in words, e.g. ``steady-state ay/ayd within 1 ± 0.15
        between ok rows (worst 1.05 at 35 km/h)``; empty when it is not judged."""
        tol = self.steady_state_tol
        if tol is None:
            return ""
        speed, worst = self.worst_steady_state()
        where = "" if speed is None else f" (worst {worst:.3g} at {speed:g} km/h)"
        n = int(np.sum(self.steady_off & self.in_ok_span))
        if n:
            return (f"steady-state ay/ayd off 1 by more than {tol:g} at {n} speeds between "
                    f"ok rows{where}")
        return f"steady-state ay/ayd within 1 ± {tol:g} between ok rows{where}"

    def summary(self) -> str:
        """One line: the worst excess, the speed ranges where it fails and passes, and the
        steady-state judgement (compensated law)."""
        speed, rise = self.worst
        text = ("no finite level of the criterion" if speed is None or rise is None
                else f"worst excess {max(rise - self.tol_db, 0.0):.3f} dB at {speed:g} km/h")
        fails = ranges_text(self.speeds_kmh, self.failing)
        passes = ranges_text(self.speeds_kmh, ~self.failing)
        if fails:
            text += "; fails " + ", ".join(fails)
        if passes:
            text += "; passes " + ", ".join(passes)
        steady = self.steady_text()
        if steady:
            text += "; " + steady
        return text

    def _worst(self, mask: BoolArray) -> tuple[float | None, float | None]:
        values = np.where(mask & np.isfinite(self.rise_db), self.rise_db, -np.inf)
        if not np.any(np.isfinite(values)):
            return None, None
        k = int(np.argmax(values))
        return float(self.speeds_kmh[k]), float(values[k])

    @property
    def worst(self) -> tuple[float | None, float | None]:
        """(speed [km/h], rise [dB]) of the worst speed of the whole grid."""
        return self._worst(np.ones(len(self.speeds_kmh), dtype=bool))

    @property
    def worst_in_ok_spans(self) -> tuple[float | None, float | None]:
        """(speed [km/h], rise [dB]) of the worst speed between breakpoints that are ok."""
        return self._worst(self.in_ok_span)

    @property
    def failing(self) -> BoolArray:
        """Where the criterion fails (rise above tol + slack, or not finite), the vehicle
        turns against the demand in a steady turn (steady-state ay/ayd <= 0: a row there is
        not ``ok`` whatever its rise), or the steady state is off 1 by more than the
        tolerance (:attr:`steady_off`)."""
        finite = np.isfinite(self.rise_db)
        return (~finite | (np.where(finite, self.rise_db, 0.0) > self.tol_db + self.slack_db)
                | ~(self.steady_state > 0) | self.steady_off)

    @property
    def passes(self) -> bool:
        """True when every checked speed between ok breakpoints passes: the criterion holds
        and the steady state is within its tolerance."""
        return not bool(np.any(self.failing & self.in_ok_span))

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON outputs (speeds [km/h], levels [dB])."""
        speed, rise = self.worst
        ok_speed, ok_rise = self.worst_in_ok_spans
        ss_speed, ss_worst = self.worst_steady_state()
        return {"step_kmh": self.step_kmh, "speeds_checked": len(self.speeds_kmh),
                "tol_db": self.tol_db, "slack_db": self.slack_db,
                "worst_speed_kmh": speed, "worst_excess_db": rise,
                "worst_speed_between_ok_rows_kmh": ok_speed,
                "worst_excess_between_ok_rows_db": ok_rise,
                "failing_speeds": int(np.sum(self.failing)),
                "failing_speeds_between_ok_rows": int(np.sum(self.failing & self.in_ok_span)),
                "min_steady_state": float(np.min(self.steady_state)),
                "max_steady_state": float(np.max(self.steady_state)),
                "steady_state_tol": self.steady_state_tol,
                "worst_steady_state_between_ok_rows": ss_worst,
                "worst_steady_state_speed_between_ok_rows_kmh": ss_speed,
                "steady_state_failing_speeds_between_ok_rows":
                    int(np.sum(self.steady_off & self.in_ok_span)),
                "passes": self.passes, "refined_rows_kmh": list(self.added_kmh),
                "failing_stretches": [x.to_dict() for x in self.stretches],
                "passing_kmh": [[float(self.speeds_kmh[a]), float(self.speeds_kmh[b])]
                                for a, b in runs(~self.failing)]}
