"""The vectorised forms of loops that dominated a part's analysis (docs/performance.md)
against the plain per-element loops they replaced: equal bit for bit, since every part
document must stay byte-identical."""
import math
from pathlib import Path

import numpy as np
import pytest

from analyzer import analyze_part
from analyzer.probability import _reach_bits
from analyzer.shapes import random_polytope
from analyzer.wobble import TWO_PI, _QuasiStatic, _spans, moves_at, tilted_landing, tips
from reference import reach

MESHES = Path(__file__).parent / "meshes"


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


def _all_pairs(self, items, key):
    """Every item against every edge of its face of one kind (the pairs the quasi-static
    wobble looked at before it left out the edges whose sector an item's arc misses)."""
    ptr = self.ptr[key]
    count = ptr[items.face + 1] - ptr[items.face]
    item = np.repeat(np.arange(len(items)), count)
    row = ptr[items.face][item] + np.arange(len(item)) - np.repeat(np.cumsum(count) - count, count)
    return item, row


def _moves(plan, tilts):
    t = tips(plan.faces, plan.com, plan.transitions.stable)
    return moves_at(t, tilts, tilted_landing(plan.probabilities.drop.settles_on))


@pytest.mark.parametrize("part", ["round.stl", "fuze.obj", "idler_riser.STL", "octagonal_pocket.stl"]
                         + [f"polytope-{seed}" for seed in range(4)])
def test_wobble_sector_filter_matches_every_pair(part, monkeypatch):
    """The quasi-static wobble's moves at tilts across the whole range are the same bit for
    bit when every (item, edge) pair is looked at."""
    if part.startswith("polytope"):
        rng = np.random.default_rng(int(part.split("-")[1]))
        pts = random_polytope(rng, 30)
        plan = analyze_part(pts, com=pts.mean(axis=0) * 0.6 + 0.4 * pts[0])  # off-centre: unstable faces
    else:
        plan = analyze_part(MESHES / part)
    tilts = np.radians(np.linspace(2.0, 88.0, 15)).tolist()
    fast = _moves(plan, tilts)
    monkeypatch.setattr(_QuasiStatic, "_pairs", _all_pairs)
    slow = _moves(plan, tilts)
    assert sum(len(m.src) for m in fast) > 0
    for a, b in zip(fast, slow):
        for field in ("src", "tip", "face", "p", "stay"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field


@pytest.mark.parametrize("part", ["round.stl", "plate_holes.STL", "polytope-0", "polytope-1"])
def test_reach_bits_match_plain_reachability(part):
    """The kernel check's reachability bitsets (the condensation's closure) against a plain
    search from every face (tests/reference.py), on the graphs G_k of real and random parts."""
    if part.startswith("polytope"):
        pts = random_polytope(np.random.default_rng(int(part.split("-")[1])), 30)
        plan = analyze_part(pts, com=pts.mean(axis=0) * 0.6 + 0.4 * pts[0])
    else:
        plan = analyze_part(MESHES / part)
    n, t = plan.faces.n, plan.transitions
    lv = np.asarray(plan.spectrum.level_of)
    for k in range(len(plan.spectrum.levels) + 1):
        src, dst = t.src[lv <= k], t.dst[lv <= k]
        adj = [[] for _ in range(n)]
        for a, b in zip(src.tolist(), dst.tolist()):
            adj[a].append(b)
        assert _reach_bits(n, src, dst) == [sum(1 << w for w in reach(adj, [v])) for v in range(n)]
