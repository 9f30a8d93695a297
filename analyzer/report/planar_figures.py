"""Figures of a planar part (paper, section 12), each drawn on a given matplotlib Axes
(no pyplot, no global state): the polygon resting on each edge, the signed angle
spectrum (left and right), and the strategy as the edges the part may rest on after
each tilt.

Black and white like every report figure (grey levels, hatching, markers); degrees,
signed: negative = a tilt to the left.  Edge ids are the document's.  (A 3-D part's
figures are vector drawings, canvas.py; these are the report's only matplotlib ones.)
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from matplotlib.collections import PathCollection
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrowPatch, Patch, PathPatch, Polygon, Rectangle
from matplotlib.path import Path
from matplotlib.textpath import TextPath
from matplotlib.transforms import Affine2D

from .model import PartView

#: Grey levels (0 black, 1 white) of the edges, as in the 3-D figures' legend (draw.py).
FINAL, RESTING, UNSTABLE = "0.15", "0.72", "1.0"
STEP_HATCHES = ("////", "\\\\\\\\", "xxxx", "....", "++++", "oo")
SMALL_FONT = 7

# -- matplotlib helpers: text as glyph outlines, axes reused from part to part ----------

def wipe(ax) -> None:
    """Remove what a drawer added, keeping the axes, its ticks and settings for reuse
    (much cheaper than ``ax.cla()`` or new axes)."""
    for group in (ax.collections, ax.patches, ax.lines, ax.texts, ax.images):
        for artist in list(group):
            artist.remove()


def title(ax, text: str, size: float = 8) -> None:
    """The axes title, as an outline (see ``draw_labels``) 4 points above the axes."""
    draw_labels(ax, [(0.5, 1.0)], [text], size, va="bottom", shift_pt=(0, 4), where=ax.transAxes)


def axis_labels(ax, xlabel: str, ylabel: str, below_pt: float, left_pt: float, size: float = 10) -> None:
    """Axis labels as outlines at fixed offsets (points) from the axes: matplotlib's own
    measure every tick label to place themselves, on every draw."""
    draw_labels(ax, [(0.5, 0.0)], [xlabel], size, va="top", shift_pt=(0, -below_pt), where=ax.transAxes)
    draw_labels(ax, [(0.0, 0.5)], [ylabel], size, ha="right", rotation=90, shift_pt=(-left_pt, 0), where=ax.transAxes)


def _label_path(text: str, size: float, bold: bool, ha: str, va: str, rotation: float = 0.0):
    """The outline of ``text`` in points, turned by ``rotation`` degrees, its box aligned
    on (0, 0) as ``ha`` (left|center|right) and ``va`` (top|center|bottom) say."""
    path = TextPath((0, 0), text, size=size, prop=FontProperties(weight="bold" if bold else "normal"))
    path = path.transformed(Affine2D().rotate_deg(rotation))
    (x0, y0), (x1, y1) = path.vertices.min(axis=0), path.vertices.max(axis=0)
    dx = {"left": -x0, "center": -(x0 + x1) / 2, "right": -x1}[ha]
    dy = {"top": -y1, "center": -(y0 + y1) / 2, "bottom": -y0}[va]
    return path.transformed(Affine2D().translate(dx, dy))


# Laying out glyphs costs about as much as drawing them; labels recur from part to part.
# Short ones (face ids, ticks) are many; long ones (axis labels, titles) few but big.
_short_label, _long_label = lru_cache(maxsize=4096)(_label_path), lru_cache(maxsize=64)(_label_path)


def _box(path, pad: float):
    """The rectangle around a path, ``pad`` points wider on every side."""
    (x0, y0), (x1, y1) = path.vertices.min(axis=0) - pad, path.vertices.max(axis=0) + pad
    return Path([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], closed=True)


def draw_labels(ax, xy, texts, size: float, colors="0", bold=None, ha: str = "center", va: str = "center",
                rotation: float = 0.0, shift_pt=(0.0, 0.0), where=None, background=None, zorder: float = 4) -> None:
    """Short labels (face ids, tick labels, angles) at the points ``xy`` (data
    coordinates, or those of the transform ``where``), shifted by ``shift_pt`` points,
    drawn as one collection of glyph outlines (on boxes of the grey ``background`` if
    given): a hundred labels cost one draw call instead of a hundred Text layouts, which
    were most of the figures' drawing time."""
    if not len(texts):
        return
    bold = bold or [False] * len(texts)
    paths = [(_short_label if len(t) <= 16 else _long_label)(t, size, b, ha, va, rotation)
             for t, b in zip(texts, bold)]
    common = dict(offsets=np.asarray(xy, dtype=float), offset_transform=where or ax.transData,
                  transform=Affine2D().translate(*shift_pt).scale(ax.figure.dpi / 72), clip_on=where is None)
    if background is not None:
        ax.add_collection(PathCollection([_box(p, 0.25 * size) for p in paths], facecolors=background, alpha=0.85,
                                         edgecolors="none", zorder=zorder - 0.01, **common))
    ax.add_collection(PathCollection(paths, facecolors=colors, edgecolors="none", zorder=zorder, **common))


