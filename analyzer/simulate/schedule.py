"""What a replay executes and what the plan promises.

The replayed strategy is the recommended one (``recommend.py``, the one rule every flag,
summary column and page uses; stored in the part document as ``recommended``), or a pose's
best-yield strategy (``best_yield_schedule``, yields.py) or its best within a fixed cycle
(``cycle_yield_schedule``).  For each of its steps the plan's model says which faces one
wobble at that action may leave the part on: the resting faces reachable from its face in
G_k (a wobble can chain transitions, and the flat table after it only adds G_0's).  A
wobble that ends elsewhere is a transition outside the planner's model.  Faces are the
plan's ids; angles radians.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..analyze import PartPlan
from ..classes import forward_projection
from ..errors import AnalyzerError
from ..probability import StrategyOdds, plan_wobbles
from ..serialize import judged
from ..beliefs import BeliefPlanner
from ..strategy import Planner
from ..yields import best_yields, cycle_yields


@dataclass(frozen=True)
class Step:
    """One step of a strategy: ``action`` k, the tilt to set and its window (radians)."""

    action: int
    tilt: float
    window: tuple


class Schedule:
    """The strategy to replay and the plan's model of every wobble.

    steps:   the strategy's steps in execution order.
    outcome: the faces the strategy promises (sorted ids).
    resting: the resting faces (every start of a replay).
    """

    def __init__(self, plan: PartPlan, actions, outcome):
        sp = plan.spectrum
        self.plan = plan
        self.steps = tuple(Step(int(k), float(sp.tilt[k]), (float(sp.window_lo[k]), float(sp.window_hi[k])))
                           for k in actions)
        self.outcome = tuple(sorted(int(f) for f in outcome))
        hier = plan.hierarchy
        self.resting = tuple(np.flatnonzero(hier.resting).tolist())
        self.allowed = lru_cache(maxsize=None)(self._allowed)
        if plan.wobbles is not None:  # the dynamic model: every action has its own graph
            self._planner = BeliefPlanner(plan.wobbles)
            return
        self._planner = Planner(hier, plan.spectrum)
        # Per face, its transitions as (action that first allows it, destination).
        self._out = [[] for _ in range(hier.n)]
        for a, b, k in zip(hier.src.tolist(), hier.dst.tolist(), hier.edge_levels().tolist()):
            self._out[a].append((k, b))

    def with_tilt(self, step: int, tilt: float) -> "Schedule":
        """The same schedule with step ``step``'s tilt set to ``tilt`` (radians; the model's
        allowed transitions are the action's, so they stay)."""
        other = copy.copy(self)
        s = self.steps[step]
        other.steps = self.steps[:step] + (Step(s.action, float(tilt), s.window),) + self.steps[step + 1:]
        return other

    def _allowed(self, face: int, action: int) -> frozenset:
        """Faces one wobble at ``action`` may leave the part on, starting on ``face``: the
        resting faces reachable from it in G_k (not only G_k's recurrent classes: one
        wobble can stop anywhere on the way; for the dynamic model, the action's one-wobble
        transitions, a part that may roll away ending anywhere)."""
        if self.plan.wobbles is not None:
            ends = {o for f, o in self.plan.wobbles.edges[action] if f == face}
            return frozenset(self.resting) if -1 in ends else frozenset(ends)
        seen, todo = {face}, [face]
        while todo:
            for k, v in self._out[todo.pop()]:
                if k <= action and v not in seen:
                    seen.add(v)
                    todo.append(v)
        resting = self.plan.hierarchy.resting
        return frozenset(f for f in seen if resting[f])

    def expected(self, start: int) -> tuple:
        """Per step, the faces the plan says the part may rest on after it, from ``start``."""
        planner, resting = self._planner, self.plan.hierarchy.resting
        out, belief = [], None
        for step in self.steps:
            if belief is None and self.plan.wobbles is not None:
                belief = planner.wobble(planner.encode([start]), step.action)
            elif belief is None:  # from any face (the part may have settled on one that is not resting)
                reached = forward_projection(self.plan.hierarchy, step.action, [start]).tolist()
                belief = planner.encode([f for f in reached if resting[f]])
            else:  # the planner's bitsets are over the resting faces (encode/decode)
                belief = planner.wobble(belief, step.action)
            out.append(frozenset(planner.decode(belief)))
        return tuple(out)


