"""Naive semantics of the dynamic model's actions, for tests: per action, the one-wobble
graph on the resting faces (plain reachability, recurrence by its textbook definition),
and a breadth-first search over beliefs that assumes nothing."""
from __future__ import annotations

from reference import belief_distances, reach


class DynamicReference:
    def __init__(self, plan):
        w = plan.wobbles
        self.resting = frozenset(int(f) for f in plan.hierarchy.recurrent[0].nonzero()[0])
        self.m = w.m
        self.adj = []
        for k in range(w.m + 1):
            adj = {f: set() for f in self.resting}
            for f, o in w.edges[k]:
                adj[f] |= set(self.resting) if o < 0 else {o}
            self.adj.append(adj)
        self.rec = [self._recurrent(a) for a in self.adj]

    def _recurrent(self, adj):
        reached = {v: reach(adj, [v]) for v in adj}
        return frozenset(v for v in adj if all(v in reached[u] for u in reached[v]))

    def wobble(self, belief, k) -> frozenset:
        """Repeated wobbles at action k: the recurrent faces reachable from the belief."""
        return frozenset(f for f in reach(self.adj[k], belief) if f in self.rec[k])

    def apply(self, belief, actions) -> frozenset:
        belief = frozenset(belief)
        for k in actions:
            belief = self.wobble(belief, k)
        return belief

    def bfs(self, initial, max_states: int = 20000) -> dict:
        return belief_distances(initial, self.wobble, range(1, self.m + 1), max_states)
