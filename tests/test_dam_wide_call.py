"""Wide calls: in sequential recruitment, a side nobody answers for ``wide_call_after`` is
called from the whole organism, to every free robot within ``recruit_range`` of a module;
parallel recruitment and the thesis' P-controller never call wide."""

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


def _seed_calling(cfg: DamConfig) -> ModuleBrain:
    """A seed in open space (no pocket, so no relay) calling on its side F."""
    org = build("stick", T((("F", T()),)))
    brain = ModuleBrain(0, 0, (0, 0), 0, cfg, (20.0, 20.0, math.pi / 2))
    brain.take_token(0, tuple(plan_list(org)), 0.0, Effects())
    return brain


SEQUENTIAL = DamConfig(recruit="sequential")


def test_a_call_nobody_answers_goes_wide_once_and_stays_wide() -> None:
    cfg = SEQUENTIAL
    brain = _seed_calling(cfg)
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
        brain = _seed_calling(cfg)
        fx = Effects()
        brain.tick(1000.0, fx)
        assert not any(m.wide for m in fx.swarm) and len(fx.swarm) == 1
    brain = _seed_calling(SEQUENTIAL)
    answer = SwarmMessage(Kind.CANDIDATE, 5, (0, 0), 12, to=0, recruiter=0, side=0)
    brain.on_swarm(answer, 100.0, Effects())
    fx = Effects()
    brain.tick(100.0, fx)
    assert not any(m.wide for m in fx.swarm)  # invited instead


def _beacon(recruiter: int) -> Beacon:
    return Beacon(recruiter, 0, (0.0, 0.5), math.pi / 2, (0.0, 2.0, -math.pi / 2),
                  (0.0, 1.0, -math.pi / 2), (0, 1), 2)  # fmt: skip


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
