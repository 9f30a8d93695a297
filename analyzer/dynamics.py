"""The dynamic tipping model: a part that tips over an edge *falls* onto the next face, and
the energy of that fall can carry it over further edges (docs/theory.md, "The dynamic
model").  Pure functions over numpy arrays, vectorised over many "particles" (one per
start face and downhill direction).

Conventions.  The body frame is the mesh's coordinates.  Resting on face f with the table
tilted by phi (radians) towards the in-plane unit direction D (downhill, D . n_f = 0), the
weight direction in the body frame is G = cos(phi) n_f + sin(phi) D, n_f the outward
normal (it points into the table).  Energies are per unit weight m*g, so they are lengths.
Directed edge d is the transition src[d] -> dst[d], in the order of
``angles.transition_angles`` (sorted by (src, dst)).

Motions are rotations about one hull edge at a time (it stays on the table: infinite
friction).  The unit twist xi_d turns the part from src[d] towards dst[d] about d's line;
the kinetic-energy metric is <xi, xi'> = w . J w' + v . v' (angular velocity w, velocity
v of the centre of mass, J the central inertia per unit mass), I_d = <xi_d, xi_d>.  With
G held fixed (a fall is fast next to the table's motion), the events are:

* tip from rest over d: the part falls onto dst[d] with kinetic energy V_d(0) - V_d(beta_d)
  (V_d(psi) the height of the centre of mass after turning by psi about d, beta_d the
  angle between the two faces' normals);
* impact on landing, plastic with angular momentum about the new pivot edge conserved:
  the new pivot is the landing face's edge d' that keeps the most kinetic energy, i.e.
  the largest <xi_in, xi_d'>^2 / I_d' with <xi_in, xi_d'> > 0, and the new rate is
  restitution * <xi_in, xi_d'> / I_d' times the old (Housner's rocking block, generalised);
* the part goes over d' if its kinetic energy exceeds the barrier
  max_psi V_d'(psi) - V_d'(0); otherwise it rocks back onto its face and impacts again
  (its energy unchanged by the swing out and back);
* once the energy is spent it rests, unless the weight line meets the face plane outside
  the face: then it tips from rest over the edge with the largest angular acceleration;
* a part that turns a full turn at one tilt without resting rolls away down the table:
  where it ends is not modelled (it may end on any resting face).

Not modelled: a fall during which the table would have to pull on the part (``lifts_off``
tells when: the part flies for a while; validation/README.md shows where that matters).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .digraph import unique_keys
from .hull import Faces

HALF_PI = np.pi / 2

#: Default coefficient of restitution: the post-impact rate relative to the rate that
#: conserves angular momentum about the new pivot (1 = Housner's plastic impact; 0 = the
#: part stops where it lands).  1: MuJoCo in analyzer.simulate's settings reproduces
#: Housner's rocking block within 0.8 %, and the one-tip transitions agree with it best at
#: 1 (docs/theory.md, "Restitution"; validation/README.md).
RESTITUTION = 1.0

#: A part that turns more than this (radians) at one tilt without coming to rest rolls
#: away down the table: where it ends is not modelled (every resting face).
TUMBLE_TURN = 2 * np.pi
#: Tips at one tilt after which the part counts as rolling away (guards tiny dihedrals).
MAX_TIPS = 256
#: Tilts closer than this (radians) are one tilt for TUMBLE_TURN.
SAME_TILT = 1e-9
#: Energies below this fraction of the part's size (per unit weight) are spent.
ENERGY_TOL = 1e-9
#: Arrays of visited faces ``rise`` holds before it drops those of rows that stopped.
VISITS_HELD = 1000

_FNV = np.uint64(0x100000001B3)


@dataclass(frozen=True, eq=False)
class RigidPart:
    """A convex part's geometry and mass properties, per face and per directed edge.

    normals, height, foot: per face, outward normal, COM height above the face plane (>= 0)
        and the COM's foot on it.
    src, dst:  per directed edge; ``first`` (n+1,): edges out of face f are first[f]:first[f+1].
    ends:      (k, 2, 3) the edge's end points.
    outward:   edge's outward unit normal in src's plane; ``dist`` the foot's distance to the
               edge's line, positive inside.
    beta, rot: angle between the faces' normals and the rotation (body frame) taking n_src
               to n_dst about the edge (it carries G and D from src to dst).
    wc, wa, wb: V_d(psi) = -G . (wc + cos(psi) wa + sin(psi) wb).
    w:         (k, 3, 3) the rows wa, wb, wc of every edge (one gather for all three).
    inertia:   I_d, moment of inertia per unit mass about the edge's line.
    pivot, keep: per incoming motion m (m < k: falling over edge m onto dst[m]; m >= k:
               rocking back from edge m - k onto src[m - k]), the new pivot edge (-1 if
               none lifts) and the fraction of kinetic energy kept.
    lossy:     every keep <= 1 (no impact adds energy; only rounding could break it).
    """

    normals: np.ndarray
    height: np.ndarray
    foot: np.ndarray
    src: np.ndarray
    dst: np.ndarray
    first: np.ndarray
    ends: np.ndarray
    outward: np.ndarray
    dist: np.ndarray
    beta: np.ndarray
    cos_beta: np.ndarray
    sin_beta: np.ndarray
    rot: np.ndarray
    wc: np.ndarray
    wa: np.ndarray
    wb: np.ndarray
    w: np.ndarray
    inertia: np.ndarray
    pivot: np.ndarray
    keep: np.ndarray
    lossy: bool
    restitution: float
    size: float
    tol: float

    @property
    def n(self) -> int:
        return len(self.height)

    @property
    def k(self) -> int:
        return len(self.src)


def rigid_part(faces: Faces, com, gyration, restitution: float = RESTITUTION, stable_tol: float = 1e-9) -> RigidPart:
    """The dynamic model's data for a part: hull ``faces``, centre of mass ``com`` and
    central inertia per unit mass ``gyration`` (3 x 3, mesh units squared)."""
    if not (0.0 <= restitution <= 1.0):
        raise ValueError(f"restitution must be in [0, 1], got {restitution!r}")
    c = np.asarray(com, dtype=np.float64)
    J = np.asarray(gyration, dtype=np.float64)
    normals = faces.normals
    height = np.maximum(-(normals @ c + faces.offsets), 0.0)
    foot = c + height[:, None] * normals
    e = faces.edges
    src = np.concatenate([e[:, 0], e[:, 1]])
    dst = np.concatenate([e[:, 1], e[:, 0]])
    ends = np.concatenate([faces.edge_ends, faces.edge_ends])
    order = np.lexsort((dst, src))
    src, dst, ends = src[order], dst[order], ends[order]
    a = ends[:, 0]
    ni, nj = normals[src], normals[dst]
    u = np.cross(ni, nj)
    u /= np.linalg.norm(u, axis=1)[:, None]
    beta = np.arccos(np.clip(np.einsum("ij,ij->i", ni, nj), -1.0, 1.0))
    outward = nj - np.einsum("ij,ij->i", nj, ni)[:, None] * ni
    outward /= np.linalg.norm(outward, axis=1)[:, None]
    dist = np.einsum("ij,ij->i", outward, a - foot[src])
    r = c - a
    wc = np.einsum("ij,ij->i", u, r)[:, None] * u
    wa = r - wc
    wb = np.cross(r, u)
    # Unit twist about the edge: angular velocity -u, COM velocity -u x r.
    vel = -np.cross(u, r)
    inertia = np.einsum("ki,ij,kj->k", u, J, u) + np.einsum("ij,ij->i", vel, vel)
    first = np.searchsorted(src, np.arange(faces.n + 1))
    pivot, keep = _impacts(src, dst, first, u, vel, J, inertia, restitution)
    part = RigidPart(normals=normals, height=height, foot=foot, src=src, dst=dst, first=first, ends=ends,
                     outward=outward, dist=dist, beta=beta, cos_beta=np.cos(beta), sin_beta=np.sin(beta), rot=_rotations(u, beta), wc=wc, wa=wa, wb=wb,
                     w=np.stack([wa, wb, wc], axis=1),
                     inertia=inertia, pivot=pivot, keep=keep, lossy=bool(np.all(keep <= 1.0)), restitution=float(restitution),
                     size=faces.size, tol=stable_tol * faces.size)
    for name in part.__dataclass_fields__:
        value = getattr(part, name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return part


def _rotations(u: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Rodrigues: rotation by beta about each unit axis u, (k, 3, 3)."""
    cb, sb = np.cos(beta)[:, None, None], np.sin(beta)[:, None, None]
    cross = np.zeros((len(u), 3, 3))
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -u[:, 2], u[:, 1], -u[:, 0]
    cross -= cross.transpose(0, 2, 1)
    return cb * np.eye(3) + sb * cross + (1 - cb) * u[:, :, None] * u[:, None, :]


