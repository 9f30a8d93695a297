"""The dynamic model's wobble kernel and odds (docs/theory.md, "Probabilities of the dynamic
model"): a closed form, a Monte Carlo of the same model that does not go through the
kernel's sweep, the kernel against the dynamic planner's graphs, the odds in plans, the
steps' tilts chosen by the odds, and equally short strategies ranked by them."""
import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix

from analyzer import PlanParams, analyze_part, wobble_kernel
from analyzer.probability import plan_wobbling, replay_odds
from analyzer.analyze import _dynamic_spectrum
from analyzer.beliefs import BeliefPlanner
from analyzer import markov
from analyzer.spectrum import HALF_PI, choose_tilt, margin_tilts, tilt_candidates
from analyzer import dynamics as dy
from analyzer.feeder import Feeder
from analyzer.serialize import plan_to_dict
from analyzer.angles import transition_angles
from analyzer.shapes import box, prism, random_polytope
from analyzer.sweep import ROLLS_AWAY, directions, sample_wobbles, wobble_kernels

from test_dynamic import rigid

DYNAMIC = PlanParams(model="dynamic")


def kernel_rows(part, resting, tilt) -> tuple:
    """``wobble_kernels`` at one tilt (radians) as ({(face, outcome): p}, {(face, outcome):
    the share of p from wobbles that rolled the part away})."""
    src, to, p, roll = wobble_kernels(part, sample_wobbles(part, resting), [tilt])[0]
    return (dict(zip(zip(src.tolist(), to.tolist()), p.tolist())),
            dict(zip(zip(src.tolist(), to.tolist()), roll.tolist())))


def as_wobbles(src, to, p, roll) -> dict:
    """What wobbles themselves show of the kernel's rows: the share that rolled away as
    the outcome ROLLS_AWAY, the rest where it ends."""
    out: dict = {}
    for a, b, q, r in zip(src.tolist(), to.tolist(), p.tolist(), roll.tolist()):
        if q - r > 1e-15:
            out[(a, b)] = out.get((a, b), 0.0) + q - r
        if r > 0:
            out[(a, ROLLS_AWAY)] = out.get((a, ROLLS_AWAY), 0.0) + r
    return out


def one_wobble(part, face: int, tilt: float, psi: np.ndarray) -> np.ndarray:
    """Where wobbles from ``face`` up to ``tilt`` in the directions ``psi`` end: the rise to
    the tilt, then the descent from the tilt itself (not the sweep's descent from the
    stage's start, which the kernel relies on being the same)."""
    basis, _ = directions(part, face)
    D = np.cos(psi)[:, None] * basis[0] + np.sin(psi)[:, None] * basis[1]
    up = dy.rise(part, np.full(len(psi), face), D)
    started = up.phi <= tilt
    last = started & np.r_[(up.pid[1:] != up.pid[:-1]) | ~started[1:], True]
    pid = up.pid[last]
    final, _ = dy.descend(part, up.face[last], up.D[last], np.full(len(pid), tilt))
    final[up.tumbled[last]] = ROLLS_AWAY
    out = np.empty(len(psi), dtype=np.int64)
    out[pid] = final
    return out


def test_stay_probability_of_a_box_is_the_closed_form():
    """A 2 x 1 x 1 box on a 2 x 1 face at 50 degrees leaves it exactly when the first tip
    comes, across a long edge (45 degrees; the short ones need 63.4): with probability
    2 arccos(tan 45 / tan 50) / pi whatever happens after it, at any restitution (the
    wobbles that do not stay are those that tipped, rolling ones included)."""
    for restitution in (0.0, 1.0):
        faces, part, _ = rigid(box(2, 1, 1), restitution=restitution)
        big = int(np.flatnonzero(np.isclose(np.abs(faces.normals[:, 2]), 1))[0])
        rows, rolled = kernel_rows(part, range(faces.n), math.radians(50))
        leave = 2 * math.acos(math.tan(math.radians(45)) / math.tan(math.radians(50))) / math.pi
        # (A part that rolls away along its long faces may stop back on this one.)
        assert rows.get((big, big), 0.0) - rolled.get((big, big), 0.0) == pytest.approx(1 - leave, abs=1e-9)
        assert sum(p for (a, _), p in rows.items() if a == big) == pytest.approx(1.0, abs=1e-12)


