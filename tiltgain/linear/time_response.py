"""Time responses of the linear model, for comparison with the non-linear one.

The linear model's transfer functions are known exactly at any frequency
(:func:`tiltgain.linear.vehicle_system.plant_response`, from the blocks' coefficients), so
the response to a sampled input from rest is computed by FFT: input spectrum times frequency
response, with zero padding (at least three times the record) so that the periodic
wrap-around of the FFT is negligible for the stable model. This avoids converting the
high-order transfer functions (up to order 30) to state space. Inputs are sampled uniformly
and start from rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..params import VehicleParams
from .controller import controller_gains, front_steer_per_demand
from .param_set import FloatArray
from .rational import ComplexArray
from .vehicle_system import plant_response, vehicle_blocks

__all__ = ["LinearTimeResponse", "padded_length", "linear_time_response"]


@dataclass(frozen=True)
class LinearTimeResponse:
    """Outputs of the linear model on the input's time axis.

    Attributes
    ----------
    t : ndarray
        Time [s].
    a_y : ndarray
        Lateral acceleration [m/s²].
    dF_z : ndarray
        Rear load transfer [N].
    theta : ndarray
        Cabin tilt [rad].
    """

    t: FloatArray
    a_y: FloatArray
    dF_z: FloatArray
    theta: FloatArray


def padded_length(n: int) -> int:
    """FFT length for n samples from rest: a power of two, at least 4·n."""
    size = 1
    while size < 4 * n:
        size *= 2
    return size


def linear_time_response(v: VehicleParams, speed: float, t: npt.ArrayLike,
                         delta_f: npt.ArrayLike | None = None,
                         theta_d: npt.ArrayLike | None = None,
                         a_yd: npt.ArrayLike | None = None, K_dtheta: float = 0.0,
                         law: str | None = None) -> LinearTimeResponse:
    """Response of the linear model from rest to sampled inputs.

    Give either the plant inputs ``delta_f`` [rad] and ``theta_d`` [rad] (eq 59, no controller;
    a missing one is zero), or ``a_yd`` [m/s²] with the SDTC gain ``K_dtheta`` [rad/rad] and
    the demand gains of the steer demand law ``law`` (eqs 58, 64).

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed [m/s].
    t : array_like
        Uniform sample times [s], starting at 0.

    Returns
    -------
    LinearTimeResponse
    """
    time = np.asarray(t, dtype=float)
    n = time.size
    dt = time[1] - time[0]
    size = padded_length(n)
    freq = np.fft.rfftfreq(size, dt)
    blocks = vehicle_blocks(v, speed)
    p = plant_response(blocks, freq)
    tilt = blocks.tilt.at(2.0 * np.pi * freq)
    tilt_steer = None if blocks.tilt_steer is None else blocks.tilt_steer.at(2.0 * np.pi * freq)
    if a_yd is not None:
        gains = controller_gains(v, speed, K_dtheta, law)
        u = np.fft.rfft(np.asarray(a_yd, dtype=float), size)
        steer = front_steer_per_demand(gains, tilt, tilt_steer) * u
        tilt_demand = gains.K_theta_d * u
    else:
        zero = np.zeros(n)
        steer = np.fft.rfft(zero if delta_f is None else np.asarray(delta_f, float), size)
        tilt_demand = np.fft.rfft(zero if theta_d is None else np.asarray(theta_d, float), size)

    def back(spectrum: ComplexArray) -> FloatArray:
        return np.asarray(np.fft.irfft(spectrum, size)[:n], dtype=float)

    return LinearTimeResponse(
        t=time,
        a_y=back(p[:, 0, 0] * steer + p[:, 0, 1] * tilt_demand),
        dF_z=back(p[:, 1, 0] * steer + p[:, 1, 1] * tilt_demand),
        theta=back(tilt * tilt_demand if tilt_steer is None
                   else tilt * tilt_demand + tilt_steer * steer))
