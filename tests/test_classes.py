"""The merge-tree class hierarchy (analyzer/classes.py) against a straightforward
recomputation: one scipy strongly-connected-components pass per level, on random
digraphs and on random convex polytopes."""
import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import breadth_first_order

from analyzer import PlanParams, analyze_part, classes
from analyzer.angles import Transitions
from analyzer.classes import (LevelClasses, Projector, class_hierarchy, forward_projection, merge_levels,
                              recurrent_classes, transition_graph)
from analyzer.cover import from_bits, to_bits
from analyzer.digraph import unique_inverse
from analyzer.shapes import random_polytope
from analyzer.spectrum import angle_spectrum

from parts import random_parts

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def random_graphs(draw):
    """(n, src, dst, angle): a digraph without loops or repeated edges whose edge angles
    come from a small set (ties), some of them -inf (edges of G_0)."""
    n = draw(st.integers(1, 12))
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs))) if pairs else []
    values = [-np.inf, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    angle = np.array([draw(st.sampled_from(values)) for _ in chosen], dtype=float)
    src = np.array([p[0] for p in chosen], dtype=np.int64)
    dst = np.array([p[1] for p in chosen], dtype=np.int64)
    return n, src, dst, angle


def transitions(n, src, dst, angle):
    return Transitions(src=src, dst=dst, angle=angle, stable=np.ones(n, dtype=bool), height=np.ones(n))


def per_level(n, src, dst, level, m):
    """classes[k] and recurrent[k] from an SCC pass over G_k alone."""
    classes, recurrent = [], np.zeros((m + 1, n), dtype=bool)
    for k in range(m + 1):
        sel = level <= k
        labels, bottom = recurrent_classes(n, src[sel], dst[sel])
        recurrent[k] = bottom[labels]
        groups = {}
        for f in np.flatnonzero(recurrent[k]).tolist():
            groups.setdefault(int(labels[f]), []).append(f)
        classes.append(tuple(sorted(tuple(g) for g in groups.values())))
    return tuple(classes), recurrent


def check_hierarchy(n, src, dst, angle, spectrum):
    hier = class_hierarchy(n, transitions(n, src, dst, angle), spectrum)
    classes, recurrent = per_level(n, src, dst, spectrum.level_of, spectrum.m)
    assert hier.m == spectrum.m and len(hier.classes) == spectrum.m + 1
    assert tuple(hier.classes) == classes
    assert np.array_equal([hier.recurrent_at(k) for k in range(hier.m + 1)], recurrent)
    return hier


@SETTINGS
@given(random_graphs())
def test_hierarchy_equals_per_level_scc_on_random_graphs(graph):
    n, src, dst, angle = graph
    check_hierarchy(n, src, dst, angle, angle_spectrum(angle, 0.0))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_parts(min_points=6, max_points=40), st.sampled_from(["physical", "paper"]),
       st.sampled_from([1e-3, 2.0]))
def test_hierarchy_equals_per_level_scc_on_random_polytopes(part, model, angle_tol_deg):
    pts, com = part
    plan = analyze_part(pts, com=com, params=PlanParams(model=model, angle_tol_deg=angle_tol_deg))
    t = plan.transitions
    check_hierarchy(plan.faces.n, t.src, t.dst, t.angle, plan.spectrum)


@SETTINGS
@given(random_graphs())
def test_merge_level_is_the_first_level_joining_the_faces(graph):
    n, src, dst, angle = graph
    spectrum = angle_spectrum(angle, 0.0)
    level, m = spectrum.level_of, spectrum.m
    mu = merge_levels(n, src, dst, level, m)
    expected = np.full(len(src), m + 1)
    for k in range(m, -1, -1):
        sel = level <= k
        labels, _ = recurrent_classes(n, src[sel], dst[sel])
        expected[labels[src] == labels[dst]] = k
    assert np.array_equal(mu, expected)


@SETTINGS
@given(random_graphs(), st.data())
def test_forward_projection_is_reachable_recurrent_faces(graph, data):
    n, src, dst, angle = graph
    spectrum = angle_spectrum(angle, 0.0)
    hier = class_hierarchy(n, transitions(n, src, dst, angle), spectrum)
    k = data.draw(st.integers(0, spectrum.m))
    start = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n))
    sel = spectrum.level_of <= k
    reached = set()
    for f in start:
        order = breadth_first_order(transition_graph(n, src[sel], dst[sel]), f, directed=True,
                                    return_predecessors=False)
        reached |= set(order.tolist())
    expected = sorted(f for f in reached if hier.recurrent_at(k)[f])
    assert forward_projection(hier, k, start).tolist() == expected


