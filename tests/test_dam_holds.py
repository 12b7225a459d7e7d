"""Parallel recruitment that waits for the compiler's holds: the brain's held sides, the holds'
translation to runtime ids, and whole runs with holds (the hold shows in the trace, same seed
same run)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shapec.compiler.dam import sequence
from shapec.compiler.load import compile_file
from shapec.formers.dam.brain import CALLING, HELD, INVITED, Effects, ModuleBrain
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import Actions, SwarmController
from shapec.formers.dam.harness import run_dam
from shapec.formers.dam.holds import runtime_ids, subtree, to_runtime
from shapec.formers.dam.messages import BusKind, BusMessage, Kind, SwarmMessage
from shapec.formers.dam.streams import Streams

ROOT = Path(__file__).resolve().parents[1]
PARALLEL = DamConfig(recruit="parallel")


def cross():
    # compiler ids: 1 F, 2 R, 3 B, 4 L, 5 east tip (child of 2), 6 south tip (child of 3)
    return compile_file(ROOT / "examples" / "cross.org")


def test_runtime_ids_are_the_ranks_the_parallel_runtime_assigns():
    org = cross()
    assert runtime_ids(org) == [0, 1, 2, 4, 6, 3, 5]
    # what a module computes from its branch: the seed's sessions get the children's ranks
    seed = ModuleBrain(0, 0, (0, 0), 0, PARALLEL, (10.0, 10.0, math.pi / 2))
    seed.start_branch(tuple(sequence(org)), 0.0, Effects())
    by_letter = {s.letter: s.new_org for s in seed.sessions.values()}
    rank = runtime_ids(org)
    assert by_letter == {"F": rank[1], "R": rank[2], "B": rank[3], "L": rank[4]}


def test_holds_are_translated_with_cells_and_subtrees_cut_by_id_range():
    org = cross()
    holds = to_runtime(org, {4: (6, 5), 3: ()})
    assert holds == {6: ((3, (2, 0)), (5, (0, -2)))}  # west arm waits for both tips
    assert subtree(holds, 4, 2) == {}
    assert subtree(holds, 6, 1) == holds


@pytest.mark.parametrize(
    "holds, word",
    [({5: (5,)}, "cycle"), ({2: (5,)}, "cycle"), ({5: (6,), 6: (5,)}, "cycle"),
     ({1: (9,)}, "module 9")],
)  # fmt: skip
def test_holds_that_could_never_be_released_are_refused(holds, word):
    with pytest.raises(ValueError, match=word):
        to_runtime(cross(), holds)


def held_seed() -> tuple[ModuleBrain, Effects]:
    org = cross()
    seed = ModuleBrain(0, 0, (0, 0), 0, PARALLEL, (10.0, 10.0, math.pi / 2))
    fx = Effects()
    seed.start_branch(tuple(sequence(org)), 0.0, fx, to_runtime(org, {4: (5, 6)}))
    return seed, fx


def beacon_sides(fx: Effects) -> set[int]:
    return {m.beacon.side for m in fx.swarm if m.kind == Kind.RECRUITMENT and m.beacon}


def test_a_held_side_does_not_call_until_the_joined_of_its_holds_arrives():
    seed, fx = held_seed()
    left = seed.sessions[3]
    assert left.phase == HELD
    assert ("held", "side L held: waits for modules 3, 5", "INFO") in fx.events
    for t in (0.0, 0.1, 5.0):
        fx = Effects()
        seed.tick(t, fx)
        assert beacon_sides(fx) == {0, 1, 2}  # F, R, B call; L is silent
        assert not any(k == "held" for k, _, _ in fx.events)  # said once
    # A candidate that answers the silent side anyway is not taken.
    seed.on_swarm(SwarmMessage(Kind.CANDIDATE, 9, (0, 0), 12, to=0, recruiter=0, side=3), 5.0,
                  Effects())  # fmt: skip
    assert not left.candidates
    seed.on_bus(BusMessage(BusKind.JOINED, 4, None, org_id=3, cell=(2, 0)), 6.0, Effects())
    fx = Effects()
    seed.tick(6.0, fx)
    assert left.phase == HELD and 3 not in beacon_sides(fx)  # one of two is not enough
    seed.on_bus(BusMessage(BusKind.JOINED, 5, None, org_id=5, cell=(0, -2)), 7.0, Effects())
    fx = Effects()
    seed.tick(7.0, fx)
    assert left.phase == CALLING and 3 in beacon_sides(fx)
    assert ("released", "side L released: modules 3, 5 docked", "INFO") in fx.events


def test_a_module_held_on_every_side_is_quiet_until_what_it_waits_for_docks():
    """``held_quiet``: the controller skips the tick of a member whose sides are all held on
    modules still missing from its map; once none is missing the tick runs and releases."""
    seed, _ = held_seed()
    assert not seed.held_quiet()  # F, R and B call
    for side in (0, 1, 2):  # only the held west side is left
        del seed.sessions[side]
    assert seed.held_quiet()
    seed.on_bus(BusMessage(BusKind.JOINED, 4, None, org_id=3, cell=(2, 0)), 1.0, Effects())
    assert seed.held_quiet()  # one of the two it waits for: still held
    seed.on_bus(BusMessage(BusKind.JOINED, 5, None, org_id=5, cell=(0, -2)), 2.0, Effects())
    assert not seed.held_quiet()
    fx = Effects()
    seed.tick(2.0, fx)
    assert seed.sessions[3].phase == CALLING and 3 in beacon_sides(fx)
    assert not seed.held_quiet()
    seed.sessions[3].phase, seed.sessions[3].repair = HELD, True
    seed.on_bus(BusMessage(BusKind.LEFT, 4, None, org_id=3, cell=(2, 0)), 3.0, Effects())
    assert not seed.held_quiet()  # a self-repair session is never skipped


def test_a_hold_on_a_module_that_left_is_awaited_again():
    seed, _ = held_seed()
    for org_id, cell in ((3, (2, 0)), (5, (0, -2))):
        seed.on_bus(BusMessage(BusKind.JOINED, 4, None, org_id=org_id, cell=cell), 1.0, Effects())
    seed.tick(1.0, Effects())
    left = seed.sessions[3]
    left.phase, left.invitee = INVITED, 17
    seed.on_bus(BusMessage(BusKind.LEFT, 4, None, org_id=5, cell=(0, -2)), 2.0, Effects())
    fx = Effects()
    seed.tick(2.0, fx)
    assert left.phase == HELD and left.invitee is None and 3 not in beacon_sides(fx)
    assert ("held", "side L held again: waits for module 5", "INFO") in fx.events
    # The dropped invitee's late answer is called off, as for any dropped invitation.
    fx = Effects()
    seed.on_swarm(SwarmMessage(Kind.IN_RANGE, 17, (0, 0), 12, recruiter=0, side=3), 2.1, fx)
    assert [(m.kind, m.to) for m in fx.swarm] == [(Kind.RESTART, 17)]
    seed.on_bus(BusMessage(BusKind.JOINED, 4, None, org_id=5, cell=(0, -2)), 3.0, Effects())
    seed.tick(3.0, Effects())
    assert left.phase == CALLING


def test_a_held_only_module_is_not_recruiting_and_its_welcome_carries_the_subtree_holds():
    org = cross()
    seed = ModuleBrain(0, 0, (0, 0), 0, PARALLEL, (10.0, 10.0, math.pi / 2))
    # hand the east arm's tip (runtime 3) a hold on the north module (runtime 1)
    seed.start_branch(tuple(sequence(org)), 0.0, Effects(), to_runtime(org, {5: (1,)}))
    east = seed.sessions[1]
    assert east.phase == CALLING and east.size == 2
    east.phase, east.invitee = "locking", 8
    fx = Effects()
    seed.confirm_lock(1, 8, True, 1.0, fx)
    welcome = fx.bus[0]
    assert welcome.kind == BusKind.WELCOME and welcome.holds == ((3, ((1, (0, 1)),)),)
    arm = ModuleBrain(8, 2, (1, 0), 3, PARALLEL, (11.0, 10.0, math.pi), parent=0,
                      members=dict(welcome.cells))  # fmt: skip
    arm.start_branch(welcome.branch, 1.1, Effects(), dict(welcome.holds))
    assert [s.phase for s in arm.sessions.values()] == [HELD] and not arm.recruiting


def run(seed: int = 0):
    org = cross()
    return run_dam(org, PARALLEL, seed, holds=to_runtime(org, {4: (5, 6)}))


def test_a_run_with_holds_forms_and_the_trace_shows_the_hold():
    r = run()
    assert r.status == "formed" and sorted(r.final_cells) == sorted(cross().cells())
    ev = [(e.time, e.kind, e.text) for e in r.trace.events]
    held = [e for e in ev if e[1] == "held"]
    released = [e for e in ev if e[1] == "released"]
    assert [e[2] for e in held] == ["side L held: waits for modules 3, 5"]
    assert [e[2] for e in released] == ["side L released: modules 3, 5 docked"]
    docked = {text.rsplit(" ", 1)[1]: t for t, kind, text in ev if kind == "docked"}
    # the west module (runtime 6) is docked after both tips, and was not called before them
    assert docked["6"] > released[0][0] > max(docked["3"], docked["5"])
    started = [t for t, kind, text in ev if kind == "recruit_started" and "side L" in text]
    assert started and min(started) > released[0][0]


def test_same_seed_same_run_with_holds():
    a, b = run(1), run(1)
    assert a.organism_stats == b.organism_stats and a.robot_stats == b.robot_stats
    assert [(e.time, e.kind, e.text) for e in a.trace.events] == [
        (e.time, e.kind, e.text) for e in b.trace.events
    ]


def test_the_prepared_problem_carries_the_schedules_holds_for_parallel_recruitment_only():
    import numpy as np

    from shapec.compiler.schedule import parallel_schedule
    from shapec.formers.base import FormTask
    from shapec.formers.dam.former import FORMER
    from shapec.formers.dam.holds import recruit_holds
    from shapec.formers.dam.options import DamOptions

    org = compile_file(ROOT / "examples" / "gear.org")
    want = to_runtime(org, parallel_schedule(org).holds)
    assert want  # gear's schedule holds some sides back
    task = FormTask(organism=org, seed=0)
    problem = FORMER.prepare(task, DamOptions(), np.random.default_rng(0))  # auto: parallel
    assert problem.holds == want
    off = FORMER.prepare(task, DamOptions(params=("holds=off",)), np.random.default_rng(0))
    assert off.holds == {}
    assert recruit_holds(org, DamConfig(recruit="sequential")) == {}
    pairs = FORMER.prepare(task, DamOptions(params=("lane_pairs=on",)), np.random.default_rng(0))
    sched = parallel_schedule(org, pairs=True)
    assert pairs.holds == to_runtime(org, sched.holds, sched.lanes) != want
    assert recruit_holds(cross(), DamConfig()) == {}  # 7 modules: sequential at auto


def test_a_reconfiguration_with_holds_on_kept_modules_grows_without_waiting():
    tshape = compile_file(ROOT / "examples" / "tshape.org")
    holds = to_runtime(tshape, {5: (1, 2)})  # the new stem tip waits for two kept modules
    r = run_dam(tshape, PARALLEL, 0, source=cross(), holds=holds)
    assert r.status == "formed" and sorted(r.final_cells) == sorted(tshape.cells())
    kinds = [e.kind for e in r.trace.events]
    assert "undocked" in kinds and "held" not in kinds  # kept modules are in every map


def test_a_member_held_on_every_side_sleeps_until_a_joined_wakes_it():
    """The controller's side of ``held_quiet``: such a member's tick puts it to sleep (later
    ticks skip it), a JOINED entered in its map wakes it, and once nothing is missing its
    tick releases the side."""
    ctrl = SwarmController(8, PARALLEL, Streams(np.random.default_rng(0), 8))
    seed, _ = held_seed()
    for side in (0, 1, 2):  # only the held west side is left
        del seed.sessions[side]
    ctrl.add_module(seed)
    act = Actions(v=np.zeros(8), w=np.zeros(8))
    ctrl._tick_module(seed, 1.0, None, act)  # type: ignore[arg-type]
    assert seed.asleep and not act.swarm and not act.events
    joined = BusMessage(BusKind.JOINED, 4, None, org_id=3, cell=(2, 0))
    ctrl._on_bus(0, [joined], 1.1, None, act)  # type: ignore[arg-type]
    assert seed.members[(2, 0)] == 3 and not seed.asleep
    ctrl._tick_module(seed, 1.2, None, act)  # type: ignore[arg-type]
    assert seed.asleep and not act.events  # one of the two it waits for: asleep again
    joined = BusMessage(BusKind.JOINED, 5, None, org_id=5, cell=(0, -2))
    ctrl._on_bus(0, [joined], 1.3, None, act)  # type: ignore[arg-type]
    ctrl._tick_module(seed, 1.4, None, act)  # type: ignore[arg-type]
    assert not seed.asleep and seed.sessions[3].phase == CALLING
    assert [k for _, k, _, _ in act.events] == ["released"]
    assert 3 in {m.beacon.side for m in act.swarm if m.beacon is not None}
