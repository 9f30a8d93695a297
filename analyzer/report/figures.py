"""Figures of one part, each drawn on a given matplotlib Axes (no pyplot, no global state).

Every figure must read in black and white: categories differ by grey level, hatching,
marker shape or line style, never by hue alone.  Angles in degrees; face ids are the
part document's.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from matplotlib.collections import LineCollection, PathCollection, PolyCollection
from matplotlib.font_manager import FontProperties
from matplotlib.textpath import TextPath
from matplotlib.transforms import Affine2D
from matplotlib.patches import FancyArrowPatch, Patch, Polygon
from matplotlib.path import Path
from matplotlib.lines import Line2D

from .model import PartView

# Grey levels (0 black, 1 white) shared by every figure so the legend means the same everywhere.
FINAL, RESTING, UNSTABLE, TRANSIENT = "0.15", "0.72", "1.0", "1.0"
CLASS_SHADES = (0.28, 0.5)
STEP_HATCHES = ("////", "\\\\\\\\", "xxxx", "....", "++++", "oo")
SMALL_FONT = 7

#: Viewpoints of the part render: (title, elevation, azimuth) in degrees, matplotlib's convention.
VIEWS = (("from above", 28.0, -60.0), ("from below", -28.0, 120.0))
#: Cells of the class diagram drawn as vector boxes; bigger diagrams become an image.
VECTOR_CELLS = 6000


# -- part render ----------------------------------------------------------------------

def _camera(elev: float, azim: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors towards the eye, screen right and screen up (orthographic view)."""
    e, a = np.radians(elev), np.radians(azim)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    right = np.array([-np.sin(a), np.cos(a), 0.0])
    return eye, right, np.cross(eye, right)


def _rotation_to_down(normal: np.ndarray) -> np.ndarray:
    """The rotation matrix turning ``normal`` to (0, 0, -1): the part resting on that face."""
    n = normal / np.linalg.norm(normal)
    down = np.array([0.0, 0.0, -1.0])
    v, c = np.cross(n, down), float(n @ down)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def face_shade(view: PartView, f: int) -> str:
    if f in view.final:
        return FINAL
    return RESTING if view.stable[f] else UNSTABLE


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


def draw_part(ax, view: PartView, elev: float, azim: float, title_text: str, rest_on: int | None = None,
              max_labels: int = 40) -> None:
    """Orthographic render of the part's convex hull faces seen from (elev, azim).

    The hull is convex, so back-face culling alone gives a correct picture (no depth
    sorting).  With ``rest_on`` the part is first turned to rest on that face, on a table
    drawn as a hatched ground line.
    """
    rot = _rotation_to_down(np.array(view.faces[rest_on]["normal"])) if rest_on is not None else np.eye(3)
    eye, right, up = _camera(elev, azim)
    polys, shades, label_at, areas = [], [], [], []
    for f, face in enumerate(view.faces):
        normal = rot @ np.array(face["normal"])
        if normal @ eye <= 1e-9:
            continue
        pts = np.array(face["vertices"]) @ rot.T
        xy = np.c_[pts @ right, pts @ up]
        polys.append(xy)
        shades.append(face_shade(view, f))
        c = np.array(face["centroid"]) @ rot.T
        label_at.append((f, c @ right, c @ up))
        x, y = xy[:, 0], xy[:, 1]
        areas.append(0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))
    target = set(view.doc.get("target", {}).get("faces", []))
    edge_w = [1.6 if lf[0] in target else 0.5 for lf in label_at]
    ax.add_collection(PolyCollection(polys, facecolors=shades, edgecolors="0.1", linewidths=edge_w, zorder=1))
    allxy = np.vstack(polys)
    lo, hi = allxy.min(axis=0), allxy.max(axis=0)
    span = float(max(hi - lo)) or 1.0
    if rest_on is not None:
        # The table: a hatched patch of the plane the part rests on, drawn first; seen from
        # above, the part (all above the plane) always hides the table behind it.
        pts = np.array([v for f in view.faces for v in f["vertices"]]) @ rot.T
        ground = float(pts[:, 2].min())
        (x0, y0), (x1, y1) = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
        m = 0.15 * max(x1 - x0, y1 - y0)
        corners = np.array([[x0 - m, y0 - m, ground], [x1 + m, y0 - m, ground], [x1 + m, y1 + m, ground],
                            [x0 - m, y1 + m, ground]])
        table = np.c_[corners @ right, corners @ up]
        ax.add_patch(Polygon(table, closed=True, facecolor="1", edgecolor="0.35", hatch="////", lw=0.8, zorder=0))
        lo, hi = np.minimum(lo, table.min(axis=0)), np.maximum(hi, table.max(axis=0))
        span = float(max(hi - lo))
    # Label the biggest visible faces (resting ones first): a label on a sliver is unreadable.
    threshold = 0.004 * span * span
    ranked = sorted(range(len(label_at)), key=lambda i: (not view.stable[label_at[i][0]], -areas[i]))
    chosen = [label_at[i] for i in ranked if areas[i] >= threshold][:max_labels]
    final = [f in view.final for f, _, _ in chosen]
    draw_labels(ax, [(x, y) for _, x, y in chosen], [str(f) for f, _, _ in chosen], SMALL_FONT,
                ["1" if b else "0" for b in final], bold=final)
    pad = 0.06 * span
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    title(ax, title_text)


