"""Small linear-system containers evaluated with numpy, convertible to python-control.

The model blocks of the paper are built as :class:`StateSpace` (proper blocks with states) or
:class:`Rational` (polynomial ratios, which may be improper like the cabin moment G3). Both
evaluate their frequency response directly with numpy, which is what the sweep uses, and both
convert to python-control objects (``to_control``), which is what the cross-checks and the
public ``closed_loop`` use. python-control is imported only inside ``to_control``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StateSpace:
    """x' = A x + B u, y = C x + D u.

    Attributes
    ----------
    A, B, C, D : ndarray
        Real matrices of shapes (n, n), (n, m), (p, n), (p, m).
    inputs, outputs : tuple of str
        Signal names, used when converting to python-control.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def response(self, s: np.ndarray) -> np.ndarray:
        """Transfer matrix at complex frequencies ``s``; shape (len(s), p, m)."""
        s = np.asarray(s, dtype=complex).reshape(-1)
        n = self.A.shape[0]
        if n == 0:
            return np.broadcast_to(self.D, (s.size, *self.D.shape)).astype(complex)
        lhs = s[:, None, None] * np.eye(n) - self.A
        rhs = np.broadcast_to(self.B, (s.size, *self.B.shape))
        return self.C @ np.linalg.solve(lhs, rhs) + self.D

    def dc_gain(self) -> np.ndarray:
        """Steady-state gain -C A^-1 B + D; shape (p, m)."""
        if self.A.shape[0] == 0:
            return self.D.copy()
        return self.D - self.C @ np.linalg.solve(self.A, self.B)

    def poles(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return np.linalg.eigvals(self.A)

    def to_control(self):
        """The same system as a ``control.StateSpace`` with named signals."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, inputs=list(self.inputs),
                          outputs=list(self.outputs))


@dataclass(frozen=True)
class Rational:
    """A single-input single-output ratio of polynomials num(s)/den(s).

    Attributes
    ----------
    num, den : ndarray
        Real coefficients, highest power first (numpy ``polyval`` order).
    """

    num: np.ndarray
    den: np.ndarray

    def response(self, s: np.ndarray) -> np.ndarray:
        """Value at complex frequencies ``s``; shape (len(s),)."""
        s = np.asarray(s, dtype=complex).reshape(-1)
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def dc_gain(self) -> float:
        """Value at s = 0 (the ratio of the constant coefficients)."""
        return float(self.num[-1] / self.den[-1])

    def poles(self) -> np.ndarray:
        """Roots of the denominator [1/s]."""
        return np.roots(self.den)

    def to_control(self):
        """The same ratio as a ``control.TransferFunction`` (improper ratios allowed)."""
        import control

        return control.tf(self.num, self.den)


def constant(value: float) -> Rational:
    """A static gain as a :class:`Rational`."""
    return Rational(np.array([float(value)]), np.array([1.0]))
