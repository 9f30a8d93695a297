"""The MuJoCo scene of a part on a tilting table, and every simulator setting in one place.

Each setting below says why it has its value; the values were chosen by the checks a
rigid-body simulator must pass (``validation/sim_trust.py`` runs them over candidate
settings and prints the figures; validation/README.md has the table; the small versions
are tests/test_simulate_trust.py):

1. a part resting on a face stays still for 60 s;
2. total energy never rises across an impact (with the table tilting: the energy never
   exceeds the work the turning gravity did, tracked every control step);
3. a rocking block's post-impact angular velocity ratio is Housner's
   1 - (3/2) sin^2(alpha) (plastic impact, angular momentum kept about the new corner);
4. tipping thresholds within 0.01 deg of the static ones;
5. the coin on a flat table does not jump and MuJoCo never resets.

``mujoco`` is imported here only; the rest of ``analyzer.simulate`` is pure.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .body import RigidPart
from .wobble import G, Wobble


@dataclass(frozen=True)
class SimSettings:
    """Simulator settings (seconds, metres, radians)."""

    # -- scene --------------------------------------------------------------------
    #: Bounding-box diagonal every part is scaled to (m).  Contact settings are absolute
    #: times, so one size serves every catalog; at 1 m the part's natural time
    #: sqrt(size / g) is 0.32 s, 128 contact time constants (at 0.1 m the Housner ratios
    #: were off by up to 13 %: impacts were not short against the motion).
    size: float = 1.0
    #: Friction coefficient: the planner assumes the part rolls and never slides, so
    #: friction far above any tilt's need (tan 89 deg = 57 at the steepest window).
    friction: float = 50.0
    #: Elliptic cones with a large impratio hold the part (MuJoCo's advice against slip);
    #: with pyramidal ones every tipping case tipped early (0.1 m trials).
    cone: str = "elliptic"
    impratio: float = 10.0
    #: No post-hoc noslip pass (the issue's runs had 30): the checks pass without it, and
    #: it changes velocities after the main solve, outside the solver's energy balance.
    noslip_iterations: int = 0
    #: The part's contact geometry: "corners" (a sphere at each hull corner, see
    #: ``mjcf``) or "mesh" (MuJoCo's convex mesh, as the issue's runs had it; kept to
    #: show what it does in validation/sim_trust.py).
    geometry: str = "corners"
    #: Radius of the sphere at each hull corner (fraction of size).  The contact points
    #: lie a radius below the corners, which raises the COM's effective height and moves
    #: a threshold by ~a r / (a^2 + h^2): 1e-4 of the size tipped the coin 0.026 deg
    #: early, 1e-6 moves it by 1e-4 deg.
    corner_radius: float = 1e-6
    # -- contact softness -----------------------------------------------------------
    #: Time constant and damping ratio of the contact's reference spring: critically
    #: damped (impacts plastic, as Housner's ratio assumes), 5 steps: Housner within
    #: 0.8 % and thresholds within 1e-4 deg.  2 steps (the issue's, the stiffest MuJoCo
    #: allows) passes the checks too, at the solver's stability limit.
    solref: tuple = (0.0025, 1.0)
    #: Impedance 0.999 at any penetration: resting sink (1-d)/d g tau^2 ~ 6e-8 m, so the
    #: contacts' depth moves no tipping threshold by more than 1e-4 deg (at 0.99, with
    #: the part at 0.1 m, the coin tipped 0.011 deg early).
    solimp: tuple = (0.999, 0.999, 0.001, 0.5, 2.0)
    # -- time stepping ----------------------------------------------------------------
    #: 0.5 ms: an impact at the chosen solref lasts ~10 steps.
    timestep: float = 0.0005
    #: implicitfast integrates the contact damping implicitly (stable at stiff damping)
    #: and is cheap for a single free body.
    integrator: str = "implicitfast"
    #: Newton solver to a tight tolerance: the contact forces of a resting part are
    #: exact each step, so it neither creeps nor jitters.
    iterations: int = 100
    tolerance: float = 1e-10
    #: Gravity (the tilt) is updated every 10 steps (5 ms); the work it does is booked at
    #: each update, so the energy check is exact for the piecewise-constant gravity.
    control_steps: int = 10
    # -- a wobble ---------------------------------------------------------------------
    #: Cosine ramp up to the tilt and back, seconds (6 natural times; the issue's 2 s).
    ramp_s: float = 2.0
    #: Held at the tilt so that a transition begun at the top finishes before the return.
    hold_s: float = 0.5
    #: After a wobble (and after placing or dropping the part) the flat table waits until
    #: the part is at rest: speeds below these for ``rest_s``, at most ``settle_s``.  A
    #: part that rolled away on a rim keeps rolling on the flat table until the impacts
    #: between its rim facets (Housner's loss, 4.5 % of the energy per facet on the coin)
    #: have spent its energy: the coin at 1 m rolls and rocks for up to a minute after a
    #: wobble at 73 deg, so 5 s cut off motion that stops by itself (validation/README.md).
    rest_speed: float = 1e-4      # m/s of the COM
    rest_omega: float = 1e-2      # rad/s
    rest_s: float = 0.2
    settle_s: float = 120.0
    #: A random drop starts with the part's lowest corner this far above the table
    #: (fraction of its size): a part arriving on the table falls a little.
    drop_height: float = 0.1
    #: A face counts as the one the part rests on when its normal is within this of
    #: straight down (and within a third of the angle to any neighbouring face).
    face_tol: float = math.radians(1.0)
    #: Energy above the work gravity did, as a fraction of m g size, that counts as the
    #: simulator injecting energy (falls and drops gain at most 3e-7 of it).
    energy_tol: float = 1e-3


SETTINGS = SimSettings()


def mjcf(part: RigidPart, s: SimSettings = SETTINGS) -> str:
    """The scene: an infinite table (plane z = 0) and the part, free to move, with its mass
    properties (mass 1 kg); gravity is set per control step.

    The part's geometry is one small sphere at each hull corner: a convex part touches a
    plane only at its corners, so this is its exact contact geometry, and every corner on
    the table gets its own contact.  (MuJoCo's plane-mesh collision keeps at most four
    contacts: the coin, resting on its 24-gon, tipped at least 0.5 deg early across an
    edge whose ends were not among them, and spun on a single contact.)  The spheres are
    tiny: see ``SimSettings.corner_radius``."""
    radius = s.corner_radius * s.size
    contact = (f'friction="{s.friction:g} 0 0" condim="3" solref="{s.solref[0]:g} {s.solref[1]:g}" '
               f'solimp="{" ".join(f"{v:g}" for v in s.solimp)}"')
    corners = "\n      ".join(f'<geom type="sphere" size="{radius:g}" pos="{x:.17g} {y:.17g} {z:.17g}" {contact}/>'
                              for x, y, z in part.vertices)
    asset = ""
    if s.geometry == "mesh":
        verts = " ".join(f"{v:.17g}" for v in part.vertices.ravel())
        asset = f'<asset><mesh name="hull" vertex="{verts}"/></asset>'
        corners = f'<geom type="mesh" mesh="hull" {contact}/>'
    elif s.geometry != "corners":
        raise ValueError(f"geometry must be 'corners' or 'mesh', got {s.geometry!r}")
    full = " ".join(f"{v:.17g}" for v in part.inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])
    com = " ".join(f"{v:.17g}" for v in part.com)
    return f"""<mujoco model="tilting-table">
  <option timestep="{s.timestep:g}" integrator="{s.integrator}" cone="{s.cone}" impratio="{s.impratio:g}"
          noslip_iterations="{s.noslip_iterations}" iterations="{s.iterations}" tolerance="{s.tolerance:g}"
          gravity="0 0 -{G}">
    <flag energy="enable"/>
  </option>
  {asset}
  <worldbody>
    <geom name="table" type="plane" size="0 0 1" {contact}/>
    <body name="part"><freejoint/>
      <inertial pos="{com}" mass="1" fullinertia="{full}"/>
      {corners}
    </body>
  </worldbody>