def render_views(axes, view: PartView) -> None:
    """The part from above, from below and (if there is a best final face) resting on it."""
    for ax, (name, elev, azim) in zip(axes, VIEWS):
        draw_part(ax, view, elev, azim, name)
    if len(axes) > len(VIEWS):
        ax = axes[len(VIEWS)]
        if view.final:
            also = f" (final set {faces_label(view.final)})" if len(view.final) > 1 else ""
            # Few labels in this small view: text is most of a figure's drawing time.
            draw_part(ax, view, 22.0, -60.0, f"resting on face {view.final[0]} on the table{also}",
                      rest_on=view.final[0], max_labels=8)
        else:
            title(ax, "no strategy: no final face")


def faces_label(faces, limit: int = 8) -> str:
    faces = list(faces)
    return "{" + ", ".join(map(str, faces[:limit])) + (f", … {len(faces)} faces" if len(faces) > limit else "") + "}"


def views_legend():
    """Handles for the render's legend (grey levels and the target outline)."""
    handles = [Patch(facecolor=FINAL, edgecolor="0.1", label="final face of the strategy"),
               Patch(facecolor=RESTING, edgecolor="0.1", label="resting (stable) face"),
               Patch(facecolor=UNSTABLE, edgecolor="0.1", label="unstable face")]
    handles.append(Patch(facecolor="none", edgecolor="0.1", lw=1.6, label="target face (thick outline)"))
    return handles


# -- angle spectrum ---------------------------------------------------------------------

def level_label(angle: float, opened) -> str:
    """'7.50°: 2→1, 3→1' for a few transitions, '7.50° ×48' for many."""
    if len(opened) <= 2:
        return f"{angle:.2f}°: " + ", ".join(f"{a}→{b}" for a, b in opened)
    return f"{angle:.2f}° ×{len(opened)}"


