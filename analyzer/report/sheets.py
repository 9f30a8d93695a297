"""The figures of a part page, as files beside it: SVG drawings of a 3-D part (canvas.py,
drawn from its document alone, so the same document always gives the same bytes whatever
was drawn before in the process), matplotlib PNGs for a planar part (planar_sheets.py).

The booklet places the same drawings as PDF vectors (booklet.py) and the planar PNGs as
they are.
"""
from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from ..fileio import atomic_file
from .class_plot import class_figure
from .graph_plot import graphs_figure
from .margin_plot import margin_figure
from .model import PartView
from .probability_plot import probability_figure
from .spectrum_plot import spectrum_figure
from .views import poses_figure, thumbnail, views_figure

DPI = 110
LEGEND = dict(fontsize=6.5, frameon=False)
#: What the figures of a part page show, in page order (graphs only for small parts).
KINDS = ("poses", "views", "margin", "spectrum", "odds", "classes", "graphs", "thumb")

_planar = []  # this process's planar figures, built on first use (matplotlib)


def part_figures(view: PartView) -> dict:
    """{kind: Canvas} of a 3-D part (KINDS; no "graphs" for a big part or no strategy)."""
    figs = {"poses": poses_figure(view), "views": views_figure(view), "margin": margin_figure(view), "spectrum": spectrum_figure(view),
            "odds": probability_figure(view),
            "classes": class_figure(view), "graphs": graphs_figure(view), "thumb": thumbnail(view)}
    return {k: v for k, v in figs.items() if v is not None}


def part_images(view: PartView, folder: Path, write) -> tuple:
    """Write the part's figure files into ``folder`` with ``write(path, text)``: a 3-D
    part's thumbnail (its other figures go inline into its page), a planar part's PNGs;
    returns ({kind: file name}, {kind: Canvas} or None for a planar part)."""
    stem = view.row.stem
    if view.doc.get("planar"):  # a polygon tilted left or right (analyzer.planar)
        if not _planar:
            from .planar_sheets import PlanarSheets
            _planar.append(PlanarSheets())
        return _planar[0].part_images(view, folder), None
    figs = part_figures(view)
    names = {"thumb": f"{stem}_thumb.svg"}
    write(folder / names["thumb"], figs["thumb"].svg(view.row.part))
    return names, figs


def atomic_png(fig: Figure, path: Path) -> None:
    """Save ``fig`` as an 8-bit greyscale PNG (the figures use no colour: a third of the
    encoding time and half the size of RGBA), atomically (``analyzer.fileio``)."""
    fig.canvas.draw()
    rgba = Image.frombuffer("RGBA", fig.canvas.get_width_height(), fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    with atomic_file(path) as f:
        # Level 3 deflate: half the time of the default 6 for about a tenth more bytes.
        rgba.convert("L").save(f, format="png", compress_level=3)


def new_figure(size) -> Figure:
    """A Figure on its own Agg canvas (no pyplot)."""
    fig = Figure(figsize=size, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def clip(text: str, n: int) -> str:
    text = str(text)
    return text if len(text) <= n else text[: n - 1] + "…"
