"""The text conventions of every output: numbers at 6 significant digits, deterministic JSON.

Every writer of :mod:`tiltgain.io` formats its numbers with :func:`number` (or, in JSON,
:func:`json_text` and :func:`rounded`), so the outputs of one run agree with each other and
the same inputs give byte-identical files. Nothing that varies between runs (time, paths,
user) is written.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ...errors import ModelError

__all__ = ["number", "rounded", "json_text"]


def number(x: float) -> str:
    """A float as the tables print it: 6 significant digits, no negative zero.

    Raises
    ------
    ModelError
        If ``x`` is not finite: the last line of defence, so that no NaN or inf ever reaches
        a table, a CSV or a C header (the models check their results before this).
    """
    x = float(x)
    if not math.isfinite(x):
        raise ModelError(f"a non-finite number ({x}) was about to be written to an output "
                         "file; nothing was written")
    text = f"{x:.6g}"
    return "0" if float(text) == 0 else text


def rounded(x: float) -> float:
    """``x`` as the tables write it (6 significant digits), as a float: the value a JSON
    output holds where the CSV beside it holds :func:`number`."""
    return float(number(x))


def json_text(doc: Any) -> str:
    """Deterministic JSON: numbers at 6 significant digits, two-space indent, UTF-8 text.

    A value that has no meaning is written as ``None`` (null) by the writer on purpose; a
    non-finite float is refused (:func:`number` raises ModelError), so a NaN produced by
    mistake can never turn into a silent null.
    """

    def clean(value: Any) -> Any:
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v) for v in value]
        if isinstance(value, float):
            return rounded(value)
        return value

    return json.dumps(clean(doc), indent=2, ensure_ascii=False, allow_nan=False) + "\n"
