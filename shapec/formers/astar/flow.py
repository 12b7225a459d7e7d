"""Makespan-optimal unlabelled plans by max flow and min-cost flow on a time-expanded network.

Yu and LaValle's reduction: node (v, t) is cell v at step t, split into an in and an out node
joined by a unit arc (one robot per cell and step); unit arcs go from (v, t) to (v, t + 1)
(wait) and to (v', t + 1) for each free 4-neighbour v' (move). Nodes that no start reaches in
t steps, or that cannot reach a goal cell in the T - t steps left (BFS distances), are pruned.
Robots are interchangeable, so any integral flow of value N from the starts (layer 0) to the
goal cells (layer T) is a plan of makespan <= T. The solvers are OR-Tools' C++ ones:

- ``TimeExpanded.feasible``: ``SimpleMaxFlow`` (push-relabel);
- ``TimeExpanded.min_cost_flow``: ``SimpleMinCostFlow`` (cost scaling, integral): a wait on a
  goal cell is free, every other arc costs ``8T`` (so the cost counts steps spent away from a
  goal cell, a proxy of the sum of arrival times), a move at step t costs 4t more, so of two
  equally long plans the one whose robots go early is taken, plus a seeded jitter below 4 per
  move arc that breaks the many exact ties (a robot's jitter over a whole plan stays below
  one step's ``8T``), which made the solver about 1.7x faster on 1,000-robot networks.

``horizon_search`` finds the least feasible T from a lower bound upwards (feasibility is
monotone in T: robots can wait on the goal cells). ``paths`` turns a flow into robot paths;
cycles in one step (two robots swapping, or k robots rotating) are replaced by waits: for
interchangeable robots the cells occupied are the same, with fewer moves and no swap conflict.
"""

from __future__ import annotations

import time

import numpy as np
from ortools.graph.python import max_flow, min_cost_flow
from scipy import sparse
from scipy.sparse.csgraph import shortest_path

from shapec.formers.astar.problem import GridProblem, adjacency, neighbour_table

#: Distance value of a cell no source reaches.
FAR = 10**9
#: Move arcs cost up to this much more (seeded), to break ties for the min-cost flow solver.
JITTER = 4


