"""Figure layouts of a planar part's page (``"planar": true``): the same image kinds as a
3-D part (views, spectrum, classes), so the page and the booklet place them alike, drawn
by ``planar_figures``.  Figures are built once per worker and reused (Agg, no pyplot).
"""
from __future__ import annotations

from pathlib import Path

from . import planar_figures as pf
from .model import PartView
from .sheets import LEGEND, atomic_png, new_figure

WIDTH = 9.0  # inches, as the 3-D figures


class PlanarSheets:
    def __init__(self):
        self.views = new_figure((WIDTH, 3.0))
        self.views_ax = self.views.add_subplot()
        pf.setup_picture(self.views_ax)
        self.spectrum = new_figure((WIDTH, 3.4))
        self.spectrum_ax = self.spectrum.add_subplot()
        self.spectrum.subplots_adjust(left=0.07, right=0.99, top=0.92, bottom=0.3)
        self.strategy = new_figure((WIDTH, 3.0))
        self.strategy_ax = self.strategy.add_subplot()

    def part_images(self, view: PartView, folder: Path) -> dict:
        """Write the planar part's PNGs into ``folder``; returns {kind: file name}."""
        stem, out = view.row.stem, {}
        rows, _ = pf.pose_grid(len(pf.pose_edges(view)))
        h = 0.6 + 1.45 * rows
        self.views.set_size_inches(WIDTH, h)
        self.views_ax.set_position((0.01, 0.5 / h, 0.98, 1 - 0.8 / h))
        out["views"] = self._save(self.views, self.views_ax, lambda ax: pf.draw_resting_edges(ax, view),
                                  pf.resting_legend(), folder / f"{stem}_views.png", ncol=5)
        out["spectrum"] = self._save(self.spectrum, self.spectrum_ax, lambda ax: pf.draw_signed_spectrum(ax, view),
                                     pf.spectrum_legend(len(view.steps)), folder / f"{stem}_spectrum.png", ncol=3)
        n = int(view.stable.sum())
        h = min(7.0, max(2.6, 1.5 + 0.18 * n))
        self.strategy.set_size_inches(WIDTH, h)
        self.strategy_ax.set_position((0.1, 0.95 / h, 0.86, 1 - 1.3 / h))
        out["classes"] = self._save(self.strategy, self.strategy_ax, lambda ax: pf.draw_strategy(ax, view),
                                    pf.strategy_legend(), folder / f"{stem}_classes.png", ncol=3)
        return out

    @staticmethod
    def _save(fig, ax, draw, handles, path: Path, ncol: int) -> str:
        pf.wipe(ax)
        draw(ax)
        legend = fig.legend(handles=handles, loc="lower center", ncol=ncol, **LEGEND)
        try:
            atomic_png(fig, path)
        finally:
            legend.remove()
        return path.name
