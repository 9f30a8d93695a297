"""Probabilities on top of the plan (analyzer/probability.py and its fields in the JSON,
the tilt rule in spectrum.py, the recommendation's tie-break, the flags, the summary and
the `analyzer plan` answer)."""
import json
import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix

from analyzer import analyze_part, drop_distribution, wobble_kernel
from analyzer import markov
from analyzer.feeder import Feeder
from analyzer.flags import CODES, part_flags
from analyzer.recommend import recommended
from analyzer.results import summary_frame, summary_row
from analyzer.serialize import dumps, plan_to_dict
from analyzer.shapes import Coin, box, random_polytope
from analyzer.spectrum import TILT_CANDIDATES, tilt_range
from analyzer.text import answer
from parts import UNLIMITED


@pytest.fixture(scope="module")
def coin():
    c = Coin()
    plan = analyze_part(c.mesh(), com=c.com)
    return plan, plan_to_dict(plan)


def test_document_fields(coin):
    plan, doc = coin
    assert doc["drop_model"] == "quasi-static" and doc["wobble_model"] == "quasi-static"
    assert sum(f["drop_probability"] for f in doc["faces"]) == pytest.approx(1.0, abs=1e-8)
    assert all(f["settles_on"] == f["id"] for f in doc["faces"] if f["stable"])
    assert [p for _, p in doc["start_distribution"]] == [f["drop_probability"] for f in doc["faces"]
                                                         if f["drop_probability"] > 0]
    best = doc["recommended"]
    (step,) = best["steps"]
    assert step["tilt_deg"] == best["tilts_deg"][0]
    assert best["repetitions"] == step["repetitions"] >= 1
    assert best["cycle_s"] == best["repetitions"] * doc["feeder"]["wobble_s"]
    assert best["expected_wobbles"] == step["expected_wobbles"] > 0
    assert best["yield"] == pytest.approx(dict(step["distribution"])[0], abs=1e-9)
    assert best["yield"] >= Feeder().settle_probability - 1e-9  # one step settled with q
    assert sum(p for _, p in step["distribution"]) == pytest.approx(1.0, abs=1e-8)
    assert doc["kernel_check"] == {"outside_graph": [], "differs": []}
    assert np.allclose(drop_distribution(plan), [f["drop_probability"] for f in doc["faces"]], atol=1e-9)


def test_byte_identical_documents():
    c = Coin()
    a = dumps(plan_to_dict(analyze_part(c.mesh(), com=c.com)))
    b = dumps(plan_to_dict(analyze_part(c.mesh(), com=c.com)))
    assert a == b
    json.loads(a)


def test_repetitions_are_the_chains_N_q(coin):
    """The step's repetitions and distribution are the Markov chain's at the step's tilt,
    from the drop distribution."""
    plan, doc = coin
    best = doc["recommended"]
    p = wobble_kernel(plan, best["tilts_deg"][0])
    start = drop_distribution(plan)
    n = best["repetitions"]
    # Unsettled mass: outside face 0 (the only recurrent face at this tilt).
    unsettled = lambda v: 1 - v[0]
    v = start.copy()
    for _ in range(n - 1):
        v = v @ p
    assert unsettled(v) > 1 - 0.999
    v = v @ p
    assert unsettled(v) <= 1 - 0.999
    assert np.allclose([dict(best["steps"][0]["distribution"]).get(f, 0.0) for f in range(plan.faces.n)], v,
                       atol=1e-9)


def test_tilt_minimises_the_slowest_start_within_the_accuracy():
    plan = analyze_part(box(3, 2, 1))
    ((k, chosen),) = plan.probabilities.tilts  # the one action the strategies use
    sp, fd = plan.spectrum, plan.feeder
    assert sp.tilt[k] == chosen
    # The interval the tilt rule works in: the robust window (margins.py) where usable.
    assert sp.window_lo[k] <= sp.tilt_lo[k] < sp.tilt_hi[k] <= sp.window_hi[k]
    first, last = tilt_range(sp.tilt_lo[k], sp.tilt_hi[k], fd.max_tilt, math.radians(fd.tilt_accuracy_deg))
    assert first - 1e-12 <= chosen <= last + 1e-12
    assert math.degrees(chosen - sp.tilt_lo[k]) >= fd.tilt_accuracy_deg - 1e-9
    stable = plan.transitions.stable
    moving = stable & ~(plan.hierarchy.recurrent_at(k) & plan.hierarchy.resting)

    def cost(t):
        p = csr_matrix(wobble_kernel(plan, math.degrees(t)))
        w = markov.worst(p, stable, fd.settle_probability, cap=fd.max_repetitions + 1)
        return int((markov.recurrent_states(p, stable) & moving).sum()), w.repetitions, w.expected

    best_cost = cost(chosen)
    for t in np.linspace(first, last, TILT_CANDIDATES):
        other = cost(t)
        assert best_cost[:2] < other[:2] or (best_cost[:2] == other[:2] and best_cost[2] <= other[2] + 1e-9)
    # A steeper tilt tips more often here: the top of the allowed range, not the middle.
    assert chosen == pytest.approx(last) and chosen > (sp.tilt_lo[k] + sp.tilt_hi[k]) / 2


def test_a_narrow_window_keeps_its_middle():
    plan = analyze_part(box(3, 2, 1), feeder=Feeder(tilt_accuracy_deg=20.0))
    sp = plan.spectrum
    for k, tilt in plan.probabilities.tilts:
        assert tilt == pytest.approx((sp.tilt_lo[k] + min(sp.tilt_hi[k], plan.feeder.max_tilt)) / 2)


