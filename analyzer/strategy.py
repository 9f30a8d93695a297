"""Strategies: sequences of wobbles, their outcomes, and the shortest ones (paper, 9-11).

A belief is the set of faces the part may rest on.  Between two wobbles the table is
flat, so after wobble k the belief is ``settle(F_{A_k}(B))``: the resting faces of the
recurrent classes of G_k reached from B.  Beliefs only ever hold resting faces, so the
planner numbers those alone: a belief is a Python int bitset whose bit i is the i-th
resting face (``Planner.encode`` / ``decode`` translate face ids), and its per-level sets
take |resting| bits, not one bit per hull face.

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

from .classes import ClassHierarchy, Projector
from .cover import SetCover, from_bits, to_bits
from .spectrum import Spectrum


@dataclass(frozen=True)
class Strategy:
    """A sequence of wobbles.

    actions:    action indices (1..m) in execution order; the table is flat in between.
    outcome:    face ids the part can rest on when the table is flat again.
    min_window: narrowest window among the actions, radians (pi/2 for no action).
    exact:      True if proven to have the fewest wobbles (and, among those, the widest
                narrowest window) of the strategies it was chosen from; False if the
                search budget ran out first.
    feasible:   True if the feeder can perform every step (``Planner``'s feasible
                levels); a feasible strategy is chosen from the feasible ones only.
    """

    actions: tuple
    outcome: tuple
    min_window: float
    exact: bool
    feasible: bool = True

    def __len__(self) -> int:
        return len(self.actions)


class Planner:
    """Beliefs, strategies and their search for one part's class hierarchy.

    Bitsets (beliefs, targets, ``resting``, ``R[k]``) are over the resting faces: bit i is
    face ``ids[i]``; ``encode`` and ``decode`` convert face ids.  ``R[k]`` (resting faces
    in a recurrent class of G_k) is a list whose unchanged levels share one int, so its
    memory grows with the levels where it changes, from the tree's spans.

    levels:   the action indices strategies may use (default all, 1..m); every fact of
              the module docstring holds for any subset of levels, the graphs of a subset
              being nested too.
    feasible: the action indices the feeder can perform (default all): ``shortest``
              looks for a strategy among those first (``feasible_planner``).
    """

    def __init__(self, hier: ClassHierarchy, spectrum: Spectrum, budget: int = 200_000, levels=None,
                 feasible=None, _shared=None):
        self.hier = hier
        self.spectrum = spectrum
        self.m = spectrum.m
        self.width = spectrum.width
        self.levels = tuple(range(1, self.m + 1)) if levels is None else tuple(sorted(set(levels)))
        self.feasible = frozenset(self.levels if feasible is None else feasible)
        if _shared is None:
            ids = hier.resting.nonzero()[0]
            rank = np.full(hier.n, -1, dtype=np.int64)
            rank[ids] = np.arange(len(ids))
            _shared = (Projector(hier, ids, rank), (1 << len(ids)) - 1, _resting_levels(hier, rank), ids,
                       ids.tolist(), rank.tolist())
        self._shared = _shared
        self.projector, self.resting, self.R, self.ids, self._id_list, self._rank_list = _shared
        # below[c]: resting faces recurrent at every usable level under c (what falling
        # from c can keep); unchanged levels share one int.
        self.below = [self.resting] * (self.m + 2)
        acc, usable = self.resting, set(self.levels)
        for k in range(1, self.m + 2):
            self.below[k] = acc
            if k in usable and acc & ~self.R[k]:
                acc &= self.R[k]
        self._belief_memo: dict = {}
        self._feasible_planner = None
        self.budget = budget  # search steps per call of shortest(), unless it is given one

    @property
    def feasible_planner(self) -> "Planner":
        """This planner restricted to the feasible levels (itself if they are all usable)."""
        if self.feasible >= set(self.levels):
            return self
        if self._feasible_planner is None:
            self._feasible_planner = Planner(self.hier, self.spectrum, self.budget,
                                             levels=self.feasible & set(self.levels), _shared=self._shared)
        return self._feasible_planner

    def encode(self, faces) -> int:
        """Bitset of face ids (faces that are not resting are left out: no belief holds them)."""
        rank = self._rank_list  # a few faces: Python ints, not a numpy round trip
        bits = 0
        for f in faces:
            r = rank[f]
            if r >= 0:
                bits |= 1 << r
        return bits

    def decode(self, bits: int) -> tuple:
        """Sorted face ids of a bitset."""
        ids = self._id_list
        return tuple(ids[i] for i in from_bits(bits))

    def _below(self, top: int) -> list[int]:
        """The usable levels under ``top``."""
        return [L for L in self.levels if L < top]

    # -- ground truth -------------------------------------------------------------
    def wobble(self, belief: int, k: int) -> int:
        """Belief after a wobble at action k and settling flat (forward projection)."""
        return self.projector.project(k, belief) & self.resting

    def apply(self, initial: int, actions) -> int:
        """Outcome of executing ``actions`` from ``initial`` (simulated, not inferred)."""
        belief = initial
        for k in actions:
            belief = self.wobble(belief, k)
        return belief

    def canonical(self, initial: int, j: int, i: int) -> int:
        """Outcome of the paper's canonical strategy A_0, A_1..A_j, A_{j-1}..A_i (over the
        usable levels)."""
        up = [k for k in self.levels if k <= j]
        return self.apply(initial, up + [k for k in reversed(up[:-1]) if k >= i])

    def strategy(self, initial: int, actions, exact: bool) -> Strategy:
        actions = tuple(int(a) for a in actions)
        mw = float(min(self.width[list(actions)])) if actions else float(np.pi / 2)
        return Strategy(actions=actions, outcome=self.decode(self.apply(initial, actions)), min_window=mw, exact=exact,
                        feasible=all(a in self.feasible for a in actions))

    # -- minimal outcomes ---------------------------------------------------------
    def minimal_outcomes(self, initial: int) -> list[int]:
        """The inclusion-minimal achievable outcomes, as bitsets sorted by their faces.

        By Lemmas 1-3 the smallest outcome with top level j is that of the canonical
        strategy up to j and all the way down; we take the minimal ones among those.
        """
        full = initial == self.resting
        stair = self.R if full else self._beliefs(initial, staircase=True)
        candidates = {initial} | {stair[j] & self.below[j] for j in self.levels}
        minimal = [c for c in candidates if c and not any(o != c and o & c == o for o in candidates)]
        return sorted(minimal, key=from_bits)

    # -- shortest strategies ------------------------------------------------------
    def shortest(self, initial: int, target: int, budget: int | None = None) -> Strategy | None:
        """A strategy with the fewest wobbles whose outcome lies inside ``target``; among
        those, one whose narrowest window is widest.  None if no strategy reaches it.
        ``budget``: search steps for this call (default: the planner's)."""
        budget = self.budget if budget is None else budget
        if initial & ~target == 0:
            return self.strategy(initial, (), exact=True)
        feasible = self.feasible_planner
        if feasible is not self:
            # The feeder's own levels first: a strategy it can perform beats a shorter one
            # it cannot (None from the search means none exists: the searches are complete).
            found = feasible.shortest(initial, target, budget)
            if found is not None:
                return found
        if initial == self.resting:
            found = self._shortest_from_all(target, budget)
        else:
            found = self._shortest_general(initial, target, budget)
        if found is None:
            return None
        actions, exact = found
        result = self.strategy(initial, actions, exact)
        if self.encode(result.outcome) & ~target:
            raise AssertionError(f"internal error: strategy {actions} misses the target {self.decode(target)}")
        return result

    def _shortest_from_all(self, target: int, budget: int):
        universe = self.resting & ~target
        sets = [(L, universe & ~self.R[L]) for L in self.levels]
        cover = SetCover(universe, sets, self.width, budget)
        found = cover.solve()
        if found is None:
            return None
        levels, exact = found
        return sorted(levels, reverse=True), exact

    def _shortest_general(self, initial: int, target: int, budget: int):
        """Rise breadth first, completing every rising prefix with a falling set cover
        (Fact 1); stop rising once no longer prefix can tie the best strategy found."""
        budget = [budget]
        exact = True
        best, best_len, best_w = None, None, -1.0
        seed = (self._single_rise_greedy(initial, target) or self._double_rise_greedy(initial, target)
                or self._canonical_fallback(initial, target))
        if seed is not None:
            best, best_len = seed, len(seed)
            best_w = float(min(self.width[list(seed)]))

        def complete(path, level, belief, window):
            nonlocal best, best_len, best_w, exact
            room = None if best_len is None else best_len - len(path)
            universe = belief & ~target
            if (room is not None and room < 0) or (universe and (universe & self.below[level] or room == 0)):
                return  # too long, or some unwanted face survives every lower wobble
            budget[0] -= 1
            sets = [(L, universe & ~self.R[L]) for L in self._below(level)] if universe else []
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

        stair = self._beliefs(initial, staircase=True)
        # A rise can only help if it can still end at a top from which the staircase (the
        # smallest belief there) falls into the target.
        tops = [c for c in self.levels if not stair[c] & ~target & self.below[c]]
        highest_top = tops[-1] if tops else 0
        frontier = [((), 0, initial, float(np.pi / 2))]
        seen: dict[tuple, float] = {}
        rise_len = 0
        while frontier and (best_len is None or rise_len < best_len):
            rise_len += 1
            last = best_len is not None and rise_len == best_len  # no room left to fall
            nxt = []
            for path, level, belief, window in frontier:
                for c in (c for c in self.levels if level < c <= highest_top):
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
            return None  # not even the canonical strategies reach the target
        return best, exact

    def _beliefs(self, initial: int, staircase: bool) -> list[int]:
        """Per level c: the belief after one wobble at c, or (staircase) after every usable
        level up to c, the smallest any rise ending at c can leave (Lemma 1).  Entries
        of levels that are not usable are not to be read.  Remembered per initial set."""
        key = (initial, staircase)
        if key not in self._belief_memo:
            out, belief, usable = [initial], initial, set(self.levels)
            for c in range(1, self.m + 1):
                if c in usable:
                    belief = self.wobble(belief if staircase else initial, c)
                out.append(belief)
            self._belief_memo[key] = out
        return self._belief_memo[key]

    def _greedy_falls(self, left: int, top: int) -> tuple:
        """Falling levels below ``top`` that filter the faces ``left`` out, chosen greedily
        (the caller has checked that every lower level together does)."""
        falls = []
        while left:
            L = max(self._below(top), key=lambda L: ((left & ~self.R[L]).bit_count(), self.width[L], L))
            falls.append(L)
            left &= self.R[L]
        return tuple(sorted(falls, reverse=True))

    def _pick(self, candidates):
        """The shortest candidate strategy, widest narrowest window on ties (or None)."""
        key = lambda c: (len(c), -float(min(self.width[list(c)])), c)
        return min(candidates, key=key, default=None)

    def _single_rise_greedy(self, initial: int, target: int):
        """A first answer: one wobble up, then a greedy falling cover (None if no single
        rise can reach the target)."""
        once = self._beliefs(initial, staircase=False)
        return self._pick(
            (c,) + self._greedy_falls(once[c] & ~target, c)
            for c in self.levels
            if not once[c] & ~target & self.below[c]  # falling can remove what is left
        )

    def _double_rise_greedy(self, initial: int, target: int, tops: int = 16):
        """A first answer when one rise is not enough: two rises a < c, then greedy falls,
        for the lowest few tops c that the staircase shows can work at all."""
        stair = self._beliefs(initial, staircase=True)
        once = self._beliefs(initial, staircase=False)
        possible = [c for c in self.levels[1:] if not stair[c] & ~target & self.below[c]][:tops]
        cands = []
        for c in possible:
            for a in self._below(c):
                left = self.wobble(once[a], c) & ~target
                if not left & self.below[c]:
                    cands.append((a, c) + self._greedy_falls(left, c))
        return self._pick(cands)

    def _canonical_fallback(self, initial: int, target: int):
        """The lowest-topped canonical strategy reaching the target, with every wobble
        the outcome does not need removed (None if no canonical strategy reaches it,
        and then, by Lemmas 1-3, no strategy does)."""
        belief = initial
        for i, j in enumerate(self.levels):
            belief = self.wobble(belief, j)
            if belief & self.below[j] & ~target == 0:
                up = list(self.levels[:i + 1])
                return self._without_spare_wobbles(initial, up + up[-2::-1], target)
        return None

    def _without_spare_wobbles(self, initial: int, actions: list, target: int) -> tuple:
        """``actions`` (whose outcome lies in ``target``) with wobbles removed, last first,
        while the simulated outcome stays inside the target: the canonical strategy
        spends a wobble on every level, and most of them are not needed."""
        kept, belief = [], initial
        for k in actions:  # first the wobbles that change nothing (a linear pass)
            after = self.wobble(belief, k)
            if after != belief:
                kept.append(k)
            belief = after
        for i in range(len(kept) - 1, -1, -1):
            trial = kept[:i] + kept[i + 1:]
            if self.apply(initial, trial) & ~target == 0:
                kept = trial
        return tuple(kept)


def _resting_levels(hier: ClassHierarchy, rank: np.ndarray) -> list:
    """R[k] for k = 0..m as bitsets over the resting faces (bit rank[f] is face f), built
    from the tree's recurrence spans: a span adds its node's resting faces at its start
    and removes them at its end (the nodes recurrent at one level are disjoint).
    Unchanged levels share one int."""
    # The resting faces' positions in the tree's leaf order: a span's resting members are
    # one run of them, gathered for all spans at once (only resting faces are touched).
    position = hier.resting[hier.perm].nonzero()[0]  # (numpy's methods, not their wrappers)
    lo, hi = hier.node_lo[hier.span_node], hier.node_hi[hier.span_node]
    first, stop = position.searchsorted(lo), position.searchsorted(hi)
    sizes = stop - first
    span_of = np.arange(len(sizes)).repeat(sizes)
    offset = np.arange(int(sizes.sum())) - (sizes.cumsum() - sizes).repeat(sizes)
    r = rank[hier.perm[position[first[span_of] + offset]]]

    def by_level(levels):
        order = levels.argsort(kind="stable")
        ordered = levels[order]
        lv, rr = ordered.tolist(), r[order].tolist()
        cuts = [0] + ((ordered[1:] != ordered[:-1]).nonzero()[0] + 1).tolist() + [len(lv)]
        return {lv[a]: to_bits(rr[a:b]) for a, b in zip(cuts[:-1], cuts[1:]) if b > a}

    on, off = by_level(hier.span_lo[span_of]), by_level(hier.span_hi[span_of])
    out, current = [], 0
    for k in range(hier.m + 1):
        if k in off:
            current &= ~off[k]
        if k in on:
            current |= on[k]
        out.append(current)
    return out
