"""Renders of a part's convex hull on a ``Canvas``: orthographic views from above and below,
the part resting on its final face(s) on a hatched table, and the index's thumbnail.

The hull is convex, so back-face culling alone gives a correct picture.  Faces are grey by
what they are (dark: final face of the recommended strategy, mid grey: resting faces,
near white: unstable faces), lit within their category's range so that a thin part's
sides and top read apart.  Only the faces the page talks about are labelled (the final
faces, those of the operator's table, the target), placed on the face when it is big
enough and else outside the part with a leader line, never over another label.
Face ids are the part document's; angles in degrees (viewpoints: matplotlib's elevation
and azimuth convention).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .canvas import Canvas, text_box
from .draw import FINAL, RESTING, UNSTABLE, WIDTH, legend, swatch, title
from .model import PartView
from .numbers import faces as faces_text
from .numbers import share

#: Viewpoints: (title, elevation, azimuth) in degrees.
VIEWS = (("from above", 28.0, -60.0), ("from below", -28.0, 120.0))
REST_VIEW = (22.0, -60.0)
#: Grey ranges (dark, light) of each kind of face: lighting moves a face within its range.
SHADES = {"final": (FINAL - 0.08, FINAL + 0.14), "resting": (RESTING - 0.1, RESTING + 0.12),
          "unstable": (UNSTABLE - 0.12, UNSTABLE + 0.03)}
#: Light direction in the camera frame (right, up, towards the eye): from the upper left.
LIGHT = np.array([-0.45, 0.65, 0.62]) / np.linalg.norm([-0.45, 0.65, 0.62])
#: Faces whose projection is smaller than this (square points) are not drawn one by one:
#: the silhouette behind them shows (a 37,000-face hull stays a small file).
MIN_AREA_PT2 = 0.6
#: At most this many small "resting on face N" panels under the main views.
MAX_REST_PANELS = 6


def camera(elev: float, azim: float) -> tuple:
    """Unit vectors towards the eye, screen right and screen up (orthographic view)."""
    e, a = np.radians(elev), np.radians(azim)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    right = np.array([-np.sin(a), np.cos(a), 0.0])
    return eye, right, np.cross(eye, right)


def rotation_to_down(normal) -> np.ndarray:
    """The rotation matrix turning ``normal`` to (0, 0, -1): the part resting on that face."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    down = np.array([0.0, 0.0, -1.0])
    v, c = np.cross(n, down), float(n @ down)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def kind(view: PartView, f: int) -> str:
    return "final" if f in view.final else "resting" if view.stable[f] else "unstable"


def talked_about(view: PartView, limit: int = 24) -> list:
    """Face ids the page names, most important first: the final faces, the faces of the
    operator's table (after each step), the target's."""
    seen = []
    groups = [view.final] + [s.after for s in reversed(view.steps)] + [view.doc.get("target", {}).get("faces", [])]
    for group in groups:
        for f in group:
            if f not in seen:
                seen.append(f)
    return seen[:limit]


