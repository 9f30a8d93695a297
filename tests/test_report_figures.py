"""The report's figures of poses, probabilities and margins (issues 14-16) draw what the
part documents say: the margin discs and arrows at the documents' radii and worst
directions, the drop and step bars at the documents' probabilities, one panel per pose,
the catalog charts' points and bins at the summary's values, the spectrum's robust windows
at the documents' tilts.  Expected values come from the documents (plan_to_dict) or from
closed forms, read off the canvases through their own axes."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from analyzer import analyze_part
from analyzer.feeder import Feeder
from analyzer.report.catalog_chart import CY0, CY1, catalog_chart, cycle_chart
from analyzer.report.margin_plot import margin_figure
from analyzer.report.model import Row, RunView, part_view
from analyzer.report.probability_plot import drop_rows, probability_figure, stages
from analyzer.report.spectrum_plot import PLOT_H, PLOT_TOP, spectrum_figure
from analyzer.report.views import VIEWS, poses_figure
from analyzer.serialize import plan_to_dict
from analyzer.shapes import Coin, box, random_polytope

FEEDER = Feeder(tilt_accuracy_deg=2.0, max_tilt_deg=80.0, max_wobbles=4)


def document(mesh, com=None, feeder=FEEDER) -> dict:
    doc = plan_to_dict(analyze_part(mesh, com=com, feeder=feeder), part="p")
    doc["status"] = "ok"
    return doc


def view(doc: dict):
    return part_view(doc, Row(part="p", status="ok", flags=(), values={}, json="parts/p.json"))


@pytest.fixture(scope="module")
def coin() -> dict:  # the paper's polyhedral coin: poses of 1 and of 24 faces
    c = Coin()
    return document(c.mesh(), c.com)


@pytest.fixture(scope="module")
def brick() -> dict:  # a 1x2x3 box: three poses of two faces each
    return document(box(1, 2, 3))


@pytest.fixture(scope="module")
def lumpy() -> dict:  # no symmetry, 16 resting faces, a two-step strategy
    return document(trimesh.convex.convex_hull(random_polytope(np.random.default_rng(1), 30)),
                    feeder=Feeder(tilt_accuracy_deg=0.5, max_tilt_deg=80.0, max_wobbles=4))


@pytest.fixture(scope="module")
def coarse_coin() -> dict:  # an 8° tilt accuracy: infeasible, with a centre-of-mass shift advised
    c = Coin()
    return document(c.mesh(), c.com, Feeder(tilt_accuracy_deg=8.0, max_tilt_deg=80.0, max_wobbles=4))


@pytest.fixture(scope="module")
def low_brick() -> dict:  # a 30° maximum tilt: fragile_com, a feeder limit advised, no COM shift
    return document(box(1, 2, 3), feeder=Feeder(tilt_accuracy_deg=2.0, max_tilt_deg=30.0, max_wobbles=4))


# -- reading canvases back ------------------------------------------------------------
def rects(canvas) -> list:
    """Every axis-aligned rectangle drawn: (x, y, w, h, fill, stroke)."""
    out = []
    for op in canvas.ops:
        if op[0] != "path" or not op[6]:
            continue
        for ring in op[1]:
            xs, ys = sorted({round(p[0], 6) for p in ring}), sorted({round(p[1], 6) for p in ring})
            if len(ring) == 4 and len(xs) <= 2 and len(ys) <= 2:
                out.append((xs[0], ys[0], xs[-1] - xs[0], ys[-1] - ys[0], op[2], op[3]))
    return out


def arrows(canvas) -> list:
    """Every arrow drawn (Canvas.arrow: a line, then its head whose first corner is the
    tip): (start, tip, grey, dash)."""
    out = []
    for line, head in zip(canvas.ops, canvas.ops[1:]):
        if (line[0] == "path" and head[0] == "path" and not line[6] and head[6] and len(line[1]) == 1
                and len(line[1][0]) == 2 and len(head[1]) == 1 and len(head[1][0]) == 3 and head[2] == line[3]):
            out.append((np.array(line[1][0][0]), np.array(head[1][0][0]), line[3], line[5]))
    return out


def centre(text) -> tuple:
    b = text.box
    return (b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2


def axis(canvas, lo: str, hi: str, role: str = "tick", where=lambda t: True):
    """The linear map page x -> value of an axis, from two of its tick labels."""
    ticks = {t.text: centre(t)[0] for t in canvas.texts if t.role == role and where(t)}
    x0, x1 = ticks[lo], ticks[hi]
    return lambda x: float(lo) + (x - x0) * (float(hi) - float(lo)) / (x1 - x0)


# -- the centre-of-mass margin (margin_plot) --------------------------------------------
def screen_basis(elev: float, azim: float) -> np.ndarray:
    """Rows: screen right and screen up of an orthographic camera at (elev, azim) degrees."""
    e, a = math.radians(elev), math.radians(azim)
    eye = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([-math.sin(a), math.cos(a), 0.0])
    return np.stack([right, np.cross(eye, right)])


def zoom_frame(canvas) -> tuple:
    """The magnified panel: the largest white square framed in black."""
    squares = [r for r in rects(canvas) if r[4] == 1.0 and r[5] == 0.0 and abs(r[2] - r[3]) < 1e-6]
    return max(squares, key=lambda r: r[2])


def discs(canvas, at: tuple) -> dict:
    """The circles and dashed rings centred on ``at``: {"filled", "circle", "dashed"} radii."""
    out = {}
    for op in canvas.ops:
        if op[0] == "circle" and math.hypot(op[1] - at[0], op[2] - at[1]) < 1e-6:
            out["filled" if op[4] is not None else "circle"] = op[3]
        elif op[0] == "path" and op[5] and op[6] and len(op[1][0]) > 20:
            r = np.hypot(*(np.array(op[1][0]) - at).T)
            if np.ptp(r) < 1e-6 * r.mean() and np.allclose(np.mean(op[1][0], axis=0), at):
                out["dashed"] = float(r.mean())
    return out


@pytest.mark.parametrize("part", ["coin", "brick"])
def test_margin_discs_are_the_documents_radii_and_the_arrow_the_worst_direction(part, request):
    doc = request.getfixturevalue(part)
    m, tol = doc["recommended"]["com_margin"], doc["com_tolerance"]["radius"]
    c = margin_figure(view(doc))
    x, y, w, _, _, _ = zoom_frame(c)
    mid = (x + w / 2, y + w / 2)
    radii = {"filled": m["radius_with_tilt_error"], "circle": m["radius"], "dashed": tol}
    drawn = discs(c, mid)
    assert set(drawn) == set(radii)
    # The zoom scale: the largest ball fills 80 % of the panel.
    zoom = 0.4 * w / max(radii.values())
    for k, r in radii.items():
        assert drawn[k] == pytest.approx(r * zoom, rel=1e-9), k
    worst = [a for a in arrows(c) if np.allclose(a[0], mid) and a[2] == 0.0 and not a[3]]
    assert len(worst) == 1
    d = np.asarray(m["limit_with_tilt_error"]["direction"])
    s = screen_basis(*VIEWS[0][1:]) @ d  # the direction's part in the picture's plane
    expected = np.array([s[0], -s[1]]) * m["radius_with_tilt_error"] * zoom  # page y downwards
    assert worst[0][1] - mid == pytest.approx(expected, abs=1e-6)
    assert np.linalg.norm(expected) == pytest.approx(zoom * m["radius_with_tilt_error"] * math.sqrt(1 - (
        d @ np.cross(*screen_basis(*VIEWS[0][1:]))) ** 2), rel=1e-9)


def test_no_margin_figure_without_a_strategy_or_a_margin(coin):
    assert margin_figure(view(coin)) is not None
    assert margin_figure(view({**coin, "recommended": None})) is None
    assert margin_figure(view({**coin, "recommended": {k: v for k, v in coin["recommended"].items()
                                                       if k != "com_margin"}})) is None
    assert margin_figure(view({k: v for k, v in coin.items() if k != "com_tolerance"})) is None


def shift_arrows(canvas, mid) -> list:
    return [a for a in arrows(canvas) if np.allclose(a[0], mid) and a[3]]


def test_the_advised_shift_arrow_only_when_the_advice_moves_the_centre_of_mass(coarse_coin, low_brick, brick):
    shift = next(a for a in coarse_coin["advice"] if a["kind"] == "com_shift")
    c = margin_figure(view(coarse_coin))
    x, y, w, _, _, _ = zoom_frame(c)
    mid = np.array([x + w / 2, y + w / 2])
    (found,) = shift_arrows(c, mid)
    s = screen_basis(*VIEWS[0][1:]) @ np.asarray(shift["shift"])
    along = (found[1] - mid) / np.linalg.norm(found[1] - mid)
    assert along == pytest.approx(np.array([s[0], -s[1]]) / np.hypot(*s), abs=1e-9)
    assert x <= found[1][0] <= x + w and y <= found[1][1] <= y + w  # clipped at the frame
    assert low_brick["advice"] and all(a["kind"] != "com_shift" for a in low_brick["advice"])
    for doc in (low_brick, brick):
        c = margin_figure(view(doc))
        x, y, w, _, _, _ = zoom_frame(c)
        assert shift_arrows(c, np.array([x + w / 2, y + w / 2])) == []


# -- probabilities (probability_plot) ---------------------------------------------------
def pose_faces(doc: dict) -> dict:
    return {p["id"]: p["faces"] for p in doc["poses"]}


def test_drop_rows_per_pose_are_the_documents_pose_probabilities(brick):
    rows = drop_rows(view(brick))
    poses = sorted(brick["poses"], key=lambda p: -p["drop_probability"])
    solid = {f["id"]: f["solid_angle_probability"] for f in brick["faces"]}
    assert [r[0] for r in rows] == [f"pose {p['id']}: faces " + ", ".join(map(str, p["faces"])) for p in poses]
    assert [r[1] for r in rows] == [p["drop_probability"] for p in poses]
    assert [r[2] for r in rows] == pytest.approx([sum(solid[f] for f in p["faces"]) for p in poses], abs=1e-12)
    assert sum(r[1] for r in rows) == pytest.approx(1.0, abs=1e-8)


def test_drop_rows_per_face_with_the_others_summed(lumpy):
    rows = drop_rows(view(lumpy))
    ranked = sorted((f for f in lumpy["faces"] if f["drop_probability"]), key=lambda f: -f["drop_probability"])
    assert len(ranked) > 8 and len(rows) == 8
    assert [r[0] for r in rows[:7]] == [f"face {f['id']}" for f in ranked[:7]]
    assert [r[1] for r in rows[:7]] == [f["drop_probability"] for f in ranked[:7]]
    assert rows[7][0] == f"{len(ranked) - 7} others"
    assert rows[7][1] == pytest.approx(sum(f["drop_probability"] for f in ranked[7:]), abs=1e-12)
    assert sum(r[1] for r in rows) == pytest.approx(1.0, abs=1e-8)


def drop_bars(canvas) -> list:
    """(row label, exact share in %, solid-angle share in %) read off the drop chart: bar
    widths through the chart's own percent axis."""
    half = canvas.width / 2
    pct = axis(canvas, "0", "20", where=lambda t: centre(t)[0] < half)
    zero = next(t for t in canvas.texts if t.role == "tick" and t.text == "0" and centre(t)[0] < half)
    x0 = centre(zero)[0]
    out = []
    for t in (t for t in canvas.texts if t.role == "row" and t.box.x1 < half):
        y = centre(t)[1]
        bars = sorted((r for r in rects(canvas) if abs(r[0] - x0) < 1e-6 and r[1] - 1e-6 <= y <= r[1] + 2 * r[3]
                       and r[3] < 6 and r[4] in (0.25, 1.0)), key=lambda r: r[1])
        out.append((t.text, pct(x0 + bars[0][2]), pct(x0 + bars[1][2])))
    return out


