"""The report on real parts (issue 16): figures of a 200-face CAD plate and a ~300-action
spectrum whose labels never overlap (their drawn extents, measured by the canvas and by
Chromium), a class diagram with one row per resting face and one column per distinct
partition, pages without horizontal overflow at 390 and 1400 px, the --compare section,
and renders that a killed and resumed run makes byte for byte as a fresh one (11.13)."""
from __future__ import annotations

import itertools
import json
import shutil
import sys
from pathlib import Path

import pytest
import trimesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report_fixtures import build_results, fixture_parts  # noqa: E402

import analyzer.report as report  # noqa: E402
from analyzer import analyze_part  # noqa: E402
from analyzer.feeder import Feeder  # noqa: E402
from analyzer.fileio import WriteError  # noqa: E402
from analyzer.report import render_reports  # noqa: E402
from analyzer.report.class_plot import class_layout  # noqa: E402
from analyzer.report.model import Row, load_run, part_view  # noqa: E402
from analyzer.report.numbers import deg, times, wobbles  # noqa: E402
from analyzer.report.sheets import part_figures  # noqa: E402
from analyzer.serialize import plan_to_dict  # noqa: E402

MESHES = Path(__file__).resolve().parent / "meshes"


def view_of(name: str, feeder=Feeder(tilt_accuracy_deg=1.0, max_tilt_deg=80.0)):
    doc = plan_to_dict(analyze_part(MESHES / name, feeder=feeder), part=name)
    doc["status"] = "ok"
    return part_view(doc, Row(part=name, status="ok", flags=(), values={}, json=f"parts/{name}.json"))


@pytest.fixture(scope="module")
def plate():
    return view_of("plate_holes.STL")


@pytest.fixture(scope="module")
def riser():
    return view_of("idler_riser.STL")


def overlapping(canvas) -> list:
    return [(a.text, b.text) for a, b in itertools.combinations(canvas.texts, 2) if a.box.overlaps(b.box)]


def test_the_real_meshes_are_what_the_tests_need(plate, riser):
    assert plate.n == 198 and riser.m >= 280  # a 200-face part and a ~300-action spectrum


@pytest.mark.parametrize("which", ["plate", "riser"])
def test_no_text_overlaps_another_or_leaves_its_figure(which, request):
    view = request.getfixturevalue(which)
    for kind, canvas in part_figures(view).items():
        assert overlapping(canvas) == [], (which, kind)
        for t in canvas.texts:
            assert t.box.x0 >= -0.5 and t.box.x1 <= canvas.width + 0.5, (kind, t.text)
            assert t.box.y0 >= -0.5 and t.box.y1 <= canvas.height + 0.5, (kind, t.text)


def test_the_overlap_check_can_fail(plate):
    canvas = part_figures(plate)["spectrum"]
    first = canvas.texts[0]
    canvas.text(first.box.x0 + 1, first.y, "on top", first.size)
    assert overlapping(canvas)


def distinct_partitions(doc: dict) -> tuple:
    """Rows and columns of the class diagram, computed from the document alone: the resting
    faces, and the runs of consecutive actions whose classes split the resting faces alike."""
    resting = [f["id"] for f in doc["faces"] if f["stable"]]
    parts = []
    for classes in doc["classes"]:
        groups = frozenset(frozenset(f for f in c if f in set(resting)) for c in classes) - {frozenset()}
        parts.append(groups)
    runs = 1 + sum(a != b for a, b in zip(parts, parts[1:]))
    return len(resting), runs


@pytest.mark.parametrize("which", ["plate", "riser"])
def test_class_diagram_rows_are_the_resting_faces_and_columns_the_distinct_partitions(which, request):
    view = request.getfixturevalue(which)
    rows, cols = distinct_partitions(view.doc)
    lay = class_layout(view)
    assert sorted(lay.rows) == [f["id"] for f in view.doc["faces"] if f["stable"]]
    assert (len(lay.rows), len(lay.columns)) == (rows, cols)
    assert len(lay.columns) < view.m + 1  # real parts repeat partitions: the diagram is narrower
    canvas = part_figures(view)["classes"]
    assert canvas.meta == {"rows": rows, "columns": cols, "unstable_row": bool((~view.stable).any())}
    # Every step's column is labelled (the rest where they have room), and so is every final face's row.
    labels = [t.text for t in canvas.texts if t.role == "column"]
    assert sum(t.startswith("step ") for t in labels) == len({lay.column_of(s.action) for s in view.steps})
    rows_labelled = {t.text for t in canvas.texts if t.role == "row"}
    assert {str(f) for f in view.final} <= rows_labelled


