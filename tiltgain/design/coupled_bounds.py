"""The admissible gains of many rows under the ``coupled`` servo, at any level, at once.

Under the coupled servo a row's ay/ayd is ``(a + K·b)/(1 + K·c)`` (:class:`~.rowsolve.Rows`),
and the criterion at level c bounds it at each frequency by one quadratic inequality in K:
``|a + K·b|² <= c²·ref²·|1 + K·c|²``. Where its leading coefficient α > 0 each is an interval
of K, and a row's admissible gains are the intersection, a max and a min over the grid
(:class:`CoupledBounds`), the same roots as the single-row solver
(:func:`~.optimiser.smallest_from_quadratic`). :meth:`CoupledBounds.least_levels` finds every
row's least admissible level (the minimax) by the package's one bisection
(:func:`~.optimiser.bisect_levels`), on the few columns that decide each row.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..linear.param_set import FloatArray
from ..linear.rational import BoolArray
from .optimiser import IntArray, bisect_levels

if TYPE_CHECKING:
    from .rowsolve import Rows

__all__ = ["coupled_intervals", "coupled_binding", "CoupledBounds"]


def coupled_intervals(rows: Rows, idx: IntArray, criterion: str,
                      level: float | FloatArray, k_max: float,
                      ) -> tuple[FloatArray, FloatArray, BoolArray]:
    """[lo, hi] of the admissible gains of the coupled rows ``idx`` at once, where every bound
    ``|a + K·b|² <= level²·ref²·|1 + K·c|²`` has α = |b|² − level²·ref²·|c|² > 0 (an interval:
    the same roots as :func:`~.optimiser.smallest_from_quadratic`); ``fallback`` marks the
    rows that need the single-row solver instead (some α <= 0, or a moving reference)."""
    lo, hi, fallback, _ = coupled_binding(rows, idx, criterion, level, k_max)
    return lo, hi, fallback


def coupled_binding(rows: Rows, idx: IntArray, criterion: str,
                    level: float | FloatArray, k_max: float,
                    ) -> tuple[FloatArray, FloatArray, BoolArray, IntArray]:
    """:func:`coupled_intervals` and, per row, the columns that decide it (as
    :func:`~.intervals.binding_bounds`: of the largest lower end, of the smallest upper end and
    of a bound no gain meets, column 0 if none; -1 on the rows that fall back), shape (R, 3):
    an empty interval stays empty on any set of columns holding these."""
    return CoupledBounds(rows, idx, criterion).at(level, k_max)


_TREE_CELLS = 512
"""Bounds (rows × columns × levels) one bisection call may test at once: a call on fewer
costs mostly its fixed part, so levels of several steps are tested together
(:func:`~.optimiser.bisect_levels`'s ``depth``)."""


_COLUMN_ROUNDS = 8
"""Rounds of :meth:`CoupledBounds.least_levels` on the columns that decide before a row left
is bisected on the whole grid (one round is the rule, two rare)."""


def _tree_depth(width: int) -> int:
    """Steps per call of a bisection whose every level tests ``width`` bounds (at most 5)."""
    depth = 1
    while depth < 5 and (2 ** (depth + 1) - 1) * width <= _TREE_CELLS:
        depth += 1
    return depth


class CoupledBounds:
    """The level-free parts of the coupled rows ``idx``'s bounds (|a|², |b|², |c|², Re(a·b̄),
    Re c, ref²), computed once for a search that tests many levels on them
    (:meth:`at`: :func:`coupled_binding`)."""

    def __init__(self, rows: Rows, idx: IntArray, criterion: str):
        assert rows.c is not None
        a, b, c = rows.a[idx], rows.b[idx], rows.c[idx]
        self.ref2 = (rows.reference(criterion, idx) ** 2)[:, None]
        self.nb2, self.nc2, self.na2 = np.abs(b) ** 2, np.abs(c) ** 2, np.abs(a) ** 2
        self.ab, self.cr = (a * np.conj(b)).real, c.real
        moving = np.zeros(idx.size, dtype=bool)
        if criterion == "no-rise" and rows.steady_varies is not None:
            moving = rows.steady_varies[idx]
        self.moving = moving

    def columns(self, rows: IntArray, cols: IntArray) -> CoupledBounds:
        """The rows ``rows`` (positions in ``idx``) on their own grid columns only, ``cols[i]``
        for ``rows[i]`` (shape (len(rows), K); a column may repeat). Every bound's arithmetic
        is elementwise, so a column's interval is the same bits as on the whole grid, and a
        row's admissible set on its columns contains its set on the whole grid."""
        out = object.__new__(CoupledBounds)
        out.ref2, out.moving = self.ref2[rows], self.moving[rows]
        out.nb2, out.nc2, out.na2, out.ab, out.cr = (
            np.take_along_axis(x[rows], cols, axis=1)
            for x in (self.nb2, self.nc2, self.na2, self.ab, self.cr))
        return out

    def least_levels(self, low: FloatArray, high: FloatArray, k_max: float,
                     seed: IntArray) -> FloatArray:
        """:func:`~.optimiser.bisect_levels` of every row from [low, high] (rows with a
        non-finite ``high`` not searched) with :meth:`at`'s test on the whole grid, run on a
        few columns of each row.

        Row ``i`` is bisected on the columns ``seed[i]`` (shape (R, m); -1 ignored), and its
        least level is then tested on the whole grid. A level no gain meets on some columns
        is met on none, and a level the whole grid admits is admitted at every higher level,
        so where the whole grid admits the least level every step of the bisection went as on
        the whole grid: the answer is the same, bit for bit. Where it does not, the columns
        that decide it there join the row's and the row is bisected again (on the whole grid
        after :data:`_COLUMN_ROUNDS` rounds).
        """
        top = np.array(high, dtype=float)
        cols = np.asarray(seed, dtype=np.intp).reshape(top.size, -1)
        cols = np.where(cols >= 0, cols, np.max(cols, axis=1, initial=0)[:, None])
        pending = np.flatnonzero(np.isfinite(top))
        for rounds in range(_COLUMN_ROUNDS + 1):
            if not pending.size:
                break
            whole = rounds == _COLUMN_ROUNDS or not cols.shape[1]
            part = self if whole else self.columns(pending, cols[pending])
            rows = pending if whole else np.arange(pending.size)

            def admissible(active: IntArray, mid: FloatArray, rows: IntArray = rows,
                           part: CoupledBounds = part) -> BoolArray:
                lo, hi, _, _ = part.at(mid, k_max, rows[active])
                return np.asarray(lo <= hi)

            width = part.nb2.shape[1] * pending.size
            found = bisect_levels(np.asarray(low, dtype=float)[pending], top[pending],
                                  admissible, depth=_tree_depth(width))
            if whole:
                top[pending] = found
                break
            lo, hi, _, binding = self.at(found, k_max, pending)
            holds = lo <= hi
            top[pending[holds]] = found[holds]
            pending = pending[~holds]
            extra = np.zeros((top.size, binding.shape[1]), dtype=np.intp)
            extra[pending] = binding[~holds]          # no fallback row is searched: all >= 0
            cols = np.concatenate([cols, extra], axis=1)
        return top

    def at(self, level: float | FloatArray, k_max: float, sub: IntArray | None = None,
           ) -> tuple[FloatArray, FloatArray, BoolArray, IntArray]:
        """:func:`coupled_binding` at ``level`` (one per row of ``sub``, or a scalar) for the
        rows ``sub`` (positions in ``idx``; all by default)."""
        pick: IntArray | slice = slice(None) if sub is None else sub
        ref2, nb2, nc2 = self.ref2[pick], self.nb2[pick], self.nc2[pick]
        n = ref2.shape[0]
        c2 = (np.asarray(level, dtype=float) ** 2 + np.zeros(n))[:, None]
        alpha = nb2 - c2 * ref2 * nc2
        beta = self.ab[pick] - c2 * ref2 * self.cr[pick]
        gamma = self.na2[pick] - c2 * ref2
        scale = nb2 + c2 * ref2 * nc2
        fallback = ~np.all(alpha > 1e-12 * scale, axis=1) | self.moving[pick]
        with np.errstate(invalid="ignore", divide="ignore"):
            disc = beta * beta - alpha * gamma
            root = np.sqrt(np.maximum(disc, 0.0))
            q = -(beta + np.copysign(root, beta))
            r1 = q / alpha
            r2 = np.where(q != 0, gamma / q, 0.0)
        lower, upper, none = np.minimum(r1, r2), np.maximum(r1, r2), disc < 0
        i_lo, i_hi, i_bad = (np.argmax(lower, axis=1), np.argmin(upper, axis=1),
                             np.argmax(none, axis=1))
        at = np.arange(n)
        lo = np.maximum(0.0, lower[at, i_lo])
        hi = np.minimum(k_max, upper[at, i_hi])
        hi = np.where(none[at, i_bad], -np.inf, hi)
        binding = np.where(fallback[:, None], -1, np.stack([i_lo, i_hi, i_bad], axis=1))
        return lo, hi, fallback, binding
