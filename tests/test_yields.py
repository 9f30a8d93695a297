"""Best yields (yields.py): the settled limit of a chain against closed forms and long
averages, the branch-and-bound search against every sequence enumerated, a Monte Carlo of
the best strategies, and the document's fields."""
from __future__ import annotations

import itertools
import json
import pickle
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analyzer import PlanParams, analyze_part, serialize, text, yields
from analyzer.feeder import Feeder
from analyzer.markov import Chain
from analyzer.probability import plan_wobbles
from analyzer.serialize import plan_to_dict
from analyzer.shapes import random_polytope
from analyzer.text import best_yield_lines

ROOT = Path(__file__).resolve().parent.parent
DEMO = ROOT / "catalogs" / "demo"
MESHES = ROOT / "tests" / "meshes"
PARTS = [DEMO / "brackets" / "l_bracket.stl", MESHES / "angle_block.STL", MESHES / "featuretype.STL",
         DEMO / "misc" / "pebble.stl"]


def _best(plan):
    """The search on any model's plan (the document's is the dynamic model's only: the
    search itself does not depend on the kernel's model)."""
    return yields.best_yields(plan, any_model=True)


@pytest.fixture
def any_model(monkeypatch):
    """Documents with the best yields of quasi-static plans too."""
    monkeypatch.setattr(serialize, "best_yields", _best)


def _settled(plan, actions):
    w = plan_wobbles(plan)
    return yields._settle(w, tuple(actions), plan.probabilities.start)


# ------------------------------------------------------------------ the settled limit
def test_limit_closed_form_absorbing_and_periodic():
    # State 0 leaves for the absorbing state 1 with 0.2 and for the 2-cycle {2, 3} with 0.3
    # (it stays with 0.5): absorbed in 1 with 0.2 / 0.5, in the cycle with 0.6, which it
    # then splits evenly (its stationary distribution).
    p = np.array([[0.5, 0.2, 0.3, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]])
    chain = Chain(p, np.ones(4, dtype=bool))
    np.testing.assert_allclose(chain.limit(np.array([1.0, 0, 0, 0])), [0, 0.4, 0.3, 0.3], atol=1e-15)
    np.testing.assert_allclose(chain.limit(np.array([0.5, 0, 0.5, 0])), [0, 0.2, 0.4, 0.4], atol=1e-15)
    values = np.array([[1.0, 0], [2, 1], [3, 0], [5, 1]])
    # From 0: 0.4 * 2 + 0.6 * (3 + 5) / 2 in the first column; 0.4 + 0.3 in the second.
    np.testing.assert_allclose(chain.limit_values(values)[0], [0.8 + 2.4, 0.7], atol=1e-15)


def test_limit_three_state_class_stationary():
    # An irreducible 3-state chain whose stationary distribution is known: pi P = pi with
    # pi = (0.25, 0.5, 0.25) for this birth-death chain.
    p = np.array([[0.5, 0.5, 0.0], [0.25, 0.5, 0.25], [0.0, 0.5, 0.5]])
    chain = Chain(p, np.ones(3, dtype=bool))
    np.testing.assert_allclose(chain.limit(np.array([0.0, 0, 1])), [0.25, 0.5, 0.25], atol=1e-15)


@pytest.mark.parametrize("path", PARTS[:3], ids=lambda p: p.stem)
def test_limit_is_the_long_run_average_of_the_kernel(path):
    plan = analyze_part(path)
    w = plan_wobbles(plan)
    start = plan.probabilities.start
    for tilt in sorted(w.chosen.values()):
        chain = w.chain_at(tilt)
        kern = w.kernel(tilt)
        kern = kern if isinstance(kern, np.ndarray) else kern.toarray()
        v, acc = start.copy(), np.zeros_like(start)
        for i in range(4000):
            v = v @ kern
            if i >= 2000:
                acc += v
        limit = chain.limit(start)
        np.testing.assert_allclose(limit, acc / 2000, atol=1e-9)
        np.testing.assert_allclose(chain.limit(limit), limit, atol=1e-14)  # idempotent
        values = np.random.default_rng(0).random((len(start), 3))
        np.testing.assert_allclose(start @ chain.limit_values(values), limit @ values, atol=1e-12)


