"""Environment variables that switch something on or off: one reading for all of them.

``CI`` (no progress line), ``TILTGAIN_DEBUG`` (tracebacks) and ``TILTGAIN_PLOT_WORKER``
(drawing children) are read by :func:`switched_on`: unset means the default; empty, ``0``,
``false``, ``no`` and ``off`` (any case, spaces ignored) mean off; anything else on.
"""

from __future__ import annotations

import os

__all__ = ["OFF", "switched_on"]

OFF = frozenset({"", "0", "false", "no", "off"})
"""The values that mean off."""


def switched_on(name: str, default: bool = False) -> bool:
    """Whether the environment variable ``name`` is on (``default`` when it is unset)."""
    value = os.environ.get(name)
    if value is None:
        return default
    return value.strip().lower() not in OFF
