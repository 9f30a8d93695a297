"""Replay a plan on a simulated table: from every resting face (or from random drops),
every step of the strategy as K wobbles in random downhill directions, the face after
each wobble checked against the transitions the plan's model allows.

The loop is engine-neutral: an engine places the part, settles it on the flat table and
performs a wobble (``mujoco_model.MujocoTable``; validation/replay_plans.py adds a
PyBullet one).  Seeds: start number i draws its yaw, drop orientation and azimuths from
``numpy.random.default_rng([seed, i])``, so a start's replay does not depend on the others.
"""
from __future__ import annotations

import math
import time
from collections import Counter
from typing import Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import GeometryError
from ..probability import kernel_at, replay_odds
from ..table_speed import natural_ramps
from .orientation import face_tolerances, resting_face, resting_rotation
from .results import ReplayResult, StartResult, WobbleRecord
from .schedule import Schedule
from .wobble import Wobble


class Engine(Protocol):
    """What the replay needs from a simulator (body -> table rotations, seconds)."""

    def place(self, rotation: np.ndarray, lift: float = 0.0) -> None: ...
    def rotation(self) -> np.ndarray: ...
    def settle(self) -> tuple: ...          # (health, at rest)
    def wobble(self, w: Wobble) -> tuple: ...  # (health, at rest)


def replay_start(engine: Engine, schedule: Schedule, normals, tolerances, rng: np.random.Generator,
                 wobbles, settings, start: int | None) -> StartResult:
    """One replay: placed on resting face ``start`` (random yaw), or dropped in a random
    orientation when ``start`` is None; ``wobbles`` per step (a count, or one per step).
    ``settings``: the engine's ``SimSettings``."""
    counts = step_counts(wobbles, len(schedule.steps))
    if start is None:
        engine.place(Rotation.random(random_state=rng).as_matrix(), lift=settings.drop_height * settings.size)
    else:
        engine.place(resting_rotation(normals[start], rng.uniform(0, 2 * math.pi)))
    engine.settle()
    face = placed = resting_face(normals, tolerances, engine.rotation())
    expected = schedule.expected(placed) if placed is not None else None
    records, step_faces, step_ok, settled_in = [], [], [], []
    for i, step in enumerate(schedule.steps):
        last_change = 0
        for w in range(counts[i]):
            az = float(rng.uniform(0, 2 * math.pi))
            health, at_rest = engine.wobble(Wobble(step.tilt, az, settings.ramp_s, settings.hold_s))
            after = resting_face(normals, tolerances, engine.rotation()) if at_rest else None
            allowed = None if face is None else after in schedule.allowed(face, step.action)
            records.append(WobbleRecord(step=i, azimuth=az, before=face, after=after, allowed=allowed,
                                        at_rest=at_rest, energy_gain=float(health.energy_gain),
                                        resets=int(health.resets), healthy=bool(health.ok(settings))))
            if after != face:
                last_change = w + 1
            face = after
        step_faces.append(face)
        step_ok.append(expected is not None and face in expected[i])
        settled_in.append(last_change)
    success = face is not None and face in schedule.outcome
    return StartResult(start=start, placed=placed, step_faces=tuple(step_faces), step_ok=tuple(step_ok),
                       settled_in=tuple(settled_in), success=bool(success), wobbles=tuple(records))


def replay(engine: Engine, schedule: Schedule, part_name: str, *, settings, wobbles: int = 15,
           drops: int | None = None, seed: int = 0, engine_name: str = "mujoco",
           deadline: float | None = None) -> ReplayResult:
    """Replay ``schedule`` from every resting face (or ``drops`` random drops), ``wobbles``
    wobbles per step (a count, or one count per step).  ``deadline``: a
    ``time.monotonic()`` after which no new start begins (the result is then marked
    incomplete).  ``settings``: the engine's ``SimSettings`` (ramps, rest and drop
    settings, face tolerance)."""
    counts = step_counts(wobbles, len(schedule.steps))
    faces = schedule.plan.faces
    normals = faces.normals
    tolerances = face_tolerances(normals, faces.edges, settings.face_tol)
    starts = [None] * drops if drops is not None else list(schedule.resting)
    results, complete = [], True
    for i, start in enumerate(starts):
        if deadline is not None and time.monotonic() > deadline:
            complete = False
            break
        rng = np.random.default_rng([seed, i])
        results.append(replay_start(engine, schedule, normals, tolerances, rng, counts, settings, start))
    tilts = tuple(s.tilt for s in schedule.steps)
    try:  # the plan's own odds of these starts (random drops: its start distribution)
        expected = replay_odds(schedule.plan, tilts, schedule.outcome, counts,
                               None if drops is not None else [s.start for s in results])
        off_kernel = _outside_kernel(schedule.plan, tilts, results)
    except (GeometryError, ValueError):
        expected = off_kernel = None
    return ReplayResult(part=part_name, model=schedule.plan.params.model, engine=engine_name,
                        actions=tuple(s.action for s in schedule.steps), tilts=tilts,
                        outcome=schedule.outcome,
                        wobbles_per_step=wobbles if isinstance(wobbles, int) else counts[0] if len(set(counts)) == 1 else None,
                        step_wobbles=counts, seed=seed, starts=tuple(results),
                        complete=complete, model_success_rate=expected if results else None,
                        outside_kernel=off_kernel, ramp_s=settings.ramp_s, size_m=settings.size,
                        ramp_t0=natural_ramps(settings.ramp_s, settings.size))


def step_counts(wobbles, steps: int) -> tuple:
    """Wobbles per step: ``wobbles`` (a count for every step, or one count per step), each
    at least 1."""
    each = (wobbles,) if isinstance(wobbles, int) else tuple(int(k) for k in wobbles)
    counts = each * steps if isinstance(wobbles, int) else each
    if len(counts) != steps or any(k < 1 for k in each):
        raise ValueError(f"wobbles per step must be at least 1 for each of the {steps} steps, got {wobbles}")
    return counts


def _outside_kernel(plan, tilts, results) -> tuple:
    """((step, from, to, count), ...) of the wobbles that came to rest on a face the plan's
    kernel at the step's tilt gives no probability from the face before."""
    kernels = [kernel_at(plan, t) for t in tilts]
    moves = Counter((w.step, w.before, w.after) for s in results for w in s.wobbles
                    if w.at_rest and w.before is not None and w.after is not None)
    return tuple((i, a, b, c) for (i, a, b), c in sorted(moves.items()) if not kernels[i][a, b] > 0)
