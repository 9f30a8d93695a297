"""Check the drop and wobble probabilities (analyzer/drop.py, analyzer/wobble.py, and the
dynamic model's kernel, analyzer/sweep.py) against a
rigid-body simulator (MuJoCo), independently of the analyzer's code: MuJoCo decides where a
dropped or wobbled part comes to rest; the script only counts and compares.

The scene is validation/tipping_mujoco.py's (friction 50, elliptic cones, no-slip solver,
stiff contacts, gravity turned instead of the table), with any convex part: its hull as one
convex mesh geom, its centre of mass and the uniform solid's inertia set explicitly.

* **Drops**: the part starts at rest in a uniformly random orientation, its lowest point
  just above the table, and is simulated until it stops moving; the face it rests on is the
  one whose outward normal points most nearly down.
* **Wobbles**: the part starts at rest on a face; gravity turns to the tilt about a random
  horizontal axis on a cosine ramp, is held, turns back and the part settles; the face it
  ends on is counted.

Each is run twice: ``damped`` (a strong damping on the part's free joint: it creeps, the
quasi-static assumption the models make) and ``free`` (no damping: it carries momentum, as
a real part does).  Counts are compared with the model's probabilities as z-scores
(binomial standard errors).  Angles in degrees at every interface.

    python validation/probabilities_mujoco.py            # the README's table, ~15 min on 2 cores
    python validation/probabilities_mujoco.py --quick    # a few minutes
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from tipping_mujoco import G, SimConfig  # noqa: E402  (the validated contact settings)

from analyzer import PlanParams, analyze_part, wobble_kernel  # noqa: E402
from analyzer.feeder import Feeder  # noqa: E402
from analyzer.shapes import box, convex_mesh, prism, random_polytope  # noqa: E402
from analyzer.wobble import kernel, settled_landing, tilted_landing, tips  # noqa: E402

#: Free-joint damping of the ``damped`` runs (N m s per rad and N s per m, mass 1).
DAMPING = 2.0
REST_SPEED = 1e-3   # below this (rad/s and length/s) for REST_S the part is at rest
REST_S = 0.3


@dataclass(frozen=True)
class Part:
    name: str
    vertices: np.ndarray
    com: tuple | None = None


def parts() -> list:
    rng = np.random.default_rng(7)
    out = [Part("box 2x1x1", np.asarray(box(2, 1, 1).vertices)),
           Part("hexagonal prism", np.asarray(prism(6, 1.0, 0.8).vertices))]
    for label in ("A", "B"):
        pts = random_polytope(rng, 10)
        w = rng.dirichlet(np.ones(len(pts)))
        out.append(Part(f"random polytope {label}", pts, tuple(0.6 * pts.mean(axis=0) + 0.4 * (w @ pts))))
    ft = HERE.parent / "tests" / "meshes" / "featuretype.STL"
    import trimesh
    out.append(Part("featuretype.STL", np.asarray(trimesh.load(ft, force="mesh").vertices)))
    return out


def inertia_about(hull_vertices: np.ndarray, com) -> np.ndarray:
    """The scene's inertia per unit mass: the uniform solid's, about the given centre of
    mass (parallel axes), which MuJoCo takes as the body's central inertia."""
    solid = convex_mesh(hull_vertices)
    inertia = solid.moment_inertia / solid.volume  # unit mass, about the solid's centroid
    shift = np.asarray(com) - solid.center_mass
    return inertia + (shift @ shift * np.eye(3) - np.outer(shift, shift))


def mjcf(hull_vertices: np.ndarray, com: np.ndarray, damping: float, cfg: SimConfig) -> str:
    verts = " ".join(f"{v:.17g}" for v in hull_vertices.ravel())
    inertia = inertia_about(hull_vertices, com)
    full = " ".join(f"{v:.17g}" for v in inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])
    c = " ".join(f"{v:.17g}" for v in com)
    contact = f'friction="{cfg.friction} 0.005 0.0001" condim="3" solref="{2 * cfg.timestep} 1"'
    return f"""<mujoco model="drop">
  <option timestep="{cfg.timestep}" cone="elliptic" impratio="10" noslip_iterations="30" gravity="0 0 -{G}"/>
  <asset><mesh name="part" vertex="{verts}"/></asset>
  <worldbody>
    <geom name="table" type="box" size="200 200 1" pos="0 0 -1" {contact}/>
    <body name="part"><joint type="free" damping="{damping}"/>
      <inertial pos="{c}" mass="1" fullinertia="{full}"/>
      <geom name="part" type="mesh" mesh="part" {contact}/>
    </body>
  </worldbody>
</mujoco>"""