# ------------------------------------------------------------------ the search
def _enumerated(plan, best):
    """Per pose the largest settled yield over every sequence the search may take and the
    fewest steps reaching it, then the same for the worst start face's settled yield (each
    start face settled alone)."""
    w = plan_wobbles(plan)
    acts, K = best.actions, plan.feeder.max_wobbles
    out = {}
    seqs = [()] + [s for n in range(1, K + 1) for s in itertools.product(acts, repeat=n)
                   if all(a != b for a, b in zip(s, s[1:]))]
    dists = {s: yields._settle(w, s, plan.probabilities.start) for s in seqs}
    singles = np.eye(len(plan.probabilities.start))[list(best.starts)]
    each = {s: yields._settle(w, s, singles) for s in seqs}
    for pose, faces in enumerate(plan.poses.members):
        ys = {s: float(d[list(faces)].sum()) for s, d in dists.items()}
        worst = {s: float(e[:, list(faces)].sum(axis=1).min()) for s, e in each.items()}
        top, w_top = max(ys.values()), max(worst.values())
        out[pose] = (top, min(len(s) for s, y in ys.items() if y >= top - yields.TOL),
                     w_top, min(len(s) for s, y in worst.items() if y >= w_top - yields.TOL))
    return out


def _worst_settled(plan, actions, faces, starts) -> float:
    """The least over ``starts`` of each start face's settled yield of ``actions`` in ``faces``."""
    w = plan_wobbles(plan)
    return min(float(yields._settle(w, tuple(actions), np.eye(len(plan.probabilities.start))[f])[list(faces)].sum())
               for f in starts)


def _check_against_enumeration(plan):
    best = _best(plan)
    assert best.note == ""
    truth = _enumerated(plan, best)
    listed = {b.pose for b in best.poses}
    for pose, (top, fewest, _, _) in truth.items():  # a pose left out does best as dropped
        assert pose in listed or fewest == 0, pose
    assert best.worst_note == ""
    for b in best.poses:
        top, fewest, w_top, w_fewest = truth[b.pose]
        if b.forced and b.actions not in [()] and set(b.actions) - set(best.actions):
            continue  # (the planner's strategy, with an action the search does not take)
        assert b.proven
        assert b.settled == pytest.approx(top, abs=1e-9), b.pose
        if not b.forced:
            assert len(b.actions) == fewest, b.pose
        assert b.settled == pytest.approx(float(_settled(plan, b.actions)[list(b.faces)].sum()), abs=1e-12)
        # The worst start face: each start face alone, settled step by step.
        per = {f: float(yields._settle(plan_wobbles(plan), b.actions, np.eye(len(plan.probabilities.start))[f])
                        [list(b.faces)].sum()) for f in best.starts}
        assert b.worst_settled == pytest.approx(min(per.values()), abs=1e-12)
        assert b.worst_face == min(f for f, y in per.items() if y <= min(per.values()) + yields.WORST_ROUNDOFF)
        assert b.worst_settled <= b.settled + 1e-12
        # The strategy whose worst start face does best: the enumeration's best least, the
        # strategy above where it reaches it, else one of the fewest steps that does.
        if set(b.actions) <= set(best.actions):
            assert b.worst_start_proven
            assert b.worst_start_settled == pytest.approx(w_top, abs=1e-9), b.pose
            assert b.worst_start_settled >= b.worst_settled - 1e-12
            if b.worst_settled >= w_top - yields.TOL:
                assert b.worst_start_actions == b.actions
            else:
                assert len(b.worst_start_actions) == w_fewest, b.pose
        assert b.worst_start_settled == pytest.approx(
            _worst_settled(plan, b.worst_start_actions, b.faces, best.starts), abs=1e-12)
        assert b.worst_start_tilts == tuple(plan_wobbles(plan).chosen[k] for k in b.worst_start_actions)
    assert best.starts == tuple(np.flatnonzero(plan.probabilities.start > 0).tolist())
    return best


