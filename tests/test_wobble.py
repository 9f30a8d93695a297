"""The wobble kernel (analyzer/wobble.py): the closed form of the first tip, the kernel's
invariants, the planner's graphs, and sampling checks against an independent simulation of
the same model (tests/rolling.py: it casts the downhill ray in the face polygon and turns
the direction about the edge it tips across)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings

from analyzer import analyze_part, wobble_kernel
from analyzer.feeder import Feeder
from analyzer.shapes import Coin, box, prism, random_polytope
from analyzer.wobble import kernel, settled_landing, tilted_landing, tip_probability, tips
from parts import UNLIMITED, random_parts
from rolling import Roller


def _tips(plan):
    return tips(plan.faces, plan.com, plan.transitions.stable)


def test_box_at_50_degrees_tips_over_a_long_edge_only():
    plan = analyze_part(box(2, 1, 1))
    t = _tips(plan)
    p = tip_probability(t, math.radians(50))
    bottom = 0  # a 2 x 1 face (the largest, facing -z)
    assert plan.faces.areas[bottom] == pytest.approx(2.0)
    out = t.src == bottom
    long_edge = np.isclose(plan.faces.areas[t.dst], 2.0)
    expected = 2 * math.acos(math.tan(math.radians(45)) / math.tan(math.radians(50))) / math.pi
    assert p[out & long_edge].sum() == pytest.approx(expected, abs=1e-12)
    assert np.all(p[out & ~long_edge] == 0)
    # Just below the long edges' 45 degrees nothing tips; above 63.43 the short edges join.
    assert tip_probability(t, math.radians(44.9))[out].sum() == 0
    assert tip_probability(t, math.radians(64))[out & ~long_edge].sum() > 0


@pytest.mark.parametrize("tilt", [30.0, 50.0, 60.0, 89.0])
def test_cube_first_tip(tilt):
    """Each edge of a cube's face lies at the COM height: theta_e = 45 degrees, a quarter
    turn of directions each, so P(edge) = min(beta, pi/4) / pi."""
    plan = analyze_part(box(1, 1, 1))
    t = _tips(plan)
    p = tip_probability(t, math.radians(tilt))
    beta = math.acos(min(1.0, 1 / math.tan(math.radians(tilt)))) if tilt > 45 else 0.0
    assert np.allclose(p, min(beta, math.pi / 4) / math.pi, atol=1e-12)


def test_coin_top_leaves_for_the_rim():
    """The coin's top is a 24-gon of apothem 1 with the COM h + delta below: each edge is
    a 1/24 sector at theta_e = pi/2 - alpha, so P(leave) = 24 * 2 min(beta, pi/24) / (2 pi)."""
    c = Coin()
    plan = analyze_part(c.mesh(), com=c.com)
    t = _tips(plan)
    top = 1
    theta_e = c.angles["top_to_facet"]
    for tilt in (70.75, 70.8, 72.0):
        th = math.radians(tilt)
        beta = math.acos(math.tan(theta_e) / math.tan(th))
        got = tip_probability(t, th)[t.src == top].sum()
        assert got == pytest.approx(24 * 2 * min(beta, math.pi / 24) / (2 * math.pi), abs=1e-12)


def test_prism_cap_tips_to_every_side_alike():
    plan = analyze_part(prism(6, 1.0, 0.8))
    t = _tips(plan)
    top = int(np.argmax(plan.faces.normals[:, 2]))
    p = tip_probability(t, math.radians(70))[t.src == top]
    assert len(p) == 6 and np.allclose(p, p[0]) and p[0] > 0


@settings(max_examples=20, deadline=None)
@given(random_parts(min_points=6, max_points=14))
def test_kernels_are_stochastic_and_respect_the_graphs(part):
    pts, com = part
    plan = analyze_part(pts, com=com, feeder=UNLIMITED)
    stable = plan.transitions.stable
    for k in range(1, plan.spectrum.m + 1, max(1, plan.spectrum.m // 4)):
        tilt = float(plan.spectrum.tilt[k])
        p = wobble_kernel(plan, math.degrees(tilt))
        assert p.shape == (plan.faces.n, plan.faces.n)
        assert np.allclose(p.sum(axis=1), 1.0, atol=1e-12) and np.all(p >= 0)
        assert np.all(p[:, ~stable] == 0)  # the table is flat after a wobble
        # A first tip happens exactly across the edges of G_k.
        t = _tips(plan)
        first = tip_probability(t, tilt) > 0
        level = dict(zip(zip(plan.transitions.src.tolist(), plan.transitions.dst.tolist()),
                         plan.spectrum.level_of.tolist()))
        for a, d, moved in zip(t.src.tolist(), t.dst.tolist(), first.tolist()):
            if stable[a]:
                assert moved == (level[a, d] <= k)


def test_api_kernel_at_zero_tilt_is_the_identity_on_resting_faces():
    plan = analyze_part(box(2, 1, 1))
    assert np.array_equal(wobble_kernel(plan, 0.0), np.eye(6))


@pytest.mark.parametrize("tilt", [-5.0, 90.5, float("nan"), float("inf")])
def test_api_kernel_refuses_a_tilt_no_table_has(tilt):
    with pytest.raises(ValueError, match="between 0 and 90 degrees"):
        wobble_kernel(analyze_part(box(2, 1, 1)), tilt)


def _mc_parts():
    out = []
    for seed in (21, 22):
        rng = np.random.default_rng(seed)
        pts = random_polytope(rng, 14)
        w = rng.dirichlet(np.ones(14))
        out.append((f"random {seed}", pts, 0.5 * pts.mean(axis=0) + 0.5 * (w @ pts)))
    return out


def _check_rows(plan, tilt, chain, n_dirs=600, rows=4, seed=0, only=None):
    f = plan.faces
    stable = plan.transitions.stable
    settle = plan.probabilities.drop.settles_on
    landing = tilted_landing(settle) if chain else settled_landing(settle)
    p = kernel(_tips(plan), tilt, landing, settle)
    roller = Roller(np.vstack(f.polygons), plan.com, f.normals, seed=seed)
    rng = np.random.default_rng(seed)
    # The stable faces that move most at this tilt (or the given ones).
    order = np.argsort(np.diag(p))
    for i in only or [i for i in order if stable[i]][:rows]:
        ends = np.bincount([roller.wobble(f, i, a, tilt, chain) for a in rng.uniform(0, 2 * math.pi, n_dirs)],
                           minlength=f.n)
        sigma = np.sqrt(np.maximum(p[i] * (1 - p[i]), 1e-12) / n_dirs)
        assert np.all(np.abs(ends / n_dirs - p[i]) <= 4 * sigma), (i, p[i], ends / n_dirs)


@pytest.mark.parametrize("name, pts, com", _mc_parts())
@pytest.mark.parametrize("chain", [True, False])
def test_kernel_rows_match_sampled_wobbles(name, pts, com, chain):
    plan = analyze_part(pts, com=com, feeder=UNLIMITED)
    for k in (plan.spectrum.m // 2, plan.spectrum.m):
        _check_rows(plan, float(plan.spectrum.tilt[k]), chain)


def test_kernel_rows_match_sampled_wobbles_on_a_real_mesh(real_meshes):
    plan = analyze_part(real_meshes / "featuretype.STL")
    for k, tilt in plan.probabilities.tilts:
        _check_rows(plan, tilt, chain=True)


def test_a_part_off_the_next_face_rolls_on_from_where_it_falls(real_meshes):
    """featuretype.STL from face 1 at 53.91 degrees: tipped onto face 5, the part's downhill
    ray misses face 5 (the gravity point is off it at every tilt), so it rolls over to face 3
    at once and goes on from there to 0, as MuJoCo shows (validation/README.md); tipping
    once, or settling flat from face 5, would leave it on 3."""
    plan = analyze_part(real_meshes / "featuretype.STL", feeder=Feeder(max_tilt_deg=90))
    tilt = math.radians(53.91)
    p = kernel(_tips(plan), tilt, tilted_landing(plan.probabilities.drop.settles_on),
               plan.probabilities.drop.settles_on)
    assert p[1, 0] > 0.6 and p[1, 3] < 0.2
    _check_rows(plan, tilt, chain=True, n_dirs=500, only=[1])


def test_a_part_short_of_the_next_face_rolls_back_at_once():
    """A random polytope at 76.7 degrees from face 8: tipped onto an unstable face at a tilt
    where the gravity point has not reached it yet, the part rolls back at once over the edge
    its ray enters that face through (without this rule the row differs by 0.33)."""
    rng = np.random.default_rng(33)
    pts = random_polytope(rng, 14)
    com = 0.5 * pts.mean(axis=0) + 0.5 * (rng.dirichlet(np.ones(14)) @ pts)
    plan = analyze_part(pts, com=com, feeder=UNLIMITED)
    assert plan.transitions.stable[8]
    _check_rows(plan, float(plan.spectrum.tilt[49]), chain=True, n_dirs=800, only=[8])


def test_the_return_leaves_unstable_faces_over_their_entry_edges(real_meshes):
    """fuze.obj at 31.82 degrees from face 202: where the table's return rolls the part back
    over the edge its ray entered a face through, not where the flat table's flow from that
    face would go (the kernel differs from one that settles flat instead by 0.14 there)."""
    plan = analyze_part(real_meshes / "fuze.obj", feeder=UNLIMITED)
    k = int(np.argmin(np.abs(np.degrees(plan.spectrum.tilt) - 31.82)))
    assert plan.transitions.stable[202]
    _check_rows(plan, float(plan.spectrum.tilt[k]), chain=True, n_dirs=1500, only=[202])


def test_coin_rolls_round_its_rim_like_a_wheel():
    """At 73 degrees the coin on its rim rolls facet after facet: a loop, so it stops on
    any facet of it (sampled with the same rule)."""
    c = Coin()
    plan = analyze_part(c.mesh(), com=c.com)
    _check_rows(plan, math.radians(73.3), chain=True, n_dirs=500, rows=2)


def test_unfolding_keeps_the_angle_to_the_edge():
    """Crossing an edge, a direction's angle gains ``unfold``: the direction straight
    across the edge (out of src) becomes the one straight into dst, away from the edge."""
    from analyzer.wobble import _frame

    plan = analyze_part(random_polytope(np.random.default_rng(5), 12))
    t = _tips(plan)
    u, v = _frame(plan.faces.normals)
    n = plan.faces.normals
    angle = lambda x, f: math.atan2(x @ v[f], x @ u[f])
    for k in range(len(t.src)):
        a, b = t.src[k], t.dst[k]
        out_of_a = math.cos(t.normal[k]) * u[a] + math.sin(t.normal[k]) * v[a]
        into_b = -(n[a] - (n[a] @ n[b]) * n[b])
        into_b /= np.linalg.norm(into_b)
        gain = (angle(into_b, b) - angle(out_of_a, a)) % (2 * math.pi)
        assert min(abs(gain - t.unfold[k]), 2 * math.pi - abs(gain - t.unfold[k])) < 1e-9
