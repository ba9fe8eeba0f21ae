"""The non-linear model linearised numerically about its upright equilibrium.

At rest, straight ahead (every state zero, both chambers at Ps/2) the equations of
:class:`~tiltgain.nonlinear.vehicle.NonlinearVehicle` are differentiated by central
differences: the state matrix A (12 × 12), the input matrix B for the front steer δf and the
tilt demand θd (the inputs of eq 59, no controller), and C, D for the outputs ay, ΔFz and θ.
Each state and input is stepped by ``step`` times its size (:data:`~.vehicle.STATE_SCALE`,
the supply pressure for the chambers, 1 rad for the inputs). The step is checked: the whole
linearisation is repeated at twice the step and the largest relative change of the frequency
responses is reported (``step_check``); central differences err by O(h²), so a small change
says the step is in the range where neither truncation nor round-off dominates.

Two non-smooth laws meet at the equilibrium and central differences take their mean: the
asymmetric suspension damping (compression and rebound: the mean is ``suspension.C_s``, as the
linear model has it) and the valve's switch of metering edges at xv = 0 (both sides have the
same slope there). The common-mode chamber pressure P1 + P2 has no restoring term (a pole at
0 that neither input reaches and no output sees).

The closed loop of figure 3 is formed on the frequency grid from the plant's 3 × 2 response
(:func:`closed_loop_of_plant`), the same algebra for the linearisation and for the linear
design model, so the two can be compared pair by pair. Nothing here does I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..linear.controller import ControllerGains
from ..linear.param_set import FloatArray
from ..linear.rational import ComplexArray
from ..params import VehicleParams
from .commands import Command, Demands
from .vehicle import N_STATES, OUTPUTS, STATE_SCALE, NonlinearVehicle

__all__ = ["DEFAULT_STEP", "INPUTS", "PLANT_OUTPUTS", "RESPONSES", "StateSpace",
           "Linearisation", "LinearisedComparison", "state_space", "linearise",
           "plant_frequency_response", "closed_loop_of_plant", "pair_error",
           "compare_linearisation"]

DEFAULT_STEP = 1e-6
"""Central-difference step relative to each state's and input's size."""

INPUTS = ("delta_f", "theta_d")
"""Inputs of the linearised plant: front steer δf [rad], tilt demand θd [rad]."""

PLANT_OUTPUTS = ("a_y", "dF_z", "theta")
"""Outputs: lateral acceleration [m/s²], rear load transfer ΔFz = (Fzl − Fzr)/2 [N], tilt
θ [rad]."""

_AY, _LEFT, _RIGHT = (OUTPUTS.index(k) for k in ("a_y", "F_z_left", "F_z_right"))


@dataclass(frozen=True)
class StateSpace:
    """x' = A·x + B·u, y = C·x + D·u about the equilibrium (states of
    :class:`~tiltgain.nonlinear.vehicle.State`, inputs :data:`INPUTS`, outputs
    :data:`PLANT_OUTPUTS`; SI)."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray

    def response(self, freq_hz: npt.ArrayLike) -> ComplexArray:
        """C·(jωI − A)⁻¹·B + D on a frequency grid [Hz], shape (F, 3, 2)."""
        omega = 2.0 * np.pi * np.asarray(freq_hz, dtype=float).reshape(-1)
        eye = np.eye(self.A.shape[0])
        m = 1j * omega[:, None, None] * eye - self.A
        x = np.linalg.solve(m, np.broadcast_to(self.B, (omega.size, *self.B.shape)))
        return np.asarray(self.C @ x + self.D)

    def poles(self) -> npt.NDArray[np.complex128]:
        """Eigenvalues of A [1/s], sorted by real part then imaginary part."""
        p = np.linalg.eigvals(self.A)
        return np.asarray(p[np.lexsort((p.imag, p.real))], dtype=complex)


def _command(u: tuple[float, float]) -> Command:
    delta_f, theta_d = u

    def command(t: float, theta: float) -> Demands:
        return 0.0, 0.0, delta_f, delta_f, theta_d

    return command


