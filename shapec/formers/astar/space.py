"""LaCAM*'s explored configurations in flat arrays, and its node visits compiled (numba).

``Space`` holds every high-level node (a configuration: each agent's cell) in preallocated
arrays: the cells ``q``, packed ``64 // bits`` to a 64-bit word (``bits_for``: 12 bits on
64 x 64, so 1,600 bytes for 1,000 agents where uint16 cells took 2,000), reserved at the node
limit at once (only the pages written are backed by memory, and nothing is copied as the
search grows); the parent, the parent it was made from (``born``, which Dijkstra never
rewrites) and its depth along those, the cost g and the heuristic h, a 64-bit hash, the known
edges (linked lists for LaCAM*'s Dijkstra), and each node's queue of low-level constraint
nodes (a pool of small records: parent, agent, cell, depth; a constraint set is the chain to
the root), these grown by doubling. A hash table (open addressing over the node ids,
collisions checked on the whole configuration) finds a configuration already seen.
``visit`` runs up to ``budget`` node visits of ``lacam.plan``'s search in one compiled call,
PIBT with swap (``kernels.pibt_step``) generating each successor, and returns why it
stopped; the caller looks at the clock, reports progress and runs the LNS between calls.
Nothing is allocated per visit.

A node's priority order is derived from its parent's in one pass instead of sorting priorities:
PIBT's priority of an agent grows by one off its goal and drops to its start fraction on it
(below one), so the child's order is the parent's order of the agents off their goals followed
by the agents on their goals in start order: the order of sorting the priorities, without
the float rounding of ``frac + k - k`` that flipped agents of equal start fractions. So an
order is a function of the order of the node it was made from and its own cells, and is not
stored per node: the latest ``RING`` nodes' orders are kept in a ring, the nodes at every
``CHECK_EVERY``-th depth keep theirs, and any other node's is rebuilt from its nearest such
ancestor along ``born`` (``_load_order``; one pass in 6-11 visits on the 1,000-agent
rows). The visited node's cells and order are unpacked once into work arrays, kept while
the same node is tried again and taken over from a new child, the usual next visit.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from shapec.formers.astar.kernels import NO, edge_cost, pibt_step, rand64

#: Why ``visit`` returned.
BUDGET, FOUND, EMPTY, GROW, LIMIT = 0, 1, 2, 3, 4
#: The counters of ``Space.st``.
NODES, VISITS, OPEN, LOWS, EDGES, BEST, GOAL, TOP, BOUND, FIRST, CHECKS, LOADED, REBUILT = range(13)
#: LaCAM*'s restarts (after LaCAM3): on a revisit, push the initial node instead.
RESTART_PROB = 0.1
#: After the first goal, visit a random open node instead of the top one (pushed on top again).
RANDOM_VISIT_PROB = 0.01
#: Relaxations per Dijkstra (``_rewrite``; each costs one pass over the agents): beyond it the
#: costs are left unpropagated, which only delays an improvement.
MAX_RELAX = 4096
INF = 2**62
#: The priority orders of the latest nodes are kept in a ring of this many rows (slot: the
#: node's id modulo it), ...
RING = 1024
#: ... and those of the nodes at a depth (of the chain they were made along) that is a
#: multiple of this; any other node's order is rebuilt from the nearest such ancestor, at
#: most this many passes less one (``_load_order``).
CHECK_EVERY = 32


def dtype_for(n: int, cells: int) -> type:
    """The priority orders' dtype: uint16 while every agent index fits, else int32."""
    return np.uint16 if n <= 65536 else np.int32


def bits_for(cells: int) -> int:
    """Bits a cell index takes in a stored configuration (12 on 64 x 64, 16 on 256 x 256)."""
    return max(1, (cells - 1).bit_length())


