"""Does a corner roll explain the dynamic model's one-tip misses?  (A check that failed,
kept so that it can be re-run: validation/README.md, "The dynamic model's one-tip
transitions against MuJoCo".)

The dynamic model turns a falling part about one hull edge ab.  Both ends of the edge keep
the part only while the line of the force the table must supply (weight minus the centre
of mass's acceleration, whose component along the edge is the weight's) meets the table
within the segment: at a distance x0 + z (G . u) / (N / m g) along it from a, with x0 the
COM's position along the edge, z its height above the table, G the weight direction and
N / (m g) the normal force of ``dynamics.lifts_off``.  When x leaves [0, |ab|] one end
unloads and the part turns about the other: a corner roll, which the model does not
follow.  This script runs ``dynamic_tips.py``'s one-tip check (MuJoCo, the trusted scene)
and counts, among the directions whose first fall does not fly, how often the model and
the simulator disagree where the criterion fires during the first fall and where it does
not.  (The gyroscopic couple of a turn about a non-principal axis is left out.)

    python validation/corner_rolls.py [--part "polytope seed 2" ...]
"""
from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import dynamic_tips  # noqa: E402

from analyzer import dynamics  # noqa: E402
from analyzer.hull import hull_faces  # noqa: E402
from analyzer.sweep import directions  # noqa: E402


def corner_margin(rigid, d, G, samples: int = 32) -> np.ndarray:
    """Per fall over edge d from rest under weight direction G: the least distance of the
    force line's foot from the nearer end of the edge over the fall, over the edge's length
    (negative: outside the segment, a corner roll)."""
    a, b = rigid.ends[d, 0], rigid.ends[d, 1]
    length = np.linalg.norm(b - a, axis=1)
    along = (b - a) / length[:, None]
    x0 = np.einsum("ij,ij->i", rigid.wc[d], along)  # wc = ((c - a) . u) u, u = +-along
    gu = np.einsum("ij,ij->i", G, along)
    A, B, _ = dynamics._heights(rigid, d, G)
    n = rigid.normals[rigid.src[d]]
    An, Bn = -np.einsum("ij,ij->i", n, rigid.wa[d]), -np.einsum("ij,ij->i", n, rigid.wb[d])
    psi = rigid.beta[d][:, None] * np.linspace(0.0, 1.0, samples + 1)[None, :]
    c, s = np.cos(psi), np.sin(psi)
    kinetic = -(A[:, None] * (c - 1) + B[:, None] * s)
    z = An[:, None] * c + Bn[:, None] * s
    dz, dV = -An[:, None] * s + Bn[:, None] * c, -A[:, None] * s + B[:, None] * c
    normal = -z * 2 * np.maximum(kinetic, 0) / rigid.inertia[d][:, None] - dz * dV / rigid.inertia[d][:, None] \
        + np.einsum("ij,ij->i", G, n)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = x0[:, None] + z * gu[:, None] / normal
    margin = np.where(normal > 0, np.minimum(x, length[:, None] - x), np.nan)
    return np.nanmin(margin, axis=1) / length


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--part", action="append", help="a part of dynamic_tips.py (default: polytope seeds 2 and 3)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    counts = Counter()
    rng = np.random.default_rng(args.seed)
    for part in dynamic_tips.load_parts(args.part or ["polytope seed 2", "polytope seed 3"]):
        rows = dynamic_tips.check(part, 12, dynamic_tips.SimConfig(), dynamics.RESTITUTION, rng, trusted=True)
        rigid = dynamics.rigid_part(hull_faces(part.points), part.com, part.gyration)
        for face, az, _, model, sim, flies in rows:
            basis, _ = directions(rigid, face)
            D = (math.cos(math.radians(az)) * basis[0] + math.sin(math.radians(az)) * basis[1])[None, :]
            t_out, edge, _, _ = dynamics.ray(rigid, np.array([face]), D)
            G = dynamics.weight(rigid, np.array([face]), np.arctan2(t_out, rigid.height[face]), D)
            corner = bool(corner_margin(rigid, edge, G)[0] < 0)
            counts[flies, corner, model == sim] += 1
    print("| first fall | corner roll during it | directions | model and MuJoCo agree | disagree |")
    print("|---|---|---|---|---|")
    for flies in (False, True):
        for corner in (False, True):
            ok, bad = counts[flies, corner, True], counts[flies, corner, False]
            print(f"| {'flies' if flies else 'stays on the table'} | {'yes' if corner else 'no'} | {ok + bad} | "
                  f"{ok} | {bad} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