def tick_labels(ax, axis: str, ticks, lines, size: float = 6) -> None:
    """Ticks at ``ticks`` with labels of one or more ``lines`` each, drawn by
    ``draw_labels`` (matplotlib's tick labels are a Text each, measured on every draw)."""
    ticks = list(ticks)
    if axis == "x":
        ax.set_xticks(ticks, [""] * len(ticks))
        for i, line in enumerate(zip(*lines)):
            draw_labels(ax, [(t, 0) for t in ticks], line, size, ha="center", va="top",
                        shift_pt=(0, -5 - 1.25 * size * i), where=ax.get_xaxis_transform())
    else:
        ax.set_yticks(ticks, [""] * len(ticks))
        draw_labels(ax, [(0, t) for t in ticks], [ln[0] for ln in lines], size, ha="right", va="center",
                    shift_pt=(-5, 0), where=ax.get_yaxis_transform())


def setup_picture(ax) -> None:
    """Axes for a render or a graph: equal scale, no axis (the pictures have no units)."""
    ax.set_aspect("equal")
    ax.set_axis_off()


# -- the figures --------------------------------------------------------------------------

#: At most this many edges get a small picture of the part resting on them.
MAX_POSES = 24


def outline(view: PartView) -> np.ndarray:
    """The hull's vertices in order (vertex i starts edge i)."""
    return np.array([f["vertices"][0] for f in view.faces], dtype=float)


def resting_on(vertices: np.ndarray, com, i: int) -> tuple[np.ndarray, np.ndarray]:
    """The polygon and its centre of mass turned to rest on edge i: the edge on y = 0
    from its left end at x = 0 to its right end, the part above it."""
    frame = _frame(vertices, i)
    return (vertices - vertices[i]) @ frame, (np.asarray(com, dtype=float) - vertices[i]) @ frame


def _frame(vertices: np.ndarray, i: int) -> np.ndarray:
    """The rotation (2 x 2, applied on the right) turning edge i onto the x axis."""
    a, b = vertices[i], vertices[(i + 1) % len(vertices)]
    u = (b - a) / np.linalg.norm(b - a)
    return np.vstack([u, [-u[1], u[0]]]).T


def _compound(rings, offset) -> Path:
    """One path of closed rings (boundary and holes, opposite orientations: nonzero rule)."""
    verts, codes = [], []
    for r in rings:
        r = np.asarray(r) + offset
        verts += r.tolist() + [r[0].tolist()]
        codes += [Path.MOVETO] + [Path.LINETO] * (len(r) - 1) + [Path.CLOSEPOLY]
    return Path(verts, codes)


def _angles(view: PartView) -> dict:
    return {(t["from"], t["direction"]): t["angle_deg"] for t in view.doc["transitions"]}


