"""The DAM's start layout for another former to start from (``FormerPlugin.start_layout``).

A sweep's ``dam_starts`` key gives the A* former the problem of the DAM run with the same
seed: this module answers where that run's arena, seed and robots are, without building the
world (``harness.start_layout``).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from shapec.formers.base import FormTask


def start_layout(task: FormTask, keys: dict[str, Any], seed: int) -> dict[str, Any]:
    """The DAM run's arena (width, height), seed pose (x, y, phi) and start poses (N, 3) for
    ``task`` with the DAM options ``keys`` (``recruit``, ``approach``, ``params``, ``start``)
    and ``seed``; its swarm size is the DAM's default for the organism."""
    import numpy as np

    from shapec.formers.dam.former import build_config
    from shapec.formers.dam.harness import start_layout as layout
    from shapec.formers.dam.options import DamOptions
    from shapec.formers.options import build

    options = build(DamOptions, keys)
    # The approach planner does not move the starts; pcontrol keeps OMPL out of the lookup.
    cfg = dataclasses.replace(
        build_config(dataclasses.replace(task, robots=None), options), approach="pcontrol"
    )
    arena, poses = layout(task.organism, cfg, np.random.default_rng(seed))
    return {"arena": (arena.width, arena.height), "seed_pose": tuple(arena.seed_pose),
            "poses": poses}  # fmt: skip
