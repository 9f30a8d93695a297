"""Transition graphs G_0..G_m and their recurrent classes (paper, sections 7-8).

G_k has an edge i -> j iff theta_ij <= theta_k (A_0: only the -inf transitions).  A
recurrent class is a bottom strongly connected component: once the part is in it, a
wobble at that tilt keeps it there and eventually visits all of it.  Faces in no
recurrent class are transient.

Why not one SCC pass per action: that is O(m * n), quadratic in the hull size.  Edges are
only ever added as k grows, so strongly connected components only merge: they form a
*merge tree* whose leaves are the faces, and every recurrent class of every G_k is a node
of that tree.  We build the tree once:

1. ``merge_levels`` finds, for every edge, the first level at which its two faces are
   strongly connected, by an offline divide and conquer over levels (each edge takes
   part in O(log m) SCC computations; all subproblems of one depth are solved by one
   scipy call on their disjoint union).
2. One sweep over the levels unites the faces of those edges in level order (the tree)
   while counting, per component, its edges that leave it.  A component is recurrent
   from its birth until its first leaving edge appears or it merges into a larger one,
   so every tree node is recurrent on one interval of levels, possibly empty.

The cost is O(e log m); the hierarchy keeps the tree (memory linear in faces and edges),
and ``classes`` and ``recurrent_at`` read a level from it when asked.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from weakref import WeakKeyDictionary

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from .angles import Transitions
from .cover import from_bits, to_bits
from .digraph import reached, strong_components, unique_inverse, unique_keys
from .frozen import ReadOnlyArrays
from .spectrum import Spectrum


def transition_graph(n: int, src: np.ndarray, dst: np.ndarray) -> csr_matrix:
    """The digraph on faces 0..n-1 with the given edges, as a sparse adjacency matrix."""
    return csr_matrix((np.ones(len(src), dtype=np.int8), (src, dst)), shape=(n, n))


def recurrent_classes(n: int, src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Strongly connected components of the digraph and which of them are bottom ones.

    Returns (labels, bottom): labels[f] is f's component, bottom[c] whether component c
    has no edge leaving it (a recurrent class).
    """
    n_comp, labels = connected_components(transition_graph(n, src, dst), directed=True, connection="strong")
    bottom = np.ones(n_comp, dtype=bool)
    leaving = labels[src] != labels[dst]
    bottom[labels[src[leaving]]] = False
    return labels, bottom


