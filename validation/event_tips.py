"""An event-driven rigid-body model of the one-tip check, against MuJoCo and the dynamic model.

The dynamic model (``analyzer.dynamics``) turns a falling part about one hull edge at a time.
validation/corner_impacts.py found that at a landing the part may instead pivot about one
corner, and suggested the 3-DOF motion after it as the missing piece. This script tests that
suggestion. It follows the part with every motion a convex part on a plane with sticking
contacts has:

* a **corner pivot**: three rotational degrees of freedom about a corner held by friction (a
  heavy top), I_c w' + w x I_c w = r x g about the corner;
* an **edge pivot**: one degree of freedom about the line through two held corners;
* **flight**: free motion, once the table would have to pull;
* **rest** on a face, once an impact leaves no energy; from rest the part tips over the
  contact polygon's edge with the largest angular acceleration (as the dynamic model does).

An **impact** happens when a corner reaches the table. It is plastic. The new twist is the
kinetic-energy projection of the old one onto the motions that hold a set T of the touching
corners still: one corner, two corners, or one corner stopped along the table only (the
mu -> inf limit of Coulomb friction where holding it would need a pull; the part flies on).
A T is admissible when its impulses push and it drives no other touching corner into the
table. Among the admissible sets the model takes the one keeping the most energy, the closest
point of the cone as in Moreau's impact law. Rocking a block this way gives Housner's
ratio 1 - 3/2 sin^2 alpha exactly (tests/test_event_tips.py).

Infinite friction makes some contacts paradoxical: a corner at zero load can still hold
sideways. Three rules settle them, each a choice and not physics:

* an edge end lets go only where the motion without it lifts it;
* at an impact, a motion that would let a corner touching at a grazing speed fall straight
  back is not admissible; if every motion would, the set holding the most corners is taken;
* among motions keeping all but 1e-3 of the best energy, the one holding the most corners
  wins, so that an edge rolling on stays an edge and does not turn into micro-bounces between
  single corners.

The check is validation/dynamic_tips.py's: every resting face, 12 downhill directions, the
table tilted to 0.05 deg past the model's first-tip tilt and held. The MuJoCo ends come from
its `check` in analyzer.simulate's trusted scene. The event model runs in the same scaled
units (bounding-box diagonal 1, g = 1). It is "still moving" when the part has not come to
rest within MuJoCo's 6 s hold at 1 m (18.8 time units), or after 3,000 events.

``run`` also takes gravity as a function of time (``WobbleGravity``: one wobble's cosine
ramps, as analyzer.simulate runs them); validation/event_wobbles.py runs whole wobbles.

Run ``python validation/event_tips.py --help``. Results are in validation/README.md. The
whole set takes about 25 min of CPU: MuJoCo about 10 min, this model the rest.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.spatial import ConvexHull

Z = np.array([0.0, 0.0, 1.0])
#: MuJoCo's hold (6 s) for a part of 1 m in units of sqrt(size / g).
T_MAX = 6.0 * math.sqrt(9.81)
MAX_EVENTS = 3000
#: Kinetic energy (per unit weight and size) below which an impact leaves the part at rest.
SPENT = 1e-6
#: Impact violations (a pull, a corner driven in) relative to the incoming momentum that
#: still count as admissible: the contact times are found to ~1e-9, not exactly.
VIOLATION = 1e-4
#: Bodies closer to the table than this (sizes) touch it.
TOUCH = 1e-7


def skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def orthonormal(R):
    u, _, vt = np.linalg.svd(R)
    return u @ vt


@dataclass(frozen=True)
class Body:
    """Hull corners V relative to the COM and central inertia per unit mass J, scaled to a
    bounding-box diagonal of 1; face normals (body frame) to name the face it rests on."""

    V: np.ndarray
    J: np.ndarray
    normals: np.ndarray


def body(corners, com, gyration, normals) -> Body:
    corners = np.asarray(corners, dtype=float)
    s = 1.0 / np.linalg.norm(corners.max(0) - corners.min(0))
    return Body((corners - com) * s, np.asarray(gyration) * s * s, np.asarray(normals))


@dataclass(frozen=True)
class Result:
    face: int        # the face it rests on, or -1: still moving
    events: int
    t: float
    reason: str      # "rest", "stuck" (unstable, no edge tips it), "moving" (time out), "events" (cap)


class WobbleGravity:
    """Gravity (world frame, |g| = 1) of one wobble in the model's time units: the tilt of
    ``analyzer.simulate.wobble.Wobble`` (a cosine ramp from 0 to ``tilt`` radians over
    ``ramp`` units, held ``hold`` units, back to 0; flat before 0 and after ``duration``),
    downhill along +x."""

    def __init__(self, tilt: float, ramp: float, hold: float):
        from analyzer.simulate.wobble import Wobble
        self.wobble = Wobble(float(tilt), 0.0, float(ramp), float(hold))
        self.duration = self.wobble.duration

    def __call__(self, t: float) -> np.ndarray:
        a = self.wobble.angle(t)
        return np.array([math.sin(a), 0.0, -math.cos(a)])


def _gravity(g):
    """g as a callable of time (a constant vector becomes a constant function) and the time
    after which it no longer changes."""
    if callable(g):
        return g, float(getattr(g, "duration", 0.0))
    g = np.asarray(g, dtype=float)
    return (lambda t: g), 0.0


#: Grid step (time units) on which a resting part's stability is scanned for the exit.
WAIT_STEP = 0.005


def _wait(eq, x, gfun, t, t_end):
    """A part at rest (stable at t) on the contact polygon ``eq`` (``_polygon``): the first
    time after t at which the weight line leaves it (slightly past it), or None if it stays
    inside until the gravity stops changing (t_end) and after."""

    def margin(s):
        return _outside(eq, x, gfun(s)) - 1e-12
    if t >= t_end:
        return None if margin(t_end + 1.0) <= 0 else t
    grid = np.append(np.arange(t, t_end, WAIT_STEP), t_end)
    prev = grid[0]
    for s in grid[1:]:
        if margin(s) > 0:
            root = brentq(margin, prev, s, xtol=1e-13, rtol=4 * np.finfo(float).eps)
            # the first time past the root at which the margin is positive
            step = 1e-12
            while margin(root + step) <= 0 and step < s - root:
                step *= 2
            return min(root + step, s)
        prev = s
    return None


def run(b: Body, R0, g, t_max: float = T_MAX, max_events: int = MAX_EVENTS) -> Result:
    """From rest in orientation R0 (world <- body), the lowest corner on the table z = 0,
    under gravity g (world, |g| = 1; a vector, or a callable g(t) such as WobbleGravity,
    t_max then counting from the start of the wobble): the face the part comes to rest on."""
    gfun, t_end = _gravity(g)
    R = orthonormal(R0)
    x = -np.array([0, 0, (b.V @ R.T)[:, 2].min()])   # the COM
    omega, v = np.zeros(3), np.zeros(3)
    t, events, held, landed = 0.0, 0, None, True
    while events < max_events:
        if landed:
            P = x + b.V @ R.T
            contact = np.flatnonzero(P[:, 2] < TOUCH)
            held, omega, v = impact(b, R, x, omega, v, contact, gfun(t))
            if held is None and not (omega @ omega + v @ v > 0):   # at rest on the contact set
                eq = _polygon(P[contact]) if len(contact) >= 3 else None
                if eq is not None and _outside(eq, x, gfun(t)) <= 1e-12:   # stable now
                    t_go = _wait(eq, x, gfun, t, t_end)
                    if t_go is None:
                        return Result(_face_down(b, R), events, t, "rest")
                    t = t_go
                    if t >= t_max:
                        return Result(-1, events, t, "moving")
                held = _tip_from_rest(b, R, x, gfun(t), contact) if len(contact) >= 3 else contact.tolist()
                if held is None and t < t_end:
                    # Just past the exit the 2-D margin and the 3-D turning moment can
                    # disagree in sign (the contact corners lie within 1e-9 of the table,
                    # not on it): wait on until the moment turns the part (at most 1 unit).
                    step = 1e-9
                    while _tip_from_rest(b, R, x, gfun(t + step), contact) is None and step < 1.0:
                        step *= 2
                    t += step
                    held = _tip_from_rest(b, R, x, gfun(t), contact)
                if held is None:  # unstable, yet no edge of the polygon turns it (degenerate)
                    return Result(_face_down(b, R), events, t, "stuck")
        events += 1
        x = x - np.array([0, 0, (x + b.V @ R.T)[:, 2].min()])   # the lowest corner exactly on the table
        if held is None:
            dt, R, x, v, omega, why = _fly(b, R, x, v, omega, gfun, t_max - t, t)
        else:
            dt, R, x, v, omega, why = _pivot(b, R, x, omega, held, gfun, t_max - t, t)
        t += dt
        if why == "time" or t >= t_max:
            return Result(-1, events, t, "moving")
        landed = why == "land"
        if why == "lift":
            held = _lift(b, R, omega, held, gfun(t))   # the edge's loaded end, or None: flight
    return Result(-1, events, t, "events")


def _face_down(b: Body, R) -> int:
    return int(np.argmin((b.normals @ R.T)[:, 2]))


def _polygon(points):
    """The contact polygon of ``points`` (on the table) as its edges' line equations, or None
    where it is degenerate (collinear corners hold nothing)."""
    try:
        return ConvexHull(points[:, :2]).equations
    except Exception:
        return None


def _outside(eq, x, g) -> float:
    """How far the weight line through the COM x meets the table outside the polygon
    ``eq`` (the largest signed distance beyond its edges; <= 0 inside)."""
    foot = (x - x[2] / g[2] * g)[:2]
    return float(np.max(eq[:, :2] @ foot + eq[:, 2]))


def _tip_from_rest(b: Body, R, x, g, contact):
    """The contact polygon's edge about which the part, from rest, turns with the largest
    angular acceleration lifting the rest of the polygon (None: none does)."""
    P = x + b.V @ R.T
    ring = [int(contact[i]) for i in ConvexHull(P[contact][:, :2]).vertices]
    Ic = R @ b.J @ R.T
    best, arg = 0.0, None
    for a, c in zip(ring, ring[1:] + ring[:1]):
        e = (P[c] - P[a]) / np.linalg.norm(P[c] - P[a])
        q = P[[k for k in ring if k not in (a, c)][0]] - P[a]
        if np.cross(e, q)[2] < 0:   # turning about +e must lift the polygon's other corners
            e = -e
        r = x - P[a]
        inertia = Ic + (r @ r) * np.eye(3) - np.outer(r, r)
        acc = e @ np.cross(r, g) / (e @ inertia @ e)
        if acc > best:
            best, arg = acc, [a, c]
    return arg


def _axis(b: Body, held):
    """The body-frame unit axis of an edge pivot (None for a corner pivot)."""
    if len(held) < 2:
        return None
    d = b.V[held[1]] - b.V[held[0]]
    return d / np.linalg.norm(d)


def _pivot_rhs(b: Body, held, axis, g, t0: float = 0.0):
    """d/dt (R, w) for a rotation about the fixed corner held[0] (about ``axis`` if given);
    ``g`` a vector or a callable of the time t0 + t."""
    corner = b.V[held[0]]
    gfun = g if callable(g) else (lambda t, g=np.asarray(g): g)

    def f(t, y):
        g = gfun(t0 + t)
        R, w = y[:9].reshape(3, 3), y[9:]
        r = R @ (-corner)
        inertia = R @ b.J @ R.T + (r @ r) * np.eye(3) - np.outer(r, r)
        if axis is None:
            dw = np.linalg.solve(inertia, np.cross(r, g) - np.cross(w, inertia @ w))
        else:
            e = R @ axis
            dw = e * (e @ np.cross(r, g)) / (e @ inertia @ e)
        return np.concatenate([(skew(w) @ R).ravel(), dw])
    return f


def _loads(b: Body, y, held, axis, g, dw):
    """The table's normal force on each held corner (per unit weight)."""
    R, w = y[:9].reshape(3, 3), y[9:]
    r = R @ (-b.V[held[0]])
    F = np.cross(dw, r) + np.cross(w, np.cross(w, r)) - g   # the contact forces' sum
    if axis is None:
        return [F[2]]
    # Moment of the contact forces about the first corner = that of the second's force.
    Ic = R @ b.J @ R.T
    M = Ic @ dw + np.cross(w, Ic @ w) + np.cross(r, F)
    d = R @ (b.V[held[1]] - b.V[held[0]])
    length = np.linalg.norm(d)
    second = M @ np.cross(d / length, Z) / length
    return [F[2] - second, second]


