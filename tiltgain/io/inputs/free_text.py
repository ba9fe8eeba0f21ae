"""The free text of an input file (a vehicle's or a manoeuvre's ``name``, a manoeuvre's
``description``): printable text of bounded length.

Every output carries a name (provenance, metrics, plot titles, the terminal): a control
character, a line break or an invisible format character (a bidirectional override, a
zero-width space) would split a line, reorder what a reader sees or hide text, and a text of
unbounded length would swamp every output. A manoeuvre's description goes only into the JSON
outputs, which escape it, so it may have line breaks (``line_breaks``). Each writer still
escapes the text for its format.
"""

from __future__ import annotations

from ...errors import ConfigError

__all__ = ["MAX_NAME_LENGTH", "MAX_DESCRIPTION_LENGTH", "printable_text"]

MAX_NAME_LENGTH = 200
"""The longest ``name`` of a vehicle or a manoeuvre [characters] (it is in every output's
provenance)."""
MAX_DESCRIPTION_LENGTH = 2000
"""The longest ``description`` of a manoeuvre [characters] (an assumption of this tool: a
paragraph; the bundled ones have under 300)."""


def printable_text(text: str, where: str, key: str, limit: int = MAX_NAME_LENGTH,
                   line_breaks: bool = False) -> str:
    """``text`` without its leading and trailing white space, when that is printable.

    Parameters
    ----------
    text : str
        The value as read from the file.
    where : str
        The file (and line) it is read from, for the message.
    key : str
        Its key, for the message.
    limit : int
        The most characters allowed [characters].
    line_breaks : bool
        Allow line breaks (``\n``, as YAML reads every line break): a text that only the
        JSON outputs carry, escaped there (a manoeuvre's ``description``).

    Raises
    ------
    ConfigError
        Naming ``where`` and ``key``, when the stripped text is longer than ``limit`` or holds a
        character that is not printable (:meth:`str.isprintable`: control characters, line
        breaks, format characters such as U+202E, separators other than the space), with that
        character and its position (1-based, in ``text``).
    """
    stripped = text.strip()
    allowed = "\n" if line_breaks else ""
    if len(stripped) > limit or not all(c.isprintable() or c in allowed for c in stripped):
        bad = next((c for c in stripped if not (c.isprintable() or c in allowed)), None)
        what = (f"{len(stripped)} characters" if bad is None else
                f"a character that is not printable, U+{ord(bad):04X} ({bad!r}), at "
                f"position {text.index(bad) + 1}")
        banned = ("control characters or invisible format characters" if line_breaks else
                  "control characters, line breaks or invisible format characters")
        raise ConfigError(where, key, f"must be printable text of at most {limit} characters "
                                      f"(no {banned}), got {what}")
    return stripped