def test_level_classes_behave_as_a_tuple():
    # Two 2-cycles joined at the second level: {0,1} and {2,3} recurrent at level 1,
    # the edge 1 -> 2 at level 2 leaves {0,1} transient.
    src = np.array([0, 1, 2, 3, 1])
    dst = np.array([1, 0, 3, 2, 2])
    angle = np.array([0.1, 0.1, 0.1, 0.1, 0.2])
    hier = check_hierarchy(4, src, dst, angle, angle_spectrum(angle, 0.0))
    c = hier.classes
    assert isinstance(c, LevelClasses)
    expected = (((0,), (1,), (2,), (3,)), ((0, 1), (2, 3)), ((2, 3),))
    assert len(c) == 3 and tuple(c) == expected and c == expected
    assert c[-1] == expected[-1] and c[1:] == expected[1:]
    assert c[1][1] is c[2][0]  # a class recurrent at two levels is built once


def _projections(hier, starts, bulk: bool, ids=None, rank=None):
    """Every level's projection of every start bitset by one Projector, through its
    breadth-first search (bulk) or its per-face searches with memory."""
    proj = Projector(hier, ids, rank)
    out = []
    for k in range(hier.m + 1):
        for start in starts:
            if bulk:
                faces = from_bits(start) if ids is None else [int(ids[f]) for f in from_bits(start)]
                out.append(proj.project_bulk(k, faces))
            else:
                out.append(proj.project(k, start))
    return out


@SETTINGS
@given(random_graphs(), st.data())
def test_bulk_projection_equals_the_per_face_searches_on_random_graphs(graph, data):
    n, src, dst, angle = graph  # (at most 12 faces: project() never takes the bulk path)
    hier = class_hierarchy(n, transitions(n, src, dst, angle), angle_spectrum(angle, 0.0))
    starts = data.draw(st.lists(st.integers(1, 2 ** n - 1), min_size=1, max_size=4))
    assert _projections(hier, starts, True) == _projections(hier, starts, False)


@pytest.mark.parametrize("part", ["sphere", "polytope"])
def test_bulk_projection_equals_the_per_face_searches_on_hulls(part, monkeypatch):
    """Over the resting faces as the planner numbers them, from every resting face, from
    random halves and from single faces, at every level (hulls large enough for project()
    to choose the bulk search itself)."""
    mesh = trimesh.creation.icosphere(subdivisions=2) if part == "sphere" \
        else trimesh.Trimesh(random_polytope(np.random.default_rng(3), 300)).convex_hull
    hier = analyze_part(mesh, params=PlanParams(advice_budget=0)).hierarchy
    ids = np.flatnonzero(hier.resting)
    rank = np.full(hier.n, -1, dtype=np.int64)
    rank[ids] = np.arange(len(ids))
    rng = np.random.default_rng(0)
    full = (1 << len(ids)) - 1
    starts = [full, 1, 1 << (len(ids) - 1)] + [to_bits(np.flatnonzero(rng.random(len(ids)) < 0.5)) or 1
                                               for _ in range(3)]
    chosen = _projections(hier, starts, False, ids, rank)  # project() as the planner calls it
    monkeypatch.setattr(classes, "BULK_START", 10 ** 9)
    assert _projections(hier, starts, False, ids, rank) == chosen == _projections(hier, starts, True, ids, rank)
    full_faces = (1 << hier.n) - 1
    assert _projections(hier, [full_faces], True) == _projections(hier, [full_faces], False)


@pytest.mark.parametrize("size, high", [(0, 1), (1, 5), (7, 3), (5000, 40), (5000, 10 ** 9), (300, 2 ** 62)])
def test_unique_inverse_equals_numpy(size, high):
    """merge_levels' sort-based np.unique(return_inverse=True), and its fallback to
    np.unique for values too large to pack with their positions."""
    values = np.random.default_rng(size).integers(0, high, size=size, dtype=np.int64)
    keys, inverse = unique_inverse(values)
    expected_keys, expected_inverse = np.unique(values, return_inverse=True)
    assert np.array_equal(keys, expected_keys) and np.array_equal(inverse, expected_inverse)
    assert keys.dtype == np.int64 and inverse.dtype == expected_inverse.dtype