def _release(b: Body, y, held, axis, g, f):
    """Per held corner: max(its load, minus its upward acceleration in the motion without
    it).  It lets go where this turns negative."""
    R, w = y[:9].reshape(3, 3), y[9:]
    loads = _loads(b, y, held, axis, g, f(0, y)[9:])
    out = []
    for k, corner in enumerate(held):
        if len(held) == 2:
            other = held[1 - k]
            dw = _pivot_rhs(b, [other], None, g)(0, y)[9:]
            d = R @ (b.V[corner] - b.V[other])
            up = (np.cross(dw, d) + np.cross(w, np.cross(w, d)))[2]
        else:
            Ic = R @ b.J @ R.T
            d = R @ b.V[corner]
            up = (g + np.cross(np.linalg.solve(Ic, -np.cross(w, Ic @ w)), d) + np.cross(w, np.cross(w, d)))[2]
        out.append(max(loads[k], -up))
    return out


def _pivot(b: Body, R, x, omega, held, gfun, t_left, t0: float = 0.0):
    """Pivot about the held corner(s) until another corner lands, one lets go, or time is up
    (gravity gfun(t0 + t))."""
    held = list(held)
    axis = _axis(b, held)
    if axis is not None:
        e = R @ axis
        omega = e * (e @ omega)
    corner = b.V[held[0]]
    P = x + R @ corner
    f = _pivot_rhs(b, held, axis, gfun, t0)
    others = b.V[[i for i in range(len(b.V)) if i not in held]] - corner

    def height(t, y):  # (offset so that corners leaving the table at 0 do not count)
        return P[2] + (others @ y[:9].reshape(3, 3).T)[:, 2].min() + 1e-9
    height.terminal, height.direction = True, -1

    def release(t, y):
        return min(_release(b, y, held, axis, gfun(t0 + t), lambda _, yy: f(t, yy)))
    release.terminal, release.direction = True, -1

    sol = solve_ivp(f, (0, t_left), np.concatenate([R.ravel(), omega]), method="DOP853", rtol=1e-10,
                    atol=1e-12, events=[height, release], first_step=1e-6)
    y = sol.y[:, -1]
    R, w = orthonormal(y[:9].reshape(3, 3)), y[9:]
    r = R @ (-corner)
    why = ("land" if len(sol.t_events[0]) else "lift") if sol.status == 1 else "time"
    return sol.t[-1], R, P + r, np.cross(w, r), w, why


