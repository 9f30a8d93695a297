"""Fast paths that cut a part's fixed per-call costs, each checked bit for bit against the
general path it stands in for."""
import numpy as np
import pytest
from scipy.sparse.csgraph import connected_components

import analyzer.digraph as digraph


def _graphs(seed: int, count: int):
    """Random digraphs of 0-60 vertices with repeated edges and self-loops."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(0, 61))
        m = int(rng.integers(0, 4 * n + 1)) if n else 0
        yield n, rng.integers(0, max(n, 1), m), rng.integers(0, max(n, 1), m)


@pytest.mark.skipif(digraph._connected_components_directed is None, reason="this scipy lacks the routine")
def test_strong_components_on_csr_arrays_match_scipys_public_function():
    """scipy's search called on the CSR arrays gives what ``connected_components`` gives on
    the matrix ``adjacency`` builds: the same count, labels and label type."""
    for n, src, dst in _graphs(0, 400):
        count, labels = digraph.strong_components(n, src, dst)
        want_count, want = connected_components(digraph.adjacency(n, src, dst), directed=True, connection="strong")
        assert count == want_count and type(count) is type(want_count)
        assert labels.dtype == want.dtype and np.array_equal(labels, want)


@pytest.mark.skipif(digraph._breadth_first_directed is None, reason="this scipy lacks the routine")
def test_reached_on_csr_arrays_matches_scipys_breadth_first_order(monkeypatch):
    """digraph.reached with scipy's search called on the CSR arrays against the public
    breadth_first_order on the matrix, from random start sets (empty ones too)."""
    rng = np.random.default_rng(2)
    cases = []
    for n, src, dst in _graphs(2, 300):
        start = rng.choice(n, size=int(rng.integers(0, min(n, 5) + 1)), replace=False) if n else np.zeros(0, int)
        cases.append((n, src, dst, start, digraph.reached(n, src, dst, start)))
    monkeypatch.setattr(digraph, "_breadth_first_directed", None)
    for n, src, dst, start, fast in cases:
        want = digraph.reached(n, src, dst, start)
        assert fast.dtype == want.dtype == bool and np.array_equal(fast, want)
        assert want[start].all()


def test_adjacency_is_canonical():
    """The CSR arrays: rows' columns sorted and distinct, row starts as a search of the
    sorted rows finds them (the construction before the fast path)."""
    for n, src, dst in _graphs(1, 200):
        graph = digraph.adjacency(n, src, dst)
        key = np.unique(np.asarray(src, dtype=np.int64) * n + np.asarray(dst, dtype=np.int64))
        rows, cols = (key // n, key % n) if n else (key, key)
        assert graph.indptr.dtype == graph.indices.dtype == np.int32
        assert np.array_equal(graph.indptr, np.searchsorted(rows, np.arange(n + 1)))
        assert np.array_equal(graph.indices, cols)


def _clean_arrays(path):
    """(vertices, faces, warnings) of a loaded mesh, bit for bit."""
    from analyzer.meshio import load_mesh
    mesh = load_mesh(path)
    return np.asarray(mesh.vertices).copy(), np.asarray(mesh.faces).copy(), list(mesh.metadata["warnings"])


def test_loader_skips_the_second_merge_only_when_snapping_changed_nothing(monkeypatch):
    """meshio._clean merges the vertices again only after ``_snap`` chained some values:
    forcing the merge (a snap that always hands back a copy) gives the same mesh, on files
    with and without values to chain."""
    from pathlib import Path

    import analyzer.meshio as meshio
    meshes = Path(__file__).parent / "meshes"
    paths = [meshes / name for name in ("20mm-xyz-cube.stl", "not_convex.obj", "plate_holes.STL",
                                        "angle_block.STL", "octagonal_pocket.stl", "round.stl")]
    fast = [_clean_arrays(p) for p in paths]
    snap = meshio._snap
    monkeypatch.setattr(meshio, "_snap", lambda vertices, tol: snap(vertices, tol).copy())
    for path, (v, f, w), (v2, f2, w2) in zip(paths, fast, [_clean_arrays(p) for p in paths]):
        assert np.array_equal(v.view(np.uint64), v2.view(np.uint64)) and np.array_equal(f, f2) and w == w2, path


def test_edge_geometry_reused_only_for_the_same_hull_and_centre_of_mass():
    """angles.edge_geometry hands back its last result for a hull only when asked again
    with the same centre of mass: equal bit for bit to a fresh computation, and a new one
    for another centre of mass or another hull."""
    import analyzer.angles as angles
    from analyzer.hull import hull_faces
    from analyzer.shapes import box

    def fresh(faces, com):
        angles._LAST_GEOMETRY.pop(faces, None)
        return angles.edge_geometry(faces, com)

    def same(g, h):
        return all(np.array_equal(getattr(g, k), getattr(h, k)) for k in
                   ("src", "dst", "height", "s_line", "inward", "nearest", "s_seg"))

    faces = hull_faces(box(3, 2, 1).vertices)
    other = hull_faces(box(3, 2, 1).vertices * 1.5)
    for com in ([0.1, 0.0, -0.05], [0.0, 0.2, 0.1], [0.1, 0.0, -0.05]):
        first = angles.edge_geometry(faces, np.array(com))
        assert angles.edge_geometry(faces, np.array(com)) is first
        assert same(first, fresh(faces, np.array(com)))
        assert not same(angles.edge_geometry(other, np.array(com)), first)
    moved = angles.edge_geometry(faces, np.array([0.1, 0.0, -0.04]))
    assert not np.array_equal(moved.height, fresh(faces, np.array([0.1, 0.0, -0.05])).height)


def test_small_stl_read_in_one_go_matches_the_header_then_triangles_read(monkeypatch):
    """meshio._read_stl reads a small file whole (one open): the same vertices and faces as
    reading its header and then its triangles from the file, for binary and ASCII STL."""
    from pathlib import Path

    import analyzer.meshio as meshio
    meshes = Path(__file__).parent / "meshes"
    paths = sorted(p for p in meshes.iterdir() if p.suffix.lower() == ".stl" and p.stat().st_size > 0)
    read = lambda p: meshio._read_stl(p, p.stat().st_size, meshio.MAX_TRIANGLES)  # noqa: E731
    whole = [read(p) for p in paths]
    monkeypatch.setattr(meshio, "SMALL_FILE", 0)
    for path, (v, f) in zip(paths, whole):
        v2, f2 = read(path)
        assert np.array_equal(v.view(np.uint64), v2.view(np.uint64)) and np.array_equal(f, f2), path


def test_one_maximum_tells_non_finite_and_out_of_range_coordinates():
    """The loader's and the hull's single |x| maximum refuse NaN and infinite coordinates
    as such, and finite ones beyond MAX_COORD as out of range."""
    from analyzer.errors import GeometryError
    from analyzer.hull import MAX_COORD, hull_faces

    cube = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
    for bad, message in ((np.nan, "NaN or infinite"), (np.inf, "NaN or infinite"), (-np.inf, "NaN or infinite"),
                         (MAX_COORD * 10, "out of the supported range")):
        points = cube.copy()
        points[3, 1] = bad
        with pytest.raises(GeometryError, match=message):
            hull_faces(points)
    points = cube.copy()
    points[2, 0], points[5, 2] = np.inf, np.nan
    with pytest.raises(GeometryError, match="NaN or infinite"):
        hull_faces(points)


@pytest.mark.parametrize("part", ["20mm-xyz-cube.stl", "not_convex.obj", "round.stl", "polytope-40"])
def test_symmetry_verify_reuses_checked_fits_bit_for_bit(part, monkeypatch):
    """_Geometry.verify takes a rotation's fit and error from ``checked`` when it fitted the
    permutation before: for every candidate map, the same answer (map bits, permutation)
    as a verify that fits afresh, with the memory filled by the part's whole group and
    random permutations (the cube's centre of mass makes closures fail, as in the search)."""
    from pathlib import Path

    from analyzer import analyze_part
    from analyzer.shapes import random_polytope
    from analyzer.symmetry import _Geometry, symmetry_group

    source = (random_polytope(np.random.default_rng(4), 40) if part.startswith("polytope")
              else Path(__file__).parent / "meshes" / part)
    plan = analyze_part(source)
    group = symmetry_group(plan.faces, plan.com)
    memory = _Geometry(plan.faces, plan.com, 1e-4)
    rng = np.random.default_rng(0)
    perms = list(group.perms) + [rng.permutation(memory.n) for _ in range(5)]
    a, b = memory.frame_faces()
    pairs = memory.candidate_pairs(a, b)
    # the permutations the candidates' first assignment gives, fitted as a closure would
    for pair in pairs:
        moved = memory.normals @ memory.frame_maps(a, b, [pair], True)[0].T
        perms.append(memory.assign(moved, memory.rows)[0])
    keys = [np.asarray(p, dtype=np.int64).tobytes() for p in perms]
    memory.checked(keys, [np.asarray(p, dtype=np.int64) for p in perms])
    fits = {"memory": 0, "fresh": 0}
    fit = _Geometry.fit

    def counted(self, p, proper=True):
        fits["memory" if self is memory else "fresh"] += 1
        return fit(self, p, proper)

    monkeypatch.setattr(_Geometry, "fit", counted)
    for proper in (True, False):
        for guess in memory.frame_maps(a, b, pairs, proper):
            fresh = _Geometry(plan.faces, plan.com, 1e-4)
            want, got = fresh.verify(guess, proper), memory.verify(guess, proper)
            assert (want is None) == (got is None)
            if want is not None:
                assert np.array_equal(want[0], got[0]) and np.array_equal(want[1], got[1])
    assert fits["memory"] < fits["fresh"]  # the memory was used


def test_symmetry_row_norms_are_numpys_norms_bit_for_bit():
    """symmetry._row_norms sums the squares of a length-3 axis as numpy's reduction (and
    np.linalg.norm) does, for the shapes the symmetry search uses and values of any scale,
    zeros and negative zeros among them."""
    from analyzer.symmetry import _row_norms

    rng = np.random.default_rng(5)
    for shape in [(1, 3), (7, 3), (1280, 3), (1280, 4, 3), (48, 1280, 3), (5, 64, 3)]:
        for scale in (1e-300, 1e-12, 1.0, 1e150):
            x = rng.normal(size=shape) * scale
            x[rng.random(shape) < 0.05] = 0.0
            x[rng.random(shape) < 0.05] *= -0.0
            want = np.sqrt(np.add.reduce(x * x, axis=-1))
            assert np.array_equal(_row_norms(x).view(np.uint64), want.view(np.uint64))
            assert np.array_equal(_row_norms(x), np.linalg.norm(x, axis=-1))
