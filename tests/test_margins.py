"""COM margins (analyzer/margins.py): closed forms, the sampling certificate (inside the
margin nothing the plan relies on changes, just beyond it along the worst direction the
limiting quantity does), robust windows and invariance."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from analyzer import PlanParams, analyze_part
from analyzer.angles import edge_geometry, transition_angles
from analyzer.errors import GeometryError
from analyzer.margins import angle_spread, parse_com_tolerance, part_size, tolerance_radius
from analyzer.shapes import box
from analyzer.spectrum import robust_windows

from parts import UNLIMITED, random_parts
from reference import Reference, reach


# -- an independent check of what a plan relies on ------------------------------------

def relied_on(plan, actions):
    """Nominal facts the plan's execution depends on (computed by plain reachability):
    per step its tilt, reachable faces and the recurrent faces it ends in; the faces
    visited; the outcome."""
    t = plan.transitions
    ref = Reference(plan.faces.n, t.src.tolist(), t.dst.tolist(), t.angle.tolist(),
                    [plan.spectrum.tilt[a] for a in actions])
    belief, steps, visited = frozenset(plan.initial), [], set(plan.initial)
    for k, a in enumerate(actions, start=1):
        reached = reach(ref.adj[k], belief)
        steps.append((float(plan.spectrum.tilt[a]), reached, ref.project(k, belief)))
        visited |= reached
        belief = ref.wobble(belief, k)
    return steps, visited, belief


def phi(plan, com):
    """Per transition the angle at ``com``, or the one it would have if it leaves flat."""
    g = edge_geometry(plan.faces, com)
    s = g.s_seg if plan.params.model == "physical" else g.s_line
    tol = plan.params.stable_tol * plan.faces.size
    return np.arctan2(np.where(s <= tol, 0.0, s), g.height[g.src])


def changes(plan, actions, com):
    """What the plan relies on that differs at centre of mass ``com``, for the plan
    executed at its nominal tilts: a list of (kind, detail), empty if nothing.  The plan
    relies on: every transition out of a face a step can reach staying in or out of the
    graph of its tilt; no new resting face where a step ends (anywhere, when the part may
    start on any resting face; in ``paper`` no stability change of a visited face); the
    outcome staying within the nominal one."""
    p = plan.params
    try:
        t2 = transition_angles(plan.faces, com, p.model, p.stable_tol)
    except GeometryError:
        return [("hull", None)]
    t = plan.transitions
    steps, visited, outcome = relied_on(plan, actions)
    full = set(plan.initial) == set(np.flatnonzero(plan.hierarchy.resting).tolist())
    out = []
    for k, (tilt, reach, ends) in enumerate(steps):
        for e in np.flatnonzero(np.isin(t.src, list(reach))):
            if (t.angle[e] < tilt) != (t2.angle[e] < tilt):
                out.append(("tilt", (k, int(t.src[e]), int(t.dst[e]))))
        if p.model == "physical":
            out += [("resting", f) for f in ends if not t.stable[f] and t2.stable[f]]
    if p.model == "paper":
        out += [("stable", f) for f in visited if t.stable[f] != t2.stable[f]]
    if full:
        out += [("resting", f) for f in range(plan.faces.n) if t.stable[f] != t2.stable[f]
                and (p.model == "paper" or not t.stable[f])]
    ref2 = Reference(plan.faces.n, t2.src.tolist(), t2.dst.tolist(), t2.angle.tolist(),
                     [plan.spectrum.tilt[a] for a in actions])
    start = ref2.resting if full else frozenset(plan.initial)
    if not ref2.apply(start, range(1, len(actions) + 1)) <= outcome:
        out.append(("outcome", None))
    return out


def limit_changed(plan, margin, com) -> bool:
    """Whether the quantity of the margin's limiting event differs at ``com``."""
    ev, p, t = margin.limit, plan.params, plan.transitions
    try:
        t2 = transition_angles(plan.faces, com, p.model, p.stable_tol)
    except GeometryError:
        return ev.kind == "hull"
    if ev.kind in ("tilt", "edge"):
        e = np.flatnonzero((t.src == ev.src) & (t.dst == ev.dst))[0]
        if ev.kind == "tilt":
            return (phi(plan, plan.com)[e] < ev.tilt) != (phi(plan, com)[e] < ev.tilt)
        tol = p.stable_tol * plan.faces.size
        return (edge_geometry(plan.faces, plan.com).s_line[e] < -tol) != (edge_geometry(plan.faces, com).s_line[e] < -tol)
    return bool(t.stable[ev.src] != t2.stable[ev.src])  # resting, stable


