"""Check the transition-angle models against a physics simulator (MuJoCo).

A prism over a triangle (the part's bottom face) rests on a table; its centre of mass is
placed explicitly.  The table is tilted slowly to a target angle with a fixed downhill
direction and held; the part either stays or tips.  Bisection on the tilt gives the
simulated threshold for that direction, and the bottom vertices still on the table when
the part starts to rotate tell which edge it tipped across.  Those thresholds are
compared with ``analyzer``'s ``paper`` (edge line) and ``physical`` (edge segment)
transition angles from the bottom face.

Why directions and not "the axis parallel to the edge": a transition angle is the
smallest tilt at which tipping across an edge is *possible*.  With the downhill
direction fixed, the gravity point moves from the COM's foot p along a ray and the part
tips across the edge that ray leaves the face through, at atan(|p - exit| / h).  So the
simulated angle of an edge is the minimum over the directions whose ray ends on that
edge: towards the segment point nearest p (nudged off an end vertex by ``NUDGE`` of the
edge length, since exactly through a vertex the part rolls over the vertex, which the
model excludes).  The downhill direction perpendicular to the edge (tilt axis parallel
to the edge) is reported too: on an obtuse face it leaves through another edge first.

Two ways to tilt (``--mode``):

* ``gravity`` (default): the table stays put and gravity turns.  In the table's frame
  that *is* a quasi-static tilt, with no fictitious forces from the table's motion.
* ``table``: a real table on a hinge through the COM's foot, driven at a prescribed
  angular velocity (fast to ``APPROACH_DEG`` below the target, then slowly), so the part
  rides it.  Slower; a cross-check that turning gravity changes nothing.

Angles in degrees at every interface; lengths in the part's units, gravity 9.81.
Run ``python validation/tipping_mujoco.py --help``; see validation/README.md.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass

import mujoco
import numpy as np

from analyzer import PlanParams, analyze_part
from analyzer.shapes import convex_mesh

NUDGE = 0.0002         # off an end vertex, as a fraction of the edge length
APPROACH_DEG = 3.0     # table mode: the slow part of the ramp
TIP_DEG = 0.5          # rotation relative to the table that counts as tipped
G = 9.81


@dataclass(frozen=True)
class Prism:
    """A right prism of ``height`` over the triangle ``tri`` (3 x 2, counter-clockwise),
    bottom face in the plane z = 0, centre of mass ``com`` (x, y, h)."""

    tri: np.ndarray
    height: float
    com: tuple

    @property
    def foot(self) -> np.ndarray:
        return np.asarray(self.com[:2], dtype=float)

    @property
    def h(self) -> float:
        return float(self.com[2])

    def vertices(self) -> np.ndarray:
        t = np.asarray(self.tri, dtype=float)
        return np.vstack([np.c_[t, np.zeros(3)], np.c_[t, np.full(3, self.height)]])

    def edge(self, k: int) -> tuple:
        """Edge k of the bottom face: corners (k, k+1 mod 3)."""
        return k, (k + 1) % 3


@dataclass(frozen=True)
class SimConfig:
    """Simulation settings.  Times in seconds of simulated time."""

    mode: str = "gravity"
    friction: float = 50.0
    timestep: float = 0.001
    ramp_s: float = 2.0       # gravity mode: the whole ramp
    fast_s: float = 20.0      # table mode: up to APPROACH_DEG below the target
    slow_s: float = 60.0      # table mode: the last APPROACH_DEG degrees
    hold_s: float = 6.0
    steps: int = 14           # bisection steps over [0, max_deg]
    max_deg: float = 89.0


@dataclass(frozen=True)
class Measurement:
    """Simulated threshold for one downhill direction: the part stayed at ``lo`` and
    tipped at ``hi`` degrees, rotating about the bottom corners ``pivot``."""

    lo: float
    hi: float
    pivot: tuple

    @property
    def angle(self) -> float:
        return 0.5 * (self.lo + self.hi)


def mjcf(prism: Prism, cfg: SimConfig) -> str:
    """The scene: the prism as a convex mesh with an explicit inertial frame at the COM."""
    verts = " ".join(f"{v:.17g}" for v in prism.vertices().ravel())
    # A reasonable inertia: the uniform solid's of unit mass, about its own centroid
    # (quasi-static thresholds do not depend on it).
    solid = convex_mesh(prism.vertices())
    inertia = solid.moment_inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]] / solid.volume
    full = " ".join(f"{v:.17g}" for v in inertia)
    com = " ".join(f"{v:.17g}" for v in prism.com)
    foot = " ".join(f"{v:.17g}" for v in prism.foot)
    # Stiff contacts (time constant two steps) so the part barely sinks into the table.
    contact = f'friction="{cfg.friction} 0.005 0.0001" condim="3" solref="{2 * cfg.timestep} 1"'
    hinge = ""
    if cfg.mode == "table":
        # Balanced on its hinge (inertial frame on the axis) so gravity does not swing
        # it; a moderate inertia keeps the contact solver well conditioned.  Its axis is
        # set per trial; its velocity is prescribed every step.
        hinge = ('<joint name="tilt" type="hinge" axis="1 0 0" armature="1e4"/>'
                 '<inertial pos="0 0 0" mass="100" diaginertia="1e5 1e5 1e5"/>')
    return f"""<mujoco model="tilting-table">
  <option timestep="{cfg.timestep}" cone="elliptic" impratio="10" noslip_iterations="30" gravity="0 0 -{G}"/>
  <asset><mesh name="prism" vertex="{verts}"/></asset>
  <worldbody>
    <body name="table" pos="{foot} 0">{hinge}
      <geom name="table" type="box" size="50 50 1" pos="0 0 -1" {contact}/>
    </body>
    <body name="part"><freejoint/>
      <inertial pos="{com}" mass="1" fullinertia="{full}"/>
      <geom name="part" type="mesh" mesh="prism" {contact}/>
    </body>
  </worldbody>
