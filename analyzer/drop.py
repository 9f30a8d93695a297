"""Which face a dropped part comes to rest on, and how often (the quasi-static drop model).

The part is released touching the flat table in a uniformly random orientation and rolls
without momentum (``gaussmap``).  Only its down direction u matters, which is uniform on
the sphere, so the probability of a resting face is the area of its basin (the directions
whose flow ends there) over 4 pi.  The basins are computed exactly, as sums of spherical
triangle areas (docs/theory.md, "Drop probabilities"):

In polar coordinates about w_a, region V_a is swept by the flow lines, each running from
the region's near boundary (or from w_a itself, if w_a lies in V_a) to its far boundary.
So the area of V_a that flows out through a piece of the far boundary is
T(w_a, piece) - T(w_a, its pre-image on the near boundary), T the area of the spherical
triangle (w_a, piece): every boundary piece of every region contributes +-T(w_a, piece) to
the basin its points flow into.  A ROLL edge is far boundary of both its regions, its arc
split at the saddle; an edge crossed into V_a is far boundary of the other region and near
boundary of V_a, and its points flow where their rays across V_a go: those fates are
carried back from V_a's far boundary (regions nearest the COM first, since a crossing
always moves to a vertex nearer it).

Beside it, trimesh's ``compute_stable_poses`` rule in closed form (``solid_angle``): a face
gets the solid angle it subtends from the centre of mass over 4 pi, and an unstable face
passes its share to the face it topples to (across the edge whose wedge from the face's
centroid holds the COM's foot).  Face ids those of ``hull.Faces``; probabilities sum to 1.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from .frozen import ReadOnlyArrays
from .gaussmap import ROLL, GaussMap, first_least, gauss_map, settle_map
from .hull import Faces
from .vectors import cross

#: The name of the drop model in the JSON document.
DROP_MODEL = "quasi-static"


@dataclass(frozen=True, eq=False)
class Drop(ReadOnlyArrays):
    """probability: (n,) the quasi-static drop distribution over faces (0 off resting faces).
    solid_angle:   (n,) trimesh's solid-angle rule, for comparison.
    settles_on:    (n,) the resting face the part rolls to from each face, table flat.
    """

    probability: np.ndarray
    solid_angle: np.ndarray
    settles_on: np.ndarray


def drop(faces: Faces, com: np.ndarray, stable: np.ndarray) -> tuple:
    """(Drop, GaussMap) of a part whose centre of mass lies strictly inside its hull;
    ``stable`` as in ``Transitions.stable``."""
    gm = gauss_map(faces, com)
    settle = settle_map(faces, gm, stable)
    area = basin_areas(gm, settle)
    return Drop(probability=area / (4 * math.pi), solid_angle=solid_angle(faces, com, stable),
                settles_on=settle), gm


def triangle_areas(w: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Areas of the spherical triangles (w, a, b) of unit vectors, rows at a time
    (Van Oosterom & Strackee)."""
    num = np.abs(np.einsum("ij,ij->i", w, cross(a, b)))
    den = 1 + np.einsum("ij,ij->i", w, a) + np.einsum("ij,ij->i", a, b) + np.einsum("ij,ij->i", b, w)
    return 2 * np.arctan2(num, den)


def basin_areas(gm: GaussMap, settle: np.ndarray) -> np.ndarray:
    """(n,) the area of the sphere of down directions each face's basin covers."""
    n = len(gm.normals)
    fi, fj = gm.edge_faces[:, 0], gm.edge_faces[:, 1]
    # ROLL edges: far boundary of both end regions, split at the saddle if it lies inside.
    roll = gm.kind == ROLL
    split = roll & (gm.to_second < 0)
    whole = roll & ~split
    x0 = np.concatenate([gm.normals[fi[split]], gm.saddle[split], gm.normals[fi[whole]]])
    x1 = np.concatenate([gm.saddle[split], gm.normals[fj[split]], gm.normals[fj[whole]]])
    fate = np.concatenate([settle[fi[split]], settle[fj[split]],
                           np.where(gm.to_second[whole] == 1, settle[fj[whole]], settle[fi[whole]])])
    owners = np.concatenate([np.flatnonzero(split), np.flatnonzero(split), np.flatnonzero(whole)])
    area = np.zeros(n)
    for end in (0, 1):
        w = gm.apex[gm.edge_verts[owners, end]]
        area += np.bincount(fate, triangle_areas(w, x0, x1), n)
    # Crossed edges: their fates carried back across the regions they flow into.
    if np.any(~roll):
        w_id, a, b, sign, f = _crossed_pieces(gm, settle)
        area += np.bincount(f, sign * triangle_areas(gm.apex[w_id], a, b), n)
    return area


