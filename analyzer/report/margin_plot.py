"""How far the centre of mass may be off before the recommended strategy stops working
(margins.py), on a ``Canvas``: the part seen from above (views.py) with its centre of mass,
and beside it that neighbourhood magnified, where the margin ball, the COM tolerance ball,
the worst direction and the advised centre-of-mass shift (advice.py) are big enough to see.

An orthographic view maps a ball of radius r to a disc of radius r (times the view's
scale), so the discs are the balls; a direction is drawn as its part in the screen plane
(shorter when it points at the eye).  The margin on the feeder (with its tilt error, the one
``fragile_com`` compares with the tolerance) is the grey disc and the arrow; the margin
with exact tilts a thin circle.  Lengths in the document's mesh units, relative figures
of the part's size (its diameter).
"""
from __future__ import annotations

import math

import numpy as np

from ..margins import percent
from .canvas import Canvas
from .draw import WIDTH, legend, line_swatch, plain, swatch, title, wrap
from .model import PartView
from .views import VIEWS, camera, draw_view

PANEL = 208.0  # the render's and the zoom's size (points)
ZOOM_X = PANEL + 34.0
TEXT_X = ZOOM_X + PANEL + 16.0
TOP = 4.0


def margin_marks(view: PartView) -> dict | None:
    """What the figure marks, in mesh coordinates: {"com", "feeder" (radius, direction),
    "exact" (radius, direction), "tolerance", "shift" (vector or None)}; None without a
    recommended strategy with a COM margin (a planar part's is drawn by its own figures)."""
    m, tol = view.margin, view.doc.get("com_tolerance")
    if m is None or tol is None or view.doc.get("planar"):
        return None
    shift = next((a["shift"] for a in view.doc.get("advice") or [] if a.get("kind") == "com_shift"), None)
    return {"com": np.asarray(view.doc["com"], dtype=float),
            "feeder": (float(m["radius_with_tilt_error"]), np.asarray(m["limit_with_tilt_error"]["direction"], float)),
            "exact": (float(m["radius"]), np.asarray(m["direction"], dtype=float)),
            "tolerance": float(tol["radius"]), "shift": None if shift is None else np.asarray(shift, dtype=float)}


def margin_figure(view: PartView) -> Canvas | None:
    """The figure (module docstring), or None where ``margin_marks`` is None."""
    marks = margin_marks(view)
    if marks is None:
        return None
    c = Canvas(WIDTH, 400)
    name, elev, azim = VIEWS[0]
    to_page, scale = draw_view(c, view, (4, TOP, PANEL, PANEL + 14), elev, azim,
                               heading=f"the centre of mass in the part ({name})", edges=len(view.faces) <= 400)
    _, right, up = camera(elev, azim)
    screen = np.stack([right, up])  # mesh directions -> screen (x right, y up)
    com = np.asarray(to_page(marks["com"] @ screen.T), dtype=float)
    radii = [marks["feeder"][0], marks["exact"][0], marks["tolerance"]]
    half = 1.25 * max(max(radii), 1e-12 * max(view.doc["com_tolerance"]["part_size"], 1.0))
    zoom = (PANEL / 2) / half  # points per mesh unit in the zoom
    # Where the zoom looks, on the render (at least a few points wide to be seen).
    box = max(half * scale, 3.0)
    c.rect(com[0] - box, com[1] - box, 2 * box, 2 * box, stroke=0.0, lw=0.7)
    c.line([(com[0] - 2.5, com[1]), (com[0] + 2.5, com[1])], 0.0, 0.9)
    c.line([(com[0], com[1] - 2.5), (com[0], com[1] + 2.5)], 0.0, 0.9)
    zx, zy = ZOOM_X, TOP + 14
    c.segments([[(com[0] + box, com[1] - box), (zx, zy)], [(com[0] + box, com[1] + box), (zx, zy + PANEL)]], 0.55,
               0.5, dash=(2, 2))
    title(c, zx + PANEL / 2, TOP, PANEL, f"magnified {_times(zoom / scale)}", size=8.0)
    c.rect(zx, zy, PANEL, PANEL, fill=1.0, stroke=0.0, lw=0.7)
    cx, cy = zx + PANEL / 2, zy + PANEL / 2

    def at(v) -> tuple:  # a mesh displacement from the centre of mass -> zoom point
        s = screen @ v
        return cx + s[0] * zoom, cy - s[1] * zoom
    (rf, df), (re, _) = marks["feeder"], marks["exact"]
    c.circle(cx, cy, rf * zoom, fill=0.82, stroke=0.0, lw=1.0)
    c.circle(cx, cy, re * zoom, stroke=0.0, lw=0.5)
    c.paths([_ring(cx, cy, marks["tolerance"] * zoom)], stroke=0.0, lw=1.0, dash=(3, 2), closed=True)
    tip = at(df * rf)
    c.arrow(cx, cy, *tip, 0.0, 1.1, head=5.0)
    c.circle(*tip, 1.6, fill=0.0)
    if marks["shift"] is not None:
        end = _clip((cx, cy), at(marks["shift"]), (zx + 3, zy + 3, zx + PANEL - 3, zy + PANEL - 3))
        c.arrow(cx, cy, *end, 0.35, 0.9, head=4.5, dash=(3, 1.5))
    c.line([(cx - 4, cy), (cx + 4, cy)], 0.0, 1.2)
    c.line([(cx, cy - 4), (cx, cy + 4)], 0.0, 1.2)
    _axes(c, screen, (zx + 18, zy + PANEL - 18))
    low = _text(c, view, marks)
    items = [(_plus, "centre of mass"),
             (swatch(0.82, 0.0), "COM margin with the feeder's tilt error"),
             (line_swatch(0.0, 0.5), "COM margin with exact tilts (circle)"),
             (line_swatch(0.0, 1.0, dash=(3, 2)), "COM tolerance of the catalog"),
             (_arrow, "worst direction, to the limiting event")]
    if marks["shift"] is not None:
        items.append((line_swatch(0.35, 0.9, dash=(3, 1.5)), "the advised centre-of-mass shift"))
    c.height = legend(c, max(low, zy + PANEL) + 8, items, x0=8) + 4
    return c


