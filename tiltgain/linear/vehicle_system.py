"""The vehicle system of section 3.6: P11..P22 (eqs 59-63) and the closed loop (eq 64).

Inputs front steer δf and tilt demand θd, outputs lateral acceleration ay and rear load
transfer ΔFz::

    P11 = G1                       P12 = G9a·G2                                  (eqs 60-61)
    P21 = G1·G5 + G1·G4·G6         P22 = G9a·G2·G4·G6 + G9a·G3·G6 + G9a·G2·G5    (eqs 62-63)

(G9a stands for the tilt loop T of :mod:`tiltgain.linear.tilt_actuator`, first order or
full.) The controller feeds ``δf = (Kδd − Kδθ·Kθd·(1 − T))·ayd`` and ``θd = Kθd·ayd`` (eq 64,
with eq 58 read as in :mod:`tiltgain.linear.controller`). Both closed-loop responses are
affine in Kδθ::

    ay/ayd  = (P11·Kδd + P12·Kθd) + Kδθ·(−P11·Kθd·(1 − T))
    ΔFz/ayd = (P21·Kδd + P22·Kθd) + Kδθ·(−P21·Kθd·(1 − T))

and the Kδθ term vanishes at s = 0 because T(0) = 1. :func:`vehicle_response` evaluates the two
parts on a frequency grid with numpy (what the optimiser uses); :func:`plant` and
:func:`closed_loop` build the same systems as python-control transfer functions, following the
equations literally (what users and the cross-checks use).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError
from ..params import VehicleParams
from ..units import ms_to_kmh
from .cabin_moment import cabin_moment
from .controller import ControllerGains, demand_gains, front_steer_per_demand
from .lateral_dynamics import lateral_dynamics
from .lti import Rational, StateSpace
from .suspension import rear_suspension, roll_stiffness
from .tilt_actuator import tilt_actuator


@dataclass(frozen=True)
class Blocks:
    """The model blocks of figure 4 at one speed.

    Attributes
    ----------
    lateral : StateSpace
        G1 = ay/δf, G2 = ay/θ (eq 19).
    g3, g4 : Rational
        Mx = G3·θ + G4·ay (eq 33).
    suspension : StateSpace
        ΔFz = G5·ay + G6·Mx (eq 36).
    tilt : Rational
        T = θ/θd (eq 56 or eq 57).
    """

    lateral: StateSpace
    g3: Rational
    g4: Rational
    suspension: StateSpace
    tilt: Rational


def vehicle_blocks(v: VehicleParams, speed: float) -> Blocks:
    """Build the blocks at one forward speed and check that each is stable.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].

    Raises
    ------
    ModelError
        If a block has a pole in the closed right half-plane: the frequency response of an
        unstable system says nothing about the vehicle.
    """
    if not speed > 0:
        raise ModelError(f"speed must be > 0 m/s, got {speed:g}")
    g3, g4 = cabin_moment(v)
    blocks = Blocks(lateral=lateral_dynamics(v.lateral, speed), g3=g3, g4=g4,
                    suspension=rear_suspension(v),
                    tilt=tilt_actuator(v.hydraulics, v.model))
    kmh = ms_to_kmh(speed)
    if roll_stiffness(v) <= 0:
        raise ModelError(f"the rear module has no net roll stiffness ({roll_stiffness(v):.4g} "
                         "N*m/rad: gravity on the cabin beats suspension.K_s and "
                         "suspension.K_r_phi); eq 34 is unstable")
    for label, block in (("lateral dynamics", blocks.lateral),
                         ("rear suspension roll", blocks.suspension),
                         ("tilt position loop", blocks.tilt)):
        try:
            with np.errstate(all="ignore"):
                poles = np.asarray(block.poles())
        except (np.linalg.LinAlgError, ValueError, ArithmeticError):
            poles = np.array([complex("nan")])
        if not poles.size:
            continue
        if not np.all(np.isfinite(poles)):
            raise ModelError(f"at {kmh:g} km/h the {label} has no finite poles (its "
                             f"coefficients overflow); check the {BLOCK_KEYS[label]} values")
        worst = max(poles, key=lambda p: p.real)
        if worst.real >= 0:
            raise ModelError(f"at {kmh:g} km/h the {label} is unstable (pole at "
                             f"{worst.real:.4g}{worst.imag:+.4g}j 1/s); the linear model "
                             f"cannot be used there (check the {BLOCK_KEYS[label]} values, "
                             "or leave this speed out)")
    return blocks


BLOCK_KEYS = {
    "lateral dynamics": "lateral.*",
    "rear suspension roll": "suspension.* and cabin.*",
    "tilt position loop": "hydraulics.* and model.actuator",
    "cabin moment": "cabin.* and model.g",
    "steer demand law": "controller.* and lateral.*",
    "closed loop": "controller.*, hydraulics.* and lateral.*",
}
"""Which keys of the vehicle file feed each block, for messages."""


def _check_finite(label: str, values: np.ndarray, speed: float | None) -> None:
    """Raise ModelError naming the block and the speed when a response is not finite."""
    if not np.all(np.isfinite(values)):
        at = f"at {ms_to_kmh(speed):g} km/h " if speed is not None else ""
        raise ModelError(f"{at}the {label} gives a non-finite frequency response (overflow "
                         f"or 0/0); check the {BLOCK_KEYS[label]} values")


@dataclass(frozen=True)
class VehicleResponse:
    """Closed-loop frequency responses at one speed, split by their dependence on Kδθ.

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
    freq_hz: np.ndarray
    gains: ControllerGains
    ay_dtc: np.ndarray
    ay_per_gain: np.ndarray
    dfz_dtc: np.ndarray
    dfz_per_gain: np.ndarray
    ay_steady: float
    dfz_steady: float

    def ay(self, K_dtheta: float) -> np.ndarray:
        """ay/ayd at every frequency for steering gain Kδθ [rad/rad]."""
        return self.ay_dtc + K_dtheta * self.ay_per_gain

    def dfz(self, K_dtheta: float) -> np.ndarray:
        """ΔFz/ayd [N/(m/s²)] at every frequency for steering gain Kδθ [rad/rad]."""
        return self.dfz_dtc + K_dtheta * self.dfz_per_gain


