"""Check the dynamic model's one-tip transitions against a rigid-body simulator (MuJoCo).

For every resting face of a part and a set of downhill directions, the part rests on that
face and the table tilts (gravity turns, as in validation/tipping_mujoco.py) to just past
the model's first-tip tilt for that direction, and is held there: the part tips, falls,
perhaps carries on over further edges, and stops (or rolls away).  The face it ends on is
compared with ``analyzer.dynamics``' prediction for the same face, direction and tilt.
The simulator knows nothing of the model: it gets the hull as a convex mesh, the centre of
mass and the inertia, and this script only compares.

Angles in degrees at every interface; lengths in the part's units, gravity 9.81.
Run ``python validation/dynamic_tips.py --help``; results in validation/README.md.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import trimesh

from analyzer import dynamics
from analyzer.angles import transition_angles
from analyzer.hull import hull_faces
from analyzer.mass import center_of_mass, gyration
from analyzer.meshio import load_mesh
from analyzer.shapes import Coin, random_polytope
from analyzer.sweep import directions

G = 9.81
ROOT = Path(__file__).resolve().parent.parent
#: The validation parts: the demo catalog's, the paper's coin, three random polytopes.
POLYTOPE_SEEDS = (1, 2, 3)


@dataclass(frozen=True)
class SimConfig:
    """Simulation settings (seconds of simulated time).  Friction, cones and solver as
    tipping_mujoco.py's; the contacts softer (its stiff ones inject energy at impacts:
    rocking_block.py)."""

    friction: float = 50.0
    timestep: float = 0.001
    solref_time: float = 0.02    # contact time constant
    solref_damp: float = 1.0     # contact damping ratio
    ramp_s: float = 2.0          # cosine ramp from flat to the hold tilt
    hold_s: float = 6.0
    past_deg: float = 0.05       # hold this far past the model's first-tip tilt
    moving: float = 1e-3         # speed (part sizes per second) below which it has stopped


@dataclass(frozen=True)
class Part:
    """A part for the check: hull faces, centre of mass, central inertia per unit mass."""

    name: str
    points: np.ndarray
    com: np.ndarray
    gyration: np.ndarray


def load_parts(names=None) -> list:
    """The validation parts (all, or those named)."""
    parts = []
    for rel in ("misc/tetrahedron", "misc/pebble", "brackets/l_bracket"):
        mesh = load_mesh(ROOT / "catalogs" / "demo" / f"{rel}.stl")
        faces = hull_faces(mesh.vertices)
        com, _, _ = center_of_mass(mesh, faces)
        parts.append(Part(rel, np.asarray(mesh.vertices), com, gyration(mesh, faces)[0]))
    coin = Coin()
    mesh = coin.mesh()
    parts.append(Part("coin", np.asarray(mesh.vertices), np.asarray(coin.com, dtype=float),
                      gyration(mesh, hull_faces(mesh.vertices))[0]))
    for seed in POLYTOPE_SEEDS:
        mesh = trimesh.convex.convex_hull(random_polytope(np.random.default_rng(seed), 12))
        parts.append(Part(f"polytope seed {seed}", np.asarray(mesh.vertices), np.asarray(mesh.center_mass),
                          gyration(mesh, hull_faces(mesh.vertices))[0]))
    return [p for p in parts if names is None or p.name in names]


def model_first_tips(part: Part, face: int, psi: np.ndarray, restitution: float):
    """Per direction: (first-tip tilt in degrees, face the part rests on after that tip's
    chain, or -1 if it rolls away), by ``analyzer.dynamics``."""
    faces = hull_faces(part.points)
    rigid = dynamics.rigid_part(faces, part.com, part.gyration, restitution)
    tilt, end, D = first_tips(rigid, face, psi)
    # Would the first fall need the table to pull (the part flies for a while)?
    t_out, edge, _, _ = dynamics.ray(rigid, np.full(len(psi), face), D)
    first_tilt = np.arctan2(t_out, rigid.height[face])
    flies = dynamics.lifts_off(rigid, edge, dynamics.weight(rigid, np.full(len(psi), face), first_tilt, D),
                               np.zeros(len(psi)))
    return tilt, end, D, faces, flies


def first_tips(rigid, face: int, psi: np.ndarray):
    """Per direction psi (radians, in ``sweep.directions``' basis of ``face``): (first-tip
    tilt in degrees or NaN, face the part rests on after that tip's chain or -1 if it rolls
    away, the body-frame directions D), by ``analyzer.dynamics`` with ``rigid``'s impacts."""
    basis, _ = directions(rigid, face)
    D = np.cos(psi)[:, None] * basis[0] + np.sin(psi)[:, None] * basis[1]
    up = dynamics.rise(rigid, np.full(len(psi), face), D, max_stages=1)
    tilt = np.full(len(psi), np.nan)
    end = np.full(len(psi), face)
    starts = np.searchsorted(up.pid, np.arange(len(psi)))
    tipped = np.diff(np.r_[starts, len(up.pid)]) > 1  # a stage after stage 0
    row = starts[tipped] + 1
    tilt[tipped] = np.degrees(up.phi[row])
    end[tipped] = np.where(up.tumbled[row], -1, up.face[row])
    return tilt, end, D


