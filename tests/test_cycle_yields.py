"""Best yields within a fixed cycle (yields.py, ``cycle_search``): a chain's distribution
after a given number of wobbles against closed forms and explicit matrix powers, the search
against every sequence enumerated, a Monte Carlo of its strategies, and the document's
fields, text and summary columns."""
from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analyzer import PlanParams, analyze_part, yields
from analyzer.catalog import CatalogError, PartSpec, load_catalog
from analyzer.feeder import Feeder
from analyzer.markov import Chain
from analyzer.probability import plan_wobbles
from analyzer.results import part_document, summary_row
from analyzer.serialize import plan_to_dict
from analyzer.shapes import random_polytope
from analyzer.spectrum import tilt_candidates
from analyzer.probability_fields import cycle_ranked
from analyzer.text import cycle_yield_lines

ROOT = Path(__file__).resolve().parent.parent
DEMO = ROOT / "catalogs" / "demo"
MESHES = ROOT / "tests" / "meshes"


# ------------------------------------------------------------------ a fixed number of wobbles
def test_after_closed_form_two_state_chain():
    # A part leaves face 0 for the absorbing face 1 with a = 0.3 a wobble: after B wobbles it
    # is still on 0 with (1 - a)^B.
    a = 0.3
    chain = Chain(np.array([[1 - a, a], [0.0, 1.0]]), np.ones(2, dtype=bool))
    for b in (1, 2, 7, 40):
        np.testing.assert_allclose(chain.after(np.array([1.0, 0.0]), b), [(1 - a) ** b, 1 - (1 - a) ** b],
                                   rtol=1e-13)
        # The expected value of the face's indicator of 1, from each face.
        np.testing.assert_allclose(chain.values_after(np.array([[0.0], [1.0]]), b)[:, 0], [1 - (1 - a) ** b, 1.0],
                                   rtol=1e-13)


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
def test_after_is_the_matrix_power_on_the_states(sparse):
    rng = np.random.default_rng(3)
    n = 450 if sparse else 12  # (more than markov.DENSE states: the chain stays sparse)
    states = np.ones(n, dtype=bool)
    states[[1, 5]] = False  # faces outside the states (unstable): closed off, they get 0
    p = np.zeros((n, n))
    idx = np.flatnonzero(states)
    for i in idx:
        to = rng.choice(idx, size=3, replace=False)
        p[i, to] = rng.dirichlet(np.ones(3))
    chain = Chain(sp.csr_matrix(p) if sparse else p, states)
    assert sp.issparse(chain.sub) == sparse
    start = rng.dirichlet(np.ones(n)) * states
    start /= start.sum()
    values = rng.random((n, 2))
    for b in (1, 3, 40):
        power = np.linalg.matrix_power(p, b)
        np.testing.assert_allclose(chain.after(start, b), start @ power, atol=1e-13)
        two = np.stack([start, np.roll(start, 1) * states])
        np.testing.assert_allclose(chain.after(two, b), two @ power, atol=1e-13)
        np.testing.assert_allclose(chain.values_after(values, b), (power @ values) * states[:, None], atol=1e-13)


# ------------------------------------------------------------------ the search on known chains
def _moves(chains, b):
    return [(lambda d, c=c: c.after(d, b), lambda v, c=c: c.values_after(v, b)) for c in chains]