def certify(plan, s, trials: int = 200, seed: int = 0):
    """The sampling certificate of strategy ``s``'s margin (see the module docstring)."""
    m = plan.margins.of(s)
    rng = np.random.default_rng(seed)
    r = m.radius
    if r > 0:
        v = rng.normal(size=(trials, 3))
        v /= np.linalg.norm(v, axis=1)[:, None]
        radii = r * (1 - 1e-6) * rng.uniform(size=trials) ** (1 / 3)
        radii[: trials // 4] = r * (1 - 1e-6)  # a quarter on the sphere itself
        for c in plan.com + radii[:, None] * v:
            assert changes(plan, s.actions, c) == [], (s.actions, m.limit)
        # Along the worst direction, just inside: nothing; the steepest approach.
        assert changes(plan, s.actions, plan.com + r * (1 - 1e-6) * np.array(m.limit.direction)) == []
    tol = plan.params.stable_tol * plan.faces.size
    # A face becomes stable on reaching its polygon: the tolerance band is crossed by then.
    beyond = r + tol / 2 if m.limit.kind == "resting" else r * (1 + 1e-7) + 2 * tol
    assert limit_changed(plan, m, plan.com + beyond * np.array(m.limit.direction)), m.limit
    return m


# -- closed form ----------------------------------------------------------------------

def box_margin(ext, com, tilt):
    """The COM margin of a one-wobble plan at ``tilt`` on an axis-aligned box (extents
    ``ext``, every face reached): by plane geometry, the distance from the COM to the
    nearest of (a) the planes through an edge at ``tilt`` from its face's inward normal
    (where that transition angle meets the tilt), (b) the edge lines' planes normal to a
    face (stability), (c) the faces' planes (the hull)."""
    half = np.asarray(ext, dtype=float) / 2
    com = np.asarray(com, dtype=float)
    normals = [s * np.eye(3)[a] for a in range(3) for s in (-1, 1)]
    dist = []
    for ni in normals:
        dist.append(half @ np.abs(ni) - ni @ com)  # (c) hull
        for nj in normals:
            if abs(ni @ nj) > 0.5:
                continue
            point = half * (ni + nj)  # on the edge line
            line = np.cross(ni, nj)
            gen = np.cos(tilt) * -ni + np.sin(tilt) * -nj  # into the part, towards face i's inside
            nu = np.cross(line, gen)
            dist.append(abs((com - point) @ nu) / np.linalg.norm(nu))  # (a)
            dist.append(half @ np.abs(nj) - nj @ com)  # (b) foot to the edge line, in plane i
    return min(dist)


@pytest.mark.parametrize("ext,delta", [((3.0, 2.0, 1.0), 0.12), ((2.0, 1.7, 1.0), 0.05), ((4.0, 1.5, 1.2), 0.2)])
def test_box_on_its_face_closed_form(ext, delta):
    com = (0.0, 0.0, -delta)
    plan = analyze_part(box(*ext), com=com, feeder=UNLIMITED)
    (face, s), = plan.orientable
    assert face == 0 and len(s.actions) == 1
    tilt = plan.spectrum.tilt[s.actions[0]]
    m = plan.margins.of(s)
    assert m.radius == pytest.approx(box_margin(ext, com, tilt), rel=1e-9)
    # The limit is the tilt meeting a window edge: one of the two transitions bounding it.
    a = s.actions[0]
    sp = plan.spectrum
    assert m.limit.kind == "tilt" and m.limit.angle in (pytest.approx(sp.window_lo[a]), pytest.approx(sp.window_hi[a]))
    certify(plan, s)


# -- the certificate ------------------------------------------------------------------

@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_parts(), st.sampled_from(["physical", "paper"]), st.sampled_from(["1%", "3%"]))
def test_certificate_on_random_polytopes(part, model, tolerance):
    pts, com = part
    plan = analyze_part(pts, com=com, params=PlanParams(model=model, com_tolerance=tolerance), feeder=UNLIMITED)
    for s in plan.outcomes + plan.feasible_outcomes:
        certify(plan, s, trials=60)


