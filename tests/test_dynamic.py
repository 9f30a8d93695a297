"""The dynamic model (docs/theory.md, "The dynamic model"): closed forms of its mechanics,
invariants, a Monte Carlo of itself, and its planner against a naive search."""
import math

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from scipy.spatial.transform import Rotation

from analyzer import PlanParams, analyze_part
from analyzer import dynamics as dy
from analyzer.angles import transition_angles
from analyzer.cover import to_bits
from analyzer.hull import hull_faces
from analyzer.mass import gyration
from analyzer.shapes import Coin, box, random_polytope
from analyzer.sweep import FLAT, ROLLS_AWAY, directions, wobble_table

from dynamic_reference import DynamicReference
from parts import UNLIMITED, random_parts

SETTINGS = settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def rigid(mesh, com=None, restitution=1.0):
    faces = hull_faces(np.asarray(mesh.vertices))
    c = np.asarray(mesh.center_mass if com is None else com, dtype=float)
    return faces, dy.rigid_part(faces, c, gyration(mesh, faces)[0], restitution), c


def edge(part, faces, src, normal):
    return next(d for d in range(part.k) if part.src[d] == src and faces.normals[part.dst[d]] @ normal > 0.99)


@pytest.mark.parametrize("b,h", [(0.2, 1.0), (0.5, 0.8), (0.3, 0.3)])
@pytest.mark.parametrize("e", [1.0, 0.7])
def test_rocking_block_keeps_housners_energy(b, h, e):
    """A block rocking back onto its base pivots about the other edge with
    rho'/rho = e (1 - 3/2 sin^2 alpha), alpha = atan(b/h) (Housner 1963)."""
    mesh = trimesh.creation.box(extents=(2 * b, 7.0, 2 * h))
    faces, part, _ = rigid(mesh, restitution=e)
    bottom = int(np.argmin(faces.normals[:, 2]))
    d = edge(part, faces, bottom, np.array([1.0, 0, 0]))
    motion = d + part.k  # rocking back from the +x edge onto the base
    assert faces.normals[part.dst[part.pivot[motion]]] @ [-1, 0, 0] > 0.99
    alpha = math.atan(b / h)
    assert part.keep[motion] == pytest.approx((e * (1 - 1.5 * math.sin(alpha) ** 2)) ** 2, rel=1e-9)


@SETTINGS
@given(random_parts())
def test_impacts_never_add_energy_and_pivots_lift(part_):
    pts, com = part_
    mesh = trimesh.convex.convex_hull(pts)
    faces, part, _ = rigid(mesh, com, restitution=0.9)
    ok = part.pivot >= 0
    assert np.all(part.keep[ok] <= 0.81 + 1e-12) and np.all(part.keep[~ok] == 0)
    # The pivot is an edge of the landing face.
    landing = np.concatenate([part.dst, part.src])
    assert np.all(part.src[part.pivot[ok]] == landing[ok])


def test_cube_rolls_away_at_45_degrees():
    """A cube tips at 45 deg towards an edge and at atan(sqrt 2) towards a corner; once
    tipped it rolls on (every next face is as critical): it rolls away."""
    faces, part, _ = rigid(box())
    table = wobble_table(part, range(6))
    rows = [(o, lo, hi) for f, o, lo, hi in zip(table.face, table.outcome, table.lo, table.hi) if f == 0]
    assert len(rows) == 2
    (o1, lo1, hi1), (o2, lo2, hi2) = sorted(rows)
    assert (o1, o2) == (ROLLS_AWAY, 0)
    assert lo1 == pytest.approx(math.pi / 4, abs=1e-12) and hi1 == dy.HALF_PI
    assert lo2 == FLAT and hi2 == pytest.approx(math.atan(math.sqrt(2)), abs=1e-6)