def test_search_closed_form_two_stage_funnel():
    # Face 0 -> 1 only under move A (a a wobble), 1 -> 2 only under move B (b a wobble); B also
    # sends 0 to 3, from which nothing returns.  The target {2} within B wobbles a step: one
    # step of B gives nothing, A then B gives (1 - (1 - a)^W)(1 - (1 - b)^W), and repeating A
    # once more lifts the first factor to 1 - (1 - a)^2W.
    a, b, w = 0.05, 0.2, 10
    eye = np.eye(4)
    pa = eye.copy()
    pa[0] = [1 - a, a, 0, 0]
    pb = eye.copy()
    pb[0] = [0, 0, 0, 1]
    pb[1] = [0, 1 - b, b, 0]
    chains = [Chain(m, np.ones(4, dtype=bool)) for m in (pa, pb)]
    start = np.array([1.0, 0, 0, 0])
    ties, proven, levels = yields._search(_moves(chains, w), start, [(2,)], 3, repeat=True)
    assert proven
    one, two, three = (best[0] for best, _ in levels[1:])
    assert one == pytest.approx(0.0, abs=1e-15)
    assert two == pytest.approx((1 - (1 - a) ** w) * (1 - (1 - b) ** w), rel=1e-12)
    three_steps = max((1 - (1 - a) ** (2 * w)) * (1 - (1 - b) ** w),  # A A B
                      (1 - (1 - a) ** w) * (1 - (1 - b) ** (2 * w)))  # A B B
    assert three == pytest.approx(three_steps, rel=1e-12)
    # (One step does no better than none: the fewest steps for the best of one is none.)
    assert [first[0] for _, first in levels] == [(), (), (0, 1), (0, 0, 1)]
    # Without repetition (settled steps) neither A A nor B B is a sequence: three steps do
    # no better than A B (A B A ends as A B; B A B sends the part to 3).
    _, _, settled = yields._search(_moves(chains, w), start, [(2,)], 3, repeat=False)
    assert settled[3][0][0] == pytest.approx(two, rel=1e-12)


def test_worst_start_search_closed_form():
    # Faces 0, 1 the starts, 2 the target, 3 lost.  Move X takes 0 to 2 (x a wobble) but
    # sends 1 to 3; move Y takes 1 to 2 (y a wobble) and leaves 0 alone.  With W wobbles a
    # step, x1 = 1 - (1 - x)^W and so on: from the worst start, one step gives nothing, Y X
    # gives min(x1, y1), and three steps max(min(x1, y2), min(x2, y1)) (Y Y X or Y X X).
    # From the two starts half and half the best single step is Y already.
    x, y, w = 0.05, 0.2, 10
    eye = np.eye(4)
    px, py = eye.copy(), eye.copy()
    px[0], px[1] = [1 - x, 0, x, 0], [0, 0, 0, 1]
    py[1] = [0, 1 - y, y, 0]
    moves = _moves([Chain(m, np.ones(4, dtype=bool)) for m in (px, py)], w)
    x1, x2, y1, y2 = (1 - (1 - x) ** w, 1 - (1 - x) ** (2 * w), 1 - (1 - y) ** w, 1 - (1 - y) ** (2 * w))
    _, proven, levels = yields._search(moves, eye[[0, 1]], [(2,)], 3, repeat=True, keep=1)
    assert proven
    assert [best[0] for best, _ in levels] == pytest.approx([0.0, 0.0, min(x1, y1), max(min(x1, y2), min(x2, y1))],
                                                         rel=1e-12, abs=1e-15)
    assert [first[0] for _, first in levels][2:] == [(1, 0), (1, 0, 0)]
    _, _, mixed = yields._search(moves, np.array([0.5, 0.5, 0, 0]), [(2,)], 1, repeat=True, keep=1)
    assert mixed[1][0][0] == pytest.approx(y1 / 2, rel=1e-12) and mixed[1][1][0] == (1,)


def test_memory_limits_stop_the_worst_start_search(monkeypatch):
    plan = analyze_part(MESHES / "angle_block.STL", feeder=Feeder(max_wobbles=3, wobbles_per_step=40))
    n, starts = len(plan.probabilities.start), int((plan.probabilities.start > 0).sum())
    assert starts > 1
    # Room for the start distribution's sequences (n numbers each), not for the per-face ones.
    monkeypatch.setattr(yields, "MAX_NUMBERS", 60 * n)
    c = yields.cycle_yields(plan, any_model=True)
    assert c.worst_note == yields.STOPPED and not any(p.worst_proven for p in c.poses)
    monkeypatch.setattr(yields, "WORST_START_NUMBERS", starts * n - 1)
    c = yields.cycle_yields(plan, any_model=True)
    assert c.worst_note.startswith("not searched") and all(p.worst_front == () for p in c.poses)
    assert all(e.worst_face is None for p in c.poses for e in p.front)
    # (The settled best yields then name no worst start either.)
    assert all(b.worst_face is None and b.worst_settled is None for b in yields.best_yields(plan, any_model=True).poses)


