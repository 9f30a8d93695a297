"""The PDF booklet and its page writer (analyzer/report/pdf.py): figures drawn as vectors
whose text pdftotext reads back uncut, PNGs (planar parts) embedded with their very pixels,
text on the right pages, odd part names (non-Latin, parentheses, backslashes) that still
give a valid PDF, and the layout rules (figures never enlarged, centred, text kept above
the bottom margin)."""
from __future__ import annotations

import csv
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pikepdf
import pytest
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report_fixtures import ERROR_PART, build_results, fixture_parts  # noqa: E402

from analyzer.report import CHUNK, render_reports  # noqa: E402
from analyzer.report.booklet import PAGE_W, PAGES_PER_PART, WIDTH, assemble  # noqa: E402
from analyzer.report.model import load_run, part_view  # noqa: E402
from analyzer.report.sheets import part_figures  # noqa: E402
from analyzer.report.pdf import Document, fit, pdf_string  # noqa: E402
from analyzer.shapes import box  # noqa: E402

#: Non-cp1252 letters (ő, Ω, 部品), one with a cp1252 NFKD base (ő -> o), and the three
#: characters a PDF string must escape.
ODD = "Zürich (v2) \\ ő-bracket Ω 部品"
ODD_IN_PDF = "Zürich (v2) \\ o-bracket ? ??"


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    parts = [p for p in fixture_parts() if p[0] in ("demo/split_coin", "blocks/box_1x2x3")]
    parts.append((ODD, box(1.0, 1.5, 2.5), None, None))
    out = build_results(tmp_path_factory.mktemp("booklet"), parts=parts)
    render_reports(out, jobs=1, pdf="all")
    return out


def pdftotext_pages(path: Path) -> list:
    exe = shutil.which("pdftotext")
    if exe is None:
        pytest.skip("pdftotext (poppler-utils) is not installed")
    text = subprocess.run([exe, "-enc", "UTF-8", str(path), "-"], check=True, capture_output=True, timeout=120).stdout
    return text.decode("utf-8").split("\f")[:-1]


def documents(out: Path) -> list:
    """(row, part document, booklet stamp) of every part, in booklet order."""
    rows = load_run(out).rows
    stamps = [json.loads((out / "assets" / Path(r.json).with_suffix(".key")).read_text()) for r in rows]
    return [(r, json.loads((out / r.json).read_text()), s) for r, s in zip(rows, stamps)]


def page_images(pdf_path: Path) -> list:
    """Per page, the decoded image XObjects in the order they were placed (Im0, Im1, ...)."""
    with pikepdf.open(pdf_path) as pdf:
        pages = []
        for page in pdf.pages:
            xobjects = page.Resources.get("/XObject", {})
            names = sorted(xobjects.keys(), key=lambda n: int(n[3:]))
            pages.append([pikepdf.PdfImage(xobjects[n]).as_pil_image() for n in names])
        return pages


def pixels(im: Image.Image) -> np.ndarray:
    return np.asarray(im)


#: The booklet page (of a part's four) each figure is drawn on.
PAGE_OF = {"views": 0, "spectrum": 0, "margin": 1, "odds": 1, "poses": 1, "classes": 2, "graphs": 2}


def test_figures_are_vector_drawings_whose_text_the_pdf_holds(results):
    """A 3-D part's booklet pages draw its figures as vectors (no image), and every text of
    the drawings is in the PDF's text, uncut, on the page that shows it."""
    for row, doc, stamp in documents(results):
        if doc["status"] != "ok":
            continue
        figs = part_figures(part_view(doc, row))
        with pikepdf.open(results / stamp["pdf"]) as pdf:
            assert all("/XObject" not in page.Resources for page in pdf.pages), row.part
        pages = [" ".join(p.split()) for p in pdftotext_pages(results / stamp["pdf"])]
        for kind, at in PAGE_OF.items():
            if kind in figs:
                for t in figs[kind].texts:
                    if t.role in ("title", "inset", "legend", "axis"):
                        assert " ".join(t.text.split()) in pages[at], (row.part, kind, t.text)


def test_a_greyscale_png_goes_in_unchanged(tmp_path):
    """The fast path copies the PNG's compressed data: the image stream's raw bytes are a
    piece of the PNG file."""
    rng = np.random.default_rng(1)
    for mode, shape in (("L", (40, 70)), ("RGB", (30, 50, 3))):
        png = tmp_path / f"{mode}.png"
        Image.fromarray(rng.integers(0, 256, shape, dtype=np.uint8), mode).save(png, compress_level=3)
        doc = Document()
        doc.page().image(png, 10, 10, 100, 60)
        pdf_path = doc.save(tmp_path / f"{mode}.pdf")
        with pikepdf.open(pdf_path) as pdf:
            xobj = pdf.pages[0].Resources.XObject["/Im0"]
            assert xobj.DecodeParms.Predictor == 15
            assert xobj.read_raw_bytes() in png.read_bytes()
        (im,), = page_images(pdf_path)
        with Image.open(png) as ref:
            assert im.mode == mode and np.array_equal(pixels(im), pixels(ref))


