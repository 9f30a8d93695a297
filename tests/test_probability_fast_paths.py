"""The probability block's quick paths (issue 14's speed target) against the general forms
they stand in for: equal bit for bit, since every part document must stay byte-identical."""
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csr_matrix

from analyzer import PlanParams, analyze_part, markov
from analyzer.digraph import strong_components
from analyzer.feeder import Feeder
from analyzer.gaussmap import first_least, stable_order
from analyzer.probability import Wobbling, _closure, _reach_bits
from analyzer.shapes import random_polytope
from analyzer.spectrum import choose_tilt, tilt_candidates
from analyzer.wobble import _TURN_QUICK, TWO_PI, _turn, kernel_from, kernel_of, moves_at, stable_block

MESHES = Path(__file__).parent / "meshes"


def _bits(a):
    return np.asarray(a, dtype=np.float64).view(np.int64)


@pytest.mark.parametrize("seed", range(4))
def test_turn_is_numpys_mod(seed):
    """Around every place the quick path changes rule (0, +-2 pi, 4 pi, -2 pi), far off
    them, and the wrap of differences of angles in [0, 2 pi] (the landing's arcs)."""
    rng = np.random.default_rng(seed)
    edges = [0.0, -0.0, TWO_PI, -TWO_PI, 2 * TWO_PI, -2 * TWO_PI, math.pi, -math.pi, 5e-324, -5e-324]
    near = np.concatenate([e + rng.uniform(-1e-12, 1e-12, 2000) for e in edges]
                          + [[np.nextafter(e, s) for e in edges for s in (-np.inf, np.inf)]])
    x = np.concatenate([near, edges, rng.uniform(-5 * TWO_PI, 5 * TWO_PI, 20_000), [1e300, -1e300, np.inf, -np.inf]])
    rng.shuffle(x)
    angles = np.mod(rng.uniform(-TWO_PI, 2 * TWO_PI, 300), TWO_PI)
    angles[:3] = [0.0, TWO_PI, np.nextafter(TWO_PI, 0)]
    diffs = (angles[:, None] - angles[None, :]).ravel()
    for v in (x, diffs, x[: _TURN_QUICK - 1], x[:_TURN_QUICK]):
        with np.errstate(invalid="ignore"):  # (the infinities)
            want, got = np.mod(v, TWO_PI), _turn(v)
        assert np.array_equal(_bits(got), _bits(want))


def _metrics_one_at_a_time(m, v, rows, mask, stop):
    """``markov._first``'s products one at a time, each metric on its own (the general
    form ``_sparse_first`` batches): the vectors and their metrics, n = 1..stop."""
    step = markov._stepper(m, rows)
    idx = None if mask is None else np.flatnonzero(mask)
    out = []
    for _ in range(stop):
        v = step(v)
        out.append((v, np.maximum.reduce(v) if not rows else np.add.reduce(v if idx is None else v.take(idx))))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_sparse_first_makes_the_same_products(seed):
    """Random sparse chains with a slowly leaking transient block, every metric, eps at a
    metric's exact value and just below it (so that a metric off by one unit in the last
    place would stop elsewhere), inside a block, at its ends, and never: the same n and
    the same bits of v."""
    rng = np.random.default_rng(seed)
    n = 300 + 97 * seed
    dense = np.where(rng.random((n, n)) < 8 / n, rng.random((n, n)), 0.0)
    dense[np.arange(n), np.arange(n)] += 40 * rng.random(n)
    dense /= dense.sum(axis=1)[:, None]
    transient = rng.random(n) < 0.8
    dense[np.ix_(~transient, transient)] = 0.0  # the others closed
    dense[~transient] /= dense[~transient].sum(axis=1)[:, None]
    m = csr_matrix(dense)
    q = csr_matrix(dense[np.ix_(transient, transient)])
    start = rng.random(n)
    start /= start.sum()
    stop = 300
    for mat, v, rows, mask in [(m, start, True, transient), (m, start, True, None), (q, np.ones(q.shape[0]), False, None)]:
        path = _metrics_one_at_a_time(mat, v, rows, mask, stop)
        for at in (0, 2, 3, 4, 11, 12, 13, 59, 60, 61, 123, 187, 188, 251, 299):
            for eps in (path[at][1], np.nextafter(path[at][1], -np.inf)):
                for cap in (stop, 100, 1):
                    want = next(((k + 1, x) for k, (x, metric) in enumerate(path[:cap]) if metric <= eps),
                                (None, path[cap - 1][0]))
                    got = markov._sparse_first(mat, v, eps, rows, None if mask is None else np.flatnonzero(mask), cap)
                    assert got[0] == want[0]
                    assert np.array_equal(_bits(got[1]), _bits(want[1]))