def draw_spectrum(ax, view: PartView, annotate_max: int = 12) -> None:
    """Stems at the distinct transition angles (height: transitions each one opens), the
    windows between them, and the chosen strategy's windows (hatched) and tilts (▼)."""
    levels = view.levels
    angles = np.array([lv.angle for lv in levels], dtype=float)
    counts = np.array([len(lv.opened) for lv in levels], dtype=float)
    top = float(counts.max()) if len(counts) else 1.0
    ymax = top * 1.6
    # Alternate light bands mark each action's window when there are few enough to see.
    if len(levels) <= 40:
        for k in range(0, view.m + 1, 2):
            lo, hi = view.windows[k]
            ax.axvspan(lo, hi, facecolor="0.93", edgecolor="none", zorder=0)
        wide = [k for k in range(view.m + 1) if view.windows[k, 1] - view.windows[k, 0] >= 3.0]
        draw_labels(ax, [(view.windows[k].mean(), 0.02 * ymax) for k in wide], [f"A{k}" for k in wide], SMALL_FONT,
                    colors="0.3", va="bottom")
    for i, st in enumerate(view.steps):
        ax.axvspan(st.lo, st.hi, facecolor="none", edgecolor="0.35", hatch=STEP_HATCHES[i % len(STEP_HATCHES)],
                   lw=0.8, zorder=1)
    if len(angles):
        ax.vlines(angles, 0, counts, colors="0", lw=0.9 if len(angles) < 200 else 0.4, zorder=3)
        if len(angles) < 200:
            ax.plot(angles, counts, "o", ms=3, color="0", zorder=4)
    if len(levels) <= annotate_max:
        marked = range(len(levels))
    else:
        bounds = {st.action for st in view.steps} | {st.action + 1 for st in view.steps}
        marked = [i for i, lv in enumerate(levels) if lv.action in bounds]
    draw_labels(ax, [(levels[i].angle, counts[i] + 0.03 * ymax) for i in marked],
                [level_label(levels[i].angle, levels[i].opened) for i in marked], 6, va="bottom", rotation=90,
                background="1", zorder=5)
    for i, st in enumerate(view.steps):
        # Staggered heights keep the labels of nearby tilts apart.
        y = ymax * (0.95 - 0.07 * (i % 4))
        ax.plot([st.tilt], [y], "v", ms=8, color="0", mfc="1", mec="0", zorder=6)
        left = st.tilt > 60  # label on the side with room for it
        ax.text(st.tilt + (-0.9 if left else 0.9), y, f"{st.number}: {st.tilt:.2f}° ({st.lo:.2f}–{st.hi:.2f}°)",
                ha="right" if left else "left", va="center",
                fontsize=SMALL_FONT, zorder=6, bbox=dict(facecolor="1", edgecolor="none", pad=0.3, alpha=0.85))
    ax.set_xlim(0, 90)
    ax.set_ylim(0, ymax)
    tick_labels(ax, "x", range(0, 91, 10), [(str(t),) for t in range(0, 91, 10)], size=9)
    step = max(1, int(np.ceil(top / 6)))
    yt = range(0, int(ymax) + 1, step)
    tick_labels(ax, "y", yt, [(str(t),) for t in yt], size=9)
    axis_labels(ax, "table tilt θ (degrees)", "transitions opened (count)", 18, 22)
    title(ax, f"Angle spectrum: {len(levels)} distinct transition angles θ_k (stems) bound the tilt windows "
                 f"of actions A_0…A_{view.m}")


def spectrum_legend(steps: int):
    """The spectrum's legend for a strategy of ``steps`` wobbles (only the count matters,
    so the legend is drawn once per count; the windows' bounds label the ▼ markers)."""
    handles = [Line2D([], [], color="0", marker="o", ms=3, lw=0.9, label="transition angle θ_k (stem height: transitions it opens)"),
               Line2D([], [], color="0", marker="v", ms=7, mfc="1", lw=0, label="n: tilt to set for step n (its window)")]
    for i in range(min(steps, len(STEP_HATCHES))):
        handles.append(Patch(facecolor="none", edgecolor="0.35", hatch=STEP_HATCHES[i], lw=0.8,
                             label=f"window of step {i + 1}"))
    return handles


# -- class diagram ------------------------------------------------------------------------

def _runs(column: np.ndarray) -> list:
    """(start, stop, class) runs of equal class ids along one column (rows in diagram order)."""
    out, start = [], 0
    for i in range(1, len(column) + 1):
        if i == len(column) or column[i] != column[start]:
            out.append((start, i, int(column[start])))
            start = i
    return out


