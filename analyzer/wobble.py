"""One wobble at tilt theta from a resting face, as probabilities: the wobble kernel.

The seed's wobble made concrete, consistent with the ``physical`` transition angles: the
part rests on face i, whose COM foot p lies at height h_i below the COM.  The downhill
direction is uniform on the circle; tilting by theta moves the gravity point from p along
the ray p + t d by h_i tan(theta).  The part tips across the edge e where that ray leaves
the face if the exit lies within h_i tan(theta) of p.  With s_e the distance from p to e's
line, theta_e = atan(s_e / h_i) and phi the direction measured from the perpendicular to
e's line, the exit along phi lies at s_e / cos(phi), so the first tip has probability

    P_theta(i -> e) = |[lo_e, hi_e] intersected with [-beta_e, beta_e]| / (2 pi),
    beta_e = arccos(tan(theta_e) / tan(theta))  (0 when theta <= theta_e),

[lo_e, hi_e] being the directions from p whose ray leaves the face through e.  P > 0
exactly when theta exceeds the physical transition angle (the distance to the *segment*).

What follows the first tip is the *landing* (``landing(tips, first, tilts)``: for each first
tip, at its wobble's tilt, the faces it ends on when the table is flat again, with their
probabilities), so a momentum model can plug in its own.  Two quasi-static ones:

* ``tilted_landing`` (the ``physical`` model's): the part lands on the next face j with the
  table still tilted and the downhill direction fixed, which on j is d unfolded across e
  (its components along e and across e kept).  At the tilt the gravity point lies at
  p_j + h_j tan(theta) d_j: beyond the face along the ray (it tips on, across the edge
  the ray leaves j through), short of the face on an unstable one whose foot p_j lies
  outside it (it rolls back across the edge the ray enters j through), or on it (it
  rests); and so on.  As the table returns, the gravity point goes back along the ray
  towards p_j: on an unstable face the part rolls over the edge the ray enters it
  through, until it lies on a stable face.  Every decision is taken at the wobble's tilt
  (not at the lower tilt at which the part reached the face).  A part that comes back to a
  face of its path rolls like a wheel (a coin on its rim): it stops wherever the table's
  return finds it, each face of the loop taken as equally likely.  Exact otherwise: each
  face's rule cuts the circle of directions into arcs.
* ``settled_landing`` (one tip only): the part rolls to ``settle[j]`` from the first face.

Radians inside, face ids those of ``hull.Faces``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix

from .frozen import ReadOnlyArrays
from .gaussmap import first_least, stable_order
from .hull import Faces
from .vectors import cross

#: Tip probabilities below this are roundoff (a tilt exactly at a transition angle).
NEGLIGIBLE = 1e-14
#: Tips (rising or falling) after which a part still moving in a wobble is taken as rolling
#: on like a ball or a wheel (see ``tilted_landing``).
MAX_ROLL = 6
TWO_PI = 2 * math.pi


#: Arrays at least this long get ``_turn``'s quick path (below, its extra steps cost more
#: than numpy's mod).
_TURN_QUICK = 1024


def _turn(x) -> np.ndarray:
    """np.mod(x, TWO_PI), bit for bit, quicker on long arrays (numpy's float mod, fmod then
    a sign fix, costs some 10 to 20 ns an element; the landing's rounds take it on hundreds
    of thousands).  fmod is exact, so for x in [-2 pi, 4 pi) the result is x + 2 pi where
    x < 0 (the sign fix's one rounding), x - 2 pi where x >= 2 pi (exact) and x elsewhere;
    the other elements, and short arrays, take np.mod."""
    x = np.asarray(x, dtype=np.float64)
    if x.size < _TURN_QUICK:
        return np.mod(x, TWO_PI)
    out = x + TWO_PI * (x < 0) - TWO_PI * (x >= TWO_PI)
    far = (x < -TWO_PI) | (x >= 2 * TWO_PI)
    if far.any():
        out[far] = np.mod(x[far], TWO_PI)
    return out


@dataclass(frozen=True, eq=False)
class Tips(ReadOnlyArrays):
    """The closed form's data for every ordered pair of adjacent faces, in (src, dst)
    order.  Angles are radians counter-clockwise about src's outward normal, in its frame.

    src, dst:  (k,) the faces the part tips from and onto.
    exit:      (k,) whether a ray from src's COM foot can leave src through the edge (the
               foot on the inner side of its line; every edge of a stable face).
    lo, hi:    (k,) an exit edge's sector of downhill directions, from the perpendicular
               from the COM foot to the edge's line (within [-pi/2, pi/2], but for an
               edge a stable face's foot lies on); 0 for the others.
    tan_edge:  (k,) tan(theta_e) = s_e / h_src, the line distance over the COM height.
    normal:    (k,) the perpendicular's direction.
    entry:     (k,) whether the foot lies beyond the edge's line on an unstable src face:
               a ray from it then enters src through the edge.
    in_start, in_width: (k,) an entry edge's sector (its directions from the foot).
    tan_edge_in: (k,) for an entry edge, |s_e| / h_src (the foot's distance beyond its line).
    span_start, span_width: (n,) on an unstable face, the directions from its foot whose
               rays meet it (the union of its entry sectors); 0 on a stable face.
    nearest:   (n,) on an unstable face, the row of its edge nearest the COM foot (where the
               flat table's flow leaves it; of two meeting at the nearest corner, the one
               whose line the foot lies farther beyond); -1 on a stable face.
    unfold:    (k,) what a direction's angle gains when it crosses the edge into dst's frame.
    stable:    (n,) which faces the part can rest on (``Transitions.stable``).
    """

    src: np.ndarray
    dst: np.ndarray
    exit: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    tan_edge: np.ndarray
    normal: np.ndarray
    entry: np.ndarray
    in_start: np.ndarray
    in_width: np.ndarray
    tan_edge_in: np.ndarray
    span_start: np.ndarray
    span_width: np.ndarray
    nearest: np.ndarray
    unfold: np.ndarray
    stable: np.ndarray


def tips(faces: Faces, com: np.ndarray, stable: np.ndarray) -> Tips:
    """The tipping geometry of every face (``stable``: Transitions.stable)."""
    com = np.asarray(com, dtype=np.float64)
    stable = np.asarray(stable)
    height = -(faces.normals @ com + faces.offsets)
    e = faces.edges
    src = np.concatenate([e[:, 0], e[:, 1]])
    dst = np.concatenate([e[:, 1], e[:, 0]])
    ends = np.concatenate([faces.edge_ends, faces.edge_ends])
    a, b = ends[:, 0], ends[:, 1]
    n_i, n_j = faces.normals[src], faces.normals[dst]
    inward = -(n_j - np.einsum("ij,ij->i", n_j, n_i)[:, None] * n_i)
    inward /= np.linalg.norm(inward, axis=1)[:, None]
    h_src, on_stable = height[src], stable[src]
    foot = com + h_src[:, None] * n_i
    s = np.einsum("ij,ij->i", foot - a, inward)
    tol = 1e-9 * faces.size
    # A stable face's foot counts as inside (within the planner's tolerance).
    s = np.where(on_stable, np.maximum(s, 0.0), s)
    exit_ = on_stable | (s > tol)
    entry = ~on_stable & (s < -tol)
    d = b - a
    along = d / np.linalg.norm(d, axis=1)[:, None]
    u, v = _frame(faces.normals)
    u_src, v_src = u[src], v[src]
    angle = lambda x, u, v: np.arctan2(np.einsum("ij,ij->i", x, v), np.einsum("ij,ij->i", x, u))
    out = -inward  # from the foot towards the edge
    normal = angle(out, u_src, v_src)
    # An edge's directions from the foot: from its first corner to its second in the face's
    # counter-clockwise order for an exit edge, the other way round for an entry edge.
    # Adjacent edges share corners, so a stable face's sectors tile the circle exactly (an
    # edge the foot lies on spans a half-turn).
    centroid = faces.centroids[src]
    ccw = np.einsum("ij,ij->i", cross(a - centroid, b - centroid), n_i) > 0
    first, second = np.where(ccw[:, None], a, b), np.where(ccw[:, None], b, a)
    at_first, at_second = angle(first - foot, u_src, v_src), angle(second - foot, u_src, v_src)
    width = _turn(at_second - at_first)
    lo = np.where(exit_, _turn(at_first - normal + math.pi) - math.pi, 0.0)
    hi = np.where(exit_, lo + width, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tan_edge = np.where(s > 0, s / h_src, 0.0)
    # Unfolding keeps a direction's angle to the edge: the gain is the edge's angle in dst's
    # frame less its angle in src's.
    unfold = angle(along, u[dst], v[dst]) - angle(along, u_src, v_src)
    n = faces.n
    order = stable_order(src.astype(np.int64) * n + dst)
    # The span of an unstable face: its entry sectors are contiguous, so it runs from the
    # sector no other one ends at, over their total width.
    in_start, in_width = _turn(at_second), _turn(at_first - at_second)
    span_start, span_width = _spans(n, src, entry, in_start, in_width)
    seg = np.linalg.norm(a + (np.einsum("ij,ij->i", foot - a, d) / np.einsum("ij,ij->i", d, d)).clip(0.0, 1.0)[:, None]
                         * d - foot, axis=1)
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    # Nearest segment; where two tie (the nearest point is their corner), the one whose line
    # the foot lies farther beyond.
    first_row = first_least(src, n, np.round(seg / (1e-12 * faces.size)), s)
    nearest = np.where(stable, -1, rank[first_row])
    return Tips(src=src[order], dst=dst[order], exit=exit_[order], lo=lo[order], hi=hi[order],
                tan_edge=tan_edge[order], normal=normal[order], entry=entry[order],
                in_start=np.where(entry, in_start, 0.0)[order], in_width=np.where(entry, in_width, 0.0)[order],
                tan_edge_in=np.where(entry, -s / h_src, 0.0)[order], span_start=span_start,
                span_width=span_width, nearest=nearest,
                unfold=_turn(unfold)[order], stable=stable.copy())


def _spans(n: int, src: np.ndarray, entry: np.ndarray, in_start: np.ndarray, in_width: np.ndarray) -> tuple:
    """(span_start, span_width) per face (``Tips``): of each face's entry sectors (rows
    src == f, entry) the one whose start is farthest from every sector's end (the first
    such row), and their total width; 0 where a face has none.  All faces at once."""
    rows = np.flatnonzero(entry)
    rows = rows[stable_order(src[rows])]  # by face, each face's rows ascending
    face = src[rows]
    count = np.bincount(face, minlength=n)
    first = np.cumsum(count) - count
    # Every (row, row of the same face) pair: the start's distance to the other's end.
    size = count[face]
    a = np.repeat(np.arange(len(rows)), size)
    b = first[face][a] + np.arange(len(a)) - np.repeat(np.cumsum(size) - size, size)
    ends = _turn(in_start[rows] + in_width[rows])
    gap = np.abs(_turn(in_start[rows][a] - ends[b] + math.pi) - math.pi)
    gap = np.minimum.reduceat(gap, np.cumsum(size) - size) if len(gap) else gap
    # The first row of largest gap per face.
    lead = first_least(face, n, -gap)[np.flatnonzero(count)]
    span_start, span_width = np.zeros(n), np.zeros(n)
    span_start[face[lead]] = in_start[rows[lead]]
    # Summed as ``ndarray.sum`` does (pairwise from 8 terms on: such faces one at a time).
    span_width[:] = np.bincount(face, in_width[rows], minlength=n)
    for f in np.flatnonzero(count >= 8).tolist():
        span_width[f] = in_width[rows[first[f]:first[f] + count[f]]].sum()
    return span_start, span_width


def _frame(normals):
    axis = np.where((np.abs(normals[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    u = cross(normals, axis)
    u /= np.linalg.norm(u, axis=1)[:, None]
    return u, cross(normals, u)


def _reach(t: Tips, tilt: float) -> np.ndarray:
    """(k,) beta_e: the largest angle from an edge's perpendicular at which the ray's
    exit lies within h tan(tilt)."""
    if tilt <= 0:
        return np.zeros(len(t.src))
    tan_tilt = math.tan(tilt) if tilt < math.pi / 2 else math.inf
    return np.arccos(np.clip(t.tan_edge / tan_tilt, 0.0, 1.0))


def tip_probability(t: Tips, tilt: float) -> np.ndarray:
    """(k,) P_tilt(src -> edge): the probability that one wobble at ``tilt`` (radians)
    first tips the part across each edge (meaningful for stable src faces)."""
    beta = _reach(t, tilt)
    p = np.maximum(np.minimum(t.hi, beta) - np.maximum(t.lo, -beta), 0.0) / TWO_PI
    return np.where(t.exit & (p > NEGLIGIBLE), p, 0.0)


def settled_landing(settle: np.ndarray):
    """One tip only: a part tipped onto face j lies on j when the table is flat again and
    rolls to ``settle[j]`` (``gaussmap.settle_map``)."""
    settle = np.asarray(settle)

    def landing(t: Tips, first: np.ndarray, tilts: np.ndarray) -> tuple:
        return np.arange(len(first)), settle[t.dst[first]], np.ones(len(first))

    return landing


def tilted_landing(settle: np.ndarray):
    """The quasi-static wobble (module docstring): after the first tip the part goes on
    tipping and rolling back as the tilt rises and falls, until it rests on a stable face
    with the table flat."""
    settle = np.asarray(settle)
    made = []  # (tips, its _QuasiStatic): a part's edge tables, built once for every call

    def landing(t: Tips, first: np.ndarray, tilts: np.ndarray) -> tuple:
        if not made or made[0] is not t:
            made[:] = t, _QuasiStatic(t, settle)
        return made[1].run(first, tilts)

    return landing


class _Items:
    """Arcs of downhill directions, one per item: the first tip it comes from, the face it
    is on, the arc (start in [0, 2 pi) in that face's frame, width at most a half-turn),
    the tilt at which it reached the face, tan(tau) = k / cos(psi - a) over the arc (k < 0:
    the wobble's own tilt), tan of the wobble's tilt ``top``, and the faces it passed in
    the current phase.

    Stored as three tables, so that taking or joining items is three array operations
    (a round of the wobble takes and joins its items many times, mostly a few dozen of
    them: the operations' fixed cost is what counts): ``f`` (5, m) floats, the rows start,
    width, k, a, top; ``i`` (2, m) ints, the rows origin, face; ``path`` (m, P), padded with
    -1 on the right.  The tables are C-ordered, so each row is a contiguous array."""

    __slots__ = ("f", "i", "path")

    def __init__(self, f, i, path):
        self.f, self.i, self.path = f, i, path

    @classmethod
    def of(cls, origin, face, start, width, k, a, top, path) -> "_Items":
        return cls(np.array([start, width, k, a, top], dtype=np.float64), np.array([origin, face], dtype=np.int64),
                   path)

    origin = property(lambda self: self.i[0])
    face = property(lambda self: self.i[1])
    start = property(lambda self: self.f[0])
    width = property(lambda self: self.f[1])
    k = property(lambda self: self.f[2])
    a = property(lambda self: self.f[3])
    top = property(lambda self: self.f[4])

    def __len__(self):
        return self.i.shape[1]

    def take(self, keep) -> "_Items":
        """The items ``keep`` (a mask or indices)."""
        keep = keep.nonzero()[0] if keep.dtype == bool else keep  # (1-d: flatnonzero without its wrappers)
        return _Items(self.f.take(keep, axis=1), self.i.take(keep, axis=1), self.path.take(keep, axis=0))

    @staticmethod
    def join(a: "_Items", b: "_Items") -> "_Items":
        """The items of a, then those of b (paths padded with -1 on the right; an empty
        group adds nothing, so it is left out)."""
        if not len(b):
            return a
        if not len(a):
            return b
        return _Items(np.concatenate([a.f, b.f], axis=1), np.concatenate([a.i, b.i], axis=1),
                      _stack_paths(a.path, b.path))


def _overlap(a, w, c, v):
    """The overlap of the arcs [a, a + w] and [c, c + v] (each at most a half-turn, so
    one arc at most): (its start, measured from a, and its width; 0 if none)."""
    d1, d2 = _turn(c - a), _turn(a - c)
    head = d1 < w
    rel = np.where(head, d1, 0.0)
    size = np.where(head, np.minimum(v, w - d1), np.where(d2 < v, np.minimum(w, v - d2), 0.0))
    return rel, np.maximum(size, 0.0)


def _half_circle(x, y):
    """The arc where x cos(psi) + y sin(psi) < 0: (start, width pi), empty (width 0) if
    x = y = 0."""
    return _turn(np.arctan2(y, x) + math.pi / 2), np.where(np.hypot(x, y) > 0, math.pi, 0.0)


#: Radians an edge's sector is widened by when looking for the items that may cross it
#: (far above the roundoff of the arcs cut from it).
_SECTOR_MARGIN = 1e-9
#: Faces with more edges than this are searched by bisection for the edges an item's arc
#: may meet (``_QuasiStatic._near_pairs``), others pair every item with every edge; and
#: the bisection's window is widened by this (radians; above the roundoff of f * 4 pi).
_FEW_EDGES = 16
_WINDOW_MARGIN = 1e-7


class _QuasiStatic:
    """The wobble at ``tilt`` after the first tips, for all of them at once, one event
    deeper per round.  On each face f with COM foot p (height h) and the direction psi:
    G = p + h tan(tau) d; an exit edge e (foot distance s, perpendicular phi) is reached
    along the ray at s / cos(psi - phi), an entry edge (the foot beyond its line) at
    |s| / cos(psi - phi').

    Rising: on reaching f at tau the part tips on at once where G is beyond the exit
    (h tan tau > exit distance), rolls back at once where G is short of the entry; else it
    rests until the tilt reaches the exit (if below the wobble's tilt: a new tau) or stays
    through the top.  Falling (from the top, tau going down): the same immediate moves on
    reaching a face; at rest, a stable face keeps the part, an unstable one is left over
    its entry edge when G gets back there (a new tau).  With tan tau = k / cos(psi - a),
    "G beyond/short of an edge" is a linear inequality in (cos psi, sin psi): a half-circle
    of directions, so every cut is an arc."""

    def __init__(self, t: Tips, settle: np.ndarray):
        n = len(t.stable)
        self.t, self.settle, self.stable = t, settle, np.asarray(t.stable)
        ex = np.flatnonzero(t.exit)
        en = np.flatnonzero(t.entry)
        # Per edge: its sector (start, width), the perpendicular towards its line, the
        # line distance over the height (tan of the edge's line angle), the face beyond
        # and the unfolding gain.
        self.edges = {
            "exit": (_turn(t.normal[ex] + t.lo[ex]), (t.hi - t.lo)[ex], t.normal[ex], t.tan_edge[ex],
                     t.dst[ex], t.unfold[ex], t.src[ex]),
            "entry": (t.in_start[en], t.in_width[en], t.normal[en] + math.pi, t.tan_edge_in[en], t.dst[en],
                      t.unfold[en], t.src[en]),
        }
        # The immediate moves on reaching a face, one table: exits (sign -1: G beyond),
        # entries (sign +1: G short of it) and, on an unstable face, the directions whose
        # ray misses it (sign 0: always), the complement of its span in two halves (arcs
        # are at most a half-turn): the part rolls over the edge nearest its COM foot,
        # where the flat table's flow would take it (an approximation: the quasi-static
        # rule takes the edge nearest G).
        miss = np.flatnonzero(~self.stable & (t.nearest >= 0))
        rest = TWO_PI - t.span_width[miss]
        end = _turn(t.span_start[miss] + t.span_width[miss])
        near = t.nearest[miss]
        blocks = [self.edges["exit"] + (np.full(len(ex), -1.0),), self.edges["entry"] + (np.full(len(en), 1.0),)]
        for off in (0.0, 0.5):
            blocks.append((_turn(end + off * rest), 0.5 * rest, np.zeros(len(miss)), np.zeros(len(miss)),
                           t.dst[near], t.unfold[near], miss, np.zeros(len(miss))))
        cols = [np.concatenate(c) for c in zip(*blocks)]
        order = np.argsort(cols[6], kind="stable")
        self.now = tuple(c[order] for c in cols)
        # Per kind of row: each face's first row and row count, and the sectors widened by
        # _SECTOR_MARGIN (``_pairs``), found once for every round; and the rows' floats as
        # one table, so that a round gathers a pair's in one operation (rows: sector start
        # and width, phi, tan_e, gain, sign, cos phi, sin phi), and the faces beyond.
        self.sectors, self._sorted, self.table = {}, {}, {}
        for key, cols in (("now", self.now), *self.edges.items()):
            ptr = np.searchsorted(cols[6], np.arange(n + 1))
            self.sectors[key] = (ptr[:-1], np.diff(ptr), _turn(cols[0] - _SECTOR_MARGIN),
                                 cols[1] + 2 * _SECTOR_MARGIN)
            sign = cols[7] if key == "now" else np.zeros(len(cols[0]))
            self.table[key] = (np.array([cols[0], cols[1], cols[2], cols[3], cols[5], sign,
                                         np.cos(cols[2]), np.sin(cols[2])]), cols[4])

    def _pairs(self, items: _Items, key: str):
        """Every item against every edge of its face of one kind whose sector its arc meets
        (widened by ``_SECTOR_MARGIN``): (item index, edge row).  The others cannot move
        it: every arc a pair cuts lies inside the edge's sector, so their overlap with the
        item is exactly 0, and ``_cut`` leaves them out."""
        first, count, wide_start, wide_width = self.sectors[key]
        count = count[items.face]
        if len(count) and count.max() > _FEW_EDGES:
            item, row = self._near_pairs(items, key)
        else:
            item = np.arange(len(items)).repeat(count)
            row = np.arange(len(item)) + (first[items.face] - (count.cumsum() - count)).repeat(count)
        c, v = wide_start[row], wide_width[row]
        a, w = items.start[item], items.width[item]
        meet = (_turn(c - a) < w) | (_turn(a - c) < v)
        return item[meet], row[meet]

    def _near_pairs(self, items: _Items, key: str):
        """``_pairs``' candidates on faces with many edges (a turned part's end faces have
        hundreds): per item only the edges whose widened sector starts in (a - V, a + w)
        around its arc [a, a + w], V the widest sector of its face, found by bisection in
        each face's sectors sorted by start (twice round the circle, so that the window is
        one run); every pair whose sectors meet is among them.  In (item, row) order, as
        ``_pairs`` lists every pair."""
        if key not in self._sorted:
            first, count, wide_start, wide_width = self.sectors[key]
            face = np.repeat(np.arange(len(count)), count)
            # Face f's sectors at f * 4 pi + start, once more at + 2 pi: ascending per face,
            # the faces' runs apart (a start np.mod rounded up to 2 pi counts as 0).
            start = np.where(wide_start >= TWO_PI, wide_start - TWO_PI, wide_start)
            keys = np.concatenate([face * 2 * TWO_PI + start, face * 2 * TWO_PI + start + TWO_PI])
            order = np.argsort(keys, kind="stable")
            widest = np.zeros(len(count))
            np.maximum.at(widest, face, wide_width)
            self._sorted[key] = (keys[order], np.concatenate([np.arange(len(face))] * 2)[order], widest, face)
        keys, rows, widest, row_face = self._sorted[key]
        first, count = self.sectors[key][:2]
        f, a, w = items.face, items.start, items.width
        span = widest[f] + w + 2 * _WINDOW_MARGIN
        whole = span >= TWO_PI  # the window goes round: every edge of the face
        low = f * 2 * TWO_PI + _turn(a - widest[f]) - _WINDOW_MARGIN
        lo = keys.searchsorted(low, side="left")
        hi = np.where(whole, lo, keys.searchsorted(low + span, side="right"))
        lo = np.where(whole, 0, lo)
        size = np.where(whole, count[f], hi - lo)
        item = np.arange(len(items)).repeat(size)
        at = np.arange(len(item)) - (size.cumsum() - size).repeat(size)
        row = np.where(whole[item], first[f][item] + at, rows[np.minimum(lo[item] + at, len(rows) - 1)])
        mine = row_face[row] == f[item]  # (a window's margin can reach a neighbouring face's run)
        order = stable_order(item[mine] * len(row_face) + row[mine])
        return item[mine][order], row[mine][order]

    def _cut(self, items: _Items, item, mine, c, v, dst, gain, k, a) -> tuple:
        """Cut the items' arcs by per-pair arcs [c, c + v] (disjoint for one item; ``mine``:
        the pairs' items' float table, ``items.f.take(item, axis=1)``): the pieces crossing
        into dst (reaching it at tan tau = k / cos(psi - a) in the current frame) and the
        pieces left over."""
        rel, size = _overlap(mine[0], mine[1], c, v)
        moves = (size > NEGLIGIBLE).nonzero()[0]
        start, rel, size, gain, k, a, top = np.array([mine[0], rel, size, gain, k, a, mine[4]]).take(moves, axis=1)
        item, dst = item[moves], dst[moves]
        ints = items.i.take(item, axis=1)
        crossed = _Items(np.array([_turn(start + rel + gain), size, k, _turn(a + gain), top]),
                         np.array([ints[0], dst]),
                         np.concatenate([items.path.take(item, axis=0), ints[1][:, None]], axis=1))
        # Per item the gaps between its pieces in order along its arc, from 0 to its width:
        # item i's count_i + 1 gaps come after those of the items before it, so the p-th
        # piece (sorted) ends gap p + item[p] and starts the next one.
        order = np.lexsort((rel, item))
        item, rel, size = item[order], rel[order], size[order]
        owner = np.arange(len(items)).repeat(np.bincount(item, minlength=len(items)) + 1)
        at = np.arange(len(item)) + item
        g0, g1 = np.zeros(len(owner)), items.width[owner]
        g0[at + 1] = rel + size
        g1[at] = rel
        gap = g1 - g0
        keep = (gap > NEGLIGIBLE).nonzero()[0]
        o = owner[keep]
        f = items.f.take(o, axis=1)
        f[0] = _turn(f[0] + g0[keep])
        f[1] = gap[keep]
        return crossed, _Items(f, items.i.take(o, axis=1), items.path.take(o, axis=0))

    def _at_once(self, items: _Items) -> tuple:
        """Immediate moves on reaching a face (items with a tilt function): across exit
        edges G is beyond, entry edges G is short of, and where the ray misses the face."""
        item, row = self._pairs(items, "now")
        floats, dst = self.table["now"]
        c, v, _, te, gain, sg, cos_phi, sin_phi = floats.take(row, axis=1)
        mine = items.f.take(item, axis=1)
        k, a = mine[2], mine[3]
        # h tan(tau) vs the edge distance along psi, both over h:
        #   k cos(psi - phi) > tan_e cos(psi - a)   (G beyond an exit)
        #   k cos(psi - phi) < tan_e cos(psi - a)   (G short of an entry)
        x = sg * (k * cos_phi - te * np.cos(a))
        y = sg * (k * sin_phi - te * np.sin(a))
        hs, hw = _half_circle(x, y)
        always = sg == 0
        hs, hw = np.where(always, c, hs), np.where(always, v, hw)
        rel, size = _overlap(c, v, hs, hw)
        return self._cut(items, item, mine, _turn(c + rel), size, dst[row], gain, k, a)

    def _rising_rest(self, items: _Items) -> tuple:
        """At rest while the tilt rises to the top: tips across the exits the ray reaches
        within h tan(top), at tan tau = tan_e / cos(psi - phi)."""
        item, row = self._pairs(items, "exit")
        floats, dst = self.table["exit"]
        c, v, phi, tan_e, gain = floats.take(row, axis=1)[:5]
        mine = items.f.take(item, axis=1)
        beta = np.arccos((tan_e / mine[4]).clip(0.0, 1.0))
        rel, size = _overlap(c, v, _turn(phi - beta), 2 * beta)
        return self._cut(items, item, mine, _turn(c + rel), size, dst[row], gain, tan_e, phi)

    def _falling_rest(self, items: _Items) -> tuple:
        """At rest while the tilt falls to 0, on unstable faces: rolls back across the
        entry edge when G gets back to it, at tan tau = tan_e / cos(psi - phi')."""
        item, row = self._pairs(items, "entry")
        floats, dst = self.table["entry"]
        c, v, phi, tan_e, gain = floats.take(row, axis=1)[:5]
        return self._cut(items, item, items.f.take(item, axis=1), c, v, dst[row], gain, tan_e, phi)

    def run(self, first: np.ndarray, tilts: np.ndarray) -> tuple:
        t = self.t
        top = np.where(tilts < math.pi / 2, np.tan(np.minimum(tilts, math.pi / 2 - 1e-12)), 1e300)
        beta = np.arccos(np.clip(t.tan_edge[first] / top, 0.0, 1.0))
        lo = np.maximum(t.lo[first], -beta)
        width = np.minimum(t.hi[first], beta) - lo
        total = width.copy()
        gain = t.unfold[first]
        items = _Items.of(np.arange(len(first)), t.dst[first], _turn(t.normal[first] + lo + gain), width,
                       t.tan_edge[first], _turn(t.normal[first] + gain), top, t.src[first][:, None])
        outs = []

        def emit(origin, face, w):
            outs.append((origin, face, w / total[origin]))

        falling = []
        for phase in ("rising", "falling"):
            rounds = 0
            while len(items):
                rounds += 1
                seen = (items.path == items.face[:, None]).any(axis=1)
                # (paths shorter than MAX_ROLL columns cannot hold MAX_ROLL tips)
                far = ~seen & ((items.path >= 0).sum(axis=1) >= MAX_ROLL) if items.path.shape[1] >= MAX_ROLL else None
                if far is not None and far.any():
                    rows = far.nonzero()[0]
                    if phase == "rising":
                        # Still rolling after MAX_ROLL tips: a part rolling down like a ball
                        # or a wheel on a path that has not closed yet; it stops on any face
                        # it has rolled onto, equally likely (as a closed loop would).
                        onto = np.column_stack([items.path[rows, 1:], items.face[rows]])
                        r, col = np.nonzero(onto >= 0)
                        size = (onto >= 0).sum(axis=1)
                        emit(items.origin[rows][r], self.settle[onto[r, col]], items.width[rows][r] / size[r])
                    else:
                        emit(items.origin[rows], self.settle[items.face[rows]], items.width[rows])
                    items = items.take(~far)
                    seen = seen[~far]
                if seen.any():
                    rows = seen.nonzero()[0]
                    if phase == "rising":
                        # Round a loop of faces (a part rolling like a wheel): it stops
                        # wherever the table's return finds it, each face of the loop equally
                        # likely, and settles flat from there.
                        begin = np.argmax(items.path[rows] == items.face[rows, None], axis=1)
                        # (paths are padded with -1 on the right)
                        loop = (np.arange(items.path.shape[1])[None, :] >= begin[:, None]) & (items.path[rows] >= 0)
                        r, col = np.nonzero(loop)
                        size = loop.sum(axis=1)
                        emit(items.origin[rows][r], self.settle[items.path[rows[r], col]], items.width[rows][r] / size[r])
                    else:  # roundoff on the way down: settle flat
                        emit(items.origin[rows], self.settle[items.face[rows]], items.width[rows])
                    items = items.take(~seen)
                if not len(items):  # (every item ended on a face it had passed)
                    break
                moving = items.k >= 0
                if moving.all():  # (as below, without copying the items)
                    crossed, rest = self._at_once(items)
                elif moving.any():
                    crossed, rest = self._at_once(items.take(moving))
                    rest = _Items.join(rest, items.take(~moving))
                else:  # (no immediate move to look for: all at rest)
                    crossed, rest = items.take(moving), items
                if phase == "rising":
                    tipped, top = self._rising_rest(rest) if len(rest) else (rest, rest)
                    falling.append(top)
                else:
                    done = self.stable[rest.face]
                    emit(rest.origin[done], rest.face[done], rest.width[done])
                    away = rest.take(~done)
                    tipped, missed = self._falling_rest(away) if len(away) else (away, away)
                    emit(missed.origin, self.settle[missed.face], missed.width)  # a ray missing the face
                items = _Items.join(crossed, tipped)
            if phase == "rising":
                # From the top, at rest (k < 0: the wobble's own tilt), a fresh path.
                tops = [x for x in falling if len(x)]
                if not tops:
                    break
                f = np.concatenate([x.f for x in tops], axis=1)
                f[2] = -1.0
                items = _Items(f, np.concatenate([x.i for x in tops], axis=1),
                               np.zeros((f.shape[1], 0), dtype=np.int64))
        if not outs:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0)
        origin, face, weight = (np.concatenate(z) for z in zip(*outs))
        # One entry per (first tip, face).
        key, inv = np.unique(origin * len(self.stable) + face, return_inverse=True)
        return key // len(self.stable), key % len(self.stable), np.bincount(inv.ravel(), weight)


def _stack_paths(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rows of two path arrays of possibly different lengths (padded with -1)."""
    out = np.full((len(a) + len(b), max(a.shape[1], b.shape[1])), -1, dtype=np.int64)
    out[:len(a), :a.shape[1]] = a
    out[len(a):, :b.shape[1]] = b
    return out


@dataclass(frozen=True, eq=False)
class Moves(ReadOnlyArrays):
    """What one wobble at ``tilt`` (radians) does from the stable faces: the part starting
    on ``src`` first tips onto ``tip`` and ends on the resting face ``face`` with
    probability ``p`` (rows (m,)); ``stay`` (n,) is the probability of no tip."""

    tilt: float
    src: np.ndarray
    tip: np.ndarray
    face: np.ndarray
    p: np.ndarray
    stay: np.ndarray


def moves(t: Tips, tilt: float, landing) -> Moves:
    """The first tips at ``tilt`` (radians) from every stable face, and where ``landing``
    takes them."""
    return moves_at(t, [tilt], landing)[0]


def moves_at(t: Tips, tilts, landing) -> list:
    """``moves`` at several tilts, the landings of all of them computed in one pass."""
    if not len(tilts):
        return []
    n = len(t.stable)
    stable_src = np.asarray(t.stable)[t.src]
    ps = [np.where(stable_src, tip_probability(t, tilt), 0.0) for tilt in tilts]
    firsts = [np.flatnonzero(p) for p in ps]
    first = np.concatenate(firsts)
    which = np.repeat(np.arange(len(tilts)), [len(f) for f in firsts])
    tip, face, weight = landing(t, first, np.asarray(tilts, dtype=float)[which])
    out = []
    for j, (tilt, p, f) in enumerate(zip(tilts, ps, firsts)):
        rows = which[tip] == j
        k = first[tip[rows]]
        out.append(Moves(tilt=tilt, src=t.src[k], tip=t.dst[k], face=face[rows], p=p[k] * weight[rows],
                         stay=np.maximum(1.0 - np.bincount(t.src[f], p[f], n), 0.0)))  # roundoff
    return out


#: Parts with at most this many faces get their kernels as dense arrays (faster).
DENSE_KERNEL = 400


def kernel_of(m: Moves, stable: np.ndarray, settle: np.ndarray):
    """The n x n row-stochastic wobble kernel of these moves: row i is the distribution of
    the resting face after one wobble from face i (a part put on an unstable face first
    rolls to ``settle[i]`` with the table flat, then wobbles): a dense array for up to
    DENSE_KERNEL faces, else CSR."""
    rest = np.flatnonzero(stable)
    return kernel_from(np.concatenate([m.src, rest]), np.concatenate([m.face, rest]),
                       np.concatenate([m.p, m.stay[rest]]), settle)


def stable_block(m: Moves, stable: np.ndarray) -> np.ndarray:
    """``kernel_of``'s dense kernel among the stable faces (``markov.Chain``'s block):
    its rows and columns of the stable faces in face order, the same sums in the same
    order, without the n x n array (which only the kernel's own users need)."""
    rest = np.flatnonzero(stable)
    at = np.zeros(len(stable), dtype=np.int64)
    at[rest] = np.arange(len(rest))
    size = len(rest)
    # (np.bincount adds in the order np.add.at would, into zeros: the same sums, quicker)
    return np.bincount(at[np.concatenate([m.src, rest])] * size + at[np.concatenate([m.face, rest])],
                       np.concatenate([m.p, m.stay[rest]]), size * size).reshape(size, size)


def kernel_from(rows, cols, vals, settle: np.ndarray):
    """The n x n kernel with entries (rows, cols) += vals on the stable faces, a face that
    is not stable taking the row of ``settle[face]`` (n = len(settle)): dense for up to
    DENSE_KERNEL faces, else CSR."""
    settle = np.asarray(settle)
    n = len(settle)
    if n <= DENSE_KERNEL:
        k = np.bincount(np.asarray(rows) * n + cols, vals, n * n).reshape(n, n)  # (as np.add.at into zeros)
        return k[settle]  # unstable faces: the row of the face they settle on
    k = csr_matrix((vals, (rows, cols)), shape=(n, n))
    k.sum_duplicates()
    return k[settle].tocsr()


def kernel(t: Tips, tilt: float, landing, settle: np.ndarray) -> np.ndarray:
    """The wobble kernel at ``tilt`` (radians) with this landing, as a dense array."""
    k = kernel_of(moves(t, tilt, landing), t.stable, settle)
    return k if isinstance(k, np.ndarray) else k.toarray()
