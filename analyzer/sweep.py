"""The transitions of one wobble under the dynamic model, over every downhill direction:
for each resting face i, the tilt intervals on which a wobble from i can end on face o
(docs/theory.md, "One wobble, every direction"), and at a given tilt the share of
directions that end on each face (``wobble_kernels``: the dynamic model's wobble kernel).

For one direction psi the wobble is deterministic (``dynamics.rise`` and ``descend``): the
rise passes stages s = 0, 1, ... starting at tilts 0 = phi_0(psi) < phi_1(psi) < ..., and a
wobble up to any theta in [phi_s, phi_{s+1}) ends, once the table is flat again, on the
same face F_s(psi) (the descent from stage s does not depend on theta).  So o is a
possible end of a wobble at theta iff some psi has theta in [phi_s(psi), phi_{s+1}(psi))
with F_s(psi) = o.  On an interval of directions where the whole event sequence (every
tip, pivot and rock-back of rise and descents: the *signature*) is constant, the phi_s are
continuous, so that interval contributes [min phi_s, max phi_{s+1}).  (The state after a
chain of tips is fixed by the edges it crossed, so only crossings, and "rolled away", enter
the signature.)

Directions: ``DIRECTIONS`` evenly spaced ones per face (angle 0 towards the nearest edge,
so the grid turns with the part) plus the exact ones the geometry gives: towards every
corner from each side (where the first tip changes edge) and perpendicular to every edge
(where the first tip's tilt is smallest: the physical model's angle).  Between two
neighbouring directions with different signatures the boundary is narrowed down to
``PSI_TOL`` by bisection.  Assumed: no run of directions narrower than the grid step hides
between two directions with equal signatures (measured, and only nearly so:
validation/sweep_convergence.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics import HALF_PI, RigidPart, descend, face_pairs, rise

#: Evenly spaced downhill directions per resting face (0.125 degree apart; against 8 times as
#: many, 720 left the demo pebble's table without one transition over 3.58 degrees of tilt;
#: against 4 times as many this grid lacks at most 0.46 degrees on the parts of
#: validation/sweep_convergence.py).
DIRECTIONS = 2880
#: Boundaries between signatures are narrowed to this width (radians).
PSI_TOL = 1e-7
#: New directions per boundary and round of refinement (1: bisection, the fewest in all).
REFINE = 1
#: The wobble kernel's boundaries between outcomes are narrowed to this width (radians):
#: each then moves a probability by at most KERNEL_PSI_TOL / (4 pi), far below the 1e-9
#: the documents round to.
KERNEL_PSI_TOL = 1e-10
#: The width the candidate tilts of a step are compared at (probability.DynamicWobbling):
#: probabilities within ~1e-5, enough to rank five tilts at about a quarter of the cost.
CHOICE_PSI_TOL = 1e-4
#: New directions per kernel boundary and round: 16 pieces a round, so the few boundaries
#: need a third of bisection's rounds (a round's cost is mostly per stage, not per direction).
KERNEL_REFINE = 15
#: Nudge off a corner direction (radians), each side.
CORNER_NUDGE = 1e-9
#: "From flat": the lower end of the intervals of stage 0.
FLAT = -1.0
#: Outcome id of a part that rolls away (it may end on any resting face).
ROLLS_AWAY = -1


@dataclass(frozen=True, eq=False)
class WobbleTable:
    """The one-wobble transitions of the resting faces: a wobble from face[r] up to a tilt
    theta in [lo[r], hi[r]) can end on outcome[r] (a face id, or ROLLS_AWAY); lo = FLAT
    means from flat on (no tip).  Radians; rows sorted by (face, outcome, lo), the
    intervals of one (face, outcome) disjoint and not touching."""

    face: np.ndarray
    outcome: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def directions(part: RigidPart, face: int) -> tuple[np.ndarray, np.ndarray]:
    """(basis (2, 3), psi): the face plane's basis (e1 towards the nearest edge, e2 =
    n x e1) and the sorted initial directions for one resting face."""
    n = part.normals[face]
    edges = np.arange(part.first[face], part.first[face + 1])
    e1 = part.outward[edges[np.argmin(part.dist[edges])]]
    e2 = np.cross(n, e1)
    basis = np.stack([e1, e2])
    angle = lambda v: np.arctan2(v @ e2, v @ e1)  # noqa: E731
    corners = angle(part.ends[edges].reshape(-1, 3) - part.foot[face])
    special = np.concatenate([angle(part.outward[edges]), corners - CORNER_NUDGE, corners + CORNER_NUDGE])
    psi = np.concatenate([np.linspace(-np.pi, np.pi, DIRECTIONS, endpoint=False), special])
    return basis, np.unique(np.mod(psi + np.pi, 2 * np.pi) - np.pi)


@dataclass(frozen=True)
class Samples:
    """Simulated directions: per sample its start face, psi and signature; per stage row
    (sorted by sample, then tilt) its sample, start tilt and final face; (away_row,
    away_face): for the stage rows whose wobble rolls the part away, the faces it rolled
    over (sorted)."""

    face: np.ndarray
    psi: np.ndarray
    sig: np.ndarray
    stage_of: np.ndarray
    stage_phi: np.ndarray
    stage_final: np.ndarray
    away_row: np.ndarray
    away_face: np.ndarray


def simulate(part: RigidPart, face, psi, bases) -> Samples:
    """Whole wobbles (rise to 90 degrees, and the descent from every stage) for start faces
    ``face`` and directions ``psi`` in their faces' ``bases`` ({face: (2, 3)})."""
    face = np.asarray(face, dtype=np.int64)
    psi = np.asarray(psi, dtype=np.float64)
    B = np.stack([bases[f] for f in face.tolist()]) if len(face) else np.zeros((0, 2, 3))
    D = np.cos(psi)[:, None] * B[:, 0] + np.sin(psi)[:, None] * B[:, 1]
    up = rise(part, face, D)
    # A stage whose rise rolls the part away ends there (ROLLS_AWAY): only the others descend.
    down = np.flatnonzero(~up.tumbled)
    final = np.full(len(up.pid), ROLLS_AWAY, dtype=np.int64)
    desc = np.zeros(len(up.pid), dtype=np.uint64)
    loops = []
    final[down], desc[down] = descend(part, up.face[down], up.D[down], up.phi[down], loops)
    # The faces rolled over: the rise's (by particle, on its last row) or the descent's.
    down_row, down_face = face_pairs(loops)
    tumbled_row = np.flatnonzero(up.tumbled)
    row_of = np.full(len(face), -1, dtype=np.int64)
    row_of[up.pid[tumbled_row]] = tumbled_row
    away_row = np.concatenate([row_of[up.loop_pid], down[down_row]])
    away_face = np.concatenate([up.loop_face, down_face])
    by_row = np.lexsort((away_face, away_row))
    # The sample's signature: its rise's, then each stage's descent's, in order.
    sig = up.sig.copy()
    order = np.arange(len(up.pid))
    starts = np.searchsorted(up.pid, np.arange(len(face)))
    count = np.diff(np.append(starts, len(up.pid)))
    for s in range(int(count.max(initial=0))):
        has = count > s
        row = order[starts[has] + s]
        sig[has] = (sig[has] * np.uint64(0x100000001B3)) ^ (desc[row] + np.uint64(s + 1)) ^ final[row].astype(np.uint64)
    return Samples(face=face, psi=psi, sig=sig, stage_of=up.pid, stage_phi=up.phi, stage_final=final,
                   away_row=away_row[by_row], away_face=away_face[by_row])