@SETTINGS
@given(random_parts(max_points=9))
def test_first_tip_tilt_is_the_physical_angle(part_):
    """Over the swept directions that leave a resting face across one edge, the lowest
    tilt at which it tips is that edge's physical transition angle, exactly (the sweep
    includes those directions).  (A wobble just above it may still end on the face: the
    face tipped onto may roll back when the table is flat again.)"""
    pts, com = part_
    mesh = trimesh.convex.convex_hull(pts)
    faces, part, c = rigid(mesh, com)
    trans = transition_angles(faces, c)
    for f in np.flatnonzero(trans.stable).tolist():
        basis, psi = directions(part, f)
        D = np.cos(psi)[:, None] * basis[0] + np.sin(psi)[:, None] * basis[1]
        t_out, exit_edge, _, _ = dy.ray(part, np.full(len(psi), f), D)
        tilt = np.arctan2(t_out, part.height[f])
        for d in np.unique(exit_edge).tolist():
            physical = trans.angle[(trans.src == f) & (trans.dst == part.dst[d])][0]
            assert tilt[exit_edge == d].min() == pytest.approx(physical, abs=1e-9)
        up = dy.rise(part, np.full(len(psi), f), D, max_stages=1)
        np.testing.assert_allclose(up.phi[np.r_[False, up.pid[1:] == up.pid[:-1]]], tilt[tilt < dy.HALF_PI])


def _wobbles(part, face, D, theta):
    """Wobbles up to theta, one per (face, direction), simulated directly."""
    up = dy.rise(part, face, D)
    # Each particle's stage holding theta: its last stage starting at or below it.
    rows = np.flatnonzero(up.phi <= theta[up.pid])
    stage = np.zeros(len(face), dtype=np.int64)
    stage[up.pid[rows]] = rows  # rows are sorted by (particle, tilt): the last one wins
    final, _ = dy.descend(part, up.face[stage], up.D[stage], up.phi[stage])
    return np.where(up.tumbled[stage], ROLLS_AWAY, final)


@pytest.mark.parametrize("seed", [5, 9])
def test_monte_carlo_wobbles_fall_inside_the_table(seed):
    """Random directions and tilts, simulated directly: every end is a transition the
    table allows at that tilt (away from its interval ends, where the grid decides)."""
    mesh = trimesh.convex.convex_hull(random_polytope(np.random.default_rng(seed), 10))
    faces, part, c = rigid(mesh)
    resting = np.flatnonzero(transition_angles(faces, c).stable)
    table = wobble_table(part, resting)
    ends = np.concatenate([table.lo, table.hi])
    rng = np.random.default_rng(seed)
    face = rng.choice(resting, size=400)
    theta = rng.uniform(0, math.radians(85), size=400)
    keep = np.min(np.abs(ends[None, :] - theta[:, None]), axis=1) > 1e-3
    face, theta = face[keep], theta[keep]
    psi = rng.uniform(-math.pi, math.pi, size=len(face))
    D = np.stack([math.cos(p) * directions(part, f)[0][0] + math.sin(p) * directions(part, f)[0][1]
                  for f, p in zip(face.tolist(), psi.tolist())])
    ends_on = _wobbles(part, face, D, theta)
    for f, o, t in zip(face.tolist(), ends_on.tolist(), theta.tolist()):
        rows = (table.face == f) & (table.outcome == o) & (table.lo <= t) & (t < table.hi)
        assert rows.any(), f"face {f}, theta {t}: ended on {o}, which the table does not allow"
    assert len(face) > 300


@pytest.mark.parametrize("seed", [1, 4])
def test_dynamic_plan_invariant_under_rotation_translation_scale(seed):
    pts = random_polytope(np.random.default_rng(seed), 10)
    rot = Rotation.random(random_state=seed).as_matrix()
    moved = (pts @ rot.T) * 37.0 + [5.0, -3.0, 11.0]
    params = PlanParams(model="dynamic")
    a, b = analyze_part(pts, params=params), analyze_part(moved, params=params)
    assert [s.outcome for s in a.outcomes] == [s.outcome for s in b.outcomes]
    for sa, sb in zip(a.outcomes, b.outcomes):
        assert len(sa.actions) == len(sb.actions)
        np.testing.assert_allclose(a.spectrum.tilt[list(sa.actions)], b.spectrum.tilt[list(sb.actions)], atol=1e-7)


