"""Tiny deterministic run functions for the sweep tests (not a former: no robots, no physics).

They stand in for a former so the sweep machinery can be tested quickly: the statistics are a
pure function of the run spec's seed, and options select a crash, a hang or a dying worker.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from shapec.experiments.spec import RunSpec
from shapec.experiments.worker import RunContext

#: Inline tests set this to a seed: that run raises KeyboardInterrupt (an interrupted sweep).
INTERRUPT_AT_SEED: int | None = None


def toy(run: RunSpec, ctx: RunContext) -> dict[str, Any]:
    """Seeded fake statistics; ``crash_seed``, ``hang_seed``, ``die_seed`` misbehave on purpose."""
    p = run.params()
    if run.seed == INTERRUPT_AT_SEED:
        raise KeyboardInterrupt
    if run.seed == p.get("crash_seed"):
        raise ValueError(f"toy crash on seed {run.seed}\nsecond line")
    if run.seed == p.get("hang_seed"):
        while True:
            time.sleep(0.01)
    if run.seed == p.get("die_seed"):
        os._exit(3)
    time.sleep(float(p.get("sleep", 0.0)))
    rng = np.random.default_rng([run.seed, run.robots or 0])
    robots = run.robots or 5
    formed = bool(rng.random() < 0.8)
    out: dict[str, Any] = {
        "status": "formed" if formed else "timeout",
        "sim_time_s": float(rng.uniform(50.0, 200.0) * (1 + 10 / robots)),
        "mean_distance": float(rng.uniform(5.0, 30.0)),
        "redundant_recruits": int(rng.integers(0, 20)),
        "final_cells": [[0, 0], [0, 1]],
        "wall_s": time.perf_counter() % 1.0,
    }
    if ctx.record_path is not None:
        ctx.record_path.write_text(f"toy recording {run.key}\n")
        out["recording"] = ctx.record_path
    return out
