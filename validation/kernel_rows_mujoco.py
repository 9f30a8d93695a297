"""Rows of the dynamic model's wobble kernel against MuJoCo, on the table the plans are replayed on.

A replay that falls short of what the plan's kernels expect says that some probability is
wrong, not which. This script measures rows of the kernel directly. From each given start
face it runs N single wobbles at one tilt in ``analyzer.simulate``'s scene, at the ramps a
dynamic-model plan is replayed at (``plan_settings``: 20 s at 1 m). Each wobble starts afresh:
the part is placed on the face (a random yaw), settles, and is wobbled once in a random
downhill direction. The face it ends on is counted and compared with the row of
``analyzer.wobble_kernel`` for the part planned with ``--model dynamic``. The tilt defaults to
the first step of the plan's recommended strategy.

    python validation/kernel_rows_mujoco.py --part C --tilt 33.32 --faces 0,5,1,3 [--n 60] [--seed 7]
    python validation/kernel_rows_mujoco.py --part catalogs/demo/brackets/l_bracket.stl --faces 0,1
    python validation/kernel_rows_mujoco.py --part catalogs/demo/brackets/l_bracket.stl --faces 0,1 --engine pybullet

``--engine pybullet`` runs the same wobbles on Bullet (validation/pybullet_table.py, through
replay_plans.py's ``engine_factory``; validation only, ``pip install pybullet``).

About 0.8 s of CPU per wobble. z is (simulated - model) / the binomial standard error (floored
at half a count where the model says 0); TV is the total variation distance of the row. The
part is one of validation/replay_plans.py's random polytopes A, B and C, or a mesh file.
Results are in validation/README.md.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from replay_plans import POLYTOPES, engine_factory  # noqa: E402

from analyzer import PlanParams, analyze_part, wobble_kernel  # noqa: E402
from analyzer.meshio import load_mesh  # noqa: E402
from analyzer.shapes import convex_mesh, random_polytope  # noqa: E402
from analyzer.simulate.body import rigid_part  # noqa: E402
from analyzer.simulate.mujoco_model import SETTINGS  # noqa: E402
from analyzer.simulate.orientation import face_tolerances, resting_face, resting_rotation  # noqa: E402
from analyzer.simulate.run import plan_settings  # noqa: E402
from analyzer.simulate.schedule import recommended_schedule  # noqa: E402
from analyzer.simulate.wobble import Wobble  # noqa: E402

#: Model probabilities below this are left out of a row's table unless the simulator reaches the face.
SHOWN = 1e-4

#: Each engine's name in the table's header.
ENGINE_NAMES = {"mujoco": "MuJoCo", "pybullet": "PyBullet"}


def row_text(face: int, counts: Counter, n: int, model: np.ndarray) -> str:
    """One start face's markdown row: each end face as the simulator's share / the model's (z), over
    the wobbles that started on the face (``counts``: end face, None for no face at rest, or
    "left before the wobble")."""
    n = n - counts.get("left before the wobble", 0)
    ends = sorted({int(j) for j in np.flatnonzero(model > SHOWN)} | {k for k in counts if isinstance(k, int)})
    cells = []
    for j in ends:
        p, s = float(model[j]), counts.get(j, 0) / n
        se = math.sqrt(max(p * (1 - p), 0.25 / n) / n)
        cells.append(f"{j}: {s:.3f} / {p:.3f} ({(s - p) / se:+.1f})")
    moving = counts.get(None, 0)
    tv = 0.5 * (sum(abs(counts.get(j, 0) / n - float(model[j])) for j in range(len(model))) + moving / n)
    return f"| {face} | {n} | {'; '.join(cells)} | {moving} | {tv:.3f} |"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--part", default="C", help="random polytope A, B or C (default C), or a mesh file")
    ap.add_argument("--tilt", type=float, help="the wobble's tilt, degrees (default the plan's first step's)")
    ap.add_argument("--faces", required=True, help="start faces, comma-separated")
    ap.add_argument("--n", type=int, default=60, help="wobbles per start face (default 60)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--engine", choices=tuple(ENGINE_NAMES), default="mujoco",
                    help="the simulator (default mujoco; pybullet: validation/pybullet_table.py)")
    args = ap.parse_args(argv)
    if args.part in POLYTOPES:
        seed, points = POLYTOPES[args.part]
        mesh, name = convex_mesh(random_polytope(np.random.default_rng(seed), points)), f"polytope {args.part}"
    else:
        mesh, name = load_mesh(args.part), Path(args.part).stem
    plan = analyze_part(mesh, params=PlanParams(model="dynamic"))
    if args.tilt is None:
        schedule = recommended_schedule(plan)
        if schedule is None:
            raise SystemExit(f"{name}: no recommended strategy; give --tilt")
        args.tilt = math.degrees(schedule.steps[0].tilt)
    settings = plan_settings(plan, SETTINGS)
    table = engine_factory(args.engine)(rigid_part(plan, mesh, settings.size), settings)
    faces = plan.faces
    tol = face_tolerances(faces.normals, faces.edges, settings.face_tol)
    kernel = wobble_kernel(plan, args.tilt)
    tilt = math.radians(args.tilt)
    engine = ENGINE_NAMES[args.engine]
    print(f"{name}, one wobble at {args.tilt:.2f}°, ramps {settings.ramp_s:g} s, seed {args.seed}"
          + ("" if args.engine == "mujoco" else f", {engine}") + "\n")
    print(f"| start face | wobbles | end face: {engine} / the model (z) | no face at rest | TV |")
    print("|---|---|---|---|---|")
    for face in (int(f) for f in args.faces.split(",")):
        if not plan.transitions.stable[face]:
            raise SystemExit(f"face {face} is not a resting face of {name}")
        rng = np.random.default_rng([args.seed, face])
        counts: Counter = Counter()
        t0 = time.process_time()
        for _ in range(args.n):
            table.place(resting_rotation(faces.normals[face], rng.uniform(0, 2 * math.pi)))
            table.settle()
            if resting_face(faces.normals, tol, table.rotation()) != face:
                counts["left before the wobble"] += 1
                continue
            _, at_rest = table.wobble(Wobble(tilt, float(rng.uniform(0, 2 * math.pi)), settings.ramp_s,
                                             settings.hold_s))
            counts[resting_face(faces.normals, tol, table.rotation()) if at_rest else None] += 1
        print(row_text(face, counts, args.n, kernel[face]) + f" <!-- {time.process_time() - t0:.0f} s -->",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