def _impacts(src, dst, first, u, vel, J, inertia, restitution):
    """The impact tables: for every incoming motion, the pivot edge that keeps the most
    kinetic energy among the landing face's edges that the motion lifts, and that
    fraction times restitution squared."""
    k = len(src)
    # Incoming motion m < k falls over edge m onto dst[m] (twist +xi_m); m >= k rocks back
    # from edge m - k onto src[m - k] (twist -xi_{m-k}).
    edge_in = np.concatenate([np.arange(k), np.arange(k)])
    sign = np.concatenate([np.ones(k), -np.ones(k)])
    face = np.concatenate([dst, src])
    count = first[face + 1] - first[face]
    m = np.repeat(np.arange(2 * k), count)
    cand = np.repeat(first[face] - (np.cumsum(count) - count), count) + np.arange(count.sum())
    ei = edge_in[m]
    h = sign[m] * (np.einsum("ki,ij,kj->k", u[ei], J, u[cand]) + np.einsum("ij,ij->i", vel[ei], vel[cand]))
    lifts = h > 1e-12 * np.sqrt(inertia[ei] * inertia[cand])
    score = np.where(lifts, h * h / inertia[cand], -1.0)
    pivot = np.full(2 * k, -1, dtype=np.int64)
    keep = np.zeros(2 * k)
    if len(m):
        best = np.lexsort((cand, -score, m))  # per motion: highest score, then lowest edge id
        starts = np.searchsorted(m[best], np.arange(2 * k))
        has = starts < len(best)
        top = best[starts[has]]
        ok = score[top] > 0
        rows = np.flatnonzero(has)[ok]
        pivot[rows] = cand[top[ok]]
        keep[rows] = restitution**2 * score[top[ok]] / inertia[edge_in[rows]]
    return pivot, keep


