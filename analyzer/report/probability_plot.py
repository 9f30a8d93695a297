"""How often and how long, on a ``Canvas`` (probability.py's results in the part document):
where the arriving parts rest after a drop, and how the recommended strategy's steps move
them, side by side.

* Drop distribution: one row per pose when some pose has several faces (else per face),
  the most likely ``DROP_ROWS`` and the rest as one row; a dark bar is the exact
  quasi-static probability (``drop_probability``), a hatched bar beside it trimesh's
  solid-angle figure (``solid_angle_probability``), named as such.
* After each step: one stacked bar per stage (the arriving parts, then after each step,
  labelled with its repetitions and tilt), split over the faces the parts end on most
  (grey levels and hatching, the rest white), with the shares written where they fit.

Percent in the figure, probabilities in the document; face ids are the document's.
"""
from __future__ import annotations

from .canvas import Canvas
from .draw import WIDTH, legend, swatch, title, x_axis
from .model import PartView
from .numbers import NEVER, deg, share

DROP_ROWS = 8
#: Faces a step bar names, darkest first (fill, hatched); "other faces" are white.
SEGMENTS = ((0.18, False), (0.55, False), (0.85, True), (0.97, True))
MAX_STAGES = 7
ROW_H, BAR_H = 15.0, 10.0
HALF = WIDTH / 2
TOP = 28.0


def by_pose(view: PartView) -> bool:
    """Are the charts in poses (some pose has several faces) rather than faces?"""
    return any(len(p["faces"]) > 1 for p in view.doc.get("poses") or [])


def drop_rows(view: PartView, limit: int = DROP_ROWS) -> list:
    """[(label, exact, solid angle)] of the drop chart, most likely first (probabilities)."""
    faces = {f["id"]: f for f in view.faces}
    if by_pose(view):
        rows = [(f"pose {p['id']}: " + _faces(p["faces"]), p.get("drop_probability") or 0.0,
                 sum(faces[f].get("solid_angle_probability") or 0.0 for f in p["faces"])) for p in view.doc["poses"]]
    else:
        rows = [(f"face {f['id']}", f.get("drop_probability") or 0.0, f.get("solid_angle_probability") or 0.0)
                for f in view.faces if f.get("drop_probability")]
    rows = sorted((r for r in rows if r[1] > 0), key=lambda r: -r[1])
    if len(rows) > limit:
        rest = rows[limit - 1:]
        rows = rows[:limit - 1] + [(f"{len(rest)} others", sum(r[1] for r in rest), sum(r[2] for r in rest))]
    return rows


def _faces(ids) -> str:
    ids = list(ids)
    return f"face {ids[0]}" if len(ids) == 1 else f"{len(ids)} faces" if len(ids) > 3 else \
        "faces " + ", ".join(map(str, ids))


def stages(view: PartView) -> list:
    """[(label, {unit: p})] of the step chart: the arriving parts, then after each step;
    units are poses ("pose 2") or faces ("face 3"), as ``by_pose`` says."""
    unit = {}
    if by_pose(view):
        unit = {f: f"pose {p['id']}" for p in view.doc["poses"] for f in p["faces"]}

    def group(dist) -> dict:
        out: dict = {}
        for f, p in dist:
            key = unit.get(f, f"face {f}")
            out[key] = out.get(key, 0.0) + p
        return out
    out = [("arriving", group(view.doc.get("start_distribution") or []))]
    for st in view.steps[:MAX_STAGES - 1]:
        times = NEVER if st.repetitions is None else str(st.repetitions)
        out.append((f"step {st.number}: {times} × {deg(st.tilt)}°", group(st.distribution or ())))
    return out


def named(view: PartView) -> list:
    """The units the step chart names (at most SEGMENTS): those of the final stage, most
    likely first, then those an earlier step leaves many parts on (0.1 % at least)."""
    st = stages(view)
    final = st[-1][1]
    most = {}
    for _, dist in st[1:] or st:
        for u, p in dist.items():
            most[u] = max(most.get(u, 0.0), p)
    units = [u for u in most if most[u] >= 0.001]
    rank = lambda u: (-final.get(u, 0.0) if final.get(u, 0.0) >= 0.001 else 1.0, -most[u], u)  # noqa: E731
    return sorted(units, key=rank)[:len(SEGMENTS)]


def probability_figure(view: PartView) -> Canvas | None:
    """The two charts (module docstring); None without probabilities."""
    if not view.odds or not view.doc.get("start_distribution"):
        return None
    rows, st = drop_rows(view), stages(view)
    height = TOP + max(len(rows), len(st) + 2) * ROW_H + 60
    c = Canvas(WIDTH, height)
    low = max(_drop(c, rows), _steps(c, view, st))
    c.height = low + 4
    return c


