"""The part's symmetry group (analyzer/symmetry.py): known groups, invariance under rigid
motions and float32 round trips, the tolerance, and the property that makes poses sound:
relabelling faces by a detected rotation leaves the planner's transitions and classes
unchanged."""
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from analyzer import PlanParams, analyze_part
from analyzer.shapes import Coin, box, convex_mesh, extrude, hex_nut, prism, profile_prism, random_polytope
from analyzer.symmetry import rotation_axes

TETRAHEDRON = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
L_PROFILE = [(0, 0), (2, 0), (2, 0.4), (0.4, 0.4), (0.4, 1.5), (0, 1.5)]  # legs 2 and 1.5: no symmetry in plane


def holed_box(x, y, z, radius, at, segments=32):
    """A box x by y by z with a round through-hole of ``radius`` along z at ``at`` = (x, y)
    (from its middle): its hull is the box's, the hole moves only its centre of mass."""
    t = 2 * np.pi * np.arange(segments) / segments
    hole = np.asarray(at) + radius * np.c_[np.cos(t), np.sin(t)]
    return profile_prism([(-x / 2, -y / 2), (x / 2, -y / 2), (x / 2, y / 2), (-x / 2, y / 2)], [hole], z)


def twisted_prism(sides: int = 6, twist_deg: float = 20.0) -> np.ndarray:
    """A prism whose top polygon is turned by ``twist_deg`` against the bottom: its
    rotations are the dihedral group D_sides, and it has no mirror symmetry (chiral)."""
    t = 2 * np.pi * np.arange(sides) / sides
    u = t + np.radians(twist_deg)
    return np.vstack([np.c_[np.cos(t), np.sin(t), np.full(sides, -0.5)],
                      np.c_[np.cos(u), np.sin(u), np.full(sides, 0.5)]])


#: name: (mesh or points, centre of mass override, group order, sorted pose sizes, mirror).
#: Orders from the parts' design: a box with three different sides D2, a square bar D4, an
#: n-gon prism Dn, a cube O (24), a regular tetrahedron T (12), the paper's coin C24 (its
#: centre of mass below the middle), an extrusion of an asymmetric profile the identity.
CASES = {
    "brick": (box(2, 1, 0.5), None, 4, [2, 2, 2], True),
    "square bar": (box(3, 0.5, 0.5), None, 8, [2, 4], True),
    "hexagonal prism": (prism(6, 1.0, 0.8), None, 12, [2, 6], True),
    "octagonal prism": (prism(8, 1.0, 2.0), None, 16, [2, 8], True),
    "cube": (box(1, 1, 1), None, 24, [6], True),
    "regular tetrahedron": (convex_mesh(TETRAHEDRON), None, 12, [4], True),
    "centred coin": (Coin().mesh(), None, 48, [2, 24], True),
    "paper's coin": (Coin().mesh(), Coin().com, 24, [1, 1, 24], True),
    "cylinder_64": (prism(64, 0.5, 1.5), None, 128, [2, 64], True),
    "hex nut": (hex_nut(1.0, 0.5, 0.4), None, 12, [2, 6], True),
    "L-bracket": (extrude(L_PROFILE, 1.0, kernel=(0.2, 0.2)), None, 1, [1] * 5, True),
    "brick with a hole near one corner": (holed_box(2, 1, 0.5, 0.1, (0.6, 0.2)), None, 1, [1] * 6, True),
    "twisted prism": (convex_mesh(twisted_prism()), None, 12, [2, 12], False),  # sides: 12 triangles
    "random pebble": (convex_mesh(random_polytope(np.random.default_rng(7), 14)), None, 1, None, False),
}


def plan_of(case, transform=None):
    mesh, com, *_ = CASES[case]
    if transform is not None:
        mesh = mesh.copy()
        mesh.vertices = transform(np.asarray(mesh.vertices))
        com = None if com is None else transform(np.asarray([com]))[0]
    return analyze_part(mesh, com=com)


def pose_sets(plan, mapping=None):
    """The poses as sets of faces (renamed by ``mapping`` if given)."""
    mp = np.arange(plan.faces.n) if mapping is None else mapping
    return {frozenset(mp[list(m)].tolist()) for m in plan.poses.members}


