"""The compiled Flocking/Recover kernel and the numpy path give the same bits, and the
per-tick metrics and channels keep their figures (``shapec.formers.dam.kernels``)."""

from __future__ import annotations

import numpy as np
import pytest

from shapec.formers.dam import flocking, kernels
from shapec.formers.dam.channels import SwarmChannel
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import Actions, SensorFrame, SwarmController
from shapec.formers.dam.messages import Beacon, Kind, SwarmMessage
from shapec.formers.dam.metrics import Metrics
from shapec.formers.dam.streams import Streams
from shapec.sim import sensing

ARRAYS = ("state", "turn", "recover_dir", "recover_t0", "by_wall", "follow_until",
          "follow_side", "grace_until", "reverse_until")  # fmt: skip


def random_frame(rng: np.random.Generator, n: int) -> SensorFrame:
    """Readings that reach every branch: robots and modules near and far (or none), walls
    close, bumps, bearings all round."""

    def bearing() -> np.ndarray:
        return rng.uniform(-np.pi, np.pi, n)

    near = np.where(rng.random(n) < 0.3, np.inf, rng.uniform(0.0, 4.0, n))
    module = np.where(rng.random(n) < 0.5, np.inf, rng.uniform(0.0, 3.0, n))
    return SensorFrame(
        pose=np.zeros((n, 3)), near_dist=near, near_bearing=bearing(),
        wall_dist=rng.uniform(0.0, 4.0, n), wall_bearing=bearing(), module_dist=module,
        module_bearing=bearing(), bumped=rng.random(n) < 0.2, bump_bearing=bearing(),
        locked=np.zeros((n, 4), dtype=bool), scan=lambda i, r: np.zeros((0, 2)),
    )  # fmt: skip


@pytest.mark.parametrize("n", [1, 30, 201])
@pytest.mark.parametrize(
    "cfg",
    [DamConfig(), DamConfig(wall_follow=0.0), DamConfig(recover_min=0.0, recover_max=0.05)],
    ids=["defaults", "no-wall-follow", "short-recover"],
)
def test_kernel_and_numpy_flocking_agree_bit_for_bit(
    n: int, cfg: DamConfig, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng(n)
    kernel = SwarmController(n, cfg, Streams(np.random.default_rng(1), n, block=64))
    numpy_ = SwarmController(n, cfg, Streams(np.random.default_rng(1), n, block=64))
    monkeypatch.setattr(flocking, "KERNEL_ABOVE", -1)
    entered = left = 0  # transitions seen: the branches ran
    for tick in range(300):  # crosses several stream blocks
        t = round(tick * 0.1, 9)
        frame = random_frame(rng, n)
        if tick % 40 == 0:  # robots in every state, Flocking and Recover among them
            states = rng.integers(0, 9, n).astype(np.int8)
            kernel.state[:] = states
            numpy_.state[:] = states
        before = kernel.state.copy()
        acts = [Actions(v=np.full(n, 9.0), w=np.full(n, 9.0)) for _ in range(2)]
        kernel._flock_and_recover(t, tick, frame, acts[0])
        numpy_._flock_numpy(t, tick, numpy_.streams.column(tick), frame, acts[1])
        for name in ARRAYS:
            assert getattr(kernel, name).tobytes() == getattr(numpy_, name).tobytes(), name
        assert acts[0].v.tobytes() == acts[1].v.tobytes()
        assert acts[0].w.tobytes() == acts[1].w.tobytes()
        entered += int(np.count_nonzero((before == 0) & (kernel.state == 7)))
        left += int(np.count_nonzero((before == 7) & (kernel.state == 0)))
    assert entered > 0 and left > 0


class _World:
    """What ``Metrics`` reads of a world per tick: the robots' cumulative path length."""

    def __init__(self, n: int) -> None:
        self.dist = np.zeros(n)

    def distance_travelled(self) -> np.ndarray:
        return self.dist.copy()


@pytest.mark.parametrize("n", [30, 201])
def test_compiled_and_numpy_metrics_count_the_same(n: int) -> None:
    ctrl = SwarmController(n, DamConfig(), Streams(np.random.default_rng(1), n))
    runs = []
    for compiled in (False, True):
        world = _World(n)
        m = Metrics(n, world, ctrl)  # type: ignore[arg-type]
        m._compiled = compiled
        steps = np.random.default_rng(2)
        for tick in range(200):
            ctrl.state[:] = np.random.default_rng(tick).integers(0, 9, n)
            m.count_states()
            world.dist += steps.uniform(0.0, 0.2, n) * (steps.random(n) < 0.8)
            m.count_distance()
        counts = kernels.state_counts(ctrl.state, 9) if compiled else None
        runs.append((m.ticks_flock.copy(), m.ticks_recruit.copy(), m.dist_flock.copy(),
                     m.dist_recruit.copy(), counts))  # fmt: skip
    for a, b in zip(runs[0][:4], runs[1][:4], strict=True):
        assert a.tobytes() == b.tobytes()
    assert runs[1][4] is not None
    assert runs[1][4].tolist() == np.bincount(ctrl.state, minlength=9).tolist()
    assert runs[0][0].sum() > 0 and runs[0][3].sum() > 0


def test_beacon_receivers_are_the_sector_test() -> None:
    """The swarm channel's own beacon test gives ``sensing.in_beacon_sector``'s receivers,
    robots on the range and on the half disc's edge included."""
    rng = np.random.default_rng(4)
    xy = rng.uniform(0.0, 20.0, (150, 2))
    xy[0], xy[1] = (10.0, 17.0), (17.0, 10.0)  # on the range / on the edge of the half disc
    docked = rng.random(len(xy)) < 0.3
    docked[:2] = False
    channel = SwarmChannel(DamConfig())
    for normal in (0.0, np.pi / 2, np.pi, -np.pi / 2, 0.3):
        beacon = Beacon(5, 0, (10.0, 10.0), normal, (10.0, 10.0, normal), (10.0, 10.0, normal),
                        (0, 0), 0)  # fmt: skip
        m = SwarmMessage(Kind.RECRUITMENT, 5, (10.0, 10.0), 7.0, beacon=beacon)
        half = channel.cfg.recruit_half_angle
        hit = sensing.in_beacon_sector(xy, (10.0, 10.0), normal, 7.0, half)
        hit &= ~docked
        hit[5] = False
        want = np.flatnonzero(hit)
        assert channel.receivers(m, xy, docked).tolist() == want.tolist()
        both = channel.receivers_all([m, m], xy, docked)
        assert [r.tolist() for r in both] == [want.tolist()] * 2
        assert len(want) > 0