CASES = [
    ("l_bracket", lambda: "catalogs/demo/brackets/l_bracket.stl", None),
    ("tetrahedron", lambda: "catalogs/demo/misc/tetrahedron.stl", None),
    ("polytope", lambda: random_polytope(np.random.default_rng(3), 14), (0.02, -0.03, 0.01)),
]


@pytest.mark.parametrize("name,source,com", CASES, ids=[c[0] for c in CASES])
def test_kernel_agrees_with_a_monte_carlo_of_the_model(name, source, com):
    """Random downhill directions, each wobble run to the tilt directly: the counts agree
    with the kernel within 4.5 standard errors on every (face, outcome), at the plan's
    tilts and at two others, and no outcome the kernel says never happens is sampled."""
    plan = analyze_part(source(), com=com, params=DYNAMIC, feeder=Feeder(max_tilt_deg=90))
    part = dy.rigid_part(plan.faces, plan.com, plan.gyration)
    resting = np.flatnonzero(plan.transitions.stable)
    tilts = sorted({float(plan.spectrum.tilt[k]) for s in plan.outcomes for k in s.actions}
                   | {math.radians(40.0), math.radians(55.0)})
    samples = sample_wobbles(part, resting)
    rng = np.random.default_rng(7)
    count = 2000
    for tilt, rows in zip(tilts, wobble_kernels(part, samples, tilts)):
        model = as_wobbles(*rows)
        for face in resting.tolist():
            ends = one_wobble(part, face, tilt, rng.uniform(-np.pi, np.pi, count))
            seen = dict(zip(*np.unique(ends, return_counts=True)))
            for o in set(seen) | {b for (a, b) in model if a == face}:
                q = model.get((face, int(o)), 0.0)
                got = seen.get(o, 0)
                assert abs(got - count * q) <= 4.5 * math.sqrt(count * q * (1 - q)) + 1, (name, tilt, face, o)


@pytest.mark.parametrize("seed", [1, 4, 9])
def test_kernel_stays_inside_the_planners_graphs(seed):
    """Every move the kernel makes at a used action's tilt is an edge of that action's
    graph, the rows sum to one, and each step's distribution is one."""
    plan = analyze_part(random_polytope(np.random.default_rng(seed), 16), com=(0.01, 0.02, -0.02),
                        params=DYNAMIC, feeder=Feeder(max_tilt_deg=90))
    doc = plan_to_dict(plan)
    assert doc["kernel_check"]["outside_graph"] == []
    for k, tilt in plan.probabilities.tilts:
        kern = wobble_kernel(plan, math.degrees(tilt))
        assert np.allclose(kern.sum(axis=1), 1.0, atol=1e-12)
    for _, odds in plan.probabilities.strategies:
        for step in odds.steps:
            assert step.distribution.sum() == pytest.approx(1.0, abs=1e-9)


def test_dynamic_plans_carry_their_odds():
    """The L-bracket's recommended strategy under the dynamic model gets its repetitions,
    yield and cycle time from the dynamic kernel: its first step's distribution is the
    drop distribution moved by that kernel's chain (one wobble = one kernel product)."""
    plan = analyze_part("catalogs/demo/brackets/l_bracket.stl", params=DYNAMIC)
    doc = plan_to_dict(plan)
    rec = doc["recommended"]
    assert doc["wobble_model"] == "dynamic" and doc["kernel_check"]["outside_graph"] == []
    assert rec["yield"] is not None and rec["repetitions"] >= 1 and rec["cycle_s"] > 0
    odds = plan.probabilities.odds(rec["strategy"])
    step = odds.steps[0]
    kern = wobble_kernel(plan, math.degrees(step.tilt))
    after = odds.start @ np.linalg.matrix_power(kern, step.repetitions)
    assert np.allclose(after, step.distribution, atol=1e-12)
    # The physical model's plan of the same part: other odds (its kernel has no falls).
    physical = plan_to_dict(analyze_part("catalogs/demo/brackets/l_bracket.stl"))
    assert physical["recommended"]["steps"] != rec["steps"]


