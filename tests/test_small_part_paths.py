"""Thin fast paths for a small part's fixed costs, each against the general code it
stands in for, bit for bit (docs/performance.md: a few-face part spends its time in
per-call numpy overhead, not in arithmetic)."""
from __future__ import annotations

import numpy as np
import pytest

from analyzer.spectrum import TILT_CANDIDATES, _linspace, tilt_candidates, tilt_range
from analyzer.vectors import cross


@pytest.mark.parametrize("seed", range(3))
def test_linspace_is_numpys_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    for _ in range(2000):
        first = float(rng.uniform(0, 1.6))
        last = first + float(rng.choice([0.0, 5e-324, 1e-310, 1e-17, rng.uniform(0, 1)]))
        count = int(rng.integers(0, 9))
        ours = np.array(_linspace(first, last, count), dtype=np.float64)
        assert ours.tobytes() == np.linspace(first, last, count).tobytes()


def test_tilt_candidates_are_the_unique_linspace():
    rng = np.random.default_rng(3)
    for _ in range(500):
        lo = float(rng.uniform(0, 1.5))
        hi = lo + float(rng.choice([0.0, 1e-12, rng.uniform(0, 0.5)]))
        max_tilt, accuracy = float(rng.uniform(0.1, 1.6)), float(rng.choice([0.0, 1e-3, 0.05]))
        got = tilt_candidates(np.float64(lo), np.float64(hi), max_tilt, accuracy)
        first, last = tilt_range(lo, hi, max_tilt, accuracy)
        want = np.unique(np.linspace(first, last, TILT_CANDIDATES)).tolist()
        assert np.array(got).tobytes() == np.array(want).tobytes()
        assert all(type(t) is float for t in got)


def test_cross_broadcasts_as_numpy():
    rng = np.random.default_rng(4)
    for sa, sb in (((7, 3), (7, 3)), ((7, 3), (3,)), ((3,), (7, 3)), ((3,), (3,)), ((4, 1, 3), (5, 3)),
                   ((2, 5, 3), (2, 5, 3))):
        a, b = rng.normal(size=sa), rng.normal(size=sb)
        assert np.array_equal(cross(a, b), np.cross(a, b))
    assert cross(np.array([1, 0, 0]), np.array([0, 1, 0])).dtype == np.cross([1, 0, 0], [0, 1, 0]).dtype
