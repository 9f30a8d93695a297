"""Does the landing impact explain the dynamic model's one-tip misses?  (A diagnosis for
issue 12: validation/README.md, "Corner pivots at the landing".)

The dynamic model's impact (docs/theory.md, "The dynamic model", event 2) is Gauss's
principle for a plastic impact restricted to rotations about one edge of the landing face:
the post-impact twist is the M-orthogonal projection of the incoming twist onto the edge
rotation that keeps the most energy.  The landing face's corners also allow a *corner
pivot*: the part turning about one corner p (three degrees of freedom, infinite friction
holding p), every other corner of the face lifting or staying.  An edge rotation is a
corner pivot about either of its ends with two more constraints, so where a corner pivot is
admissible (the table's impulse at p pushes, no corner of the face moves into the table) it
keeps at least as much energy, often much more.  The model cannot follow the motion after
it (a heavy top about p until another corner lands), so this script only measures:

1. per part, over every fall (edge m, onto face dst[m]), how much more energy the best
   admissible corner pivot keeps than the model's edge rotation;
2. in dynamic_tips.py's one-tip check (MuJoCo, the trusted scene), whether the model and
   the simulator disagree more often where the first landing keeps more energy by a corner
   pivot than where it does not;
3. the same one-tip runs predicted by the model with each impact's kept energy raised to the
   corner pivot's (the part still turning about the model's edge): an upper bound on the
   energy a landing keeps, not a model of the motion.

    python validation/corner_impacts.py            # ~10 min CPU: the table in validation/README.md
    python validation/corner_impacts.py --part coin --directions 4
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import dynamic_tips  # noqa: E402

from analyzer import dynamics  # noqa: E402
from analyzer.hull import hull_faces  # noqa: E402

#: A corner pivot counts as keeping more energy when it keeps this much more than the edge.
MORE = 1.05


def _cross_matrix(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def corner_keep(faces, com, gyration) -> np.ndarray:
    """Per incoming motion of ``dynamics.RigidPart.keep``'s table (m < k: the fall over edge m onto
    dst[m]; m >= k: the rock back from edge m - k onto src[m - k]), the fraction of kinetic
    energy the best admissible impact keeps when the landing face may turn about one of its
    edges (the model's ``keep``) or pivot about one of its corners (restitution 1).

    Twists are (omega, v_com) per unit mass, metric M = diag(J, I); a pivot about corner p
    is the projection onto {v_com + omega x (p - c) = 0}: xi+ = xi - M^-1 A^T lam with
    A = [-(p - c)x, I], lam = (A M^-1 A^T)^-1 A xi, and the table's impulse on the part -lam."""
    rigid = dynamics.rigid_part(faces, com, gyration, 1.0)
    c = np.asarray(com, dtype=np.float64)
    M = np.zeros((6, 6))
    M[:3, :3], M[3:, 3:] = gyration, np.eye(3)
    Minv = np.linalg.inv(M)
    k = rigid.k
    out = rigid.keep.copy()
    for motion in range(2 * k):
        edge, sign = (motion, 1.0) if motion < k else (motion - k, -1.0)
        land = rigid.dst[edge] if motion < k else rigid.src[edge]
        a = rigid.ends[edge, 0]
        u = np.cross(rigid.normals[rigid.src[edge]], rigid.normals[rigid.dst[edge]])
        u /= np.linalg.norm(u)
        xi = sign * np.concatenate([-u, -np.cross(u, c - a)])
        t_in = xi @ M @ xi
        up = -rigid.normals[land]  # away from the table, body frame
        corners = faces.polygons[land]
        for p in corners:
            A = np.hstack([-_cross_matrix(p - c), np.eye(3)])
            lam = np.linalg.solve(A @ Minv @ A.T, A @ xi)
            after = xi - Minv @ A.T @ lam
            if -lam @ up < 0:  # the table would have to pull at p
                continue
            v = after[3:] + np.cross(after[:3], corners - c)
            if np.any(v @ up < -1e-9 * math.sqrt(t_in)):
                continue
            out[motion] = max(out[motion], (after @ M @ after) / t_in)
    return out


def landing_stats(part) -> tuple:
    """(falls, falls where a corner pivot keeps MORE x the edge's energy, median ratio,
    90th percentile) over every fall of ``part`` (a dynamic_tips.Part)."""
    faces = hull_faces(part.points)
    rigid = dynamics.rigid_part(faces, part.com, part.gyration, 1.0)
    edge_keep = rigid.keep[: rigid.k]
    cone = corner_keep(faces, part.com, part.gyration)[: rigid.k]
    lifted = edge_keep > 0
    ratio = cone[lifted] / edge_keep[lifted]
    more = int(np.sum(ratio > MORE)) + int(np.sum(cone[~lifted] > 0))
    return rigid.k, more, float(np.median(ratio)), float(np.percentile(ratio, 90))


def first_landing(rigid, face: int, D: np.ndarray) -> np.ndarray:
    """Per direction, the incoming motion of the first landing (the edge the first tip
    crosses)."""
    _, edge, _, _ = dynamics.ray(rigid, np.full(len(D), face), D)
    return edge


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--directions", type=int, default=12, help="downhill directions per resting face")
    ap.add_argument("--part", action="append", help="only this part (repeatable)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    cfg = dynamic_tips.SimConfig()
    rng = np.random.default_rng(args.seed)
    parts = dynamic_tips.load_parts(args.part)
    print("Every fall of each part (restitution 1): how much more energy the best corner pivot keeps\n")
    print("| part | falls | a corner pivot keeps > 1.05x the edge's | median ratio | 90th percentile |")
    print("|---|---|---|---|---|")
    for part in parts:
        k, more, med, p90 = landing_stats(part)
        print(f"| {part.name} | {k} | {more} ({100 * more / k:.0f} %) | {med:.3f} | {p90:.3f} |", flush=True)
    print(f"\nThe one-tip check (dynamic_tips.py, trusted scene, {args.directions} directions per face, "
          f"seed {args.seed}), split by the first landing\n")
    print("| part | directions | first landing keeps more by a corner pivot: agree | it does not: agree "
          "| the model with corner-pivot energies: agree |")
    print("|---|---|---|---|---|")
    totals = np.zeros(5, dtype=np.int64)
    for part in parts:
        rows = dynamic_tips.check(part, args.directions, cfg, dynamics.RESTITUTION, rng, trusted=True)
        faces = hull_faces(part.points)
        rigid = dynamics.rigid_part(faces, part.com, part.gyration, dynamics.RESTITUTION)
        cone = corner_keep(faces, part.com, part.gyration)
        raised = dataclasses.replace(rigid, keep=np.maximum(rigid.keep, cone * rigid.restitution**2))
        more_n = more_ok = less_n = less_ok = alt_ok = 0
        for face in sorted({r[0] for r in rows}):
            mine = [r for r in rows if r[0] == face]
            psi = np.radians([r[1] for r in mine])
            _, _, D = dynamic_tips.first_tips(rigid, face, psi)
            _, alt, _ = dynamic_tips.first_tips(raised, face, psi)
            edge = first_landing(rigid, face, D)
            for r, m, e in zip(mine, alt, edge):
                base = rigid.keep[e] / rigid.restitution**2
                more = cone[e] > MORE * base if base > 0 else cone[e] > 0
                ok = r[3] == r[4]
                if more:
                    more_n, more_ok = more_n + 1, more_ok + ok
                else:
                    less_n, less_ok = less_n + 1, less_ok + ok
                alt_ok += int(m) == r[4]
        n = more_n + less_n
        totals += [n, more_n, more_ok, less_ok, alt_ok]
        pct = lambda a, b: f"{a}/{b} ({100 * a / b:.0f} %)" if b else "0/0"
        print(f"| {part.name} | {n} | {pct(more_ok, more_n)} | {pct(less_ok, less_n)} | {pct(alt_ok, n)} |",
              flush=True)
    n, more_n, more_ok, less_ok, alt_ok = totals.tolist()
    print(f"\nall parts: {n} directions; agree where a corner pivot keeps more {more_ok}/{more_n}, "
          f"elsewhere {less_ok}/{n - more_n}; the model agrees on {more_ok + less_ok}/{n}, "
          f"with corner-pivot energies on {alt_ok}/{n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
