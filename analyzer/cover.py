"""Minimum set cover over face bitsets, the combinatorial core of the shortest-strategy
search (see strategy.py for why shortest strategies are covers).

A face set is a Python int used as a bitset: bit f is face f.
"""
from __future__ import annotations

import bisect

import numpy as np


def to_bits(faces) -> int:
    """Bitset of an iterable of face ids, or of a boolean mask."""
    if not isinstance(faces, (np.ndarray, list, tuple)):
        faces = list(faces)
    if isinstance(faces, np.ndarray) and faces.dtype == bool:
        return int.from_bytes(np.packbits(faces, bitorder="little").tobytes(), "little")
    is_mask = bool(len(faces)) and isinstance(faces[0], (bool, np.bool_))
    if len(faces) <= 64 and not isinstance(faces, np.ndarray) and not is_mask:
        bits = 0
        for f in faces:
            bits |= 1 << int(f)
        return bits
    arr = np.asarray(faces)
    if arr.dtype == bool:
        return to_bits(arr)
    arr = arr.astype(np.int64).ravel()
    if not arr.size:
        return 0
    mask = np.zeros(int(arr.max()) + 1, dtype=bool)
    mask[arr] = True
    return int.from_bytes(np.packbits(mask, bitorder="little").tobytes(), "little")


def from_bits(bits: int) -> tuple[int, ...]:
    """Sorted face ids of a bitset."""
    if bits < 1 << 64 or bits.bit_count() <= 32:
        # Few faces: peeling the lowest bit is cheaper than a round trip through numpy.
        out = []
        while bits:
            low = bits & -bits
            out.append(low.bit_length() - 1)
            bits ^= low
        return tuple(out)
    raw = np.frombuffer(bits.to_bytes((bits.bit_length() + 7) // 8, "little"), dtype=np.uint8)
    return tuple(np.flatnonzero(np.unpackbits(raw, bitorder="little")).tolist())


class SetCover:
    """Minimum set cover by iterative deepening, with failure memo and a node budget.

    sets: (level, bits) pairs; width[level] is the level's window.  Among covers of the
    minimum size the one whose narrowest window is widest is returned; remaining ties
    go to the sets preferred by (width, level), widest and highest first.

    Sets are restricted to the universe and only the most preferred of equal sets is
    kept.  The pool is sorted by preference, so "every set at least this wide" is a
    prefix of it, and the widest-narrowest-window search bisects over prefix lengths.
    ``budget`` counts search nodes; when it runs out the best cover found so far is
    returned with ``exact`` False.
    """

    def __init__(self, universe: int, sets, width, budget: int, max_size: int | None = None):
        self.universe = universe
        self.width = width
        self.budget = budget
        self.exhausted = False
        self.max_size = max_size
        best: dict[int, tuple] = {}
        widths = np.asarray(width, dtype=float).tolist()
        for L, s in sets:
            s &= universe
            if s:
                key = (widths[L], int(L))
                if s not in best or key > best[s]:
                    best[s] = key
        pool = sorted(((key, s) for s, key in best.items()), reverse=True)
        self.keys = [key for key, _ in pool]
        self.sets = [s for _, s in pool]
        self._members: dict[int, list] | None = None

    def solve(self):
        """(levels, exact) of a minimum cover, or None if no cover (within max_size) exists."""
        if self.universe == 0:
            return [], True
        union = 0
        for s in self.sets:
            union |= s
        if union != self.universe:
            return None
        # A cover from a prefix of the pool needs, for every element, the most preferred
        # set holding it.
        needed = max(self._containing(e)[0] for e in from_bits(self.universe)) + 1
        greedy = self._greedy(len(self.sets))
        limit = len(greedy) if self.max_size is None else min(len(greedy), self.max_size)
        size, best = None, None
        for d in range(1, limit + 1):
            best = greedy if d == len(greedy) else self._decide(len(self.sets), d)
            if best is not None:
                size = d
                break
            if self.exhausted:
                return (self._levels(greedy), False) if len(greedy) <= limit else None
        if size is None:
            return None
        # Widest narrowest window: the shortest prefix (every set at least as wide as its
        # last one) that still has a cover of that size.  Prefix lengths are compared by
        # the width at their end, so only lengths ending a run of equal widths count.
        runs = [c for c in range(1, len(self.sets) + 1)
                if c == len(self.sets) or self.keys[c][0] != self.keys[c - 1][0]]
        ends = runs[bisect.bisect_left(runs, needed): bisect.bisect_left(runs, max(best) + 1) + 1]
        lo, hi = 0, len(ends) - 1
        while lo < hi and not self.exhausted:
            mid = (lo + hi) // 2
            found = self._decide(ends[mid], size)
            if self.exhausted:
                break
            if found is not None:
                best, hi = found, mid
            else:
                lo = mid + 1
        return self._levels(best), not self.exhausted

    def _levels(self, chosen) -> list[int]:
        return [self.keys[i][1] for i in chosen]

    def _containing(self, e: int) -> list[int]:
        """Pool indices (preference order) of the sets holding element e."""
        if self._members is None:
            nbytes = (self.universe.bit_length() + 7) // 8
            raw = b"".join(s.to_bytes(nbytes, "little") for s in self.sets)
            rows = np.unpackbits(np.frombuffer(raw, dtype=np.uint8).reshape(len(self.sets), nbytes),
                                 axis=1, bitorder="little")
            element, member = np.nonzero(rows.T)  # by element, then set: preference order
            ends = np.searchsorted(element, np.arange(rows.shape[1] + 1)).tolist()
            member = member.tolist()
            self._members = {f: member[ends[f]:ends[f + 1]] for f in from_bits(self.universe)}
        return self._members[e]

    def _greedy(self, cut: int) -> list[int]:
        uncovered, chosen = self.universe, []
        while uncovered:
            i = max(range(cut), key=lambda i: ((self.sets[i] & uncovered).bit_count(), self.keys[i]))
            chosen.append(i)
            uncovered &= ~self.sets[i]
        return chosen

    def _decide(self, cut: int, d: int):
        """Pool indices of a cover with at most d sets among the first ``cut``, or None."""
        sets = self.sets
        largest = max(s.bit_count() for s in sets[:cut])
        if self.universe and (d == 0 or self.universe.bit_count() > d * largest):
            return None  # the search's first test, made before its per-element set-up
        cands = {}
        for e in from_bits(self.universe):
            c = self._containing(e)
            cands[e] = c[: bisect.bisect_left(c, cut)]
        order = sorted(cands, key=lambda e: (len(cands[e]), e))
        failed: dict[int, int] = {}

        def dfs(uncovered: int, d: int):
            if uncovered == 0:
                return []
            if d == 0 or uncovered.bit_count() > d * largest:
                return None
            if failed.get(uncovered, -1) >= d:
                return None
            self.budget -= 1
            if self.budget < 0:
                self.exhausted = True
                return None
            e = next(e for e in order if uncovered >> e & 1)
            options = cands[e]
            if d == 1:
                hit = next((i for i in options if uncovered & ~sets[i] == 0), None)
                if hit is not None:
                    return [hit]
            else:
                for i in sorted(options, key=lambda i: -(sets[i] & uncovered).bit_count()):
                    rest = dfs(uncovered & ~sets[i], d - 1)
                    if rest is not None:
                        return [i] + rest
                    if self.exhausted:
                        return None
            failed[uncovered] = max(failed.get(uncovered, -1), d)
            return None

        return dfs(self.universe, d)
