"""The linear model of section 3 vectorised over vehicles × speeds × frequencies.

The scalar path (:func:`tiltgain.linear.vehicle_system.vehicle_response`) builds the blocks of
one vehicle at one speed and solves ``(jω·I − A)·x = B`` at every frequency. Here every block
is turned into polynomials once per vehicle and speed and evaluated by Horner's rule on the
whole frequency grid in one numpy pass:

* the lateral dynamics (eqs 11-18, up to four states) by the Faddeev-LeVerrier recursion:
  ``det(sI − A) = Σ c_k s^k`` and ``adj(sI − A) = Σ M_k s^(n−1−k)``, so that
  ``G1, G2 = (C·adj·B + D·det)/det`` (eq 19);
* the rear suspension (eqs 34-36), the cabin moment G3, G4 (eqs 31-33) and the tilt loop T
  (eq 56 or 57), which do not depend on speed, once per vehicle;
* at s = jω a real polynomial is ``p_even(−ω²) + jω·p_odd(−ω²)``: two real Horner passes.

The closed loop is assembled exactly as in :func:`~tiltgain.linear.vehicle_system.plant_response`
and ``vehicle_response`` (eqs 58-64), affine in Kδθ. Stability of every block is decided by the
Routh-Hurwitz conditions on the characteristic polynomials (the scalar path looks at
eigenvalues; they agree except on the stability boundary itself).

Nothing here reads files. All quantities SI.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import SECTIONS, VehicleParams

__all__ = ["ParamSet", "BatchResponse", "numeric_keys", "batch_response", "poly_at_jw"]


def numeric_keys() -> tuple[str, ...]:
    """Dotted keys of every numeric parameter of the vehicle (not the sweep settings)."""
    keys = []
    for section, cls in SECTIONS.items():
        if section == "sweep":
            continue
        for f in dataclasses.fields(cls):
            if f.metadata.get("kind") in ("quantity", "number"):
                keys.append(f"{section}.{f.name}")
    return tuple(keys)


@dataclass(frozen=True)
class ParamSet:
    """N vehicles that share a base file and differ in some numeric parameters.

    Attributes
    ----------
    base : VehicleParams
        The values (and the choices: actuator model, steer demand law) of every parameter
        not in ``values``.
    values : dict
        Dotted key -> array of shape (N,) [SI], for the parameters that vary.
    size : int
        N.
    """

    base: VehicleParams
    values: Mapping[str, np.ndarray]
    size: int

    @classmethod
    def single(cls, vehicle: VehicleParams) -> ParamSet:
        """One vehicle."""
        return cls(vehicle, {}, 1)

    @classmethod
    def from_values(cls, base: VehicleParams, values: Mapping[str, Any]) -> ParamSet:
        """``base`` with the given dotted keys replaced by arrays of equal length."""
        arrays = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in values.items()}
        known = set(numeric_keys())
        for k in arrays:
            if k not in known:
                raise ValueError(f"{k!r} is not a numeric vehicle parameter")
        sizes = {a.size for a in arrays.values()}
        if len(sizes) > 1:
            raise ValueError(f"parameter arrays differ in length: {sorted(sizes)}")
        return cls(base, arrays, sizes.pop() if sizes else 1)

    @classmethod
    def from_vehicles(cls, vehicles: Sequence[VehicleParams]) -> ParamSet:
        """Several complete vehicles (their choices must agree)."""
        base = vehicles[0]
        for v in vehicles[1:]:
            if (v.model.actuator != base.model.actuator
                    or v.controller.steer_demand != base.controller.steer_demand):
                raise ValueError("vehicles of one batch must share the actuator model and the "
                                 "steer demand law")
        values = {}
        for key in numeric_keys():
            col = np.array([_lookup(v, key) for v in vehicles], dtype=float)
            if np.any(col != col[0]):
                values[key] = col
        return cls(base, values, len(vehicles))

    def get(self, key: str) -> np.ndarray:
        """The values of one dotted key for all N vehicles, shape (N,)."""
        if key in self.values:
            return self.values[key]
        return np.full(self.size, float(_lookup(self.base, key)))

    def vehicle(self, i: int) -> VehicleParams:
        """Vehicle ``i`` as a :class:`VehicleParams` (for the scalar path)."""
        v = self.base
        by_section: dict[str, dict[str, float]] = {}
        for key, col in self.values.items():
            section, name = key.split(".")
            by_section.setdefault(section, {})[name] = float(col[i])
        for section, changes in by_section.items():
            v = dataclasses.replace(v, **{section: dataclasses.replace(getattr(v, section),
                                                                        **changes)})
        return v

    def take(self, index: np.ndarray) -> ParamSet:
        """The vehicles at ``index`` (an integer array)."""
        index = np.asarray(index, dtype=int)
        return ParamSet(self.base, {k: v[index] for k, v in self.values.items()}, index.size)


def _lookup(v: VehicleParams, key: str) -> float:
    section, name = key.split(".")
    return getattr(getattr(v, section), name)


def poly_at_jw(coefs: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Real polynomials at s = jω by two real Horner passes.

    Parameters
    ----------
    coefs : ndarray
        Real coefficients, highest power first, shape (..., d + 1).
    omega : ndarray
        Angular frequencies [rad/s], shape (F,).

    Returns
    -------
    ndarray
        Complex values, shape (..., F).
    """
    coefs = np.asarray(coefs, dtype=float)
    d = coefs.shape[-1] - 1
    x = -(omega * omega)
    # Coefficient of s^k is coefs[..., d - k]; even k go to the real part, odd to the imaginary.
    even = [coefs[..., d - k] for k in range(d - d % 2, -1, -2)]
    odd = [coefs[..., d - k] for k in range(d if d % 2 else d - 1, 0, -2)]
    out = np.empty((*coefs.shape[:-1], omega.size), dtype=complex)
    out.real = _horner_real(even, x)
    if odd:
        im = _horner_real(odd, x)
        im *= omega
        out.imag = im
    else:
        out.imag = 0.0
    return out