@dataclass(frozen=True, eq=False)
class ClassHierarchy(ReadOnlyArrays):
    """Recurrent classes of every action's graph, as the merge tree of their components
    (memory linear in faces + transitions; no levels x faces matrix).

    n:           number of faces.
    m:           number of the last action (actions are 0..m).
    resting:     (n,) bool, the faces the part can rest on with the table flat
                 (recurrent in G_0).
    perm:        (n,) the faces in the tree's leaf order: tree node t holds the faces
                 perm[node_lo[t]:node_hi[t]]; nodes 0..n-1 are the faces themselves.
    node_lo, node_hi: (nodes,) those slices.
    node_first:  (nodes,) each node's smallest face id (the classes' sort key).
    parent:      (nodes,) each node's parent, -1 for a root.
    span_node, span_lo, span_hi: (spans,) node span_node[i] is a recurrent class of G_k
                 for span_lo[i] <= k < span_hi[i]; every recurrent class of every G_k is
                 one such node (a node has at most one span).
    order:       the transitions sorted by level (stable).
    edge_cut:    (m+2,) G_k's edges are order[:edge_cut[k+1]].
    src, dst:    the transitions' faces (as in ``Transitions``).
    merge_level: per transition, the first action index k at which its two faces are
                 strongly connected in G_k (m+1 if never).

    ``classes`` (a read-only sequence, built per level when asked) and ``recurrent_at(k)``
    read the tree.
    """

    n: int
    m: int
    resting: np.ndarray
    perm: np.ndarray
    node_lo: np.ndarray
    node_hi: np.ndarray
    node_first: np.ndarray
    parent: np.ndarray
    span_node: np.ndarray
    span_lo: np.ndarray
    span_hi: np.ndarray
    order: np.ndarray
    edge_cut: np.ndarray
    src: np.ndarray
    dst: np.ndarray
    merge_level: np.ndarray

    @property
    def classes(self) -> "LevelClasses":
        """``classes[k]``: the recurrent classes of G_k, each a sorted tuple of face ids,
        sorted by their smallest face id."""
        return LevelClasses(self)

    def recurrent_at(self, k: int) -> np.ndarray:
        """(n,) bool: the faces in a recurrent class of G_k."""
        alive = (self.span_lo <= k) & (k < self.span_hi)
        nodes = self.span_node[alive]
        cover = np.zeros(self.n + 1, dtype=np.int64)
        np.add.at(cover, self.node_lo[nodes], 1)
        np.add.at(cover, self.node_hi[nodes], -1)
        out = np.empty(self.n, dtype=bool)
        out[self.perm] = cover[:-1].cumsum() > 0
        return out

    def class_entries(self) -> int:
        """How many face ids the classes of all levels hold together (sum over k of the
        faces recurrent in G_k): the size of ``classes`` written out."""
        size = self.node_hi[self.span_node] - self.node_lo[self.span_node]
        return int(np.dot(size, self.span_hi - self.span_lo))

    def node_faces(self, t: int) -> tuple:
        """The sorted face ids of tree node t."""
        return tuple(np.sort(self.perm[self.node_lo[t]:self.node_hi[t]]).tolist())

    def classes_at(self, k: int) -> list:
        """The tree nodes that are the recurrent classes of G_k, sorted by smallest face."""
        nodes = self.span_node[(self.span_lo <= k) & (k < self.span_hi)]
        return nodes[np.argsort(self.node_first[nodes], kind="stable")].tolist()

    def edges(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The edges (src, dst) of G_k."""
        sel = self.order[: self.edge_cut[k + 1]]
        return self.src[sel], self.dst[sel]

    def edge_levels(self) -> np.ndarray:
        """(transitions,) the action index at which each transition enters the graphs."""
        level = np.empty(len(self.src), dtype=np.int64)
        level[self.order] = np.repeat(np.arange(len(self.edge_cut) - 1), np.diff(self.edge_cut))
        return level


def merge_levels(n: int, src: np.ndarray, dst: np.ndarray, level: np.ndarray, m: int) -> np.ndarray:
    """For every edge src[e] -> dst[e] entering at action ``level[e]`` (0..m), the first
    action k at which its two faces lie in one strongly connected component of G_k, or
    m + 1 if they never do (possibly below ``level[e]``: other edges may join them first).

    Every edge carries an interval [lo, hi] known to hold its answer and its endpoints'
    representatives in the components of G_{lo-1}, which are contracted.  One round
    halves every interval: the edges of all intervals present at their interval's
    midpoint form disjoint graphs (vertices keyed by interval), and one SCC pass decides
    for every edge whether its faces are joined by the midpoint.  An edge whose faces are
    not joined by level r is on no cycle of G_r, so leaving it out of the intervals below
    r changes no component there; this keeps each round's graph at most e edges and each
    edge in O(log m) rounds.
    """
    src = np.asarray(src, dtype=np.int64)
    e = len(src)
    lo = np.zeros(e, dtype=np.int64)
    hi = np.full(e, m + 1, dtype=np.int64)
    rep_u = src.copy()
    rep_v = np.asarray(dst, dtype=np.int64).copy()
    level = np.asarray(level, dtype=np.int64)
    active = (lo < hi).nonzero()[0]
    while active.size:
        l = lo[active]
        mid = (l + hi[active]) // 2
        base = l * n
        ka = base + rep_u[active]
        kb = base + rep_v[active]
        present = level[active] <= mid
        # Vertices: every endpoint of an active edge (an endpoint of no present edge is a
        # component of its own).
        keys, inv = unique_inverse(np.concatenate([ka, kb]))
        iu, iv = inv[:len(ka)], inv[len(ka):]
        nv = len(keys)
        n_comp, label = strong_components(nv, iu[present], iv[present])
        # The components at the midpoint, named by their smallest representative.
        comp_rep = np.full(n_comp, n, dtype=np.int64)
        np.minimum.at(comp_rep, label, keys % n)
        new_u, new_v = comp_rep[label[iu]], comp_rep[label[iv]]
        joined = new_u == new_v
        hi[active[joined]] = mid[joined]
        apart = ~joined
        right = active[apart]
        lo[right] = mid[apart] + 1
        rep_u[right], rep_v[right] = new_u[apart], new_v[apart]
        active = active[lo[active] < hi[active]]
    return lo


def class_hierarchy(n: int, trans: Transitions, spectrum: Spectrum) -> ClassHierarchy:
    """Recurrent classes of G_0..G_m, from the merge tree of their components."""
    m = spectrum.m
    level = np.asarray(spectrum.level_of, dtype=np.int64)
    order = level.argsort(kind="stable")
    counts = level[order].searchsorted(np.arange(m + 1), side="right")
    edge_cut = np.concatenate([[0], counts])
    mu = merge_levels(n, trans.src, trans.dst, level, m)
    parent, spans = _sweep(n, m, trans.src, trans.dst, level, mu)
    perm, lo, hi, first = _layout(n, parent)
    span = np.array([(t, k0, k1) for t, (k0, k1) in sorted(spans.items())], dtype=np.int64).reshape(-1, 3)
    node, k0, k1 = span[:, 0].copy(), span[:, 1].copy(), span[:, 2].copy()
    cover = np.zeros(n + 1, dtype=np.int64)  # the faces recurrent at level 0
    at0 = node[k0 == 0]
    np.add.at(cover, lo[at0], 1)
    np.add.at(cover, hi[at0], -1)
    resting = np.empty(n, dtype=bool)
    resting[perm] = cover[:-1].cumsum() > 0
    return ClassHierarchy(
        n=n, m=m, resting=resting, perm=perm, node_lo=lo, node_hi=hi, node_first=first,
        parent=np.asarray(parent, dtype=np.int64), span_node=node, span_lo=k0, span_hi=k1,
        order=order, edge_cut=edge_cut, src=trans.src, dst=trans.dst, merge_level=mu,
    )


def _layout(n: int, parent: list):
    """Leaf order of the merge tree (children have smaller ids than their parents):
    (perm, lo, hi, first) with node t holding faces perm[lo[t]:hi[t]], smallest first[t]."""
    count = len(parent)
    size = [1] * n + [0] * (count - n)
    first = list(range(n)) + [n] * (count - n)
    for t in range(count):  # children before parents
        p = parent[t]
        if p >= 0:
            size[p] += size[t]
            if first[t] < first[p]:
                first[p] = first[t]
    lo = [0] * count
    cursor = [0] * count
    free = 0
    for t in range(count - 1, -1, -1):  # parents before children
        p = parent[t]
        if p < 0:
            lo[t], free = free, free + size[t]
        else:
            lo[t] = lo[p] + cursor[p]
            cursor[p] += size[t]
    lo_a = np.asarray(lo, dtype=np.int64)
    perm = np.empty(n, dtype=np.int64)
    perm[lo_a[:n]] = np.arange(n)
    return perm, lo_a, lo_a + np.asarray(size, dtype=np.int64), np.asarray(first, dtype=np.int64)


class LevelClasses(Sequence):
    """``classes[k]``: the recurrent classes of G_k (a tuple of sorted face-id tuples,
    sorted by smallest face id), built when asked.

    Written out, the classes of all levels hold sum_k |recurrent faces of G_k| ids, which
    is quadratic in the hull size (a large class that absorbs one face per level is a
    new class at every level); the planner itself only needs the tree."""

    def __init__(self, hier: ClassHierarchy):
        self._hier = hier
        self._faces: dict = {}

    def __len__(self) -> int:
        return self._hier.m + 1

    def __getitem__(self, k):
        if isinstance(k, slice):
            return tuple(self[i] for i in range(*k.indices(len(self))))
        if k < 0:
            k += len(self)
        if not 0 <= k < len(self):
            raise IndexError(k)
        return tuple(self._class(t) for t in self._hier.classes_at(k))

    def _class(self, t: int) -> tuple:
        if t not in self._faces:
            self._faces[t] = self._hier.node_faces(t)
        return self._faces[t]

    def __eq__(self, other):
        if isinstance(other, (LevelClasses, tuple, list)):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other))
        return NotImplemented

    __hash__ = None

    def __repr__(self) -> str:
        return f"LevelClasses({len(self)} levels)"


def _sweep(n, m, src, dst, level, mu) -> tuple[list, dict]:
    """The merge tree, built by uniting the faces of every edge at its merge level, and
    the levels at which each of its nodes is a recurrent class: (parent per node, -1 for
    roots; {node: (k0, k1)}, recurrent for k0 <= k < k1).

    Per component (a union-find root) we count its leaving edges: an edge u -> v counts
    for u's component from its level until the merge level of u and v.  A node is
    recurrent from its birth while that count is zero; once an edge leaves it, it stays
    non-recurrent until it merges (edges are never removed).  (The union-find's find,
    with path halving, is written out where it is used: a call per edge cost a fifth of
    the sweep of a 2,000-face hull.)"""
    parent = list(range(n))
    out = [0] * n            # leaving edges, per root
    node = list(range(n))    # tree node of each root; leaves are 0..n-1
    parent_of: list = [-1] * n
    rec_from: list = [None] * n  # open recurrence interval start, per node
    spans: dict = {}

    src_l, dst_l = src.tolist(), dst.tolist()
    lev_l, mu_l = level.tolist(), mu.tolist()
    # The levels where edges enter or merge (and 0), and at each the edges entering and
    # merging there, in index order: slices of the edges sorted by level and by merge level.
    by_level, level_sorted = _sorted_edges(level, m + 1)
    by_merge, merge_sorted = _sorted_edges(mu, m + 1)
    levels = unique_keys(np.concatenate([level_sorted, merge_sorted, [0]]))  # np.union1d's, by one sort
    cuts = [v.searchsorted(levels, side=side).tolist() for v in (level_sorted, merge_sorted)
            for side in ("left", "right")]

    for k, a0, a1, m0, m1 in zip(levels.tolist(), *cuts):
        merging, adding = by_merge[m0:m1], by_level[a0:a1]
        born = list(range(n)) if k == 0 else []  # roots of the nodes born at this level
        if merging:
            old = set()  # the roots merging here (a union keeps one of them as the root)
            for e in merging:
                a = src_l[e]
                while parent[a] != a:
                    parent[a] = parent[parent[a]]
                    a = parent[a]
                b = dst_l[e]
                while parent[b] != b:
                    parent[b] = parent[parent[b]]
                    b = parent[b]
                old.add(a)
                old.add(b)
                if a != b:
                    parent[b] = a
                    out[a] += out[b]
                if lev_l[e] < k:  # it left u's component until now; it is inside from here on
                    out[a] -= 1
            groups: dict = {}
            for r in old:
                x = r
                while parent[x] != x:
                    parent[x] = parent[parent[x]]
                    x = parent[x]
                groups.setdefault(x, []).append(r)
            for root, parts in groups.items():
                new = len(parent_of)
                for r in parts:
                    nd = node[r]
                    start = rec_from[nd]
                    if start is not None:  # a class until it merged
                        spans[nd] = (start, k)
                        rec_from[nd] = None
                    parent_of[nd] = new
                node[root] = new
                parent_of.append(-1)
                rec_from.append(None)
                born.append(root)
        for e in adding:
            if mu_l[e] > k:  # leaves u's component from now until u and v merge
                r = src_l[e]
                while parent[r] != r:
                    parent[r] = parent[parent[r]]
                    r = parent[r]
                out[r] += 1
                nd = node[r]
                start = rec_from[nd]
                if start is not None:
                    if k > start:
                        spans[nd] = (start, k)
                    rec_from[nd] = None
        for r in born:
            if parent[r] == r and out[r] == 0:  # (k = 0 names faces merged away at once)
                rec_from[node[r]] = k
    for nd, start in enumerate(rec_from):
        if start is not None:
            spans[nd] = (start, m + 1)
    return parent_of, spans


def _sorted_edges(values: np.ndarray, stop: int) -> tuple[list, np.ndarray]:
    """(indices, their values): the indices of the values below ``stop``, sorted stably
    by value (a list, for the sweep's loop)."""
    idx = np.argsort(values, kind="stable")
    vals = values[idx]
    keep = vals < stop
    return idx[keep].tolist(), vals[keep]


def forward_projection(hier: ClassHierarchy, k: int, start) -> np.ndarray:
    """F_{A_k}(start): the faces of the recurrent classes of G_k reachable from ``start``
    (paper, section 9).  Returns a sorted array of face ids."""
    bits = Projector(hier).project(k, to_bits([int(f) for f in start]))
    return np.asarray(from_bits(bits), dtype=np.int64)


#: Projections a ``Projector`` remembers (face entries over all levels) before the least
#: recently used levels are forgotten.
MEMO_ENTRIES = 1_000_000

#: A projection from more faces than this that are not remembered at its level is one
#: breadth-first search of G_k in scipy instead of a search per face in Python (a belief of
#: every resting face of a large hull: the first wobble of a strategy, its margins).
BULK_START = 64


#: Per hierarchy, ``Projector``'s edge tables (read-only lists; they go with the hierarchy).
_EDGE_TABLES: WeakKeyDictionary = WeakKeyDictionary()


class Projector:
    """Forward projections of one hierarchy, with memory: a search over beliefs asks for
    the same levels again and again, so F_{A_k}({f}) is remembered for every face a
    projection passes through, and a projection is then the OR of its faces' entries.

    Bitsets may be over a subset of the faces (the planner's beliefs hold resting faces
    only): bit i of an input set is face ``ids[i]``, and face f of a result is bit
    ``rank[f]``, or left out where rank[f] < 0 (default: bit f is face f).

    Mutable by design (its memory grows), so it lives beside the frozen hierarchy, owned
    by whoever searches (``strategy.Planner``), never inside it."""

    def __init__(self, hier: ClassHierarchy, ids=None, rank=None):
        self.hier = hier
        self._ids = None if ids is None else np.asarray(ids).tolist()
        self._rank = None if rank is None else np.asarray(rank).tolist()
        self._rank_array = None if rank is None else np.asarray(rank, dtype=np.int64)
        tables = _EDGE_TABLES.get(hier)
        if tables is None:  # a plan's planner and its margins project in the same hierarchy
            level = hier.edge_levels()
            # The edges out of face u are bounds[u]:bounds[u+1], sorted by the action index at
            # which they enter (Python lists: the search below reads them one at a time).
            idx = np.lexsort((level, hier.src))
            tables = _EDGE_TABLES[hier] = (hier.src[idx].searchsorted(np.arange(hier.n + 1)).tolist(),
                                           level[idx].tolist(), hier.dst[idx].tolist())
        self._bounds, self._level, self._target = tables
        self._memo: dict = {}

    def project(self, k: int, start: int) -> int:
        """F_{A_k} of a face bitset, as a bitset."""
        memo = self._memo.pop(k, None)
        if memo is None:
            memo = {}
            total = sum(len(v) for v in self._memo.values())
            while self._memo and total > MEMO_ENTRIES:
                total -= len(self._memo.pop(next(iter(self._memo))))
        self._memo[k] = memo
        faces = from_bits(start)
        if self._ids is not None:
            ids = self._ids
            faces = [ids[f] for f in faces]
        if len(faces) > BULK_START and sum(f not in memo for f in faces) > BULK_START:
            return self.project_bulk(k, faces)
        out = 0
        for f in faces:
            if f not in memo:
                self._project_from(k, f, memo)
            out |= memo[f]
        return out

    def project_bulk(self, k: int, faces) -> int:
        """F_{A_k} of some face ids (not bits), as a bitset: the faces of G_k's recurrent
        classes that one breadth-first search from all of them (from an extra vertex n with
        an edge to each) reaches.  Remembers nothing."""
        n = self.hier.n
        src, dst = self.hier.edges(k)
        found = (reached(n, src, dst, faces) & self.hier.recurrent_at(k)).nonzero()[0]
        if self._rank_array is None:
            return to_bits(found)
        bits = self._rank_array[found]
        return to_bits(bits[bits >= 0])

    def _project_from(self, k: int, root: int, memo: dict) -> None:
        """Tarjan's SCC search in G_k from ``root``, skipping faces already in ``memo``,
        that stores F_{A_k}({v}) for every face it finishes: a bottom component projects
        onto itself, any other onto the OR of what its leaving edges reach.  (A face on
        the stack that v reaches lies in v's component, so only edges to finished faces
        leave.)"""
        bounds, level, target = self._bounds, self._level, self._target
        index = {root: 0}
        low = {root: 0}
        reach = {root: 0}
        leaves = {root: False}
        stack = [root]
        on_stack = {root}
        work = [[root, bounds[root]]]
        while work:
            frame = work[-1]
            v, p = frame
            end = bounds[v + 1]
            descended = False
            while p < end and level[p] <= k:
                w = target[p]
                p += 1
                if w in memo:
                    reach[v] |= memo[w]
                    leaves[v] = True
                elif w not in index:
                    frame[1] = p
                    index[w] = low[w] = len(index)
                    reach[w], leaves[w] = 0, False
                    stack.append(w)
                    on_stack.add(w)
                    work.append([w, bounds[w]])
                    descended = True
                    break
                elif w in on_stack and index[w] < low[v]:
                    low[v] = index[w]
            if descended:
                continue
            work.pop()
            if low[v] == index[v]:
                members, acc, leaving = [], 0, False
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    members.append(w)
                    acc |= reach[w]
                    leaving = leaving or leaves[w]
                    if w == v:
                        break
                if not leaving:
                    acc = 0
                    rank = self._rank
                    for w in members:
                        if rank is None:
                            acc |= 1 << w
                        elif rank[w] >= 0:
                            acc |= 1 << rank[w]
                for w in members:
                    memo[w] = acc
            if work:
                u = work[-1][0]
                if v in memo:
                    reach[u] |= memo[v]
                    leaves[u] = True
                elif low[v] < low[u]:
                    low[u] = low[v]
