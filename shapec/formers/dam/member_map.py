"""The organism map a member knows (lattice cell -> org id), stored in memory linear in the
organism's modules.

Every member knows (nearly) the whole organism, and each learned it in its own order (a
member writes the child it docked before it hears what others docked in the same tick, and a
new member starts from its parent's order): a private dict per member held modules² entries
(about 1 GB for a block of 4,477 docked modules). Here the organism's members share one
append-only table of facts (``Facts``: each (cell, org id) pair once, numbered in the order it
was first learned), and a member's map is the list of its facts, in its own order, as runs of
consecutive fact numbers: members that learned in the same order share the runs' numbers, and
each order difference costs a run (a few per member). Lookups go through the table's facts of
a cell and a bisection over the member's runs sorted by their start. The map behaves exactly
as the ordered dict it replaces (same items in the same order, the same ``rewrites`` count);
``tests/test_dam_member_map.py`` checks it against a plain dict at every change along runs.

The organism's most frequent change, a JOINED notice that every member hears, reaches a map
through the organism's ``Feed`` (one list of the bus's JOINED notices, in order): a map that
follows the feed enters the notices it has not yet seen when it is next used, so the members
that do nothing (most of an organism) never pay for the modules that join.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import ItemsView as _ItemsView
from collections.abc import Iterable, Iterator, Mapping, MutableMapping

from shapec.lattice import Cell

_NONE: tuple[int, ...] = ()


class Facts:
    """One organism's module facts, shared by its members' maps: each (cell, org id) pair
    once, numbered in the order the organism first learned it (the table only grows: as
    many entries as distinct facts, linear in the modules and their changes)."""

    __slots__ = ("by_cell", "cells", "index", "orgs")

    def __init__(self) -> None:
        self.cells: list[Cell] = []
        self.orgs: list[int] = []
        self.index: dict[tuple[Cell, int], int] = {}
        self.by_cell: dict[Cell, tuple[int, ...]] = {}  # a cell's fact numbers (usually one)

    def number(self, cell: Cell, org: int) -> int:
        """The fact's number (a new one at the end for a fact not seen before)."""
        key = (cell, org)
        k = self.index.get(key)
        if k is None:
            k = len(self.cells)
            self.index[key] = k
            self.cells.append(cell)
            self.orgs.append(org)
            self.by_cell[cell] = (*self.by_cell.get(cell, _NONE), k)
        return k


class Feed(list[tuple[Cell, int, int]]):
    """The JOINED notices of one organism's bus as (cell, org id, sender robot), in the order
    the bus delivered them: delivered once, for every member map that follows it."""


class Known:
    """An immutable copy of a member's map (the WELCOME's "organism so far"): iterates the
    (cell, org id) pairs in the member's order; a map made from it shares its facts."""

    __slots__ = ("facts", "n", "runs")

    def __init__(self, facts: Facts, runs: list[int], n: int) -> None:
        self.facts, self.runs, self.n = facts, tuple(runs), n

    def __iter__(self) -> Iterator[tuple[Cell, int]]:
        cells, orgs, runs = self.facts.cells, self.facts.orgs, self.runs
        for i in range(0, len(runs), 2):
            s, e = runs[i], runs[i + 1]
            yield from zip(cells[s:e], orgs[s:e], strict=True)

    def __len__(self) -> int:
        return self.n

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Known):
            return tuple(self) == tuple(other)
        if isinstance(other, tuple):
            return tuple(self) == other
        return NotImplemented

    def __hash__(self) -> int:
        return hash(tuple(self))

    def __repr__(self) -> str:
        return f"Known({tuple(self)!r})"


class _Items(_ItemsView[Cell, int]):
    """``items()`` of a map, iterated from the runs (not a lookup per key)."""

    _mapping: MemberMap

    def __iter__(self) -> Iterator[tuple[Cell, int]]:
        m = self._mapping
        if m._feed is not None:
            m._catch_up()
        return iter(Known(m.facts, m._runs, m._n))