# ------------------------------------------------------------------ the search on plans
def _truth(plan, cycle, worst=False):
    """Per pose (and the target) the best yield with at most d steps for every d, over every
    sequence of (action, tilt) moves the search may take, from explicit matrix powers: from
    the start distribution, or (``worst``) the least over the start faces alone."""
    w = plan_wobbles(plan)
    b, feeder, spectrum = cycle.wobbles, plan.feeder, plan.spectrum
    acc = math.radians(feeder.tilt_accuracy_deg)
    moves = []
    for k in cycle.actions:
        cands = tilt_candidates(float(spectrum.tilt_lo[k]), float(spectrum.tilt_hi[k]), feeder.max_tilt, acc)
        moves += [t for t in (set(cands) | {w.chosen[k]} if len(cands) > 1 else {w.chosen[k]})]
    assert len(moves) == cycle.moves
    powers = _powers(plan, set(moves), b)
    start = plan.probabilities.start
    starts = np.flatnonzero(start > 0)
    assert cycle.starts == tuple(starts.tolist())
    # level[d]: (sequences of d moves, starts, faces)
    level = [(np.eye(len(start))[starts] if worst else start[None, :])[None, :, :]]
    for _ in range(plan.feeder.max_wobbles):
        level.append(np.concatenate([level[-1] @ powers[t] for t in moves]))
    faces = [tuple(f) for f in plan.poses.members]
    return {p: list(itertools.accumulate((max(d[:, :, list(f)].sum(axis=2).min(axis=1)) for d in level), max))
            for p, f in enumerate(faces)}


def _powers(plan, tilts, b):
    """{tilt: the kernel searched at it to the power b} over every face (n x n)."""
    chains = plan_wobbles(plan).candidate_chains(set(tilts))
    powers = {}
    for t in set(tilts):
        full = np.zeros((len(plan.probabilities.start),) * 2)
        sub = chains[t].sub if isinstance(chains[t].sub, np.ndarray) else chains[t].sub.toarray()
        full[np.ix_(chains[t].idx, chains[t].idx)] = sub
        powers[t] = np.linalg.matrix_power(full, b)
    return powers


def _check_front(plan, cycle, tol):
    for worst in (False, True):
        truth = _truth(plan, cycle, worst)
        start = plan.probabilities.start
        starts = list(cycle.starts)
        listed = {c.pose for c in cycle.poses}
        if not worst:
            for pose, best in truth.items():  # a pose left out does no better than as dropped
                assert pose in listed or best[-1] < best[0] + yields.FRONT_GAIN, pose
        value = (lambda e: e.worst_yield) if worst else (lambda e: e.yield_)
        for c in cycle.poses:
            best = truth[c.pose]
            assert c.worst_proven if worst else c.proven
            front = c.worst_front if worst else c.front
            previous = float(min(f in c.faces for f in starts)) if worst else float(start[list(c.faces)].sum())
            for e in front:
                n = len(e.actions)
                assert value(e) >= previous + yields.FRONT_GAIN - tol  # (a longer strategy must gain)
                # (Yields within TOL are equal: the fewest steps, then the lowest moves, decide.)
                assert value(e) >= best[n] - yields.TOL - tol, (c.pose, n, worst)
                if e is not c.planner:  # (the planner's own may stand for an entry it matches)
                    assert value(e) <= best[n] + tol, (c.pose, n, worst)
                # The fewest steps for the gain: one step fewer did not gain enough.
                assert best[n - 1] < previous + yields.FRONT_GAIN + 2 * yields.TOL + tol, (c.pose, n, worst)
                previous = value(e)
            # The last entry is the best within the feeder's steps, to the front's gain.
            assert best[-1] < previous + yields.FRONT_GAIN + tol
    # Every strategy's worst start face and its yield, from the explicit powers.
    powers = _powers(plan, {t for c in cycle.poses for e in c.front + c.worst_front for t in e.tilts}, cycle.wobbles)
    for c in cycle.poses:
        for e in c.front + c.worst_front:
            d = np.eye(len(plan.probabilities.start))[list(cycle.starts)]
            for t in e.tilts:
                d = d @ powers[t]
            per = d[:, list(c.faces)].sum(axis=1)
            assert e.worst_yield == pytest.approx(per.min(), abs=1e-12)
            assert e.worst_face == cycle.starts[int(np.flatnonzero(per <= per.min() + yields.WORST_ROUNDOFF)[0])]


