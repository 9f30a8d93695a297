"""A deliberately naive, independent re-implementation of the paper's semantics, used as
the ground truth in tests: plain reachability and the textbook definition of recurrence
(v is recurrent iff every face reachable from v can reach v back), and a breadth-first
search over beliefs that assumes nothing about the shape of strategies."""
from __future__ import annotations

import math


def reach(adj, start) -> set:
    """The vertices reachable from ``start`` in the digraph ``adj`` (vertex -> successors)."""
    seen, stack = set(start), list(start)
    while stack:
        for w in adj[stack.pop()]:
            if w not in seen:
                seen.add(w)
                stack.append(w)
    return seen


def belief_distances(initial, wobble, actions, max_states: int) -> dict:
    """Breadth-first over beliefs: every belief ``wobble(belief, k)`` reaches from
    ``initial`` over the ``actions``, with the fewest wobbles that reach it."""
    initial = frozenset(initial)
    dist, frontier = {initial: 0}, [initial]
    while frontier and len(dist) < max_states:
        nxt = []
        for b in frontier:
            for k in actions:
                nb = wobble(b, k)
                if nb not in dist:
                    dist[nb] = dist[b] + 1
                    nxt.append(nb)
        frontier = nxt
    return dist


class Reference:
    def __init__(self, n: int, src, dst, angle, levels):
        self.n = n
        self.levels = [-math.inf] + [float(x) for x in levels]
        self.adj = []
        for theta in self.levels:
            adj = [[] for _ in range(n)]
            for a, b, x in zip(src, dst, angle):
                if x <= theta:
                    adj[int(a)].append(int(b))
            self.adj.append(adj)
        self.rec = [self._recurrent(adj) for adj in self.adj]
        self.resting = frozenset(f for f in range(n) if self.rec[0][f])
        # F_k({f}) for every level and face; F_k(X) is the union over f in X.
        self.single = [
            [frozenset(g for g in reach(adj, [f]) if rec[g]) for f in range(n)]
            for adj, rec in zip(self.adj, self.rec)
        ]

    def _recurrent(self, adj):
        reached = [reach(adj, [v]) for v in range(self.n)]
        return [all(v in reached[u] for u in reached[v]) for v in range(self.n)]

    def project(self, k: int, belief) -> frozenset:
        """F_{A_k}: recurrent faces of G_k reachable from the belief (no settling)."""
        return frozenset().union(*(self.single[k][f] for f in belief))

    def wobble(self, belief, k: int) -> frozenset:
        """Wobble at A_k, then the table is flat again and the part settles."""
        return self.project(0, self.project(k, belief))

    def apply(self, belief, actions) -> frozenset:
        belief = frozenset(belief)
        for k in actions:
            belief = self.wobble(belief, k)
        return belief

    def bfs(self, initial, max_states: int = 20000, actions=None) -> dict:
        """Every reachable belief with the fewest wobbles that reach it, wobbling at the
        given action indices only (default all)."""
        actions = range(1, len(self.levels)) if actions is None else sorted(actions)
        return belief_distances(initial, self.wobble, actions, max_states)


def reference_of(plan) -> Reference:
    t = plan.transitions
    return Reference(plan.faces.n, t.src.tolist(), t.dst.tolist(), t.angle.tolist(), plan.spectrum.levels.tolist())
