"""The PDF design-review booklet: a summary page, then two pages per analysed part (one
per failed part), drawn with matplotlib's multi-page PDF backend.

Workers draw the pages of their chunk of parts into a chunk PDF (``write_chunk``);
``assemble`` puts the summary page and the chunks together in order with pypdf.
"""
from __future__ import annotations

import os
from pathlib import Path

from matplotlib.backends.backend_pdf import PdfPages
from pypdf import PdfWriter

from .model import RunView
from .sheets import A4, clip, new_figure, page_header, set_header

#: Fixed metadata (no creation date) so the same results give the same pages.
METADATA = {"Creator": "analyzer", "Producer": "analyzer (matplotlib, pypdf)", "CreationDate": None}
#: Parts listed on the summary page; the rest are in index.html.
SUMMARY_ROWS = 60


def pages_for(rows) -> int:
    """Pages the booklet will have for these rows (summary, 2 per ok part, 1 per failed)."""
    return 1 + sum(2 if r.status == "ok" else 1 for r in rows)


def pdf_pages(path: Path) -> PdfPages:
    return PdfPages(path, metadata=METADATA)


def _n(x) -> str:
    return "" if x is None else str(x)


def summary_text(run: RunView, rows) -> str:
    r = run.run
    t = run.totals
    lines = [f"analyzer {r.get('analyzer_version', '')}   run {r.get('started', '')} → {r.get('finished', '')}",
             f"{t['parts']} parts: {t['ok']} analysed ({t['flagged']} flagged), {t['error']} failed; "
             f"{t['orientable']} can be oriented onto a single face",
             "planner: " + ", ".join(f"{k}={v}" for k, v in r.get("params", {}).items()),
             "feeder: " + ", ".join(f"{k}={v}" for k, v in r.get("feeder", {}).items()),
             "flags: " + (", ".join(f"{c} ×{n}" for c, n in run.flag_counts) or "none"), "",
             f"This booklet: {len(rows)} part(s), flagged and failed first, two pages each (one if failed).", ""]
    head = f"{'part':<44} {'status':<6} {'faces':>5} {'orient.':>7} {'wobbles':>7} {'window°':>8}  flags"
    lines += [head, "-" * len(head)]
    for row in rows[:SUMMARY_ROWS]:
        v = row.values
        win = "" if v.get("min_window_deg") is None else f"{v['min_window_deg']:.2f}"
        lines.append(f"{clip(row.part, 44):<44} {row.status:<6} {_n(v.get('n_faces')):>5} "
                     f"{_n(v.get('n_orientable')):>7} {_n(v.get('shortest_len')):>7} {win:>8}  "
                     + clip(", ".join(row.flags), 40))
    if len(rows) > SUMMARY_ROWS:
        lines.append(f"… and {len(rows) - SUMMARY_ROWS} more parts (see index.html)")
    return "\n".join(lines)


def write_summary(run: RunView, rows, path: Path) -> Path:
    """The booklet's first page: run, totals, flag counts and the parts it contains."""
    fig = new_figure(A4)
    set_header(page_header(fig), "Parts-feeder design review", f"catalog {run.run.get('catalog', '')}")
    fig.text(0.05, 0.9, summary_text(run, rows), fontsize=7, va="top", family="monospace")
    with pdf_pages(path) as pdf:
        pdf.savefig(fig)
    return path


def assemble(parts: list, path: Path, title: str) -> Path:
    """Concatenate the PDFs ``parts`` (in order) into ``path`` atomically."""
    writer = PdfWriter()
    for p in parts:
        writer.append(str(p))
    writer.add_metadata({"/Title": title, "/Creator": METADATA["Creator"]})
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        writer.write(fh)
    os.replace(tmp, path)
    return path