@pytest.mark.parametrize("part", ["brick", "lumpy"])
def test_drop_bars_are_drawn_at_the_documents_probabilities(part, request):
    doc = request.getfixturevalue(part)
    by_pose = part == "brick"
    units = ({f"pose {p['id']}": p["faces"] for p in doc["poses"]} if by_pose
             else {f"face {f['id']}": [f["id"]] for f in doc["faces"] if f["drop_probability"]})
    exact = {f["id"]: f["drop_probability"] for f in doc["faces"]}
    solid = {f["id"]: f["solid_angle_probability"] for f in doc["faces"]}
    bars = drop_bars(probability_figure(view(doc)))
    named = 0
    for label, e, s in bars:
        key = label.split(":")[0]
        if key in units:
            named += 1
            assert e == pytest.approx(100 * sum(exact[f] for f in units[key]), abs=1e-6), label
            assert s == pytest.approx(100 * sum(solid[f] for f in units[key]), abs=1e-6), label
    assert sum(e for _, e, _ in bars) == pytest.approx(100.0, abs=1e-5)
    assert named == len(bars) - (0 if by_pose else 1)  # the lumpy part's last row is "9 others"


def grouped(dist, doc: dict, by_pose: bool) -> dict:
    out = {}
    pose = {f: p for p, faces in pose_faces(doc).items() for f in faces}
    for f, p in dist:
        key = f"pose {pose[f]}" if by_pose else f"face {f}"
        out[key] = out.get(key, 0.0) + p
    return out