def test_narrow_windows_are_drawn_at_a_visible_width_with_their_true_width_written(plate):
    step = plate.steps[0]
    assert step.hi - step.lo < 0.5  # plate_holes' window: about 0.3 degrees
    canvas = part_figures(plate)["spectrum"]
    texts = [t.text for t in canvas.texts]
    assert f"{deg(step.hi - step.lo)}° wide" in texts
    assert any(t.startswith(f"step 1: set {deg(step.tilt)}°") for t in texts)  # its inset
    assert "max tilt 80°" in " ".join(texts).replace("80.00", "80")


def test_crowded_spectra_get_a_density_strip_not_stems(riser):
    canvas = part_figures(riser)["spectrum"]
    assert "density" in canvas.texts[0].text
    assert not [t for t in canvas.texts if t.role == "stem"]


def test_renders_label_the_faces_the_page_names(riser):
    canvas = part_figures(riser)["views"]
    labelled = {t.text for t in canvas.texts if t.role == "face"}
    named = {str(f) for f in riser.final} | {str(f) for s in riser.steps for f in s.after}
    assert named & labelled == named  # each named face visible in some view carries its id
    assert len(labelled) <= len(named)


# -- the resumed render (issue 11.13) ------------------------------------------------------

def _report_files(out: Path) -> dict:
    return {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()
            and (p.suffix in (".html", ".svg", ".png", ".pdf") or "assets" in p.parts)}


def test_a_render_killed_half_way_and_resumed_writes_the_bytes_of_a_fresh_render(tmp_path, monkeypatch):
    parts = fixture_parts()
    out = build_results(tmp_path / "killed", parts=parts)
    fresh = tmp_path / "fresh"
    shutil.copytree(out, fresh)
    render_reports(fresh, jobs=1, pdf="all")

    calls = []
    real = report._render_part

    def dies_on_the_fourth(*a, **k):
        calls.append(1)  # in the render's forked child, which draws the chunk's parts in turn
        if len(calls) == 4:
            # The render stops between two parts' files (a write failure stops the whole
            # render, as a kill would; any other failure would only make a notice page).
            raise WriteError("the disk went away")
        return real(*a, **k)
    monkeypatch.setattr(report, "_render_part", dies_on_the_fourth)
    with pytest.raises(WriteError):
        render_reports(out, jobs=1, pdf="all")
    monkeypatch.setattr(report, "_render_part", real)
    assert 0 < len(list((out / "assets").rglob("*.key"))) < len(load_run(out).rows)
    render_reports(out, jobs=2, pdf="all")  # resumed, in other processes, in another grouping
    mine, theirs = _report_files(out), _report_files(fresh)
    assert sorted(mine) == sorted(theirs)
    assert [p for p in mine if mine[p] != theirs[p]] == []


def test_figures_do_not_depend_on_what_was_drawn_before(plate, riser):
    alone = {k: c.svg() for k, c in part_figures(riser).items()}
    part_figures(plate)
    assert {k: c.svg() for k, c in part_figures(riser).items()} == alone


# -- the pages in a browser -------------------------------------------------------------

@pytest.fixture(scope="module")
def real_results(tmp_path_factory):
    """Two real CAD parts and the fixture's demo parts, rendered, with a --compare result."""
    root = tmp_path_factory.mktemp("real")
    parts = [(name, trimesh.load(MESHES / name), None, None) for name in ("plate_holes.STL", "idler_riser.STL")]
    before = build_results(root / "before", parts=parts[:1] + fixture_parts()[:2])
    out = build_results(root / "out", parts=parts + fixture_parts())
    from analyzer.compare import compare_runs
    (out / "compare.json").write_text(json.dumps(compare_runs(before, out)), encoding="utf-8")
    render_reports(out, jobs=1, pdf="none")
    return out



OVERFLOW = """(function () {
  var doc = document.scrollingElement;
  var wide = Array.from(document.querySelectorAll('.wide, details, table'))
    .filter(e => e.scrollWidth > e.clientWidth + 1 && getComputedStyle(e).overflowX === 'visible')
    .map(e => e.tagName + '.' + e.className);
  return [doc.scrollWidth, window.innerWidth, wide];
})()"""