def pose_edges(view: PartView) -> list:
    """The edges drawn by ``draw_resting_edges``: all of them, resting ones first, when
    they fit; else the first MAX_POSES resting ones."""
    order = sorted(range(view.n), key=lambda i: (not view.stable[i], i))
    return order[:MAX_POSES] if view.n <= MAX_POSES else [i for i in order if view.stable[i]][:MAX_POSES]


def pose_grid(k: int) -> tuple[int, int]:
    """(rows, columns) of the small pictures."""
    cols = min(k, 6)
    return math.ceil(k / cols), cols


def draw_resting_edges(ax, view: PartView) -> None:
    """The part resting on each edge, on a hatched table line: the centre of mass (●),
    its gravity line, the two pivots and the angles that tip it left (◀) and right (▶)."""
    v, com = outline(view), view.doc["com"]
    edges = pose_edges(view)
    frames = [resting_on(v, com, i) for i in edges]
    width = max(float(np.ptp(p[:, 0])) for p, _ in frames)
    height = max(float(p[:, 1].max()) for p, _ in frames)
    cell_w, cell_h = 1.45 * width, 1.75 * height
    rows, cols = pose_grid(len(edges))
    angle = _angles(view)
    final = set(view.final)
    for k, (i, (poly, c)) in enumerate(zip(edges, frames)):
        r, q = divmod(k, cols)
        ox = q * cell_w - (poly[:, 0].min() + poly[:, 0].max()) / 2
        oy = -r * cell_h
        shade = FINAL if i in final else RESTING if view.stable[i] else UNSTABLE
        # The hull (what touches the table) outlined, the material filled inside it.
        ax.add_patch(Polygon(poly + [ox, oy], closed=True, facecolor="none", edgecolor="0.1", lw=0.8, zorder=2))
        rings = [(np.asarray(r, dtype=float) - v[i]) @ _frame(v, i) for r in view.doc.get("profile") or [v]]
        ax.add_patch(PathPatch(_compound(rings, (ox, oy)), facecolor=shade, edgecolor="0.3", lw=0.5, zorder=1.5))
        length = float(np.linalg.norm(v[(i + 1) % len(v)] - v[i]))
        lo, hi = min(0.0, poly[:, 0].min()) - 0.12 * width, max(length, poly[:, 0].max()) + 0.12 * width
        ax.add_patch(Rectangle((lo + ox, oy - 0.06 * height), hi - lo, 0.06 * height, facecolor="1", edgecolor="0.35",
                               hatch="////", lw=0.6, zorder=1))
        ax.plot([c[0] + ox, c[0] + ox], [c[1] + oy, oy], ls=(0, (2, 2)), lw=0.7, color="0.3" if i in final else "0", zorder=3)
        ax.plot([c[0] + ox], [c[1] + oy], "o", ms=3.5, mfc="1" if i in final else "0", mec="0", zorder=4)
        ax.plot([ox, length + ox], [oy, oy], "^", ms=3.5, mfc="1", mec="0", zorder=4)
        left, right = angle[i, "left"], angle[i, "right"]
        lt = "rolls ◀" if left is None else f"◀ {left:.1f}°"
        rt = "rolls ▶" if right is None else f"{right:.1f}° ▶"
        # One line under the edge, so the two angles never overprint on a short edge.
        ax.text(ox + length / 2, oy - 0.12 * height, f"{lt}   {rt}", ha="center", va="top", fontsize=SMALL_FONT - 0.5)
        ax.text(ox + (poly[:, 0].min() + poly[:, 0].max()) / 2, oy + poly[:, 1].max() + 0.06 * height, f"edge {i}",
                ha="center", va="bottom", fontsize=SMALL_FONT, fontweight="bold" if i in final else "normal")
    ax.set_xlim(-0.55 * cell_w, (cols - 0.45) * cell_w)
    ax.set_ylim(-(rows - 1) * cell_h - 0.35 * height, 1.3 * height)
    more = "" if len(edges) == view.n else f" (the first {len(edges)} resting of {view.n} edges)"
    title(ax, f"The part resting on each edge{more}: tipping angles to the left ◀ and right ▶")


