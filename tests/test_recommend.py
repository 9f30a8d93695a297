"""One rule chooses the recommended strategy (analyzer/recommend.py), and every consumer
shows that one: the document, the flags, the summary row, the part page's view, the
booklet's operator text and ``analyzer plan``."""
import copy

from analyzer import analyze_part
from analyzer.feeder import Feeder
from analyzer.poses import PoseDeclaration
from analyzer.flags import part_flags
from analyzer.recommend import recommended
from analyzer.report.model import Row, part_view
from analyzer.results import summary_row
from analyzer.serialize import plan_to_dict
from analyzer.shapes import Coin
from analyzer.text import answer


def _entry(face, tilts, windows):
    """An orientable pose's entry: the paper's coin's faces 0 and 1 are poses 0 and 1."""
    return {"pose": face, "faces": [face], "outcome": [face], "strategy": list(range(1, len(tilts) + 1)),
            "tilts_deg": tilts, "windows_deg": windows, "min_window_deg": min(hi - lo for lo, hi in windows),
            "length": len(tilts), "exact": True, "feasible": True}


def disputed_doc():
    """A coin document with two orientable faces on which the two old rules disagreed:
    face 0 in one wobble whose 0.2° window is below the feeder's 1° accuracy (fewest
    wobbles: the report's old choice), face 1 in two wide wobbles (fewest feeder problems:
    the flags' old choice)."""
    c = Coin()
    doc = copy.deepcopy(plan_to_dict(analyze_part(c.mesh(), com=c.com, feeder=Feeder(tilt_accuracy_deg=1.0))))
    doc["orientable_poses"] = [_entry(0, [40.1], [[40.0, 40.2]]), _entry(1, [30.0, 10.0], [[20.0, 40.0], [5.0, 15.0]])]
    strategy = lambda e: {k: v for k, v in e.items() if k not in ("pose", "faces", "outcome")}  # noqa: E731
    doc["orientable_faces"] = [{"face": e["pose"], "pose": e["pose"], **strategy(e)} for e in doc["orientable_poses"]]
    doc["outcomes"] = [{"faces": [e["pose"]], "poses": [e["pose"]], **strategy(e)} for e in doc["orientable_poses"]]
    doc["recommended"] = recommended(doc)
    doc["flags"] = part_flags(doc)
    return doc


def test_one_rule_where_the_old_rules_differed():
    doc = disputed_doc()
    best = doc["recommended"]
    assert best["faces"] == [1] and best["poses"] == [1] and best["from"] == "orientable_poses" and best["index"] == 1
    assert best["tilts_deg"] == [30.0, 10.0] and "fewest feeder problems" in best["reason"]
    assert doc["flags"] == []  # the recommended strategy has no problem
    doc.update(part="disputed", status="ok", source={"file": "d.stl", "sha256": ""}, notes=None)
    row = summary_row(doc, cached=False, seconds=0.0)
    assert row["best_faces"] == "1" and row["shortest_len"] == 2 and row["min_window_deg"] == 10.0
    view = part_view(doc, Row(part="disputed", status="ok", flags=(), values=row, json="parts/disputed.json"))
    assert view.final == (1,) and [s.tilt for s in view.steps] == [30.0, 10.0]
    lines = "\n".join(answer(doc, "disputed"))
    assert "Recommended: 2 wobbles leaving the part in pose 1, on face 1" in lines
    assert "tilt the table to 30.00°" in lines and "tilt the table to 10.00°" in lines


def test_problems_outrank_length_and_ties_go_to_the_wider_window():
    doc = disputed_doc()
    # Without feeder problems on either, the single wobble wins...
    doc["feeder"] = Feeder(tilt_accuracy_deg=0.1).as_dict()
    best = recommended(doc)
    assert best["faces"] == [0] and best["reason"].endswith("of 2 such strategies, the one with the fewest wobbles")
    assert recommended({**doc, "planar": True})["reason"].endswith("the one with the fewest tilts")
    # ...and of two equally long strategies, the one whose narrowest window is wider.
    doc["orientable_poses"][1] = _entry(1, [30.0], [[20.0, 40.0]])
    best = recommended(doc)
    assert best["faces"] == [1] and best["reason"].endswith("the one with the widest narrowest window")
    # Only the face ids differ: the lower wins, and the reason says so.
    doc["orientable_poses"][0] = _entry(0, [30.0], [[20.0, 40.0]])
    best = recommended(doc)
    assert best["faces"] == [0] and best["reason"].endswith("the one onto the lowest face ids")


def test_target_and_unreachable_target():
    c = Coin()
    doc = plan_to_dict(analyze_part(c.mesh(), com=c.com, target="normal=0,0,-1"))
    assert doc["recommended"]["from"] == "target" and doc["recommended"]["faces"] == doc["target"]["outcome"]
    side = plan_to_dict(analyze_part(c.mesh(), com=c.com, target="normal=1,0,0"))
    assert side["target"]["reachable"] is False and side["recommended"] is None


def test_a_pose_is_recommended_when_no_single_face_can_be_forced():
    c = Coin()
    doc = plan_to_dict(analyze_part(c.mesh()))  # centred: top and bottom are one pose
    assert not doc["orientable_faces"] and doc["poses"][0]["faces"] == [0, 1]
    best = doc["recommended"]
    assert best["from"] == "orientable_poses" and best["faces"] == [0, 1] and best["poses"] == [0]
    assert best["reason"] == "it forces a single pose" and best["strategy"] == doc["orientable_poses"][0]["strategy"]


def test_no_single_pose_recommends_a_smallest_outcome():
    c = Coin()
    # Centred, with a marking on face 1: the caps are two poses no wobble tells apart.
    doc = plan_to_dict(analyze_part(c.mesh(), declared_poses=PoseDeclaration(marked=[[1]])))
    assert not doc["orientable_poses"] and [p["faces"] for p in doc["poses"][:2]] == [[0], [1]]
    best = doc["recommended"]
    assert best["from"] == "outcomes" and best["faces"] == [0, 1] and best["poses"] == [0, 1]
    assert "no single pose" in best["reason"] and "(2 poses, 2 faces)" in best["reason"]