@pytest.mark.parametrize("name", ["featuretype.STL", "angle_block.STL", "20mm-xyz-cube.stl", "idler_riser.STL"])
def test_certificate_on_real_meshes(real_meshes, name):
    plan = analyze_part(real_meshes / name)
    for s in plan.outcomes:
        certify(plan, s, trials=60)


@pytest.fixture(scope="module")
def rare_limits():
    """Parts whose margin is limited by the rarer events: a transition above the tilt that
    starts leaving flat ("edge"), the centre of mass reaching a face plane ("hull").  Random
    polytopes with the centre of mass moved off-centre, searched in a fixed order."""
    rng = np.random.default_rng(1)
    found = {}
    for _ in range(400):
        pts = rng.normal(size=(int(rng.integers(5, 10)), 3)) * rng.uniform(0.2, 2.0, size=3)
        com = pts.mean(axis=0) + rng.normal(size=3) * 0.3 * pts.std(axis=0)
        try:
            plan = analyze_part(pts, com=com, feeder=UNLIMITED)
        except GeometryError:  # the centre of mass fell outside
            continue
        for s in plan.outcomes + plan.feasible_outcomes:
            found.setdefault(plan.margins.of(s).limit.kind, (plan, s))
        if "edge" in found and "hull" in found:
            return found
    raise AssertionError(f"only {sorted(found)} found")


@pytest.mark.parametrize("kind", ["edge", "hull"])
def test_certificate_for_the_rarer_limits(rare_limits, kind):
    plan, s = rare_limits[kind]
    assert certify(plan, s, trials=100).limit.kind == kind


def test_certificate_from_given_initial_faces():
    rng = np.random.default_rng(5)
    for _ in range(6):
        pts = rng.normal(size=(14, 3)) * [1.0, 0.8, 0.6]
        plan0 = analyze_part(pts, feeder=UNLIMITED)
        start = np.flatnonzero(plan0.hierarchy.resting)[:2].tolist()
        plan = analyze_part(pts, initial=start, feeder=UNLIMITED)
        for s in plan.outcomes:
            certify(plan, s, trials=60)


# -- robust windows -------------------------------------------------------------------

