"""The results of a replay, and their JSON form (degrees, rounded like serialize.py, so the
same seed gives byte-identical output).

Face ids are the plan's; ``None`` for "not resting on a face" (the part was still moving,
or balanced off every face, when the settling time ran out).
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from ..serialize import _deg


@dataclass(frozen=True)
class WobbleRecord:
    """One wobble: its step (0-based), downhill azimuth (radians), the face before and
    after, whether the plan's model allows that (None when the face before is unknown),
    whether the part came to rest, and the simulator's health over it."""

    step: int
    azimuth: float
    before: int | None
    after: int | None
    allowed: bool | None
    at_rest: bool
    energy_gain: float
    resets: int
    healthy: bool


@dataclass(frozen=True)
class StartResult:
    """One replay from one start.

    start:       the face the part was placed on (a resting face), or None for a drop.
    placed:      the face it rested on before the first wobble.
    step_faces:  the face after each step (its last wobble).
    step_ok:     per step, whether that face is one the plan promises after that step.
    settled_in:  per step, the wobbles until the face stopped changing (the index of the
                 last wobble that changed it, plus one; 0 if none did).
    success:     the face after the last step is in the strategy's outcome.
    wobbles:     every wobble, in order.
    """

    start: int | None
    placed: int | None
    step_faces: tuple
    step_ok: tuple
    settled_in: tuple
    success: bool
    wobbles: tuple


@dataclass(frozen=True)
class ReplayResult:
    """A plan replayed: the strategy (actions, tilts in radians, promised outcome), the
    replay's parameters and every start's result.  ``complete`` is False when the time
    limit stopped the replay before every start ran.  ``model_success_rate``: what the
    plan's own wobble kernels expect of the same starts (``probability.replay_odds``;
    None without probabilities).  ``outside_kernel``: ((step, from, to, count), ...) of
    the wobbles that came to rest on a face the kernel at the step's tilt gives no
    probability (stricter than ``outside``, which checks the action's transitions over its
    whole window); None without a kernel.  ``wobbles_per_step``: every step's wobbles
    (None when the steps' differ); ``step_wobbles``: each step's.  ``ramp_s``: seconds of each cosine ramp of the
    simulated table, for the part scaled to ``size_m`` metres across (its bounding-box
    diagonal); ``ramp_t0``: the same ramp in the part's natural times sqrt(size / g), the
    measure that carries over to a part of any size (table_speed.py)."""

    part: str
    model: str
    engine: str
    actions: tuple
    tilts: tuple
    outcome: tuple
    wobbles_per_step: int | None
    seed: int
    starts: tuple
    complete: bool = True
    model_success_rate: float | None = None
    outside_kernel: tuple | None = None
    step_wobbles: tuple = ()
    ramp_s: float | None = None
    size_m: float | None = None
    ramp_t0: float | None = None

    @property
    def n_success(self) -> int:
        return sum(s.success for s in self.starts)

    @property
    def success_rate(self) -> float | None:
        return self.n_success / len(self.starts) if self.starts else None

    def step_success(self) -> tuple:
        """Per step, the fraction of starts on a promised face after it."""
        n = len(self.starts)
        return tuple(sum(s.step_ok[i] for s in self.starts) / n if n else None for i in range(len(self.actions)))

    def all_wobbles(self) -> list:
        return [w for s in self.starts for w in s.wobbles]

    def outside(self) -> Counter:
        """{(step, from, to): count} of the wobbles the plan's model does not allow."""
        return Counter((w.step, w.before, w.after) for w in self.all_wobbles() if w.allowed is False)

    def n_unhealthy(self) -> int:
        return sum(not w.healthy for w in self.all_wobbles())

    def to_dict(self) -> dict:
        """The JSON document (``analyzer simulate --json`` and the part document's
        ``simulation`` field)."""
        wob = self.all_wobbles()
        outside = self.outside()
        return {
            "part": self.part,
            "model": self.model,
            "engine": self.engine,
            "strategy": list(self.actions),
            "tilts_deg": [_deg(t) for t in self.tilts],
            "outcome": list(self.outcome),
            "wobbles_per_step": self.wobbles_per_step,
            "step_wobbles": list(self.step_wobbles),
            "seed": self.seed,
            "ramp_s": self.ramp_s,
            "size_m": self.size_m,
            "ramp_t0": None if self.ramp_t0 is None else round(self.ramp_t0, 3),
            "complete": self.complete,
            "starts": len(self.starts),
            "success": self.n_success,
            "success_rate": None if self.success_rate is None else round(self.success_rate, 6),
            "model_success_rate": None if self.model_success_rate is None else round(self.model_success_rate, 6),
            "step_success_rate": [None if r is None else round(r, 6) for r in self.step_success()],
            "wobbles": len(wob),
            "wobbles_outside_model": sum(outside.values()),
            "wobbles_not_at_rest": sum(not w.at_rest for w in wob),
            "wobbles_unhealthy": self.n_unhealthy(),
            "outside_model": [{"step": s, "from": a, "to": b, "count": c}
                              for (s, a, b), c in sorted(outside.items(), key=lambda kv: (kv[0][0], str(kv[0][1:])))],
            "wobbles_outside_kernel": None if self.outside_kernel is None else sum(c for *_, c in self.outside_kernel),
            "outside_kernel": None if self.outside_kernel is None else
            [{"step": s, "from": a, "to": b, "count": c} for s, a, b, c in self.outside_kernel],
            "per_start": [
                {"start": s.start, "placed": s.placed, "step_faces": list(s.step_faces),
                 "step_ok": list(s.step_ok), "settled_in": list(s.settled_in), "success": s.success,
                 "outside_model": sum(w.allowed is False for w in s.wobbles),
                 "unhealthy": sum(not w.healthy for w in s.wobbles)}
                for s in self.starts
            ],
        }


@dataclass(frozen=True)
class ScanRow:
    """One replay of a tilt scan: step ``step``'s tilt moved to ``tilt`` (radians; every
    other step at the plan's tilt), and what the replay and the plan's kernels say."""

    step: int
    tilt: float
    success: int
    starts: int
    model_success_rate: float | None
    wobbles: int
    outside_model: int

    def to_dict(self) -> dict:
        return {"step": self.step, "tilt_deg": _deg(self.tilt), "success": self.success, "starts": self.starts,
                "model_success_rate": None if self.model_success_rate is None else round(self.model_success_rate, 6),
                "wobbles": self.wobbles, "wobbles_outside_model": self.outside_model}