def test_a_part_that_rolls_away_stops_on_a_face_it_rolled_over():
    """A hexagonal prism on a side at 47.57° rolls on its sides like a wheel: the share of
    wobbles that roll it away stops on each of the six sides equally, never on an end;
    the coin's rolling share stops on its rim, and the plan's warnings say so."""
    mesh = prism(6, 1.0, 0.8)
    faces, part, com = rigid(mesh)
    side = int(np.flatnonzero(np.abs(faces.normals[:, 2]) < 1e-9)[0])
    sides = set(np.flatnonzero(np.abs(faces.normals[:, 2]) < 1e-9).tolist())
    resting = np.flatnonzero(transition_angles(faces, com).stable)
    p, rolled = kernel_rows(part, resting, math.radians(47.57))
    shares = {b: r for (a, b), r in rolled.items() if a == side and r > 0}
    assert set(shares) == sides and max(shares.values()) - min(shares.values()) < 1e-12
    assert sum(q for (a, _), q in p.items() if a == side) == pytest.approx(1.0, abs=1e-12)
    plan = analyze_part("catalogs/demo/coin.stl", params=DYNAMIC)
    (k, tilt), = plan.probabilities.tilts
    coin = dy.rigid_part(plan.faces, plan.com, plan.gyration)
    _, rolled = kernel_rows(coin, np.flatnonzero(plan.transitions.stable), tilt)
    rim = {b for (a, b), r in rolled.items() if r > 0}
    assert rim and rim.isdisjoint({0, 1})  # the coin's faces 0 and 1 are its flat sides
    assert any(f"at {math.degrees(tilt):.2f}°" in w and "stop on a face it rolled over" in w for w in plan.warnings)


def test_planning_again_for_another_feeder_gives_a_fresh_plans_odds():
    """A dynamic plan planned again for another feeder (advice.py) shares its kernels and
    keeps the part's inertia: the document is a fresh plan's, byte for byte."""
    from analyzer.probability import WOBBLINGS
    from analyzer.serialize import dumps

    path = "catalogs/demo/misc/tetrahedron.stl"
    params = PlanParams(model="dynamic", advice_budget=0)
    plan = analyze_part(path, params=params)
    for feeder in (Feeder(wobble_s=3.0, max_repetitions=5), Feeder(settle_probability=0.9)):
        again = analyze_part(plan, params=params, feeder=feeder)
        assert WOBBLINGS[again].made is WOBBLINGS[plan].made
        fresh = plan_to_dict(analyze_part(path, params=params, feeder=feeder))
        # (a plan from hull faces does not know the file's triangles)
        fresh.update(com_source="given", n_triangles=0, watertight=False)
        assert dumps(plan_to_dict(again)) == dumps(fresh)
    # A plan whose wobbles are not kept (its probabilities failed, or it was unpickled) has
    # them made afresh for the re-plan: the same document.
    del WOBBLINGS[plan]
    again = analyze_part(plan, params=params, feeder=feeder)
    assert dumps(plan_to_dict(again)) == dumps(fresh)


def test_replay_odds_are_the_kernels_powers():
    """``replay_odds`` (what ``analyzer simulate`` sets beside the simulator's success):
    from one face and one wobble, the kernel row's mass on the outcome; from the start
    distribution and k wobbles per step, start times the k-th powers in turn."""
    plan = analyze_part("catalogs/demo/misc/tetrahedron.stl", params=DYNAMIC)
    odds = plan.probabilities.odds(plan.outcomes[0].actions)
    tilts = [s.tilt for s in odds.steps]
    kern = wobble_kernel(plan, math.degrees(tilts[0]))
    target = plan.outcomes[0].outcome
    for f in np.flatnonzero(plan.transitions.stable).tolist():
        assert replay_odds(plan, tilts[:1], target, 1, [f]) == pytest.approx(kern[f, list(target)].sum(), abs=1e-12)
    p = plan.probabilities.start
    for t in tilts:
        p = p @ np.linalg.matrix_power(wobble_kernel(plan, math.degrees(t)), 7)
    assert replay_odds(plan, tilts, target, 7) == pytest.approx(p[list(target)].sum(), abs=1e-12)