def _horner_real(coefs: list[np.ndarray], x: np.ndarray) -> np.ndarray:
    """Σ coefs[i]·x^(len−1−i) for coefficient arrays of shape (...,) and x of shape (F,)."""
    acc = np.broadcast_to(coefs[0][..., None], (*coefs[0].shape, x.size)).copy()
    for c in coefs[1:]:
        acc *= x
        acc += c[..., None]
    return acc


def _matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stacked matrix product with a fixed summation order (results independent of batching)."""
    out = a[..., :, 0, None] * b[..., None, 0, :]
    for k in range(1, a.shape[-1]):
        out = out + a[..., :, k, None] * b[..., None, k, :]
    return out


def _faddeev_leverrier(A: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Characteristic polynomial and adjugate coefficients of stacked n×n matrices.

    Returns ``c`` of shape (..., n + 1), highest power first (c[..., 0] = 1), with
    ``det(sI − A) = Σ c[..., i]·s^(n−i)``, and ``M = [M_0, ..., M_(n−1)]`` with
    ``adj(sI − A) = Σ M_k·s^(n−1−k)``.
    """
    n = A.shape[-1]
    eye = np.eye(n)
    M = [np.broadcast_to(eye, A.shape).copy()]
    c = [np.ones(A.shape[:-2])]
    for k in range(1, n + 1):
        AM = _matmul(A, M[-1])
        trace = AM[..., 0, 0]
        for i in range(1, n):
            trace = trace + AM[..., i, i]
        ck = -trace / k
        c.append(ck)
        if k < n:
            M.append(AM + ck[..., None, None] * eye)
    return np.stack(c, axis=-1), M


def _hurwitz(c: np.ndarray) -> np.ndarray:
    """Routh-Hurwitz: True where the monic polynomial (degree <= 4) has all roots in Re < 0."""
    d = c.shape[-1] - 1
    a = [c[..., i] / c[..., 0] for i in range(d + 1)]
    ok = np.ones(c.shape[:-1], dtype=bool)
    for i in range(1, d + 1):
        ok &= a[i] > 0
    if d == 3:
        ok &= a[1] * a[2] > a[3]
    elif d == 4:
        h3 = a[1] * a[2] - a[3]
        ok &= h3 > 0
        ok &= a[3] * h3 > a[1] ** 2 * a[4]
    elif d > 4:  # pragma: no cover - the model has at most four lateral states
        raise ValueError("Routh-Hurwitz implemented up to degree 4")
    return ok