@pytest.mark.parametrize("path", PARTS, ids=lambda p: p.stem)
def test_search_finds_what_enumerating_every_sequence_finds(path):
    plan = analyze_part(path)
    best = _check_against_enumeration(plan)
    # The strategies searched are those that settle within the feeder's limit from every face.
    w = plan_wobbles(plan)
    for k in best.actions:
        reps = w.chain_at(w.chosen[k]).worst_repetitions(0.999, cap=51)
        assert reps is not None and reps <= 50


@pytest.mark.parametrize("path", [MESHES / "angle_block.STL", DEMO / "brackets" / "l_bracket.stl"],
                         ids=lambda p: p.stem)
def test_the_worst_start_faces_search_finds_what_enumerating_finds(path):
    # Dynamic plans where the strategy best for dropped parts strands those starting on face 0
    # (angle_block's pose 4, the L-bracket's pose 2) and another does better from every face.
    plan = analyze_part(path, params=PlanParams(model="dynamic"))
    best = _check_against_enumeration(plan)
    differ = [b for b in best.poses if b.worst_start_actions != b.actions]
    assert differ and all(b.worst_start_settled > b.worst_settled + 0.1 for b in differ)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), points=st.integers(7, 14))
def test_search_is_exact_on_random_polytopes(seed, points):
    mesh = trimesh.Trimesh(random_polytope(np.random.default_rng(seed), points)).convex_hull
    plan = analyze_part(mesh, feeder=Feeder(max_wobbles=2))
    if plan.probabilities is None:
        return
    _check_against_enumeration(plan)


def test_best_yield_beats_lying_as_dropped_and_keeps_the_forced_strategy():
    plan = analyze_part(MESHES / "angle_block.STL")
    best = _best(plan)
    start = plan.probabilities.start
    forced = dict(plan.poses.orientable)
    for b in best.poses:
        assert b.settled >= float(start[list(b.faces)].sum()) - 1e-12
        assert b.actions or b.forced  # (a pose that does best as dropped is left out)
        if b.forced:
            assert b.actions == tuple(forced[b.pose].actions)
    # Some pose no strategy forces gains from a strategy (else the search proves nothing here).
    assert any(not b.forced and b.actions and b.settled > start[list(b.faces)].sum() + 0.1 for b in best.poses)


def test_no_steps_allowed_leaves_the_drop_distribution():
    plan = analyze_part(MESHES / "featuretype.STL", feeder=Feeder(max_wobbles=0))
    best = _best(plan)
    assert all(b.forced for b in best.poses)  # (every other pose does best as dropped: left out)
    start = plan.probabilities.start
    for b in best.poses:
        if b.actions == ():
            assert b.settled == pytest.approx(float(start[list(b.faces)].sum()), abs=1e-15)


def test_limits_say_why(monkeypatch):
    plan = analyze_part(MESHES / "featuretype.STL")
    monkeypatch.setattr(yields, "MAX_ACTIONS", 2)
    b = _best(plan)
    assert b.poses == () and "performable actions, more than 2" in b.note
    monkeypatch.setattr(yields, "MAX_ACTIONS", 40)
    monkeypatch.setattr(yields, "MAX_SEQUENCES", 5)
    b = _best(plan)
    assert "not proven" in b.note and not any(p.proven for p in b.poses)
    assert "not proven" in b.worst_note and not any(p.worst_start_proven for p in b.poses)


def test_the_worst_start_faces_search_is_left_out_past_its_memory_and_says_so(monkeypatch):
    plan = analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"))
    monkeypatch.setattr(yields, "WORST_START_NUMBERS", len(plan.probabilities.start) - 1)
    b = yields.best_yields(plan)
    assert b.worst_note.startswith("not searched:") and b.poses
    assert all(p.worst_start_actions is None and p.worst_start_settled is None for p in b.poses)
    doc = plan_to_dict(plan, "angle_block")
    assert doc["best_yields"]["worst_start_note"] == b.worst_note
    assert all(e["worst_start_strategy"] is None for e in doc["best_yields"]["poses"])
    assert not any("from every start face" in line for line in best_yield_lines(doc))


