"""Studies: which vehicles to run, sampled from ranges and distributions of parameters.

A :class:`StudySpec` names a base vehicle (a Config), optional variant vehicles (whole files
that replace the base), and distributions for any numeric parameters:

``uniform(lo, hi)``
    uniform between lo and hi;
``normal(mean, sd)``
    normal, truncated at mean ± 3·sd (so that a few samples in a million do not land on
    unphysical values; an assumption stated in docs/scale.md), by the inverse CDF of the
    standard library (``statistics.NormalDist``: Wichura's AS241, accurate to about 1e-16).

Vehicles are sampled on a ``grid`` (every combination of ``grid_points`` levels per
parameter — equally spaced for uniform, equal-probability quantiles for normal — and every
variant), at ``random`` with a seed, by Latin hypercube (``lhs``) or by a scrambled ``sobol``
sequence (``scipy.stats.qmc``). For the random methods the variant is one more dimension,
picked uniformly. The samples depend only on the spec (and the seed), never on how the work
is split later.

A study of any size is drawn in slices (:class:`Sampler`), each the same bits as the whole
draw gives there, so sampling streams with the rest of the study. Every vehicle has a digest
(SHA-256 of its variant's config digest and its sampled values); the study has one too. Every
sampled vehicle is checked as ``validate`` checks a file (:func:`sample_checks`, the cross-
checks of :mod:`tiltgain.vehicle_checks`): one that fails is not a vehicle.

Nothing here reads files.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Config
from ..vehicle_checks import KEYS, failed_check, vehicle_values
from .schedule import STATUSES

__all__ = ["Distribution", "Check", "StudySpec", "Samples", "Sampler", "ScrambledSobol",
           "METHODS", "sample", "sample_checks", "INCONSISTENT", "STUDY_STATUS"]

METHODS = ("grid", "random", "lhs", "sobol")
INCONSISTENT = "inconsistent"
"""The status of every speed of a sampled vehicle that fails a vehicle cross-check
(:func:`sample_checks`): it is not a vehicle, so it has no gain."""
STUDY_STATUS = (*STATUSES, INCONSISTENT)
"""Statuses of a study's rows: the sweep's (:data:`tiltgain.design.schedule.STATUSES`, in its
codes) and :data:`INCONSISTENT` (the next code)."""
TRUNCATE_SD = 3.0
"""Normal distributions are truncated at mean ± this many standard deviations."""


@dataclass(frozen=True)
class Distribution:
    """A parameter's spread [SI].

    Attributes
    ----------
    kind : {"uniform", "normal"}
    a, b : float
        lo, hi for uniform; mean, standard deviation for normal.
    """

    kind: str
    a: float
    b: float

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Map points of [0, 1) to the distribution (inverse CDF), inside :meth:`support`."""
        if self.kind == "uniform":
            return np.clip(self.a + u * (self.b - self.a), *self.support())
        import math
        import statistics

        # The standard normal's CDF at ±3 sd and its inverse: the standard library's (AS241,
        # Wichura 1988, accurate to about 1e-16; no scipy.special import, 0.3 s).
        lo = 0.5 * math.erfc(TRUNCATE_SD / math.sqrt(2.0))
        hi = 0.5 * math.erfc(-TRUNCATE_SD / math.sqrt(2.0))
        inverse = statistics.NormalDist().inv_cdf
        p = np.asarray(lo + np.asarray(u, dtype=float) * (hi - lo), dtype=float)
        z = np.fromiter((inverse(x) for x in p.reshape(-1).tolist()), dtype=float,
                        count=p.size).reshape(p.shape)
        return np.clip(self.a + self.b * z, *self.support())   # not 1 ulp beyond its ends

    def levels(self, n: int) -> np.ndarray:
        """``n`` grid levels: equally spaced ends included (uniform), quantiles (normal)."""
        if n == 1:
            return np.array([self.a if self.kind == "normal" else 0.5 * (self.a + self.b)])
        if self.kind == "uniform":
            return np.linspace(self.a, self.b, n)
        return self.from_unit((np.arange(n) + 0.5) / n)

    def support(self) -> tuple[float, float]:
        """Smallest and largest value a sample can take."""
        if self.kind == "uniform":
            return min(self.a, self.b), max(self.a, self.b)
        return self.a - TRUNCATE_SD * self.b, self.a + TRUNCATE_SD * self.b


