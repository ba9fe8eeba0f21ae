"""Closed-loop responses on a frequency grid, for N vehicles at S speeds
(:func:`closed_loop_response`) or for one vehicle at one speed (:func:`vehicle_response`, the
same arithmetic with N = 1): the model's blocks evaluated once (:func:`~.response.open_loop`)
and combined with the demand gains (:meth:`~.response.OpenLoop.closed_loop`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..argument_rules import frequencies, one_speed
from ..params import VehicleParams, forward_speed
from .controller import (
    ControllerGains,
)
from .param_set import FloatArray, ParamSet
from .rational import BoolArray, ComplexArray
from .response import ClosedLoop, check_closed_loop, check_open_loop, open_loop
from .vehicle_system import check_finite, model_blocks

__all__ = ["ClosedLoopResponse", "closed_loop_response", "VehicleResponse", "vehicle_response",
           "vehicle_responses"]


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
    loop : ClosedLoop or None
        The closed loop itself (under ``coupled``: its denominator and the K-dependence of
        Kδd and of the steady state, :class:`ClosedLoop`).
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
    loop: ClosedLoop | None = None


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
        Forward speeds [m/s], all > 0, shape (S,) (else a ConfigError naming the speed:
        :func:`tiltgain.params.forward_speed`).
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
    V = np.asarray(forward_speed(speeds), dtype=float).reshape(-1)
    ol = open_loop(model_blocks(params, V), frequencies(freq_hz), with_dfz)
    shape = (params.size, V.size)
    with np.errstate(all="ignore"):
        if demand_gains is None:
            cl = ol.law_loop(params, law or params.base.controller.steer_demand, with_dfz)
        else:
            kdd = np.broadcast_to(np.asarray(demand_gains[0], dtype=float)[None, :],
                                  shape).copy()
            ktd = np.broadcast_to(np.asarray(demand_gains[1], dtype=float)[None, :],
                                  shape).copy()
            cl = ol.closed_loop(kdd, ktd, with_dfz)
    kdd, ktd = cl.K_delta_d, cl.K_theta_d
    return ClosedLoopResponse(speeds=V, freq_hz=ol.freq_hz, K_delta_d=kdd, K_theta_d=ktd,
                              ay_dtc=cl.ay_dtc, ay_per_gain=cl.ay_per_gain,
                              dfz_dtc=cl.dfz_dtc, dfz_per_gain=cl.dfz_per_gain,
                              ay_steady=cl.ay_steady, dfz_steady=cl.dfz_steady,
                              stable=np.broadcast_to(ol.stable, shape), loop=cl)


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
        Steady-state (s = 0) values of ay/ayd [1] and ΔFz/ayd [N/(m/s²)] at Kδθ = 0; real
        and independent of Kδθ unless the servo is ``coupled``.
    loop : ClosedLoop or None
        The closed loop (under ``coupled`` it is linear-fractional in Kδθ: use :meth:`ay`,
        :meth:`dfz`, :meth:`steady` and :meth:`gains_at`).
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
    loop: ClosedLoop | None = None

    @property
    def coupled(self) -> bool:
        """Whether the closed loop is linear-fractional in Kδθ (the ``coupled`` servo)."""
        return self.loop is not None and self.loop.den_per_gain is not None

    def ay(self, K_dtheta: float) -> ComplexArray:
        """ay/ayd at every frequency for steering gain Kδθ [rad/rad]."""
        if self.loop is not None and self.loop.den_per_gain is not None:
            return self.loop.ay_at(K_dtheta)
        return self.ay_dtc + K_dtheta * self.ay_per_gain

    def dfz(self, K_dtheta: float) -> ComplexArray:
        """ΔFz/ayd [N/(m/s²)] at every frequency for steering gain Kδθ [rad/rad]."""
        if self.loop is not None and self.loop.den_per_gain is not None:
            return self.loop.dfz_at(K_dtheta)
        return self.dfz_dtc + K_dtheta * self.dfz_per_gain

    def steady(self, K_dtheta: float) -> tuple[float, float]:
        """ay/ayd [1] and ΔFz/ayd [N/(m/s²)] at s = 0 for steering gain Kδθ."""
        if self.loop is None or self.loop.den_per_gain is None:
            return self.ay_steady, self.dfz_steady
        dfz = self.loop.dfz_steady_at(K_dtheta)
        return (float(self.loop.ay_steady_at(K_dtheta)),
                self.dfz_steady if dfz is None else float(dfz))

    def gains_at(self, K_dtheta: float) -> ControllerGains:
        """The controller's gains at steering gain Kδθ (Kδd of the law at that gain)."""
        kdd = self.gains.K_delta_d
        if self.loop is not None and self.loop.K_delta_d_per_gain is not None:
            kdd = float(self.loop.delta_d_at(K_dtheta))
        return ControllerGains(kdd, self.gains.K_theta_d, float(K_dtheta))


def vehicle_response(v: VehicleParams, speed: float, freq_hz: npt.ArrayLike,
                     law: str | None = None) -> VehicleResponse:
    """Closed-loop ay/ayd and ΔFz/ayd of one vehicle on a frequency grid, affine in Kδθ.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s] (a number or an array of one).
    freq_hz : array_like
        Frequencies [Hz]: at least one, each finite and > 0.
    law : {"kinematic", "compensated"}, optional
        Steer demand law; defaults to the vehicle file's.

    Raises
    ------
    ConfigError
        Naming ``speed`` or ``freq_hz`` (:func:`tiltgain.argument_rules.one_speed`,
        :func:`tiltgain.argument_rules.frequencies`).
    ModelError
        If a block is unstable or a response not finite (naming the speed and the block).
    """
    return vehicle_responses(v, speed, freq_hz, (law,))[0]


def vehicle_responses(v: VehicleParams, speed: float, freq_hz: npt.ArrayLike,
                      laws: tuple[str | None, ...]) -> tuple[VehicleResponse, ...]:
    """:func:`vehicle_response` under several steer demand laws from one plant evaluation.

    ``laws``: each ``"kinematic"``, ``"compensated"`` or None (the vehicle file's law).
    """
    speed = one_speed(speed)
    blocks = model_blocks(v, speed)
    ol = open_loop(blocks, frequencies(freq_hz))
    check_open_loop(ol)
    out = []
    for law in laws:
        with np.errstate(all="ignore"):
            cl = ol.law_loop(v, law or v.controller.steer_demand)
        kdd, ktd = cl.K_delta_d, cl.K_theta_d
        check_finite("steer demand law", np.array([kdd, ktd]), speed)
        check_closed_loop(cl, speed)
        assert cl.dfz_dtc is not None and cl.dfz_per_gain is not None
        out.append(VehicleResponse(speed=float(speed), freq_hz=ol.freq_hz,
                                   gains=ControllerGains(float(kdd), float(ktd)),
                                   ay_dtc=cl.ay_dtc, ay_per_gain=cl.ay_per_gain,
                                   dfz_dtc=cl.dfz_dtc, dfz_per_gain=cl.dfz_per_gain,
                                   ay_steady=float(cl.ay_steady),
                                   dfz_steady=float(np.asarray(cl.dfz_steady)), loop=cl))
    return tuple(out)
