"""What the organism does once instead of per member is what doing it per member did: the
bus's broadcasts held once (``SharedFrames``) give each robot the frames a per-robot bus
gives it, a map that follows the organism's JOINED feed holds what a map told each notice
holds, and whole runs with the feed and with members repeating their last tick's beacons are
the runs without them, event for event."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from shapec.cli.import_ import imported_source
from shapec.compiler.ir import Organism
from shapec.compiler.load import compile_file, compile_text
from shapec.formers.dam.calling import Calling
from shapec.formers.dam.channels import Bus, SharedFrames
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness
from shapec.formers.dam.member_map import Feed, MemberMap
from shapec.formers.dam.messages import BusKind, BusMessage

ROOT = Path(__file__).resolve().parents[1]


def _frames(rng: np.random.Generator, n: int) -> list[BusMessage]:
    out = []
    for k in range(40):
        sender = int(rng.integers(n))
        if k % 4 == 0:
            out.append(BusMessage(BusKind.DONE, sender, int(rng.integers(n)), org_id=k))
        elif k % 7 == 0:
            out.append(BusMessage(BusKind.COMPLETE, sender))
        else:
            out.append(BusMessage(BusKind.JOINED, sender, None, org_id=k, cell=(k, -k)))
    return out


def test_shared_frames_give_each_robot_what_a_per_robot_bus_gives_it() -> None:
    rng = np.random.default_rng(5)
    n = 30
    docked = rng.random(n) < 0.6
    msgs = _frames(rng, n)
    wired = Bus()
    wired.wiring = np.zeros(n, dtype=np.int64)  # one organism, each robot its own list
    per_robot = wired.deliver(msgs, docked)
    shared = Bus().deliver(msgs, docked)
    assert isinstance(shared, SharedFrames) and not isinstance(per_robot, SharedFrames)
    assert shared.expanded() == per_robot
    assert all(shared.frames_for(i) == per_robot.get(i, []) for i in np.flatnonzero(docked))
    assert len(shared.shared) == sum(m.to is None for m in msgs)  # held once, not per robot


def test_a_map_following_the_feed_holds_what_a_map_told_each_notice_holds() -> None:
    """Member 7's map follows the feed; some ticks it gets its frames in a list of its own
    (the feed's notices of that tick skipped) and it docks children itself; the notices it
    sent are not entered again."""
    rng = np.random.default_rng(2)
    feed = Feed()
    told, fed = MemberMap({(0, 0): 0}), MemberMap({(0, 0): 0})
    fed.follow(feed, 7)
    org = 0
    for tick in range(300):
        notices = []
        for _ in range(int(rng.integers(0, 3))):
            org += 1
            cell = (int(rng.integers(-9, 9)), int(rng.integers(-9, 9)))
            notices.append((cell, org, 7 if rng.random() < 0.1 else 1))
        own = rng.random() < 0.05
        start = len(feed)
        if tick % 5 == 0:  # its own list this tick
            for cell, o, sender in notices:
                if sender != 7:
                    told[cell] = o
                    fed[cell] = o
            feed.extend(notices)
            fed.skip(start, len(feed))
        else:
            for cell, o, sender in notices:
                if sender != 7:
                    told[cell] = o
            feed.extend(notices)
        if own:  # its own child, in its own tick
            org += 1
            told[(tick, 50)] = org
            fed[(tick, 50)] = org
        if tick % 3 == 0:
            assert list(fed.items()) == list(told.items())
    if org % 2:
        fed.pop((0, 0))
        told.pop((0, 0))
    assert list(fed.items()) == list(told.items()) and fed.rewrites == told.rewrites


def _block(side: int) -> Organism:
    text = ("#" * side + "\n") * side
    return compile_text(imported_source(text, Path(f"block{side}.txt")), f"block{side}.org")


def _cross() -> Organism:
    return compile_file(ROOT / "examples" / "cross.org")


def _tshape() -> Organism:
    return compile_file(ROOT / "examples" / "tshape.org")


def _run(org: Organism, cfg: DamConfig, seed: int, source: Organism | None,
         per_robot: bool) -> tuple[tuple[Any, ...], int]:  # fmt: skip
    """The run's outcome, and how many JOINED notices went through the feed."""
    h = Harness(org, cfg, seed, source=source)
    if per_robot:  # the per-robot bus: every robot on one wiring label
        h.channels.bus.wiring = h.links.organism
    r = h.run()
    return (r.status, r.sim_time, sorted(r.final_cells), r.organism_stats, r.robot_stats,
            [(e.time, e.kind, e.text, e.robot) for e in r.trace.events]), len(h.ctrl.feed)


RUNS = [
    ("block5-parallel", _block, DamConfig(recruit="parallel", timeout=400.0), None),
    ("cross-sequential", _cross, DamConfig(robots=10, timeout=400.0), None),
    ("tshape-from-cross", _tshape, DamConfig(robots=10, timeout=400.0), _cross),
]


@pytest.mark.parametrize(("name", "org", "cfg", "source"), RUNS, ids=[r[0] for r in RUNS])
def test_runs_with_the_feed_and_repeated_ticks_are_the_runs_without(
    name: str, org: Any, cfg: DamConfig, source: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    organism = org(5) if org is _block else org()
    src = source() if source else None
    once, fed = _run(organism, cfg, 1, src, per_robot=False)
    assert once[0] == "formed" and fed > 0, name
    assert _run(organism, cfg, 1, src, per_robot=True) == (once, 0)
    monkeypatch.setattr(Calling, "steady_until", lambda self: -math.inf)  # every tick in full
    assert _run(organism, cfg, 1, src, per_robot=True) == (once, 0)