def node_bytes(n: int, cells: int) -> float:
    """Bytes a stored node's configuration and priority order take (``MAX_NODE_BYTES``): its
    packed cells (``64 // bits`` to a 64-bit word) and a checkpoint's share of an order."""
    per = 64 // bits_for(cells)
    return 8 * -(-n // per) + np.dtype(dtype_for(n, cells)).itemsize * n / CHECK_EVERY


class Space:
    """The explored configurations (high-level nodes) of one search; see the module doc."""

    def __init__(
        self, n: int, cells: int, max_nodes: int, seed: int, dtype: type | None = None
    ) -> None:
        self.n, self.max_nodes = n, max_nodes
        if dtype is None:
            dtype = dtype_for(n, cells)
        self.dtype = dtype  # of the priority orders
        bits = bits_for(cells)
        per = 64 // bits
        self.pk = np.array([bits, per, -(-n // per)], dtype=np.int64)
        cap = min(max_nodes, 1024)
        # The configurations are reserved at the node limit at once: only the pages written
        # are backed by memory, and doubling never copies them (9% of a visit's time).
        self.q = np.empty((max_nodes, int(self.pk[2])), np.uint64)
        self.parent = np.empty(cap, np.int32)
        self.born = np.empty(cap, np.int32)  # the parent it was made from (never rewritten)
        self.level = np.empty(cap, np.int32)  # its depth along ``born``
        self.ck = np.empty(cap, np.int32)  # its row of ``checks``, or NO
        self.g = np.empty(cap, np.int64)
        self.h = np.empty(cap, np.int64)
        self.hv = np.empty(cap, np.uint64)
        self.lo_head = np.empty(cap, np.int32)
        self.lo_tail = np.empty(cap, np.int32)
        self.e_head = np.empty(cap, np.int32)
        self.checks = np.empty((max(1, cap // CHECK_EVERY), n), self.dtype)
        self.ring = np.empty((RING, n), self.dtype)
        self.ring_tag = np.full(RING, NO, np.int64)
        self.lows = np.empty((8 * cap, 5), np.int32)  # parent, agent, cell, depth, next
        self.e_to = np.empty(4 * cap, np.int32)
        self.e_next = np.empty(4 * cap, np.int32)
        self.e_cost = np.empty(4 * cap, np.int32)
        self.open = np.empty(4 * cap, np.int32)
        self.table = np.full(4 * cap, NO, np.int32)
        self.queue = np.empty(MAX_RELAX, np.int32)
        self.q_to = np.empty(n, np.int32)
        self.q_from = np.empty(n, np.int32)  # the visited node's cells and order, unpacked
        self.ord_h = np.empty(n, np.int32)
        self.q_tmp = np.empty(n, np.int32)
        self.p_to = np.empty(int(self.pk[2]), np.uint64)  # q_to packed
        self.path = np.empty(CHECK_EVERY, np.int32)
        self.cands = np.empty(5, np.int32)
        self.st = np.zeros(13, np.int64)
        self.st[BEST] = self.st[GOAL] = self.st[LOADED] = NO
        self.st[BOUND] = INF
        self.rand = np.array([(seed * 0x9E3779B97F4A7C15 + 7) % 2**64 or 1], dtype=np.uint64)

    @property
    def nodes(self) -> int:
        return int(self.st[NODES])

    def grow(self) -> None:
        """Double every array that is (nearly) full: ``visit`` returned GROW."""
        nodes = self.nodes
        if nodes + 1 > self.parent.shape[0]:
            cap = min(self.max_nodes, 2 * self.parent.shape[0])
            for name in ("parent", "born", "level", "ck", "g", "h", "hv", "lo_head", "lo_tail",
                         "e_head"):  # fmt: skip
                old = getattr(self, name)
                new = np.empty((cap, *old.shape[1:]), old.dtype)
                new[:nodes] = old[:nodes]
                setattr(self, name, new)
        for name, used in (("lows", LOWS), ("e_to", EDGES), ("e_next", EDGES), ("e_cost", EDGES),
                           ("open", OPEN), ("checks", CHECKS)):  # fmt: skip
            old = getattr(self, name)
            if self.st[used] + 8 > old.shape[0]:
                new = np.empty((2 * old.shape[0], *old.shape[1:]), old.dtype)
                new[: old.shape[0]] = old
                setattr(self, name, new)
        if 2 * (nodes + 1) > self.table.size:
            self.table = np.full(4 * self.table.size, NO, np.int32)
            _rehash(self.table, self.hv, nodes)

    def add_root(self, q: np.ndarray, order: np.ndarray, goals: np.ndarray,
                 dist: np.ndarray, gen_arrays: tuple) -> None:  # fmt: skip
        """The initial configuration, with its priority order (the start fractions')."""
        self.q_to[:] = q
        self.ord_h[:] = order
        _pack(self.q_to, self.p_to, self.pk)
        _add(self.q_to, NO, order, self.q, self.p_to, self.q_from, self.ord_h, self.born,
             self.level, self.ck, self.checks, self.ring, self.ring_tag, self.parent, self.g,
             self.h, self.hv, self.lo_head, self.lo_tail, self.e_head, self.lows, self.e_to,
             self.e_next, self.e_cost, self.open, self.table, self.st, goals, dist,
             gen_arrays[0], gen_arrays[1], np.uint64(config_hash(self.p_to)))  # fmt: skip

    def visit(self, budget: int, root_order: np.ndarray, goals: np.ndarray, dist: np.ndarray,
              gen_arrays: tuple) -> int:  # fmt: skip
        """Up to ``budget`` node visits (``_visit``); why it stopped (BUDGET, FOUND, ...)."""
        return int(_visit(
            budget, self.max_nodes, self.q, self.pk, self.p_to, self.q_from, self.ord_h,
            self.q_tmp, self.path, self.born, self.level, self.ck, self.checks, self.ring,
            self.ring_tag, self.parent, self.g, self.h, self.hv,
            self.lo_head, self.lo_tail, self.e_head, self.lows, self.e_to, self.e_next,
            self.e_cost, self.open, self.table, self.queue, self.q_to, self.cands, self.st,
            self.rand, root_order, goals, dist, *gen_arrays,
        ))  # fmt: skip

    def config(self, k: int) -> np.ndarray:
        """Node k's cells, int32."""
        out = np.empty(self.n, np.int32)
        _unpack(self.q[k], out, self.pk)
        return out

    def order_of(self, k: int, root_order: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Node k's agents in priority order, int32 (``_load_order``)."""
        out = np.empty(self.n, np.int32)
        _load_order(k, out, self.q, self.pk, self.q_tmp, self.path, self.born, self.ck,
                    self.checks, self.ring, self.ring_tag, root_order, goals)  # fmt: skip
        return out

    def chain(self, k: int) -> np.ndarray:
        """The configurations from the root to node k, shape (steps + 1, agents), int32."""
        ids = []
        while k >= 0:
            ids.append(k)
            k = int(self.parent[k])
        out = np.empty((len(ids), self.n), np.int32)
        _unpack_rows(self.q, np.array(ids[::-1], dtype=np.int64), out, self.pk)
        return out


@nb.njit(cache=True, inline="always", _nrt=False)
def _uniform(state: np.ndarray) -> float:
    return float(rand64(state) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@nb.njit(cache=True, inline="always", _nrt=False)
def _below(state: np.ndarray, m: int) -> int:
    return np.int64((rand64(state) >> np.uint64(1)) % np.uint64(m))


@nb.njit(cache=True, inline="always", _nrt=False)
def _slot(x: np.uint64, size: int) -> int:
    """The hash table slot of hash x (``size`` a power of two), as a signed integer (numba
    turns uint64 mixed with int64 into float64)."""
    return np.int64(x >> np.uint64(1)) & np.int64(size - 1)


@nb.njit(cache=True, _nrt=False)
def config_hash(q: np.ndarray) -> np.uint64:
    """A 64-bit hash of a configuration (FNV-1a over the cells in four interleaved lanes, so
    the multiplications overlap, mixed into one with a splitmix64 finish)."""
    p = np.uint64(0x100000001B3)
    a = np.uint64(0xCBF29CE484222325)
    b = np.uint64(0x84222325CBF29CE4)
    c = np.uint64(0x9E3779B97F4A7C15)
    d = np.uint64(0x2545F4914F6CDD1D)
    n = q.size
    top = n - n % 4
    for i in range(0, top, 4):
        a = (a ^ np.uint64(q[i])) * p
        b = (b ^ np.uint64(q[i + 1])) * p
        c = (c ^ np.uint64(q[i + 2])) * p
        d = (d ^ np.uint64(q[i + 3])) * p
    for i in range(top, n):
        a = (a ^ np.uint64(q[i])) * p
    x = (a ^ (b * np.uint64(0xBF58476D1CE4E5B9)) ^ (c * np.uint64(0x94D049BB133111EB))
         ^ (d * np.uint64(0xD6E8FEB86659FD93)))  # fmt: skip
    x ^= x >> np.uint64(30)
    x *= np.uint64(0xBF58476D1CE4E5B9)
    x ^= x >> np.uint64(27)
    x *= np.uint64(0x94D049BB133111EB)
    x ^= x >> np.uint64(31)
    return x


@nb.njit(cache=True, inline="always", _nrt=False)
def _pack(q_to: np.ndarray, out: np.ndarray, pk: np.ndarray) -> None:
    """Cells ``q_to`` into 64-bit words, ``pk[1]`` cells of ``pk[0]`` bits each a word."""
    n = q_to.size
    bits, per = np.uint64(pk[0]), pk[1]
    i = 0
    for w in range(out.size):
        x = np.uint64(0)
        top = min(i + per, n)
        sh = np.uint64(0)
        for j in range(i, top):
            x |= np.uint64(q_to[j]) << sh
            sh += bits
        out[w] = x
        i = top


@nb.njit(cache=True, inline="always", _nrt=False)
def _unpack(row: np.ndarray, out: np.ndarray, pk: np.ndarray) -> None:
    """The cells of a packed configuration (``_pack``) into ``out``."""
    n = out.size
    bits, per = np.uint64(pk[0]), pk[1]
    mask = (np.uint64(1) << bits) - np.uint64(1)
    i = 0
    for w in range(row.size):
        x = row[w]
        top = min(i + per, n)
        for j in range(i, top):
            out[j] = np.int32(x & mask)
            x >>= bits
        i = top


@nb.njit(cache=True, _nrt=False)
def _unpack_rows(q: np.ndarray, ids: np.ndarray, out: np.ndarray, pk: np.ndarray) -> None:
    for t in range(ids.size):
        _unpack(q[ids[t]], out[t], pk)


@nb.njit(cache=True, inline="always", _nrt=False)
def _child_order(parent: np.ndarray, q_to: np.ndarray, goals: np.ndarray,
                 root_order: np.ndarray, out: np.ndarray) -> None:  # fmt: skip
    """A child's priority order from its parent's (``out`` may be ``parent``: the first pass
    writes no place it has not read): the agents off their goals in the parent's order (their
    priorities all up by one), then those on their goals in the start order (back to their
    start fractions). Without branches (whether an agent is on its goal is a coin toss to
    the predictor): each agent is written at the next place, which only a kept one takes."""
    n = q_to.size
    m = 0
    for t in range(n):
        a = parent[t]
        out[m] = a
        m += q_to[a] != goals[a]
    for t in range(n):
        if m == n:
            break
        a = root_order[t]
        out[m] = a
        m += q_to[a] == goals[a]


@nb.njit(cache=True, _nrt=False)
def _load_order(
    h: int, ord_h: np.ndarray, q: np.ndarray, pk: np.ndarray, q_tmp: np.ndarray,
    path: np.ndarray, born: np.ndarray, ck: np.ndarray, checks: np.ndarray, ring: np.ndarray,
    ring_tag: np.ndarray, root_order: np.ndarray, goals: np.ndarray,
) -> int:  # fmt: skip
    """Node h's priority order into ``ord_h``: from the ring, a checkpoint, or rebuilt from
    the nearest ancestor (along ``born``) with one, one ``_child_order`` pass a generation
    (then kept in the ring); how many passes."""
    n = ord_h.size
    r = h & (ring_tag.size - 1)
    m = 0
    j = h
    while ring_tag[j & (ring_tag.size - 1)] != j and ck[j] == NO:
        path[m] = j
        m += 1
        j = born[j]
    slot = j & (ring_tag.size - 1)
    src = ring[slot] if ring_tag[slot] == j else checks[ck[j]]
    for t in range(n):
        ord_h[t] = src[t]
    for p in range(m - 1, -1, -1):
        _unpack(q[path[p]], q_tmp, pk)
        _child_order(ord_h, q_tmp, goals, root_order, ord_h)
    if m > 0:
        for t in range(n):
            ring[r, t] = ord_h[t]
        ring_tag[r] = h
    return m


@nb.njit(cache=True, _nrt=False)
def _rehash(table: np.ndarray, hv: np.ndarray, nodes: int) -> None:
    for k in range(nodes):
        s = _slot(hv[k], table.size)
        while table[s] != NO:
            s = (s + 1) & (table.size - 1)
        table[s] = k


@nb.njit(cache=True, inline="always", _nrt=False)
def _find(p_to: np.ndarray, x: np.uint64, table: np.ndarray, hv: np.ndarray,
          q: np.ndarray) -> int:  # fmt: skip
    """The node holding the packed configuration ``p_to`` (hash ``x``), or NO."""
    s = _slot(x, table.size)
    while table[s] != NO:
        k = table[s]
        if hv[k] == x:
            same = True
            for i in range(p_to.size):
                if q[k, i] != p_to[i]:
                    same = False
                    break
            if same:
                return k
        s = (s + 1) & (table.size - 1)
    return NO


@nb.njit(cache=True, inline="always", _nrt=False)
def _link(a: int, b: int, cost: int, e_head: np.ndarray, e_to: np.ndarray,
          e_next: np.ndarray, e_cost: np.ndarray, st: np.ndarray) -> bool:  # fmt: skip
    """Add the edge a -> b of cost ``cost`` (NO: not computed yet) unless known; whether new."""
    e = e_head[a]
    while e != NO:
        if e_to[e] == b:
            return False
        e = e_next[e]
    e = st[EDGES]
    st[EDGES] += 1
    e_to[e] = b
    e_next[e] = e_head[a]
    e_cost[e] = cost
    e_head[a] = e
    return True


@nb.njit(cache=True, inline="always", _nrt=False)
def _push_low(k: int, par: int, who: int, where: int, depth: int, lows: np.ndarray,
              lo_head: np.ndarray, lo_tail: np.ndarray, st: np.ndarray) -> None:  # fmt: skip
    """Append a low-level node (constraint: agent ``who`` to ``where``) to node k's queue."""
    t = st[LOWS]
    st[LOWS] += 1
    lows[t, 0], lows[t, 1], lows[t, 2], lows[t, 3], lows[t, 4] = par, who, where, depth, NO
    if lo_tail[k] == NO:
        lo_head[k] = t
    else:
        lows[lo_tail[k], 4] = t
    lo_tail[k] = t


@nb.njit(cache=True, _nrt=False)
def _add(
    q_to: np.ndarray, h: int, root_order: np.ndarray, q: np.ndarray, p_to: np.ndarray,
    q_from: np.ndarray, ord_h: np.ndarray, born: np.ndarray, level: np.ndarray,
    ck: np.ndarray, checks: np.ndarray, ring: np.ndarray, ring_tag: np.ndarray,
    parent: np.ndarray, g: np.ndarray, hh: np.ndarray, hv: np.ndarray, lo_head: np.ndarray,
    lo_tail: np.ndarray, e_head: np.ndarray, lows: np.ndarray, e_to: np.ndarray,
    e_next: np.ndarray, e_cost: np.ndarray, open_: np.ndarray, table: np.ndarray,
    st: np.ndarray, goals: np.ndarray, dist: np.ndarray, grad: np.ndarray, nbr: np.ndarray,
    x: np.uint64,
) -> int:  # fmt: skip
    """Store ``q_to`` (packed: ``p_to``, hash ``x``) as a new node, child of h, whose cells
    and order are ``q_from`` and ``ord_h`` (h NO: the root, whose order is ``ord_h``).

    h, the sum of the distances, is the parent's plus one for each agent that moved away
    from its goal, minus one for each that moved nearer: on a 4-grid a step changes a
    distance by exactly one (the grid is bipartite), and which neighbours are nearer is the
    ``grad`` byte the PIBT step has just read (still in cache) where the distance rows are
    a cache miss an agent (54 -> 44 us a visit on the 1,000-agent uniform row).
    """
    n = q_to.size
    k = st[NODES]
    st[NODES] += 1
    for w in range(p_to.size):
        q[k, w] = p_to[w]
    at = 0
    cost = 0
    step = 0  # LaCAM*'s edge cost from h (``kernels.edge_cost``), in the same pass
    if h == NO:
        for i in range(n):
            v = q_to[i]
            cost += dist[i, v]
            at += v == goals[i]
    else:
        cost = hh[h]
        for i in range(n):
            v = q_to[i]
            u = q_from[i]
            on = v == goals[i]
            at += on
            step += (not on) or u != v
            # without branches: the slot of v among u's neighbours (0 when v == u, unread)
            slot = (nbr[u, 1] == v) * 1 + (nbr[u, 2] == v) * 2 + (nbr[u, 3] == v) * 3
            nearer = np.int64((grad[i, u] >> slot) & 1)
            cost += (u != v) * (1 - 2 * nearer)
    hv[k] = x
    s = _slot(x, table.size)
    while table[s] != NO:
        s = (s + 1) & (table.size - 1)
    table[s] = k
    hh[k] = cost
    parent[k] = h
    born[k] = h
    e_head[k] = NO
    lo_head[k] = NO
    lo_tail[k] = NO
    r = k & (ring_tag.size - 1)
    if h == NO:
        g[k] = 0
        level[k] = 0
        for t in range(n):
            ring[r, t] = ord_h[t]
    else:
        g[k] = g[h] + step
        level[k] = level[h] + 1
        _child_order(ord_h, q_to, goals, root_order, ring[r])
        c = g[k] - g[h]
        _link(h, k, c, e_head, e_to, e_next, e_cost, st)
        _link(k, h, c, e_head, e_to, e_next, e_cost, st)
    ring_tag[r] = k
    ck[k] = NO
    if level[k] % CHECK_EVERY == 0:
        ck[k] = st[CHECKS]
        st[CHECKS] += 1
        for t in range(n):
            checks[ck[k], t] = ring[r, t]
    _push_low(k, NO, NO, NO, 0, lows, lo_head, lo_tail, st)
    if at == n:
        st[GOAL] = k
    if at > st[TOP]:
        st[TOP] = at
    open_[st[OPEN]] = k
    st[OPEN] += 1
    return k


@nb.njit(cache=True, _nrt=False)
def _rewrite(
    frm: int, to: int, q_frm: np.ndarray, q_to: np.ndarray, parent: np.ndarray, g: np.ndarray,
    hh: np.ndarray, e_head: np.ndarray, e_to: np.ndarray, e_next: np.ndarray,
    e_cost: np.ndarray, open_: np.ndarray, queue: np.ndarray, st: np.ndarray,
    goals: np.ndarray,
) -> None:  # fmt: skip
    """Add the edge frm -> to (their cells ``q_frm``, ``q_to``) and propagate cheaper costs
    (Dijkstra over the known edges), at most ``MAX_RELAX`` relaxations (a ring of that size).
    Each edge keeps its cost (computed once, a pass over the agents), so a relaxation reads
    no configuration."""
    _link(frm, to, edge_cost(q_frm, q_to, goals), e_head, e_to, e_next, e_cost, st)
    best = st[BEST]
    cap = queue.size
    head, count, relax = 0, 1, 0
    queue[0] = frm
    while count > 0 and relax < MAX_RELAX:
        a = queue[head]
        head = (head + 1) % cap
        count -= 1
        e = e_head[a]
        while e != NO:
            b = e_to[e]
            gb = g[a] + e_cost[e]
            e = e_next[e]
            relax += 1
            if gb < g[b]:
                g[b] = gb
                parent[b] = a
                if count < cap:
                    queue[(head + count) % cap] = b
                    count += 1
                if best != NO and gb + hh[b] < g[best] and st[OPEN] + 1 < open_.size:
                    open_[st[OPEN]] = b
                    st[OPEN] += 1


@nb.njit(cache=True, _nrt=False)
def _visit(
    budget: int, max_nodes: int, q: np.ndarray, pk: np.ndarray, p_to: np.ndarray,
    q_from: np.ndarray, ord_h: np.ndarray, q_tmp: np.ndarray, path: np.ndarray,
    born: np.ndarray, level: np.ndarray, ck: np.ndarray, checks: np.ndarray, ring: np.ndarray,
    ring_tag: np.ndarray, parent: np.ndarray, g: np.ndarray, hh: np.ndarray, hv: np.ndarray,
    lo_head: np.ndarray, lo_tail: np.ndarray,
    e_head: np.ndarray, lows: np.ndarray, e_to: np.ndarray, e_next: np.ndarray,
    e_cost: np.ndarray, open_: np.ndarray, table: np.ndarray, queue: np.ndarray,
    q_to: np.ndarray, cands: np.ndarray, st: np.ndarray, rand: np.ndarray, root_order: np.ndarray,
    goals: np.ndarray, dist: np.ndarray, grad: np.ndarray, nbr: np.ndarray, deg: np.ndarray,
    room: np.ndarray, occ_now: np.ndarray, occ_next: np.ndarray, orders: np.ndarray,
    pstate: np.ndarray, swap: bool, frames: np.ndarray,
) -> int:  # fmt: skip
    """LaCAM*'s node visits (``lacam.plan``'s loop), until ``budget`` is spent or a reason to
    return: FOUND (the goal node on top for the first time: ``st[BEST]`` is set), EMPTY,
    LIMIT (``max_nodes``), GROW (an array is full: ``Space.grow``, then call again)."""
    n = q_to.size
    for _ in range(budget):
        nodes, top = st[NODES], st[OPEN]
        if top == 0:
            return EMPTY
        if nodes >= max_nodes:
            return LIMIT
        if (nodes + 1 > parent.shape[0] or st[LOWS] + 8 > lows.shape[0] or st[EDGES] + 4 > e_to.size
                or top + 4 > open_.size or 2 * (nodes + 1) > table.size
                or st[CHECKS] + 1 > checks.shape[0]):  # fmt: skip
            return GROW
        if st[FIRST] != 0 and _uniform(rand) < RANDOM_VISIT_PROB:
            # The random node goes on top as a second entry (LaCAM3 pushes a node again), so
            # that popping it below pops it, not the top node, which stays open.
            open_[top] = open_[_below(rand, top)]
            top += 1
            st[OPEN] = top
        h = open_[top - 1]
        bound, best = st[BOUND], st[BEST]
        if best != NO and g[best] < bound:
            bound = g[best]
        if g[h] + hh[h] >= bound:
            st[OPEN] = top - 1  # no better plan through the top node (LaCAM3 pops it too)
            continue
        if best == NO and h == st[GOAL]:
            st[BEST] = h
            st[FIRST] = 1
            return FOUND
        lo = lo_head[h]
        if lo == NO:
            st[OPEN] = top - 1
            continue
        st[VISITS] += 1
        if st[LOADED] != h:  # else a retry of the same node: its cells and order are here
            _unpack(q[h], q_from, pk)
            st[REBUILT] += _load_order(h, ord_h, q, pk, q_tmp, path, born, ck, checks, ring,
                                       ring_tag, root_order, goals)  # fmt: skip
            st[LOADED] = h
        lo_head[h] = lows[lo, 4]
        if lo_head[h] == NO:
            lo_tail[h] = NO
        depth = lows[lo, 3]
        if depth < n:  # the next agent's constraints: stay or each neighbour, shuffled
            i = ord_h[depth]
            here = q_from[i]
            m = 1
            cands[0] = here
            for k in range(4):
                u = nbr[here, k]
                if u >= 0:
                    cands[m] = u
                    m += 1
            for a in range(m - 1, 0, -1):
                b = _below(rand, a + 1)
                cands[a], cands[b] = cands[b], cands[a]
            for a in range(m):
                _push_low(h, lo, i, cands[a], depth + 1, lows, lo_head, lo_tail, st)
        q_to[:] = NO
        t = lo
        while lows[t, 3] > 0:
            q_to[lows[t, 1]] = lows[t, 2]
            t = lows[t, 0]
        if not pibt_step(q_from, q_to, ord_h, grad, nbr, deg, room, goals, occ_now, occ_next,
                         orders, pstate, swap, frames):  # fmt: skip
            continue
        _pack(q_to, p_to, pk)
        x = config_hash(p_to)
        known = _find(p_to, x, table, hv, q)
        if known != NO:
            _unpack(q[known], q_tmp, pk)
            _rewrite(h, known, q_from, q_tmp, parent, g, hh, e_head, e_to, e_next, e_cost,
                     open_, queue, st, goals)  # fmt: skip
            open_[st[OPEN]] = known if _uniform(rand) >= RESTART_PROB else 0
            st[OPEN] += 1
        else:
            k = _add(q_to, h, root_order, q, p_to, q_from, ord_h, born, level, ck, checks, ring,
                     ring_tag, parent, g, hh, hv, lo_head, lo_tail, e_head, lows, e_to, e_next,
                     e_cost, open_, table, st, goals, dist, grad, nbr, x)  # fmt: skip
            # the next visit is most often the new node's: its cells and order are at hand
            r = k & (ring_tag.size - 1)
            for t in range(n):
                q_from[t] = q_to[t]
                ord_h[t] = ring[r, t]
            st[LOADED] = k
    return BUDGET
