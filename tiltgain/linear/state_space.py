"""The linear model at one speed as state-space matrices (A, B, C, D), for MATLAB and others.

Each block of figure 4 (:func:`~tiltgain.linear.vehicle_system.vehicle_blocks`) is realised
from its own coefficients: a block of one input in controllable canonical form, a block of
several inputs over one denominator (the lateral dynamics G1, G2; the rear suspension G5, G6)
in observable canonical form. The blocks are then connected as eqs 59-63 connect them::

    θ = T·θd      ay = G1·δf + G2·θ      Mx = G3·θ + G4·ay      ΔFz = G5·ay + G6·Mx

(Mx itself is improper in θ, G3 holding the cabin's s²·θ; see :func:`_blocks`).

:func:`plant` has the inputs δf, θd (eq 59); :func:`closed_loop` closes it with the controller
of figure 3 (δd = Kδd·ayd, θd = Kθd·ayd, δf = δd − Kδθ·(θd − θ); eqs 58, 64), input ayd.
A state is named by its block (``tilt_servo.x1``, ``lateral.x2``, ``rear_suspension.x1``):
the states of a canonical realisation carry no further physical meaning. The realisation is
of the blocks as the model evaluates them, so its frequency response is the model's (tested
against :func:`~tiltgain.linear.vehicle_system.plant_response` and the closed loop). Plain
numpy; no I/O.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..params import VehicleParams
from .controller import ControllerGains
from .param_set import FloatArray
from .rational import ComplexArray
from .vehicle_system import vehicle_blocks

__all__ = ["StateSpace", "realise", "plant", "closed_loop", "SIGNAL_UNITS"]

SIGNAL_UNITS = {"delta_f": "rad", "theta_d": "rad", "a_yd": "m/s^2", "a_y": "m/s^2",
                "dF_z": "N"}
"""Unit of every input and output of the systems here."""


@dataclass(frozen=True)
class StateSpace:
    """``x' = A·x + B·u``, ``y = C·x + D·u`` with named states, inputs and outputs.

    Attributes
    ----------
    A, B, C, D : ndarray
        Shapes (n, n), (n, m), (p, n), (p, m); time in seconds.
    states, inputs, outputs : tuple of str
        Names, in the order of the rows and columns.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def at(self, omega: npt.ArrayLike) -> ComplexArray:
        """The frequency response ``C·(jωI − A)⁻¹·B + D`` at ω [rad/s], shape (p, m, F)."""
        w = np.asarray(omega, dtype=float).reshape(-1)
        n = self.A.shape[0]
        out = np.empty((self.C.shape[0], self.B.shape[1], w.size), dtype=complex)
        for k, wk in enumerate(w):
            x = np.linalg.solve(1j * wk * np.eye(n) - self.A, self.B)
            out[:, :, k] = self.C @ x + self.D
        return out


def _trim(coefs: npt.ArrayLike) -> FloatArray:
    c = np.atleast_1d(np.asarray(coefs, dtype=float))
    nonzero = np.flatnonzero(c)
    return c[nonzero[0]:] if nonzero.size else c[-1:]


