"""Components of a digraph (analyzer/digraph.py) against their definition, on random
graphs with repeated edges and self-loops: scipy's strong components read a CSR matrix
as given, and one with repeated column entries made them loop forever or merge the wrong
vertices (a 51-vertex graph of 171 edges: 15 components for 9), so the matrix is built
in canonical form."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from analyzer.digraph import components, strong_components
from reference import reach


def reached(n, src, dst) -> list:
    """Per vertex, the vertices reachable from it (tests/reference.py's search)."""
    adj = [[] for _ in range(n)]
    for a, b in zip(src, dst):
        adj[a].append(b)
    return [reach(adj, [v]) for v in range(n)]


def strong_blocks(n, src, dst) -> list:
    """Per vertex, its strong component by definition: the vertices it reaches and that reach it."""
    r = reached(n, src, dst)
    return [frozenset(u for u in r[v] if v in r[u]) for v in range(n)]


def same_partition(label, blocks):
    """Do the labels group the vertices exactly as ``blocks`` (vertex -> block key)?"""
    pairs = {(int(a), b) for a, b in zip(label, blocks)}
    return len(pairs) == len(set(label)) == len(set(blocks))


graphs = st.integers(1, 40).flatmap(lambda n: st.tuples(
    st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=4 * n)))


@settings(max_examples=200, deadline=None)
@given(graphs)
def test_strong_components_are_mutual_reachability(graph):
    n, edges = graph
    src, dst = [a for a, _ in edges], [b for _, b in edges]
    count, label = strong_components(n, src, dst)
    blocks = strong_blocks(n, src, dst)
    assert count == len(set(blocks)) and same_partition(label, blocks)


@settings(max_examples=100, deadline=None)
@given(graphs)
def test_components_are_undirected_reachability(graph):
    n, edges = graph
    src, dst = [a for a, _ in edges], [b for _, b in edges]
    count, label = components(n, src, dst)
    blocks = [frozenset(r) for r in reached(n, src + dst, dst + src)]
    assert count == len(set(blocks)) and same_partition(label, blocks)


def test_the_graph_that_looped():
    """default_rng(1)'s first graph of 51 vertices and 171 edges, drawn as the speed work's
    test drew them: it made scipy's strong components loop (before the canonical form)."""
    rng = np.random.default_rng(1)
    for _ in range(500):
        n = int(rng.integers(1, 60))
        m = int(rng.integers(0, 4 * n + 1))
        src, dst = rng.integers(0, n, m), rng.integers(0, n, m)
        if (n, m) == (51, 171):
            break
    count, label = strong_components(n, src, dst)
    blocks = strong_blocks(n, src.tolist(), dst.tolist())
    assert count == len(set(blocks)) == 9 and same_partition(label, blocks)
