"""The validated vehicle file as a domain object: :class:`Config` and :class:`Override`.

A :class:`Config` is what every computation takes: the model parameters [SI], the sweep
settings, the assumed values with their reasons and the command-line overrides. It is built by
:func:`tiltgain.io.inputs.vehicle_file.load_config` (which reads YAML); this module does no
I/O.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any

from .params import SECTIONS, SweepSettings, VehicleParams

__all__ = ["Config", "Override", "values_digest"]


@dataclass(frozen=True)
class Override:
    """A value given on the command line in place of the file's.

    Parameters
    ----------
    key : str
        Dotted key, e.g. ``"lateral.sigma_f"``.
    value : str
        The value as typed; a quantity without a unit takes the key's unit.
    origin : str
        Where it came from, for error messages (``"--set"``, ``"--band"``, ...).
    """

    key: str
    value: Any
    origin: str = "--set"


@dataclass(frozen=True)
class Config:
    """A validated vehicle file.

    Attributes
    ----------
    source : str
        Path of the file as given.
    name : str
        The vehicle's name from the file.
    vehicle : VehicleParams
        Model parameters [SI].
    sweep : SweepSettings
        What the sweep computes.
    assumptions : dict
        Dotted key -> the reason the file gives for an assumed value.
    notes : tuple of str
        Remarks about the values that are not errors (e.g. m differs from mc + mr).
    overrides : dict
        Dotted key -> value for every value taken from the command line.
    chain : tuple of str
        The files the values were read from: the file given first, then the base it
        ``extends:``, then that file's base, and so on (one entry for a file without base).
    origins : dict
        Dotted key (and ``"name"``) -> where its value came from: a file of the chain, or the
        command-line option (``"--set"``, ``"--steer-demand"``, ...).
    file_digest : str
        SHA-256 of the vehicle file's own resolved values, before any override (see
        :meth:`digest`); empty for a Config built by hand.
    """

    source: str
    name: str
    vehicle: VehicleParams
    sweep: SweepSettings
    assumptions: dict[str, str]
    notes: tuple[str, ...]
    overrides: dict[str, str]
    chain: tuple[str, ...] = ()
    origins: dict[str, str] = dataclasses.field(default_factory=dict)
    file_digest: str = ""

    def files(self, label: str = "CONFIG") -> tuple[tuple[str, str], ...]:
        """The files the values were read from (:attr:`chain`), each with what names it:
        ``(label, file given)``, then ``(label + "'s base", base)`` for every file of its
        ``extends:`` chain. What a command that writes an output folder must not replace
        (:func:`tiltgain.io.staging.check_out`); empty for a Config built by hand.
        """
        return tuple((label if i == 0 else f"{label}'s base", path)
                     for i, path in enumerate(self.chain))

    def resolved(self) -> dict[str, dict[str, Any]]:
        """All values as plain data: ``{section: {key: value}}`` [SI; speeds km/h]."""
        out: dict[str, dict[str, Any]] = {}
        objs = dict(dataclasses.asdict(self.vehicle))
        objs["sweep"] = dataclasses.asdict(self.sweep)
        for section in SECTIONS:
            out[section] = {k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in objs[section].items()}
        return out

    def units(self) -> dict[str, dict[str, str]]:
        """The unit of every resolved value (``""`` for choices and plain numbers)."""
        return {section: {f.name: f.metadata.get("unit", "")
                          for f in dataclasses.fields(cls)}
                for section, cls in SECTIONS.items()}

    def digest(self) -> str:
        """SHA-256 of the vehicle file: its resolved values before command-line overrides.

        A vehicle file has one digest whichever command reads it; what a command overrides is
        in :attr:`overrides`, beside the digest, not mixed into it. Equal digests and equal
        overrides mean equal inputs to the model. A Config built without a file (no
        ``file_digest``) hashes its resolved values.
        """
        return self.file_digest or values_digest(self.resolved())

    def vehicle_digest(self) -> str:
        """SHA-256 of the vehicle's values actually used, without the sweep settings.

        What a schedule's gains were designed for: a table made from this vehicle (with any
        sweep settings) fits a run of it. ``simulate --schedule`` compares it.
        """
        return values_digest({k: v for k, v in self.resolved().items() if k != "sweep"})

    def resolved_digest(self) -> str:
        """SHA-256 of the values actually used (the file's with the overrides applied)."""
        return values_digest(self.resolved())


def values_digest(values: dict[str, dict[str, Any]]) -> str:
    """SHA-256 of resolved values ``{section: {key: value}}`` as canonical JSON."""
    plain = {section: {k: (list(v) if isinstance(v, tuple) else v) for k, v in body.items()}
             for section, body in values.items()}
    text = json.dumps(plain, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