@pytest.mark.parametrize("part", ["brick", "lumpy", "coin"])
def test_stages_are_the_documents_distributions(part, request):
    doc = request.getfixturevalue(part)
    by_pose = part != "lumpy"  # the brick's and the coin's poses have several faces
    st = stages(view(doc))
    steps = doc["recommended"]["steps"]
    assert len(st) == 1 + len(steps)
    expected = [doc["start_distribution"]] + [s["distribution"] for s in steps]
    for (label, got), dist in zip(st, expected):
        want = grouped(dist, doc, by_pose)
        assert set(got) == set(want) and all(got[k] == pytest.approx(want[k], abs=1e-12) for k in want), label
    for (label, _), s in zip(st[1:], steps):
        assert f"{s['repetitions']} ×" in label


def step_bars(canvas) -> list:
    """Per stage row of the step chart, {legend label: share in %} of its segments (their
    widths through the chart's percent axis)."""
    half = canvas.width / 2
    pct = axis(canvas, "0", "100", where=lambda t: centre(t)[0] > half)
    legend = {}
    for t in canvas.texts:
        if t.role == "legend" and t.box.x0 > half:
            sw = [r for r in rects(canvas) if abs(r[0] - (t.box.x0 - 18)) < 1e-6 and abs(r[2] - 14) < 1e-6
                  and abs(r[1] + 4 - centre(t)[1]) < 1.5]
            legend[sw[0][4]] = t.text
    out = []
    for t in (t for t in canvas.texts if t.role == "row" and t.box.x0 > half):
        y = centre(t)[1]
        segs = sorted((r for r in rects(canvas) if r[0] > t.box.x1 and r[3] == pytest.approx(10.0)
                       and r[1] < y < r[1] + r[3]), key=lambda r: r[0])
        out.append({legend[r[4]]: pct(r[0] + r[2]) - pct(r[0]) for r in segs})
    return out