def plant_response(blocks: Blocks, s: np.ndarray, speed: float | None = None) -> np.ndarray:
    """P11..P22 of eqs 60-63 at complex frequencies ``s``; shape (len(s), 2, 2).

    Raises
    ------
    ModelError
        If a block's response is not finite (naming the block and ``speed`` [m/s]).
    """
    with np.errstate(all="ignore"):
        lat = blocks.lateral.response(s)[:, 0, :]
        sus = blocks.suspension.response(s)[:, 0, :]
        g3, g4 = blocks.g3.response(s), blocks.g4.response(s)
        t = blocks.tilt.response(s)
    _check_finite("lateral dynamics", lat, speed)
    _check_finite("rear suspension roll", sus, speed)
    _check_finite("cabin moment", np.concatenate([np.ravel(g3), np.ravel(g4)]), speed)
    _check_finite("tilt position loop", t, speed)
    g1, g2 = lat[:, 0], lat[:, 1]
    g5, g6 = sus[:, 0], sus[:, 1]
    out = np.empty((len(g1), 2, 2), dtype=complex)
    out[:, 0, 0] = g1
    out[:, 0, 1] = t * g2
    out[:, 1, 0] = g1 * g5 + g1 * g4 * g6
    out[:, 1, 1] = t * g2 * g4 * g6 + t * g3 * g6 + t * g2 * g5
    return out


def vehicle_response(v: VehicleParams, speed: float, freq_hz, law: str | None = None,
                     ) -> VehicleResponse:
    """Closed-loop ay/ayd and ΔFz/ayd on a frequency grid, as affine functions of Kδθ.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].
    freq_hz : array_like
        Frequencies [Hz].
    law : {"kinematic", "compensated"}, optional
        Steer demand law; defaults to the vehicle file's.

    Returns
    -------
    VehicleResponse
    """
    return vehicle_responses(v, speed, freq_hz, (law,))[0]