def draw_classes(ax, view: PartView) -> None:
    """Recurrent classes of G_0..G_m: one column per action (tilt grows to the right), one
    row per face; grey boxes are recurrent classes (one box per class), hatched cells
    transient faces; the strategy's path is drawn through the expected resting faces."""
    order = view.order
    row_of = np.empty(view.n, dtype=np.int64)
    row_of[order] = np.arange(view.n)
    ids = view.class_id[:, order]  # (m+1, n) in diagram order
    cols = view.m + 1
    if cols * view.n <= VECTOR_CELLS:
        transient, boxes, shades = [], [], []
        for k in range(cols):
            # One box per run of rows, not per cell: hatching is costly per drawn path.
            parity = 0
            for a, b, c in _runs(np.where(ids[k] < 0, -1, ids[k])):
                box = [(k - 0.42, a - 0.45), (k + 0.42, a - 0.45), (k + 0.42, b - 0.55), (k - 0.42, b - 0.55)]
                if c < 0:
                    transient.append(box)
                else:
                    boxes.append(box)
                    shades.append(str(CLASS_SHADES[parity % 2]))
                    parity += 1
        ax.add_collection(PolyCollection(transient, facecolors=TRANSIENT, edgecolors="0.55", hatch="////", linewidths=0.5))
        ax.add_collection(PolyCollection(boxes, facecolors=shades, edgecolors="0", linewidths=0.6))
    else:
        # The same alternation as the boxes, for all columns at once: number the runs of
        # equal class ids that are recurrent, down each column, and alternate on parity.
        rec = ids >= 0
        starts = rec.copy()
        starts[:, 1:] &= ids[:, 1:] != ids[:, :-1]
        parity = (np.cumsum(starts, axis=1) - 1) % 2
        shade = np.where(rec, np.asarray(CLASS_SHADES)[parity], 0.96)
        # Grey levels as RGBA bytes: matplotlib then neither normalises nor colour-maps them.
        grey = np.round(shade.T * 255).astype(np.uint8)
        rgba = np.dstack([grey, grey, grey, np.full_like(grey, 255)])
        ax.imshow(rgba, aspect="auto", interpolation="nearest", origin="lower",
                  extent=(-0.5, cols - 0.5, -0.5, view.n - 0.5))
    _draw_path(ax, view, row_of)
    ax.set_xlim(-0.5, cols - 0.5)
    ax.set_ylim(view.n - 0.5, -0.5)
    if cols <= 16:
        xt = list(range(cols))
    else:
        must = {s.action for s in view.steps} | {0}
        gap = cols / 12
        even = np.linspace(0, cols - 1, 10).round().astype(int).tolist()
        xt = sorted(must | {k for k in even if all(abs(k - j) >= gap for j in must)})
    tick_labels(ax, "x", xt, [("A0", "flat") if k == 0 else (f"A{k}", f">{view.windows[k, 0]:.1f}°") for k in xt])
    if view.n <= 40:
        yt = list(range(view.n))
    else:
        yt = np.linspace(0, view.n - 1, 25).round().astype(int).tolist()
    tick_labels(ax, "y", yt, [(str(order[r]),) for r in yt])
    axis_labels(ax, "action A_k: wobble just above transition angle θ_k (degrees); tilt grows →, columns not to scale",
                "face id (grouped by class)", 25, 24)
    title(ax, f"Class diagram: recurrent classes of G_0…G_{view.m} as the tilt grows, "
          "and the strategy's path through them")


def _draw_path(ax, view: PartView, row_of: np.ndarray) -> None:
    if not view.steps:
        return
    initial = view.doc["initial"]
    pts = [(0.0, float(np.mean(row_of[initial])))]
    for st in view.steps:
        rows = row_of[list(st.after)]
        pts.append((float(st.action), float(np.mean(rows))))
        shown = rows[:200]
        ax.plot(np.full(len(shown), st.action), shown, "o", ms=4.5, mfc="1", mec="0", mew=1.0, zorder=5)
    for i in range(len(pts) - 1):
        ax.add_patch(FancyArrowPatch(pts[i], pts[i + 1], arrowstyle="-|>", mutation_scale=10, lw=1.4,
                                     linestyle=(0, (4, 2)), color="0", zorder=6, shrinkA=4, shrinkB=6))
        x, y = pts[i + 1]
        ax.annotate(str(i + 1), (x, y), xytext=(6, -6), textcoords="offset points", fontsize=SMALL_FONT,
                    fontweight="bold", zorder=7, bbox=dict(boxstyle="circle,pad=0.15", facecolor="1", edgecolor="0", lw=0.6))