def scene(part: Part, faces, cfg: SimConfig) -> str:
    verts = " ".join(f"{v:.17g}" for v in np.vstack(faces.polygons).ravel())
    J = part.gyration
    full = " ".join(f"{v:.17g}" for v in (J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]))
    com = " ".join(f"{v:.17g}" for v in part.com)
    contact = (f'friction="{cfg.friction} 0.005 0.0001" condim="3" '
               f'solref="{cfg.solref_time} {cfg.solref_damp}"')
    return f"""<mujoco model="dynamic-tips">
  <option timestep="{cfg.timestep}" cone="elliptic" impratio="10" noslip_iterations="30" gravity="0 0 -{G}"/>
  <asset><mesh name="hull" vertex="{verts}"/></asset>
  <worldbody>
    <geom name="table" type="box" size="500 500 1" pos="0 0 -1" {contact}/>
    <body name="part"><freejoint/>
      <inertial pos="{com}" mass="1" fullinertia="{full}"/>
      <geom name="part" type="mesh" mesh="hull" {contact}/>
    </body>
  </worldbody>
</mujoco>"""


def _resting_pose(faces, face: int):
    """(quaternion w,x,y,z; position) putting ``face`` on the table plane z = 0."""
    n = faces.normals[face]
    down = np.array([0.0, 0.0, -1.0])
    axis = np.cross(n, down)
    s, c = np.linalg.norm(axis), float(n @ down)
    if s < 1e-12:
        quat = np.array([1.0, 0, 0, 0]) if c > 0 else np.array([0.0, 1, 0, 0])
    else:
        half = math.atan2(s, c) / 2
        quat = np.r_[math.cos(half), math.sin(half) * axis / s]
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    R = R.reshape(3, 3)
    z = (np.vstack(faces.polygons) @ R.T)[:, 2].min()
    return quat, R, np.array([0.0, 0.0, -z])


def simulate_tip(part: Part, faces, face: int, D: np.ndarray, tilt_deg: float, cfg: SimConfig,
                 model_cache: dict) -> int:
    """Rest on ``face``, tilt towards the body-frame downhill direction D to ``tilt_deg``
    and hold; the face it ends on (-1: still moving, it rolled away)."""
    key = id(part)
    if key not in model_cache:
        model_cache.clear()
        model_cache[key] = mujoco.MjModel.from_xml_string(scene(part, faces, cfg))
    m = model_cache[key]
    d = mujoco.MjData(m)
    quat, R, pos = _resting_pose(faces, face)
    d.qpos[:3], d.qpos[3:7] = pos, quat
    downhill = R @ D
    target = math.radians(tilt_deg)
    n = round(cfg.ramp_s / cfg.timestep)
    for k in range(n):
        theta = target * 0.5 * (1 - math.cos(math.pi * (k + 0.5) / n))
        m.opt.gravity[:] = [G * math.sin(theta) * downhill[0], G * math.sin(theta) * downhill[1],
                            -G * math.cos(theta)]
        mujoco.mj_step(m, d)
    m.opt.gravity[:] = [G * math.sin(target) * downhill[0], G * math.sin(target) * downhill[1], -G * math.cos(target)]
    mujoco.mj_step(m, d, nstep=round(cfg.hold_s / cfg.timestep))
    speed = np.linalg.norm(d.qvel[:3]) / faces.size + np.linalg.norm(d.qvel[3:]) * 0.1
    if not np.all(np.isfinite(d.qpos)) or speed > cfg.moving * 10:
        return -1
    rot = d.xmat[m.body("part").id].reshape(3, 3)
    return int(np.argmin((faces.normals @ rot.T)[:, 2]))


@dataclass(frozen=True)
class _RampAndHold:
    """Gravity for ``analyzer.simulate.MujocoTable.run``: a cosine ramp to ``tilt`` (radians)
    towards ``azimuth`` over ``ramp_s``, then held."""

    tilt: float
    azimuth: float
    ramp_s: float

    def gravity(self, t: float) -> np.ndarray:
        from analyzer.simulate.wobble import gravity
        u = min(max(t / self.ramp_s, 0.0), 1.0)
        return gravity(self.tilt * 0.5 * (1 - math.cos(math.pi * u)), self.azimuth)


