"""The non-linear time-domain model of the vehicle (paper sections 4, 5 and 7).

The same vehicle as the linear model (same file, same blocks), with what the linearisation
drops put back:

- tyre saturation: Magic Formula front tyre with camber thrust, similarity-method rear tyres each
  on its own load (:mod:`tiltgain.nonlinear.tyres`), transient slip with the relaxation lengths;
- kinematics: slip angles by the non-linear eqs 9-10, the front force resolved through δf,
  large tilt and roll angles (sin/cos in the gravity and lever-arm terms);
- hydraulics: orifice flow with supply pressure, spool saturation, chamber volumes and oil
  compressibility (:mod:`tiltgain.nonlinear.hydraulics`), piston mass and damping; the piston
  carries the cabin (``nonlinear.actuator_load: cabin``), which the linear model neglects;
- suspension: separate compression and rebound damping, a heave degree of freedom of the rear
  module (which takes up the unequal damper forces), and a rear wheel that lifts when its load
  would become negative (the load is held at zero and the lift is recorded); the run stops
  when the rear module rolls past its static stability angle atan(T/(2·hr)) on the outer
  wheel: the vehicle has rolled over.

It keeps the paper's simplifications of the cabin and roll equations (21 and 34): the side
forces in the moment balances are distributed as in eqs 24-25, the cabin and rear-module
inertias are decoupled as in eqs 21 and 34, the front load is static, the rear steer is
Kδr·θ and the forward speed is held. At small amplitude, with the unloaded actuator, it reduces
to the linear model with the tyre and valve gains it has at rest (:func:`linear_equivalent`);
``tests/test_nonlinear.py`` shows the error falling with the amplitude.

State vector: v [m/s], r [rad/s], α'f, α'r [rad], θ [rad], θ' [rad/s], P1, P2 [Pa],
φ [rad], φ' [rad/s], zh [m] (rear heave, down), zh' [m/s].

The equations are written once, in :func:`~tiltgain.nonlinear.equations.vehicle_rates`: a
function over plain floats and tuples that gives the state derivative and the algebraic
outputs together (numpy's per-call overhead would cost more than the arithmetic of twelve
states), with the constants
:meth:`NonlinearVehicle.constants` computes once. :func:`simulate` integrates it with
:mod:`tiltgain.nonlinear.integrator` in Python, or compiled with numba
(:mod:`tiltgain.nonlinear.compiled`, the same function, the same results bit for bit). The
implementation it replaced (commit eb404fb) is kept, for tests and benchmarks only, in
:mod:`tiltgain.nonlinear.reference`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from ..argument_rules import one_speed
from ..errors import ConfigError, SolverError, TimeLimitError
from ..linear.cabin_moment import gravity_tilt_stiffness, tilt_geometry
from ..linear.controller import ControllerGains
from ..linear.lateral_dynamics import relaxation_lengths
from ..linear.suspension import bearing_reaction_mass, rear_cog_above_bearing
from ..params import VehicleParams
from ..units import ms_to_kmh
from .commands import Command, Demands, open_loop_command, sdtc_command
from .equations import CONSTANTS, Constants, Rates, vehicle_rates
from .hydraulics import chambers, null_flow_gain, valve
from .integrator import Fun, IntegrationError, Record, Segment, integrate
from .trajectory import Trajectory
from .tyres import front_tyre, rear_cornering_stiffness, rear_stiffness_scale, rear_tyre

__all__ = ["State", "N_STATES", "OUTPUTS", "CONSTANTS", "Demands", "Command", "sdtc_command",
           "open_loop_command", "NonlinearVehicle", "vehicle_rates", "simulate",
           "linear_equivalent"]


class State:
    """Indices of the state vector (see the module docstring for the units)."""

    V = 0            # lateral velocity v [m/s]
    R = 1            # yaw rate r [rad/s]
    ALPHA_F = 2      # front transient slip α'f [rad]
    ALPHA_R = 3      # rear transient slip α'r [rad]
    THETA = 4        # cabin tilt θ [rad]
    THETA_RATE = 5   # θ' [rad/s]
    P1 = 6           # chamber pressure P1 [Pa]
    P2 = 7           # chamber pressure P2 [Pa]
    PHI = 8          # rear-module roll φ [rad]
    PHI_RATE = 9     # φ' [rad/s]
    HEAVE = 10       # rear heave zh, down [m]
    HEAVE_RATE = 11  # zh' [m/s]


N_STATES = 12

OUTPUTS = ("delta_w", "a_yd", "delta_d", "delta_f", "theta_d", "a_y", "F_z_left",
           "F_z_right", "F_z_left_free", "F_z_right_free", "x_v", "dP_L", "power", "Q_s", "M_x")
"""The algebraic outputs :meth:`NonlinearVehicle.equations` gives after the 12 derivatives:
the demands (:class:`Demands`), ay [m/s²], rear loads clipped and free [N], spool xv [1],
ΔPL [Pa], actuator power [W], supply flow [m³/s] and the cabin's roll moment Mx [N·m]."""

