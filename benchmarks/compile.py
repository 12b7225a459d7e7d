"""Compile speed on a generated organism of about 10,000 modules (target: under 1 s in all).

Generates a filled disc as a bitmap and its breadth-first tree as source (not timed: that
is the author's side), written twice: with straight runs as ``chain k`` (what ``shapec
import`` writes) and with every module spelled out as ``module``. Times each compiler stage
on each source: parse (text -> AST), check (static
checks), build (expand pieces and chains, lay out the IR), lower (DAM plan, edited plans,
symbol sequence and branches, goal cluster). Prints the best of --repeat runs per stage.

    python benchmarks/compile.py [--modules 10000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

from shapec.compiler import dam, ir
from shapec.compiler.goal import goal_cluster
from shapec.compiler.listing import branch_slices
from shapec.dsl import ast
from shapec.dsl.bitmap import central_cell, read_bitmap, spanning_tree
from shapec.dsl.check import check
from shapec.dsl.expand import expand
from shapec.dsl.format import format_ast
from shapec.dsl.fromtree import file_from_tree
from shapec.dsl.parser import lark_parser, parse_text

TARGET_S = 1.0


def disc_bitmap(modules: int) -> str:
    """A filled disc with at least ``modules`` cells."""
    r = math.sqrt(modules / math.pi)
    while True:
        n = math.ceil(r)
        rows = ["".join("#" if x * x + y * y <= r * r else "." for x in range(-n, n + 1))
                for y in range(n, -n - 1, -1)]  # fmt: skip
        if sum(row.count("#") for row in rows) >= modules:
            return "\n".join(rows) + "\n"
        r += 0.5


def best(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return min(times), result


def lower(org: ir.Organism) -> int:
    seq = dam.sequence(org)
    parts = (
        dam.plan_list(org),
        dam.edited_plan_slices(org),
        seq,
        dam.symbols(seq),
        branch_slices(org),
        goal_cluster(org),
    )
    return sum(len(p) for p in parts)


def sources(modules: int) -> dict[str, str]:
    drawing = disc_bitmap(modules)
    cells, _ = read_bitmap(drawing, "disc.txt")
    root = spanning_tree(cells, central_cell(cells), "disc.txt", drawing)
    return {
        style: format_ast(file_from_tree("disc", root, "a generated disc", chains))
        for style, chains in (("chains", True), ("modules", False))
    }


def run(style: str, source: str, repeat: int) -> float:
    t_parse, tree = best(lambda: parse_text(source, "disc.org"), repeat)
    assert isinstance(tree, ast.OrganismFile)
    t_check, pieces = best(lambda: check(tree), repeat)
    t_build, org = best(
        lambda: ir.build(tree.name, expand(tree, pieces), tree.description),  # type: ignore[arg-type]
        repeat,
    )
    assert isinstance(org, ir.Organism)
    t_lower, _ = best(lambda: lower(org), repeat)
    total = t_parse + t_check + t_build + t_lower
    print(f"[{style}] {len(org):,} modules, source {len(source):,} characters, "
          f"{source.count(chr(10)):,} lines")  # fmt: skip
    for name, t in (("parse", t_parse), ("check", t_check), ("build", t_build),
                    ("lower", t_lower)):  # fmt: skip
        print(f"{name:>8}: {t * 1000:8.1f} ms")
    verdict = "meets" if total < TARGET_S else "MISSES"
    print(f"   total: {total * 1000:8.1f} ms ({verdict} the {TARGET_S:.0f} s target)")
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modules", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    t0 = time.perf_counter()
    lark_parser()
    print(f"grammar load (once per process): {(time.perf_counter() - t0) * 1000:.1f} ms")
    for style, source in sources(args.modules).items():
        run(style, source, args.repeat)


if __name__ == "__main__":
    main()