def test_coin_keeps_the_papers_plan():
    """The coin's top face falls over the rim onto the bottom above pi/2 - alpha; the
    bottom holds until pi/2 - beta: one wobble in that window still orients it."""
    coin = Coin()
    plan = analyze_part(coin.mesh(), com=coin.com, params=PlanParams(model="dynamic"))
    (s,) = plan.outcomes
    assert s.outcome == (0,) and len(s.actions) == 1 and s.exact
    k = s.actions[0]
    assert plan.spectrum.window_lo[k] == pytest.approx(coin.angles["top_to_facet"], abs=1e-9)
    assert plan.spectrum.window_hi[k] == pytest.approx(coin.angles["bottom_to_facet"], abs=1e-9)
    assert plan.spectrum.window_lo[k] < plan.spectrum.tilt[k] < plan.spectrum.window_hi[k]


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_parts(max_points=8))
def test_belief_search_matches_a_naive_bfs(part_):
    """Classes, projections and shortest strategies against plain reachability and a BFS
    over beliefs (tests/dynamic_reference.py), from all resting faces and from a subset.
    The feeder performs every window (the BFS knows no feeder; with a tilt accuracy the
    planner rightly prefers a longer feasible strategy to a shorter one it cannot perform)."""
    pts, com = part_
    plan = analyze_part(pts, com=com, params=PlanParams(model="dynamic"), feeder=UNLIMITED)
    ref = DynamicReference(plan)
    for k in range(plan.wobbles.m + 1):
        assert frozenset(np.flatnonzero(plan.hierarchy.recurrent[k]).tolist()) == ref.rec[k]
    dist = ref.bfs(ref.resting)
    minimal = {b for b in dist if not any(o < b for o in dist)}
    assert minimal == {frozenset(s.outcome) for s in plan.outcomes}
    for s in plan.outcomes:
        assert s.exact and len(s.actions) == dist[frozenset(s.outcome)]
        assert ref.apply(ref.resting, s.actions) == frozenset(s.outcome)
    from analyzer.beliefs import BeliefPlanner
    planner = BeliefPlanner(plan.wobbles)
    some = sorted(ref.resting)[::2]
    d2 = ref.bfs(some)
    for target in {b for b in d2 if not any(o < b for o in d2)}:
        s = planner.shortest(to_bits(some), to_bits(target))
        assert frozenset(s.outcome) <= target and len(s) == min(v for b, v in d2.items() if b <= target)


def test_restitution_zero_stops_where_it_lands():
    """With e = 0 no impact carries a part on: every pivot keeps no energy."""
    faces, part, _ = rigid(box(1, 2, 3), restitution=0.0)
    assert np.all(part.keep == 0)


def test_inertia_override_must_be_a_rigid_body():
    with pytest.raises(ValueError, match="rigid body"):
        analyze_part(box(), params=PlanParams(model="dynamic"), inertia=np.diag([1.0, 1.0, 3.0]))
    with pytest.raises(ValueError, match="restitution"):
        PlanParams(model="dynamic", restitution=1.5)


def test_sweep_grid_is_fine_enough_for_the_pebble(monkeypatch):
    """With the sweep's grid, the demo pebble's wobble table allows every move that four
    times as many directions find, up to 0.1° at the ends of its tilt ranges (720
    directions, the grid before, lacked 10 -> 13 from 42.03° to 45.61°: validation/README.md,
    "Does the sweep converge")."""
    from pathlib import Path

    from analyzer import sweep

    mesh = trimesh.load(Path(__file__).resolve().parent.parent / "catalogs" / "demo" / "misc" / "pebble.stl")
    faces, part, com = rigid(mesh)
    resting = np.flatnonzero(transition_angles(faces, com).stable)
    coarse = wobble_table(part, resting)
    monkeypatch.setattr(sweep, "DIRECTIONS", 4 * sweep.DIRECTIONS)
    fine = wobble_table(part, resting)
    tol = math.radians(0.1)
    for f, o, lo, hi in zip(fine.face, fine.outcome, fine.lo, fine.hi):
        mine = (coarse.face == f) & (coarse.outcome == o)
        reach = lo + tol  # covered up to here
        for a, b in sorted(zip(coarse.lo[mine], coarse.hi[mine])):
            if a <= reach:
                reach = max(reach, b)
        assert reach >= hi - tol, (int(f), int(o), math.degrees(lo), math.degrees(hi), math.degrees(reach))
