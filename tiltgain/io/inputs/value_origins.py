"""Where each value of a vehicle file came from, for the errors of checks on several values.

A vehicle file merged from an ``extends:`` chain (:mod:`.extends`) remembers the file and line
of every key; a value given on the command line comes from its option. A check on several
values (a cross-check, :mod:`tiltgain.vehicle_checks`) that fails is reported at the value set
last, the one that broke it, with where each of the others was set
(:meth:`ValueOrigins.error`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from ...config import Override
from ...errors import ConfigError
from .yaml_reader import where_in

__all__ = ["ValueOrigins"]


@dataclasses.dataclass(frozen=True)
class ValueOrigins:
    """Where each value of a vehicle file came from: a file of its chain (with the line) or
    a command-line option.

    Attributes
    ----------
    source : str
        The file given (the first of the chain).
    data : mapping
        The merged content (each section remembers the file and line of its keys).
    by_key : mapping
        Dotted key -> the :class:`~tiltgain.config.Override` that replaces the file's value.
    chain : tuple of str
        The files merged, the one given first; empty: ``source`` alone.
    """

    source: str
    data: Any
    by_key: Mapping[str, Override]
    chain: tuple[str, ...]

    def of(self, dotted: str) -> tuple[str, str]:
        """(where, who): ``file:line`` or the option, and the file or option alone."""
        if dotted in self.by_key:
            origin = self.by_key[dotted].origin
            return origin, origin
        section, key = dotted.split(".")
        body = self.data.get(section, {})
        files = getattr(body, "files", None) or {}
        return where_in(self.source, body, key), files.get(key, self.source)

    def rank(self, dotted: str) -> int:
        """0 for a command-line value, then the files from the one given to its last base."""
        if dotted in self.by_key:
            return 0
        who = self.of(dotted)[1]
        chain = self.chain or (self.source,)
        return 1 + (chain.index(who) if who in chain else len(chain))

    def error(self, reads: tuple[str, ...], problem: str) -> ConfigError:
        """The error of a check on several values (``reads``, the key it is reported on
        first) that fails.

        When the values all come from one file it names the first key's line. When they come
        from different files (a variant and its base, a value from ``--set``), it names the
        line of the value set last (the variant's, the option), which broke the check, and
        says where each of the others was set."""
        key = reads[0]
        found = {k: self.of(k) for k in reads}
        if len({who for _, who in found.values()}) == 1:
            return ConfigError(found[key][0], key, problem)
        lead = min(reads, key=lambda k: (self.rank(k), reads.index(k)))
        others = ", ".join(f"{k} {'by' if k in self.by_key else 'at'} {found[k][0]}"
                           for k in reads if k != lead)
        text = problem if lead == key else f"makes {key} fail its check: {key} {problem}"
        return ConfigError(found[lead][0], lead, f"{text} ({others})")
