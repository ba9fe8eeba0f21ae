"""Unit conversion at the boundary: the only place km/h, degrees and decibels meet SI.

Everything below the command line and the table writers works in SI (speeds [m/s], angles
[rad], frequencies [Hz]); a person types and reads speeds in km/h and angles in degrees. These
functions are the one conversion of each.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    import numpy as np

_Speed = TypeVar("_Speed", float, "np.ndarray")
__all__ = ["KMH_PER_MS", "kmh_to_ms", "ms_to_kmh", "deg_to_rad"]

KMH_PER_MS = 3.6
"""km/h in one m/s."""


def kmh_to_ms(speed_kmh: _Speed) -> _Speed:
    """Speed [km/h] -> speed [m/s] (a float or an array)."""
    return speed_kmh / KMH_PER_MS


def ms_to_kmh(speed: _Speed) -> _Speed:
    """Speed [m/s] -> speed [km/h] (a float or an array)."""
    return speed * KMH_PER_MS


def deg_to_rad(angle_deg: float) -> float:
    """Angle [deg] -> angle [rad]."""
    return math.radians(angle_deg)
