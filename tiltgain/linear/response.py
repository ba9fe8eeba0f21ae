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
without evaluating the model again. :func:`~.closed_loop.closed_loop_response` does both for
N vehicles, :func:`~.closed_loop.vehicle_response` for one vehicle at one speed (the same
arithmetic with N = 1).

Under the ``coupled`` tilt servo θ = Tθ·θd + Tδ·δf (the cabin's moment loads the piston), so
the steer feeds back on itself through the tilt error and the closed loop is a linear-fractional
function of Kδθ::

    ay/ayd = (ay_dtc + Kδθ·ay_per_gain) / (1 + Kδθ·den_per_gain),    den_per_gain = −Tδ

(likewise ΔFz/ayd, over the same denominator), with P11 = G1 + G2·Tδ, P12 = G2·Tθ. The
steady state then depends on Kδθ (Tθ(0) ≠ 1 and Tδ(0) ≠ 0 when the valve's Kc lets the load
moment droop the tilt); the ``compensated`` law keeps it at 1 for every Kδθ by a steer demand
gain affine in the steering gain, Kδd = Kδd0 + Kδθ·Kδd1 (:func:`~tiltgain.linear.controller.
compensated_per_gain`), so |ay/ayd|² <= level is still one quadratic inequality in Kδθ per
frequency: ``|ay_dtc + K·ay_per_gain|² <= level²·|1 + K·den_per_gain|²``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..params import VehicleParams
from .controller import (
    compensated_per_gain,
    steer_demand_gain,
    tilt_demand_gain,
)
from .param_set import FloatArray, ParamSet
from .rational import BoolArray, ComplexArray
from .vehicle_system import Blocks, check_blocks, check_finite, stability

__all__ = ["OpenLoop", "ClosedLoop", "open_loop"]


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
    den_per_gain : ndarray or None
        Under the ``coupled`` servo, −Tδ: ay/ayd = (ay_dtc + K·ay_per_gain)/(1 + K·den_per_gain)
        (shape (..., F)); None when the closed loop is affine in K.
    K_delta_d_per_gain : ndarray or None
        Kδd1 of a steer demand gain affine in K, Kδd(K) = K_delta_d + K·Kδd1 (the
        ``compensated`` law under ``coupled``); None: Kδd does not depend on K.
    ay_steady_per_gain, steady_den_per_gain, dfz_steady_per_gain : ndarray or None
        The same split at s = 0 (coupled only): ay/ayd(0) = (ay_steady + K·ay_steady_per_gain)
        /(1 + K·steady_den_per_gain).
    """

    K_delta_d: FloatArray
    K_theta_d: FloatArray
    ay_dtc: ComplexArray
    ay_per_gain: ComplexArray
    ay_steady: FloatArray
    dfz_dtc: ComplexArray | None = None
    dfz_per_gain: ComplexArray | None = None
    dfz_steady: FloatArray | None = None
    den_per_gain: ComplexArray | None = None
    K_delta_d_per_gain: FloatArray | None = None
    ay_steady_per_gain: FloatArray | None = None
    steady_den_per_gain: FloatArray | None = None
    dfz_steady_per_gain: FloatArray | None = None

    def delta_d_at(self, gain: npt.ArrayLike) -> FloatArray:
        """Kδd [rad/(m/s²)] at the steering gain(s) ``gain`` (of the leading shape)."""
        if self.K_delta_d_per_gain is None:
            return self.K_delta_d
        return np.asarray(self.K_delta_d + np.asarray(gain) * self.K_delta_d_per_gain)

    def ay_steady_at(self, gain: npt.ArrayLike) -> FloatArray:
        """ay/ayd at s = 0 at the steering gain(s) ``gain`` (of the leading shape)."""
        if self.ay_steady_per_gain is None or self.steady_den_per_gain is None:
            return self.ay_steady
        k = np.asarray(gain)
        return np.asarray((self.ay_steady + k * self.ay_steady_per_gain)
                          / (1.0 + k * self.steady_den_per_gain))

    def dfz_steady_at(self, gain: npt.ArrayLike) -> FloatArray | None:
        """ΔFz/ayd at s = 0 at the steering gain(s) ``gain``."""
        if self.dfz_steady is None or self.dfz_steady_per_gain is None \
                or self.steady_den_per_gain is None:
            return self.dfz_steady
        k = np.asarray(gain)
        return np.asarray((self.dfz_steady + k * self.dfz_steady_per_gain)
                          / (1.0 + k * self.steady_den_per_gain))

    def ay_at(self, gain: npt.ArrayLike) -> ComplexArray:
        """ay/ayd on the grid at the steering gain(s) ``gain`` (shape (...), one per row)."""
        k = np.asarray(gain, dtype=float)[..., None]
        h = self.ay_dtc + k * self.ay_per_gain
        return h if self.den_per_gain is None else h / (1.0 + k * self.den_per_gain)

    def dfz_at(self, gain: npt.ArrayLike) -> ComplexArray:
        """ΔFz/ayd [N/(m/s²)] on the grid at the steering gain(s) ``gain``."""
        assert self.dfz_dtc is not None and self.dfz_per_gain is not None
        k = np.asarray(gain, dtype=float)[..., None]
        h = self.dfz_dtc + k * self.dfz_per_gain
        return h if self.den_per_gain is None else h / (1.0 + k * self.den_per_gain)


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
        P11(0), P12(0): G1(0), G2(0) from the lateral block's own equations (under
        ``coupled``, with the servo's Tθ(0), Tδ(0)), shape (..., 2).
    load, tilt_load : ndarray or None
        ``a = G5 + G4·G6`` and ``T·G3·G6`` (what ΔFz needs), shape (..., F).
    load_dc, tilt_load_dc : ndarray or None
        Their values at s = 0.
    ok : dict
        Block label -> where the block is stable (:func:`~tiltgain.linear.vehicle_system.
        stability`), shape (...).
    sus, g3, g4 : ndarray or None
        G5, G6 (shape (..., 2, F)), G3 and G4 on the grid (kept for the finiteness test).
    ts : ndarray or None
        Tδ = θ/δf of the ``coupled`` servo, shape (..., F) (then ``g1`` is P11 = G1 + G2·Tδ,
        ``t`` is Tθ and ``lateral_dc`` holds P11(0), P12(0)); None otherwise.
    tilt_dc : ndarray or None
        Tθ(0), Tδ(0) of the coupled servo, shape (..., 2).
    steer_load, steer_load_dc : ndarray or None
        G3·G6·Tδ (ΔFz per δf through the tilt) and its value at s = 0 (coupled only).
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
    ts: ComplexArray | None = None
    tilt_dc: FloatArray | None = None
    steer_load: ComplexArray | None = None
    steer_load_dc: FloatArray | None = None

    def finite(self) -> dict[str, BoolArray]:
        """Block label -> where its response is finite on the whole grid, shape (...)."""
        shape = self.g1.shape[:-1]
        with np.errstate(invalid="ignore"):
            out = {"lateral dynamics": _finite(self.g1, shape, 1) & _finite(self.g2t, shape, 1),
                   "tilt position loop": _finite(self.t, shape, 1)}
            if self.ts is not None:
                out["tilt position loop"] = out["tilt position loop"] & _finite(self.ts, shape,
                                                                                  1)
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

        def maybe(x: npt.NDArray[Any] | None, trailing: int) -> npt.NDArray[Any] | None:
            return None if x is None else pick(x, trailing)

        coupled = self.ts is not None   # the load terms then depend on speed too
        return OpenLoop(blocks=self.blocks.take(cols), freq_hz=self.freq_hz,
                        g1=pick(self.g1, 1), g2t=pick(self.g2t, 1), t=pick(self.t, 1),
                        lateral_dc=pick(self.lateral_dc, 1), load=self.load,
                        tilt_load=maybe(self.tilt_load, 1) if coupled else self.tilt_load,
                        load_dc=self.load_dc,
                        tilt_load_dc=maybe(self.tilt_load_dc, 0) if coupled
                        else self.tilt_load_dc,
                        ok={k: pick(v, 0) for k, v in self.ok.items()}, sus=self.sus,
                        g3=self.g3, g4=self.g4, ts=maybe(self.ts, 1),
                        tilt_dc=maybe(self.tilt_dc, 1), steer_load=maybe(self.steer_load, 1),
                        steer_load_dc=maybe(self.steer_load_dc, 0))

    def law_loop(self, v: VehicleParams | ParamSet, law: str, with_dfz: bool = True,
                 with_gain: bool = True) -> ClosedLoop:
        """:meth:`closed_loop` with the demand gains of a steer demand law (:func:`demand`;
        under ``coupled`` the compensated law's Kδd is affine in Kδθ)."""
        speeds = self.blocks.speeds
        kdd, ktd = demand(v, speeds, law, self.lateral_dc)
        per_gain = None
        if self.tilt_dc is not None and law == "compensated" and with_gain:
            per_gain = compensated_per_gain(ktd, self.lateral_dc, self.tilt_dc)
        return self.closed_loop(kdd, ktd, with_dfz, with_gain, per_gain)

    def closed_loop(self, K_delta_d: npt.ArrayLike, K_theta_d: npt.ArrayLike,
                    with_dfz: bool = True, with_gain: bool = True,
                    K_delta_d_per_gain: npt.ArrayLike | None = None) -> ClosedLoop:
        """The closed loop of eq 64 with demand gains of the open loop's leading shape.

        ``with_gain=False`` gives only the Kδθ = 0 parts (``*_per_gain`` are empty arrays):
        what the paper's DTC needs. ``K_delta_d_per_gain``: Kδd1 of a steer demand gain
        affine in Kδθ (``coupled`` servo only).
        """
        if self.ts is not None:
            return self._coupled_loop(K_delta_d, K_theta_d, with_dfz, with_gain,
                                      K_delta_d_per_gain)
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

    def _coupled_loop(self, K_delta_d: npt.ArrayLike, K_theta_d: npt.ArrayLike,
                      with_dfz: bool, with_gain: bool,
                      K_delta_d_per_gain: npt.ArrayLike | None) -> ClosedLoop:
        """:meth:`closed_loop` under the coupled servo (θ = Tθ·θd + Tδ·δf)::

            ay·(1 − K·Tδ)/ayd = P11·Kδd + P12·Kθd + K·(P11·Kδd1 − Kθd·(P11·(1 − Tθ) + P12·Tδ))
            ΔFz = a·ay + G3·G6·θ:  ΔFz·(1 − K·Tδ)/ayd = a·(ay·(1 − K·Tδ)/ayd)
                  + G3·G6·Tθ·Kθd + G3·G6·Tδ·Kδd + K·G3·G6·Tδ·(Kδd1 − Kθd)
        """
        assert self.ts is not None and self.tilt_dc is not None
        kdd = np.asarray(K_delta_d, dtype=float)
        ktd = np.asarray(K_theta_d, dtype=float)
        kd1 = None if K_delta_d_per_gain is None else np.asarray(K_delta_d_per_gain, float)
        kdd3, ktd3 = kdd[..., None], ktd[..., None]
        p11, p12, t, ts = self.g1, self.g2t, self.t, self.ts
        ay_dtc = p11 * kdd3 + p12 * ktd3
        ay_steady = self.lateral_dc[..., 0] * kdd + self.lateral_dc[..., 1] * ktd
        empty = np.zeros((0,), dtype=complex)
        ay_per_gain: ComplexArray = empty
        den = None
        s_ay = s_den = s_dfz = None
        p11_0, p12_0 = self.lateral_dc[..., 0], self.lateral_dc[..., 1]
        t0, ts0 = self.tilt_dc[..., 0], self.tilt_dc[..., 1]
        if with_gain:
            ay_per_gain = -ktd3 * (p11 * (1.0 - t) + p12 * ts)
            s_ay = -ktd * (p11_0 * (1.0 - t0) + p12_0 * ts0)
            if kd1 is not None:
                ay_per_gain = ay_per_gain + p11 * kd1[..., None]
                s_ay = s_ay + p11_0 * kd1
            den = -ts
            s_den = np.asarray(-ts0 + 0.0 * ktd)
        if not with_dfz or self.load is None or self.tilt_load is None:
            return ClosedLoop(kdd, ktd, ay_dtc, ay_per_gain, ay_steady, den_per_gain=den,
                              K_delta_d_per_gain=kd1, ay_steady_per_gain=s_ay,
                              steady_den_per_gain=s_den)
        assert (self.load_dc is not None and self.tilt_load_dc is not None
                and self.steer_load is not None and self.steer_load_dc is not None)
        dfz_dtc = self.load * ay_dtc + self.tilt_load * ktd3 + self.steer_load * kdd3
        dfz_steady = (self.load_dc * ay_steady + self.tilt_load_dc * ktd
                      + self.steer_load_dc * kdd)
        dfz_per_gain: ComplexArray = empty
        if with_gain:
            b1 = -ktd if kd1 is None else kd1 - ktd
            dfz_per_gain = self.load * ay_per_gain + self.steer_load * b1[..., None]
            assert s_ay is not None
            s_dfz = self.load_dc * s_ay + self.steer_load_dc * b1
        return ClosedLoop(kdd, ktd, ay_dtc, ay_per_gain, ay_steady, dfz_dtc, dfz_per_gain,
                          dfz_steady, den_per_gain=den, K_delta_d_per_gain=kd1,
                          ay_steady_per_gain=s_ay, steady_den_per_gain=s_den,
                          dfz_steady_per_gain=s_dfz)


def open_loop(blocks: Blocks, freq_hz: npt.ArrayLike, with_dfz: bool = True) -> OpenLoop:
    """Evaluate the blocks on a frequency grid [Hz] (one pass for every vehicle and speed)."""
    freq = np.asarray(freq_hz, dtype=float).reshape(-1)
    omega = 2.0 * np.pi * freq
    ts = tilt_dc = steer_load = steer_load_dc = None
    with np.errstate(all="ignore"):
        lat = blocks.lateral.at(omega)
        t = blocks.tilt.at(omega)
        g1, g2t = lat[..., 0, :], lat[..., 1, :] * t
        lateral_dc = blocks.lateral.dc_gain()
        if blocks.tilt_steer is not None:          # coupled: θ = Tθ·θd + Tδ·δf
            ts = blocks.tilt_steer.at(omega)
            g1 = g1 + lat[..., 1, :] * ts
            tilt_dc = np.stack([blocks.tilt.dc_gain(), blocks.tilt_steer.dc_gain()], axis=-1)
            lateral_dc = np.stack([lateral_dc[..., 0] + lateral_dc[..., 1] * tilt_dc[..., 1],
                                   lateral_dc[..., 1] * tilt_dc[..., 0]], axis=-1)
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
            if ts is not None and tilt_dc is not None:
                steer_load = ts * g3 * g6
                tilt_load_dc = tilt_load_dc * tilt_dc[..., 0]
                steer_load_dc = blocks.g3.dc_gain() * sus_dc[..., 1] * tilt_dc[..., 1]
    return OpenLoop(blocks=blocks, freq_hz=freq, g1=g1, g2t=g2t, t=t,
                    lateral_dc=lateral_dc, load=load, tilt_load=tilt_load,
                    load_dc=load_dc, tilt_load_dc=tilt_load_dc, ok=stability(blocks),
                    sus=sus, g3=g3, g4=g4, ts=ts, tilt_dc=tilt_dc, steer_load=steer_load,
                    steer_load_dc=steer_load_dc)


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
    parts = [x for x in (cl.ay_dtc, cl.ay_per_gain, cl.dfz_dtc, cl.dfz_per_gain,
                         cl.den_per_gain) if x is not None and x.size]
    check_finite("closed loop", np.stack(np.broadcast_arrays(*parts), axis=-2), speeds)
