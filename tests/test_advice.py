"""What would fix a hard part (analyzer/advice.py): apply the proposed feeder limit or
centre-of-mass shift, plan again from the mesh, and get what the advice promised; the
feeder limits against the coin's closed forms; the fragile_com flag, the recommendation's
tie-breaker, the summary columns and the settings."""
import copy
import math
from pathlib import Path

import numpy as np
import pytest

from analyzer import PlanParams, analyze_part
from analyzer.advice import PROBLEMS, _Replanner, advice
from analyzer.catalog import CatalogError, load_catalog
from analyzer.feeder import Feeder
from analyzer.poses import PoseDeclaration
from analyzer.recommend import recommended
from analyzer.results import summary_frame, summary_row
from analyzer.serialize import judged, plan_to_dict
from analyzer.shapes import Coin, box, wedge
from analyzer.text import answer

MESHES = Path(__file__).parent / "meshes"


def codes(doc):
    return [f["code"] for f in doc["flags"]]


def problems(doc):
    return [c for c in codes(doc) if c in PROBLEMS]


#: The centred coin with a marked top (the demo's coin_marked): top and bottom differ for
#: assembly, and with the centre of mass in the middle no wobble tells them apart.
MARKED = PoseDeclaration(marked=((1,),))


def test_com_shift_makes_a_symmetric_part_orientable(tmp_path):
    """The marked centred coin and a brick whose faces are declared distinct cannot be
    forced into one pose; the advised shift, applied to the mesh's own plan, gives the
    promised strategy with no flag left."""
    for mesh, declared in ((Coin(delta=0.0).mesh(), MARKED), (box(2.0, 1.4, 0.8), PoseDeclaration(distinct=True))):
        doc = plan_to_dict(analyze_part(mesh, declared_poses=declared))
        assert "no_single_pose" in codes(doc)
        (shift,) = [a for a in doc["advice"] if a["kind"] == "com_shift"]
        assert shift["value"] > 0
        com = np.asarray(doc["com"]) + np.asarray(shift["shift"])
        np.testing.assert_allclose(com, shift["com"], atol=1e-9)
        again = plan_to_dict(analyze_part(mesh, com=com, declared_poses=declared))
        best = again["recommended"]
        assert problems(again) == [] and best["faces"] == shift["faces"] and len(best["poses"]) == 1
        assert best["strategy"] == shift["strategy"] and best["tilts_deg"] == pytest.approx(shift["tilts_deg"])
        assert best["com_margin"]["radius_with_tilt_error"] >= again["com_tolerance"]["radius"]
        assert math.isclose(np.linalg.norm(shift["shift"]), shift["value"], rel_tol=1e-9)
        assert "moving the centre of mass by" in shift["text"]


def test_com_shift_makes_a_fragile_plan_robust():
    mesh = wedge(2.0, 1.0, 0.7)
    doc = plan_to_dict(analyze_part(mesh))
    assert codes(doc) == ["fragile_com"]
    (shift,) = doc["advice"]
    again = plan_to_dict(analyze_part(mesh, com=shift["com"]))
    assert problems(again) == [] and again["recommended"]["faces"] == shift["faces"]


def coin_plan(**feeder):
    c = Coin()
    return analyze_part(c.mesh(), com=c.com, feeder=Feeder(**feeder))