def test_other_pngs_are_decoded_and_flattened_on_white(tmp_path):
    rng = np.random.default_rng(2)
    rgb = rng.integers(0, 256, (20, 30, 3), dtype=np.uint8)
    alpha = np.where(rng.random((20, 30)) < 0.5, 0, 255).astype(np.uint8)
    Image.fromarray(np.dstack([rgb, alpha]), "RGBA").save(tmp_path / "rgba.png")
    grey = rng.integers(0, 256, (20, 30), dtype=np.uint8)
    Image.fromarray(np.dstack([grey, alpha]), "LA").save(tmp_path / "la.png")
    palette = Image.fromarray(rgb, "RGB").quantize(16)
    palette.save(tmp_path / "p.png")
    expected = {
        "rgba.png": np.where(alpha[..., None] == 255, rgb, 255),
        "la.png": np.where(alpha == 255, grey, 255),
        "p.png": np.asarray(palette.convert("RGB")),
    }
    doc = Document()
    for i, name in enumerate(expected):
        doc.page().image(tmp_path / name, 10, 10, 60, 40)
    pages = page_images(doc.save(tmp_path / "fallback.pdf"))
    for (im,), (name, want) in zip(pages, expected.items()):
        assert np.array_equal(pixels(im), want), name


def test_pdf_strings_are_escaped_and_degrade_to_cp1252():
    assert pdf_string("a(b)\\c") == b"a\\(b\\)\\\\c"
    assert pdf_string("é ő → 部") == "é o ? ?".encode("cp1252")
    assert pdf_string("50°–60° ×2 …") == "50°–60° ×2 …".encode("cp1252")


def test_pages_and_text_where_they_belong(results):
    docs = documents(results)
    pages = pdftotext_pages(results / "report.pdf")
    assert len(pages) == 1 + sum(PAGES_PER_PART if d["status"] == "ok" else 1 for _, d, _ in docs)
    assert "Parts-feeder design review" in pages[0]
    assert ERROR_PART in pages[0] and ODD_IN_PDF in pages[0]
    at = 1
    for row, doc, _ in docs:
        name = ODD_IN_PDF if row.part == ODD else row.part
        if doc["status"] != "ok":
            assert name in pages[at] and doc["error"] in pages[at]
            at += 1
            continue
        first, robust, second, sheet = pages[at:at + PAGES_PER_PART]
        at += PAGES_PER_PART
        assert all(name in p for p in (first, robust, second, sheet)) and "Operator's sheet" in sheet
        for flag in doc["flags"]:
            assert flag["code"] in first, (row.part, flag["code"])
        for o in doc["orientable_faces"]:
            assert all(f"{t:.2f}°" in second for t in o["tilts_deg"]), row.part
        if len(doc["orientable_faces"]) == 1:  # the only single-face strategy is the operator's
            assert all(f"{t:.2f}°" in first for t in doc["orientable_faces"][0]["tilts_deg"]), row.part
    assert at == len(pages)


def test_odd_names_give_valid_pdfs(results):
    for path in [results / "report.pdf", *(results / "assets").rglob("*.pdf")]:
        with pikepdf.open(path) as pdf:
            assert pdf.check_pdf_syntax() == [], path.name
            assert str(pdf.docinfo.Creator) == "analyzer" and "/CreationDate" not in pdf.docinfo
    with pikepdf.open(results / "report.pdf") as pdf:
        assert str(pdf.docinfo.Title).startswith("Design review")


def placements(pdf_path: Path) -> list:
    """Per page, the (scale, x, y) of each drawing's placement (its cm operator: scale, flipped)."""
    with pikepdf.open(pdf_path) as pdf:
        return [[(float(ops[0]), float(ops[4]), float(ops[5])) for ops, op in pikepdf.parse_content_stream(page)
                 if str(op) == "cm"] for page in pdf.pages]


def test_figures_are_centred_never_enlarged_and_within_the_width(results):
    checked = 0
    for row, doc, stamp in documents(results):
        if doc["status"] != "ok":
            continue
        figs = part_figures(part_view(doc, row))
        kinds = [[k for k, at in PAGE_OF.items() if at == page] for page in range(3)]
        for page, names in zip(placements(results / stamp["pdf"]), kinds):
            drawings = [figs[k] for k in names if k in figs]
            assert len(page) == len(drawings), row.part
            for (scale, x, _), canvas in zip(page, drawings):
                w = canvas.width * scale
                assert 0 < scale <= 1 and w <= WIDTH * 72 + 1e-3
                assert x + w / 2 == pytest.approx(PAGE_W * 72 / 2, abs=1e-2)
                checked += 1
    assert checked >= 6


def test_long_text_stops_above_the_bottom_margin(tmp_path):
    doc = Document()
    page = doc.page()
    end = page.text(30, 100, "\n".join(f"line {i}" for i in range(500)), "Courier", 10, bottom=800)
    assert end <= 800 + 12
    text = pdftotext_pages(doc.save(tmp_path / "long.pdf"))[0]
    assert "line 0" in text and "line 499" not in text and "more lines)" in text


