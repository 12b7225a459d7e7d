"""Relayed and wide calls: a side at the closed end of a pocket that nobody answers is heard at
the pocket's mouth, and the organism carries the answers between its modules and far robots;
in sequential recruitment, a side nobody answers for ``wide_call_after`` is called from the
whole organism, to every free robot within ``recruit_range`` of a module (parallel recruitment
and the thesis' P-controller never call wide)."""

from __future__ import annotations

import math

import numpy as np

from shapec.compiler.dam import plan_list
from shapec.compiler.ir import build
from shapec.dsl.tree import TreeNode as T
from shapec.formers.dam.brain import CALLING, Effects, ModuleBrain
from shapec.formers.dam.channels import INDEX_ABOVE, SwarmChannel, near_modules
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.messages import Beacon, Kind, SwarmMessage
from shapec.formers.dam.relay import MIN_DEPTH, mouth, mouth_in, outside
from shapec.lattice import Cell

#: The walls of a one-cell lane six cells deep, closed below (0, 0).
LANE = {(x, y) for x in (-1, 1) for y in range(7)} | {(0, -1)}


def test_mouth_is_the_first_open_cell_out_of_a_pocket() -> None:
    # (0, 7) and (0, 8) still have the lane's walls within two cells; (0, 9) is open.
    assert mouth(LANE, (0, 0)) == (0, 9)


def test_no_relay_near_open_space_or_from_a_closed_pocket() -> None:
    assert mouth({(0, -1)}, (0, 0)) is None  # open two cells away: not a pocket
    corner = {(x, -1) for x in range(-3, 4)} | {(-1, y) for y in range(4)}
    assert MIN_DEPTH > 4 and mouth(corner, (0, 0)) is None  # open at (2, 2): 4 steps
    boxed = LANE | {(0, 7)}
    assert mouth(boxed, (0, 0)) is None  # no way out at all
    assert mouth(LANE, (1, 3)) is None  # a module's own cell


def test_cells_added_outside_the_searched_box_leave_the_mouth() -> None:
    # Random lanes and blobs grown one cell at a time (as JOINED notices grow a map): while
    # every new cell lies outside the box of the last search, its mouth is the mouth of the
    # grown map (what a calling side's cached mouth relies on).
    rng = np.random.default_rng(3)
    kept = 0
    for _ in range(40):
        members: set[Cell] = set(LANE)
        found, box = mouth_in(members, (0, 0))
        for _ in range(60):
            cell = (int(rng.integers(-12, 13)), int(rng.integers(-4, 20)))
            if cell == (0, 0):
                continue
            members.add(cell)
            if outside([cell], box):
                kept += 1
                assert mouth(members, (0, 0)) == found
            else:
                found, box = mouth_in(members, (0, 0))
    assert kept > 100  # the property was exercised


def test_a_relayed_side_keeps_its_mouth_until_the_map_changes_near_it() -> None:
    cfg = DamConfig()
    brain, _ = _seed_calling(cfg)
    (sess,) = brain.sessions.values()
    fx = Effects()
    brain.tick(cfg.relay_after + 0.1, fx)
    relayed = [m for m in fx.swarm if m.relayed]
    assert len(relayed) == 1 and sess.mouth[4] == (0, 9)
    brain.members[(30, 30)] = 99  # far off: the same mouth, not searched again
    fx = Effects()
    brain.tick(cfg.relay_after + 0.2, fx)
    assert sess.mouth[4] == (0, 9) and sess.mouth[1] == len(brain.members)
    assert [m.origin for m in fx.swarm if m.relayed] == [relayed[0].origin]
    brain.members[(0, 8)] = 100  # near the mouth: searched again, it moves out
    fx = Effects()
    brain.tick(cfg.relay_after + 0.3, fx)
    assert sess.mouth[4] == mouth(brain.members, (0, 0)) != (0, 9)


def _seed_calling(cfg: DamConfig, walls: set[Cell] = LANE) -> tuple[ModuleBrain, Effects]:
    """A seed at (0, -1) calling on its side F, up the lane's pocket (or, without ``walls``,
    into open space: no pocket, so no relay)."""
    org = build("stick", T((("F", T()),)))
    brain = ModuleBrain(0, 0, (0, -1), 0, cfg, (20.0, 19.0, math.pi / 2))
    brain.members = {c: k for k, c in enumerate(sorted(walls))}
    brain.members[(0, -1)] = 0
    fx = Effects()
    brain.take_token(0, tuple(plan_list(org)), 0.0, fx)
    return brain, fx


