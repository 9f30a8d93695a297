"""The vectorised forms of loops that dominated a part's analysis (docs/performance.md)
against the plain per-element loops they replaced: equal bit for bit, since every part
document must stay byte-identical."""
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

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


def _group_arrays(faces, com):
    from analyzer.symmetry import symmetry_group
    sym = symmetry_group(faces, com)
    return sym.rotations, sym.perms, sym.mirror_matrix, sym.mirror_perm


@pytest.mark.parametrize("name", ["cube", "brick", "hexagonal prism", "centred coin", "paper's coin", "hex nut",
                                  "L-bracket", "brick with a hole near one corner", "twisted prism", "random pebble",
                                  "20mm-xyz-cube.stl", "not_convex.obj", "tube.obj", "octagonal_pocket.stl"])
def test_symmetry_dense_search_matches_the_kd_tree(name, monkeypatch):
    """Small hulls find the nearest faces in the full distance matrix instead of the
    KD-tree (symmetry.DENSE_FACES): the same group, bit for bit."""
    from analyzer import symmetry
    from test_symmetry import CASES
    if name in CASES:
        mesh, com, *_ = CASES[name]
        plan = analyze_part(mesh, com=com)
    else:
        plan = analyze_part(Path(__file__).parent / "meshes" / name)
    assert plan.faces.n <= symmetry.DENSE_FACES
    dense = _group_arrays(plan.faces, plan.com)
    monkeypatch.setattr(symmetry, "DENSE_FACES", 0)
    tree = _group_arrays(plan.faces, plan.com)
    for a, b in zip(dense, tree):
        assert (a is None and b is None) or np.array_equal(a, b)


def test_cross_matches_numpy():
    from analyzer.vectors import cross as _cross  # the one row cross product (hull, symmetry, ...)
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    assert np.array_equal(_cross(a, b), np.cross(a, b))
    assert np.array_equal(_cross(a[0], b), np.cross(a[0], b))
    assert np.array_equal(_cross(a[1], b[2]), np.cross(a[1], b[2]))


@pytest.mark.parametrize("seed", range(4))
def test_symmetry_dense_nearest_matches_the_kd_tree(seed):
    """``_Geometry.nearest`` on a small hull (full distance matrix) against the KD-tree
    query it replaces: the same faces and the same distances, bit for bit."""
    from scipy.spatial import cKDTree
    from scipy.spatial.transform import Rotation

    from analyzer.symmetry import _Geometry
    plan = analyze_part(random_polytope(np.random.default_rng(seed), 30))
    geo = _Geometry(plan.faces, plan.com, 1e-4)
    assert geo.tree is None
    moved = plan.faces.normals @ Rotation.random(random_state=seed).as_matrix().T
    for k in (1, 4):
        dense = geo.nearest(moved, k)
        geo.tree = cKDTree(geo.normals)
        tree = geo.nearest(moved, k)
        geo.tree = None
        assert np.array_equal(dense[0], tree[0]) and np.array_equal(dense[1], tree[1])


def _frame_map_one(normals, a, b, a2, b2, proper):
    """The per-pair frame map the batched ``_Geometry.frame_maps`` replaced."""
    def frame(x, y):
        e1 = normals[x]
        e2 = normals[y] - (normals[y] @ e1) * e1
        e2 /= np.linalg.norm(e2)
        return np.stack([e1, e2, np.cross(e1, e2)], axis=1)
    target = frame(a2, b2)
    if not proper:
        target[:, 2] *= -1
    return target @ frame(a, b).T


@pytest.mark.parametrize("seed", range(3))
def test_symmetry_frame_maps_and_probes_match_one_pair_at_a_time(seed):
    """The candidate maps and their probe, batched, against one pair at a time: equal bit
    for bit (maps) and the same verdicts."""
    from analyzer.symmetry import _Geometry
    rng = np.random.default_rng(seed)
    plan = analyze_part(random_polytope(rng, 40))
    geo = _Geometry(plan.faces, plan.com, 1e-4)
    a, b = geo.frame_faces()
    pairs = [(int(i), int(j)) for i, j in rng.integers(0, geo.n, (60, 2))
             if abs(geo.normals[i] @ geo.normals[j]) < 0.99]
    pairs.append((a, b))  # the identity, which passes the probe
    for proper in (True, False):
        maps = geo.frame_maps(a, b, pairs, proper)
        fits = geo.probe_fits(maps)
        for k, pair in enumerate(pairs):
            one = _frame_map_one(geo.normals, a, b, *pair, proper)
            assert np.array_equal(maps[k], one)
            dist, idx = geo.nearest(geo.normals[geo.probe] @ one.T, 1)
            assert fits[k] == (not np.any(geo.misfit(geo.probe, idx[:, 0], dist[:, 0]) > 10 * geo.length))
        assert fits[-1] == proper and not fits[:-1].all()