class Sim:
    def __init__(self, plan, damping: float, cfg: SimConfig = SimConfig()):
        self.plan = plan
        self.hull = np.unique(np.vstack(plan.faces.polygons), axis=0)
        self.model = mujoco.MjModel.from_xml_string(mjcf(self.hull, plan.com, damping, cfg))
        self.data = mujoco.MjData(self.model)
        self.cfg = cfg
        self.size = float(plan.faces.size)

    def place(self, rotation: np.ndarray, gap: float) -> None:
        """Body orientation ``rotation`` (3x3, body to world), lowest point ``gap`` above z = 0."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rotation.ravel())
        low = (self.hull @ rotation.T)[:, 2].min()
        d.qpos[:3] = [0.0, 0.0, gap - low]
        d.qpos[3:7] = quat
        mujoco.mj_forward(m, d)

    def gravity(self, tilt: float, azimuth: float) -> None:
        s = math.sin(tilt)
        self.model.opt.gravity[:] = [G * s * math.cos(azimuth), G * s * math.sin(azimuth), -G * math.cos(tilt)]

    def run(self, seconds: float) -> None:
        n = max(1, round(seconds / self.model.opt.timestep))
        mujoco.mj_step(self.model, self.data, nstep=n)

    def settle(self, limit_s: float) -> bool:
        """Step until the part has been still for REST_S (True) or ``limit_s`` passed."""
        dt = self.model.opt.timestep
        chunk = max(1, round(0.02 / dt))
        still, t = 0.0, 0.0
        while t < limit_s:
            mujoco.mj_step(self.model, self.data, nstep=chunk)
            t += chunk * dt
            v = self.data.qvel
            if np.abs(v[3:]).max() < REST_SPEED and np.abs(v[:3]).max() < REST_SPEED * self.size:
                still += chunk * dt
                if still >= REST_S:
                    return True
            else:
                still = 0.0
        return False

    def face(self) -> int:
        """The face whose outward normal points most nearly down."""
        rot = self.data.xmat[self.model.body("part").id].reshape(3, 3)
        down = rot.T @ np.array([0.0, 0.0, -1.0])
        return int(np.argmax(self.plan.faces.normals @ down))

    def rest_on(self, face: int) -> None:
        """The part at rest on ``face``, just touching the table."""
        n = self.plan.faces.normals[face]
        rot = _rotation_to(n, np.array([0.0, 0.0, -1.0]))
        self.place(rot, 1e-6 * self.size)


def _rotation_to(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A rotation taking unit vector a to unit vector b."""
    v = np.cross(a, b)
    c = float(a @ b)
    if np.linalg.norm(v) < 1e-12:
        if c > 0:
            return np.eye(3)
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, q)
    return m.reshape(3, 3)


def drops(part: Part, damping: float, count: int, seed: int) -> tuple:
    plan = analyze_part(part.vertices, com=part.com)
    sim = Sim(plan, damping)
    rng = np.random.default_rng(seed)
    counts = np.zeros(plan.faces.n, dtype=int)
    unsettled = 0
    for _ in range(count):
        sim.gravity(0.0, 0.0)
        sim.place(random_rotation(rng), 1e-4 * sim.size)
        unsettled += not sim.settle(40.0)
        counts[sim.face()] += 1
    return counts, unsettled


def wobbles(part: Part, face: int, tilt_deg: float, damping: float, count: int, seed: int) -> tuple:
    plan = analyze_part(part.vertices, com=part.com)
    sim = Sim(plan, damping)
    rng = np.random.default_rng(seed)
    counts = np.zeros(plan.faces.n, dtype=int)
    unsettled = 0
    ramp = 2.0 if damping == 0 else 6.0
    tilt = math.radians(tilt_deg)
    for _ in range(count):
        sim.gravity(0.0, 0.0)
        sim.rest_on(face)
        sim.settle(2.0)
        az = rng.uniform(0, 2 * math.pi)
        steps = 200
        for k in range(steps):  # up, on a cosine profile
            sim.gravity(tilt * 0.5 * (1 - math.cos(math.pi * (k + 1) / steps)), az)
            sim.run(ramp / steps)
        sim.settle(ramp)  # held until still (or the ramp's time)
        for k in range(steps):  # back to flat
            sim.gravity(tilt * 0.5 * (1 + math.cos(math.pi * (k + 1) / steps)), az)
            sim.run(ramp / steps)
        sim.gravity(0.0, 0.0)
        unsettled += not sim.settle(20.0)
        counts[sim.face()] += 1
    return counts, unsettled


def z_scores(counts: np.ndarray, p: np.ndarray) -> np.ndarray:
    n = counts.sum()
    f = counts / n
    sigma = np.sqrt(np.maximum(p * (1 - p), 0.25 / n) / n)  # a floor where the model says 0 or 1
    return (f - p) / sigma