def test_replay_odds_of_a_large_parts_sparse_kernel_are_the_dense_ones(monkeypatch):
    """Above wobble.DENSE_KERNEL faces the kernels are sparse and ``replay_odds`` takes one
    product per wobble instead of a matrix power: the same odds."""
    from analyzer import wobble

    path = "catalogs/demo/misc/pebble.stl"
    plan = analyze_part(path)
    (k, tilt), *_ = plan.probabilities.tilts
    faces = np.flatnonzero(plan.transitions.stable).tolist()
    dense = replay_odds(plan, [tilt], [faces[0]], 9, faces)
    monkeypatch.setattr(wobble, "DENSE_KERNEL", 3)
    sparse_plan = analyze_part(path)
    assert not isinstance(probability_kernel(sparse_plan, tilt), np.ndarray)
    assert replay_odds(sparse_plan, [tilt], [faces[0]], 9, faces) == pytest.approx(dense, abs=1e-12)


def probability_kernel(plan, tilt):
    from analyzer.probability import kernel_at

    return kernel_at(plan, tilt)


def test_refinement_carries_only_the_open_pairs_and_finds_what_a_full_re_sort_finds():
    """``sweep._refine`` keeps only the pairs of directions still open from round to round;
    the reference below re-sorts every sample each round (the sweep as first written): for
    one row of labels (signatures) the same samples, bit for bit, in the same order; for
    several (the outcomes at two tilts), the samples it says serve a row are those the
    reference makes for that row's labels alone, and it makes no others."""
    from analyzer import sweep

    def full_re_sort(part, samples, bases, labels, tol, per_round):
        while True:
            order = np.lexsort((samples.psi, samples.face))
            f, psi, lab = samples.face[order], samples.psi[order], labels(samples)[:, order]
            nxt = sweep._next_in_face(f)
            gap = np.mod(psi[nxt] - psi, 2 * np.pi)
            split = np.any(lab != lab[:, nxt], axis=0) & (gap > tol)
            if not split.any():
                return samples
            frac = np.arange(1, per_round + 1) / (per_round + 1)
            mid = (psi[split][:, None] + gap[split][:, None] * frac).ravel()
            more = sweep.simulate(part, np.repeat(f[split], per_round), np.mod(mid + np.pi, 2 * np.pi) - np.pi, bases)
            samples = sweep._concat([samples, more])

    for seed in (2, 7):
        faces, part, com = rigid(convex_hull_of(random_polytope(np.random.default_rng(seed), 14)))
        resting = np.flatnonzero(transition_angles(faces, com).stable)
        bases, psis = {}, []
        for f in resting.tolist():
            bases[f], psi = directions(part, f)
            psis.append((np.full(len(psi), f), psi))
        start = sweep.simulate(part, np.concatenate([a for a, _ in psis]), np.concatenate([b for _, b in psis]), bases)
        cases = [(lambda s: s.sig[None], sweep.PSI_TOL, sweep.REFINE),
                 (lambda s: sweep.outcomes_at(s, [0.5, 0.8]), sweep.KERNEL_PSI_TOL, sweep.KERNEL_REFINE)]
        for labels, tol, per_round in cases:
            got, serves = sweep._refine(part, start, bases, labels, tol, per_round)
            assert len(got.face) > len(start.face) and serves.any(axis=0).all()
            rows = len(labels(start))
            if rows == 1:
                want = full_re_sort(part, start, bases, labels, tol, per_round)
                for name in got.__dataclass_fields__:
                    assert np.array_equal(getattr(got, name), getattr(want, name)), name
                continue
            each = []
            for r in range(rows):
                alone = full_re_sort(part, start, bases, lambda s, r=r: labels(s)[r:r + 1], tol, per_round)
                mine = np.lexsort((got.psi[serves[r]], got.face[serves[r]]))
                theirs = np.lexsort((alone.psi, alone.face))
                assert np.array_equal(got.face[serves[r]][mine], alone.face[theirs])
                assert np.array_equal(got.psi[serves[r]][mine], alone.psi[theirs])
                each.append(np.column_stack([alone.face, alone.psi]))
            union = np.unique(np.concatenate(each), axis=0)
            assert np.array_equal(np.unique(np.column_stack([got.face, got.psi]), axis=0), union)
            assert not serves.all()  # (the rows' refinements differ: else this proves nothing)


def convex_hull_of(points):
    import trimesh

    return trimesh.Trimesh(points).convex_hull


