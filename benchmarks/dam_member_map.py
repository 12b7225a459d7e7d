"""What a member's organism map (``shapec.formers.dam.member_map``) costs per operation, next
to the plain dict it replaced, in one process on the CPU clock: a lookup that finds its cell
and one that does not (``in``, ``get``), and a JOINED notice (a cell the organism's table
already holds, appended after the map's last run).

    python benchmarks/dam_member_map.py [--modules 2000]
"""

from __future__ import annotations

import argparse
import time
import timeit
from collections.abc import Callable

from shapec.formers.dam.member_map import MemberMap


def per_call(fn: Callable[[], object], calls: int) -> float:
    """CPU nanoseconds a call of ``fn`` (``calls`` calls a repeat, the best of five)."""
    return min(timeit.repeat(fn, number=calls, repeat=5, timer=time.process_time)) / calls * 1e9


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modules", type=int, default=2000)
    n = ap.parse_args().modules
    cells = [(k % 50, k // 50) for k in range(n)]
    plain = dict(zip(cells, range(n), strict=True))
    shared = MemberMap(plain)
    hit, miss = cells[n // 2], (10**6, 10**6)
    print(f"{n} modules; ns a call (CPU clock)   dict   MemberMap")
    for name, stmt in [("in, found", lambda m: hit in m), ("in, not found", lambda m: miss in m),
                       ("get, found", lambda m: m.get(hit, -1)),
                       ("get, not found", lambda m: m.get(miss, -1))]:  # fmt: skip
        a = per_call(lambda s=stmt: s(plain), 100_000)
        b = per_call(lambda s=stmt: s(shared), 100_000)
        print(f"    {name:<28} {a:6.0f} {b:9.0f}")
    empty = MemberMap({}, shared.facts).snapshot()  # a member that hears every JOINED

    def joined_dict() -> None:
        m: dict[tuple[int, int], int] = {}
        for k, c in enumerate(cells):
            m[c] = k

    def joined_map() -> None:
        m = MemberMap(empty)
        for k, c in enumerate(cells):
            m[c] = k

    a = per_call(joined_dict, 20) / n
    b = per_call(joined_map, 20) / n
    print(f"    {'JOINED (a known fact)':<28} {a:6.0f} {b:9.0f}")


if __name__ == "__main__":
    main()
