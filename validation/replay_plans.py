"""Re-measure issue 12's table: every part's recommended strategy replayed in a rigid-body
simulator from every resting face, with 15 and 40 random-axis wobbles per step.

Parts: the demo catalog's misc/tetrahedron, misc/pebble and brackets/l_bracket; random
polytopes A, B, C (``analyzer.shapes.random_polytope`` with the seeds below); the paper's
coin (``analyzer.shapes.Coin``, centre of mass 0.05 below the middle).

    python validation/replay_plans.py --model physical              # MuJoCo (the package's settings)
    python validation/replay_plans.py --model physical --engine pybullet   # the cross-check
    python validation/replay_plans.py --model dynamic               # the dynamic model's plans

Prints a markdown table (and ``--json PATH`` writes every replay's document).  A wobble is
"outside the model" when it leaves the part on a face the plan's model does not allow
from the face it started on at that step's tilt; "still moving" when the part had not come
to rest ``SimSettings.settle_s`` (120 s) after the table was flat again (a coin rolling away
like a wheel).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from analyzer import PlanParams, analyze_part
from analyzer.meshio import load_mesh
from analyzer.shapes import Coin, convex_mesh, random_polytope
from analyzer.simulate.body import rigid_part
from analyzer.simulate.mujoco_model import SETTINGS
from analyzer.simulate.replay import replay
from analyzer.simulate.run import plan_repetitions
from analyzer.simulate.schedule import recommended_schedule

DEMO = Path(__file__).resolve().parent.parent / "catalogs" / "demo"

#: Random polytopes: (seed, points) for random_polytope(numpy.random.default_rng(seed), points),
#: chosen for strategies of one, two and three wobbles (windows over 1 deg).
POLYTOPES = {"A": (22, 12), "B": (21, 16), "C": (38, 16)}


def parts():
    """(name, mesh, com) of every part of the table."""
    for name in ("misc/tetrahedron", "misc/pebble", "brackets/l_bracket"):
        yield f"catalogs/demo {name}", load_mesh(DEMO / f"{name}.stl"), None
    for label, (seed, n) in POLYTOPES.items():
        yield f"random polytope {label} (seed {seed}, {n} points)", \
            convex_mesh(random_polytope(np.random.default_rng(seed), n)), None
    coin = Coin()
    yield "the paper's coin", coin.mesh(), coin.com


def engine_factory(name: str):
    if name == "mujoco":
        from analyzer.simulate.mujoco_model import MujocoTable
        return MujocoTable
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from pybullet_table import PybulletTable
    return PybulletTable


def needed_tilt(schedule, a, b) -> float | None:
    """The smallest tilt (degrees) at which the plan's model lets one wobble take the part
    from face ``a`` to face ``b`` (None if never)."""
    sp = schedule.plan.spectrum
    for k in range(sp.m + 1):
        if b in schedule.allowed(a, k):
            return 0.0 if k == 0 else math.degrees(sp.levels[k - 1])
    return None


def traced(schedule, result) -> str:
    """The wobbles outside the model, most frequent first, with the tilt the model needs."""
    parts = []
    for (step, a, b), c in sorted(result.outside().items(), key=lambda kv: (-kv[1], str(kv[0]))):
        tilt = math.degrees(schedule.steps[step].tilt)
        if a is None or b is None:
            parts.append(f"{a if a is not None else 'none'}→{b if b is not None else 'none'} ×{c} at {tilt:.2f}°")
            continue
        need = needed_tilt(schedule, a, b)
        parts.append(f"{a}→{b} ×{c} at {tilt:.2f}° (needs {need:.2f}°)" if need is not None
                     else f"{a}→{b} ×{c} at {tilt:.2f}° (never in the model)")
    return "; ".join(parts) or "none"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="physical", help="the planner's transition model (default physical)")
    ap.add_argument("--engine", choices=("mujoco", "pybullet"), default="mujoco")
    ap.add_argument("--wobbles", default="15,40",
                    help="wobbles per step, comma-separated (default 15,40); 'plan': each step's repetitions")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", help="only the parts whose name contains this")
    ap.add_argument("--json", metavar="PATH", help="write every replay's document here")
    ap.add_argument("--ramp", type=float, default=SETTINGS.ramp_s,
                    help=f"seconds of each cosine ramp up and down (default {SETTINGS.ramp_s:g}, the issue's)")
    args = ap.parse_args(argv)
    settings = replace(SETTINGS, ramp_s=args.ramp)
    counts = [k if k == "plan" else int(k) for k in args.wobbles.split(",")]
    make = engine_factory(args.engine)
    docs, notes = [], []
    head = " | ".join(f"ended as planned ({k}; the model expects)" for k in counts)
    outside_head = " | ".join(f"outside the model ({k}) | outside the kernel at the tilt ({k})" for k in counts)
    print(f"model {args.model}, engine {args.engine}, seed {args.seed}, ramps {settings.ramp_s:g} s\n")
    print(f"| part | strategy (tilts) | {head} | {outside_head} | still moving | unhealthy | s |")
    print("|---|---|" + "---|" * (3 * len(counts) + 3))
    for name, mesh, com in parts():
        if args.only and args.only not in name:
            continue
        t0 = time.time()
        plan = analyze_part(mesh, com=com, params=PlanParams(model=args.model))
        schedule = recommended_schedule(plan)
        if schedule is None:
            print(f"| {name} | no strategy |" + " |" * (3 * len(counts) + 3))
            continue
        body = rigid_part(plan, mesh, settings.size)
        table = make(body, settings)
        results = [replay(table, schedule, name, wobbles=plan_repetitions(plan) if k == "plan" else k, seed=args.seed,
                          settings=settings, engine_name=args.engine) for k in counts]
        tilts = ", ".join(f"{math.degrees(s.tilt):.2f}°" for s in schedule.steps)
        # Beside each count, what the plan's own wobble kernels expect of the same starts.
        ended = " | ".join(f"{r.n_success}/{len(r.starts)} ({r.model_success_rate * len(r.starts):.1f})"
                           for r in results)
        outside = []
        for r in results:
            n_out, n = sum(r.outside().values()), len(r.all_wobbles())
            outside.append(f"{n_out} of {n} ({100 * n_out / n:.1f} %)")
            off = r.to_dict()["wobbles_outside_kernel"]
            outside.append("—" if off is None else f"{off} ({100 * off / n:.1f} %)")
        moving = "/".join(str(sum(not w.at_rest for w in r.all_wobbles())) for r in results)
        unhealthy = "/".join(str(r.n_unhealthy()) for r in results)
        print(f"| {name} | {tilts} | {ended} | {' | '.join(outside)} | {moving} | {unhealthy} | "
              f"{time.time() - t0:.0f} |", flush=True)
        for r in results:
            docs.append(r.to_dict())
        notes.append(f"- {name} ({counts[-1]} wobbles): {traced(schedule, results[-1])}")
    print("\nWobbles outside the model (from→to, count, the step's tilt, the tilt the model needs):\n")
    print("\n".join(notes))
    if args.json:
        Path(args.json).write_text(json.dumps(docs, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
