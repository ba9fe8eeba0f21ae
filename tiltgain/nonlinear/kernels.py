"""The compiled kernels of :mod:`tiltgain.nonlinear.compiled` (imports numba: import only there).

Module-level functions (numba caches them on disk: ``cache=True``); the model's own functions
are registered with numba here, at import, and compiled into the right-hand side as they are.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from typing import Any

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload, register_jitable

from ..linear.controller import steer_law
from . import equations, hydraulics, signal_values, tyres
from . import integrator as rk
from . import vehicle as model
from .commands import sdtc_demands

__all__ = ["rhs", "first_step", "advance", "EXACT_POW", "sources_digest", "mark_cache",
           "DONE", "EVENT", "PAUSED", "STEP", "NON_FINITE"]

DONE, EVENT, PAUSED, STEP, NON_FINITE = 0, 1, 2, 3, 4
"""What :func:`advance` returns: the segment's end reached, the roll-over event, the burst of
steps over, the step size below ten floats of t, a derivative not finite however small the
step."""

_MODEL_FUNCTIONS = (tyres.front_force, tyres.rear_force, hydraulics.flows, hydraulics.rates,
                    steer_law, sdtc_demands, signal_values.step_at, signal_values.piecewise_at,
                    signal_values.sine_at, signal_values.chirp_phase, signal_values.chirp_at,
                    equations.vehicle_rates, signal_values._square, signal_values._bisect_right)
"""The model's own functions the kernels are compiled from (the last two by an overload)."""

for fn in _MODEL_FUNCTIONS[:-2]:
    register_jitable(fn)


@overload(signal_values._bisect_right)
def _bisect_right_array(times: Any, t: Any) -> Any:
    def impl(times: Any, t: Any) -> Any:
        return np.searchsorted(times, t, side="right")
    return impl


def _same_pow() -> bool:
    """Whether the C library exports ``powf64`` as the very ``pow`` CPython calls (glibc >=
    2.27: an alias), so that the compiled code can call it by that name."""
    try:
        libm = ctypes.CDLL(ctypes.util.find_library("m"))
        return (ctypes.cast(libm.powf64, ctypes.c_void_p).value
                == ctypes.cast(libm.pow, ctypes.c_void_p).value)
    except (AttributeError, OSError, TypeError):
        return False


EXACT_POW = _same_pow()
"""CPython's float ``x**2`` is the C library's ``pow(x, 2)``, which differs from ``x*x`` in the
last bit now and then; numba (LLVM) turns any ``pow(x, 2)`` into ``x*x``. Where the C library
has ``powf64`` (the same function under a name LLVM does not rewrite), the compiled
:func:`~tiltgain.nonlinear.signal_values.chirp_phase` calls it and a chirp's runs are the same bit
for bit; elsewhere they may differ in the last bits."""


@intrinsic
def _c_pow(typingctx: Any, x: Any, y: Any) -> Any:
    sig = types.float64(types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType(), ir.DoubleType()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "powf64")  # type: ignore[no-untyped-call,unused-ignore]
        return builder.call(fn, args)

    return sig, codegen


@overload(signal_values._square)
def _square_pow(x: Any) -> Any:
    if EXACT_POW:
        def impl(x: Any) -> Any:
            return _c_pow(x, 2.0)  # type: ignore[call-arg]
    else:
        def impl(x: Any) -> Any:
            return x * x
    return impl


jit = numba.njit(cache=True, error_model="numpy")
step_at, piecewise_at, sine_at, chirp_at = (signal_values.step_at, signal_values.piecewise_at,
                                            signal_values.sine_at, signal_values.chirp_at)
vehicle_rates = equations.vehicle_rates
n_states = model.N_STATES
n_rates = n_states + len(model.OUTPUTS)
i_phi = model.State.PHI
c2, c3, c4, c5 = rk._C2, rk._C3, rk._C4, rk._C5
a21 = rk._A21
a31, a32 = rk._A31, rk._A32
a41, a42, a43 = rk._A41, rk._A42, rk._A43
a51, a52, a53, a54 = rk._A51, rk._A52, rk._A53, rk._A54
a61, a62, a63, a64, a65 = rk._A61, rk._A62, rk._A63, rk._A64, rk._A65
b1, b3, b4, b5, b6 = rk._B1, rk._B3, rk._B4, rk._B5, rk._B6
e1, e3, e4, e5, e6, e7 = rk._E1, rk._E3, rk._E4, rk._E5, rk._E6, rk._E7
p_table = np.array(rk._P)
safety, min_factor, max_factor, exponent = (rk._SAFETY, rk._MIN_FACTOR, rk._MAX_FACTOR,
                                            rk._EXPONENT)
