"""The part's symmetry group: the proper rotations about the centre of mass that map its
convex hull onto itself, as 3x3 matrices (mesh frame) and as permutations of the faces.

What the planner sees of a part is its hull and its centre of mass c, so a rotation R
about c that maps the hull onto itself maps every transition i -> j to R(i) -> R(j) with
the same angle: the two resting states are physically one *pose* (``poses.py``).  Mirror
symmetries (reflections, rotoreflections) are found too but kept apart: they relate a
pose to its mirror image, which differs for assembly.

Tolerance.  A map is a symmetry when it carries every face onto the plane of another
(a bijection of the faces) with every corner of the moved face within ``tol`` times the
part's size (its bounding-box diagonal) of that plane, measured from c.  Planes, not
corners, are compared: a hull is the intersection of its face planes, and a plane's
position is what float32 noise disturbs least (a corner between nearly coplanar faces
moves far more).  Since a rotation about c fixes c, the centre of mass is checked with
the same tolerance through the planes' distances from c.

Search.  Two well-shaped faces a, b, not parallel, with the fewest look-alikes (faces
at the same distance from c, of about the same area) fix a frame; every other pair
(a', b') at the same angle gives one candidate map, fitted to all faces (area-weighted
Kabsch on the normals) and checked as above.  Candidates already in the group found so
far, or in the orbit of one that failed, are skipped; each success is added with the
closure it generates, every new element checked the same way, so the result is always a
group (a generator whose closure fails the check is left out).  Finite groups of any
order come out: a 64-facet cylinder's 128, a cube's 24, a tetrahedron's 12.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import islice

import numpy as np
from scipy.spatial import cKDTree

from .frozen import ReadOnlyArrays
from .hull import Faces
from .vectors import cross, norms

#: Hulls of at most this many faces find a moved normal's nearest faces in the full
#: distance matrix (a few numpy calls) instead of a KD-tree (whose build and queries cost
#: more than the whole matrix for a small hull).
DENSE_FACES = 64

#: Candidate maps probed at once (``_Geometry.candidates``).
PROBE_BLOCK = 16

#: Default tolerance, relative to the part's bounding-box diagonal: a thousand times the
#: float32 rounding of a CAD mesh (about 1e-7), and far below anything a feeder could
#: tell apart (a centre of mass 1e-4 of the size off moves transition angles by ~0.01°).
DEFAULT_TOL = 1e-4


@dataclass(frozen=True, eq=False)
class Symmetry(ReadOnlyArrays):
    """A part's symmetry group.

    rotations:     (g, 3, 3) proper rotations (det +1) in the mesh frame, about the centre
                   of mass ``com``: a point x goes to R (x - com) + com.  rotations[0] is
                   the identity; the rest are sorted by their face permutation.
    perms:         (g, n) face permutations: rotation k carries face i onto face
                   perms[k, i] (R n_i = n_{perms[k, i]}, outward normals).
    mirror_matrix: (3, 3) one improper symmetry (det -1, a reflection or rotoreflection)
                   about ``com``, or None if the part has none (it is chiral).
    mirror_perm:   (n,) its face permutation, or None.  The improper symmetries are
                   exactly mirror o rotation for the rotations above.
    com:           (3,) the centre of mass the maps fix.
    tol:           the tolerance they were found with (relative to the part's size).
    """

    rotations: np.ndarray
    perms: np.ndarray
    mirror_matrix: np.ndarray | None
    mirror_perm: np.ndarray | None
    com: np.ndarray
    tol: float

    @property
    def order(self) -> int:
        return len(self.perms)

    @property
    def mirror(self) -> bool:
        return self.mirror_perm is not None


def symmetry_group(faces: Faces, com, tol: float = DEFAULT_TOL) -> Symmetry:
    """The rotations about ``com`` mapping the hull of ``faces`` onto itself, and one
    mirror symmetry if any (see the module docstring; ``tol`` relative to the size)."""
    geo = _Geometry(faces, np.asarray(com, dtype=np.float64), tol)
    a, b = geo.frame_faces()
    pairs = geo.candidate_pairs(a, b)
    group = _Group(geo, a, b)
    failed: set = set()
    for pair, guess in geo.candidates(a, b, pairs, True, lambda p: p in group.pairs or p in failed):
        found = None if guess is None else geo.verify(guess, proper=True)
        if found is None or not group.extend(*found):
            failed |= group.orbit(pair)
        elif failed:
            failed = set().union(*(group.orbit(p) for p in failed))
    mirror = None
    tried: set = set()
    for pair, guess in geo.candidates(a, b, pairs, False, tried.__contains__):
        mirror = None if guess is None else geo.verify(guess, proper=False)
        if mirror is not None:
            break
        tried |= group.orbit(pair)
    rotations, perms = group.sorted()
    return Symmetry(rotations=rotations, perms=perms,
                    mirror_matrix=None if mirror is None else mirror[0],
                    mirror_perm=None if mirror is None else mirror[1],
                    com=geo.com.copy(), tol=float(tol))


class _Geometry:
    """The hull relative to the centre of mass, and the check of a candidate map."""

    def __init__(self, faces: Faces, com: np.ndarray, tol: float):
        self.n = faces.n
        self.com = com
        self.normals = faces.normals
        self.areas = faces.areas
        self.length = tol * faces.size  # the distance tolerance
        self.height = -(faces.normals @ com + faces.offsets)
        # reach_i: the farthest corner of face i from c; spread_i: from the foot of c on the
        # face's plane (what a normal's error, turning the plane about that foot, moves).
        starts = np.concatenate([[0], np.cumsum([len(p) for p in faces.polygons])[:-1]])
        corners = np.vstack(faces.polygons) - com
        face_of = np.repeat(np.arange(self.n), [len(p) for p in faces.polygons])
        self.reach = np.maximum.reduceat(norms(corners), starts)
        tangent = corners - self.height[face_of, None] * self.normals[face_of]
        self.spread = np.maximum.reduceat(norms(tangent), starts)
        # ``misfit``'s per-face factors for every face as the row i (assign's (n, k) tables)
        self._h_col, self._abs_h_col, self._spread_col = (x[:, None] for x in (self.height, np.abs(self.height),
                                                                               self.spread))
        self.tree = cKDTree(self.normals) if self.n > DENSE_FACES else None
        self._normals_t = self.normals.T[:, None, :]  # (3, 1, n): ``nearest``'s coordinates
        self.weighted = (self.normals * self.areas[:, None]).T  # Kabsch's area-weighted normals
        self.rows = np.arange(self.n)
        self.probe = np.argsort(-self.areas, kind="stable")[:8]
        order = np.argsort(self.height, kind="stable")
        self._by_height, self._sorted_h = order, self.height[order]
        self._checked: dict = {}  # permutation bytes -> (map, error): ``checked``
        self._frames: tuple = (None, None)  # (a, b, pairs), their frames: ``frame_maps``

    def look_alikes(self, i: int) -> np.ndarray:
        """Faces that could be face i's image: the same distance from c, about the same
        area (a loose test, for pruning only: areas of slivers are noisy)."""
        lo = np.searchsorted(self._sorted_h, self.height[i] - self.length, side="left")
        hi = np.searchsorted(self._sorted_h, self.height[i] + self.length, side="right")
        cand = self._by_height[lo:hi]
        big = np.maximum(self.areas[cand], self.areas[i])
        close = np.abs(self.areas[cand] - self.areas[i]) <= 0.2 * big + self.length ** 2
        return np.sort(cand[close])

    def frame_faces(self) -> tuple:
        """Faces a, b fixing a frame: among faces of at least a twentieth of the largest
        area, the fewest faces at the same distance from c (then the largest area); b at
        least 30° from a."""
        decent = np.flatnonzero(self.areas >= 0.05 * self.areas.max())
        h = self.height[decent]
        count = (np.searchsorted(self._sorted_h, h + self.length, side="right")
                 - np.searchsorted(self._sorted_h, h - self.length, side="left"))
        ranked = decent[np.lexsort((decent, -self.areas[decent], count))]
        a = int(ranked[0])
        sines = norms(cross(self.normals, self.normals[a]))
        wide = ranked[sines[ranked] >= 0.5]
        if len(wide):
            return a, int(wide[0])
        return a, int(np.argmax(sines))  # a flat part: the steepest face there is

    def candidate_pairs(self, a: int, b: int) -> list:
        """Pairs (a', b') of look-alikes of a and b at the same angle as a and b, the
        closest matches first (heights and angle), so that near the tolerance the
        group is grown from its best-fitting elements."""
        cos = float(self.normals[a] @ self.normals[b])
        slack = 4 * self.length * (1 / self.reach[a] + 1 / self.reach[b]) + 1e-9
        la, lb = self.look_alikes(a), self.look_alikes(b)
        off = np.abs(self.normals[la] @ self.normals[lb].T - cos)
        ia, ib = np.nonzero((off <= slack) & (la[:, None] != lb[None, :]))
        misfit = (np.abs(self.height[la[ia]] - self.height[a]) + np.abs(self.height[lb[ib]] - self.height[b])
                  + min(self.reach[a], self.reach[b]) * off[ia, ib])
        order = np.lexsort((lb[ib], la[ia], misfit))
        return list(zip(la[ia[order]].tolist(), lb[ib[order]].tolist()))

    def frame_maps(self, a: int, b: int, pairs: list, proper: bool) -> np.ndarray:
        """(m, 3, 3): for each pair (a2, b2), the orthogonal map taking the normals of a, b
        to those of a2, b2 (exactly for a, in the plane of the two for b), of determinant
        +1 or -1.  (The frames are made once for both signs: the rotations' search and
        the mirror's ask for the same pairs.)"""
        key = (a, b, tuple(pairs))
        if self._frames[0] != key:
            x = np.array([a] + [p for p, _ in pairs], dtype=np.int64)
            y = np.array([b] + [q for _, q in pairs], dtype=np.int64)
            e1, ny = self.normals[x], self.normals[y]
            # Dot products as stacked matmuls: the arithmetic of the 1-D @ (and norm) per pair.
            e2 = ny - (ny[:, None, :] @ e1[:, :, None])[:, 0] * e1
            e2 /= np.sqrt(e2[:, None, :] @ e2[:, :, None])[:, 0]
            self._frames = key, np.stack([e1, e2, cross(e1, e2)], axis=2)
        frames = self._frames[1]
        if not proper:
            frames = frames.copy()
            frames[1:, :, 2] *= -1
        return frames[1:] @ frames[0].T

    def probe_fits(self, guesses: np.ndarray) -> np.ndarray:
        """For each map (m, 3, 3), whether it sends every one of the largest faces within
        ten tolerances of some face: most wrong candidates already fail this."""
        moved = (self.normals[self.probe] @ guesses.swapaxes(-1, -2)).reshape(-1, 3)
        dist, idx = self.nearest(moved, 1)
        cost = self.misfit(np.tile(self.probe, len(guesses)), idx[:, 0], dist[:, 0])
        return ~(cost.reshape(len(guesses), -1) > 10 * self.length).any(axis=1)

    def candidates(self, a: int, b: int, pairs: list, proper: bool, skip):
        """(pair, guess) for each of ``pairs`` not ``skip``ped when its turn comes (the
        predicate is asked then, so it may change as the caller learns): guess is the
        frame map of a, b onto the pair, or None if it fails the probe.  Probes run on
        blocks of pairs at once (a pair skipped later was probed in vain, nothing more)."""
        maps = self.frame_maps(a, b, pairs, proper)
        fits: dict = {}
        for k, pair in enumerate(pairs):
            if skip(pair):
                continue
            if k not in fits:
                block = list(islice((j for j in range(k, len(pairs)) if not skip(pairs[j])), PROBE_BLOCK))
                fits.update(zip(block, self.probe_fits(maps[block]).tolist()))
            yield pair, (maps[k] if fits[k] else None)

    def fit(self, perms: np.ndarray, proper: bool = True) -> np.ndarray:
        """For each permutation (rows of ``perms``, or one), the orthogonal map of the
        given determinant sign closest to taking every normal n_i to n_perm[i], weighted
        by area (Kabsch)."""
        h = self.weighted @ self.normals[perms]
        u, _, vt = np.linalg.svd(h)
        v, ut = vt.swapaxes(-1, -2), u.swapaxes(-1, -2)  # (the methods: numpy's wrappers cost as much)
        flip = np.ones(h.shape[:-2] + (3,))  # diag(1, 1, d)
        flip[..., 2] = np.sign(np.linalg.det(v @ ut)) * (1 if proper else -1)
        return (v * flip[..., None, :]) @ ut

    def checked(self, keys: list, perms: list) -> tuple:
        """(maps, errors): ``fit`` and ``error`` of the proper rotations for permutations
        ``perms`` (their bytes ``keys``), each fitted once per search: the closure of a
        generator that failed is met again with the next candidate (a cube-shaped hull
        whose centre of mass allows only four rotations tries the 24-element closure four
        times).  A map comes out with the same bits in any batch."""
        todo = [i for i, key in enumerate(keys) if key not in self._checked]
        if todo:
            batch = np.array([perms[i] for i in todo])
            rots = self.fit(batch)
            self._checked.update(zip((keys[i] for i in todo), zip(rots, self.error(rots, batch))))
        found = [self._checked[key] for key in keys]
        return [r for r, _ in found], np.array([e for _, e in found])

    def failed(self, key: bytes) -> bool:
        """Whether the permutation with these bytes was ``checked`` and is no symmetry."""
        return key in self._checked and self._checked[key][1] > self.length

    def error(self, rots: np.ndarray, perms: np.ndarray) -> np.ndarray:
        """For each map and permutation (or one of each), the largest ``misfit`` of a
        moved face to its image's plane, in the mesh's units."""
        off = self.normals @ rots.swapaxes(-1, -2) - self.normals[perms]
        gap = norms(off)
        return self.misfit(self.rows, perms, gap).max(axis=-1)

    def misfit(self, i, j, gap):
        """A bound on the distance from any corner of face i (i None: every face, as a
        column; ``rows``: every face, as a row), moved by R, to the plane of face j, where
        gap = |R n_i - n_j|: a corner is c + h_i n_i + t (t in the plane, |t| <=
        spread_i), so its distance is |h_i - h_j - h_i gap^2 / 2 + (n_j - R n_i) . R t|.
        (The farthest corner times the gap would reject a small face near an axis whose
        merged triangles differ a little from its image's: a capsule's pole cap.)"""
        if i is None:  # every face, as a column: its factors gathered once (__init__)
            h, abs_h, spread = self._h_col, self._abs_h_col, self._spread_col
        elif i is self.rows:  # every face, in order
            h, abs_h, spread = self.height, self._abs_h_col[:, 0], self.spread
        else:
            h = self.height[i]  # i, j and gap broadcast together
            abs_h, spread = np.abs(h), self.spread[i]
        return np.abs(h - self.height[j]) + abs_h * gap ** 2 / 2 + spread * gap

    def nearest(self, moved: np.ndarray, k: int) -> tuple:
        """(dist, idx), each (m, k): the k faces whose normals are nearest to each of the
        m ``moved`` normals, nearest first."""
        if self.tree is None:
            # The three coordinates' differences in one (3, m, n) array, squared and summed
            # as the tree sums them, in its order.
            d = moved.T[:, :, None] - self._normals_t
            sq = d * d
            dist = np.sqrt(sq[0] + sq[1] + sq[2])
            # The distances at those faces are the row's smallest values, in order.
            if k == 1:
                return dist.min(axis=1)[:, None], dist.argmin(axis=1)[:, None]  # the first nearest, as a stable sort's
            idx = dist.argsort(axis=1, kind="stable")[:, :k]
            dist.sort(axis=1)
            return dist[:, :k], idx
        dist, idx = self.tree.query(moved, k=k)
        return dist.reshape(len(moved), k), idx.reshape(len(moved), k)

    def verify(self, guess: np.ndarray, proper: bool):
        """(map, permutation) if the map ``guess`` (of determinant +1 if ``proper``, else
        -1) is, once fitted, a symmetry; else None."""
        # Assign (each face's image: of its nearest faces, the one of least misfit), fit,
        # and assign again with the fitted map.
        moved = self.normals @ guess.T
        perm, dist, idx = self.assign(moved, self.rows)
        if np.bincount(perm, minlength=self.n).max() != 1:  # not a permutation
            return None
        # A rotation's fit and error are taken from ``checked`` when it had the permutation
        # (the same bits: a closure that failed checked the candidates met after it).
        known = self._checked.get(perm.tobytes()) if proper else None
        rot = self.fit(perm, proper) if known is None else known[0]
        new = self.reassign(rot, moved, dist, idx)
        if not (new == perm).all():  # (both (n,))
            if np.bincount(new, minlength=self.n).max() != 1:
                return None
            perm = new
            known = self._checked.get(perm.tobytes()) if proper else None
            rot = self.fit(perm, proper) if known is None else known[0]
        if (self.error(rot, perm) if known is None else known[1]) > self.length:
            return None
        return rot, perm.astype(np.int64)

    def assign(self, moved: np.ndarray, rows: np.ndarray) -> tuple:
        """(image, dist, idx) of the faces ``rows`` whose normals the map moved to
        ``moved``: of the k = min(4, n) faces nearest to each (dist, idx, as ``nearest``),
        the one of least misfit."""
        dist, idx = self.nearest(moved, min(4, self.n))
        every = rows is self.rows
        cost = self.misfit(None if every else rows[:, None], idx, dist)
        return idx[self.rows if every else np.arange(len(rows)), cost.argmin(axis=1)], dist, idx

    def reassign(self, rot: np.ndarray, moved: np.ndarray, dist: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """``verify``'s assignment under the map ``rot``: per face i, of the k faces whose
        normals are nearest to R n_i, the one of least misfit, given the k nearest faces
        (dist, idx) of the normals ``moved`` by a map close to R.

        The nearest-face search is not run again for a face whose answer it cannot change:
        R n_i lies within s = |R n_i - moved_i| of moved_i, so every face outside the k
        found is at least f = dist_k - s from it and misfits at least |h_i| f^2 / 2 +
        spread_i f; if the least misfit among the k is below that, below every other of
        the k, and its face nearer than f (so still among the k nearest), the search would
        choose it again.  Margins of 1e-9 (relative) leave rounding no say; faces without
        them are searched again (all of them for a hull small enough to search densely,
        where the checks cost as much as the search)."""
        now = self.normals @ rot.T
        if self.tree is None:
            return self.assign(now, self.rows)[0]
        k = idx.shape[1]
        shift = norms(now - moved)
        images = self.normals[idx]
        gap = norms(now[:, None, :] - images)
        cost = self.misfit(None, idx, gap)
        pick = cost.argmin(axis=1)
        least = cost[self.rows, pick]
        runner_up = np.where(np.arange(k) == pick[:, None], np.inf, cost).min(axis=1)
        far = np.maximum(dist[:, -1] - shift, 0.0) if k < self.n else np.full(self.n, np.inf)
        h = np.abs(self.height)
        floor = h * far ** 2 / 2 + self.spread * far
        eps = 1e-9 * (h + self.spread + self.length)
        sure = (gap[self.rows, pick] < far - 1e-9) & (runner_up > least + eps) & (floor > least + eps)
        new = idx[self.rows, pick]
        redo = np.flatnonzero(~sure)
        if len(redo):
            new[redo] = self.assign(now[redo], redo)[0]
        return new


#: The name tests/test_fixed_cost_paths.py checks the row lengths by (now ``vectors.norms``).
_row_norms = norms


class _Group:
    """A group of symmetries built from generators, indexed by where it sends faces a, b
    (a rotation is fixed by the images of two non-parallel faces)."""

    def __init__(self, geo: _Geometry, a: int, b: int):
        self.geo, self.a, self.b = geo, a, b
        identity = np.arange(geo.n, dtype=np.int64)
        self.perms = {identity.tobytes(): identity}
        self.rotations = {identity.tobytes(): np.eye(3)}
        self.gens: list = []
        self.pairs = {(a, b)}

    def orbit(self, pair: tuple) -> set:
        """The pairs (g(a'), g(b')) over the group's elements g."""
        return {(int(p[pair[0]]), int(p[pair[1]])) for p in self.perms.values()}

    def extend(self, rot: np.ndarray, perm: np.ndarray) -> bool:
        """Add a generator and close the group under composition, then fit and check
        every new element at once; False, and no change, if one fails or the closure is
        larger than a rotation group of the hull can be."""
        geo = self.geo
        limit = max(2 * geo.n, 60)  # a cyclic/dihedral group's axis has at most n faces about it; 60: icosahedral
        gens = self.gens + [perm.astype(np.int64)]
        found = dict(self.perms)
        queue = list(found.values())
        while queue:
            x = queue.pop()
            for s in gens:
                y = s[x]
                key = y.tobytes()
                if key not in found:
                    if len(found) >= limit or geo.failed(key):  # either way the closure fails
                        return False
                    found[key] = y
                    queue.append(y)
        new = [k for k in found if k not in self.perms]
        if not new:  # already an element: the fit moved the candidate onto an element's pair
            return True
        rots, errors = geo.checked(new, [found[k] for k in new])
        if (errors > geo.length).any():
            return False
        self.perms, self.gens = found, gens
        self.rotations.update(zip(new, rots))
        self.pairs = {(int(p[self.a]), int(p[self.b])) for p in found.values()}
        return True

    def sorted(self) -> tuple:
        """(rotations, perms) with the identity first, then by permutation."""
        keys = list(self.perms)
        table = np.array([self.perms[k] for k in keys], dtype=np.int64).reshape(len(keys), self.geo.n)
        # Distinct permutations are ordered by their first columns that tell them apart
        # (the images of two faces fix a rotation, so few): sort by those alone.
        width = 1
        while True:
            order = np.lexsort(table[:, :width].T[::-1])
            head = table[order, :width]
            if width >= self.geo.n or np.all(np.any(head[1:] != head[:-1], axis=1)):
                break
            width *= 2
        keys = [keys[i] for i in order]
        rotations = np.array([self.rotations[k] for k in keys]).reshape(-1, 3, 3)
        perms = np.array([self.perms[k] for k in keys], dtype=np.int64).reshape(-1, self.geo.n)
        return rotations, perms


def rotation_axes(rotations: np.ndarray) -> list:
    """The axes of a rotation group (matrices, the identity among them): [(unit axis,
    fold)], an axis being k-fold when the group turns about it by multiples of 360°/k.
    Axes point into the half-space where their first non-zero component is positive;
    sorted by fold (highest first), then by axis."""
    axes: list = []
    for r in np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3):
        if np.allclose(r, np.eye(3), atol=1e-6):
            continue
        w, v = np.linalg.eig(r)
        axis = np.real(v[:, np.argmin(np.abs(w - 1))])
        axis /= np.linalg.norm(axis)
        first = axis[np.flatnonzero(np.abs(axis) > 1e-6)[0]]
        axis *= np.sign(first)
        for entry in axes:
            if np.linalg.norm(entry[0] - axis) < 1e-4:
                entry[1] += 1
                break
        else:
            axes.append([axis, 2])  # this rotation and the identity
    return sorted(((a, k) for a, k in axes), key=lambda e: (-e[1], *(-e[0]).round(6)))