@dataclass(frozen=True)
class BatchResponse:
    """Closed-loop responses of N vehicles at S speeds on F frequencies.

    ``ay/ayd = ay_dtc + Kδθ·ay_per_gain`` and likewise for ΔFz/ayd, as in
    :class:`~tiltgain.linear.vehicle_system.VehicleResponse`.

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
        Steady-state values, shape (N, S).
    stable : ndarray of bool
        Shape (N, S): every block stable (the scalar path raises ModelError where not).
    dtc_dfz_peak : ndarray or None
        Peak |ΔFz/ayd| over the grid of the paper's DTC [N/(m/s²)], shape (N, S): the
        kinematic law (eq 6) with each vehicle's own Kθd = Kθ/g at Kδθ = 0, whatever law or
        demand gains the response uses (:func:`tiltgain.design.sweep.dtc_response`); None
        unless ΔFz was asked for.
    """

    speeds: np.ndarray
    freq_hz: np.ndarray
    K_delta_d: np.ndarray
    K_theta_d: np.ndarray
    ay_dtc: np.ndarray
    ay_per_gain: np.ndarray
    dfz_dtc: np.ndarray | None
    dfz_per_gain: np.ndarray | None
    ay_steady: np.ndarray
    dfz_steady: np.ndarray
    stable: np.ndarray
    dtc_dfz_peak: np.ndarray | None = None


def _lateral_polys(p: ParamSet, speeds: np.ndarray, lag_f: bool, lag_r: bool):
    """Numerators of G1, G2 and the denominator at every (vehicle, speed), eqs 11-19.

    Mirrors :func:`tiltgain.linear.lateral_dynamics.lateral_dynamics` with arrays of shape
    (N, S). Returns ``num1, num2, den`` of shape (N, S, n + 1).
    """
    g = p.get
    N, S = p.size, speeds.size
    V = np.broadcast_to(speeds[None, :], (N, S))
    col = {k: g(f"lateral.{k}")[:, None] for k in
           ("a", "b", "C_alpha_f", "C_alpha_r", "C_theta_f", "I_z", "K_delta_r", "m",
            "sigma_f", "sigma_r")}
    n = 2 + int(lag_f) + int(lag_r)
    shape = (N, S)
    zero = np.zeros(shape)
    one = np.ones(shape)
    slip_x = [[-1.0 / V, -col["a"] / V] + [zero] * (n - 2),
              [-1.0 / V, col["b"] / V] + [zero] * (n - 2)]
    slip_u = [[one, zero], [zero, col["K_delta_r"] * one]]
    A = [[zero for _ in range(n)] for _ in range(n)]
    B = [[zero, zero] for _ in range(n)]
    force_x = [list(r) for r in slip_x]
    force_u = [list(r) for r in slip_u]
    k = 2
    for axle, (lag, sigma) in enumerate(((lag_f, col["sigma_f"]), (lag_r, col["sigma_r"]))):
        if lag:
            rate = V / sigma
            A[k] = [rate * x for x in slip_x[axle]]
            A[k][k] = A[k][k] - rate
            B[k] = [rate * u for u in slip_u[axle]]
            force_x[axle] = [zero] * n
            force_x[axle][k] = one
            force_u[axle] = [zero, zero]
            k += 1
    stiff = [col["C_alpha_f"] * one, 2.0 * col["C_alpha_r"] * one]
    fy_x = [[stiff[ax] * x for x in force_x[ax]] for ax in range(2)]
    fy_u = [[stiff[ax] * u for u in force_u[ax]] for ax in range(2)]
    fy_u[0][1] = fy_u[0][1] + col["C_theta_f"]
    total_x = [fy_x[0][j] + fy_x[1][j] for j in range(n)]
    total_u = [fy_u[0][j] + fy_u[1][j] for j in range(2)]
    m, Iz, a, b = col["m"], col["I_z"], col["a"], col["b"]
    A[0] = [t / m for t in total_x]
    A[0][1] = A[0][1] - V
    B[0] = [t / m for t in total_u]
    A[1] = [(a * fy_x[0][j] - b * fy_x[1][j]) / Iz for j in range(n)]
    B[1] = [(a * fy_u[0][j] - b * fy_u[1][j]) / Iz for j in range(2)]
    C = [t / m for t in total_x]
    D = [t / m for t in total_u]

    Am = np.stack([np.stack(r, axis=-1) for r in A], axis=-2)  # (N, S, n, n)
    Bm = np.stack([np.stack(r, axis=-1) for r in B], axis=-2)  # (N, S, n, 2)
    Cv = np.stack(C, axis=-1)  # (N, S, n)
    Dv = np.stack(D, axis=-1)  # (N, S, 2)
    den, M = _faddeev_leverrier(Am)
    nums = []
    for j in range(2):
        coef = [np.zeros(shape)]  # s^n coefficient of C·adj·B is 0
        for Mk in M:
            # C·M_k·B_j, summed in a fixed order (results independent of the batch shape).
            total = np.zeros(shape)
            for r in range(n):
                mb = Mk[..., r, 0] * Bm[..., 0, j]
                for q in range(1, n):
                    mb = mb + Mk[..., r, q] * Bm[..., q, j]
                total = total + Cv[..., r] * mb
            coef.append(total)
        num = np.stack(coef, axis=-1) + Dv[..., j, None] * den
        nums.append(num)
    return nums[0], nums[1], den