def test_given_initial_faces_condition_the_drop_distribution():
    plan = analyze_part(box(3, 2, 1), initial=[0, 2])
    start = plan.probabilities.start
    drop = drop_distribution(plan)
    assert set(np.flatnonzero(start)) == {0, 2}
    assert start[0] / start[2] == pytest.approx(drop[0] / drop[2])


def test_multi_face_outcome_splits_the_parts():
    doc = plan_to_dict(analyze_part(box(3, 2, 1)))
    best = doc["recommended"]
    assert best["faces"] == [0, 1]
    final = dict(best["steps"][-1]["distribution"])
    assert final[0] == pytest.approx(final[1], abs=1e-6)  # the two largest faces, alike by symmetry
    assert best["yield"] == pytest.approx(final[0] + final[1], abs=1e-8)
    text = "\n".join(answer(doc, "brick"))
    assert "ends on face 0 in 49.9" in text or "ends on face 1 in 49.9" in text
    assert f"wobble {best['repetitions']} times" in text


def test_fewest_expected_wobbles_breaks_a_tie_in_length_and_margin(coin):
    """Two pose strategies alike in length and COM margin: the one with fewer expected
    wobbles is recommended, even against a wider window; with equal expected wobbles, the
    wider window.  A larger COM margin comes first."""
    _, doc = coin
    doc = json.loads(json.dumps(doc))
    base = {k: v for k, v in doc["orientable_poses"][0].items() if k != "robust_alternative"}
    slow = dict(base, pose=1, faces=[1], outcome=[1], expected_wobbles=base["expected_wobbles"] + 5,
                min_window_deg=base["min_window_deg"] + 9)
    doc["orientable_poses"] = [slow, base]
    assert recommended(doc)["faces"] == [0]  # fewer expected wobbles beats a wider window
    slow["expected_wobbles"] = base["expected_wobbles"]
    assert recommended(doc)["faces"] == [1]  # equal: the wider window
    slow["expected_wobbles"] = base["expected_wobbles"] + 5
    slow["com_margin"] = dict(base["com_margin"], radius_with_tilt_error=2 * base["com_margin"]["radius_with_tilt_error"])
    assert recommended(doc)["faces"] == [1]  # the larger COM margin first


def test_flags_slow_to_settle_and_low_yield(coin):
    _, doc = coin
    doc = json.loads(json.dumps(doc))
    reps = doc["recommended"]["repetitions"]
    doc["feeder"]["max_repetitions"] = reps - 1
    doc["feeder"]["min_yield"] = 0.9999
    flags = {f["code"]: f["reason"] for f in part_flags(doc)}
    assert list(flags) == ["slow_to_settle", "low_yield"]
    assert f"needs {reps} wobbles" in flags["slow_to_settle"] and f"limit of {reps - 1}" in flags["slow_to_settle"]
    assert "99.99 %" in flags["low_yield"]
    # Appended as they came, except that the replay's flag stays last (it is added after the others).
    assert CODES[-4:] == ("slow_to_settle", "low_yield", "table_too_fast", "fails_in_simulation")
    doc["feeder"]["max_repetitions"] = reps
    doc["feeder"]["min_yield"] = 0.99
    assert part_flags(doc) == []


def test_summary_columns(coin):
    _, doc = coin
    doc = dict(doc, part="coin", status="ok", source={"file": "coin.stl", "sha256": ""}, notes=None)
    row = summary_row(doc, cached=False, seconds=0.1)
    best = doc["recommended"]
    assert (row["yield"], row["repetitions"], row["expected_wobbles"], row["cycle_s"]) == (
        best["yield"], best["repetitions"], best["expected_wobbles"], best["cycle_s"])
    df = summary_frame([row])
    assert str(df["repetitions"].dtype) == "Int64" and str(df["yield"].dtype) == "float64"


def test_answer_says_how_many_times(coin):
    _, doc = coin
    best = doc["recommended"]
    text = "\n".join(answer(doc, "coin"))
    assert f"tilt the table to {best['tilts_deg'][0]:.2f}°" in text
    assert f"and wobble {best['repetitions']} times" in text
    assert f"{best['cycle_s']:.4g} s per part" in text


def test_kernel_check_finds_no_move_outside_the_graph_on_polytopes_without_pivots():
    """Where no face's flat settling pivots about a vertex, every move of the kernel is a
    path of the planner's graph; where the graph lets a face go two ways the check says
    which way the flow goes."""
    found_differs = False
    for seed in range(12):
        rng = np.random.default_rng(seed)
        pts = random_polytope(rng, 12)
        plan = analyze_part(pts, com=0.6 * pts.mean(axis=0) + 0.4 * pts[seed % 12], feeder=UNLIMITED)
        c = plan.probabilities.check
        pivots = {(0, f, t) for k, f, t in c.outside_graph if k == 0}
        if not pivots:
            assert all(k != 0 for k, *_ in c.outside_graph)
        for k, f, graph, physics in c.differs:
            if k == 0:
                found_differs = True
                assert len(physics) == 1 and (physics[0] in graph or (0, f, physics[0]) in c.outside_graph)
    assert found_differs


def test_probabilities_survive_a_failed_drop_model(monkeypatch):
    """A hull the drop model cannot use leaves the plan intact, says why, and writes nulls."""
    import analyzer.analyze as A
    from analyzer.errors import GeometryError

    class Broken:
        def __init__(self, *args, **kwargs):
            raise GeometryError("test: inconsistent hull")

    monkeypatch.setattr(A, "Wobbling", Broken)
    plan = analyze_part(box(1, 1, 1))
    doc = plan_to_dict(plan)
    assert plan.probabilities is None and any("no drop or wobble probabilities" in w for w in plan.warnings)
    assert doc["faces"][0]["drop_probability"] is None and doc["recommended"]["yield"] is None
    assert part_flags(doc) == [f for f in part_flags(doc) if f["code"] not in ("slow_to_settle", "low_yield")]