</mujoco>"""


@dataclass
class Health:
    """What a stretch of simulation did that a rigid body cannot: energy gained beyond
    gravity's work (fraction of m g size), MuJoCo's resets (bad accelerations), and the
    highest the lowest corner got above the table (fraction of size)."""

    energy_gain: float = 0.0
    resets: int = 0
    airborne: float = 0.0

    def merge(self, other: "Health") -> None:
        self.energy_gain = max(self.energy_gain, other.energy_gain)
        self.resets += other.resets
        self.airborne = max(self.airborne, other.airborne)

    def ok(self, s: SimSettings = SETTINGS) -> bool:
        return self.resets == 0 and self.energy_gain <= s.energy_tol


class MujocoTable:
    """One part on a table whose tilt is set by turning gravity.  ``frame_dt``: record the
    part's pose every so many seconds into ``frames`` (for animations), or None."""

    def __init__(self, part: RigidPart, settings: SimSettings = SETTINGS):
        self.part, self.s = part, settings
        self.model = mujoco.MjModel.from_xml_string(mjcf(part, settings))
        self.data = mujoco.MjData(self.model)
        self.body = self.model.body("part").id
        self.frames: list | None = None
        self.frame_dt = 0.05
        self._next_frame = 0.0
        self._g = np.array([0.0, 0.0, -G])

    # -- state ------------------------------------------------------------------------
    def place(self, rotation: np.ndarray, lift: float = 0.0) -> None:
        """The part at rest in ``rotation`` (body -> table frame) with its lowest corner
        ``lift`` metres above the table; the table flat."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        rotation = np.asarray(rotation, dtype=np.float64)
        low = (self.part.vertices @ rotation.T)[:, 2].min()
        d.qpos[:3] = [0.0, 0.0, lift - low]
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rotation.ravel())
        d.qpos[3:7] = quat
        d.qvel[:] = 0.0
        self._set_gravity(np.array([0.0, 0.0, -G]))
        mujoco.mj_forward(m, d)
        self.time = 0.0
        self._next_frame = 0.0

    def rotation(self) -> np.ndarray:
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, self.data.qpos[3:7])
        return mat.reshape(3, 3)

    def com_position(self) -> np.ndarray:
        return self.data.qpos[:3] + self.rotation() @ self.part.com

    def _set_gravity(self, g: np.ndarray) -> None:
        self._g = np.asarray(g, dtype=np.float64)
        self.model.opt.gravity[:] = self._g

    # -- simulation --------------------------------------------------------------------
    def run(self, duration: float, wobble: Wobble | None = None, until_rest: bool = False) -> Health:
        """Simulate ``duration`` seconds with gravity from ``wobble`` (flat if None),
        stopping early once the part is at rest if ``until_rest``."""
        m, d, s = self.model, self.data, self.s
        health = Health()
        mg_size = G * s.size  # unit mass
        chunk = s.control_steps
        dt = chunk * m.opt.timestep
        n_chunks = max(1, math.ceil(duration / dt - 1e-9))
        resets0 = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        work = 0.0
        e0 = None
        rest_for = 0.0
        for c in range(n_chunks):
            t = c * dt
            g = wobble.gravity(t + 0.5 * dt) if wobble is not None else np.array([0.0, 0.0, -G])
            if e0 is not None:
                # Turning gravity changes the potential -g.x_com by -(g_new - g_old).x_com.
                work -= float((g - self._g) @ self.com_position())
            self._set_gravity(g)
            mujoco.mj_step(m, d, nstep=chunk)
            self.time += dt
            energy = float(d.energy[0] + d.energy[1])
            if e0 is None:
                e0 = energy
            health.energy_gain = max(health.energy_gain, (energy - e0 - work) / mg_size)
            low = ((self.part.vertices @ self.rotation().T)[:, 2] + d.qpos[2]).min()
            health.airborne = max(health.airborne, float(low) / s.size)
            if self.frames is not None and self.time >= self._next_frame:
                self.frames.append((self.time, self.rotation(), d.qpos[:3].copy(), self._g.copy()))
                self._next_frame += self.frame_dt
            if until_rest:
                v = d.qvel[:3] + np.cross(self.rotation() @ d.qvel[3:6], self.rotation() @ self.part.com)
                still = np.linalg.norm(v) < s.rest_speed and np.linalg.norm(d.qvel[3:6]) < s.rest_omega
                rest_for = rest_for + dt if still else 0.0
                if rest_for >= s.rest_s:
                    break
        health.resets = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number) - resets0
        return health

    def settle(self) -> tuple[Health, bool]:
        """The table flat until the part is at rest (at most ``settle_s``): (health, at rest)."""
        before = self.time
        health = self.run(self.s.settle_s, until_rest=True)
        return health, self.time - before < self.s.settle_s - 1e-9

    def wobble(self, w: Wobble) -> tuple[Health, bool]:
        """One wobble and the settling after it: (health, at rest at the end)."""
        health = self.run(w.duration, w)
        after, rest = self.settle()
        health.merge(after)
        return health, rest