</mujoco>"""


class TiltSim:
    """One prism on a tilting table; ``trial`` tilts to an angle and reports the result."""

    def __init__(self, prism: Prism, cfg: SimConfig = SimConfig()):
        if cfg.mode not in ("gravity", "table"):
            raise ValueError(f"mode must be 'gravity' or 'table', got {cfg.mode!r}")
        self.prism, self.cfg = prism, cfg
        self.model = mujoco.MjModel.from_xml_string(mjcf(prism, cfg))
        self.data = mujoco.MjData(self.model)
        self.part = self.model.body("part").id
        self.table = self.model.body("table").id
        self.bottom = prism.vertices()[:3]  # in the part's body frame

    def _place_table(self, direction: np.ndarray):
        """Table mode: the hinge (through the COM's foot) gets the axis z x d, so that a
        positive hinge angle sends d downhill."""
        self.model.jnt_axis[self.model.joint("tilt").id] = [-direction[1], direction[0], 0.0]

    def _relative(self) -> tuple:
        """(rotation of the part relative to the table in degrees, heights of the bottom
        corners above the table surface)."""
        d = self.data
        rt = d.xmat[self.table].reshape(3, 3)
        rp = d.xmat[self.part].reshape(3, 3)
        rel = rt.T @ rp
        angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(rel) - 1) / 2))))
        corners = (self.bottom @ rp.T + d.xpos[self.part] - d.xpos[self.table]) @ rt
        return angle, corners[:, 2]

    def _set_tilt(self, theta: float, direction: np.ndarray, rate: float):
        if self.cfg.mode == "gravity":
            s = math.sin(theta)
            self.model.opt.gravity[:] = [G * s * direction[0], G * s * direction[1], -G * math.cos(theta)]
        else:
            self.data.qvel[self.model.joint("tilt").dofadr[0]] = rate

    def trial(self, theta_deg: float, azimuth_deg: float) -> tuple | None:
        """Tilt to ``theta_deg`` with the downhill direction at ``azimuth_deg`` (in the
        bottom face's plane, from +x), hold; None if the part stayed, else the bottom
        corners it pivots about when it starts to rotate."""
        cfg, m, d = self.cfg, self.model, self.data
        direction = np.array([math.cos(math.radians(azimuth_deg)), math.sin(math.radians(azimuth_deg))])
        mujoco.mj_resetData(m, d)
        if cfg.mode == "table":
            self._place_table(direction)
        target = math.radians(theta_deg)
        dt = m.opt.timestep
        phases = [(target, cfg.ramp_s)]
        if cfg.mode == "table":
            split = max(0.0, target - math.radians(APPROACH_DEG))
            phases = [(split, cfg.fast_s), (target, cfg.slow_s)]
        start = 0.0
        for end, duration in phases:
            n = max(1, round(duration / dt))
            for k in range(n):
                # Cosine profile: zero angular velocity at both ends of every phase.
                u = (k + 0.5) / n
                theta = start + (end - start) * 0.5 * (1 - math.cos(math.pi * u))
                rate = (end - start) * 0.5 * math.pi * math.sin(math.pi * u) / duration
                self._set_tilt(theta, direction, rate)
                mujoco.mj_step(m, d)
                if k % 20 == 0:
                    tipped = self._tipped()
                    if tipped is not None:
                        return tipped
            start = end
        self._set_tilt(target, direction, 0.0)
        chunk = max(1, round(0.02 / dt))
        for _ in range(round(cfg.hold_s / dt / chunk)):
            mujoco.mj_step(m, d, nstep=chunk)
            if cfg.mode == "table":
                d.qvel[m.joint("tilt").dofadr[0]] = 0.0
            tipped = self._tipped()
            if tipped is not None:
                return tipped
        return None

    def _tipped(self) -> tuple | None:
        angle, heights = self._relative()
        if angle < TIP_DEG:
            return None
        return tuple(int(i) for i in np.flatnonzero(heights < 0.1 * heights.max()))


def bisect(sim: TiltSim, azimuth_deg: float) -> Measurement:
    """Bisect the tilt over [0, max_deg] for one downhill direction."""
    lo, hi = 0.0, sim.cfg.max_deg
    pivot = sim.trial(hi, azimuth_deg)
    if pivot is None:
        raise RuntimeError(f"the part does not tip at {hi} deg towards azimuth {azimuth_deg} deg")
    for _ in range(sim.cfg.steps):
        mid = 0.5 * (lo + hi)
        result = sim.trial(mid, azimuth_deg)
        if result is None:
            lo = mid
        else:
            hi, pivot = mid, result
    return Measurement(lo, hi, pivot)


def model_angles(prism: Prism) -> dict:
    """{edge k: (paper, physical)} transition angles from the bottom face, in degrees,
    as ``analyzer.analyze_part`` computes them for this prism and COM."""
    mesh = convex_mesh(prism.vertices())
    out = {}
    corners = prism.vertices()[:3]
    for model in ("paper", "physical"):
        plan = analyze_part(mesh, com=prism.com, params=PlanParams(model=model))
        faces, t = plan.faces, plan.transitions
        bottom = int(np.argmin(faces.normals[:, 2]))
        for (i, j), ends in zip(faces.edges, faces.edge_ends):
            if bottom not in (i, j):
                continue
            other = j if i == bottom else i
            k_a, k_b = sorted(int(np.argmin(np.linalg.norm(corners - e, axis=1))) for e in ends)
            k = {(0, 1): 0, (1, 2): 1, (0, 2): 2}[(k_a, k_b)]
            angle = t.angle[(t.src == bottom) & (t.dst == other)][0]
            out.setdefault(k, {})[model] = math.degrees(angle)
    return {k: (v["paper"], v["physical"]) for k, v in sorted(out.items())}


def ray_exit(prism: Prism, azimuth_deg: float) -> tuple:
    """(edge k, tilt in degrees) at which the gravity point, moving from the foot along
    the downhill direction, leaves the bottom face: the model's prediction for one
    fixed direction."""
    d = np.array([math.cos(math.radians(azimuth_deg)), math.sin(math.radians(azimuth_deg))])
    best = (None, math.inf)
    for k in range(3):
        a, b = (np.asarray(prism.tri[i], dtype=float) for i in prism.edge(k))
        # foot + r d = a + u (b - a)
        mat = np.column_stack([d, a - b])
        if abs(np.linalg.det(mat)) < 1e-15:
            continue
        r, u = np.linalg.solve(mat, a - prism.foot)
        if r > 0 and -1e-12 <= u <= 1 + 1e-12 and r < best[1]:
            best = (k, r)
    return best[0], math.degrees(math.atan2(best[1], prism.h))


def nearest_direction(prism: Prism, k: int) -> float:
    """Azimuth (degrees) towards the point of edge k nearest the foot, nudged off an end
    vertex by NUDGE of the edge length."""
    a, b = (np.asarray(prism.tri[i], dtype=float) for i in prism.edge(k))
    t = float(np.clip(np.dot(prism.foot - a, b - a) / np.dot(b - a, b - a), NUDGE, 1 - NUDGE))
    v = a + t * (b - a) - prism.foot
    return math.degrees(math.atan2(v[1], v[0]))


def perpendicular_direction(prism: Prism, k: int) -> float:
    """Azimuth (degrees) of the outward normal of edge k: the downhill direction of a
    tilt axis parallel to the edge."""
    a, b = (np.asarray(prism.tri[i], dtype=float) for i in prism.edge(k))
    e = b - a
    return math.degrees(math.atan2(-e[0], e[1]))  # (e_y, -e_x) points out of a CCW face


def edge_name(prism: Prism, k: int, labels="ABC") -> str:
    i, j = prism.edge(k)
    return labels[min(i, j)] + labels[max(i, j)]


def pivot_name(pivot: tuple, labels="ABC") -> str:
    return "".join(labels[i] for i in pivot) if pivot else "?"


def edge_of(prism: Prism, pivot: tuple) -> int | None:
    """Edge k whose two corners are exactly ``pivot`` (None for a vertex or a face)."""
    for k in range(3):
        if tuple(sorted(prism.edge(k))) == tuple(pivot):
            return k
    return None


@dataclass(frozen=True)
class EdgeRow:
    edge: str
    paper: float
    physical: float
    direction: float     # the model's prediction for the simulated direction
    simulated: Measurement
    tipped_across: str


def compare_edges(prism: Prism, cfg: SimConfig, edges=(0, 1, 2)) -> list:
    """For each edge: the analyzer's angles and the simulated threshold towards the
    edge's nearest point."""
    angles = model_angles(prism)
    sim = TiltSim(prism, cfg)
    rows = []
    for k in edges:
        az = nearest_direction(prism, k)
        _, predicted = ray_exit(prism, az)
        m = bisect(sim, az)
        rows.append(EdgeRow(edge_name(prism, k), *angles[k], predicted, m, pivot_name(m.pivot)))
    return rows


def random_obtuse(rng: np.random.Generator) -> Prism:
    """A random triangle with an angle over 100 deg and a foot whose perpendicular misses
    at least one edge segment, with a random COM height."""
    while True:
        tri = rng.uniform(-1, 1, size=(3, 2)) * rng.uniform(1, 5, size=2)
        u, v = tri[1] - tri[0], tri[2] - tri[0]
        if u[0] * v[1] - u[1] * v[0] < 0:
            tri = tri[[0, 2, 1]]
        sides = [np.linalg.norm(tri[(i + 1) % 3] - tri[i]) for i in range(3)]
        if min(sides) < 0.2 * max(sides):
            continue
        cos = [np.dot(tri[(i + 1) % 3] - tri[i], tri[(i + 2) % 3] - tri[i]) / (
            np.linalg.norm(tri[(i + 1) % 3] - tri[i]) * np.linalg.norm(tri[(i + 2) % 3] - tri[i])) for i in range(3)]
        if min(cos) > math.cos(math.radians(100)):
            continue
        w = rng.dirichlet([2, 2, 2])
        foot = w @ tri
        misses = any(not 0 <= np.dot(foot - tri[i], tri[(i + 1) % 3] - tri[i]) /
                     np.dot(tri[(i + 1) % 3] - tri[i], tri[(i + 1) % 3] - tri[i]) <= 1 for i in range(3))
        if not misses or min(w) < 0.05:
            continue
        h = rng.uniform(0.3, 1.5) * min(sides)
        return Prism(tri, height=h * rng.uniform(1.5, 3.0), com=(*foot, h))


def markdown(rows, title: str) -> str:
    lines = [f"**{title}**", "",
             "| edge | paper | physical | this direction | simulated [lo, hi] | sim - direction | tipped across |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        m = r.simulated
        lines.append(f"| {r.edge} | {r.paper:.2f} | {r.physical:.2f} | {r.direction:.3f} | "
                     f"{m.angle:.3f} [{m.lo:.3f}, {m.hi:.3f}] | {m.angle - r.direction:+.3f} | {r.tipped_across} |")
    return "\n".join(lines)


ISSUE_PRISM = Prism(np.array([[0, 0], [10, 0], [1, 1]], dtype=float), height=3.0, com=(5.0, 0.3, 1.0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mode", choices=("gravity", "table"), default="gravity")
    ap.add_argument("--steps", type=int, default=14, help="bisection steps over [0, 89] deg")
    ap.add_argument("--hold", type=float, default=6.0, help="seconds held at the target tilt")
    ap.add_argument("--directions", type=int, default=8, help="random downhill directions on the issue's face")
    ap.add_argument("--triangles", type=int, default=3, help="random obtuse prisms")
    ap.add_argument("--timestep", type=float, default=0.001, help="seconds")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    cfg = SimConfig(mode=args.mode, steps=args.steps, hold_s=args.hold, timestep=args.timestep)
    res = cfg.max_deg / 2 ** cfg.steps
    print(f"MuJoCo {mujoco.__version__}, mode {cfg.mode}, friction {cfg.friction}, "
          f"{cfg.steps}-step bisection (resolution {res:.4f} deg), hold {cfg.hold_s} s\n")

    prism = ISSUE_PRISM
    print(markdown(compare_edges(prism, cfg), "Issue face A=(0,0), B=(10,0), C=(1,1), p=(5,0.3), h=1"))

    sim = TiltSim(prism, cfg)
    print("\n**Tilt axis parallel to each edge (downhill = the edge's outward normal)**\n")
    print("| edge | paper (line) | model: leaves across | at | simulated | tipped across |\n|---|---|---|---|---|---|")
    angles = model_angles(prism)
    for k in range(3):
        az = perpendicular_direction(prism, k)
        exit_k, predicted = ray_exit(prism, az)
        m = bisect(sim, az)
        print(f"| {edge_name(prism, k)} | {angles[k][0]:.2f} | {edge_name(prism, exit_k)} | {predicted:.2f} | "
              f"{m.angle:.2f} | {pivot_name(m.pivot)} |")

    print("\n**Downhill directions towards points X = A + t (C - A) of edge AC**\n")
    print("| t | azimuth | model: leaves across | at | simulated | tipped across |\n|---|---|---|---|---|---|")
    for t in (0.0, 0.25, 0.5, 0.75, 0.9, 0.99, 1 - NUDGE):
        x = (1 - t) * prism.tri[0] + t * prism.tri[2] - prism.foot
        az = math.degrees(math.atan2(x[1], x[0]))
        exit_k, predicted = ray_exit(prism, az)
        m = bisect(sim, az)
        print(f"| {t:g} | {az:.3f} | {edge_name(prism, exit_k)} | {predicted:.3f} | {m.angle:.3f} | "
              f"{pivot_name(m.pivot)} |")

    rng = np.random.default_rng(args.seed)
    if args.directions:
        print("\n**Random downhill directions on the issue's face**\n")
        print("| azimuth | model: leaves across | at | simulated | tipped across |\n|---|---|---|---|---|")
    for az in np.sort(rng.uniform(0, 360, size=args.directions)):
        exit_k, predicted = ray_exit(prism, az)
        m = bisect(sim, az)
        print(f"| {az:.1f} | {edge_name(prism, exit_k)} | {predicted:.2f} | {m.angle:.2f} | {pivot_name(m.pivot)} |")

    for n in range(args.triangles):
        p = random_obtuse(rng)
        corners = ", ".join(f"({x:.2f},{y:.2f})" for x, y in p.tri)
        title = (f"Random obtuse prism {n + 1}: A,B,C = {corners}, p=({p.com[0]:.2f},{p.com[1]:.2f}), "
                 f"h={p.h:.2f}")
        print("\n" + markdown(compare_edges(p, cfg), title))
    return 0


if __name__ == "__main__":
    sys.exit(main())
