"""The angle spectrum of a part on a ``Canvas``: where the transition angles lie on the
0-90° tilt axis, the windows of the recommended strategy's steps, the tilts to set, the
feeder's limits, and an inset zooming on each chosen tilt.

* Up to ``SPARSE`` distinct angles: a stem per angle theta_k, as high as the transitions
  it opens, labelled with its angle where the label has room.  Beyond: a density strip
  (bars of the number of angles per degree), since 300 stems are a barcode.
* A step's window is hatched, drawn at least ``MIN_WINDOW_PT`` wide; one drawn wider than
  it is has its true width written beside it.  The feeder's maximum tilt is a dashed line
  with the tilts beyond it shaded; its tilt accuracy a bar around each tilt to set, as wide
  as the accuracy (the tilt error is half of it either way, as in margins.py).
* Below the axis, one inset per step (at most ``MAX_INSETS``) at a scale where the window,
  the tilt and the accuracy bar are all visible, with the window's bounds written.
* Where the document has COM margins (margins.py), each step's robust window (the tilts
  that work for every centre of mass within the COM tolerance) is a thick bar at the foot
  of its window and of its inset, a cross at the tilt where no tilt does.
* The dynamic model's plan shows its own actions: a stem where its one-wobble graph
  changes (as high as the transitions that appear there), and in the insets its hazards
  (tilts inside a window where the graph changes without changing the action's effect).

No text is drawn over another (canvas.text_if_free); degrees throughout.
"""
from __future__ import annotations

import math

import numpy as np

from .canvas import Canvas
from .draw import TICK_SIZE, WIDTH, legend, line_swatch, swatch, title, x_axis
from .model import PartView
from .numbers import deg

SPARSE = 40
MIN_WINDOW_PT = 4.0
MAX_INSETS = 4
X0, X1 = 46.0, WIDTH - 12.0
PLOT_TOP, PLOT_H = 46.0, 104.0
INSET_TITLE, INSET_H = 184.0, 46.0
ROBUST_H = 3.5
HATCH_DIRECTIONS = (1, -1)


def feeder(view: PartView) -> dict:
    f = view.doc.get("feeder") or {}
    return {"max_tilt": float(f.get("max_tilt_deg", 90.0)), "accuracy": float(f.get("tilt_accuracy_deg", 0.0))}


