"""Why the calling sides of a big organism wait late in a run: where the free robots are and
whether they hear the calls (issue 22, "Big organisms form in time that grows with their
depth").

One DAM run (the defaults unless ``--param``), watched from outside without changing it:
every second of simulated time each side's phase and the Flocking robots its beacon reaches
(exactly the swarm channel's receivers, its relay included); every ``--every`` s from
``--late`` on, where the free robots are (state, distance to the nearest module and to the
arena wall, following a wall, hearing any call). It prints

* the docked count every ``--every`` s (and the sides calling / with a recruit on its way /
  held);
* the calling spells that began from ``--late`` on: how long a side called before a recruit
  was on its way (median, 90th percentile, max, still calling at the end), split by how many
  Flocking robots its beacon reached during the spell (robot-seconds: 0 = nobody heard it),
  and whether it was relayed;
* the free robots at each sample from ``--late`` on;
* the recruitments from ``--late`` on: started, docked, given up (by reason), mean approach.

    python benchmarks/dam_reach.py [--organism gear|blockN|FILE.org] [--seed 0]
        [--late 900] [--every 100] [--stop S] [--param NAME=VALUE ...]
    python benchmarks/dam_reach.py --thesis-same 5 --param NAME=VALUE

``--thesis-same N`` runs the thesis' 7-module shapes, seeds 0..N-1, at the defaults and with
the ``--param`` values instead, and says whether each pair is the same run.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from shapec.cli.import_ import imported_source
from shapec.compiler.load import compile_file, compile_text
from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.fsm import FLOCKING, RECOVER, STATE_NAMES
from shapec.formers.dam.harness import Harness, run_dam
from shapec.formers.dam.session import ENGAGED, HELD, LOCKING

ROOT = Path(__file__).resolve().parent.parent
ON_ITS_WAY = (ENGAGED, LOCKING)


def organism(name: str):
    """gear (examples/), ``blockN`` (an N x N block, seed at the centre) or a .org file."""
    if name.startswith("block") and name[5:].isdigit():
        side = int(name[5:])
        text = ("#" * side + "\n") * side
        return compile_text(imported_source(text, Path(f"{name}.txt")), f"{name}.org")
    path = Path(name)
    return compile_file(path if path.suffix == ".org" else ROOT / "examples" / f"{name}.org")


@dataclass
class Spell:
    """A side calling (or waiting between recruits) until a recruit is on its way."""

    start: float
    end: float | None = None
    heard: float = 0.0  # robot-seconds of Flocking robots its beacon reached
    relay_heard: float = 0.0  # of those, through its relay
    relayed: bool = False
    samples: list[int] = field(default_factory=list)


class Watch:
    """Samples a harness between its ticks (it reads, never writes)."""

    def __init__(self, h: Harness, late: float, every: float) -> None:
        self.h, self.late, self.every = h, late, every
        self.open: dict[tuple[int, int], Spell] = {}
        self.spells: list[Spell] = []
        self.timeline: list[tuple[float, int, int, int, int]] = []
        self.free: list[dict[str, float]] = []
        # where free robots would be if spread evenly (a fixed sample, not the run's streams)
        pts = np.random.default_rng(0).random((20000, 2))
        self.uniform = pts * (h.width, h.height)

    def sessions(self):
        for brain in self.h.ctrl.modules.values():
            for side, sess in brain.sessions.items():
                yield (brain.robot, side), sess

    def second(self, t: float) -> None:
        """Each second: the spells and who hears them."""
        h = self.h
        xy = h.world.poses()[:, :2]
        docked = h.world.docked()
        flock = h.ctrl.state == FLOCKING
        swarm = h.channels.swarm
        seen = set()
        for key, sess in self.sessions():
            seen.add(key)
            on_way = sess.phase in ON_ITS_WAY
            if sess.phase == HELD or on_way:
                if key in self.open:
                    self._close(key, t)
                continue
            spell = self.open.get(key)
            if spell is None:
                spell = self.open[key] = Spell(t)
            if sess.phase != "calling" or not sess.message:
                continue
            got = swarm.receivers(sess.message[3], xy, docked)
            n = int(flock[got].sum())
            if sess.relayed and sess.relay and sess.relay[3] is not None:
                spell.relayed = True
                relay = swarm.receivers(sess.relay[3], xy, docked)
                extra = np.setdiff1d(relay, got)
                k = int(flock[extra].sum())
                spell.relay_heard += k
                n += k
            spell.heard += n
        for key in set(self.open) - seen:
            self._close(key, t)

    def _close(self, key: tuple[int, int], t: float) -> None:
        spell = self.open.pop(key)
        spell.end = t
        self.spells.append(spell)

    def sample(self, t: float) -> None:
        """Every ``every`` s: the timeline; from ``late`` on, the free robots."""
        h = self.h
        phases = Counter(sess.phase for _, sess in self.sessions())
        calling = phases["calling"] + phases["invited"] + phases["waiting"]
        on_way = phases[ENGAGED] + phases[LOCKING]
        docked = h.world.docked()
        self.timeline.append((t, int(docked.sum()), calling, on_way, phases[HELD]))
        if t < self.late:
            return
        xy = h.world.poses()[:, :2]
        state = h.ctrl.state
        free = ~docked & ((state == FLOCKING) | (state == RECOVER))
        fxy = xy[free]
        modules = cKDTree(xy[docked])
        d_mod, _ = modules.query(fxy)
        ref = self.uniform[modules.query(self.uniform)[0] > 0.5]  # points off the organism
        ref7 = float(np.mean(modules.query(ref)[0] <= 7.0))
        d_wall = np.minimum.reduce(
            [fxy[:, 0], h.width - fxy[:, 0], fxy[:, 1], h.height - fxy[:, 1]]
        )
        heard = np.zeros(len(xy), dtype=bool)
        faces = []
        for _, sess in self.sessions():
            if sess.phase == "calling" and sess.message:
                msg = sess.message[3]
                heard[h.channels.swarm.receivers(msg, xy, docked)] = True
                faces.append(msg.beacon.point)
                if sess.relayed and sess.relay and sess.relay[3] is not None:
                    heard[h.channels.swarm.receivers(sess.relay[3], xy, docked)] = True
        d_face = (cKDTree(np.array(faces)).query(fxy)[0] if faces
                  else np.full(len(fxy), np.inf))  # fmt: skip
        states = Counter(STATE_NAMES[s] for s in state[~docked])
        self.free.append({
            "t": t, "free": int((~docked).sum()), "flocking": states["Flocking"],
            "recover": states["Recover"], "recruits": sum(
                states[s] for s in ("LocateBeacon", "Alignment", "Docking")),
            "mod_med": float(np.median(d_mod)), "mod_p10": float(np.percentile(d_mod, 10)),
            "within7": float(np.mean(d_mod <= 7.0)), "uniform7": ref7,
            "within20": float(np.mean(d_mod <= 20.0)),
            "wall_med": float(np.median(d_wall)), "by_wall": float(np.mean(d_wall <= 3.0)),
            "following": float(np.mean(h.ctrl.follow_until[free] > t)),
            "face_med": float(np.median(d_face)), "face_min": float(np.min(d_face)),
            "hear": int((heard & (state == FLOCKING)).sum()), "faces": len(faces),
            "knows": float(np.mean(~np.isnan(h.ctrl.home[free, 0]))) if h.ctrl.home is not None
            else float("nan"),
        })  # fmt: skip


def run(args: argparse.Namespace) -> None:
    cfg = apply_params(DamConfig(), args.param)
    org = organism(args.organism)
    t0, c0 = time.perf_counter(), time.process_time()
    h = Harness(org, cfg, args.seed)
    if args.stop:
        h.cfg = dataclasses.replace(h.cfg, timeout=min(h.cfg.timeout, args.stop))
    watch = Watch(h, args.late, args.every)
    inner = h._tick
    per_second = round(1.0 / h.cfg.control_period)
    per_sample = round(args.every / h.cfg.control_period)

    def tick(t: float, k: int, substeps: int) -> None:
        if k % per_second == 0:
            watch.second(t)
        if k % per_sample == 0:
            watch.sample(t)
        inner(t, k, substeps)

    h._tick = tick  # type: ignore[method-assign]
    spent = [0.0]
    if h.ctrl.home is not None:  # what homing costs (its own CPU time)
        homing = h.ctrl._homing

        def timed(*a) -> None:
            c = time.process_time()
            homing(*a)
            spent[0] += time.process_time() - c

        h.ctrl._homing = timed  # type: ignore[method-assign]
    r = h.run()
    end = r.sim_time
    for key in list(watch.open):
        watch.open[key].end = None
        watch.spells.append(watch.open.pop(key))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"{args.organism} seed {args.seed}: {r.status} at {end:.1f} s, "
          f"{int(h.world.docked().sum())}/{len(org)} docked, {h.n} robots, arena "
          f"{h.width:.0f} x {h.height:.0f}, {wall:.0f} s wall, {cpu:.0f} s CPU"
          + (f" ({spent[0]:.1f} s of it homing)" if h.ctrl.home is not None else ""))  # fmt: skip
    print("\n  sim s  docked  calling  on its way  held")
    for t, d, c, e, held in watch.timeline:
        print(f"{t:7.0f} {d:7d} {c:8d} {e:11d} {held:5d}")
    report_spells(watch.spells, args.late, end)
    report_free(watch.free)
    report_recruits(h, args.late)


def report_spells(spells: list[Spell], late: float, end: float) -> None:
    late_spells = [s for s in spells if s.start >= late]
    print(f"\ncalling spells begun from {late:.0f} s on: {len(late_spells)}")
    print("  beacon reached (robot-s)  spells  engaged  median s  p90 s  max s  open at end "
          "(called s)  relayed")
    groups = (("0 (nobody)", lambda s: s.heard == 0), ("1-9", lambda s: 0 < s.heard < 10),
              ("10-99", lambda s: 10 <= s.heard < 100), ("100+", lambda s: s.heard >= 100),
              ("all", lambda s: True))  # fmt: skip
    for label, keep in groups:
        got = [s for s in late_spells if keep(s)]
        done = [s.end - s.start for s in got if s.end is not None]
        still = [end - s.start for s in got if s.end is None]
        med = f"{statistics.median(done):8.1f}" if done else "       -"
        p90 = f"{np.percentile(done, 90):6.1f}" if done else "     -"
        mx = f"{max(done):6.1f}" if done else "     -"
        st = f"{len(still)} ({', '.join(f'{x:.0f}' for x in sorted(still)[-4:])})" if still else "0"
        print(f"  {label:<25} {len(got):6d} {len(done):8d} {med} {p90} {mx}  {st:<22} "
              f"{sum(s.relayed for s in got)}")  # fmt: skip
    per = [s.heard / max((s.end or end) - s.start, 1.0) for s in late_spells]
    if per:
        print(f"  Flocking robots in reach per calling second: mean {statistics.mean(per):.2f}, "
              f"median {statistics.median(per):.2f}; relayed share of robot-s "
              f"{sum(s.relay_heard for s in late_spells) / max(sum(s.heard for s in late_spells), 1):.2f}")  # fmt: skip  # noqa: E501


def report_free(rows: list[dict[str, float]]) -> None:
    if not rows:
        return
    print("\nfree robots (Flocking + Recover; distances in sizes)")
    print("  sim s  free  flock  recov  recr | to module: p10  median  <=7  <=20 | "
          "even <=7 | to wall med  <=3  following | calling faces  nearest face med  min  hear  "
          "homing knows")
    for r in rows:
        print(f"{r['t']:7.0f} {r['free']:5d} {r['flocking']:6d} {r['recover']:6d} "
              f"{r['recruits']:5d} | {r['mod_p10']:14.1f} {r['mod_med']:7.1f} "
              f"{r['within7']:4.0%} {r['within20']:5.0%} {r['uniform7']:8.0%} | "
              f"{r['wall_med']:11.1f} "
              f"{r['by_wall']:4.0%} {r['following']:10.0%} | {r['faces']:13d} "
              f"{r['face_med']:17.1f} {r['face_min']:4.1f} {r['hear']:5d} "
              f"{r['knows']:13.0%}")  # fmt: skip


def report_recruits(h: Harness, late: float) -> None:
    ev = [e for e in h.events if e.time >= late]
    kinds = Counter(e.kind for e in ev)
    why = Counter(e.text.split("restarts: ", 1)[1] for e in ev if e.kind == "collision")
    print(f"\nrecruitments from {late:.0f} s on: started {kinds['recruit_started']}, docked "
          f"{kinds['docked']}, gave up {kinds['collision']}, relayed sides {kinds['relayed']}")
    for reason, k in why.most_common():
        print(f"  gave up: {reason}: {k}")
    started: dict[str, float] = {}
    took = []
    for e in ev:
        if e.kind == "recruit_started":
            started[e.text.split()[1]] = e.time
        elif e.kind == "docked" and e.text.split()[1] in started:
            took.append(e.time - started.pop(e.text.split()[1]))
    if took:
        print(f"  approach (on its way to docked): mean {statistics.mean(took):.1f} s, "
              f"median {statistics.median(took):.1f} s, max {max(took):.1f} s")


def same_with(params: list[str], seeds: int) -> None:
    """The thesis' 7-module shapes, seeds 0..seeds-1, at the defaults and with ``params``:
    the same runs (status, time, cells, statistics)?"""
    same = 0
    shapes = ("tshape", "hshape", "ishape", "snake", "cross")
    for shape in shapes:
        org = organism(shape)
        for seed in range(seeds):
            a = run_dam(org, DamConfig(), seed)
            b = run_dam(org, apply_params(DamConfig(), params), seed)
            ok = (a.status, a.sim_time, a.final_cells, a.organism_stats) == (
                b.status, b.sim_time, b.final_cells, b.organism_stats)  # fmt: skip
            same += ok
            print(f"{shape} seed {seed}: {a.status} {a.sim_time:.1f} s, with "
                  f"{' '.join(params)}: {b.status} {b.sim_time:.1f} s "
                  f"{'same' if ok else 'DIFFERENT'}", flush=True)  # fmt: skip
    print(f"{same}/{len(shapes) * seeds} the same")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--organism", default="gear")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--late", type=float, default=900.0, help="the late phase starts here (s)")
    ap.add_argument("--every", type=float, default=100.0, help="sample every S simulated s")
    ap.add_argument("--stop", type=float, default=0.0, help="stop the run here (s; 0: its limit)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--thesis-same", type=int, default=0, metavar="SEEDS",
                    help="instead: are the thesis' shapes the same runs with --param?")
    args = ap.parse_args()
    if args.thesis_same:
        same_with(args.param, args.thesis_same)
    else:
        run(args)


if __name__ == "__main__":
    main()
