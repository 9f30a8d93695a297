"""The PDF design-review booklet: a summary page, then two pages per analysed part (one
per failed part), with matplotlib's multi-page PDF backend.

The part pages show the very PNG figures of the part's HTML page (drawn once, read back
from disk) beside vector text: drawing the figures a second time as PDF vectors cost
more than drawing them at all.  Each part's pages are a small PDF of their own (cached
beside the report, see ``analyzer.report``); ``assemble`` joins the summary page and
the parts' PDFs in order with pypdf.
"""
from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from PIL import Image
from pypdf import PdfWriter

from . import figures as fg
from .model import PartView, RunView
from .sheets import DPI, clip, new_figure

A4 = (8.27, 11.69)
#: Fixed metadata (no creation date) so the same results give the same pages.
METADATA = {"Creator": "analyzer", "Producer": "analyzer (matplotlib, pypdf)", "CreationDate": None}
#: Parts listed on the summary page; the rest are in index.html.
SUMMARY_ROWS = 60
#: Part pages flow from the top (inches): figures at their own size or smaller, centred,
#: at most WIDTH wide and as tall as their slot allows; the text follows them.
TOP, GAP, WIDTH = 1.0, 0.15, A4[0] - 0.7
VIEWS_MAX_H, SPECTRUM_MAX_H, CLASSES_MAX_H, GRAPHS_MAX_H = 3.2, 3.4, 5.9, 2.2


def pages_for(rows) -> int:
    """Pages the booklet will have for these rows (summary, 2 per ok part, 1 per failed)."""
    return 1 + sum(2 if r.status == "ok" else 1 for r in rows)


def pdf_pages(path: Path) -> PdfPages:
    return PdfPages(path, metadata=METADATA)


def page_header(fig) -> tuple:
    """The title and subtitle Text objects of a booklet page (filled by ``set_header``)."""
    return (fig.text(0.05, 0.965, "", fontsize=13, fontweight="bold", va="top"),
            fig.text(0.05, 0.94, "", fontsize=8, va="top", color="0.25"))


def set_header(head: tuple, title: str, subtitle: str) -> None:
    head[0].set_text(clip(title, 80))
    head[1].set_text(clip(subtitle, 130))


def _n(x) -> str:
    return "" if x is None else str(x)


