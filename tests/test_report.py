"""Reports rendered from a hand-built results folder (tests/report_fixtures.py): the
HTML parses, links and images resolve, catalog text is escaped, the PDF has the pages
it should and renders, and a real headless Chromium loads the pages without errors and
sorts the table."""
from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

import html5lib
import pikepdf
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report_fixtures import ERROR_PART, XSS, build_results  # noqa: E402

from analyzer.report import ASSETS, render_reports  # noqa: E402
from analyzer.report.booklet import PAGES_PER_PART  # noqa: E402
from analyzer.report.model import adjacency, load_run, part_view, wobble  # noqa: E402

NS = "{http://www.w3.org/1999/xhtml}"


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    out = build_results(tmp_path_factory.mktemp("results"))
    render_reports(out, jobs=1, pdf="all")
    return out


def summary_rows(out: Path) -> list:
    with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def pages(out: Path) -> list:
    return [out / "index.html"] + sorted((out / "parts").glob("*.html"))


def parse(path: Path):
    """Parse strictly: html5lib raises on any parse error."""
    return html5lib.HTMLParser(strict=True).parse(path.read_bytes())


def test_every_page_parses_as_html(results):
    for page in pages(results):
        parse(page)


def test_every_part_has_a_page_next_to_its_json(results):
    for row in summary_rows(results):
        page = (results / row["json"]).with_suffix(".html")
        assert page.is_file(), row["part"]
        text = "".join(parse(page).itertext())
        assert row["part"] in text
        if row["status"] == "error":
            assert row["error"] in text


def test_every_link_and_image_resolves_on_disk_and_nothing_is_remote(results):
    checked = 0
    for page in pages(results):
        doc = parse(page)
        for el in doc.iter():
            ref = el.get("href") if el.tag in (NS + "a", NS + "link") else el.get("src") if el.tag in (NS + "img", NS + "script") else None
            if el.tag == NS + "script":
                assert ref is None, f"{page.name}: external script {ref}"
                continue
            if ref is None or ref.startswith("data:"):
                continue
            url = urlsplit(ref)
            assert not url.scheme and not url.netloc, f"{page.name}: remote reference {ref}"
            target = (page.parent / unquote(url.path)).resolve()
            assert target.is_file(), f"{page.name}: {ref} does not resolve"
            checked += 1
    n_ok = sum(r["status"] == "ok" for r in summary_rows(results))
    assert checked >= 2 * n_ok  # each ok part page links its operator's sheet, the index its thumbnail


def test_catalog_text_is_escaped(results):
    index = (results / "index.html").read_text(encoding="utf-8")
    assert XSS not in index
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in index
    for page in pages(results):
        doc = parse(page)
        scripts = [el for el in doc.iter(NS + "script")]
        assert all("alert(1)" not in (s.text or "") for s in scripts), page.name
    row = next(r for r in summary_rows(results) if r["part"] == XSS)
    part_page = (results / row["json"]).with_suffix(".html")
    doc = parse(part_page)
    assert doc.find(f".//{NS}h1").text == XSS  # shown as text, intact


def test_index_lists_flagged_and_failed_parts_first(results):
    rows = summary_rows(results)
    flagged = {r["part"] for r in rows if r["flags"] or r["status"] != "ok"}
    doc = parse(results / "index.html")
    listed = ["".join(tr.find(f"{NS}td[@class='part']").itertext()) for tr in doc.find(f".//{NS}table[@id='parts']/{NS}tbody")]
    assert sorted(listed) == sorted(r["part"] for r in rows)
    marks = [p in flagged for p in listed]
    assert marks == sorted(marks, reverse=True)
    assert 0 < sum(marks) < len(marks)