class TimeExpanded:
    """The pruned time-expanded network of one problem for horizon ``T``."""

    def __init__(
        self, problem: GridProblem, horizon: int, d_s: np.ndarray, d_g: np.ndarray,
        nbr: np.ndarray, usable: np.ndarray | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:  # fmt: skip
        rng = rng if rng is not None else np.random.default_rng(0)
        self.problem = problem
        self.T = horizon
        v = problem.grid.width * problem.grid.height
        self.starts = np.array([problem.index(c) for c in problem.starts], dtype=np.int64)
        self.goals = np.array([problem.index(c) for c in problem.goals], dtype=np.int64)
        t = np.arange(horizon + 1)[:, None]
        self.usable = (d_s[None, :] <= t) & (d_g[None, :] <= horizon - t)  # (T+1, V)
        if usable is not None:
            self.usable &= usable
        self.node_id = np.full(self.usable.shape, -1, dtype=np.int64)
        layer, cell = np.nonzero(self.usable)
        self.n_nodes = int(layer.size)
        self.node_id[layer, cell] = np.arange(self.n_nodes)
        self.node_layer, self.node_cell = layer, cell
        is_goal = np.zeros(v, dtype=bool)
        is_goal[self.goals] = True
        cand = np.concatenate([np.arange(v)[:, None], nbr], axis=1)  # stay first, then 4 moves
        tails, heads, costs = [], [], []
        for k in range(horizon):
            src = np.nonzero(self.usable[k])[0]
            dst = cand[src]  # (m, 5)
            ok = dst >= 0
            ok[ok] = self.usable[k + 1][dst[ok]]
            a = np.repeat(src, 5).reshape(-1, 5)[ok]
            b = dst[ok]
            tails.append(self.node_id[k][a])
            heads.append(self.node_id[k + 1][b])
            wait = a == b
            jitter = rng.integers(0, JITTER, a.size)
            cost = np.where(wait & is_goal[a], 0, 8 * horizon) + np.where(wait, 0, 4 * k + jitter)
            costs.append(cost)
        empty = np.zeros(0, dtype=np.int64)
        self.tail = np.concatenate(tails) if tails else empty
        self.head = np.concatenate(heads) if heads else empty
        self.cost = np.concatenate(costs).astype(np.int64) if costs else empty

    @property
    def n_edges(self) -> int:
        return int(self.tail.size)

    def _ends_usable(self) -> bool:
        return bool(self.usable[0][self.starts].all() and self.usable[self.T][self.goals].all())

    def _arcs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Node-split arcs: in-node k, out-node n + k; in -> out first, then the moves."""
        n = self.n_nodes
        tails = np.concatenate([np.arange(n), n + self.tail])
        heads = np.concatenate([np.arange(n), self.head])
        heads[:n] += n
        costs = np.concatenate([np.zeros(n, dtype=np.int64), self.cost])
        return tails, heads, costs

    def feasible(self) -> bool:
        """True when all robots can reach the goal cells within the horizon (max flow)."""
        return self.max_flow() is not None

    def max_flow(self) -> np.ndarray | None:
        """Which move arcs carry a robot in a maximum flow of value N, or None (infeasible)."""
        if not self._ends_usable():
            return None
        n = self.n_nodes
        src, snk = 2 * n, 2 * n + 1
        tails, heads, _ = self._arcs()
        s0 = self.node_id[0][self.starts]
        g_t = self.node_id[self.T][self.goals]
        tails = np.concatenate([tails, np.full(s0.size, src), n + g_t])
        heads = np.concatenate([heads, s0, np.full(g_t.size, snk)])
        mf = max_flow.SimpleMaxFlow()
        mf.add_arcs_with_capacity(tails, heads, np.ones(tails.size, dtype=np.int64))
        if mf.solve(src, snk) != mf.OPTIMAL or int(mf.optimal_flow()) != self.problem.n:
            return None
        return mf.flows(np.arange(n, n + self.n_edges)) > 0

    def min_cost_flow(self) -> np.ndarray | None:
        """Which move arcs carry a robot in the flow of least cost, or None when infeasible."""
        if not self._ends_usable():
            return None
        n = self.n_nodes
        tails, heads, costs = self._arcs()
        mcf = min_cost_flow.SimpleMinCostFlow()
        mcf.add_arcs_with_capacity_and_unit_cost(
            tails, heads, np.ones(tails.size, dtype=np.int64), costs
        )
        supply = np.zeros(2 * n, dtype=np.int64)
        supply[self.node_id[0][self.starts]] = 1
        supply[n + self.node_id[self.T][self.goals]] = -1
        mcf.set_nodes_supplies(np.arange(2 * n), supply)
        if mcf.solve() != mcf.OPTIMAL:
            return None
        flows = mcf.flows(np.arange(n, tails.size))
        return flows > 0

    def paths(self, flow: np.ndarray) -> np.ndarray:
        """Robot cells per step (T + 1, N) as flat indices; robot i starts on ``starts[i]``."""
        nxt_of_node = np.full(self.n_nodes, -1, dtype=np.int64)
        nxt_of_node[self.tail[flow]] = self.node_cell[self.head[flow]]
        pos = self.starts.copy()
        frames = [pos.copy()]
        for k in range(self.T):
            nxt = nxt_of_node[self.node_id[k][pos]]
            pos = remove_cycles(pos, nxt)
            frames.append(pos.copy())
        return np.stack(frames)


def multi_bfs(problem: GridProblem, sources: np.ndarray) -> np.ndarray:
    """Distance from the nearest source cell to every cell (``FAR`` where unreachable)."""
    adj = adjacency(problem.grid)
    v = adj.shape[0]
    k = sources.size
    extra = sparse.csr_matrix(
        (np.ones(k, dtype=np.int8), (np.zeros(k, dtype=np.int64), sources)), shape=(1, v)
    )
    big = sparse.bmat([[None, extra], [extra.T, adj]]).tocsr()
    d = shortest_path(big, unweighted=True, directed=False, indices=0)[1:] - 1
    d[~np.isfinite(d)] = FAR
    return d.astype(np.int64)


class FlowPlanner:
    """Builds the networks of one problem for any horizon (the BFS distances are shared)."""

    def __init__(self, problem: GridProblem, seed: int = 0) -> None:
        self.problem = problem
        self.seed = seed
        self.nbr = neighbour_table(problem)
        self.d_s = multi_bfs(problem, np.array([problem.index(c) for c in problem.starts]))
        self.d_g = multi_bfs(problem, np.array([problem.index(c) for c in problem.goals]))

    def network(self, horizon: int) -> TimeExpanded:
        rng = np.random.default_rng([self.seed, horizon])  # the same network for a horizon
        return TimeExpanded(self.problem, horizon, self.d_s, self.d_g, self.nbr, rng=rng)

    def horizon_search(
        self, lower: int, upper: int, deadline: float | None
    ) -> tuple[TimeExpanded | None, np.ndarray | None, str]:
        """The least feasible horizon in [lower, upper]: its network and a max flow on it.

        (None, None, why) when no horizon in the range is feasible or the deadline passed.
        """
        for horizon in range(lower, upper + 1):
            if deadline is not None and time.perf_counter() > deadline:
                return None, None, "the planning deadline passed during the horizon search"
            te = self.network(horizon)
            x = te.max_flow()
            if x is not None:
                return te, x, f"makespan {horizon} is the least feasible (max flow)"
        return None, None, f"no feasible horizon in [{lower}, {upper}]"


def remove_cycles(pos: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Replace every cycle of moves (swap or rotation) in one step by waits."""
    where = {int(c): i for i, c in enumerate(pos)}
    out = nxt.copy()
    state = np.zeros(pos.size, dtype=np.int8)  # 0 new, 1 on the current chain, 2 done
    for i0 in np.nonzero(out != pos)[0].tolist():
        if state[i0]:
            continue
        chain, i, closed = [], i0, False
        while True:
            state[i] = 1
            chain.append(i)
            j = where.get(int(out[i]))
            if j is None or out[j] == pos[j] or state[j] == 2:
                break  # the chain ends in a free cell or behind a waiting robot
            if state[j] == 1:
                closed, i = True, j
                break
            i = j
        if closed:  # robots from i on the chain rotate: make them wait
            cyc = chain[chain.index(i) :]
            out[cyc] = pos[cyc]
        for c in chain:
            state[c] = 2
    return out