def test_robust_window_holds_for_every_com_in_the_ball():
    """For centres of mass sampled in the tolerance ball, the relied-on angles below a
    step's tilt stay below its robust window and those above stay above (so every tilt in
    it works); the window's edges are approached by the samples (it is not too narrow)."""
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(12):
        pts = rng.normal(size=(12, 3)) * [1.2, 1.0, 0.7]
        plan = analyze_part(pts, params=PlanParams(com_tolerance="0.2%"))
        rho = plan.margins.tolerance
        t = plan.transitions
        for s in plan.outcomes:
            m = plan.margins.of(s)
            steps, _, _ = relied_on(plan, s.actions)
            for (tilt, reach, _), a, w in zip(steps, s.actions, m.robust_windows):
                if w is None:
                    continue
                assert plan.spectrum.window_lo[a] <= w[0] < w[1] <= plan.spectrum.window_hi[a]
                rel = np.isin(t.src, list(reach))
                phi0 = phi(plan, plan.com)
                below, above = rel & (phi0 < tilt), rel & (phi0 > tilt) & np.isfinite(t.angle)
                v = rng.normal(size=(300, 3))
                v /= np.linalg.norm(v, axis=1)[:, None]
                seen_lo, seen_hi = -np.inf, np.inf
                for c in plan.com + rho * v:
                    phis = phi(plan, c)
                    assert np.all(phis[below] < w[0] + 1e-12) and np.all(phis[above] > w[1] - 1e-12)
                    seen_lo, seen_hi = max(seen_lo, phis[below].max(initial=-np.inf)), min(seen_hi, phis[above].min(initial=np.inf))
                lo_gap = w[0] - plan.spectrum.window_lo[a]
                hi_gap = plan.spectrum.window_hi[a] - w[1]
                if lo_gap > 0:
                    assert w[0] - seen_lo < 0.1 * lo_gap + 1e-9
                if hi_gap > 0:
                    assert seen_hi - w[1] < 0.1 * hi_gap + 1e-9
                checked += 1
    assert checked >= 5