# -- geometry of the weight point ------------------------------------------------------

def weight(part: RigidPart, face, phi, D) -> np.ndarray:
    """G = cos(phi) n_face + sin(phi) D for every particle, (p, 3)."""
    return np.cos(phi)[:, None] * part.normals[face] + np.sin(phi)[:, None] * D


def _expand(part: RigidPart, face):
    """(particle, edge) pairs of every particle's face's edges, and each particle's slice start."""
    lo = part.first[face]
    count = part.first[face + 1] - lo
    starts = np.cumsum(count) - count
    pid = np.repeat(np.arange(len(face)), count)
    edge = np.repeat(lo - starts, count) + np.arange(int(count.sum()))
    return pid, edge, starts


def _first_best(values, pid, starts, n, largest: bool):
    """Per particle, the best value over its slice and the position achieving it first."""
    best = (np.maximum if largest else np.minimum).reduceat(values, starts)
    hit = np.flatnonzero(values == best[pid])
    first = np.ones(len(hit), dtype=bool)  # hit is sorted, so pid[hit] is: where it changes
    first[1:] = pid[hit[1:]] != pid[hit[:-1]]
    return best, hit[first]


def ray(part: RigidPart, face, D):
    """Where the weight point, moving from the COM's foot along D (it is at h tan(phi)),
    leaves the face ahead (t_out, exit edge) and where it entered it (t_in, entry edge;
    t_in <= 0 when the foot lies inside the face)."""
    pid, edge, starts = _expand(part, face)
    od = np.einsum("ij,ij->i", part.outward[edge], D[pid])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = part.dist[edge] / od
    ahead = np.where(od > 1e-12, t, np.inf)
    behind = np.where(od < -1e-12, t, -np.inf)
    t_out, at_out = _first_best(ahead, pid, starts, len(face), largest=False)
    t_in, at_in = _first_best(behind, pid, starts, len(face), largest=True)
    return t_out, edge[at_out], t_in, edge[at_in]


