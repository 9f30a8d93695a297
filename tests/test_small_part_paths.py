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


def test_vector_lengths_are_numpys_bit_for_bit():
    from analyzer.vectors import norm, norms
    rng = np.random.default_rng(6)
    for scale in (1e-300, 1e-8, 1.0, 1e8, 1e150):
        x = rng.normal(size=(40, 3)) * scale
        assert norms(x).tobytes() == np.linalg.norm(x, axis=1).tobytes()
        for v in x[:10]:
            assert np.float64(norm(v)).tobytes() == np.linalg.norm(v).tobytes()
    assert norm((3, 4, 0)) == 5.0 and type(norm(np.ones(3))) is float


def test_records_of_one_or_many_fields_freeze_their_arrays():
    from dataclasses import dataclass

    from analyzer.frozen import ReadOnlyArrays

    @dataclass(frozen=True, eq=False)
    class One(ReadOnlyArrays):
        a: np.ndarray

    @dataclass(frozen=True, eq=False)
    class Many(ReadOnlyArrays):
        a: np.ndarray
        b: tuple
        c: int = 0

    one, many = One(np.zeros(2)), Many(np.zeros(2), (np.ones(2), 3, np.arange(2)))
    assert not one.a.flags.writeable and not many.a.flags.writeable
    assert not many.b[0].flags.writeable and not many.b[2].flags.writeable


def test_planner_bitsets_of_face_ids():
    """``Planner.encode`` / ``decode`` on Python ints: a face that is not resting is left
    out, and numpy ints are ids too."""
    from pathlib import Path

    from analyzer import analyze_part
    from analyzer.strategy import Planner
    plan = analyze_part(Path(__file__).parent / "meshes" / "angle_block.STL")
    planner = Planner(plan.hierarchy, plan.spectrum)
    resting = np.flatnonzero(plan.hierarchy.resting)
    other = np.flatnonzero(~plan.hierarchy.resting)
    assert planner.decode(planner.encode(resting)) == tuple(resting.tolist())
    assert planner.encode(list(other) + [resting[1]]) == 1 << 1
    assert planner.encode(()) == 0 and planner.decode(0) == ()
    assert all(type(f) is int for f in planner.decode(planner.resting))