def test_invariant_under_rotation_and_scale():
    mesh = trimesh.load(MESHES / "angle_block.STL", force="mesh")
    moved = mesh.copy()
    moved.apply_transform(trimesh.transformations.rotation_matrix(0.7, [1, 2, 3]))
    moved.apply_scale(3.0)
    a, b = _best(analyze_part(mesh)), _best(analyze_part(moved))
    # (Faces of equal area may swap ids: compare the poses' answers as sorted lists.)
    key = lambda best: sorted((round(p.settled, 9), len(p.actions)) for p in best.poses)
    assert key(a) == key(b)


# ------------------------------------------------------------------ Monte Carlo of the model
@pytest.mark.parametrize("path,model", [(MESHES / "angle_block.STL", "physical"),
                                        (DEMO / "misc" / "pebble.stl", "physical"),
                                        (MESHES / "angle_block.STL", "dynamic")],
                         ids=["angle_block", "pebble", "angle_block-dynamic"])
def test_monte_carlo_of_the_best_strategies(path, model):
    plan = analyze_part(path, params=PlanParams(model=model))
    w = plan_wobbles(plan)
    best = _best(plan)
    rng = np.random.default_rng(7)
    parts = 20_000
    for b in best.poses:
        if not b.actions:
            continue
        face = rng.choice(len(plan.probabilities.start), size=parts, p=plan.probabilities.start)
        for step in b.odds.steps:
            kern = w.kernel(step.tilt)
            cum = np.cumsum(kern if isinstance(kern, np.ndarray) else kern.toarray(), axis=1)
            for _ in range(400):  # enough wobbles to settle: the yield compared is the settled one
                u = rng.random(parts)
                face = np.minimum((u[:, None] > cum[face]).sum(axis=1), len(cum) - 1)
        measured = np.isin(face, b.faces).mean()
        sigma = np.sqrt(b.settled * (1 - b.settled) / parts)
        assert abs(measured - b.settled) <= 4 * sigma + 1e-3, (b.pose, measured, b.settled)


# ------------------------------------------------------------------ the document
def test_document_fields_and_text():
    plan = analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"))
    doc = plan_to_dict(plan, "angle_block")
    by = doc["best_yields"]
    assert by["actions_searched"] == list(_best(plan).actions)
    starts = dict(doc["start_distribution"])
    lines = best_yield_lines(doc)
    for entry in by["poses"]:
        assert entry["length"] == len(entry["strategy"]) == len(entry["tilts_deg"]) == len(entry["steps"])
        assert entry["settled_yield"] >= sum(starts.get(f, 0.0) for f in entry["faces"]) - 1e-9
        if entry["strategy"]:
            assert entry["repetitions"] == sum(s["repetitions"] for s in entry["steps"])
            assert entry["cycle_s"] == pytest.approx(entry["repetitions"] * doc["feeder"]["wobble_s"])
        assert ("low_yield" in entry["flags"]) == (entry["yield"] < doc["feeder"]["min_yield"])
        if not (entry["forced"] and entry["settled_yield"] >= 1 - 1e-9):
            line = next(x for x in lines if x.startswith(f"  pose {entry['pose']} ("))
            assert f"{100 * entry['settled_yield']:.4g} %" in line
            # The worst start face is said where it does worse than the mix.
            w = entry["worst_start"]
            assert w["face"] in by["start_faces"] and w["settled_yield"] <= entry["settled_yield"] + 1e-9
            said = f", {100 * w['settled_yield']:.4g} % from face {w['face']} alone"
            assert (said in line) == (f"{100 * w['settled_yield']:.4g}" != f"{100 * entry['settled_yield']:.4g}"), line
    # (angle_block's pose 4: the best settled strategy strands the parts that start on face 0.)
    four = next(e for e in by["poses"] if e["pose"] == 4)
    assert four["worst_start"] == {"face": 0, "settled_yield": 0.0} and four["settled_yield"] > 0.5
    # ... and another does better from every face; the line says so, the strategy's own steps.
    assert by["worst_start_note"] == ""
    w = four["worst_start_strategy"]
    assert w["strategy"] != four["strategy"] and w["proven"] and w["length"] == len(w["strategy"])
    assert w["face"] in by["start_faces"] and 0.5 < w["settled_yield"] <= four["settled_yield"]
    assert w["settled_yield"] == pytest.approx(_worst_settled(plan, w["strategy"], four["faces"], by["start_faces"]),
                                               abs=1e-9)
    line = next(x for x in lines if x.startswith("  pose 4 ("))
    assert (f"; from every start face at least {100 * w['settled_yield']:.4g} % with {w['length']} wobbles at "
            + ", ".join(f"{t:.2f}°" for t in w["tilts_deg"])) in line
    for entry in by["poses"]:  # (the same strategy: nothing more is said)
        if entry["worst_start_strategy"]["strategy"] == entry["strategy"] and entry["pose"] != 4:
            assert "from every start face" not in next((x for x in lines if x.startswith(f"  pose {entry['pose']} (")), "")
    json.dumps(doc, allow_nan=False)