def test_dynamic_tilts_settle_fastest_keeping_the_tilt_accuracy():
    """The dynamic model's tilts are chosen by the probability cost, as the quasi-static
    ones are: random polytope B's one step (window 22.27-33.46 deg, hazards all through it)
    keeps the feeder's tilt accuracy from both window ends and settles in far fewer
    wobbles than at the largest-margin tilt (25.45 deg, the middle of the widest gap
    between hazards), where its kernel passes the part among four faces for hundreds of
    wobbles."""
    plan = analyze_part(random_polytope(np.random.default_rng(21), 16), params=DYNAMIC)
    (k,) = plan_to_dict(plan)["recommended"]["strategy"]
    step = plan.probabilities.odds((k,)).steps[0]
    lo, hi = plan.spectrum.window_lo[k], plan.spectrum.window_hi[k]
    accuracy = math.radians(plan.feeder.tilt_accuracy_deg)
    assert lo + accuracy - 1e-12 <= step.tilt <= hi - accuracy + 1e-12
    margin = margin_tilts(plan.wobbles.window_lo, plan.wobbles.window_hi, plan.wobbles.hazards,
                          plan.feeder.max_tilt)[k]
    assert step.tilt != margin and plan.spectrum.tilt[k] == step.tilt
    stable = np.asarray(plan.transitions.stable)
    at_margin = markov.settling(csr_matrix(wobble_kernel(plan, math.degrees(margin))), stable,
                                plan.probabilities.start, plan.feeder.settle_probability, at_least=1)
    assert step.expected_wobbles < at_margin.expected / 10


def test_tilts_the_probabilities_cannot_tell_apart_go_to_the_preferred_one():
    """``choose_tilt`` with a cost that ties every candidate: the candidate nearest
    ``prefer`` (the dynamic model's largest hazard margin), by default the middle."""
    lo, hi, acc = 0.2, 0.6, 0.01
    cands = tilt_candidates(lo, hi, HALF_PI, acc)
    assert choose_tilt(lo, hi, HALF_PI, acc, lambda t: 0) == cands[2]
    assert choose_tilt(lo, hi, HALF_PI, acc, lambda t: 0, prefer=0.27) == cands[1]
    assert choose_tilt(lo, hi, HALF_PI, acc, lambda t: 0, prefer=1.0) == cands[-1]
    assert choose_tilt(lo, hi, HALF_PI, acc, lambda t: -t, prefer=0.0) == cands[-1]  # the cost first


def test_a_dynamic_tilt_fast_enough_for_the_feeder_keeps_the_largest_margin():
    """Where tilts of the window settle within the feeder's ``max_repetitions``, the dynamic
    model does not trade margin for speed: the L-bracket's step is the candidate tilt
    nearest the largest-margin tilt among those that settle within the limit, although a
    faster one exists."""
    plan = analyze_part("catalogs/demo/brackets/l_bracket.stl", params=DYNAMIC)
    (k,) = plan_to_dict(plan)["recommended"]["strategy"]
    feeder, stable = plan.feeder, np.asarray(plan.transitions.stable)
    margin = margin_tilts(plan.wobbles.window_lo, plan.wobbles.window_hi, plan.wobbles.hazards, feeder.max_tilt)[k]
    cands = tilt_candidates(float(plan.spectrum.window_lo[k]), float(plan.spectrum.window_hi[k]), feeder.max_tilt,
                            math.radians(feeder.tilt_accuracy_deg))
    reps = {t: markov.worst(csr_matrix(wobble_kernel(plan, math.degrees(t))), stable,
                            feeder.settle_probability).repetitions for t in cands}
    enough = [t for t in cands if reps[t] <= feeder.max_repetitions]
    chosen = plan.spectrum.tilt[k]
    assert chosen == min(enough, key=lambda t: abs(t - margin))
    assert min(reps.values()) < reps[chosen]


def test_equally_short_dynamic_strategies_go_to_the_fewest_expected_wobbles():
    """Among the strategies the belief search finds equally short and equally wide (its
    kept ties), each outcome's strategy is the one with the fewest expected wobbles from
    the drop distribution, every action at the tilt the plan's rule gives it.  On this
    10-point polytope one outcome has two such strategies that differ in speed."""
    plan = analyze_part(random_polytope(np.random.default_rng(22), 10), params=DYNAMIC)
    raw = _dynamic_spectrum(plan.wobbles, plan.transitions.angle, plan.feeder.max_tilt)
    wobbling = plan_wobbling(plan)
    search = BeliefPlanner(plan.wobbles)
    best, _ = search.explore(search.resting)
    differing = 0
    for s in plan.outcomes:
        target = search.encode(s.outcome)
        fits = [(length, w, paths) for b, (length, w, paths) in best.items() if b & ~target == 0]
        least = min((length, -w) for length, w, _ in fits)
        tied = {p for length, w, paths in fits if (length, -w) == least for p in paths}
        speed = {p: round(wobbling.expected_wobbles(raw, plan.wobbles, p, None), 9) for p in tied}
        assert s.actions == min(tied, key=lambda p: (speed[p], p))
        differing += len(set(speed.values())) > 1
    assert differing >= 1


