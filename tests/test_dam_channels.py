"""Swarm channel delivery: the k-d tree path for many robots delivers exactly what testing
every message against every robot delivers."""

from __future__ import annotations

import math

import numpy as np

from shapec.formers.dam.channels import INDEX_ABOVE, SwarmChannel
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.messages import Beacon, Kind, SwarmMessage


def _messages(rng: np.random.Generator, n: int, side: float) -> list[SwarmMessage]:
    msgs = []
    for k in range(60):
        sender = int(rng.integers(n))
        x, y = (float(v) for v in rng.uniform(0, side, 2))
        if k % 3:
            normal = float(rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2]))
            beacon = Beacon(sender, 0, (x, y), normal, (x, y, normal), (x, y, normal), (0, 0), 0)
            msgs.append(SwarmMessage(Kind.RECRUITMENT, sender, (x, y), 7.0, beacon=beacon))
        else:
            msgs.append(SwarmMessage(Kind.EXPELLING, sender, (x, y), float(rng.uniform(2, 12))))
    return msgs


def test_tree_delivery_equals_per_message_delivery() -> None:
    rng = np.random.default_rng(3)
    n = INDEX_ABOVE + 300
    side = math.sqrt(n / 0.04)
    xy = rng.uniform(0, side, (n, 2))
    # Robots exactly on a message's range and on its half disc's edge are the cases to get right.
    xy[0] = (10.0, 17.0)
    docked = rng.random(n) < 0.3
    docked[0] = False
    msgs = _messages(rng, n, side)
    msgs.append(SwarmMessage(Kind.EXPELLING, 5, (10.0, 10.0), 7.0))
    beacon = Beacon(6, 0, (3.0, 17.0), 0.0, (3.0, 17.0, 0.0), (3.0, 17.0, 0.0), (0, 0), 0)
    msgs.append(SwarmMessage(Kind.RECRUITMENT, 6, (3.0, 17.0), 7.0, beacon=beacon))
    channel = SwarmChannel(DamConfig())
    got = channel.receivers_all(msgs, xy, docked)
    want = [channel.receivers(m, xy, docked) for m in msgs]
    assert [g.tolist() for g in got] == [w.tolist() for w in want]
    assert 0 in got[-2] and 0 in got[-1]  # exactly at the range
    assert sum(len(g) for g in got) > 100
