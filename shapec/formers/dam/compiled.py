"""When a small DAM swarm loads the compiled kernels (numba), and loading them all at once.

Above 200 robots a run always uses the compiled sensor frame, step, Flocking and metrics
(``shapec.sim.compiled``, ``shapec.formers.dam.kernels``). Below, the numpy paths give the same
floats, and the kernels cost 0.5-1.0 s of CPU to load once a process: a small run loads them
in its setup only when that is repaid, ``wanted``: in a process that runs many runs (a sweep's
worker, ``shapec.sim.compiled.many_runs``) or when the run is long enough (``repays``).
"""

from __future__ import annotations

from shapec.formers.dam import kernels
from shapec.sim import compiled


def load() -> None:
    """Load every compiled kernel a DAM run uses (the sensor frame, the world's step,
    Flocking and Recover, the metrics' counts): once a process; every later run of the
    process uses them, whatever its size."""
    compiled.load()
    kernels.load()


def wanted(n: int) -> bool:
    """Whether a run of ``n`` robots should load the kernels in its setup: above
    ``sensing.PAIRWISE_MAX`` robots the world and the sensors load them anyway; below, in a
    process of many runs."""
    return not compiled.loaded() and compiled.runs_many() and n > 0


def prepare(n: int) -> None:
    """The setup's part: load the kernels if this run wants them (``wanted``)."""
    if wanted(n):
        load()