@pytest.mark.parametrize("case", sorted(CASES))
def test_known_groups(case):
    *_, order, sizes, mirror = CASES[case]
    plan = plan_of(case)
    sym = plan.poses.symmetry
    assert sym.order == order and sym.mirror is mirror
    if sizes is not None:
        assert sorted(len(m) for m in plan.poses.members) == sizes
    n = plan.faces.normals
    assert np.allclose(sym.rotations[0], np.eye(3)) and (sym.perms[0] == np.arange(plan.faces.n)).all()
    for r, p in zip(sym.rotations, sym.perms):
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(r), 1.0)
        assert np.allclose(n @ r.T, n[p], atol=1e-6)  # R n_i = n_perm[i]
    perms = {p.tobytes() for p in sym.perms}
    assert len(perms) == order and all(p[q].tobytes() in perms for p in sym.perms for q in sym.perms[:8])
    if mirror:
        m = sym.mirror_matrix
        assert np.isclose(np.linalg.det(m), -1.0) and np.allclose(n @ m.T, n[sym.mirror_perm], atol=1e-6)


def face_map(a, b, rot):
    """For each face of plan a, the face of plan b with the rotated normal."""
    sim = (a.faces.normals @ rot.T) @ b.faces.normals.T
    assert np.all(sim.max(axis=1) > 1 - 1e-6)
    return sim.argmax(axis=1)


@pytest.mark.parametrize("case", sorted(CASES))
def test_rigid_motion_and_scale_keep_the_group_and_the_poses(case):
    rng = np.random.default_rng(abs(hash(case)) % 2**32)
    rot = Rotation.random(random_state=rng)
    scale, shift = rng.uniform(0.01, 100), rng.normal(size=3) * 50
    a = plan_of(case)
    b = plan_of(case, lambda x: scale * rot.apply(x) + shift)
    assert b.poses.symmetry.order == a.poses.symmetry.order and b.poses.symmetry.mirror == a.poses.symmetry.mirror
    assert pose_sets(a, face_map(a, b, rot.as_matrix())) == pose_sets(b)
    # The rotations themselves are the same, seen in the turned frame.
    q = rot.as_matrix()
    for r in a.poses.symmetry.rotations:
        assert min(np.abs(q @ r @ q.T - s).max() for s in b.poses.symmetry.rotations) < 1e-6


@pytest.mark.parametrize("case", sorted(CASES))
def test_float32_stl_round_trip(case, tmp_path):
    mesh, com, order, sizes, mirror = CASES[case]
    path = tmp_path / "part.stl"
    mesh.export(path, file_type="stl")  # binary STL: float32 coordinates
    plan = analyze_part(path, com=com)
    assert plan.poses.symmetry.order == order and plan.poses.symmetry.mirror is mirror
    assert pose_sets(plan) == pose_sets(plan_of(case))


def test_a_hole_near_one_end_breaks_the_symmetry_beyond_the_tolerance():
    # Through the thickness at x = 0.6: only the half-turn about the x axis survives, the
    # two ends become poses of their own.
    plan = analyze_part(holed_box(2, 1, 0.5, 0.1, (0.6, 0.0)))
    assert plan.poses.symmetry.order == 2
    ends = [f for f in range(6) if abs(plan.faces.normals[f, 0]) > 0.9]
    assert sorted(len(m) for m in plan.poses.members) == [1, 1, 2, 2]
    assert all(plan.poses.members[plan.poses.pose_of[f]] == (f,) for f in ends)
    # A pin-prick moves the centre of mass by about 1e-5 of the size: within the default
    # tolerance the brick keeps its group; a tighter tolerance sees the hole.
    tiny = holed_box(2, 1, 0.5, 0.005, (0.6, 0.2))
    shift = np.linalg.norm(tiny.center_mass - [0, 0, 0.25]) / np.linalg.norm([2, 1, 0.5])
    assert 1e-6 < shift < 1e-4
    assert analyze_part(tiny).poses.symmetry.order == 4
    assert analyze_part(tiny, params=PlanParams(symmetry_tol=shift / 10)).poses.symmetry.order == 1


