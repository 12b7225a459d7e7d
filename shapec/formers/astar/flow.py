"""Time-expanded network flow for unlabelled robots (Yu and LaValle's reduction).

Node (v, t) is cell v at step t; unit-capacity arcs go from (v, t) to (v, t + 1) (wait) and to
(v', t + 1) for each free 4-neighbour v' (move); every node admits at most one robot. Nodes
that no start reaches within t steps, or that cannot reach a goal cell in the steps left, are
pruned. Robots are interchangeable, so any integral flow of value N from the starts (layer 0)
to the goal cells (layer T) is a plan with makespan <= T:

- ``feasible(T)``: scipy's Dinic max flow on the node-split network (C speed);
- ``min_cost_plan(T)``: the flow of least cost by HiGHS' simplex (the constraint matrix is
  a network matrix, so the basic optimum is integral); a move costs 1, a wait costs 1 except on
  a goal cell, where it is free, so the cost is the travel plus the waits away from the goal
  cells: a lower-bound proxy of the sum of arrival times that makes robots settle early.

Cycles in one step (two robots swapping, or k robots rotating) are replaced by waits: for
interchangeable robots the cells occupied are the same, with fewer moves and no swap conflict.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.optimize import linprog
from scipy.sparse.csgraph import maximum_flow, shortest_path

from shapec.formers.astar.problem import GridProblem, adjacency


class TimeExpanded:
    """The pruned time-expanded graph of one problem for horizon ``T``."""

    def __init__(self, problem: GridProblem, nbr: np.ndarray, horizon: int) -> None:
        self.problem = problem
        self.T = horizon
        v = problem.grid.width * problem.grid.height
        self.starts = np.array([problem.index(c) for c in problem.starts], dtype=np.int64)
        self.goals = np.array([problem.index(c) for c in problem.goals], dtype=np.int64)
        adj = adjacency(problem.grid)
        d_s = _multi_bfs(adj, self.starts, v)
        d_g = _multi_bfs(adj, self.goals, v)
        t = np.arange(horizon + 1)[:, None]
        self.usable = (d_s[None, :] <= t) & (d_g[None, :] <= horizon - t)  # (T+1, V)
        # Node ids for usable (v, t), layer by layer.
        self.node_id = np.full(self.usable.shape, -1, dtype=np.int64)
        self.node_id[self.usable] = np.arange(int(self.usable.sum()))
        self.n_nodes = int(self.usable.sum())
        is_goal = np.zeros(v, dtype=bool)
        is_goal[self.goals] = True
        tails, heads, costs = [], [], []
        cand = np.concatenate([np.arange(v)[:, None], nbr], axis=1)  # stay first, then 4 moves
        for k in range(horizon):
            src = np.nonzero(self.usable[k])[0]
            dst = cand[src]  # (m, 5)
            ok = dst >= 0
            ok[ok] = self.usable[k + 1][dst[ok]]
            s_rep = np.repeat(src, 5).reshape(-1, 5)
            a, b = s_rep[ok], dst[ok]
            tails.append(self.node_id[k][a])
            heads.append(self.node_id[k + 1][b])
            wait = a == b
            costs.append(np.where(wait & is_goal[a], 0.0, 1.0))
        self.tail = np.concatenate(tails) if tails else np.zeros(0, dtype=np.int64)
        self.head = np.concatenate(heads) if heads else np.zeros(0, dtype=np.int64)
        self.cost = np.concatenate(costs) if costs else np.zeros(0)
        self.node_cell = np.nonzero(self.usable)[1]  # cell of each node (row-major = by layer)
        self.node_layer = np.nonzero(self.usable)[0]

    @property
    def n_edges(self) -> int:
        return int(self.tail.size)

    def feasible(self) -> bool:
        """True when all robots can reach the goal cells within the horizon (max flow)."""
        if not (self.usable[0][self.starts].all() and self.usable[self.T][self.goals].all()):
            return False
        n = self.n_nodes
        # Split node k into in = k, out = n + k; source 2n, sink 2n + 1.
        src, snk = 2 * n, 2 * n + 1
        s0 = self.node_id[0][self.starts]
        gT = self.node_id[self.T][self.goals]
        rows = np.concatenate([np.arange(n), n + self.tail, np.full(s0.size, src), n + gT])
        cols = np.concatenate([n + np.arange(n), self.head, s0, np.full(gT.size, snk)])
        graph = sparse.csr_matrix(
            (np.ones(rows.size, dtype=np.int32), (rows, cols)), shape=(2 * n + 2, 2 * n + 2)
        )
        res = maximum_flow(graph, src, snk, method="dinic")
        return int(res.flow_value) == self.problem.n

    def min_cost_flow(self, time_limit: float | None) -> np.ndarray | None:
        """The 0/1 flow on the edges of least cost, or None (infeasible or out of time)."""
        n, e = self.n_nodes, self.n_edges
        # Conservation at inner layers, supply at layer 0, demand at layer T.
        ones = np.ones(e)
        out_m = sparse.csr_matrix((ones, (self.tail, np.arange(e))), shape=(n, e))
        in_m = sparse.csr_matrix((ones, (self.head, np.arange(e))), shape=(n, e))
        layer = self.node_layer
        inner = np.nonzero((layer > 0) & (layer < self.T))[0]
        first = self.node_id[0][self.starts]
        last = self.node_id[self.T][self.goals]
        a_eq = sparse.vstack([(in_m - out_m)[inner], out_m[first], in_m[last]]).tocsr()
        b_eq = np.concatenate([np.zeros(inner.size), np.ones(first.size), np.ones(last.size)])
        a_ub = in_m[inner]
        b_ub = np.ones(inner.size)
        options: dict[str, float | bool] = {"presolve": False}  # measured: 2x faster here
        if time_limit is not None:
            options["time_limit"] = max(time_limit, 0.01)
        res = linprog(
            self.cost, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, 1),
            method="highs-ds", options=options,
        )  # fmt: skip
        if res.status != 0 or res.x is None:
            return None
        x = np.rint(res.x)
        if np.abs(res.x - x).max() > 1e-6:
            return None  # not integral: should not happen for a network matrix
        return x.astype(bool)

    def paths(self, flow: np.ndarray) -> np.ndarray:
        """Robot cells per step (T + 1, N) as flat indices; robot i starts on ``starts[i]``."""
        succ_cell = self.node_cell[self.head[flow]]
        tail_node = self.tail[flow]
        nxt_of_node = np.full(self.n_nodes, -1, dtype=np.int64)
        nxt_of_node[tail_node] = succ_cell
        pos = self.starts.copy()
        frames = [pos.copy()]
        for k in range(self.T):
            nodes = self.node_id[k][pos]
            nxt = nxt_of_node[nodes]
            nxt = _remove_cycles(pos, nxt)
            pos = nxt
            frames.append(pos.copy())
        return np.stack(frames)


def _multi_bfs(adj: sparse.csr_matrix, sources: np.ndarray, v: int) -> np.ndarray:
    """Distance from the nearest source to every cell (large where unreachable)."""
    # A virtual super-source joined to every source gives one BFS.
    k = sources.size
    extra = sparse.csr_matrix(
        (np.ones(k, dtype=np.int8), (np.zeros(k, dtype=np.int64), sources)), shape=(1, v)
    )
    big = sparse.bmat([[None, extra], [extra.T, adj]]).tocsr()
    d = shortest_path(big, unweighted=True, directed=False, indices=0)[1:] - 1
    d[~np.isfinite(d)] = 10**9
    return d.astype(np.int64)


def _remove_cycles(pos: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Replace every cycle of moves (swap or rotation) in one step by waits."""
    where = {int(c): i for i, c in enumerate(pos)}
    out = nxt.copy()
    state = np.zeros(pos.size, dtype=np.int8)  # 0 new, 1 on the current chain, 2 done
    for i0 in range(pos.size):
        if state[i0] or out[i0] == pos[i0]:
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