def test_max_tilt_advice_is_the_closed_form_window_start_plus_accuracy():
    """The coin needs a tilt above 90° - alpha; with the accuracy a, the smallest maximum
    tilt is 90° - alpha + a (rounded up to 0.01°), and 0.01° less is not enough."""
    alpha = math.degrees(Coin().angles["alpha"])
    plan = coin_plan(max_tilt_deg=70.0, tilt_accuracy_deg=1.0)
    doc = plan_to_dict(plan)
    assert "tilt_too_steep" in codes(doc)
    (tilt,) = [a for a in doc["advice"] if a["kind"] == "max_tilt"]
    assert tilt["value"] == math.ceil((90 - alpha + 1.0) * 100) / 100 == 71.71 and tilt["current"] == 70.0
    fixed = plan_to_dict(coin_plan(max_tilt_deg=tilt["value"], tilt_accuracy_deg=1.0))
    assert "tilt_too_steep" not in codes(fixed) and fixed["recommended"]["faces"] == [0] == tilt["faces"]
    short = plan_to_dict(coin_plan(max_tilt_deg=tilt["value"] - 0.01, tilt_accuracy_deg=1.0))
    assert "tilt_too_steep" in codes(short) or "window_too_narrow" in codes(short)
    assert "71.71°" in tilt["text"] and "still flagged fragile_com" in tilt["text"]
    assert tilt["flags"] == codes(fixed)


def test_tilt_accuracy_advice_is_the_closed_form_window_width():
    a = Coin().angles
    width = math.degrees(a["alpha"] - a["beta"])  # 5.2538°
    doc = plan_to_dict(coin_plan(tilt_accuracy_deg=6.0, max_tilt_deg=90.0))
    (acc,) = [x for x in doc["advice"] if x["kind"] == "tilt_accuracy"]
    assert acc["value"] == math.floor(width * 100) / 100 == 5.25
    fixed = plan_to_dict(coin_plan(tilt_accuracy_deg=acc["value"], max_tilt_deg=90.0))
    assert "window_too_narrow" not in codes(fixed) and fixed["recommended"]["faces"] == [0]


def test_tilt_accuracy_advice_for_a_fragile_plan():
    """A plan robust to the COM tolerance with exact tilts, fragile with the feeder's tilt
    error, is fixed by an accuracy of twice its tilt margin."""
    plan = coin_plan(tilt_accuracy_deg=3.5, max_tilt_deg=90.0)
    doc = plan_to_dict(plan)
    m = doc["recommended"]["com_margin"]
    assert codes(doc) == ["fragile_com"] and m["radius"] >= doc["com_tolerance"]["radius"]
    (acc,) = [x for x in doc["advice"] if x["kind"] == "tilt_accuracy"]
    assert acc["value"] <= 2 * m["tilt_margin_deg"] + 1e-9 and acc["value"] >= 0.99 * 2 * m["tilt_margin_deg"]
    assert codes(plan_to_dict(coin_plan(tilt_accuracy_deg=acc["value"], max_tilt_deg=90.0))) == []


def test_max_wobbles_advice():
    doc = plan_to_dict(coin_plan(max_wobbles=0, max_tilt_deg=90.0))
    (wob,) = [x for x in doc["advice"] if x["kind"] == "max_wobbles"]
    assert wob["value"] == 1 and codes(plan_to_dict(coin_plan(max_wobbles=1, max_tilt_deg=90.0))) == []


def test_no_advice_without_a_problem_and_the_budget_holds():
    assert plan_to_dict(coin_plan())["advice"] == []
    plan = analyze_part(Coin(delta=0.0).mesh(), params=PlanParams(advice_budget=0), declared_poses=MARKED)
    assert plan_to_dict(plan)["advice"] == [] and "no_single_pose" in codes(plan_to_dict(plan))
    plan = analyze_part(Coin(delta=0.0).mesh(), params=PlanParams(advice_budget=5), declared_poses=MARKED)
    counted = []

    def judge(p):
        counted.append(p)
        return judged(p)
    advice(plan, plan_to_dict(plan, advise=False), judge)
    assert 0 < len(counted) <= 5


