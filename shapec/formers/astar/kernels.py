"""Compiled (numba) kernels of the labelled planners: per-agent BFS, one PIBT step, costs.

The PIBT step is Okumura's PIBT with the swap operation of PIBT+/LaCAM3 (read in Kei18/lacam3's
``pibt.cpp``; this code is our own). Each agent in priority order takes the candidate cell
(its neighbours and its own cell) nearest its goal, ties broken by a seeded random number; an
agent whose cell is wanted by a higher one inherits its priority and must move away, else the
higher one tries its next candidate. The swap: when agent i wants the cell of agent j and they
stand in a corridor (a chain of cells with no room to pass), and j is better off on i's side,
i reverses its candidate order (steps back) and pulls j after it, so two agents can trade
places through a corridor, e.g. one that has settled on its goal in a dead end.

Arrays: ``nbr`` (V, 4) free 4-neighbours (-1 none; the step's ``nbr5`` adds the cell itself as
column 4), ``deg`` their count, ``dist`` (N, V) each agent's distance to its own goal,
``grad`` (N, V) what the step reads of them, one byte a cell (``gradient_rows``: which
neighbours are nearer; on a 4-grid that decides every comparison PIBT makes),
configurations as int32 cell indices per agent, ``NO`` = -1. The random numbers come from an
explicit xorshift64 state (``state[0]``): the same seed gives the same configurations
bit for bit.

Speed (``benchmarks/astar_scale.py --step-time``): the step's kernels are compiled without
numba's reference counting (``_nrt=False``: they allocate nothing), whose atomic increments
and decrements of the arrays passed between the inlined helpers were half the step's time;
an agent's candidate order is one byte of ``grad`` (prefetched a few agents ahead in priority
order) and one random draw indexing ``ORDERS``, instead of five distance reads, five draws
and a sorting network; the swap checks read ``grad`` too.
"""

from __future__ import annotations

import itertools

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

#: No agent / no cell.
NO = -1


@nb.njit(cache=True)
def bfs_rows(
    nbr: np.ndarray, goals: np.ndarray, lo: int, hi: int, out: np.ndarray, far: int
) -> int:
    """Fill ``out[r]`` with the grid distance from ``goals[r]`` for r in [lo, hi).

    Returns the largest distance written (a caller with uint16 rows checks it stays below
    ``far``, the unreachable value).
    """
    v_count = nbr.shape[0]
    queue = np.empty(v_count, np.int32)
    top = 0
    for r in range(lo, hi):
        row = out[r]
        row[:] = far
        g = goals[r]
        row[g] = 0
        queue[0] = g
        head, tail = 0, 1
        while head < tail:
            v = queue[head]
            head += 1
            dv = int(row[v]) + 1
            for k in range(4):
                u = nbr[v, k]
                if u >= 0 and row[u] == far:
                    row[u] = min(dv, far - 1)
                    if dv > top:
                        top = dv
                    queue[tail] = u
                    tail += 1
    return top


@nb.njit(cache=True, inline="always", _nrt=False)
def rand64(state: np.ndarray) -> np.uint64:
    """The next 64 random bits of the xorshift64 state."""
    x = state[0]
    x ^= x << np.uint64(13)
    x ^= x >> np.uint64(7)
    x ^= x << np.uint64(17)
    state[0] = x
    return x


@nb.njit(cache=True, inline="always", _nrt=False)
def _nearer(a: int, v: int, u: int, grad: np.ndarray, nbr: np.ndarray) -> bool:
    """Whether cell u, a neighbour of v, is nearer agent a's goal than v (``grad``: the
    distance rows' comparison of two neighbours, from the row's one byte at v)."""
    for k in range(4):
        if nbr[v, k] == u:
            return (grad[a, v] >> k) & 1 == 1
    return False


