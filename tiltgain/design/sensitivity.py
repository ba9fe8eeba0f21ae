"""Elasticity of the scheduled gain Kδθ (the gain the table holds) to every numeric vehicle
parameter.

At each speed of the sweep, the elasticity of the gain to a parameter p is the percent change
of Kδθ per percent change of p::

    E = (p/K)·dK/dp ≈ (K(p·(1+h)) − K(p·(1−h))) / (2·h·K(p))

with K from the exact minimum-gain solver (:mod:`tiltgain.design.batch`, the same gains as
the scalar sweep), all other values held at the file's. It is computed by central differences
at two relative steps; where the two disagree the gain is not smooth in p there (the
frequency that limits the gain jumps, or the row is pinned at k_max or changes status), and
the pair is reported. A parameter whose value is 0 has elasticity 0 by definition (its
relative change is meaningless) and is marked so. Parameters the linear model does not read
(tyre Magic Formula, non-linear settings, C_e, P_s) come out as exactly 0.

The gain differentiated is the one the table of the same file holds (:func:`batch_sweep`
under the file's ``sweep.infeasible``, as :func:`~tiltgain.design.sweep.sweep` decides): at a
speed where no gain meets the criterion, under ``hold`` K*, the gain at the feasibility
boundary V* on the row's side (status ``held``; the boundary of each perturbed vehicle is its
own, so the elasticity is that of K*, a smooth function of the parameters through V*), under
``least-rise`` the least-rise gain (status ``least-rise``; the minimax gain, usually not smooth:
the two steps disagree). Under ``fail`` the table has no gain there: those rows carry the
least-rise gain, status ``infeasible``. A perturbed vehicle whose row changes status (a row
next to V*) is not smooth there either, and the steps disagree.

The derivative is partial: a, b and L are separate inputs of the model (the file's check
a + b = L is not re-imposed), as are m and m_c + m_r.

Nothing here reads files or draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..errors import ModelError
from ..linear.param_set import ParamSet, numeric_keys
from ..linear.vehicle_system import vehicle_blocks
from ..units import ms_to_kmh
from .batch import UNSTABLE, batch_sweep

__all__ = ["Sensitivity", "sensitivity", "STEPS"]

STEPS = (1e-3, 1e-4)
"""Relative steps h of the two central differences: the first is reported, the second checks."""


@dataclass(frozen=True)
class Sensitivity:
    """Elasticities of Kδθ at every speed.

    Attributes
    ----------
    config : Config
    speeds : ndarray
        [m/s], shape (S,).
    gain : ndarray
        Nominal Kδθ [rad/rad], shape (S,).
    status : tuple of str
        Nominal row status per speed, as the table of the same file has it: ``ok``, ``held``
        (no gain meets the criterion: the elasticity is that of K*), ``least-rise`` (that of
        the least-rise gain), ``infeasible`` (under ``fail``: that of the least-rise gain,
        which no table holds) or ``unstable``.
    keys : tuple of str
        Dotted parameter keys, sorted by influence (largest first), shape (P,).
    values : ndarray
        Parameter values [SI], shape (P,).
    assumed : ndarray of bool
        True where the vehicle file marks the value as assumed, shape (P,).
    elasticity : ndarray
        At the first step of :data:`STEPS` [%/%], shape (P, S).
    elasticity_check : ndarray
        At the second step, shape (P, S).
    agree : ndarray of bool
        Whether the two agree (within 1 % of the larger, or 1e-4 absolute), shape (P, S);
        False where ``unstable``.
    influence : ndarray
        Largest |elasticity| over the speeds, shape (P,).
    steps : tuple of float
    unstable : ndarray of bool
        True where a perturbed vehicle (p·(1±h), either step) has an unstable linear model,
        so there is no derivative: ``elasticity`` holds 0 there only as a placeholder (the
        tables leave the cell empty), shape (P, S).
    """

    config: Config
    speeds: np.ndarray
    gain: np.ndarray
    status: tuple[str, ...]
    keys: tuple[str, ...]
    values: np.ndarray
    assumed: np.ndarray
    elasticity: np.ndarray
    elasticity_check: np.ndarray
    agree: np.ndarray
    influence: np.ndarray
    steps: tuple[float, float]
    unstable: np.ndarray | None = None

    def unstable_cells(self) -> list[tuple[str, float]]:
        """(key, speed [m/s]) where a perturbed vehicle is unstable (no elasticity)."""
        if self.unstable is None:
            return []
        return [(self.keys[p], float(self.speeds[s]))
                for p, s in zip(*np.nonzero(self.unstable), strict=True)]

    def disagreements(self) -> list[tuple[str, float, float, float]]:
        """(key, speed [m/s], elasticity, check) where the two steps disagree (cells where a
        perturbed vehicle is unstable are in :meth:`unstable_cells` instead)."""
        out = []
        bad = ~self.agree if self.unstable is None else ~self.agree & ~self.unstable
        for p, s in zip(*np.nonzero(bad), strict=True):
            out.append((self.keys[p], float(self.speeds[s]), float(self.elasticity[p, s]),
                        float(self.elasticity_check[p, s])))
        return out


def sensitivity(config: Config, keys: tuple[str, ...] | None = None,
                steps: tuple[float, float] = STEPS) -> Sensitivity:
    """Elasticity of Kδθ to each parameter at each speed of the configured sweep.

    Parameters
    ----------
    config : Config
    keys : tuple of str, optional
        Dotted parameter keys; default: every numeric vehicle parameter.
    steps : (float, float)
        Relative steps of the two central differences.

    Returns
    -------
    Sensitivity

    Raises
    ------
    ModelError
        If the nominal vehicle's linear model cannot be used at a speed of the sweep (an
        unstable block, no net roll stiffness), as :func:`~tiltgain.design.sweep.sweep`
        raises: one line naming the speed and the block.
    """
    for speed in config.sweep.speeds_ms:
        vehicle_blocks(config.vehicle, speed)  # raises ModelError naming speed and block
    keys = tuple(keys or numeric_keys())
    base = ParamSet.single(config.vehicle)
    values = np.array([float(base.get(k)[0]) for k in keys])
    # One batch: the nominal vehicle, then for each key and step p·(1+h) and p·(1−h).
    columns = {k: np.full(1 + 4 * len(keys), v) for k, v in zip(keys, values, strict=True)}
    for i, k in enumerate(keys):
        for j, h in enumerate(steps):
            columns[k][1 + 4 * i + 2 * j] = values[i] * (1.0 + h)
            columns[k][1 + 4 * i + 2 * j + 1] = values[i] * (1.0 - h)
    # The table's gain at every row: rows that miss the criterion are decided by the file's
    # sweep.infeasible, each perturbed vehicle by its own boundaries (hold: its own K*).
    res = batch_sweep(config, ParamSet.from_values(config.vehicle, columns))
    k0 = res.K_dtheta[0]
    bad = np.flatnonzero(res.status[0] == UNSTABLE)
    if bad.size:  # the batch solver's own test of the nominal vehicle (the blocks passed)
        raise ModelError(f"at {ms_to_kmh(res.speeds[bad[0]]):g} km/h the linear model of the "
                         "vehicle is unstable; the elasticities cannot be computed there")
    P = len(keys)
    gains = res.K_dtheta[1:].reshape(P, 2, 2, -1)  # key, step, sign, speed
    status = res.status[1:].reshape(P, 2, 2, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = (gains[:, :, 0] - gains[:, :, 1]) / (2.0 * np.asarray(steps)[None, :, None]
                                                 * k0[None, None, :])
    zero = (values == 0)[:, None, None] | (k0 == 0)[None, None, :]
    # Rounded to 1e-6 %/%: rounding noise of the solver (1e-11) reads as 0.
    e = np.round(np.where(zero | ~np.isfinite(e), 0.0, e), 6) + 0.0
    # A perturbed vehicle that is unstable gives no derivative: a placeholder 0,
    # marked unstable (the tables leave it empty), never counted as agreeing.
    unstable = np.any(status == UNSTABLE, axis=(1, 2))
    e[:, 0] = np.where(unstable, 0.0, e[:, 0])
    e[:, 1] = np.where(unstable, 0.0, e[:, 1])
    e1, e2 = e[:, 0], e[:, 1]
    agree = (np.abs(e1 - e2) <= 0.01 * np.maximum(np.abs(e1), np.abs(e2)) + 1e-4) & ~unstable
    influence = np.max(np.abs(e1), axis=1)
    order = sorted(range(P), key=lambda p: (-influence[p], keys[p]))
    assumed = np.array([k in config.assumptions for k in keys])
    return Sensitivity(config=config, speeds=res.speeds, gain=k0,
                       status=tuple(res.status_text()[0]),
                       keys=tuple(keys[p] for p in order), values=values[order],
                       assumed=assumed[order], elasticity=e1[order],
                       elasticity_check=e2[order], agree=agree[order],
                       influence=influence[order], steps=(float(steps[0]), float(steps[1])),
                       unstable=unstable[order])