def realise(nums: npt.ArrayLike, den: npt.ArrayLike, several_inputs: bool = False,
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(A, B, C, D) of ``nums[k](s)/den(s)``: one input and ``len(nums)`` outputs in
    controllable canonical form, or with ``several_inputs`` one output and ``len(nums)``
    inputs in observable canonical form (the transpose).

    Parameters
    ----------
    nums : array_like
        Numerator coefficients, highest power first, shape (m, ...) or (...,) for one; of
        degree at most the denominator's (a proper block).
    den : array_like
        Denominator coefficients, highest power first.

    Raises
    ------
    ValueError
        If a numerator's degree exceeds the denominator's.
    """
    d = _trim(den)
    n = d.size - 1
    rows = np.atleast_2d(np.asarray(nums, dtype=float))
    m = rows.shape[0]
    padded = np.zeros((m, n + 1))
    for k in range(m):
        r = _trim(rows[k])
        if r.size > n + 1:
            raise ValueError(f"improper transfer function: numerator of degree {r.size - 1} "
                             f"over a denominator of degree {n}")
        padded[k, n + 1 - r.size:] = r
    padded /= d[0]
    a = d / d[0]
    D = padded[:, :1].copy()                                     # (m, 1)
    rest = padded[:, 1:] - D * a[1:]                             # strictly proper part
    A = np.zeros((n, n))
    if n:
        A[0, :] = -a[1:]
        A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    if n:
        B[0, 0] = 1.0
    C = rest.reshape(m, n)
    if several_inputs:
        return A.T.copy(), C.T.copy(), B.T.copy(), D.T.copy()
    return A, B, C, D


@dataclass(frozen=True)
class _Block:
    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    system: tuple[FloatArray, FloatArray, FloatArray, FloatArray]


def _blocks(v: VehicleParams, speed: float) -> list[_Block]:
    """The blocks, with the cabin moment folded into the rear suspension.

    Mx = G3·θ + G4·ay is not a proper signal (G3 holds the cabin's inertia, s²·θ), only
    ΔFz = G5·ay + G6·Mx is. So the rear suspension block takes ay with (G5 + G6·G4) and θ with
    the strictly proper part of G6·G3, and the polynomial part of G6·G3 (q0 + q1·s) acts on θ
    and on θ' = dθ/dt, which the tilt servo's states give (its output has no feedthrough).
    """
    b = vehicle_blocks(v, speed)
    tilt_inputs: tuple[str, ...] = ("theta_d",)
    if b.tilt_steer is None:
        tilt = realise(b.tilt.num, b.tilt.den)
    else:
        # the coupled servo (eqs 54-55 with the piston load of eq 33): θ = Tθ·θd + Tδ·δf,
        # one block with two inputs over the common denominator
        dt, ds_ = _trim(b.tilt.den), _trim(b.tilt_steer.den)
        common = dt if dt.shape == ds_.shape and np.array_equal(dt, ds_) else np.polymul(dt, ds_)
        nt = _trim(b.tilt.num) if common is dt else np.polymul(_trim(b.tilt.num), ds_)
        nd = _trim(b.tilt_steer.num) if common is dt else np.polymul(_trim(b.tilt_steer.num), dt)
        tilt = realise(np.vstack([_pad(nt, common.size), _pad(nd, common.size)]), common,
                       several_inputs=True)
        tilt_inputs = ("theta_d", "delta_f")
    a_t, b_t, c_t, d_t = tilt
    n5, n6 = (_trim(b.suspension.nums[k]) for k in range(2))
    ds = _trim(b.suspension.den)
    n3, d3 = _trim(b.g3.num), _trim(b.g3.den)
    n4, d4 = _trim(b.g4.num), _trim(b.g4.den)
    den = np.polymul(np.polymul(ds, d3), d4)
    n_ay = np.polymul(np.polyadd(np.polymul(n5, d4), np.polymul(n6, n4)), d3)
    n_theta = np.polymul(np.polymul(n6, n3), d4)
    quotient, remainder = np.polydiv(n_theta, den)
    quotient = _trim(quotient)
    if quotient.size > 2 or (quotient.size == 2 and quotient[0] != 0 and np.any(d_t)):
        raise ValueError("the rear load transfer needs derivatives of the tilt angle that "
                         "the tilt servo's states do not give")
    q1, q0 = (quotient[0], quotient[1]) if quotient.size == 2 else (0.0, quotient[-1])
    rate = (a_t, b_t, np.vstack([c_t, c_t @ a_t]), np.vstack([d_t, c_t @ b_t]))
    empty = np.zeros((0, 0))
    return [
        _Block("tilt_servo", tilt_inputs, ("theta", "theta_rate"), rate),
        _Block("lateral", ("delta_f", "theta"), ("a_y",),
               realise(b.lateral.nums, b.lateral.den, several_inputs=True)),
        _Block("rear_suspension", ("a_y", "theta"), ("dF_z_dynamic",),
               realise(np.vstack([_pad(n_ay, den.size), _pad(remainder, den.size)]), den,
                       several_inputs=True)),
        _Block("cabin_inertia", ("theta", "theta_rate"), ("dF_z_static",),
               (empty, np.zeros((0, 2)), np.zeros((1, 0)), np.array([[q0, q1]]))),
    ]


def _pad(coefs: npt.ArrayLike, size: int) -> FloatArray:
    c = _trim(coefs)
    out = np.zeros(max(size, c.size))
    out[out.size - c.size:] = c
    return out


def _connect(blocks: Sequence[_Block], wiring: Mapping[str, Mapping[str, float]],
             inputs: Sequence[str], outputs: Mapping[str, Mapping[str, float]]) -> StateSpace:
    """The blocks side by side, their inputs fed by ``wiring`` (each signal a block reads
    is a sum ``{signal: coefficient}`` of block outputs and external ``inputs``; a signal
    not in ``wiring`` is the block output or input of that name) and the ``outputs`` sums of
    block outputs."""
    sizes = [blk.system[0].shape[0] for blk in blocks]
    n = sum(sizes)
    total_in = sum(len(blk.inputs) for blk in blocks)
    total_out = sum(len(blk.outputs) for blk in blocks)
    A, B = np.zeros((n, n)), np.zeros((n, total_in))
    C, D = np.zeros((total_out, n)), np.zeros((total_out, total_in))
    states: list[str] = []
    signals: list[str] = []
    i = j = r = 0
    for blk in blocks:
        a, b, c, d = blk.system
        ni, mi, pi = a.shape[0], len(blk.inputs), len(blk.outputs)
        A[i:i + ni, i:i + ni], B[i:i + ni, j:j + mi] = a, b
        C[r:r + pi, i:i + ni], D[r:r + pi, j:j + mi] = c, d
        states += [f"{blk.name}.x{q + 1}" for q in range(ni)]
        signals += list(blk.outputs)
        i, j, r = i + ni, j + mi, r + pi
    M, N = np.zeros((total_in, total_out)), np.zeros((total_in, len(inputs)))
    row = 0
    for blk in blocks:
        for name in blk.inputs:
            for source, gain in (wiring.get(name) or {name: 1.0}).items():
                if source in signals:
                    M[row, signals.index(source)] += gain
                else:
                    N[row, list(inputs).index(source)] += gain
            row += 1
    E = np.linalg.inv(np.eye(total_in) - M @ D)
    A_cl = A + B @ E @ M @ C
    B_cl = B @ E @ N
    C_all = C + D @ E @ M @ C
    D_all = D @ E @ N
    S = np.zeros((len(outputs), total_out))
    for k, terms in enumerate(outputs.values()):
        for source, gain in terms.items():
            S[k, signals.index(source)] += gain
    return StateSpace(A_cl, B_cl, S @ C_all, S @ D_all, tuple(states), tuple(inputs),
                      tuple(outputs))


_OUTPUTS = {"a_y": {"a_y": 1.0}, "dF_z": {"dF_z_dynamic": 1.0, "dF_z_static": 1.0}}


def plant(v: VehicleParams, speed: float) -> StateSpace:
    """The vehicle system of eq 59 at ``speed`` [m/s]: inputs δf [rad], θd [rad]; outputs
    ay [m/s²], ΔFz [N].

    Raises
    ------
    ModelError
        If a block is unstable at ``speed``.
    """
    return _connect(_blocks(v, speed), {}, ("delta_f", "theta_d"), _OUTPUTS)


def closed_loop(v: VehicleParams, speed: float, gains: ControllerGains) -> StateSpace:
    """The closed loop of figure 3 at ``speed`` [m/s] with ``gains`` (Kδθ, Kδd, Kθd): input
    ayd [m/s²]; outputs ay [m/s²], ΔFz [N] (what the Bode plots show, eqs 58-64).

    Raises
    ------
    ModelError
        If a block is unstable at ``speed``.
    """
    k_dd, k_td, k = gains.K_delta_d, gains.K_theta_d, gains.K_dtheta
    wiring = {"theta_d": {"a_yd": k_td}, "delta_f": {"a_yd": k_dd - k * k_td, "theta": k}}
    return _connect(_blocks(v, speed), wiring, ("a_yd",), _OUTPUTS)
