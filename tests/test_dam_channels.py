"""Swarm channel delivery: the compiled path for many robots (``channel_kernels.heard``)
delivers exactly what testing every message against every robot delivers."""

from __future__ import annotations

import math

import numpy as np

from shapec.formers.dam import channel_kernels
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


def test_compiled_delivery_equals_per_message_delivery() -> None:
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


def test_compiled_delivery_of_one_message_a_sparse_swarm_and_lattice_ties() -> None:
    # One message (the compiled path too), no message, a swarm spread so wide its cells grow
    # past the least side, and robots on lattice points: distances exactly at the range.
    rng = np.random.default_rng(11)
    n = INDEX_ABOVE + 50
    xy = np.round(rng.uniform(0, 2000, (n, 2)))
    xy[1:40] = xy[0] + np.round(rng.uniform(-12, 12, (39, 2)))
    xy[40] = xy[0] + (7.0, 0.0)  # on the beacon's range, on its axis
    xy[41] = xy[0] + (0.0, 12.0)  # on the message's range
    docked = rng.random(n) < 0.3
    docked[[0, 40, 41]] = False
    channel = SwarmChannel(DamConfig())
    x0, y0 = float(xy[0, 0]), float(xy[0, 1])
    beacon = Beacon(0, 0, (x0, y0), 0.0, (x0, y0, 0.0), (x0, y0, 0.0), (0, 0), 0)
    msgs = [
        SwarmMessage(Kind.RECRUITMENT, 0, (x0, y0), 7.0, beacon=beacon),
        SwarmMessage(Kind.IN_RANGE, 0, (x0, y0), 12.0),
        SwarmMessage(Kind.RECRUITMENT, 0, (x0, y0), 12.0, relayed=True),
    ]
    assert channel.receivers_all([], xy, docked) == []
    for m in msgs:
        (one,) = channel.receivers_all([m], xy, docked)
        assert one.tolist() == channel.receivers(m, xy, docked).tolist()
        assert 0 not in one.tolist()  # the sender never hears itself
    got = [g.tolist() for g in channel.receivers_all(msgs, xy, docked)]
    assert got == [channel.receivers(m, xy, docked).tolist() for m in msgs]
    assert 40 in got[0] and 41 in got[1] and 41 in got[2]
    assert not docked[got[0]].any() and docked[got[1]].any() and not docked[got[2]].any()
    assert all(g == sorted(g) for g in got)


def test_cells_and_the_scan_of_every_robot_hear_the_same() -> None:
    # A few broadcasts test every robot, more go through the cells: the same answer either way.
    rng = np.random.default_rng(13)
    n = 800
    poses = np.column_stack([np.round(rng.uniform(0, 60, (n, 2)), 1), np.zeros(n)])
    docked = rng.random(n) < 0.3
    k = 3 * channel_kernels.SCAN_MAX
    normal = rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2], k)
    msgs = np.column_stack([rng.uniform(0, 60, k), rng.uniform(0, 60, k),
                            rng.choice([7.0, 12.0], k), np.cos(normal), np.sin(normal),
                            rng.random(k) < 0.5, rng.random(k) < 0.2,
                            rng.integers(n, size=k)]).astype(float)  # fmt: skip
    for cut in (1, channel_kernels.SCAN_MAX, k):
        part = msgs[:cut]
        scan = channel_kernels.heard(poses[:, :2], docked, part, 0.0, scan_max=cut)
        cells = channel_kernels.heard(poses[:, :2], docked, part, 0.0, scan_max=0)
        assert scan[0].tolist() == cells[0].tolist() and scan[1].tolist() == cells[1].tolist()
        assert scan[1].sum() > 0
