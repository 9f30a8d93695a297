"""Figure layouts: the PNG images of a part page and the pages of the PDF booklet.

A ``Sheets`` object builds its matplotlib Figures, Axes and fixed legends once (Agg
canvases, no pyplot) and, part after part, only removes and redraws the data artists:
creating and clearing axes and their ticks is most of matplotlib's cost otherwise.
"""
from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from . import figures as fg
from .model import PartView

DPI = 110
A4 = (8.27, 11.69)
LEGEND = dict(fontsize=6.5, frameon=False)
GRAPH_W, GRAPH_LEGEND_W = 3.0, 2.2  # inches per transition graph and for their legend


def atomic_png(fig: Figure, path: Path) -> None:
    """Save ``fig`` as an 8-bit greyscale PNG (the figures use no colour: a third of the
    encoding time and half the size of RGBA) through a temporary file (atomic replace)."""
    fig.canvas.draw()
    rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3]
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    Image.fromarray(rgb).convert("L").save(tmp, format="png")
    os.replace(tmp, path)


def classes_height(view: PartView) -> float:
    """Inches for the class diagram: taller for more faces, within page-friendly bounds."""
    return min(7.0, max(3.2, 1.6 + 0.12 * view.n))


def _vector(view: PartView) -> bool:
    return view.n * (view.m + 1) <= fg.VECTOR_CELLS


class _Legends:
    """Legends of one figure or axes keyed by what they depend on; only one is shown."""

    def __init__(self, owner, **kw):
        self.owner, self.kw, self.made = owner, kw, {}
        self.shown, self.shown_cached = None, True

    def show(self, key, handles_fn, cache: bool = True) -> None:
        if self.shown is not None:
            self.shown.set_visible(False)
            if not self.shown_cached:
                self.shown.remove()
        leg = self.made.get(key) if cache else None
        if leg is None:
            leg = self.owner.legend(handles=handles_fn(), **self.kw)
            if cache:
                self.made[key] = leg
        leg.set_visible(True)
        self.shown, self.shown_cached = leg, cache


def _legend_axes(fig: Figure, spec):
    ax = fig.add_subplot(spec)
    ax.set_axis_off()
    return ax