@pytest.mark.parametrize("path", [DEMO / "brackets" / "l_bracket.stl", DEMO / "misc" / "pebble.stl"],
                         ids=lambda p: p.stem)
def test_document_is_the_same_from_a_plan_without_its_wobbles(path):
    # A plan from the cache has no kept wobbles: they are made afresh, with the same tilts
    # (a kernel the same whatever was made before it or with it).
    plan = analyze_part(path, params=PlanParams(model="dynamic"))
    again = pickle.loads(pickle.dumps(plan))
    assert json.dumps(plan_to_dict(plan, "p")["best_yields"]) == json.dumps(plan_to_dict(again, "p")["best_yields"])


def test_odds_of_a_best_strategy_are_those_of_a_reported_one():
    # The same fields, the same numbers, for a strategy that is both reported and best: the
    # document's pose entry and its best-yield entry of a forced pose.
    plan = analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"))
    doc = plan_to_dict(plan, "a")
    reported = {o["pose"]: o for o in doc["orientable_poses"]}
    forced = [b for b in doc["best_yields"]["poses"] if b["forced"]]
    assert forced and all(b["pose"] in reported for b in forced)
    for b in forced:
        o = reported[b["pose"]]
        assert b["strategy"] == o["strategy"] and b["tilts_deg"] == o["tilts_deg"]
        for key in ("yield", "repetitions", "expected_wobbles", "cycle_s"):
            assert b[key] == o[key], key
        assert [{k: v for k, v in s.items() if k != "distribution"} for s in o["steps"]] == b["steps"]


def test_text_stays_short_on_a_part_with_many_poses(any_model):
    # fuze.obj: 39 poses.  The highest yields are shown, a few of them, and the rest counted.
    plan = analyze_part(MESHES / "fuze.obj")
    doc = plan_to_dict(plan, "fuze")
    lines = best_yield_lines(doc)
    shown = [b for b in doc["best_yields"]["poses"] if not (b["forced"] and b["settled_yield"] >= 1 - 1e-9)]
    assert len(shown) > text.BEST_YIELDS_SHOWN
    # The header, the shown poses, the count of the others, the poses left out.
    assert len(lines) == 1 + text.BEST_YIELDS_SHOWN + 2
    assert lines[-2].strip().startswith(f"… and {len(shown) - text.BEST_YIELDS_SHOWN} more poses")
    rest = len(doc["poses"]) - len(doc["best_yields"]["poses"])
    assert rest > 0 and f"the other {rest} poses more often than it lies there as dropped" in lines[-1]
    top = sorted(b["settled_yield"] for b in shown)[::-1][:text.BEST_YIELDS_SHOWN]
    assert [f"{100 * y:.4g} %" in line for y, line in zip(top, lines[1:])] == [True] * len(top)