@dataclass(frozen=True)
class Check:
    """A non-linear manoeuvre every vehicle of a study runs after its sweep.

    Attributes
    ----------
    label : str
        Column suffix, e.g. ``"step_ayd_30kmh"`` (letters, digits and _ only).
    manoeuvre : Manoeuvre
        (:class:`tiltgain.nonlinear.manoeuvre.Manoeuvre`; kept untyped here, design does not
        import the non-linear model.)
    speed : float
        [m/s].
    gain : float or None
        A fixed Kδθ [rad/rad], or None for the vehicle's own schedule at that speed.
    """

    label: str
    manoeuvre: Any
    speed: float
    gain: float | None = None

    def key(self) -> list[str]:
        """What decides the check's results, for the study digest."""
        man = self.manoeuvre
        if dataclasses.is_dataclass(man) and hasattr(man, "source"):
            man = dataclasses.replace(man, source="")  # type: ignore[type-var]
        return [self.label, repr(man), repr(self.speed), repr(self.gain)]


@dataclass(frozen=True)
class StudySpec:
    """What a study samples.

    Attributes
    ----------
    name : str
    base : Config
        The vehicle every sample starts from (and whose sweep settings every vehicle uses).
    parameters : dict
        Dotted key -> Distribution.
    variants : tuple of (label, Config)
        Whole vehicles that replace the base (empty: the base only).
    method : str
        One of :data:`METHODS`.
    samples : int
        Number of vehicles (random methods).
    seed : int
    grid_points : int
        Levels per parameter (grid).
    checks : tuple of Check
        Non-linear manoeuvres every vehicle runs (none: the linear sweep only).
    source : str
        Where the spec came from, for messages.
    time_limit, engine : float or None, str
        Wall-clock limit of each check's integration [s], and its integrator
        (:func:`~tiltgain.nonlinear.engine.choose_engine`); not part of the digest.
    """

    name: str
    base: Config
    parameters: dict[str, Distribution]
    variants: tuple[tuple[str, Config], ...] = ()
    method: str = "sobol"
    samples: int = 1000
    seed: int = 0
    grid_points: int = 3
    checks: tuple[Check, ...] = ()
    source: str = field(default="", compare=False)
    time_limit: float | None = field(default=None, compare=False)
    engine: str = field(default="auto", compare=False)

    def digest(self) -> str:
        """SHA-256 of everything that decides the samples and their results."""
        doc = {"base": self.base.digest(), "method": self.method, "seed": self.seed,
               "samples": self.samples if self.method != "grid" else None,
               "grid_points": self.grid_points if self.method == "grid" else None,
               "parameters": {k: [d.kind, repr(d.a), repr(d.b)]
                              for k, d in sorted(self.parameters.items())},
               "variants": [[label, c.digest()] for label, c in self.variants]}
        if self.checks:
            doc["checks"] = [c.key() for c in self.checks]
        text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def size(self) -> int:
        """Number of vehicles the study samples (every grid point and variant, or
        ``samples``)."""
        if self.method == "grid":
            return int(self.grid_points ** len(self.parameters)) * max(len(self.variants), 1)
        return self.samples


@dataclass(frozen=True)
class Samples:
    """Sampled vehicles of a study (all of them, or a slice of them: :meth:`Sampler.take`).

    Attributes
    ----------
    keys : tuple of str
        Sampled parameters.
    values : ndarray
        Shape (n, len(keys)) [SI].
    variant : ndarray of int
        Index into the spec's variants (-1: the base), shape (n,).
    labels : tuple of str
        Variant label of each vehicle (``"base"``).
    bases : tuple of str
        Config digest of each variant (of the base vehicle without variants), the first
        part of each vehicle's digest.
    start : int
        Position of the first of them in the study.
    """

    keys: tuple[str, ...]
    values: np.ndarray
    variant: np.ndarray
    labels: tuple[str, ...]
    bases: tuple[str, ...] = ()
    start: int = 0

    @property
    def size(self) -> int:
        return int(self.variant.size)

    @functools.cached_property
    def digests(self) -> tuple[str, ...]:
        """SHA-256 of each vehicle: its variant's config digest, the sampled keys and the
        values' IEEE-754 bytes (computed when asked for, about 1 µs a vehicle)."""
        head = [f"{b}|{','.join(self.keys)}|".encode() for b in self.bases or ("",)]
        rows = np.ascontiguousarray(self.values, dtype="<f8")
        var = np.maximum(self.variant, 0)
        return tuple(hashlib.sha256(head[int(v)] + rows[i].tobytes()).hexdigest()
                     for i, v in enumerate(var.tolist()))

    def content_digest(self) -> str:
        """SHA-256 of every value and variant of these vehicles, in order (what a chunk of
        them is addressed by)."""
        h = hashlib.sha256(",".join(self.keys).encode())
        h.update(np.ascontiguousarray(self.values, dtype="<f8").tobytes())
        h.update(np.ascontiguousarray(self.variant, dtype="<i8").tobytes())
        return h.hexdigest()