def simulate_tip_trusted(part: Part, faces, face: int, D: np.ndarray, tilt_deg: float, cfg: SimConfig,
                         cache: dict) -> int:
    """As ``simulate_tip``, in the scene and settings of ``analyzer.simulate`` (corner spheres,
    the part scaled to 1 m, the contacts validation/sim_trust.py chose; its rocking block
    matches Housner within 0.8 %)."""
    from analyzer import PlanParams, analyze_part
    from analyzer.simulate.body import rigid_part as sim_part
    from analyzer.simulate.mujoco_model import SETTINGS, MujocoTable
    from analyzer.simulate.orientation import face_down, resting_rotation
    if id(part) not in cache:
        cache.clear()
        mesh = trimesh.convex.convex_hull(part.points)
        plan = analyze_part(part.points, com=part.com, params=PlanParams())
        body = sim_part(plan, mesh, SETTINGS.size)
        # The check's inertia is the part's own (the simulator's default is the hull's).
        body = type(body)(**{**body.__dict__, "inertia": part.gyration * body.scale ** 2})
        cache[id(part)] = (MujocoTable(body, SETTINGS), plan)
    table, plan = cache[id(part)]
    rot = resting_rotation(plan.faces.normals[face])
    down_d = rot @ D
    table.place(rot)
    table.run(cfg.ramp_s + cfg.hold_s, _RampAndHold(math.radians(tilt_deg), math.atan2(down_d[1], down_d[0]), cfg.ramp_s))
    v = np.linalg.norm(table.data.qvel[:3]) / SETTINGS.size + 0.1 * np.linalg.norm(table.data.qvel[3:6])
    if not np.all(np.isfinite(table.data.qpos)) or v > cfg.moving * 10:
        return -1
    return face_down(plan.faces.normals, table.rotation())[0]


def check(part: Part, n_dirs: int, cfg: SimConfig, restitution: float, rng: np.random.Generator,
          faces_only=None, max_tilt: float = 85.0, trusted: bool = False):
    """Rows (face, azimuth deg, tilt deg, model end, simulated end) for every resting face."""
    faces = hull_faces(part.points)
    stable = transition_angles(faces, part.com).stable
    rows, cache = [], {}
    for face in np.flatnonzero(stable).tolist():
        if faces_only is not None and face not in faces_only:
            continue
        psi = np.sort(np.mod(2 * np.pi * (np.arange(n_dirs) + rng.uniform()) / n_dirs + np.pi, 2 * np.pi) - np.pi)
        tilt, end, D, _, flies = model_first_tips(part, face, psi, restitution)
        for j in range(n_dirs):
            if not (np.isfinite(tilt[j]) and tilt[j] <= max_tilt):
                continue
            run = simulate_tip_trusted if trusted else simulate_tip
            sim = run(part, faces, face, D[j], tilt[j] + cfg.past_deg, cfg, cache)
            rows.append((face, math.degrees(psi[j]), float(tilt[j]), int(end[j]), sim, bool(flies[j])))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--directions", type=int, default=12, help="downhill directions per resting face")
    ap.add_argument("--restitution", type=float, default=dynamics.RESTITUTION)
    ap.add_argument("--part", action="append", help="only this part (repeatable)")
    ap.add_argument("--solref", default="0.02,1", help="contact time constant (s), damping ratio (default 0.02,1)")
    ap.add_argument("--scene", choices=("trusted", "own"), default="trusted",
                    help="trusted: analyzer.simulate's scene and settings (default); own: this script's, with --solref")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rows", action="store_true", help="print every direction")
    args = ap.parse_args(argv)
    tc, dr = (float(x) for x in args.solref.split(","))
    cfg = SimConfig(solref_time=tc, solref_damp=dr)
    rng = np.random.default_rng(args.seed)
    scene_name = "analyzer.simulate's trusted scene" if args.scene == "trusted" else f"own scene, solref {tc:g} {dr:g}"
    print(f"MuJoCo {mujoco.__version__}, restitution {args.restitution:g}, {args.directions} directions per face, "
          f"{scene_name}, hold {cfg.past_deg:g} deg past the model's tilt for {cfg.hold_s:g} s\n")
    print("| part | resting faces | directions | agree | agree % | first fall flies | agree where it does not fly | disagreements (face azimuth tilt: model -> sim, * flies) |")
    print("|---|---|---|---|---|---|---|---|")
    total = agree = ground = ground_ok = 0
    for part in load_parts(args.part):
        rows = check(part, args.directions, cfg, args.restitution, rng, trusted=args.scene == "trusted")
        ok = [r for r in rows if r[3] == r[4]]
        bad = [r for r in rows if r[3] != r[4]]
        stay = [r for r in rows if not r[5]]
        total += len(rows)
        agree += len(ok)
        ground += len(stay)
        ground_ok += sum(r[3] == r[4] for r in stay)
        faces = len({r[0] for r in rows})
        shown = "; ".join(f"{f} {az:.0f}° {t:.2f}°: {mo}->{si}{'*' if fl else ''}" for f, az, t, mo, si, fl in bad[:5])
        shown += " …" if len(bad) > 5 else ""
        print(f"| {part.name} | {faces} | {len(rows)} | {len(ok)} | {100 * len(ok) / max(len(rows), 1):.1f} | "
              f"{len(rows) - len(stay)} | {sum(r[3] == r[4] for r in stay)}/{len(stay)} | {shown} |", flush=True)
        if args.rows:
            for r in rows:
                print("   ", r)
    print(f"\nall parts: {agree}/{total} = {100 * agree / max(total, 1):.1f} % of directions agree (-1 = rolled away); "
          f"where the first fall does not fly: {ground_ok}/{ground} = {100 * ground_ok / max(ground, 1):.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