@nb.njit(cache=True, _nrt=False)
def _swap_required(
    pusher: int, puller: int, v_pusher: int, v_puller: int,
    grad: np.ndarray, nbr: np.ndarray, deg: np.ndarray, room: np.ndarray, goals: np.ndarray,
    occ_now: np.ndarray,
) -> bool:  # fmt: skip
    """Whether ``pusher`` (on v_pusher) can only pass ``puller`` (on v_puller) by a swap.

    Walks the corridor from v_puller away from the pusher while the pusher gets nearer its
    goal; a cell with two exits (not counting dead-end goals occupied by their agents) is
    room to pass, so no swap is needed. ``room`` (``pibt.room_of``) answers that at once for
    most cells of an open map.
    """
    while _nearer(pusher, v_pusher, v_puller, grad, nbr):
        if room[v_puller] >= 2:
            return False
        n = deg[v_puller]
        tmp = NO
        for k in range(4):
            u = nbr[v_puller, k]
            if u < 0:
                continue
            a = occ_now[u]
            if u == v_pusher or (deg[u] == 1 and a != NO and goals[a] == u):
                n -= 1
            else:
                tmp = u
        if n >= 2:
            return False
        if n <= 0:
            break
        v_pusher, v_puller = v_puller, tmp
    return _nearer(puller, v_puller, v_pusher, grad, nbr) and (
        v_pusher == goals[pusher] or _nearer(pusher, v_pusher, v_puller, grad, nbr)
    )


@nb.njit(cache=True, _nrt=False)
def _swap_possible(
    v_pusher0: int, v_puller0: int, nbr: np.ndarray, deg: np.ndarray, room: np.ndarray,
    goals: np.ndarray, occ_now: np.ndarray,
) -> bool:  # fmt: skip
    """Whether pulling along the corridor from v_puller0 reaches a cell with room to pass."""
    v_pusher, v_puller = v_pusher0, v_puller0
    while v_puller != v_pusher0:
        if room[v_puller] >= 2:
            return True
        n = deg[v_puller]
        tmp = NO
        for k in range(4):
            u = nbr[v_puller, k]
            if u < 0:
                continue
            a = occ_now[u]
            if u == v_pusher or (deg[u] == 1 and a != NO and goals[a] == u):
                n -= 1
            else:
                tmp = u
        if n >= 2:
            return True
        if n <= 0:
            return False
        v_pusher, v_puller = v_puller, tmp
    return False


@nb.njit(cache=True, _nrt=False)
def _swap_agent(
    i: int, q_from: np.ndarray, q_to: np.ndarray, best: int, grad: np.ndarray,
    nbr: np.ndarray, deg: np.ndarray, room: np.ndarray, goals: np.ndarray, occ_now: np.ndarray,
) -> int:  # fmt: skip
    """The agent i should swap with (pull behind it), or NO.

    None when i's best cell ``best`` has room to pass (``room``): both checks below would
    stop at their first corridor cell, ``best`` (it is i's nearest candidate, so the clear
    check's walk ends at once when the agent behind gets no nearer there), and skipping them
    spares reading the ``grad`` rows of i's neighbours.
    """
    if room[best] >= 2:
        return NO
    here = q_from[i]
    j = occ_now[best]
    if (j != NO and j != i and q_to[j] == NO
            and _swap_required(i, j, here, q_from[j], grad, nbr, deg, room, goals, occ_now)
            and _swap_possible(q_from[j], here, nbr, deg, room, goals, occ_now)):  # fmt: skip
        return j
    if best != here:  # the clear operation (push and swap): an agent behind i is in the way
        for k in range(4):
            u = nbr[here, k]
            if u < 0:
                continue
            a = occ_now[u]
            if (a != NO and best != q_from[a]
                    and _swap_required(a, i, here, best, grad, nbr, deg, room, goals, occ_now)
                    and _swap_possible(best, here, nbr, deg, room, goals, occ_now)):  # fmt: skip
                return a
    return NO