@pytest.mark.parametrize("part", ["brick", "lumpy"])
def test_step_bars_split_each_stage_at_the_documents_shares(part, request):
    doc = request.getfixturevalue(part)
    rows = step_bars(probability_figure(view(doc)))
    expected = [doc["start_distribution"]] + [s["distribution"] for s in doc["recommended"]["steps"]]
    assert len(rows) == len(expected)
    for got, dist in zip(rows, expected):
        want = grouped(dist, doc, part == "brick")
        named = {k: v for k, v in got.items() if not k.startswith("other")}
        assert named and all(v == pytest.approx(100 * want[k], abs=1e-6) for k, v in named.items())
        rest = got.get("other poses" if part == "brick" else "other faces")
        left = 100 * (1 - sum(want[k] for k in named))
        if rest is None:  # a sliver under 0.3 pt is not drawn
            assert left < 0.3 / 2.5
        else:
            assert rest == pytest.approx(left, abs=1e-5)


def test_no_probability_figure_without_probabilities(brick):
    assert probability_figure(view({**brick, "recommended": None})) is None


# -- poses (views.poses_figure) ---------------------------------------------------------
@pytest.mark.parametrize("part", ["coin", "brick"])
def test_one_panel_per_pose_and_the_recommended_pose_in_bold(part, request):
    doc = request.getfixturevalue(part)
    c = poses_figure(view(doc))
    heads = [t for t in c.texts if t.role == "title" and t.text.startswith("pose ")]
    ids = [int(re.match(r"pose (\d+):", t.text).group(1)) for t in heads]
    assert sorted(ids) == [p["id"] for p in doc["poses"]]
    assert {i for i, t in zip(ids, heads) if t.bold} == set(doc["recommended"]["poses"])
    tables = [op for op in c.ops if op[0] == "path" and op[2] == 0.985]  # the table each pose rests on
    assert len(tables) == len(doc["poses"])
    drops = {p["id"]: p["drop_probability"] for p in doc["poses"]}
    notes = [t.text for t in c.texts if t.role == "note"]
    for i, note in zip(ids, notes):
        got = float(re.search(r"([\d.]+) % of drops", note).group(1))
        assert got == pytest.approx(100 * drops[i], rel=1e-3)
        assert ("ends here" in note) == (i in doc["recommended"]["poses"])


