"""The members' organism maps share one table of facts per organism (``member_map``) and are
exactly the ordered dicts they replace: along whole runs (sequential, parallel, self-repair,
reconfiguration, two organisms) every change to every member's map is made to a plain dict
as well, and after each the two hold the same items in the same order, count the same
rewrites and answer the same lookups."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable
from copy import copy as shallow_copy
from pathlib import Path
from typing import Any

import pytest

from shapec.cli.import_ import imported_source
from shapec.compiler.ir import Organism
from shapec.compiler.load import compile_text
from shapec.formers.base import FormResult
from shapec.formers.dam import membership
from shapec.formers.dam.member_map import Facts, Known, MemberMap
from shapec.lattice import Cell

#: Changes that the old map (a dict subclass) counted as rewrites.
_REWRITES = ("__delitem__", "pop", "popitem", "clear", "update", "__ior__")


class Checked(MemberMap):
    """A ``MemberMap`` that makes every change to a plain dict too and compares the two."""

    __slots__ = ("checks", "shadow", "shadow_rewrites")

    def __init__(self, source: Any = (), facts: Facts | None = None) -> None:
        self.shadow: dict[Cell, int] = dict(source.items() if hasattr(source, "items")
                                            else source)  # fmt: skip
        self.shadow_rewrites = 0
        self.checks = 0
        super().__init__(source, facts)
        self.check()

    def check(self) -> None:
        assert list(self.items()) == list(self.shadow.items())
        assert list(self) == list(self.shadow) and len(self) == len(self.shadow)
        assert self.rewrites == self.shadow_rewrites
        for p in {0, 1, len(self) // 2, len(self)}:
            assert self.cells_from(p) == list(itertools.islice(self.shadow, p, None))
        assert tuple(self.snapshot()) == tuple(self.shadow.items())
        self.checks += 1
        CHANGES.append(1)

    def __setitem__(self, cell: Cell, org: int) -> None:
        super().__setitem__(cell, org)
        self.shadow[cell] = org
        self.check()

    def _both(self, name: str, *args: Any) -> Any:
        err: Exception | None = None
        try:
            got = getattr(MemberMap, name)(self, *args)
        except KeyError as e:
            err, got = e, None
        if name in _REWRITES:
            self.shadow_rewrites += 1
        try:
            want = getattr(dict, name)(self.shadow, *args)
        except KeyError:
            assert err is not None
        else:
            assert err is None and (got is self or got == want), (name, args, got, want)
        self.check()
        if err is not None:
            raise err
        return got

    def __delitem__(self, cell: Cell) -> None:
        self._both("__delitem__", cell)

    def pop(self, cell: Cell, *default: int | None) -> int | None:  # type: ignore[override]
        return self._both("pop", cell, *default)  # type: ignore[no-any-return]

    def popitem(self) -> tuple[Cell, int]:
        return self._both("popitem")  # type: ignore[no-any-return]

    def clear(self) -> None:
        self._both("clear")

    def update(self, *args: object, **kwargs: int) -> None:  # type: ignore[override]
        assert not kwargs
        self._both("update", *args)

    def get(self, cell: Cell, default: int | None = None) -> int | None:  # type: ignore[override]
        got = super().get(cell, default)
        assert got == self.shadow.get(cell, default)
        return got

    def __contains__(self, cell: object) -> bool:
        got = super().__contains__(cell)
        assert got == (cell in self.shadow)
        return got


CHANGES: list[int] = []


def block(side: int) -> Organism:
    text = ("#" * side + "\n") * side
    return compile_text(imported_source(text, Path(f"block{side}.txt")), f"block{side}.org")


def test_a_map_is_the_dict_it_replaces() -> None:
    """Every change, on a small map: in place, deleted and put back at the end, popped."""
    m = Checked({(0, 0): 0, (0, 1): 1})
    m[(1, 0)] = 2
    m[(0, 1)] = -1  # a changed value keeps its place
    m[(0, 1)] = 1
    del m[(0, 0)]
    m[(0, 0)] = 0  # back at the end
    assert m.pop((5, 5), None) is None
    with pytest.raises(KeyError):
        m.pop((5, 5))
    with pytest.raises(KeyError):
        del m[(5, 5)]
    m.update({(2, 0): 3, (1, 0): 7})
    assert m.popitem() == ((2, 0), 3)
    m.setdefault((0, 0), 9)
    m.setdefault((3, 3), 4)
    copy = Checked(m.snapshot())
    assert copy.facts is m.facts and list(copy.items()) == list(m.items())
    copy[(9, 9)] = 9
    assert (9, 9) not in m and len(m) + 1 == len(copy)
    for other in (m.copy(), shallow_copy(m)):  # independent, as a dict's copies are
        other[(8, 8)] = 8
        assert (8, 8) not in m and other.facts is m.facts
    m.clear()
    assert not m and m.get((0, 1), -1) == -1


def test_members_that_learned_in_the_same_order_share_their_runs() -> None:
    """Two members hear the same facts, one with two of them swapped: the facts are stored
    once; the order costs a run per difference, not an entry per fact."""
    a = MemberMap({(0, 0): 0})
    b = MemberMap(a.snapshot())
    cells = [(0, k) for k in range(1, 200)]
    for k, c in enumerate(cells, start=1):
        a[c] = k
    b[cells[1]] = 2  # b's own child first
    for k, c in enumerate(cells, start=1):
        b[c] = k
    assert len(a.facts.cells) == 200 and a.facts is b.facts
    assert a.runs() == 1 and b.runs() == 4
    assert list(b)[:4] == [(0, 0), (0, 2), (0, 1), (0, 3)]
    assert isinstance(a.snapshot(), Known) and a.snapshot() == tuple(a.items())


@pytest.fixture
def checked(monkeypatch: pytest.MonkeyPatch) -> Iterable[None]:
    """Every member's map along the run is a ``Checked`` map."""
    monkeypatch.setattr(membership, "MemberMap", Checked)
    CHANGES.clear()
    yield
    assert len(CHANGES) > 20  # the maps were changed (and checked) all along the run


RUNS: list[tuple[str, str | Callable[[], Organism], dict[str, Any]]] = [
    ("cross-sequential", "cross", {"robots": 10}),
    ("block6-parallel", lambda: block(6), {}),
    ("cross-repair", "cross", {"faults": ["drop=2"]}),
    ("block5-bus-loss", lambda: block(5), {"faults": ["bus_loss=0.3"]}),
    ("tshape-from-cross", "tshape", {"robots": 10, "source": "cross"}),
]


@pytest.mark.parametrize(("name", "org", "flags"), RUNS, ids=[r[0] for r in RUNS])
def test_maps_equal_the_dicts_along_a_run(
    name: str,
    org: str | Callable[[], Organism],
    flags: dict[str, Any],
    checked: None,
    form_dam: Callable[..., FormResult],
) -> None:
    result = form_dam(org if isinstance(org, str) else org(), 0, **flags)
    assert result.formed, (name, result.message)
