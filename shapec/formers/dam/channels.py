"""Message delivery: the swarm channel through the air and the organism's wired bus.

What the controllers send in one tick arrives in the next (``Channels.post`` then
``Channels.deliver``). The swarm channel gives a message to the robots within its range of the
sender's position when sent (a ``to`` message only to that robot, if in range); the recruiting
beacon reaches only free robots inside its half disc in front of the docking face, a relayed
beacon the free robots around its pocket's mouth, a wide call (``wide``) the free robots within
its range of any module. With relays on (``relay_after`` > 0) the
organism carries the answers: a message between a module and a free robot that are out of
range of each other still arrives when a module is in range of the free robot (the organism's
bus passes it on; it is not delayed further). The bus gives a frame to organism members
(docked robots). Faults decorate delivery instead of branching
through it: ``LossySwarm`` drops each broadcast delivery with the fault's probability, and
``LossyBus`` loses frames that the wired bus then resends, in order, next tick.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.spatial import cKDTree

from shapec.formers.dam import channel_kernels
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.faults import Faults
from shapec.formers.dam.messages import BusMessage, Kind, SwarmMessage
from shapec.sim import sensing

SwarmInbox = dict[int, list[SwarmMessage]]
BusInbox = dict[int, list[BusMessage]]


#: Above this many robots the broadcasts of a tick are delivered by one compiled pass.
INDEX_ABOVE = 200


class SwarmChannel:
    """Messages through the air, by range (and the beacon by its half disc)."""

    def __init__(self, cfg: DamConfig) -> None:
        self.cfg = cfg
        self._cos_half = math.cos(cfg.recruit_half_angle)

    def receivers(self, m: SwarmMessage, xy: np.ndarray, docked: np.ndarray) -> np.ndarray:
        """Robot ids that receive the broadcast ``m`` (``m.to`` None), ascending."""
        return self._receivers(m, xy, docked, None)

    def _receivers(
        self, m: SwarmMessage, xy: np.ndarray, docked: np.ndarray, free: np.ndarray | None
    ) -> np.ndarray:
        """``receivers``; ``free``: ``~docked`` if the tick has it already."""
        if m.wide:
            return np.flatnonzero(near_modules(xy, docked, m.range))
        if m.kind == Kind.RECRUITMENT and m.beacon is not None and not m.relayed:
            # sensing.in_beacon_sector's expressions on the columns, without its conversions
            bx, by = m.beacon.point
            dx = xy[:, 0] - bx
            dy = xy[:, 1] - by
            dist = np.hypot(dx, dy)
            along = dx * math.cos(m.beacon.normal) + dy * math.sin(m.beacon.normal)
            hit = along >= dist * self._cos_half - 1e-12
            hit &= dist <= m.range
            # the IR beacon shines outward; members sit behind it
            hit &= ~docked if free is None else free
        else:
            hit = np.hypot(xy[:, 0] - m.origin[0], xy[:, 1] - m.origin[1]) <= m.range
            if m.relayed:
                hit &= ~docked if free is None else free
        hit[m.sender] = False
        return np.flatnonzero(hit)

    def receivers_all(
        self,
        msgs: list[SwarmMessage],
        xy: np.ndarray,
        docked: np.ndarray,
        near: sensing.Neighbourhood | None = None,
    ) -> list[np.ndarray]:
        """``receivers`` of each broadcast in ``msgs``: for many robots, one compiled pass
        (``channel_kernels.heard``) buckets the robots in cells and measures for each message
        only the robots in the cells its disc touches, with the same exact tests."""
        if len(xy) <= INDEX_ABOVE:
            if len(msgs) < 2:
                return [self._receivers(m, xy, docked, None) for m in msgs]
            free = ~docked
            return [self._receivers(m, xy, docked, free) for m in msgs]
        if any(m.wide for m in msgs):  # the organism's calls apart, the rest compiled
            narrow = iter(self.receivers_all([m for m in msgs if not m.wide], xy, docked, near))
            wide: dict[float, np.ndarray] = {}
            for m in msgs:
                if m.wide and m.range not in wide:
                    wide[m.range] = np.flatnonzero(near_modules(xy, docked, m.range))
            return [wide[m.range] if m.wide else next(narrow) for m in msgs]
        if not msgs:
            return []
        rows = []
        for m in msgs:  # channel_kernels.COLUMNS
            if m.kind == Kind.RECRUITMENT and m.beacon is not None and not m.relayed:
                bc = m.beacon
                rows.append((*bc.point, m.range, math.cos(bc.normal), math.sin(bc.normal), 1.0,
                             0.0, m.sender))  # fmt: skip
            else:
                rows.append((*m.origin, m.range, 0.0, 0.0, 0.0, float(m.relayed), m.sender))
        got, counts = channel_kernels.heard(
            np.asarray(xy, dtype=np.float64), np.ascontiguousarray(docked, dtype=bool),
            np.array(rows, dtype=np.float64), self._cos_half,
        )  # fmt: skip
        ends = np.cumsum(counts).tolist()
        return [got[a:b] for a, b in zip([0, *ends[:-1]], ends, strict=True)]

    def deliver(
        self,
        msgs: list[SwarmMessage],
        xy: np.ndarray,
        docked: np.ndarray,
        near: sensing.Neighbourhood | None = None,
    ) -> SwarmInbox:
        inbox: SwarmInbox = {}
        broadcasts = [m for m in msgs if m.to is None]
        heard = iter(self.receivers_all(broadcasts, xy, docked, near))
        relays = self.cfg.relay_after > 0
        for m in msgs:
            if m.to is not None:  # addressed: arrives if the receiver is in range
                if _reaches(m, m.to, xy) or (relays and self._carried(m, m.to, xy, docked, near)):
                    inbox.setdefault(m.to, []).append(m)
                continue
            for r in next(heard).tolist():
                inbox.setdefault(r, []).append(m)
            to = m.recruiter
            if (
                relays and m.kind == Kind.IN_RANGE and to is not None
                and not _reaches(m, to, xy) and self._carried(m, to, xy, docked, near)
            ):  # fmt: skip
                inbox.setdefault(to, []).append(m)  # a far recruit's answer (not a lost one)
        return inbox

    @staticmethod
    def _carried(
        m: SwarmMessage,
        to: int,
        xy: np.ndarray,
        docked: np.ndarray,
        near: sensing.Neighbourhood | None,
    ) -> bool:
        """Does the organism carry ``m`` to ``to``: one end a module, the free end within
        ``m.range`` of some module (which passes it over the bus)?"""
        if docked[to] == docked[m.sender]:
            return False
        px, py = m.origin if docked[to] else (float(xy[to, 0]), float(xy[to, 1]))
        if near is not None:
            idx = near.tree.query_ball_point((px, py), m.range)
            return bool(np.any(docked[idx])) if idx else False
        d = np.hypot(xy[:, 0] - px, xy[:, 1] - py)
        return bool(np.any(docked & (d <= m.range)))


def near_modules(xy: np.ndarray, docked: np.ndarray, radius: float) -> np.ndarray:
    """Mask of the free robots within ``radius`` of a docked one (centre to centre)."""
    free = ~docked
    hit = np.zeros(len(xy), dtype=bool)
    if not free.any() or not docked.any():
        return hit
    modules = cKDTree(xy[docked])
    dist, _ = modules.query(xy[free], distance_upper_bound=radius * (1.0 + 1e-9) + 1e-9)
    hit[free] = dist <= radius
    return hit


def _reaches(m: SwarmMessage, to: int, xy: np.ndarray) -> bool:
    """Robot ``to`` is within ``m``'s range of where it was sent from."""
    return math.hypot(xy[to, 0] - m.origin[0], xy[to, 1] - m.origin[1]) <= m.range


