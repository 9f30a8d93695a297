"""The index's catalog charts, on ``Canvas``es (html.py writes them as SVG): each analysed part's narrowest window against its
steepest tilt (the recommended strategy's), with the feeder's limits, whose points link to
the part pages (degrees; a log scale for the windows, 0.001° to 90°); and the distribution
of the parts' cycle times (seconds per part, probability.py), with the feeder's limit on
the repetitions drawn."""
from __future__ import annotations

import math
from urllib.parse import quote

from .canvas import Canvas
from .draw import legend, title, x_axis
from .model import RunView
from .numbers import deg

W, H = 560.0, 300.0
X0, X1, Y0, Y1 = 52.0, W - 14.0, 34.0, H - 62.0
LO, HI = -3.0, math.log10(90.0)  # window axis, log10 degrees


def chart_points(run: RunView) -> list:
    """(part, page, max tilt, narrowest window, flagged) of the parts with a strategy of at
    least one wobble (a part needing none has no window to plot)."""
    out = []
    for r in run.rows:
        v = r.values
        if r.status == "ok" and v.get("shortest_len") and v.get("min_window_deg") is not None:
            out.append((r.part, r.page, float(v["max_tilt_deg"]), float(v["min_window_deg"]), bool(r.flags)))
    return out


def catalog_chart(run: RunView) -> Canvas | None:
    """The chart, or None when no part has a strategy to plot."""
    pts = chart_points(run)
    if not pts:
        return None
    feeder = run.run.get("feeder") or {}
    max_tilt, accuracy = feeder.get("max_tilt_deg"), feeder.get("tilt_accuracy_deg")
    c = Canvas(W, H)
    title(c, W / 2, 4, W - 20, f"{len(pts)} parts: narrowest tilt window against the steepest tilt of the "
          "recommended strategy")
    px = lambda t: X0 + (X1 - X0) * t / 90.0  # noqa: E731
    py = lambda w: Y1 - (Y1 - Y0) * (min(max(math.log10(max(w, 1e-9)), LO), HI) - LO) / (HI - LO)  # noqa: E731
    if max_tilt is not None and max_tilt < 90:
        c.rect(px(max_tilt), Y0, X1 - px(max_tilt), Y1 - Y0, fill=0.9)
    if accuracy:
        c.rect(X0, py(accuracy), X1 - X0, Y1 - py(accuracy), fill=0.9)
    c.rect(X0, Y0, X1 - X0, Y1 - Y0, stroke=0.0, lw=0.6)
    marks = []
    for t in range(0, 91, 10):
        marks.append([(px(t), Y1), (px(t), Y1 + 3)])
        c.text(px(t), Y1 + 4, str(t), 7.0, "middle", "top", role="tick")
    for e in range(-3, 2):
        marks.append([(X0 - 3, py(10.0 ** e)), (X0, py(10.0 ** e))])
        c.text(X0 - 4, py(10.0 ** e), f"{10.0 ** e:g}", 7.0, "end", "middle", role="tick")
    c.segments(marks, 0.0, 0.6)
    c.text((X0 + X1) / 2, Y1 + 16, "steepest tilt to set (degrees)", 8.0, "middle", "top", role="axis")
    c.text(10, (Y0 + Y1) / 2, "narrowest window (degrees, log)", 7.5, "middle", "middle", rotate=90, role="axis")
    if max_tilt is not None and max_tilt < 90:
        c.line([(px(max_tilt), Y0), (px(max_tilt), Y1)], 0.0, 0.9, dash=(3, 2))
        c.text_if_free(px(max_tilt) + 3, Y0 + 3, f"max tilt {deg(max_tilt)}°", 6.5, "start", "top", role="feeder")
    if accuracy:
        c.line([(X0, py(accuracy)), (X1, py(accuracy))], 0.0, 0.9, dash=(3, 2))
        c.text_if_free(X0 + 3, py(accuracy) + 2, f"tilt accuracy {deg(accuracy)}°", 6.5, "start", "top",
                       role="feeder")
    for part, page, tilt, window, flagged in sorted(pts, key=lambda p: (p[4], p[0])):
        c.dot(px(tilt), py(window), 3.0, 0.0 if flagged else 1.0, quote(page),
              f"{part}: window {deg(window)}°, tilt {deg(tilt)}°" + (" (flagged)" if flagged else ""))
    legend(c, H - 22, [(lambda cv, x, y: cv.circle(x + 7, y, 3, fill=1.0, stroke=0.0), "clean part"),
                       (lambda cv, x, y: cv.circle(x + 7, y, 3, fill=0.0, stroke=0.0), "flagged part"),
                       (lambda cv, x, y: cv.rect(x, y - 4, 14, 8, fill=0.9), "beyond the feeder's limits")], x0=40)
    return c


