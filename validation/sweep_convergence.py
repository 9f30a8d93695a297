"""Does the dynamic model's sweep converge in its grid of downhill directions?

``analyzer.sweep`` samples DIRECTIONS (2,880; 720 until 2026-12-25) evenly spaced downhill directions per resting
face, plus the corner and edge directions, and bisects every boundary between signatures.
It assumes that no run of directions narrower than the grid step hides between two
directions with the same signature (docs/theory.md, "One wobble, every direction"). This
script tests that assumption: it makes each part's wobble table and dynamic plan with the
grid 1, 2, 4, ... times as fine, and compares them with the finest:

* the (face, outcome) tilt ranges of the finest table that a coarser one lacks: how many
  pairs, their tilt degrees summed and the largest one (a transition the planner's graph
  then misses at those tilts);
* what a coarser table has beyond the finest (found by a boundary's bisection that the
  finer grid did not make);
* the recommended strategy (its tilts and target faces) and its yield, to see whether the
  plan a user gets depends on the grid.

Parts: those of replay_plans.py but the coin, the 100-point polytope of bench_dynamic.py
(seed 3) and idler_riser.STL (tests/meshes).

    python validation/sweep_convergence.py [--base 720] [--factors 1,2,4,8] [--only NAME]

CPU seconds are the table's and the whole dynamic plan's (``analyze_part``), per grid.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from analyzer import PlanParams, analyze_part, sweep  # noqa: E402
from analyzer.dynamics import rigid_part  # noqa: E402
from analyzer.meshio import load_mesh  # noqa: E402
from analyzer.serialize import plan_to_dict  # noqa: E402
from analyzer.shapes import convex_mesh, random_polytope  # noqa: E402
from replay_plans import parts as replay_parts  # noqa: E402

DYNAMIC = PlanParams(model="dynamic")


def parts():
    for name, mesh, com in replay_parts():
        if "coin" not in name:
            yield name, mesh, com
    yield "random polytope (seed 3, 100 points)", convex_mesh(random_polytope(np.random.default_rng(3), 100)), None
    yield "tests/meshes idler_riser.STL", load_mesh(HERE.parent / "tests" / "meshes" / "idler_riser.STL"), None


def ranges(plan) -> dict:
    """{(face, outcome): [(lo, hi), ...]} of the plan's wobble table (radians), and its CPU
    seconds (the table made again, alone)."""
    part = rigid_part(plan.faces, plan.com, plan.gyration, plan.params.restitution, plan.params.stable_tol)
    start = time.process_time()
    table = sweep.wobble_table(part, np.flatnonzero(plan.transitions.stable))
    cpu = time.process_time() - start
    out: dict = {}
    for f, o, lo, hi in zip(table.face.tolist(), table.outcome.tolist(), table.lo.tolist(), table.hi.tolist()):
        out.setdefault((f, o), []).append((lo, hi))
    return out, cpu


def lacking(a: dict, b: dict) -> tuple:
    """(pairs, degrees, largest): the (face, outcome) tilt ranges of ``a`` that ``b`` does not
    cover: how many pairs, their degrees summed and the largest single range."""
    pairs, total, largest = set(), 0.0, 0.0
    for key, intervals in a.items():
        for lo, hi in intervals:
            pieces = [(lo, hi)]
            for blo, bhi in b.get(key, []):
                pieces = [q for s, e in pieces
                          for q in ([(s, e)] if bhi <= s or blo >= e else [(s, min(e, blo)), (max(s, bhi), e)])
                          if q[1] - q[0] > 1e-9]
            if pieces:
                pairs.add(key)
                total += sum(e - s for s, e in pieces)
                largest = max(largest, max(e - s for s, e in pieces))
    return len(pairs), float(np.degrees(total)), float(np.degrees(largest))


def summary(doc: dict) -> str:
    rec = doc.get("recommended") or {}
    if not rec.get("strategy"):
        return "no strategy"
    tilts = ", ".join(f"{t:.2f}°" for t in rec["tilts_deg"])
    return f"{tilts} → {rec['faces']}, yield {rec.get('yield', float('nan')):.4f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", default="1,2,4,8", help="grid refinements, the last the reference")
    ap.add_argument("--only", default=None, help="parts whose name contains this")
    ap.add_argument("--base", type=int, default=sweep.DIRECTIONS, help="the coarsest grid (directions per face)")
    args = ap.parse_args()
    factors = [int(x) for x in args.factors.split(",")]
    base, default = args.base, sweep.DIRECTIONS
    print("| part | grid | table rows | lacks against the finest (pairs, degrees, largest) | beyond the finest "
          "| plan (tilts → faces, yield) | table s | plan s |")
    print("|---|---|---|---|---|---|---|---|")
    for name, mesh, com in parts():
        if args.only and args.only not in name:
            continue
        rows = []
        for factor in factors:
            sweep.DIRECTIONS = base * factor
            start = time.process_time()
            plan = analyze_part(mesh, com=com, params=DYNAMIC)
            doc = plan_to_dict(plan)
            plan_cpu = time.process_time() - start
            table, table_cpu = ranges(plan)
            rows.append((factor, table, table_cpu, plan_cpu, summary(doc)))
        sweep.DIRECTIONS = default
        finest = rows[-1][1]
        for factor, table, table_cpu, plan_cpu, plan in rows:
            count = sum(len(v) for v in table.values())
            miss, extra = lacking(finest, table), lacking(table, finest)
            print(f"| {name} | {base * factor} | {count} | {miss[0]}, {miss[1]:.2f}°, {miss[2]:.3f}° | {extra[0]}, {extra[1]:.2f}° "
                  f"| {plan} | {table_cpu:.1f} | {plan_cpu:.1f} |", flush=True)


if __name__ == "__main__":
    main()
