"""Convex hull of a part and its merged polygonal faces.

The paper's faces are the faces of the convex hull.  Qhull triangulates them, so a flat
face of a CAD part comes back as a fan of triangles whose normals are noisy (float32 STL,
sliver triangles).  We let qhull merge facets by plane *distance* relative to the part's
size (its option ``C-``), which is robust to that noise, and additionally merge adjacent
faces whose normals differ by less than ``coplanar_tol_deg`` (its option ``A-``).

Conventions: normals are outward unit vectors; faces are numbered by decreasing area
(areas equal to 1e-6 relative count as equal), ties broken by the outward normal's z, then
y, then x component, ascending (so on a cube face 0 is the one facing -z).  Everything
is in the mesh's own units and coordinates.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .digraph import strong_components, unique_inverse, unique_keys
from .errors import GeometryError
from .frozen import ReadOnlyArrays
from .vectors import cross as _cross
from .vectors import norm, norms, unique_rows

#: Largest coordinate magnitude (mesh units) the planner accepts: the centre of mass
#: integrates fourth powers of the coordinates, which overflow float64 beyond about 1e76.
MAX_COORD = 1e60


@dataclass(frozen=True, eq=False)
class Faces(ReadOnlyArrays):
    """The merged faces of a convex hull and their adjacency.

    normals:  (n, 3) outward unit normals.
    offsets:  (n,) plane offsets d with normals @ x + d == 0 on the face plane.
    areas:    (n,) face areas.
    centroids:(n, 3) area centroids.
    polygons: n arrays (k_i, 3) of the face's corners in counter-clockwise order seen
              from outside.
    edges:    (e, 2) pairs (i, j), i < j, of adjacent faces.
    edge_ends:(e, 2, 3) the two end points of the edge shared by edges[k].
    size:     the diagonal of the hull's bounding box (the scale for tolerances).
    """

    normals: np.ndarray
    offsets: np.ndarray
    areas: np.ndarray
    centroids: np.ndarray
    polygons: tuple
    edges: np.ndarray
    edge_ends: np.ndarray
    size: float

    @property
    def n(self) -> int:
        return len(self.areas)

    def volume_centroid(self) -> np.ndarray:
        """Centre of mass of the solid hull (uniform density), in mesh coordinates."""
        total = np.zeros(3)
        volume = 0.0
        apex = self.centroids.mean(axis=0)
        for poly in self.polygons:
            rel = poly - apex
            a = rel[0]
            # The fan's cross products at once (np.cross's arithmetic, so the same bits);
            # the sums stay in order, one tetrahedron at a time.
            for b, c, bc in zip(rel[1:-1], rel[2:], _cross(rel[1:-1], rel[2:])):
                v = np.dot(a, bc) / 6.0
                volume += v
                total += v * (a + b + c) / 4.0
        return apex + total / volume


def bounds(points: np.ndarray) -> tuple:
    """(lo, hi): the per-coordinate minimum and maximum of the rows of ``points`` (n, d),
    exactly ``points.min(axis=0), points.max(axis=0)`` (no rounding in either).  numpy
    reduces an (n, 3) array along its rows three values at a time, twenty times slower
    than along a contiguous column at a few thousand rows: the columns are copied out."""
    cols = np.ascontiguousarray(np.asarray(points).T)
    return cols.min(axis=1), cols.max(axis=1)


def hull_faces(
    vertices: np.ndarray,
    coplanar_tol_deg: float = 0.01,
    merge_tol: float = 1e-6,
) -> Faces:
    """Merged faces of the convex hull of ``vertices``.

    coplanar_tol_deg: adjacent hull facets whose normals are closer than this angle
        (degrees) are one face.
    merge_tol: facets whose planes are within this distance of each other, relative to
        the bounding-box diagonal, are one face (qhull's centrum pre-merge).
    """
    return merge_facets(*qhull(vertices, coplanar_tol_deg, merge_tol))


def qhull(vertices: np.ndarray, coplanar_tol_deg: float = 0.01, merge_tol: float = 1e-6):
    """Qhull's merged hull of ``vertices`` as (hull, centre, size): qhull works on the
    points centred at ``centre`` and divided by ``size`` (the bounding-box diagonal) so
    that merge_tol is relative.  Tolerances as in ``hull_faces``."""
    pts = np.asarray(vertices, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4:
        raise GeometryError("fewer than 4 vertices: not a solid")
    biggest = float(np.abs(pts).max())  # NaN if any is NaN, inf if any is infinite
    if not np.isfinite(biggest):
        raise GeometryError("vertices contain NaN or infinite coordinates")
    if biggest > MAX_COORD:
        raise GeometryError(f"coordinates up to {biggest:.3g} are out of the supported range "
                            f"(magnitudes up to {MAX_COORD:.0e} mesh units)")
    lo, hi = bounds(pts)
    size = norm(hi - lo)
    if not size > 0:
        raise GeometryError("all vertices coincide")
    centre = (lo + hi) / 2.0
    unit, _ = unique_rows((pts - centre) / size)
    options = f"Qt C-{merge_tol:.3g}"
    if coplanar_tol_deg > 0:
        options += f" A-{np.cos(np.radians(coplanar_tol_deg)):.15f}"
    try:
        hull = ConvexHull(unit, qhull_options=options)
    except QhullError as exc:
        raise GeometryError(f"flat or degenerate part (no 3-D hull): {str(exc).splitlines()[0]}") from None
    if hull.volume < 1e-12:
        raise GeometryError("flat part: the hull has zero volume")
    return hull, centre, size


def merge_facets(hull: ConvexHull, centre: np.ndarray, size: float) -> Faces:
    """Group qhull's triangles into faces (triangles of one merged facet share its plane);
    each face's normal and plane from its own corners."""
    eq = hull.equations
    # Triangles of one merged facet carry identical hyperplanes; group by plane and then
    # split any group into connected pieces (parallel far-apart planes cannot coincide,
    # but this keeps the grouping honest).
    _, plane_id = unique_rows(eq)
    tri = hull.simplices
    nbr = hull.neighbors
    group = _connected_groups(plane_id, nbr)
    n_groups = group.max() + 1

    verts = hull.points * size + centre
    # np.take gathers rows several times faster than indexing (the same copies).
    a, b, c = verts.take(tri.T, axis=0)
    cross = _cross(b - a, c - a)
    cross *= np.sign(np.einsum("ij,ij->i", cross, eq[:, :3]))[:, None]  # outward, as qhull's plane
    tri_area = 0.5 * norms(cross)
    # A face's normal is its vector area's direction, and its plane the one through its
    # outermost corner: functions of the face's boundary alone.  (Qhull's merged planes
    # depend on the order it merged facets in, so a symmetric part's faces came out up to
    # 2e-5 rad apart; see tests/test_symmetry.py.)
    vector_area = _face_sums(group, cross, n_groups)
    normals = vector_area / norms(vector_area)[:, None]
    top = np.full(n_groups, -np.inf)
    own = normals[group]
    np.maximum.at(top, group, np.max(np.stack([np.einsum("ij,ij->i", own, p) for p in (a, b, c)]), axis=0))
    offsets = -top
    tri_cent = (a + b + c) / 3.0
    areas = np.bincount(group, tri_area, n_groups)
    centroids = _face_sums(group, tri_area[:, None] * tri_cent, n_groups)
    centroids /= np.maximum(areas, 1e-300)[:, None]

    # Shared edges: triangle t's edge opposite vertex k (row t, column k of the flattened
    # tables) borders triangle nbr[t, k] and runs from tri[t, k + 1] to tri[t, k + 2].
    gi, gj = group.repeat(3), group[nbr.ravel()]
    boundary = gi < gj
    e_a = tri[:, [1, 2, 0]].ravel()[boundary]
    e_b = tri[:, [2, 0, 1]].ravel()[boundary]
    pair = np.empty((len(e_a), 2), dtype=gi.dtype)
    pair[:, 0], pair[:, 1] = gi[boundary], gj[boundary]
    edges, edge_ends = _edge_segments(pair, verts[e_a], verts[e_b], normals)

    order = _face_order(areas, normals)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    polygons = _polygons(tri, group, verts, normals, n_groups)
    edges = rank[edges]
    swap = edges[:, 0] > edges[:, 1]
    edges[swap] = edges[swap][:, ::-1]
    eorder = np.lexsort((edges[:, 1], edges[:, 0]))
    return Faces(
        normals=normals[order],
        offsets=offsets[order],
        areas=areas[order],
        centroids=centroids[order],
        polygons=tuple(polygons[i] for i in order),
        edges=edges[eorder],
        edge_ends=edge_ends[eorder],
        size=size,
    )


def _face_sums(group: np.ndarray, values: np.ndarray, n_groups: int) -> np.ndarray:
    """(n_groups, 3): per group the sum of the rows of ``values`` (k, 3) in it, one
    bincount per column (in row order, so the sums are those of a loop over the rows)."""
    out = np.empty((n_groups, 3))
    for k in range(3):
        out[:, k] = np.bincount(group, values[:, k], n_groups)
    return out


def _connected_groups(plane_id: np.ndarray, nbr: np.ndarray) -> np.ndarray:
    """Label triangles so that two share a label iff they are connected through
    neighbours on the same plane."""
    n = len(plane_id)
    src = np.arange(n).repeat(3)
    dst = nbr.ravel()
    same = plane_id[src] == plane_id[dst]
    # Neighbourhood is mutual (t's neighbour u has t among its own), so the edges come in
    # both directions and the strong components are the connected ones, without scipy's
    # undirected search transposing the matrix first.
    _, labels = strong_components(n, src[same], dst[same])
    # Relabel by first occurrence so labels are deterministic.
    _, first = np.unique(labels, return_index=True)
    remap = np.empty(labels.max() + 1, dtype=np.int64)
    remap[labels[np.sort(first)]] = np.arange(len(first))
    return remap[labels]


def _edge_segments(pair: np.ndarray, pa: np.ndarray, pb: np.ndarray, normals: np.ndarray):
    """Collapse the collinear triangle edges between two faces into one segment: its
    ends are the extreme points along the planes' line of intersection."""
    width = int(pair.max()) + 1 if len(pair) else 1
    codes, inv = unique_inverse(pair[:, 0] * width + pair[:, 1])  # rows in (i, j) order
    keys = np.stack([codes // width, codes % width], axis=1)
    inv = np.concatenate([inv, inv])
    pts = np.concatenate([pa, pb])
    direction = _cross(normals[keys[:, 0]], normals[keys[:, 1]])
    t = np.einsum("ij,ij->i", pts, direction[inv])
    order = np.lexsort((t, inv))
    starts = inv[order].searchsorted(np.arange(len(keys)))
    stops = np.append(starts[1:], len(order)) - 1
    ends = np.stack([pts[order[starts]], pts[order[stops]]], axis=1)
    return keys, ends


def _polygons(tri, group, verts, normals, n_groups):
    """Corners of each face, counter-clockwise seen from outside: the face's distinct
    vertices sorted by their angle about the vertices' mean, in the basis (u, v) of the
    face plane with u = n x (x or y axis) and v = n x u, the angle in (-pi, pi]."""
    n_verts = len(verts)
    key = unique_keys(group.repeat(3) * n_verts + tri.ravel())
    face, vid = key // n_verts, key % n_verts
    pts = verts[vid]
    u, v = _plane_basis(normals)
    counts = np.bincount(face, minlength=n_groups)
    centre = _face_sums(face, pts, n_groups) / counts[:, None]
    rel = pts - centre[face]
    ang = np.arctan2(np.einsum("ij,ij->i", rel, v[face]), np.einsum("ij,ij->i", rel, u[face]))
    order = np.lexsort((ang, face))
    ordered = pts[order]
    ends = counts.cumsum().tolist()
    polys = [ordered[a:b] for a, b in zip([0] + ends[:-1], ends)]
    # All faces at once rounds the angles differently in the last bits; that only
    # matters for a corner on the cut at angle pi (common on axis-aligned CAD faces),
    # where it would move the polygon's first corner.  Those faces take the per-face
    # arithmetic, so corners come out exactly as from a one-face-at-a-time loop.
    near_cut = unique_keys(face[np.abs(ang) > np.pi - 1e-6])
    starts = np.concatenate([[0], counts.cumsum()])
    for g in near_cut.tolist():
        polys[g] = _polygon(pts[starts[g]:starts[g + 1]], normals[g])
    return polys


def _polygon(pts, n):
    """One face's corners (given in vertex-id order) counter-clockwise, the per-face
    arithmetic."""
    u = _cross(n, (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0.0, 1.0, 0.0))
    u /= norm(u)
    v = _cross(n, u)
    c = pts.mean(axis=0)
    ang = np.arctan2((pts - c) @ v, (pts - c) @ u)
    return pts[np.argsort(ang)]


def _plane_basis(normals):
    axis = np.where((np.abs(normals[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    u = _cross(normals, axis)
    u /= norms(u)[:, None]
    return u, _cross(normals, u)


def _face_order(areas: np.ndarray, normals: np.ndarray) -> np.ndarray:
    scale = areas.max()
    key_area = -np.round(areas / scale * 1e6)
    nr = np.round(normals, 6)
    return np.lexsort((nr[:, 0], nr[:, 1], nr[:, 2], key_area))
