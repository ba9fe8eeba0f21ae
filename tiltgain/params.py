"""Typed, validated vehicle parameters and run settings, in SI units.

The vehicle file (``configs/*.yaml``) mirrors these dataclasses section by section and key by
key; :mod:`tiltgain.io.inputs.vehicle_file` reads it, checks every value against the metadata
declared here and builds the objects. Nothing in this module does I/O.

Each field's metadata gives

``unit``
    the unit the vehicle file spells beside the number (SI; ``km/h``, ``Hz`` and ``dB`` too);
``symbol``, ``doc``
    the paper's symbol; the meaning, with the paper's equation or table;
``bound``
    a :class:`Bound` the value must satisfy, in general a plausible range (:func:`between`):
    wide enough for any real narrow tilting vehicle, narrow enough that the numerics stay
    finite. The ranges are assumptions of this tool, listed in ``docs/vehicle-file.md``;
``default`` (a key newer than the vehicle files written before it: rare)
    the value a file without the key gets, recorded as an assumption (``default_reason``).

Symbols and equations: Berote, Darling & Plummer (2011), the paper in ``../shared/paper/``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, overload

from .choices import (  # the vocabularies the parameters are checked against
    ACTUATOR_LOADS,
    ACTUATOR_MODELS,
    CRITERIA,
    INFEASIBLE_POLICIES,
    REAR_STIFFNESS_SOURCES,
    STEER_DEMAND_LAWS,
    TYRE_LAG_READINGS,
)
from .units import kmh_to_ms

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt


@dataclass(frozen=True)
class Bound:
    """The interval a value must lie in; each end open, closed or absent (infinite).

    Attributes
    ----------
    low, high : float
        The ends of the interval (``-inf``/``inf`` for none).
    low_open, high_open : bool
        True when the end itself is excluded.
    text : str
        How a message states the bound, e.g. ``"> 0"``.
    """

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    text: str = "finite"
    zero: bool = False
    """True when 0 is allowed besides the interval (0 meaning "absent": no tyre lag)."""

    def contains(self, x: float) -> bool:
        """True when ``x`` is finite and inside the interval (or 0, where that is allowed)."""
        above = x > self.low if self.low_open else x >= self.low
        below = x < self.high if self.high_open else x <= self.high
        return math.isfinite(x) and ((self.zero and x == 0) or (above and below))

    def spans(self, lo: float, hi: float) -> bool:
        """True when every value from ``lo`` to ``hi`` is inside (none between 0 and it)."""
        inner = replace(self, zero=False)
        return (lo == hi and self.contains(lo)) or (inner.contains(lo) and inner.contains(hi))

    def violation(self, x: float, unit: str = "") -> str | None:
        """What is wrong with ``x`` (``unit`` is shown after it), or None when it is inside."""
        shown = f"{x:.6g} {unit}".rstrip()
        if not math.isfinite(x):
            return f"must be a finite number, got {shown}"
        if self.contains(x):
            return None
        ranged = unit and self.text.startswith(("in ", "0 or in "))
        text = f"{self.text} {unit}" if ranged else self.text
        if self.text.startswith("|x|"):
            return f"must satisfy {text}, got {shown}"
        return f"must be {text}, got {shown}"


def between(low: float, high: float, low_open: bool = False, high_open: bool = False,
            zero: bool = False) -> Bound:
    """The plausible range ``[low, high]`` (ends open where asked), e.g. ``in [0.05, 10]``;
    with ``zero``, 0 too (``0 or in [0.001, 5]``: 0 means absent, and the smallest value that
    is not 0 stays far from the subnormals).

    Every parameter has one: wide enough for any real narrow tilting vehicle, narrow enough
    that the numerics stay finite (no subnormal or near-overflow values reach the models).
    """
    text = (f"in {'(' if low_open else '['}{_num(low)}, {_num(high)}"
            f"{')' if high_open else ']'}")
    return Bound(low=low, high=high, low_open=low_open, high_open=high_open,
                 text=f"0 or {text}" if zero else text, zero=zero)


def _num(x: float) -> str:
    """``1e6`` rather than ``1e+06``; ``1e4`` rather than ``10000``."""
    if x == 0 or 1e-3 <= abs(x) < 1e4:
        return f"{x:g}"
    mantissa, exponent = f"{x:e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


SPEED_RANGE_KMH = (1.0, 400.0)
"""Speeds a sweep, a Bode plot or a simulation may ask for [km/h] (an assumption of this tool:
walking pace to well beyond any narrow vehicle's top speed)."""
MAX_SPEEDS, MAX_FREQUENCIES, BAND_RANGE_HZ = 1000, 100_000, (1e-4, 1e3)
"""Most speeds in one sweep; most points of a frequency grid (a sweep's or a Bode plot's);
the frequencies a criterion band or a Bode plot may span [Hz]."""
DURATION_RANGE, FREQUENCY_RANGE = between(0.01, 600), between(0.001, 50)
"""Length of a run or chirp [s], sine and chirp frequencies [Hz]: assumed plausible ranges of a
manoeuvre (docs/manoeuvres.md), read by manoeuvre files and a model comparison's chirps."""


POSITIVE = Bound(low=0.0, low_open=True, text="> 0")
"""Any number > 0 (the default of a field that declares no range)."""


@overload
def forward_speed(speed: float, name: str = "speed") -> float: ...
@overload
def forward_speed(speed: npt.ArrayLike, name: str = "speed") -> npt.NDArray[np.float64]: ...
def forward_speed(speed: npt.ArrayLike, name: str = "speed") -> float | npt.NDArray[np.float64]:
    """Forward speed u [m/s], checked: the models hold a forward speed u > 0 (u divides the
    slip angles of eqs 9-10, the tyre lags τ = σ/u of eq 18 and the kinematic demand gain
    L/u² of eq 6; at u = 0 they are 0/0).

    The one rule of the linear and the non-linear model's entry points. A number gives a
    float; an array (or a sequence) the array of floats of its shape, checked element by
    element without a loop.

    Parameters
    ----------
    speed : float or array_like
        Forward speed(s) [m/s].
    name : str
        What the error names.

    Raises
    ------
    ConfigError
        Naming ``name`` and the first value that is not a finite number > 0.
    """
    from .errors import ConfigError

    if isinstance(speed, (int, float)):
        u = float(speed)
        if not (math.isfinite(u) and u > 0):
            raise ConfigError(name, "", f"must be a finite forward speed > 0 m/s, got {u:g}")
        return u
    import numpy as np

    try:
        values = np.asarray(speed, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(name, "", "must be a finite forward speed > 0 m/s, got "
                                    f"{str(speed)[:40]!r}") from None
    bad = ~(np.isfinite(values) & (values > 0))
    if np.any(bad):
        k = int(np.flatnonzero(bad.reshape(-1))[0])
        where = "" if values.size == 1 else f" (speed {k + 1} of {values.size})"
        raise ConfigError(name, "", f"must be a finite forward speed > 0 m/s, got "
                                    f"{float(values.reshape(-1)[k]):g}{where}")
    return values


def abs_below(limit: float) -> Bound:
    """The bound ``|x| < limit``."""
    return Bound(low=-limit, high=limit, low_open=True, high_open=True,
                 text=f"|x| < {limit:g}")


def _q(unit: str, symbol: str, doc: str, bound: Bound = POSITIVE) -> Any:
    """Declare a physical quantity field (see the module docstring for the metadata).

    Returns a :class:`dataclasses.Field`, typed ``Any`` like :func:`dataclasses.field` so that
    ``a: float = _q(...)`` type-checks."""
    return field(metadata={"kind": "quantity", "unit": unit, "symbol": symbol, "doc": doc,
                           "bound": bound})


def _choice(options: tuple[str, ...], doc: str) -> Any:
    return field(metadata={"kind": "choice", "options": options, "doc": doc})


def _n(symbol: str, doc: str, bound: Bound = POSITIVE) -> Any:
    """Declare a dimensionless number (written without a unit)."""
    return field(metadata={"kind": "number", "symbol": symbol, "doc": doc, "bound": bound})


@dataclass(frozen=True)
class LateralParams:
    """Bicycle model with tyre relaxation, paper section 3.1 (eqs 7-19, Table 1)."""

    a: float = _q("m", "a", "distance from the vehicle CoG to the front axle", between(0.05, 10))
    b: float = _q("m", "b", "distance from the vehicle CoG to the rear axle", between(0.05, 10))
    C_alpha_f: float = _q("N/rad", "Cαf", "front tyre slip (cornering) stiffness",
                          between(100, 1e6))
    C_alpha_r: float = _q("N/rad", "Cαr", "rear tyre slip stiffness, per tyre (eq 7 uses 2·Cαr)",
                          between(100, 1e6))
    C_theta_f: float = _q("N/rad", "Cθf", "front tyre camber stiffness (camber = tilt θ)",
                          between(0, 1e6))
    I_z: float = _q("kg*m^2", "Iz", "yaw inertia of the vehicle about its CoG", between(1, 1e5))
    K_delta_r: float = _q("rad/rad", "Kδr", "rear steer coefficient, δr = Kδr·θ (eq 11)",
                          between(-2, 2))
    L: float = _q("m", "L", "wheelbase", between(0.1, 20))
    m: float = _q("kg", "m", "total vehicle mass", between(10, 1e4))
    sigma_f: float = _q("m", "σf", "front tyre relaxation length (eqs 16, 18); 0 = no lag",
                        between(0.001, 5, zero=True))
    sigma_r: float = _q("m", "σr", "rear tyre relaxation length (eqs 17, 18); 0 = no lag",
                        between(0.001, 5, zero=True))
    tyre_lag: str = _choice(TYRE_LAG_READINGS,
                            "which axles' slip forces have the relaxation lag of eq 18: "
                            "'both-axles' reads eqs 16-17 (G1, G2 fourth order); 'front-only' "
                            "and 'rear-only' read the paper's \"third order transfer functions "
                            "G1 and G2\" (the other axle's σ is not used)")


@dataclass(frozen=True)
class CabinParams:
    """Kinematics of the inclined tilt axis and the cabin, paper section 3.2 (eqs 20-33)."""

    a_c: float = _q("m", "ac", "longitudinal distance of the cabin CoG behind the front axle "
                    "(figure 7; enters only eq 28, which linearises to zc = hc)",
                    between(0.001, 20))
    a_theta: float = _q("m", "aθ", "longitudinal distance of the tilt bearing behind the front "
                        "axle (figure 7; enters only eq 28)", between(0.001, 20))
    h_c: float = _q("m", "hc", "height of the cabin CoG above the ground", between(0.01, 5))
    h_r: float = _q("m", "hr", "height of the rear module CoG above the ground", between(0.01, 5))
    h_theta: float = _q("m", "hθ", "height of the tilt bearing above the ground", between(0.01, 5))
    l: float = _q("m", "l",  # noqa: E741 - the paper's symbol
                  "distance from the tilt bearing to the front contact patch (eq 26)",
                  between(0.01, 20))
    l_c: float = _q("m", "lc", "distance along the tilt axis from the bearing to the cabin CoG "
                    "(figure 7, eq 27)", between(0, 5))
    m_c: float = _q("kg", "mc", "cabin mass (includes driver and front wheel assembly)",
                    between(1, 1e4))
    m_r: float = _q("kg", "mr", "rear module mass", between(1, 1e4))
    T: float = _q("m", "T", "rear track", between(0.1, 5))
    xi: float = _q("rad", "ξ", "inclination of the tilt axis, rising towards the front",
                   abs_below(0.5))


@dataclass(frozen=True)
class SuspensionParams:
    """Rear-module roll on its suspension, paper section 3.3 (eqs 34-36)."""

    C_s: float = _q("N*s/m", "Cs", "rear suspension damping coefficient, per side", between(1, 1e6))
    I_c: float = _q("kg*m^2", "Ic", "roll inertia of the cabin about its CoG", between(0.01, 1e4))
    I_r: float = _q("kg*m^2", "Ir", "roll inertia of the rear module about its CoG",
                    between(0.01, 1e4))
    K_s: float = _q("N/m", "Ks", "rear suspension spring stiffness, per side", between(100, 1e7))
    K_r_phi: float = _q("N*m/rad", "Krφ", "roll-bar stiffness (0 if the vehicle has none)",
                        between(0, 1e7))


@dataclass(frozen=True)
class HydraulicParams:
    """Valve and tilt actuator, paper section 3.4 (eqs 37-57)."""

    A_p: float = _q("m^2", "Ap", "actuator piston area", between(1e-6, 0.1))
    b_theta: float = _q("rad/m", "bθ", "actuator tilt/displacement ratio, θ = bθ·xp",
                        between(0.1, 1000))
    B_p: float = _q("N*s/m", "Bp", "viscous damping of the actuator", between(0, 1e6))
    C_e: float = _q("m^3/(s*Pa^0.5)", "Ce", "valve coefficient (eq 41); used by the "
                    "non-linear valve model", between(1e-9, 1e-5))
    K_q: float = _q("m^3/s", "Kq", "valve flow gain at the operating point (eq 39), per unit "
                    "spool opening", between(1e-7, 1))
    K_c: float = _q("m^3/(s*Pa)", "Kc", "valve pressure gain at the operating point (eq 40); "
                    "negative in the paper's sign convention QL = Kq·xv + Kc·ΔPL",
                    between(-1e-10, 0))
    M_t: float = _q("kg", "Mt", "actuator piston mass", between(0.01, 1000))
    P_s: float = _q("Pa", "Ps", "supply pressure", between(1e5, 1e9))
    V_t: float = _q("m^3", "Vt", "total fluid volume in the hydraulic system", between(1e-5, 0.1))
    beta_e: float = _q("Pa", "βe", "effective bulk modulus of the hydraulic system",
                       between(1e7, 5e9))
    K_xv: float = _q("1/rad", "Kxv", "spool displacement gain: xv = Kxv·(θd − θ), xv as a "
                     "fraction of full opening (figure 11)", between(0.01, 100))
    actuator: str = _choice(ACTUATOR_MODELS,
                            "tilt servo model of the linear design: 'first-order' is G9a = "
                            "1/(1+τs) of eq 57 (the paper's design model); 'second-order' is "
                            "eq 56 with the cabin inertia reflected onto the piston (Mt + "
                            "Ic·bθ²); 'coupled' is eqs 54-55 with the piston load of eq 33, "
                            "F_L = −bθ·Mx (θ then depends on ay and ay on δf); 'full' is eq 56 "
                            "as printed, the piston alone (Mt), unloaded")


@dataclass(frozen=True)
class ControllerParams:
    """The SDTC demand laws, paper section 2 (eqs 5-6) and section 3.5 (eq 58)."""

    K_theta: float = _q("rad", "Kθ", "tilt demand gain, θd = Kθ·ayd/g (eq 6)", between(0.01, 10))
    R_w: float = _q("rad/rad", "Rw", "steering ratio, road-wheel angle per steering-wheel "
                    "angle (eq 5)", between(0.001, 1))
    steer_demand: str = _choice(STEER_DEMAND_LAWS,
                                "steer demand law: 'kinematic' is eq 6, δd = L·ayd/V²; "
                                "'compensated' chooses δd so that the steady-state ay equals ayd")


@dataclass(frozen=True)
class ModelOptions:
    """Model constants."""

    g: float = _q("m/s^2", "g", "gravitational acceleration", between(1, 100))


@dataclass(frozen=True)
class FrontTyreParams:
    """Front motorcycle tyre, simplified Magic Formula, paper section 4.1 (eqs 65-71, Table 3).

    ``Fy = D·sin(C·atan(B·(α' + SH))) + SV`` with ``C = d8``, ``D = d4·Fz/(1 + d7·γ²)``,
    ``B = Cα/(C·D)``, ``SH = Cγ·γ/Cα − SV/Cα``, ``SV = d6·Fz·γ``; Cα and Cγ proportional to Fz.
    """

    C_alpha: float = _q("1/rad", "Cα/Fz", "cornering stiffness per unit load, Cα = C_alpha·Fz",
                        between(0.1, 100))
    C_gamma: float = _q("1/rad", "Cγ/Fz", "camber stiffness per unit load, Cγ = C_gamma·Fz",
                        between(0, 100))
    d4: float = _n("d4", "peak friction factor, D = d4·Fz/(1 + d7·γ²)", between(0.05, 5))
    d6: float = _q("1/rad", "d6", "vertical shift per unit load and camber, SV = d6·Fz·γ",
                   between(0, 10))
    d7: float = _q("1/rad^2", "d7", "loss of peak force with camber", between(0, 100))
    d8: float = _n("d8", "shape factor C of eq 66", between(0.1, 5))


@dataclass(frozen=True)
class RearTyreParams:
    """Rear car tyres, Magic Formula with the similarity method, eqs 72-81 (Table 4).

    At the reference load ``Fy0 = D0·sin(C·atan(B0·x − E·(B0·x − atan(B0·x))))``, ``x = tan α``,
    ``D0 = μ0·Fz0``, ``B0 = Cα(Fz0)/(C·D0)``; at load Fz, ``Fy = (Fz/Fz0)·Fy0(αeq)`` with
    ``αeq = (Cα(Fz)/Cα(Fz0))·(Fz0/Fz)·α`` and ``Cα(Fz) ∝ sin(2·atan(Fz/Fz0))`` (eq 75).
    """

    F_z0: float = _q("N", "Fz0", "reference (nominal) load", between(10, 1e5))
    C: float = _n("C", "shape factor", between(0.1, 5))
    E: float = _n("E", "curvature factor", between(-20, 1, high_open=True))
    c1: float = _n("c1", "cornering stiffness factor of eq 75, Cα = c1·c2·Fz0·sin(2·atan(Fz/Fz0))",
                   between(0.1, 100))
    c2: float = _n("c2", "second cornering stiffness factor of eq 75", between(0.01, 100))
    mu0: float = _n("μ0", "friction coefficient at the reference condition (eq 76)",
                    between(0.05, 5))
    C_gamma: float = _q("1/rad", "Cγ/Fz", "camber stiffness per unit load (eq 81), camber = "
                        "rear-module roll φ", between(0, 100))
    stiffness: str = _choice(REAR_STIFFNESS_SOURCES,
                             "'table-1': scale eq 75 so that Cα at the static load equals "
                             "lateral.C_alpha_r (the linear model's value); 'c1': eq 75 with c1 "
                             "as printed")


@dataclass(frozen=True)
class NonlinearOptions:
    """Choices and settings of the non-linear time-domain model (paper sections 4, 5, 7)."""

    rebound_ratio: float = _n("", "rebound damping over compression damping; "
                              "suspension.C_s is their mean", between(0.1, 10))
    actuator_load: str = _choice(ACTUATOR_LOADS,
                                 "'cabin': the piston drives the cabin and carries its moment; "
                                 "'none': the piston is unloaded and the cabin follows it "
                                 "rigidly, as the linear model assumes (section 3.4)")
    orifice_transition: float = _q("Pa", "", "pressure drop below which the orifice flow of "
                                   "eq 38 turns laminar (keeps its slope finite at zero drop)",
                                   between(1, 1e7))
    sample_rate: float = _q("Hz", "", "rate of the written time series", between(10, 10000))
    max_step: float = _q("s", "", "largest integrator step", between(1e-4, 1))
    rtol: float = _n("", "relative tolerance of the integrator", between(1e-10, 1e-2))


@dataclass(frozen=True)
class VehicleParams:
    """Everything the linear and non-linear models need, in SI units."""

    lateral: LateralParams
    cabin: CabinParams
    suspension: SuspensionParams
    hydraulics: HydraulicParams
    controller: ControllerParams
    model: ModelOptions
    front_tyre: FrontTyreParams
    rear_tyre: RearTyreParams
    nonlinear: NonlinearOptions


@dataclass(frozen=True)
class SweepSettings:
    """What the gain sweep computes (paper section 7, figure 32)."""

    speeds: tuple[float, ...] = field(metadata={
        "kind": "speeds", "unit": "km/h",
        "doc": "speeds of the look-up table, 'start:stop:step' or 'v1, v2, ...' [km/h]"})
    band: tuple[float, float] = field(metadata={
        "kind": "band", "unit": "Hz", "doc": "frequency band of the criterion [Hz]"})
    points_per_decade: int = field(metadata={
        "kind": "integer", "min": 2, "max": 100000,
        "doc": "density of the log-spaced frequency grid"})
    criterion: str = _choice(CRITERIA,
                             "'no-rise': |ay/ayd| never above its steady-state value; "
                             "'monotone': never increases with frequency; "
                             "'below-demand': never above 1 (0 dB)")
    tol: float = _q("dB", "", "how far the criterion may be exceeded", between(0, 20))
    k_max: float = _q("rad/rad", "", "largest steering gain Kδθ the optimiser may choose",
                      between(0.001, 100))
    infeasible: str = _choice(INFEASIBLE_POLICIES,
                              "rows where no gain in 0..k_max meets the criterion: 'hold' the "
                              "gain at the feasibility boundary on their side (K* at V*, the "
                              "lowest speed where a gain meets it; status held), take the "
                              "'least-rise' gain (status least-rise), or 'fail' the sweep")
    # mypy reads _q/_choice/_n fields as having defaults; none has one, so this order is valid.
    warn_steady_state: float = field(metadata={  # type: ignore[misc]
        "kind": "number", "bound": between(0, 10, low_open=True),
        "doc": "report speeds where the steady-state ay/ayd is below this (always where <= 0)"})
    steady_state_tol: float = field(metadata={  # type: ignore[misc]
        "kind": "number", "bound": between(0, 10), "default": 0.15, "default_reason":
        "not set in the file: tiltgain's default 0.15 (docs/vehicle-file.md)",
        "doc": "largest |ay/ayd - 1| in a steady turn with the gains interpolated between "
               "breakpoints (compensated law; the between-breakpoints check fails beyond it)"})
    plot_band: tuple[float, float] = field(metadata={  # type: ignore[misc]
        "kind": "band", "unit": "Hz", "doc": "frequency range of the Bode plots [Hz]"})

    @property
    def speeds_ms(self) -> tuple[float, ...]:
        """Speeds of the table [m/s]."""
        return tuple(kmh_to_ms(v) for v in self.speeds)


SECTIONS: dict[str, type] = {
    "lateral": LateralParams,
    "cabin": CabinParams,
    "suspension": SuspensionParams,
    "hydraulics": HydraulicParams,
    "controller": ControllerParams,
    "model": ModelOptions,
    "front_tyre": FrontTyreParams,
    "rear_tyre": RearTyreParams,
    "nonlinear": NonlinearOptions,
    "sweep": SweepSettings,
}
"""Top-level sections of a vehicle file and the dataclass each one fills."""
