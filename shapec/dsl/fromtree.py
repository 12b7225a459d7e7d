"""A plain module tree -> an organism AST, runs on M written as ``chain k``.

Used by ``shapec import`` (a spanning tree of a bitmap) and by the tests (random trees), so
that any tree the IR can hold can be written as source and formatted canonically.
"""

from __future__ import annotations

from dataclasses import dataclass

from shapec.dsl import ast
from shapec.dsl.tree import TreeNode


def _run(node: TreeNode) -> tuple[int, TreeNode]:
    """Follow a straight run: (number of modules, the last one) while the only child is on M."""
    k = 1
    while len(node.children) == 1 and node.children[0][0] == "M":
        node = node.children[0][1]
        k += 1
    return k, node


@dataclass
class _Build:
    sides: tuple[str, ...]
    k: int  # 0 for the seed's block


def _node(k: int, block: ast.Block | None) -> ast.Node:
    if k == 1:
        return ast.ModuleNode(block=block)
    return ast.ChainNode(length=ast.Number(k), block=block)


def block_from_tree(root: TreeNode, chains: bool = True) -> ast.Block:
    """The seed's block for a tree (iterative: trees can be deep); ``chains=False`` writes
    every module as ``module``."""
    out: list[ast.Node | ast.Block] = []
    work: list[_Build | TreeNode] = [_Build(tuple(s for s, _ in root.children), 0)]
    work.extend(child for _, child in reversed(root.children))
    while work:
        item = work.pop()
        if isinstance(item, TreeNode):
            k, last = _run(item) if chains else (1, item)
            work.append(_Build(tuple(s for s, _ in last.children), k))
            work.extend(child for _, child in reversed(last.children))
            continue
        n = len(item.sides)
        kids = out[len(out) - n :]
        del out[len(out) - n :]
        entries = tuple(
            ast.Entry(side=s, node=kid)  # type: ignore[arg-type]
            for s, kid in zip(item.sides, kids, strict=True)
        )
        block = ast.Block(entries=entries)
        out.append(block if item.k == 0 else _node(item.k, block if entries else None))
    (seed_block,) = out
    assert isinstance(seed_block, ast.Block)
    return seed_block


def file_from_tree(
    name: str, root: TreeNode, description: str | None = None, chains: bool = True
) -> ast.OrganismFile:
    """A whole source file (AST) for a tree."""
    seed = ast.SeedDef(block=block_from_tree(root, chains))
    return ast.OrganismFile(name=name, description=description, items=(seed,))