stretch = rk._STRETCH


@jit
def rhs(t: float, y: Any, model: Any, out: Any) -> None:
    """The right-hand side into ``out``: (k, front, rear, valve, chambers, command,
    kind, signal, times, values) = model."""
    k, front, rear, valve_law, chamber_law, command, kind, sig, times, values = model
    to_ayd, steering, k_dd, k_td, k_dt = command
    if kind == 0:
        value = step_at(t, sig[0], sig[1], sig[2])
    elif kind == 1:
        value = piecewise_at(t, times, values)
    elif kind == 2:
        value = sine_at(t, sig[0], sig[1], sig[2])
    else:
        value = chirp_at(t, sig[0], sig[1], sig[2], sig[3], sig[4])
    d = sdtc_demands(value, to_ayd, steering != 0.0, k_dd, k_td, k_dt, y[4])
    f = vehicle_rates(y, d, k, front, rear, valve_law, chamber_law)
    for i in range(n_rates):
        out[i] = f[i]


@jit
def fsum_squares(x: Any, n: int) -> float:
    """``math.fsum(v * v for v in x[:n])``: Shewchuk's exactly rounded sum, as CPython."""
    partials = np.empty(n + 1)
    m = 0
    for q in range(n):
        v = x[q] * x[q]
        i = 0
        for j in range(m):
            w = partials[j]
            if abs(v) < abs(w):
                v, w = w, v
            hi = v + w
            lo = w - (hi - v)
            if lo != 0.0:
                partials[i] = lo
                i += 1
            v = hi
        m = i
        partials[m] = v
        m += 1
    hi = 0.0
    if m > 0:
        m -= 1
        hi = partials[m]
        lo = 0.0
        while m > 0:
            v = hi
            m -= 1
            w = partials[m]
            hi = v + w
            yr = hi - v
            lo = w - yr
            if lo != 0.0:
                break
        if m > 0 and ((lo < 0.0 and partials[m - 1] < 0.0)
                      or (lo > 0.0 and partials[m - 1] > 0.0)):
            w = lo * 2.0
            v = hi + w
            yr = v - hi
            if w == yr:
                hi = v
    return float(hi)


@jit
def first_step(t0: float, y0: Any, f0: Any, span: float, max_step: float, rtol: float,
               atol: Any, model: Any) -> float:
    """:func:`tiltgain.nonlinear.integrator._first_step`."""
    n = n_states
    scale = np.empty(n)
    tmp = np.empty(n)
    for i in range(n):
        scale[i] = atol[i] + abs(y0[i]) * rtol
    for i in range(n):
        tmp[i] = y0[i] / scale[i]
    d0 = math.sqrt(fsum_squares(tmp, n) / n)
    for i in range(n):
        tmp[i] = f0[i] / scale[i]
    d1 = math.sqrt(fsum_squares(tmp, n) / n)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, span)
    y1 = np.empty(n)
    for i in range(n):
        y1[i] = y0[i] + h0 * f0[i]
    f1 = np.empty(n_rates)
    rhs(t0 + h0, y1, model, f1)
    for i in range(n):
        tmp[i] = (f1[i] - f0[i]) / scale[i]
    d2 = math.sqrt(fsum_squares(tmp, n) / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / 5)
    return min(100 * h0, h1, span, max_step)


@jit
def dense(y: Any, h: float, ks: Any, x: float, out: Any) -> None:
    """:func:`tiltgain.nonlinear.integrator.dense_state` into ``out``."""
    hx = h * x
    w = np.empty(6)
    for r in range(6):
        w[r] = hx * (p_table[r, 0] + x * (p_table[r, 1] + x * (p_table[r, 2]
                                                                + x * p_table[r, 3])))
    for i in range(n_states):
        out[i] = (y[i] + w[0] * ks[0, i] + w[1] * ks[2, i] + w[2] * ks[3, i]
                  + w[3] * ks[4, i] + w[4] * ks[5, i] + w[5] * ks[6, i])


