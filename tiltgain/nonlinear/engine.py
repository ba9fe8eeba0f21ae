"""Which integrator runs the non-linear model: Python, or the same equations compiled.

Both give the same trajectories, bit for bit (:mod:`tiltgain.nonlinear.compiled`); they differ
in cost. The Python integrator starts at once and takes about 28 ms for a 4 s manoeuvre; the
compiled one takes about 1.7 ms for it, but its first run in a process loads the compiled code
(numba and numba's on-disk cache: about 0.53 s; about 10 s once on a machine, to compile).
So ``auto`` compiles a job of :data:`COMPILED_FROM_RUNS` runs or more when numba is installed
(``pip install 'tiltgain[fast]'``), and runs shorter jobs in Python.
"""

from __future__ import annotations

from ..choices import ENGINES
from ..errors import ConfigError, EnvironmentSetupError

__all__ = ["ENGINES", "COMPILED_FROM_RUNS", "choose_engine"]

COMPILED_FROM_RUNS = 20
"""``auto`` compiles a job of at least this many runs: at about 27 ms a run saved against about
0.53 s to load the compiled code, the break-even is near 20 runs of a 4 s manoeuvre (measured
with ``python benchmarks/bench_simulate.py``; docs/nonlinear.md)."""


def choose_engine(engine: str, runs: int, name: str = "engine") -> str:
    """``"python"`` or ``"compiled"`` for a job of ``runs`` simulations.

    Parameters
    ----------
    engine : {"auto", "python", "compiled"}
    runs : int
        How many simulations the job makes.
    name : str
        The option or argument, for the error message.

    Raises
    ------
    ConfigError
        An unknown engine.
    EnvironmentSetupError
        ``compiled`` without numba installed.
    """
    if engine not in ENGINES:
        raise ConfigError(name, "", f"must be one of {', '.join(ENGINES)}, got {engine!r:.40}")
    if engine == "python":
        return "python"
    from .compiled import available

    if engine == "compiled":
        if not available():
            raise EnvironmentSetupError(f"{name} compiled needs numba, which is not installed: "
                                        "pip install 'tiltgain[fast]'")
        return "compiled"
    return "compiled" if runs >= COMPILED_FROM_RUNS and available() else "python"