class Sampler:
    """The vehicles of a study, drawn in any slice without drawing the others.

    The values of a slice are those the whole draw gives at its positions, bit for bit:
    ``grid`` by index arithmetic, ``random`` by advancing the generator, ``sobol`` by
    skipping ahead in the sequence, ``lhs`` from one permutation per parameter (held as
    int32, 4 bytes per vehicle and parameter) and uniform draws skipped ahead. So a study of
    10^7 vehicles is sampled chunk by chunk in bounded memory, and the chunks do not depend
    on how the study is cut.

    Parameters
    ----------
    spec : StudySpec
    """

    def __init__(self, spec: StudySpec):
        self.spec = spec
        self.keys = tuple(spec.parameters)
        self.dists = [spec.parameters[k] for k in self.keys]
        self.n_var = len(spec.variants)
        self.size = spec.size
        self.bases = tuple(c.digest() for _, c in spec.variants) or (spec.base.digest(),)
        self.dims = len(self.keys) + (1 if self.n_var > 1 else 0)
        self._perms: np.ndarray | None = None
        self._sobol: ScrambledSobol | None = None
        if spec.method == "grid":
            self._axes = [d.levels(spec.grid_points) for d in self.dists]
            self._shape = (*(a.size for a in self._axes), max(self.n_var, 1))
        elif spec.method not in ("random", "lhs", "sobol"):
            raise ValueError(f"unknown sampling method {spec.method!r}; expected one of "
                             f"{METHODS}")

    def take(self, start: int, stop: int) -> Samples:
        """The vehicles at positions [start, stop) of the study."""
        start, stop = max(0, start), min(stop, self.size)
        n = max(stop - start, 0)
        if self.spec.method == "grid":
            idx = np.unravel_index(np.arange(start, stop), self._shape)
            values = (np.stack([a[i] for a, i in zip(self._axes, idx[:-1], strict=True)],
                               axis=1) if self.keys else np.zeros((n, 0)))
            variant = (idx[-1].astype(int) if self.n_var else np.full(n, -1))
        else:
            u = self._unit(start, stop)
            values = (np.stack([d.from_unit(u[:, i]) for i, d in enumerate(self.dists)],
                               axis=1) if self.keys else np.zeros((n, 0)))
            if self.n_var > 1:
                variant = np.minimum((u[:, -1] * self.n_var).astype(int), self.n_var - 1)
            else:
                variant = np.full(n, 0 if self.n_var == 1 else -1)
        labels = tuple("base" if v < 0 else self.spec.variants[v][0] for v in variant.tolist())
        return Samples(keys=self.keys, values=values, variant=variant, labels=labels,
                       bases=self.bases, start=start)

    def _unit(self, start: int, stop: int) -> np.ndarray:
        """Points of [0, 1)^dims at positions [start, stop) of the study's sequence."""
        n, d, seed = stop - start, self.dims, self.spec.seed
        if d == 0:
            return np.zeros((n, 0))
        method = self.spec.method
        if method == "random":   # one double per draw: skip start·d draws
            return _generator(seed, start * d).random((n, d))
        if method == "sobol":
            if self._sobol is None:
                self._sobol = ScrambledSobol(d, seed)
            points: np.ndarray = self._sobol.points(start, stop)
            return points
        # lhs: the uniform draws of all points first (n·d of them), then one shuffle per
        # parameter, as scipy.stats.qmc.LatinHypercube(d, seed=seed).random(N) does.
        if self._perms is None:
            gen = _generator(seed, self.size * d)
            perms = np.tile(np.arange(1, self.size + 1, dtype=np.int32), (d, 1))
            for i in range(d):
                gen.shuffle(perms[i, :])
            self._perms = perms
        jitter = _generator(seed, start * d).uniform(size=(n, d))
        return (self._perms[:, start:stop].T - jitter) / self.size