def test_the_group_follows_the_centre_of_mass():
    # The same hull, the centre of mass moved off the middle along z, then along x too.
    mesh = box(1, 1, 1)
    assert analyze_part(mesh, com=(0, 0, -0.1)).poses.symmetry.order == 4  # the 4-fold axis through it
    assert analyze_part(mesh, com=(0.1, 0, -0.1)).poses.symmetry.order == 2  # on an edge-to-edge 2-fold axis
    assert analyze_part(mesh, com=(0.1, 0.05, -0.1)).poses.symmetry.order == 1


def test_rotation_axes():
    folds = lambda case: sorted(k for _, k in rotation_axes(plan_of(case).poses.symmetry.rotations))  # noqa: E731
    assert folds("cube") == [2] * 6 + [3] * 4 + [4] * 3
    assert folds("regular tetrahedron") == [2] * 3 + [3] * 4
    assert folds("cylinder_64") == [2] * 64 + [64]
    assert folds("paper's coin") == [24] and folds("brick") == [2, 2, 2]
    (axis, k), = rotation_axes(plan_of("paper's coin").poses.symmetry.rotations)
    assert np.allclose(axis, [0, 0, 1])


def test_real_meshes(real_meshes):
    """CAD meshes (float32 STL): every rotation found maps the hull's corners onto corners
    and fixes the centre of mass; parts of known design get their group."""
    for name in ("20mm-xyz-cube.stl", "round.stl", "plate_holes.STL", "featuretype.STL", "busted.STL"):
        plan = analyze_part(real_meshes / name)
        sym, c = plan.poses.symmetry, plan.com
        corners = np.unique(np.vstack(plan.faces.polygons), axis=0)
        for r in sym.rotations:
            moved = (corners - c) @ r.T + c
            gap = np.linalg.norm(moved[:, None] - corners[None], axis=2).min(axis=1)
            assert gap.max() < 1e-3 * plan.faces.size, name
    # round.stl is a 36-gon prism (38 hull faces): D36 once its centre of mass is the
    # hull's middle; the 20 mm cube's engraved letters move its centre of mass, without
    # them (centre given) it is a cube.
    for name, faces, order in (("round.stl", 38, 72), ("20mm-xyz-cube.stl", 6, 24)):
        mesh_plan = analyze_part(real_meshes / name)
        middle = mesh_plan.faces.volume_centroid()
        plan = analyze_part(real_meshes / name, com=middle)
        assert plan.faces.n == faces and plan.poses.symmetry.order == order


# -- the property behind poses --------------------------------------------------------

def _closure(gens) -> list:
    """The matrix group generated by ``gens``."""
    group = [np.eye(3)]
    frontier = list(group)
    while frontier:
        new = []
        for g in frontier:
            for s in gens:
                h = s @ g
                if not any(np.allclose(h, k, atol=1e-9) for k in group):
                    group.append(h)
                    new.append(h)
        frontier = new
    return group


def _turn(axis, deg):
    return Rotation.from_rotvec(np.radians(deg) * np.asarray(axis, dtype=float) / np.linalg.norm(axis)).as_matrix()


