"""Design-review reports of a results folder: index.html, parts/<stem>.html with PNG
figures beside them, and report.pdf.

Works from the folder's files alone (run.json, summary.csv, parts/*.json; see
docs/reports.md), so ``analyzer report OUT`` re-renders without re-analysing.  Part
pages are rendered in parallel with joblib; each worker reuses its own matplotlib
figures (Agg canvases, no pyplot state).
"""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from joblib import Parallel, delayed

from .booklet import assemble, pages_for, pdf_pages, write_summary
from .html import render_index, render_part
from .model import load_part, load_run
from .sheets import Sheets

PDF_CHOICES = ("all", "flagged", "none")
#: Parts per worker task: enough to amortise building a worker's figures, small enough
#: to balance; fixed (not derived from ``jobs``) so the booklet is the same for any jobs.
CHUNK = 10

__all__ = ["PDF_CHOICES", "pages_for", "render_reports"]


def write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (temporary file in the same folder)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _render_chunk(out: Path, rows: list, in_pdf: list, chunk_pdf: Path | None) -> list:
    """Render the pages and images of some parts, and the booklet pages of those with
    ``in_pdf`` into ``chunk_pdf``; returns (page, [images]) per part."""
    sheets = Sheets()
    written = []
    pdf = pdf_pages(chunk_pdf) if chunk_pdf is not None else None
    try:
        for row, booklet in zip(rows, in_pdf):
            view = load_part(out, row)
            page = out / row.page
            images = sheets.part_images(view, page.parent) if view.ok else {}
            write_text(page, render_part(view, images))
            written.append((page, [page.parent / name for name in images.values()]))
            if booklet:
                sheets.part_pages(view, pdf)
    finally:
        if pdf is not None:
            pdf.close()
    return written


def render_reports(out_dir, jobs: int = 1, pdf: str = "all") -> dict:
    """Render the reports of the results folder ``out_dir``.

    jobs: worker processes (joblib; -1 = all cores).
    pdf:  "all" (every part), "flagged" (flagged and failed parts only) or "none".
    Returns {"index": Path, "parts": [Path], "images": [Path], "pdf": Path | None}.
    """
    if pdf not in PDF_CHOICES:
        raise ValueError(f"pdf must be one of {', '.join(PDF_CHOICES)}, got {pdf!r}")
    out = Path(out_dir)
    run = load_run(out)
    rows = list(run.rows)
    in_pdf = [pdf == "all" or (pdf == "flagged" and r.flagged) for r in rows]
    tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
    try:
        tasks = []
        for i in range(0, len(rows), CHUNK):
            chunk_pdf = tmp / f"chunk-{i:07d}.pdf" if any(in_pdf[i:i + CHUNK]) else None
            tasks.append((rows[i:i + CHUNK], in_pdf[i:i + CHUNK], chunk_pdf))
        results = Parallel(n_jobs=jobs)(delayed(_render_chunk)(out, *t) for t in tasks)
        booklet = None
        if pdf != "none":
            chosen = [r for r, b in zip(rows, in_pdf) if b]
            parts = [write_summary(run, chosen, tmp / "summary.pdf")] + [t[2] for t in tasks if t[2] is not None]
            booklet = assemble(parts, out / "report.pdf", f"Design review: {run.run.get('catalog', '')}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    pages = [page for chunk in results for page, _ in chunk]
    images = [img for chunk in results for _, imgs in chunk for img in imgs]
    index = out / "index.html"
    write_text(index, render_index(run, booklet.name if booklet else None))
    return {"index": index, "parts": pages, "images": images, "pdf": booklet}
