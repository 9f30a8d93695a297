"""The best yields (analyzer/yields.py) replayed in a rigid-body simulator (MuJoCo).

For each part, the pose with the highest best yield among those the planner cannot force
(and a strategy brings the part to more often than it lies there as dropped) has its best
strategy replayed: the part is dropped in a random orientation (``--drops`` times) or
placed on every resting face (``--per-face`` times each), and each step is wobbled as
often as its repetitions, at its tilt.  The share of replays that end in the pose is printed beside the plan's own
odds for the same starts and counts (``ReplayResult.model_success_rate``: its wobble
kernels) and its settled yield.  The simulator knows nothing of the model.

    python validation/best_yields_mujoco.py                  # the tables in validation/README.md
    python validation/best_yields_mujoco.py --model dynamic  # the dynamic model's (at its 20 s ramps)
    python validation/best_yields_mujoco.py --only angle_block --drops 40 --per-face 4

Angles in degrees at every interface.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from analyzer import PlanParams, analyze_part
from analyzer.meshio import load_mesh
from analyzer.simulate.body import rigid_part
from analyzer.simulate.mujoco_model import SETTINGS, MujocoTable
from analyzer.simulate.replay import replay
from analyzer.simulate.run import plan_settings
from analyzer.simulate.schedule import best_yield_schedule
from analyzer.yields import best_yields

ROOT = Path(__file__).resolve().parent.parent
PARTS = {"angle_block": ROOT / "tests" / "meshes" / "angle_block.STL",
         "featuretype": ROOT / "tests" / "meshes" / "featuretype.STL",
         "pebble": ROOT / "catalogs" / "demo" / "misc" / "pebble.stl"}


def best_pose(plan):
    """The highest best yield among the poses the planner cannot force and a strategy
    brings the part to more often than it lies there as dropped (None if there is none);
    a quasi-static plan's too (``any_model``: the table's physical rows)."""
    entries = [b for b in best_yields(plan, any_model=True).poses if not b.forced and b.actions]
    return max(entries, key=lambda b: (b.settled, -b.pose)) if entries else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", help="only the parts whose name contains this")
    ap.add_argument("--drops", type=int, default=60, help="random drops per part (default 60)")
    ap.add_argument("--per-face", type=int, default=5, help="replays from each resting face (default 5)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default="physical", help="the planner's transition model (default physical)")
    args = ap.parse_args(argv)
    print(f"MuJoCo, model {args.model}, seed {args.seed}, {args.drops} drops and {args.per_face} replays per "
          "resting face\n")
    print("| part | pose (faces) | strategy (tilts; repetitions) | settled yield | as dropped | "
          "from random drops: ended in the pose (the model expects) | from every resting face: ended (expects) | s |")
    print("|---|---|---|---|---|---|---|---|")
    for name, path in PARTS.items():
        if args.only and args.only not in name:
            continue
        t0 = time.time()
        mesh = load_mesh(path)
        plan = analyze_part(mesh, params=PlanParams(model=args.model))
        entry = best_pose(plan)
        if entry is None:
            print(f"| {name} | no pose gains from a strategy |" + " |" * 6)
            continue
        sched, counts = best_yield_schedule(plan, entry.pose, any_model=True)
        settings = plan_settings(plan, SETTINGS)
        table = MujocoTable(rigid_part(plan, mesh, settings.size), settings)
        dropped = replay(table, sched, name, settings=settings, wobbles=counts, drops=args.drops, seed=args.seed)
        placed = [replay(table, sched, name, settings=settings, wobbles=counts, seed=args.seed + 1 + i)
                  for i in range(args.per_face)]
        n_placed = sum(len(r.starts) for r in placed)
        ok_placed = sum(r.n_success for r in placed)
        exp_placed = sum(r.model_success_rate * len(r.starts) for r in placed)
        tilts = ", ".join(f"{math.degrees(s.tilt):.2f}°" for s in entry.odds.steps)
        as_dropped = float(plan.probabilities.start[list(entry.faces)].sum())
        print(f"| {name} | {entry.pose} ({', '.join(map(str, entry.faces))}) | {list(entry.actions)} ({tilts}; "
              f"{'+'.join(map(str, counts))}) | {100 * entry.settled:.1f} % | {100 * as_dropped:.1f} % | "
              f"{dropped.n_success}/{len(dropped.starts)} ({dropped.model_success_rate * len(dropped.starts):.1f}) | "
              f"{ok_placed}/{n_placed} ({exp_placed:.1f}) | {time.time() - t0:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