def _bars_axis(c: Canvas, x0: float, x1: float, y: float, top: float) -> None:
    ticks = [t for t in (0, 20, 40, 60, 80, 100) if t <= top + 1e-9]
    x_axis(c, x0, x1, y, 0.0, top, ticks, fmt=lambda t: f"{t:g}")
    c.text((x0 + x1) / 2, y + 14, "share of the parts (%)", 7.0, "middle", "top", role="axis")


def _drop(c: Canvas, rows: list) -> float:
    title(c, HALF / 2, 3, HALF - 16, "Where a dropped part rests (quasi-static, exact)", size=8.0)
    x0, x1 = 112.0, HALF - 30
    # Room right of the longest bar for its label.
    top = min(100.0, max(20.0, 20 * -(-max(max(r[1], r[2]) for r in rows) * 115 // 20)))
    s = (x1 - x0) / top
    y = TOP
    for label, exact, solid in rows:
        c.text(x0 - 4, y + BAR_H / 2, label, 6.5, "end", "middle", role="row")
        c.rect(x0, y, 100 * exact * s, BAR_H / 2, fill=0.25, stroke=0.0, lw=0.4)
        c.rect(x0, y + BAR_H / 2, 100 * solid * s, BAR_H / 2, fill=1.0, stroke=0.0, lw=0.4)
        c.hatch(x0, y + BAR_H / 2, 100 * solid * s, BAR_H / 2, spacing=2.5, grey=0.35, lw=0.4)
        c.text_if_free(x0 + 100 * exact * s + 3, y + BAR_H / 4, share(exact), 6.0, "start", "middle", role="value")
        y += ROW_H
    c.rect(x0, TOP - 3, x1 - x0, y - TOP + 3, stroke=0.0, lw=0.6)
    _bars_axis(c, x0, x1, y, top)
    return legend(c, y + 30, [(swatch(0.25), "quasi-static drop (exact)"),
                              (swatch(1.0, hatch=True), "solid angle (trimesh's rule)")], x0=20, width=HALF - 30)


def _steps(c: Canvas, view: PartView, st: list) -> float:
    title(c, HALF + HALF / 2, 3, HALF - 16, "Where the parts are after each step of the recommended strategy",
          size=8.0)
    x0, x1 = HALF + 112.0, WIDTH - 16
    s = (x1 - x0) / 100.0
    units = named(view)
    if not view.steps:
        return title(c, HALF + 20, TOP, HALF - 30, "No wobble: the part rests in the pose it should end in "
                     "however it lands (" + share(view.best.get("yield")) + " of the parts).", size=7.5,
                     anchor="start", bold=False, role="note")
    y = TOP
    for label, dist in st:
        c.text(x0 - 4, y + BAR_H / 2, label, 6.5, "end", "middle", role="row")
        left = x0
        for f, (grey, hatched) in zip(units, SEGMENTS):
            w = 100 * dist.get(f, 0.0) * s
            if w <= 0:
                continue
            c.rect(left, y, w, BAR_H, fill=grey, stroke=0.0, lw=0.4)
            if hatched:
                c.hatch(left, y, w, BAR_H, spacing=2.5, grey=0.45, lw=0.4)
            text = share(dist[f])
            if w > 6.0 * 0.56 * len(text) + 4:
                c.text(left + w / 2, y + BAR_H / 2, text, 6.0, "middle", "middle", grey=1.0 if grey < 0.5 else 0.0,
                       role="value")
            left += w
        if x1 - left > 0.3:
            c.rect(left, y, x1 - left, BAR_H, fill=1.0, stroke=0.0, lw=0.4)
        y += ROW_H
    _bars_axis(c, x0, x1, y, 100.0)
    items = [(swatch(g, hatch=h), u) for u, (g, h) in zip(units, SEGMENTS)]
    items.append((swatch(1.0), "other poses" if by_pose(view) else "other faces"))
    low = legend(c, y + 30, items, x0=HALF + 20, width=HALF - 30)
    best = view.best or {}
    if best.get("cycle_s") is not None:
        n = best["repetitions"]
        text = (f"{n} wobble{'' if n == 1 else 's'} in all ({best['expected_wobbles']:.3g} expected), "
                f"{best['cycle_s']:g} s per part at {view.doc['feeder'].get('wobble_s', 0):g} s a wobble")
        low = title(c, HALF + 20, low + 2, HALF - 30, text, size=7.0, anchor="start", bold=False, role="note")
    return low