def test_planning_again_for_another_feeder_reuses_the_classes():
    plan = coin_plan()
    again = analyze_part(plan, feeder=Feeder(max_tilt_deg=75.0))
    assert again.hierarchy is plan.hierarchy and again.faces is plan.faces
    fresh = analyze_part(Coin().mesh(), com=Coin().com, feeder=Feeder(max_tilt_deg=75.0))
    assert plan_to_dict(again, advise=False)["outcomes"] == plan_to_dict(fresh, advise=False)["outcomes"]
    moved = analyze_part(plan, com=(0.0, 0.0, -0.08))
    assert moved.hierarchy is not plan.hierarchy and moved.com_source == "given"
    assert _Replanner(plan, judged, 1)(com=(0.0, 0.0, 5.0)) is None  # outside the part: no plan


def test_planning_again_for_another_feeder_reuses_the_wobbles_and_changes_no_result():
    # The drop model and the kernels do not depend on the feeder: a part planned again with
    # another tilt accuracy or maximum tilt shares them, and its document is the one a
    # fresh plan with that feeder gets, byte for byte.
    from analyzer.probability import WOBBLINGS
    from analyzer.serialize import dumps

    params = PlanParams(advice_budget=0)
    mesh = MESHES / "plate_holes.STL"
    plan = analyze_part(mesh, params=params)
    for feeder in (Feeder(tilt_accuracy_deg=0.25), Feeder(max_tilt_deg=40.0), Feeder(settle_probability=0.9)):
        again = analyze_part(plan, params=params, feeder=feeder)
        assert WOBBLINGS[again].made is WOBBLINGS[plan].made
        assert WOBBLINGS[again].drop is WOBBLINGS[plan].drop
        fresh = plan_to_dict(analyze_part(mesh, params=params, feeder=feeder))
        # (a plan from hull faces does not know the file's triangles)
        fresh.update(com_source="given", n_triangles=0, watertight=False)
        assert dumps(plan_to_dict(again)) == dumps(fresh)
    moved = analyze_part(plan, params=params, com=plan.com + 0.01 * plan.faces.normals[0])
    assert WOBBLINGS[moved].drop is not WOBBLINGS[plan].drop  # another COM: its own drop model


# -- the flag, the recommendation, the summary, the settings --------------------------

def test_fragile_com_flag_names_the_limit_and_follows_the_tolerance():
    mesh = wedge(2.0, 1.0, 0.7)
    doc = plan_to_dict(analyze_part(mesh))
    (flag,) = doc["flags"]
    m = doc["recommended"]["com_margin"]
    assert flag["code"] == "fragile_com" and m["limit_with_tilt_error"]["text"] in flag["reason"]
    assert m["radius_with_tilt_error"] < doc["com_tolerance"]["radius"]
    tol = 0.9 * m["radius_with_tilt_error"]
    assert codes(plan_to_dict(analyze_part(mesh, params=PlanParams(com_tolerance=tol)))) == []


def _with_margin(entry, radius):
    out = copy.deepcopy(entry)
    out["com_margin"] = {**out["com_margin"], "radius_with_tilt_error": radius}
    return out


def test_recommendation_prefers_the_larger_com_margin_at_equal_length():
    doc = plan_to_dict(analyze_part(box(2.0, 1.4, 0.8), com=(0.1, 0.05, -0.12)))
    single = doc["orientable_poses"]
    assert single
    a = copy.deepcopy(single[0])
    other = next(f for f in range(len(doc["faces"])) if f not in a["outcome"])
    b = {**_with_margin(a, a["com_margin"]["radius_with_tilt_error"] * 2), "outcome": [other],
         "min_window_deg": a["min_window_deg"] / 2}
    doc["orientable_poses"] = [a, b]
    best = recommended(doc)
    assert best["faces"] == [other] and "centre-of-mass margin" in best["reason"]
    doc["orientable_poses"] = [a, {**b, "length": a["length"] + 1, "strategy": a["strategy"] * 2,
                                   "tilts_deg": a["tilts_deg"] * 2, "windows_deg": a["windows_deg"] * 2}]
    assert recommended(doc)["faces"] == a["outcome"]  # fewer wobbles first
    # A more robust alternative into the same faces, as long: chosen, and said so.
    alt = {k: v for k, v in _with_margin(a, a["com_margin"]["radius_with_tilt_error"] * 3).items()
           if k not in ("pose", "faces", "outcome")}
    doc["orientable_poses"] = [{**a, "robust_alternative": alt}]
    best = recommended(doc)
    assert best["alternative"] is True and best["faces"] == a["outcome"] and "robust_alternative" not in best
    assert best["com_margin"]["radius_with_tilt_error"] == alt["com_margin"]["radius_with_tilt_error"]