def _heights(part: RigidPart, d, G):
    """(A, B, C) with V_d(psi) = C + A cos(psi) + B sin(psi) for weight directions G."""
    # One einsum over the stacked rows: each dot product is the same sum of products as
    # einsum("ij,ij->i", G, part.wa[d]) (tests/test_dynamic_fast_paths.py checks it bit for bit).
    H = np.einsum("ij,ikj->ik", G, part.w[d])
    return -H[:, 0], -H[:, 1], -H[:, 2]


def barrier(part: RigidPart, d, G):
    """(barrier, drop): the rise of the COM needed to turn over edge d from src[d], and
    V(0) - V(beta) on reaching dst[d] (per unit weight, for weight directions G).  V is a
    sinusoid with one maximum on the half turn the part can sweep, so the barrier is 0
    when the COM already lies beyond d."""
    A, B, C = _heights(part, d, G)
    v0 = C + A
    vb = C + A * part.cos_beta[d] + B * part.sin_beta[d]
    star = np.arctan2(B, A)
    top = np.where((star > 0) & (star < part.beta[d]), C + np.hypot(A, B), np.maximum(v0, vb))
    return top - v0, v0 - vb


def lifts_off(part: RigidPart, d, G, energy, samples: int = 16):
    """Whether the part, turning over edge d from src[d] with kinetic energy ``energy``
    (per unit weight) under weight direction G, would need the edge to pull: the table's
    normal force N/(m g) = z'' + cos(phi) turns negative somewhere on [0, beta_d] while it
    still moves (z the COM's height above the table, phi the tilt).  Then it flies for a
    while, which the model does not follow (a diagnostic for validation/dynamic_tips.py)."""
    A, B, C = _heights(part, d, G)
    n = part.normals[part.src[d]]
    An = -np.einsum("ij,ij->i", n, part.wa[d])  # z(psi) = An cos + Bn sin
    Bn = -np.einsum("ij,ij->i", n, part.wb[d])
    cos_phi = np.einsum("ij,ij->i", G, n)
    psi = part.beta[d][:, None] * np.linspace(0.0, 1.0, samples + 1)[None, :]
    c, s = np.cos(psi), np.sin(psi)
    kinetic = energy[:, None] - (A[:, None] * (c - 1) + B[:, None] * s)  # E0 - (V(psi) - V(0))
    inertia = part.inertia[d][:, None]
    z = An[:, None] * c + Bn[:, None] * s
    dz = -An[:, None] * s + Bn[:, None] * c
    dV = -A[:, None] * s + B[:, None] * c
    normal = -z * 2 * np.maximum(kinetic, 0) / inertia - dz * dV / inertia + cos_phi[:, None]
    return np.any((normal < 0) & (kinetic >= 0), axis=1)


def _mix(sig, kind: int, edge):
    return (sig * _FNV) ^ ((np.uint64(kind) << np.uint64(32)) | edge.astype(np.uint64))


# -- events at a fixed tilt --------------------------------------------------------------

