"""Studies: which vehicles to run, sampled from ranges and distributions of parameters.

A :class:`StudySpec` names a base vehicle (a Config), optional variant vehicles (whole files
that replace the base), and distributions for any numeric parameters:

``uniform(lo, hi)``
    uniform between lo and hi;
``normal(mean, sd)``
    normal, truncated at mean ± 3·sd (so that a few samples in a million do not land on
    unphysical values; an assumption stated in docs/scale.md).

Vehicles are sampled on a ``grid`` (every combination of ``grid_points`` levels per
parameter — equally spaced for uniform, equal-probability quantiles for normal — and every
variant), at ``random`` with a seed, by Latin hypercube (``lhs``) or by a scrambled ``sobol``
sequence (``scipy.stats.qmc``). For the random methods the variant is one more dimension,
picked uniformly. The samples depend only on the spec (and the seed), never on how the work
is split later.

Every vehicle has a digest (SHA-256 of its variant's config digest and its sampled values);
the study has one too. They address the cached chunks of a resumed study.

Nothing here reads files.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Config

__all__ = ["Distribution", "Check", "StudySpec", "Samples", "METHODS", "sample"]

METHODS = ("grid", "random", "lhs", "sobol")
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
        """Map points of [0, 1) to the distribution (inverse CDF)."""
        if self.kind == "uniform":
            return self.a + u * (self.b - self.a)
        from scipy.stats import norm

        lo, hi = norm.cdf(-TRUNCATE_SD), norm.cdf(TRUNCATE_SD)
        return np.asarray(self.a + self.b * norm.ppf(lo + u * (hi - lo)), dtype=float)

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
        Column suffix, e.g. ``"step-ayd_30kmh"``.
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


@dataclass(frozen=True)
class Samples:
    """The sampled vehicles of a study.

    Attributes
    ----------
    keys : tuple of str
        Sampled parameters.
    values : ndarray
        Shape (N, len(keys)) [SI].
    variant : ndarray of int
        Index into the spec's variants (-1: the base), shape (N,).
    labels : tuple of str
        Variant label of each vehicle (``"base"``).
    digests : tuple of str
        Digest of each vehicle.
    """

    keys: tuple[str, ...]
    values: np.ndarray
    variant: np.ndarray
    labels: tuple[str, ...]
    digests: tuple[str, ...]

    @property
    def size(self) -> int:
        return int(self.variant.size)


def _unit_points(method: str, n: int, d: int, seed: int) -> np.ndarray:
    if d == 0:
        return np.zeros((n, 0))
    if method == "random":
        return np.random.default_rng(seed).random((n, d))
    from scipy.stats import qmc

    if method == "lhs":
        return np.asarray(qmc.LatinHypercube(d=d, seed=seed).random(n), dtype=float)
    if method == "sobol":
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "balance properties" for n not a power of 2
            return np.asarray(qmc.Sobol(d=d, scramble=True, seed=seed).random(n), dtype=float)
    raise ValueError(f"unknown sampling method {method!r}; expected one of {METHODS}")


def sample(spec: StudySpec) -> Samples:
    """The study's vehicles, in a fixed order.

    Returns
    -------
    Samples
    """
    keys = tuple(spec.parameters)
    dists = [spec.parameters[k] for k in keys]
    n_var = len(spec.variants)
    if spec.method == "grid":
        axes = [d.levels(spec.grid_points) for d in dists]
        axes.append(np.arange(n_var) if n_var else np.array([-1]))
        mesh = np.meshgrid(*axes, indexing="ij")
        flat = [m.reshape(-1) for m in mesh]
        values = np.stack(flat[:-1], axis=1) if keys else np.zeros((flat[-1].size, 0))
        variant = flat[-1].astype(int)
    else:
        d = len(keys) + (1 if n_var > 1 else 0)
        u = _unit_points(spec.method, spec.samples, d, spec.seed)
        values = np.stack([dist.from_unit(u[:, i]) for i, dist in enumerate(dists)], axis=1) \
            if keys else np.zeros((spec.samples, 0))
        if n_var > 1:
            variant = np.minimum((u[:, -1] * n_var).astype(int), n_var - 1)
        else:
            variant = np.full(spec.samples, 0 if n_var == 1 else -1)
    labels = tuple("base" if v < 0 else spec.variants[v][0] for v in variant)
    bases = [c.digest() for _, c in spec.variants] or [spec.base.digest()]
    digests = []
    for i in range(variant.size):
        base = bases[max(int(variant[i]), 0)]
        text = base + "|" + "|".join(f"{k}={values[i, j]!r}" for j, k in enumerate(keys))
        digests.append(hashlib.sha256(text.encode()).hexdigest())
    return Samples(keys=keys, values=values, variant=variant, labels=labels,
                   digests=tuple(digests))