def _tilt_polys(p: ParamSet, actuator: str) -> tuple[np.ndarray, np.ndarray]:
    """T = θ/θd as (num, den) of shape (N, d + 1) each, eq 57 or eq 56."""
    h = {k: p.get(f"hydraulics.{k}") for k in
         ("A_p", "b_theta", "B_p", "K_q", "K_c", "M_t", "V_t", "beta_e", "K_xv")}
    if actuator == "first-order":
        tau = (h["A_p"] ** 2 - h["B_p"] * h["K_c"]) / (h["K_q"] * h["K_xv"] * h["A_p"]
                                                        * h["b_theta"])
        return np.stack([np.zeros(p.size), np.ones(p.size)], -1), np.stack([tau, np.ones(
            p.size)], -1)
    ap2 = h["A_p"] ** 2
    den = np.stack([h["V_t"] * h["M_t"] / (4.0 * h["beta_e"] * ap2),
                    h["V_t"] * h["B_p"] / (4.0 * h["beta_e"] * ap2) - h["K_c"] * h["M_t"] / ap2,
                    1.0 - h["B_p"] * h["K_c"] / ap2,
                    np.zeros(p.size)], -1)
    loop = h["K_q"] / h["A_p"] * h["K_xv"] * h["b_theta"]
    den[:, -1] += loop
    num = np.zeros_like(den)
    num[:, -1] = loop
    return num, den


def _vehicle_terms(p: ParamSet):
    """Speed-independent scalars of eqs 26-36 for every vehicle, shape (N,)."""
    g = p.get
    m, a, b, L = g("lateral.m"), g("lateral.a"), g("lateral.b"), g("lateral.L")
    m_c, T = g("cabin.m_c"), g("cabin.T")
    h_c, h_r, h_th = g("cabin.h_c"), g("cabin.h_r"), g("cabin.h_theta")
    xi, ll, l_c = g("cabin.xi"), g("cabin.l"), g("cabin.l_c")
    a_c, a_th = g("cabin.a_c"), g("cabin.a_theta")
    grav = g("model.g")
    # tilt_geometry, eqs 26-29
    y_f = h_th + xi * ll
    y_c = h_c - h_th - l_c * xi
    y_fc = y_f + y_c
    z_th = h_th
    z_c = (h_c - z_th * a_c / a_th) + z_th * a_c / a_th
    bm = b * m
    gravity_k = (bm * y_fc + (m_c * L - bm) * y_c) * grav / L
    g3 = (g("suspension.I_c"), -gravity_k)  # G3 = Ic·s² − gravity_k   (eq 31)
    g4 = ((m_c * L - bm) * (z_c - z_th) + bm * z_c) / L  # eq 32
    # rear_suspension, eqs 34-36
    inertia = g("suspension.I_r") + g("suspension.I_c")
    rz = m_c - b * m / L
    h_r_th = h_r - h_th
    K_s, C_s = g("suspension.K_s"), g("suspension.C_s")
    k_roll = T ** 2 / 2.0 * K_s + g("suspension.K_r_phi") + rz * grav * h_r_th - gravity_k
    a10 = -k_roll / inertia
    a11 = -T ** 2 * C_s / (2.0 * inertia)
    b_ay = (rz * h_r_th - a / L * m * h_r) / inertia
    b_mx = -1.0 / inertia
    c0, c1 = -T * K_s / 2.0, -T * C_s / 2.0
    return {"g3": g3, "g4": g4, "a10": a10, "a11": a11, "b_ay": b_ay, "b_mx": b_mx,
            "c0": c0, "c1": c1, "k_roll": k_roll}