def _crossed_pieces(gm: GaussMap, settle: np.ndarray) -> tuple:
    """The pieces of every crossed edge with their fates, as rows (region, x0, x1, sign,
    fate) of the area sum: + for the region it is far boundary of, - for the one it flows
    into.  Regions are visited nearest the COM first, so the fates on a region's far
    boundary are known when its near boundary is filled in.

    Most far boundaries flow to a single face: then each entry edge is one piece with that
    fate, and no angle is needed.  Only the other regions sort their far boundary's pieces
    by angle about w_a and cut their entry edges where the fate changes.  The loop keeps to
    flat lists of numbers (building many small lists would spend its time in Python's
    garbage collector)."""
    n, n_vert = len(gm.normals), len(gm.apex)
    ptr, redge = gm.ring_ptr, gm.ring_edge
    owner = np.repeat(np.arange(n_vert), np.diff(ptr))
    kind = gm.kind[redge]
    crossed = kind != ROLL
    entry = crossed & (gm.edge_verts[redge, np.maximum(kind - 1, 0)] == owner)
    entry_t, far_t = np.flatnonzero(entry), np.flatnonzero(~entry)
    exit_t = far_t[crossed[far_t]]
    fi, fj = gm.edge_faces[:, 0], gm.edge_faces[:, 1]
    split = gm.to_second < 0
    # Until its region is done, an edge's pieces are the ROLL rule's: their common fate
    # (-2: more than one).  A region's ROLL edges keep theirs: the region's common one
    # (-1: no ROLL edge, -2: more than one).
    edge_fate = np.where(split & (settle[fi] != settle[fj]), -2, np.where(gm.to_second == 1, settle[fj], settle[fi]))
    roll_t = far_t[~crossed[far_t]]
    o, g = owner[roll_t], edge_fate[redge[roll_t]]
    region_fate = np.full(n_vert, -1)
    region_fate[o] = g
    region_fate[o[1:][(o[1:] == o[:-1]) & (g[1:] != g[:-1])]] = -2
    far_ptr, exit_ptr, entry_ptr = (np.searchsorted(owner[t], np.arange(n_vert + 1)).tolist()
                                    for t in (far_t, exit_t, entry_t))
    # The entry edges' ends as angles about w_a, from n_i to n_j.
    ang = np.arctan2(gm.ring_x[:, 1], gm.ring_x[:, 0])
    nxt = entry_t + 1
    wrap = nxt == ptr[owner[entry_t] + 1]
    nxt[wrap] = ptr[owner[entry_t[wrap]]]
    entry_e = redge[entry_t]
    flip = gm.ring_face[entry_t] != fi[entry_e]
    ap, aq = np.where(flip, ang[nxt], ang[entry_t]), np.where(flip, ang[entry_t], ang[nxt])
    # _angle's dot products (its arithmetic order) for the far pieces' ends n_i, n_j and
    # the saddle about w_a.
    e1, e2 = gm.e1[owner[far_t]], gm.e2[owner[far_t]]
    far_e = redge[far_t]
    dots = []
    for x in (gm.normals[fi[far_e]], gm.normals[fj[far_e]], gm.saddle[far_e]):
        dots.append((x[:, 0] * e2[:, 0] + x[:, 1] * e2[:, 1] + x[:, 2] * e2[:, 2]).tolist())
        dots.append((x[:, 0] * e1[:, 0] + x[:, 1] * e1[:, 1] + x[:, 2] * e1[:, 2]).tolist())
    yi, xi, yj, xj, ys, xs = dots

    apex, e1s, e2s, nrm = (x.ravel().tolist() for x in (gm.apex, gm.e1, gm.e2, gm.normals))
    fi_l, fj_l, settle_l = fi.tolist(), fj.tolist(), settle.tolist()
    split_l, to_second = split.tolist(), gm.to_second.tolist()
    far_l, exit_l, entry_l = far_e.tolist(), redge[exit_t].tolist(), entry_e.tolist()
    ap_l, aq_l = ap.tolist(), aq.tolist()
    lo_l, hi_l = np.minimum(ap, aq).tolist(), np.maximum(ap, aq).tolist()
    edge_fate_l, region_fate_l = edge_fate.tolist(), region_fate.tolist()
    # An edge once its region is done: its fates piece_fate[piece_at[e]:][:piece_n[e]] along
    # the arc from n_i to n_j, the points between them cut_xyz[3 * (cut_at[e] + k):][:3].
    # Both lists grow in the order the edges are done.
    n_edges = len(gm.kind)
    piece_at, piece_n, cut_at = [-1] * n_edges, [1] * n_edges, [0] * n_edges
    piece_fate, cut_xyz = [], []

    dist = np.linalg.norm(gm.vertices - gm.com, axis=1)
    near = np.unique(owner[entry_t])
    near = near[np.argsort(dist[near], kind="stable")]  # (ties: np.unique's ascending ids)
    for a in near.tolist():
        f = region_fate_l[a]
        for e in exit_l[exit_ptr[a]:exit_ptr[a + 1]]:
            if f == -1:
                f = edge_fate_l[e]
            elif edge_fate_l[e] != f:
                f = -2
                break
        if f >= 0:
            for at, e in enumerate(entry_l[entry_ptr[a]:entry_ptr[a + 1]], len(piece_fate)):
                piece_at[e], edge_fate_l[e] = at, f
                piece_fate.append(f)
            continue
        w, e1, e2 = apex[3 * a:3 * a + 3], e1s[3 * a:3 * a + 3], e2s[3 * a:3 * a + 3]
        starts, fates = [], []
        for m in range(far_ptr[a], far_ptr[a + 1]):
            e = far_l[m]
            ai, aj = math.atan2(yi[m], xi[m]), math.atan2(yj[m], xj[m])
            at = piece_at[e]
            if at < 0 and split_l[e]:
                s = math.atan2(ys[m], xs[m])
                starts += [min(ai, s), min(s, aj)]
                fates += [settle_l[fi_l[e]], settle_l[fj_l[e]]]
            elif at < 0:
                starts.append(min(ai, aj))
                fates.append(settle_l[fj_l[e] if to_second[e] else fi_l[e]])
            else:
                for k in range(cut_at[e], cut_at[e] + piece_n[e] - 1):
                    ak = _angle(cut_xyz[3 * k:3 * k + 3], e1, e2)
                    starts.append(min(ai, ak))
                    ai = ak
                starts.append(min(ai, aj))
                fates += piece_fate[at:at + piece_n[e]]
        order = sorted(range(len(starts)), key=starts.__getitem__)
        starts = [starts[m] for m in order]
        fates = [fates[m] for m in order]
        change = [starts[m] for m in range(1, len(starts)) if fates[m] != fates[m - 1]]
        for m in range(entry_ptr[a], entry_ptr[a + 1]):
            e, lo, hi = entry_l[m], lo_l[m], hi_l[m]
            cuts = [c for c in change if lo < c < hi]
            if aq_l[m] < ap_l[m]:
                cuts.reverse()
            angles = [ap_l[m]] + cuts + [aq_l[m]]
            fs = []
            for k in range(len(angles) - 1):
                mid = 0.5 * (angles[k] + angles[k + 1])
                fs.append(fates[min(max(bisect.bisect_right(starts, mid) - 1, 0), len(starts) - 1)])
            piece_at[e], piece_n[e], cut_at[e] = len(piece_fate), len(fs), len(cut_xyz) // 3
            piece_fate += fs
            edge_fate_l[e] = fs[0] if fs.count(fs[0]) == len(fs) else -2
            if cuts:
                i, j = fi_l[e], fj_l[e]
                p, q = nrm[3 * i:3 * i + 3], nrm[3 * j:3 * j + 3]
                for c in cuts:
                    cut_xyz += _on_arc(w, e1, e2, c, p, q)
    # The rows: the pieces in the order their edges were done (each region's entry edges
    # in ring order).
    rank = np.empty(n_vert, dtype=np.int64)
    rank[near] = np.arange(len(near))
    done = entry_e[np.argsort(rank[owner[entry_t]], kind="stable")]
    count = np.asarray(piece_n)[done]
    edge = np.repeat(done, count)
    k = np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count)
    cut = n + np.asarray(cut_at)[edge] + k
    x0 = np.where(k == 0, fi[edge], cut - 1)
    x1 = np.where(k == np.repeat(count, count) - 1, fj[edge], cut)
    points = np.concatenate([gm.normals, np.reshape(cut_xyz, (-1, 3))])
    region = gm.edge_verts[edge, gm.kind[edge] - 1]
    far = gm.edge_verts[edge, 2 - gm.kind[edge]]
    return (np.stack([far, region], axis=1).ravel(), points[np.repeat(x0, 2)], points[np.repeat(x1, 2)],
            np.tile([1.0, -1.0], len(edge)), np.repeat(np.asarray(piece_fate, dtype=np.int64), 2))


