"""Per-robot random streams drawn from the run's one Generator, consumed a column per tick.

Every robot gets two child generators spawned deterministically from the run's Generator: one
fills a block of uniforms (``block`` ticks x ``width`` numbers) that the vectorised states read
one column per tick, the other serves the rare per-robot draws. Robot i's numbers therefore
depend only on the run seed and i, never on what other robots did, and reading a column over
all robots costs one array slice instead of N generator calls.
"""

from __future__ import annotations

import numpy as np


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
        for i, g in enumerate(self._block_rngs):
            self._buf[i] = g.random((self.block, self.width))

    def column(self, tick: int) -> np.ndarray:
        """(N, width) uniforms for this control tick (ticks must not go backwards by a block)."""
        if not self._base <= tick < self._base + self.block:
            self._refill(tick)
        return self._buf[:, tick - self._base, :]

    def rng(self, i: int) -> np.random.Generator:
        return self._own[i]