def test_robust_alternatives_are_valid_and_more_robust():
    """Where the planner found a more robust alternative, it reaches the same faces in no
    more wobbles (checked by simulation) with a larger margin on the feeder."""
    from analyzer.strategy import Planner

    found = 0
    rng = np.random.default_rng(0)
    for _ in range(40):
        pts = rng.normal(size=(int(rng.integers(10, 40)), 3)) * [1.4, 1.0, 0.7]
        plan = analyze_part(pts, feeder=Feeder(tilt_accuracy_deg=0.2, max_wobbles=5))
        planner = Planner(plan.hierarchy, plan.spectrum)
        for s in plan.outcomes:
            alt = plan.margins.alternative(s)
            if alt is None:
                continue
            found += 1
            assert len(alt.actions) <= len(s.actions) and alt.outcome == s.outcome
            assert planner.apply(planner.resting, alt.actions) & ~planner.encode(s.outcome) == 0  # resting-face bits
            assert plan.margins.of(alt).radius_with_tilt_error > plan.margins.of(s).radius_with_tilt_error
    assert found >= 1


def test_summary_columns_and_plan_text_show_the_margin():
    c = Coin()
    doc = plan_to_dict(analyze_part(c.mesh(), com=c.com))
    doc.update(part="coin", status="ok", source={"file": "coin.stl", "sha256": ""}, notes=None)
    row = summary_row(doc, cached=False, seconds=0.0)
    m = doc["recommended"]["com_margin"]
    assert row["com_margin"] == m["radius"] and row["com_margin_pct"] == pytest.approx(100 * m["relative"])
    assert row["com_margin_feeder_pct"] == pytest.approx(100 * m["relative_with_tilt_error"])
    assert row["com_margin_limit"] == "tilt" and row["n_advice"] == 0
    frame = summary_frame([row])
    assert frame["com_margin"].dtype == "float64" and str(frame["n_advice"].dtype) == "Int64"
    text = "\n".join(answer(doc, "coin"))
    assert "COM margin: " in text and m["limit"]["text"] in text and "tilts 71.85°–74.79° work" in text
    hard = plan_to_dict(analyze_part(Coin(delta=0.0).mesh(), declared_poses=MARKED))
    assert "What would fix it" in "\n".join(answer(hard, "coin")) and hard["advice"][0]["text"] in "\n".join(answer(hard, "coin"))


def test_com_tolerance_and_advice_budget_in_the_catalog(tmp_path):
    (tmp_path / "coin.stl").write_bytes(Coin().mesh().export(file_type="stl"))
    for value, expected in (('"2%"', "2%"), ("0.5", 0.5), ("1", 1.0)):
        (tmp_path / "catalog.toml").write_text(f"[defaults]\ncom_tolerance = {value}\nadvice_budget = 3\n")
        cat = load_catalog(tmp_path)
        assert cat.params.com_tolerance == expected and cat.params.advice_budget == 3
    for bad in ("true", "[1]", '"2 mm"', "-1"):
        (tmp_path / "catalog.toml").write_text(f"[defaults]\ncom_tolerance = {bad}\n")
        with pytest.raises(CatalogError, match="com_tolerance"):
            load_catalog(tmp_path)
    (tmp_path / "catalog.toml").write_text("[defaults]\nadvice_budget = -1\n")
    with pytest.raises(CatalogError, match="advice_budget"):
        load_catalog(tmp_path)
