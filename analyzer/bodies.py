"""The bodies of a mesh file, and whether they make one rigid part.

A file may hold several bodies: an STL with two ``solid`` blocks, a GLB or 3MF with two
objects, or one triangle list with two separate shells.  A *body* here is a set of
triangles connected through shared vertices (after the loader merged equal vertices),
except a *cavity*: a shell wound inwards (negative volume) lying inside the convex hull
of a body, which is that body's hollow, not material.

* Bodies that touch or overlap (their convex hulls closer than ``GAP_TOL`` of the part's
  size, transitively) are one part: the planner takes the hull of all of them and the
  centre of mass of all of them by volume (overlaps count twice), and says so.
* Bodies separated by a gap are not one rigid part (nothing holds them together): an
  error naming the gap, unless the caller declares the part a rigid assembly.
* A closed body wound inwards that is not a cavity is inside out: its triangles are read
  reversed, as for a single inside-out body.

Interlocked bodies whose hulls overlap without touching (two chain links) count as
touching: the test looks at hulls, not surfaces.  Lengths in the mesh's units.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import nnls
from scipy.spatial import ConvexHull, QhullError

from .digraph import strong_components, unique_keys
from .hull import bounds
from .vectors import cross

#: Bodies whose convex hulls are closer than this fraction of the part's bounding-box
#: diagonal touch (float32 exports move shared surfaces apart by about 1e-7).
GAP_TOL = 1e-6
#: More separate bodies than this are not checked pairwise (a triangle soup, not a part).
MAX_BODIES = 256


def body_labels(faces: np.ndarray, n_vertices: int) -> tuple[int, np.ndarray]:
    """(count, label per triangle) of the vertex-connected pieces, numbered by first
    triangle."""
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    # Each triangle's edges a -> b -> c -> a are a cycle, so the strong components of them
    # all are the connected pieces (scipy's undirected search would transpose first).
    _, vlabel = strong_components(n_vertices, np.concatenate([a, b, c]), np.concatenate([b, c, a]))
    tlabel = vlabel[a]
    _, first, inverse = np.unique(tlabel, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    return len(first), rank[inverse.ravel()]


def signed_volumes(faces: np.ndarray, vertices: np.ndarray, label: np.ndarray, count: int) -> np.ndarray:
    """Signed volume enclosed by each piece's triangles (positive if wound outwards)."""
    p = vertices - vertices.mean(axis=0)
    a, b, c = np.take(p, faces.T, axis=0)  # rows: take is faster than indexing
    triple = np.einsum("ij,ij->i", a, cross(b, c))
    return np.bincount(label, triple, minlength=count) / 6.0


#: Point pairs of two bodies' hull vertices beyond which the gap is found by least squares
#: (approximate) instead of from the hull of their differences (exact).
MAX_DIFFERENCES = 400_000