def _job(args):
    kind, part, extra, damping, count, seed = args
    t = time.perf_counter()
    if kind == "drop":
        out = drops(part, damping, count, seed)
    else:
        out = wobbles(part, *extra, damping, count, seed)
    return kind, part.name, extra, damping, out, time.perf_counter() - t


def wobble_cases(part: Part) -> list:
    """(face, tilt) cases: at the tilt of the first step of the part's smallest minimal
    outcome (for the box also the issue's 50 degrees), from the likely drop face (at least
    5 %) the wobble moves most."""
    plan = analyze_part(part.vertices, com=part.com, feeder=Feeder(max_tilt_deg=90))
    pr = plan.probabilities
    tilts = [50.0] if part.name.startswith("box") else []
    best = min(plan.outcomes, key=lambda s: len(s.outcome)) if plan.outcomes else None
    if best is not None and best.actions:
        tilts.append(math.degrees(dict(pr.tilts)[best.actions[0]]))
    likely = np.flatnonzero(pr.drop.probability >= 0.05)
    t = tips(plan.faces, plan.com, plan.transitions.stable)
    s = pr.drop.settles_on
    cases = []
    for tilt in tilts:
        stay = np.diag(kernel(t, math.radians(tilt), tilted_landing(s), s))
        cases.append((int(likely[np.argmin(stay[likely])]), tilt))
    return cases


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--drops", type=int, default=200, help="drops per part and setting")
    ap.add_argument("--wobbles", type=int, default=150, help="wobbles per case and setting")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="50 drops, 40 wobbles")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    if args.quick:
        args.drops, args.wobbles = 50, 40
    print(f"MuJoCo {mujoco.__version__}; damped = free-joint damping {DAMPING}; "
          f"{args.drops} drops and {args.wobbles} wobbles per case and setting; seed {args.seed}\n")
    jobs = []
    for part in parts():
        for damping in (DAMPING, 0.0):
            jobs.append(("drop", part, (), damping, args.drops, args.seed))
            for face, tilt in wobble_cases(part):
                jobs.append(("wobble", part, (face, tilt), damping, args.wobbles, args.seed))
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(_job, jobs))
    by_part = {p.name: p for p in parts()}
    for kind, name, extra, damping, (counts, unsettled), secs in results:
        part = by_part[name]
        plan = analyze_part(part.vertices, com=part.com, feeder=Feeder(max_tilt_deg=90))
        pr = plan.probabilities
        setting = "damped" if damping else "free"
        if kind == "drop":
            models = {"quasi-static": pr.drop.probability, "solid angle": pr.drop.solid_angle}
            title = f"{name}: drops, {setting}"
        else:
            face, tilt = extra
            t = tips(plan.faces, plan.com, plan.transitions.stable)
            s = pr.drop.settles_on
            th = math.radians(tilt)
            # The dynamic model with the scene's own inertia, at the same tilt.
            hull = np.unique(np.vstack(plan.faces.polygons), axis=0)
            dynamic = analyze_part(part.vertices, com=plan.com, params=PlanParams(model="dynamic"),
                                   feeder=Feeder(max_tilt_deg=90), inertia=inertia_about(hull, plan.com))
            models = {"tilted chain": kernel(t, th, tilted_landing(s), s)[face],
                      "one tip": kernel(t, th, settled_landing(s), s)[face],
                      "dynamic": wobble_kernel(dynamic, tilt)[face]}
            title = f"{name}: wobbles from face {face} at {tilt:.2f}°, {setting}"
        print(table(title, counts, models, unsettled, secs))
    return 0


def table(title: str, counts: np.ndarray, models: dict, unsettled: int, secs: float) -> str:
    n = counts.sum()
    shown = sorted(set(np.flatnonzero(counts).tolist()) | {f for p in models.values() for f in np.flatnonzero(p > 0.005)})
    head = "| face | simulated | " + " | ".join(f"{k} (z)" for k in models) + " |"
    lines = [f"**{title}** ({n} runs, {unsettled} not at rest in time, {secs:.0f} s)", "", head,
             "|---" * (2 + len(models)) + "|"]
    for f in shown:
        cells = [f"{models[k][f]:.3f} ({z_scores(counts, models[k])[f]:+.1f})" for k in models]
        lines.append(f"| {f} | {counts[f] / n:.3f} | " + " | ".join(cells) + " |")
    worst = {k: float(np.abs(z_scores(counts, p)).max()) for k, p in models.items()}
    tv = {k: 0.5 * float(np.abs(counts / n - p).sum()) for k, p in models.items()}
    lines.append("")
    lines.append("max |z|: " + ", ".join(f"{k} {v:.1f}" for k, v in worst.items())
                 + "; total variation distance: " + ", ".join(f"{k} {v:.3f}" for k, v in tv.items()) + "\n")
    return "\n".join(lines)


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    sys.exit(main())
