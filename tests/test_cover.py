"""The minimum set cover behind the shortest strategies (analyzer/cover.py) against
brute force over every subfamily of small random instances."""
import itertools
import random

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analyzer.cover import SetCover, from_bits, to_bits

SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def instances(draw):
    """(universe, sets, width, max_size): up to 9 elements, up to 9 sets (levels 1..p),
    widths from a few values so that ties occur."""
    u = draw(st.integers(0, 9))
    universe = draw(st.integers(0, (1 << u) - 1))
    p = draw(st.integers(1, 9))
    sets = [(L, draw(st.integers(0, (1 << u) - 1))) for L in range(1, p + 1)]
    width = np.array([0.0] + [draw(st.sampled_from([0.1, 0.2, 0.3, 0.5])) for _ in range(p)])
    max_size = draw(st.none() | st.integers(1, 4))
    return universe, sets, width, max_size


def brute_force(universe, sets, width, max_size):
    """(size, widest narrowest window) over every cover, or None."""
    for r in range(len(sets) + 1):
        if max_size is not None and r > max_size:
            return None
        best = None
        for combo in itertools.combinations(sets, r):
            union = 0
            for _, s in combo:
                union |= s
            if universe & ~union == 0:
                w = min((width[L] for L, _ in combo), default=np.pi / 2)
                best = w if best is None else max(best, w)
        if best is not None:
            return r, best
    return None


def covered(universe, sets, levels):
    bits = dict(sets)
    union = 0
    for L in levels:
        union |= bits[L]
    return universe & ~union == 0


@SETTINGS
@given(instances())
def test_minimum_and_widest_window_equal_brute_force(inst):
    universe, sets, width, max_size = inst
    found = SetCover(universe, sets, width, budget=10**6, max_size=max_size).solve()
    expected = brute_force(universe, sets, width, max_size)
    if expected is None:
        assert found is None
        return
    levels, exact = found
    assert exact
    assert covered(universe, sets, levels)
    assert len(set(levels)) == len(levels)
    assert (len(levels), min((width[L] for L in levels), default=np.pi / 2)) == expected


@SETTINGS
@given(instances(), st.randoms(use_true_random=False))
def test_answer_does_not_depend_on_the_order_of_the_sets(inst, rnd):
    universe, sets, width, max_size = inst
    shuffled = list(sets)
    rnd.shuffle(shuffled)
    a = SetCover(universe, sets, width, budget=10**6, max_size=max_size).solve()
    b = SetCover(universe, shuffled, width, budget=10**6, max_size=max_size).solve()
    assert a == b


def test_greedy_trap_needs_the_search_and_a_spent_budget_says_inexact():
    # Greedy takes the 4-element set first and then needs two more; {0,1,2} + {3,4,5}
    # is the minimum.
    a, b, trap = to_bits([0, 1, 2]), to_bits([3, 4, 5]), to_bits([0, 1, 3, 4])
    universe = to_bits(range(6))
    sets = [(1, a), (2, b), (3, trap)]
    width = np.array([0.0, 0.1, 0.1, 0.9])
    levels, exact = SetCover(universe, sets, width, budget=1000).solve()
    assert sorted(levels) == [1, 2] and exact
    cover = SetCover(universe, sets, width, budget=1)
    levels, exact = cover.solve()
    assert cover.exhausted and not exact
    assert covered(universe, sets, levels) and len(levels) == 3


def test_no_cover_when_an_element_is_in_no_set():
    assert SetCover(to_bits([0, 5]), [(1, to_bits([0]))], np.array([0.0, 1.0]), budget=100).solve() is None
    assert SetCover(0, [], np.array([0.0]), budget=100).solve() == ([], True)


def test_bits_round_trip_small_and_large():
    rng = random.Random(7)
    for n in (1, 10, 63, 64, 65, 300, 5000):
        ids = sorted(rng.sample(range(n), min(n, 40)))
        bits = to_bits(ids)
        assert bits == sum(1 << f for f in ids)
        assert from_bits(bits) == tuple(ids)
        mask = np.zeros(n, dtype=bool)
        mask[ids] = True
        assert to_bits(mask) == bits
        assert to_bits(set(ids)) == to_bits(iter(ids)) == bits
    assert to_bits([]) == 0 and from_bits(0) == ()
