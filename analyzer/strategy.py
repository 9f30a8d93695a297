"""Strategies: sequences of wobbles, their outcomes, and the shortest ones (paper, 9-11).

A belief is the set of faces the part may rest on, held as a Python int bitset (bit f is
face f).  Between two wobbles the table is flat, so after wobble k the belief is
``settle(F_{A_k}(B))``: the resting faces of the recurrent classes of G_k reached from B.

Facts the search relies on (proved in docs/theory.md, checked by tests/test_lemmas.py):

1. After a wobble at level a the belief is S(U), U a union of G_a classes and S() its
   resting faces.  A wobble at b < a then gives S(U) & R_b, where R_b is the set of
   resting faces lying in a recurrent class of G_b: going *down* only filters.
2. A valley a > b < c gives the same belief as a, c: shortest strategies rise strictly,
   then fall strictly.
3. From the full initial set (every resting face) a first wobble at j gives R_j whatever
   rose before it, so a strategy's outcome is the intersection of R_L over its levels,
   and the shortest strategy to a target is a minimum set cover: cover the unwanted faces
   with the sets "resting faces transient at L".  Its levels are executed high to low.

Levels are action indices 1..m; A_0 (flat) is implicit between wobbles and never listed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .classes import ClassHierarchy, project_bits
from .cover import SetCover, from_bits, to_bits
from .spectrum import Spectrum


@dataclass(frozen=True)
class Strategy:
    """A sequence of wobbles.

    actions:    action indices (1..m) in execution order; the table is flat in between.
    outcome:    face ids the part can rest on when the table is flat again.
    min_window: narrowest window among the actions, radians (pi/2 for no action).
    exact:      True if proven to have the fewest wobbles (and, among those, the widest
                narrowest window); False if the search budget ran out first.
    """

    actions: tuple
    outcome: tuple
    min_window: float
    exact: bool

    def __len__(self) -> int:
        return len(self.actions)


class Planner:
    """Beliefs, strategies and their search for one part's class hierarchy."""

    def __init__(self, hier: ClassHierarchy, spectrum: Spectrum, budget: int = 200_000):
        self.hier = hier
        self.spectrum = spectrum
        self.m = spectrum.m
        self.width = spectrum.width
        self.resting = to_bits(hier.recurrent[0])
        # R[k]: resting faces in a recurrent class of G_k.
        self.R = [to_bits(hier.recurrent[k] & hier.recurrent[0]) for k in range(self.m + 1)]
        self.budget = budget

    # -- ground truth -------------------------------------------------------------
    def wobble(self, belief: int, k: int) -> int:
        """Belief after a wobble at action k and settling flat (forward projection)."""
        return project_bits(self.hier, k, belief) & self.resting

    def apply(self, initial: int, actions) -> int:
        """Outcome of executing ``actions`` from ``initial`` (simulated, not inferred)."""
        belief = initial
        for k in actions:
            belief = self.wobble(belief, k)
        return belief

    def canonical(self, initial: int, j: int, i: int) -> int:
        """Outcome of the paper's canonical strategy A_0, A_1..A_j, A_{j-1}..A_i."""
        return self.apply(initial, list(range(1, j + 1)) + list(range(j - 1, i - 1, -1)))

    def strategy(self, initial: int, actions, exact: bool) -> Strategy:
        actions = tuple(int(a) for a in actions)
        mw = float(min(self.width[list(actions)])) if actions else float(np.pi / 2)
        return Strategy(actions=actions, outcome=from_bits(self.apply(initial, actions)), min_window=mw, exact=exact)

    # -- minimal outcomes ---------------------------------------------------------
    def minimal_outcomes(self, initial: int) -> list[int]:
        """The inclusion-minimal achievable outcomes, as bitsets sorted by face ids.

        By Lemmas 1-3 the smallest outcome with top level j is that of the canonical
        strategy up to j and all the way down; we take the minimal ones among those.
        """
        candidates = {initial}
        below = self.resting  # intersection of R_L for L < j
        belief = initial
        full = initial == self.resting
        for j in range(1, self.m + 1):
            belief = self.R[j] if full else self.wobble(belief, j)
            candidates.add(belief & below)
            below &= self.R[j]
        minimal = [c for c in candidates if c and not any(o != c and o & c == o for o in candidates)]
        return sorted(minimal, key=from_bits)

    # -- shortest strategies ------------------------------------------------------
    def shortest(self, initial: int, target: int) -> Strategy | None:
        """A strategy with the fewest wobbles whose outcome lies inside ``target``; among
        those, one whose narrowest window is widest.  None if no strategy reaches it."""
        if initial & ~target == 0:
            return self.strategy(initial, (), exact=True)
        if initial == self.resting:
            found = self._shortest_from_all(target)
        else:
            found = self._shortest_general(initial, target)
        if found is None:
            return None
        actions, exact = found
        result = self.strategy(initial, actions, exact)
        if to_bits(result.outcome) & ~target:
            raise AssertionError(f"internal error: strategy {actions} misses the target {from_bits(target)}")
        return result

    def _shortest_from_all(self, target: int):
        universe = self.resting & ~target
        sets = [(L, universe & ~self.R[L]) for L in range(1, self.m + 1)]
        cover = SetCover(universe, sets, self.width, self.budget)
        found = cover.solve()
        if found is None:
            return None
        levels, exact = found
        return sorted(levels, reverse=True), exact

    def _shortest_general(self, initial: int, target: int):
        """Rise breadth first, completing every rising prefix with a falling set cover
        (Fact 1); stop rising once no longer prefix can tie the best strategy found."""
        budget = [self.budget]
        exact = True
        best, best_len, best_w = None, None, -1.0

        def complete(path, level, belief, window):
            nonlocal best, best_len, best_w, exact
            room = None if best_len is None else best_len - len(path)
            universe = belief & ~target
            if (room is not None and room < 0) or (universe and (level <= 1 or room == 0)):
                return
            budget[0] -= 1
            sets = [(L, universe & ~self.R[L]) for L in range(1, level)] if universe else []
            cover = SetCover(universe, sets, self.width, max(budget[0], 0), max_size=room)
            found = cover.solve()
            budget[0] = cover.budget
            exact &= not cover.exhausted
            if found is None:
                return
            levels = sorted(found[0], reverse=True)
            w = min([window] + [float(self.width[L]) for L in levels])
            if best_len is None or len(path) + len(levels) < best_len or (
                    len(path) + len(levels) == best_len and w > best_w):
                best, best_len, best_w = path + tuple(levels), len(path) + len(levels), w

        # stair[c]: the belief after A_1..A_c, the smallest any rise ending at c can leave
        # (Lemma 1), so a rise to c can only meet the target directly if stair[c] does.
        stair, belief = [initial], initial
        for c in range(1, self.m + 1):
            belief = self.wobble(belief, c)
            stair.append(belief)
        frontier = [((), 0, initial, float(np.pi / 2))]
        seen: dict[tuple, float] = {}
        rise_len = 0
        while frontier and (best_len is None or rise_len < best_len):
            rise_len += 1
            last = best_len is not None and rise_len == best_len  # no room left to fall
            nxt = []
            for path, level, belief, window in frontier:
                for c in range(level + 1, self.m + 1):
                    if last and stair[c] & ~target:
                        continue
                    if budget[0] <= 0:
                        break
                    budget[0] -= 1
                    b = self.wobble(belief, c)
                    w = min(window, float(self.width[c]))
                    # The same belief at the same level, reached as fast with no narrower
                    # window, has the same completions: drop this one.
                    if seen.get((c, b), -1.0) >= w:
                        continue
                    seen[c, b] = w
                    nxt.append((path + (c,), c, b, w))
                    complete(path + (c,), c, b, w)
            frontier = nxt
            if budget[0] <= 0:
                exact = False
                break
        if best is None:
            if exact:
                return None
            fallback = self._canonical_fallback(initial, target)
            return None if fallback is None else (fallback, False)
        return best, exact

    def _canonical_fallback(self, initial: int, target: int):
        """The shortest canonical strategy to the target with no-op wobbles dropped."""
        below = self.resting
        belief = initial
        for j in range(1, self.m + 1):
            belief = self.wobble(belief, j)
            if belief & below & ~target == 0:
                up = list(range(1, j + 1))
                down = [L for L in range(j - 1, 0, -1)]
                return _drop_noops(self, initial, up + down, target)
            below &= self.R[j]
        return None


def _drop_noops(planner: Planner, initial: int, actions: list[int], target: int) -> tuple:
    """Remove wobbles that leave the belief unchanged, keeping the result only if the
    simulated outcome still meets the target."""
    kept, belief = [], initial
    for k in actions:
        nb = planner.wobble(belief, k)
        if nb != belief:
            kept.append(k)
        belief = nb
    if planner.apply(initial, kept) & ~target == 0:
        return tuple(kept)
    return tuple(actions)