def _lift(b: Body, R, omega, held, g):
    """After a held corner lets go: the other one of an edge, or None (flight)."""
    if len(held) == 1:
        return None
    axis = _axis(b, held)
    first, second = _release(b, np.concatenate([R.ravel(), omega]), held, axis, g, _pivot_rhs(b, held, axis, g))
    return [held[1] if first < second else held[0]]


def _fly(b: Body, R, x, v, omega, gfun, t_left, t0: float = 0.0):
    J_inv = np.linalg.inv(b.J)

    def f(t, y):
        Rt, w = y[6:15].reshape(3, 3), y[15:]
        Ic = Rt @ b.J @ Rt.T
        return np.concatenate([y[3:6], gfun(t0 + t), (skew(w) @ Rt).ravel(), Rt @ J_inv @ Rt.T @ (-np.cross(w, Ic @ w))])

    def height(t, y):
        return (y[2] + (b.V @ y[6:15].reshape(3, 3).T)[:, 2]).min() + 1e-9
    height.terminal, height.direction = True, -1
    sol = solve_ivp(f, (0, t_left), np.concatenate([x, v, R.ravel(), omega]), method="DOP853", rtol=1e-10,
                    atol=1e-12, events=[height], first_step=1e-6)
    y = sol.y[:, -1]
    return sol.t[-1], orthonormal(y[6:15].reshape(3, 3)), y[:3], y[3:6], y[15:], "land" if sol.status == 1 else "time"