def spectrum_figure(view: PartView) -> Canvas:
    insets = list(view.steps[:MAX_INSETS])
    c = Canvas(WIDTH, 400)  # trimmed to the legend's bottom at the end
    angles = np.array([lv.angle for lv in view.levels], dtype=float)
    counts = np.array([len(lv.opened) for lv in view.levels], dtype=float)
    crowded = len(angles) > SPARSE
    if view.dynamic:
        what = (f"the dynamic model's {len(angles)} action boundaries" + (": density per degree" if crowded else
                " (stem height: one-wobble transitions that appear there)"))
    else:
        what = (f"{len(angles)} distinct transition angles: density of angles per degree" if crowded
                else f"{len(angles)} distinct transition angles (stem height: transitions each opens)")
    title(c, WIDTH / 2, 3, WIDTH - 20, f"Angle spectrum: {what}; the strategy's windows and tilts")
    fd = feeder(view)
    sx = (X1 - X0) / 90.0
    px = lambda a: X0 + a * sx  # noqa: E731
    bottom = PLOT_TOP + PLOT_H
    # The tilts the feeder cannot reach.
    if fd["max_tilt"] < 90:
        c.rect(px(fd["max_tilt"]), PLOT_TOP, X1 - px(fd["max_tilt"]), PLOT_H, fill=0.9)
        c.line([(px(fd["max_tilt"]), PLOT_TOP - 4), (px(fd["max_tilt"]), bottom)], 0.0, 0.9, dash=(3, 2))
    # Stems or density.
    if crowded:
        bins = np.bincount(np.clip(angles.astype(int), 0, 89), minlength=90)
        top = max(1, int(bins.max()))
        h = PLOT_H - 14
        c.rects([(px(b) + 0.4, bottom - h * n / top, sx - 0.8, h * n / top) for b, n in enumerate(bins) if n],
                fill=0.5)
        ylabel, yticks, yscale = "angles per degree", _ticks(top), h / top
    else:
        top = max(1.0, float(counts.max()) if len(counts) else 1.0)
        h = PLOT_H - 30
        yscale = h / top
        c.segments([[(px(a), bottom), (px(a), bottom - n * yscale)] for a, n in zip(angles, counts)], 0.0, 0.9)
        for a, n in zip(angles, counts):
            c.circle(px(a), bottom - n * yscale, 1.6, fill=0.0)
        ylabel, yticks = "transitions " + ("added" if view.dynamic else "opened"), _ticks(int(top))
    # The steps' windows, at least MIN_WINDOW_PT wide, their true widths written when widened.
    for i, st in enumerate(view.steps):
        x0, x1 = _widened(px(st.lo), px(st.hi))
        c.rect(x0, PLOT_TOP, x1 - x0, PLOT_H, fill=1.0 if crowded else None, stroke=0.3, lw=0.6)
        c.hatch(x0, PLOT_TOP, x1 - x0, PLOT_H, spacing=2.5, grey=0.35, lw=0.5,
                direction=HATCH_DIRECTIONS[i % 2])
    for st in view.steps:  # over the hatching: the tilts that survive the COM tolerance
        _robust(c, st, px, bottom - ROBUST_H - 1.5)
    # The frame and axes.
    c.rect(X0, PLOT_TOP, X1 - X0, PLOT_H, stroke=0.0, lw=0.6)
    x_axis(c, X0, X1, bottom, 0.0, 90.0, range(0, 91, 10), size=TICK_SIZE)
    c.text((X0 + X1) / 2, bottom + 14, "table tilt (degrees)", 8.0, "middle", "top", role="axis")
    marks = []
    for t in yticks:
        y = bottom - t * yscale
        marks.append([(X0 - 3, y), (X0, y)])
        c.text_if_free(X0 - 4, y, str(t), TICK_SIZE, "end", "middle", role="tick")
    c.segments(marks, 0.0, 0.6)
    c.text(12, PLOT_TOP + PLOT_H / 2, ylabel, 7.0, "middle", "middle", rotate=90, role="axis")
    # Labels, most important first: the tilts to set, the feeder's limit, window widths, stems.
    for i, st in enumerate(view.steps):
        x = px(st.tilt)
        c.polygon([(x - 4, PLOT_TOP - 9), (x + 4, PLOT_TOP - 9), (x, PLOT_TOP - 1)], fill=1.0, stroke=0.0, lw=0.9)
        acc = fd["accuracy"]
        if acc > 0:
            y = PLOT_TOP + 6
            a0, a1 = px(max(0.0, st.tilt - acc / 2)), px(min(90.0, st.tilt + acc / 2))
            c.segments([[(a0, y), (a1, y)], [(a0, y - 3), (a0, y + 3)], [(a1, y - 3), (a1, y + 3)]], 0.0, 1.1)
        text = f"{st.number}: {deg(st.tilt)}°"
        for dy in (-12, -22, -32):
            for anchor in ("middle", "start", "end"):
                if c.text_if_free(x, PLOT_TOP + dy, text, 7.5, anchor, "bottom", bold=True, role="tilt"):
                    break
            else:
                continue
            break
    if fd["max_tilt"] < 90:
        c.text_if_free(px(fd["max_tilt"]) + 3, PLOT_TOP + 3, f"max tilt {deg(fd['max_tilt'])}°", 6.5, "start", "top",
                       role="feeder") or c.text_if_free(px(fd["max_tilt"]) - 3, bottom - 3,
                                                        f"max tilt {deg(fd['max_tilt'])}°", 6.5, "end", "bottom",
                                                        role="feeder")
    for st in view.steps:
        if px(st.hi) - px(st.lo) < MIN_WINDOW_PT:
            text = f"{deg(st.hi - st.lo)}° wide"
            for anchor, dx in (("start", MIN_WINDOW_PT), ("end", -MIN_WINDOW_PT)):
                if c.text_if_free(px((st.lo + st.hi) / 2) + dx, PLOT_TOP + 16, text, 6.5, anchor, "middle",
                                  role="width"):
                    break
    if not crowded:
        bounds = {st.action for st in view.steps} | {st.action + 1 for st in view.steps}
        order = sorted(range(len(angles)), key=lambda i: (view.levels[i].action not in bounds, -counts[i], i))
        for i in order:
            y = bottom - counts[i] * yscale - 3
            c.text_if_free(px(angles[i]), y, f"{deg(angles[i])}°", 6.0, "start", "middle", rotate=90, role="stem")
    low = bottom + 30
    if insets:
        w = (X1 - X0 - 12 * (len(insets) - 1)) / len(insets)
        heads = [_inset_title(c, view, st, X0 + i * (w + 12), w) for i, st in enumerate(insets)]
        top = max(heads) + 9  # room for the tilt's marker
        for i, st in enumerate(insets):
            _inset(c, view, st, (X0 + i * (w + 12), top, w, INSET_H), fd, HATCH_DIRECTIONS[i % 2])
        low = top + INSET_H + 16
    items = [(line_swatch(0.0, 0.9, marker="circle"), "transition angles per degree" if crowded else
              "action boundary" if view.dynamic else "transition angle"),
             (line_swatch(0.0, 0.9, marker="down"), "n: tilt to set for step n"),
             (swatch(1.0, 0.3, hatch=True), "window of a step (tilts that work)"),
             (line_swatch(0.0, 1.1), "the feeder's tilt accuracy (its width)"),
             (line_swatch(0.0, 0.9, dash=(3, 2)), "feeder's maximum tilt")]
    if any(st.has_robust for st in view.steps):
        tol = (view.doc.get("com_tolerance") or {}).get("setting", "")
        items.append((swatch(0.0, None), f"tilts that work for any centre of mass within {tol}"))
    if any(_hazards(view, st) for st in insets):
        items.append((line_swatch(0.0, 0.7, dash=(1, 1.5)), "hazard: the one-wobble graph changes there"))
    c.height = 4 + legend(c, low, items, x0=40)
    return c


