"""Transition graphs G_k of the recommended strategy's actions on a ``Canvas`` (parts with
at most model.SMALL_PART_FACES faces), like the paper's figures 3-4: nodes are faces placed
by their outward normals as seen from the render's first viewpoint; black nodes recurrent,
white transient; circles rest stably on the flat table, squares do not; arrows are the
transitions opened at theta_k, grey lines those of lower angles.  A dynamic-model plan
shows each action's own one-wobble graph instead (its graphs are not nested in the tilt):
arrows are where one wobble may take the part, a tail the faces it may roll away from.
Degrees."""
from __future__ import annotations

import numpy as np

from .canvas import Canvas
from .draw import WIDTH, legend, line_swatch, title
from .model import PartView
from .numbers import deg
from .views import VIEWS, camera

MAX_GRAPHS = 3
NODE = 6.0  # node radius, points


def graph_layout(view: PartView) -> np.ndarray:
    """2-D node positions (unit scale): each face's outward normal seen from the render's
    first viewpoint, nudged apart where nodes would overlap."""
    _, right, up = camera(35.0, VIEWS[0][2])
    normals = np.array([f["normal"] for f in view.faces], dtype=float)
    pos = np.c_[normals @ right, normals @ up]
    for _ in range(30):
        d = pos[:, None, :] - pos[None, :, :]
        dist = np.linalg.norm(d, axis=2) + np.eye(len(pos))
        push = np.clip(0.22 - dist, 0, None) / dist
        np.fill_diagonal(push, 0)
        if not push.any():
            break
        pos += 0.5 * (d * push[:, :, None]).sum(axis=1)
    return pos


def graph_actions(view: PartView) -> list:
    """(action, [step numbers]) of the strategy's distinct actions, in first-use order."""
    seen = {}
    for st in view.steps:
        seen.setdefault(st.action, []).append(st.number)
    return list(seen.items())


def graphs_figure(view: PartView) -> Canvas | None:
    """One panel per distinct action of the strategy (at most MAX_GRAPHS); None for a part
    too big for it or without a strategy step."""
    actions = graph_actions(view)[:MAX_GRAPHS]
    if not (view.small and actions):
        return None
    c = Canvas(WIDTH, 250)
    pos = graph_layout(view)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    pw = WIDTH / MAX_GRAPHS
    src, dst, act = view.edges
    for i, (k, numbers) in enumerate(actions):
        x, y, w, h = i * pw + 6, 4, pw - 12, 214
        steps = ", ".join(map(str, numbers))
        head = (f"A{k}: one wobble at {deg(view.windows[k, 0])}-{deg(view.windows[k, 1])}° (step {steps})"
                if view.dynamic else f"G_{k}: wobble above {deg(view.windows[k, 0])}° (step {steps})")
        top = title(c, x + w / 2, y, w, head, size=7.5)
        s = min((w - 2 * NODE - 4) / max(hi[0] - lo[0], 1e-9), (h - (top - y) - 2 * NODE - 4) / max(hi[1] - lo[1], 1e-9))
        cx, cy = x + w / 2, top + (y + h - top) / 2
        mid = (lo + hi) / 2
        p = np.c_[cx + (pos[:, 0] - mid[0]) * s, cy - (pos[:, 1] - mid[1]) * s]
        old = (act < k) & (not view.dynamic)
        c.segments([[tuple(p[a]), tuple(p[b])] for a, b in zip(src[old], dst[old])], 0.72, 0.5)
        for a, b in zip(src[act == k], dst[act == k]):
            d = p[b] - p[a]
            n = np.linalg.norm(d)
            if n > 2 * NODE + 2:
                u = d / n
                c.arrow(*(p[a] + u * NODE), *(p[b] - u * (NODE + 0.5)), 0.0, 0.8, head=4.0)
        if view.dynamic:  # faces a wobble may roll away from: a tail pointing off the graph
            for f in view.doc["wobbles"][k]["rolls_away"]:
                d = p[f] - (cx, cy)
                u = d / max(np.linalg.norm(d), 1e-9)
                c.arrow(*(p[f] + u * NODE), *(p[f] + u * (NODE + 12)), 0.0, 0.8, head=3.5, dash=(2, 1.5))
        rec = view.recurrent[k]
        for f in range(view.n):
            fill = 0.0 if rec[f] else 1.0
            if view.stable[f]:
                c.circle(*p[f], NODE, fill=fill, stroke=0.0, lw=0.8)
            else:
                c.rect(p[f][0] - NODE, p[f][1] - NODE, 2 * NODE, 2 * NODE, fill=fill, stroke=0.0, lw=0.8)
            c.text(*p[f], str(f), 5.5, "middle", "middle", grey=1.0 if rec[f] else 0.0, role="node")
    items = [(lambda cv, x, y: cv.circle(x + 7, y, 4, fill=0.0, stroke=0.0), "recurrent face"),
             (lambda cv, x, y: cv.circle(x + 7, y, 4, fill=1.0, stroke=0.0), "transient face")]
    if not view.stable.all():
        items.append((lambda cv, x, y: cv.rect(x + 3, y - 4, 8, 8, fill=1.0, stroke=0.0), "square: unstable when flat"))
    if view.dynamic:
        items += [(line_swatch(0.0, 0.8), "where one wobble may take the part (arrow)"),
                  (line_swatch(0.0, 0.8, dash=(2, 1.5)), "it may roll away from there")]
    else:
        items += [(line_swatch(0.0, 0.8), "transition opened at this angle (arrow)"),
                  (line_swatch(0.72, 0.5), "transition of a lower angle")]
    c.height = legend(c, 226, items, x0=20) + 4
    return c