def impact(b: Body, R, x, omega, v, contact, g):
    """A plastic impact on the touching corners ``contact``: (the corners held after it, or
    None for flight or rest; omega+, v+).  Rest is (None, 0, 0)."""
    Ic = R @ b.J @ R.T
    M = np.zeros((6, 6))
    M[:3, :3], M[3:, 3:] = Ic, np.eye(3)
    M_inv = np.zeros((6, 6))
    M_inv[:3, :3], M_inv[3:, 3:] = np.linalg.inv(Ic), np.eye(3)
    xi = np.concatenate([omega, v])
    D = {int(i): R @ b.V[i] for i in contact}    # corner - COM
    A = {i: np.hstack([-skew(d), np.eye(3)]) for i, d in D.items()}   # the corner's velocity
    ids = list(D)
    momentum = math.sqrt(max(xi @ M @ xi, 1e-300))
    scored = []
    for cand in [(i,) for i in ids] + list(itertools.combinations(ids, 2)) + [("t", i) for i in ids]:
        held = () if cand[0] == "t" else cand
        At = A[cand[1]][:2] if not held else np.vstack([A[i] for i in held])
        lam = -np.linalg.pinv(At @ M_inv @ At.T, rcond=1e-10) @ (At @ xi)
        after = xi + M_inv @ At.T @ lam
        pull = max([0.0] + [-z for z in lam.reshape(-1, 3)[:, 2]]) if held else 0.0
        dive = max([0.0] + [-(after[3:] + np.cross(after[:3], D[q]))[2] for q in ids if q not in held])
        scored.append((max(pull, dive) / momentum, 0.5 * after @ M @ after, cand, after))
    ok = [s for s in scored if s[0] <= VIOLATION and not _redives(b, R, s[2], s[3], D, g, momentum)]
    if not ok:  # every motion lets a grazing corner straight back down: hold the most corners
        ok = [s for s in scored if s[0] <= 1e-2 and s[2][0] != "t"]
        ok = [max(ok, key=lambda s: (len(s[2]), s[1]))] if ok else []
    if ok:
        top = max(s[1] for s in ok)
        near = [s for s in ok if s[1] >= (1 - 1e-3) * top]
        _, energy, cand, after = max(near, key=lambda s: (0 if s[2][0] == "t" else len(s[2]), s[1]))
    else:
        _, energy, cand, after = min(scored, key=lambda s: (s[0], -s[1]))
    if energy <= SPENT:
        return None, np.zeros(3), np.zeros(3)
    if cand[0] == "t":
        # A corner stopped along the table that does not rise pivots there (no load yet).
        rising = (after[3:] + np.cross(after[:3], D[cand[1]]))[2] >= 1e-6 * np.linalg.norm(after)
        return (None if rising else [cand[1]]), after[:3], after[3:]
    return list(cand), after[:3], after[3:]