def test_spread_is_the_exact_range_of_an_angle():
    """asin(rho / r): sampled on the sphere of radius rho, an angle's range is the spread."""
    pts = np.random.default_rng(3).normal(size=(12, 3))
    plan = analyze_part(pts)
    t = plan.transitions
    rho = 0.02 * part_size(plan.faces)
    spread = angle_spread(t, rho)
    v = np.random.default_rng(4).normal(size=(4000, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    angles = np.array([transition_angles(plan.faces, plan.com + rho * u).angle for u in v])
    finite = np.isfinite(t.angle) & np.all(np.isfinite(angles), axis=0)
    reach = np.abs(angles[:, finite] - t.angle[finite]).max(axis=0)
    assert np.all(reach <= spread[finite] + 1e-12)
    assert np.all(reach >= spread[finite] * 0.97)  # 4000 directions come close to the worst


def test_tilts_are_chosen_inside_the_robust_windows():
    """The tilt of an action is the middle of the reachable part of its robust window
    (the window less every angle's spread); with no COM tolerance, of its window."""
    from analyzer.feeder import Feeder

    pts = np.random.default_rng(8).normal(size=(16, 3)) * [1.5, 1.0, 0.6]
    feeder = Feeder(tilt_accuracy_deg=0.0, max_tilt_deg=70.0, max_wobbles=9)
    plan = analyze_part(pts, feeder=feeder)
    sp, t, top = plan.spectrum, plan.transitions, np.radians(70.0)
    spread = angle_spread(t, plan.margins.tolerance)
    lo, hi = sp.window_lo.copy(), sp.window_hi.copy()
    for k in range(sp.m + 1):  # by brute force over the transitions
        lo[k] = max([lo[k]] + [a + d for a, d, lv in zip(t.angle, spread, sp.level_of) if np.isfinite(a) and lv <= k])
        hi[k] = min([hi[k]] + [a - d for a, d, lv in zip(t.angle, spread, sp.level_of) if lv > k])
    np.testing.assert_allclose(robust_windows(t.angle, sp.level_of, sp.window_lo, sp.window_hi, spread), (lo, hi))
    usable = (lo < hi) & (lo < top)
    assert usable[1:].any() and not usable[1:].all()
    middle = lambda a, b: (a + np.where(a < top, np.minimum(b, top), b)) / 2
    expected = np.where(usable, middle(lo, hi), middle(sp.window_lo, sp.window_hi))
    # The actions the strategies use get their tilt from the probabilities (probability.py),
    # chosen inside the same interval.
    chosen = dict(plan.probabilities.tilts)
    for k, tilt in chosen.items():
        a, b = (lo[k], hi[k]) if usable[k] else (sp.window_lo[k], sp.window_hi[k])
        assert a < tilt < b and (sp.tilt_lo[k], sp.tilt_hi[k]) == (a, b)
        expected[k] = tilt
    np.testing.assert_allclose(sp.tilt[1:], expected[1:])
    plain_plan = analyze_part(pts, params=PlanParams(com_tolerance=0), feeder=feeder)
    plain = plain_plan.spectrum
    expected = middle(sp.window_lo, sp.window_hi)
    for k, tilt in plain_plan.probabilities.tilts:
        assert plain.window_lo[k] < tilt < plain.window_hi[k]
        expected[k] = tilt
    np.testing.assert_allclose(plain.tilt[1:], expected[1:])


# -- invariance and settings ----------------------------------------------------------

@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_parts(), st.integers(0, 2**32 - 1), st.floats(1e-2, 1e2))
def test_relative_margin_invariant_under_rotation_and_scale(part, seed, scale):
    pts, com = part
    rot = Rotation.random(random_state=np.random.default_rng(seed))
    a = analyze_part(pts, com=com, feeder=UNLIMITED)
    b = analyze_part(scale * rot.apply(pts) + 5.0, com=scale * rot.apply(com) + 5.0, feeder=UNLIMITED)
    assert b.margins.size == pytest.approx(scale * a.margins.size, rel=1e-9)
    np.testing.assert_allclose(a.spectrum.tilt, b.spectrum.tilt, atol=1e-9)  # robust tilts too
    for sa, sb in zip(a.outcomes, b.outcomes):
        ma, mb = a.margins.of(sa), b.margins.of(sb)
        # To 1e-9 of the part's size: a margin of 3e-5 of the size moved by 8e-11 on a turned
        # copy (float rounding of the turned hull), 2.6e-6 of itself (found by hypothesis).
        assert mb.radius / b.margins.size == pytest.approx(ma.radius / a.margins.size, rel=1e-6, abs=1e-9)
        assert mb.radius_with_tilt_error == pytest.approx(scale * ma.radius_with_tilt_error, rel=1e-6,
                                                          abs=1e-9 * b.margins.size)
        if ma.radius > 1e-9 * a.margins.size:
            assert ma.limit.kind == mb.limit.kind
            np.testing.assert_allclose(rot.apply(ma.limit.direction), mb.limit.direction, atol=1e-6)


def test_a_centre_of_mass_outside_the_hull_is_refused():
    plan = analyze_part(box(2.0, 1.0, 1.0))
    inside = np.array([0.0, 0.0, 0.5 - 1e-6])
    transition_angles(plan.faces, inside)
    with pytest.raises(GeometryError, match="outside the part's convex hull"):
        transition_angles(plan.faces, inside + [0.0, 0.0, 1e-3])


def test_part_size_is_the_diameter():
    pts = np.random.default_rng(2).normal(size=(300, 3)) * [3.0, 1.0, 0.5]
    plan = analyze_part(pts)
    hull = np.concatenate(plan.faces.polygons)
    brute = np.sqrt(((hull[:, None] - hull[None]) ** 2).sum(-1)).max()
    assert part_size(plan.faces) == pytest.approx(brute, rel=1e-12)


def test_com_tolerance_syntax():
    assert parse_com_tolerance("1%") == "1%" and parse_com_tolerance(" 0.5 % ".replace(" %", "%")) == "0.5%"
    assert parse_com_tolerance(0.2) == 0.2 and parse_com_tolerance("0.2") == 0.2 and parse_com_tolerance(0) == 0.0
    assert tolerance_radius("2%", 50.0) == pytest.approx(1.0) and tolerance_radius(0.3, 50.0) == 0.3
    for bad in ("-1%", "abc", "1 mm", -0.1, float("nan"), True, None):
        with pytest.raises(ValueError, match="com_tolerance"):
            parse_com_tolerance(bad)
    with pytest.raises(ValueError, match="com_tolerance"):
        PlanParams(com_tolerance="x")
    assert PlanParams(com_tolerance="0.25").com_tolerance == 0.25