def classes_legend(vector: bool):
    handles = [Patch(facecolor=str(CLASS_SHADES[0]), edgecolor="0" if vector else "none",
                     label="recurrent class (one box per class)" if vector else "recurrent (adjacent classes alternate grey)"),
               Patch(facecolor=TRANSIENT, edgecolor="0.55", hatch="////" if vector else None,
                     label="transient face" if vector else "transient face (near white)"),
               Line2D([], [], color="0", lw=1.4, linestyle=(0, (4, 2)), marker="o", mfc="1", mec="0",
                      label="strategy path, ○ faces it may rest on after step n")]
    return handles


# -- transition graphs --------------------------------------------------------------------

def graph_layout(view: PartView) -> np.ndarray:
    """2-D node positions: each face's outward normal seen from the render's first
    viewpoint (so the graph reads like the render), nudged apart where nodes would overlap."""
    _, right, up = _camera(35.0, VIEWS[0][2])
    normals = np.array([f["normal"] for f in view.faces], dtype=float)
    pos = np.c_[normals @ right, normals @ up]
    min_d = 0.22
    for _ in range(30):
        d = pos[:, None, :] - pos[None, :, :]
        dist = np.linalg.norm(d, axis=2) + np.eye(len(pos))
        push = np.clip(min_d - dist, 0, None) / dist
        np.fill_diagonal(push, 0)
        if not push.any():
            break
        pos += 0.5 * (d * push[:, :, None]).sum(axis=1)
    return pos


def draw_graph(ax, view: PartView, k: int, step_numbers, pos: np.ndarray) -> None:
    """Transition graph G_k (paper, figures 3-4): edges new at θ_k solid black, edges of
    lower angles thin grey; recurrent faces filled black, transient white; circles rest
    stably on the flat table, squares do not."""
    src, dst, act = view.edges
    sel = act <= k
    old = sel & (act < k)
    ax.add_collection(LineCollection([(pos[a], pos[b]) for a, b in zip(src[old], dst[old])], colors="0.7", lw=0.5, zorder=1))
    for a, b in zip(src[sel & (act == k)], dst[sel & (act == k)]):
        ax.add_patch(FancyArrowPatch(pos[a], pos[b], arrowstyle="-|>", mutation_scale=7, lw=0.8, color="0",
                                     shrinkA=6, shrinkB=6, zorder=2))
    rec = view.recurrent[k]
    for shape, mask in (("o", view.stable), ("s", ~view.stable)):
        for filled in (True, False):
            sel_n = mask & (rec == filled)
            if sel_n.any():
                ax.plot(pos[sel_n, 0], pos[sel_n, 1], shape, ms=11, mfc="0" if filled else "1", mec="0", mew=0.8, lw=0, zorder=3)
    draw_labels(ax, pos, [str(f) for f in range(view.n)], 5.5, ["1" if r else "0" for r in rec])
    pad = 0.2
    ax.set_xlim(pos[:, 0].min() - pad, pos[:, 0].max() + pad)
    ax.set_ylim(pos[:, 1].min() - pad, pos[:, 1].max() + pad)
    steps = ", ".join(str(s) for s in step_numbers)
    title(ax, f"G_{k}: wobble above {view.windows[k, 0]:.2f}° (step {steps})")


def graph_legend(view: PartView):
    handles = [Line2D([], [], marker="o", ms=8, mfc="0", mec="0", lw=0, label="recurrent face"),
               Line2D([], [], marker="o", ms=8, mfc="1", mec="0", lw=0, label="transient face")]
    if not view.stable.all():
        handles.append(Line2D([], [], marker="s", ms=8, mfc="1", mec="0", lw=0, label="square: unstable when flat"))
    return handles + [Line2D([], [], color="0", lw=0.8, label="→ transition opened at this angle"),
                      Line2D([], [], color="0.7", lw=0.5, label="transition of a lower angle\n(direction omitted)")]


def graph_actions(view: PartView) -> list:
    """(action, [step numbers]) of the strategy's distinct actions, in first-use order."""
    seen = {}
    for st in view.steps:
        seen.setdefault(st.action, []).append(st.number)
    return list(seen.items())
