"""Rational transfer functions as coefficient arrays, and the one evaluator of the model.

Every block of :mod:`tiltgain.linear` returns its transfer functions as real polynomial
coefficients, highest power first, with any leading array axes (vehicles × speeds): a
:class:`Rational` ``num(s)/den(s)`` or a :class:`RationalRow` (several numerators over one
denominator, as G1, G2 of the lateral dynamics). From the coefficients:

* :func:`poly_at_jw` evaluates on a frequency grid by Horner's rule: at s = jω a real
  polynomial is ``p_even(−ω²) + jω·p_odd(−ω²)``, two real Horner passes over the whole grid;
* :func:`hurwitz` decides stability by the Routh-Hurwitz test (all roots in Re s < 0);
* :mod:`tiltgain.linear.lti` builds python-control objects from the same coefficients.

Leading zero coefficients are allowed (they pad polynomials of several degrees into one
array) and change no value. Every operation is elementwise or sums in a fixed order, so a
row's result does not depend on how many rows are evaluated with it. Nothing here reads files.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .param_set import FloatArray

__all__ = ["ComplexArray", "BoolArray", "Rational", "RationalRow", "coefficients",
           "poly_mul", "poly_add", "poly_at_jw", "hurwitz", "worst_root"]

ComplexArray = npt.NDArray[np.complex128]
BoolArray = npt.NDArray[np.bool_]


def coefficients(*terms: Any) -> FloatArray:
    """Polynomial coefficients (highest power first) from terms that are floats or arrays.

    The terms are broadcast to one shape and stacked along a new last axis: ``coefficients(
    a, 0.0, b)`` is ``a·s² + b`` for every element of the arrays ``a`` and ``b``.
    """
    arrays = [np.asarray(t, dtype=float) for t in terms]
    out = np.empty((*np.broadcast_shapes(*(a.shape for a in arrays)), len(arrays)))
    for k, a in enumerate(arrays):
        out[..., k] = a
    return out


def poly_mul(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Product of polynomials (highest power first) along the last axis, leading axes
    broadcast: the convolution of the coefficient arrays, summed in a fixed order."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    na, nb = a.shape[-1], b.shape[-1]
    lead = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    out = np.zeros((*lead, na + nb - 1))
    for i in range(na):
        out[..., i:i + nb] += a[..., i:i + 1] * b
    return out


def poly_add(*polys: npt.ArrayLike) -> FloatArray:
    """Sum of polynomials (highest power first) of any degrees, leading axes broadcast."""
    arrays = [np.asarray(p, dtype=float) for p in polys]
    n = max(p.shape[-1] for p in arrays)
    lead = np.broadcast_shapes(*(p.shape[:-1] for p in arrays))
    out = np.zeros((*lead, n))
    for p in arrays:
        out[..., n - p.shape[-1]:] += p
    return out


def _horner_real(coefs: list[FloatArray], x: FloatArray) -> FloatArray:
    """Σ coefs[i]·x^(len−1−i) for coefficient arrays of shape (...,) and x of shape (F,)."""
    if len(coefs) == 1:
        return np.broadcast_to(coefs[0][..., None], (*coefs[0].shape, x.size)).copy()
    acc = coefs[0][..., None] * x       # the first step's product, into a new array
    acc += coefs[1][..., None]
    for c in coefs[2:]:
        acc *= x
        acc += c[..., None]
    return acc


def poly_at_jw(coefs: npt.ArrayLike, omega: npt.ArrayLike) -> ComplexArray:
    """Real polynomials at s = jω by two real Horner passes.

    Parameters
    ----------
    coefs : array_like
        Real coefficients, highest power first, shape (..., d + 1).
    omega : array_like
        Angular frequencies [rad/s], shape (F,).

    Returns
    -------
    ndarray
        Complex values, shape (..., F).
    """
    coefs = np.asarray(coefs, dtype=float)
    omega = np.asarray(omega, dtype=float).reshape(-1)
    d = coefs.shape[-1] - 1
    x = -(omega * omega)
    # Coefficient of s^k is coefs[..., d - k]; even k go to the real part, odd to the imaginary.
    even = [coefs[..., d - k] for k in range(d - d % 2, -1, -2)]
    odd = [coefs[..., d - k] for k in range(d if d % 2 else d - 1, 0, -2)]
    out = np.empty((*coefs.shape[:-1], omega.size), dtype=complex)
    out.real = _horner_real(even, x)
    if odd:
        im = _horner_real(odd, x)
        im *= omega
        out.imag = im
    else:
        out.imag = 0.0
    return out


@dataclass(frozen=True)
class Rational:
    """Transfer functions ``num(s)/den(s)``, one per element of the leading axes.

    Attributes
    ----------
    num, den : ndarray
        Real coefficients, highest power first, shapes (..., n + 1) and (..., d + 1) with
        leading axes that broadcast. The ratio may be improper (the cabin moment G3).
    """

    num: FloatArray
    den: FloatArray

    def at(self, omega: npt.ArrayLike) -> ComplexArray:
        """Values at s = jω [rad/s], shape (..., F)."""
        return poly_at_jw(self.num, omega) / poly_at_jw(self.den, omega)

    def dc_gain(self) -> FloatArray:
        """Value at s = 0: the ratio of the constant coefficients, shape (...)."""
        return np.asarray(self.num[..., -1] / self.den[..., -1])

    def poles(self) -> npt.NDArray[np.complex128]:
        """Roots of a single denominator [1/s] (no leading axes)."""
        return np.asarray(np.roots(np.trim_zeros(self.den, "f")), dtype=complex)

    def stable(self) -> BoolArray:
        """Routh-Hurwitz on the denominators: True where every pole has Re < 0 (computed
        once per object)."""
        return _stable(self)


@dataclass(frozen=True)
class RationalRow:
    """Several transfer functions of one block over a common denominator.

    ``H_k(s) = nums[..., k, :](s)/den(s)``: the outputs of one input, or one output's
    responses to several inputs (G1 = ay/δf and G2 = ay/θ share det(sI − A)).

    Attributes
    ----------
    nums : ndarray
        Shape (..., m, n + 1).
    den : ndarray
        Shape (..., n + 1).
    """

    nums: FloatArray
    den: FloatArray

    def at(self, omega: npt.ArrayLike) -> ComplexArray:
        """Values at s = jω, shape (..., m, F): every numerator times 1/den(jω)."""
        nums, den = self.nums, self.den
        if nums.shape[-1] == den.shape[-1] and nums.shape[:-2] == den.shape[:-1]:
            both = poly_at_jw(np.concatenate([nums, den[..., None, :]], axis=-2), omega)
            inv = 1.0 / both[..., -1, :]
            out: ComplexArray = both[..., :-1, :]
            out *= inv[..., None, :]
            return out
        inv = 1.0 / poly_at_jw(den, omega)
        return poly_at_jw(nums, omega) * inv[..., None, :]

    def dc_gain(self) -> FloatArray:
        """Values at s = 0 (ratios of the constant coefficients), shape (..., m)."""
        return np.asarray(self.nums[..., -1] / self.den[..., None, -1])

    def __getitem__(self, k: int) -> Rational:
        """The k-th transfer function as a :class:`Rational`."""
        return Rational(self.nums[..., k, :], self.den)

    def stable(self) -> BoolArray:
        """Routh-Hurwitz on the common denominator (computed once per object)."""
        return _stable(self)

    def poles(self) -> npt.NDArray[np.complex128]:
        """Roots of a single denominator [1/s] (no leading axes)."""
        return np.asarray(np.roots(np.trim_zeros(self.den, "f")), dtype=complex)


def _stable(tf: Rational | RationalRow) -> BoolArray:
    """:func:`hurwitz` of a transfer function's denominator, kept on the (frozen) object."""
    out: BoolArray | None = tf.__dict__.get("_stable")
    if out is None:
        out = hurwitz(tf.den)
        tf.__dict__["_stable"] = out
    return out