def batch_response(params: ParamSet, speeds: Any, freq_hz: Any,
                   law: str | None = None, demand: tuple[np.ndarray, np.ndarray] | None = None,
                   with_dfz: bool = True) -> BatchResponse:
    """Closed-loop ay/ayd and ΔFz/ayd of every vehicle at every speed (eqs 58-64).

    Parameters
    ----------
    params : ParamSet
        N vehicles.
    speeds : sequence of float
        Forward speeds [m/s], all > 0.
    freq_hz : sequence of float
        Frequencies [Hz].
    law : {"kinematic", "compensated"}, optional
        Steer demand law; defaults to the base vehicle's.
    demand : (K_delta_d, K_theta_d), optional
        Fixed demand gains [rad/(m/s²)], each of shape (S,): every vehicle runs the same
        controller (a robust schedule). Default: each vehicle's own law.
    with_dfz : bool
        Also compute ΔFz/ayd.

    Returns
    -------
    BatchResponse
    """
    speeds = np.asarray(speeds, dtype=float).reshape(-1)
    freq = np.asarray(freq_hz, dtype=float).reshape(-1)
    if np.any(~(speeds > 0)):
        raise ValueError("speeds must be > 0 m/s")
    N, S, F = params.size, speeds.size, freq.size
    law = law or params.base.controller.steer_demand
    omega = 2.0 * np.pi * freq

    lag_f = params.get("lateral.sigma_f") > 0
    lag_r = params.get("lateral.sigma_r") > 0
    g1 = np.empty((N, S, F), dtype=complex)
    g2 = np.empty((N, S, F), dtype=complex)
    g1_0 = np.empty((N, S))
    g2_0 = np.empty((N, S))
    lat_ok = np.empty((N, S), dtype=bool)
    for lf in (True, False):
        for lr in (True, False):
            idx = np.flatnonzero((lag_f == lf) & (lag_r == lr))
            if idx.size == 0:
                continue
            sub = params.take(idx) if idx.size != N else params
            num1, num2, den = _lateral_polys(sub, speeds, lf, lr)
            inv_d = 1.0 / poly_at_jw(den, omega)
            g1[idx] = poly_at_jw(num1, omega) * inv_d
            g2[idx] = poly_at_jw(num2, omega) * inv_d
            g1_0[idx] = num1[..., -1] / den[..., -1]
            g2_0[idx] = num2[..., -1] / den[..., -1]
            lat_ok[idx] = _hurwitz(den)

    tn, td = _tilt_polys(params, params.base.model.actuator)
    t = poly_at_jw(tn, omega) / poly_at_jw(td, omega)  # (N, F)
    tilt_ok = _hurwitz(td)

    if demand is not None:
        kdd = np.broadcast_to(np.asarray(demand[0], dtype=float)[None, :], (N, S)).copy()
        ktd = np.broadcast_to(np.asarray(demand[1], dtype=float)[None, :], (N, S)).copy()
    else:
        ktd = np.broadcast_to((params.get("controller.K_theta") / params.get("model.g"))[:, None],
                              (N, S)).copy()
        if law == "kinematic":
            kdd = params.get("lateral.L")[:, None] / speeds[None, :] ** 2
        elif law == "compensated":
            kdd = (1.0 - g2_0 * ktd) / g1_0
        else:
            raise ValueError(f"unknown steer demand law {law!r}")

    t3 = t[:, None, :]
    steer_per_gain = (t - 1.0)[:, None, :] * ktd[..., None]  # −Kθd·(1 − T), eq 58
    ay_dtc = g1 * kdd[..., None]
    g2 *= t3
    # The paper's DTC (issue 8): the kinematic law (eq 6, δf = Rw·δw) with each vehicle's own
    # Kθd = Kθ/g, read at Kδθ = 0, whatever law or demand gains the schedule uses.
    own = demand is None and law == "kinematic"
    ay_paper = None
    if with_dfz and not own:
        kdd_kin = params.get("lateral.L")[:, None] / speeds[None, :] ** 2
        ktd_own = np.broadcast_to((params.get("controller.K_theta")
                                   / params.get("model.g"))[:, None], (N, S))
        ay_paper = g1 * kdd_kin[..., None] + g2 * ktd_own[..., None]
    g2 *= ktd[..., None]
    ay_dtc += g2  # G1·Kδd + T·G2·Kθd
    ay_per_gain = g1
    ay_per_gain *= steer_per_gain
    ay_steady = g1_0 * kdd + g2_0 * ktd

    vt = _vehicle_terms(params)
    sus_ok = (vt["k_roll"] > 0) & (vt["a10"] < 0) & (vt["a11"] < 0)
    stable = lat_ok & tilt_ok[:, None] & sus_ok[:, None]

    dfz_dtc = dfz_per_gain = dtc_dfz_peak = None
    # Steady state: G5(0), G6(0) of the suspension, G3(0), G4.
    sus_den0 = -vt["a10"]
    g5_0 = vt["c0"] * vt["b_ay"] / sus_den0
    g6_0 = vt["c0"] * vt["b_mx"] / sus_den0
    g3_0 = vt["g3"][1]
    p21_0 = g1_0 * (g5_0 + vt["g4"] * g6_0)[:, None]
    p22_0 = (g2_0 * (vt["g4"] * g6_0)[:, None] + (g3_0 * g6_0)[:, None]
             + g2_0 * g5_0[:, None])
    dfz_steady = p21_0 * kdd + p22_0 * ktd
    if with_dfz:
        # G5, G6 = C·adj(sI − A)·B/det for the 2×2 roll model: adj = [[s − a11, 1], [a10, s]].
        s = 1j * omega
        den_s = s[None, :] ** 2 - vt["a11"][:, None] * s[None, :] - vt["a10"][:, None]
        c0, c1 = vt["c0"][:, None], vt["c1"][:, None]
        # x = adj·B/det with B = [0, b]^T: x0 = b/det, x1 = s·b/det.
        g5 = (c0 + c1 * s[None, :]) * vt["b_ay"][:, None] / den_s
        g6 = (c0 + c1 * s[None, :]) * vt["b_mx"][:, None] / den_s
        g3 = vt["g3"][0][:, None] * (s[None, :] ** 2) + vt["g3"][1][:, None]
        g4 = vt["g4"][:, None]
        # P21 = G1·a and P22 = T·G2·a + T·G3·G6 with a = G5 + G4·G6 (eqs 62-63), so
        # ΔFz/ayd = a·(ay/ayd) + Kθd·T·G3·G6: the load transfer follows from ay and θ.
        a = (g5 + g4 * g6)[:, None, :]
        dfz_dtc = a * ay_dtc
        dfz_dtc += (t * g3 * g6)[:, None, :] * ktd[..., None]
        dfz_per_gain = a * ay_per_gain
        if ay_paper is None:
            dtc_dfz_peak = np.max(np.abs(dfz_dtc), axis=2)
        else:
            ktd_own = (params.get("controller.K_theta") / params.get("model.g"))[:, None]
            ay_paper *= a
            ay_paper += (t * g3 * g6 * ktd_own)[:, None, :]
            dtc_dfz_peak = np.max(np.abs(ay_paper), axis=2)
    return BatchResponse(speeds=speeds, freq_hz=freq, K_delta_d=kdd, K_theta_d=ktd,
                         ay_dtc=ay_dtc, ay_per_gain=ay_per_gain, dfz_dtc=dfz_dtc,
                         dfz_per_gain=dfz_per_gain, ay_steady=ay_steady, dfz_steady=dfz_steady,
                         stable=stable, dtc_dfz_peak=dtc_dfz_peak)