@jit
def event_time(level: float, t: float, t_new: float, y: Any, ks: Any,
               g_lo: float) -> float:
    """:func:`tiltgain.nonlinear.integrator._event_time` for ``level − |φ|``."""
    h = t_new - t
    lo, hi = t, t_new
    ys = np.empty(n_states)
    while True:
        mid = lo + 0.5 * (hi - lo)
        if not lo < mid < hi or hi - lo <= 4 * 2.2e-16 * max(abs(hi), 1.0):
            return hi
        dense(y, h, ks, (mid - t) / h, ys)
        g_mid = level - abs(ys[i_phi])
        if (g_mid <= 0 <= g_lo) or (g_mid >= 0 >= g_lo):
            hi = mid
        else:
            lo, g_lo = mid, g_mid


@jit
def step(t: float, y: Any, h: float, t_eval: float, atol: Any, rtol: float, ks: Any,
         y_new: Any, ys: Any, model: Any) -> float:
    """:func:`tiltgain.nonlinear.integrator._step`: the stages k2-k7 into ``ks`` (k1 in
    row 0), the new state into ``y_new``; returns the scaled error norm."""
    n = n_states
    a = h * a21
    for i in range(n):
        ys[i] = y[i] + a * ks[0, i]
    rhs(t + c2 * h, ys, model, ks[1])
    a, b = h * a31, h * a32
    for i in range(n):
        ys[i] = y[i] + a * ks[0, i] + b * ks[1, i]
    rhs(t + c3 * h, ys, model, ks[2])
    a, b, c = h * a41, h * a42, h * a43
    for i in range(n):
        ys[i] = y[i] + a * ks[0, i] + b * ks[1, i] + c * ks[2, i]
    rhs(t + c4 * h, ys, model, ks[3])
    a, b, c, d = h * a51, h * a52, h * a53, h * a54
    for i in range(n):
        ys[i] = y[i] + a * ks[0, i] + b * ks[1, i] + c * ks[2, i] + d * ks[3, i]
    rhs(t + c5 * h, ys, model, ks[4])
    a, b, c, d, e = h * a61, h * a62, h * a63, h * a64, h * a65
    for i in range(n):
        ys[i] = (y[i] + a * ks[0, i] + b * ks[1, i] + c * ks[2, i] + d * ks[3, i]
                 + e * ks[4, i])
    rhs(t_eval, ys, model, ks[5])
    a, b, c, d, e = h * b1, h * b3, h * b4, h * b5, h * b6
    for i in range(n):
        y_new[i] = (y[i] + a * ks[0, i] + b * ks[2, i] + c * ks[3, i] + d * ks[4, i]
                    + e * ks[5, i])
    rhs(t_eval, y_new, model, ks[6])
    a, b, c, d, e, f = h * e1, h * e3, h * e4, h * e5, h * e6, h * e7
    total = 0.0
    for i in range(n):
        big = abs(y[i])
        new = abs(y_new[i])
        err = ((a * ks[0, i] + b * ks[2, i] + c * ks[3, i] + d * ks[4, i] + e * ks[5, i]
                + f * ks[6, i]) / (atol[i] + (big if big > new else new) * rtol))
        total += err * err
    return math.sqrt(total / n)


