"""What the workflows check of their own arguments before anything is computed (the vehicle
file and the options that override it are checked where they are read): the steering gains a
run is asked for."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from ..errors import ConfigError
from ..params import SweepSettings

__all__ = ["MAX_GAINS", "check_gains"]

MAX_GAINS = 20
"""Most steering gains of one run (``--gain`` given repeatedly)."""


def check_gains(gains: Sequence[float] | None, option: str = "--gain") -> None:
    """Steering gains Kδθ [rad/rad]: each 0 or inside the range ``sweep.k_max`` may take, at
    most :data:`MAX_GAINS`.

    Raises
    ------
    ConfigError
        Naming ``option``.
    """
    bound = next(f for f in dataclasses.fields(SweepSettings) if f.name == "k_max"
                 ).metadata["bound"]
    values = [] if gains is None else [float(k) for k in gains]   # a list, tuple or array
    if len(values) > MAX_GAINS:
        raise ConfigError(option, "", f"given {len(values)} times; at most {MAX_GAINS} "
                                      "gains are allowed in one run")
    for k in values:
        if not (k == 0 or bound.contains(k)):
            raise ConfigError(option, "", f"must be 0 or {bound.text} rad/rad, got {k:.6g}")
