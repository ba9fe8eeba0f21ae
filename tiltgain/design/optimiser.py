"""Exact minimum steering gain on a frequency grid.

Every criterion is a set of bounds, one per grid frequency (or pair of frequencies)::

    |n_a + K·n_b| <= c·|d_a + K·d_b|,        c = 10^(tol/20)

where ``H = n_a + K·n_b`` is the closed-loop ay/ayd, which is affine in the steering gain K,
and the right side is the criterion's reference: the steady-state value (``no-rise``), 1
(``below-demand``) or the response at a lower frequency (``monotone``). Squaring turns each
bound into a quadratic inequality ``α·K² + 2β·K + γ <= 0``, whose solution set is an interval
(α > 0), a half-line (α = 0), or the line minus an open interval (α < 0). The smallest
admissible K >= 0 is found exactly from the roots: the intersection of the intervals, then a
pass over the excluded intervals. No scan, no tolerance-driven search.

When no K in [0, k_max] is admissible, the gain that minimises the worst rise is wanted. The
admissible set grows with c, so the least c at which it is non-empty is found by bisection on
c (to a relative 1e-13, :func:`bisect_levels`, the one bisection of the package), each step
being the exact test above; the gain is the smallest admissible one at that level. For
``no-rise`` and ``below-demand`` the worst rise is convex in K, so this is the global
minimiser.

This module holds the definitions on explicit bounds, one set at a time; the batched forms for
many rows are :mod:`.intervals` (reference bounds) and :mod:`.monotone` (pair bounds).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..choices import CRITERIA
from ..linear.param_set import FloatArray
from ..linear.rational import BoolArray, ComplexArray

__all__ = ["Bounds", "criterion_bounds", "smallest_admissible_gain", "smallest_from_quadratic",
           "smallest_from_quartic",
           "GainChoice", "worst_rise", "bisect_levels", "minimum_gain", "LEVEL_RTOL"]

IntArray = npt.NDArray[np.intp]

LEVEL_RTOL = 1e-13
"""Relative width [1] at which the bisection on the level c stops."""


@dataclass(frozen=True)
class Bounds:
    """Bounds ``|n_a + K·n_b| <= c·|d_a + K·d_b|``, one per row.

    Attributes
    ----------
    n_a, n_b, d_a, d_b : ndarray
        Complex coefficients, all of the same length.
    index : ndarray of int
        Grid index of the frequency each bound constrains (its numerator's), for reports.
    """

    n_a: ComplexArray
    n_b: ComplexArray
    d_a: ComplexArray
    d_b: ComplexArray
    index: IntArray
    e_b: ComplexArray | None = None
    f_b: ComplexArray | None = None

    @property
    def quartic(self) -> bool:
        """Whether the bounds are ``|n_a + K·n_b|·|1 + K·e_b| <= c·|d_a + K·d_b|·|1 + K·f_b|``
        (a response and a reference that are both linear-fractional in K: the ``coupled``
        servo with a steady state that moves with K), quartic in K once squared."""
        return self.e_b is not None and self.f_b is not None

    def ratio(self, gain: float) -> FloatArray:
        """|n_a + K·n_b| / |d_a + K·d_b| for every bound (inf where the reference is 0)."""
        num = np.abs(self.n_a + gain * self.n_b)
        den = np.abs(self.d_a + gain * self.d_b)
        if self.e_b is not None and self.f_b is not None:
            num = num * np.abs(1.0 + gain * self.e_b)
            den = den * np.abs(1.0 + gain * self.f_b)
        with np.errstate(divide="ignore", invalid="ignore"):
            out = num / den
        return np.where(den > 0, out, np.where(num > 0, np.inf, 1.0))


def criterion_bounds(criterion: str, h_dtc: ComplexArray, h_per_gain: ComplexArray,
                     steady: float) -> Bounds:
    """The bounds that express a criterion for ``H(K) = h_dtc + K·h_per_gain``.

    Parameters
    ----------
    criterion : {"no-rise", "monotone", "below-demand"}
        ``no-rise``: |H| <= |H(0)| on the grid; ``below-demand``: |H| <= 1; ``monotone``:
        |H(f_j)| <= |H(f_i)| for every pair of grid frequencies f_i < f_j.
    h_dtc, h_per_gain : ndarray
        Complex response parts on an increasing frequency grid.
    steady : float
        H at s = 0 (independent of K).

    Returns
    -------
    Bounds
    """
    n = len(h_dtc)
    if criterion in ("no-rise", "below-demand"):
        ref = abs(steady) if criterion == "no-rise" else 1.0
        return Bounds(h_dtc, h_per_gain, np.full(n, ref, dtype=complex),
                      np.zeros(n, dtype=complex), np.arange(n))
    if criterion == "monotone":
        i, j = np.triu_indices(n, k=1)
        return Bounds(h_dtc[j], h_per_gain[j], h_dtc[i], h_per_gain[i], j)
    raise ValueError(f"unknown criterion {criterion!r}; expected one of {CRITERIA}")


def _quadratic(b: Bounds, level: float) -> tuple[FloatArray, FloatArray, FloatArray,
                                                 FloatArray]:
    """Coefficients of α·K² + 2β·K + γ <= 0 for every bound."""
    c2 = level * level
    alpha = np.abs(b.n_b) ** 2 - c2 * np.abs(b.d_b) ** 2
    beta = (b.n_a * np.conj(b.n_b)).real - c2 * (b.d_a * np.conj(b.d_b)).real
    gamma = np.abs(b.n_a) ** 2 - c2 * np.abs(b.d_a) ** 2
    scale = np.abs(b.n_b) ** 2 + c2 * np.abs(b.d_b) ** 2
    return alpha, beta, gamma, scale


def _roots(alpha: FloatArray, beta: FloatArray, gamma: FloatArray, disc: FloatArray,
           ) -> tuple[FloatArray, FloatArray]:
    """Both roots of α·K² + 2β·K + γ (α != 0, disc = β² − αγ >= 0), smaller first."""
    q = -(beta + np.copysign(np.sqrt(disc), beta))  # no cancellation between β and √disc
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = q / alpha
        r2 = np.where(q != 0, gamma / q, 0.0)
    return np.minimum(r1, r2), np.maximum(r1, r2)


def smallest_admissible_gain(b: Bounds, level: float, k_max: float) -> float | None:
    """The smallest K in [0, k_max] meeting every bound at ``level``, or None.

    Parameters
    ----------
    b : Bounds
    level : float
        c in the bounds (> 0), 10^(tol/20) for a tolerance in dB.
    k_max : float
        Upper limit of the gain.

    Returns
    -------
    float or None
        Exact up to floating-point rounding of the roots.
    """
    if b.quartic:
        return smallest_from_quartic(_quartic(b, level), k_max)
    alpha, beta, gamma, scale = _quadratic(b, level)
    return smallest_from_quadratic(alpha, beta, gamma, scale, k_max)


def _square(a: ComplexArray, b: ComplexArray) -> FloatArray:
    """|a + K·b|² as real coefficients (K², K, 1), shape (M, 3)."""
    return np.stack([np.abs(b) ** 2, 2.0 * (a * np.conj(b)).real, np.abs(a) ** 2], axis=-1)


def _times(p: FloatArray, q: FloatArray) -> FloatArray:
    """Products of two quadratics row by row (highest power first), shape (M, 5)."""
    out = np.zeros((p.shape[0], 5))
    for i in range(3):
        out[:, i:i + 3] += p[:, i:i + 1] * q
    return out


def _quartic(b: Bounds, level: float) -> FloatArray:
    """Coefficients (K⁴ .. 1) of ``|n|²·|e|² − c²·|d|²·|f|² <= 0`` for every bound."""
    assert b.e_b is not None and b.f_b is not None
    one = np.ones_like(b.n_a)
    left = _times(_square(b.n_a, b.n_b), _square(one, b.e_b))
    right = _times(_square(b.d_a, b.d_b), _square(one, b.f_b))
    return np.asarray(left - level * level * right)


def smallest_from_quartic(p: FloatArray, k_max: float) -> float | None:
    """The smallest K in [0, k_max] with every polynomial ``p[m](K) <= 0``, or None.

    Exact up to the rounding of the roots: the admissible set is a union of intervals whose
    ends are roots of some ``p[m]`` (or 0); the candidates 0 and every real root in
    (0, k_max] are tested in increasing order, each against every bound (within 1e-12 of
    the bound's scale at that K, the rounding of a root), and the first that passes is the
    answer. Roots from the companion matrices of all bounds at once.

    Parameters
    ----------
    p : ndarray
        Real coefficients, highest power first, shape (M, 5).
    """
    p = np.asarray(p, dtype=float)
    scale = np.max(np.abs(p), axis=1)
    roots: list[npt.NDArray[Any]] = []
    lead = np.abs(p[:, 0]) > 1e-13 * scale
    if np.any(lead):
        q = p[lead] / p[lead, :1]
        comp = np.zeros((q.shape[0], 4, 4))
        comp[:, 0, :] = -q[:, 1:]
        comp[:, 1:, :3] += np.eye(3)
        roots.append(np.linalg.eigvals(comp).reshape(-1))
    for row in p[~lead]:
        trimmed = np.trim_zeros(np.where(np.abs(row) > 1e-13 * np.max(np.abs(row)), row, 0.0),
                                "f")
        if trimmed.size > 1:
            roots.append(np.roots(trimmed))
    found = np.concatenate(roots) if roots else np.zeros(0, dtype=complex)
    real = found.real[np.abs(found.imag) <= 1e-7 * (1.0 + np.abs(found.real))]
    cand = np.unique(np.concatenate([[0.0], real[(real > 0) & (real <= k_max)]]))
    absp = np.abs(p)
    for start in range(0, cand.size, 64):
        x = cand[start:start + 64]
        powers = x[None, :] ** np.arange(4, -1, -1)[:, None]          # (5, C)
        value = p @ powers                                             # (M, C)
        slack = 1e-12 * (absp @ np.abs(powers))
        ok = np.all(value <= slack, axis=0)
        if np.any(ok):
            return float(x[np.argmax(ok)])
    return None


def smallest_from_quadratic(alpha: FloatArray, beta: FloatArray, gamma: FloatArray,
                            scale: FloatArray, k_max: float) -> float | None:
    """The smallest K in [0, k_max] with ``α·K² + 2β·K + γ <= 0`` for every bound, or None.

    The exact solution behind :func:`smallest_admissible_gain` (and the batched core):
    ``scale`` sets when α counts as zero. Parameters are arrays of one value per bound.
    """
    linear = np.abs(alpha) <= 1e-12 * scale
    lo, hi = 0.0, float(k_max)

    # α = 0: 2β·K + γ <= 0.
    lin_b, lin_g = beta[linear], gamma[linear]
    if np.any((lin_b == 0) & (lin_g > 0)):
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        cut = -lin_g / (2.0 * lin_b)
    if np.any(lin_b > 0):
        hi = min(hi, float(np.min(cut[lin_b > 0])))
    if np.any(lin_b < 0):
        lo = max(lo, float(np.max(cut[lin_b < 0])))

    disc = beta * beta - alpha * gamma
    # α > 0: an interval, or nothing.
    up = (alpha > 0) & ~linear
    if np.any(disc[up] < 0):
        return None
    r1, r2 = _roots(alpha[up], beta[up], gamma[up], disc[up])
    if r1.size:
        lo = max(lo, float(np.max(r1)))
        hi = min(hi, float(np.min(r2)))
    if lo > hi:
        return None

    # α < 0: the line minus an open interval (when disc > 0).
    down = (alpha < 0) & ~linear & (disc > 0)
    if np.any(down):
        s1, s2 = _roots(alpha[down], beta[down], gamma[down], disc[down])
        keep = s2 > lo
        s1, s2 = s1[keep], s2[keep]
        if s1.size:
            order = np.argsort(s1, kind="stable")
            s1, s2 = s1[order], np.maximum.accumulate(s2[order])
            # Merge the sorted open intervals into components and find the one holding lo.
            starts = np.concatenate([[True], s1[1:] >= s2[:-1]])
            first = np.flatnonzero(starts)
            last = np.concatenate([first[1:] - 1, [len(s1) - 1]])
            k = np.searchsorted(s1[first], lo, side="left") - 1
            if k >= 0 and s1[first[k]] < lo < s2[last[k]]:
                lo = float(s2[last[k]])
    return lo if lo <= hi else None


@dataclass(frozen=True)
class GainChoice:
    """The optimiser's answer at one speed.

    Attributes
    ----------
    gain : float
        Chosen steering gain Kδθ [rad/rad].
    feasible : bool
        Whether the criterion holds (within the tolerance) at ``gain``.
    rise_db : float
        Worst ratio of the criterion at ``gain`` [dB]; <= tol when feasible.
    rise_index : int
        Grid index of the frequency where the worst ratio occurs.
    """

    gain: float
    feasible: bool
    rise_db: float
    rise_index: int


def worst_rise(b: Bounds, gain: float) -> tuple[float, int]:
    """Worst ratio [dB] over all bounds at ``gain`` and its grid index."""
    ratio = b.ratio(gain)
    k = int(np.argmax(ratio))
    with np.errstate(divide="ignore"):
        return float(20.0 * np.log10(ratio[k])), int(b.index[k])


def bisect_levels(lo: FloatArray, hi: FloatArray,
                  admissible: Callable[[IntArray, FloatArray], BoolArray],
                  depth: int = 1) -> FloatArray:
    """The least admissible level c of many rows, by geometric bisection.

    Each row's bracket [lo, hi] (lo inadmissible, hi admissible) is halved in log c until
    ``hi <= lo·(1 + LEVEL_RTOL)`` (at most 200 steps); rows stop on their own.

    Parameters
    ----------
    lo, hi : ndarray
        Brackets, shape (R,); rows with a non-finite ``hi`` are not searched.
    admissible : callable
        ``admissible(rows, levels)``: whether some gain meets the bounds of each of ``rows``
        (indices, increasing) at its level; it may keep state (pruned bounds).
    depth : int
        Steps taken per call of ``admissible`` (a stateless test only): it is asked at once
        for every level the next ``depth`` steps could try (2^depth − 1 per row; ``rows``
        then repeats, in blocks of increasing rows), and the steps then follow its answers.
        The steps, and so the answer, are those of one step per call; fewer calls, each
        larger, pay where a call's fixed cost is most of it (few rows).

    Returns
    -------
    ndarray
        The upper ends ``hi`` (admissible), shape (R,).
    """
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    active = np.flatnonzero(np.isfinite(hi))
    steps = 0
    while steps < 200:
        active = active[~(hi[active] <= lo[active] * (1.0 + LEVEL_RTOL))]
        if not active.size:
            break
        d = max(1, min(int(depth), 200 - steps))
        if d == 1:
            mid = np.sqrt(lo[active] * hi[active])
            ok = admissible(active, mid)
            lo[active] = np.where(ok, lo[active], mid)
            hi[active] = np.where(ok, mid, hi[active])
            steps += 1
            continue
        # The tree of the next d steps, node k's children 2k+1 (admissible: [lo, mid]) and
        # 2k+2 (not: [mid, hi]); every node's level in one call.
        nodes = 2 ** d - 1
        t_lo, t_hi = np.empty((nodes, active.size)), np.empty((nodes, active.size))
        t_lo[0], t_hi[0] = lo[active], hi[active]
        mids = np.empty((nodes, active.size))
        for j in range(d):             # the nodes of depth j are [first, end)
            first, end = 2 ** j - 1, 2 ** (j + 1) - 1
            mids[first:end] = np.sqrt(t_lo[first:end] * t_hi[first:end])
            if j + 1 < d:              # their children 2k+1 and 2k+2 fill [end, 2·end + 1)
                t_lo[end:2 * end + 1:2], t_hi[end:2 * end + 1:2] = t_lo[first:end], mids[first:end]
                t_lo[end + 1:2 * end + 1:2] = mids[first:end]
                t_hi[end + 1:2 * end + 1:2] = t_hi[first:end]
        ok_all = np.asarray(admissible(np.tile(active, nodes), mids.reshape(-1)),
                            dtype=bool).reshape(nodes, active.size)
        node = np.zeros(active.size, dtype=np.intp)
        going = np.ones(active.size, dtype=bool)
        cols, steps_taken = np.arange(active.size), 1
        for step in range(d):
            if step:   # a row stops where one step at a time would have stopped
                going &= ~(hi[active] <= lo[active] * (1.0 + LEVEL_RTOL))
            if not going.any():
                break
            ok, mid = ok_all[node, cols], mids[node, cols]
            rows = active[going]
            lo[rows] = np.where(ok, lo[active], mid)[going]
            hi[rows] = np.where(ok, mid, hi[active])[going]
            node = np.where(ok, 2 * node + 1, 2 * node + 2)
            steps_taken = step + 1
        steps += steps_taken
    return hi


def minimum_gain(b: Bounds, tol_db: float, k_max: float) -> GainChoice:
    """The smallest Kδθ in [0, k_max] meeting the bounds within ``tol_db``.

    If there is none, the gain that minimises the worst ratio over [0, k_max] (the smallest
    such gain), marked not feasible.

    Parameters
    ----------
    b : Bounds
    tol_db : float
        Allowed excess [dB], >= 0.
    k_max : float
        Largest gain allowed [rad/rad].

    Returns
    -------
    GainChoice
    """
    level = 10.0 ** (tol_db / 20.0)
    gain = smallest_admissible_gain(b, level, k_max)
    if gain is not None:
        rise, index = worst_rise(b, gain)
        return GainChoice(gain=gain, feasible=True, rise_db=rise, rise_index=index)

    hi = float(np.max(b.ratio(0.0)))
    if not np.isfinite(hi):
        rise, index = worst_rise(b, 0.0)
        return GainChoice(gain=0.0, feasible=False, rise_db=rise, rise_index=index)

    def admissible(_: IntArray, mid: FloatArray) -> BoolArray:
        return np.array([smallest_admissible_gain(b, float(mid[0]), k_max) is not None])

    top = float(bisect_levels(np.array([level]), np.array([hi]), admissible)[0])
    found = smallest_admissible_gain(b, top, k_max)
    gain = 0.0 if found is None else found  # hi is admissible by construction
    rise, index = worst_rise(b, gain)
    return GainChoice(gain=gain, feasible=False, rise_db=rise, rise_index=index)
