"""How a run's organism begins: the seed alone, or the source organism when reconfiguring.

Forming from scratch, the seed robot gets the whole plan (sequential, with the token) or the
whole symbol sequence with every hold (parallel) and starts recruiting. Reconfiguring, every
module of the source organism gets its brain at its lattice pose, and the seed orders the
modules outside the largest common rooted subtree (``shapec.formers.dam.reconfig``) to leave
before growth.
"""

from __future__ import annotations

from shapec.compiler.dam import plan_list, sequence
from shapec.compiler.ir import Organism
from shapec.formers.dam.arena import Arena
from shapec.formers.dam.brain import Effects, ModuleBrain
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import SwarmController
from shapec.formers.dam.group import Group
from shapec.formers.dam.holds import Holds
from shapec.formers.dam.member_map import MemberMap
from shapec.formers.dam.reconfig import common_subtree
from shapec.lattice import SIDE_INDEX, Cell


def found(
    ctrl: SwarmController,
    org: Organism,
    source: Organism | None,
    cfg: DamConfig,
    arena: Arena,
    holds: Holds | None = None,
) -> tuple[Effects, int]:
    """Give the start organism's robots their brains; the seed's first effects and how many
    source modules stay. ``holds``: parallel recruitment's holds (runtime ids) for the target."""
    target_plan = tuple(plan_list(org))
    target_seq = tuple(sequence(org))

    def brain(robot: int, cell: Cell, heading: int, parent: int | None) -> ModuleBrain:
        pose = arena.lattice_pose(cell, heading)
        return ModuleBrain(robot, robot, cell, heading, cfg, pose, parent=parent)

    if source is None:
        seed = brain(0, (0, 0), 0, None)
        seed.members = {(0, 0): 0}
        if cfg.recruit == "sequential":
            return ctrl.seed_sequential(seed, target_plan), 0
        return ctrl.seed_parallel(seed, target_seq, holds), 0
    kept = common_subtree(source, org)
    # One map for all: each module's copy shares its facts (shapec.formers.dam.member_map).
    members = MemberMap({m.cell: m.id for m in source.modules}).snapshot()
    brains = []
    for m in source.modules:
        b = brain(m.id, m.cell, m.heading, m.parent)
        b.members = members
        for c in source.children[m.id]:
            b.children[SIDE_INDEX[source.modules[c].side or "F"]] = c
        ctrl.add_module(b)
        brains.append(b)
    seed = brains[0]
    seed.target_plan, seed.target_sequence = target_plan, target_seq
    seed.holds = dict(holds or {})
    leaving = frozenset(m.id for m in source.modules if m.id not in kept)
    renumber = tuple(sorted(kept.items()))
    return ctrl.seed_reconfigure(seed, leaving, renumber), len(kept)


def found_group(
    ctrl: SwarmController, group: Group, cfgs: list[DamConfig], arena: Arena,
    holds: list[Holds], owners: list[int] | None = None,
) -> Effects:  # fmt: skip
    """Several organisms: seed robot k gets organism k's config ``cfgs[k]`` (its own
    recruitment; the modules it welcomes inherit it) and its whole plan (sequential, with its
    own token) or sequence and holds (parallel, ``holds[k]`` in the run's frame), at its cell.
    ``owners`` (if given) gets the organism of each event, in order."""
    out = Effects()
    ctrl.organisms = len(group)
    for k, member in enumerate(group.members):
        org, cfg = member.organism, cfgs[k]
        seed = ModuleBrain(k, 0, member.offset, 0, cfg, arena.lattice_pose(member.offset, 0))
        seed.members = {member.offset: 0}
        if cfg.recruit == "sequential":
            fx = ctrl.seed_sequential(seed, tuple(plan_list(org)))
        else:
            fx = ctrl.seed_parallel(seed, tuple(sequence(org)), holds[k])
        out.swarm.extend(fx.swarm)
        out.bus.extend(fx.bus)
        out.events.extend(fx.events)
        if owners is not None:
            owners.extend([k] * len(fx.events))
    return out