@pytest.mark.parametrize("source", ["catalogs/demo/brackets/l_bracket.stl", "catalogs/demo/misc/pebble.stl", 21, 38])
def test_candidate_tilts_ranked_on_coarse_kernels_are_those_full_kernels_rank_first(source):
    """The candidates of a step are ranked on kernels narrowed to ``CHOICE_PSI_TOL`` only:
    each used action's tilt is the one the rule picks from the full kernels at every
    candidate (made one by one, ``wobble_kernel``): the fewest faces stuck, then the
    slowest start's wobbles, any count within the feeder's limit being fast enough, then
    the expected wobbles, ties to the largest hazard margin."""
    part = random_polytope(np.random.default_rng(source), 16) if isinstance(source, int) else source
    plan = analyze_part(part, params=DYNAMIC)
    feeder, stable, g = plan.feeder, np.asarray(plan.transitions.stable), plan.wobbles
    q, limit = feeder.settle_probability, feeder.max_repetitions
    margin = margin_tilts(g.window_lo, g.window_hi, g.hazards, feeder.max_tilt)
    for k, chosen in plan.probabilities.tilts:
        cands = tilt_candidates(float(g.window_lo[k]), float(g.window_hi[k]), feeder.max_tilt,
                                math.radians(feeder.tilt_accuracy_deg))
        if len(cands) == 1:
            assert chosen == margin[k]
            continue
        moving = stable & ~(g.recurrent_at(k) & g.resting)

        def cost(t):
            chain = markov.Chain(csr_matrix(wobble_kernel(plan, math.degrees(t))), stable)
            reps = chain.worst_repetitions(q, cap=limit + 1)
            return (int((chain.recurrent_states() & moving).sum()), 0 if reps <= limit else reps,
                    0.0 if reps <= limit else round(chain.worst_expected(), 6))
        assert chosen == min(cands, key=lambda t: (cost(t), abs(t - margin[k]), t)), k


def test_dynamic_kernels_that_fail_leave_the_plan_without_odds(monkeypatch):
    """A dynamic kernel that cannot be made (here a GeometryError injected into the sweep)
    while the belief search ranks equally short strategies leaves the plan intact (its
    ties going to the lowest action ids), without odds, and says why."""
    import analyzer.probability as probability
    from analyzer.errors import GeometryError

    def broken(*args, **kwargs):
        raise GeometryError("test: no kernel")

    monkeypatch.setattr(probability, "wobble_kernels", broken)
    plan = analyze_part(random_polytope(np.random.default_rng(22), 10), params=DYNAMIC)
    assert plan.probabilities is None and plan.outcomes
    assert any("no drop or wobble probabilities: test: no kernel" in w for w in plan.warnings)


def test_a_kernel_is_the_same_made_alone_or_with_other_tilts():
    """``sweep.wobble_kernels`` refines every tilt of a call at once, but reads each tilt's
    kernel off its own refinement only: the kernels of one call with several tilts are those
    of one call per tilt, bit for bit (before, one of polytope C's moved by 2e-4 with the tilts
    made beside it, and a cached plan's document could differ from a fresh one's)."""
    from analyzer import sweep

    faces, part, com = rigid(convex_hull_of(random_polytope(np.random.default_rng(38), 16)))
    resting = np.flatnonzero(transition_angles(faces, com).stable)
    samples = sweep.sample_wobbles(part, resting)
    tilts = np.radians([12.0, 27.5, 33.32, 48.0, 69.24])
    together = sweep.wobble_kernels(part, samples, tilts)
    for tilt, got in zip(tilts, together):
        (alone,) = sweep.wobble_kernels(part, samples, [tilt])
        for a, b in zip(got, alone):
            assert np.array_equal(a, b)
