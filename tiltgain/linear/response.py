"""The closed loop of eq 64 on a frequency grid: ay/ayd and ΔFz/ayd, affine in Kδθ.

The controller feeds ``δf = (Kδd − Kδθ·Kθd·(1 − T))·ayd`` and ``θd = Kθd·ayd`` (eqs 58, 64, with
eq 58 read as in :mod:`tiltgain.linear.controller`). Both closed-loop responses are affine in
the steering gain::

    ay/ayd  = (P11·Kδd + P12·Kθd) + Kδθ·(−P11·Kθd·(1 − T))
    ΔFz/ayd = a·(ay/ayd) + Kθd·T·G3·G6,       a = G5 + G4·G6

(the second line is P21·δf/ayd + P22·Kθd of eqs 62-63 regrouped: the load transfer follows
from ay and θ), and the Kδθ term vanishes at s = 0 because T(0) = 1.

:func:`open_loop` evaluates the blocks once on the grid (P11, P12, T and the load terms, for
every vehicle and speed); :meth:`OpenLoop.closed_loop` combines them with any demand gains —
the steer demand law's, the paper's DTC (kinematic law) or a table's interpolated gains —
without evaluating the model again. :func:`closed_loop_response` does both for N vehicles,
:func:`vehicle_response` for one vehicle at one speed (the same arithmetic with N = 1).

A tilt servo that carries the cabin's moment (θ depending on ay through eq 33) would make P12
and the feedback term depend on G3, G4 as well: it changes :meth:`OpenLoop.closed_loop` only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..params import VehicleParams
from .controller import ControllerGains, steer_demand_gain, tilt_demand_gain
from .param_set import FloatArray, ParamSet
from .rational import BoolArray, ComplexArray
from .vehicle_system import Blocks, check_blocks, check_finite, model_blocks, stability

__all__ = ["OpenLoop", "ClosedLoop", "ClosedLoopResponse", "VehicleResponse", "open_loop",
           "closed_loop_response", "vehicle_response", "vehicle_responses"]


@dataclass(frozen=True)
class ClosedLoop:
    """ay/ayd and ΔFz/ayd split by their dependence on Kδθ, for given demand gains.

    ``ay/ayd(jω) = ay_dtc + Kδθ·ay_per_gain``, likewise ΔFz/ayd. Shapes (..., F) for the
    responses and (...) for the steady-state values (leading axes as the open loop's).

    Attributes
    ----------
    K_delta_d, K_theta_d : ndarray
        Demand gains [rad/(m/s²)].
    ay_dtc, ay_per_gain : ndarray
        Complex parts of ay/ayd [1] and [1/(rad/rad)].
    ay_steady : ndarray
        ay/ayd at s = 0 [1]; independent of Kδθ.
    dfz_dtc, dfz_per_gain : ndarray or None
        Complex parts of ΔFz/ayd [N/(m/s²)]; None unless asked for.
    dfz_steady : ndarray or None
        ΔFz/ayd at s = 0 [N/(m/s²)].
    """

    K_delta_d: FloatArray
    K_theta_d: FloatArray
    ay_dtc: ComplexArray
    ay_per_gain: ComplexArray
    ay_steady: FloatArray
    dfz_dtc: ComplexArray | None = None
    dfz_per_gain: ComplexArray | None = None
    dfz_steady: FloatArray | None = None


@dataclass(frozen=True)
class OpenLoop:
    """The plant of eqs 59-63 on a frequency grid, for every vehicle and speed.

    Attributes
    ----------
    blocks : Blocks
        What was evaluated.
    freq_hz : ndarray
        Frequencies [Hz], shape (F,).
    g1 : ndarray
        P11 = G1, shape (..., F).
    g2t : ndarray
        P12 = T·G2, shape (..., F).
    t : ndarray
        T = θ/θd, shape (..., F) (leading axes that broadcast with ``g1``'s).
    lateral_dc : ndarray
        G1(0), G2(0) from the lateral block's own equations, shape (..., 2).
    load, tilt_load : ndarray or None
        ``a = G5 + G4·G6`` and ``T·G3·G6`` (what ΔFz needs), shape (..., F).
    load_dc, tilt_load_dc : ndarray or None
        Their values at s = 0.
    ok : dict
        Block label -> where the block is stable (:func:`~tiltgain.linear.vehicle_system.
        stability`), shape (...).
    sus, g3, g4 : ndarray or None
        G5, G6 (shape (..., 2, F)), G3 and G4 on the grid (kept for the finiteness test).
    """

    blocks: Blocks
    freq_hz: FloatArray
    g1: ComplexArray
    g2t: ComplexArray
    t: ComplexArray
    lateral_dc: FloatArray
    load: ComplexArray | None
    tilt_load: ComplexArray | None
    load_dc: FloatArray | None
    tilt_load_dc: FloatArray | None
    ok: dict[str, BoolArray]
    sus: ComplexArray | None = None
    g3: ComplexArray | None = None
    g4: ComplexArray | None = None

    def finite(self) -> dict[str, BoolArray]:
        """Block label -> where its response is finite on the whole grid, shape (...)."""
        shape = self.g1.shape[:-1]
        with np.errstate(invalid="ignore"):
            out = {"lateral dynamics": _finite(self.g1, shape, 1) & _finite(self.g2t, shape, 1),
                   "tilt position loop": _finite(self.t, shape, 1)}
        if self.sus is not None and self.g3 is not None and self.g4 is not None:
            out["rear suspension roll"] = _finite(self.sus, shape, 2)
            out["cabin moment"] = _finite(self.g3, shape, 1) & _finite(self.g4, shape, 1)
        return out

    @property
    def stable(self) -> BoolArray:
        """Every block stable, shape (...)."""
        return np.asarray(np.all(np.stack(list(self.ok.values())), axis=0))

    @property
    def speeds(self) -> FloatArray:
        """Forward speeds [m/s], shape () or (S,)."""
        return self.blocks.speeds

    def take(self, cols: npt.ArrayLike) -> OpenLoop:
        """The open loop at the speeds of index ``cols`` (the speed axis is the last leading
        axis; blocks that do not depend on speed are kept as they are)."""
        cols = np.asarray(cols, dtype=np.intp)

        def pick(x: npt.NDArray[Any], trailing: int) -> npt.NDArray[Any]:
            axis = x.ndim - trailing - 1
            return x if x.shape[axis] == 1 else np.take(x, cols, axis=axis)

        return OpenLoop(blocks=self.blocks.take(cols), freq_hz=self.freq_hz,
                        g1=pick(self.g1, 1), g2t=pick(self.g2t, 1), t=pick(self.t, 1),
                        lateral_dc=pick(self.lateral_dc, 1), load=self.load,
                        tilt_load=self.tilt_load, load_dc=self.load_dc,
                        tilt_load_dc=self.tilt_load_dc,
                        ok={k: pick(v, 0) for k, v in self.ok.items()}, sus=self.sus,
                        g3=self.g3, g4=self.g4)

    def closed_loop(self, K_delta_d: npt.ArrayLike, K_theta_d: npt.ArrayLike,
                    with_dfz: bool = True, with_gain: bool = True) -> ClosedLoop:
        """The closed loop of eq 64 with demand gains of the open loop's leading shape.

        ``with_gain=False`` gives only the Kδθ = 0 parts (``*_per_gain`` are empty arrays):
        what the paper's DTC needs.
        """
        kdd = np.asarray(K_delta_d, dtype=float)
        ktd = np.asarray(K_theta_d, dtype=float)
        kdd3, ktd3 = kdd[..., None], ktd[..., None]
        ay_dtc = self.g1 * kdd3
        scratch = self.g2t * ktd3
        ay_dtc += scratch                                # P11·Kδd + P12·Kθd
        empty = np.zeros((0,), dtype=complex)
        ay_per_gain = empty
        if with_gain:
            # eq 58: −Kθd·(1 − T) per unit Kδθ, times P11 (in place: the same products)
            ay_per_gain = (self.t - 1.0) * ktd3
            if ay_per_gain.shape != self.g1.shape:
                ay_per_gain = np.broadcast_to(ay_per_gain, np.broadcast_shapes(
                    ay_per_gain.shape, self.g1.shape)).copy()
            np.multiply(self.g1, ay_per_gain, out=ay_per_gain)
        ay_steady = self.lateral_dc[..., 0] * kdd + self.lateral_dc[..., 1] * ktd
        if not with_dfz or self.load is None or self.tilt_load is None:
            return ClosedLoop(kdd, ktd, ay_dtc, ay_per_gain, ay_steady)
        assert self.load_dc is not None and self.tilt_load_dc is not None
        dfz_dtc = self.load * ay_dtc
        if scratch.shape == dfz_dtc.shape:
            np.multiply(self.tilt_load, ktd3, out=scratch)
            dfz_dtc += scratch
        else:
            dfz_dtc += self.tilt_load * ktd3
        dfz_steady = self.load_dc * ay_steady + self.tilt_load_dc * ktd
        dfz_per_gain = empty
        if with_gain:
            dfz_per_gain = self.load * ay_per_gain
        return ClosedLoop(kdd, ktd, ay_dtc, ay_per_gain, ay_steady, dfz_dtc, dfz_per_gain,
                          dfz_steady)


def open_loop(blocks: Blocks, freq_hz: npt.ArrayLike, with_dfz: bool = True) -> OpenLoop:
    """Evaluate the blocks on a frequency grid [Hz] (one pass for every vehicle and speed)."""
    freq = np.asarray(freq_hz, dtype=float).reshape(-1)
    omega = 2.0 * np.pi * freq
    with np.errstate(all="ignore"):
        lat = blocks.lateral.at(omega)
        t = blocks.tilt.at(omega)
        g1, g2t = lat[..., 0, :], lat[..., 1, :] * t
        load = tilt_load = load_dc = tilt_load_dc = sus = g3 = g4 = None
        if with_dfz:
            sus = blocks.suspension.at(omega)
            g3, g4 = blocks.g3.at(omega), blocks.g4.at(omega)
            g6 = sus[..., 1, :]
            load = sus[..., 0, :] + g4 * g6
            tilt_load = t * g3 * g6
            sus_dc = blocks.suspension.dc_gain()
            load_dc = sus_dc[..., 0] + blocks.g4.dc_gain() * sus_dc[..., 1]
            tilt_load_dc = blocks.g3.dc_gain() * sus_dc[..., 1]
    return OpenLoop(blocks=blocks, freq_hz=freq, g1=g1, g2t=g2t, t=t,
                    lateral_dc=blocks.lateral.dc_gain(), load=load, tilt_load=tilt_load,
                    load_dc=load_dc, tilt_load_dc=tilt_load_dc, ok=stability(blocks),
                    sus=sus, g3=g3, g4=g4)


def _finite(values: ComplexArray, shape: tuple[int, ...], axes: int) -> BoolArray:
    """Where a block's response is finite over its last ``axes`` axes, broadcast to shape."""
    ok = np.all(np.isfinite(values), axis=tuple(range(-axes, 0)))
    return np.broadcast_to(ok, shape)


def demand(v: VehicleParams | ParamSet, speeds: FloatArray, law: str,
           lateral_dc: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Kδd and Kθd of a steer demand law, broadcast to the lateral block's leading shape."""
    kdd = np.asarray(steer_demand_gain(law, v, speeds, lateral_dc), dtype=float)
    shape = lateral_dc.shape[:-1]
    ktd = np.broadcast_to(np.asarray(tilt_demand_gain(v), dtype=float), shape).copy()
    return np.broadcast_to(kdd, shape).copy(), ktd


@dataclass(frozen=True)
class ClosedLoopResponse:
    """Closed-loop responses of N vehicles at S speeds on F frequencies.

    Attributes
    ----------
    speeds : ndarray
        Forward speeds [m/s], shape (S,).
    freq_hz : ndarray
        Frequencies [Hz], shape (F,).
    K_delta_d, K_theta_d : ndarray
        Demand gains [rad/(m/s²)], shape (N, S).
    ay_dtc, ay_per_gain : ndarray
        Complex, shape (N, S, F).
    dfz_dtc, dfz_per_gain : ndarray or None
        Complex, shape (N, S, F) [N/(m/s²)]; None unless asked for.
    ay_steady, dfz_steady : ndarray
        Steady-state values, shape (N, S) (``dfz_steady`` None without ΔFz).
    stable : ndarray of bool
        Shape (N, S): every block stable (the scalar path raises ModelError where not).
    """

    speeds: FloatArray
    freq_hz: FloatArray
    K_delta_d: FloatArray
    K_theta_d: FloatArray
    ay_dtc: ComplexArray
    ay_per_gain: ComplexArray
    dfz_dtc: ComplexArray | None
    dfz_per_gain: ComplexArray | None
    ay_steady: FloatArray
    dfz_steady: FloatArray | None
    stable: BoolArray


def closed_loop_response(params: ParamSet, speeds: npt.ArrayLike, freq_hz: npt.ArrayLike,
                         law: str | None = None,
                         demand_gains: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
                         with_dfz: bool = True) -> ClosedLoopResponse:
    """Closed-loop ay/ayd and ΔFz/ayd of every vehicle at every speed (eqs 58-64).

    Parameters
    ----------
    params : ParamSet
        N vehicles.
    speeds : array_like
        Forward speeds [m/s], all > 0, shape (S,).
    freq_hz : array_like
        Frequencies [Hz].
    law : {"kinematic", "compensated"}, optional
        Steer demand law; defaults to the base vehicle's.
    demand_gains : (K_delta_d, K_theta_d), optional
        Fixed demand gains [rad/(m/s²)], each of shape (S,): every vehicle runs the same
        controller (a robust schedule, a table). Default: each vehicle's own law.
    with_dfz : bool
        Also compute ΔFz/ayd.
    """
    V = np.asarray(speeds, dtype=float).reshape(-1)
    if np.any(~(V > 0)):
        raise ValueError("speeds must be > 0 m/s")
    ol = open_loop(model_blocks(params, V), freq_hz, with_dfz)
    shape = (params.size, V.size)
    if demand_gains is None:
        kdd, ktd = demand(params, V, law or params.base.controller.steer_demand, ol.lateral_dc)
    else:
        kdd = np.broadcast_to(np.asarray(demand_gains[0], dtype=float)[None, :], shape).copy()
        ktd = np.broadcast_to(np.asarray(demand_gains[1], dtype=float)[None, :], shape).copy()
    with np.errstate(all="ignore"):
        cl = ol.closed_loop(kdd, ktd, with_dfz)
    return ClosedLoopResponse(speeds=V, freq_hz=ol.freq_hz, K_delta_d=kdd, K_theta_d=ktd,
                              ay_dtc=cl.ay_dtc, ay_per_gain=cl.ay_per_gain,
                              dfz_dtc=cl.dfz_dtc, dfz_per_gain=cl.dfz_per_gain,
                              ay_steady=cl.ay_steady, dfz_steady=cl.dfz_steady,
                              stable=np.broadcast_to(ol.stable, shape))


@dataclass(frozen=True)
class VehicleResponse:
    """Closed-loop frequency responses of one vehicle at one speed, split by Kδθ.

    ``ay/ayd(jω) = ay_dtc + Kδθ·ay_per_gain`` and likewise for ΔFz/ayd.

    Attributes
    ----------
    speed : float
        Forward speed [m/s].
    freq_hz : ndarray
        Frequencies [Hz].
    gains : ControllerGains
        Kδd and Kθd used (Kδθ = 0: the gain is the variable of the affine split).
    ay_dtc, ay_per_gain : ndarray
        Complex parts of ay/ayd [1] and [1/(rad/rad)].
    dfz_dtc, dfz_per_gain : ndarray
        Complex parts of ΔFz/ayd [N/(m/s²)].
    ay_steady, dfz_steady : float
        Steady-state (s = 0) values of ay/ayd [1] and ΔFz/ayd [N/(m/s²)]; real and
        independent of Kδθ.
    """

    speed: float
    freq_hz: FloatArray
    gains: ControllerGains
    ay_dtc: ComplexArray
    ay_per_gain: ComplexArray
    dfz_dtc: ComplexArray
    dfz_per_gain: ComplexArray
    ay_steady: float
    dfz_steady: float

    def ay(self, K_dtheta: float) -> ComplexArray:
        """ay/ayd at every frequency for steering gain Kδθ [rad/rad]."""
        return self.ay_dtc + K_dtheta * self.ay_per_gain

    def dfz(self, K_dtheta: float) -> ComplexArray:
        """ΔFz/ayd [N/(m/s²)] at every frequency for steering gain Kδθ [rad/rad]."""
        return self.dfz_dtc + K_dtheta * self.dfz_per_gain


def vehicle_response(v: VehicleParams, speed: float, freq_hz: npt.ArrayLike,
                     law: str | None = None) -> VehicleResponse:
    """Closed-loop ay/ayd and ΔFz/ayd of one vehicle on a frequency grid, affine in Kδθ.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].
    freq_hz : array_like
        Frequencies [Hz].
    law : {"kinematic", "compensated"}, optional
        Steer demand law; defaults to the vehicle file's.

    Raises
    ------
    ModelError
        If a block is unstable or a response not finite (naming the speed and the block).
    """
    return vehicle_responses(v, speed, freq_hz, (law,))[0]


def vehicle_responses(v: VehicleParams, speed: float, freq_hz: npt.ArrayLike,
                      laws: tuple[str | None, ...]) -> tuple[VehicleResponse, ...]:
    """:func:`vehicle_response` under several steer demand laws from one plant evaluation.

    ``laws``: each ``"kinematic"``, ``"compensated"`` or None (the vehicle file's law).
    """
    blocks = model_blocks(v, float(speed))
    ol = open_loop(blocks, freq_hz)
    check_open_loop(ol)
    out = []
    for law in laws:
        with np.errstate(all="ignore"):
            kdd, ktd = demand(v, blocks.speeds, law or v.controller.steer_demand,
                              ol.lateral_dc)
            cl = ol.closed_loop(kdd, ktd)
        check_finite("steer demand law", np.array([kdd, ktd]), speed)
        check_closed_loop(cl, speed)
        assert cl.dfz_dtc is not None and cl.dfz_per_gain is not None
        out.append(VehicleResponse(speed=float(speed), freq_hz=ol.freq_hz,
                                   gains=ControllerGains(float(kdd), float(ktd)),
                                   ay_dtc=cl.ay_dtc, ay_per_gain=cl.ay_per_gain,
                                   dfz_dtc=cl.dfz_dtc, dfz_per_gain=cl.dfz_per_gain,
                                   ay_steady=float(cl.ay_steady),
                                   dfz_steady=float(np.asarray(cl.dfz_steady))))
    return tuple(out)


def check_open_loop(ol: OpenLoop) -> None:
    """Raise ModelError at the first speed (of one vehicle) where a block is unstable or the
    plant is not finite, naming the block."""
    check_blocks(ol.blocks, ol.ok)
    finite = ol.finite()
    for label in ("lateral dynamics", "rear suspension roll", "cabin moment",
                  "tilt position loop"):
        if label in finite:
            check_finite(label, ~finite[label], ol.blocks.speeds, mask=True)


def check_closed_loop(cl: ClosedLoop, speeds: npt.ArrayLike) -> None:
    """Raise ModelError naming the first speed where the closed loop is not finite."""
    parts = [x for x in (cl.ay_dtc, cl.ay_per_gain, cl.dfz_dtc, cl.dfz_per_gain)
             if x is not None and x.size]
    check_finite("closed loop", np.stack(np.broadcast_arrays(*parts), axis=-2), speeds)