def settle(part: RigidPart, face, D, phi, edge, sig, turned=None, visits: list | None = None):
    """Every particle tips from rest over ``edge`` (or, where edge < 0, starts at rest) at
    its fixed tilt ``phi`` and moves until it rests.  Returns (face, D, tumbled, sig,
    turned): the face it rests on, the downhill direction carried into that face's plane,
    whether it rolled away instead (then face is its last one), the signature with the
    edges crossed hashed in (they determine face and D; rocking does not enter it), and the
    total angle turned at this tilt (``turned``: what it turned before).  ``visits``, if
    given, gets (particles, faces) pairs: every face each particle was on."""
    face = np.array(face, dtype=np.int64)
    n = len(face)
    turned = np.zeros(n) if turned is None else turned
    out_face, out_D, out_sig, out_turned = face.copy(), np.zeros((n, 3)), np.zeros(n, dtype=np.uint64), np.zeros(n)
    tumbled = np.zeros(n, dtype=bool)
    rows = Settling(part, visits)
    rows.add(np.arange(n), face, D, phi, edge, sig, turned)
    while rows.size:
        i, f, d, tb, s, t = rows.step()
        out_face[i], out_D[i], tumbled[i], out_sig[i], out_turned[i] = f, d, tb, s, t
    return out_face, out_D, tumbled, out_sig, out_turned