class MemberMap(MutableMapping[Cell, int]):
    """The organism map a module learned (lattice cell -> org id), in the order it learned
    it. It counts the changes that may drop or reorder cells (``rewrites``); new cells only
    ever go to the end, so what is derived from the cells in order (the beacon's organism
    points) can be extended instead of computed again (``cells_from``)."""

    __slots__ = ("_feed", "_hi", "_holes", "_lo", "_n", "_owner", "_runs", "_seen", "facts",
                 "rewrites")  # fmt: skip

    def __init__(
        self,
        source: Mapping[Cell, int] | Iterable[tuple[Cell, int]] = (),
        facts: Facts | None = None,
    ) -> None:
        self.rewrites = 0
        self._feed: Feed | None = None
        self._seen = self._owner = 0
        self._holes: list[tuple[int, int]] = []  # feed notices it had another way
        if isinstance(source, MemberMap) and source._feed is not None:
            source._catch_up()
        if isinstance(source, (MemberMap, Known)):
            runs = source._runs if isinstance(source, MemberMap) else source.runs
            self.facts, self._runs, self._n = source.facts, list(runs), len(source)
            self._sort_runs()
            return
        self.facts = facts if facts is not None else Facts()
        self._runs, self._lo, self._hi, self._n = [], [], [], 0
        pairs = source.items() if isinstance(source, Mapping) else source
        for cell, org in pairs:
            self._put(cell, org)  # a dict built from pairs: a later pair of a cell overwrites

    # -- the feed ------------------------------------------------------------------------
    def follow(self, feed: Feed, owner: int) -> None:
        """From now on enter the notices ``feed`` gets (not those robot ``owner``, whose map
        this is, sent: a member does not hear its own)."""
        self._feed, self._seen, self._owner = feed, len(feed), owner
        self._holes = []

    def skip(self, start: int, end: int) -> None:
        """The feed's notices ``start`` to ``end`` (the last ones) reached this map another
        way (a frame list of its own): never enter them."""
        if self._seen == start:
            self._seen = end
        else:
            self._holes.append((start, end))

    def unfollow(self) -> None:
        """Enter what the feed has so far and follow it no longer."""
        if self._feed is not None:
            self._catch_up()
            self._feed = None

    def following(self) -> Feed | None:
        """The feed this map follows, if any."""
        return self._feed

    def _catch_up(self) -> None:
        """Enter the feed's notices not yet seen, in order (each as ``map[cell] = org``)."""
        feed = self._feed
        assert feed is not None
        k = self._seen
        if k == len(feed):
            return
        end = self._seen = len(feed)
        holes, self._holes = self._holes, []
        self._feed = None  # the writes below use the map
        try:
            owner = self._owner
            for a, b in [*holes, (end, end)]:
                for cell, org, sender in feed[k:a]:
                    if sender != owner:
                        self[cell] = org
                k = b
        finally:
            self._feed = feed

    # -- the runs ------------------------------------------------------------------------
    def _sort_runs(self) -> None:
        """The runs sorted by their start (for the bisection of a lookup)."""
        runs = self._runs
        pairs = sorted((runs[i], runs[i + 1]) for i in range(0, len(runs), 2))
        self._lo = [s for s, _ in pairs]
        self._hi = [e for _, e in pairs]

    def _find(self, cell: Cell) -> int:
        """The number of the cell's fact in this map, -1 if the map lacks the cell."""
        ks = self.facts.by_cell.get(cell)
        if ks is None:
            return -1
        lo, hi = self._lo, self._hi
        for k in ks:
            j = bisect_right(lo, k) - 1
            if j >= 0 and k < hi[j]:
                return k
        return -1

    def _append(self, k: int) -> None:
        runs = self._runs
        if runs and runs[-1] == k:  # the next fact of the last run: the run grows
            runs[-1] = k + 1
            self._hi[bisect_right(self._lo, runs[-2]) - 1] = k + 1
            return
        runs.append(k)
        runs.append(k + 1)
        j = bisect_right(self._lo, k)
        self._lo.insert(j, k)
        self._hi.insert(j, k + 1)

    def _swap(self, old: int, new: int | None) -> None:
        """Fact ``old`` taken out of its place in the order, ``new`` (if any) put there."""
        runs = self._runs
        for i in range(0, len(runs), 2):
            s, e = runs[i], runs[i + 1]
            if s <= old < e:
                mid = (new, new + 1) if new is not None else ()
                parts = [p for p in ((s, old), mid, (old + 1, e)) if p and p[0] < p[1]]
                runs[i : i + 2] = [x for p in parts for x in p]
                self._sort_runs()
                return
        raise KeyError(old)  # pragma: no cover - callers found the fact first

    # -- the mapping ---------------------------------------------------------------------
    def __getitem__(self, cell: Cell) -> int:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        k = self._find(cell)
        if k < 0:
            raise KeyError(cell)
        return self.facts.orgs[k]

    # The lookups and the common change (a JOINED notice of the fact after the last run's)
    # written out: they are most of the map's work, once per member per module joined.
    def get(self, cell: Cell, default: int | None = None) -> int | None:  # type: ignore[override]
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        ks = self.facts.by_cell.get(cell)
        if ks is not None:
            lo = self._lo
            for k in ks:
                j = bisect_right(lo, k) - 1
                if j >= 0 and k < self._hi[j]:
                    return self.facts.orgs[k]
        return default

    def __contains__(self, cell: object) -> bool:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        ks = self.facts.by_cell.get(cell)  # type: ignore[call-overload]
        if ks is not None:
            lo = self._lo
            for k in ks:
                j = bisect_right(lo, k) - 1
                if j >= 0 and k < self._hi[j]:
                    return True
        return False

    def __setitem__(self, cell: Cell, org: int) -> None:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        facts, runs = self.facts, self._runs
        k = facts.index.get((cell, org))
        if k is not None and runs and runs[-1] == k and len(facts.by_cell[cell]) == 1:
            # The cell's only fact, right after the last run: new here unless a run starts
            # at it; if none does, the sorted run found is the last run itself.
            j = bisect_right(self._lo, k) - 1
            if self._lo[j] != k:
                runs[-1] = k + 1
                self._hi[j] = k + 1
                self._n += 1
                return
        self._put(cell, org)

    def _put(self, cell: Cell, org: int) -> None:
        old = self._find(cell)
        k = self.facts.index.get((cell, org))
        if k is None:
            k = self.facts.number(cell, org)
        if old < 0:
            self._append(k)
            self._n += 1
        elif old != k:  # a dict keeps a cell's place when its value changes
            self._swap(old, k)

    def __delitem__(self, cell: Cell) -> None:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        self.rewrites += 1
        old = self._find(cell)
        if old < 0:
            raise KeyError(cell)
        self._swap(old, None)
        self._n -= 1

    def pop(self, cell: Cell, *default: int | None) -> int | None:  # type: ignore[override]
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        self.rewrites += 1
        old = self._find(cell)
        if old < 0:
            if default:
                return default[0]
            raise KeyError(cell)
        self._swap(old, None)
        self._n -= 1
        return self.facts.orgs[old]

    def popitem(self) -> tuple[Cell, int]:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        self.rewrites += 1
        if not self._n:
            raise KeyError("popitem(): map is empty")
        k = self._runs[-1] - 1  # a dict pops its last item
        self._swap(k, None)
        self._n -= 1
        return self.facts.cells[k], self.facts.orgs[k]

    def clear(self) -> None:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        self.rewrites += 1
        self._runs, self._lo, self._hi, self._n = [], [], [], 0

    def update(self, *args: object, **kwargs: int) -> None:  # type: ignore[override]
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        self.rewrites += 1
        for cell, org in dict(*args, **kwargs).items():  # type: ignore[call-overload]
            self._put(cell, org)

    def __ior__(self, other: object) -> MemberMap:  # type: ignore[override]
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        self.rewrites += 1
        for cell, org in dict(other).items():  # type: ignore[call-overload]
            self._put(cell, org)
        return self

    def __len__(self) -> int:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        return self._n

    def __iter__(self) -> Iterator[Cell]:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        cells, runs = self.facts.cells, self._runs
        for i in range(0, len(runs), 2):
            yield from cells[runs[i] : runs[i + 1]]

    def items(self) -> _Items:  # type: ignore[override]
        return _Items(self)

    def __repr__(self) -> str:
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        return f"MemberMap({dict(self.items())!r})"

    # -- beyond a dict -------------------------------------------------------------------
    def cells_from(self, p: int) -> list[Cell]:
        """The cells after the first ``p``, in order (what joined since ``p`` were known)."""
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        cells, runs, out = self.facts.cells, self._runs, []
        for i in range(0, len(runs), 2):
            s, e = runs[i], runs[i + 1]
            if p >= e - s:
                p -= e - s
                continue
            out.extend(cells[s + p : e])
            p = 0
        return out

    def copy(self) -> MemberMap:
        """An independent map of the same items (sharing the facts, as every map does)."""
        return MemberMap(self)

    __copy__ = copy

    def snapshot(self) -> Known:
        """An immutable copy (for a WELCOME: a map made from it shares this map's facts)."""
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        return Known(self.facts, self._runs, self._n)

    def runs(self) -> int:
        """How many runs of consecutive facts the order takes (a measure of its cost)."""
        if self._feed is not None and self._seen != len(self._feed):
            self._catch_up()
        return len(self._runs) // 2