def _concat(batches: list) -> Samples:
    """The samples of several batches as one, in order (stage rows renumbered)."""
    if len(batches) == 1:
        return batches[0]
    shift = np.cumsum([0] + [len(x.face) for x in batches[:-1]])
    rows = np.cumsum([0] + [len(x.stage_of) for x in batches[:-1]])
    cat = lambda name: np.concatenate([getattr(x, name) for x in batches])  # noqa: E731
    return Samples(face=cat("face"), psi=cat("psi"), sig=cat("sig"),
                   stage_of=np.concatenate([x.stage_of + d for x, d in zip(batches, shift)]),
                   stage_phi=cat("stage_phi"), stage_final=cat("stage_final"),
                   away_row=np.concatenate([x.away_row + d for x, d in zip(batches, rows)]),
                   away_face=cat("away_face"))


def sample_wobbles(part: RigidPart, resting) -> Samples:
    """Whole wobbles from every face in ``resting`` (face ids) over ``directions``, every
    boundary between signatures narrowed to PSI_TOL: what ``wobble_table`` and
    ``wobble_kernels`` are read from."""
    bases, faces, psis = {}, [], []
    for f in (int(f) for f in resting):
        bases[f], psi = directions(part, f)
        faces.append(np.full(len(psi), f))
        psis.append(psi)
    if not faces:
        none = np.zeros(0, dtype=np.int64)
        return Samples(face=none, psi=none * 0.0, sig=none.astype(np.uint64), stage_of=none,
                       stage_phi=none * 0.0, stage_final=none, away_row=none, away_face=none)
    samples = simulate(part, np.concatenate(faces), np.concatenate(psis), bases)
    return _refine(part, samples, bases, lambda s: s.sig[None], PSI_TOL, REFINE)[0]