class Settling:
    """Particles settling at their fixed tilts (``settle``), one round of events a
    ``step``: particles may be added between steps, so a caller can start a particle's
    next stage as soon as it rests instead of waiting for the slowest (a part rocking over
    a fillet's thin facets keeps going for hundreds of rounds after the others stopped).
    Every particle's events are those ``settle`` gives it alone.

    The rows are compacted whenever half of them have stopped.  Per row it keeps the
    weight direction G (it changes only when the part crosses an edge) and cos, sin of the
    fixed tilt, computed as ``weight`` does.  ``visits``, if given, gets (ids, faces) pairs:
    every face each row was on, by the caller's ids."""

    def __init__(self, part: RigidPart, visits: list | None = None):
        self.part, self.visits = part, visits
        self.degree = np.diff(part.first)
        self.spent = ENERGY_TOL * part.size
        # Row arrays with room to add rows in place (capacity doubles when full): adding a
        # few rows a round must not copy all of them.
        self._store = {name: np.zeros((0,) + shape, dtype=dtype) for name, (shape, dtype) in self._ROWS.items()}
        self.rows = 0  # rows in use, active or not
        self.size = 0  # active rows

    _ROWS = {"ids": ((), np.int64), "face": ((), np.int64), "tip": ((), np.int64), "motion": ((), np.int64),
             "tips": ((), np.int64), "impacts": ((), np.int64), "D": ((3,), np.float64), "G": ((3,), np.float64),
             "cph": ((1,), np.float64), "sph": ((1,), np.float64), "sig": ((), np.uint64),
             "start_sig": ((), np.uint64), "energy": ((), np.float64), "turned": ((), np.float64),
             "active": ((), bool)}

    def __getattr__(self, name):
        if name in Settling._ROWS:
            return self._store[name][:self.rows]
        raise AttributeError(name)

    def add(self, ids, face, D, phi, edge, sig, turned):
        """New rows: caller's ``ids``, tipping from rest over ``edge`` (or at rest where
        edge < 0) at tilt ``phi`` on ``face`` with downhill D, signature ``sig`` and the
        angle ``turned`` at this tilt so far."""
        n = len(ids)
        face = np.array(face, dtype=np.int64)
        D = np.array(D, dtype=np.float64)
        phi = np.asarray(phi, dtype=np.float64)
        cph, sph = np.cos(phi)[:, None], np.sin(phi)[:, None]
        sig = np.array(sig, dtype=np.uint64)
        new = dict(ids=ids, face=face, tip=edge, motion=-1, tips=0, impacts=0, D=D,
                   G=cph * self.part.normals[face] + sph * D, cph=cph, sph=sph, sig=sig, start_sig=sig,
                   energy=0.0, turned=turned, active=True)
        end = self.rows + n
        if end > len(self._store["ids"]):
            cap = max(end, 2 * len(self._store["ids"]))
            for name, old in self._store.items():
                grown = np.zeros((cap,) + old.shape[1:], dtype=old.dtype)
                grown[:self.rows] = old[:self.rows]
                self._store[name] = grown
        for name, value in new.items():
            self._store[name][self.rows:end] = value
        self.rows = end
        self.size += n
        if self.visits is not None:
            self.visits.append((np.array(ids, dtype=np.int64), face.copy()))

    def step(self):
        """One round of events for every active row.  Returns (ids, face, D, tumbled, sig,
        turned) of the rows that stopped in it (``settle``'s results for them)."""
        part, spent = self.part, self.spent
        if 2 * self.size <= self.rows:
            live = np.flatnonzero(self.active)
            for x in self._store.values():
                x[:len(live)] = x[live]
            self.rows = len(live)
        ids, f, Dw, Gw, sw, tw = self.ids, self.face, self.D, self.G, self.sig, self.turned
        cph, sph, tip, motion, energy, tips, impacts = self.cph, self.sph, self.tip, self.motion, self.energy, self.tips, self.impacts
        active, visits = self.active, self.visits
        stopped = []
        # At rest: stays, or tips over the edge with the largest angular acceleration.
        rest = np.flatnonzero(active & (motion < 0) & (tip < 0))
        if rest.size:
            pid, e, starts = _expand(part, f[rest])
            slope = -np.einsum("ij,ij->i", Gw[rest[pid]], part.wb[e])  # V_e'(0)
            accel = np.where(slope < -part.tol, -slope / part.inertia[e], -np.inf)
            best, at = _first_best(accel, pid, starts, rest.size, largest=True)
            falls = np.isfinite(best)
            tip[rest[falls]] = e[at[falls]]
            stopped.append(rest[~falls])
            active[rest[~falls]] = False
        # Tips from rest.
        go = np.flatnonzero(active & (tip >= 0))
        if go.size:
            d = tip[go]
            _, drop = barrier(part, d, Gw[go])
            energy[go] = np.maximum(drop, 0.0)
            _cross(part, go, d, f, Dw, Gw, cph, sph, motion, tw, tips, impacts)
            if visits is not None:
                visits.append((ids[go], f[go].copy()))
            sw[go] = _mix(sw[go], 1, d)
            tip[go] = -1
        # Landings: impact, then over the new pivot or back onto the face.
        moving = np.flatnonzero(active & (motion >= 0))
        if moving.size:
            m = motion[moving]
            piv = part.pivot[m]
            kept = part.keep[m] * energy[moving]
            impacts[moving] += 1
            # The pivot after a rock-back depends only on the last pivot, so once more
            # pivots than the face has edges were tried, one repeated: from there the
            # sequence cycles with ever less energy and never goes over (exact).
            still = (piv < 0) | (kept <= spent) | (impacts[moving] > self.degree[f[moving]])
            motion[moving[still]] = -1
            go_on = moving[~still]
            piv, kept = piv[~still], kept[~still]
            if go_on.size:
                high, drop = barrier(part, piv, Gw[go_on])
                over = kept > high + spent
                up = go_on[over]
                energy[up] = kept[over] + drop[over]
                _cross(part, up, piv[over], f, Dw, Gw, cph, sph, motion, tw, tips, impacts)
                if visits is not None:
                    visits.append((ids[up], f[up].copy()))
                sw[up] = _mix(sw[up], 2, piv[over])
                back = go_on[~over]
                energy[back] = kept[~over]
                motion[back] = piv[~over] + part.k
                # Energy never grows while it rocks on a face, so below every edge's
                # barrier it can never leave: at rest now (exact; it saves the rocking).
                # With no impact keeping more than all (part.lossy) it would come to rest
                # on this face all the same, having crossed nothing (the same result), and
                # the face's barriers cost more than the rocking: most rock-backs go on
                # over an edge.
                if not part.lossy:
                    low = _lowest_barrier(part, f[back], Gw[back])
                    motion[back[kept[~over] <= low + spent]] = -1
        away = np.flatnonzero(active & ((tw >= TUMBLE_TURN) | (tips > MAX_TIPS)))
        active[away] = False
        rows = np.concatenate(stopped + [away])
        self.size -= len(rows)
        tumbled = np.zeros(len(rows), dtype=bool)
        tumbled[len(rows) - len(away):] = True
        # Where it went is what matters, not how it got there: a part that rolls away has
        # only that in its signature.
        out_sig = sw[rows]
        out_sig[tumbled] = _mix(self.start_sig[away], 4, np.zeros(len(away), dtype=np.int64))
        return ids[rows], f[rows], Dw[rows], tumbled, out_sig, tw[rows]