def test_index_hides_under_more_columns_the_numbers_no_part_has(results):
    """A number column is brief (shown at once) iff it is not one of EXTRA and some part has
    a value for it: this run simulated nothing, so "simulated" waits under "more columns"."""
    from analyzer.report.html import EXTRA, NUMERIC
    rows = summary_rows(results)
    head = parse(results / "index.html").find(f".//{NS}table[@id='parts']/{NS}thead")
    extra = {th.get("data-col"): "extra" in th.get("class").split() for th in head.iter(f"{NS}th")}
    had = {k for k, *_ in NUMERIC if any(r.get(k) not in (None, "") for r in rows)}
    assert "sim_success" not in had and extra["sim_success"]
    assert {"n_faces", "shortest_len"} <= had
    assert {k: extra[k] for k, *_ in NUMERIC} == {k: k in EXTRA or k not in had for k, *_ in NUMERIC}


def table(page, table_id: str) -> list:
    """The rows of a page's table as {header text: cell text}."""
    t = page.find(f".//{NS}table[@id='{table_id}']")
    heads = ["".join(th.itertext()).strip() for th in t.find(f"{NS}thead/{NS}tr")]
    return [dict(zip(heads, ("".join(td.itertext()).strip() for td in tr))) for tr in t.find(f"{NS}tbody")]


def test_operator_table_shows_the_json_strategy(results):
    row = next(r for r in summary_rows(results) if r["part"] == "demo/split_coin")
    doc_json = json.loads((results / row["json"]).read_text(encoding="utf-8"))
    strategy = doc_json["orientable_faces"][0]
    rows = table(parse((results / row["json"]).with_suffix(".html")), "operator")
    assert [r["tilt to set (°)"] for r in rows[1:]] == [f"{t:.2f}" for t in strategy["tilts_deg"]]
    assert rows[-1]["part then rests on one of"] == "{" + ", ".join(map(str, [strategy["face"]])) + "}"


def test_replaying_each_outcome_from_the_json_gives_the_planner_outcome(results):
    """The report's own forward projection (expected faces after each step) must agree
    with the planner's outcomes: a check on the view model, from the documents alone."""
    run = load_run(results)
    for row in run.rows:
        doc = json.loads((results / row.json).read_text(encoding="utf-8"))
        if doc["status"] != "ok":
            continue
        view = part_view(doc, row)
        adj = adjacency(view.n, *view.edges)
        for o in doc["outcomes"]:
            belief = tuple(doc["initial"])
            for k in o["strategy"]:
                belief = wobble(adj, view.recurrent, view.stable, belief, k)
            assert list(belief) == o["faces"], (row.part, o)


def n_pages(path: Path) -> int:
    with pikepdf.open(path) as pdf:
        return len(pdf.pages)


def _expected_pages(rows) -> int:
    return 1 + sum(PAGES_PER_PART if r["status"] == "ok" else 1 for r in rows)


def test_pdf_has_a_summary_page_then_three_pages_per_part_and_one_per_failure(results):
    assert n_pages(results / "report.pdf") == _expected_pages(summary_rows(results))


def test_pdf_flagged_only_and_none(tmp_path):
    out = build_results(tmp_path / "r")
    written = render_reports(out, jobs=1, pdf="flagged")
    rows = summary_rows(out)
    flagged = [r for r in rows if r["flags"] or r["status"] != "ok"]
    assert len(flagged) < len(rows)
    assert n_pages(written["pdf"]) == _expected_pages(flagged)
    (out / "report.pdf").unlink()
    written = render_reports(out, jobs=1, pdf="none")
    assert written["pdf"] is None and not (out / "report.pdf").exists()
    assert "report.pdf" not in (out / "index.html").read_text(encoding="utf-8")
    with pytest.raises(ValueError):
        render_reports(out, pdf="some")


def test_pdftoppm_renders_every_page(results, tmp_path):
    exe = shutil.which("pdftoppm")
    if exe is None:
        pytest.skip("pdftoppm (poppler-utils) is not installed")
    subprocess.run([exe, "-r", "20", "-png", str(results / "report.pdf"), str(tmp_path / "p")], check=True, timeout=300)
    from PIL import Image

    images = sorted(tmp_path.glob("p-*.png"))
    assert len(images) == n_pages(results / "report.pdf")
    for img in images:
        lo, hi = Image.open(img).convert("L").getextrema()
        assert lo < 128 < hi, f"{img.name} looks blank"