#: The cycle-time histogram's size and plot box (points).
CW, CH = W, H
CX0, CX1, CY0, CY1 = 46.0, CW - 14.0, 34.0, CH - 62.0


def cycle_bins(top: float) -> list:
    """Bin edges (seconds) from 0 past ``top``: at most 13 bins of a 1-2-5 width."""
    exp = 10 ** math.floor(math.log10(max(top, 1e-9) / 10))
    width = next(m * exp for m in (1, 2, 5, 10) if top / (m * exp) <= 12)
    n = math.floor(top / width) + 1  # the top itself falls inside the last bin
    return [k * width for k in range(n + 1)]


def cycle_chart(run: RunView) -> Canvas | None:
    """The histogram of the analysed parts' cycle times (seconds per part of the
    recommended strategy, ``cycle_s``), flagged parts dark at the foot of each bar, the
    feeder's ``max_repetitions`` times its ``wobble_s`` as a dashed line; None when no part
    has a cycle time."""
    parts = [(float(r.values["cycle_s"]), bool(r.flags)) for r in run.rows
             if r.status == "ok" and r.values.get("cycle_s") is not None]
    if not parts:
        return None
    feeder = run.run.get("feeder") or {}
    reps, wobble_s = feeder.get("max_repetitions"), feeder.get("wobble_s")
    limit = reps * wobble_s if reps is not None and wobble_s is not None else None
    top = max([t for t, _ in parts] + ([limit * 1.05] if limit else []) + [1.0])
    edges = cycle_bins(top)
    counts = [[0, 0] for _ in edges[:-1]]
    width = edges[1] - edges[0]
    for t, flagged in parts:
        counts[min(int(t // width), len(counts) - 1)][flagged] += 1
    c = Canvas(CW, CH)
    none = sum(r.status == "ok" and r.values.get("cycle_s") is None for r in run.rows)
    title(c, CW / 2, 4, CW - 20, f"{len(parts)} parts: seconds per part (cycle time of the recommended strategy)")
    hi = max(sum(k) for k in counts)
    px = lambda t: CX0 + (CX1 - CX0) * t / edges[-1]  # noqa: E731
    py = lambda n: CY1 - (CY1 - CY0) * n / hi  # noqa: E731
    if limit is not None and limit < edges[-1]:
        c.rect(px(limit), CY0, CX1 - px(limit), CY1 - CY0, fill=0.9)
    for (a, b), (clean, flagged) in zip(zip(edges, edges[1:]), counts):
        if flagged:
            c.rect(px(a) + 1, py(flagged), px(b) - px(a) - 2, CY1 - py(flagged), fill=0.0, stroke=0.0, lw=0.5)
        if clean:
            c.rect(px(a) + 1, py(flagged + clean), px(b) - px(a) - 2, py(flagged) - py(flagged + clean), fill=1.0,
                   stroke=0.0, lw=0.5)
    c.rect(CX0, CY0, CX1 - CX0, CY1 - CY0, stroke=0.0, lw=0.6)
    x_axis(c, CX0, CX1, CY1, 0.0, edges[-1], edges, fmt=lambda t: f"{t:g}")
    c.text((CX0 + CX1) / 2, CY1 + 16, "seconds per part", 8.0, "middle", "top", role="axis")
    step = max(1, math.ceil(hi / 5))
    marks = []
    for n in range(0, hi + 1, step):
        marks.append([(CX0 - 3, py(n)), (CX0, py(n))])
        c.text(CX0 - 4, py(n), str(n), 7.0, "end", "middle", role="tick")
    c.segments(marks, 0.0, 0.6)
    c.text(10, (CY0 + CY1) / 2, "parts", 7.5, "middle", "middle", rotate=90, role="axis")
    if limit is not None and limit <= edges[-1]:
        c.line([(px(limit), CY0), (px(limit), CY1)], 0.0, 0.9, dash=(3, 2))
        c.text_if_free(px(limit) - 3, CY0 + 3, f"{reps} repetitions: {limit:g} s", 6.5, "end", "top", role="feeder") \
            or c.text_if_free(px(limit) + 3, CY0 + 3, f"{reps} repetitions: {limit:g} s", 6.5, "start", "top",
                              role="feeder")
    items = [(lambda cv, x, y: cv.rect(x, y - 4, 14, 8, fill=1.0, stroke=0.0), "clean parts"),
             (lambda cv, x, y: cv.rect(x, y - 4, 14, 8, fill=0.0, stroke=0.0), "flagged parts"),
             (lambda cv, x, y: cv.rect(x, y - 4, 14, 8, fill=0.9), "beyond the feeder's repetitions")]
    low = legend(c, CH - 34, items, x0=20, width=CW - 30)
    if none:
        c.text(20, low + 2, f"{none} analysed part(s) without a cycle time (planar or dynamic-model plans)", 6.5,
               va="top", role="note")
    return c