def wobble_table(part: RigidPart, resting, samples: Samples | None = None) -> WobbleTable:
    """The one-wobble transitions of every face in ``resting`` (face ids), from
    ``samples`` (``sample_wobbles`` of the same faces) if given."""
    if samples is None:
        samples = sample_wobbles(part, resting)
    if not len(samples.face):
        empty = np.zeros(0)
        return WobbleTable(face=empty.astype(np.int64), outcome=empty.astype(np.int64), lo=empty, hi=empty)
    order = np.lexsort((samples.psi, samples.face))
    return _intervals(samples, order, _next_in_face(samples.face[order]))


def stages_at(samples: Samples, tilts) -> np.ndarray:
    """(len(tilts), samples): the stage row a wobble up to each tilt (radians) ends from:
    the last stage started by the tilt, a stage lasting [its start, the next one's)."""
    so, phi = samples.stage_of, samples.stage_phi
    out = np.empty((len(tilts), len(samples.face)), dtype=np.int64)
    for r, tilt in enumerate(tilts):
        # Stage rows are sorted by (sample, tilt): the stages started form a prefix of each.
        started = phi <= tilt
        last = np.flatnonzero(started & np.r_[(so[1:] != so[:-1]) | ~started[1:], True])
        out[r, so[last]] = last
    return out


def outcomes_at(samples: Samples, tilts) -> np.ndarray:
    """(len(tilts), samples): the face a wobble up to each tilt (radians) ends on once the
    table is flat again (ROLLS_AWAY: it rolls away)."""
    return samples.stage_final[stages_at(samples, tilts)]