class LossySwarm(SwarmChannel):
    """The swarm channel with lost messages: each broadcast delivery to one receiver is lost
    with the fault's probability (addressed answers go through)."""

    def __init__(self, inner: SwarmChannel, faults: Faults) -> None:
        self.inner, self.faults = inner, faults
        self.cfg = inner.cfg

    def receivers(self, m: SwarmMessage, xy: np.ndarray, docked: np.ndarray) -> np.ndarray:
        got = self.inner.receivers(m, xy, docked)
        return got[self.faults.keep_swarm(len(got))]

    def receivers_all(
        self,
        msgs: list[SwarmMessage],
        xy: np.ndarray,
        docked: np.ndarray,
        near: sensing.Neighbourhood | None = None,
    ) -> list[np.ndarray]:
        # The losses are drawn message by message, in the order the messages were sent.
        got = self.inner.receivers_all(msgs, xy, docked, near)
        return [g[self.faults.keep_swarm(len(g))] for g in got]


class SharedFrames(dict[int, list[BusMessage]]):
    """A tick's frames on the one organism's reliable bus: the dict holds each docked robot's
    addressed frames, and the broadcasts are held once (``shared``), for every robot in
    ``hearers`` (the docked ones) but their sender, instead of a copy in each member's list.
    ``frames_for`` gives a robot the list a per-robot delivery gives it (``expanded``: all)."""

    def __init__(self, msgs: list[BusMessage], docked: np.ndarray) -> None:
        super().__init__()
        self.msgs, self.docked = msgs, docked
        self.shared = [m for m in msgs if m.to is None]
        self.hearers = np.flatnonzero(docked) if self.shared else np.zeros(0, dtype=np.intp)
        for m in msgs:
            if m.to is not None and docked[m.to]:
                self.setdefault(m.to, []).append(m)

    def frames_for(self, i: int) -> list[BusMessage]:
        """Docked robot ``i``'s frames in the order sent."""
        return [m for m in self.msgs if (m.to == i if m.to is not None else m.sender != i)]

    def expanded(self) -> BusInbox:
        """Every robot's frames, as ``Bus.deliver`` gives them with ``wiring`` set."""
        robots = {*self, *self.hearers.tolist()}
        inbox = {i: self.frames_for(i) for i in sorted(robots)}
        return {i: got for i, got in inbox.items() if got}


