"""The vehicle system of section 3.6: the blocks of figure 4, their stability, P11..P22.

Inputs front steer δf and tilt demand θd, outputs lateral acceleration ay and rear load
transfer ΔFz (eqs 59-63)::

    P11 = G1                       P12 = T·G2                                    (eqs 60-61)
    P21 = G1·G5 + G1·G4·G6         P22 = T·G2·G4·G6 + T·G3·G6 + T·G2·G5          (eqs 62-63)

(the paper's G9a is the tilt servo T of :mod:`tiltgain.linear.tilt_actuator`). Under the
``coupled`` servo the tilt also answers the steer, θ = Tθ·θd + Tδ·δf, and with the load term
``a = G5 + G4·G6`` (ΔFz = a·ay + G3·G6·θ)::

    P11 = G1 + G2·Tδ               P12 = G2·Tθ
    P21 = a·P11 + G3·G6·Tδ         P22 = a·P12 + G3·G6·Tθ

which is the paper's form when Tδ = 0 and Tθ = T. The blocks are
built once for one vehicle at one or S speeds, or for N vehicles (a ParamSet) at S speeds, as
coefficient arrays (:func:`model_blocks`). A block is usable where the Routh-Hurwitz test of
its denominator passes (:func:`stability`, one rule for the whole package); for one vehicle
:func:`check_blocks` raises :class:`~tiltgain.errors.ModelError` naming the speed, the block
and the keys that feed it. The closed loop (eq 64) is assembled in
:mod:`tiltgain.linear.response`; :mod:`tiltgain.linear.lti` exports the same coefficients to
python-control.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..argument_rules import one_speed
from ..errors import ModelError
from ..params import VehicleParams, forward_speed
from ..units import ms_to_kmh
from .cabin_moment import cabin_moment
from .lateral_dynamics import lateral_dynamics
from .param_set import FloatArray, ParamSet
from .rational import BoolArray, ComplexArray, Rational, RationalRow, hurwitz, worst_root
from .suspension import rear_suspension, roll_stiffness
from .tilt_actuator import COUPLED, actuator_model, coupled_servo, tilt_servo

__all__ = ["Blocks", "BLOCK_KEYS", "model_blocks", "stability", "check_blocks",
           "check_finite", "vehicle_blocks", "plant_response", "tilt_response",
           "check_steering_loop", "steering_loop"]

BLOCK_KEYS = {
    "lateral dynamics": "lateral.*",
    "rear suspension roll": "suspension.* and cabin.*",
    "tilt position loop": "hydraulics.* (hydraulics.actuator)",
    "cabin moment": "cabin.* and model.g",
    "steer demand law": "controller.* and lateral.*",
    "closed loop": "controller.*, hydraulics.* and lateral.*",
}
"""Which keys of the vehicle file feed each block, for messages."""


@dataclass(frozen=True)
class Blocks:
    """The model blocks of figure 4 as coefficients.

    Leading axes: () for one vehicle at one speed, (S,) for one vehicle at S speeds, (N, S)
    for a ParamSet (blocks that do not depend on speed have (N, 1)).

    Attributes
    ----------
    speeds : ndarray
        Forward speeds [m/s], shape () or (S,).
    lateral : RationalRow
        G1 = ay/δf, G2 = ay/θ (eq 19).
    g3, g4 : Rational
        Mx = G3·θ + G4·ay (eq 33).
    suspension : RationalRow
        ΔFz = G5·ay + G6·Mx (eq 36).
    tilt : Rational
        T = θ/θd of the vehicle's tilt servo model (eqs 56-57; Tθ under ``coupled``, with
        the lateral block's leading axes).
    roll_stiffness : ndarray
        Net roll stiffness of the rear module [N·m/rad] (its sign decides eq 34's stability).
    tilt_steer : Rational or None
        Tδ = θ/δf of the ``coupled`` servo (the cabin's moment on the piston); None for a
        servo that does not see the vehicle's motion.
    """

    speeds: FloatArray
    lateral: RationalRow
    g3: Rational
    g4: Rational
    suspension: RationalRow
    tilt: Rational
    roll_stiffness: FloatArray
    tilt_steer: Rational | None = None

    def take(self, cols: npt.ArrayLike) -> Blocks:
        """The blocks at the speeds of index ``cols`` (of the last leading axis)."""
        cols = np.asarray(cols, dtype=np.intp)
        lat = self.lateral
        axis = lat.den.ndim - 2
        tilt, steer = self.tilt, self.tilt_steer
        if steer is not None:   # the coupled servo has the lateral block's speed axis
            tilt = Rational(np.take(tilt.num, cols, axis=axis),
                            np.take(tilt.den, cols, axis=axis))
            steer = Rational(np.take(steer.num, cols, axis=axis),
                             np.take(steer.den, cols, axis=axis))
        return Blocks(speeds=np.take(self.speeds, cols),
                      lateral=RationalRow(np.take(lat.nums, cols, axis=axis),
                                          np.take(lat.den, cols, axis=axis)),
                      g3=self.g3, g4=self.g4, suspension=self.suspension, tilt=tilt,
                      roll_stiffness=self.roll_stiffness, tilt_steer=steer)


def model_blocks(v: VehicleParams | ParamSet, speeds: float | npt.ArrayLike) -> Blocks:
    """Every block of section 3 for one vehicle or N vehicles at the given speeds.

    Parameters
    ----------
    v : VehicleParams or ParamSet
    speeds : float or array_like
        Forward speed(s) V [m/s], each > 0 (else a ConfigError naming the speed:
        :func:`tiltgain.params.forward_speed`).
    """
    V = np.asarray(forward_speed(speeds), dtype=float)
    if isinstance(v, ParamSet):
        g3, g4, sus, tilt, k_roll = v.derived("blocks without speed",
                                              lambda: _without_speed(v))
    else:
        g3, g4, sus, tilt, k_roll = _without_speed(v)
    lateral = lateral_dynamics(v.lateral, V)
    steer = None
    if tilt is None:
        tilt, steer = coupled_servo(v, lateral, g3, g4)
    return Blocks(speeds=V, lateral=lateral, g3=g3, g4=g4, suspension=sus, tilt=tilt,
                  roll_stiffness=k_roll, tilt_steer=steer)


def _without_speed(v: VehicleParams | ParamSet,
                   ) -> tuple[Rational, Rational, RationalRow, Rational | None, FloatArray]:
    """The blocks that do not depend on speed (made once per ParamSet by
    :func:`model_blocks`); the tilt servo is None under ``coupled``, which depends on speed
    through the lateral block."""
    g3, g4 = cabin_moment(v)
    tilt = None if actuator_model(v) == COUPLED else tilt_servo(v)
    return (g3, g4, rear_suspension(v), tilt, np.asarray(roll_stiffness(v), dtype=float))


_STABILITY = (("lateral dynamics", "lateral"), ("rear suspension roll", "suspension"),
              ("tilt position loop", "tilt"))


def stability(blocks: Blocks) -> dict[str, BoolArray]:
    """Where each block is usable: the Routh-Hurwitz test of its denominator.

    Returns
    -------
    dict
        Block label -> True where every pole has Re < 0, broadcast to the lateral block's
        leading axes; ``"roll stiffness"`` -> the rear module stands up (part of the
        suspension's test, kept apart for its message).
    """
    shape = blocks.lateral.den.shape[:-1]
    out = {"roll stiffness": np.broadcast_to(blocks.roll_stiffness > 0, shape)}
    for label, name in _STABILITY:
        out[label] = np.broadcast_to(getattr(blocks, name).stable(), shape)
    return out


def check_blocks(blocks: Blocks, ok: dict[str, BoolArray] | None = None) -> None:
    """Raise ModelError at the first speed where a block of one vehicle is unstable.

    Parameters
    ----------
    blocks : Blocks
        One vehicle's blocks (leading axes (), (S,) or (1, S)); the speeds are checked in
        their order.
    ok : dict, optional
        Their :func:`stability`, if known.

    Raises
    ------
    ModelError
        Naming the speed [km/h], the block and the keys that feed it: the frequency response
        of an unstable system says nothing about the vehicle.
    """
    speeds = np.atleast_1d(blocks.speeds)        # each > 0: checked by model_blocks
    masks = {k: np.reshape(v, -1) for k, v in (ok or stability(blocks)).items()}
    bad = ~np.all(np.stack(list(masks.values())), axis=0)
    if np.any(bad):
        j = int(np.flatnonzero(bad)[0])
        _raise_unstable(blocks, masks, j, float(speeds[j]))


def _raise_unstable(blocks: Blocks, ok: dict[str, BoolArray], j: int, speed: float) -> None:
    kmh = ms_to_kmh(speed)
    if not ok["roll stiffness"][j]:
        k = float(np.atleast_1d(blocks.roll_stiffness).reshape(-1)[0])
        raise ModelError(f"the rear module has no net roll stiffness ({k:.4g} "
                         "N*m/rad: gravity on the cabin beats suspension.K_s and "
                         "suspension.K_r_phi); eq 34 is unstable")
    for label, name in _STABILITY:
        if ok[label][j]:
            continue
        den: FloatArray = getattr(blocks, name).den
        den = den.reshape(-1, den.shape[-1])
        den = den[j] if den.shape[0] > 1 else den[0]  # the lateral dynamics at S speeds
        if not np.all(np.isfinite(den)):
            raise ModelError(f"at {kmh:g} km/h the {label} has no finite poles (its "
                             f"coefficients overflow); check the {BLOCK_KEYS[label]} values")
        worst = worst_root(den)
        raise ModelError(f"at {kmh:g} km/h the {label} is unstable (pole at "
                         f"{worst.real:.4g}{worst.imag:+.4g}j 1/s); the linear model "
                         f"cannot be used there (check the {BLOCK_KEYS[label]} values, "
                         "or leave this speed out)")


def check_finite(label: str, values: npt.ArrayLike, speeds: npt.ArrayLike | None = None,
                 mask: bool = False) -> None:
    """Raise ModelError naming the block and the first speed where a response is not finite.

    Parameters
    ----------
    label : str
        A key of :data:`BLOCK_KEYS`.
    values : array_like
        Responses; with ``speeds`` of shape (S,) the first axis is the speed. With
        ``mask``: True where a value is not finite.
    speeds : array_like, optional
        Forward speeds [m/s], shape () or (S,).
    """
    bad = np.asarray(values) if mask else ~np.isfinite(np.asarray(values))
    if not np.any(bad):
        return
    at = ""
    if speeds is not None:
        sp = np.atleast_1d(np.asarray(speeds, dtype=float))
        j = 0  # a block that does not depend on speed fails at the first speed
        if sp.size > 1 and bad.ndim and bad.shape[0] == sp.size:
            j = int(np.flatnonzero(np.any(bad.reshape(sp.size, -1), axis=1))[0])
        at = f"at {ms_to_kmh(float(sp[j])):g} km/h "
    raise ModelError(f"{at}the {label} gives a non-finite frequency response (overflow "
                     f"or 0/0); check the {BLOCK_KEYS[label]} values")


def vehicle_blocks(v: VehicleParams, speed: float) -> Blocks:
    """The blocks of one vehicle at one forward speed [m/s], checked to be stable.

    Raises
    ------
    ConfigError
        Naming the speed, if it is not one finite number > 0 (a number or an array of one:
        :func:`tiltgain.argument_rules.one_speed`).
    ModelError
        If a block has a pole in the closed right half-plane (see :func:`check_blocks`).
    """
    blocks = model_blocks(v, one_speed(speed))
    check_blocks(blocks)
    return blocks


def plant_response(blocks: Blocks, freq_hz: npt.ArrayLike) -> ComplexArray:
    """P11..P22 of eqs 60-63 on a frequency grid [Hz]; shape (..., F, 2, 2).

    Raises
    ------
    ModelError
        If a block's response is not finite (naming the block and the speed).
    """
    omega = 2.0 * np.pi * np.asarray(freq_hz, dtype=float).reshape(-1)
    with np.errstate(all="ignore"):
        lat = blocks.lateral.at(omega)
        sus = blocks.suspension.at(omega)
        g3, g4 = blocks.g3.at(omega), blocks.g4.at(omega)
        t = blocks.tilt.at(omega)
        ts = None if blocks.tilt_steer is None else blocks.tilt_steer.at(omega)
    for label, values in (("lateral dynamics", lat), ("rear suspension roll", sus),
                          ("cabin moment", np.concatenate([np.ravel(g3), np.ravel(g4)])),
                          ("tilt position loop", t if ts is None else np.stack([t, ts]))):
        check_finite(label, values, blocks.speeds if label == "lateral dynamics" else None)
    g1, g2 = lat[..., 0, :], lat[..., 1, :]
    g5, g6 = sus[..., 0, :], sus[..., 1, :]
    shape = np.broadcast_shapes(g1.shape, t.shape, g5.shape)
    out = np.empty((*shape[:-1], shape[-1], 2, 2), dtype=complex)
    if ts is not None:
        load = g5 + g4 * g6
        out[..., 0, 0] = g1 + g2 * ts
        out[..., 0, 1] = g2 * t
        out[..., 1, 0] = load * out[..., 0, 0] + g3 * g6 * ts
        out[..., 1, 1] = load * out[..., 0, 1] + g3 * g6 * t
        return out
    out[..., 0, 0] = g1
    out[..., 0, 1] = t * g2
    out[..., 1, 0] = g1 * g5 + g1 * g4 * g6
    out[..., 1, 1] = t * g2 * g4 * g6 + t * g3 * g6 + t * g2 * g5
    return out


def tilt_response(blocks: Blocks, freq_hz: npt.ArrayLike) -> tuple[ComplexArray, ComplexArray]:
    """Tθ = θ/θd and Tδ = θ/δf on a frequency grid [Hz] (Tδ = 0 unless the servo is
    ``coupled``), shapes (..., F)."""
    omega = 2.0 * np.pi * np.asarray(freq_hz, dtype=float).reshape(-1)
    with np.errstate(all="ignore"):
        t = blocks.tilt.at(omega)
        ts = (np.zeros_like(t) if blocks.tilt_steer is None
              else blocks.tilt_steer.at(omega))
    check_finite("tilt position loop", np.stack(np.broadcast_arrays(t, ts)))
    return t, ts


def steering_loop(blocks: Blocks, gains: npt.ArrayLike) -> tuple[BoolArray, FloatArray]:
    """Under the ``coupled`` servo, where the steering loop through the tilt error is stable
    at the gains, and its characteristic polynomials.

    With θ = Tθ·θd + Tδ·δf the feedback δf ← Kδθ·θ closes a loop, and the closed loop's
    poles are the roots of ``den − Kδθ·num(Tδ)`` (the servo's denominator less the gain times
    Tδ's numerator): the frequency response at a gain means something only where these have
    Re < 0 (Routh-Hurwitz). A servo that does not see the motion has no such loop (all True).

    Parameters
    ----------
    blocks : Blocks
        N vehicles at S speeds (or one vehicle).
    gains : array_like
        Kδθ of every row [rad/rad], broadcastable with the blocks' leading shape.

    Returns
    -------
    stable : ndarray of bool
        Flat, one per row (row-major over the broadcast leading shape).
    loop : ndarray
        The polynomials, one row each (highest power first); empty without the loop.
    """
    k = np.asarray(gains, dtype=float)
    if blocks.tilt_steer is None:
        return np.ones(max(k.size, 1), dtype=bool), np.zeros((0, 0))
    den, num = blocks.tilt.den, blocks.tilt_steer.num
    lead = np.broadcast_shapes(den.shape[:-1], num.shape[:-1], k.shape)
    den = np.broadcast_to(den, lead + den.shape[-1:]).reshape(-1, den.shape[-1])
    num = np.broadcast_to(num, lead + num.shape[-1:]).reshape(-1, num.shape[-1])
    pad = np.zeros_like(den)
    pad[:, den.shape[1] - num.shape[1]:] = num
    loop = den - np.broadcast_to(k, lead).reshape(-1, 1) * pad
    return np.reshape(hurwitz(loop), -1), loop


def check_steering_loop(blocks: Blocks, gains: npt.ArrayLike,
                        remedy: str = "lower sweep.k_max") -> None:
    """Raise ModelError where :func:`steering_loop` is unstable at the chosen gains.

    Parameters
    ----------
    blocks : Blocks
        One vehicle at S speeds (leading axes (S,) or (1, S)).
    gains : array_like
        Kδθ at each speed [rad/rad], shape (S,).
    remedy : str
        What the message advises first (the gains' source: ``sweep.k_max`` for the
        optimiser's, a smaller ``--gain`` for a gain given).
    """
    k = np.asarray(gains, dtype=float).reshape(-1)
    ok, loop = steering_loop(blocks, k)
    if not np.all(ok):
        j = int(np.flatnonzero(~ok)[0])
        speeds = np.atleast_1d(blocks.speeds).reshape(-1)
        worst = worst_root(loop[j])
        raise ModelError(f"at {ms_to_kmh(float(speeds[j])):g} km/h the steering loop through "
                         f"the coupled tilt servo is unstable at Kδθ = {float(k[j]):.4g} "
                         f"(pole at {worst.real:.4g}{worst.imag:+.4g}j 1/s); {remedy} "
                         "or use another hydraulics.actuator")
