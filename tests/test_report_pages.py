"""What a part page (HTML) and its operator's sheet (PDF) say, against the part document
(analyze_part + plan_to_dict): the yield, repetitions and cycle time; the COM margin, its
limiting event and the robust windows; the advice; the warning for a plan the feeder
cannot hold; the simulated replay when the document has one.  Numbers are formatted here
from the document's values, not by the report's own helpers."""
from __future__ import annotations

import re
from pathlib import Path
import subprocess

import html5lib
import pytest

from analyzer import analyze_part
from analyzer.feeder import Feeder
from analyzer.report.booklet import write_sheet
from analyzer.report.html import render_part
from analyzer.report.model import Row, part_view
from analyzer.report.sheets import part_figures
from analyzer.serialize import plan_to_dict
from analyzer.shapes import Coin, box
from analyzer.simulate.run import simulate_plan

NS = "{http://www.w3.org/1999/xhtml}"
MESHES_DIR = Path(__file__).resolve().parent / "meshes"
FEEDER = dict(tilt_accuracy_deg=2.0, max_tilt_deg=80.0, max_wobbles=4)


def analysed(part: str, **feeder) -> tuple:
    """(plan, view) of the coin ("coin") or the 1x2x3 box ("brick") on a feeder."""
    mesh, com = (Coin().mesh(), Coin().com) if part == "coin" else (box(1, 2, 3), None)
    plan = analyze_part(mesh, com=com, feeder=Feeder(**{**FEEDER, **feeder}))
    doc = plan_to_dict(plan, part=part)
    doc["status"] = "ok"
    return plan, doc


def view_of(doc: dict):
    return part_view(doc, Row(part=doc["part"], status="ok", flags=(), values={}, json=f"parts/{doc['part']}.json"))


def page(doc: dict):
    """The part page, parsed strictly (html5lib raises on a parse error)."""
    view = view_of(doc)
    figures = {k: f.svg() for k, f in part_figures(view).items() if k != "thumb"}
    return html5lib.HTMLParser(strict=True).parse(render_part(view, {}, figures))


def text_of(tree, id_: str) -> str:
    el = tree.find(f".//*[@id='{id_}']")
    assert el is not None, id_
    return " ".join("".join(el.itertext()).split())


def sheet(doc: dict, tmp_path) -> str:
    """The operator's sheet's text, as pdftotext reads it (whitespace collapsed)."""
    path = write_sheet(view_of(doc), part_figures(view_of(doc)), tmp_path / f"{doc['part']}_sheet.pdf")
    out = subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True, text=True, check=True).stdout
    return " ".join(out.split())


def pct(p: float) -> str:
    return f"{100 * p:.4g} %"


@pytest.fixture(scope="module")
def coin():
    return analysed("coin")[1]


def test_page_and_sheet_say_the_documents_yield_repetitions_and_cycle_time(coin, tmp_path):
    best = coin["recommended"]
    assert best["length"] == 1 and best["repetitions"] > 1
    tree = page(coin)
    odds = text_of(tree, "odds")
    (face,), (pose,) = best["faces"], best["poses"]
    assert f"{pct(best['yield'])} of the parts end in pose {pose} (face {face})" in odds
    assert f"{best['repetitions']} wobbles per part" in odds
    assert f"{best['cycle_s']:g} s per part at {coin['feeder']['wobble_s']:g} s a wobble" in odds
    operator = text_of(tree, "operator")
    (step,) = best["steps"]
    assert f"{step['repetitions']} times at {best['tilts_deg'][0]:.2f}°" in operator
    top = max(step["distribution"], key=lambda fp: fp[1])
    assert f"face {top[0]} {pct(top[1])}" in operator
    text = sheet(coin, tmp_path)
    assert f"wobble {step['repetitions']} times at {best['tilts_deg'][0]:.2f} deg" in text
    assert f"{best['repetitions']} wobbles per part, {best['cycle_s']:g} s per part" in text
    assert f"ends on face {face} in {pct(best['yield'])} of parts" in text.lower()


def test_page_says_the_documents_margin_its_limit_and_robust_windows(coin):
    best = coin["recommended"]
    m, tol = best["com_margin"], coin["com_tolerance"]
    margin = text_of(page(coin), "margin-text")
    assert f"COM margin: {m['radius']:.4g}" in margin
    assert f"{m['radius_with_tilt_error']:.4g}" in margin
    assert "limited by: " + m["limit"]["text"] in margin
    (w,) = best["robust_window_deg"]
    assert f"tilts {w[0]:.2f}°–{w[1]:.2f}° work" in margin and tol["setting"] in margin
    operator = text_of(page(coin), "operator")
    assert f"{w[0]:.2f} – {w[1]:.2f}" in operator  # the operator's table's robust column