def test_no_poses_figure_for_a_part_of_one_pose():
    doc = document(box(1, 1, 1))
    assert len(doc["poses"]) == 1 and poses_figure(view(doc)) is None


# -- the spectrum's robust windows (spectrum_plot) --------------------------------------
def tilt_axis(canvas):
    """Page x -> tilt (degrees) of the spectrum's main axis, from its tick labels under the plot."""
    return axis(canvas, "0", "90", where=lambda t: PLOT_TOP + PLOT_H < t.box.y0 < PLOT_TOP + PLOT_H + 10)


@pytest.mark.parametrize("part", ["coin", "brick", "lumpy"])
def test_robust_windows_are_drawn_at_the_documents_tilts(part, request):
    doc = request.getfixturevalue(part)
    c = spectrum_figure(view(doc))
    tilt = tilt_axis(c)
    best = doc["recommended"]
    robust = [w for w in best["robust_window_deg"] if w is not None]
    bars = sorted((r for r in rects(c) if r[4] == 0.0 and r[3] == pytest.approx(3.5)), key=lambda r: (r[1], r[0]))
    main = [r for r in bars if r[1] < PLOT_TOP + PLOT_H]
    insets = [r for r in bars if r[1] > PLOT_TOP + PLOT_H]
    assert len(main) == len(insets) == len(robust)
    for r, w in zip(main, robust):
        assert (tilt(r[0]), tilt(r[0] + r[2])) == pytest.approx(tuple(w), abs=1e-6)  # text boxes: 0.001 pt
    # Each inset's robust bar sits in its window (the inset's hatched frame) as the tilts do.
    frames = sorted((r for r in rects(c) if r[5] == 0.3 and r[1] > PLOT_TOP + PLOT_H), key=lambda r: r[0])
    kept = [(f, lohi) for f, lohi, w in zip(frames, best["windows_deg"], best["robust_window_deg"]) if w is not None]
    for r, (frame, (lo, hi)), w in zip(insets, kept, robust):
        f = lambda x: lo + (x - frame[0]) * (hi - lo) / frame[2]  # noqa: E731
        assert (f(r[0]), f(r[0] + r[2])) == pytest.approx(tuple(w), abs=1e-6)
    # A step no tilt of which survives the COM tolerance: a cross at its tilt, in the plot.
    crosses = [op for op in c.ops if op[0] == "path" and op[3] == 0.0 and op[4] == 1.2 and len(op[1]) == 2
               and op[1][0][0][1] < PLOT_TOP + PLOT_H]
    nowhere = [t for t, w in zip(best["tilts_deg"], best["robust_window_deg"]) if w is None]
    assert sorted(tilt(np.mean([p[0] for p in op[1][0]])) for op in crosses) == pytest.approx(sorted(nowhere),
                                                                                               abs=1e-6)