@jit
def advance(state: Any, y: Any, k1: Any, t_end: float, t_last: float, samples: Any,
            states: Any, rates: Any, rtol: float, atol: Any, max_step: float,
            level: float, model: Any, burst: int) -> int:
    """Up to ``burst`` steps of :func:`tiltgain.nonlinear.integrator.integrate`.

    ``state`` = [t, h_abs, g_old, next sample, steps, evaluations, event time] carries the
    integration from one burst to the next; ``y`` and ``k1`` are updated in place. The
    samples are written to the rows of ``states`` and ``rates``. Returns DONE, EVENT,
    PAUSED (the burst is over), STEP or NON_FINITE.
    """
    n = n_states
    t, h_abs, g_old = state[0], state[1], state[2]
    k_sample, steps, evaluations = int(state[3]), int(state[4]), int(state[5])
    n_samples = samples.size
    ks = np.empty((7, n_rates))
    y_new = np.empty(n)
    ys = np.empty(n)
    code = DONE
    for _ in range(burst):
        if not t < t_end:
            break
        min_step = 10 * (np.nextafter(t, np.inf) - t)
        h_abs = max_step if h_abs > max_step else (min_step if h_abs < min_step else h_abs)
        rejected = False
        trials_finite = True
        ks[0, :] = k1
        while True:
            if h_abs < min_step:
                code = STEP if trials_finite else NON_FINITE
                break
            dist = t_end - t
            if dist <= h_abs * stretch:
                h, t_new = dist, t_end
            elif 2 * h_abs > dist:
                h = 0.5 * dist
                t_new = t + h
            else:
                h, t_new = h_abs, t + h_abs
            t_eval = t_last if t_new == t_end else t_new
            norm = step(t, y, h, t_eval, atol, rtol, ks, y_new, ys, model)
            evaluations += 6
            if norm < 1.0:
                factor = safety * norm ** exponent if norm else max_factor
                if factor > max_factor:
                    factor = max_factor
                if rejected and factor > 1.0:
                    factor = 1.0
                h_next = h * factor
                h_abs = h_next if h == h_abs else max(h_next, h_abs)
                break
            if not norm < math.inf:
                norm, trials_finite = 1e10, False
            h_abs = h * max(min_factor, safety * norm ** exponent)
            rejected = True
        if code != DONE:
            break
        steps += 1
        end = t_new
        at = math.nan
        g_new = level - abs(y_new[i_phi])
        if (g_old <= 0 <= g_new) or (g_old >= 0 >= g_new):
            at = event_time(level, t, t_new, y, ks, g_old)
            end = at
        g_old = g_new
        while k_sample < n_samples and samples[k_sample] <= end:
            s = samples[k_sample]
            if s == t_new:
                states[k_sample, :] = y_new
                rates[k_sample, :] = ks[6]
            else:
                dense(y, h, ks, (s - t) / h, ys)
                states[k_sample, :] = ys
                rhs(s, ys, model, rates[k_sample])
                evaluations += 1
            k_sample += 1
        y[:] = y_new
        k1[:] = ks[6]
        t = t_new
        if not math.isnan(at):
            state[6] = at
            code = EVENT
            break
    else:
        if t < t_end:
            code = PAUSED
    state[0], state[1], state[2] = t, h_abs, g_old
    state[3], state[4], state[5] = k_sample, steps, evaluations
    return code



_COMPILED: tuple[Any, ...] = (rhs, fsum_squares, first_step, dense, event_time, step, advance)



def sources_digest() -> str:
    """SHA-256 of the code the kernels are compiled from: the bytecode, names and constants of
    every model function (:data:`_MODEL_FUNCTIONS`, nested functions included), of the kernels
    themselves and the integrator's coefficients.

    numba's cache knows only this file's own date and size: compiled code built from an older
    :func:`~tiltgain.nonlinear.equations.vehicle_rates` (or tyre, valve, signal ...) would be
    loaded as if it were current. :func:`mark_cache` makes the digest part of the cache's
    stamp, so that such code is compiled again. Computed from the code objects: no file is
    read.
    """
    import hashlib
    import types as pytypes

    h = hashlib.sha256(numba.__version__.encode())
    functions = [*_MODEL_FUNCTIONS, *(d.py_func for d in _COMPILED)]
    for fn in functions:
        stack = [fn.__code__]
        while stack:
            code = stack.pop()
            h.update(code.co_qualname.encode() + b"\0" + code.co_code)
            h.update(repr(code.co_names).encode())
            for const in code.co_consts:
                if isinstance(const, pytypes.CodeType):
                    stack.append(const)
                elif isinstance(const, frozenset):     # its repr's order varies by process
                    h.update(repr(sorted(map(repr, const))).encode())
                else:
                    h.update(repr(const).encode())
    h.update(repr([getattr(rk, name) for name in sorted(dir(rk)) if name.startswith("_")
                   and isinstance(getattr(rk, name), (int, float, tuple))]).encode())
    return h.hexdigest()


def mark_cache() -> None:
    """Add :func:`sources_digest` to the source stamp numba's cache of each kernel is checked
    against (the file's date and size): a cache built from other model code is then not
    fresh, and the kernels are compiled again and saved. A numba whose cache does not have
    that stamp compiles afresh in every process instead (correct, slower)."""
    digest = sources_digest()
    for d in _COMPILED:
        try:
            cache_file = d._cache._cache_file
            stamp = cache_file._source_stamp
        except AttributeError:
            from numba.core.caching import NullCache

            d._cache = NullCache()
            continue
        cache_file._source_stamp = (stamp, digest)


mark_cache()