def vehicle_responses(v: VehicleParams, speed: float, freq_hz,
                      laws: tuple[str | None, ...]) -> tuple[VehicleResponse, ...]:
    """:func:`vehicle_response` under several steer demand laws from one plant evaluation.

    The blocks and P11..P22 are built once; each law only changes Kδd and Kθd. Every result
    equals ``vehicle_response(v, speed, freq_hz, law)`` bit for bit.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].
    freq_hz : array_like
        Frequencies [Hz].
    laws : tuple of {"kinematic", "compensated", None}
        None is the vehicle file's law.
    """
    blocks = vehicle_blocks(v, speed)
    freq_hz = np.asarray(freq_hz, dtype=float)
    s = np.concatenate([[0.0], 2j * np.pi * freq_hz])
    p = t = None
    out = []
    for law in laws:
        with np.errstate(all="ignore"):
            gains = demand_gains(v, speed, law)
        _check_finite("steer demand law", np.array([gains.K_delta_d, gains.K_theta_d]), speed)
        if p is None or t is None:
            p = plant_response(blocks, s, speed)
            t = blocks.tilt.response(s)
        kt = gains.K_theta_d
        # Eq 58 is affine in Kδθ: δf/ayd = Kδd + Kδθ·(−Kθd·(1 − T)).
        steer_per_gain = front_steer_per_demand(ControllerGains(0.0, kt, 1.0), t)
        ay_dtc = p[:, 0, 0] * gains.K_delta_d + p[:, 0, 1] * kt
        ay_per_gain = p[:, 0, 0] * steer_per_gain
        dfz_dtc = p[:, 1, 0] * gains.K_delta_d + p[:, 1, 1] * kt
        dfz_per_gain = p[:, 1, 0] * steer_per_gain
        _check_finite("closed loop", np.concatenate([ay_dtc, ay_per_gain, dfz_dtc,
                                                     dfz_per_gain]), speed)
        out.append(VehicleResponse(speed=float(speed), freq_hz=freq_hz, gains=gains,
                                   ay_dtc=ay_dtc[1:], ay_per_gain=ay_per_gain[1:],
                                   dfz_dtc=dfz_dtc[1:], dfz_per_gain=dfz_per_gain[1:],
                                   ay_steady=float(ay_dtc[0].real),
                                   dfz_steady=float(dfz_dtc[0].real)))
    return tuple(out)


def plant(v: VehicleParams, speed: float):
    """The transfer matrix of eq 59 as a python-control system.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].

    Returns
    -------
    control.TransferFunction
        Inputs ``delta_f`` [rad], ``theta_d`` [rad]; outputs ``a_y`` [m/s²], ``dF_z`` [N].
    """
    import control

    b = vehicle_blocks(v, speed)
    lat = control.tf(b.lateral.to_control())
    sus = control.tf(b.suspension.to_control())
    g1, g2 = lat[0, 0], lat[0, 1]
    g5, g6 = sus[0, 0], sus[0, 1]
    g3, g4, t = b.g3.to_control(), b.g4.to_control(), b.tilt.to_control()
    p11 = g1
    p12 = t * g2
    p21 = g1 * g5 + g1 * g4 * g6
    p22 = t * g2 * g4 * g6 + t * g3 * g6 + t * g2 * g5
    return control.combine_tf([[p11, p12], [p21, p22]], inputs=["delta_f", "theta_d"],
                              outputs=["a_y", "dF_z"])


def closed_loop(v: VehicleParams, speed: float, K_dtheta: float, law: str | None = None):
    """Closed-loop ay/ayd and ΔFz/ayd (eqs 58-64) as a python-control system.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].
    K_dtheta : float
        Steering gain Kδθ [rad/rad]; 0 is direct tilt control.
    law : {"kinematic", "compensated"}, optional
        Steer demand law; defaults to the vehicle file's.

    Returns
    -------
    control.TransferFunction
        Input ``a_yd`` [m/s²]; outputs ``a_y`` [m/s²] and ``dF_z`` [N].
    """
    import control

    p = plant(v, speed)
    gains = demand_gains(v, speed, law).with_steering_gain(K_dtheta)
    t = vehicle_blocks(v, speed).tilt.to_control()
    # Eq 58 (δf/ayd = Kδd·G11) and eq 64 (θd = Kθd·ayd), as transfer functions.
    steer = front_steer_per_demand(gains, t)
    ay = p[0, 0] * steer + p[0, 1] * gains.K_theta_d
    dfz = p[1, 0] * steer + p[1, 1] * gains.K_theta_d
    return control.combine_tf([[ay], [dfz]], inputs=["a_yd"], outputs=["a_y", "dF_z"])