@pytest.mark.parametrize("path,wobbles,steps", [(MESHES / "angle_block.STL", 40, 3),
                                                (DEMO / "brackets" / "l_bracket.stl", 3, 3),
                                                (MESHES / "featuretype.STL", 12, 3)],
                         ids=["angle_block", "l_bracket", "feature"])
def test_front_is_what_enumerating_every_sequence_finds(path, wobbles, steps):
    plan = analyze_part(path, feeder=Feeder(max_wobbles=steps, wobbles_per_step=wobbles))
    cycle = yields.cycle_yields(plan, any_model=True)
    assert cycle.note == "" and cycle.poses
    _check_front(plan, cycle, tol=1e-12)
    # Some pose gains from a strategy in the cycle (else the comparison proves nothing).
    assert any(c.front for c in cycle.poses)
    assert any(c.worst_front for c in cycle.poses)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), points=st.integers(7, 14), wobbles=st.integers(1, 60))
def test_front_is_exact_on_random_polytopes(seed, points, wobbles):
    mesh = trimesh.Trimesh(random_polytope(np.random.default_rng(seed), points)).convex_hull
    plan = analyze_part(mesh, feeder=Feeder(max_wobbles=2, wobbles_per_step=wobbles))
    if plan.probabilities is None:
        return
    _check_front(plan, yields.cycle_yields(plan, any_model=True), tol=1e-12)


def test_forced_pose_gets_the_planners_strategy_within_the_cycle():
    plan = analyze_part(MESHES / "angle_block.STL", feeder=Feeder(wobbles_per_step=5))
    w = plan_wobbles(plan)
    cycle = yields.cycle_yields(plan, any_model=True)
    forced = dict(plan.poses.orientable)
    assert forced
    for c in cycle.poses:
        assert c.forced == (c.pose in forced)
        if not c.forced:
            assert c.planner is None
            continue
        own = c.planner
        assert own.actions == tuple(forced[c.pose].actions)
        assert own.tilts == tuple(w.chosen[k] for k in own.actions)
        d = plan.probabilities.start
        for t in own.tilts:
            k = w.kernel(t)
            d = d @ np.linalg.matrix_power(k if isinstance(k, np.ndarray) else k.toarray(), 5)
        assert own.yield_ == pytest.approx(float(d[list(c.faces)].sum()), abs=1e-12)
        assert own.settled == pytest.approx(1.0, abs=1e-9)  # (forced: certain once settled)


def test_limits_say_why(monkeypatch):
    plan = analyze_part(MESHES / "featuretype.STL")
    monkeypatch.setattr(yields, "MAX_ACTIONS", 2)
    c = yields.cycle_yields(plan, any_model=True)
    assert c.poses == () and "performable actions, more than 2" in c.note
    monkeypatch.setattr(yields, "MAX_ACTIONS", 40)
    monkeypatch.setattr(yields, "MAX_SEQUENCES", 5)
    c = yields.cycle_yields(plan, any_model=True)
    assert "not proven" in c.note and not any(p.proven for p in c.poses)


# ------------------------------------------------------------------ Monte Carlo of the model
def test_monte_carlo_of_the_front_on_a_dynamic_plan():
    plan = analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"),
                        feeder=Feeder(wobbles_per_step=6))
    w = plan_wobbles(plan)
    cycle = yields.cycle_yields(plan)
    rng = np.random.default_rng(11)
    parts = 20_000
    checked = 0
    for c in cycle.poses:
        for e in c.front:
            face = rng.choice(len(plan.probabilities.start), size=parts, p=plan.probabilities.start)
            for t in e.tilts:  # (the full kernels, not the coarser ones searched: within 5e-5)
                w.chain_at(t)
                kern = w.kernel(t)
                cum = np.cumsum(kern if isinstance(kern, np.ndarray) else kern.toarray(), axis=1)
                for _ in range(6):
                    face = np.minimum((rng.random(parts)[:, None] > cum[face]).sum(axis=1), len(cum) - 1)
            measured = np.isin(face, c.faces).mean()
            sigma = math.sqrt(e.yield_ * (1 - e.yield_) / parts)
            assert abs(measured - e.yield_) <= 4 * sigma + 1e-3, (c.pose, e.actions, measured, e.yield_)
            checked += 1
    assert checked