GROUPS = {
    **{f"C{k}": [_turn([0, 0, 1], 360 / k)] for k in (2, 3, 5)},
    **{f"D{k}": [_turn([0, 0, 1], 360 / k), _turn([1, 0, 0], 180)] for k in (2, 3, 4)},
    "T": [_turn([1, 1, 1], 120), _turn([0, 0, 1], 180)],
    "O": [_turn([0, 0, 1], 90), _turn([1, 0, 0], 90)],
}


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@example("D4", 123, "physical")  # qhull's merged planes had made its faces 2e-5 rad asymmetric (hull.py)
@example("D3", 717, "physical")  # a candidate verified as an element already in the group (an empty closure)
@given(st.sampled_from(sorted(GROUPS)), st.integers(0, 2**32 - 1), st.sampled_from(["physical", "paper"]))
def test_relabelling_by_a_detected_rotation_keeps_transitions_and_classes(name, seed, model):
    rng = np.random.default_rng(seed)
    group = _closure(GROUPS[name])
    turn = Rotation.random(random_state=rng).as_matrix()
    seedpts = random_polytope(rng, int(rng.integers(3, 6))) + rng.normal(scale=0.3, size=3)
    pts = np.vstack([seedpts @ (turn @ g @ turn.T).T for g in group])
    plan = analyze_part(pts, params=PlanParams(model=model))  # the hull's centre of mass: fixed by the group
    sym = plan.poses.symmetry
    # The group the part was built with is among the rotations found (in its turned frame).
    found = [np.round(r, 6) for r in sym.rotations]
    for g in group:
        assert any(np.allclose(turn @ g @ turn.T, r, atol=1e-5) for r in found)
    assert sym.order % len(group) == 0
    t = plan.transitions
    angle = {(s, d): x for s, d, x in zip(t.src.tolist(), t.dst.tolist(), t.angle.tolist())}
    for perm in sym.perms:
        for (s, d), x in angle.items():
            y = angle[int(perm[s]), int(perm[d])]
            assert (np.isneginf(x) and np.isneginf(y)) or abs(x - y) < 1e-9
        for classes in plan.hierarchy.classes:
            assert {tuple(sorted(perm[list(c)].tolist())) for c in classes} == set(classes)
    assert set(plan.hierarchy.resting.nonzero()[0].tolist()) == {f for m in plan.poses.members for f in m}


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(1e-4, 0.3))
def test_misfit_bounds_every_corner_distance(seed, turn):
    """The check's bound (``_Geometry.misfit``) is never below the true distance from a
    moved face's corners to its image's plane, for maps near and far from a symmetry."""
    from analyzer.symmetry import _Geometry
    rng = np.random.default_rng(seed)
    plan = analyze_part(random_polytope(rng, 20))
    f, c = plan.faces, plan.com
    geo = _Geometry(f, c, 1e-4)
    R = Rotation.from_rotvec(turn * Rotation.random(random_state=seed % 2**31).as_rotvec()).as_matrix()
    j = rng.permutation(f.n)
    gap = np.linalg.norm(f.normals @ R.T - f.normals[j], axis=1)
    bound = geo.misfit(np.arange(f.n), j, gap)
    for i in range(f.n):
        moved = (f.polygons[i] - c) @ R.T
        true = np.abs(moved @ f.normals[j[i]] - geo.height[j[i]]).max()
        assert true <= bound[i] * (1 + 1e-9) + 1e-12


def test_a_capsule_whose_pole_caps_merged_unevenly_keeps_its_group(tmp_path):
    """trimesh's 38-segment capsule subdivided three times (185k triangles, float32 STL):
    qhull merges each pole-fan sliver into the triangle on one side or the other, so a
    pole face and its image differ by a sliver (normals 1.5e-3 rad apart) while every
    corner stays within 1e-5 of the size of the image's plane.  The farthest-corner bound
    rejected every rotation (order 1); D38 is order 76."""
    import trimesh
    mesh = trimesh.creation.capsule(height=1, radius=0.5, count=[38, 38])
    for _ in range(3):
        mesh = mesh.subdivide()
    path = tmp_path / "capsule.stl"
    mesh.export(path)
    assert analyze_part(path).poses.symmetry.order == 76


@pytest.mark.parametrize("name", ["20mm-xyz-cube.stl", "tube.obj", "not_convex.obj", "angle_block.STL"])
def test_remembered_fits_find_the_group_a_fresh_fit_finds(name, monkeypatch):
    """The search remembers each permutation's fit and stops a closure at an element known
    to fail (the xyz cube's four failing generators share one closure); fitting every
    closure afresh finds the same group, bit for bit."""
    from pathlib import Path

    from analyzer import symmetry

    mesh = Path(__file__).parent / "meshes" / name
    plan = analyze_part(mesh)
    found = symmetry.symmetry_group(plan.faces, plan.com)

    def afresh(self, keys, perms):
        batch = np.array(perms)
        rots = self.fit(batch)
        return list(rots), self.error(rots, batch)

    monkeypatch.setattr(symmetry._Geometry, "checked", afresh)
    monkeypatch.setattr(symmetry._Geometry, "failed", lambda self, key: False)
    fresh = symmetry.symmetry_group(plan.faces, plan.com)
    assert np.array_equal(found.perms, fresh.perms)
    assert np.array_equal(found.rotations.view(np.uint64), fresh.rotations.view(np.uint64))
    assert (found.mirror_perm is None) == (fresh.mirror_perm is None)
