"""Column names and units shared by the tables of the studies at scale (sensitivity, robust
schedules, studies): the speed suffix of a column and the unit and symbol of a parameter."""

from __future__ import annotations

import dataclasses

from ...params import SECTIONS
from ...units import ms_to_kmh

__all__ = ["speed_label", "param_column", "param_unit", "param_symbol"]


def speed_label(speed: float) -> str:
    """Column suffix of a speed [m/s]: ``030kmh`` (``12p5kmh`` for 12.5 km/h)."""
    return f"{round(ms_to_kmh(speed), 9):g}".replace(".", "p").zfill(3) + "kmh"


def param_column(key: str) -> str:
    """The column of a dotted vehicle parameter in a table: ``lateral.m`` -> ``lateral__m``.

    Letters, digits and ``_`` only, so every reader keeps it as written (numpy.genfromtxt's
    default ``deletechars`` drops ``.``); the dot becomes ``__``, which no section or key name
    holds, so the key is the column with its first ``__`` written ``.``.
    """
    return key.replace(".", "__", 1)


def _metadata(key: str, item: str) -> str:
    section, name = key.split(".")
    for f in dataclasses.fields(SECTIONS[section]):
        if f.name == name:
            return str(f.metadata.get(item, ""))
    return ""


def param_unit(key: str) -> str:
    """Unit of a dotted vehicle parameter as the file spells it (``""`` if plain)."""
    return _metadata(key, "unit")


def param_symbol(key: str) -> str:
    """The paper's symbol of a dotted vehicle parameter (``""`` if it has none)."""
    return _metadata(key, "symbol")