def _hull2d(pts: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (scipy's Qhull; the points themselves
    if they span no area)."""
    try:
        return pts[ConvexHull(pts).vertices]
    except QhullError:
        return pts[[pts[:, 0].argmin(), pts[:, 0].argmax()]]


def project(view: PartView, elev: float, azim: float, rest_on: int | None = None) -> dict:
    """The visible faces seen from (elev, azim), the part first turned to rest on face
    ``rest_on`` if given: {"faces": [(id, polygon (k, 2), grey, centroid (2,))], "outline":
    silhouette polygon, "table": table quadrilateral or None}, in the mesh's length units."""
    geo = _geometry(view)
    rot = rotation_to_down(geo["normals"][rest_on]) if rest_on is not None else np.eye(3)
    eye, right, up = camera(elev, azim)
    basis = np.stack([right, up]) @ rot  # (2, 3): mesh coordinates -> screen
    normals = geo["normals"] @ rot.T
    facing = normals @ eye
    lit = np.clip(np.c_[normals @ right, normals @ up, facing] @ LIGHT, 0.0, None)
    xy = geo["points"] @ basis.T
    cen = geo["centroids"] @ basis.T
    faces = []
    for f in np.flatnonzero(facing > 1e-9).tolist():
        lo, hi = SHADES[geo["kinds"][f]]
        a, b = geo["starts"][f], geo["starts"][f + 1]
        faces.append((f, xy[a:b], lo + (hi - lo) * float(lit[f]), cen[f]))
    table = None
    if rest_on is not None:
        pts = geo["points"] @ rot.T
        ground = float(pts[:, 2].min())
        (x0, y0), (x1, y1) = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
        m = 0.18 * max(x1 - x0, y1 - y0)
        corners = np.array([[x0 - m, y0 - m, ground], [x1 + m, y0 - m, ground], [x1 + m, y1 + m, ground],
                            [x0 - m, y1 + m, ground]])
        table = corners @ np.stack([right, up]).T
    return {"faces": faces, "outline": _hull2d(xy), "table": table}


def _geometry(view: PartView) -> dict:
    """The faces' corners as one array (with each face's start), normals, centroids and
    kinds, computed once per view (a part page draws it about eight times)."""
    cached = _GEOMETRY.get(id(view))
    if cached is not None and cached[0] is view:
        return cached[1]
    polys = [np.asarray(f["vertices"], dtype=float) for f in view.faces]
    geo = {"points": np.vstack(polys), "starts": np.cumsum([0] + [len(p) for p in polys]),
           "normals": np.array([f["normal"] for f in view.faces], dtype=float),
           "centroids": np.array([f["centroid"] for f in view.faces], dtype=float),
           "kinds": [kind(view, f) for f in range(len(view.faces))]}
    _GEOMETRY.clear()  # one part at a time
    _GEOMETRY[id(view)] = (view, geo)
    return geo


_GEOMETRY: dict = {}


def _fit(proj: dict, x: float, y: float, w: float, h: float):
    """The map placing the projection in the box (x, y, w, h), centred, y upwards."""
    pts = [proj["outline"]] + ([proj["table"]] if proj["table"] is not None else [])
    allxy = np.vstack(pts)
    lo, hi = allxy.min(axis=0), allxy.max(axis=0)
    span = np.maximum(hi - lo, 1e-12)
    s = 0.94 * min(w / span[0], h / span[1])
    ox, oy = x + w / 2 - (lo[0] + hi[0]) / 2 * s, y + h / 2 + (lo[1] + hi[1]) / 2 * s

    def to_page(p):
        p = np.asarray(p, dtype=float)
        return np.c_[ox + p[..., 0] * s, oy - p[..., 1] * s] if p.ndim == 2 else (ox + p[0] * s, oy - p[1] * s)
    return to_page, s

def draw_view(c: Canvas, view: PartView, box: tuple, elev: float, azim: float, rest_on: int | None = None,
              labels=(), heading: str = "", edges: bool = True) -> tuple:
    """The part seen from (elev, azim) in ``box`` (x, y, w, h points), titled ``heading``
    (above the picture, inside the box), with the faces ``labels`` labelled where visible;
    returns (the map from projected mesh coordinates to the page, points per mesh unit)."""
    x, y, w, h = box
    top = title(c, x + w / 2, y, w - 4, heading, size=8.0) if heading else y
    proj = project(view, elev, azim, rest_on)
    to_page, scale = _fit(proj, x, top + 2, w, y + h - top - 2)
    if proj["table"] is not None:
        t = to_page(proj["table"])
        c.polygon(t, fill=0.985, stroke=0.45, lw=0.6)
        c.segments([[tuple(t[0] + (t[3] - t[0]) * s), tuple(t[1] + (t[2] - t[1]) * s)]
                    for s in np.linspace(0.1, 0.9, 9)], 0.6, 0.4)
    outline = to_page(proj["outline"])
    c.polygon(outline, fill=(SHADES["unstable"][0] + SHADES["resting"][1]) / 2)
    groups, rims, centres = {}, [], {}
    if proj["faces"]:
        page = to_page(np.vstack([poly for _, poly, _, _ in proj["faces"]]))
        sizes = [len(poly) for _, poly, _, _ in proj["faces"]]
        starts = np.cumsum([0] + sizes[:-1])
        nxt = np.arange(len(page)) + 1
        nxt[starts + np.array(sizes) - 1] = starts  # each corner's successor within its face
        cross = page[:, 0] * page[nxt, 1] - page[:, 1] * page[nxt, 0]
        areas = 0.5 * np.abs(np.add.reduceat(cross, starts))
        for (f, _, grey, cen), a, n, area in zip(proj["faces"], starts.tolist(), sizes, areas.tolist()):
            if area < MIN_AREA_PT2:
                continue
            p = page[a:a + n]
            groups.setdefault(round(grey * 64) / 64, []).append(p)
            rims.append(p)
            centres[f] = (to_page(cen), area, p)
    for grey in sorted(groups):
        c.paths(groups[grey], fill=grey)
    if edges:
        c.paths(rims, stroke=0.12, lw=0.35)
    target = set(view.doc.get("target", {}).get("faces", []))
    for f in target & set(centres):
        c.polygon(centres[f][2], stroke=0.0, lw=1.6)
    c.polygon(outline, stroke=0.0, lw=0.9)
    _labels(c, view, [f for f in labels if f in centres], centres, outline, box)
    return to_page, scale


def _labels(c: Canvas, view: PartView, faces: list, centres: dict, outline: np.ndarray, box: tuple) -> None:
    """Each face id on its face if it fits there, else outside the silhouette on a leader
    line; a label that would overlap another is tried elsewhere, then left out."""
    x, y, w, h = box
    mid = outline.mean(axis=0)
    radius = float(np.linalg.norm(outline - mid, axis=1).max())
    for f in faces:
        (cx, cy), area, _ = centres[f]
        final = f in view.final
        text = str(f)
        _, tb = text_box(cx, cy, text, 7.0, "middle", "middle", bold=final)
        if area > 3.0 * (tb.x1 - tb.x0 + 2) * (tb.y1 - tb.y0 + 2) and c.free(tb, 1.0):
            c.text(cx, cy, text, 7.0, "middle", "middle", bold=final, grey=1.0 if final else 0.0, role="face")
            continue
        d = np.array([cx, cy]) - mid
        base = math.atan2(d[1], d[0]) if np.linalg.norm(d) > 1e-6 else -math.pi / 2
        for turn in (0.0, 0.3, -0.3, 0.6, -0.6, 0.9, -0.9, 1.3, -1.3):
            a = base + turn
            lx, ly = mid[0] + (radius + 9) * math.cos(a), mid[1] + (radius + 9) * math.sin(a)
            _, tb = text_box(lx, ly, text, 7.0, "middle", "middle", bold=final)
            if tb.x0 >= x and tb.x1 <= x + w and tb.y0 >= y and tb.y1 <= y + h and c.free(tb, 1.0):
                c.line([(cx, cy), (lx, ly)], 0.0, 0.4)
                c.circle(cx, cy, 1.0, fill=0.0)
                c.text(lx, ly, text, 7.0, "middle", "middle", bold=final, role="face")
                break


def rest_faces(view: PartView) -> list:
    """The faces to show the part resting on: one per pose the recommended strategy may end
    in (the pose's first face), else its final faces (at most MAX_REST_PANELS)."""
    poses = (view.best or {}).get("poses")
    if poses and view.doc.get("poses"):
        return [view.doc["poses"][p]["faces"][0] for p in poses][:MAX_REST_PANELS]
    return list(view.final[:MAX_REST_PANELS])


def views_figure(view: PartView) -> Canvas:
    """The render figure of a part page: from above, from below, resting on its first final
    face, then a row of the part resting on each of its final faces if there are several."""
    finals = rest_faces(view)
    extra = len(finals) > 1
    height = 206 + (112 if extra else 0) + 22
    c = Canvas(WIDTH, height)
    talk = talked_about(view)
    pw = WIDTH / 3
    for i, (name, elev, azim) in enumerate(VIEWS):
        draw_view(c, view, (i * pw + 4, 4, pw - 8, 198), elev, azim, labels=talk, heading=name)
    poses = list((view.best or {}).get("poses") or []) if view.doc.get("poses") else []
    name = (lambda i: f"pose {poses[i]}: on face {finals[i]}") if poses else (lambda i: f"on face {finals[i]}")
    if finals:
        more = f" (final set {faces_text(view.final, 4)})" if len(view.final) > 1 and not poses else ""
        draw_view(c, view, (2 * pw + 4, 4, pw - 8, 198), *REST_VIEW, rest_on=finals[0], labels=talk,
                  heading=f"resting {name(0)}{more}")
    else:
        title(c, 2.5 * pw, 60, pw - 8, "no strategy: no final face", size=8.0)
    if extra:
        sw = WIDTH / MAX_REST_PANELS
        for i, f in enumerate(finals):
            draw_view(c, view, (i * sw + 3, 208, sw - 6, 108), *REST_VIEW, rest_on=f, labels=(), heading=name(i),
                      edges=len(view.faces) <= 400)
    legend(c, height - 20, [(swatch(FINAL), "final face of the strategy"), (swatch(RESTING), "resting (stable) face"),
                            (swatch(UNSTABLE), "unstable face"), (swatch(None, 0.0, 1.6), "target face (thick outline)")],
           x0=WIDTH / 2 - 250)
    return c


#: Poses drawn by ``poses_figure`` (the page's poses table lists them all), per row.
MAX_POSES, POSES_PER_ROW = 12, 6


def poses_figure(view: PartView) -> Canvas | None:
    """The part resting in each of its poses (poses.py; at most MAX_POSES, the most likely
    after a drop first), turned onto the pose's first face on the table; the poses the
    recommended strategy ends in are titled in bold.  None for a part of one pose."""
    poses = view.doc.get("poses") or []
    if len(poses) < 2:
        return None
    ends = set((view.best or {}).get("poses") or [])
    order = sorted(poses, key=lambda p: (p["id"] not in ends, -(p.get("drop_probability") or 0.0), p["id"]))
    shown = order[:MAX_POSES]
    w = WIDTH / POSES_PER_ROW
    rows = -(-len(shown) // POSES_PER_ROW)
    c = Canvas(WIDTH, rows * 118 + 4)
    for i, p in enumerate(shown):
        r, q = divmod(i, POSES_PER_ROW)
        x, y = q * w + 3, r * 118 + 4
        drop = p.get("drop_probability")
        faces = p["faces"]
        head = f"pose {p['id']}: " + (f"face {faces[0]}" if len(faces) == 1 else "faces " + ", ".join(map(str, faces))
                                      if len(faces) <= 3 else f"{len(faces)} faces")
        top = title(c, x + (w - 6) / 2, y, w - 6, head, size=7.0, bold=p["id"] in ends)
        note = ["ends here"] if p["id"] in ends else []
        note += [] if drop is None else [f"{share(drop)} of drops"]
        if note:
            top = title(c, x + (w - 6) / 2, top, w - 6, "; ".join(note), size=6.5, bold=False, role="note")
        draw_view(c, view, (x, top, w - 6, y + 112 - top), *REST_VIEW, rest_on=p["faces"][0],
                  edges=len(view.faces) <= 400)
    if len(poses) > len(shown):
        c.height += 12
        c.text(WIDTH / 2, c.height - 4, f"the {len(shown)} most likely of {len(poses)} poses (all in the table)",
               7.0, "middle", role="note")
    return c


def thumbnail(view: PartView, size: float = 56.0) -> Canvas:
    """The index's picture of a part: resting on its final face (or seen from above)."""
    c = Canvas(size, size)
    rest = view.final[0] if view.final else None
    elev, azim = REST_VIEW if rest is not None else VIEWS[0][1:]
    draw_view(c, view, (1, 1, size - 2, size - 2), elev, azim, rest_on=rest, edges=len(view.faces) <= 200)
    return c