STATE_SCALE = (1.0, 1.0, 0.1, 0.1, 1.0, 1.0, math.nan, math.nan, 0.1, 1.0, 0.01, 0.1)
"""Size of each state for the absolute tolerance, ``nonlinear.rtol·1e-3·scale`` (the
pressures' is the supply pressure)."""


class NonlinearVehicle:
    """Equations of motion at one forward speed, with every constant precomputed.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed u [m/s], held constant.
    """

    def __init__(self, v: VehicleParams, speed: float):
        self.params = v
        self.speed = one_speed(speed)
        lat, cab, sus = v.lateral, v.cabin, v.suspension
        g = v.model.g
        geo = tilt_geometry(v)
        bm_l = lat.b * lat.m / lat.L
        self.g = g
        self.front_load = bm_l * g                                  # static, eq 24 share
        self.rear_load = lat.a * lat.m * g / (2.0 * lat.L)          # per rear tyre
        self.k_gravity = gravity_tilt_stiffness(v)                  # [N·m/rad], eq 31
        self.k_gravity_roll = self.k_gravity                        # eq 34's last term
        self.arm_cabin = cab.m_c * geo.z_c_theta                    # ay lever arms of eq 32
        self.arm_front = bm_l * geo.z_theta
        self.rz = bearing_reaction_mass(v)                          # bearing reaction / g
        self.h_rt = rear_cog_above_bearing(v)
        self.rear_arm = lat.a / lat.L * lat.m * cab.h_r
        self.roll_inertia = sus.I_r + sus.I_c
        mean = sus.C_s
        ratio = v.nonlinear.rebound_ratio
        self.c_compression = 2.0 * mean / (1.0 + ratio)
        self.c_rebound = ratio * self.c_compression
        self.rear_scale = rear_stiffness_scale(v.rear_tyre, self.rear_load, lat.C_alpha_r)
        self.heave_mass = 2.0 * self.rear_load / g    # what the rear suspension carries
        self.roll_over_angle = math.atan(0.5 * cab.T / cab.h_r)
        self.loaded = v.nonlinear.actuator_load == "cabin"
        self.transition = v.nonlinear.orifice_transition

    # ----------------------------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """At rest, straight ahead: chambers at half the supply pressure."""
        y = np.zeros(N_STATES)
        y[State.P1] = y[State.P2] = 0.5 * self.params.hydraulics.P_s
        return y

    def absolute_tolerance(self) -> list[float]:
        """``nonlinear.rtol·1e-3`` times the size of each state (:data:`STATE_SCALE`)."""
        p_s = self.params.hydraulics.P_s
        rtol = self.params.nonlinear.rtol
        return [rtol * 1e-3 * (p_s if math.isnan(s) else s) for s in STATE_SCALE]

    def constants(self) -> Constants:
        """Everything :func:`vehicle_rates` needs besides the state and the demands, computed
        once: the scalar constants (:data:`CONSTANTS` names them, in order), then the laws of
        the front tyre, a rear tyre, the valve and the chambers."""
        p = self.params
        lat, hyd, sus = p.lateral, p.hydraulics, p.suspension
        u = self.speed
        sigma_f, sigma_r = relaxation_lengths(lat)             # lateral.tyre_lag
        lag_f = u / sigma_f if sigma_f > 0 else 0.0            # u/σ of eq 18 [1/s]
        lag_r = u / sigma_r if sigma_r > 0 else 0.0
        scalars = (u, lat.a, lat.b, lat.m, lat.I_z, lat.K_delta_r, lag_f, lag_r,
                   hyd.K_xv, hyd.A_p, hyd.B_p, hyd.b_theta, hyd.M_t, sus.I_c, sus.K_s,
                   sus.K_r_phi, sus.I_c + hyd.M_t / hyd.b_theta ** 2, 0.5 * p.cabin.T,
                   self.rear_load, self.front_load, 2.0 * self.rear_load, self.c_compression,
                   self.c_rebound, self.k_gravity, self.arm_cabin, self.arm_front,
                   self.k_gravity_roll, self.rz * self.g * self.h_rt,
                   self.rz * self.h_rt - self.rear_arm, self.roll_inertia, self.heave_mass,
                   1.0 if self.loaded else 0.0)
        return (scalars, front_tyre(p.front_tyre), rear_tyre(p.rear_tyre, self.rear_scale),
                valve(hyd, self.transition), chambers(hyd))

    def equations(self, command: Command) -> Fun:
        """The equations of motion under a control law.

        Returns
        -------
        callable
            ``f(t, y) -> tuple``: the 12 state derivatives, then the outputs named by
            :data:`OUTPUTS`, at time t [s] and state y (:func:`vehicle_rates`).
        """
        k, front, rear, valve_law, chamber_law = self.constants()

        def f(t: float, y: Sequence[float]) -> Rates:
            return vehicle_rates(y, command(t, y[4]), k, front, rear, valve_law, chamber_law)

        return f

    def evaluate(self, t: float, y: Sequence[float], command: Command,
                 ) -> tuple[list[float], dict[str, float]]:
        """State derivative and every algebraic quantity at (t, y) (:meth:`equations` once).

        Returns
        -------
        dy : list of float
        out : dict
            :data:`OUTPUTS` by name.
        """
        full = self.equations(command)(t, [float(x) for x in y])
        return list(full[:N_STATES]), dict(zip(OUTPUTS, full[N_STATES:], strict=True))