def wobble_kernels(part: RigidPart, samples: Samples, tilts, tol: float = KERNEL_PSI_TOL) -> list:
    """Per tilt (radians), the one-wobble distribution from every face of ``samples``
    (``sample_wobbles``), the downhill direction uniform on the circle: rows (face,
    outcome, p, rolled) sorted by (face, outcome), p the share of directions whose wobble
    up to the tilt ends on outcome, ``rolled`` the part of it from wobbles that roll the
    part away.  A part that rolls away stops on one of the faces of ``samples`` it rolled
    over, each equally likely (the quasi-static kernel's loop rule); where it rolled over
    none the outcome is ROLLS_AWAY.  Between neighbouring directions whose outcome differs
    the boundary is narrowed to ``tol`` radians and its arc split evenly; like the table,
    this assumes no run of directions narrower than the grid step hides between two
    directions with the same outcome."""
    tilts = [float(t) for t in tilts]
    if not tilts:  # (its refinement would still visit every face: callers ask with none made yet)
        return []
    if not len(samples.face):
        none = np.zeros(0, dtype=np.int64)
        return [(none, none, none * 0.0, none * 0.0) for _ in tilts]
    resting = np.unique(samples.face)
    bases = {f: directions(part, f)[0] for f in resting.tolist()}
    samples, serves = _refine(part, samples, bases, lambda s: outcomes_at(s, tilts), tol, KERNEL_REFINE)
    on = np.isin(samples.away_face, resting)
    loop_row, loop_face = samples.away_row[on], samples.away_face[on]
    out = []
    for row, mine in zip(stages_at(samples, tilts), serves):
        # Each tilt's kernel from its own samples: the same whatever tilts are made with it.
        mine = np.flatnonzero(mine)
        order = mine[np.lexsort((samples.psi[mine], samples.face[mine]))]
        f, psi, row = samples.face[order], samples.psi[order], row[order]
        nxt = _next_in_face(f)
        gap = np.mod(psi[nxt] - psi, 2 * np.pi)
        total = np.bincount(f, gap, part.n)
        # The arc from each direction to the next goes to its outcome, or half to each.
        o = samples.stage_final[row]
        same = o == o[nxt]
        face = np.concatenate([f, f[~same]])
        row = np.concatenate([row, row[nxt][~same]])
        to = np.concatenate([o, o[nxt][~same]])
        arc = np.concatenate([np.where(same, gap, 0.5 * gap), 0.5 * gap[~same]])
        # Rolled away: the arc shared out over the faces rolled over.
        away = np.flatnonzero(to == ROLLS_AWAY)
        lo = np.searchsorted(loop_row, row[away])
        count = np.searchsorted(loop_row, row[away], side="right") - lo
        spread = away[count > 0]
        lo, count = lo[count > 0], count[count > 0]
        pick = np.repeat(lo - np.cumsum(count) + count, count) + np.arange(int(count.sum()))
        keep = np.ones(len(to), dtype=bool)
        keep[spread] = False
        face = np.concatenate([face[keep], np.repeat(face[spread], count)])
        to = np.concatenate([to[keep], loop_face[pick]])
        arc = np.concatenate([arc[keep], np.repeat(arc[spread] / count, count)])
        rolled = np.concatenate([np.where(to[: keep.sum()] == ROLLS_AWAY, arc[: keep.sum()], 0.0),
                                 arc[keep.sum():]])
        key, inverse = np.unique(face * (part.n + 1) + (to + 1), return_inverse=True)
        src = key // (part.n + 1)
        out.append((src, key % (part.n + 1) - 1, np.bincount(inverse, arc, len(key)) / total[src],
                    np.bincount(inverse, rolled, len(key)) / total[src]))
    return out


def _refine(part: RigidPart, samples: Samples, bases: dict, labels, tol: float, per_round: int) -> tuple:
    """More samples until neighbouring directions of one face whose ``labels`` (a function
    of the samples giving (rows, samples) values) differ in a row are at most ``tol``
    apart: ``per_round`` evenly spaced new directions between each such pair a round.
    Returns (samples, serves): ``serves`` (rows, samples) tells which rows' refinement each
    sample belongs to.  The samples given serve every row; a new one, the rows its pair was
    split for.  A pair is split for a row while that row's labels differ across it, and
    its parts only for the rows it was split for.  So each row's samples are exactly those
    its refinement alone would make: what is read off one row does not depend on the other
    rows refined with it (a kernel on the tilts made with it).  Only the open pairs are
    carried from round to round (the others never open again); the new directions are those
    a re-sort of every sample would give, in the same order."""
    order = np.lexsort((samples.psi, samples.face))
    f, psi, lab = samples.face[order], samples.psi[order], labels(samples)[:, order]
    nxt = _next_in_face(f)
    split = (lab != lab[:, nxt]) & (np.mod(psi[nxt] - psi, 2 * np.pi) > tol)
    open_ = split.any(axis=0)
    # Each open pair: its face, both ends' directions (as stored) and labels, and the rows
    # it is split for.
    face, lo, hi = f[open_], psi[open_], psi[nxt][open_]
    left, right, split = lab[:, open_], lab[:, nxt[open_]], split[:, open_]
    frac = np.arange(1, per_round + 1) / (per_round + 1)
    batches, serves = [samples], [np.ones((len(lab), len(samples.face)), dtype=bool)]
    while len(face):
        gap = np.mod(hi - lo, 2 * np.pi)
        mid = np.mod((lo[:, None] + gap[:, None] * frac) + np.pi, 2 * np.pi) - np.pi
        more = simulate(part, np.repeat(face, per_round), mid.ravel(), bases)
        batches.append(more)
        serves.append(np.repeat(split, per_round, axis=1))
        new = labels(more).reshape(len(left), len(face), per_round)
        ends = np.concatenate([lo[:, None], mid, hi[:, None]], axis=1)
        labs = np.concatenate([left[:, :, None], new, right[:, :, None]], axis=2)
        a, b, la, lb = ends[:, :-1], ends[:, 1:], labs[:, :, :-1], labs[:, :, 1:]
        split = split[:, :, None] & (la != lb) & (np.mod(b - a, 2 * np.pi) > tol)
        keep = split.any(axis=0)
        face = np.repeat(face[:, None], per_round + 1, axis=1)[keep]
        lo, hi, left, right, split = a[keep], b[keep], la[:, keep], lb[:, keep], split[:, keep]
        by = np.lexsort((lo, face))  # the order a sort of every sample gives them
        face, lo, hi, left, right, split = face[by], lo[by], hi[by], left[:, by], right[:, by], split[:, by]
    return _concat(batches), np.concatenate(serves, axis=1)


