"""Whole wobbles of polytope C: the dynamic model, MuJoCo and the event model side by side.

Polytope C (validation/replay_plans.py's seed 38, 16 points) is where the dynamic model's
plan fails most in MuJoCo. The plan's first step wobbles at 27.50°, and the part leaves its
target faces. This script replays that step's single wobble from start faces 2, 3 and 6 in
N downhill directions each (evenly spaced in ``sweep.directions``' basis). It compares where
each model ends:

* the planner's dynamic model: ``sweep.simulate`` + ``outcomes_at`` (dynamics.rise + descend);
* MuJoCo: ``analyzer.simulate``'s table, as a replay runs it (place, settle, one wobble of
  ``--ramp`` s cosine ramps and SETTINGS' hold), the end face by the replay's tolerances;
* the event model (validation/event_tips.py) under the same wobble's gravity
  (``WobbleGravity``, time in units of sqrt(1 m / g)).

All three use the simulator's body (``analyzer.simulate.body.rigid_part`` at 1 m): its
centre of mass and inertia.

    python validation/event_wobbles.py [--n 36] [--ramp 2] [--faces 2,3,6] [--tilt DEG]

About 3 min of CPU at the defaults, nearly all of it the event model's. Results are in
validation/README.md.
"""
from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import event_tips as et  # noqa: E402
from replay_plans import POLYTOPES  # noqa: E402

from analyzer import PlanParams, analyze_part, dynamics  # noqa: E402
from analyzer.shapes import convex_mesh, random_polytope  # noqa: E402
from analyzer.simulate.body import rigid_part  # noqa: E402
from analyzer.simulate.mujoco_model import SETTINGS, MujocoTable  # noqa: E402
from analyzer.simulate.orientation import face_tolerances, resting_face, resting_rotation  # noqa: E402
from analyzer.simulate.schedule import recommended_schedule  # noqa: E402
from analyzer.simulate.wobble import Wobble  # noqa: E402
from analyzer.sweep import directions, outcomes_at, simulate  # noqa: E402

#: Model time units per second for a part of 1 m.
UNITS_PER_S = math.sqrt(9.81)
#: After the wobble the event model waits this long (s) on the flat table for the part to stop.
SETTLE_S = 60.0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--faces", default="2,3,6", help="start faces (default 2,3,6)")
    ap.add_argument("--n", type=int, default=36, help="downhill directions per start face (default 36)")
    ap.add_argument("--ramp", type=float, default=SETTINGS.ramp_s,
                    help=f"seconds of each cosine ramp (default {SETTINGS.ramp_s:g}, the replay's)")
    ap.add_argument("--tilt", type=float, help="the wobble's tilt in degrees (default the plan's first step's)")
    args = ap.parse_args(argv)
    settings = replace(SETTINGS, ramp_s=args.ramp)
    seed, points = POLYTOPES["C"]
    mesh = convex_mesh(random_polytope(np.random.default_rng(seed), points))
    plan = analyze_part(mesh, params=PlanParams(model="dynamic"))
    body = rigid_part(plan, mesh, settings.size)
    faces = plan.faces
    # The simulator's centre of mass and inertia, back in mesh units for the dynamic model.
    rigid = dynamics.rigid_part(faces, body.com / body.scale, body.inertia / body.scale ** 2)
    tilt = recommended_schedule(plan).steps[0].tilt if args.tilt is None else math.radians(args.tilt)
    table = MujocoTable(body, settings)
    tol = face_tolerances(faces.normals, faces.edges, settings.face_tol)
    event_body = et.body(np.asarray(body.vertices), body.com, body.inertia, faces.normals)
    gravity = et.WobbleGravity(tilt, settings.ramp_s * UNITS_PER_S, settings.hold_s * UNITS_PER_S)
    which = "the plan's first" if args.tilt is None else "a"
    print(f"polytope C, {which} wobble at {math.degrees(tilt):.2f}°, ramps {settings.ramp_s:g} s, "
          f"{args.n} directions per start face\n")
    print("| start face | the dynamic model ends on | MuJoCo ends on | the event model ends on | "
          "event = MuJoCo | dynamic = MuJoCo |")
    print("|---|---|---|---|---|---|")
    fmt = lambda c: ", ".join(f"{f}×{n}" for f, n in sorted(c.items()))  # noqa: E731
    escapes = []
    for face in (int(f) for f in args.faces.split(",")):
        basis, _ = directions(rigid, face)
        psi = 2 * np.pi * (np.arange(args.n) + 0.5) / args.n - np.pi
        D = np.cos(psi)[:, None] * basis[0] + np.sin(psi)[:, None] * basis[1]
        model = outcomes_at(simulate(rigid, np.full(args.n, face), psi, {face: basis}), [tilt])[0].tolist()
        sim, event = [], []
        n = faces.normals[face]
        for k in range(args.n):
            table.place(resting_rotation(n))
            table.settle()
            down = table.rotation() @ D[k]
            _, at_rest = table.wobble(Wobble(tilt, math.atan2(down[1], down[0]), settings.ramp_s, settings.hold_s))
            end = resting_face(faces.normals, tol, table.rotation())
            sim.append(end if (at_rest and end is not None) else -1)
            R0 = np.column_stack([D[k], np.cross(-n, D[k]), -n]).T   # face down, D downhill (+x)
            event.append(et.run(event_body, R0, gravity, t_max=gravity.duration + SETTLE_S * UNITS_PER_S,
                                max_events=5000).face)
        print(f"| {face} | {fmt(Counter(model))} | {fmt(Counter(sim))} | {fmt(Counter(event))} | "
              f"{sum(e == s for e, s in zip(event, sim))}/{args.n} | {sum(m == s for m, s in zip(model, sim))}/{args.n} |",
              flush=True)
        target = set(model)
        escapes += [(face, k, math.degrees(psi[k]), model[k], sim[k], event[k])
                    for k in range(args.n) if sim[k] not in target]
    print("\nMuJoCo ends outside the faces the dynamic model ends on from that start:\n")
    print("| start | direction (deg) | dynamic | MuJoCo | event |")
    print("|---|---|---|---|---|")
    for face, _, deg, m, s, e in escapes:
        print(f"| {face} | {deg:.1f} | {m} | {s} | {e} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
