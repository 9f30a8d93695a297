"""What the part figures share on a ``Canvas``: grey levels, titles that are never cut,
legends, axes with ticks.  Points, y downwards (canvas.py)."""
from __future__ import annotations

from .canvas import Canvas, text_box
from .pdf import text_width

#: Grey levels (0 black, 1 white): the same meaning in every figure and legend.
FINAL, RESTING, UNSTABLE = 0.18, 0.66, 0.97
CLASS_GREYS = (0.32, 0.55)
TRANSIENT = 0.93
#: Figure width (points): 9 inches, the page column and the booklet's figure width.
WIDTH = 648.0
TITLE_SIZE, LABEL_SIZE, TICK_SIZE, LEGEND_SIZE = 9.0, 7.0, 7.0, 7.0


#: Characters the documents' sentences use that the PDF standard fonts lack (cp1252).
PLAIN = {"→": "->", "←": "<-", "≥": ">=", "≤": "<=", "θ": "theta ", "≈": "~", "−": "-", "∞": "infinity"}


def plain(text: str) -> str:
    """``text`` with the characters of PLAIN spelt in cp1252 (a canvas's and a PDF page's
    text; other characters degrade as ``pdf.pdf_string`` says)."""
    for a, b in PLAIN.items():
        text = text.replace(a, b)
    return text


def wrap(text: str, size: float, width: float, bold: bool = False) -> list:
    """``text`` broken at spaces into lines no wider than ``width`` points (a word longer
    than the width gets a line of its own; it is never cut)."""
    font = "Helvetica-Bold" if bold else "Helvetica"
    lines, line = [], ""
    for word in text.split(" "):
        trial = f"{line} {word}" if line else word
        if line and text_width(trial, font, size) > width:
            lines.append(line)
            line = word
        else:
            line = trial
    return lines + [line]


def title(c: Canvas, x: float, y: float, width: float, text: str, size: float = TITLE_SIZE,
          anchor: str = "middle", bold: bool = True, role: str = "title") -> float:
    """A title whose top is at ``y``, centred on ``x`` (or starting at it), wrapped to
    ``width`` at a size shrunk to 80% first if that keeps it on one line; returns the y
    below it.  A title is never cut: what does not fit goes to the next line."""
    font = "Helvetica-Bold" if bold else "Helvetica"
    if text_width(text, font, size) > width and text_width(text, font, 0.8 * size) <= width:
        size = 0.8 * size
    for line in wrap(text, size, width, bold):
        c.text(x, y, line, size, anchor=anchor, va="top", bold=bold, role=role)
        y += 1.2 * size
    return y


def legend(c: Canvas, y: float, items: list, x0: float = 8.0, width: float | None = None) -> float:
    """Legend entries in rows from ``y`` (top): each (draw(c, x, y_mid), label) with a
    14-point swatch drawn by ``draw``; returns the y below the legend."""
    width = width or c.width - 2 * x0
    x, row_h = x0, 1.6 * LEGEND_SIZE
    mid = y + row_h / 2
    for draw, label in items:
        w = 18 + text_width(label, "Helvetica", LEGEND_SIZE) + 14
        if x > x0 and x + w > x0 + width:
            x, mid = x0, mid + row_h
        draw(c, x, mid)
        c.text(x + 18, mid, label, LEGEND_SIZE, va="middle", role="legend")
        x += w
    return mid + row_h / 2


def swatch(fill: float | None, stroke: float | None = 0.1, lw: float = 0.5, hatch: bool = False):
    """A legend swatch: a small box of ``fill``, outlined, hatched if asked."""
    def draw(c: Canvas, x: float, y: float) -> None:
        c.rect(x, y - 4, 14, 8, fill=fill, stroke=stroke, lw=lw)
        if hatch:
            c.hatch(x, y - 4, 14, 8, spacing=3.0, grey=0.35)
    return draw


def line_swatch(grey: float = 0.0, lw: float = 1.0, dash=None, marker: str | None = None):
    def draw(c: Canvas, x: float, y: float) -> None:
        c.line([(x, y), (x + 14, y)], grey, lw, dash)
        if marker == "circle":
            c.circle(x + 7, y, 2.5, fill=1.0, stroke=0.0, lw=0.8)
        elif marker == "down":
            c.polygon([(x + 3, y - 4), (x + 11, y - 4), (x + 7, y + 3)], fill=1.0, stroke=0.0, lw=0.8)
    return draw


def x_axis(c: Canvas, x0: float, x1: float, y: float, lo: float, hi: float, ticks, fmt=str,
           size: float = TICK_SIZE) -> None:
    """A horizontal axis at ``y`` from x0 to x1 for values lo..hi, tick marks and labels
    below (a label that would touch another is left out)."""
    c.line([(x0, y), (x1, y)], 0.0, 0.6)
    scale = (x1 - x0) / (hi - lo)
    marks = []
    for t in ticks:
        x = x0 + (t - lo) * scale
        marks.append([(x, y), (x, y + 3)])
        c.text_if_free(x, y + 4, fmt(t), size, anchor="middle", va="top", role="tick")
    c.segments(marks, 0.0, 0.6)


def fits(text: str, size: float, width: float, bold: bool = False) -> bool:
    return text_box(0, 0, text, size, bold=bold)[1].x1 <= width