@pytest.mark.parametrize("seed", range(6))
def test_first_least_and_stable_order_are_lexsorts(seed):
    """Groups with ties on every key (small integer-valued floats, +-0), NaN, bool and
    integer keys, groups without rows, and keys too large to pack; below and above the
    rows from which the packed sort is used."""
    rng = np.random.default_rng(seed)
    m, n = 40 + 1200 * seed, 7 + 30 * seed
    group = rng.integers(0, n, m)
    group[group == 3] = 4  # group 3 has no rows
    a = rng.integers(-2, 3, m).astype(float)
    a[rng.random(m) < 0.1] = -0.0
    b = np.where(rng.random(m) < 0.05, np.nan, rng.integers(0, 4, m) * 0.5)
    c = rng.random(m) < 0.5
    d = rng.integers(0, 3, m)
    for keys in ((a,), (a, b), (b, a), (c, a, d), (d, c), (np.full(m, np.nan), a)):
        order = np.lexsort(tuple(reversed(keys)) + (group,))
        want = np.full(n, -1)
        have = np.unique(group)
        want[have] = order[np.searchsorted(group[order], have)]
        assert np.array_equal(first_least(group, n, *keys), want)
    for keys in (group, group * n + d, np.zeros(m, dtype=np.int64), group + (1 << 60), -group):
        assert np.array_equal(stable_order(keys), np.argsort(keys, kind="stable"))