class _Samples:
    """Collects the samples of a run into arrays, a block at a time."""

    BLOCK = 4096

    def __init__(self, n: int):
        self.states = np.empty((n, N_STATES))
        self.outputs = np.empty((n, len(OUTPUTS)))
        self.count = 0
        self._y: list[list[float]] = []
        self._f: list[Sequence[float]] = []

    def __call__(self, y: list[float], f: Sequence[float]) -> None:
        self._y.append(y)
        self._f.append(f)
        if len(self._y) == self.BLOCK:
            self.flush()

    def extend(self, states: np.ndarray, rates: np.ndarray) -> None:
        """Samples given as arrays: states (m, 12) and the right-hand side there (m, 27)."""
        self.flush()
        k, end = self.count, self.count + len(states)
        self.states[k:end] = states
        self.outputs[k:end] = rates[:, N_STATES:]
        self.count = end

    def repeat(self, y: Sequence[float], f: Sequence[float], count: int) -> None:
        """The same sample ``count`` times (the vehicle at rest)."""
        if count > 0:
            self.flush()
            k, end = self.count, self.count + count
            self.states[k:end] = y
            self.outputs[k:end] = f[N_STATES:]
            self.count = end

    def flush(self) -> None:
        if self._y:
            k, end = self.count, self.count + len(self._y)
            self.states[k:end] = self._y
            self.outputs[k:end] = np.array(self._f)[:, N_STATES:]
            self.count = end
            self._y, self._f = [], []