def hull_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance between the convex hulls of point sets ``a`` and ``b`` (0 if
    they intersect): the distance from the origin to the hull of the differences a - b
    (their Minkowski difference), the nearest point of one of its facets.  Exact up to
    rounding (1e-9 of the sets' extent); for very many point pairs, or differences spanning
    no volume, the least-squares estimate ``_gap_nnls``, an upper bound that can exceed
    the gap by about 1e-2 of the sets' extent."""
    lo, hi = bounds(np.vstack([a, b]))
    centre = (hi + lo) / 2
    scale = float((hi - lo).max()) or 1.0
    ua, ub = (a - centre) / scale, (b - centre) / scale
    estimate = _gap_nnls(ua, ub)  # an upper bound: the distance of two points of the hulls
    if estimate <= 1e-9 or len(ua) * len(ub) > MAX_DIFFERENCES:  # overlapping bodies end here, cheaply
        return estimate * scale
    diff = (ua[:, None, :] - ub[None, :, :]).reshape(-1, 3)
    try:
        hull = ConvexHull(diff)
    except (QhullError, ValueError):
        return _gap_nnls(ua, ub) * scale
    if np.all(hull.equations[:, 3] <= 1e-12):  # the origin is inside: the hulls meet
        return 0.0
    return _nearest_on_triangles(hull.points[hull.simplices]) * scale


def _nearest_on_triangles(tri: np.ndarray) -> float:
    """The distance from the origin to the nearest of the triangles ``tri`` (t, 3, 3): to
    a triangle's plane where the origin's projection falls inside it, else to its edges."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    h = np.einsum("ij,ij->i", a, n)
    foot = h[:, None] * n  # the origin's projection onto each plane
    inside = np.ones(len(tri), dtype=bool)
    edge = np.full(len(tri), np.inf)
    for p, q in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(q - p, foot - p), n) >= 0
        seg = q - p
        t = np.clip(np.einsum("ij,ij->i", -p, seg) / np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-300), 0, 1)
        edge = np.minimum(edge, np.linalg.norm(p + t[:, None] * seg, axis=1))
    return float(np.min(np.where(inside, np.abs(h), edge)))


def _gap_nnls(ua: np.ndarray, ub: np.ndarray) -> float:
    """The minimum-norm point of the difference of the hulls as a non-negative least
    squares problem over the convex weights, the weights' sums held at 1 by a penalty row;
    the weights normalised give a point of each hull, so the result is never below the gap."""
    penalty = 1e3
    mat = np.zeros((5, len(ua) + len(ub)))
    mat[:3, :len(ua)], mat[:3, len(ua):] = ua.T, -ub.T
    mat[3, :len(ua)] = mat[4, len(ua):] = penalty
    w, _ = nnls(mat, np.array([0, 0, 0, penalty, penalty]), maxiter=50 * mat.shape[1])
    wa, wb = w[:len(ua)], w[len(ua):]
    if not (wa.sum() > 0 and wb.sum() > 0):
        return 0.0
    return float(np.linalg.norm(ua.T @ wa / wa.sum() - ub.T @ wb / wb.sum()))


def _extreme_points(points: np.ndarray) -> np.ndarray:
    """The hull's vertices of ``points`` (all points if they span no volume)."""
    try:
        return points[ConvexHull(points).vertices]
    except (QhullError, ValueError):
        return points


def _inside(points: np.ndarray, hull: ConvexHull | None, tol: float) -> bool:
    return hull is not None and bool(np.all(points @ hull.equations[:, :3].T + hull.equations[:, 3] <= tol))


def check_bodies(vertices: np.ndarray, faces: np.ndarray, count: int, label: np.ndarray,
                 rigid_assembly: bool = False):
    """Sort the pieces (``body_labels``) of a cleaned mesh into bodies and cavities,
    re-wind inside-out bodies, and decide whether the bodies are one rigid part.

    Returns (faces, flipped, warnings): ``flipped`` marks the triangles read reversed here.
    Raises ValueError (the caller names the file) for bodies separated by a gap, unless
    ``rigid_assembly``.
    """
    flipped = np.zeros(len(faces), dtype=bool)
    if count == 1:
        return faces, flipped, []
    if count > MAX_BODIES:
        return faces, flipped, [f"the file holds {count} separate pieces of surface (a triangle soup?); "
                                "planned as one part without checking the gaps between them"]
    box_lo, box_hi = bounds(vertices)
    size = float(np.linalg.norm(box_hi - box_lo))
    tol = GAP_TOL * size
    volume = signed_volumes(faces, vertices, label, count)
    order = np.argsort(label, kind="stable")
    cuts = np.searchsorted(label[order], np.arange(count + 1))
    tris = [order[cuts[k]:cuts[k + 1]] for k in range(count)]
    points = [vertices[unique_keys(faces[t])] for t in tris]
    # A shell wound inwards inside a body's hull is its cavity; elsewhere it is inside out.
    hulls = {}
    cavity = np.zeros(count, dtype=bool)
    for k in np.flatnonzero(volume < 0):
        for j in np.flatnonzero(volume > 0):
            if j not in hulls:
                try:
                    hulls[j] = ConvexHull(points[j])
                except (QhullError, ValueError):
                    hulls[j] = None
            if _inside(points[k], hulls[j], tol):
                cavity[k] = True
                break
        if not cavity[k]:
            flipped[tris[k]] = True
    faces = np.where(flipped[:, None], faces[:, ::-1], faces)
    bodies = np.flatnonzero(~cavity)
    notes = []
    inside_out = int(((volume < 0) & ~cavity).sum())
    if inside_out:
        notes.append(f"{inside_out} of {len(bodies)} bodies {'was' if inside_out == 1 else 'were'} wound inwards "
                     "(inside out); read reversed")
    if len(bodies) == 1:
        return faces, flipped, notes

    extreme = {k: _extreme_points(points[k]) for k in bodies}
    boxes = [bounds(points[k]) for k in bodies]
    lo = np.array([low for low, _ in boxes])
    hi = np.array([high for _, high in boxes])
    parent = list(range(len(bodies)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for i in range(len(bodies)):
        # Boxes further apart than the tolerance cannot hold touching hulls.
        box_gap = np.linalg.norm(np.maximum(0, np.maximum(lo[i + 1:] - hi[i], lo[i] - hi[i + 1:])), axis=1)
        for j in (np.flatnonzero(box_gap <= tol) + i + 1).tolist():
            if find(i) != find(j) and hull_gap(extreme[bodies[i]], extreme[bodies[j]]) <= tol:
                parent[find(j)] = find(i)
    groups = {}
    for i in range(len(bodies)):
        groups.setdefault(find(i), []).append(bodies[i])
    n = len(bodies)
    if len(groups) == 1:
        return faces, flipped, notes + [f"the file holds {n} bodies that touch or overlap; planned as one part "
                                        "(the hull of all, the centre of mass of all by volume)"]
    pieces = [np.vstack([extreme[k] for k in g]) for g in groups.values()]
    gap = min(hull_gap(pieces[i], pieces[j]) for i in range(len(pieces)) for j in range(i + 1, len(pieces)))
    where = f"{n} bodies" if len(groups) == n else f"{n} bodies in {len(groups)} separate groups"
    if rigid_assembly:
        return faces, flipped, notes + [f"the file holds {where}, {gap:.6g} apart at the closest (mesh units); "
                                        "planned as one part because it is declared a rigid assembly"]
    raise ValueError(f"the file holds {where} separated by a gap of {gap:.6g} (mesh units) at the closest: "
                     "not one rigid part (declare 'rigid_assembly = true' for the part in catalog.toml, or "
                     "pass --rigid-assembly, if they are held together)")