def _redives(b: Body, R, cand, after, D, g, momentum) -> bool:
    """Whether the motion ``cand`` (twist ``after``) lets a corner it leaves on the table at
    a grazing speed fall straight back into it (a downward acceleration)."""
    held = () if cand[0] == "t" else cand
    w, vc = after[:3], after[3:]
    grazing = [q for q in D if q not in held and (vc + np.cross(w, D[q]))[2] < 1e-3 * momentum]
    if not grazing:
        return False
    if held:
        alpha = _pivot_rhs(b, list(held), _axis(b, held), g)(0, np.concatenate([R.ravel(), w]))[9:]
        base, origin = np.zeros(3), R @ b.V[held[0]]
    else:
        Ic = R @ b.J @ R.T
        alpha, base, origin = np.linalg.solve(Ic, -np.cross(w, Ic @ w)), g, np.zeros(3)
    for q in grazing:
        d = D[q] - origin
        if (base + np.cross(alpha, d) + np.cross(w, np.cross(w, d)))[2] < 0:
            return True
    return False


# -- the one-tip check ------------------------------------------------------------------------

def event_end(part, faces, rigid, face: int, psi: float, tilt_deg: float) -> Result:
    """The event model's end for dynamic_tips' row (face, direction psi in radians, tilt)."""
    from analyzer.sweep import directions
    basis, _ = directions(rigid, face)
    D = math.cos(psi) * basis[0] + math.sin(psi) * basis[1]
    n = faces.normals[face]
    R0 = np.column_stack([D, np.cross(-n, D), -n]).T   # n down, D along +x (downhill)
    phi = math.radians(tilt_deg)
    corners = np.unique(np.vstack(faces.polygons), axis=0)
    return run(body(corners, part.com, part.gyration, faces.normals), R0, np.array([math.sin(phi), 0, -math.cos(phi)]))