def test_a_call_nobody_answers_is_relayed_from_the_mouth() -> None:
    cfg = DamConfig()
    brain, _ = _seed_calling(cfg)
    (sess,) = brain.sessions.values()
    assert sess.phase == CALLING
    fx = Effects()
    brain.tick(cfg.relay_after - 0.1, fx)
    assert [m.relayed for m in fx.swarm] == [False]  # the own beacon only, so far
    fx = Effects()
    brain.tick(cfg.relay_after, fx)
    beacon, relay = fx.swarm
    assert relay.relayed and relay.beacon == beacon.beacon and relay.to is None
    assert relay.origin == (20.0, 29.0)  # cell (0, 9), in the seed's world frame
    assert [e[0] for e in fx.events] == ["relayed"]
    fx = Effects()
    brain.tick(cfg.relay_after + 0.1, fx)
    assert fx.swarm[1] is relay and not fx.events  # the same message, told once


def test_relay_off_and_a_candidate_keep_the_call_at_the_side() -> None:
    off = DamConfig(relay_after=0.0, wide_call_after=0.0)
    brain, _ = _seed_calling(off)
    fx = Effects()
    brain.tick(100.0, fx)
    assert len(fx.swarm) == 1
    brain, _ = _seed_calling(DamConfig())
    brain.on_swarm(SwarmMessage(Kind.CANDIDATE, 5, (0, 0), 12, to=0, recruiter=0, side=0),
                   25.0, Effects())  # fmt: skip
    fx = Effects()
    brain.tick(25.0, fx)
    assert not any(m.relayed for m in fx.swarm)  # invited instead


def _beacon(recruiter: int) -> Beacon:
    return Beacon(recruiter, 0, (0.0, 0.5), math.pi / 2, (0.0, 2.0, -math.pi / 2),
                  (0.0, 1.0, -math.pi / 2), (0, 1), 2)  # fmt: skip


def test_relayed_beacon_reaches_free_robots_around_the_mouth() -> None:
    xy = np.array([[0.0, 0.0], [30.0, 3.0], [30.0, 9.0], [30.0, -2.0], [2.0, 1.0]])
    docked = np.array([True, False, False, True, False])
    relay = SwarmMessage(Kind.RECRUITMENT, 0, (30.0, 0.0), 7.0, beacon=_beacon(0), relayed=True)
    channel = SwarmChannel(DamConfig())
    assert channel.receivers(relay, xy, docked).tolist() == [1]  # free and within 7
    own = SwarmMessage(Kind.RECRUITMENT, 0, (0.0, 0.5), 7.0, beacon=_beacon(0))
    assert channel.receivers(own, xy, docked).tolist() == [4]


def test_tree_delivery_of_relayed_beacons_equals_per_message_delivery() -> None:
    rng = np.random.default_rng(5)
    n = INDEX_ABOVE + 200
    xy = rng.uniform(0, 70, (n, 2))
    docked = rng.random(n) < 0.4
    msgs = []
    for k, s in enumerate(rng.integers(n, size=40)):
        x, y = (float(v) for v in rng.uniform(0, 70, 2))
        msgs.append(SwarmMessage(Kind.RECRUITMENT, int(s), (x, y), 7.0, beacon=_beacon(int(s)),
                                 relayed=bool(k % 2)))  # fmt: skip
    channel = SwarmChannel(DamConfig())
    got = channel.receivers_all(msgs, xy, docked)
    want = [channel.receivers(m, xy, docked) for m in msgs]
    assert [g.tolist() for g in got] == [w.tolist() for w in want]
    assert all(not docked[g].any() for g in got) and sum(map(len, got)) > 50


def test_the_organism_carries_answers_between_far_ends() -> None:
    # Module 0 recruits; module 1 sits at the pocket's mouth; robot 2 answered there.
    xy = np.array([[0.0, 0.0], [0.0, 10.0], [0.0, 18.0], [40.0, 40.0]])
    docked = np.array([True, True, False, False])
    candidate = SwarmMessage(Kind.CANDIDATE, 2, (0.0, 18.0), 12.0, to=0, recruiter=0, side=0)
    invite = SwarmMessage(Kind.RECRUITMENT, 0, (0.0, 0.5), 12.0, to=2, recruiter=0,
                          beacon=_beacon(0))  # fmt: skip
    answer = SwarmMessage(Kind.IN_RANGE, 2, (0.0, 18.0), 12.0, recruiter=0, side=0)
    far = SwarmMessage(Kind.CANDIDATE, 3, (40.0, 40.0), 12.0, to=0, recruiter=0, side=0)
    msgs = [candidate, invite, answer, far]
    inbox = SwarmChannel(DamConfig()).deliver(msgs, xy, docked)
    assert inbox[0] == [candidate, answer] and inbox[2] == [invite]
    assert 3 not in inbox  # no module within range of robot 3: lost
    off = SwarmChannel(DamConfig(relay_after=0.0)).deliver(msgs, xy, docked)
    assert 0 not in off and 2 not in off  # out of range, and nobody carries them