@intrinsic
def _prefetch(
    typingctx: object, arr: types.Array, i: types.Integer, j: types.Integer
) -> tuple:  # fmt: skip
    """Ask the cache for ``arr[i, j]`` (LLVM's prefetch: no load, nothing waits for it).

    numba's intrinsic protocol: called with the argument types, returns the signature and the
    code generator."""
    sig = types.void(arr, i, j)

    def codegen(context: object, builder: ir.IRBuilder, signature: object, args: tuple) -> object:
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        idx = [context.cast(builder, args[1], signature.args[1], types.intp),
               context.cast(builder, args[2], signature.args[2], types.intp)]  # fmt: skip
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, idx)
        if str(ptr.type) == "ptr":  # LLVM's opaque pointers (recent llvmlite)
            name = "llvm.prefetch.p0"
        else:  # typed pointers (older llvmlite)
            ptr = builder.bitcast(ptr, ir.IntType(8).as_pointer())
            name = "llvm.prefetch.p0i8"
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [ptr.type, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, name)
        # read, keep in all cache levels, data cache
        builder.call(fn, [ptr, ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen


#: Agents ahead in priority order whose ``grad`` byte the step prefetches.
PREFETCH_AHEAD = 4


@nb.njit(cache=True, _nrt=False)
def gradient_rows(dist: np.ndarray, nbr: np.ndarray, lo: int, hi: int, out: np.ndarray) -> None:
    """``out[i, v]`` for i in [lo, hi): bit k set when neighbour k of cell v is nearer agent i's
    goal than v, bit 4 + k when it is free and not nearer (on a 4-grid, one step farther: the
    grid is bipartite, so no neighbour is as far)."""
    v_count = nbr.shape[0]
    for i in range(lo, hi):
        for v in range(v_count):
            dv = dist[i, v]
            b = 0
            for k in range(4):
                u = nbr[v, k]
                if u >= 0:
                    b |= (1 << k) if dist[i, u] < dv else (16 << k)
            out[i, v] = b


def order_table() -> np.ndarray:
    """``ORDERS[g, r]``: the candidate slots (0-3 neighbour k, 4 the cell itself) of a cell whose
    ``grad`` byte is g, under the r-th of the 24 orders of the four directions: the nearer
    neighbours, then the cell itself, then the farther ones, each group in that order; packed
    3 bits a slot, the count from bit 15. A uniform r gives every group a uniform order: the
    distribution of the sort by distance with random ties it replaced."""
    out = np.zeros((256, 24), np.int32)
    for g in range(256):
        for r, perm in enumerate(itertools.permutations(range(4))):
            near = [k for k in perm if g >> k & 1]
            far = [k for k in perm if g >> (k + 4) & 1 and not g >> k & 1]
            slots = [*near, 4, *far]
            out[g, r] = sum(s << (3 * a) for a, s in enumerate(slots)) | (len(slots) << 15)
    return out


#: ``order_table()``, passed to the step (``pibt.Generator.arrays``).
ORDERS = order_table()


@nb.njit(cache=True, inline="always", _nrt=False)
def _order(i: int, here: int, grad: np.ndarray, orders: np.ndarray, state: np.ndarray) -> int:
    """Agent i's candidate slots on ``here``, nearest its goal first, ties at random (one draw)."""
    x = rand64(state)
    r = np.int64(((x >> np.uint64(40)) * np.uint64(24)) >> np.uint64(24))
    return np.int64(orders[grad[i, here], r])


@nb.njit(cache=True, inline="always", _nrt=False)
def _reversed(pack: int) -> int:
    """The packed candidate slots in reverse order (the swap's step back)."""
    m = pack >> 15
    out = m << 15
    for a in range(m):
        out |= ((pack >> (3 * a)) & 7) << (3 * (m - 1 - a))
    return out


@nb.njit(cache=True, inline="always", _nrt=False)
def _pibt(
    i0: int, q_from: np.ndarray, q_to: np.ndarray, grad: np.ndarray,
    nbr: np.ndarray, deg: np.ndarray, room: np.ndarray, goals: np.ndarray, occ_now: np.ndarray,
    occ_next: np.ndarray, orders: np.ndarray, state: np.ndarray, swap: bool,
    frames: np.ndarray,
) -> bool:  # fmt: skip
    """Agent i0's next cell with priority inheritance; False when it must stay.

    PIBT's recursion unrolled: the current level in locals (agent, cell, packed candidates,
    next candidate, swap partner), the levels above on ``frames``; a chain of pushes can be
    as long as the swarm. ``nbr`` is ``nbr5`` (column 4: the cell itself).
    """
    sp = 0
    i = i0
    here = q_from[i]
    pack = _order(i, here, grad, orders, state)
    t = 0
    partner = NO
    while True:  # a new level: agent i on ``here`` with its candidates ``pack``
        if swap:
            best = nbr[here, pack & 7]
            if room[best] < 2:  # elsewhere both swap checks stop at their first cell
                partner = _swap_agent(i, q_from, q_to, best, grad, nbr, deg, room, goals,
                                      occ_now)  # fmt: skip
                if partner != NO:  # step back: the candidates in reverse order
                    pack = _reversed(pack)
        m = pack >> 15
        while True:  # try the candidates from t on
            descended = moved = False
            while t < m:
                u = nbr[here, (pack >> (3 * t)) & 7]
                j = occ_now[u]
                if occ_next[u] != NO or (j != NO and q_to[j] == here):
                    t += 1  # taken, or j moves onto our cell (a swap conflict)
                    continue
                occ_next[u] = i
                q_to[i] = u
                if j != NO and u != here and q_to[j] == NO:  # j must leave u: it inherits
                    frames[sp, 0], frames[sp, 1], frames[sp, 2], frames[sp, 3] = i, t, pack, partner
                    sp += 1
                    i, here, t, partner = j, u, 0, NO
                    pack = _order(i, here, grad, orders, state)
                    descended = True
                    break
                moved = True
                break
            if descended:
                break
            while True:  # the level's result goes up until a level has to try again
                if moved:
                    if (partner != NO and t == 0 and q_to[partner] == NO
                            and occ_next[here] == NO):  # fmt: skip
                        occ_next[here] = partner  # pull the partner onto the cell we leave
                        q_to[partner] = here
                else:
                    occ_next[here] = i  # stay; whoever pushed us tries its next candidate
                    q_to[i] = here
                if sp == 0:
                    return moved
                sp -= 1
                i, t, pack, partner = frames[sp, 0], frames[sp, 1], frames[sp, 2], frames[sp, 3]
                here = q_from[i]
                if not moved:
                    t += 1
                    break
            m = pack >> 15


@nb.njit(cache=True, _nrt=False)
def pibt_step(
    q_from: np.ndarray, q_to: np.ndarray, order: np.ndarray,
    grad: np.ndarray, nbr5: np.ndarray, deg: np.ndarray, room: np.ndarray, goals: np.ndarray,
    occ_now: np.ndarray, occ_next: np.ndarray, orders: np.ndarray, state: np.ndarray,
    swap: bool, frames: np.ndarray,
) -> bool:  # fmt: skip
    """Fill ``q_to`` (NO where free, else a constraint) with the next configuration.

    False when the constraints collide (two agents on a cell, or two trading cells) or an
    agent cannot even stay; ``occ_now`` and ``occ_next`` (per cell, all NO) are left as found.
    """
    n = q_from.size
    ok = True
    for i in range(n):
        occ_now[q_from[i]] = i
    for i in range(n):
        v = q_to[i]
        if v == NO:
            continue
        j = occ_now[v]
        if occ_next[v] != NO or (j != NO and j != i and q_to[j] == q_from[i]):
            ok = False
            break
        occ_next[v] = i
    if ok:
        for k in range(n):
            i = order[k]
            if k + PREFETCH_AHEAD < n:  # the grad byte's line is rarely in cache: ask early
                a = order[k + PREFETCH_AHEAD]
                _prefetch(grad, a, q_from[a])
            if q_to[i] == NO and not _pibt(
                i, q_from, q_to, grad, nbr5, deg, room, goals, occ_now, occ_next,
                orders, state, swap, frames,
            ):  # fmt: skip
                ok = False
                break
    for i in range(n):
        occ_now[q_from[i]] = NO
        if q_to[i] != NO:
            occ_next[q_to[i]] = NO
    return ok


@nb.njit(cache=True, _nrt=False)
def heuristic(q: np.ndarray, dist: np.ndarray) -> int:
    """The sum of every agent's distance to its goal."""
    total = 0
    for i in range(q.size):
        total += dist[i, q[i]]
    return total


@nb.njit(cache=True, _nrt=False)
def edge_cost(q1: np.ndarray, q2: np.ndarray, goals: np.ndarray) -> int:
    """Agents not resting on their goal across the step q1 -> q2 (LaCAM*'s sum-of-costs edge)."""
    c = 0
    for i in range(q1.size):
        if q1[i] != goals[i] or q2[i] != goals[i]:
            c += 1
    return c


@nb.njit(cache=True, _nrt=False)
def on_goal(q: np.ndarray, goals: np.ndarray) -> int:
    c = 0
    for i in range(q.size):
        if q[i] == goals[i]:
            c += 1
    return c


@nb.njit(cache=True)
def next_priorities(prio: np.ndarray, q: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """PIBT's dynamic priorities: plus one off the goal, back to the fraction on it."""
    out = np.empty_like(prio)
    for i in range(q.size):
        out[i] = prio[i] + 1.0 if q[i] != goals[i] else prio[i] - np.floor(prio[i])
    return out


@nb.njit(cache=True)
def permute_rows(a: np.ndarray, perm: np.ndarray) -> None:
    """``a[i] = a[perm[i]]`` for every row, in place (cycle by cycle, one spare row)."""
    n = perm.size
    done = np.zeros(n, np.bool_)
    spare = np.empty(a.shape[1], a.dtype)
    for s in range(n):
        if done[s]:
            continue
        spare[:] = a[s]
        i = s
        while True:
            done[i] = True
            j = perm[i]
            if j == s:
                a[i] = spare
                break
            a[i] = a[j]
            i = j


@nb.njit(cache=True)
def target_swaps(
    q: np.ndarray, order: np.ndarray, dist: np.ndarray, grad: np.ndarray, nbr: np.ndarray,
    goals: np.ndarray, owner: np.ndarray, occ: np.ndarray,
) -> int:  # fmt: skip
    """TSWAP's target exchange for interchangeable robots, before a PIBT step; how many.

    A robot whose next cell nearest its goal holds a robot resting on its own goal takes that
    goal, and the other takes the first one's (which it stands nearer): the robot in the way
    goes on instead of being pushed back and forth. The swap exchanges the two distance rows,
    their ``grad`` rows, goals and goal owners in place, so the PIBT step needs no
    indirection.
    """
    n = q.size
    for i in range(n):
        occ[q[i]] = i
    swaps = 0
    for k in range(n):
        i = order[k]
        here = q[i]
        if here == goals[i]:
            continue
        best, bd = NO, dist[i, here]
        for a in range(4):
            u = nbr[here, a]
            if u >= 0 and dist[i, u] < bd:
                best, bd = u, dist[i, u]
        if best == NO:
            continue
        j = occ[best]
        if j == NO or q[j] != goals[j]:
            continue
        for v in range(dist.shape[1]):
            dist[i, v], dist[j, v] = dist[j, v], dist[i, v]
            grad[i, v], grad[j, v] = grad[j, v], grad[i, v]
        goals[i], goals[j] = goals[j], goals[i]
        owner[goals[i]] = i
        owner[goals[j]] = j
        swaps += 1
    for i in range(n):
        occ[q[i]] = NO
    return swaps


@nb.njit(cache=True)
def greedy_assignment(cost: np.ndarray) -> np.ndarray:
    """Each robot (row), farthest from its nearest goal first, takes its nearest free goal.

    O(N^2): 0.2 s at 10,000 robots where the minimum-sum assignment takes 13 s of one
    uninterruptible call; TSWAP's target swaps make up for much of the difference.
    """
    n = cost.shape[0]
    near = np.empty(n, np.int64)
    for i in range(n):
        near[i] = cost[i].min()
    order = np.argsort(-near)
    taken = np.zeros(cost.shape[1], np.bool_)
    goal_of = np.empty(n, np.int32)
    for k in range(n):
        i = order[k]
        best, bd = -1, 0
        for j in range(cost.shape[1]):
            if not taken[j] and (best < 0 or cost[i, j] < bd):
                best, bd = j, cost[i, j]
        taken[best] = True
        goal_of[i] = best
    return goal_of


@nb.njit(cache=True)
def goal_depth(nbr: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Per cell: steps to the nearest free cell that is nobody's goal (0 off the goals)."""
    v_count = nbr.shape[0]
    is_goal = np.zeros(v_count, np.bool_)
    for g in goals:
        is_goal[g] = True
    depth = np.full(v_count, -1, np.int64)
    queue = np.empty(v_count, np.int64)
    tail = 0
    for v in range(v_count):
        if not is_goal[v] and (nbr[v] >= 0).any():
            depth[v] = 0
            queue[tail] = v
            tail += 1
    head = 0
    while head < tail:
        v = queue[head]
        head += 1
        for k in range(4):
            u = nbr[v, k]
            if u >= 0 and depth[u] < 0:
                depth[u] = depth[v] + 1
                queue[tail] = u
                tail += 1
    return depth


@nb.njit(cache=True)
def xy_paths(flat: np.ndarray, width: int) -> np.ndarray:
    """A plan in flat cells per step, shape (steps + 1, agents), as (x, y) int64 per agent.

    One pass into the output: numpy's ``stack`` of ``%`` and ``//`` writes three temporaries
    of the plan's size first (0.45-0.67 s for 10,000 agents x 477 steps on the loaded machine,
    the largest part of LaCAM's finishing step).
    """
    steps, n = flat.shape
    out = np.empty((steps, n, 2), np.int64)
    for t in range(steps):
        for i in range(n):
            v = flat[t, i]
            out[t, i, 0] = v % width
            out[t, i, 1] = v // width
    return out
