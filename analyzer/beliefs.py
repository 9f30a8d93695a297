"""Shortest strategies by breadth-first search over beliefs, assuming nothing about the
actions (docs/theory.md, "Planning without nested graphs").

The quasi-static planner (strategy.py) relies on the graphs G_k being nested in the
tilt; the dynamic model's are not, and its lemmas fail (tests/test_dynamic_lemmas.py).
This search needs only that an action maps a belief X to the union of its faces'
projections F_k({f}).  It visits every belief reachable from the initial one, layer by
layer (so with the fewest wobbles first, and within a layer the widest narrowest window),
until none is new or the step budget runs out; ``exact`` is True when it finished.  The
minimal outcomes are the inclusion-minimal beliefs it reached.  Strategies that tie on both
(up to ``TIES`` per belief) are kept, and ``rank`` (the part's expected wobbles, set by
analyze.py) decides between them: among equally short strategies, the fastest.
"""
from __future__ import annotations

import numpy as np

from .cover import from_bits, to_bits
from .strategy import Strategy
from .wobbles import WobbleGraphs

#: The most strategies tied on length and narrowest window kept per belief (the first ones
#: found, in the search's order); ``rank`` chooses among those reaching a target.
TIES = 8


class BeliefPlanner:
    """Beliefs and shortest strategies for one part's dynamic actions (same interface as
    ``strategy.Planner``: bitsets of resting faces, action indices 1..m).

    levels:   the action indices strategies may use (default all).
    feasible: those the feeder can perform (default all): ``shortest`` looks among them
              first (``feasible_planner``), so a strategy it can perform beats a shorter
              one it cannot.
    rank:     None, or a function of a strategy's actions whose least value ``shortest``
              prefers among strategies tied on length and narrowest window (analyze.py:
              the expected wobbles); without it, the first one found.
    """

    def __init__(self, graphs: WobbleGraphs, budget: int = 200_000, levels=None, feasible=None):
        self.graphs = graphs
        self.single = graphs.single
        self.m = graphs.m
        self.width = graphs.window_hi - graphs.window_lo
        self.resting = to_bits(graphs.resting)
        self.budget = budget
        self.levels = tuple(range(1, self.m + 1)) if levels is None else tuple(sorted(set(levels)))
        self.feasible = frozenset(self.levels if feasible is None else feasible)
        # Actions of equal effect are one for the search: the widest window stands for them.
        rep: dict = {}
        for k in self.levels:
            key = self.single[k]
            if key not in rep or self.width[k] > self.width[rep[key]]:
                rep[key] = k
        self.actions = sorted(rep.values())
        self._explored: dict = {}
        self._feasible_planner = None
        self.rank = None

    @property
    def feasible_planner(self) -> "BeliefPlanner":
        """This planner restricted to the feasible levels (itself if they are all usable)."""
        if self.feasible >= set(self.levels):
            return self
        if self._feasible_planner is None:
            self._feasible_planner = BeliefPlanner(self.graphs, self.budget, levels=self.feasible & set(self.levels))
        self._feasible_planner.rank = self.rank
        return self._feasible_planner

    def encode(self, faces) -> int:
        """Bitset of face ids (bit f is face f; faces that are not resting are left out)."""
        return to_bits([int(f) for f in faces]) & self.resting

    def decode(self, bits: int) -> tuple:
        """Sorted face ids of a bitset."""
        return from_bits(bits)

    def wobble(self, belief: int, k: int) -> int:
        """Belief after (repeated) wobbles at action k, the table flat again."""
        row = self.single[k]
        out = 0
        for f in from_bits(belief):
            out |= row[f]
        return out

    def apply(self, initial: int, actions) -> int:
        belief = initial
        for k in actions:
            belief = self.wobble(belief, k)
        return belief

    def strategy(self, initial: int, actions, exact: bool) -> Strategy:
        actions = tuple(int(a) for a in actions)
        mw = float(min(self.width[list(actions)])) if actions else float(np.pi / 2)
        return Strategy(actions=actions, outcome=from_bits(self.apply(initial, actions)), min_window=mw, exact=exact,
                        feasible=all(a in self.feasible for a in actions))

    def explore(self, initial: int):
        """({belief: (wobbles, narrowest window, strategies)}, finished): every belief
        reachable from ``initial`` with its shortest, then widest, strategies (action
        tuples, at most ``TIES``, the first found first)."""
        if initial in self._explored:
            return self._explored[initial]
        best = {initial: (0, float(np.pi / 2), ((),))}
        layer = [initial]
        steps, finished = self.budget, True
        while layer and finished:
            found: dict = {}
            for b in sorted(layer):
                length, window, paths = best[b]
                for k in self.actions:
                    if steps <= 0:
                        finished = False
                        break
                    steps -= 1
                    nb = self.wobble(b, k)
                    if nb in best:
                        continue
                    w = min(window, float(self.width[k]))
                    if nb not in found or w > found[nb][1]:
                        found[nb] = (length + 1, w, tuple(p + (k,) for p in paths[:TIES]))
                    elif w == found[nb][1] and len(found[nb][2]) < TIES:
                        found[nb] = (length + 1, w, (found[nb][2] + tuple(p + (k,) for p in paths))[:TIES])
                if not finished:
                    break
            best.update(found)
            layer = list(found)
        self._explored[initial] = (best, finished)
        return best, finished

    def minimal_outcomes(self, initial: int) -> list[int]:
        """The inclusion-minimal beliefs reachable from ``initial``, sorted by face ids."""
        best, _ = self.explore(initial)
        minimal: list[int] = []
        for b in sorted(best, key=lambda x: (x.bit_count(), from_bits(x))):
            if b and not any(o & b == o for o in minimal):
                minimal.append(b)
        return sorted(minimal, key=from_bits)

    def shortest(self, initial: int, target: int, budget: int | None = None) -> Strategy | None:
        """A strategy with the fewest wobbles whose outcome lies inside ``target`` (then
        the widest narrowest window, then the least ``rank``), or None if the search reached
        none.  ``budget`` is accepted for the interface; one exploration per initial set
        serves every target."""
        feasible = self.feasible_planner
        if feasible is not self:
            found = feasible.shortest(initial, target)
            if found is not None:
                return found
        best, finished = self.explore(initial)
        fits = [(length, -w, paths) for b, (length, w, paths) in best.items() if b & ~target == 0]
        if not fits:
            return None
        least = min((length, w) for length, w, _ in fits)
        if self.rank is None:
            path = min(paths[0] for length, w, paths in fits if (length, w) == least)
        else:
            tied = sorted({p for length, w, paths in fits if (length, w) == least for p in paths})
            path = tied[0] if len(tied) == 1 else min(tied, key=lambda p: (round(self.rank(p), 9), p))
        return self.strategy(initial, path, exact=finished)