def _widened(x0: float, x1: float) -> tuple:
    """A window's drawn extent: at least MIN_WINDOW_PT wide, about its middle."""
    if x1 - x0 < MIN_WINDOW_PT:
        mid = (x0 + x1) / 2
        return mid - MIN_WINDOW_PT / 2, mid + MIN_WINDOW_PT / 2
    return x0, x1


def _robust(c: Canvas, st, px, y: float) -> None:
    """Step ``st``'s robust window as a black bar at height ``y`` (a cross at its tilt when
    no tilt works for every centre of mass within the tolerance; nothing without margins)."""
    if not st.has_robust:
        return
    if st.robust is None:
        x = px(st.tilt)
        c.segments([[(x - 3, y - 2), (x + 3, y + ROBUST_H + 2)], [(x - 3, y + ROBUST_H + 2), (x + 3, y - 2)]],
                   0.0, 1.2)
        return
    x0, x1 = _widened(px(st.robust[0]), px(st.robust[1]))
    c.rect(x0, y, max(x1 - x0, 1.0), ROBUST_H, fill=0.0)


def _hazards(view: PartView, st) -> list:
    """The dynamic model's hazards inside step ``st``'s window (degrees, distinct)."""
    if st.action == 0 or not view.dynamic:
        return []
    return sorted(set(view.levels[st.action - 1].hazards))


def _ticks(top: int) -> list:
    step = max(1, math.ceil(top / 4))
    return list(range(0, top + 1, step))


def _inset_title(c: Canvas, view: PartView, st, x: float, w: float) -> float:
    """The inset's title (the tilt, the window and, with margins, the robust window) from
    INSET_TITLE down, wrapped to ``w``; returns the y below it."""
    head = f"step {st.number}: set {deg(st.tilt)}°, window {deg(st.lo)}-{deg(st.hi)}° ({deg(st.hi - st.lo)}° wide)"
    if st.has_robust:
        tol = (view.doc.get("com_tolerance") or {}).get("setting", "")
        head += (f"; for any COM within {tol}: " + ("no tilt works" if st.robust is None else
                                                     f"{deg(st.robust[0])}-{deg(st.robust[1])}°"))
    return title(c, x + w / 2, INSET_TITLE, w, head, size=7.0, bold=False, role="inset")


def _inset(c: Canvas, view: PartView, st, box: tuple, fd: dict, direction: int) -> None:
    """Step ``st`` at a scale where its window, its tilt and the accuracy bar all show."""
    x, y, w, h = box
    acc = fd["accuracy"]
    half = max(abs(st.tilt - st.lo), abs(st.hi - st.tilt), 0.6 * acc, 0.01) * 1.3
    lo, hi = max(0.0, st.tilt - half), min(90.0, st.tilt + half)
    if hi - lo < 1e-9:
        return
    s = w / (hi - lo)
    px = lambda a: x + (min(max(a, lo), hi) - lo) * s  # noqa: E731
    if fd["max_tilt"] < hi:
        c.rect(px(fd["max_tilt"]), y, x + w - px(fd["max_tilt"]), h, fill=0.9)
        c.line([(px(fd["max_tilt"]), y), (px(fd["max_tilt"]), y + h)], 0.0, 0.9, dash=(3, 2))
    c.rect(px(st.lo), y, px(st.hi) - px(st.lo), h, stroke=0.3, lw=0.6)
    c.hatch(px(st.lo), y, px(st.hi) - px(st.lo), h, spacing=2.5, grey=0.35, direction=direction)
    near = [lv.angle for lv in view.levels if lo <= lv.angle <= hi]
    c.segments([[(px(a), y), (px(a), y + h)] for a in near], 0.0, 0.7)
    c.segments([[(px(a), y), (px(a), y + h)] for a in _hazards(view, st) if lo <= a <= hi], 0.0, 0.7, dash=(1, 1.5))
    _robust(c, st, px, y + h - ROBUST_H - 2)
    tx = px(st.tilt)
    c.polygon([(tx - 3.5, y - 7), (tx + 3.5, y - 7), (tx, y)], fill=1.0, stroke=0.0, lw=0.8)
    if acc > 0:
        a0, a1 = px(st.tilt - acc / 2), px(st.tilt + acc / 2)
        yy = y + h / 2
        c.segments([[(a0, yy), (a1, yy)], [(a0, yy - 3), (a0, yy + 3)], [(a1, yy - 3), (a1, yy + 3)]], 0.0, 1.1)
    c.rect(x, y, w, h, stroke=0.0, lw=0.6)
    marks = [[(px(v), y + h), (px(v), y + h + 3)] for v in (st.lo, st.hi) if lo <= v <= hi]
    c.segments(marks, 0.0, 0.6)
    for v, anchor in ((st.lo, "end"), (st.hi, "start")):
        if lo <= v <= hi:
            c.text_if_free(px(v), y + h + 4, f"{deg(v)}°", TICK_SIZE - 0.5, "middle", "top", role="tick") or \
                c.text_if_free(px(v), y + h + 4, f"{deg(v)}°", TICK_SIZE - 0.5, anchor, "top", role="tick")
