"""A part's plan replayed in MuJoCo, end to end: the entry point of ``analyzer simulate``
and of catalog runs' ``--simulate``.  Imports MuJoCo (the ``sim`` extra)."""
from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import trimesh

from ..analyze import PartPlan
from ..errors import AnalyzerError
from ..serialize import judged
from ..table_speed import replay_ramp_s
from .body import rigid_part
from .mujoco_model import SETTINGS, MujocoTable, SimSettings
from .replay import replay, replay_start
from .results import ReplayResult, ScanRow
from .schedule import Schedule, best_yield_schedule, cycle_yield_schedule, recommended_schedule


def plan_settings(plan: PartPlan, settings: SimSettings = SETTINGS, ramp_s: float | None = None) -> SimSettings:
    """The simulator settings a replay of ``plan`` uses: ``settings`` with ramps of
    ``ramp_s`` seconds, or by default those the plan's model asks for (table_speed.py: a
    dynamic-model plan at the speed it is valid for)."""
    ramp = replay_ramp_s(plan.params.model, settings.size, settings.ramp_s) if ramp_s is None else ramp_s
    if not (math.isfinite(ramp) and ramp > 0):
        raise ValueError(f"the ramp must be a positive number of seconds, got {ramp!r}")
    return replace(settings, ramp_s=float(ramp))


def plan_repetitions(plan: PartPlan) -> tuple:
    """Each step's repetitions of the plan's recommended strategy (probability.py: the
    wobbles that settle the part with the feeder's ``settle_probability``), for a replay
    run as the operator sheet says.  Raises AnalyzerError when the plan has none."""
    entry = judged(plan)["recommended"]  # (the document's, without its faces and advice)
    steps = (entry or {}).get("steps") or []
    counts = tuple(s["repetitions"] for s in steps)
    if not counts or any(k is None for k in counts):
        raise AnalyzerError("--wobbles plan: the plan gives no repetitions for its steps (no strategy, no "
                            "probabilities, or more wobbles than can be counted)")
    return counts


def simulate_plan(plan: PartPlan, mesh: trimesh.Trimesh | None, part: str, *, wobbles: int = 15,
                  drops: int | None = None, seed: int = 0,
                  settings: SimSettings = SETTINGS, time_limit_s: float | None = None,
                  gif: str | Path | None = None, ramp_s: float | None = None,
                  schedule: Schedule | None = None) -> ReplayResult | None:
    """Replay ``plan``'s recommended strategy (None if it has none), or ``schedule`` (e.g. a
    pose's best-yield strategy, ``best_yield_schedule``).  ``time_limit_s``:
    no new start begins after this many seconds (the result says it is incomplete).
    ``gif``: also write an animation of one start with one wobble per step there.
    ``ramp_s``: seconds of each ramp (default: ``plan_settings``')."""
    schedule = recommended_schedule(plan) if schedule is None else schedule
    if schedule is None:
        return None
    settings = plan_settings(plan, settings, ramp_s)
    deadline = None if time_limit_s is None else time.monotonic() + time_limit_s
    body = rigid_part(plan, mesh, settings.size)
    table = MujocoTable(body, settings)
    result = replay(table, schedule, part, wobbles=wobbles, drops=drops, seed=seed, settings=settings,
                    deadline=deadline)
    if gif is not None and result.starts:
        from .animation import write_gif  # matplotlib and Pillow only when asked
        frames = record_start(table, schedule, result, seed, settings)
        write_gif(frames, body, plan.faces, gif)
    return result


def scan_grid(window: tuple, count: int, max_tilt: float) -> list:
    """The tilts a scan replays for one step (radians): the middles of ``count`` equal
    slices of its ``window``, cut at the feeder's ``max_tilt`` where that lies inside the
    window (a plan that needs more than the feeder has, flagged tilt_too_steep, is scanned
    over its whole window: it is what the replay replays)."""
    lo, hi = window
    if lo < max_tilt < hi:
        hi = max_tilt
    return [lo + (j + 0.5) * (hi - lo) / count for j in range(count)]


def scan_tilts(plan: PartPlan, mesh: trimesh.Trimesh | None, part: str, tilts_per_step: int, *,
               wobbles: int = 15, drops: int | None = None, seed: int = 0,
               settings: SimSettings = SETTINGS, ramp_s: float | None = None) -> tuple:
    """Where in each step's window the plan holds on the simulated table: for every step
    of the recommended strategy, ``tilts_per_step`` replays (the same starts and seed as
    ``simulate_plan``) with that step's tilt at the middles of as many equal slices of its
    window (``scan_grid``).  The plan's own tilt is its model's choice (the fastest to
    settle; for a dynamic step fast enough for the feeder, the largest margin); the
    simulator may find that part of the window carries the part past faces the model stops
    it on (validation/README.md: with 2 s ramps polytope A ends as planned from every start
    at 34-39 deg, from 5-10 of 11 at 41-46 deg).  () without a strategy."""
    schedule = recommended_schedule(plan)
    if schedule is None:
        return ()
    settings = plan_settings(plan, settings, ramp_s)
    table = MujocoTable(rigid_part(plan, mesh, settings.size), settings)
    top = math.radians(plan.feeder.max_tilt_deg)
    rows = []
    for i, step in enumerate(schedule.steps):
        for tilt in scan_grid(step.window, tilts_per_step, top):
            r = replay(table, schedule.with_tilt(i, tilt), part, wobbles=wobbles, drops=drops, seed=seed,
                       settings=settings)
            rows.append(ScanRow(step=i, tilt=tilt, success=r.n_success, starts=len(r.starts),
                                model_success_rate=r.model_success_rate, wobbles=len(r.all_wobbles()),
                                outside_model=sum(r.outside().values())))
    return tuple(rows)


def record_start(table: MujocoTable, schedule, result: ReplayResult, seed: int, settings: SimSettings) -> list:
    """The frames of one start replayed with one wobble per step, with that start's own
    random stream (so its first wobble is the replay's): the first start whose first
    wobble moved the part, else the first not already on a promised face, else the first."""
    starts = [s.start for s in result.starts]
    moved = [i for i, s in enumerate(result.starts) if s.wobbles and s.wobbles[0].after != s.wobbles[0].before]
    away = [i for i, s in enumerate(result.starts) if s.placed not in schedule.outcome]
    index = (moved or away or [0])[0]
    from .orientation import face_tolerances

    tolerances = face_tolerances(schedule.plan.faces.normals, schedule.plan.faces.edges, settings.face_tol)
    table.frames, table.frame_dt = [], 0.1
    try:
        replay_start(table, schedule, schedule.plan.faces.normals, tolerances, np.random.default_rng([seed, index]),
                     1, settings, starts[index] if starts else None)
        return table.frames
    finally:
        table.frames = None