# ------------------------------------------------------------------ the document
@pytest.fixture(scope="module")
def dynamic_doc():
    plan = analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"),
                        feeder=Feeder(wobbles_per_step=6))
    return plan, plan_to_dict(plan, "angle_block")


def test_document_fields(dynamic_doc):
    plan, doc = dynamic_doc
    fc = doc["best_yields"]["fixed_cycle"]
    cycle = yields.cycle_yields(plan)
    assert fc["wobbles_per_step"] == doc["feeder"]["wobbles_per_step"] == 6
    assert fc["actions_searched"] == list(cycle.actions) and fc["moves_searched"] == cycle.moves
    assert [p["pose"] for p in fc["poses"]] == [c.pose for c in cycle.poses]
    for p, c in zip(fc["poses"], cycle.poses):
        assert p["faces"] == list(c.faces) and p["forced"] == c.forced and p["proven"] == c.proven
        assert len(p["front"]) == len(c.front)
        for e, ce in zip(p["front"], c.front):
            assert e["strategy"] == list(ce.actions) and e["length"] == len(ce.actions)
            assert len(e["tilts_deg"]) == len(e["windows_deg"]) == e["length"]
            for t, (lo, hi) in zip(e["tilts_deg"], e["windows_deg"]):
                assert lo < t < hi  # (a tilt inside its action's window)
            assert e["yield"] == pytest.approx(ce.yield_, abs=1e-9) and 0 <= e["yield"] <= 1
            assert e["settled_yield"] == pytest.approx(ce.settled, abs=1e-9) and 0 <= e["settled_yield"] <= 1
            assert e["wobbles"] == 6 * e["length"]
            assert e["cycle_s"] == pytest.approx(e["wobbles"] * doc["feeder"]["wobble_s"])
        assert (p["planner"] is None) == (c.planner is None)
        assert p["worst_start_proven"] == c.worst_proven
        assert [e["strategy"] for e in p["worst_start_front"]] == [list(e.actions) for e in c.worst_front]
        for e, ce in zip(p["front"] + p["worst_start_front"], c.front + c.worst_front):
            assert e["worst_start"]["face"] == ce.worst_face in fc["start_faces"]
            assert e["worst_start"]["yield"] == pytest.approx(ce.worst_yield, abs=1e-9)
            assert e["worst_start"]["yield"] <= e["yield"] + 1e-9  # (the worst start is no better than the mix)
    assert fc["start_faces"] == list(cycle.starts) and fc["worst_start_note"] == cycle.worst_note == ""
    assert any(p["worst_start_front"] for p in fc["poses"])
    # Deterministic: the same plan gives the same bytes.
    again = plan_to_dict(analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"),
                                      feeder=Feeder(wobbles_per_step=6)), "angle_block")
    assert json.dumps(again, sort_keys=True) == json.dumps(doc, sort_keys=True)


