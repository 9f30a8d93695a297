"""The quasi-static drop model (analyzer/gaussmap.py, analyzer/drop.py): closed forms,
invariants, trimesh's own solid-angle figure, and sampling checks against an independent
event-by-event simulation of the same model (tests/rolling.py)."""
import bisect
import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings

from analyzer import analyze_part
from analyzer.drop import _crossed_pieces, basin_areas, drop, solid_angle
from analyzer.gaussmap import ROLL, drop_points, gauss_map, settle_map
from analyzer.shapes import box, convex_mesh, prism, random_polytope
from parts import random_parts
from rolling import Roller


def _drop(plan):
    return drop(plan.faces, plan.com, plan.transitions.stable)


def _lhuilier(a, b, c) -> float:
    """Spherical triangle area from its side lengths (L'Huilier), independent of the code's
    vector formula."""
    ab, bc, ca = (math.acos(np.clip(x @ y, -1, 1)) for x, y in ((a, b), (b, c), (c, a)))
    s = (ab + bc + ca) / 2
    return 4 * math.atan(math.sqrt(max(math.tan(s / 2) * math.tan((s - ab) / 2) * math.tan((s - bc) / 2)
                                       * math.tan((s - ca) / 2), 0.0)))


def test_cube_drops_on_each_face_with_one_sixth():
    d, _ = _drop(analyze_part(box(1, 1, 1)))
    assert np.allclose(d.probability, 1 / 6, atol=1e-12)
    assert np.allclose(d.solid_angle, 1 / 6, atol=1e-12)


@pytest.mark.parametrize("extents", [(2, 1, 1), (3, 2, 0.5), (1, 1, 4)])
def test_box_faces_get_their_solid_angle_from_the_centre(extents):
    """For a box every separatrix is the plane through the centre and an edge, so a face's
    basin is the cone over it: 4 asin(ab / sqrt((a^2 + 4d^2)(b^2 + 4d^2))) / (4 pi) for an
    a x b face at distance d."""
    plan = analyze_part(box(*extents))
    d, _ = _drop(plan)
    for i in range(6):
        n = plan.faces.normals[i]
        a, b = (e for e, c in zip(extents, np.abs(n)) if c < 0.5)
        dist = [e for e, c in zip(extents, np.abs(n)) if c > 0.5][0] / 2
        omega = 4 * math.asin(a * b / math.sqrt((a * a + 4 * dist * dist) * (b * b + 4 * dist * dist)))
        assert d.probability[i] == pytest.approx(omega / (4 * math.pi), abs=1e-12)


@pytest.mark.parametrize("sides, height", [(3, 0.5), (6, 0.8), (6, 3.0), (12, 0.3)])
def test_regular_prism_caps(sides, height):
    """A regular prism (COM at its centre): every edge is rolled about with its saddle
    inside, and each vertex region holds its apex, so a cap's basin is made of the
    triangles (apex of a cap vertex, saddle of a cap edge beside it, pole): P(cap) =
    sides * 2 * T / (4 pi), the sides sharing the rest equally."""
    plan = analyze_part(prism(sides, 1.0, height))
    d, _ = _drop(plan)
    pole = np.array([0.0, 0.0, 1.0])
    apothem = math.cos(math.pi / sides)
    vertex = np.array([1.0, 0.0, height / 2])
    mid = math.pi / sides  # the cap edge from vertex 0 to vertex 1, its saddle towards its midpoint
    saddle = np.array([apothem * math.cos(mid), apothem * math.sin(mid), height / 2])
    area = _lhuilier(vertex / np.linalg.norm(vertex), saddle / np.linalg.norm(saddle), pole)
    cap = sides * 2 * area / (4 * math.pi)
    top = int(np.argmax(plan.faces.normals[:, 2]))
    bottom = int(np.argmin(plan.faces.normals[:, 2]))
    assert d.probability[top] == pytest.approx(cap, abs=1e-12)
    assert d.probability[bottom] == pytest.approx(cap, abs=1e-12)
    sides_p = np.delete(d.probability, [top, bottom])
    assert np.allclose(sides_p, (1 - 2 * cap) / sides, atol=1e-12)