def _angle(x, e1, e2) -> float:
    return math.atan2(x[0] * e2[0] + x[1] * e2[1] + x[2] * e2[2], x[0] * e1[0] + x[1] * e1[1] + x[2] * e1[2])


def _on_arc(w, e1, e2, phi, p, q) -> list:
    """The point of the arc p-q on the great half-circle from w at angle phi:
    y = (w x r) x (p x q) for r = cos phi e1 + sin phi e2, normalised, on r's side."""
    c, s = math.cos(phi), math.sin(phi)
    r0, r1, r2 = c * e1[0] + s * e2[0], c * e1[1] + s * e2[1], c * e1[2] + s * e2[2]
    m0, m1, m2 = w[1] * r2 - w[2] * r1, w[2] * r0 - w[0] * r2, w[0] * r1 - w[1] * r0
    n0, n1, n2 = p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]
    y0, y1, y2 = m1 * n2 - m2 * n1, m2 * n0 - m0 * n2, m0 * n1 - m1 * n0
    norm = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    sign = 1.0 if y0 * r0 + y1 * r1 + y2 * r2 > 0 else -1.0
    return [sign * y0 / norm, sign * y1 / norm, sign * y2 / norm]


def solid_angle(faces: Faces, com: np.ndarray, stable: np.ndarray) -> np.ndarray:
    """(n,) trimesh's ``compute_stable_poses`` rule on the merged faces: each face's solid
    angle seen from the COM over 4 pi, an unstable face's share passed on along its
    toppling chain to a stable face."""
    n = faces.n
    sizes = np.fromiter((len(p) for p in faces.polygons), dtype=np.int64, count=n)
    corners = np.concatenate(faces.polygons) - com
    corners /= np.linalg.norm(corners, axis=1)[:, None]
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    # The fan of triangles (corner 0, corner k, corner k+1) of every face.
    owner = np.repeat(np.arange(n), sizes - 2)
    k = np.arange(len(owner)) - np.repeat(np.cumsum(sizes - 2) - (sizes - 2), sizes - 2) + 1
    base = first[owner]
    tri = triangle_areas(corners[base], corners[base + k], corners[base + k + 1])
    share = np.bincount(owner, tri, n) / (4 * math.pi)
    target = np.where(stable, np.arange(n), _topple(faces, com, np.asarray(stable)))
    for _ in range(n.bit_length() + 1):
        step = target[target]
        if np.array_equal(step, target):
            break
        target = step
    return np.bincount(target, share, n)