def test_text_lines(dynamic_doc):
    _, doc = dynamic_doc
    fc = doc["best_yields"]["fixed_cycle"]
    lines = cycle_yield_lines(doc)
    assert lines[0].startswith("Best yields within 6 wobbles a step")
    top = max((p for p in fc["poses"] if p["front"]), key=lambda p: (p["front"][-1]["yield"], -p["pose"]))
    line = next(x for x in lines if x.strip().startswith(f"pose {top['pose']} "))
    last = top["front"][-1]
    # (Four significant digits; six near certain, where a forced pose's strategies differ.)
    said = f"{100 * last['yield']:.6g}" if 0.999 <= last["yield"] < 1 else f"{100 * last['yield']:.4g}"
    assert f"{said} % in {last['length']} step" in line
    assert ", ".join(f"{t:.2f}°" for t in last["tilts_deg"]) in line
    # A forced pose's line names the planner's strategy where the front does not hold it.
    for p in fc["poses"]:
        said = [x for x in lines if x.strip().startswith(f"pose {p['pose']} ")]
        if not said or p["planner"] is None:
            continue
        own = p["planner"]
        apart = all((e["strategy"], e["tilts_deg"]) != (own["strategy"], own["tilts_deg"]) for e in p["front"])
        assert ("the planner's strategy" in said[0]) == apart, said[0]
        if apart:
            digits = 6 if 0.999 <= own["yield"] < 1 else 4
            assert f"the planner's strategy {100 * own['yield']:.{digits}g} % within the cycle" in said[0]
            w = own["worst_start"]
            wd = 6 if 0.999 <= w["yield"] < 1 else 4
            alone = f"{100 * own['yield']:.{digits}g} % within the cycle, {100 * w['yield']:.{wd}g} % from face {w['face']}"
            assert (alone in said[0]) == (f"{100 * w['yield']:.{wd}g}" != f"{100 * own['yield']:.{digits}g}"), said[0]
    assert any(p["planner"] is not None for p in fc["poses"])
    # Each pose's line says what its best strategy leaves from the worst start face, and the
    # best from every start face where another strategy does better.
    for p in fc["poses"]:
        said = [x for x in lines if x.strip().startswith(f"pose {p['pose']} ")]
        if not said or not p["front"]:
            continue
        last, worst = p["front"][-1], p["worst_start_front"]
        w = last["worst_start"]
        digits = 6 if 0.999 <= w["yield"] < 1 else 4
        shown = 6 if 0.999 <= last["yield"] < 1 else 4
        assert (f", {100 * w['yield']:.{digits}g} % from face {w['face']} alone" in said[0]) == \
            (f"{100 * w['yield']:.{digits}g}" != f"{100 * last['yield']:.{shown}g}"), said[0]
        other = worst and (worst[-1]["strategy"], worst[-1]["tilts_deg"]) != (last["strategy"], last["tilts_deg"])
        assert ("from every start face at least" in said[0]) == bool(other), said[0]
        if other:
            top = worst[-1]
            digits = 6 if 0.999 <= top["worst_start"]["yield"] < 1 else 4
            assert (f"from every start face at least {100 * top['worst_start']['yield']:.{digits}g} % in "
                    f"{top['length']} step" in said[0]) and f"({top['cycle_s']:g} s)" in said[0], said[0]
    # The block is in the plan's text answer.
    from analyzer.text import answer
    assert lines[0] in answer(doc, "angle_block")


def test_summary_columns(dynamic_doc):
    _, doc = dynamic_doc
    row = summary_row(part_document(PartSpec(id="a", file="a.stl"), "0" * 64, {"status": "ok", "doc": doc}),
                      cached=False, seconds=0.0)
    within = [p for p in doc["best_yields"]["fixed_cycle"]["poses"] if p["front"]]
    assert within
    top = max(p["front"][-1]["yield"] for p in within)
    assert row["cycle_yield"] == top
    pose = next(p for p in within if p["front"][-1]["yield"] == top)
    assert pose["pose"] == row["cycle_yield_pose"]
    assert row["cycle_worst_start_yield"] == pose["worst_start_front"][-1]["worst_start"]["yield"]
    # With no strategy that gains from the worst start face, lying as dropped: 0 where some
    # start face is not the pose's (plate_holes: its two big faces cannot be turned over).
    plate = plan_to_dict(analyze_part(MESHES / "plate_holes.STL", params=PlanParams(model="dynamic")), "p")
    row = summary_row(part_document(PartSpec(id="p", file="p.stl"), "0" * 64, {"status": "ok", "doc": plate}),
                      cached=False, seconds=0.0)
    top = cycle_ranked(plate["best_yields"]["fixed_cycle"])[0]
    assert top["worst_start_front"] == [] and row["cycle_worst_start_yield"] == 0.0
    physical = plan_to_dict(analyze_part(MESHES / "angle_block.STL"), "a")
    assert physical["best_yields"]["fixed_cycle"] is None
    assert cycle_yield_lines(physical) == []