# --- wide calls

SEQUENTIAL = DamConfig(recruit="sequential")


def test_a_call_nobody_answers_goes_wide_once_and_stays_wide() -> None:
    cfg = SEQUENTIAL
    brain, _ = _seed_calling(cfg, walls=set())
    (sess,) = brain.sessions.values()
    assert sess.phase == CALLING
    fx = Effects()
    brain.tick(cfg.wide_call_after - 0.1, fx)
    assert [m.wide for m in fx.swarm] == [False]  # the side's own beacon only
    fx = Effects()
    brain.tick(cfg.wide_call_after, fx)
    beacon, wide = fx.swarm
    assert wide.wide and wide.beacon == beacon.beacon and wide.to is None
    assert wide.range == cfg.recruit_range
    assert [e[0] for e in fx.events] == ["called wide"]
    fx = Effects()
    brain.tick(cfg.wide_call_after + 0.1, fx)
    assert fx.swarm[1] is wide and not fx.events  # the same message, told once


def test_no_wide_call_when_off_in_parallel_for_pcontrol_or_with_a_candidate() -> None:
    off = (
        DamConfig(recruit="sequential", wide_call_after=0.0),
        DamConfig(recruit="sequential", approach="pcontrol"),
        DamConfig(recruit="parallel"),
    )
    for cfg in off:
        brain, _ = _seed_calling(cfg, walls=set())
        fx = Effects()
        brain.tick(1000.0, fx)
        assert not any(m.wide for m in fx.swarm) and len(fx.swarm) == 1
    brain, _ = _seed_calling(SEQUENTIAL, walls=set())
    answer = SwarmMessage(Kind.CANDIDATE, 5, (0, 0), 12, to=0, recruiter=0, side=0)
    brain.on_swarm(answer, 100.0, Effects())
    fx = Effects()
    brain.tick(100.0, fx)
    assert not any(m.wide for m in fx.swarm)  # invited instead


def test_a_wide_call_reaches_free_robots_near_any_module() -> None:
    # Modules 0 and 1 ten apart; robots 2 and 3 within 7 of one of them, robot 4 of neither;
    # robot 5 in front of module 0's side.
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [-6.0, 0.0], [16.5, 2.0], [5.0, 8.0], [0.0, 6.0]])
    docked = np.array([True, True, False, False, False, False])
    wide = SwarmMessage(Kind.RECRUITMENT, 0, (0.0, 0.5), 7.0, beacon=_beacon(0), wide=True)
    channel = SwarmChannel(DamConfig())
    assert channel.receivers(wide, xy, docked).tolist() == [2, 3, 5]
    own = SwarmMessage(Kind.RECRUITMENT, 0, (0.0, 0.5), 7.0, beacon=_beacon(0))
    assert channel.receivers(own, xy, docked).tolist() == [5]  # the side's half disc only
    assert not near_modules(xy, np.zeros(6, dtype=bool), 7.0).any()  # no organism, nobody


def test_tree_delivery_of_wide_calls_equals_per_message_delivery() -> None:
    rng = np.random.default_rng(7)
    n = INDEX_ABOVE + 200
    xy = rng.uniform(0, 70, (n, 2))
    docked = np.zeros(n, dtype=bool)
    docked[rng.choice(n, 30, replace=False)] = True
    msgs = []
    for k, s in enumerate(rng.integers(n, size=12)):
        x, y = (float(v) for v in rng.uniform(0, 70, 2))
        msgs.append(SwarmMessage(Kind.RECRUITMENT, int(s), (x, y), 7.0, beacon=_beacon(int(s)),
                                 relayed=k % 3 == 1, wide=k % 3 == 2))  # fmt: skip
    channel = SwarmChannel(DamConfig())
    got = channel.receivers_all(msgs, xy, docked)
    want = [channel.receivers(m, xy, docked) for m in msgs]
    assert [g.tolist() for g in got] == [w.tolist() for w in want]
    assert all(not docked[g].any() for g in got)
    assert len(got[2]) > len(got[1]) > 0  # a wide call reaches more than one relay