def _topple(faces: Faces, com, stable) -> np.ndarray:
    """trimesh's toppling step from every face: the neighbour across the edge whose wedge
    from the face's centroid holds the COM's foot (the edge the foot lies farthest beyond,
    should roundoff leave it in none); a face's own id where it is stable."""
    n = faces.n
    e = np.arange(len(faces.edges))
    face = np.concatenate([faces.edges[:, 0], faces.edges[:, 1]])
    other = np.concatenate([faces.edges[:, 1], faces.edges[:, 0]])
    a, b = faces.edge_ends[np.concatenate([e, e]), 0], faces.edge_ends[np.concatenate([e, e]), 1]
    nrm, c = faces.normals[face], faces.centroids[face]
    height = -(faces.normals @ com + faces.offsets)
    foot = com + height[face, None] * nrm
    turn = lambda x, y: np.einsum("ij,ij->i", cross(x, y), nrm)
    flip = turn(a - c, b - c) < 0
    a, b = np.where(flip[:, None], b, a), np.where(flip[:, None], a, b)
    inside = (turn(a - c, foot - c) >= 0) & (turn(foot - c, b - c) >= 0)
    beyond = -turn(b - a, foot - a)  # positive: the foot lies beyond the edge's line
    pick = first_least(face, n, ~inside, -beyond)
    return np.where(stable, np.arange(n), other[pick])
