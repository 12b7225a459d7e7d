"""Formability check speed: examples/gear.org, an imported 10,000-module shape, and (with
--big) organisms of about 100,000 modules.

For each organism prints the modules, the band cells searched one by one, and the seconds of
each stage: ``space`` (band, far-space runs, static union-find with every module docked),
``sequential`` (the backward union-find sweep plus the explanation of every problem),
``parallel`` (``schedule.parallel_schedule``: the peeling, the witnesses and the holds, plus
explaining what is left closed in, if anything), and ``formable`` (``formable_order``: the
search for a sibling order, or the time until it gives up). The 10,000-module shape is a
disc with 24 one-cell slots cut into its rim, as its breadth-first tree; the big ones are a
316 x 316 block and a 100,000-module staircase chain (its bounding box is 50,000 x 50,000
cells, all of it empty but a diagonal). Best of --repeat runs.

A second table times ``shapec import``'s peeled tree (``dsl.bitmap.peel_tree`` with
``compiler.formability.DrawingPeel``) and the schedule of the tree it gives, for the drawings
of benchmarks/data, examples/gear.txt and (with --big) the slotted disc. ``--first`` instead
compares the schedule's removal orders (``parallel_schedule(first=...)``) on the imports of
benchmarks/data and examples/letter.txt and on examples gear, snowflake and lizard.

``--drawn`` reports on the drawn shapes of benchmarks/data/drawn instead: the exact decision
over trees and orders, the seed chosen for depth, the repairs and (``--dam``) the DAM runs of
the repaired imports (``benchmarks/drawn.py``).

    python benchmarks/formability.py [--repeat 1] [--big] [--first]
    python benchmarks/formability.py --drawn [--dam] [--seeds 0 1] [--timeout S]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from pathlib import Path

from shapec.compiler import ir
from shapec.compiler.formability import Checker, DrawingPeel
from shapec.compiler.load import compile_file
from shapec.compiler.order import NoFormableOrder, formable_order
from shapec.compiler.schedule import Schedule, parallel_schedule
from shapec.dsl.bitmap import central_cell, peel_tree, read_bitmap, spanning_tree
from shapec.dsl.tree import TreeNode

ROOT = Path(__file__).resolve().parents[1]


def slotted_disc(modules: int = 10_000, slots: int = 24) -> str:
    """A filled disc of about ``modules`` cells with ``slots`` radial one-cell slots."""
    r = math.sqrt(modules / math.pi)
    n = math.ceil(r)
    rows = []
    for y in range(n, -n - 1, -1):
        row = ""
        for x in range(-n, n + 1):
            inside = x * x + y * y <= r * r
            angle = math.atan2(y, x) % (2 * math.pi)
            k = round(angle / (2 * math.pi / slots)) % slots
            ax = math.cos(k * 2 * math.pi / slots)
            ay = math.sin(k * 2 * math.pi / slots)
            on_ray = abs(x * ay - y * ax) < 0.5 and x * ax + y * ay > 0.7 * r
            row += "#" if inside and not on_ray else "."
        rows.append(row)
    return "\n".join(rows) + "\n"


def bfs_tree(text: str) -> ir.Organism:
    """The breadth-first tree ``shapec import`` starts from (before ordering siblings)."""
    cells, _ = read_bitmap(text, "shape.txt")
    return ir.build("shape", spanning_tree(cells, central_cell(cells), "shape.txt", text))


def block(side: int) -> ir.Organism:
    cells, _ = read_bitmap("\n".join("#" * side for _ in range(side)), "block.txt")
    return ir.build("block", spanning_tree(cells, (0, 0), "block.txt", ""))


def staircase(modules: int) -> ir.Organism:
    """A chain turning left and right in turn: a diagonal staircase."""
    node = TreeNode()
    for k in range(modules - 2, 0, -1):
        node = TreeNode(children=(("L" if k % 2 else "R", node),))
    return ir.build("staircase", TreeNode(children=(("R", node),)))


def best(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def measure(name: str, org: ir.Organism, repeat: int) -> None:
    t_space, checker = best(lambda: Checker(org), repeat)
    assert isinstance(checker, Checker)
    t_seq, seq = best(lambda: checker.check(org, "sequential"), repeat)
    t_par, par = best(lambda: parallel_schedule(org, checker), repeat)
    assert isinstance(par, Schedule)

    def order() -> str:
        try:
            new, _ = formable_order(org, checker)
            return "same" if new is org else "re-ordered"
        except NoFormableOrder:
            return "none found"

    t_order, found = best(order, repeat)
    print(
        f"{name:<22} {len(org):>8,} {checker.space.n:>9,} {t_space:>7.2f} {t_seq:>7.2f} "
        f"{t_par:>7.2f} {t_order:>8.2f}  {len(seq.problems):>4} / {len(par.problems):<5} "
        f"{found:<10} {len(par.holds):>5} {par.critical_path:>5} / {par.depth}"
    )


def measure_peel(name: str, text: str, repeat: int) -> None:
    cells, seed = read_bitmap(text, "shape.txt")
    seed = seed or central_cell(cells)
    t_peel, tree = best(
        lambda: peel_tree(cells, seed, "shape.txt", text, DrawingPeel(list(cells))), repeat
    )
    if not isinstance(tree, TreeNode):
        print(f"{name:<22} {len(cells):>8,}  the peeling stalls")
        return
    org = ir.build("shape", tree)
    t_par, par = best(lambda: parallel_schedule(org), repeat)
    assert isinstance(par, Schedule)
    print(
        f"{name:<22} {len(cells):>8,} {t_peel:>7.2f} {t_par:>8.2f} {par.formable!s:>9} "
        f"{len(par.holds):>6} {par.critical_path:>5} / {par.depth}"
    )


def compare_first() -> None:
    """Holds and critical paths of each removal order on the imports and big examples."""
    from shapec.cli.import_ import imported_source
    from shapec.compiler.load import compile_text
    from shapec.compiler.schedule import FIRST

    data = sorted((ROOT / "benchmarks" / "data").glob("*.txt"))
    drawings = [*data, ROOT / "examples" / "letter.txt"]
    orgs = {p.stem: compile_text(imported_source(p.read_text(), p)) for p in drawings}
    for name in ("gear", "snowflake", "lizard"):
        orgs[name] = compile_file(ROOT / "examples" / f"{name}.org")
    print(f"{'first':<8} {'holds':>6} {'critical - depth':>17}  per organism: holds critical/depth")
    for first in FIRST:
        rows = {name: parallel_schedule(org, first=first) for name, org in orgs.items()}
        holds = sum(len(s.holds) for s in rows.values())
        excess = sum(s.critical_path - s.depth for s in rows.values())
        each = ", ".join(f"{n} {len(s.holds)} {s.critical_path}/{s.depth}" for n, s in rows.items())
        print(f"{first:<8} {holds:>6} {excess:>17}  {each}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--big", action="store_true", help="also the 100,000-module organisms")
    ap.add_argument("--first", action="store_true", help="compare the removal orders only")
    ap.add_argument("--drawn", action="store_true", help="the drawn shapes (benchmarks/drawn.py)")
    args, rest = ap.parse_known_args()
    if args.drawn:
        from drawn import main as drawn

        drawn(rest)
        return
    if args.first:
        compare_first()
        return
    print(
        f"{'organism':<22} {'modules':>8} {'band':>9} {'space':>7} {'seq':>7} {'par':>7} "
        f"{'formable':>8}  problems (seq / par), order       holds  critical / depth"
    )
    measure("gear.org", compile_file(ROOT / "examples" / "gear.org"), args.repeat)
    measure("slotted disc (import)", bfs_tree(slotted_disc()), args.repeat)
    if args.big:
        measure("block 316 x 316", block(316), args.repeat)
        measure("staircase chain", staircase(100_000), args.repeat)  # seed + 99,999
    print()
    print(
        f"{'drawing (peeled tree)':<22} {'cells':>8} {'peel':>7} {'schedule':>8} {'formable':>9} "
        f"{'holds':>6}  critical / depth"
    )
    drawings = sorted((ROOT / "benchmarks" / "data").glob("*.txt"))
    for path in [*drawings, ROOT / "examples" / "gear.txt"]:
        measure_peel(path.name, path.read_text(), args.repeat)
    if args.big:
        measure_peel("slotted disc", slotted_disc(), args.repeat)


if __name__ == "__main__":
    main()