def _routh(a: FloatArray) -> BoolArray:
    """Routh's test for polynomials of one degree d with a[..., 0] > 0, shape (..., d + 1):
    every coefficient and every first-column entry of the Routh array positive."""
    d = a.shape[-1] - 1
    ok = np.all(a > 0, axis=-1)  # necessary: every coefficient positive
    if d <= 2:
        return np.asarray(ok)
    # Rows of the Routh array; each new first-column entry must be > 0.
    top = [a[..., i] for i in range(0, d + 1, 2)]
    low = [a[..., i] for i in range(1, d + 1, 2)]
    for _ in range(d - 1):
        pivot = low[0]
        nxt = []
        for k in range(len(top) - 1):
            right = low[k + 1] if k + 1 < len(low) else 0.0
            nxt.append((pivot * top[k + 1] - top[0] * right) / pivot)
        if not nxt:
            break
        ok = ok & (nxt[0] > 0)
        top, low = low, nxt
    return np.asarray(ok)


def hurwitz(den: npt.ArrayLike) -> BoolArray:
    """Routh-Hurwitz: True where the polynomial has every root in Re s < 0.

    Parameters
    ----------
    den : array_like
        Real coefficients, highest power first, shape (..., d + 1); leading zeros (padding)
        are skipped. Non-finite coefficients are not stable.

    Returns
    -------
    ndarray of bool
        Shape (...).
    """
    c = np.asarray(den, dtype=float)
    finite = np.all(np.isfinite(c), axis=-1)
    if c.shape[-1] > 1 and np.all(finite) and np.all(c[..., 0] != 0):
        with np.errstate(all="ignore"):  # no padding: one degree for all
            return _routh(c * np.sign(c[..., :1]))
    c = np.where(finite[..., None], c, 0.0)
    lead = np.argmax(c != 0.0, axis=-1)  # leading zeros per polynomial
    out = np.zeros(c.shape[:-1], dtype=bool)
    with np.errstate(all="ignore"):  # a zero pivot: the test has failed already
        _fill_routh(out, c, lead, finite)
    return out


def _fill_routh(out: BoolArray, c: FloatArray, lead: npt.NDArray[np.intp],
                finite: BoolArray) -> None:
    for k in np.unique(lead):
        rows = (lead == k) & finite
        if not np.any(rows):
            continue
        sub = c[rows][:, k:]
        if sub.shape[-1] == 1:  # a constant: no poles
            out[rows] = sub[:, 0] != 0
            continue
        # Routh's test is invariant to scaling: only the sign of the leading coefficient is
        # normalised (no division by it, which overflows for a tiny one, e.g. τ → 0).
        out[rows] = _routh(sub * np.sign(sub[:, :1]))


def worst_root(den: npt.ArrayLike) -> complex:
    """The root of largest real part of one polynomial [1/s] (for messages)."""
    c = np.trim_zeros(np.asarray(den, dtype=float), "f")
    try:
        with np.errstate(all="ignore"):
            roots = np.roots(c) if c.size > 1 else np.array([], dtype=complex)
    except np.linalg.LinAlgError:
        roots = np.array([], dtype=complex)
    if not roots.size:
        return complex("nan")
    return complex(max(roots, key=lambda p: p.real))