class ScrambledSobol:
    """Points of the scrambled Sobol' sequence of ``scipy.stats.qmc.Sobol(d, scramble=True,
    seed=seed)``, bit for bit, at any positions, without importing ``scipy.stats``.

    The direction numbers are Joe and Kuo's (new-joe-kuo-6.21201, read from the file scipy
    ships); the scrambling is scipy's: a random digital shift and a left linear matrix
    scramble (LMS), both drawn from ``numpy.random.default_rng(seed)`` in scipy's order. The
    point at position k is ``(shift XOR the direction numbers of the bits of gray(k)) ·
    2^-30``, so a slice is computed directly (scipy's ``fast_forward`` walks the sequence).
    ``tests/test_study.py`` compares it with scipy for several dimensions, seeds and slices.

    Parameters
    ----------
    d : int
        Dimension.
    seed : int
    """

    BITS = 30

    def __init__(self, d: int, seed: int):
        bits = self.BITS
        poly, vinit = _direction_numbers(d)
        v = np.zeros((d, bits), dtype=np.uint64)
        v[0, :] = 1
        for k in range(1, d):
            p = int(poly[k])
            m = p.bit_length() - 1
            v[k, :m] = vinit[k, :m]
            for j in range(m, bits):
                new = int(v[k, j - m])
                for i in range(m):
                    if (p >> (m - 1 - i)) & 1:
                        new ^= int(v[k, j - i - 1]) << (i + 1)
                v[k, j] = new
        v = v << np.arange(bits - 1, -1, -1, dtype=np.uint64)[None, :]
        rng = np.random.default_rng(seed)
        shift_bits = rng.integers(0, 2, size=(d, bits), dtype=np.uint32)
        self.shift = (shift_bits.astype(np.uint64) << np.arange(bits, dtype=np.uint64)).sum(
            axis=1)
        ltm = np.tril(rng.integers(0, 2, size=(d, bits, bits), dtype=np.uint32))
        ltm[:, np.arange(bits), np.arange(bits)] = 1
        weights = np.uint64(1) << np.arange(bits - 1, -1, -1, dtype=np.uint64)
        rows = (ltm.astype(np.uint64) * weights[None, None, :]).sum(axis=2)  # (d, bits)
        scrambled = np.zeros_like(v)
        for k in range(d):
            for j in range(bits):
                vkj = int(v[k, j])
                t2 = 0
                for p in range(bits):
                    t2 |= (bin(int(rows[k, p]) & vkj).count("1") & 1) << (bits - 1 - p)
                scrambled[k, j] = t2
        self.v = scrambled

    def points(self, start: int, stop: int) -> np.ndarray:
        """The points at positions [start, stop), shape (stop − start, d)."""
        if stop > 2 ** self.BITS:
            raise ValueError(f"at most 2^{self.BITS} Sobol' points exist")
        k = np.arange(start, stop, dtype=np.uint64)
        gray = k ^ (k >> np.uint64(1))
        x = np.broadcast_to(self.shift, (k.size, self.shift.size)).copy()
        for b in range(self.BITS):
            on = ((gray >> np.uint64(b)) & np.uint64(1)).astype(bool)
            if on.any():
                x[on] ^= self.v[:, b]
        out: np.ndarray = x.astype(np.float64) * (1.0 / 2 ** self.BITS)
        return out


def _direction_numbers(d: int) -> tuple[np.ndarray, np.ndarray]:
    """The first ``d`` primitive polynomials and initial direction numbers of Joe and Kuo,
    from ``scipy/stats/_sobol_direction_numbers.npz`` (found without importing
    ``scipy.stats``)."""
    import importlib.util
    import os

    spec = importlib.util.find_spec("scipy")
    folders = list(spec.submodule_search_locations or []) if spec else []
    for folder in folders:
        path = os.path.join(folder, "stats", "_sobol_direction_numbers.npz")
        if os.path.isfile(path):
            with np.load(path) as data:
                return data["poly"][:d].astype(np.uint64), data["vinit"][:d].astype(np.uint64)
    raise RuntimeError("scipy's Sobol' direction numbers (scipy/stats/"
                       "_sobol_direction_numbers.npz) were not found")  # pragma: no cover


def _generator(seed: int, skip: int) -> np.random.Generator:
    """``numpy.random.default_rng(seed)`` with its first ``skip`` 64-bit draws skipped (one
    double is one draw)."""
    return np.random.Generator(np.random.PCG64(seed).advance(skip))


def sample(spec: StudySpec) -> Samples:
    """Every vehicle of the study (:class:`Samples`), in a fixed order (:class:`Sampler`
    draws them in slices)."""
    return Sampler(spec).take(0, spec.size)


def sample_checks(spec: StudySpec, samples: Samples) -> np.ndarray:
    """The vehicle cross-check each sampled vehicle fails (index into
    :data:`tiltgain.vehicle_checks.CROSS_CHECKS`), -1 where it is a vehicle.

    Every sample is checked as ``validate`` checks a vehicle file
    (:func:`tiltgain.vehicle_checks.failed_check`): its variant's values with the sampled
    ones put in.

    Returns
    -------
    ndarray of int8
        Shape (n,).
    """
    out = np.full(samples.size, -1, dtype=np.int8)
    column = {k: j for j, k in enumerate(samples.keys)}
    for v in np.unique(samples.variant):
        pos = np.flatnonzero(samples.variant == v)
        base = spec.base if v < 0 else spec.variants[int(v)][1]
        values: dict[str, Any] = vehicle_values(base.vehicle)
        for key in KEYS:
            if key in column:
                values[key] = samples.values[pos, column[key]]
        out[pos] = np.broadcast_to(failed_check(values), pos.shape)
    return out