def summary_text(run: RunView, rows) -> str:
    r = run.run
    t = run.totals
    # No run times: the booklet depends on the results alone, so re-running an unchanged
    # catalog leaves it as it is (index.html and run.json say when the run was).
    lines = [f"analyzer {r.get('analyzer_version', '')}",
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


class _Slot:
    """An axes showing one PNG figure, unresampled in the PDF (the viewer scales it)."""

    def __init__(self, fig):
        self.ax = fig.add_axes((0, 0, 1, 1))
        self.ax.set_axis_off()
        self.image = self.ax.imshow(np.zeros((1, 1), dtype=np.uint8), cmap="gray", vmin=0, vmax=255,
                                    interpolation="none")

    def show(self, png: Path | None, top: float, max_h: float) -> float:
        """Show ``png`` (or nothing) with its top ``top`` inches below the page's; returns
        where the next thing goes."""
        self.ax.set_visible(png is not None)
        if png is None:
            return top
        with Image.open(png) as im:
            data = np.asarray(im.convert("L"))
        h, w = data.shape
        self.image.set_data(data)
        self.image.set_extent((-0.5, w - 0.5, h - 0.5, -0.5))
        self.ax.set_xlim(-0.5, w - 0.5)
        self.ax.set_ylim(h - 0.5, -0.5)
        scale = min(1.0, WIDTH * DPI / w, max_h * DPI / h)
        w_in, h_in = w * scale / DPI, h * scale / DPI
        page_w, page_h = A4
        self.ax.set_position(((page_w - w_in) / 2 / page_w, 1 - (top + h_in) / page_h, w_in / page_w, h_in / page_h))
        return top + h_in + GAP


class Booklet:
    """Reusable page figures for the parts' booklet pages (``write_part``)."""

    def __init__(self):
        self.page1 = new_figure(A4)
        self.head1 = page_header(self.page1)
        self.views, self.spectrum = _Slot(self.page1), _Slot(self.page1)
        self.text1 = self.page1.text(0.05, 0, "", fontsize=7.5, family="monospace", va="top")
        self.page2 = new_figure(A4)
        self.head2 = page_header(self.page2)
        self.classes, self.graphs = _Slot(self.page2), _Slot(self.page2)
        self.text2 = self.page2.text(0.05, 0, "", fontsize=7.5, family="monospace", va="top")
        self.text_page = new_figure(A4)
        self.text_head = page_header(self.text_page)
        self.text_body = self.text_page.text(0.05, 0.9, "", fontsize=9, va="top")

    def write_part(self, view: PartView, images: dict, path: Path) -> int:
        """Write the part's booklet pages to the PDF ``path`` (atomically) from its PNG
        figures ``images`` ({kind: Path}); returns the number of pages."""
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        with pdf_pages(tmp) as pdf:
            pages = self._draw(view, images, pdf)
        os.replace(tmp, path)
        return pages

    def _draw(self, view: PartView, images: dict, pdf) -> int:
        if not view.ok:
            set_header(self.text_head, view.row.part, "analysis failed")
            src = (view.doc.get("source") or {}).get("file", "")
            self.text_body.set_text("Error:\n" + textwrap.fill(str(view.doc.get("error", "")), 95)
                                    + f"\n\nSource file: {src}")
            pdf.savefig(self.text_page)
            return 1
        set_header(self.head1, view.row.part, _subtitle(view))
        top = self.spectrum.show(images["spectrum"], self.views.show(images["views"], TOP, VIEWS_MAX_H), SPECTRUM_MAX_H)
        self.text1.set_y(1 - top / A4[1])
        self.text1.set_text(_operator_text(view))
        pdf.savefig(self.page1)
        graphs = images.get("graphs")
        set_header(self.head2, view.row.part, "class diagram, transition graphs, orientable faces"
                   if graphs else "class diagram, orientable faces")
        top = self.graphs.show(graphs, self.classes.show(images["classes"], TOP, CLASSES_MAX_H), GRAPHS_MAX_H)
        self.text2.set_y(1 - top / A4[1])
        self.text2.set_text(_orientable_text(view))
        pdf.savefig(self.page2)
        return 2


def _subtitle(view: PartView) -> str:
    flags = ", ".join(f["code"] for f in view.doc.get("flags", [])) or "no flags"
    best = (f"best: {len(view.steps)} wobble(s) to {fg.faces_label(view.final)}" if view.best is not None
            else "no strategy")
    return f"{view.n} hull faces, {int(view.stable.sum())} resting; {best}; {flags}"


def _operator_text(view: PartView) -> str:
    lines = [f"Strategy for the operator ({view.best_reason})", "",
             f"{'step':>4}  {'set tilt to':>11}  {'window (deg)':>17}  part then rests on one of",
             f"{'0':>4}  {'0° (flat)':>11}  {'':>17}  {fg.faces_label(view.doc['initial'], 12)}"]
    for st in view.steps:
        lines.append(f"{st.number:>4}  {st.tilt:>10.2f}°  {st.lo:>7.2f} – {st.hi:>6.2f}  {fg.faces_label(st.after, 12)}")
    if view.best is None:
        lines.append("no strategy found")
    flags = view.doc.get("flags", [])
    lines += ["", "Flags:" if flags else "Flags: none"]
    for f in flags[:8]:
        lines += textwrap.wrap(f"{f['code']}: {f['reason']}", 110, initial_indent="  ", subsequent_indent="    ")[:3]
    notes = view.doc.get("notes")
    if notes:
        lines += [""] + textwrap.wrap("Notes: " + str(notes), 110)[:4]
    return "\n".join(lines)


def _orientable_text(view: PartView) -> str:
    rows = view.doc.get("orientable_faces", [])
    lines = [f"Orientable faces ({len(rows)}): shortest strategy to each", ""]
    for o in rows[:14]:
        steps = ", ".join(f"{t:.2f}°" for t in o["tilts_deg"]) or "none"
        lines.append(f"  face {o['face']:>4}: {o['length']} wobble(s), tilts {steps}; "
                     f"narrowest window {o['min_window_deg']:.2f}°")
    if len(rows) > 14:
        lines.append(f"  … and {len(rows) - 14} more (see the part page)")
    if not rows:
        lines.append("  none: no strategy leaves the part on a single face")
    return "\n".join(lines)