def state_space(v: VehicleParams, speed: float, step: float = DEFAULT_STEP) -> StateSpace:
    """A, B, C, D of the non-linear model at ``speed`` [m/s] by central differences.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed [m/s] (held, as in the non-linear model).
    step : float
        Step relative to each state's size (and 1 rad for the inputs).

    Raises
    ------
    ValueError
        If the rest state is not an equilibrium (its derivative is not zero).
    """
    model = NonlinearVehicle(v, speed)
    y0 = model.initial_state()
    p_s = v.hydraulics.P_s
    scale = np.array([p_s if math.isnan(s) else s for s in STATE_SCALE])

    def evaluate(y: FloatArray, u: tuple[float, float]) -> tuple[FloatArray, FloatArray]:
        full = model.equations(_command(u))(0.0, [float(x) for x in y])
        out = full[N_STATES:]
        dfz = 0.5 * (out[_LEFT] - out[_RIGHT])
        return (np.array(full[:N_STATES]),
                np.array([out[_AY], dfz, float(y[4])]))

    f0, _ = evaluate(y0, (0.0, 0.0))
    if np.any(np.abs(f0) > 1e-9 * np.maximum(scale, 1.0)):
        raise ValueError("the rest state is not an equilibrium of the non-linear model")
    n = N_STATES
    A, C = np.empty((n, n)), np.empty((3, n))
    for j in range(n):
        h = step * scale[j]
        e = np.zeros(n)
        e[j] = h
        fp, gp = evaluate(y0 + e, (0.0, 0.0))
        fm, gm = evaluate(y0 - e, (0.0, 0.0))
        A[:, j], C[:, j] = (fp - fm) / (2 * h), (gp - gm) / (2 * h)
    B, D = np.empty((n, 2)), np.empty((3, 2))
    for j in range(2):
        up = [0.0, 0.0]
        um = [0.0, 0.0]
        up[j], um[j] = step, -step
        fp, gp = evaluate(y0, (up[0], up[1]))
        fm, gm = evaluate(y0, (um[0], um[1]))
        B[:, j], D[:, j] = (fp - fm) / (2 * step), (gp - gm) / (2 * step)
    return StateSpace(A, B, C, D)


def closed_loop_of_plant(plant: ComplexArray, gains: ControllerGains) -> ComplexArray:
    """ay/ayd, ΔFz/ayd and θ/ayd of the SDTC loop of figure 3 around a 3 × 2 plant.

    ``θd = Kθd·ayd`` and ``δf = Kδd·ayd − Kδθ·(θd − θ)`` with θ = P_θδ·δf + P_θθ·θd::

        δf/ayd = (Kδd − Kδθ·Kθd·(1 − P_θθ)) / (1 − Kδθ·P_θδ)

    Parameters
    ----------
    plant : ndarray
        Shape (F, 3, 2): outputs ay, ΔFz, θ per input δf, θd.
    gains : ControllerGains

    Returns
    -------
    ndarray
        Shape (F, 3).
    """
    k, kdd, ktd = gains.K_dtheta, gains.K_delta_d, gains.K_theta_d
    steer = (kdd - k * ktd * (1.0 - plant[:, 2, 1])) / (1.0 - k * plant[:, 2, 0])
    return np.asarray(plant[:, :, 0] * steer[:, None] + plant[:, :, 1] * ktd)


def plant_frequency_response(v: VehicleParams, speed: float, freq_hz: npt.ArrayLike,
                             ) -> ComplexArray:
    """The linear model's 3 × 2 plant (ay, ΔFz, θ per δf, θd) on a grid [Hz], shape (F, 3, 2):
    eqs 59-63 and the tilt servo of ``hydraulics.actuator``."""
    from ..linear.vehicle_system import plant_response, tilt_response, vehicle_blocks

    blocks = vehicle_blocks(v, float(speed))
    p = plant_response(blocks, freq_hz)
    t_theta, t_delta = tilt_response(blocks, freq_hz)
    out = np.empty((p.shape[0], 3, 2), dtype=complex)
    out[:, :2, :] = p
    out[:, 2, 0], out[:, 2, 1] = t_delta, t_theta
    return out