def _lowest_barrier(part, face, G):
    """Per particle, the smallest barrier over its face's edges (0 if it is unstable) for
    weight directions G."""
    pid, e, starts = _expand(part, face)
    high, _ = barrier(part, e, G[pid])
    return np.minimum.reduceat(high, starts)


def _cross(part, idx, d, face, D, G, cos_phi, sin_phi, motion, turned, tips, impacts):
    """Rows ``idx`` turn over edges d onto dst[d] (state updated in place; G recomputed
    from the new face and D as ``weight`` does, with cos_phi, sin_phi (p, 1))."""
    turned_D = np.einsum("pij,pj->pi", part.rot[d], D[idx])
    D[idx] = turned_D
    face[idx] = to = part.dst[d]
    G[idx] = cos_phi[idx] * part.normals[to] + sin_phi[idx] * turned_D
    motion[idx] = d
    turned[idx] += part.beta[d]
    tips[idx] += 1
    impacts[idx] = 0


# -- one wobble, per direction -------------------------------------------------------------

@dataclass(frozen=True)
class Rise:
    """The rise of the table from flat to 90 degrees, per particle, as stages: stage s of
    particle pid[s] starts at tilt phi[s] (radians; stage 0 at 0) on face[s] with downhill
    direction D[s] and lasts until that particle's next stage (or 90 degrees).  A stage
    with tumbled[s] is the part rolling away (it is the particle's last).  sig: per
    particle, the hash of every event of the rise.  (loop_pid, loop_face): the faces each
    particle that rolled away was on while it did (its last stage's motion), sorted."""

    pid: np.ndarray
    phi: np.ndarray
    face: np.ndarray
    D: np.ndarray
    tumbled: np.ndarray
    sig: np.ndarray
    loop_pid: np.ndarray
    loop_face: np.ndarray


def rise(part: RigidPart, face, D, max_stages: int | None = None) -> Rise:
    """Raise the table from flat towards 90 degrees with fixed downhill directions D (in
    the plane of each start ``face``, a resting face), recording every tip."""
    face = np.array(face, dtype=np.int64)
    D = np.array(D, dtype=np.float64)
    n = len(face)
    limit = max_stages if max_stages is not None else MAX_TIPS
    phi = np.zeros(n)
    sig = np.zeros(n, dtype=np.uint64)
    turned = np.zeros(n)  # at the current tilt, over its stages: a part that keeps tipping rolls away
    stage = np.zeros(n, dtype=np.int64)
    out = [(np.arange(n), phi.copy(), face.copy(), D.copy(), np.zeros(n, dtype=bool))]
    # Each particle starts its next stage as soon as its last one is over (stages of
    # different particles overlap; each particle's are those of a rise of it alone).  Its
    # stage s settles as row s + (limit + 1) * particle; the faces rows visited are kept
    # until they stop, those of rows that rolled away going to ``loops``.
    visits, loops, away = [], [], []
    rows = Settling(part, visits)
    ready = np.arange(n)
    while True:
        ready = ready[stage[ready] < limit]
        if ready.size:
            t_out, e_out, _, _ = ray(part, face[ready], D[ready])
            tilt = np.maximum(np.arctan2(t_out, part.height[face[ready]]), phi[ready])
            up = tilt < HALF_PI
            ready, tilt, e_out = ready[up], tilt[up], e_out[up]
            stage[ready] += 1
            turned[ready[tilt > phi[ready] + SAME_TILT]] = 0.0
            phi[ready] = tilt
            if ready.size:
                rows.add(ready * (limit + 1) + stage[ready], face[ready], D[ready], tilt, e_out, sig[ready],
                         turned[ready])
        if not rows.size:
            break
        row, f, d, tumbled, s, t = rows.step()
        p = row // (limit + 1)
        face[p], D[p], sig[p], turned[p] = f, d, s, t
        out.append((p, phi[p], f, d, tumbled))
        away.append(row[tumbled])
        ready = p[~tumbled]
        if max_stages is None:
            # Still tipping after MAX_TIPS stages: it rolls away from the last one on.
            tumbled[~tumbled & (stage[p] >= limit)] = True
        if len(visits) > VISITS_HELD or not rows.size:
            _keep_visits(visits, loops, away, rows, limit + 1)
    pid, ph, fc, dd, tb = (np.concatenate(x) for x in zip(*out))
    order = np.lexsort((ph, pid))
    loop_pid, loop_face = face_pairs(loops)
    return Rise(pid=pid[order], phi=ph[order], face=fc[order], D=dd[order], tumbled=tb[order], sig=sig,
                loop_pid=loop_pid, loop_face=loop_face)