@pytest.mark.parametrize("seed", range(4))
def test_components_match_the_coo_route(seed):
    """``digraph.components`` (a directly built CSR) against scipy's undirected
    components of the COO matrix the loader and hull built before: the same labels."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from analyzer.digraph import components
    rng = np.random.default_rng(seed)
    n = 200
    src, dst = rng.integers(0, n, 150), rng.integers(0, n, 150)  # many components, isolated vertices, loops
    src[:5] = dst[:5] = 7
    expected = connected_components(coo_matrix((np.ones(150), (src, dst)), shape=(n, n)), directed=False)
    got = components(n, src, dst)
    assert got[0] == expected[0] and np.array_equal(got[1], expected[1])
def _all_pairs(self, items, key):
    """Every item against every edge of its face of one kind (the pairs the quasi-static
    wobble looked at before it left out the edges whose sector an item's arc misses)."""
    first, count = self.sectors[key][:2]
    count = count[items.face]
    item = np.repeat(np.arange(len(items)), count)
    row = first[items.face][item] + np.arange(len(item)) - np.repeat(np.cumsum(count) - count, count)
    return item, row


def _moves(plan, tilts):
    t = tips(plan.faces, plan.com, plan.transitions.stable)
    return moves_at(t, tilts, tilted_landing(plan.probabilities.drop.settles_on))


@pytest.mark.parametrize("part", ["round.stl", "fuze.obj", "idler_riser.STL", "octagonal_pocket.stl"]
                         + [f"polytope-{seed}" for seed in range(4)] + ["cylinder-150", "cylinder-150-off"])
def test_wobble_sector_filter_matches_every_pair(part, monkeypatch):
    """The quasi-static wobble's moves at tilts across the whole range are the same bit for
    bit when every (item, edge) pair is looked at (a 150-sided cylinder's end faces are
    searched by bisection, ``_near_pairs``)."""
    if part.startswith("cylinder"):
        import trimesh

        mesh = trimesh.creation.cylinder(radius=1.0, height=1.5, sections=150)
        com = (0.3, -0.2, 0.4) if part.endswith("off") else None  # off-centre: unstable faces
        plan = analyze_part(mesh, com=com)
        assert max(len(p) for p in plan.faces.polygons) > 100
    elif part.startswith("polytope"):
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


@pytest.mark.parametrize("seed", range(3))
def test_near_pairs_are_the_meeting_pairs_of_every_pair(seed):
    """On a 150-sided cylinder's end faces, the bisection's pairs are exactly the pairs of
    every item with every edge whose widened sectors its arc meets, in the same order, for
    arcs anywhere on the circle (at 0, just below 2 pi, wide, tiny) and sectors whose start
    lies at 0 or was rounded up to 2 pi."""
    import trimesh

    from analyzer.wobble import _Items

    mesh = trimesh.creation.cylinder(radius=1.0, height=1.5, sections=150)
    plan = analyze_part(mesh, com=(0.3, -0.2, 0.4))
    qs = _QuasiStatic(tips(plan.faces, plan.com, plan.transitions.stable), plan.probabilities.drop.settles_on)
    caps = np.flatnonzero([len(p) > 100 for p in plan.faces.polygons])
    rng = np.random.default_rng(seed)
    n = 400
    start = np.concatenate([[0.0, TWO_PI - 1e-12, 1e-13], rng.uniform(0, TWO_PI, n - 3)])
    width = np.concatenate([[0.3, 0.3, 3.0], rng.choice([1e-9, 0.01, 0.5, 3.1], n - 3)])
    face = np.where(np.arange(n) % 2 == 0, rng.choice(caps, n), rng.integers(0, plan.faces.n, n))  # also the sides
    face[:3] = caps[0] + 1 if caps[0] + 1 < plan.faces.n else caps[0] - 1  # a cap's neighbour in id order
    items = _Items.of(np.arange(n), face, start, width, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((n, 0), int))
    for key in ("now", "exit", "entry"):
        first, count, wide_start, wide_width = qs.sectors[key]
        if not count[caps].max() > 16:
            continue
        row_ids = np.arange(len(wide_start))
        wide_start = np.where(row_ids % 7 == 0, 0.0, np.where(row_ids % 11 == 0, TWO_PI, wide_start))
        qs.sectors[key] = (first, count, wide_start, wide_width)
        qs._sorted.pop(key, None)
        # Arcs whose window starts at 0 on the face after a cap (where a cap's copy of a
        # start rounded up to 2 pi would fall, but for the rounding rule).
        nb = face[0]
        if count[nb]:
            items.start[:2] = wide_width[first[nb]:first[nb] + count[nb]].max() + np.array([0.0, 5e-8])
        got = qs._pairs(items, key)
        item, row = _all_pairs(qs, items, key)
        c, v = qs.sectors[key][2][row], qs.sectors[key][3][row]
        a, w = items.start[item], items.width[item]
        meet = (np.mod(c - a, TWO_PI) < w) | (np.mod(a - c, TWO_PI) < v)
        assert len(got[0]) > 0
        assert np.array_equal(got[0], item[meet]) and np.array_equal(got[1], row[meet]), key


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


@pytest.mark.parametrize("shape", ["icosphere", "polytope", "cylinder"])
def test_symmetry_reassignment_matches_a_new_search(shape):
    """``_Geometry.reassign`` (verify's second assignment, which searches again only the
    faces whose nearest faces could change) against the assignment of a full new search:
    for maps near a symmetry, near nothing, and moved far from the map the nearest faces
    were found for (then most faces are searched again)."""
    from scipy.spatial.transform import Rotation

    from analyzer.symmetry import _Geometry, symmetry_group
    rng = np.random.default_rng(0)
    mesh = {"icosphere": trimesh.creation.icosphere(subdivisions=2),
            "polytope": trimesh.Trimesh(random_polytope(rng, 200)).convex_hull,
            "cylinder": trimesh.creation.cylinder(radius=1.0, height=0.7, sections=96)}[shape]
    plan = analyze_part(mesh)
    geo = _Geometry(plan.faces, plan.com, 1e-4)
    assert geo.tree is not None
    group = symmetry_group(plan.faces, plan.com).rotations
    maps = list(group[:6]) + list(Rotation.random(4, random_state=1).as_matrix())
    assign, again = geo.assign, []
    for r in maps:
        for turn in (1e-9, 1e-4, 1e-2, 0.2):
            near = Rotation.from_rotvec(rng.normal(size=3) * turn).as_matrix() @ r
            moved = geo.normals @ near.T
            _, dist, idx = assign(moved, geo.rows)
            geo.assign = lambda moved, rows: again.append(len(rows)) or assign(moved, rows)
            fast = geo.reassign(r, moved, dist, idx)
            del geo.assign
            assert np.array_equal(fast, assign(geo.normals @ r.T, geo.rows)[0])
    assert 0 < sum(again) < len(maps) * 4 * geo.n  # both: faces kept, and faces searched again


@pytest.mark.parametrize("part", ["round.stl", "fuze.obj", "polytope-1"])
def test_wobble_row_table_matches_the_rows_gathered(part):
    """The quasi-static wobble's per-row float table (a pair's fields gathered in one
    operation, cos and sin of phi computed once per part) holds bit for bit what a round
    computed from the rows it gathered: the sectors, phi, tan_e, gain, the sign, and
    cos/sin of the gathered phi, for any rows in any order (repeated, reversed)."""
    if part.startswith("polytope"):
        pts = random_polytope(np.random.default_rng(1), 30)
        plan = analyze_part(pts, com=pts.mean(axis=0) * 0.6 + 0.4 * pts[0])
    else:
        plan = analyze_part(MESHES / part)
    qs = _QuasiStatic(tips(plan.faces, plan.com, plan.transitions.stable), plan.probabilities.drop.settles_on)
    rng = np.random.default_rng(0)
    for key, cols in (("now", qs.now), ("exit", qs.edges["exit"]), ("entry", qs.edges["entry"])):
        floats, dst = qs.table[key]
        row = rng.integers(0, len(cols[0]), 500) if len(cols[0]) else np.zeros(0, dtype=int)
        row = np.concatenate([row, row[::-1]])
        got = floats.take(row, axis=1)
        assert floats.flags.c_contiguous and got.flags.c_contiguous
        want = [cols[0][row], cols[1][row], cols[2][row], cols[3][row], cols[5][row]]
        for g, w in zip(got, want):
            assert np.array_equal(g, w)
        assert np.array_equal(dst[row], cols[4][row])
        if key == "now":
            assert np.array_equal(got[5], cols[7][row])
            assert np.array_equal(got[6], np.cos(cols[2][row])) and np.array_equal(got[7], np.sin(cols[2][row]))