# ------------------------------------------------------------------ the feeder's number
@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "40"])
def test_wobbles_per_step_must_be_a_positive_integer(bad):
    with pytest.raises(ValueError, match="wobbles_per_step must be a positive integer"):
        Feeder(wobbles_per_step=bad)


def test_manifest_and_command_line_take_wobbles_per_step(tmp_path, capsys):
    from analyzer.cli import main

    (tmp_path / "a.stl").write_bytes((MESHES / "angle_block.STL").read_bytes())
    (tmp_path / "catalog.toml").write_text('[feeder]\nwobbles_per_step = 12\n\n[[part]]\nid = "a"\nfile = "a.stl"\n')
    assert load_catalog(tmp_path).feeder.wobbles_per_step == 12
    (tmp_path / "catalog.toml").write_text('[feeder]\nwobbles_per_step = 0\n\n[[part]]\nid = "a"\nfile = "a.stl"\n')
    with pytest.raises(CatalogError, match="wobbles_per_step"):
        load_catalog(tmp_path)
    (tmp_path / "catalog.toml").write_text('[feeder]\nwobbles_per_step = "x"\n\n[[part]]\nid = "a"\nfile = "a.stl"\n')
    with pytest.raises(CatalogError, match="wobbles_per_step"):
        load_catalog(tmp_path)
    assert main(["plan", str(tmp_path / "a.stl"), "--model", "dynamic", "--wobbles-per-step", "7", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["feeder"]["wobbles_per_step"] == 7 == doc["best_yields"]["fixed_cycle"]["wobbles_per_step"]
    assert main(["plan", str(tmp_path / "a.stl"), "--wobbles-per-step", "0"]) == 2
    assert "wobbles_per_step must be a positive integer, got 0" in capsys.readouterr().err


def test_a_target_gets_its_front_within_the_cycle():
    # A target that is one pose's faces gets that pose's front; the union of two poses does
    # at least as well as either, and the text names it first.
    plan = analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"), target="4",
                        feeder=Feeder(wobbles_per_step=6))
    cycle = yields.cycle_yields(plan)
    t, pose4 = cycle.target, next(c for c in cycle.poses if c.faces == (4,))
    assert t.pose is None and t.faces == (4,)
    assert [(e.actions, e.tilts, e.yield_) for e in t.front] == [(e.actions, e.tilts, e.yield_) for e in pose4.front]
    both = yields.cycle_yields(analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"),
                                            target="4,5", feeder=Feeder(wobbles_per_step=6)))
    five = next(c for c in both.poses if c.faces == (5,))
    assert both.target.faces == (4, 5)
    assert both.target.front[-1].yield_ >= max(pose4.front[-1].yield_, five.front[-1].yield_) - 1e-12
    doc = plan_to_dict(analyze_part(MESHES / "angle_block.STL", params=PlanParams(model="dynamic"), target="4,5",
                                    feeder=Feeder(wobbles_per_step=6)), "a")
    fc = doc["best_yields"]["fixed_cycle"]
    assert fc["target"]["faces"] == [4, 5] and "pose" not in fc["target"]
    assert cycle_yield_lines(doc)[1].startswith("  the target (faces {4, 5}): ")


def test_text_of_a_forced_pose_nothing_within_the_cycle_serves():
    # A forced pose whose front is empty (no strategy within the cycle gains 0.1 percentage
    # point over lying as dropped) still says how its planner's strategy does there.
    planner = {"strategy": [3], "length": 1, "tilts_deg": [41.5], "windows_deg": [[40.0, 43.0]], "yield": 0.2512,
               "settled_yield": 1.0, "wobbles": 2, "cycle_s": 4.0}
    doc = {"best_yields": {"fixed_cycle": {
        "wobbles_per_step": 2, "actions_searched": [3], "moves_searched": 1, "note": "", "target": None,
        "poses": [{"pose": 1, "faces": [1], "front": [], "planner": planner, "forced": True, "proven": True}]}}}
    lines = cycle_yield_lines(doc)
    assert lines[0].startswith("Best yields within 2 wobbles a step")
    assert lines[1] == ("  pose 1 (face 1): no strategy within the cycle does better than lying as dropped; "
                        "the planner's strategy 25.12 % within the cycle (100 % once settled)")