def _next_in_face(f: np.ndarray) -> np.ndarray:
    """Index of the next sample around the circle of the same face (arrays sorted by face)."""
    idx = np.arange(len(f)) + 1
    starts = np.flatnonzero(np.r_[True, f[1:] != f[:-1]])
    ends = np.r_[starts[1:], len(f)]
    idx[ends - 1] = starts
    return idx


def _intervals(samples: Samples, order: np.ndarray, nxt: np.ndarray) -> WobbleTable:
    """Group sorted samples into runs of one signature (cyclically per face) and turn each
    run's stages into tilt intervals."""
    sig = samples.sig[order]
    f = samples.face[order]
    # A run starts at each face's first sample and where the signature changes; around
    # the circle, the samples before a face's first change belong to its last run.
    prev = np.empty_like(nxt)
    prev[nxt] = np.arange(len(nxt))
    change = sig != sig[prev]
    starts = np.flatnonzero(np.r_[True, f[1:] != f[:-1]])
    ends = np.r_[starts[1:], len(f)]
    boundary = change.copy()
    boundary[starts] = True
    run = np.cumsum(boundary) - 1
    for a, b in zip(starts.tolist(), ends.tolist()):
        if not change[a] and change[a:b].any():
            run[a:a + int(np.argmax(change[a:b]))] = run[b - 1]
    run_of_sample = np.empty(len(order), dtype=np.int64)
    run_of_sample[order] = run
    # Stage rows: start tilt, the next stage's start (or 90 degrees), final face.
    so, phi, fin = samples.stage_of, samples.stage_phi, samples.stage_final
    srt = np.lexsort((phi, so))
    so, phi, fin = so[srt], phi[srt], fin[srt]
    last = np.r_[so[1:] != so[:-1], True]
    nxt_phi = np.where(last, HALF_PI, np.r_[phi[1:], HALF_PI])
    index = np.arange(len(so)) - np.searchsorted(so, so)  # stage number within its sample
    lo = np.where(index == 0, FLAT, phi)
    key_run = run_of_sample[so]
    rows = np.lexsort((index, key_run))
    keys = np.stack([key_run[rows], index[rows]], axis=1)
    cut = np.flatnonzero(np.r_[True, np.any(keys[1:] != keys[:-1], axis=1)])
    group_lo = np.minimum.reduceat(lo[rows], cut)
    group_hi = np.maximum.reduceat(nxt_phi[rows], cut)
    group_face = samples.face[so[rows[cut]]]
    group_out = fin[rows[cut]]
    return _merge(group_face, group_out, group_lo, group_hi)


def _merge(face, outcome, lo, hi) -> WobbleTable:
    """Union of the intervals of every (face, outcome), as disjoint sorted intervals."""
    keep = hi > lo
    face, outcome, lo, hi = face[keep], outcome[keep], lo[keep], hi[keep]
    order = np.lexsort((lo, outcome, face))
    out = []
    for f, o, a, b in zip(face[order].tolist(), outcome[order].tolist(), lo[order].tolist(), hi[order].tolist()):
        if out and out[-1][0] == f and out[-1][1] == o and a <= out[-1][3]:
            out[-1][3] = max(out[-1][3], b)
        else:
            out.append([f, o, a, b])
    arr = np.array(out, dtype=np.float64).reshape(-1, 4)
    return WobbleTable(face=arr[:, 0].astype(np.int64), outcome=arr[:, 1].astype(np.int64), lo=arr[:, 2], hi=arr[:, 3])