def resting_legend():
    return [Patch(facecolor="none", edgecolor="0.1", label="convex hull (what touches the table)"),
            Patch(facecolor=FINAL, edgecolor="0.1", label="final edge of the strategy"),
            Patch(facecolor=RESTING, edgecolor="0.1", label="resting (stable) edge"),
            Patch(facecolor=UNSTABLE, edgecolor="0.1", label="unstable edge (rolls when flat)"),
            Line2D([], [], marker="o", ms=4, color="0", ls=(0, (2, 2)), lw=0.7, label="centre of mass, gravity line"),
            Line2D([], [], marker="^", ms=4, mfc="1", mec="0", lw=0, label="pivots (the edge's ends)")]


def draw_signed_spectrum(ax, view: PartView) -> None:
    """Stems at the signed transition angles (left negative; height: transitions each
    opens), the actions' windows between them, windows where the part rolls on hatched
    grey, and the strategy's windows (hatched) and tilts (▼)."""
    actions = view.doc["actions"]
    levels = view.levels
    angles = np.array([lv.angle for lv in levels], dtype=float)
    counts = np.array([len(lv.opened) for lv in levels], dtype=float)
    top = float(counts.max()) if len(counts) else 1.0
    ymax = top * 1.7
    for k, a in enumerate(actions):
        lo, hi = view.windows[k]
        if not a["rests"]:
            ax.axvspan(lo, hi, facecolor="0.88", edgecolor="0.6", hatch="..", lw=0, zorder=0)
            ax.text((lo + hi) / 2, 0.03 * ymax, "rolls on", ha="center", va="bottom", fontsize=SMALL_FONT - 1, color="0.3")
        elif k % 2 == 0:
            ax.axvspan(lo, hi, facecolor="0.94", edgecolor="none", zorder=0)
    lo0, hi0 = view.windows[0]
    ax.text((lo0 + hi0) / 2, 0.03 * ymax, "flat", ha="center", va="bottom", fontsize=SMALL_FONT, color="0.3")
    for i, st in enumerate(view.steps):
        ax.axvspan(min(st.lo, st.hi), max(st.lo, st.hi), facecolor="none", edgecolor="0.35",
                   hatch=STEP_HATCHES[i % len(STEP_HATCHES)], lw=0.8, zorder=1)
    if len(angles):
        ax.vlines(angles, 0, counts, colors="0", lw=0.9, zorder=3)
        ax.plot(angles, counts, "o", ms=3, color="0", zorder=4)
        if len(angles) <= 16:
            order, lift, last = np.argsort(angles), 0, -1e9
            for j in order:  # labels of close stems stacked, not overprinted
                lift = (lift + 1) % 3 if angles[j] - last < 4.0 else 0
                last = angles[j]
                ax.text(angles[j], counts[j] + (0.04 + 0.16 * lift) * ymax, f"{angles[j]:.1f}°", rotation=90,
                        ha="center", va="bottom", fontsize=SMALL_FONT - 1)
    for i, st in enumerate(view.steps):
        y = ymax * (0.93 - 0.08 * (i % 4))
        ax.plot([st.tilt], [y], "v", ms=8, mfc="1", mec="0", zorder=6)
        right = st.tilt < 45
        ax.text(st.tilt + (1.5 if right else -1.5), y, f"{st.number}: {st.tilt:.2f}°", ha="left" if right else "right",
                va="center", fontsize=SMALL_FONT, zorder=6, bbox=dict(facecolor="1", edgecolor="none", pad=0.3, alpha=0.85))
    ax.axvline(0, color="0.4", lw=0.6, zorder=2)
    ax.set_xlim(-90, 90)
    ax.set_ylim(0, ymax)
    ticks = list(range(-90, 91, 15))
    tick_labels(ax, "x", ticks, [(str(t),) for t in ticks], size=8)
    step = max(1, int(np.ceil(top / 5)))
    yt = list(range(0, int(ymax) + 1, step))
    tick_labels(ax, "y", yt, [(str(t),) for t in yt], size=8)
    axis_labels(ax, "table tilt (degrees): ◀ to the left (negative)      to the right (positive) ▶",
                "transitions opened", 16, 20, size=9)
    n_right = sum(1 for lv in levels if lv.angle > 0)
    title(ax, f"Signed angle spectrum: {n_right} right and {len(levels) - n_right} left transition angles; "
              "a tilt inside a window performs its action")