@dataclass(frozen=True)
class Linearisation:
    """The non-linear model linearised at one speed.

    Attributes
    ----------
    speed : float
        [m/s].
    system : StateSpace
        At the chosen step.
    step : float
        The relative step used.
    step_check : float
        Largest relative change of the plant's frequency response (every pair, every
        frequency of the check grid) when the step is doubled [1].
    """

    speed: float
    system: StateSpace
    step: float
    step_check: float


def linearise(v: VehicleParams, speed: float, freq_hz: npt.ArrayLike,
              step: float = DEFAULT_STEP) -> Linearisation:
    """Linearise at ``speed`` [m/s] and check the step on ``freq_hz`` [Hz] (at twice it)."""
    ss = state_space(v, speed, step)
    again = state_space(v, speed, 2.0 * step)
    a, b = ss.response(freq_hz), again.response(freq_hz)
    scale = np.max(np.abs(a), axis=0)                   # per pair, over the grid
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(b - a) / np.where(scale > 0, scale, 1.0)
    return Linearisation(float(speed), ss, float(step), float(np.max(rel)))


RESPONSES = ("ay/ayd", "dFz/ayd", "theta/theta_d")
"""The responses compared: the closed loop's ay/ayd [1] and ΔFz/ayd [N/(m/s²)] (SDTC at the
given gains) and the tilt servo θ/θd [1] (open loop, δf = 0)."""


@dataclass(frozen=True)
class LinearisedComparison:
    """The linearisation beside the linear design model at one speed.

    Attributes
    ----------
    linearisation : Linearisation
    freq_hz : ndarray
        Frequencies [Hz], shape (F,).
    gains : ControllerGains
        The SDTC gains of the closed loops (the design's law at its gain at this speed).
    actuator : str
        The design model's ``hydraulics.actuator``.
    non_linear, design, at_rest : ndarray
        Shape (F, 3): :data:`RESPONSES` of the linearised non-linear model, of the design
        model (the vehicle file's values and servo) and of the linear model with the
        non-linear model's gains at rest and the servo it reduces to
        (:func:`~.vehicle.linear_equivalent`: ``coupled`` for the loaded piston).
    plant_error : float
        Largest relative difference of the 3 × 2 plant between ``at_rest`` and the
        linearisation, over every pair and frequency (each pair scaled by its largest
        magnitude on the grid) [1].
    """

    linearisation: Linearisation
    freq_hz: FloatArray
    gains: ControllerGains
    actuator: str
    non_linear: ComplexArray
    design: ComplexArray
    at_rest: ComplexArray
    plant_error: float


def _responses(plant: ComplexArray, gains: ControllerGains) -> ComplexArray:
    loop = closed_loop_of_plant(plant, gains)
    return np.stack([loop[:, 0], loop[:, 1], plant[:, 2, 1]], axis=1)


def pair_error(model: ComplexArray, reference: ComplexArray) -> FloatArray:
    """Largest |model − reference| over the grid relative to the reference's largest
    magnitude, per pair (the leading axis is frequency)."""
    scale = np.max(np.abs(reference), axis=0)
    return np.asarray(np.max(np.abs(model - reference), axis=0)
                      / np.where(scale > 0, scale, 1.0))


def compare_linearisation(v: VehicleParams, speed: float, freq_hz: npt.ArrayLike,
                          gains: ControllerGains, step: float = DEFAULT_STEP,
                          ) -> LinearisedComparison:
    """Linearise at ``speed`` [m/s] and set the design model beside it on ``freq_hz`` [Hz]."""
    from .vehicle import linear_equivalent

    freq = np.asarray(freq_hz, dtype=float).reshape(-1)
    lin = linearise(v, speed, freq, step)
    nl = lin.system.response(freq)
    design = plant_frequency_response(v, speed, freq)
    rest = plant_frequency_response(linear_equivalent(v), speed, freq)
    return LinearisedComparison(
        linearisation=lin, freq_hz=freq, gains=gains, actuator=v.hydraulics.actuator,
        non_linear=_responses(nl, gains), design=_responses(design, gains),
        at_rest=_responses(rest, gains),
        plant_error=float(np.max(pair_error(rest.reshape(freq.size, 6),
                                            nl.reshape(freq.size, 6)))))