def _plus(c: Canvas, x: float, y: float) -> None:
    c.line([(x + 3, y), (x + 11, y)], 0.0, 1.2)
    c.line([(x + 7, y - 4), (x + 7, y + 4)], 0.0, 1.2)


def _arrow(c: Canvas, x: float, y: float) -> None:
    c.arrow(x, y, x + 14, y, 0.0, 1.1, head=4.0)


def _times(x: float) -> str:
    return f"{x:.3g} times" if x < 1000 else f"{x:,.0f} times"


def _ring(x: float, y: float, r: float, n: int = 72) -> list:
    """A circle as a polygon (dashed strokes are drawn on paths)."""
    return [(x + r * math.cos(2 * math.pi * k / n), y + r * math.sin(2 * math.pi * k / n)) for k in range(n)]


def _clip(a: tuple, b: tuple, box: tuple) -> tuple:
    """The point of segment a-b where it leaves ``box`` (x0, y0, x1, y1), or b inside it."""
    t = 1.0
    for i, (lo, hi) in enumerate(((box[0], box[2]), (box[1], box[3]))):
        d = b[i] - a[i]
        if d > 1e-12:
            t = min(t, (hi - a[i]) / d)
        elif d < -1e-12:
            t = min(t, (lo - a[i]) / d)
    return a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])


def _axes(c: Canvas, screen: np.ndarray, at: tuple) -> None:
    """The mesh axes x, y, z as seen in the view, so that a direction can be read."""
    x, y = at
    for k, name in enumerate("xyz"):
        d = screen[:, k]
        if np.hypot(*d) < 0.15:
            c.circle(x, y, 1.2, fill=0.0)
            c.text(x + 3, y - 3, name, 6.5, role="axis")
            continue
        ex, ey = x + 13 * d[0], y - 13 * d[1]
        c.arrow(x, y, ex, ey, 0.4, 0.6, head=3.0)
        c.text(x + 17 * d[0], y - 17 * d[1], name, 6.5, "middle", "middle", role="axis")


def _text(c: Canvas, view: PartView, marks: dict) -> float:
    """The margins' numbers and what limits them, beside the zoom; returns the y below."""
    m, tol = view.margin, view.doc["com_tolerance"]
    error = view.doc["feeder"]["tilt_accuracy_deg"] / 2
    fragile = any(f["code"] == "fragile_com" for f in view.doc.get("flags", []))
    vec = "(" + ", ".join(f"{v:.3f}" for v in m["limit_with_tilt_error"]["direction"]) + ")"
    on_feeder = (f"{percent(m['relative_with_tilt_error'], 3)} of the part's size ({m['radius_with_tilt_error']:.4g})"
                 if m["radius_with_tilt_error"] > 0 else "none")
    lines = [(True, f"COM margin on this feeder: {on_feeder}, with its tilt error of ±{error:g}°"),
             (False, f"with exact tilts: {percent(m['relative'], 3)} ({m['radius']:.4g})"),
             (False, f"COM tolerance: {tol['setting']} ({tol['radius']:.3g}); the part's size {tol['part_size']:.4g}"
                     + ("; the margin is smaller: fragile_com" if fragile else "")),
             (False, "limited by: " + plain(m["limit_with_tilt_error"]["text"])),
             (False, f"worst direction (mesh axes): {vec}")]
    if marks["shift"] is not None:
        a = next(a for a in view.doc["advice"] if a.get("kind") == "com_shift")
        lines.append((False, f"advised shift: {a['value']:.3g} along "
                             + "(" + ", ".join(f"{v:.3f}" for v in a["direction"]) + f") ({percent(a['relative'])})"))
    y = TOP + 14
    width = WIDTH - TEXT_X - 6
    for bold, text in lines:
        for line in wrap(text, 7.0, width, bold):
            c.text(TEXT_X, y, line, 7.0, va="top", bold=bold, role="note")
            y += 8.6
        y += 3
    return y