def _random_digraph(rng, n: int, seed: int) -> tuple:
    """(src, dst) of a random digraph on n faces with cycles and long chains (a path
    through every face, half its edges dropped; larger seeds fold more edges onto the first
    faces)."""
    src = np.concatenate([rng.integers(0, n, 2 * n), np.arange(n - 1)])
    dst = np.concatenate([rng.integers(0, n, 2 * n) // (1 + seed), np.arange(1, n)])
    kept = rng.random(len(src)) < 0.5
    return src[kept], dst[kept]


@pytest.mark.parametrize("seed", range(5))
def test_closure_in_scipys_order_is_the_depth_first_one(seed):
    """Random digraphs with cycles and long chains: the one pass ``_closure`` makes when
    every component's successors are numbered before it (scipy's strong components) and
    its depth-first search (the same components numbered at random) give the same sets."""
    rng = np.random.default_rng(seed)
    n = 30 + 150 * seed
    src, dst = _random_digraph(rng, n, seed)
    n_comp, label = strong_components(n, src, dst)
    key = np.unique(label[src].astype(np.int64) * n_comp + label[dst])
    a, b = key // n_comp, key % n_comp
    assert np.all(b[a != b] < a[a != b])  # scipy's order: the one pass is taken
    own = [0] * n_comp
    for v, c in enumerate(label.tolist()):
        own[c] |= 1 << v
    shuffle = rng.permutation(n_comp)
    assert np.any(shuffle[b[a != b]] > shuffle[a[a != b]])  # the depth-first search is taken
    mixed = [0] * n_comp
    for c in range(n_comp):
        mixed[shuffle[c]] = own[c]
    want = _closure(shuffle[label], mixed, src, dst)
    assert _closure(label, own, src, dst) == want
    assert _reach_bits(n, src, dst) == want
    assert want == [sum(1 << int(u) for u in np.flatnonzero(reach_row)) for reach_row in _reach_naive(n, src, dst)]


def _reach_naive(n, src, dst):
    r = np.eye(n, dtype=bool)
    r[src, dst] = True
    while True:  # squared until no path adds a vertex
        more = r | (r.astype(np.float64) @ r.astype(np.float64) > 0)
        if np.array_equal(more, r):
            return r
        r = more


@pytest.mark.parametrize("name", ["angle_block.STL", "plate_holes.STL", "idler_riser.STL", "octagonal_pocket.stl", "round.stl"])
def test_stable_block_is_the_kernels_block(name):
    """The dense kernel's block among the stable faces, made without the kernel (what
    ``Wobbling`` gives its chains), bit for bit, and the chains on either the same."""
    plan = analyze_part(MESHES / name)
    stable = np.asarray(plan.transitions.stable)
    wobbling = Wobbling(plan.faces, plan.transitions, plan.com, plan.feeder)
    idx = np.flatnonzero(stable)
    for m in moves_at(wobbling.tips, [0.2, 0.5, 0.9, 1.3], wobbling.landing):
        kern = kernel_of(m, stable, wobbling.settle)
        block = stable_block(m, stable)
        assert np.array_equal(_bits(block), _bits(kern[np.ix_(idx, idx)]))
        a, b = markov.Chain(kern, stable), markov.Chain(None, stable, block)
        assert np.array_equal(a.rec, b.rec) and np.array_equal(a.label, b.label) and a.n == b.n


@pytest.mark.parametrize("seed", range(4))
def test_reach_bits_of_kept_faces_are_the_full_sets_restricted(seed):
    """``_reach_bits`` with ``keep`` (the kernel check's stable and resting faces): bit i of
    a face's set is face keep[i] of its full reachable set, on random digraphs with cycles,
    for a few faces kept, most of them, and all."""
    rng = np.random.default_rng(seed)
    n = 20 + 300 * seed
    src, dst = _random_digraph(rng, n, seed)
    full = _reach_bits(n, src, dst)
    for share in (0.05, 0.7, 1.0):
        kept = np.flatnonzero(rng.random(n) < share) if share < 1 else np.arange(n)
        want = [sum(1 << i for i, f in enumerate(kept.tolist()) if bits >> f & 1) for bits in full]
        assert _reach_bits(n, src, dst, kept) == want


def test_dense_kernel_sums_are_numpys_add_at():
    """The dense kernels' entries (``kernel_from``, ``stable_block``) summed as np.add.at
    into zeros sums them: repeated entries, signed zeros, bit for bit."""
    rng = np.random.default_rng(3)
    n = 40
    settle = np.where(rng.random(n) < 0.7, np.arange(n), 0)
    settle[0] = 0
    rows, cols = rng.integers(0, n, 3000), rng.integers(0, n, 3000)
    vals = rng.random(3000) * 10.0 ** rng.integers(-20, 1, 3000)
    vals[:50] = -0.0
    want = np.zeros((n, n))
    np.add.at(want, (rows, cols), vals)
    assert np.array_equal(_bits(kernel_from(rows, cols, vals, settle)), _bits(want[settle]))


@pytest.mark.parametrize("name", ["angle_block.STL", "plate_holes.STL", "idler_riser.STL", "octagonal_pocket.stl",
                                  "round.stl", "tube.obj", "not_convex.obj", "polytope-40-seed2"])
def test_tilt_choice_weighs_only_what_can_decide(name):
    """``Wobbling.tilts`` skips the costs that cannot decide (an action with one candidate
    tilt, the slowest start's wobbles of tilts not stuck least): the same tilts as
    ``choose_tilt`` weighing the whole cost of every candidate.  (The paper model's
    40-point polytope, planned as its advice plans it again, has candidates stuck on
    different numbers of faces.)"""
    if name.startswith("polytope"):
        plan = analyze_part(random_polytope(np.random.default_rng(2), 40), com=(0.02, -0.03, 0.01),
                            params=PlanParams(model="paper"), feeder=Feeder(tilt_accuracy_deg=0.0, max_wobbles=3))
    else:
        plan = analyze_part(MESHES / name)
    stuck_differ = False
    feeder, stable = plan.feeder, np.asarray(plan.transitions.stable)
    strategies = [type("S", (), {"actions": actions})() for actions, _ in plan.probabilities.strategies]
    wobbling = Wobbling(plan.faces, plan.transitions, plan.com, feeder)
    wobbling.tilts(plan.spectrum, plan.hierarchy, strategies)
    accuracy, q = math.radians(feeder.tilt_accuracy_deg), feeder.settle_probability
    span = lambda k: (float(plan.spectrum.tilt_lo[k]), float(plan.spectrum.tilt_hi[k]), feeder.max_tilt, accuracy)
    for k, chosen in wobbling.chosen.items():
        moving = stable & ~(plan.hierarchy.recurrent_at(k) & plan.hierarchy.resting)
        chains = {t: wobbling.made[t][2] for t in tilt_candidates(*span(k))}
        counts = {t: (int((c.recurrent_states() & moving).sum()), c.worst_repetitions(q, cap=feeder.max_repetitions + 1))
                  for t, c in chains.items()}
        stuck_differ |= len({c[0] for c in counts.values()}) > 1
        least = min(counts.values())
        tied = sum(c == least for c in counts.values()) > 1

        def cost(tilt):
            if tied and counts[tilt] == least:
                return counts[tilt] + (round(chains[tilt].worst_expected(), 9),)
            return counts[tilt] + (0.0,)
        assert chosen == choose_tilt(*span(k), cost)
    assert stuck_differ == name.startswith("polytope")  # (the case steps)