# -- the catalog charts (catalog_chart) -------------------------------------------------
def run_of(parts: list, feeder: dict) -> RunView:
    """A run of summary rows: (part, flagged, values)."""
    rows = tuple(Row(part=p, status="ok", flags=("low_yield",) if flagged else (), values=v, json=f"parts/{p}.json")
                 for p, flagged, v in parts)
    return RunView(out=Path("."), run={"feeder": feeder}, rows=rows)


CYCLES = [("a", False, 3.0), ("b", False, 3.5), ("c", True, 7.0), ("d", False, 12.0), ("e", True, 38.0),
          ("f", False, None)]


def test_cycle_chart_bins_count_the_summarys_cycle_times():
    run = run_of([(p, fl, {"cycle_s": t}) for p, fl, t in CYCLES], {"max_repetitions": 50, "wobble_s": 2.0})
    c = cycle_chart(run)
    secs = axis(c, "0", "10", where=lambda t: t.box.y0 > 240)
    ticks = {t.text: centre(t)[1] for t in c.texts if t.role == "tick" and t.box.x1 < 44}  # left of the plot
    per_part = (ticks["0"] - ticks["1"])  # points per part on the count axis
    bars = [r for r in rects(c) if r[5] == 0.0 and r[4] in (0.0, 1.0) and r[2] < 100 and CY0 <= r[1]
            and r[1] + r[3] <= CY1 + 1e-9]  # in the plot, not its frame
    counted = {False: 0, True: 0}
    for x, _, w, h, fill, _ in bars:
        lo, hi = secs(x - 1), secs(x + w + 1)  # bars are inset 1 pt in their bin
        inside = [t for _, fl, t in CYCLES if t is not None and lo <= t < hi and fl == (fill == 0.0)]
        assert h / per_part == pytest.approx(len(inside), abs=1e-9), (lo, hi)
        counted[fill == 0.0] += len(inside)
    assert counted == {False: 3, True: 2}
    (limit,) = [op for op in c.ops if op[0] == "path" and op[5] == (3, 2)]
    assert secs(limit[1][0][0][0]) == pytest.approx(50 * 2.0, abs=1e-9)  # max_repetitions x wobble_s
    assert any("1 analysed part(s) without a cycle time" in t.text for t in c.texts)


def test_catalog_chart_places_each_part_at_its_tilt_and_window():
    parts = [("a", False, {"shortest_len": 1, "max_tilt_deg": 73.3, "min_window_deg": 5.25}),
             ("b", True, {"shortest_len": 2, "max_tilt_deg": 29.2, "min_window_deg": 0.004}),
             ("c", False, {"shortest_len": 0, "max_tilt_deg": 0.0, "min_window_deg": 90.0})]  # no wobble: no point
    c = catalog_chart(run_of(parts, {"max_tilt_deg": 75.0, "tilt_accuracy_deg": 0.5}))
    tilt = axis(c, "0", "90", where=lambda t: t.box.y0 > 200)
    ys = {t.text: centre(t)[1] for t in c.texts if t.role == "tick" and t.box.x1 < 52}
    log_w = lambda y: -3 + (y - ys["0.001"]) * 4 / (ys["10"] - ys["0.001"])  # noqa: E731
    dots = {op[8].split(":")[0]: op for op in c.ops if op[0] == "dot"}
    assert set(dots) == {"a", "b"}
    for p, flagged, v in parts[:2]:
        _, x, y, _, fill = dots[p][:5]
        assert tilt(x) == pytest.approx(v["max_tilt_deg"], abs=1e-9)
        assert log_w(y) == pytest.approx(math.log10(v["min_window_deg"]), abs=1e-9)
        assert fill == (0.0 if flagged else 1.0)
    limits = [op for op in c.ops if op[0] == "path" and op[5] == (3, 2)]
    assert sorted(round(tilt(op[1][0][0][0]), 9) for op in limits if op[1][0][0][0] == op[1][0][1][0]) == [75.0]
    assert [round(10 ** log_w(op[1][0][0][1]), 9) for op in limits if op[1][0][0][1] == op[1][0][1][1]] == [0.5]
