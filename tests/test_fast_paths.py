"""The vectorised forms of loops that dominated a part's analysis (docs/performance.md)
against the plain per-element loops they replaced: equal bit for bit, since every part
document must stay byte-identical."""
import math

import numpy as np
import pytest

from analyzer import analyze_part
from analyzer.shapes import random_polytope
from analyzer.wobble import TWO_PI, _spans


def _spans_loop(n, src, entry, in_start, in_width):
    span_start, span_width = np.zeros(n), np.zeros(n)
    for f in range(n):
        rows = np.flatnonzero(entry & (src == f))
        if len(rows):
            ends = np.mod(in_start[rows] + in_width[rows], TWO_PI)
            gap = np.min(np.abs(np.mod(in_start[rows][:, None] - ends[None, :] + math.pi, TWO_PI) - math.pi), axis=1)
            span_start[f] = in_start[rows][np.argmax(gap)]
            span_width[f] = in_width[rows].sum()
    return span_start, span_width


@pytest.mark.parametrize("seed", range(6))
def test_spans_match_the_loop(seed):
    """Random sectors, some faces with many (from 8 on numpy sums pairwise), ties of gaps."""
    rng = np.random.default_rng(seed)
    n = 30
    src = rng.integers(0, n, size=400)
    src[:40] = 3  # one face with 40 entry rows
    entry = rng.random(400) < 0.7
    in_start = rng.random(400) * TWO_PI
    in_start[50:60] = in_start[50]  # equal starts: ties broken by the first row
    in_width = rng.random(400) * 10.0 ** rng.uniform(-6, 0, 400)
    # Face 29: two sectors [0, 1] and [3, 4], whose starts are equally far (1) from the ends.
    src[-2:], entry[-2:], in_start[-2:], in_width[-2:] = 29, True, [3.0, 0.0], [1.0, 1.0]
    src[:-2][src[:-2] == 29] = 28
    fast, slow = _spans(n, src, entry, in_start, in_width), _spans_loop(n, src, entry, in_start, in_width)
    for a, b in zip(fast, slow):
        assert np.array_equal(a, b)
