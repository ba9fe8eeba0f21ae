"""Numbers with units as the files write them: ``"1.56 m"``, checked against a :class:`Bound`.

A value must carry exactly the unit its key declares (nothing is converted, so a value in the
wrong unit cannot slip through). Used by every file reader.
"""

from __future__ import annotations

import math
import re
from typing import Any

from ...params import Bound
from .yaml_reader import shorten

__all__ = ["format_value", "parse_quantity", "parse_number", "parse_bounded"]

_NUMBER = (r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
           r"|[-+]?\.?(?:nan|inf(?:inity)?)")
"""A number as the files write one: ASCII digits only (float() also takes other scripts'
digits, ``١٠``, and ``1_0``), a point, an exponent; ``nan``/``inf`` are matched to be refused
by name."""
_LONGEST = 100   # characters of a value; longer text is refused before it is parsed
_QUANTITY = re.compile(rf"^\s*({_NUMBER})(?![0-9.])\s*(.*?)\s*$", re.IGNORECASE)
_PLAIN = re.compile(rf"\s*({_NUMBER})\s*", re.IGNORECASE)



def format_value(x: float) -> str:
    """A number as an error message shows it (``%g``)."""
    return f"{x:g}"


def parse_number(text: Any) -> float | None:
    """A plain number (int, float or numeric text in ASCII digits) as float, or None."""
    if isinstance(text, bool):
        return None
    if isinstance(text, (int, float)):
        try:
            return float(text)
        except OverflowError:      # an integer beyond the float range (copysign would
            return math.inf if text > 0 else -math.inf   # convert it too, and overflow)
    if isinstance(text, str):
        m = _PLAIN.fullmatch(text) if len(text) <= _LONGEST else None
        if m is None or m.group(1).startswith((".", "+.", "-.")) and "n" in m.group(1).lower():
            return None   # not ASCII number text, or YAML's .nan/.inf as text
        return float(m.group(1))
    return None


def _normalise_unit(unit: str) -> str:
    return unit.replace(" ", "").replace("·", "*")


def parse_quantity(raw: Any, unit: str, bare_ok: bool = False,
                   ) -> tuple[float | None, str | None]:
    """Parse ``"<number> <unit>"`` with exactly the given unit.

    Parameters
    ----------
    raw : any
        The YAML value.
    unit : str
        The unit the value must carry (spaces ignored).
    bare_ok : bool
        Accept a number without unit (command-line values).

    Returns
    -------
    value : float or None
    problem : str or None
        What is wrong, for a :class:`ConfigError`; None when the value is good.
    """
    example = f"e.g. '1.5 {unit}'"
    if isinstance(raw, bool) or raw is None or isinstance(raw, (list, dict)):
        return None, f"expected a number with unit '{unit}' ({example}), got {shorten(raw)}"
    if isinstance(raw, (int, float)):
        x = parse_number(raw)
        if bare_ok:
            if x is None or not math.isfinite(x):
                return None, f"must be a finite number, got {shorten(raw)}"
            return x, None
        return None, f"has no unit: write it as '{shorten(raw)} {unit}'"
    if not isinstance(raw, str) or len(raw) > _LONGEST:
        return None, f"expected a number with unit '{unit}' ({example}), got {shorten(raw)}"
    m = _QUANTITY.match(raw)
    if m is None:
        return None, f"expected a number with unit '{unit}' ({example}), got {shorten(raw)}"
    number, got_unit = float(m.group(1).replace(".", "", 1) if "n" in m.group(1).lower()
                             else m.group(1)), m.group(2)
    if not math.isfinite(number):
        return None, f"must be a finite number, got {shorten(raw)}"
    if not got_unit:
        if bare_ok:
            return number, None
        return None, f"has no unit: write it as '{m.group(1)} {unit}'"
    if _normalise_unit(got_unit) != _normalise_unit(unit):
        return None, f"unit must be '{unit}', got '{got_unit}' (values are not converted)"
    return number, None




def parse_bounded(raw: Any, unit: str, bound: Bound, bare_ok: bool = False,
                  ) -> tuple[float | None, str | None]:
    """:func:`parse_quantity`, then the value checked against ``bound``."""
    x, problem = parse_quantity(raw, unit, bare_ok)
    if problem is not None or x is None:
        return None, problem
    return x, bound.violation(x, unit)