def test_sheet_says_the_tilts_that_survive_the_com_tolerance(coin, tmp_path):
    (w,), (lo, hi) = coin["recommended"]["robust_window_deg"], coin["recommended"]["windows_deg"][0]
    text = sheet(coin, tmp_path)
    assert f"any tilt {lo:.2f}-{hi:.2f} deg works; best {w[0]:.2f}-{w[1]:.2f} deg" in text


@pytest.mark.parametrize("feeder", [dict(tilt_accuracy_deg=8.0), dict(max_tilt_deg=60.0)],
                         ids=["coarse tilt accuracy", "low maximum tilt"])
def test_a_plan_the_feeder_cannot_hold_is_warned_about_with_the_advice(feeder, tmp_path):
    _, doc = analysed("coin", **feeder)
    assert doc["recommended"]["feasible"] is False and doc["advice"]
    tree = page(doc)
    warn = tree.find(".//*[@id='feasible']")
    assert "warn" in warn.get("class") and "Not within this feeder's limits" in text_of(tree, "feasible")
    limits = {**FEEDER, **feeder}
    assert (f"tilt accuracy {limits['tilt_accuracy_deg']:g}°, maximum tilt {limits['max_tilt_deg']:g}°, at most "
            f"{limits['max_wobbles']} wobbles") in text_of(tree, "feasible")
    advice = [" ".join("".join(li.itertext()).split()) for li in tree.find(".//*[@id='advice']")]
    assert advice == [" ".join(a["text"].split()) for a in doc["advice"]]
    text = sheet(doc, tmp_path)
    assert "WARNING: this feeder cannot hold the plan below" in text
    assert "What would fix it" in text


def test_a_plan_the_feeder_holds_says_so(coin, tmp_path):
    tree = page(coin)
    assert "Within this feeder's limits" in text_of(tree, "feasible")
    assert "warn" not in (tree.find(".//*[@id='feasible']").get("class") or "")
    assert "WARNING" not in sheet(coin, tmp_path)


def simulated_replay(tree) -> str:
    heads = [h for h in tree.iter(NS + "h2") if "".join(h.itertext()) == "Simulated replay"]
    if not heads:
        return ""
    body = tree.find(".//" + NS + "body")
    parent = next(p for p in body.iter() if heads[0] in list(p))
    kids = list(parent)
    return " ".join("".join(kids[kids.index(heads[0]) + 1].itertext()).split())


def test_the_simulated_replay_when_the_document_has_one(tmp_path):
    plan, doc = analysed("brick")
    assert simulated_replay(page(doc)) == "" and "simulated replay" not in sheet(doc, tmp_path)
    sim = simulate_plan(plan, None, "brick", wobbles=1, seed=0).to_dict()
    doc["simulation"] = sim
    replay = simulated_replay(page(doc))
    assert f"from {sim['starts']} resting faces" in replay
    assert f"{sim['success']} of {sim['starts']} starts" in replay
    assert f"{sim['wobbles_outside_model']} of {sim['wobbles']} wobbles" in replay
    assert f"starts (the plan's own wobble odds expect {sim['model_success_rate'] * sim['starts']:.1f} with those " \
        "wobbles);" in replay
    del sim["model_success_rate"]  # (a document simulated before the field existed)
    assert "expect" not in simulated_replay(page(doc))
    assert re.search(rf"ended as planned from {sim['success']} of {sim['starts']} starts", sheet(doc, tmp_path))