def main(argv=None) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import dynamic_tips as dt
    from analyzer import dynamics
    from analyzer.hull import hull_faces

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--part", action="append", help="only this part (repeatable)")
    ap.add_argument("--seed", type=int, default=1, help="dynamic_tips' seed (default 1, its README table's)")
    ap.add_argument("--mujoco-rows", type=Path, help="read MuJoCo's rows from this JSON instead of simulating "
                    "(written by an earlier run with --save)")
    ap.add_argument("--save", type=Path, help="write MuJoCo's rows to this JSON")
    args = ap.parse_args(argv)
    cfg = dt.SimConfig()
    rng = np.random.default_rng(args.seed)
    saved = json.loads(args.mujoco_rows.read_text()) if args.mujoco_rows else None
    rows_out = []
    print("| part | directions | edge model agrees | event model agrees | both | event model still moving where MuJoCo rests |")
    print("|---|---|---|---|---|---|")
    total = [0, 0, 0, 0]
    for part in dt.load_parts(None):
        if saved is not None:
            rows = [(r["face"], r["az"], r["tilt"], r["model"], r["sim"]) for r in saved if r["part"] == part.name]
        else:
            # every part in order: the seed's stream is drawn through all of them
            rows = [r[:5] for r in dt.check(part, 12, cfg, 1.0, rng, trusted=True)]
            rows_out += [dict(part=part.name, face=r[0], az=r[1], tilt=r[2], model=r[3], sim=r[4]) for r in rows]
        if args.part and part.name not in args.part:
            continue
        faces = hull_faces(part.points)
        rigid = dynamics.rigid_part(faces, part.com, part.gyration, 1.0)
        ends = [event_end(part, faces, rigid, f, math.radians(az), tilt + cfg.past_deg) for f, az, tilt, _, _ in rows]
        edge = sum(r[3] == r[4] for r in rows)
        event = sum(e.face == r[4] for e, r in zip(ends, rows))
        both = sum(e.face == r[4] == r[3] for e, r in zip(ends, rows))
        moving = sum(e.face < 0 and r[4] >= 0 for e, r in zip(ends, rows))
        for k, value in enumerate((len(rows), edge, event, both)):
            total[k] += value
        print(f"| {part.name} | {len(rows)} | {edge} ({100 * edge / max(len(rows), 1):.1f} %) | "
              f"{event} ({100 * event / max(len(rows), 1):.1f} %) | {both} | {moving} |", flush=True)
    n, edge, event, both = total
    print(f"| all | {n} | {edge} ({100 * edge / max(n, 1):.1f} %) | {event} ({100 * event / max(n, 1):.1f} %) | {both} | |")
    if args.save:
        args.save.write_text(json.dumps(rows_out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