class Sheets:
    """Reusable figures for the part images (``part_images``) and booklet pages."""

    def __init__(self):
        # Images beside the part page.
        self.views = new_figure((9.0, 3.3))
        self.views_axes = self.views.subplots(1, 3)
        for ax in self.views_axes:
            fg.setup_picture(ax)
        self.views.subplots_adjust(left=0.01, right=0.99, top=0.92, bottom=0.09, wspace=0.05)
        self.views.legend(handles=fg.views_legend(), loc="lower center", ncol=4, **LEGEND)

        self.spectrum = new_figure((9.0, 3.6))
        self.spectrum_ax = self.spectrum.add_subplot()
        self.spectrum.subplots_adjust(left=0.07, right=0.99, top=0.93, bottom=0.25)
        self.spectrum_legend = _Legends(self.spectrum, loc="lower center", ncol=3, **LEGEND)

        self.classes = new_figure((9.0, 4.0))
        self.classes_ax = self.classes.add_subplot()
        self.classes_legend = _Legends(self.classes, loc="lower center", ncol=3, **LEGEND)

        self.graphs = new_figure((9.0, 3.2))
        self.graph_axes = [self.graphs.add_axes((0, 0, 1, 1)) for _ in range(3)]
        for ax in self.graph_axes:
            fg.setup_picture(ax)
        self.graphs_legend = _Legends(self.graphs, loc="center right", **LEGEND)

        # Booklet pages.
        self.page1 = new_figure(A4)
        self.page1_head = page_header(self.page1)
        gs = self.page1.add_gridspec(5, 3, left=0.05, right=0.97, top=0.9, bottom=0.04, hspace=0.6,
                                     height_ratios=[2.2, 0.25, 2.4, 0.45, 2.6])
        self.page1_views = [self.page1.add_subplot(gs[0, i]) for i in range(3)]
        for ax in self.page1_views:
            fg.setup_picture(ax)
        _legend_axes(self.page1, gs[1, :]).legend(handles=fg.views_legend(), loc="center", ncol=4, **LEGEND)
        self.page1_spectrum = self.page1.add_subplot(gs[2, :])
        self.page1_spectrum_legend = _Legends(_legend_axes(self.page1, gs[3, :]), loc="center", ncol=3, **LEGEND)
        self.page1_text = _legend_axes(self.page1, gs[4, :]).text(0, 1, "", fontsize=7.5, family="monospace", va="top")

        self.page2 = {}
        for graphs in (True, False):
            fig = new_figure(A4)
            head = page_header(fig)
            gs = fig.add_gridspec(4, 4, left=0.07, right=0.97, top=0.9, bottom=0.04, hspace=0.5,
                                  height_ratios=[4.2, 0.3, 2.2 if graphs else 0.01, 1.6])
            cls = fig.add_subplot(gs[0, :])
            cls_legend = _Legends(_legend_axes(fig, gs[1, :]), loc="center", ncol=3, **LEGEND)
            gaxes, glegend = [], None
            if graphs:
                gaxes = [fig.add_subplot(gs[2, i]) for i in range(3)]
                for ax in gaxes:
                    fg.setup_picture(ax)
                glegend = _Legends(_legend_axes(fig, gs[2, 3]), loc="center", **LEGEND)
            text = _legend_axes(fig, gs[3, :]).text(0, 1, "", fontsize=7.5, family="monospace", va="top")
            self.page2[graphs] = (fig, head, cls, cls_legend, gaxes, glegend, text)

        self.text_page = new_figure(A4)
        self.text_head = page_header(self.text_page)
        self.text_body = self.text_page.text(0.05, 0.9, "", fontsize=9, va="top")

    # -- images beside the part page -------------------------------------------------
    def part_images(self, view: PartView, folder: Path) -> dict:
        """Write the part's PNGs into ``folder``; returns {kind: file name}."""
        stem = view.row.stem
        out = {}
        for ax in self.views_axes:
            fg.wipe(ax)
        fg.render_views(self.views_axes, view)
        out["views"] = _save(self.views, folder, f"{stem}_views.png")

        fg.wipe(self.spectrum_ax)
        fg.draw_spectrum(self.spectrum_ax, view)
        self.spectrum_legend.show(None, lambda: fg.spectrum_legend(view), cache=False)
        out["spectrum"] = _save(self.spectrum, folder, f"{stem}_spectrum.png")

        h = classes_height(view)
        self.classes.set_size_inches(9.0, h)
        self.classes_ax.set_position((0.08, 1.0 / h, 0.91, 1 - 1.3 / h))
        fg.wipe(self.classes_ax)
        fg.draw_classes(self.classes_ax, view)
        vec = _vector(view)
        self.classes_legend.show(vec, lambda: fg.classes_legend(vec))
        out["classes"] = _save(self.classes, folder, f"{stem}_classes.png")

        actions = fg.graph_actions(view)
        if view.small and actions:
            n = min(len(actions), len(self.graph_axes))
            width = GRAPH_W * n + GRAPH_LEGEND_W
            self.graphs.set_size_inches(width, 3.2)
            pos = fg.graph_layout(view)
            for i, ax in enumerate(self.graph_axes):
                fg.wipe(ax)
                ax.set_visible(i < n)
                if i < n:
                    ax.set_position(((0.05 + GRAPH_W * i) / width, 0.03, (GRAPH_W - 0.1) / width, 0.87))
                    fg.draw_graph(ax, view, *actions[i], pos)
            all_stable = bool(view.stable.all())
            self.graphs_legend.show(all_stable, lambda: fg.graph_legend(view))
            out["graphs"] = _save(self.graphs, folder, f"{stem}_graphs.png")
        return out

    # -- booklet pages ------------------------------------------------------------------
    def part_pages(self, view: PartView, pdf) -> int:
        """Draw the part's booklet pages into ``pdf`` (a PdfPages); returns pages added."""
        if not view.ok:
            set_header(self.text_head, view.row.part, "analysis failed")
            src = (view.doc.get("source") or {}).get("file", "")
            self.text_body.set_text("Error:\n" + textwrap.fill(str(view.doc.get("error", "")), 95)
                                    + f"\n\nSource file: {src}")
            pdf.savefig(self.text_page)
            return 1
        set_header(self.page1_head, view.row.part, _subtitle(view))
        for ax in self.page1_views:
            fg.wipe(ax)
        fg.render_views(self.page1_views, view)
        fg.wipe(self.page1_spectrum)
        fg.draw_spectrum(self.page1_spectrum, view)
        self.page1_spectrum_legend.show(None, lambda: fg.spectrum_legend(view), cache=False)
        self.page1_text.set_text(_operator_text(view))
        pdf.savefig(self.page1)

        actions = fg.graph_actions(view)
        graphs = bool(view.small and actions)
        fig, head, cls, cls_legend, gaxes, glegend, text = self.page2[graphs]
        set_header(head, view.row.part, "class diagram, transition graphs, orientable faces"
                         if graphs else "class diagram, orientable faces")
        fg.wipe(cls)
        fg.draw_classes(cls, view)
        vec = _vector(view)
        cls_legend.show(vec, lambda: fg.classes_legend(vec))
        if graphs:
            pos = fg.graph_layout(view)
            for i, ax in enumerate(gaxes):
                fg.wipe(ax)
                ax.set_visible(i < len(actions))
                if i < len(actions):
                    fg.draw_graph(ax, view, *actions[i], pos)
            glegend.show(bool(view.stable.all()), lambda: fg.graph_legend(view))
        text.set_text(_orientable_text(view))
        pdf.savefig(fig)
        return 2


def new_figure(size) -> Figure:
    """A Figure on its own Agg canvas (no pyplot)."""
    fig = Figure(figsize=size, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def page_header(fig: Figure) -> tuple:
    """The title and subtitle Text objects of a booklet page (filled by ``set_header``)."""
    return (fig.text(0.05, 0.965, "", fontsize=13, fontweight="bold", va="top"),
            fig.text(0.05, 0.94, "", fontsize=8, va="top", color="0.25"))


def set_header(head: tuple, title: str, subtitle: str) -> None:
    head[0].set_text(clip(title, 80))
    head[1].set_text(clip(subtitle, 130))


def _save(fig: Figure, folder: Path, name: str) -> str:
    atomic_png(fig, folder / name)
    return name


def clip(text: str, n: int) -> str:
    text = str(text)
    return text if len(text) <= n else text[: n - 1] + "…"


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
