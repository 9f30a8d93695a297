"""The quasi-static rolling of a part on a flat table, as a flow on the Gauss map.

An orientation of the part matters here only through u, the *down* direction in the part's
frame (a unit vector: the outward normal of the table's supporting plane).  The centre of
mass c is at height H(u) = max_x u.(x - c) above the table (x over the hull), the support
function of the hull seen from c; H > 0 everywhere since c is inside.  The sphere of
directions u is tiled by the hull's vertex regions V_a = {u : vertex a is the lowest point}
(spherical convex polygons whose corners are the normals of the faces around a, whose sides
are the great-circle arcs of the edges at a).  A face is a point n_i, an edge an arc.

The quasi-static rule (rotate about the horizontal axis through the contact polygon's point
nearest the COM's ground point) is the descent of H (docs/theory.md proves each step):

* inside V_a, H(u) = u.(a - c) and u moves along the great circle through w_a = (a - c)/|a - c|,
  away from w_a (a pivot about vertex a);
* on the arc of an edge ab whose line has the foot of c *within* the segment, the part rolls
  about the edge: the arc is a valley both neighbouring regions flow into, and along it u
  moves away from the edge's saddle (the direction from c to that foot) towards a face;
* an edge whose line has the foot of c *beyond* end a is crossed from V_b into V_a (pivot
  about a, b lifts off); its distance |c - a| < |c - b|, so crossings never cycle;
* a face rests if the foot of c lies in it; otherwise the part leaves it about its boundary
  point nearest that foot (an edge: roll to the next face; a corner: pivot about it).

In the gnomonic projection centred at w_a, V_a is a convex polygon and the flow lines are the
rays from the origin, which is what ``GaussMap.ends`` intersects.  Lengths in mesh units,
angles in radians, face ids those of ``hull.Faces``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import GeometryError
from .frozen import ReadOnlyArrays
from .hull import Faces
from .vectors import cross, unique_rows

#: Edge kinds: the part rolls about it, or the flow crosses it into the region of its
#: first (PIVOT_0) or second (PIVOT_1) end vertex.
ROLL, PIVOT_0, PIVOT_1 = 0, 1, 2


@dataclass(frozen=True, eq=False)
class GaussMap(ReadOnlyArrays):
    """The hull's vertex regions and the flow's structure on them.

    normals:    (n, 3) face normals (the regions' corners).
    com:        (3,) the centre of mass.
    vertices:   (V, 3) hull vertices (the edges' ends).
    apex:       (V, 3) w_a, the unit vector from the COM to each vertex.
    e1, e2:     (V, 3) a tangent basis at each apex, e1 towards the region (the mean of
                its corners), so that angles about w_a of the points of a region that does
                not contain w_a lie in (-pi/2, pi/2).
    ring_ptr:   (V+1,) vertex a's ring is ring_face/ring_edge[ring_ptr[a]:ring_ptr[a+1]].
    ring_face:  faces around each vertex, in angular order (the region's corners).
    ring_edge:  ring_edge[t] is the edge between ring_face[t] and the next face of the ring.
    ring_x:     (R, 2) the corners' gnomonic coordinates about their vertex's apex.
    edge_faces: (E, 2) the faces (i, j) of each edge (``Faces.edges``).
    edge_verts: (E, 2) the vertex ids of each edge's ends.
    kind:       (E,) ROLL, PIVOT_0 or PIVOT_1.
    saddle:     (E, 3) the unit vector from the COM to the foot of its perpendicular on the
                edge's line (the maximum of H on the edge's great circle).
    to_second:  (E,) on a ROLL edge, where a point of the arc rolls: -1 split at the
                saddle (towards face i before it, j after it), 0 all to i, 1 all to j.
    height:     (n,) h_i, the COM's height above each face plane (H at n_i).
    """

    normals: np.ndarray
    com: np.ndarray
    vertices: np.ndarray
    apex: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    ring_ptr: np.ndarray
    ring_face: np.ndarray
    ring_edge: np.ndarray
    ring_x: np.ndarray
    edge_faces: np.ndarray
    edge_verts: np.ndarray
    kind: np.ndarray
    saddle: np.ndarray
    to_second: np.ndarray
    height: np.ndarray

    def roll_targets(self, e: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The faces points u (rows) of ROLL edges e's arcs roll to."""
        i, j = self.edge_faces[e, 0], self.edge_faces[e, 1]
        d = self.to_second[e]
        # Before the saddle (turning from u to it goes the way from n_i to n_j): to i.
        axis = cross(self.normals[i], self.normals[j])
        before = np.einsum("ij,ij->i", cross(u, self.saddle[e]), axis) > 0
        return np.where(d == 1, j, np.where(d == 0, i, np.where(before, i, j)))

    def ends(self, a: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The face whose corner the flow reaches (before settling) from each unit vector
        u (rows) in vertex region a, all lines followed together, one region per round."""
        a = np.asarray(a, dtype=np.int64)
        u = np.asarray(u, dtype=np.float64)
        out = np.full(len(a), -1, dtype=np.int64)
        ptr = self.ring_ptr
        start, size = ptr[:-1], np.diff(ptr)
        # Each corner's next one round its ring, and the side from the one to the other.
        nxt = np.arange(len(self.ring_face)) + 1
        nxt[ptr[1:] - 1] = ptr[:-1]
        # The corners' and sides' two coordinates as contiguous columns (a round reads them
        # per line and side); per side its edge, the edge's kind, the vertex it leads to
        # (for a crossed edge) and the faces at its two corners.
        x0, x1 = self.ring_x[:, 0].copy(), self.ring_x[:, 1].copy()
        d0, d1 = x0[nxt] - x0, x1[nxt] - x1
        side_edge = self.ring_edge
        side_kind = self.kind[side_edge]
        side_near = self.edge_verts[side_edge, np.maximum(side_kind - 1, 0)]
        face_a, face_b = self.ring_face, self.ring_face[nxt]
        # The lines still going (their ids, regions and points: only those are carried from
        # round to round), and those that reach a ROLL edge, resolved together at the end.
        live = np.arange(len(a))
        rolled, roll_e, roll_u = [], [], []
        with np.errstate(divide="ignore", invalid="ignore"):
            for _ in range(len(self.apex) + 1):
                if not len(live):
                    break
                w, e1, e2 = self.apex[a], self.e1[a], self.e2[a]
                z = np.einsum("ij,ij->i", u, w)
                p0, p1 = np.einsum("ij,ij->i", u, e1) / z, np.einsum("ij,ij->i", u, e2) / z
                # Every side of every line's region: where the ray p + t p meets it,
                # p + t p = c0 + s (c1 - c0).
                count = size[a]
                line = np.arange(len(a)).repeat(count)
                first = count.cumsum() - count
                c0 = np.arange(len(line)) + (start[a] - first).repeat(count)
                xa0, xa1, da, db = x0[c0], x1[c0], d0[c0], d1[c0]
                q0, q1 = p0[line], p1[line]
                det = -q0 * db + q1 * da
                rhs0, rhs1 = xa0 - q0, xa1 - q1
                t = (-rhs0 * db + rhs1 * da) / det
                s = (q0 * rhs1 - q1 * rhs0) / det
                ok = (det != 0) & (s >= -1e-9) & (s <= 1 + 1e-9)
                t = np.where(ok, t, -np.inf)
                # The side with the largest t (a ray starting on the boundary meets it at
                # t = 0), the first such side of each line's (contiguous) block.
                at = (t == np.maximum.reduceat(t, first)[line]).nonzero()[0]
                best = at[line[at].searchsorted(np.arange(len(a)))]
                if not ok[best].all():
                    raise GeometryError("a flow line misses its vertex region (inconsistent hull)")
                along = s[best].clip(0.0, 1.0)
                side = c0[best]
                corner_a, corner_b = along <= _CORNER, along >= 1 - _CORNER
                hit = corner_a | corner_b
                if hit.any():
                    out[live[corner_a]] = face_a[side[corner_a]]
                    out[live[corner_b]] = face_b[side[corner_b]]
                kind = side_kind[side]
                cross_ = ~hit & (kind != ROLL)
                near = side_near[side]
                # Leaving through an edge that flows into this region: only roundoff at the
                # corner where the two chains meet; land on the lower corner face.
                back = cross_ & (near == a)
                if back.any():
                    e = side_edge[side[back]]
                    i, j = self.edge_faces[e, 0], self.edge_faces[e, 1]
                    out[live[back]] = np.where(self.height[i] <= self.height[j], i, j)
                    cross_ &= ~back
                # The point where each line leaves (for the lines that go on or roll).
                moved = (cross_ | (~hit & (kind == ROLL))).nonzero()[0]
                along, side, w, e1, e2 = along[moved], side[moved], w[moved], e1[moved], e2[moved]
                pt0, pt1 = x0[side] + along * d0[side], x1[side] + along * d1[side]
                nu = w + pt0[:, None] * e1 + pt1[:, None] * e2
                nu /= np.sqrt(np.add.reduce(nu * nu, axis=1))[:, None]  # (np.linalg.norm's sums)
                go = cross_[moved]
                roll = ~go
                if roll.any():
                    rolled.append(live[moved[roll]])
                    roll_e.append(side_edge[side[roll]])
                    roll_u.append(nu[roll])
                live, a, u = live[moved[go]], near[moved[go]], nu[go]
            else:
                raise GeometryError("the quasi-static flow did not reach an edge (inconsistent hull)")
        if rolled:
            out[np.concatenate(rolled)] = self.roll_targets(np.concatenate(roll_e), np.concatenate(roll_u))
        return out


#: A ray leaving a region within this fraction of a side from its end is at the corner.
_CORNER = 1e-12


def gauss_map(faces: Faces, com: np.ndarray) -> GaussMap:
    """The vertex regions of the hull and the flow's data for a COM strictly inside it."""
    com = np.asarray(com, dtype=np.float64)
    ends = faces.edge_ends.reshape(-1, 3)
    vertices, inv = unique_rows(ends)
    ev = inv.reshape(-1, 2).astype(np.int64)
    fi, fj = faces.edges[:, 0].astype(np.int64), faces.edges[:, 1].astype(np.int64)
    height = -(faces.normals @ com + faces.offsets)
    if height.min() <= 0:
        raise GeometryError("the centre of mass lies on the hull's surface: no drop model")
    apex = vertices - com
    apex /= np.linalg.norm(apex, axis=1)[:, None]
    ring_ptr, ring_face, ring_edge = _rings(faces.normals, len(vertices), ev, fi, fj)
    e1, e2, ring_x = _frames(faces.normals, apex, ring_ptr, ring_face)

    a, b = faces.edge_ends[:, 0], faces.edge_ends[:, 1]
    d = b - a
    t = np.einsum("ij,ij->i", com - a, d) / np.einsum("ij,ij->i", d, d)
    kind = np.where(t < 0, PIVOT_0, np.where(t > 1, PIVOT_1, ROLL)).astype(np.int64)
    saddle = a + t[:, None] * d - com
    saddle /= np.linalg.norm(saddle, axis=1)[:, None]
    # The slope of H leaving face i across the edge is the distance from i's COM foot to
    # the edge's line (positive inside): the saddle lies inside the arc iff both are.
    s_i = _line_distance(faces.normals, height, com, fi, fj, a)
    s_j = _line_distance(faces.normals, height, com, fj, fi, a)
    to_second = np.where((s_i > 0) & (s_j > 0), -1, np.where(height[fj] < height[fi], 1, 0)).astype(np.int64)
    return GaussMap(normals=faces.normals, com=com, vertices=vertices, apex=apex, e1=e1, e2=e2, ring_ptr=ring_ptr,
                    ring_face=ring_face, ring_edge=ring_edge, ring_x=ring_x, edge_faces=np.stack([fi, fj], axis=1),
                    edge_verts=ev, kind=kind, saddle=saddle, to_second=to_second, height=height)


def _frames(normals, apex, ring_ptr, ring_face):
    """Per vertex the tangent basis (e1, e2) at its apex, e1 towards the mean of its
    region's corners, and the corners' gnomonic coordinates in it."""
    owner = np.repeat(np.arange(len(apex)), np.diff(ring_ptr))
    corners = normals[ring_face]
    mean = np.add.reduceat(corners, ring_ptr[:-1], axis=0)
    t = mean - np.einsum("ij,ij->i", mean, apex)[:, None] * apex
    small = np.linalg.norm(t, axis=1) < 1e-9 * np.linalg.norm(mean, axis=1)
    helper = np.where((np.abs(apex[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    t[small] = cross(apex[small], helper[small])
    e1 = t / np.linalg.norm(t, axis=1)[:, None]
    e2 = cross(apex, e1)
    z = np.einsum("ij,ij->i", corners, apex[owner])
    x = np.stack([np.einsum("ij,ij->i", corners, e1[owner]), np.einsum("ij,ij->i", corners, e2[owner])], axis=1)
    return e1, e2, x / z[:, None]


def _line_distance(normals, height, com, src, dst, point):
    """Signed distance from face src's COM foot to its edge with dst (positive inside)."""
    n_i, n_j = normals[src], normals[dst]
    inward = -(n_j - np.einsum("ij,ij->i", n_j, n_i)[:, None] * n_i)
    inward /= np.linalg.norm(inward, axis=1)[:, None]
    foot = com + height[src, None] * n_i
    return np.einsum("ij,ij->i", foot - point, inward)


def _rings(normals, n_vertices, ev, fi, fj):
    """Each vertex's faces in angular order about their mean normal, and the edge between
    consecutive ones.  Raises GeometryError if the hull's faces do not close up around a
    vertex."""
    n = len(normals)
    n_edges = len(fi)
    # (vertex, face) incidences of the edges' ends.
    v = np.concatenate([ev[:, 0], ev[:, 0], ev[:, 1], ev[:, 1]])
    f = np.concatenate([fi, fj, fi, fj])
    key, count = np.unique(v * n + f, return_counts=True)
    if np.any(count != 2):
        raise GeometryError("the hull's faces do not close up around a vertex (inconsistent merged faces)")
    kv, kf = key // n, key % n
    mean = np.zeros((n_vertices, 3))
    np.add.at(mean, kv, normals[kf])
    mean /= np.linalg.norm(mean, axis=1)[:, None]
    helper = np.where((np.abs(mean[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    e1 = cross(mean, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = cross(mean, e1)
    nrm = normals[kf]
    ang = np.arctan2(np.einsum("ij,ij->i", nrm, e2[kv]), np.einsum("ij,ij->i", nrm, e1[kv]))
    order = np.lexsort((ang, kv))
    kv, kf = kv[order], kf[order]
    ring_ptr = np.searchsorted(kv, np.arange(n_vertices + 1))
    if np.any(np.diff(ring_ptr) < 3):
        raise GeometryError("a hull vertex has fewer than three faces (inconsistent merged faces)")
    nxt = np.arange(len(kf)) + 1
    last = ring_ptr[1:] - 1
    nxt[last] = ring_ptr[:-1]
    g = kf[nxt]
    # The edge between consecutive faces at the vertex: look it up by (vertex, faces).
    lo, hi = np.minimum(kf, g), np.maximum(kf, g)
    edge_keys = np.concatenate([(ev[:, 0] * n + fi) * n + fj, (ev[:, 1] * n + fi) * n + fj])
    edge_ids = np.concatenate([np.arange(n_edges), np.arange(n_edges)])
    srt = np.argsort(edge_keys)
    want = (kv * n + lo) * n + hi
    pos = np.minimum(np.searchsorted(edge_keys[srt], want), len(srt) - 1)
    if np.any(edge_keys[srt][pos] != want):
        raise GeometryError("the hull's faces around a vertex are not joined by its edges (inconsistent merged faces)")
    return ring_ptr.astype(np.int64), kf.astype(np.int64), edge_ids[srt][pos].astype(np.int64)


def settle_map(faces: Faces, gm: GaussMap, stable: np.ndarray) -> np.ndarray:
    """(n,) the resting face the part rolls to from each face with the table flat: the
    face itself where it is stable (``Transitions.stable``), else the end of the flow from
    n_i, which leaves about the boundary point of the face nearest the COM's foot."""
    n = faces.n
    # Every (face, edge) pair: the distance from the face's COM foot to the edge segment.
    e = np.arange(len(gm.edge_faces))
    face = np.concatenate([gm.edge_faces[:, 0], gm.edge_faces[:, 1]])
    edge = np.concatenate([e, e])
    a, b = faces.edge_ends[edge, 0], faces.edge_ends[edge, 1]
    d = b - a
    foot = gm.com + gm.height[face, None] * faces.normals[face]
    t = np.einsum("ij,ij->i", foot - a, d) / np.einsum("ij,ij->i", d, d)
    dist = np.linalg.norm(a + np.clip(t, 0.0, 1.0)[:, None] * d - foot, axis=1)
    first = first_least(face, n, dist, edge)
    nxt = np.where(gm.edge_faces[edge[first], 0] == np.arange(n), gm.edge_faces[edge[first], 1],
                   gm.edge_faces[edge[first], 0])
    nxt = np.where(stable, np.arange(n), nxt)
    # Nearest at an end of its edge: a pivot about that vertex, traced across the regions.
    tf = t[first]
    pivot = np.flatnonzero(~stable & ((tf <= 0) | (tf >= 1)))
    v = gm.edge_verts[edge[first[pivot]], np.where(tf[pivot] <= 0, 0, 1)]
    nxt[pivot] = gm.ends(v, faces.normals[pivot])
    # Follow the steps to the resting faces (each step lowers the COM: no cycles).
    out = nxt.copy()
    for _ in range(n.bit_length() + 1):
        step = out[out]
        if np.array_equal(step, out):
            return out
        out = step
    raise GeometryError("the quasi-static flow from an unstable face does not come to rest")


def drop_points(gm: GaussMap, settle: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The resting faces parts released with down directions u (unit rows, part frame)
    roll to: the flow traced from each (for sampling checks; the basins are exact)."""
    u = np.asarray(u, dtype=np.float64)
    return settle[gm.ends(np.argmax(u @ gm.vertices.T, axis=1), u)]


# ------------------------------------------------------------------ orders without lexsort
# The geometry of the hull's edges (here, in drop.py and in wobble.py) picks, per face, its
# edge row least by a few keys, and orders rows by (face, face) pairs.  np.lexsort does
# both, but its stable passes over float keys cost a millisecond at a few thousand rows;
# these give its answers with one int64 sort and a few reductions (on fewer rows than
# _PACKED_FROM numpy's own sorts are the quicker: they are used there).
_PACKED_FROM = 2048


def stable_order(keys) -> np.ndarray:
    """``np.argsort(keys, kind="stable")`` of integer keys, by one ``np.sort`` of the keys
    with their positions packed into the low bits (numpy sorts int64 many times faster
    than it argsorts them stably); few keys, keys too large to pack, or negative ones
    take argsort."""
    keys = np.asarray(keys, dtype=np.int64)
    shift = max(len(keys) - 1, 1).bit_length()
    if len(keys) < _PACKED_FROM or int(keys.min()) < 0 or int(keys.max()) >= 1 << (62 - shift):
        return np.argsort(keys, kind="stable")
    return np.sort((keys << shift) | np.arange(len(keys))) & ((1 << shift) - 1)


def first_least(group, n: int, *keys) -> np.ndarray:
    """(n,) per group g (``group``: (m,) ints in [0, n)) the row of g least by ``keys``
    ((m,) arrays compared in turn, the first key first; NaN after every number, as sorts
    place it), ties to the lowest row: the row ``np.lexsort((*reversed(keys), group))``
    puts first in g's run; -1 for a group without rows."""
    group = np.asarray(group, dtype=np.int64)
    out = np.full(n, -1, dtype=np.int64)
    if len(group) < _PACKED_FROM:
        order = np.lexsort(tuple(reversed(keys)) + (group,))
        g = group[order]
        lead = np.flatnonzero(np.concatenate([[True], g[1:] != g[:-1]])) if len(g) else g
        out[g[lead]] = order[lead]
        return out
    order = stable_order(group)
    g = group[order]
    count = np.bincount(g, minlength=n)
    have = np.flatnonzero(count)
    starts = (np.cumsum(count) - count)[have]
    rank = np.cumsum(count > 0) - 1
    cand = np.ones(len(g), dtype=bool)
    for key in keys:
        k = np.asarray(key)[order].astype(np.float64)
        # The least among the rows still in the running (fmin passes over the NaN of the
        # others; a group whose rows in the running are all NaN keeps them all).
        least = np.fmin.reduceat(np.where(cand, k, np.nan), starts)[rank[g]]
        cand &= (k == least) | (np.isnan(k) & np.isnan(least))
    first = np.flatnonzero(cand)
    out[have] = order[first[np.searchsorted(g[first], have)]]
    return out