@pytest.mark.parametrize("shape", ["tetrahedron", "octahedron"])
def test_regular_polyhedra_are_uniform(shape):
    pts = {"tetrahedron": [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)],
           "octahedron": [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]}[shape]
    d, _ = _drop(analyze_part(convex_mesh(pts)))
    assert np.allclose(d.probability, 1 / len(d.probability), atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(random_parts(min_points=5, max_points=16))
def test_probabilities_sum_to_one_and_sit_on_resting_faces(part):
    pts, com = part
    plan = analyze_part(pts, com=com)
    d, _ = _drop(plan)
    assert d.probability.sum() == pytest.approx(1.0, abs=1e-12)
    assert d.solid_angle.sum() == pytest.approx(1.0, abs=1e-12)
    stable = plan.transitions.stable
    assert np.all(d.probability >= 0) and np.all(d.probability[~stable] == 0)
    assert np.all(d.probability[stable] > 0)  # a stable face holds a neighbourhood of its normal
    assert np.all(stable[d.settles_on]) and np.all(d.settles_on[stable] == np.flatnonzero(stable))


def test_rotation_and_scale_do_not_change_the_distribution():
    rng = np.random.default_rng(3)
    pts = random_polytope(rng, 12)
    com = 0.7 * pts.mean(axis=0) + 0.3 * pts[0]
    base = analyze_part(pts, com=com)
    d0, _ = _drop(base)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    moved = analyze_part(pts @ q.T * 7.0 + 3.0, com=com @ q.T * 7.0 + 3.0)
    d1, _ = _drop(moved)
    # Match the faces by their normals.
    match = np.argmax((base.faces.normals @ q.T) @ moved.faces.normals.T, axis=1)
    assert np.allclose(d1.probability[match], d0.probability, atol=1e-12)


def test_solid_angle_is_trimeshs_compute_stable_poses():
    for seed in range(3):
        rng = np.random.default_rng(seed)
        pts = random_polytope(rng, 12)
        com = 0.5 * pts.mean(axis=0) + 0.5 * rng.dirichlet(np.ones(12)) @ pts
        mesh = trimesh.convex.convex_hull(pts)
        plan = analyze_part(mesh, com=com)
        ours = solid_angle(plan.faces, plan.com, plan.transitions.stable)
        transforms, probs = trimesh.poses.compute_stable_poses(mesh, center_mass=com)
        got = np.zeros(plan.faces.n)
        for tf, p in zip(transforms, probs):
            got[int(np.argmax(plan.faces.normals @ -tf[2, :3]))] += p
        assert np.allclose(ours, got, atol=1e-12)


def _sampling_parts():
    out = []
    for seed in (11, 12, 13):
        rng = np.random.default_rng(seed)
        pts = random_polytope(rng, 14) * rng.uniform(0.3, 2.0, size=3)
        w = rng.dirichlet(np.ones(14))
        out.append((f"random {seed}", pts, 0.5 * pts.mean(axis=0) + 0.5 * (w @ pts)))
    return out


@pytest.mark.parametrize("name, pts, com", _sampling_parts())
def test_flow_tracer_agrees_with_an_event_simulation(name, pts, com):
    """The Gauss-map tracer and tests/rolling.py's event-by-event simulation end every drop
    on the same face."""
    plan = analyze_part(pts, com=com)
    d, gm = _drop(plan)
    roller = Roller(np.vstack(plan.faces.polygons), plan.com, plan.faces.normals)
    rng = np.random.default_rng(0)
    u = rng.normal(size=(150, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    assert drop_points(gm, d.settles_on, u).tolist() == [roller.settle(x) for x in u]
    assert list(d.settles_on) == [roller.settle(n) for n in plan.faces.normals]


def _within_4_sigma(counts, p):
    n = counts.sum()
    sigma = np.sqrt(np.maximum(p * (1 - p), 1e-12) / n)
    return np.abs(counts / n - p) <= 4 * sigma


@pytest.mark.parametrize("name, pts, com", _sampling_parts())
def test_exact_basins_match_sampled_drops(name, pts, com):
    plan = analyze_part(pts, com=com)
    d, gm = _drop(plan)
    rng = np.random.default_rng(1)
    u = rng.normal(size=(40000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    counts = np.bincount(drop_points(gm, d.settles_on, u), minlength=plan.faces.n)
    assert np.all(_within_4_sigma(counts, d.probability))


@pytest.mark.parametrize("mesh", ["featuretype.STL", "angle_block.STL", "plate_holes.STL"])
def test_exact_basins_match_sampled_drops_on_real_meshes(real_meshes, mesh):
    plan = analyze_part(real_meshes / mesh)
    d, gm = _drop(plan)
    rng = np.random.default_rng(2)
    u = rng.normal(size=(40000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    ends = drop_points(gm, d.settles_on, u)
    assert np.all(_within_4_sigma(np.bincount(ends, minlength=plan.faces.n), d.probability))
    # And the independent simulation on a few hundred of the same drops.
    roller = Roller(np.vstack(plan.faces.polygons), plan.com, plan.faces.normals)
    assert ends[:200].tolist() == [roller.settle(x) for x in u[:200]]


def _reference_crossed_pieces(gm, settle):
    """The crossed edges' rows as drop.py first computed them (every region's whole ring,
    in Python lists, an angle per point): the reference ``_crossed_pieces`` must match bit
    for bit."""
    apex, e1s, e2s, nrm = gm.apex.tolist(), gm.e1.tolist(), gm.e2.tolist(), gm.normals.tolist()
    ptr, rface, redge = gm.ring_ptr.tolist(), gm.ring_face.tolist(), gm.ring_edge.tolist()
    ang = np.arctan2(gm.ring_x[:, 1], gm.ring_x[:, 0]).tolist()
    kind, verts, efaces = gm.kind.tolist(), gm.edge_verts.tolist(), gm.edge_faces.tolist()
    to_second, saddle, settle_l = gm.to_second.tolist(), gm.saddle.tolist(), settle.tolist()
    cross = lambda a, b: [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    dot = lambda a, b: a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    def on_arc(w, e1, e2, phi, p, q):
        c, s = math.cos(phi), math.sin(phi)
        r = [c * e1[k] + s * e2[k] for k in range(3)]
        y = cross(cross(w, r), cross(p, q))
        norm = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])
        sign = 1.0 if dot(y, r) > 0 else -1.0
        return [sign * y[k] / norm for k in range(3)]

    pieces = {}
    rows = ([], [], [], [], [])

    def known(e):
        if e in pieces:
            return pieces[e]
        i, j = efaces[e]
        if to_second[e] < 0:
            return [nrm[i], saddle[e], nrm[j]], [settle_l[i], settle_l[j]]
        return [nrm[i], nrm[j]], [settle_l[j] if to_second[e] else settle_l[i]]

    dist = np.linalg.norm(gm.vertices - gm.com, axis=1)
    crossed = np.flatnonzero(gm.kind != ROLL)
    near = gm.edge_verts[crossed, gm.kind[crossed] - 1]
    for a in sorted(set(near.tolist()), key=lambda v: (dist[v], v)):
        w, e1, e2 = apex[a], e1s[a], e2s[a]
        lo, hi = ptr[a], ptr[a + 1]
        k = hi - lo
        starts, fates, entry = [], [], []
        for t in range(lo, hi):
            e = redge[t]
            if kind[e] != ROLL and verts[e][kind[e] - 1] == a:
                entry.append((e, t))
                continue
            pts, fs = known(e)
            angles = [math.atan2(dot(x, e2), dot(x, e1)) for x in pts]
            for m, f in enumerate(fs):
                starts.append(min(angles[m], angles[m + 1]))
                fates.append(f)
        order = sorted(range(len(starts)), key=starts.__getitem__)
        starts = [starts[m] for m in order]
        fates = [fates[m] for m in order]
        change = [starts[m] for m in range(1, len(starts)) if fates[m] != fates[m - 1]]
        for e, t in entry:
            i, j = efaces[e]
            ap, aq = ang[t], ang[lo + (t - lo + 1) % k]
            if rface[t] != i:
                ap, aq = aq, ap
            p, q = nrm[i], nrm[j]
            lo_a, hi_a = min(ap, aq), max(ap, aq)
            cuts = [c for c in change if lo_a < c < hi_a]
            if aq < ap:
                cuts.reverse()
            angles = [ap] + cuts + [aq]
            pts = [p] + [on_arc(w, e1, e2, c, p, q) for c in cuts] + [q]
            fs = []
            for m in range(len(pts) - 1):
                mid = 0.5 * (angles[m] + angles[m + 1])
                idx = min(max(bisect.bisect_right(starts, mid) - 1, 0), len(starts) - 1)
                fs.append(fates[idx])
            pieces[e] = (pts, fs)
            far = verts[e][2 - kind[e]]
            for m, f in enumerate(fs):
                for region, sign in ((far, 1.0), (a, -1.0)):
                    rows[0].append(region)
                    rows[1].append(pts[m])
                    rows[2].append(pts[m + 1])
                    rows[3].append(sign)
                    rows[4].append(f)
    return tuple(np.asarray(r) for r in rows)


def _assert_rows_match_the_reference(plan):
    gm = gauss_map(plan.faces, plan.com)
    settle = settle_map(plan.faces, gm, plan.transitions.stable)
    want = _reference_crossed_pieces(gm, settle)
    got = _crossed_pieces(gm, settle)
    assert len(want[0]), "no crossed edge: nothing compared"
    for w, g in zip(want, got):
        assert g.dtype == w.dtype and g.shape == w.shape and g.tobytes() == w.tobytes()
    basin_areas(gm, settle)  # and the rows' sum runs


@pytest.mark.parametrize("mesh", ["busted.STL", "idler_riser.STL", "featuretype.STL", "fuze.obj", "angle_block.STL", "plate_holes.STL"])
def test_crossed_pieces_match_the_reference_on_real_meshes(real_meshes, mesh):
    """Bit for bit: the regions whose far boundary has one fate skip the angles."""
    _assert_rows_match_the_reference(analyze_part(real_meshes / mesh))


def test_crossed_pieces_match_the_reference_on_a_large_random_polytope():
    rng = np.random.default_rng(0)
    pts = random_polytope(rng, 400)
    _assert_rows_match_the_reference(analyze_part(pts, com=0.6 * pts.mean(axis=0) + 0.4 * pts[0]))


@settings(max_examples=40, deadline=None)
@given(random_parts(min_points=8, max_points=40))
def test_crossed_pieces_match_the_reference_on_random_parts(part):
    pts, com = part
    plan = analyze_part(pts, com=com)
    gm = gauss_map(plan.faces, plan.com)
    if np.any(gm.kind != ROLL):
        _assert_rows_match_the_reference(plan)