def spectrum_legend(steps: int):
    handles = [Line2D([], [], color="0", marker="o", ms=3, lw=0.9, label="transition angle (height: transitions it opens)"),
               Line2D([], [], color="0", marker="v", ms=7, mfc="1", lw=0, label="n: tilt to set for step n"),
               Patch(facecolor="0.88", edgecolor="0.6", hatch="..", label="above every angle of its side: rolls on")]
    handles += [Patch(facecolor="none", edgecolor="0.35", hatch=STEP_HATCHES[i], lw=0.8, label=f"window of step {i + 1}")
                for i in range(min(steps, len(STEP_HATCHES)))]
    return handles


def draw_strategy(ax, view: PartView) -> None:
    """The recommended strategy: one column per tilt, one row per resting edge; ● where
    the part may rest after the step, arrows from each edge to where the tilt takes it."""
    rows = [i for i in range(view.n) if view.stable[i]]
    y = {e: k for k, e in enumerate(rows)}
    beliefs = [tuple(view.doc["initial"])] + [st.after for st in view.steps]
    actions = view.doc["actions"]
    for k, belief in enumerate(beliefs):
        ax.plot([k] * len(rows), range(len(rows)), "o", ms=3, mfc="1", mec="0.7", zorder=2)
        ax.plot([k] * len(belief), [y[e] for e in belief], "o", ms=7, mfc="0" if k == len(beliefs) - 1 else "0.45",
                mec="0", zorder=4)
    for k, st in enumerate(view.steps):
        m = actions[st.action]["map"]
        for e in beliefs[k]:
            ax.add_patch(FancyArrowPatch((k, y[e]), (k + 1, y[m[e]]), arrowstyle="-|>", mutation_scale=8, lw=0.8,
                                         color="0.2", shrinkA=5, shrinkB=5, zorder=3))
    labels = [("start", "flat")] + [(f"step {st.number}", f"{st.tilt:+.2f}°") for st in view.steps]
    tick_labels(ax, "x", range(len(beliefs)), labels, size=7)
    shown = rows if len(rows) <= 40 else rows[:: math.ceil(len(rows) / 40)]
    tick_labels(ax, "y", [y[e] for e in shown], [(f"edge {e}",) for e in shown], size=7)
    ax.set_xlim(-0.5, len(beliefs) - 0.5)
    ax.set_ylim(len(rows) - 0.5, -0.5)
    where = "no tilt needed" if not view.steps else f"{len(view.steps)} tilt(s) onto {_ids(view.final)}"
    title(ax, f"Strategy ({where}): the resting edges the part may be on after each tilt")


def strategy_legend():
    return [Line2D([], [], marker="o", ms=6, mfc="0.45", mec="0", lw=0, label="edge the part may rest on"),
            Line2D([], [], marker="o", ms=6, mfc="0", mec="0", lw=0, label="final edge(s)"),
            Line2D([], [], color="0.2", lw=0.8, label="→ where the tilt takes it (table flat again)")]


def _ids(ids) -> str:
    ids = list(ids)
    return "{" + ", ".join(map(str, ids[:8])) + (", …" if len(ids) > 8 else "") + "}"