def test_same_report_with_two_workers_and_when_rerendered(results, tmp_path):
    """Re-rendering from the files alone (as 'analyzer report' does), in parallel, gives
    byte-identical pages, images and booklet."""
    copy = tmp_path / "copy"
    shutil.copytree(results, copy, ignore=shutil.ignore_patterns("*.html", "*.png", "*.svg", "*.pdf", ASSETS))
    render_reports(copy, jobs=2, pdf="all")
    kinds = (".html", ".png", ".svg", ".pdf")
    produced = sorted(p.relative_to(results) for p in results.rglob("*") if p.suffix in kinds)
    again = sorted(p.relative_to(copy) for p in copy.rglob("*") if p.suffix in kinds)
    assert produced == again and len(produced) > 10
    for rel in produced:
        assert (results / rel).read_bytes() == (copy / rel).read_bytes(), rel


def test_figures_are_greyscale(results):
    """Black-and-white readability starts with not using colour at all: every colour of
    the drawings (inline in the pages, and the thumbnails) is a grey."""
    import re

    colours = []
    for path in [*(results / "parts").glob("*.html"), *(results / "parts").glob("*.svg")]:
        colours += re.findall(r'(?:fill|stroke)="#([0-9a-f]{6})"', path.read_text(encoding="utf-8"))
    assert len(colours) > 100
    assert all(c[0:2] == c[2:4] == c[4:6] for c in colours), sorted(set(colours))



def test_chromium_catches_a_broken_page(chromium, tmp_path):
    """The browser check can fail: a missing image and a script error are reported."""
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><title>x</title><img src='missing.png'><script>undefinedCall();</script>")
    chromium.open(bad.as_uri())
    problems = chromium.problems()
    assert any("exception" in p for p in problems)
    assert any("missing.png" in p or "ERR_FILE_NOT_FOUND" in p for p in problems)


def test_chromium_loads_the_index_and_sorts_the_table(results, chromium):
    chromium.open((results / "index.html").as_uri())
    # The number of faces (empty for failed parts).
    col = chromium.eval("Array.from(document.querySelectorAll('#parts th')).findIndex(h => h.dataset.col == 'n_faces')")
    column = f"Array.from(document.querySelectorAll('#parts tbody tr')).map(r => r.cells[{col}].getAttribute('data-v'))"
    before = chromium.eval(column)
    chromium.click("#parts th[data-col=n_faces]")
    up = chromium.eval(column)
    numbers = [float(v) for v in up if v]
    assert up != before and numbers == sorted(numbers)
    assert up[len(numbers):] == [""] * (len(up) - len(numbers))  # failed parts (no value) last
    chromium.click("#parts th[data-col=n_faces]")
    down = [float(v) for v in chromium.eval(column) if v]
    assert down == sorted(numbers, reverse=True)
    assert chromium.eval("document.querySelector('#parts th[data-col=n_faces]').getAttribute('aria-sort')") == "descending"
    assert chromium.problems() == []


def test_chromium_filters_the_table(results, chromium):
    chromium.open((results / "index.html").as_uri())
    chromium.click("#filter-flagged")
    shown = chromium.eval("Array.from(document.querySelectorAll('#parts tbody tr')).filter(r => !r.hidden).length")
    rows = summary_rows(results)
    assert shown == sum(bool(r["flags"]) or r["status"] != "ok" for r in rows)
    assert chromium.problems() == []


def test_chromium_loads_part_pages_with_all_images(results, chromium):
    rows = summary_rows(results)
    for part in ("demo/coin", XSS, ERROR_PART):
        row = next(r for r in rows if r["part"] == part)
        chromium.open((results / row["json"]).with_suffix(".html").as_uri())
        images = chromium.eval("Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)")
        drawings = chromium.eval("document.querySelectorAll('figure svg').length")
        assert all(images) and (drawings >= 3 or row["status"] == "error")
        assert chromium.eval("document.querySelector('h1').textContent") == part
        assert chromium.problems() == [], part