def recommended_schedule(plan: PartPlan) -> Schedule | None:
    """The schedule of the plan's recommended strategy (for the plan's feeder), or None
    if it has none."""
    entry = judged(plan)["recommended"]  # (the document's, without its faces and advice)
    if entry is None:
        return None
    return Schedule(plan, entry["strategy"], entry["faces"])


def best_yield_schedule(plan: PartPlan, pose: int, any_model: bool = False, worst_start: bool = False) -> tuple:
    """(schedule, repetitions per step) of pose ``pose``'s best-yield strategy (yields.py),
    or with ``worst_start`` the strategy whose worst start face does best, each step at the
    tilt the search used, promising the pose's faces.  AnalyzerError when the plan has no
    such strategy: no search was made (a quasi-static plan, whose best yields are not given
    unless ``any_model``: the validation's; a kernel that could not be made; for the worst
    start face, too many start faces), or no strategy brings the part to the pose more often
    than it lies there as dropped."""
    best = best_yields(plan, any_model)
    if best is None or (not best.poses and best.note):  # (no search: the note says why)
        raise AnalyzerError("best yields: " + ("the plan has no probabilities" if best is None else best.note))
    if not 0 <= pose < plan.poses.n:
        raise AnalyzerError(f"pose {pose} does not exist (the part has {plan.poses.n} poses)")
    entry = next((b for b in best.poses if b.pose == pose), None)
    if entry is None or not entry.actions:
        raise AnalyzerError(f"pose {pose}: no strategy within the feeder's limits brings the part there more often "
                            "than it lies there as dropped; nothing to replay")
    actions, odds = entry.actions, entry.odds
    if worst_start:
        if entry.worst_start_actions is None:
            raise AnalyzerError(f"pose {pose}: the worst start face was not searched ({best.worst_note})")
        actions = entry.worst_start_actions
        if not actions:
            raise AnalyzerError(f"pose {pose}: from the worst start face no strategy within the feeder's limits does "
                                "better than lying as dropped; nothing to replay")
        odds = plan_wobbles(plan).odds(actions, {(): StrategyOdds(start=plan.probabilities.start, steps=())})
    schedule = Schedule(plan, actions, entry.faces)
    for i, step in enumerate(odds.steps):
        schedule = schedule.with_tilt(i, step.tilt)
    return schedule, tuple(step.repetitions for step in odds.steps)


def cycle_yield_schedule(plan: PartPlan, pose: int, steps: int | None = None, worst_start: bool = False) -> tuple:
    """(schedule, wobbles per step) of pose ``pose``'s best strategy within the feeder's
    fixed cycle (yields.py, ``cycle_search``): its front's entry with at most ``steps``
    steps (None: the last, the best within ``max_wobbles``), each step at its tilt and
    wobbled ``wobbles_per_step`` times; ``worst_start``: the front for the worst start face
    instead.  AnalyzerError where ``best_yield_schedule`` has no strategy, and where no
    entry has at most ``steps`` steps."""
    cycle = cycle_yields(plan)
    if cycle is None or (not cycle.poses and cycle.note):
        raise AnalyzerError("best yields within a fixed cycle: "
                            + ("the plan has no probabilities or is quasi-static (--model dynamic)"
                               if cycle is None else cycle.note))
    if not 0 <= pose < plan.poses.n:
        raise AnalyzerError(f"pose {pose} does not exist (the part has {plan.poses.n} poses)")
    entry = next((c for c in cycle.poses if c.pose == pose), None)
    chosen = () if entry is None else entry.worst_front if worst_start else entry.front
    front = [e for e in chosen if steps is None or len(e.actions) <= steps]
    if not front:
        raise AnalyzerError(f"pose {pose}: no strategy{'' if steps is None else f' of at most {steps} steps'} "
                            f"within {cycle.wobbles} wobbles a step brings the part there more often than it lies "
                            + ("there as dropped, from the worst start face" if worst_start else "there as dropped")
                            + "; nothing to replay"
                            + (f" ({cycle.worst_note})" if worst_start and cycle.worst_note else ""))
    return cycle_schedule(plan, front[-1], entry.faces), (cycle.wobbles,) * len(front[-1].actions)


def cycle_schedule(plan: PartPlan, strategy, faces) -> Schedule:
    """The schedule of a strategy within the fixed cycle (``yields.CycleStrategy``) onto
    ``faces``: its actions, each at the tilt the search chose for it."""
    schedule = Schedule(plan, strategy.actions, faces)
    for i, tilt in enumerate(strategy.tilts):
        schedule = schedule.with_tilt(i, tilt)
    return schedule