def simulate(v: VehicleParams, speed: float, command: Command, duration: float,
             breakpoints: Sequence[float] = (), label: str = "",
             gains: ControllerGains | None = None, context: str = "",
             time_limit: float | None = None, rest_until: float = 0.0,
             engine: str = "python") -> Trajectory:
    """Integrate the non-linear model from rest.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed [m/s].
    command : Command
        The control law, e.g. :func:`sdtc_command`.
    duration : float
        Length of the run [s].
    breakpoints : sequence of float
        Times where the command jumps or kinks; the integrator restarts there.
    label : str
        Name of the run, e.g. the gain.
    gains : ControllerGains, optional
        Recorded in the trajectory (zeros for open-loop commands).
    context : str
        What is being run, for error messages (e.g. the vehicle and manoeuvre files).
    time_limit : float, optional
        Longest wall-clock time of the integration [s]; default
        :data:`~tiltgain.nonlinear.limits.TIME_LIMIT_S`.
    rest_until : float
        The caller's word that the command gives the same demands at every time before this
        one [s] (a manoeuvre that has not started; should be a breakpoint). If the state
        derivative at rest is exactly zero then, the vehicle stays exactly at rest until that
        time and those segments are filled in without integrating them: the same samples as
        integrating them (every stage derivative would be zero), without the cost.
    engine : {"python", "compiled"}
        Integrate in Python (:mod:`tiltgain.nonlinear.integrator`) or compiled
        (:mod:`tiltgain.nonlinear.compiled`: needs numba and an SDTC command driven by a
        manoeuvre's signal); the trajectories are the same, bit for bit.

    Returns
    -------
    Trajectory
        Sampled at ``nonlinear.sample_rate`` from the integrator's continuous extension
        (:func:`~tiltgain.nonlinear.integrator.integrate`).

    Raises
    ------
    ConfigError
        If the run is too large (:func:`~tiltgain.nonlinear.limits.check_run`), or naming
        ``engine`` (unknown, or ``compiled`` for a command it cannot run).
    SolverError
        If the integrator fails, a state becomes non-finite, or the integration takes longer
        than ``time_limit`` (TimeLimitError); the message names ``context``, speed and gain.
    """
    import time

    from .limits import TIME_LIMIT_S, check_run

    opts = v.nonlinear
    check_run(opts, duration, source=context or "simulate")
    model = NonlinearVehicle(v, speed)
    fun, segment = _integration(model, command, engine)
    limit = TIME_LIMIT_S if time_limit is None else float(time_limit)
    deadline = time.monotonic() + limit
    where = ", ".join(x for x in (context, f"{ms_to_kmh(speed):g} km/h", label) if x)
    n = int(round(duration * opts.sample_rate)) + 1
    t_out = np.linspace(0.0, duration, n)
    times = t_out.tolist()
    edges = sorted({0.0, float(duration), *(float(b) for b in breakpoints
                                             if 0.0 < b < duration)})
    atol = model.absolute_tolerance()
    samples = _Samples(n)
    y = model.initial_state().tolist()
    f = fun(0.0, y)
    samples(y, f)
    k = 1                                     # the next sample to take
    stop = None
    at_rest = not any(f[:N_STATES])           # exactly zero: an equilibrium
    for t0, t1 in zip(edges[:-1], edges[1:], strict=True):
        j = k
        while j < n and times[j] < t1:
            j += 1
        at_rest = at_rest and t1 <= rest_until
        try:
            if at_rest:                       # not started yet: nothing moves
                samples.repeat(y, f, j - k)
            else:
                seg = segment(t0, y, t1, times[k:j], samples, opts.rtol, atol,
                              opts.max_step, deadline=deadline, f0=f)
                if seg.event_at is not None:  # rolled over: the run ends here
                    stop = seg.event_at
                    break
                y = seg.y
            k = j
            f = fun(t1, y)                    # the demand from t1 on (right-continuous)
        except IntegrationError as exc:
            raise (TimeLimitError if exc.reason == "time" else SolverError)(
                _failure(exc, where, t0, t1, duration, limit, opts)) from None
        except (ValueError, ArithmeticError) as exc:
            raise SolverError(f"{where}: the integrator failed between {t0:g} and {t1:g} s "
                              f"({type(exc).__name__}: {str(exc)[:120]})") from None
        if k < n and times[k] == t1:
            samples(y, f)
            k += 1
    samples.flush()
    count = samples.count
    return _trajectory(model, t_out[:count], samples.states[:count],
                       samples.outputs[:count], label, gains, stop)