def test_report_of_a_real_catalog_run(tmp_path):
    """End to end with the catalog pipeline: 'analyzer run --no-report', then the report."""
    demo = Path(__file__).resolve().parent.parent / "catalogs" / "demo"
    if not (demo / "catalog.toml").is_file():
        pytest.skip("the demo catalog is not present")
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "analyzer.cli", "run", str(demo), "--out", str(out), "--no-report",
                           "--jobs", "1"], capture_output=True, text=True, timeout=600)
    assert (out / "summary.csv").is_file(), proc.stderr
    written = render_reports(out, jobs=1, pdf="flagged")
    rows = summary_rows(out)
    assert len(written["parts"]) == len(rows)
    for page in pages(out):
        parse(page)
    flagged = [r for r in rows if r["flags"] or r["status"] != "ok"]
    assert n_pages(written["pdf"]) == _expected_pages(flagged)


def _report_files(out: Path) -> dict:
    """Every file the reports wrote (pages, figures, booklet, stamps), by path."""
    files = [p for p in out.rglob("*") if p.is_file() and (p.suffix in (".html", ".png", ".svg", ".pdf")
                                                           or ASSETS in p.parts)]
    return {p.relative_to(out): p for p in files}


def test_unchanged_parts_are_skipped_and_changed_ones_rendered_as_from_scratch(tmp_path):
    out = build_results(tmp_path / "r")
    render_reports(out, jobs=1, pdf="all")
    before = {rel: p.stat().st_mtime_ns for rel, p in _report_files(out).items()}
    again = render_reports(out, jobs=1, pdf="all")
    assert again["rendered"] == []
    assert {rel: p.stat().st_mtime_ns for rel, p in _report_files(out).items()} == before  # nothing rewritten
    n_ok = sum(r["status"] == "ok" for r in summary_rows(out))
    assert len(again["parts"]) == len(summary_rows(out)) and len(again["images"]) == 2 * n_ok  # thumbnail, sheet

    # One document changes, another part loses a figure: those two (and the booklet) are redrawn.
    rows = [r for r in summary_rows(out) if r["status"] == "ok"]
    changed, damaged = out / rows[0]["json"], out / rows[1]["json"]
    doc = json.loads(changed.read_text(encoding="utf-8"))
    doc["notes"] = "revised drawing"
    changed.write_text(json.dumps(doc), encoding="utf-8")
    damaged.with_name(damaged.stem + "_thumb.svg").unlink()
    third = render_reports(out, jobs=1, pdf="all")
    assert sorted(third["rendered"]) == sorted(p.with_suffix(".html") for p in (changed, damaged))
    rewritten = {rel for rel, p in _report_files(out).items() if p.stat().st_mtime_ns != before.get(rel)}
    mine = {changed.stem, damaged.stem}
    assert all(any(rel.name.startswith(s) for s in mine) or rel.name in ("report.pdf", "report.key") for rel in rewritten)
    assert Path(changed.relative_to(out)).with_suffix(".html") in rewritten
    assert "revised drawing" in changed.with_suffix(".html").read_text(encoding="utf-8")

    # The incremental result is byte for byte what a render from scratch writes.
    copy = tmp_path / "copy"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("*.html", "*.png", "*.svg", "*.pdf", ASSETS))
    render_reports(copy, jobs=2, pdf="all")
    mine, fresh = _report_files(out), _report_files(copy)
    assert sorted(mine) == sorted(fresh)
    for rel in mine:
        assert mine[rel].read_bytes() == fresh[rel].read_bytes(), rel


def test_booklet_pages_are_added_for_parts_rendered_without_them(tmp_path):
    """pdf="none" then pdf="all": the pages stay, only the booklet pages are made."""
    out = build_results(tmp_path / "r")
    render_reports(out, jobs=1, pdf="none")
    pages = {p: p.stat().st_mtime_ns for p in (out / "parts").glob("*.html")}
    written = render_reports(out, jobs=1, pdf="all")
    assert written["rendered"] == []
    assert {p: p.stat().st_mtime_ns for p in (out / "parts").glob("*.html")} == pages
    assert n_pages(written["pdf"]) == _expected_pages(summary_rows(out))
