"""The best yields within a fixed cycle (analyzer/yields.py, ``cycle_search``) replayed in MuJoCo.

A line with a fixed cycle wobbles every step the same number of times (the feeder's
``wobbles_per_step``, 40 by default) whether or not the part has settled.  For one pose of
each part this replays, from random drops (or every resting face), the strategies of the pose's front within the
cycle (the best with 1, 2, ... steps, each step at the tilt the search chose) and, where the
planner forces the pose, the planner's own strategy at the plan's tilts within the same
cycle.  With ``--worst-start`` it also replays the pose's front for the worst start face
(the strategies that leave the pose least often from no face a part may start on), and
with ``--from-face F --repeats R`` every strategy starts R times on face F (a random yaw and
wobbles each time) instead.  Each row gives how many replays ended in the pose beside what
the dynamic model's wobble kernels expect for the same starts and counts
(``ReplayResult.model_success_rate``; ``probability.replay_odds``), the model's yield within
the cycle and its yield from the worst start face.  The simulator knows nothing of the model.

    python validation/cycle_yields_mujoco.py                         # the table in validation/README.md
    python validation/cycle_yields_mujoco.py --only C --drops 0 --max-steps 2    # from every resting face
    python validation/cycle_yields_mujoco.py --only angle --worst-start --from-face 0 --repeats 10

Angles in degrees at every interface.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from analyzer import PlanParams, analyze_part
from analyzer.feeder import Feeder
from analyzer.meshio import load_mesh
from analyzer.probability import replay_odds
from analyzer.shapes import convex_mesh, random_polytope
from analyzer.simulate.body import rigid_part
from analyzer.simulate.mujoco_model import SETTINGS, MujocoTable
from analyzer.simulate.orientation import face_tolerances
from analyzer.simulate.replay import replay, replay_start
from analyzer.simulate.run import plan_settings
from analyzer.simulate.schedule import cycle_schedule
from analyzer.yields import cycle_yields

ROOT = Path(__file__).resolve().parent.parent
#: (name, mesh maker, pose): polytopes C and B (validation/replay_plans.py's seeds 38 and 21,
#: 16 points), whose planner's strategies for poses 2 and 4 are certain once settled and not
#: within 40 wobbles a step; angle_block's pose 4, which no strategy forces.
PARTS = [("C", lambda: convex_mesh(random_polytope(np.random.default_rng(38), 16)), 2),
         ("B", lambda: convex_mesh(random_polytope(np.random.default_rng(21), 16)), 4),
         ("angle_block", lambda: load_mesh(ROOT / "tests" / "meshes" / "angle_block.STL"), 4)]


def strategies(cycle, pose: int, max_steps: int | None, worst_start: bool = False) -> tuple:
    """(the pose's CycleYield, [(label, CycleStrategy)]): the planner's strategy within the
    cycle (if it forces the pose), then the front's, then (``worst_start``) the worst start
    face's front's."""
    entry = next(c for c in cycle.poses if c.pose == pose)
    out = [("planner", entry.planner)] if entry.planner is not None else []
    fronts = [("front", entry.front)] + ([("worst-start front", entry.worst_front)] if worst_start else [])
    for label, front in fronts:
        # (A strategy met before, the planner's or the other front's, is replayed once.)
        out += [(label, e) for e in front if (max_steps is None or len(e.actions) <= max_steps)
                and not any((e.actions, e.tilts) == (o.actions, o.tilts) for _, o in out)]
    return entry, out


def from_face(table, sched, settings, face: int, repeats: int, counts, seed: int) -> tuple:
    """(ended in the pose, the model's expectation, per start its faces after each step and
    its wobbles outside the model's transitions) of ``repeats`` replays starting on ``face``
    (a random yaw and wobble directions each, seeds (seed, face, i))."""
    faces = sched.plan.faces
    tolerances = face_tolerances(faces.normals, faces.edges, settings.face_tol)
    runs = [replay_start(table, sched, faces.normals, tolerances, np.random.default_rng([seed, face, i]), counts,
                         settings, face) for i in range(repeats)]
    expected = repeats * replay_odds(sched.plan, tuple(s.tilt for s in sched.steps), sched.outcome, counts, [face])
    return sum(r.success for r in runs), expected, [(r.step_faces, sum(w.allowed is False for w in r.wobbles))
                                                    for r in runs]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", help="only the parts whose name contains this")
    ap.add_argument("--drops", type=int, default=13, help="random drops per strategy (default 13; 0: from every "
                    "resting face once instead, as the replay table of issue 12)")
    ap.add_argument("--max-steps", type=int, help="only the front's strategies of at most this many steps")
    ap.add_argument("--wobbles-per-step", type=int, default=Feeder().wobbles_per_step,
                    help="the cycle's wobbles a step (default the feeder's, %(default)s)")
    ap.add_argument("--worst-start", action="store_true", help="also the worst start face's front")
    ap.add_argument("--from-face", type=int, metavar="F", help="start every replay on face F (with --repeats)")
    ap.add_argument("--repeats", type=int, default=10, help="replays from --from-face per strategy (default 10)")
    ap.add_argument("--faces", action="store_true",
                    help="with --from-face: after each row, every start's faces after each step (and its "
                         "wobbles outside the model's transitions)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    starts = (f"{args.repeats} starts on face {args.from_face}" if args.from_face is not None
              else f"{args.drops} random drops" if args.drops else "every resting face")
    print(f"MuJoCo, model dynamic, seed {args.seed}, {starts} per strategy\n")
    print("| part | pose (faces) | strategy | actions (tilts) | wobbles a step | model's yield within the cycle | "
          "from the worst start face | settled | ended in the pose (the model expects) | s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, make, pose in PARTS:
        if args.only and args.only not in name:
            continue
        mesh = make()
        plan = analyze_part(mesh, params=PlanParams(model="dynamic"), feeder=Feeder(wobbles_per_step=args.wobbles_per_step))
        cycle = cycle_yields(plan)
        entry, chosen = strategies(cycle, pose, args.max_steps, args.worst_start)
        settings = plan_settings(plan, SETTINGS)
        table = MujocoTable(rigid_part(plan, mesh, settings.size), settings)
        for label, s in chosen:
            t0 = time.time()
            sched = cycle_schedule(plan, s, entry.faces)
            counts = (cycle.wobbles,) * len(s.actions)
            if args.from_face is not None:
                ended, expected, runs = from_face(table, sched, settings, args.from_face, args.repeats, counts,
                                                  args.seed)
                count = f"{ended}/{args.repeats} ({expected:.1f})"
            else:
                r = replay(table, sched, name, settings=settings, wobbles=counts, drops=args.drops or None,
                           seed=args.seed)
                count = f"{r.n_success}/{len(r.starts)} ({r.model_success_rate * len(r.starts):.1f})"
            tilts = ", ".join(f"{math.degrees(t):.2f}°" for t in s.tilts)
            print(f"| {name} | {pose} ({', '.join(map(str, entry.faces))}) | {label} | {list(s.actions)} ({tilts}) | "
                  f"{cycle.wobbles} | {100 * s.yield_:.2f} % | {100 * s.worst_yield:.2f} % (face {s.worst_face}) | "
                  f"{100 * s.settled:.2f} % | {count} | {time.time() - t0:.0f} |", flush=True)
            if args.faces and args.from_face is not None:
                for i, (after, outside) in enumerate(runs):
                    print(f"    start {i}: faces after each step {list(after)}, {outside} wobbles outside the model")
    return 0


if __name__ == "__main__":
    sys.exit(main())