def test_a_target_no_strategy_reaches_gets_its_best_yield(any_model):
    plan = analyze_part(MESHES / "angle_block.STL", target="4,5")
    assert plan.target.strategy is None  # (else the planner's strategy would stand)
    best = _best(plan)
    t = best.target
    assert t.pose is None and t.faces == (4, 5) and not t.forced
    # A strategy for either pose also serves the union: the target does at least as well.
    by_pose = {b.faces: b.settled for b in best.poses}
    assert t.settled >= max(by_pose[(4,)], by_pose[(5,)]) - 1e-12
    truth = max(float(yields._settle(plan_wobbles(plan), s, plan.probabilities.start)[[4, 5]].sum())
                for s in [()] + [s for n in (1, 2, 3) for s in itertools.product(best.actions, repeat=n)
                                 if all(a != b for a, b in zip(s, s[1:]))])
    assert t.settled == pytest.approx(truth, abs=1e-9)
    doc = plan_to_dict(plan, "angle_block")
    assert doc["best_yields"]["target"]["faces"] == [4, 5]
    assert any(line.startswith("  the target (faces {4, 5}): ") for line in best_yield_lines(doc))

    assert plan_to_dict(analyze_part(MESHES / "angle_block.STL"), "a")["best_yields"]["target"] is None


def test_quasi_static_plans_say_to_plan_with_the_dynamic_model():
    # MuJoCo broke the quasi-static models' best strategies (validation/README.md): the
    # document says so instead of giving them.
    doc = plan_to_dict(analyze_part(MESHES / "angle_block.STL"), "a")
    assert doc["best_yields"] == {"actions_searched": [], "note": yields.QUASI_STATIC_NOTE, "poses": [],
                                  "target": None, "start_faces": [], "worst_start_note": yields.QUASI_STATIC_NOTE,
                                  "fixed_cycle": None}
    assert best_yield_lines(doc) == [f"Best yields: {yields.QUASI_STATIC_NOTE}"]
    dynamic = plan_to_dict(analyze_part(DEMO / "brackets" / "l_bracket.stl", params=PlanParams(model="dynamic")), "l")
    assert dynamic["best_yields"]["note"] == "" and dynamic["best_yields"]["poses"]


def test_summary_columns_give_the_highest_best_yield_of_a_pose_not_forced():
    from analyzer.catalog import PartSpec
    from analyzer.results import part_document, summary_row

    spec = PartSpec(id="a", file="a.stl")
    plan = analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"))
    doc = part_document(spec, "0" * 64, {"status": "ok", "doc": plan_to_dict(plan, "a")})
    row = summary_row(doc, cached=False, seconds=0.0)
    free = [b for b in _best(plan).poses if not b.forced]
    top = max(free, key=lambda b: b.settled)
    assert row["best_yield_pose"] == top.pose and row["best_yield"] == pytest.approx(top.settled, abs=1e-9)
    assert row["best_worst_start_yield"] == pytest.approx(top.worst_start_settled, abs=1e-9)
    assert top.worst_start_settled > top.worst_settled + 0.1  # (angle_block's pose 4: another strategy's)
    physical = part_document(spec, "0" * 64, {"status": "ok", "doc": plan_to_dict(analyze_part(MESHES / "angle_block.STL"))})
    assert summary_row(physical, cached=False, seconds=0.0)["best_yield"] is None


def test_a_kernel_that_cannot_be_made_leaves_the_document_standing(monkeypatch):
    """The search makes kernels at actions no strategy used; one that fails (a GeometryError
    injected into the dynamic sweep) leaves the part's document whole, its best yields a note."""
    import analyzer.probability as probability
    from analyzer.errors import GeometryError

    plan = analyze_part(DEMO / "brackets" / "l_bracket.stl", params=PlanParams(model="dynamic"))

    def broken(*args, **kwargs):
        raise GeometryError("test: no kernel")

    monkeypatch.setattr(probability, "wobble_kernels", broken)
    doc = plan_to_dict(plan, "l")
    assert doc["best_yields"]["poses"] == [] and doc["best_yields"]["note"] == "not searched: test: no kernel"
    assert doc["recommended"] is not None
    assert best_yield_lines(doc) == ["Best yields: not searched: test: no kernel"]