class Bus:
    """The organism bus: reliable, every member (or the addressed one) gets each frame.

    One organism's bus hands its broadcasts over once (``SharedFrames``). With several
    organisms (``wiring`` set: each robot's organism, -1 none) a broadcast reaches only the
    members wired into the sender's organism: each organism has its own bus, and each robot
    gets its frames in a list of its own."""

    wiring: np.ndarray | None = None

    def owes(self) -> bool:
        """Frames still to deliver with no new message (a reliable bus owes none)."""
        return False

    def members(self, docked: np.ndarray, sender: int) -> np.ndarray:
        """The robots a broadcast from ``sender`` reaches (the sender included)."""
        if self.wiring is None:
            return np.flatnonzero(docked)
        return np.flatnonzero(docked & (self.wiring == self.wiring[sender]))

    def deliver(self, msgs: list[BusMessage], docked: np.ndarray) -> BusInbox:
        if self.wiring is None:
            return SharedFrames(msgs, docked)
        inbox: BusInbox = {}
        members: list[int] | None = None
        for m in msgs:
            if m.to is not None:
                if docked[m.to]:
                    inbox.setdefault(m.to, []).append(m)
                continue
            members = self.members(docked, m.sender).tolist()
            for r in members:
                if r != m.sender:
                    inbox.setdefault(r, []).append(m)
        return inbox


class LossyBus(Bus):
    """The organism bus with lost frames: each frame to each member is lost with the fault's
    probability and resent next tick (the wired bus acknowledges frames); a receiver's later
    frames wait behind a lost one, so each link keeps its order."""

    def __init__(self, faults: Faults) -> None:
        self.faults = faults
        self.backlog: list[BusMessage] = []

    def owes(self) -> bool:
        return bool(self.backlog)

    def deliver(self, msgs: list[BusMessage], docked: np.ndarray) -> BusInbox:
        inbox: BusInbox = {}
        frames = list(self.backlog)
        for m in msgs:
            if m.to is not None:
                frames.append(m)
            else:
                frames.extend(
                    dataclasses.replace(m, to=int(r)) for r in self.members(docked, m.sender)
                    if r != m.sender
                )  # fmt: skip
        self.backlog = []
        stalled: set[int] = set()
        for m in frames:
            assert m.to is not None
            if not docked[m.to]:
                continue  # not (or no longer) on the bus
            if m.to in stalled or self.faults.bus_frame_lost():
                stalled.add(m.to)
                self.backlog.append(m)
                continue
            inbox.setdefault(m.to, []).append(m)
        return inbox


class Channels:
    """Both channels with the messages in flight: ``post`` this tick, ``deliver`` the next."""

    def __init__(self, swarm: SwarmChannel, bus: Bus) -> None:
        self.swarm, self.bus = swarm, bus
        self.outbox: tuple[list[SwarmMessage], list[BusMessage]] = _NOTHING

    def post(self, swarm: list[SwarmMessage], bus: list[BusMessage]) -> None:
        """Send this tick's messages; the caller hands the lists over (a tick's ``Actions``
        are not touched again), so nothing is copied."""
        self.outbox = (swarm, bus)

    def deliver(
        self, poses: np.ndarray, docked: np.ndarray, near: sensing.Neighbourhood | None = None
    ) -> tuple[SwarmInbox, BusInbox]:
        """The inboxes of the messages posted last, for robots at ``poses`` (``near``: the
        tick's tree over them, if one is shared). A channel with nothing to deliver is not
        asked (most ticks of a small swarm send nothing; a lossy bus may still owe frames)."""
        swarm, bus = self.outbox
        self.outbox = _NOTHING
        s_in = self.swarm.deliver(swarm, poses[:, :2], docked, near) if swarm else {}
        b_in = self.bus.deliver(bus, docked) if bus or self.bus.owes() else {}
        return s_in, b_in


#: An empty outbox (never appended to: ``post`` replaces it).
_NOTHING: tuple[list[SwarmMessage], list[BusMessage]] = ([], [])


def channels_for(cfg: DamConfig, faults: Faults | None, robots: int = 0) -> Channels:
    """The run's channels: reliable, or decorated with the injected message loss; for more
    than ``INDEX_ABOVE`` ``robots`` the swarm channel's kernel is loaded now, in the setup."""
    if robots > INDEX_ABOVE:
        channel_kernels.load()
    swarm = SwarmChannel(cfg)
    bus: Bus = Bus()
    if faults is not None and faults.spec.swarm_loss > 0:
        swarm = LossySwarm(swarm, faults)
    if faults is not None and faults.spec.bus_loss > 0:
        bus = LossyBus(faults)
    return Channels(swarm, bus)
