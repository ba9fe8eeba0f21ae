"""Moment at the tilt bearing: kinematics of the inclined tilt axis, paper section 3.2.

The actuator moment ``Mx = G3·θ + G4·ay`` (eq 33) follows from the cabin's moment balance
(eqs 21-25) with the front axle load ``Fzf = (b/L)·m·g`` and side force ``Fyf = (b/L)·m·ay``.
With the cabin mass mc where eq 30 prints "mf" (the free-body algebra of eqs 21-25 gives mc)::

    Mx·L = [(mc·L − b·m)·zcθ + b·m·zc]·ay − [b·m·yfc + (mc·L − b·m)·yc]·g + L·Ic·θ''   (eq 30)

    G3 = Ic·s² − g·(b·m·yfc + (mc·L − b·m)·yc)/L                                       (eq 31)
    G4 = ((mc·L − b·m)·zcθ + b·m·zc)/L                                                  (eq 32)

The lateral offsets per unit tilt come from the inclined axis (eqs 26-27):
``yf = (hθ + ξ·l)·θ`` (front contact patch) and ``yc = (hc − hθ − lc·ξ)·θ`` (cabin CoG),
``yfc = yf + yc``. Heights (eqs 28-29, linearised): ``zc = hc``, ``zθ = hθ``,
``zcθ = zc − zθ`` (docs/model.md gives the reading of the garbled eq 28).

Each function takes one vehicle (:class:`~tiltgain.params.VehicleParams`: floats) or N
vehicles (:class:`~tiltgain.linear.param_set.ParamSet`: arrays of shape (N, 1)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Generic, TypeVar, overload

from ..params import VehicleParams
from .param_set import FloatArray, ParamSet
from .rational import Rational, coefficients

__all__ = ["TiltGeometry", "tilt_geometry", "gravity_tilt_stiffness", "cabin_moment"]

Value = TypeVar("Value", float, FloatArray)


@dataclass(frozen=True)
class TiltGeometry(Generic[Value]):
    """Linearised geometry of the tilting cabin (eqs 26-29).

    Attributes
    ----------
    y_f : float or ndarray
        Lateral shift of the front contact patch per unit tilt, hθ + ξ·l [m/rad].
    y_c : float or ndarray
        Lateral shift of the cabin CoG per unit tilt, hc − hθ − lc·ξ [m/rad].
    y_fc : float or ndarray
        y_f + y_c [m/rad].
    z_c : float or ndarray
        Height of the cabin CoG, eq 28 at θ = 0 [m].
    z_theta : float or ndarray
        Height of the tilt bearing, eq 29 [m].
    """

    y_f: Value
    y_c: Value
    y_fc: Value
    z_c: Value
    z_theta: Value

    @property
    def z_c_theta(self) -> Value:
        """zcθ = zc − zθ [m]."""
        return self.z_c - self.z_theta


@overload
def tilt_geometry(v: VehicleParams) -> TiltGeometry[float]: ...
@overload
def tilt_geometry(v: ParamSet) -> TiltGeometry[FloatArray]: ...
def tilt_geometry(v: VehicleParams | ParamSet) -> TiltGeometry[Any]:
    """Eqs 26-29 from the cabin parameters.

    Parameters
    ----------
    v : VehicleParams or ParamSet

    Returns
    -------
    TiltGeometry
        Floats for a vehicle, arrays of shape (N, 1) for a ParamSet.
    """
    c = v.cabin
    y_f = c.h_theta + c.xi * c.l
    y_c = c.h_c - c.h_theta - c.l_c * c.xi
    # Eq 28: the cabin CoG rides on the line from the front contact patch to the tilt bearing,
    # zc = (hc − zθ·ac/aθ) + zθ·ac/aθ, which is hc while the bearing height zθ = hθ (eq 29).
    z_theta = c.h_theta
    z_c = (c.h_c - z_theta * c.a_c / c.a_theta) + z_theta * c.a_c / c.a_theta
    return TiltGeometry(y_f=y_f, y_c=y_c, y_fc=y_f + y_c, z_c=z_c, z_theta=z_theta)


@overload
def gravity_tilt_stiffness(v: VehicleParams) -> float: ...
@overload
def gravity_tilt_stiffness(v: ParamSet) -> FloatArray: ...
def gravity_tilt_stiffness(v: VehicleParams | ParamSet) -> float | FloatArray:
    """(b·m·yfc + (mc·L − b·m)·yc)·g/L, the gravity term of G3 [N·m/rad].

    Positive: gravity tips the tilted cabin further over, so the actuator must hold it. The
    same term reappears in the rear roll equation (eq 34, last term).
    """
    lat, c = v.lateral, v.cabin
    geo = tilt_geometry(v)
    bm = lat.b * lat.m
    return (bm * geo.y_fc + (c.m_c * lat.L - bm) * geo.y_c) * v.model.g / lat.L


def cabin_moment(v: VehicleParams | ParamSet) -> tuple[Rational, Rational]:
    """G3 = Mx/θ (eq 31) and G4 = Mx/ay (eq 32).

    Parameters
    ----------
    v : VehicleParams or ParamSet

    Returns
    -------
    G3 : Rational
        ``Ic·s² − gravity_tilt_stiffness`` [N·m/rad]; improper (it needs θ'').
    G4 : Rational
        Static gain [N·m/(m/s²)] = [kg·m].
    """
    lat, c = v.lateral, v.cabin
    geo = tilt_geometry(v)
    bm = lat.b * lat.m
    k = gravity_tilt_stiffness(v)
    g3 = Rational(coefficients(v.suspension.I_c, 0.0, -k), coefficients(1.0))
    g4 = ((c.m_c * lat.L - bm) * geo.z_c_theta + bm * geo.z_c) / lat.L
    return g3, Rational(coefficients(g4), coefficients(1.0))
