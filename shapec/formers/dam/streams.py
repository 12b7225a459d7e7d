"""The run's randomness: its one root Generator, and per-robot streams consumed a column per tick.

``run_rng`` makes the root Generator of a run from an int seed or from a caller's Generator
(its seed sequence: ``np.random.default_rng(s)`` gives the run of seed ``s``), and the seed
number the approach planner and the result carry. The harness spawns its children from it:
start poses, the robots' streams, faults and the obstacle field each draw from their own.

Every robot gets two child generators spawned deterministically from the run's Generator: one
fills a block of uniforms (``block`` ticks x ``width`` numbers) that the vectorised states read
one column per tick, the other serves the rare per-robot draws. Robot i's numbers therefore
depend only on the run seed and i, never on what other robots did, and reading a column over
all robots costs one array slice instead of N generator calls.
"""

from __future__ import annotations

import numpy as np


def run_rng(seed: int | np.random.Generator) -> tuple[np.random.Generator, int]:
    """The run's root Generator and its seed number.

    A Generator counts by its seed sequence's identity (entropy, spawn key, pool size), not by
    its state: the same Generator, or one made alike, gives the same run whatever it has drawn
    or spawned before, and the caller's Generator is left untouched. Its seed number is the
    entropy of a root sequence (so ``default_rng(s)`` reports ``s``), else a number derived from
    the sequence (a spawned child differs from its parent)."""
    if not isinstance(seed, np.random.Generator):
        return np.random.default_rng(seed), int(seed)
    ss = seed.bit_generator.seed_seq
    if not isinstance(ss, np.random.SeedSequence):
        raise TypeError("a run's Generator needs a SeedSequence (np.random.default_rng(seed))")
    fresh = np.random.SeedSequence(ss.entropy, spawn_key=ss.spawn_key, pool_size=ss.pool_size)
    root = np.random.Generator(type(seed.bit_generator)(fresh))
    if not ss.spawn_key and isinstance(ss.entropy, int):
        return root, ss.entropy
    return root, int(fresh.generate_state(1, np.uint32)[0])


class Streams:
    """``column(tick)`` -> (N, width) uniforms in [0, 1); ``rng(i)`` -> robot i's own Generator."""

    def __init__(self, rng: np.random.Generator, n: int, *, width: int = 3, block: int = 512):
        children = rng.spawn(2 * n)
        self._block_rngs = children[:n]
        self._own = children[n:]
        self.n, self.width, self.block = n, width, block
        self._buf = np.zeros((n, block, width))
        self._base = -block  # first tick held in the buffer

    def _refill(self, tick: int) -> None:
        self._base = tick - tick % self.block
        buf = self._buf
        for i, g in enumerate(self._block_rngs):
            g.random(out=buf[i])  # the same numbers as random((block, width)), no copy

    def column(self, tick: int) -> np.ndarray:
        """(N, width) uniforms for this control tick (ticks must not go backwards by a block)."""
        if not self._base <= tick < self._base + self.block:
            self._refill(tick)
        return self._buf[:, tick - self._base, :]

    @property
    def base(self) -> int:
        """The first tick of the block held (``column`` loads the block of its tick)."""
        return self._base

    def held(self) -> np.ndarray:
        """(N, block, width): the uniforms of the block held, all its ticks (do not modify)."""
        return self._buf

    def rng(self, i: int) -> np.random.Generator:
        return self._own[i]
