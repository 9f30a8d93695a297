"""Minimum set cover over face bitsets, the combinatorial core of the shortest-strategy
search (see strategy.py for why shortest strategies are covers).

A face set is a Python int used as a bitset: bit f is face f.
"""
from __future__ import annotations

import numpy as np


def to_bits(faces) -> int:
    """Bitset of an iterable of face ids, or of a boolean mask."""
    arr = np.asarray(faces)
    if arr.dtype == bool:
        return int.from_bytes(np.packbits(arr, bitorder="little").tobytes(), "little")
    bits = 0
    for f in arr.tolist():
        bits |= 1 << int(f)
    return bits


def from_bits(bits: int) -> tuple[int, ...]:
    """Sorted face ids of a bitset."""
    out = []
    while bits:
        low = bits & -bits
        out.append(low.bit_length() - 1)
        bits ^= low
    return tuple(out)



class SetCover:
    """Minimum set cover by iterative deepening, with failure memo and a node budget.

    sets: (level, bits) pairs; ties in size are broken towards the widest narrowest
    window, then towards higher levels (deterministic).
    """

    def __init__(self, universe: int, sets, width, budget: int, max_size: int | None = None):
        self.universe = universe
        self.width = width
        self.budget = budget
        self.exhausted = False
        self.max_size = max_size
        self.all_sets = [(L, s) for L, s in sets if s]

    def solve(self):
        """(levels, exact) of a minimum cover, or None if no cover (within max_size) exists."""
        if self.universe == 0:
            return [], True
        union = 0
        for _, s in self.all_sets:
            union |= s
        if union & self.universe != self.universe:
            return None
        greedy = self._greedy(self.all_sets)
        limit = len(greedy) if self.max_size is None else min(len(greedy), self.max_size)
        size, best = None, None
        for d in range(1, limit + 1):
            best = greedy if d == len(greedy) else self._decide(self.all_sets, d)
            if best is not None:
                size = d
                break
            if self.exhausted:
                return (greedy, False) if len(greedy) <= limit else None
        if size is None:
            return None
        # Widest narrowest window among covers of that size: bisect on the threshold.
        widths = sorted({float(self.width[L]) for L, _ in self.all_sets}, reverse=True)
        lo, hi = 0, len(widths) - 1  # with every set allowed a cover of that size exists
        while lo < hi:
            mid = (lo + hi) // 2
            allowed = [(L, s) for L, s in self.all_sets if self.width[L] >= widths[mid]]
            found = self._decide(allowed, size)
            if self.exhausted:
                break
            if found is not None:
                best, hi = found, mid
            else:
                lo = mid + 1
        return best, not self.exhausted

    def _greedy(self, sets):
        uncovered, chosen = self.universe, []
        while uncovered:
            L, s = max(sets, key=lambda p: ((p[1] & uncovered).bit_count(), self.width[p[0]], p[0]))
            chosen.append(L)
            uncovered &= ~s
        return chosen

    def _decide(self, sets, d):
        """A cover with at most d sets, or None."""
        uniq: dict[int, tuple] = {}
        for L, s in sets:
            key = (self.width[L], L)
            if s not in uniq or key > uniq[s]:
                uniq[s] = key
        pool = [(key[1], s) for s, key in uniq.items()]
        pool.sort(key=lambda p: (-self.width[p[0]], -p[0]))
        cands: dict[int, list] = {}
        for L, s in pool:
            for e in from_bits(s & self.universe):
                cands.setdefault(e, []).append((L, s))
        order = sorted(cands, key=lambda e: (len(cands[e]), e))
        failed: dict[int, int] = {}

        def dfs(uncovered: int, d: int):
            if uncovered == 0:
                return []
            if d == 0:
                return None
            if failed.get(uncovered, -1) >= d:
                return None
            self.budget -= 1
            if self.budget < 0:
                self.exhausted = True
                return None
            best = max((s & uncovered).bit_count() for _, s in pool)
            if uncovered.bit_count() > d * best:
                failed[uncovered] = max(failed.get(uncovered, -1), d)
                return None
            e = next(e for e in order if uncovered >> e & 1)
            options = sorted(cands[e], key=lambda p: -(p[1] & uncovered).bit_count())
            for L, s in options:
                rest = dfs(uncovered & ~s, d - 1)
                if rest is not None:
                    return [L] + rest
                if self.exhausted:
                    return None
            failed[uncovered] = max(failed.get(uncovered, -1), d)
            return None

        return dfs(self.universe, d)