def test_assemble_keeps_order_pages_and_title(tmp_path):
    parts = []
    for i in range(3):
        doc = Document()
        for j in range(i + 1):
            doc.page().text(50, 50, f"document {i} page {j}")
        parts.append(doc.save(tmp_path / f"d{i}.pdf"))
    out = assemble(parts, tmp_path / "all.pdf", "A title (with parens)")
    with pikepdf.open(out) as pdf:
        assert len(pdf.pages) == 6 and str(pdf.docinfo.Title) == "A title (with parens)"
        assert pdf.check_pdf_syntax() == []
    assert [p.strip() for p in pdftotext_pages(out)] == [f"document {i} page {j}" for i in range(3) for j in range(i + 1)]


def test_clipped_text_ends_within_its_width(tmp_path):
    """poppler measures the placed words with its own copy of the fonts' metrics."""
    exe = shutil.which("pdftotext")
    if exe is None:
        pytest.skip("pdftotext (poppler-utils) is not installed")
    doc = Document()
    page = doc.page()
    texts = [("W" * 120, "Helvetica-Bold", 13), ("i" * 50 + "M" * 80, "Helvetica", 8), ("x(y)" * 60, "Courier", 7),
             ("Zürich ő " * 30, "Helvetica", 9)]
    for i, (text, font, size) in enumerate(texts):
        clipped = fit(text, font, size, 400)
        assert clipped.endswith("…") and len(clipped) < len(text)
        page.text(50, 50 + 30 * i, clipped, font, size)
    page.text(50, 200, fit("short enough", "Helvetica", 10, 400), "Helvetica", 10)
    subprocess.run([exe, "-bbox", str(doc.save(tmp_path / "fit.pdf")), str(tmp_path / "fit.html")], check=True, timeout=60)
    boxes = [float(x) for x in re.findall(r'xMax="([0-9.]+)"', (tmp_path / "fit.html").read_text(encoding="utf-8"))]
    assert len(boxes) >= len(texts) and max(boxes) <= 450 + 0.5
    assert "short enough" in pdftotext_pages(tmp_path / "fit.pdf")[0]


def loky_workers() -> list:
    """Pids of this process's loky worker processes (Linux /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (stat.parent / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == os.getpid() and b"LokyProcess" in cmdline:
            found.append(int(stat.parent.name))
    return found


def test_workers_are_stopped_before_the_assembly_and_restart_for_the_next_render(tmp_path):
    """Also: booklet pages written in worker processes are those written in this one."""
    if not Path("/proc/self/stat").is_file():
        pytest.skip("needs Linux /proc to list worker processes")
    out = build_results(tmp_path / "r")
    with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    copies = [rows]
    for i in range(1, 4):  # enough parts for two worker tasks
        copy = [{**r, "part": f"{r['part']}#{i}", "json": r["json"].replace(".json", f"-{i}.json")} for r in rows]
        for r, c in zip(rows, copy):
            shutil.copyfile(out / r["json"], out / c["json"])
        copies.append(copy)
    with open(out / "summary.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(r for c in copies for r in c)
    n = sum(len(c) for c in copies)
    assert n > CHUNK
    serial = render_reports(out, jobs=1, pdf="all")["pdf"].read_bytes()
    for _ in range(2):  # the second parallel render needs new workers
        for f in [*(out / "parts").glob("*.svg"), *(out / "parts").glob("*.html"), out / "report.pdf"]:
            f.unlink()
        shutil.rmtree(out / "assets")
        written = render_reports(out, jobs=2, pdf="all")
        assert written["pdf"].read_bytes() == serial  # worker processes write the same bytes
        assert len(written["parts"]) == n and loky_workers() == []


def test_the_summary_page_gives_every_setting_and_flag_uncut(results):
    """The booklet's first page wraps the run's lines (planner settings, feeder, flag counts)
    instead of cutting them at the page's edge; its table rows keep their columns."""
    first = " ".join(pdftotext_pages(results / "report.pdf")[0].split())
    run = json.loads((results / "run.json").read_text(encoding="utf-8"))
    for key, value in {**run["params"], **run["feeder"]}.items():
        assert f"{key}={value}" in first, key
    for code, n in load_run(results).flag_counts:
        assert f"{code} ×{n}" in first, code


def test_the_operator_page_gives_the_recommended_strategy_s_reason_uncut(tmp_path):
    """The operator page's heading wraps: the reason the strategy was chosen (long where no
    single pose can be forced, as on tube.obj) is in the PDF's text whole."""
    import trimesh
    from analyzer.report.draw import plain
    mesh = trimesh.load(Path(__file__).parent / "meshes" / "tube.obj", force="mesh")
    out = build_results(tmp_path / "out", parts=[("tube", mesh, None, None)], with_error=False)
    render_reports(out, jobs=1, pdf="all")
    (row, doc, stamp), = documents(out)
    text = " ".join(" ".join(pdftotext_pages(out / stamp["pdf"])).split())
    reason = " ".join(plain(part_view(doc, row).best_reason).split())
    assert len(reason) > 90  # (beyond the heading's first line)
    assert f"Strategy for the operator ({reason})" in text