def test_where_the_wobble_physics_and_the_plan_part_ways_the_page_and_plan_say_so(coin):
    """plate_holes.STL (198 faces): the planner forces face 0 in one wobble at ~86.3°, but
    the quasi-static kernel keeps a part on face 1 there (its yield is below one half). The
    document's kernel check says so; the page and `analyzer plan` name the step, the faces,
    the share of the parts on them (the start distribution's, summed here) and both ends."""
    from pathlib import Path

    from analyzer.probability_fields import disagreements
    from analyzer.text import answer
    path = Path(__file__).parent / "meshes" / "plate_holes.STL"
    doc = {**plan_to_dict(analyze_part(path), part="plate_holes"), "status": "ok"}
    best = doc["recommended"]
    k = best["strategy"][0]
    start = dict(doc["start_distribution"])
    expected = [(f, plan, physics) for a, f, plan, physics in doc["kernel_check"]["differs"]
                if a == k and start.get(f, 0) > 0]
    assert best["yield"] < 0.99 and expected
    found = disagreements(doc, best)
    assert sorted((f, d["plan"], d["physics"]) for d in found for f in d["faces"]) == sorted(expected)
    for d in found:
        assert d["step"] == 1 and d["share"] == pytest.approx(sum(start[f] for f in d["faces"]))
    from analyzer.report.booklet import _robust_text
    said = text_of(page(doc), "disagree")
    lines = "\n".join(answer(doc, "plate_holes"))
    booklet = " ".join(_robust_text(view_of(doc)).split())  # the booklet's "how robust and how often" page
    for d in found:
        assert pct(d["share"]) in said and pct(d["share"]) in lines and pct(d["share"]) in booklet
    assert "at step 1 (86.30°) the wobble physics takes a part from face 1" in lines
    # Where the two agree (the coin), nothing is said.
    assert disagreements(coin, coin["recommended"]) == [] and page(coin).find(".//*[@id='disagree']") is None


def test_the_best_yields_within_the_fixed_cycle_on_the_page():
    """A dynamic plan's page: the poses table's column of the best yield within the
    feeder's wobbles a step (the last front entry, the drop share where none), each best
    yield's from the worst start face (settled and within the cycle), and the block of
    fronts (text.cycle_yield_lines, checked in tests/test_cycle_yields.py)."""
    from analyzer import PlanParams

    plan = analyze_part(MESHES_DIR / "angle_block.STL", params=PlanParams(model="dynamic"),
                        feeder=Feeder(wobbles_per_step=6))
    doc = plan_to_dict(plan, part="angle_block")
    doc["status"] = "ok"
    tree = page(doc)
    table = tree.find(".//*[@id='poses']")
    heads = [" ".join("".join(th.itertext()).split()) for th in table.iter(f"{NS}th")]
    assert heads[-4:] == ["best yield (this feeder)", "… from the worst start face", "within 6 wobbles a step",
                          "… from the worst start face"]
    # Settled, from the worst start face: the worst_start_strategy's yield, a dash if not listed.
    settled = {p["pose"]: p["worst_start_strategy"]["settled_yield"] for p in doc["best_yields"]["poses"]}
    assert any(settled[p["pose"]] > p["worst_start"]["settled_yield"] + 0.1 for p in doc["best_yields"]["poses"])
    cycle = doc["best_yields"]["fixed_cycle"]
    fronts = {p["pose"]: p["front"] for p in cycle["poses"]}
    # From the worst start face: the worst-start front's last entry, lying as dropped where
    # it is empty (certain only if every start face is the pose's), a dash if not listed.
    worst = {p["pose"]: p["worst_start_front"][-1]["worst_start"]["yield"] if p["worst_start_front"]
             else float(set(cycle["start_faces"]) <= set(p["faces"])) for p in cycle["poses"]}
    drops = {p["id"]: p["drop_probability"] for p in doc["poses"]}
    rows = [[" ".join("".join(td.itertext()).split()) for td in tr.iter(f"{NS}td")] for tr in table.iter(f"{NS}tr")][1:]
    assert len(rows) == len(drops)
    for cells in rows:
        pose = int(cells[0].split()[0])
        want = fronts[pose][-1]["yield"] if fronts.get(pose) else drops[pose]
        assert cells[-2] == pct(want), pose
        assert cells[-1] == (pct(worst[pose]) if pose in worst else "—"), pose
        assert cells[-3] == (pct(settled[pose]) if pose in settled else "—"), pose
    assert any(fronts.values()) and any(p["worst_start_front"] for p in cycle["poses"])
    block = text_of(tree, "cycle-yields")
    assert block.startswith("Best yields within 6 wobbles a step")
    best = max((p for p in fronts.values() if p), key=lambda f: f[-1]["yield"])[-1]
    digits = 6 if 0.999 <= best["yield"] < 1 else 4  # (more digits near certain)
    assert f"{100 * best['yield']:.{digits}g} %" in block
    # A quasi-static plan has no such search: no column, no block.
    quasi = analysed("brick")[1]
    tree = page(quasi)
    assert tree.find(".//*[@id='cycle-yields']") is None
    assert not any("wobbles a step" in "".join(th.itertext()) for th in tree.iter(f"{NS}th"))