def _integration(model: NonlinearVehicle, command: Command, engine: str,
                 ) -> tuple[Fun, Callable[..., Segment]]:
    """The right-hand side and the segment integrator of ``engine``, both with the roll-over
    event (``|φ|`` reaching the roll-over angle ends the run)."""
    if engine == "compiled":
        from .commands import SdtcCommand
        from .compiled import CompiledEquations

        if not isinstance(command, SdtcCommand) or command.signal is None:
            raise ConfigError("engine", "", "compiled runs the SDTC controller driven by a "
                                            "manoeuvre's signal (sdtc_command); this command "
                                            "runs only with engine='python'")
        compiled = CompiledEquations(model, command)
        return compiled, compiled.integrate
    if engine != "python":
        raise ConfigError("engine", "", f"must be 'python' or 'compiled', got {engine!r:.40}")
    fun = model.equations(command)
    angle = model.roll_over_angle

    def rolled_over(y: list[float]) -> float:
        return angle - abs(y[State.PHI])

    def segment(t0: float, y0: Sequence[float], t_end: float, samples: Sequence[float],
                record: Record, rtol: float, atol: Sequence[float], max_step: float,
                deadline: float | None = None, f0: Sequence[float] | None = None) -> Segment:
        return integrate(fun, t0, y0, t_end, samples, record, rtol, atol, max_step,
                         event=rolled_over, deadline=deadline, f0=f0)

    return fun, segment


def _failure(exc: IntegrationError, where: str, t0: float, t1: float, duration: float,
             limit: float, opts: object) -> str:
    step = f"nonlinear.max_step = {opts.max_step:g} s"  # type: ignore[attr-defined]
    rtol = f"nonlinear.rtol = {opts.rtol:g}"  # type: ignore[attr-defined]
    if exc.reason == "time":
        return (f"{where}: the integration took longer than {limit:g} s (wall clock) and was "
                f"stopped at t = {exc.t:.4g} s of {duration:g} s; the model is too stiff for "
                f"{step} and {rtol}, or the run is too long")
    if exc.reason == "non-finite":
        return (f"{where}: the non-linear model gave a non-finite state derivative at "
                f"t = {exc.t:.4g} s (the vehicle file's values drive it out of range)")
    return (f"{where}: the non-linear model failed to integrate between {t0:g} and {t1:g} s: "
            f"the step size fell below the resolution of t at t = {exc.t:.4g} s ({step}, "
            f"{rtol})")


def _trajectory(model: NonlinearVehicle, t: np.ndarray, states: np.ndarray,
                outputs: np.ndarray, label: str, gains: ControllerGains | None,
                rolled_over_at: float | None) -> Trajectory:
    series = {name: outputs[:, i].copy() for i, name in enumerate(OUTPUTS) if name != "M_x"}
    return Trajectory(label=label, gains=gains or ControllerGains(0.0, 0.0, 0.0),
                      speed=model.speed, supply_pressure=model.params.hydraulics.P_s,
                      rolled_over_at=rolled_over_at, t=t.copy(),
                      theta=states[:, State.THETA].copy(), phi=states[:, State.PHI].copy(),
                      F_z_front=np.full(len(t), model.front_load),
                      dF_z=0.5 * (series["F_z_left"] - series["F_z_right"]), **series)


def linear_equivalent(v: VehicleParams) -> VehicleParams:
    """The linear model's parameters as the non-linear model has them at rest.

    Front tyre: Cαf = C_alpha·Fzf and Cθf = C_gamma·Fzf at the static front load; rear:
    Cαr = Cα(Fz) of eq 75 at the static rear load (equal to the file's under
    ``rear_tyre.stiffness: table-1``); valve: Kq = the orifice's flow gain at the null. The
    servo is ``coupled`` (eqs 54-55 with the cabin's moment of eq 33 on the piston) when the
    piston carries the cabin (``nonlinear.actuator_load: cabin``), else ``full`` (eq 56, the
    piston alone). Rear camber thrust has no place in
    the linear model, so compare with ``rear_tyre.C_gamma = 0``.
    """
    model = NonlinearVehicle(v, 1.0)
    actuator = "coupled" if model.loaded else "full"
    lat = dataclasses.replace(
        v.lateral,
        C_alpha_f=v.front_tyre.C_alpha * model.front_load,
        C_theta_f=v.front_tyre.C_gamma * model.front_load,
        C_alpha_r=rear_cornering_stiffness(v.rear_tyre, model.rear_load, model.rear_scale))
    hyd = dataclasses.replace(v.hydraulics, actuator=actuator,
                              K_q=null_flow_gain(v.hydraulics, v.nonlinear.orifice_transition))
    return dataclasses.replace(v, lateral=lat, hydraulics=hyd)