def _keep_visits(visits: list, loops: list, away: list, rows: Settling, per: int) -> None:
    """Of the (row, face) visits so far: those of the rows in ``away`` (they stopped by
    rolling away) go to ``loops`` as (particle, face), row // per; those of rows still
    settling stay; the others are dropped (in place; ``away`` emptied)."""
    row = np.concatenate([i for i, _ in visits])
    fc = np.concatenate([x for _, x in visits])
    gone = np.isin(row, np.concatenate(away))
    loops.append((row[gone] // per, fc[gone]))
    keep = np.isin(row, rows.ids[rows.active])
    visits[:] = [(row[keep], fc[keep])]
    away.clear()


def face_pairs(pairs: list) -> tuple:
    """(ids, faces) of a list of such pairs of arrays: concatenated, unique, sorted."""
    if not pairs:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    ids, faces = (np.concatenate(x).astype(np.int64) for x in zip(*pairs))
    base = int(faces.max(initial=0)) + 1
    key = unique_keys(ids * base + faces)  # one int64 sort, not a sort of rows
    return key // base, key % base


def descend(part: RigidPart, face, D, phi, loops: list | None = None):
    """Lower the table to flat from tilt phi: the weight point moves back towards the
    COM's foot; where the foot lies outside the face the part tips over the edge it
    crosses.  Returns (final face, or -1 where the part rolled away; event hash).
    ``loops``, if given, gets (particles, faces) pairs: the faces each particle that rolled
    away was on while it did."""
    face = np.array(face, dtype=np.int64)
    D = np.array(D, dtype=np.float64)
    phi = np.array(phi, dtype=np.float64)
    n = len(face)
    sig = np.zeros(n, dtype=np.uint64)
    final = np.full(n, -1, dtype=np.int64)
    turned = np.zeros(n)
    alive = np.arange(n)
    for _ in range(MAX_TIPS):
        if not alive.size:
            break
        _, _, t_in, e_in = ray(part, face[alive], D[alive])
        inside = t_in <= part.tol
        final[alive[inside]] = face[alive[inside]]
        alive, t_in, e_in = alive[~inside], t_in[~inside], e_in[~inside]
        if not alive.size:
            break
        tilt = np.minimum(np.arctan2(t_in, part.height[face[alive]]), phi[alive])
        turned[alive[tilt < phi[alive] - SAME_TILT]] = 0.0
        phi[alive] = tilt
        visits = [] if loops is not None else None
        f, d, tumbled, s, t = settle(part, face[alive], D[alive], tilt, e_in, sig[alive], turned[alive], visits)
        face[alive], D[alive], sig[alive], turned[alive] = f, d, s, t
        if loops is not None:
            loops += [(alive[i[tumbled[i]]], fc[tumbled[i]]) for i, fc in visits]
        alive = alive[~tumbled]
    return final, sig