TEXT_OVERLAPS = """(function () {
  var out = [];
  document.querySelectorAll('figure svg').forEach(function (svg, i) {
    var boxes = Array.from(svg.querySelectorAll('text')).map(t => t.getBoundingClientRect());
    for (var a = 0; a < boxes.length; a++) for (var b = a + 1; b < boxes.length; b++) {
      var p = boxes[a], q = boxes[b];
      if (p.left < q.right - 0.5 && q.left < p.right - 0.5 && p.top < q.bottom - 0.5 && q.top < p.bottom - 0.5)
        out.push([i, svg.querySelectorAll('text')[a].textContent, svg.querySelectorAll('text')[b].textContent]);
    }
  });
  return out;
})()"""


def pages(out: Path) -> list:
    rows = load_run(out).rows
    return [out / "index.html"] + [out / r.page for r in rows if r.part in ("plate_holes.STL", "idler_riser.STL")]


@pytest.mark.parametrize("width", [390, 1400])
def test_no_horizontal_overflow_and_no_console_errors(real_results, chromium, width):
    chromium.viewport(width)
    for page in pages(real_results):
        chromium.open(page.as_uri())
        scroll, inner, wide = chromium.eval(OVERFLOW)
        assert scroll <= inner and wide == [], (page.name, width, scroll, inner, wide)
        assert chromium.problems() == [], page.name


def test_the_overflow_check_can_fail(real_results, chromium, tmp_path):
    chromium.viewport(390)
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><meta name=viewport content='width=device-width'><title>x</title>"
                   "<table><tr><td>" + "x" * 300 + "</td></tr></table>")
    chromium.open(bad.as_uri())
    scroll, inner, _ = chromium.eval(OVERFLOW)
    assert scroll > inner


def test_drawn_text_does_not_overlap_in_the_browser(real_results, chromium):
    chromium.viewport(1400)
    for page in pages(real_results)[1:]:
        chromium.open(page.as_uri())
        assert chromium.eval("document.querySelectorAll('figure svg text').length") > 20
        assert chromium.eval(TEXT_OVERLAPS) == [], page.name


def test_phone_sort_and_filter(real_results, chromium):
    chromium.viewport(390)
    chromium.open((real_results / "index.html").as_uri())
    col = chromium.eval("Array.from(document.querySelectorAll('#parts th')).findIndex(h => h.dataset.col == 'n_faces')")
    chromium.eval(f"var s = document.getElementById('sort-by'); s.value = '{col}'; "
                  "s.dispatchEvent(new Event('change')); 1")
    values = [v for v in chromium.eval(f"Array.from(document.querySelectorAll('#parts tbody tr'))"
                                       f".map(r => r.cells[{col}].getAttribute('data-v'))") if v]
    assert [float(v) for v in values] == sorted(float(v) for v in values) and len(values) >= 4
    chromium.eval("var s = document.getElementById('filter-status'); s.value = 'clean'; "
                  "s.dispatchEvent(new Event('change')); 1")
    shown = chromium.eval("Array.from(document.querySelectorAll('#parts tbody tr')).filter(r => !r.hidden)"
                          ".map(r => r.dataset.status)")
    rows = load_run(real_results).rows
    assert shown == ["clean"] * sum(r.status == "ok" and not r.flags for r in rows)
    assert chromium.problems() == []


def test_the_diff_section_leads_the_index_and_links_the_parts(real_results, chromium):
    compare = json.loads((real_results / "compare.json").read_text(encoding="utf-8"))
    assert compare["added"]  # the fixture's "before" lacks parts
    chromium.viewport(1400)
    chromium.open((real_results / "index.html").as_uri())
    order = chromium.eval("['diff', 'parts'].map(id => document.getElementById(id).getBoundingClientRect().top)")
    assert order[0] < order[1]
    links = chromium.eval("Array.from(document.querySelectorAll('#diff ul[data-kind=\"new parts\"] a'))"
                          ".map(a => [a.textContent, a.href])")
    assert sorted(t for t, _ in links) == sorted(compare["added"])
    for _, href in links:
        chromium.open(href)
        assert chromium.eval("document.querySelector('h1').textContent") in compare["added"]
    assert chromium.problems() == []


def test_repetition_counts_in_words():
    """A step that needs more than markov.LIMIT wobbles (repetitions None) says so with the
    number, never as a count the feeder could run."""
    from analyzer.markov import LIMIT
    assert (times(1), times(19), wobbles(1), wobbles(19)) == ("once", "19 times", "1 wobble", "19 wobbles")
    assert times(None) == "more than 10¹² times" and wobbles(None) == "more than 10¹² wobbles"
    assert 10 ** 12 <= LIMIT < 10 ** 13  # the words' bound is the chain's
