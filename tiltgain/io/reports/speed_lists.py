"""How a check names speeds: a count, a list of speeds (the first eight), the grid change."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["count", "speed_order", "speeds", "grid_text"]


def count(n: int, what: str) -> str:
    """``1 speed``, ``3 speeds``."""
    return f"{n} {what}{'s' if n != 1 else ''}"


def speed_order(keys: set[str]) -> list[str]:
    """Row keys in increasing speed [km/h]; keys that are not numbers last, by name."""
    def value(key: str) -> tuple[int, float, str]:
        try:
            return 0, float(key), key
        except ValueError:
            return 1, 0.0, key
    return sorted(keys, key=value)


def speeds(keys: Sequence[str]) -> str:
    """``3 speeds {} (30.0, 60.0, 90.0 km/h)``: a template for the verb."""
    shown = ", ".join(keys[:8]) + (f" and {len(keys) - 8} more" if len(keys) > 8 else "")
    return f"{count(len(keys), 'speed')} {{}} ({shown} km/h)"


def grid_text(added: Sequence[str], removed: Sequence[str]) -> str:
    """The breakpoints changed: the speeds added and removed."""
    parts = ([speeds(added).format("added")] if added else []) + \
        ([speeds(removed).format("removed")] if removed else [])
    return ("the breakpoints changed: " + "; ".join(parts)
            + "; rows are compared at the speeds both tables have")
